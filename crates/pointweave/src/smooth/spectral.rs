//! The spectral (GSVD) route for small problems (ALGORITHMS.md §9.3, §9.5 "GSVD/SVD route,
//! small n"): one dense eigendecomposition, after which `SSE(λ)` is a closed-form sum and any λ
//! is solved by two dense products instead of a sparse factorization.
//!
//! # The maths
//!
//! With the free unknowns `F`, `W = Ω_F²`, `M = L_FFᵀ L_FF`, the shifted free data `p` (one
//! column per coordinate, as [`TikhonovSolver`] uses it) and `c = L_FFᵀ L_FC x_C`, the deviation
//! `D = x_F − p` solves `(W + λM) D = −λ (M p + c)` (subtract `(W + λM) p` from the position
//! system `(W + λM) x_F = W p − λ c`). Substitute `D = Ω⁻¹E`: `Ω (I + λK) E = −λ (M p + c)` with
//!
//! ```text
//! K = Ω⁻¹ M Ω⁻¹ = (L_FF Ω⁻¹)ᵀ (L_FF Ω⁻¹) = V diag(μ) Vᵀ,     μ_k ≥ 0,
//! g = Vᵀ Ω⁻¹ (M p + c)                                      (one column per coordinate),
//! Ω D = E = −V diag(λ / (1 + λ μ_k)) g,
//! SSE(λ) = Σ_i ω_i² ‖d_i‖² = ‖E‖² = Σ_c Σ_k (λ / (1 + λ μ_k))² g_ck².
//! ```
//!
//! `V` holds the right singular vectors and `μ` the squared singular values of `L_FF Ω⁻¹`, that
//! is the GSVD of `(Ω_F, L_FF)` (for `Ω = I`, the SVD of §9.3: the factor on mode `k` of the data
//! is `1/(1 + λ μ_k)`, here `1 − λμ_k/(1 + λμ_k)`). Each term grows with λ, so SSE is
//! non-decreasing, with `d ln SSE / d ln λ = 2 Σ w_k/(1 + λμ_k) / Σ w_k ∈ (0, 2]`
//! (`w_k = Σ_c (λ g_ck/(1 + λμ_k))²`): [`SpectralTikhonov::lambda_for_sse`] runs Newton on
//! `ln SSE(λ) = ln S*` in `ln λ`, safeguarded by a bracket (bisection when a step leaves it),
//! from `λ₀ = √(S*/Σg²)`, a lower bound since `SSE(λ) ≤ λ² Σ g²`. An evaluation costs `O(n)` (the
//! columns are summed into one weight per mode beforehand), so it iterates to round-off.
//!
//! Two refinements of the textbook formula, both from one product with `L_FF` per mode
//! (`O(n · nnz)`, small beside the decomposition):
//! * `μ_k = ‖L_FF Ω⁻¹ v_k‖²` (the Rayleigh quotient through `L`, not the eigenvalue of the
//!   squared matrix `K`): the eigensolver's absolute error `≈ ε‖K‖` would be a large relative
//!   error on the smallest `μ_k` (`≈ 5·10⁻¹²` for the slowest mode of a 3000-point closed
//!   curve), and those modes carry the deviation at large λ;
//! * `g_ck = (L_FF Ω⁻¹ v_k) · r_c` with `r_c = L_FF p_c + L_FC x_C`, the data's own Laplacian
//!   residual, instead of a product with `M`.
//!
//! A solve computes the positions, not the deviation: `Ω x_F = V diag(1/(1 + λμ_k)) Vᵀ (Ω p −
//! λ Ω⁻¹ c)`, with `Vᵀ Ω p` and `Vᵀ Ω⁻¹ c` projected once, as the Cholesky path does (`p + D`
//! loses the digits of positions that strong smoothing shrinks to nearly nothing: the 64-cycle's
//! filter factor 2.5·10⁻⁵ came out 5·10⁻⁸ off, relative). It then refines them against the
//! sparse system, up to three steps of two dense products each (`O(n² s)` in all): that removes
//! the eigenvectors' forward error `ε‖K‖/gap` (10⁻¹² of the deviation on the 64-cycle).
//!
//! The limit: modes with `μ_k = 0` (`Ω⁻¹ v_k` in the null space of `L_FF`: the constants of a
//! component without anchors) have `g_k = 0` exactly, so `SSE(∞) = Σ_{μ_k > 0} g_k²/μ_k²`. In
//! floating point the null modes come out with tiny `μ_k` and `g_k`, harmless at any finite
//! λ ≤ [`super::lambda::LAMBDA_MAX`] (the product is the solution of a problem perturbed at
//! round-off) but not at λ = ∞, so [`SpectralTikhonov::sse`] at ∞ drops modes with
//! `μ_k ≤ NULL_MODE · max μ`, and [`SpectralTikhonov::solve`] at ∞ returns the exact limit
//! (`super::limit`), as the sparse path does. The λ search of [`super::lambda_for_sse`] takes its
//! `S∞` from that exact limit too.
//!
//! # Size limit, and why
//!
//! The decomposition costs `O(n³)` time (about `9n³` flops) and `2n²` doubles (`n = 3000`:
//! 72 MB each for `K` and `V`, more inside faer), where the sparse search of
//! [`super::lambda_for_sse`] costs one symbolic analysis and six to ten numeric factorizations
//! (or warm-started CG solves) of a matrix whose factor grows about linearly for curves and
//! like `n^1.5` for surfaces. Once decomposed, every λ is cheap; but a search needs only about
//! ten λ, so the route wins only where the decomposition is cheaper than those few sparse
//! solves. Measured (release build, 2 shared cores, the whole λ search each way for a full-SSE
//! target `nσ²`, the solver built beforehand; best of 25 runs up to n = 128, of 3 above;
//! milliseconds, sparse / spectral; `cargo bench -p pointweave-benches --bench smooth` repeats
//! it):
//!
//! ```text
//! n       closed circle (σ 0.02)   open arc, fixed ends (σ 0.02)   noisy sphere, 10-NN (σ 0.01)
//! 16          0.10 / 0.11              0.11 / 0.11                     0.07 / 0.09
//! 32          0.11 / 0.14              0.25 / 0.18                     0.17 / 0.17
//! 48          0.31 / 0.24              0.19 / 0.29                     0.27 / 0.31
//! 64          0.49 / 0.40              0.23 / 0.55                     0.38 / 0.54
//! 96          0.25 / 0.93              0.43 / 1.08                     0.48 / 1.09
//! 128         0.34 / 1.65              0.37 / 1.76                     0.64 / 1.93
//! 250         0.53 / 8.3               0.77 / 9.3                      2.0  / 8.6
//! 500         1.0  / 43                1.4  / 44                       3.9  / 41
//! 1000        2.3  / 224               2.9  / 225                      8.6  / 254
//! 2000        4.3  / 1823              5.7  / 1965                     18.5 / 1669
//! 3000        8.1  / 6818              12.3 / 7407                     28.7 / 5688
//! ```
//!
//! (The sparse search took 5 to 10 solves, Cholesky on the curves and CG on the cloud, whose
//! λ stays well conditioned; its λ differed from the spectral root by 10⁻⁷ to 5 %, the 0.1 %
//! tolerance on the SSE where the SSE is flat in λ. The decomposition is sequential,
//! `crate::linalg::dense`; faer's parallel one took 1.2 to 1.6 s at n = 2000 and 4.8 to 6.5 s at
//! 3000, but not the same bits for every thread count.) So the break-even is at about 50 free
//! unknowns, where both take a fraction of a millisecond, and the spectral route is
//! 30 to 850 times slower from 1000 up: the "small n ≲ 5000" of §9.5 does not hold for one
//! search against a sparse Cholesky with a reused symbolic factor. Hence
//! [`SPECTRAL_MAX_FREE`] = 48: there the route costs nothing and returns λ to round-off
//! instead of to the search tolerance. Where [`SpectralTikhonov`] pays is a closed-form
//! question about one problem at many λ (SSE curves, `O(n)` per λ once decomposed).
//!
//! Accuracy is no reason to go further either: the eigenvectors are exact for `K + δK` with
//! `‖δK‖ ≈ ε‖K‖`, the backward error of a Cholesky solve of the normal equations, and every
//! solve is refined against the sparse system, ending at residuals of round-off like the
//! Cholesky path's (measured 2 to 5 times smaller). Where the smallest genuine `μ_k` approach
//! `ε‖K‖` (closed curves of more than about 5000 points: `μ₁ ∝ n⁻⁴`) the closed form can no
//! longer tell them from the null space.

