//! Discrete minimal surfaces spanning a mesh's boundary (ALGORITHMS.md §9.4 and §9.8, thesis
//! §9.8.4; Pinkall and Polthier 1993).
//!
//! With the boundary fixed, the λ = ∞ limit of the Tikhonov problem is the discrete harmonic map
//! `L_free X = 0` (`super::limit`); with cotangent weights that is one step towards the minimal
//! surface. The cotangent weights depend on the positions they are computed on, so the minimal
//! surface is the fixed point of "weights on the current mesh, then the harmonic map": each step
//! is one sparse solve, and the area does not increase (Pinkall–Polthier).
//!
//! Stopping. The iteration stops at the first of: no vertex moves by more than `tolerance` times
//! the bounding-box diagonal; a step lowers the area by at most `area_tolerance` of it; or
//! `max_iterations`. The area rule is there because the iteration has a known tangential
//! drift: once the shape has settled, the vertices keep sliding along the surface by ever
//! smaller steps (on CGAL's `mesh_with_border.off` still by 1.4·10⁻⁵ of the diagonal after 100
//! steps) while the area creeps down by a steady 1.8·10⁻⁸ of itself a step (ratio 0.9986 from
//! one step to the next). The default `area_tolerance` of 10⁻⁷ stops there after 4 steps (area
//! 367.66 → 364.16 in the first four, then only 1.7·10⁻⁶ of it more in the next 96 steps);
//! on the catenoid of the tests it stops after 6 steps instead of 9, the radii within 10⁻⁴ of
//! the fully converged ones.

use crate::laplacian::WeightKind;
use crate::progress::Progress;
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
    /// Stop when a step lowers the area by at most this fraction of it (module docs). Default
    /// 1e-7; 0 turns the rule off.
    pub area_tolerance: f64,
}

impl Default for MinimalSurfaceParams {
    fn default() -> Self {
        MinimalSurfaceParams { max_iterations: 100, tolerance: 1e-6, area_tolerance: 1e-7 }
    }
}

/// Why [`minimal_surface`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum MinimalSurfaceStop {
    /// No vertex moved by more than the tolerance.
    Moves,
    /// The area settled: the last step lowered it by at most the area tolerance.
    Area,
    /// The step limit was reached first.
    Iterations,
    /// The caller cancelled (through the progress handle).
    Cancelled,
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
    /// Why the iteration stopped.
    pub stop: MinimalSurfaceStop,
    /// Whether it stopped by one of the convergence rules (moves or area).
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

/// The discrete minimal surface spanning the boundary of `mesh` (module docs). `progress` sees
/// one unit per harmonic-map step (stage "minimal surface", `max_iterations` units) and may
/// cancel between steps (the positions so far are returned, [`MinimalSurfaceStop::Cancelled`]).
///
/// # Errors
/// [`SmoothError::NoBoundary`] for a mesh without boundary edges (nothing to span); the errors of
/// the cotangent Laplacian (invalid faces) and of the harmonic map.
pub fn minimal_surface(
    mesh: &TriMesh,
    params: &MinimalSurfaceParams,
    progress: &dyn Progress,
) -> Result<MinimalSurface, SmoothError> {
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
    let max_iterations = params.max_iterations.max(1);
    let mut stop = MinimalSurfaceStop::Iterations;
    progress.start("minimal surface", max_iterations as u64);
    while iterations < max_iterations {
        if progress.is_cancelled() {
            stop = MinimalSurfaceStop::Cancelled;
            break;
        }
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
        progress.advance(1);
        let (before, after) = (areas[areas.len() - 2], areas[areas.len() - 1]);
        if last_move <= params.tolerance {
            stop = MinimalSurfaceStop::Moves;
            break;
        }
        if before - after <= params.area_tolerance * after.abs() {
            stop = MinimalSurfaceStop::Area;
            break;
        }
    }
    progress.finish();
    let converged = matches!(stop, MinimalSurfaceStop::Moves | MinimalSurfaceStop::Area);
    Ok(MinimalSurface { positions, iterations, areas, last_move, stop, converged })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;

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
        let result = minimal_surface(&mesh, &MinimalSurfaceParams::default(), &NoProgress).unwrap();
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
        // The area rule stops first; without it the vertex rule stops later, at nearly the same
        // surface.
        assert_eq!(result.stop, MinimalSurfaceStop::Area);
        let params = MinimalSurfaceParams { area_tolerance: 0.0, ..Default::default() };
        let moves = minimal_surface(&mesh, &params, &NoProgress).unwrap();
        assert_eq!(moves.stop, MinimalSurfaceStop::Moves);
        assert!(moves.iterations > result.iterations, "{} vs {}", moves.iterations, result.iterations);
        let apart = result.positions.iter().zip(&moves.positions).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(apart < 1e-4, "the two stops {apart} apart");
        // A cancelled run returns the input untouched.
        let cancel = crate::progress::CancelFlag::default();
        cancel.cancel();
        let cancelled = minimal_surface(&mesh, &MinimalSurfaceParams::default(), &cancel).unwrap();
        assert_eq!(
            (cancelled.stop, cancelled.iterations, cancelled.converged),
            (MinimalSurfaceStop::Cancelled, 0, false)
        );
        assert_eq!(cancelled.positions, mesh.vertices);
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
        assert!(matches!(
            minimal_surface(&closed, &MinimalSurfaceParams::default(), &NoProgress),
            Err(SmoothError::NoBoundary)
        ));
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
        let result = minimal_surface(&mesh, &MinimalSurfaceParams::default(), &NoProgress).unwrap();
        let height = result.positions.iter().map(|p| p.z.abs()).fold(0.0, f64::max);
        assert!(height < 1e-9, "height {height}");
        assert!(result.areas.last().unwrap() < &result.areas[0]);
    }
}
