//! Triangle-mesh topology (thesis §2.2; ALGORITHMS.md §2): edge map, adjacency, validation, the
//! topology report printed by `pointweave check`, and ordered boundary loops.
//!
//! Every later stage that outputs triangles (meshless triangulation, volumetric snapping, …) is
//! scored with [`TopologyReport`], so its definitions mirror the project's reference
//! implementation, `../shared/peers/metrics.py` (function `meshkit.topology`), exactly; the
//! conventions it fixes are spelt out on each field.
//!
//! # Structure
//!
//! [`MeshTopology`] is built once in O(F log F) from the triangles:
//!
//! * **edge map**: every triangle `[a, b, c]` contributes the three *half-edges* `a→b`, `b→c`,
//!   `c→a` (corner `k` starts half-edge `k`). An *edge* is an unordered vertex pair, stored as the
//!   sorted pair `[min, max]`; edges are numbered in lexicographic order of these pairs. Each edge
//!   lists its [`EdgeUse`]s (face, corner, direction), ascending by face then corner;
//! * **vertex → faces** adjacency in CSR form (each face once per distinct vertex, faces ascending);
//! * **face → face** adjacency through shared edges ([`MeshTopology::face_adjacency`]).
//!
//! Degenerate triangles are kept as they are, as the reference does: a triangle `[a, a, b]` has a
//! *self-loop* edge `[a, a]` and uses the edge `[a, b]` twice.
//!
//! # Welding
//!
//! `pointweave check` uses [`topology_report_welded`] with [`WeldRule::Exact`]: it first merges
//! vertices with bit-identical positions ([`weld_duplicates`]), so duplicated seam vertices and
//! triangle soups are analysed as the surface they describe, without ever merging two distinct
//! vertices (the reference, metrics.py, merges positions equal in `f32`, [`WeldRule::F32`], which
//! at UTM-scale coordinates merges vertices centimetres apart; `pointweave check --weld f32`
//! reproduces it). [`topology_report`] (`--weld none`) describes the arrays exactly as given.
//!
//! # Failure modes
//!
//! Indices out of range and non-finite vertex positions are errors ([`MeshError`], naming the
//! face, corner and vertex); everything else (non-manifold, inconsistently oriented, degenerate
//! or duplicate faces) is *reported*, never rejected.
//!
//! # Example
//!
//! ```
//! use pointweave::{mesh, Point3, TriMesh};
//! // A tetrahedron: closed, genus 0.
//! let m = TriMesh {
//!     vertices: vec![Point3::ZERO, Point3::X, Point3::Y, Point3::Z],
//!     triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
//! };
//! let report = mesh::topology_report(&m).unwrap();
//! assert_eq!((report.edges, report.euler_characteristic, report.genus), (6, 2, Some(0.0)));
//! assert!(report.closed && report.consistently_oriented && report.vertex_manifold);
//! ```

mod boundary;
mod orient;
mod report;
mod topology;
mod weld;

pub use orient::{orient_consistently, Reoriented};
pub use report::{topology_report, topology_report_welded, TopologyReport};
pub use topology::{EdgeUse, FaceAdjacency, MeshTopology};
pub(crate) use weld::weld_map;
pub use weld::{weld_duplicates, WeldRule, Welded};

use crate::types::TriMesh;

/// Why a mesh cannot be analysed. Every variant names the offending face, corner or vertex.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// A triangle refers to a vertex that does not exist.
    #[error("face {face}, corner {corner}: vertex index {index} is out of range (the mesh has {vertices} vertices)")]
    IndexOutOfRange {
        /// The triangle.
        face: usize,
        /// Position of the index within the triangle (0, 1 or 2).
        corner: usize,
        /// The offending index.
        index: u32,
        /// Number of vertices of the mesh.
        vertices: usize,
    },
    /// A vertex position has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFiniteVertex {
        /// The vertex.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
        /// Its z coordinate.
        z: f64,
    },
    /// A vertex slice of the wrong length was passed with a topology.
    #[error("the topology has {expected} vertices but {found} positions were given")]
    VertexCountMismatch {
        /// Number of vertices of the topology.
        expected: usize,
        /// Number of positions given.
        found: usize,
    },
    /// The triangles cannot be oriented consistently (a Möbius strip or similar).
    #[error("the mesh is not orientable: face {face} would need both orientations")]
    NonOrientable {
        /// A face where the orientation contradicts itself.
        face: usize,
    },
    /// The mesh is too large for `u32` topology indices.
    #[error("the mesh has {count} {what}, more than the {limit} that u32 topology indices can address")]
    TooLarge {
        /// `"vertices"` or `"faces"`.
        what: &'static str,
        /// How many there are.
        count: usize,
        /// The largest supported number.
        limit: usize,
    },
}