use std::time::Instant;

use rayon::prelude::*;

use crate::linalg::{symmetric_eigen, CsrMatrix, DenseError};

use super::tikhonov::{SolveMethod, TikhonovSolution, TikhonovSolver};
use super::{limit, SmoothError};

/// Free unknowns up to which [`super::lambda_for_sse`] takes the spectral route: the measured
/// break-even with the sparse search (module docs).
pub const SPECTRAL_MAX_FREE: usize = 48;

/// Modes with `μ_k ≤ NULL_MODE · max μ` count as the null space in [`SpectralTikhonov::sse`] at
/// λ = ∞ (a few units of round-off of the decomposition; genuine modes of the sizes this route
/// takes lie orders of magnitude above).
const NULL_MODE: f64 = 16.0 * f64::EPSILON;

/// Refinement steps of a solve at most (as the Cholesky path's, `crate::linalg::direct`).
const REFINEMENT_STEPS: usize = 3;

/// Newton steps at most (it converges in a handful; the bisection fallback halves a bracket in
/// ln λ of at most 64, so this is never the limit in practice).
const MAX_STEPS: usize = 200;

/// The decomposed problem (module docs). Built from a [`TikhonovSolver`] it borrows; it sees
/// the solver's weights as they were when it was built.
#[derive(Debug)]
pub struct SpectralTikhonov<'a> {
    solver: &'a TikhonovSolver,
    /// `μ_k`, in the order of the eigenvalues of `K` (ascending up to the refinement).
    mu: Vec<f64>,
    /// Eigenvectors of `K`, column major (`m` per mode).
    vectors: Vec<f64>,
    /// `Σ_c g_ck²` per mode.
    energy: Vec<f64>,
    /// `1/ω_i` per free unknown.
    inv_omega: Vec<f64>,
    /// `L_FFᵀ`.
    transpose: CsrMatrix,
    /// `Vᵀ Ω p_c` per data column (shifted free data).
    q: Vec<Vec<f64>>,
    /// `Vᵀ Ω⁻¹ L_FFᵀ L_FC x_C` per data column, when fixed points couple in.
    coupling: Option<Vec<Vec<f64>>>,
    /// Seconds the decomposition took.
    seconds: f64,
}

