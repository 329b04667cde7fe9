//! The topology report printed by `pointweave check MESH --json`.

use rayon::prelude::*;
use serde::{Serialize, Serializer};

use super::{MeshError, MeshTopology};
use crate::types::{first_non_finite, Point3, TriMesh};

/// Topology of a triangle mesh, as `pointweave check --json` prints it.
///
/// Every count mirrors the reference implementation (`../shared/peers/metrics.py mesh`, function
/// `meshkit.topology`) on the same vertex and face arrays. metrics.py first *welds* vertices
/// whose positions are equal in `f32`; [`topology_report_welded`] with `WeldRule::F32` does the same (and is what
/// reproduces the reference's numbers, e.g. on CGAL's `oblong-shuffled.off`, whose two duplicated
/// seam vertices make it a disc as written and a closed sphere once welded), while
/// [`topology_report`] describes the arrays exactly as given. Half-edges, edges and self-loop
/// edges are defined in the [module documentation](super).
///
/// Computed in O(F log F) by [`topology_report`], [`topology_report_welded`] or
/// [`TopologyReport::from_topology`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TopologyReport {
    /// All vertices in the file, referenced or not, before any welding.
    pub vertices: usize,
    /// Vertices merged into an earlier vertex with the same `f32` position by
    /// [`topology_report_welded`] (reference: `welded_duplicate_vertices`); 0 for
    /// [`topology_report`]. All other fields describe the welded mesh.
    pub welded_duplicate_vertices: usize,
    /// Vertices used by at least one triangle (reference: `V`). This is the V of
    /// `euler_characteristic`.
    pub referenced_vertices: usize,
    /// Triangles, degenerate and duplicate ones included (reference: `F`).
    pub faces: usize,
    /// Distinct undirected edges (unordered vertex pairs of the half-edges), including the
    /// self-loop edge `[a, a]` of a triangle with a repeated index (reference: `E`).
    pub edges: usize,
    /// Connected components of faces, two faces being connected when they share an edge
    /// (faces touching only at a vertex are *not* connected, as in the reference).
    pub components: usize,
    /// Edges used by exactly one triangle.
    pub boundary_edges: usize,
    /// Number of boundary loops: the cyclomatic number `B_E − B_V + B_C` of the graph of boundary
    /// edges (B_E boundary edges, B_V distinct vertices on them, B_C connected components of that
    /// graph), as in the reference. On a vertex-manifold mesh this is the number of closed
    /// boundary curves, which [`MeshTopology::boundary_loops`] returns; at pinch vertices it can
    /// be larger (see [`MeshTopology::boundary_loop_count`]).
    pub boundary_loops: usize,
    /// `referenced_vertices − edges + faces`.
    pub euler_characteristic: i64,
    /// `(2 · components − euler_characteristic − boundary_loops) / 2` when the mesh is edge- and
    /// vertex-manifold, else `None` (JSON `null`). This is the reference's formula, including its
    /// half-integer values: a non-orientable manifold (a Möbius strip: χ = 0, one component, one
    /// loop) gives 0.5. The JSON value is an integer when whole, e.g. `1`, else e.g. `0.5`, as the
    /// reference prints it. (The reference prints the formula even for non-manifold meshes,
    /// where it means nothing; we print `null` there.)
    #[serde(serialize_with = "serialize_genus")]
    pub genus: Option<f64>,
    /// Every edge is used by at most two triangles (`non_manifold_edges == 0`).
    pub edge_manifold: bool,
    /// Every referenced vertex has a single fan (`non_manifold_vertices == 0`); see
    /// [`MeshTopology::non_manifold_vertices`].
    pub vertex_manifold: bool,
    /// No boundary edges (`boundary_edges == 0`). An empty mesh is closed.
    pub closed: bool,
    /// `inconsistently_oriented_edges == 0`: every edge used by exactly two triangles is used in
    /// opposite directions (edges with more than two uses are not judged).
    pub consistently_oriented: bool,
    /// Edges used by exactly two triangles in the same direction (reference:
    /// `inconsistent_orientation_edges`). A self-loop edge used twice counts here.
    pub inconsistently_oriented_edges: usize,
    /// Triangles with a repeated vertex index or with area ≤ max((10⁻¹² · d)², 10⁻³⁰), d being the
    /// bounding-box diagonal of the referenced vertices; area = |(p1 − p0) × (p2 − p0)| / 2. This is
    /// the reference's `zero_area_faces` (every index-degenerate face has area exactly 0).
    pub degenerate_faces: usize,
    /// Triangles whose sorted vertex triple equals that of an earlier triangle: Σ over distinct
    /// triples of (multiplicity − 1), whatever the orientation.
    pub duplicate_faces: usize,
    /// `vertices − welded_duplicate_vertices − referenced_vertices`: vertices of the (welded)
    /// mesh used by no triangle.
    pub unreferenced_vertices: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Referenced vertices whose faces form more than one fan (see
    /// [`MeshTopology::non_manifold_vertices`]).
    pub non_manifold_vertices: usize,
}

