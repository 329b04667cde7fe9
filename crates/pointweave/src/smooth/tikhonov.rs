//! The prepared Tikhonov problem of ALGORITHMS.md §9.1: for data `P` (`s` columns of `n`
//! values), data weights `ω_i > 0`, a generalized Laplacian `L` and fixed points `C`,
//!
//! ```text
//! minimise  Σ_{i free} ω_i² ‖x_i − p_i‖²  +  λ Σ_{i free} ‖(L X)_i‖²,   x_C given,
//! ```
//!
//! solved through the normal equations of the free unknowns `F`:
//!
//! ```text
//! (Ω_F² + λ L_FFᵀ L_FF) x_F = Ω_F² p_F − λ L_FFᵀ L_FC x_C          (one matrix, s right-hand sides)
//! ```
//!
//! CG solves it for the deviation `D = x_F − p_F` (right-hand side `−λ (M p_F + L_FFᵀ L_FC x_C)`),
//! so that its relative stopping rule is relative to how far smoothing moves the points, not to
//! the coordinates; Cholesky, backward stable and refined, solves for the positions (accurate
//! also where strong smoothing shrinks them to nearly nothing, the cycle's filter factors).
//!
//! The rows of `L` of fixed points are dropped (they are not smoothed), and their columns move to
//! the right-hand side (§9.1, Dirichlet points). The Gram matrix `M = L_FFᵀ L_FF` is built once;
//! every λ only rescales its values and adds the diagonal, so the pattern — and with it the AMD
//! ordering and the symbolic Cholesky factor — is computed once and reused for every λ of a
//! search (§9.6). Jacobi-preconditioned conjugate gradients solve the same system instead,
//! warm-started from the previous λ's solution, when the factor does not fit the memory budget
//! and, automatically, when the system is so well conditioned that CG is cheaper: the bound
//! `κ ≤ (max ω² + λ‖L‖₁‖L‖∞)/min ω²` of §9.6 at most `max(200, n/80)`. (Measured on a 20k-point
//! noisy sphere: one CG solve costs 0.07 s at λ = 1 and 1.1 s at λ = 1000, one Cholesky 0.26 s
//! for any λ; a factorization's cost grows faster than `n`, CG's like `n √κ`.) Noise removal at
//! the estimated σ typically lands at λ of a few units, where CG wins at every size.
//!
//! λ = 0 returns the data exactly and λ = ∞ the exact limit (`super::limit`), never a large
//! finite stand-in.

use std::time::Instant;

use crate::linalg::{
    preconditioned_conjugate_gradient_block, Cholesky, CholeskySymbolic, CsrMatrix, IterativeParams, Jacobi,
    LinearOperator, MultigridHierarchy, MultigridParams, SmootherBounds, CANDIDATE_STRENGTH,
};

use super::{limit, SmoothError, SmoothSolver};

/// Bytes per stored entry of a Cholesky factor (value and row index).
const FACTOR_ENTRY_BYTES: usize = 12;

/// Relative residual of a CG solve, `‖b − A x‖/‖b‖`.
pub const CG_TOLERANCE: f64 = 1e-10;

/// Condition bound up to which the automatic choice always takes CG.
const CG_KAPPA: f64 = 200.0;

/// Condition bound above which the automatic choice preconditions CG by multigrid instead of
/// Jacobi, on problems of at least [`MULTIGRID_MIN_SIZE`] unknowns: about λ = 3,000 for a
/// 10-NN Laplacian, where multigrid starts to win (it ties with Jacobi at λ = 10³ and is 2×
/// faster at 10⁴, 4.7× at 10⁵; `linalg::multigrid::CANDIDATE_STRENGTH`).
const MULTIGRID_KAPPA: f64 = 20_000.0;

/// Unknowns below which multigrid never pays (Jacobi or Cholesky are fast enough).
const MULTIGRID_MIN_SIZE: usize = 5000;

/// Marks a point that is not a free unknown.
const NOT_FREE: u32 = u32::MAX;

/// Options of a [`TikhonovSolver`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TikhonovOptions {
    /// Data weights `ω_i` (all 1 when `None`); each must be positive and finite.
    pub weights: Option<Vec<f64>>,
    /// Points held at given positions (Dirichlet points).
    pub fixed: FixedPoints,
    /// The linear solver (default automatic: Cholesky when its factor fits the budget).
    pub solver: SmoothSolver,
    /// Memory budget of the Cholesky factor in bytes; `None` is half the available memory.
    pub memory_budget: Option<usize>,
    /// Number the free unknowns in Morton (Z-order) of their data positions instead of input
    /// order: the matrix rows of neighbouring points become neighbours in memory, which makes
    /// the products and the factorization cache-friendly for clouds stored in any order. Off by
    /// default (a polyline's or signal's own order is already banded); the result is the same
    /// up to round-off.
    pub morton: bool,
}

