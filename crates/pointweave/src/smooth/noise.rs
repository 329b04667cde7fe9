//! The noise level of the data, estimated from the data (ALGORITHMS.md §9.5, "σ estimated").
//!
//! Our estimator (the spec suggests local PCA residuals; this is the same idea made exact for
//! any stencil): for every point with a Laplacian row, the residual `r_i = (L P)_i` is the
//! point's deviation from the weighted average of its neighbours. Along the directions normal
//! to the shape (the `c = s − d` smallest principal axes of the neighbours, see
//! `super::frames`; `d` is the dimension of the shape: 0 for a signal, 1 for a curve, 2 for a
//! surface), a smooth shape contributes only its curvature term (order `h²κ`), and i.i.d.
//! noise of standard deviation σ per coordinate contributes a normal variable of variance
//! `σ² Σ_j L_ij²`. So `z = n·r_i / (Σ_j L_ij²)^½` is `N(0, σ²)` up to the curvature term, and
//!
//! ```text
//! σ̂ = 1.4826 · median |z|
//! ```
//!
//! (the median absolute deviation, consistent for the normal law). The median makes it robust
//! to the few points on sharp features, outliers, and the tangential irregularity of the
//! sampling, which the normal projection removes. It overestimates σ where the spacing is
//! coarse against the curvature radius (`h²/(2R)` against σ).

use super::frames::neighbour_axes;
use super::SmoothError;
use crate::linalg::{median, CsrMatrix};

/// MAD to standard deviation for the normal law, `1 / Φ⁻¹(3/4)`.
const MAD_TO_SIGMA: f64 = 1.482_602_218_505_602;

/// The estimate and how it was obtained.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NoiseEstimate {
    /// σ̂, per coordinate, in data units.
    pub sigma: f64,
    /// Normal directions per point used (`c = s − d`).
    pub codimension: usize,
    /// Number of normalized residual components (or sampled points) the median was taken over.
    pub samples: usize,
    /// For surfaces ([`estimate_surface_noise`]): neighbours per point of the scale used.
    pub neighbours: Option<usize>,
}

/// Estimates σ from `data` (`s` columns) and the Laplacian `lap` for a shape of dimension
/// `shape_dim` (module docs).
///
/// # Errors
/// [`SmoothError::NoNoiseEstimate`] when no row has enough neighbours, or `shape_dim ≥ s`.
pub fn estimate_noise(lap: &CsrMatrix, data: &[Vec<f64>], shape_dim: usize) -> Result<NoiseEstimate, SmoothError> {
    let s = data.len();
    if s == 0 || s > 3 || shape_dim >= s {
        return Err(SmoothError::NoNoiseEstimate {
            why: "the shape dimension must be below the data dimension (at most 3)",
        });
    }
    let c = s - shape_dim;
    let axes = if shape_dim == 0 { Vec::new() } else { neighbour_axes(lap, data) };
    let mut z = Vec::new();
    for i in 0..lap.rows() {
        let (cols, vals) = lap.row(i);
        if cols.iter().all(|&j| j as usize == i) {
            continue;
        }
        let norm2: f64 = vals.iter().map(|v| v * v).sum();
        if norm2.is_nan() || norm2 <= 0.0 {
            continue;
        }
        let mut r = [0.0; 3];
        for (&j, &v) in cols.iter().zip(vals) {
            for (k, rk) in r.iter_mut().enumerate().take(s) {
                *rk += v * (data[k][j as usize] - data[k][i]);
            }
        }
        // Row sums of a Laplacian vanish; the residual above is taken relative to p_i so that
        // large offsets (UTM coordinates) do not cancel. Add back the row sum's share.
        let sum: f64 = vals.iter().sum();
        for (k, rk) in r.iter_mut().enumerate().take(s) {
            *rk += sum * data[k][i];
        }
        let scale = norm2.sqrt();
        if shape_dim == 0 {
            z.extend(r.iter().take(s).map(|v| (v / scale).abs()));
        } else if let Some(a) = &axes[i] {
            for axis in a.iter().take(c) {
                let dot: f64 = (0..s).map(|k| axis[k] * r[k]).sum();
                z.push((dot / scale).abs());
            }
        }
    }
    let samples = z.len();
    let m = median(&mut z).ok_or(SmoothError::NoNoiseEstimate { why: "no point has enough neighbours" })?;
    Ok(NoiseEstimate { sigma: MAD_TO_SIGMA * m, codimension: c, samples, neighbours: None })
}