fn serialize_genus<S: Serializer>(genus: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match genus {
        None => s.serialize_none(),
        Some(g) if g.fract() == 0.0 => s.serialize_i64(*g as i64),
        Some(g) => s.serialize_f64(*g),
    }
}

/// The topology report of `mesh`; see [`TopologyReport`].
///
/// # Errors
/// [`MeshError::IndexOutOfRange`], [`MeshError::NonFiniteVertex`] or [`MeshError::TooLarge`]
/// (the checks of [`super::validate`]).
pub fn topology_report(mesh: &TriMesh) -> Result<TopologyReport, MeshError> {
    super::validate(mesh)?;
    let topology = MeshTopology::new(mesh)?;
    TopologyReport::from_topology(&topology, &mesh.vertices)
}

/// The topology report of `mesh` after welding vertices with equal positions under `rule`
/// ([`super::weld_duplicates`]; [`super::WeldRule::F32`] is exactly what the reference computes); `vertices` still counts
/// the vertices as given and `welded_duplicate_vertices` says how many were merged.
///
/// # Errors
/// As [`topology_report`].
pub fn topology_report_welded(mesh: &TriMesh, rule: super::WeldRule) -> Result<TopologyReport, MeshError> {
    super::validate(mesh)?;
    let (_, kept) = super::weld::weld_map(mesh, rule);
    if kept.len() == mesh.vertices.len() {
        return topology_report(mesh); // nothing to weld
    }
    let welded = super::weld_duplicates(mesh, rule)?;
    let mut report = topology_report(&welded.mesh)?;
    report.vertices = mesh.vertices.len();
    report.welded_duplicate_vertices = welded.merged;
    Ok(report)
}

impl TopologyReport {
    /// The report of an already built topology with its vertex positions (used only for
    /// `degenerate_faces`).
    ///
    /// # Errors
    /// [`MeshError::VertexCountMismatch`] when `vertices` does not have one position per vertex
    /// of `topology`, [`MeshError::NonFiniteVertex`] for a non-finite position.
    pub fn from_topology(topology: &MeshTopology, vertices: &[Point3]) -> Result<Self, MeshError> {
        if vertices.len() != topology.num_vertices() {
            return Err(MeshError::VertexCountMismatch { expected: topology.num_vertices(), found: vertices.len() });
        }
        if let Some(vertex) = first_non_finite(vertices) {
            let p = vertices[vertex];
            return Err(MeshError::NonFiniteVertex { vertex, x: p.x, y: p.y, z: p.z });
        }
        let triangles = topology.triangles();
        let faces = triangles.len();
        let edges = topology.num_edges();
        let referenced_vertices = topology.referenced_vertices();
        // Independent passes, run side by side (each is deterministic on its own).
        let (((components, _), non_manifold_vertices), (degenerate_faces, duplicate_faces)) = rayon::join(
            || rayon::join(|| topology.face_components(), || topology.non_manifold_vertices().len()),
            || rayon::join(|| degenerate_faces(topology, vertices), || duplicate_faces(triangles)),
        );

        let mut boundary_edges = 0;
        let mut non_manifold_edges = 0;
        let mut inconsistently_oriented_edges = 0;
        for e in 0..edges {
            match topology.edge_uses(e) {
                [_] => boundary_edges += 1,
                [a, b] => inconsistently_oriented_edges += usize::from(a.forward == b.forward),
                _ => non_manifold_edges += 1,
            }
        }
        let boundary_loops = topology.boundary_loop_count();

        let euler_characteristic = referenced_vertices as i64 - edges as i64 + faces as i64;
        let edge_manifold = non_manifold_edges == 0;
        let vertex_manifold = non_manifold_vertices == 0;
        let genus = (edge_manifold && vertex_manifold)
            .then(|| (2 * components as i64 - euler_characteristic - boundary_loops as i64) as f64 / 2.0);

        Ok(Self {
            vertices: topology.num_vertices(),
            welded_duplicate_vertices: 0,
            referenced_vertices,
            faces,
            edges,
            components,
            boundary_edges,
            boundary_loops,
            euler_characteristic,
            genus,
            edge_manifold,
            vertex_manifold,
            closed: boundary_edges == 0,
            consistently_oriented: inconsistently_oriented_edges == 0,
            inconsistently_oriented_edges,
            degenerate_faces,
            duplicate_faces,
            unreferenced_vertices: topology.num_vertices() - referenced_vertices,
            non_manifold_edges,
            non_manifold_vertices,
        })
    }
}

