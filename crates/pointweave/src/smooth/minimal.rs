//! Discrete minimal surfaces spanning a mesh's boundary (ALGORITHMS.md §9.4 and §9.8, thesis
//! §9.8.4; Pinkall and Polthier 1993).
//!
//! With the boundary fixed, the λ = ∞ limit of the Tikhonov problem is the discrete harmonic map
//! `L_free X = 0` (`super::limit`); with cotangent weights that is one step towards the minimal
//! surface. The cotangent weights depend on the positions they are computed on, so the minimal
//! surface is the fixed point of "weights on the current mesh, then the harmonic map": each step
//! is one sparse solve, and the area does not increase (Pinkall–Polthier). We iterate until no
//! vertex moves by more than `tolerance` times the bounding-box diagonal, or `max_iterations`.

use crate::laplacian::WeightKind;
use crate::types::{Point3, TriMesh};

use super::kinds::{columns, mesh_laplacian, points_of};
use super::tikhonov::{FixedPoints, TikhonovOptions, TikhonovSolver};
use super::SmoothError;

/// Parameters of [`minimal_surface`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinimalSurfaceParams {
    /// Harmonic-map steps at most. Default 100.
    pub max_iterations: usize,
    /// Stop when the largest vertex move of a step is at most this fraction of the bounding-box
    /// diagonal. Default 1e-6 (the vertices keep sliding slowly along the surface after its shape has
    /// settled, a known trait of the iteration).
    pub tolerance: f64,
}

impl Default for MinimalSurfaceParams {
    fn default() -> Self {
        MinimalSurfaceParams { max_iterations: 100, tolerance: 1e-6 }
    }
}

/// The result of [`minimal_surface`].
#[derive(Clone, Debug, PartialEq)]
pub struct MinimalSurface {
    /// The vertex positions (the boundary unchanged; faces are the input's).
    pub positions: Vec<Point3>,
    /// Steps done.
    pub iterations: usize,
    /// The area before the first step and after each step.
    pub areas: Vec<f64>,
    /// The largest vertex move of the last step, as a fraction of the bounding-box diagonal.
    pub last_move: f64,
    /// Whether the last move is within the tolerance.
    pub converged: bool,
}

/// The area of `mesh` with `positions` as its vertices.
pub fn area(mesh: &TriMesh, positions: &[Point3]) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

