//! The exact λ → ∞ limit of the Tikhonov problem (ALGORITHMS.md §9.4): the `Ω`-weighted
//! projection of the data onto the null space of the (free rows of the) Laplacian,
//!
//! ```text
//! X∞ = argmin Σ_{i free} ω_i² ‖x_i − p_i‖²   subject to   (L X)_i = 0 for every free i, x_C fixed.
//! ```
//!
//! The free points fall into connected components of the stencil graph (taken undirected). In a
//! component, call *anchors* its points whose row is empty (no smoothing term: the ends of an open
//! polyline or of a path graph, the corners that L(f) leaves alone) and the fixed points its
//! rows reach. Then:
//!
//! * **No anchor** ("floating": a closed curve, a mesh or cloud without fixed points): rows that
//!   sum to zero have the constants as their null space, so the limit is the weighted centroid
//!   of the component. Rows that do not sum to zero have no such limit here: an error.
//! * **Anchors**: the other points ("interior" `I`) satisfy `L_II x_I = −L_IE y − L_IK x_K`,
//!   where `y` are the values of the empty-row anchors `E` (unknown) and `x_K` the fixed values.
//!   With one LU factor of `L_II`, `x_I = h₀ + H y` (one solve for `h₀` per column, one for each
//!   column of `H`), and `y` solves the small dense least-squares problem
//!   `(Ω_E² + HᵀΩ_I²H) y = Ω_E² p_E + HᵀΩ_I²(p_I − h₀)`. Without empty-row anchors this is the
//!   discrete harmonic map with the fixed boundary (the minimal surface for cotangent weights);
//!   for a path graph with both end rows dropped it is the least-squares straight line.
//!
//! The dense part costs `|E|²·|I|`; more than [`MAX_UNSMOOTHED`] empty-row anchors is refused
//! (a finite λ is the answer there).

// Point and column indices address several parallel arrays at once here.
#![allow(clippy::needless_range_loop)]

use crate::graph::UnionFind;
use crate::linalg::{solve_sparse, CsrMatrix, SolverParams};

use super::tikhonov::TikhonovSolver;
use super::SmoothError;

/// Largest number of unsmoothed (empty-row) free points the exact limit handles.
pub const MAX_UNSMOOTHED: usize = 512;

/// Relative row-sum defect below which a row counts as summing to zero.
const ZERO_SUM: f64 = 1e-9;