/// The λ [`SpectralTikhonov::lambda_for_sse`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectralRoot {
    /// The λ: 0 for a target of 0, `f64::INFINITY` for a target at or above `SSE(∞)`, else in
    /// `[LAMBDA_MIN, LAMBDA_MAX]` (`super::lambda`).
    pub lambda: f64,
    /// The closed-form `SSE(λ)`.
    pub sse: f64,
    /// Closed-form evaluations done.
    pub evaluations: usize,
}

impl<'a> SpectralTikhonov<'a> {
    /// Decomposes `solver`'s problem (module docs): `O(m³)` for `m` free unknowns.
    ///
    /// # Errors
    /// [`DenseError`] when the eigen iteration fails (it does not for finite input).
    pub fn new(solver: &'a TikhonovSolver) -> Result<Self, DenseError> {
        let start = Instant::now();
        let m = solver.free.len();
        let s = solver.dims();
        let inv_omega: Vec<f64> = solver.free.iter().map(|&i| 1.0 / solver.weights2[i as usize].sqrt()).collect();
        // K = Ω⁻¹ M Ω⁻¹, dense, row major (M stores whole rows, so K comes out symmetric).
        let gram = solver.gram();
        let mut k = vec![0.0; m * m];
        k.par_chunks_mut(m.max(1)).enumerate().for_each(|(r, row)| {
            let (cols, vals) = gram.row(r);
            for (&j, &v) in cols.iter().zip(vals) {
                row[j as usize] = v * inv_omega[r] * inv_omega[j as usize];
            }
        });
        let eigen = symmetric_eigen(m, &k)?;
        drop(k);
        // r_c = L_FF p_c + L_FC x_C, the data's Laplacian residual on the free rows.
        let lap = &solver.lap_ff;
        let free_data: Vec<Vec<f64>> = (0..s)
            .map(|c| solver.free.iter().map(|&i| solver.data[c][i as usize] - solver.offset[c]).collect())
            .collect();
        let residual: Vec<Vec<f64>> = free_data
            .iter()
            .zip(&solver.fixed_part)
            .map(|(p, b)| lap.mul_vec(p).iter().zip(b).map(|(a, b)| a + b).collect())
            .collect();
        // Per mode: y = L_FF Ω⁻¹ v_k, μ_k = ‖y‖², g_ck = y · r_c.
        let per_mode: Vec<(f64, Vec<f64>)> = (0..m)
            .into_par_iter()
            .map_init(
                || vec![0.0; m],
                |y, kk| {
                    let v = eigen.vector(kk);
                    for (row, out) in y.iter_mut().enumerate() {
                        let (cols, vals) = lap.row(row);
                        *out = cols.iter().zip(vals).map(|(&j, &a)| a * inv_omega[j as usize] * v[j as usize]).sum();
                    }
                    let mu = y.iter().map(|v| v * v).sum::<f64>();
                    let g = residual.iter().map(|r| y.iter().zip(r).map(|(a, b)| a * b).sum::<f64>()).collect();
                    (mu, g)
                },
            )
            .collect();
        let mu: Vec<f64> = per_mode.iter().map(|(mu, _)| *mu).collect();
        let g: Vec<Vec<f64>> = (0..s).map(|c| per_mode.iter().map(|(_, g)| g[c]).collect()).collect();
        let energy = (0..m).map(|kk| g.iter().map(|gc| gc[kk] * gc[kk]).sum()).collect();
        let transpose = lap.transpose();
        let mut spectral = SpectralTikhonov {
            solver,
            mu,
            vectors: eigen.vectors,
            energy,
            inv_omega,
            transpose,
            q: Vec::new(),
            coupling: None,
            seconds: 0.0,
        };
        spectral.q = free_data
            .iter()
            .map(|p| {
                let z: Vec<f64> = p.iter().zip(&spectral.inv_omega).map(|(p, w)| p / w).collect();
                spectral.project(&z)
            })
            .collect();
        if solver.fixed_part.iter().any(|b| b.iter().any(|&v| v != 0.0)) {
            let h = solver
                .fixed_part
                .iter()
                .map(|b| {
                    let z: Vec<f64> =
                        spectral.transpose.mul_vec(b).iter().zip(&spectral.inv_omega).map(|(v, w)| v * w).collect();
                    spectral.project(&z)
                })
                .collect();
            spectral.coupling = Some(h);
        }
        spectral.seconds = start.elapsed().as_secs_f64();
        Ok(spectral)
    }

    /// Number of free unknowns (modes).
    pub fn free_count(&self) -> usize {
        self.mu.len()
    }

    /// The `μ_k` (squared generalized singular values of `(Ω_F, L_FF)`), one per mode.
    pub fn mu(&self) -> &[f64] {
        &self.mu
    }