/// Points that do not move, and where they are held.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FixedPoints {
    /// Their indices (any order; repeats allowed).
    pub indices: Vec<u32>,
    /// Their positions, one column per data column and one entry per index; `None` holds them
    /// at their data values.
    pub values: Option<Vec<Vec<f64>>>,
}

/// One solution of the Tikhonov problem.
#[derive(Clone, Debug, PartialEq)]
pub struct TikhonovSolution {
    /// The λ it solves (`f64::INFINITY` for the limit).
    pub lambda: f64,
    /// The smoothed values: `s` columns of `n` (fixed points at their fixed values).
    pub x: Vec<Vec<f64>>,
    /// `Σ_{i free} ω_i² ‖x_i − p_i‖²`.
    pub sse: f64,
    /// The normal part of the SSE, `Σ_{i free} ω_i² Σ_k (a_ik · (x_i − p_i))²` over the point's
    /// normal axes `a_ik` (those of the result), when the solver measures it
    /// ([`TikhonovSolver::measure_normal`]).
    pub normal_sse: Option<f64>,
    /// `Σ_{i free} ‖(L X)_i‖²`.
    pub roughness: f64,
    /// What solved it.
    pub method: SolveMethod,
    /// CG iterations per column (empty for a direct solve).
    pub iterations: Vec<usize>,
    /// Seconds spent.
    pub seconds: f64,
}

/// How one solution was computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolveMethod {
    /// λ = 0: the data, copied.
    Data,
    /// Sparse Cholesky with the reused symbolic factor.
    Cholesky,
    /// Jacobi-preconditioned conjugate gradients.
    ConjugateGradient,
    /// Conjugate gradients preconditioned by smoothed-aggregation multigrid.
    MultigridConjugateGradient,
    /// The exact λ = ∞ limit.
    Limit,
    /// The dense eigendecomposition of the small-problem route (`super::spectral`).
    Spectral,
}

/// The prepared problem (module docs). Build it once, then [`TikhonovSolver::solve`] for as
/// many λ as needed.
#[derive(Debug)]
pub struct TikhonovSolver {
    pub(super) n: usize,
    /// Data columns, `n` each; fixed entries hold the fixed values.
    pub(super) data: Vec<Vec<f64>>,
    /// `ω_i²` per point (1 for fixed points, unused).
    pub(super) weights2: Vec<f64>,
    /// Original index of each free unknown (increasing, or in Morton order).
    pub(super) free: Vec<u32>,
    /// `L_FF` (free rows, free columns, renumbered).
    pub(super) lap_ff: CsrMatrix,
    /// `L_FFᵀ`, for the product form of the system in CG.
    lap_ff_t: CsrMatrix,
    /// `L_FC x_C` per data column, per free row.
    pub(super) fixed_part: Vec<Vec<f64>>,
    /// Per data column, the value subtracted before solving (the centroid when the Laplacian's
    /// rows sum to zero, else 0); `fixed_part` and every solve work in shifted values.
    pub(super) offset: Vec<f64>,
    /// Whether each free row has a nonzero entry in a fixed point's column.
    pub(super) touches_fixed: Vec<bool>,
    /// `M = L_FFᵀ L_FF`, diagonal stored in every row, with the position of each row's
    /// diagonal entry: formed on first use (a factorization, multigrid, the spectral route).
    /// CG applies `M` through `L_FF` and never needs it: at 1M points of a 10-NN stencil it has
    /// 48M entries, 4.9 s to form and 0.6 GB.
    gram: std::sync::OnceLock<(CsrMatrix, Vec<usize>)>,
    /// `diag(M)`: the column sums of squares of `L_FF` (Jacobi's preconditioner).
    gram_diagonal: Vec<f64>,
    /// `L_FFᵀ L_FC x_C` per data column.
    coupling: Vec<Vec<f64>>,
    solver: SmoothSolver,
    memory_budget: Option<usize>,
    symbolic: Option<CholeskySymbolic>,
    /// Whether the analysed factor exceeds the memory budget.
    factor_too_big: bool,
    /// `‖L_FF‖₁ ‖L_FF‖∞`, a bound on its largest squared singular value.
    sigma2_bound: f64,
    /// The last CG solution (free deviations), the next λ's initial guess.
    warm: Option<Vec<Vec<f64>>>,
    /// Relative residual CG solves to (default [`CG_TOLERANCE`]).
    cg_tolerance: f64,
    /// A looser tolerance as a function of the condition bound (the λ search's), never below
    /// `cg_tolerance`.
    cg_tolerance_rule: Option<fn(f64) -> f64>,
    /// The stencil and codimension of the normal SSE, when measured.
    normal_measure: Option<(CsrMatrix, usize)>,
    /// The multigrid hierarchy of `Ω_F² + λM`, built on first use.
    multigrid: Option<MultigridHierarchy>,
    /// Whether the unknowns are positions of a surface numbered in Morton order.
    morton: bool,
}