/// The limit's values, `s` columns of `n` (module docs).
pub(super) fn limit(s: &TikhonovSolver) -> Result<Vec<Vec<f64>>, SmoothError> {
    let m = s.free.len();
    let dims = s.dims();
    let lap = &s.lap_ff;
    let mut components = UnionFind::new(m);
    for f in 0..m {
        for &g in lap.row(f).0 {
            components.union(f as u32, g);
        }
    }
    let label = components.labels();
    let count = label.iter().map(|&l| l as usize + 1).max().unwrap_or(0);
    let touches_fixed = &s.touches_fixed;
    let empty: Vec<bool> = (0..m).map(|f| lap.row(f).0.is_empty() && !touches_fixed[f]).collect();
    let mut anchored = vec![false; count];
    for f in 0..m {
        if empty[f] || touches_fixed[f] {
            anchored[label[f] as usize] = true;
        }
    }
    let mut free_values: Vec<Vec<f64>> = (0..dims).map(|_| vec![0.0; m]).collect();
    let weight = |f: usize| s.weights2[s.free[f] as usize];
    // Shifted data, as the solves use it (`TikhonovSolver::expand` shifts back).
    let datum = |c: usize, f: usize| s.data[c][s.free[f] as usize] - s.offset[c];

    // Floating components: the weighted centroid.
    let mut sums = vec![vec![0.0; count]; dims];
    let mut totals = vec![0.0; count];
    for f in 0..m {
        let l = label[f] as usize;
        if anchored[l] {
            continue;
        }
        let (_, vals) = lap.row(f);
        let sum: f64 = vals.iter().sum();
        let scale: f64 = vals.iter().map(|v| v.abs()).sum();
        if sum.abs() > ZERO_SUM * scale {
            return Err(SmoothError::NoLimit { point: s.free[f] as usize, row_sum: sum });
        }
        totals[l] += weight(f);
        for c in 0..dims {
            sums[c][l] += weight(f) * datum(c, f);
        }
    }
    for f in 0..m {
        let l = label[f] as usize;
        if !anchored[l] {
            for c in 0..dims {
                free_values[c][f] = sums[c][l] / totals[l];
            }
        }
    }

    // Anchored components: harmonic extension plus the dense fit of the empty-row anchors.
    let interior: Vec<usize> = (0..m).filter(|&f| anchored[label[f] as usize] && !empty[f]).collect();
    // Anchors of components without interior points stay at their data (isolated points).
    let mut has_interior = vec![false; count];
    for &f in &interior {
        has_interior[label[f] as usize] = true;
    }
    let anchors: Vec<usize> = (0..m).filter(|&f| empty[f] && has_interior[label[f] as usize]).collect();
    for f in 0..m {
        if empty[f] {
            for c in 0..dims {
                free_values[c][f] = datum(c, f);
            }
        }
    }
    if anchors.len() > MAX_UNSMOOTHED || anchors.len().saturating_mul(interior.len()) > 25_000_000 {
        return Err(SmoothError::LimitTooLarge { unsmoothed: anchors.len() });
    }
    if !interior.is_empty() {
        let mut interior_slot = vec![u32::MAX; m];
        for (k, &f) in interior.iter().enumerate() {
            interior_slot[f] = k as u32;
        }
        let mut anchor_slot = vec![u32::MAX; m];
        for (k, &f) in anchors.iter().enumerate() {
            anchor_slot[f] = k as u32;
        }
        let l_ii = CsrMatrix::from_rows(
            interior.len(),
            interior.iter().map(|&f| {
                let (cols, vals) = lap.row(f);
                cols.iter()
                    .zip(vals)
                    .filter(|&(&g, _)| interior_slot[g as usize] != u32::MAX)
                    .map(|(&g, &v)| (interior_slot[g as usize], v))
                    .collect()
            }),
        )
        .expect("columns are in range");
        // Right-hand sides: −(L_FC x_C) for h₀ (per column), −L_I,e for every anchor e.
        let mut rhs: Vec<Vec<f64>> =
            (0..dims).map(|c| interior.iter().map(|&f| -s.fixed_part[c][f]).collect()).collect();
        let mut columns: Vec<Vec<f64>> = vec![vec![0.0; interior.len()]; anchors.len()];
        for (k, &f) in interior.iter().enumerate() {
            let (cols, vals) = lap.row(f);
            for (&g, &v) in cols.iter().zip(vals) {
                let a = anchor_slot[g as usize];
                if a != u32::MAX {
                    columns[a as usize][k] -= v;
                }
            }
        }
        rhs.extend(columns);
        let refs: Vec<&[f64]> = rhs.iter().map(Vec::as_slice).collect();
        let solved = solve_sparse(&l_ii, &refs, None, &SolverParams::default()).map_err(SmoothError::Solve)?;
        let (h0, h) = solved.x.split_at(dims);
        let e = anchors.len();
        if e > 0 {
            let mut gram = vec![0.0; e * e];
            for a in 0..e {
                gram[a * e + a] += weight(anchors[a]);
                for b in 0..=a {
                    let g: f64 = interior.iter().enumerate().map(|(k, &f)| weight(f) * h[a][k] * h[b][k]).sum();
                    gram[a * e + b] += g;
                    if a != b {
                        gram[b * e + a] += g;
                    }
                }
            }
            let mut rhs_y: Vec<Vec<f64>> = (0..dims)
                .map(|c| {
                    (0..e)
                        .map(|a| {
                            weight(anchors[a]) * datum(c, anchors[a])
                                + interior
                                    .iter()
                                    .enumerate()
                                    .map(|(k, &f)| weight(f) * h[a][k] * (datum(c, f) - h0[c][k]))
                                    .sum::<f64>()
                        })
                        .collect()
                })
                .collect();
            dense_cholesky_solve(&mut gram, e, &mut rhs_y).ok_or(SmoothError::LimitSingular)?;
            for c in 0..dims {
                for (a, &f) in anchors.iter().enumerate() {
                    free_values[c][f] = rhs_y[c][a];
                }
                for (k, &f) in interior.iter().enumerate() {
                    free_values[c][f] = h0[c][k] + (0..e).map(|a| h[a][k] * rhs_y[c][a]).sum::<f64>();
                }
            }
        } else {
            for c in 0..dims {
                for (k, &f) in interior.iter().enumerate() {
                    free_values[c][f] = h0[c][k];
                }
            }
        }
    }
    Ok(s.expand(free_values))
}

/// Solves `G y = b` in place for the symmetric positive definite `e × e` matrix `g` (row major)
/// and every `b` in `rhs`; `None` when `g` is not positive definite.
fn dense_cholesky_solve(g: &mut [f64], e: usize, rhs: &mut [Vec<f64>]) -> Option<()> {
    for j in 0..e {
        let mut d = g[j * e + j];
        for k in 0..j {
            d -= g[j * e + k] * g[j * e + k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        g[j * e + j] = d;
        for i in j + 1..e {
            let mut v = g[i * e + j];
            for k in 0..j {
                v -= g[i * e + k] * g[j * e + k];
            }
            g[i * e + j] = v / d;
        }
    }
    for b in rhs.iter_mut() {
        for i in 0..e {
            let mut v = b[i];
            for k in 0..i {
                v -= g[i * e + k] * b[k];
            }
            b[i] = v / g[i * e + i];
        }
        for i in (0..e).rev() {
            let mut v = b[i];
            for k in i + 1..e {
                v -= g[k * e + i] * b[k];
            }
            b[i] = v / g[i * e + i];
        }
    }
    Some(())
}