    /// Seconds the decomposition took.
    pub fn seconds(&self) -> f64 {
        self.seconds
    }

    /// Whether mode `k` counts as the null space at λ = ∞ (module docs).
    fn null_mode(&self, k: usize) -> bool {
        let top = self.mu.iter().copied().fold(0.0, f64::max);
        self.mu[k] <= NULL_MODE * top
    }

    /// `SSE(λ) = Σ_k (λ/(1 + λμ_k))² Σ_c g_ck²` in `O(m)`, for `λ ≥ 0`; at λ = ∞ the closed form
    /// `Σ_{μ_k > 0} g_k²/μ_k²` without the null modes (module docs; the exact limit's SSE may
    /// differ from it by the round-off of the smallest modes).
    pub fn sse(&self, lambda: f64) -> f64 {
        if lambda == f64::INFINITY {
            return (0..self.mu.len())
                .filter(|&k| !self.null_mode(k))
                .map(|k| self.energy[k] / (self.mu[k] * self.mu[k]))
                .sum();
        }
        self.sse_and_slope(lambda).0
    }

    /// `SSE(λ)` and `d ln SSE / d ln λ` (module docs).
    fn sse_and_slope(&self, lambda: f64) -> (f64, f64) {
        let mut sse = 0.0;
        let mut slope = 0.0;
        for (&mu, &e) in self.mu.iter().zip(&self.energy) {
            let q = 1.0 / (1.0 + lambda * mu);
            let w = e * (lambda * q) * (lambda * q);
            sse += w;
            slope += 2.0 * w * q;
        }
        (sse, if sse > 0.0 { slope / sse } else { 2.0 })
    }

    /// The solution at `λ ≥ 0` (`O(m² s)`): λ = 0 gives the data, λ = ∞ the exact limit
    /// (`super::limit`), anything else [`SolveMethod::Spectral`].
    ///
    /// # Errors
    /// [`SmoothError::BadLambda`] for a negative or NaN λ; at λ = ∞ the errors of the limit.
    pub fn solve(&self, lambda: f64) -> Result<TikhonovSolution, SmoothError> {
        let start = Instant::now();
        if lambda.is_nan() || lambda < 0.0 {
            return Err(SmoothError::BadLambda { lambda });
        }
        let solver = self.solver;
        let (x, method) = if lambda == f64::INFINITY {
            (limit::limit(solver)?, SolveMethod::Limit)
        } else if lambda == 0.0 || self.mu.is_empty() {
            (solver.data.clone(), SolveMethod::Data)
        } else {
            let free_values = (0..solver.dims())
                .map(|c| {
                    // Positions, as the Cholesky path solves for (accurate where smoothing shrinks
                    // them to nearly nothing): Ω x = V diag(1/(1 + λμ)) (q − λ h), then refined
                    // against the sparse system.
                    let w: Vec<f64> = (0..self.mu.len())
                        .map(|k| {
                            let h = self.coupling.as_ref().map_or(0.0, |h| h[c][k]);
                            (self.q[c][k] - lambda * h) / (1.0 + lambda * self.mu[k])
                        })
                        .collect();
                    let mut x = self.combine(&w);
                    x.iter_mut().zip(&self.inv_omega).for_each(|(x, w)| *x *= w);
                    self.refine(lambda, c, &mut x);
                    x
                })
                .collect();
            (solver.expand(free_values), SolveMethod::Spectral)
        };
        let sse = solver.sse(&x);
        let normal_sse = solver.normal_sse(&x);
        let roughness = solver.roughness(&x);
        let seconds = start.elapsed().as_secs_f64();
        Ok(TikhonovSolution { lambda, x, sse, normal_sse, roughness, method, iterations: Vec::new(), seconds })
    }

    /// `V w`: `Σ_k w_k v_k`, rows in parallel chunks, each entry summed in mode order (the same
    /// bits for any thread count).
    fn combine(&self, w: &[f64]) -> Vec<f64> {
        let m = self.mu.len();
        let mut out = vec![0.0; m];
        out.par_chunks_mut(256).enumerate().for_each(|(chunk, out)| {
            let lo = chunk * 256;
            for (k, &wk) in w.iter().enumerate() {
                let v = &self.vectors[k * m + lo..k * m + lo + out.len()];
                for (o, &vi) in out.iter_mut().zip(v) {
                    *o += wk * vi;
                }
            }
        });
        out
    }

    /// `Vᵀ z`, modes in parallel.
    fn project(&self, z: &[f64]) -> Vec<f64> {
        let m = self.mu.len();
        (0..m)
            .into_par_iter()
            .map(|k| self.vectors[k * m..(k + 1) * m].iter().zip(z).map(|(a, b)| a * b).sum::<f64>())
            .collect()
    }

