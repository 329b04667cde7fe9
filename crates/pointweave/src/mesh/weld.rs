//! Welding of vertices with identical positions (the reference's pre-processing).

use rustc_hash::FxHashMap;

use super::{validate_indices, MeshError};
use crate::types::TriMesh;

/// Which positions count as the same vertex when welding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum WeldRule {
    /// Bit-identical `f64` coordinates (with `-0.0` equal to `0.0`). The default of `pointweave
    /// check`: it merges only true duplicates (seam vertices written twice), so two distinct
    /// vertices are never merged, also at UTM-scale coordinates.
    #[default]
    Exact,
    /// Coordinates equal once rounded to `f32`: what `../shared/peers/metrics.py mesh` does. At
    /// coordinates around 1e6 this merges vertices up to ~0.06 apart; use it only to reproduce the
    /// reference's numbers.
    F32,
}

/// A mesh whose coincident vertices were merged; see [`weld_duplicates`].
#[derive(Clone, Debug, PartialEq)]
pub struct Welded {
    /// The welded mesh: one vertex per distinct position (in order of first occurrence, at the
    /// position of that first occurrence), triangles re-indexed.
    pub mesh: TriMesh,
    /// Number of vertices merged into an earlier one (`input vertices − output vertices`).
    pub merged: usize,
    /// For every input vertex, its index in the welded mesh.
    pub new_index: Vec<u32>,
}

/// Merges vertices whose positions are equal under `rule` (coordinate-wise, `-0.0` equal to `0.0`),
/// keeping the first occurrence. `../shared/peers/metrics.py mesh` does this with
/// [`WeldRule::F32`] before computing any topology (it turns triangle soups and files with
/// duplicated seam vertices into meshes); [`super::topology_report_welded`] uses it.
///
/// Triangles are kept as they are, only re-indexed: a triangle with two merged corners becomes
/// degenerate. O(V + F) expected (hashing).
///
/// # Errors
/// [`MeshError::IndexOutOfRange`] or [`MeshError::TooLarge`]; positions are not checked (NaN
/// coordinates are never equal, so such vertices are never merged).
pub fn weld_duplicates(mesh: &TriMesh, rule: WeldRule) -> Result<Welded, MeshError> {
    validate_indices(mesh.vertices.len(), &mesh.triangles)?;
    let (new_index, kept) = weld_map(mesh, rule);
    let vertices: Vec<_> = kept.iter().map(|&i| mesh.vertices[i as usize]).collect();
    let triangles = mesh.triangles.iter().map(|t| t.map(|i| new_index[i as usize])).collect();
    let merged = mesh.vertices.len() - vertices.len();
    Ok(Welded { mesh: TriMesh { vertices, triangles }, merged, new_index })
}

/// The new index of every vertex and the old index of every kept vertex.
pub(crate) fn weld_map(mesh: &TriMesh, rule: WeldRule) -> (Vec<u32>, Vec<u32>) {
    let key = |c: f64| -> u64 {
        match rule {
            WeldRule::Exact => (c + 0.0).to_bits(),
            WeldRule::F32 => u64::from(((c as f32) + 0.0).to_bits()),
        }
    };
    let mut first: FxHashMap<[u64; 3], u32> = FxHashMap::default();
    first.reserve(mesh.vertices.len());
    let mut kept = Vec::with_capacity(mesh.vertices.len());
    let mut new_index = Vec::with_capacity(mesh.vertices.len());
    for (old, p) in mesh.vertices.iter().enumerate() {
        let next = kept.len() as u32;
        let index = if p.is_nan() { next } else { *first.entry(p.to_array().map(key)).or_insert(next) };
        if index == next {
            kept.push(old as u32);
        }
        new_index.push(index);
    }
    (new_index, kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Point3;

    #[test]
    fn exact_rule_merges_only_bit_identical_positions() {
        let big = 5.7e6;
        let m = TriMesh {
            vertices: vec![
                Point3::new(big, 0.0, 0.0),
                Point3::new(big, 1.0, 0.0),
                Point3::new(big + 0.01, 0.0, 0.0), // equal to vertex 0 in f32, distinct in f64
                Point3::new(big, -0.0, 0.0),       // an exact duplicate of vertex 0
            ],
            triangles: vec![[0, 1, 2], [3, 2, 1]],
        };
        let exact = weld_duplicates(&m, WeldRule::Exact).unwrap();
        assert_eq!(exact.new_index, vec![0, 1, 2, 0]);
        assert_eq!(weld_duplicates(&m, WeldRule::F32).unwrap().new_index, vec![0, 1, 0, 0]);
    }

    #[test]
    fn welds_f32_equal_positions_and_keeps_the_first() {
        let m = TriMesh {
            vertices: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(-0.0, 0.0, 1e-60),      // equal to vertex 0 in f32
                Point3::new(1.0 + 1e-12, 0.0, 0.0), // equal to vertex 1 in f32
                Point3::new(0.0, 1.0, 0.0),
                Point3::new(f64::NAN, 0.0, 0.0),
                Point3::new(f64::NAN, 0.0, 0.0),
            ],
            triangles: vec![[0, 1, 4], [2, 4, 3]],
        };
        let w = weld_duplicates(&m, WeldRule::F32).unwrap();
        assert_eq!(weld_duplicates(&m, WeldRule::Exact).unwrap().merged, 0, "1e-60 and 1e-12 apart are distinct");
        assert_eq!(w.merged, 2);
        assert_eq!(w.new_index, vec![0, 1, 0, 1, 2, 3, 4]);
        assert_eq!(w.mesh.triangles, vec![[0, 1, 2], [0, 2, 1]]);
        assert_eq!(w.mesh.vertices[1], Point3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn out_of_range_index_is_an_error() {
        let m = TriMesh { vertices: vec![Point3::ZERO], triangles: vec![[0, 0, 1]] };
        assert!(matches!(
            weld_duplicates(&m, WeldRule::Exact),
            Err(MeshError::IndexOutOfRange { face: 0, corner: 2, .. })
        ));
    }
}
