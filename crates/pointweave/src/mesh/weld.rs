//! Welding of vertices with identical positions (the reference's pre-processing).

use rustc_hash::FxHashMap;

use super::{validate_indices, MeshError};
use crate::types::TriMesh;

/// A mesh whose coincident vertices were merged; see [`weld_f32_duplicates`].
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

/// Merges vertices whose positions are equal once rounded to `f32` (coordinate-wise, `-0.0` equal
/// to `0.0`), keeping the first occurrence. This is what `../shared/peers/metrics.py mesh` does
/// before computing any topology (it turns triangle soups and files with duplicated seam vertices
/// into meshes), so [`super::topology_report_welded`] uses it to reproduce the reference's numbers.
///
/// Triangles are kept as they are, only re-indexed: a triangle with two merged corners becomes
/// degenerate. O(V + F) expected (hashing).
///
/// # Errors
/// [`MeshError::IndexOutOfRange`] or [`MeshError::TooLarge`]; positions are not checked (NaN
/// coordinates are never equal, so such vertices are never merged).
pub fn weld_f32_duplicates(mesh: &TriMesh) -> Result<Welded, MeshError> {
    validate_indices(mesh.vertices.len(), &mesh.triangles)?;
    let (new_index, kept) = weld_map(mesh);
    let vertices: Vec<_> = kept.iter().map(|&i| mesh.vertices[i as usize]).collect();
    let triangles = mesh.triangles.iter().map(|t| t.map(|i| new_index[i as usize])).collect();
    let merged = mesh.vertices.len() - vertices.len();
    Ok(Welded { mesh: TriMesh { vertices, triangles }, merged, new_index })
}

/// The new index of every vertex and the old index of every kept vertex.
pub(crate) fn weld_map(mesh: &TriMesh) -> (Vec<u32>, Vec<u32>) {
    let mut first: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    first.reserve(mesh.vertices.len());
    let mut kept = Vec::with_capacity(mesh.vertices.len());
    let mut new_index = Vec::with_capacity(mesh.vertices.len());
    for (old, p) in mesh.vertices.iter().enumerate() {
        let next = kept.len() as u32;
        let index = if p.is_nan() {
            next
        } else {
            *first.entry(p.to_array().map(|c| ((c as f32) + 0.0).to_bits())).or_insert(next)
        };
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
        let w = weld_f32_duplicates(&m).unwrap();
        assert_eq!(w.merged, 2);
        assert_eq!(w.new_index, vec![0, 1, 0, 1, 2, 3, 4]);
        assert_eq!(w.mesh.triangles, vec![[0, 1, 2], [0, 2, 1]]);
        assert_eq!(w.mesh.vertices[1], Point3::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn out_of_range_index_is_an_error() {
        let m = TriMesh { vertices: vec![Point3::ZERO], triangles: vec![[0, 0, 1]] };
        assert!(matches!(weld_f32_duplicates(&m), Err(MeshError::IndexOutOfRange { face: 0, corner: 2, .. })));
    }
}