    /// Iterative refinement of the shifted free positions `x` of column `c` against the sparse
    /// system `(W + λM) x = W p − λ L_FFᵀ L_FC x_C`, its residual computed as
    /// `W (p − x) − λ L_FFᵀ (L_FF x + L_FC x_C)` (products with `L_FF` and its transpose, never
    /// `M`), each correction solved through the decomposition, as the Cholesky path refines
    /// against the true matrix: the eigenvectors' forward error `ε‖K‖/gap` goes, that of the
    /// residual stays.
    fn refine(&self, lambda: f64, c: usize, x: &mut [f64]) {
        let solver = self.solver;
        let lap = &solver.lap_ff;
        let mut last = f64::INFINITY;
        for _ in 0..REFINEMENT_STEPS {
            let lx: Vec<f64> = lap.mul_vec(x).iter().zip(&solver.fixed_part[c]).map(|(a, b)| a + b).collect();
            let ltlx = self.transpose.mul_vec(&lx);
            // z = Ω⁻¹ (rhs − A x), then δ = Ω⁻¹ V diag(1/(1 + λμ)) Vᵀ z.
            let z: Vec<f64> = (0..x.len())
                .map(|f| {
                    let i = solver.free[f] as usize;
                    let p = solver.data[c][i] - solver.offset[c];
                    (solver.weights2[i] * (p - x[f]) - lambda * ltlx[f]) * self.inv_omega[f]
                })
                .collect();
            let h: Vec<f64> = self.project(&z).iter().zip(&self.mu).map(|(h, &mu)| h / (1.0 + lambda * mu)).collect();
            let delta = self.combine(&h);
            let size = delta.iter().zip(&self.inv_omega).map(|(v, w)| (v * w).abs()).fold(0.0, f64::max);
            if size.is_nan() || size >= last {
                break; // no longer improving: round-off
            }
            last = size;
            x.iter_mut().zip(&delta).zip(&self.inv_omega).for_each(|((x, v), w)| *x += v * w);
            let scale = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if size <= f64::EPSILON * scale {
                break;
            }
        }
    }

    /// The λ whose closed-form SSE is `target` (module docs): 0 for a target ≤ 0, ∞ for a target
    /// at or above [`SpectralTikhonov::sse`] at ∞, else the root by safeguarded Newton in ln λ,
    /// to round-off, within `[LAMBDA_MIN, LAMBDA_MAX]` (`super::lambda`; the nearest end when
    /// the root lies outside).
    pub fn lambda_for_sse(&self, target: f64) -> SpectralRoot {
        use super::lambda::{LAMBDA_MAX, LAMBDA_MIN};
        let total: f64 = self.energy.iter().sum();
        if target.is_nan() || target <= 0.0 || total == 0.0 {
            return SpectralRoot { lambda: 0.0, sse: 0.0, evaluations: 0 };
        }
        let limit = self.sse(f64::INFINITY);
        if target >= limit {
            return SpectralRoot { lambda: f64::INFINITY, sse: limit, evaluations: 1 };
        }
        let ln_target = target.ln();
        let (t_min, t_max) = (LAMBDA_MIN.ln(), LAMBDA_MAX.ln());
        // SSE(λ) ≤ λ² Σg², so F ≤ 0 at λ₀ = √(S*/Σg²).
        let mut t = (0.5 * (ln_target - total.ln())).clamp(t_min, t_max);
        let mut lo = f64::NEG_INFINITY;
        let mut hi = f64::INFINITY;
        let mut evaluations = 0;
        let mut best = (f64::INFINITY, t, 0.0);
        loop {
            let (sse, slope) = self.sse_and_slope(t.exp());
            evaluations += 1;
            let f = if sse > 0.0 { sse.ln() - ln_target } else { f64::NEG_INFINITY };
            if f.abs() < best.0 {
                best = (f.abs(), t, sse);
            }
            if f.abs() <= 4.0 * f64::EPSILON || evaluations >= MAX_STEPS {
                break;
            }
            if f < 0.0 {
                lo = t;
            } else {
                hi = t;
            }
            if (lo == t_max && f < 0.0) || (hi == t_min && f > 0.0) {
                break; // the root lies beyond the range
            }
            if hi - lo <= 4.0 * f64::EPSILON * (1.0 + t.abs()) {
                break;
            }
            let newton = t - f / slope;
            if (newton - t).abs() <= 4.0 * f64::EPSILON * (1.0 + t.abs()) {
                break; // converged to round-off
            }
            t = if newton.is_finite() && newton > lo && newton < hi {
                newton.clamp(t_min, t_max)
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else if hi.is_finite() {
                (hi - 10f64.ln()).max(t_min)
            } else {
                (lo + 10f64.ln()).min(t_max)
            };
        }
        SpectralRoot { lambda: best.1.exp(), sse: best.2, evaluations }
    }
}

#[cfg(test)]
mod tests {
    // Tests index points and coordinates of several parallel arrays at once.
    #![allow(clippy::needless_range_loop)]

    use std::f64::consts::PI;

    use pointweave_testkit::Rng;

    use super::*;
    use crate::laplacian::{laplacian, Normalization, Stencils, WeightKind};
    use crate::smooth::kinds::columns;
    use crate::smooth::{
        cloud_laplacian, lambda_for_sse, polyline_laplacian, CloudStencil, Deviation, FixedPoints, Junctions,
        LambdaSearchParams, SearchRoute, SmoothSolver, TikhonovOptions,
    };
    use crate::types::{Point3, Polyline};