impl TikhonovSolver {
    /// Prepares the problem for `laplacian` (`n × n`) and `data` (`s ≥ 1` columns of `n`).
    ///
    /// # Errors
    /// [`SmoothError`] for mismatched sizes, non-finite data or Laplacian entries, weights that
    /// are not positive and finite, or fixed indices out of range.
    pub fn new(laplacian: &CsrMatrix, data: &[Vec<f64>], options: &TikhonovOptions) -> Result<Self, SmoothError> {
        let n = laplacian.rows();
        if laplacian.cols != n {
            return Err(SmoothError::LengthMismatch { what: "Laplacian columns", expected: n, found: laplacian.cols });
        }
        if data.is_empty() {
            return Err(SmoothError::NoData);
        }
        for column in data {
            if column.len() != n {
                return Err(SmoothError::LengthMismatch { what: "data values", expected: n, found: column.len() });
            }
        }
        if let Some(point) = (0..n).find(|&i| data.iter().any(|c| !c[i].is_finite())) {
            return Err(SmoothError::NonFiniteData { point });
        }
        if let Some(row) = (0..n).find(|&i| !laplacian.row(i).1.iter().all(|v| v.is_finite())) {
            return Err(SmoothError::NonFiniteLaplacian { row });
        }
        let mut weights2 = vec![1.0; n];
        if let Some(w) = &options.weights {
            if w.len() != n {
                return Err(SmoothError::LengthMismatch { what: "data weights", expected: n, found: w.len() });
            }
            for (i, &wi) in w.iter().enumerate() {
                if !(wi > 0.0 && wi.is_finite() && (wi * wi).is_finite() && wi * wi > 0.0) {
                    return Err(SmoothError::BadWeight { point: i, weight: wi });
                }
                weights2[i] = wi * wi;
            }
        }
        let mut data = data.to_vec();
        let mut is_fixed = vec![false; n];
        let fixed = &options.fixed;
        if let Some(values) = &fixed.values {
            if values.len() != data.len() {
                return Err(SmoothError::LengthMismatch {
                    what: "fixed-value columns",
                    expected: data.len(),
                    found: values.len(),
                });
            }
            if let Some(c) = values.iter().find(|c| c.len() != fixed.indices.len()) {
                return Err(SmoothError::LengthMismatch {
                    what: "fixed values",
                    expected: fixed.indices.len(),
                    found: c.len(),
                });
            }
        }
        for (k, &i) in fixed.indices.iter().enumerate() {
            if i as usize >= n {
                return Err(SmoothError::FixedOutOfRange { index: i, points: n });
            }
            is_fixed[i as usize] = true;
            if let Some(values) = &fixed.values {
                for (c, column) in data.iter_mut().enumerate() {
                    let v = values[c][k];
                    if !v.is_finite() {
                        return Err(SmoothError::NonFiniteData { point: i as usize });
                    }
                    column[i as usize] = v;
                }
            }
        }
        let mut free: Vec<u32> = (0..n as u32).filter(|&i| !is_fixed[i as usize]).collect();
        if options.morton {
            let positions: Vec<crate::types::Point3> = free
                .iter()
                .map(|&i| {
                    let c = |k: usize| data.get(k).map_or(0.0, |col| col[i as usize]);
                    crate::types::Point3::new(c(0), c(1), c(2))
                })
                .collect();
            free = crate::spatial::morton::order(&positions).into_iter().map(|k| free[k as usize]).collect();
        }
        let mut slot = vec![NOT_FREE; n];
        for (f, &i) in free.iter().enumerate() {
            slot[i as usize] = f as u32;
        }
        // Rows that sum to zero make the problem translation invariant: solve for the data minus
        // its centroid, so that coordinates far from the origin (UTM offsets of 10⁶) do not eat
        // the solvers' relative precision.
        let zero_sums = (0..n).all(|i| {
            let vals = laplacian.row(i).1;
            vals.iter().sum::<f64>().abs() <= 1e-9 * vals.iter().map(|v| v.abs()).sum::<f64>()
        });
        let offset: Vec<f64> =
            data.iter().map(|c| if zero_sums && n > 0 { c.iter().sum::<f64>() / n as f64 } else { 0.0 }).collect();
        let m = free.len();
        let lap_ff = CsrMatrix::try_from_row_fn(
            m,
            m,
            || (),
            |_, f, row| {
                let (cols, vals) = laplacian.row(free[f] as usize);
                row.extend(
                    cols.iter()
                        .zip(vals)
                        .filter(|&(&j, &v)| slot[j as usize] != NOT_FREE && v != 0.0)
                        .map(|(&j, &v)| (slot[j as usize], v)),
                );
                Ok::<(), std::convert::Infallible>(())
            },
        )
        .unwrap_or_else(|never| match never {})
        .expect("free columns are in range");
        let fixed_part: Vec<Vec<f64>> = data
            .iter()
            .zip(&offset)
            .map(|(column, &o)| {
                free.iter()
                    .map(|&i| {
                        let (cols, vals) = laplacian.row(i as usize);
                        cols.iter()
                            .zip(vals)
                            .filter(|&(&j, _)| is_fixed[j as usize])
                            .map(|(&j, &v)| v * (column[j as usize] - o))
                            .sum()
                    })
                    .collect()
            })
            .collect();
        let touches_fixed = free
            .iter()
            .map(|&i| {
                let (cols, vals) = laplacian.row(i as usize);
                cols.iter().zip(vals).any(|(&j, &v)| is_fixed[j as usize] && v != 0.0)
            })
            .collect();
        let transpose = lap_ff.transpose();
        let gram_diagonal = (0..m).map(|f| transpose.row(f).1.iter().map(|v| v * v).sum()).collect();
        let coupling = fixed_part.iter().map(|b| transpose.mul_vec(b)).collect();
        let lap_ff_t = transpose;
        let abs_sum =
            |m: &CsrMatrix| (0..m.rows()).map(|r| m.row(r).1.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max);
        let sigma2_bound = abs_sum(&lap_ff) * abs_sum(&lap_ff_t);
        Ok(TikhonovSolver {
            n,
            data,
            weights2,
            free,
            lap_ff,
            lap_ff_t,
            fixed_part,
            offset,
            touches_fixed,
            gram: std::sync::OnceLock::new(),
            gram_diagonal,
            coupling,
            solver: options.solver,
            memory_budget: options.memory_budget,
            symbolic: None,
            factor_too_big: false,
            sigma2_bound,
            warm: None,
            normal_measure: None,
            cg_tolerance: CG_TOLERANCE,
            cg_tolerance_rule: None,
            multigrid: None,
            morton: options.morton,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Number of data columns `s`.
    pub fn dims(&self) -> usize {
        self.data.len()
    }

    /// Number of free unknowns.
    pub fn free_count(&self) -> usize {
        self.free.len()
    }

    /// `Σ_{i free} ω_i²`, the weight total an SSE target per point scales with.
    pub fn weight_total(&self) -> f64 {
        self.free.iter().map(|&i| self.weights2[i as usize]).sum()
    }

    /// The data columns (fixed points at their fixed values).
    pub fn data(&self) -> &[Vec<f64>] {
        &self.data
    }

    /// Stored entries of `M = L_FFᵀ L_FF`, once formed (CG-only runs never form it).
    pub fn gram_nonzeros(&self) -> Option<usize> {
        self.gram.get().map(|(g, _)| g.nnz())
    }

    /// `M = L_FFᵀ L_FF`, formed on first use.
    pub(super) fn gram(&self) -> &CsrMatrix {
        &self.gram_with_diagonal().0
    }

    /// `M` and the position of each row's diagonal entry, formed on first use.
    fn gram_with_diagonal(&self) -> &(CsrMatrix, Vec<usize>) {
        self.gram.get_or_init(|| {
            let gram = self.lap_ff.gram(&self.lap_ff_t);
            let diagonal = (0..gram.rows())
                .map(|f| {
                    let (cols, _) = gram.row(f);
                    gram.offsets[f] + cols.binary_search(&(f as u32)).expect("the Gram matrix stores its diagonal")
                })
                .collect();
            (gram, diagonal)
        })
    }

    /// The linear solver asked for.
    pub fn solver_choice(&self) -> SmoothSolver {
        self.solver
    }

    /// Stored entries of the Cholesky factor, once analysed.
    pub fn factor_nonzeros(&self) -> Option<usize> {
        self.symbolic.as_ref().map(CholeskySymbolic::factor_nonzeros)
    }

    /// Replaces the squared data weights `ω_i²` (the max-norm reweighting): the pattern and the
    /// symbolic factor stay.
    ///
    /// # Errors
    /// [`SmoothError::BadWeight`] for a weight that is not positive and finite.
    pub fn set_weights2(&mut self, weights2: &[f64]) -> Result<(), SmoothError> {
        if weights2.len() != self.n {
            return Err(SmoothError::LengthMismatch { what: "data weights", expected: self.n, found: weights2.len() });
        }
        if let Some(point) = weights2.iter().position(|w| !(*w > 0.0 && w.is_finite())) {
            return Err(SmoothError::BadWeight { point, weight: weights2[point].sqrt() });
        }
        self.weights2.copy_from_slice(weights2);
        if self.multigrid.is_some() {
            let b = self.free_weights_matrix();
            if let Some(hierarchy) = &mut self.multigrid {
                hierarchy.replace_b(&b);
            }
        }
        Ok(())
    }

    /// Sets the relative residual CG solves to (default [`CG_TOLERANCE`]); direct solves are not
    /// affected. The λ search loosens it per solve ([`set_cg_tolerance_rule`](Self::set_cg_tolerance_rule)).
    pub fn set_cg_tolerance(&mut self, tolerance: f64) {
        self.cg_tolerance = if tolerance > 0.0 && tolerance.is_finite() { tolerance } else { CG_TOLERANCE };
    }

    /// The relative residual CG solves to.
    pub fn cg_tolerance(&self) -> f64 {
        self.cg_tolerance
    }

    /// Sets a looser CG tolerance as a function of the condition bound `κ(λ)` of each solve
    /// (`super::lambda::search_cg_tolerance` during a λ search), never below
    /// [`cg_tolerance`](Self::cg_tolerance); `None` solves to `cg_tolerance` again.
    pub fn set_cg_tolerance_rule(&mut self, rule: Option<fn(f64) -> f64>) {
        self.cg_tolerance_rule = rule;
    }

    /// The rule set by [`set_cg_tolerance_rule`](Self::set_cg_tolerance_rule).
    pub fn cg_tolerance_rule(&self) -> Option<fn(f64) -> f64> {
        self.cg_tolerance_rule
    }

    /// The squared data weights `ω_i²`.
    pub fn weights2(&self) -> &[f64] {
        &self.weights2
    }

    /// `Σ_{i free} ω_i² ‖x_i − p_i‖²` of `x` (`s` columns of `n`).
    pub fn sse(&self, x: &[Vec<f64>]) -> f64 {
        self.free
            .iter()
            .map(|&i| {
                let i = i as usize;
                self.weights2[i] * (0..self.dims()).map(|c| (x[c][i] - self.data[c][i]).powi(2)).sum::<f64>()
            })
            .sum()
    }

    /// Measures the normal part of the deviation from now on, along the normals of the result:
    /// for a solution `X`, the normal axes of point `i` are the `codimension` smallest principal
    /// axes of its neighbours in `stencil` (the rows' columns, usually the Laplacian's) at their
    /// positions in `X` (`super::frames`). The result's normals, not the data's: where the noise
    /// exceeds the spacing, the data's local normals are noise themselves and see only a
    /// fraction of the deviation across the surface, while the smoothed surface's are what the
    /// deviation is measured against.
    ///
    /// # Errors
    /// [`SmoothError::LengthMismatch`] for a stencil of the wrong size.
    pub fn measure_normal(&mut self, stencil: CsrMatrix, codimension: usize) -> Result<(), SmoothError> {
        if stencil.rows() != self.n {
            return Err(SmoothError::LengthMismatch {
                what: "normal stencil rows",
                expected: self.n,
                found: stencil.rows(),
            });
        }
        self.normal_measure = Some((stencil, codimension.max(1)));
        Ok(())
    }

    /// The normal part of the SSE of `x` (see [`TikhonovSolution::normal_sse`]), when measured.
    pub fn normal_sse(&self, x: &[Vec<f64>]) -> Option<f64> {
        use rayon::prelude::*;
        let (stencil, codimension) = self.normal_measure.as_ref()?;
        let s = self.dims();
        // One parallel pass, the axes of each point found where they are used; fixed-size
        // blocks summed in order, so the bits do not depend on the thread count.
        let blocks: Vec<f64> = self
            .free
            .par_chunks(4096)
            .map(|block| {
                block
                    .iter()
                    .map(|&i| {
                        let i = i as usize;
                        let mut d = [0.0; 3];
                        for (c, v) in d.iter_mut().enumerate().take(s) {
                            *v = x[c][i] - self.data[c][i];
                        }
                        let e = match super::frames::axes_of(stencil, x, i) {
                            Some(a) => a
                                .iter()
                                .take(*codimension)
                                .map(|v| (0..s).map(|c| v[c] * d[c]).sum::<f64>().powi(2))
                                .sum(),
                            None => d.iter().map(|v| v * v).sum::<f64>(),
                        };
                        self.weights2[i] * e
                    })
                    .sum::<f64>()
            })
            .collect();
        Some(blocks.iter().sum())
    }

    /// `Σ_{i free} ‖(L X)_i‖²` of `x` (`s` columns of `n`).
    pub fn roughness(&self, x: &[Vec<f64>]) -> f64 {
        let mut total = 0.0;
        for (c, column) in x.iter().enumerate().take(self.dims()) {
            let xf: Vec<f64> = self.free.iter().map(|&i| column[i as usize] - self.offset[c]).collect();
            let lx = self.lap_ff.mul_vec(&xf);
            total += lx.iter().zip(&self.fixed_part[c]).map(|(a, b)| (a + b) * (a + b)).sum::<f64>();
        }
        total
    }

    /// Full columns from free unknowns in shifted values (fixed points at their values).
    pub(super) fn expand(&self, free_values: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        free_values
            .into_iter()
            .enumerate()
            .map(|(c, xf)| {
                let mut column = self.data[c].clone();
                for (f, v) in xf.into_iter().enumerate() {
                    column[self.free[f] as usize] = v + self.offset[c];
                }
                column
            })
            .collect()
    }

    /// `Ω_F²` as a diagonal matrix.
    fn free_weights_matrix(&self) -> CsrMatrix {
        CsrMatrix::from_diagonal(&self.free.iter().map(|&i| self.weights2[i as usize]).collect::<Vec<_>>())
    }

    /// Whether λ's CG is preconditioned by multigrid: asked for, or automatically for a badly
    /// conditioned system that is large enough.
    fn use_multigrid(&self, lambda: f64) -> bool {
        match self.solver {
            SmoothSolver::Multigrid => true,
            SmoothSolver::Auto => {
                self.free.len() >= MULTIGRID_MIN_SIZE && self.condition_bound(lambda) > MULTIGRID_KAPPA
            }
            _ => false,
        }
    }

    /// Levels and unknowns per level of the multigrid hierarchy, once built.
    pub fn multigrid_sizes(&self) -> Option<Vec<usize>> {
        self.multigrid.as_ref().map(MultigridHierarchy::sizes)
    }

    /// `Ω_F² + λ M`, on `M`'s pattern.
    pub fn system_matrix(&self, lambda: f64) -> CsrMatrix {
        let (gram, diagonal) = self.gram_with_diagonal();
        let mut a = gram.clone();
        a.values.iter_mut().for_each(|v| *v *= lambda);
        for (f, &at) in diagonal.iter().enumerate() {
            a.values[at] += self.weights2[self.free[f] as usize];
        }
        a
    }

    /// The shifted free data `p_F − offset`, per column.
    fn free_data(&self) -> Vec<Vec<f64>> {
        (0..self.dims())
            .map(|c| self.free.iter().map(|&i| self.data[c][i as usize] - self.offset[c]).collect())
            .collect()
    }

    /// The right-hand sides `Ω_F² p_F − λ L_FFᵀ L_FC x_C` of the system for the positions.
    fn position_right_hand_sides(&self, lambda: f64, free_data: &[Vec<f64>]) -> Vec<Vec<f64>> {
        free_data
            .iter()
            .zip(&self.coupling)
            .map(|(p, coupling)| {
                p.iter()
                    .zip(coupling)
                    .zip(&self.free)
                    .map(|((p, b), &i)| self.weights2[i as usize] * p - lambda * b)
                    .collect()
            })
            .collect()
    }

    /// The right-hand sides of the system for the deviation `D = X_F − P_F`:
    /// `(Ω_F² + λM) D = −λ (M p_F + L_FFᵀ L_FC x_C)`. Solving for the deviation rather than the
    /// positions makes the solvers' relative accuracy relative to the smoothing's own size: a
    /// CG stopped at a residual of 1e-7 of the positions' right-hand side would be off by 1e-7
    /// of the coordinates (the offset of two clusters 10⁴ apart), far more than a light
    /// smoothing moves anything.
    fn deviation_right_hand_sides(&self, lambda: f64, free_data: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let refs: Vec<&[f64]> = free_data.iter().map(Vec::as_slice).collect();
        let lp = self.lap_ff.mul_vecs(&refs);
        let lp: Vec<&[f64]> = lp.iter().map(Vec::as_slice).collect();
        let mp = self.lap_ff_t.mul_vecs(&lp);
        mp.into_iter()
            .zip(&self.coupling)
            .map(|(mp, coupling)| mp.iter().zip(coupling).map(|(a, b)| -lambda * (a + b)).collect())
            .collect()
    }

    /// The start vectors of the SSE model (`super::quadrature`): per data column,
    /// `g = Ω_F⁻¹ (M p_F + L_FFᵀ L_FC x_C)`.
    pub(super) fn quadrature_start_vectors(&self) -> Vec<Vec<f64>> {
        let free_data = self.free_data();
        self.deviation_right_hand_sides(1.0, &free_data)
            .into_iter()
            .map(|r| r.iter().zip(&self.free).map(|(v, &i)| -v / self.weights2[i as usize].sqrt()).collect())
            .collect()
    }

    /// `K q = Ω_F⁻¹ L_FFᵀ L_FF Ω_F⁻¹ q` for every vector (`super::quadrature`).
    pub(super) fn apply_scaled_gram(&self, qs: &[&[f64]]) -> Vec<Vec<f64>> {
        let inv: Vec<f64> = self.free.iter().map(|&i| 1.0 / self.weights2[i as usize].sqrt()).collect();
        let scaled: Vec<Vec<f64>> = qs.iter().map(|q| q.iter().zip(&inv).map(|(a, b)| a * b).collect()).collect();
        let refs: Vec<&[f64]> = scaled.iter().map(Vec::as_slice).collect();
        let lq = self.lap_ff.mul_vecs(&refs);
        let refs: Vec<&[f64]> = lq.iter().map(Vec::as_slice).collect();
        let mut out = self.lap_ff_t.mul_vecs(&refs);
        for column in out.iter_mut() {
            column.iter_mut().zip(&inv).for_each(|(v, b)| *v *= b);
        }
        out
    }

    /// The bound `κ₂(Ω_F² + λM) ≤ (max ω² + λ ‖L_FF‖₁ ‖L_FF‖∞) / min ω²` (ALGORITHMS.md §9.6).
    pub fn condition_bound(&self, lambda: f64) -> f64 {
        let (lo, hi) = self
            .free
            .iter()
            .map(|&i| self.weights2[i as usize])
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), w| (lo.min(w), hi.max(w)));
        if self.free.is_empty() {
            return 1.0;
        }
        (hi + lambda * self.sigma2_bound) / lo
    }

    /// Whether λ is solved by CG (module docs): asked for; or, automatically, when the
    /// condition bound is small enough that CG beats a factorization (measured: the crossover
    /// grows with the size, about `κ = n/80`, never below 200), or when the factor does not fit
    /// the memory budget.
    fn use_cg(&mut self, lambda: f64) -> Result<bool, SmoothError> {
        match self.solver {
            SmoothSolver::ConjugateGradient | SmoothSolver::Multigrid => return Ok(true),
            SmoothSolver::Auto if self.condition_bound(lambda) <= CG_KAPPA.max(self.free.len() as f64 / 80.0) => {
                return Ok(true)
            }
            _ => {}
        }
        if self.symbolic.is_none() {
            let symbolic = CholeskySymbolic::analyse(self.gram()).map_err(SmoothError::Direct)?;
            let bytes = symbolic.factor_nonzeros().saturating_mul(FACTOR_ENTRY_BYTES);
            let budget = self.memory_budget.unwrap_or_else(crate::linalg::solve::default_budget);
            self.factor_too_big = bytes > budget;
            self.symbolic = Some(symbolic);
        }
        Ok(self.solver == SmoothSolver::Auto && self.factor_too_big)
    }

    /// The CG tolerance of a solve at `λ` (the rule's, if set, never below `cg_tolerance`).
    fn cg_tolerance_at(&self, lambda: f64) -> f64 {
        self.cg_tolerance_rule
            .map_or(self.cg_tolerance, |rule| rule(self.condition_bound(lambda)).max(self.cg_tolerance))
    }

    /// Whether `λ` would be solved by a factorization (not CG). A failed symbolic analysis
    /// counts as not (the solve then reports it).
    pub(super) fn solves_directly(&mut self, lambda: f64) -> bool {
        self.use_cg(lambda).is_ok_and(|cg| !cg)
    }

    /// Solves for one `λ ≥ 0` (`f64::INFINITY` gives the exact limit).
    ///
    /// # Errors
    /// [`SmoothError::BadLambda`] for a negative or NaN λ; a failed factorization or a CG run that
    /// does not converge; for λ = ∞ the errors of the limit (`super::limit`).
    pub fn solve(&mut self, lambda: f64) -> Result<TikhonovSolution, SmoothError> {
        let start = Instant::now();
        if lambda.is_nan() || lambda < 0.0 {
            return Err(SmoothError::BadLambda { lambda });
        }
        if lambda == f64::INFINITY {
            let x = limit::limit(self)?;
            return Ok(self.solution(lambda, x, SolveMethod::Limit, Vec::new(), start));
        }
        if lambda == 0.0 || self.free.is_empty() {
            let x = self.data.clone();
            return Ok(self.solution(lambda, x, SolveMethod::Data, Vec::new(), start));
        }
        let cg = self.use_cg(lambda)?;
        let free_data = self.free_data();
        let (xf, method, iterations) = if cg {
            // CG solves for the deviation (module docs), warm-started from the last one.
            let rhs = self.deviation_right_hand_sides(lambda, &free_data);
            let params = IterativeParams {
                tolerance: self.cg_tolerance_at(lambda),
                max_iterations: Some(20 * self.free.len().max(50)),
            };
            let refs: Vec<&[f64]> = rhs.iter().map(Vec::as_slice).collect();
            let warm: Option<Vec<&[f64]>> = self.warm.as_ref().map(|w| w.iter().map(Vec::as_slice).collect());
            let free_weights2: Vec<f64> = self.free.iter().map(|&i| self.weights2[i as usize]).collect();
            let operator =
                NormalOperator { lap: &self.lap_ff, lap_t: &self.lap_ff_t, weights2: &free_weights2, lambda };
            let multigrid = self.use_multigrid(lambda);
            // Jacobi needs only the diagonal; the assembled matrix (a copy of the Gram pattern,
            // 48M entries at 1M points) is formed only for the multigrid set-up.
            let a = multigrid.then(|| self.system_matrix(lambda));
            if multigrid && self.multigrid.is_none() {
                let b = self.free_weights_matrix();
                // Surfaces and curves: the coordinates are near-null vectors of LᵀL (module docs
                // of `linalg::multigrid`); other data (signals) get the constants only.
                let free_data = self.free_data();
                let candidates: Vec<&[f64]> =
                    if self.morton { free_data.iter().map(Vec::as_slice).take(3).collect() } else { Vec::new() };
                let params = MultigridParams {
                    strength: if candidates.is_empty() {
                        MultigridParams::default().strength
                    } else {
                        CANDIDATE_STRENGTH
                    },
                    ..Default::default()
                };
                self.multigrid = Some(MultigridHierarchy::build_with_candidates(&b, self.gram(), &candidates, &params));
            }
            // The sharper smoother first; if its spectral estimate fell short (CG sees an
            // indefinite preconditioner), the always-safe Gershgorin bound; Jacobi when even
            // that cannot be set up.
            let mut preconditioned = false;
            let mut solved = None;
            if let Some(a) = &a {
                let hierarchy = self.multigrid.as_ref().expect("built above");
                for bounds in [SmootherBounds::Estimated, SmootherBounds::Gershgorin] {
                    let Some(mg) = hierarchy.at_with(lambda, a, &operator, bounds) else { continue };
                    let s = preconditioned_conjugate_gradient_block(&operator, &refs, warm.as_deref(), &params, &mg);
                    let indefinite = s.iter().any(|s| s.breakdown.is_some_and(|b| b.starts_with("r·Br")));
                    if !indefinite {
                        preconditioned = true;
                        solved = Some(s);
                        break;
                    }
                }
            }
            let solved = match solved {
                Some(solved) => solved,
                None => {
                    let diagonal: Vec<f64> =
                        self.gram_diagonal.iter().zip(&free_weights2).map(|(g, w)| w + lambda * g).collect();
                    let jacobi = Jacobi::from_diagonal(&diagonal).map_err(|_| SmoothError::NotConverged {
                        lambda,
                        iterations: 0,
                        residual: 1.0,
                    })?;
                    preconditioned_conjugate_gradient_block(&operator, &refs, warm.as_deref(), &params, &jacobi)
                }
            };
            if let Some(s) = solved.iter().find(|s| !s.converged) {
                return Err(SmoothError::NotConverged {
                    lambda,
                    iterations: s.iterations,
                    residual: s.relative_residual,
                });
            }
            let its = solved.iter().map(|s| s.iterations).collect();
            let deviations: Vec<Vec<f64>> = solved.into_iter().map(|s| s.x).collect();
            let xf =
                deviations.iter().zip(&free_data).map(|(d, p)| d.iter().zip(p).map(|(d, p)| p + d).collect()).collect();
            self.warm = Some(deviations);
            let method =
                if preconditioned { SolveMethod::MultigridConjugateGradient } else { SolveMethod::ConjugateGradient };
            (xf, method, its)
        } else {
            // Cholesky solves for the positions: refined against the true matrix, backward stable,
            // so the positions are accurate also where smoothing shrinks them to nearly nothing.
            let rhs = self.position_right_hand_sides(lambda, &free_data);
            let a = self.system_matrix(lambda);
            let symbolic = self.symbolic.as_ref().expect("use_cg analyses the pattern before choosing Cholesky");
            let factor: Cholesky = symbolic.factor(&a).map_err(SmoothError::Direct)?;
            let refs: Vec<&[f64]> = rhs.iter().map(Vec::as_slice).collect();
            (factor.solve(&a, &refs), SolveMethod::Cholesky, Vec::new())
        };
        let x = self.expand(xf);
        Ok(self.solution(lambda, x, method, iterations, start))
    }

    fn solution(
        &self,
        lambda: f64,
        x: Vec<Vec<f64>>,
        method: SolveMethod,
        iterations: Vec<usize>,
        start: Instant,
    ) -> TikhonovSolution {
        let sse = self.sse(&x);
        let normal_sse = self.normal_sse(&x);
        let roughness = self.roughness(&x);
        let seconds = start.elapsed().as_secs_f64();
        TikhonovSolution { lambda, x, sse, normal_sse, roughness, method, iterations, seconds }
    }
}

/// `Ω_F² + λ L_FFᵀ L_FF` applied through `L_FF` and its transpose, without the Gram matrix: two
/// passes over `L` (about `k + 1` entries a row for a kNN stencil) cost about half of one pass
/// over `LᵀL` (its 2-ring pattern, about `3k` entries a row).
struct NormalOperator<'a> {
    lap: &'a CsrMatrix,
    lap_t: &'a CsrMatrix,
    weights2: &'a [f64],
    lambda: f64,
}

impl LinearOperator for NormalOperator<'_> {
    fn size(&self) -> usize {
        self.weights2.len()
    }

    fn apply_block(&self, xs: &[&[f64]]) -> Vec<Vec<f64>> {
        let lx = self.lap.mul_vecs(xs);
        let lx: Vec<&[f64]> = lx.iter().map(Vec::as_slice).collect();
        let mut ys: Vec<Vec<f64>> = xs.iter().map(|_| vec![0.0; self.weights2.len()]).collect();
        let mut outs: Vec<&mut [f64]> = ys.iter_mut().map(Vec::as_mut_slice).collect();
        // The diagonal term fused into the pass over Lᵀ.
        self.lap_t.mul_vecs_map_into(&lx, &mut outs, |i, c, sum| self.weights2[i] * xs[c][i] + self.lambda * sum);
        ys
    }
}