/// The discrete minimal surface spanning the boundary of `mesh` (module docs).
///
/// # Errors
/// [`SmoothError::NoBoundary`] for a mesh without boundary edges (nothing to span); the errors of
/// the cotangent Laplacian (invalid faces) and of the harmonic map.
pub fn minimal_surface(mesh: &TriMesh, params: &MinimalSurfaceParams) -> Result<MinimalSurface, SmoothError> {
    let mut positions = mesh.vertices.clone();
    let diagonal = {
        let (lo, hi) =
            positions.iter().fold((Point3::splat(f64::INFINITY), Point3::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        (hi - lo).length()
    };
    let mut areas = vec![area(mesh, &positions)];
    let mut last_move = f64::INFINITY;
    let mut iterations = 0;
    while iterations < params.max_iterations.max(1) {
        let current = TriMesh { vertices: positions.clone(), triangles: mesh.triangles.clone() };
        let graph = mesh_laplacian(&current, WeightKind::Cotangent, true)?;
        if graph.fixed.is_empty() {
            return Err(SmoothError::NoBoundary);
        }
        let options =
            TikhonovOptions { fixed: FixedPoints { indices: graph.fixed.clone(), values: None }, ..Default::default() };
        let mut solver = TikhonovSolver::new(&graph.laplacian, &columns(&positions), &options)?;
        let next = points_of(&solver.solve(f64::INFINITY)?.x);
        last_move = positions.iter().zip(&next).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max)
            / diagonal.max(f64::MIN_POSITIVE);
        positions = next;
        iterations += 1;
        areas.push(area(mesh, &positions));
        if last_move <= params.tolerance {
            break;
        }
    }
    Ok(MinimalSurface { positions, iterations, areas, last_move, converged: last_move <= params.tolerance })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cylinder of radius `r` and height `2h` around the z axis, `m` around and `k` rows.
    fn cylinder(r: f64, h: f64, m: usize, k: usize) -> TriMesh {
        let mut vertices = Vec::new();
        for row in 0..=k {
            let z = -h + 2.0 * h * row as f64 / k as f64;
            for j in 0..m {
                let t = 2.0 * std::f64::consts::PI * j as f64 / m as f64;
                vertices.push(Point3::new(r * t.cos(), r * t.sin(), z));
            }
        }
        let id = |row: usize, j: usize| (row * m + j % m) as u32;
        let mut triangles = Vec::new();
        for row in 0..k {
            for j in 0..m {
                triangles.push([id(row, j), id(row, j + 1), id(row + 1, j + 1)]);
                triangles.push([id(row, j), id(row + 1, j + 1), id(row + 1, j)]);
            }
        }
        TriMesh { vertices, triangles }
    }

    #[test]
    fn a_cylinder_between_two_rings_relaxes_to_the_catenoid() {
        // The catenoid r(z) = cosh z through the rings of radius cosh 0.5 at z = ±0.5.
        let h: f64 = 0.5;
        let mesh = cylinder(h.cosh(), h, 64, 16);
        let result = minimal_surface(&mesh, &MinimalSurfaceParams::default()).unwrap();
        assert!(result.converged, "last move {}", result.last_move);
        assert!(result.areas.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "areas {:?}", result.areas);
        for (p, q) in result.positions.iter().zip(&mesh.vertices) {
            let r = (p.x * p.x + p.y * p.y).sqrt();
            assert!((r - p.z.cosh()).abs() < 0.01, "z {}: radius {r}, catenoid {}", p.z, p.z.cosh());
            if q.z.abs() == h {
                assert_eq!(p, q, "the boundary stays");
            }
        }
        // Exact catenoid area between the rings: π (2h + sinh 2h).
        let exact = std::f64::consts::PI * (2.0 * h + (2.0 * h).sinh());
        let last = *result.areas.last().unwrap();
        assert!((last / exact - 1.0).abs() < 0.01, "area {last} vs {exact}");
    }

    #[test]
    fn a_bumpy_disc_with_a_planar_boundary_becomes_flat_and_a_closed_mesh_is_refused() {
        let mut mesh = cylinder(1.0, 0.5, 24, 6);
        // Close the top into a cap to test the refusal first: a sphere-like closed mesh.
        let closed = crate::types::TriMesh {
            vertices: vec![
                Point3::new(1.0, 0.0, 0.0),
                Point3::new(0.0, 1.0, 0.0),
                Point3::new(0.0, 0.0, 1.0),
                Point3::new(-1.0, -1.0, -1.0),
            ],
            triangles: vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]],
        };
        assert!(matches!(minimal_surface(&closed, &MinimalSurfaceParams::default()), Err(SmoothError::NoBoundary)));
        // A disc: squash the cylinder's rows into concentric rings in the plane, then lift the
        // interior in a bump.
        let rows = 7;
        for (i, v) in mesh.vertices.iter_mut().enumerate() {
            let row = i / 24;
            let radius = 0.2 + 0.8 * (rows - 1 - row) as f64 / (rows - 1) as f64;
            let t = v.y.atan2(v.x);
            let z = if row == 0 { 0.0 } else { 0.3 * (1.0 - radius * radius) };
            *v = Point3::new(radius * t.cos(), radius * t.sin(), z);
        }
        // The innermost ring is a second boundary: hold it in the plane too.
        for v in mesh.vertices.iter_mut().skip((rows - 1) * 24) {
            v.z = 0.0;
        }
        let result = minimal_surface(&mesh, &MinimalSurfaceParams::default()).unwrap();
        let height = result.positions.iter().map(|p| p.z.abs()).fold(0.0, f64::max);
        assert!(height < 1e-9, "height {height}");
        assert!(result.areas.last().unwrap() < &result.areas[0]);
    }
}