/// Parameters of the local height quadric `w = a + bu + cv + du² + euv + fv²`.
const QUADRIC_PARAMETERS: f64 = 6.0;

/// The residual variance (per degree of freedom) of the least-squares height quadric over the
/// points' principal plane, and the middle covariance eigenvalue `λ₁` (the neighbourhood's
/// extent); `None` for a degenerate neighbourhood.
fn quadric_residual(points: &[crate::types::Point3]) -> Option<[f64; 2]> {
    let m = points.len() as f64;
    if m <= QUADRIC_PARAMETERS {
        return None;
    }
    let centre = points.iter().fold(crate::types::Point3::ZERO, |a, &p| a + p) / m;
    let cov = super::frames::scatter(points.iter().map(|p| p.to_array())).map(|row| row.map(|v| v / m));
    let e = crate::linalg::symmetric_eigen3(cov);
    let (normal, e1, e2) = (e.vectors[0], e.vectors[1], e.vectors[2]);
    let scale = e.values[2].max(f64::MIN_POSITIVE).sqrt();
    if !(scale.is_finite() && e.values[1] > 0.0) {
        return None;
    }
    // Normal equations of the 6-parameter fit in scaled coordinates.
    let mut ata = [[0.0; 6]; 6];
    let mut atb = [0.0; 6];
    let row = |p: &crate::types::Point3| {
        let d = *p - centre;
        let (u, v) = (d.dot(e1) / scale, d.dot(e2) / scale);
        ([1.0, u, v, u * u, u * v, v * v], d.dot(normal))
    };
    for p in points {
        let (r, w) = row(p);
        for a in 0..6 {
            atb[a] += r[a] * w;
            for b in 0..6 {
                ata[a][b] += r[a] * r[b];
            }
        }
    }
    let coef = solve6(ata, atb)?;
    let rss: f64 = points
        .iter()
        .map(|p| {
            let (r, w) = row(p);
            let fit: f64 = r.iter().zip(&coef).map(|(a, b)| a * b).sum();
            (w - fit).powi(2)
        })
        .sum();
    Some([rss / (m - QUADRIC_PARAMETERS), e.values[1]])
}