/// Faces with a repeated index or an area at most the reference's tolerance.
fn degenerate_faces(topology: &MeshTopology, vertices: &[Point3]) -> usize {
    let triangles = topology.triangles();
    let (mut lo, mut hi) = (Point3::splat(f64::INFINITY), Point3::splat(f64::NEG_INFINITY));
    for (v, p) in vertices.iter().enumerate() {
        if !topology.vertex_faces(v).is_empty() {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
    }
    let diagonal = if triangles.is_empty() { 0.0 } else { (hi - lo).length() };
    let tolerance = ((1e-12 * diagonal) * (1e-12 * diagonal)).max(1e-30);
    triangles
        .par_iter()
        .filter(|t| {
            let repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
            let [p0, p1, p2] = t.map(|i| vertices[i as usize]);
            repeated || 0.5 * (p1 - p0).cross(p2 - p0).length() <= tolerance
        })
        .count()
}

/// Σ (multiplicity − 1) over distinct sorted vertex triples.
fn duplicate_faces(triangles: &[[u32; 3]]) -> usize {
    let mut sorted: Vec<[u32; 3]> = triangles
        .par_iter()
        .map(|t| {
            let mut s = *t;
            s.sort_unstable();
            s
        })
        .collect();
    sorted.par_sort_unstable();
    sorted.windows(2).filter(|w| w[0] == w[1]).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mesh(vertices: &[[f64; 3]], triangles: &[[u32; 3]]) -> TriMesh {
        TriMesh { vertices: vertices.iter().map(|p| Point3::from_array(*p)).collect(), triangles: triangles.to_vec() }
    }

    fn tetrahedron() -> TriMesh {
        mesh(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            &[[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        )
    }

    #[test]
    fn tetrahedron_is_a_closed_oriented_sphere() {
        let r = topology_report(&tetrahedron()).unwrap();
        assert_eq!((r.vertices, r.referenced_vertices, r.faces, r.edges), (4, 4, 4, 6));
        assert_eq!((r.components, r.boundary_edges, r.boundary_loops, r.euler_characteristic), (1, 0, 0, 2));
        assert_eq!(r.genus, Some(0.0));
        assert!(r.edge_manifold && r.vertex_manifold && r.closed && r.consistently_oriented);
        assert_eq!((r.degenerate_faces, r.duplicate_faces, r.unreferenced_vertices), (0, 0, 0));
    }

    #[test]
    fn single_triangle_is_a_disc() {
        let r = topology_report(&mesh(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2]])).unwrap();
        assert_eq!((r.edges, r.boundary_edges, r.boundary_loops, r.euler_characteristic), (3, 3, 1, 1));
        assert_eq!(r.genus, Some(0.0));
        assert!(!r.closed);
    }

    #[test]
    fn flipped_face_breaks_orientation_only() {
        let mut m = tetrahedron();
        m.triangles[2] = [1, 3, 2];
        let r = topology_report(&m).unwrap();
        assert!(!r.consistently_oriented);
        assert_eq!(r.inconsistently_oriented_edges, 3);
        assert!(r.closed && r.edge_manifold && r.vertex_manifold);
        assert_eq!(r.genus, Some(0.0));
    }

    #[test]
    fn zero_area_face_with_distinct_indices_is_degenerate() {
        // Collinear triangle 0-1-2 plus a regular one; also a repeated-index triangle.
        let m =
            mesh(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]], &[[0, 1, 2], [0, 1, 3], [3, 3, 1]]);
        assert_eq!(topology_report(&m).unwrap().degenerate_faces, 2);
    }

    #[test]
    fn duplicate_faces_count_multiplicity_minus_one() {
        let mut m = tetrahedron();
        m.triangles.push([2, 1, 0]);
        m.triangles.push([1, 0, 2]);
        let r = topology_report(&m).unwrap();
        assert_eq!(r.duplicate_faces, 2);
        assert!(!r.edge_manifold);
        assert_eq!(r.genus, None);
    }

    #[test]
    fn mobius_strip_has_half_integer_genus() {
        // A triangulated Möbius strip: 6 vertices on a strip, ends glued with a half twist.
        // Vertices 0..3 on the bottom edge, 3..6 on the top; quads (i, i+1) glued to (0,3) flipped.
        let tris: Vec<[u32; 3]> = vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [2, 3, 0], [2, 0, 5]];
        let verts: Vec<[f64; 3]> = (0..6).map(|i| [i as f64, (i * i % 5) as f64, (i % 2) as f64]).collect();
        let r = topology_report(&mesh(&verts, &tris)).unwrap();
        assert!(r.edge_manifold && r.vertex_manifold);
        assert_eq!((r.euler_characteristic, r.components, r.boundary_loops), (0, 1, 1));
        assert_eq!(r.genus, Some(0.5));
        let json = serde_json::to_value(&r).unwrap();
        assert_eq!(json["genus"], serde_json::json!(0.5));
    }

    #[test]
    fn genus_serializes_as_integer_or_null() {
        let r = topology_report(&tetrahedron()).unwrap();
        let s = serde_json::to_string(&r).unwrap();
        assert!(s.contains("\"genus\":0,"), "{s}");
        let mut m = tetrahedron();
        m.triangles.push([0, 1, 2]);
        let s = serde_json::to_string(&topology_report(&m).unwrap()).unwrap();
        assert!(s.contains("\"genus\":null"), "{s}");
    }

    #[test]
    fn errors_name_the_problem() {
        let mut m = tetrahedron();
        m.vertices[1].z = f64::NAN;
        assert!(matches!(topology_report(&m), Err(MeshError::NonFiniteVertex { vertex: 1, .. })));
        let t = MeshTopology::new(&tetrahedron()).unwrap();
        assert_eq!(
            TopologyReport::from_topology(&t, &[Point3::ZERO]),
            Err(MeshError::VertexCountMismatch { expected: 4, found: 1 })
        );
    }

    #[test]
    fn welding_closes_a_seam() {
        // The tetrahedron with vertex 0 duplicated (as vertex 4) and used by one face.
        let mut m = tetrahedron();
        m.vertices.push(m.vertices[0]);
        m.triangles[3] = [4, 3, 2];
        let as_given = topology_report(&m).unwrap();
        assert_eq!((as_given.closed, as_given.boundary_loops, as_given.welded_duplicate_vertices), (false, 1, 0));
        let welded = topology_report_welded(&m, super::super::WeldRule::F32).unwrap();
        assert_eq!(
            welded,
            TopologyReport { vertices: 5, welded_duplicate_vertices: 1, ..topology_report(&tetrahedron()).unwrap() }
        );
    }

    #[test]
    fn empty_mesh_report() {
        let r = topology_report(&mesh(&[[0.0; 3]], &[])).unwrap();
        assert_eq!((r.faces, r.edges, r.components, r.unreferenced_vertices), (0, 0, 0, 1));
        assert_eq!(r.genus, Some(0.0));
        assert!(r.closed);
    }
}
