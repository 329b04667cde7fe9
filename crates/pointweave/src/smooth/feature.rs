//! The feature-preserving Laplacian L(f) (ALGORITHMS.md §9.2; our construction, the thesis's
//! exact form is unknown): the weights of an isotropic Laplacian damped across features,
//!
//! ```text
//! w^f_ij = w_ij · exp(−(θ_ij/θ_σ)²),   0 when θ_ij > θ_max,   then renormalized,
//! ```
//!
//! divided by the undamped weight total `Σ_j w_ij` (so the row is
//! `Σ_j w^f_ij (x_i − x_j) / Σ_j w_ij`: it still sums to zero, and where every neighbour is damped
//! the whole row is weak). Dividing by the damped total instead, a plain renormalization, would
//! restore a corner whose neighbours are all damped (but not quite cut) to full strength, and
//! with noise the cut-off is a coin toss near θ_max: a noisy square then loses some corners.
//! Here `θ_ij = arccos |d_i · d_j|` is the angle between the unoriented directions of the two
//! points: the normals of a surface, the tangents of a curve, both from the principal axes of
//! the points' neighbours (`super::frames`). A point left with no neighbour (a corner: every
//! neighbour across a feature) gets an all-zero row and is not smoothed at all, which is what
//! keeps the corners of a noisy square in place (Fig. 9.4). Defaults θ_σ = 15°, θ_max = 35°.

use super::frames::neighbour_axes;
use super::SmoothError;
use crate::linalg::CsrMatrix;

/// Parameters of [`feature_laplacian`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FeatureParams {
    /// Damping scale θ_σ in degrees (default 15).
    pub theta_sigma_degrees: f64,
    /// Cut-off θ_max in degrees (default 35): neighbours whose direction differs by more are
    /// dropped.
    pub theta_max_degrees: f64,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams { theta_sigma_degrees: 15.0, theta_max_degrees: 35.0 }
    }
}

/// What [`feature_laplacian`] built.
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureLaplacian {
    /// L(f): off-diagonal `−w^f_ij / Σ_j w_ij`, diagonal the negated sum of the row's
    /// off-diagonal entries (at most 1).
    pub matrix: CsrMatrix,
    /// Rows left without any neighbour (corners; not smoothed).
    pub corners: usize,
    /// Neighbour weights cut by θ_max, over all rows.
    pub cut: usize,
}

/// L(f) from the isotropic Laplacian `lap` (positive off-diagonal weights `−L_ij`) and the
/// data it smooths, for a shape of dimension `shape_dim` (1: curve, tangents; 2: surface,
/// normals).
///
/// # Errors
/// [`SmoothError::FeatureDimension`] for a shape dimension other than 1 or 2, or one not below
/// the data dimension.
pub fn feature_laplacian(
    lap: &CsrMatrix,
    data: &[Vec<f64>],
    shape_dim: usize,
    params: &FeatureParams,
) -> Result<FeatureLaplacian, SmoothError> {
    let s = data.len();
    if !(shape_dim == 1 || shape_dim == 2) || shape_dim >= s || s > 3 {
        return Err(SmoothError::FeatureDimension { shape_dim, data_dim: s });
    }
    let axes = neighbour_axes(lap, data);
    // The direction compared: the smallest axis (normal) of a surface, the largest (tangent) of
    // a curve.
    let pick = if shape_dim == 2 { 0 } else { s - 1 };
    let direction = |i: usize| axes[i].map(|a| a[pick]);
    let sigma = params.theta_sigma_degrees.to_radians().max(1e-12);
    let theta_max = params.theta_max_degrees.to_radians();
    let n = lap.rows();
    let mut cut = 0;
    let mut corners = 0;
    let rows: Vec<Vec<(u32, f64)>> = (0..n)
        .map(|i| {
            let (cols, vals) = lap.row(i);
            let mut row: Vec<(u32, f64)> = Vec::with_capacity(cols.len());
            let di = direction(i);
            let original: f64 = cols.iter().zip(vals).filter(|&(&j, _)| j as usize != i).map(|(_, &v)| -v).sum();
            for (&j, &v) in cols.iter().zip(vals) {
                if j as usize == i || v == 0.0 {
                    continue;
                }
                let w = -v;
                let damp = match (di, direction(j as usize)) {
                    (Some(a), Some(b)) => {
                        let dot: f64 = (0..s).map(|k| a[k] * b[k]).sum::<f64>().abs().min(1.0);
                        let theta = dot.acos();
                        if theta > theta_max {
                            cut += 1;
                            0.0
                        } else {
                            (-(theta / sigma).powi(2)).exp()
                        }
                    }
                    // Without a direction at either end, the weight stays.
                    _ => 1.0,
                };
                if damp > 0.0 {
                    row.push((j, w * damp));
                }
            }
            let damped: f64 = row.iter().map(|&(_, w)| w).sum();
            if row.is_empty() || !(damped > 0.0 && original > 0.0) {
                if !cols.is_empty() {
                    corners += 1;
                }
                return Vec::new();
            }
            let mut out: Vec<(u32, f64)> = row.into_iter().map(|(j, w)| (j, -w / original)).collect();
            out.push((i as u32, damped / original));
            out
        })
        .collect();
    let matrix = CsrMatrix::from_rows(n, rows).expect("columns are in range");
    Ok(FeatureLaplacian { matrix, corners, cut })
}
