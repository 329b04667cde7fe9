//! The whole parameterization of a disc mesh, as `pointweave param` and the Python `parameterize`
//! run it: checks (triangles, valid indices and coordinates, exactly one boundary loop, no
//! unreferenced vertex), consistent orientation (faces stored with mixed orientations are
//! reoriented for the map, the majority orientation kept), the border map of the loop, the
//! convex combination map of the 1-rings, and the quality of the result (flipped triangles
//! against that orientation, angle and area distortion against the 3D mesh).

use crate::laplacian::{LaplacianError, Stencils};
use crate::mesh::{boundary_loops, orient_consistently, MeshError};
use crate::types::{Point3, TriMesh};

use super::{
    border_positions, convex_combination_map, flipped_triangles, BorderError, BorderShape, ConvexMap, ConvexMapParams,
    ParamError, Spacing,
};

/// Options of [`map_disc_mesh`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscMapParams {
    /// The parameter domain's shape. Default circle.
    pub border: BorderShape,
    /// The spacing of the boundary vertices along the border. Default chord length.
    pub spacing: Spacing,
    /// Weights and solver of the interior map.
    pub map: ConvexMapParams,
}

impl Default for DiscMapParams {
    fn default() -> Self {
        DiscMapParams { border: BorderShape::Circle, spacing: Spacing::ChordLength, map: ConvexMapParams::default() }
    }
}

/// Why a disc mesh could not be parameterized.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DiscMapError {
    /// The input has no triangles.
    #[error("no triangles: param needs a disc mesh (one boundary loop)")]
    NoTriangles,
    /// Bad indices or coordinates, or a topology the map cannot orient.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// Not exactly one boundary loop.
    #[error(
        "found {loops} boundary loops; param maps disc meshes, which have exactly one{}",
        if *loops == 0 { " (this mesh is closed: cut it open first)" } else { "" }
    )]
    LoopCount {
        /// The loops found.
        loops: usize,
    },
    /// A vertex in no triangle.
    #[error("vertex {vertex} is in no triangle, so it has no place in the map (remove unreferenced vertices first)")]
    Unreferenced {
        /// The first such vertex.
        vertex: usize,
    },
    /// The 1-rings could not be built.
    #[error(transparent)]
    Rings(#[from] LaplacianError),
    /// The border map failed.
    #[error(transparent)]
    Border(#[from] BorderError),
    /// The interior map failed.
    #[error(transparent)]
    Map(#[from] ParamError),
}

/// Angle and area distortion of a map, per triangle against the 3D mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Distortion {
    /// Mean over all triangle corners of the angle difference, degrees.
    pub mean_angle_error_degrees: f64,
    /// The largest angle difference, degrees.
    pub max_angle_error_degrees: f64,
    /// Mean of `|log2 r|` with `r` the triangle's share of the parameter area over its share of
    /// the 3D area.
    pub mean_log2_area_ratio: f64,
    /// The largest `|log2 r|`.
    pub max_log2_area_ratio: f64,
}

/// What [`map_disc_mesh`] produced.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscMap {
    /// The convex combination map (parameter positions `uv` of every vertex, the solve).
    pub map: ConvexMap,
    /// The boundary loop (vertex indices, in the orientation of the oriented faces).
    pub boundary: Vec<u32>,
    /// Faces reversed to orient the mesh consistently (the map uses the oriented copy).
    pub reoriented_faces: usize,
    /// Triangles whose image is reversed or degenerate.
    pub flipped_triangles: usize,
    /// Angle and area distortion.
    pub distortion: Distortion,
}

/// Parameterizes the disc mesh `mesh` (module docs).
///
/// # Errors
/// [`DiscMapError`]: no triangles, bad indices or coordinates, not one boundary loop, an
/// unreferenced vertex, and the errors of the border and interior maps.
pub fn map_disc_mesh(mesh: &TriMesh, params: &DiscMapParams) -> Result<DiscMap, DiscMapError> {
    if mesh.triangles.is_empty() {
        return Err(DiscMapError::NoTriangles);
    }
    crate::mesh::validate(mesh)?;
    let oriented = orient_consistently(mesh)?;
    let mesh = &oriented.mesh;
    let loops = boundary_loops(mesh)?;
    if loops.len() != 1 {
        return Err(DiscMapError::LoopCount { loops: loops.len() });
    }
    let boundary = loops[0].indices.clone();
    let mut referenced = vec![false; mesh.vertices.len()];
    mesh.triangles.iter().flatten().for_each(|&i| referenced[i as usize] = true);
    if let Some(vertex) = referenced.iter().position(|&r| !r) {
        return Err(DiscMapError::Unreferenced { vertex });
    }
    let rings = Stencils::mesh_one_rings(mesh)?;
    let positions = border_positions(&mesh.vertices, &boundary, params.border, params.spacing)?;
    let map = convex_combination_map(&mesh.vertices, &rings, &boundary, &positions, &params.map)?;
    let (flipped_triangles, _) = flipped_triangles(&map.uv, &mesh.triangles);
    let distortion = distortion(mesh, &map.uv);
    Ok(DiscMap { map, boundary, reoriented_faces: oriented.flipped_faces, flipped_triangles, distortion })
}

/// The distortion of the map `uv` of `mesh`.
pub fn distortion(mesh: &TriMesh, uv: &[[f64; 2]]) -> Distortion {
    let lift = |q: [f64; 2]| Point3::new(q[0], q[1], 0.0);
    let angles = |p: [Point3; 3]| -> [f64; 3] {
        let at = |a: Point3, b: Point3, c: Point3| (b - a).angle_between(c - a);
        [at(p[0], p[1], p[2]), at(p[1], p[2], p[0]), at(p[2], p[0], p[1])]
    };
    let area = |p: [Point3; 3]| 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
    let (mut a3, mut a2) = (Vec::new(), Vec::new());
    let (mut sum_angle, mut max_angle) = (0.0f64, 0.0f64);
    for t in &mesh.triangles {
        let p = t.map(|i| mesh.vertices[i as usize]);
        let q = t.map(|i| lift(uv[i as usize]));
        for (x, y) in angles(p).iter().zip(angles(q)) {
            let e = (x - y).abs().to_degrees();
            sum_angle += e;
            max_angle = max_angle.max(e);
        }
        a3.push(area(p));
        a2.push(area(q));
    }
    let (t3, t2): (f64, f64) = (a3.iter().sum(), a2.iter().sum());
    let logs: Vec<f64> = a3.iter().zip(&a2).map(|(x, y)| ((y / t2) / (x / t3)).log2().abs()).collect();
    let faces = mesh.triangles.len().max(1) as f64;
    Distortion {
        mean_angle_error_degrees: sum_angle / (3.0 * faces),
        max_angle_error_degrees: max_angle,
        mean_log2_area_ratio: logs.iter().sum::<f64>() / faces,
        max_log2_area_ratio: logs.iter().copied().fold(0.0, f64::max),
    }
}