    /// The uniform row-normalized Laplacian of the n-cycle: `L = I − (S + Sᵀ)/2`.
    fn cycle_laplacian(n: usize) -> CsrMatrix {
        let points: Vec<Point3> = (0..n).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        let line = Polyline { indices: (0..n as u32).collect(), closed: true };
        let stencils = Stencils::from_polylines(n, &[line]).unwrap();
        laplacian(&points, &stencils, WeightKind::Uniform, Normalization::RowNormalized).unwrap().matrix
    }

    /// `n` points on the unit circle at non-uniform angles (gaps varying by a factor ~4), with
    /// radial noise `sigma`.
    fn nonuniform_circle(n: usize, sigma: f64, seed: u64) -> Vec<Point3> {
        let mut rng = Rng::new(seed);
        let gaps: Vec<f64> = (0..n).map(|i| 1.0 + 0.6 * (2.0 * PI * i as f64 / n as f64 * 3.0).sin()).collect();
        let total: f64 = gaps.iter().sum();
        let mut angle = 0.0f64;
        let mut points = Vec::new();
        for g in &gaps {
            let r = 1.0 + sigma * rng.normal();
            points.push(Point3::new(r * angle.cos(), r * angle.sin(), 0.0));
            angle += 2.0 * PI * g / total;
        }
        points
    }

    /// An open noisy arc (three quarters of the unit circle), `sigma` radial noise.
    fn noisy_arc(n: usize, sigma: f64, seed: u64) -> Vec<Point3> {
        let mut rng = Rng::new(seed);
        (0..n)
            .map(|i| {
                let a = 1.5 * PI * i as f64 / (n - 1) as f64;
                let r = 1.0 + sigma * rng.normal();
                Point3::new(r * a.cos(), r * a.sin(), 0.0)
            })
            .collect()
    }

    fn polyline(points: &[Point3], closed: bool) -> crate::smooth::SmoothingGraph {
        let line = Polyline { indices: (0..points.len() as u32).collect(), closed };
        polyline_laplacian(points, &[line], WeightKind::Reciprocal, Junctions::Fixed).unwrap()
    }

    fn noisy_sphere(n: usize, sigma: f64, seed: u64) -> Vec<Point3> {
        pointweave_testkit::shapes::add_noise(&pointweave_testkit::shapes::sphere(n, 1.0, seed), sigma, seed + 1).points
    }

    fn cholesky_options(weights: Option<Vec<f64>>, fixed: FixedPoints) -> TikhonovOptions {
        TikhonovOptions { weights, fixed, solver: SmoothSolver::Cholesky, ..Default::default() }
    }

    /// Seeded weights in [0.5, 3].
    fn weights(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = Rng::new(seed);
        (0..n).map(|_| rng.range(0.5, 3.0)).collect()
    }

    /// `max |x − y|` over all entries, relative to `max |y − p|` (the deviation's size).
    fn relative_to_deviation(x: &[Vec<f64>], y: &[Vec<f64>], p: &[Vec<f64>]) -> f64 {
        let mut diff = 0.0f64;
        let mut dev = 0.0f64;
        for c in 0..y.len() {
            for i in 0..y[c].len() {
                diff = diff.max((x[c][i] - y[c][i]).abs());
                dev = dev.max((y[c][i] - p[c][i]).abs());
            }
        }
        diff / dev
    }