/// Largest number of triangles (715,827,882): the edge map packs a half-edge index `3 f + k` and
/// a direction bit into 32 bits.
pub(crate) const MAX_FACES: usize = (u32::MAX / 6) as usize;

/// Checks that every triangle index is in range and that every vertex position is finite.
///
/// Runs in O(V + F). Unreferenced vertices are allowed (they are reported, not rejected), and so
/// are degenerate triangles.
///
/// # Errors
/// The first problem found, triangles first (in face order, then corner order), then vertices:
/// [`MeshError::IndexOutOfRange`] naming the face, corner and index,
/// [`MeshError::NonFiniteVertex`] naming the vertex, or [`MeshError::TooLarge`].
pub fn validate(mesh: &TriMesh) -> Result<(), MeshError> {
    validate_indices(mesh.vertices.len(), &mesh.triangles)?;
    if let Some(vertex) = crate::types::first_non_finite(&mesh.vertices) {
        let p = mesh.vertices[vertex];
        return Err(MeshError::NonFiniteVertex { vertex, x: p.x, y: p.y, z: p.z });
    }
    Ok(())
}

/// Checks sizes and index ranges only (topology does not need positions).
pub(crate) fn validate_indices(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<(), MeshError> {
    if vertex_count > u32::MAX as usize {
        return Err(MeshError::TooLarge { what: "vertices", count: vertex_count, limit: u32::MAX as usize });
    }
    if triangles.len() > MAX_FACES {
        return Err(MeshError::TooLarge { what: "faces", count: triangles.len(), limit: MAX_FACES });
    }
    for (face, t) in triangles.iter().enumerate() {
        for (corner, &index) in t.iter().enumerate() {
            if index as usize >= vertex_count {
                return Err(MeshError::IndexOutOfRange { face, corner, index, vertices: vertex_count });
            }
        }
    }
    Ok(())
}

/// The boundary loops of `mesh` as vertex cycles; see [`MeshTopology::boundary_loops`].
///
/// # Errors
/// [`MeshError::IndexOutOfRange`] or [`MeshError::TooLarge`] (positions are not used, so they are
/// not checked).
pub fn boundary_loops(mesh: &TriMesh) -> Result<Vec<crate::types::Polyline>, MeshError> {
    Ok(MeshTopology::new(mesh)?.boundary_loops())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Point3;

    #[test]
    fn validate_names_face_corner_and_vertex() {
        let mut m = TriMesh { vertices: vec![Point3::ZERO, Point3::X, Point3::Y], triangles: vec![[0, 1, 2]] };
        assert_eq!(validate(&m), Ok(()));
        m.triangles.push([0, 7, 1]);
        assert_eq!(validate(&m), Err(MeshError::IndexOutOfRange { face: 1, corner: 1, index: 7, vertices: 3 }));
        let msg = validate(&m).unwrap_err().to_string();
        assert!(msg.contains("face 1") && msg.contains("index 7"), "{msg}");
        m.triangles.pop();
        m.vertices[2].y = f64::NAN;
        assert!(matches!(validate(&m), Err(MeshError::NonFiniteVertex { vertex: 2, .. })));
        m.vertices[2].y = f64::INFINITY;
        assert!(validate(&m).unwrap_err().to_string().contains("vertex 2"));
    }

    #[test]
    fn index_errors_come_before_position_errors() {
        let m = TriMesh { vertices: vec![Point3::splat(f64::NAN)], triangles: vec![[0, 0, 3]] };
        assert!(matches!(validate(&m), Err(MeshError::IndexOutOfRange { face: 0, corner: 2, .. })));
    }
}
