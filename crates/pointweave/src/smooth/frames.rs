//! Local principal directions of the data around every point, from the point's stencil (its
//! Laplacian row's neighbours, the point itself excluded): the covariance of the neighbours in
//! the `s` data dimensions and its eigenvectors in ascending order of variance.
//!
//! The noise estimate reads the residual along the smallest directions (the normal of a
//! surface, the normal plane of a curve) and L(f) compares the normals (surfaces) or the
//! tangents (curves) of neighbours. Leaving the point out matters: with a point and two
//! neighbours on a curve, a fit through all three would contain the point's own deviation.

use crate::linalg::{symmetric_eigen3, CsrMatrix};

/// Eigenvectors (ascending variance) of a point's neighbour covariance; only the first `s`
/// components of the first `s` axes are used.
pub(super) type Axes = [[f64; 3]; 3];

/// The principal axes of every row's neighbours, or `None` for rows with fewer than two
/// neighbours (no direction defined). `data` has `s ∈ {1, 2, 3}` columns.
pub(super) fn neighbour_axes(lap: &CsrMatrix, data: &[Vec<f64>]) -> Vec<Option<Axes>> {
    use rayon::prelude::*;
    (0..lap.rows()).into_par_iter().with_min_len(1024).map(|i| axes_of(lap, data, i)).collect()
}

/// [`neighbour_axes`] of row `i` alone.
pub(super) fn axes_of(lap: &CsrMatrix, data: &[Vec<f64>], i: usize) -> Option<Axes> {
    let s = data.len();
    let neighbours = lap.row(i).0.iter().map(|&j| j as usize).filter(|&j| j != i);
    // Two neighbours at least.
    neighbours.clone().nth(1)?;
    let cov = scatter(neighbours.map(|j| {
        let mut q = [0.0; 3];
        for (c, v) in q.iter_mut().enumerate().take(s) {
            *v = data[c][j];
        }
        q
    }));
    Some(match s {
        1 => [[1.0, 0.0, 0.0], [0.0; 3], [0.0; 3]],
        2 => {
            let (a, b, c) = (cov[0][0], cov[0][1], cov[1][1]);
            let theta = 0.5 * (2.0 * b).atan2(a - c);
            let (sin, cos) = theta.sin_cos();
            [[-sin, cos, 0.0], [cos, sin, 0.0], [0.0; 3]]
        }
        _ => {
            let e = symmetric_eigen3(cov);
            let v = |m: usize| [e.vectors[m].x, e.vectors[m].y, e.vectors[m].z];
            [v(0), v(1), v(2)]
        }
    })
}

/// The scatter matrix `Σ (q − q̄)(q − q̄)ᵀ` of points (about their mean): the covariance times the
/// count. Zero for no points.
pub(super) fn scatter(points: impl Iterator<Item = [f64; 3]> + Clone) -> [[f64; 3]; 3] {
    let (mut mean, mut m) = ([0.0; 3], 0usize);
    for q in points.clone() {
        (0..3).for_each(|a| mean[a] += q[a]);
        m += 1;
    }
    let mut cov = [[0.0; 3]; 3];
    if m == 0 {
        return cov;
    }
    mean.iter_mut().for_each(|v| *v /= m as f64);
    for q in points {
        let d = [q[0] - mean[0], q[1] - mean[1], q[2] - mean[2]];
        for a in 0..3 {
            for b in 0..3 {
                cov[a][b] += d[a] * d[b];
            }
        }
    }
    cov
}