    /// The test problems: (name, Laplacian, data, options with Cholesky).
    fn problems() -> Vec<(&'static str, CsrMatrix, Vec<Vec<f64>>, TikhonovOptions)> {
        let circle = nonuniform_circle(300, 0.02, 1);
        let closed = polyline(&circle, true);
        let arc = noisy_arc(250, 0.02, 2);
        let open = polyline(&arc, false);
        let sphere = noisy_sphere(400, 0.01, 3);
        let cloud = cloud_laplacian(&sphere, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
        let circle_data = columns(&circle);
        // Fixed points held away from their data (the coupling term), two at their data.
        let fixed = FixedPoints {
            indices: vec![0, 40, 41, 170],
            values: Some(
                (0..3)
                    .map(|c| vec![circle_data[c][0] + 0.1, circle_data[c][40], circle_data[c][41] - 0.05, 0.3])
                    .collect(),
            ),
        };
        let open_fixed = FixedPoints { indices: open.fixed.clone(), values: None };
        vec![
            (
                "circle, weights",
                closed.laplacian.clone(),
                circle_data.clone(),
                cholesky_options(Some(weights(300, 4)), FixedPoints::default()),
            ),
            ("circle, weights, fixed", closed.laplacian, circle_data, cholesky_options(Some(weights(300, 5)), fixed)),
            ("open arc, fixed ends", open.laplacian, columns(&arc), cholesky_options(None, open_fixed)),
            (
                "sphere cloud, weights",
                cloud.laplacian,
                columns(&sphere),
                cholesky_options(Some(weights(400, 6)), FixedPoints::default()),
            ),
        ]
    }

    #[test]
    fn sse_and_solution_equal_the_sparse_cholesky_solve() {
        for (name, l, data, options) in problems() {
            let mut sparse = TikhonovSolver::new(&l, &data, &options).unwrap();
            let prepared = TikhonovSolver::new(&l, &data, &options).unwrap();
            let spectral = SpectralTikhonov::new(&prepared).unwrap();
            for lambda in [1e-3, 0.1, 1.0, 37.0, 1e3, 1e5, 1e7] {
                // Both solves end at residuals of round-off, `ε λ ‖LᵀL‖ ‖x‖` (measured: the
                // spectral one's 2 to 5 times smaller); at λ = 1e7 the condition number
                // (≈ 4·10⁷ on the arc) lets two such solutions differ by 2e-9 of the deviation.
                let tol = if lambda > 1e5 { 1e-8 } else { 1e-9 };
                let a = spectral.solve(lambda).unwrap();
                let b = sparse.solve(lambda).unwrap();
                assert_eq!((a.method, b.method), (SolveMethod::Spectral, SolveMethod::Cholesky));
                let closed_form = spectral.sse(lambda);
                assert!((closed_form / b.sse - 1.0).abs() <= tol, "{name} λ {lambda}: SSE {closed_form} vs {}", b.sse);
                assert!((a.sse / b.sse - 1.0).abs() <= tol, "{name} λ {lambda}: solved SSE {} vs {}", a.sse, b.sse);
                assert!((a.roughness / b.roughness - 1.0).abs() <= tol, "{name} λ {lambda}: roughness");
                let rel = relative_to_deviation(&a.x, &b.x, &data);
                assert!(rel <= tol, "{name} λ {lambda}: x differs by {rel:e} of the deviation");
            }
        }
    }

    #[test]
    fn cycle_filter_factors_are_exact() {
        let n = 64;
        let l = cycle_laplacian(n);
        // K = LᵀL: μ_k = (1 − cos(2πk/n))², each k and n − k once.
        let zeros: Vec<Vec<f64>> = vec![vec![0.0; n]];
        let prepared = TikhonovSolver::new(&l, &zeros, &TikhonovOptions::default()).unwrap();
        let mut mu = SpectralTikhonov::new(&prepared).unwrap().mu().to_vec();
        mu.sort_by(f64::total_cmp);
        let mut exact: Vec<f64> = (0..n).map(|k| (1.0 - (2.0 * PI * k as f64 / n as f64).cos()).powi(2)).collect();
        exact.sort_by(f64::total_cmp);
        for k in 0..n {
            assert!((mu[k] - exact[k]).abs() <= 1e-14 * exact[k].max(1e-2), "μ {k}: {} vs {}", mu[k], exact[k]);
        }
        pointweave_testkit::oracles::assert_cycle_filter_factors(n, |signal, lambda| {
            let prepared = TikhonovSolver::new(&l, &[signal.to_vec()], &TikhonovOptions::default()).unwrap();
            SpectralTikhonov::new(&prepared).unwrap().solve(lambda).unwrap().x.remove(0)
        });
    }

    #[test]
    fn lambda_search_meets_the_target_and_agrees_with_the_sparse_search() {
        // The spec's worked example (n = 400, σ = 0.02, S* = 2nσ²), the fixed-point circle, the arc
        // and the cloud.
        let circle = nonuniform_circle(400, 0.02, 5);
        let mut cases = vec![(
            "spec circle",
            polyline(&circle, true).laplacian,
            columns(&circle),
            cholesky_options(None, FixedPoints::default()),
            2.0 * 400.0 * 0.02f64.powi(2),
        )];
        for (name, l, data, options) in problems() {
            let n = data[0].len() as f64;
            let sigma = if name.starts_with("sphere") { 0.01 } else { 0.02 };
            cases.push((name, l, data, options, n * sigma * sigma));
        }
        for (name, l, data, options, target) in cases {
            let mut sparse = TikhonovSolver::new(&l, &data, &options).unwrap();
            let auto = TikhonovOptions { solver: SmoothSolver::Auto, ..options };
            let mut prepared = TikhonovSolver::new(&l, &data, &auto).unwrap();
            let params = LambdaSearchParams::default();
            let found =
                lambda_for_sse(&mut prepared, target, &LambdaSearchParams { route: SearchRoute::Spectral, ..params })
                    .unwrap();
            assert_eq!(found.solution.method, SolveMethod::Spectral, "{name}");
            assert!(
                found.met && (found.solution.sse / target - 1.0).abs() <= 1e-3,
                "{name}: SSE {} vs {target}",
                found.solution.sse
            );
            // Newton runs to round-off: far inside the tolerance.
            assert!(
                (found.solution.sse / target - 1.0).abs() <= 1e-9,
                "{name}: SSE {} vs {target}",
                found.solution.sse
            );
            let tight = LambdaSearchParams { tolerance: 1e-10, ..params };
            let reference =
                lambda_for_sse(&mut sparse, target, &LambdaSearchParams { route: SearchRoute::Sparse, ..tight })
                    .unwrap();
            assert_eq!(reference.solution.method, SolveMethod::Cholesky, "{name}");
            let (a, b) = (found.solution.lambda, reference.solution.lambda);
            assert!((a / b - 1.0).abs() <= 1e-6, "{name}: λ {a} vs sparse {b}");
            // A small target, as for the sparse search.
            let small = lambda_for_sse(
                &mut prepared,
                target * 1e-4,
                &LambdaSearchParams { route: SearchRoute::Spectral, ..params },
            )
            .unwrap();
            assert!(small.met && small.solution.lambda < a, "{name}: small target");
        }
    }

    #[test]
    fn sse_is_monotone_along_a_lambda_sweep() {
        for (name, l, data, options) in problems() {
            let prepared = TikhonovSolver::new(&l, &data, &options).unwrap();
            let spectral = SpectralTikhonov::new(&prepared).unwrap();
            let mut last = (0.0f64, 0.0f64, f64::INFINITY);
            for e in -8..=14 {
                let lambda = 10f64.powf(e as f64 * 0.5);
                let closed = spectral.sse(lambda);
                let x = spectral.solve(lambda).unwrap();
                assert!(closed >= last.0, "{name}: closed-form SSE non-decreasing at λ = {lambda}");
                assert!(x.sse >= last.1 * (1.0 - 1e-12), "{name}: SSE non-decreasing at λ = {lambda}");
                assert!(x.roughness <= last.2 * (1.0 + 1e-12), "{name}: roughness non-increasing at λ = {lambda}");
                last = (closed, x.sse, x.roughness);
            }
            let limit = spectral.solve(f64::INFINITY).unwrap();
            assert_eq!(limit.method, SolveMethod::Limit);
            assert!(limit.sse >= last.1 * (1.0 - 1e-9), "{name}: the limit lies above the sweep");
            let closed = spectral.sse(f64::INFINITY);
            assert!(
                (closed / limit.sse - 1.0).abs() <= 1e-7,
                "{name}: SSE(∞) {closed} vs the exact limit {}",
                limit.sse
            );
        }
    }

    #[test]
    fn targets_at_or_above_the_limit_give_the_limit_and_zero_the_data() {
        for (name, l, data, options) in problems() {
            let auto = TikhonovOptions { solver: SmoothSolver::Auto, ..options };
            let mut prepared = TikhonovSolver::new(&l, &data, &auto).unwrap();
            let params = LambdaSearchParams::default();
            let limit = prepared.solve(f64::INFINITY).unwrap().sse;
            for target in [limit, 2.0 * limit] {
                let found = lambda_for_sse(
                    &mut prepared,
                    target,
                    &LambdaSearchParams { route: SearchRoute::Spectral, ..params },
                )
                .unwrap();
                assert_eq!(found.solution.lambda, f64::INFINITY, "{name}");
                assert_eq!(found.solution.method, SolveMethod::Limit, "{name}");
                assert!(found.met, "{name}");
            }
            let spectral = SpectralTikhonov::new(&prepared).unwrap();
            assert_eq!(spectral.lambda_for_sse(2.0 * limit).lambda, f64::INFINITY, "{name}");
            assert_eq!(spectral.lambda_for_sse(0.0).lambda, 0.0, "{name}");
            // Just below the limit: a large finite λ, still to the tolerance.
            let near = spectral.lambda_for_sse(0.99 * limit);
            assert!(near.lambda.is_finite() && (near.sse / (0.99 * limit) - 1.0).abs() <= 1e-9, "{name}: {near:?}");
            drop(spectral);
            let zero =
                lambda_for_sse(&mut prepared, 0.0, &LambdaSearchParams { route: SearchRoute::Spectral, ..params })
                    .unwrap();
            assert_eq!((zero.solution.method, zero.solution.sse), (SolveMethod::Data, 0.0), "{name}");
            assert!(lambda_for_sse(
                &mut prepared,
                -1.0,
                &LambdaSearchParams { route: SearchRoute::Spectral, ..params }
            )
            .is_err());
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let (_, l, data, options) = problems().pop().unwrap();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
                let prepared = TikhonovSolver::new(&l, &data, &options).unwrap();
                let spectral = SpectralTikhonov::new(&prepared).unwrap();
                let root = spectral.lambda_for_sse(400.0 * 1e-4);
                (root.lambda, spectral.solve(root.lambda).unwrap().x)
            })
        };
        assert_eq!(run(1), run(4));
    }