/// Solves the 6×6 system by Gaussian elimination with partial pivoting; `None` if singular.
#[allow(clippy::needless_range_loop)] // matrix index loops read best as indices
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    for c in 0..6 {
        let p = (c..6).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() <= 1e-12 * a.iter().map(|r| r[c].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE) {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..6 {
            let f = a[r][c] / a[c][c];
            for k in c..6 {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; 6];
    for c in (0..6).rev() {
        let s: f64 = (c + 1..6).map(|k| a[c][k] * x[k]).sum();
        x[c] = (b[c] - s) / a[c][c];
    }
    Some(x)
}

/// Neighbourhood sizes [`estimate_surface_noise`] tries, in order.
pub const SURFACE_SCALES: [usize; 8] = [12, 24, 48, 96, 192, 384, 768, 1536];

/// Median `λ₀/λ₁` below which a neighbourhood counts as flat against its noise.
pub const FLAT_RATIO: f64 = 0.15;

/// Points sampled by [`estimate_surface_noise`] (evenly through the input order).
pub const SURFACE_SAMPLES: usize = 2048;

/// The noise level of points sampling a surface, and the scale it was read at.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SurfaceNoise {
    /// σ̂ per coordinate.
    pub sigma: f64,
    /// Neighbours per point of the scale used.
    pub neighbours: usize,
    /// The median `λ₀/λ₁` at that scale (≤ [`FLAT_RATIO`] unless no scale was flat).
    pub flatness: f64,
    /// Points sampled.
    pub samples: usize,
}

/// σ of points sampling a surface, read from local height-quadric fits at the smallest scale
/// where the neighbourhoods are flat against the noise (our estimator; it replaces the residual
/// one of [`estimate_noise`] for surfaces, whose 10-point stencils cannot see noise larger than
/// the spacing: on a sphere with σ = 2 spacings it read σ/5).
///
/// At `k` neighbours, each sampled point's neighbourhood (the point included) gets its principal
/// frame and the least-squares quadric `w = a + bu + cv + du² + euv + fv²` of its height `w`
/// over the principal plane; the residual variance per degree of freedom (`m − 6` for `m`
/// points) is σ² where the frame is right, and the quadric takes the curvature out (a plane fit
/// read the curvature of a double torus's thin handles as noise, six times too much). While the
/// residual is not small against the neighbourhood's extent `λ₁`, the fit follows the noise and
/// underestimates it; so `k` doubles from 12 (up to 1536) until the median residual/`λ₁` over the
/// sampled points is at most [`FLAT_RATIO`]. Then `σ̂²` is the median residual divided by the
/// Wilson–Hilferty median-to-mean fraction `(1 − 2/(9ν))³`, `ν = m − 6`. [`SURFACE_SAMPLES`]
/// points spread through the input order are sampled, so the cost does not grow with the cloud.
///
/// # Errors
/// [`SmoothError::NoNoiseEstimate`] for fewer than 13 points.
pub fn estimate_surface_noise(index: &dyn crate::spatial::SpatialIndex) -> Result<SurfaceNoise, SmoothError> {
    use rayon::prelude::*;
    let points = index.points();
    let n = points.len();
    if n < SURFACE_SCALES[0] + 1 {
        return Err(SmoothError::NoNoiseEstimate { why: "a surface needs at least 13 points" });
    }
    let samples = n.min(SURFACE_SAMPLES);
    let sample: Vec<usize> = (0..samples).map(|s| s * n / samples).collect();
    let mut last = None;
    for &k in SURFACE_SCALES.iter().filter(|&&k| k < n) {
        let fits: Vec<Option<[f64; 2]>> = sample
            .par_iter()
            .map_init(Vec::new, |out, &i| {
                index.knn(points[i], k, f64::INFINITY, Some(i as u32), out);
                let mut local: Vec<crate::types::Point3> = out.iter().map(|nb| points[nb.index as usize]).collect();
                local.push(points[i]);
                quadric_residual(&local)
            })
            .collect();
        let fits: Vec<[f64; 2]> = fits.into_iter().flatten().collect();
        if fits.is_empty() {
            return Err(SmoothError::NoNoiseEstimate {
                why: "no neighbourhood spans a plane (collinear points are a curve: smooth them as an OBJ polyline, or give --sigma)",
            });
        }
        let mut ratio: Vec<f64> = fits.iter().map(|f| if f[1] > 0.0 { f[0] / f[1] } else { 0.0 }).collect();
        let mut low: Vec<f64> = fits.iter().map(|f| f[0]).collect();
        let flatness = median(&mut ratio).unwrap_or(0.0);
        let nu = (k + 1) as f64 - QUADRIC_PARAMETERS;
        let residual = median(&mut low).unwrap_or(0.0);
        let sigma = (residual / (1.0 - 2.0 / (9.0 * nu)).powi(3)).sqrt();
        let estimate = SurfaceNoise { sigma, neighbours: k, flatness, samples };
        if flatness <= FLAT_RATIO {
            return Ok(estimate);
        }
        last = Some(estimate);
    }
    last.ok_or(SmoothError::NoNoiseEstimate { why: "too few points for any neighbourhood scale" })
}
