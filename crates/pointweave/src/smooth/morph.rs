//! The parameterization transformation (ALGORITHMS.md §9.8.5; our reading of thesis Fig. 9.15):
//! a disc mesh morphed continuously into its convex combination map by smoothing.
//!
//! The boundary loop is fixed at its convex border positions (`z = 0`; the circle of chapter 3
//! by chord length, or the square), the 3D vertex positions are the data, and the Laplacian is
//! the mesh's with the map's weights. Then λ = 0 is the shape itself, λ = ∞ is exactly the
//! convex combination map (`L_FF x_F = −L_FC x_C`, the same system `param` solves), and the λ
//! in between morph from one to the other: the parameterization is the limit of smoothing. All
//! λ share one prepared problem, so a sequence of frames costs one numeric factorization each.

use super::kinds::{columns, points_of};
use super::tikhonov::{FixedPoints, TikhonovOptions, TikhonovSolver};
use super::SmoothError;
use crate::laplacian::{laplacian, Normalization, Stencils, WeightKind};
use crate::mesh::boundary_loops;
use crate::param::{border_positions, BorderShape, Spacing};
use crate::types::{Point3, TriMesh};

/// A prepared morph of a disc mesh into its parameterization.
#[derive(Debug)]
pub struct ParameterizationMorph {
    solver: TikhonovSolver,
    /// The boundary loop (vertex indices), fixed on the border.
    pub boundary: Vec<u32>,
}

impl ParameterizationMorph {
    /// Prepares the morph of `mesh` (a disc: exactly one boundary loop) with `kind` weights onto
    /// the `border` shape.
    ///
    /// # Errors
    /// [`SmoothError::Input`] for a mesh with other than one boundary loop or whose border
    /// cannot be laid out; [`SmoothError::Laplacian`] for weights that cannot be built.
    pub fn new(mesh: &TriMesh, kind: WeightKind, border: BorderShape) -> Result<Self, SmoothError> {
        let loops = boundary_loops(mesh).map_err(|e| SmoothError::Input(e.to_string()))?;
        let [boundary] = loops.as_slice() else {
            return Err(SmoothError::Input(format!(
                "the parameterization morph needs a disc (one boundary loop), but the mesh has {}",
                loops.len()
            )));
        };
        let boundary = boundary.indices.clone();
        let uv = border_positions(&mesh.vertices, &boundary, border, Spacing::ChordLength)
            .map_err(|e| SmoothError::Input(e.to_string()))?;
        let stencils = Stencils::mesh_one_rings(mesh).map_err(SmoothError::Laplacian)?;
        let l =
            laplacian(&mesh.vertices, &stencils, kind, Normalization::RowNormalized).map_err(SmoothError::Laplacian)?;
        let values = vec![uv.iter().map(|p| p[0]).collect(), uv.iter().map(|p| p[1]).collect(), vec![0.0; uv.len()]];
        let options = TikhonovOptions {
            fixed: FixedPoints { indices: boundary.clone(), values: Some(values) },
            ..Default::default()
        };
        let solver = TikhonovSolver::new(&l.matrix, &columns(&mesh.vertices), &options)?;
        Ok(ParameterizationMorph { solver, boundary })
    }

    /// The vertex positions at `lambda` (0: the shape with its boundary on the border; ∞: the
    /// convex combination map, `z = 0`).
    ///
    /// # Errors
    /// The errors of [`TikhonovSolver::solve`].
    pub fn at(&mut self, lambda: f64) -> Result<Vec<Point3>, SmoothError> {
        Ok(points_of(&self.solver.solve(lambda)?.x))
    }
}