    #[test]
    fn the_search_takes_the_spectral_route_only_where_it_should() {
        let circle = nonuniform_circle(SPECTRAL_MAX_FREE.clamp(10, 200), 0.02, 7);
        let l = polyline(&circle, true).laplacian;
        let data = columns(&circle);
        let target = circle.len() as f64 * 0.02f64.powi(2);
        let params = LambdaSearchParams::default();
        let mut auto = TikhonovSolver::new(&l, &data, &TikhonovOptions::default()).unwrap();
        let found = lambda_for_sse(&mut auto, target, &params).unwrap();
        let expected = if SPECTRAL_MAX_FREE >= circle.len() { SolveMethod::Spectral } else { SolveMethod::Cholesky };
        assert!(found.met);
        assert!(found.solution.method == expected || expected == SolveMethod::Cholesky, "{:?}", found.solution.method);
        // An explicit solver is honoured; the normal deviation is not a closed form.
        let mut chol = TikhonovSolver::new(&l, &data, &cholesky_options(None, FixedPoints::default())).unwrap();
        assert_ne!(lambda_for_sse(&mut chol, target, &params).unwrap().solution.method, SolveMethod::Spectral);
        let normal = LambdaSearchParams { deviation: Deviation::Normal, ..params };
        assert_ne!(lambda_for_sse(&mut auto, target, &normal).unwrap().solution.method, SolveMethod::Spectral);
    }
}
