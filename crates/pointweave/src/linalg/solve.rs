//! One entry point for sparse square systems `A X = B`: [`solve_sparse`] picks the solver from
//! the matrix (ALGORITHMS.md §2.6, §3.5, §6.4), solves every right-hand side with one
//! factorization, and reports what it used, why, its residual and its time in a
//! [`SolverReport`].
//!
//! The automatic choice ([`SolverChoice::Auto`]), in order:
//! 1. **Symmetric with a positive diagonal and strongly diagonally dominant** (every row's
//!    off-diagonal magnitudes sum to at most half its diagonal): Jacobi-PCG. The Jacobi-scaled
//!    matrix then has its spectrum in `[1 − ρ, 1 + ρ]` with `ρ ≤ ½`, so CG converges in a few
//!    dozen iterations whatever the size, faster than any factorization (the well-conditioned
//!    systems of chapter 9 with small λ).
//! 2. **A nonsymmetric M-matrix of at least [`MULTIGRID_MIN_UNKNOWNS`] unknowns** (positive
//!    diagonal, nonpositive off-diagonal entries, rows weakly diagonally dominant: the mean value
//!    and shape-preserving convex-combination systems of chapters 3, 6 and 7): aggregation
//!    multigrid as the preconditioner of BiCGSTAB, all right-hand sides in lockstep
//!    ([`super::multigrid::MultigridHierarchy::build_single`]). Its memory is a few times the
//!    matrix's and its iterations grow slowly with the size, where an LU's memory and time grow
//!    like `n log n` and `n^1.5` (on the 1M-point disc with four holes: 5.7 s and 1.6 GB peak
//!    for the run, against 20.3 s and 4.9 GB with LU; `meshless_solvers` bench: 0.41 s against
//!    0.64 s at 50k, 13.2 s against 27.5 s at 1M in a scanner's random numbering). A multigrid
//!    solve that fails (a coarse level without a usable factor, or no convergence within 400
//!    iterations) falls back to rules 3 and 4 and says so in the reason. Symmetric M-matrices
//!    keep the Cholesky factor: on the same 1M pattern it took 9.9 s against multigrid-CG's
//!    14.1 s (the smoothed prolongators' Galerkin products dominate in a random numbering);
//!    [`SolverChoice::Multigrid`] can be asked for.
//! 3. **Symmetric with a positive diagonal** (uniform, reciprocal and cotangent weights on a
//!    symmetric stencil, before row normalization; normal equations): sparse Cholesky with an
//!    AMD ordering, if its factor (known exactly from the symbolic analysis, before any numeric
//!    work) fits in the memory budget; else Jacobi-PCG. A Cholesky that meets a non-positive pivot
//!    falls back to LU and says so. "Symmetric" allows a relative defect of
//!    [`SYMMETRY_TOLERANCE`] (cotangent weights computed from each end of an edge differ in the
//!    last bits); the direct solve is refined against the true matrix, so the residual reported
//!    is that of `A` itself.
//! 4. **Otherwise** (mean value and shape-preserving weights; kNN stencils): sparse LU with
//!    COLAMD and partial pivoting if its estimated factors fit the budget (estimate: twice the
//!    Cholesky factor of the symmetrized pattern, times 1.5 for COLAMD's weaker ordering); else
//!    Jacobi-BiCGSTAB, the low-memory fallback.
//!
//! Direct solutions are accepted when their backward error after refinement is at most
//! [`SolverParams::direct_backward_limit`]; a larger one means the matrix is numerically
//! singular in double precision and is an error, as is an iterative solve that does not reach
//! its tolerance. The memory budget defaults to half the memory the system reports available.

use std::time::Instant;

use rayon::prelude::*;

use super::direct::{CholeskySymbolic, DirectError, FillOrdering, LuFactor};
use super::krylov::{
    bicgstab, bicgstab_block_preconditioned, conjugate_gradient, norm, preconditioned_conjugate_gradient_block,
    residual, IterativeParams, LinearOperator,
};
use super::multigrid::{MultigridHierarchy, MultigridParams, SmootherBounds};
use super::single_precision::SinglePrecisionCsr;
use super::CsrMatrix;

/// Largest relative difference `|a_ij − a_ji| / max(|a_ij|, |a_ji|)` still called symmetric.
pub const SYMMETRY_TOLERANCE: f64 = 1e-12;

/// Bytes per stored factor entry: the value and its row index.
const FACTOR_ENTRY_BYTES: usize = 12;

/// Which solver to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverChoice {
    /// Choose from the matrix (module docs). The default.
    #[default]
    Auto,
    /// Sparse Cholesky (symmetric positive definite matrices only).
    Cholesky,
    /// Sparse LU.
    Lu,
    /// Jacobi-preconditioned conjugate gradients (symmetric positive definite matrices only).
    ConjugateGradient,
    /// Jacobi-preconditioned BiCGSTAB.
    Bicgstab,
    /// Aggregation multigrid as the preconditioner of conjugate gradients (symmetric matrices)
    /// or BiCGSTAB (the others); for M-matrices such as convex-combination systems
    /// ([`super::multigrid::MultigridHierarchy::build_single`]).
    Multigrid,
}

impl SolverChoice {
    /// The name used in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SolverChoice::Auto => "auto",
            SolverChoice::Cholesky => "cholesky",
            SolverChoice::Lu => "lu",
            SolverChoice::ConjugateGradient => "cg",
            SolverChoice::Bicgstab => "bicgstab",
            SolverChoice::Multigrid => "multigrid",
        }
    }
}

/// Parameters of [`solve_sparse`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverParams {
    /// The solver; default [`SolverChoice::Auto`].
    pub choice: SolverChoice,
    /// Stopping rule of the iterative solvers (default: relative residual `1e-10`).
    pub iterative: IterativeParams,
    /// Largest accepted backward error ([`SolverReport::backward_error`]) of a direct solve
    /// after refinement. Default `1e-10`, a million times the round-off of a stable solve.
    pub direct_backward_limit: f64,
    /// Fill-reducing ordering of a Cholesky factor (default AMD).
    pub ordering: FillOrdering,
    /// Memory budget of a direct factor in bytes; `None` (the default) is half the available
    /// memory (4 GiB where the system does not say).
    pub memory_budget: Option<usize>,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            choice: SolverChoice::Auto,
            iterative: IterativeParams::default(),
            direct_backward_limit: 1e-10,
            ordering: FillOrdering::Amd,
            memory_budget: None,
        }
    }
}

/// Why a sparse solve failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A direct factorization failed.
    #[error("{method}: {source}")]
    Direct {
        /// The method.
        method: &'static str,
        /// What failed.
        source: DirectError,
    },
    /// A solver for symmetric matrices was asked for a nonsymmetric one.
    #[error("{method} needs a symmetric matrix; row {row} differs from its column")]
    NotSymmetric {
        /// The method.
        method: &'static str,
        /// A row that differs from its column.
        row: usize,
    },
    /// A direct solve's backward error stayed above the limit after refinement: the matrix is
    /// numerically singular in double precision.
    #[error("{method}: backward error {backward_error:e} after refinement; the matrix is numerically singular")]
    Inaccurate {
        /// The method.
        method: &'static str,
        /// The backward error reached.
        backward_error: f64,
    },
    /// An iterative solve did not reach its tolerance.
    #[error("{method} stopped at relative residual {residual:e} after {iterations} iterations ({reason})")]
    NotConverged {
        /// The method.
        method: &'static str,
        /// Relative residual reached.
        residual: f64,
        /// Iterations done.
        iterations: usize,
        /// Why it stopped.
        reason: &'static str,
    },
    /// A right-hand side or initial guess has the wrong length, or the matrix is not square.
    #[error("the system is {rows} x {cols} but a vector has length {len}")]
    Dimensions {
        /// Rows of the matrix.
        rows: usize,
        /// Columns of the matrix.
        cols: usize,
        /// The offending length.
        len: usize,
    },
}

/// What a solve used and reached.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SolverReport {
    /// The solver that produced the solution.
    pub method: SolverChoice,
    /// Why it was chosen (and what was tried before it, if anything).
    pub reason: String,
    /// Unknowns.
    pub unknowns: usize,
    /// Stored entries of the matrix.
    pub nonzeros: usize,
    /// Stored entries of the Cholesky factor, when Cholesky was analysed.
    pub factor_nonzeros: Option<usize>,
    /// Iterations per nonzero right-hand side (empty for a direct solve; an all-zero right-hand
    /// side is not solved: its solution is 0).
    pub iterations: Vec<usize>,
    /// The largest relative residual `‖b − A x‖ / ‖b‖` over the right-hand sides.
    pub relative_residual: f64,
    /// The largest normwise backward error `‖b − A x‖∞ / (‖A‖∞ ‖x‖∞ + ‖b‖∞)`: the relative
    /// change of the data that `x` solves exactly. A stable direct solve gives a few units of
    /// round-off (about 1e-16) whatever the condition number, where the relative residual can be
    /// as large as round-off times the condition number.
    pub backward_error: f64,
    /// Analysis and factorization time, seconds.
    pub factor_seconds: f64,
    /// Solve time (triangular solves and refinement, or the iterations), seconds.
    pub solve_seconds: f64,
}

/// Solutions with their report.
#[derive(Clone, Debug, PartialEq)]
pub struct SparseSolution {
    /// One solution per right-hand side.
    pub x: Vec<Vec<f64>>,
    /// What was used.
    pub report: SolverReport,
}

/// Half the available memory in bytes (Linux `MemAvailable`), or 4 GiB.
pub(crate) fn default_budget() -> usize {
    let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("MemAvailable:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<usize>().ok())
            .map(|kb| kb.saturating_mul(1024))
    });
    available.map_or(4 << 30, |b| b / 2)
}

/// The first row that differs from its column by more than [`SYMMETRY_TOLERANCE`].
pub(crate) fn asymmetric_row(a: &CsrMatrix) -> Option<usize> {
    (0..a.rows()).into_par_iter().with_min_len(4096).find_first(|&i| {
        let (cols, vals) = a.row(i);
        cols.iter().zip(vals).any(|(&j, &v)| {
            let (jc, jv) = a.row(j as usize);
            let w = jc.binary_search(&(i as u32)).map_or(0.0, |p| jv[p]);
            (v - w).abs() > SYMMETRY_TOLERANCE * v.abs().max(w.abs())
        })
    })
}

/// `max_i Σ_{j≠i} |a_ij| / a_ii`, or `None` when a diagonal entry is not positive.
fn jacobi_ratio(a: &CsrMatrix) -> Option<f64> {
    let mut worst = 0.0f64;
    for i in 0..a.rows() {
        let (cols, vals) = a.row(i);
        let mut diag = 0.0;
        let mut off = 0.0;
        for (&j, &v) in cols.iter().zip(vals) {
            if j as usize == i {
                diag = v;
            } else {
                off += v.abs();
            }
        }
        if diag <= 0.0 || !diag.is_finite() {
            return None;
        }
        worst = worst.max(off / diag);
    }
    Some(worst)
}

/// Whether `a` is an M-matrix of the convex-combination kind: every diagonal entry positive and
/// finite, every off-diagonal entry nonpositive, and every row weakly diagonally dominant
/// (off-diagonal magnitudes summing to at most the diagonal, up to round-off).
fn is_weakly_dominant_m_matrix(a: &CsrMatrix) -> bool {
    (0..a.rows()).into_par_iter().with_min_len(4096).all(|i| {
        let (cols, vals) = a.row(i);
        let (mut diag, mut off) = (0.0, 0.0);
        for (&j, &v) in cols.iter().zip(vals) {
            if j as usize == i {
                diag += v;
            } else if v > 0.0 || !v.is_finite() {
                return false;
            } else {
                off -= v;
            }
        }
        diag > 0.0 && diag.is_finite() && off <= diag * (1.0 + 1e-9)
    })
}

/// `direct` when `bytes` fit in `budget`, else `fallback`, with the reason.
fn by_budget(
    what: &str,
    bytes: usize,
    budget: usize,
    direct: SolverChoice,
    fallback: SolverChoice,
) -> (SolverChoice, String) {
    if bytes <= budget {
        (direct, format!("{what} {} MB fit", bytes >> 20))
    } else {
        (fallback, format!("{what} {} MB exceed the {} MB budget", bytes >> 20, budget >> 20))
    }
}

/// The pattern of `A + Aᵀ` (values 1) for a fill estimate.
fn symmetrized_pattern(a: &CsrMatrix) -> CsrMatrix {
    let n = a.rows();
    let mut rows: Vec<Vec<(u32, f64)>> = (0..n).map(|i| vec![(i as u32, 1.0)]).collect();
    for i in 0..n {
        for &j in a.row(i).0 {
            rows[i].push((j, 1.0));
            rows[j as usize].push((i as u32, 1.0));
        }
    }
    CsrMatrix::from_rows(n, rows).expect("columns are in range")
}

/// The largest relative residual and the largest backward error over the solutions.
fn residuals(a: &CsrMatrix, x: &[Vec<f64>], rhs: &[&[f64]]) -> (f64, f64) {
    let a_norm = a.norm_inf();
    x.iter().zip(rhs).fold((0.0, 0.0), |(rel, back), (x, b)| {
        let r = residual(a, x, b);
        let bn = norm(b);
        let rn = norm(&r);
        let relative = if bn == 0.0 { rn } else { rn / bn };
        let backward = super::sparse::backward_error(a_norm, x, b, &r);
        // NaN must not be folded away.
        let worst = |m: f64, v: f64| if v.is_nan() || m.is_nan() { f64::NAN } else { m.max(v) };
        (worst(rel, relative), worst(back, backward))
    })
}

/// Fewest unknowns for which the automatic choice takes [`SolverChoice::Multigrid`] for a
/// nonsymmetric M-matrix. Measured on the meshless systems of the disc height field (`meshless_solvers`
/// bench, benches/README.md): below this a sparse LU or Cholesky is as fast and exact.
pub const MULTIGRID_MIN_UNKNOWNS: usize = 50_000;

/// Degree of the multigrid smoother for a nonsymmetric M-matrix: 1, one Jacobi step (damped by
/// 0.97) before and after the coarse correction. Measured on the 1M-point disc with four holes
/// (`benches/compare_mesh.py`, 939,105 unknowns, BiCGSTAB to 1e-12, 2 threads): degree 1 took
/// 42 + 39 iterations in 6.1 s, 3 took 48 + 47 in 13.6 s, 4 took 25 + 27 in 9.7 s, 6 took
/// 20 + 19 in 9.9 s. The cycle's cost is its passes over memory, and one sweep is the cheapest
/// per unit of error removed.
const NONSYMMETRIC_SMOOTHER_DEGREE: usize = 1;

/// Iterations at most of a multigrid-preconditioned solve (the measured ones take 15–50).
const MULTIGRID_MAX_ITERATIONS: usize = 400;

/// A converged multigrid solve.
struct MultigridOutcome {
    x: Vec<Vec<f64>>,
    iterations: Vec<usize>,
    setup_seconds: f64,
}

/// Why a multigrid solve gave up.
#[derive(Clone, Copy, Debug)]
struct MultigridFailure {
    residual: f64,
    iterations: usize,
    reason: &'static str,
}

impl std::fmt::Display for MultigridFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at relative residual {:e} after {} iterations", self.reason, self.residual, self.iterations)
    }
}

/// Aggregation multigrid (`MultigridHierarchy::build_single`) as the preconditioner of block CG
/// (symmetric) or of BiCGSTAB with all columns in lockstep: the solutions, the iterations per
/// column and the set-up time.
fn multigrid_solve(
    a: &CsrMatrix,
    rhs: &[&[f64]],
    x0: Option<Vec<&[f64]>>,
    symmetric: bool,
    params: &SolverParams,
) -> Result<MultigridOutcome, MultigridFailure> {
    let start = Instant::now();
    let smoother_degree =
        if symmetric { MultigridParams::default().smoother_degree } else { NONSYMMETRIC_SMOOTHER_DEGREE };
    let hierarchy =
        MultigridHierarchy::build_single(a, &MultigridParams { smoother_degree, ..MultigridParams::default() });
    let failure = |reason| MultigridFailure { residual: f64::NAN, iterations: 0, reason };
    // The nonsymmetric cycle reads the fine matrix with its values in f32 (`single_precision`):
    // a fixed linear preconditioner a third cheaper to apply; BiCGSTAB keeps the exact matrix.
    // Values f32 cannot hold keep the f64 matrix.
    let single = if symmetric { None } else { SinglePrecisionCsr::new(a) };
    let fine: &dyn LinearOperator = match &single {
        Some(s) => s,
        None => a,
    };
    let cycle = hierarchy
        .at_with(0.0, a, fine, SmootherBounds::Estimated)
        .ok_or(failure("no usable coarse factor or diagonal"))?;
    let setup = start.elapsed().as_secs_f64();
    // A cycle that does not work shows in the first hundreds of iterations; the fallback then
    // takes over instead of the default limit of 2n.
    let limit = params.iterative.max_iterations.unwrap_or(MULTIGRID_MAX_ITERATIONS).min(MULTIGRID_MAX_ITERATIONS);
    let iterative = IterativeParams { max_iterations: Some(limit), ..params.iterative };
    let solutions = if symmetric {
        preconditioned_conjugate_gradient_block(a, rhs, x0.as_deref(), &iterative, &cycle)
    } else {
        bicgstab_block_preconditioned(a, rhs, x0.as_deref(), &cycle, &iterative)
    };
    let mut xs = Vec::with_capacity(solutions.len());
    let mut iterations = Vec::with_capacity(solutions.len());
    for s in solutions {
        if !s.converged {
            return Err(MultigridFailure {
                residual: s.relative_residual,
                iterations: s.iterations,
                reason: s.breakdown.unwrap_or("tolerance not reached"),
            });
        }
        iterations.push(s.iterations);
        xs.push(s.x);
    }
    Ok(MultigridOutcome { x: xs, iterations, setup_seconds: setup })
}

/// The automatic choice among the direct solvers and their low-memory Krylov fallbacks (module
/// docs, rules 3 and 4): the method, the reason, the Cholesky factor's size and its symbolic
/// analysis when that is the choice.
fn direct_choice(
    a: &CsrMatrix,
    asymmetric: bool,
    params: &SolverParams,
    budget: usize,
) -> Result<(SolverChoice, String, Option<usize>, Option<CholeskySymbolic>), SolveError> {
    let n = a.rows();
    let positive_diagonal = (0..n).all(|i| {
        let d = a.get(i, i);
        d > 0.0 && d.is_finite()
    });
    if !asymmetric && positive_diagonal {
        let s = CholeskySymbolic::analyse_with(a, params.ordering)
            .map_err(|source| SolveError::Direct { method: "cholesky", source })?;
        let bytes = s.factor_nonzeros().saturating_mul(FACTOR_ENTRY_BYTES);
        let nonzeros = s.factor_nonzeros();
        let (choice, reason) = by_budget(
            "symmetric, positive diagonal; factor",
            bytes,
            budget,
            SolverChoice::Cholesky,
            SolverChoice::ConjugateGradient,
        );
        let symbolic = (choice == SolverChoice::Cholesky).then_some(s);
        return Ok((choice, reason, Some(nonzeros), symbolic));
    }
    let p = if (0..n).all(|i| a.row(i).0.binary_search(&(i as u32)).is_ok()) && !asymmetric {
        a.clone()
    } else {
        symmetrized_pattern(a)
    };
    let estimate = CholeskySymbolic::analyse_with(&p, params.ordering)
        .map(|s| s.factor_nonzeros().saturating_mul(3))
        .map_err(|source| SolveError::Direct { method: "lu", source })?;
    let bytes = estimate.saturating_mul(FACTOR_ENTRY_BYTES);
    let what = if asymmetric {
        "nonsymmetric; estimated LU factors"
    } else {
        "symmetric without a positive diagonal; estimated LU factors"
    };
    let (choice, reason) = by_budget(what, bytes, budget, SolverChoice::Lu, SolverChoice::Bicgstab);
    Ok((choice, reason, None, None))
}

/// Solves `A x = b` for every `b` in `rhs` with the solver of `params` (module docs);
/// `x0` gives initial guesses for the iterative solvers (ignored by the direct ones).
///
/// # Errors
/// [`SolveError`]: wrong dimensions, a failed factorization (singular, indefinite for Cholesky,
/// out of memory), a symmetric-only solver asked for a nonsymmetric matrix, or a solve that
/// does not reach its tolerance.
pub fn solve_sparse(
    a: &CsrMatrix,
    rhs: &[&[f64]],
    x0: Option<&[&[f64]]>,
    params: &SolverParams,
) -> Result<SparseSolution, SolveError> {
    let n = a.rows();
    let bad_len = |len| SolveError::Dimensions { rows: n, cols: a.cols, len };
    if a.cols != n {
        return Err(bad_len(a.cols));
    }
    if let Some(b) = rhs.iter().find(|b| b.len() != n) {
        return Err(bad_len(b.len()));
    }
    if let Some(x0) = x0 {
        if x0.len() != rhs.len() {
            return Err(bad_len(x0.len()));
        }
        if let Some(x) = x0.iter().find(|x| x.len() != n) {
            return Err(bad_len(x.len()));
        }
    }
    let start = Instant::now();
    // An all-zero right-hand side has the solution 0 (the matrix is nonsingular, or the solve
    // fails on the others or in the factorization): only the others are solved.
    let active: Vec<usize> = (0..rhs.len()).filter(|&c| rhs[c].iter().any(|&v| v != 0.0)).collect();
    let all_rhs = rhs;
    let rhs: Vec<&[f64]> = active.iter().map(|&c| all_rhs[c]).collect();
    let rhs = rhs.as_slice();
    let budget = params.memory_budget.unwrap_or_else(default_budget);
    let asymmetric = asymmetric_row(a);
    let ratio = if asymmetric.is_none() { jacobi_ratio(a) } else { None };
    let mut report = SolverReport {
        method: params.choice,
        reason: String::new(),
        unknowns: n,
        nonzeros: a.nnz(),
        factor_nonzeros: None,
        iterations: Vec::new(),
        relative_residual: 0.0,
        backward_error: 0.0,
        factor_seconds: 0.0,
        solve_seconds: 0.0,
    };
    let needs_symmetric = |method: SolverChoice| match asymmetric {
        Some(row) => Err(SolveError::NotSymmetric { method: method.name(), row }),
        None => Ok(()),
    };
    let mut choice = params.choice;
    let mut symbolic = None;
    match params.choice {
        SolverChoice::Auto => match (asymmetric, ratio) {
            (None, Some(rho)) if rho <= 0.5 => {
                choice = SolverChoice::ConjugateGradient;
                report.reason =
                    format!("symmetric and strongly diagonally dominant (off-diagonal/diagonal ≤ {rho:.3})");
            }
            (Some(_), _) if n >= MULTIGRID_MIN_UNKNOWNS && is_weakly_dominant_m_matrix(a) => {
                choice = SolverChoice::Multigrid;
                report.reason = format!("nonsymmetric M-matrix of {n} ≥ {MULTIGRID_MIN_UNKNOWNS} unknowns");
            }
            _ => {
                let direct = direct_choice(a, asymmetric.is_some(), params, budget)?;
                (choice, report.reason, report.factor_nonzeros, symbolic) = direct;
            }
        },
        forced => {
            if matches!(forced, SolverChoice::Cholesky | SolverChoice::ConjugateGradient) {
                needs_symmetric(forced)?;
            }
            report.reason = "asked for".into();
        }
    }
    let direct_failure = |method: SolverChoice, source| SolveError::Direct { method: method.name(), source };
    let x = loop {
        report.method = choice;
        match choice {
            SolverChoice::Cholesky => {
                let s = match symbolic.take() {
                    Some(s) => s,
                    None => {
                        CholeskySymbolic::analyse_with(a, params.ordering).map_err(|e| direct_failure(choice, e))?
                    }
                };
                report.factor_nonzeros = Some(s.factor_nonzeros());
                match s.factor(a) {
                    Ok(f) => {
                        report.factor_seconds = start.elapsed().as_secs_f64();
                        break if rhs.is_empty() { Vec::new() } else { f.solve(a, rhs) };
                    }
                    Err(DirectError::NotPositiveDefinite { pivot }) if params.choice == SolverChoice::Auto => {
                        report.reason.push_str(&format!("; Cholesky pivot {pivot} not positive, so LU"));
                        choice = SolverChoice::Lu;
                    }
                    Err(e) => return Err(direct_failure(choice, e)),
                }
            }
            SolverChoice::Lu => {
                let f = LuFactor::factor(a).map_err(|e| direct_failure(choice, e))?;
                report.factor_seconds = start.elapsed().as_secs_f64();
                break if rhs.is_empty() { Vec::new() } else { f.solve(a, rhs) };
            }
            SolverChoice::ConjugateGradient | SolverChoice::Bicgstab => {
                report.factor_seconds = start.elapsed().as_secs_f64();
                let mut xs = Vec::with_capacity(rhs.len());
                for (c, b) in rhs.iter().enumerate() {
                    let guess = x0.map(|x| x[active[c]]);
                    let s = if choice == SolverChoice::Bicgstab {
                        bicgstab(a, b, guess, &params.iterative)
                    } else {
                        conjugate_gradient(a, b, guess, &params.iterative)
                    };
                    if !s.converged {
                        return Err(SolveError::NotConverged {
                            method: choice.name(),
                            residual: s.relative_residual,
                            iterations: s.iterations,
                            reason: s.breakdown.unwrap_or("tolerance not reached"),
                        });
                    }
                    report.iterations.push(s.iterations);
                    xs.push(s.x);
                }
                break xs;
            }
            SolverChoice::Multigrid => match multigrid_solve(
                a,
                rhs,
                x0.map(|x| active.iter().map(|&c| x[c]).collect()),
                asymmetric.is_none(),
                params,
            ) {
                Ok(outcome) => {
                    report.factor_seconds = outcome.setup_seconds;
                    report.iterations = outcome.iterations;
                    break outcome.x;
                }
                Err(why) if params.choice == SolverChoice::Auto => {
                    let direct = direct_choice(a, asymmetric.is_some(), params, budget)?;
                    (choice, report.reason, report.factor_nonzeros, symbolic) = direct;
                    report.reason = format!("multigrid failed ({why}), so {}: {}", choice.name(), report.reason);
                }
                Err(why) => {
                    return Err(SolveError::NotConverged {
                        method: choice.name(),
                        residual: why.residual,
                        iterations: why.iterations,
                        reason: why.reason,
                    })
                }
            },
            SolverChoice::Auto => unreachable!("auto was resolved above"),
        }
    };
    (report.relative_residual, report.backward_error) = residuals(a, &x, rhs);
    let mut solved = x.into_iter();
    let x: Vec<Vec<f64>> = (0..all_rhs.len())
        .map(|c| if active.contains(&c) { solved.next().expect("one per active") } else { vec![0.0; n] })
        .collect();
    report.solve_seconds = start.elapsed().as_secs_f64() - report.factor_seconds;
    let direct = matches!(report.method, SolverChoice::Cholesky | SolverChoice::Lu);
    if direct && (report.backward_error.is_nan() || report.backward_error > params.direct_backward_limit) {
        return Err(SolveError::Inaccurate { method: report.method.name(), backward_error: report.backward_error });
    }
    Ok(SparseSolution { x, report })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Path-graph Laplacian of `n` unknowns with both ends tied to fixed values, plus `shift`
    /// on the diagonal, optionally with upwinding (nonsymmetric).
    fn chain(n: usize, shift: f64, upwind: f64) -> CsrMatrix {
        let rows = (0..n).map(|i| {
            let mut r = vec![(i as u32, 2.0 + shift)];
            if i > 0 {
                r.push((i as u32 - 1, -1.0 - upwind));
            }
            if i + 1 < n {
                r.push((i as u32 + 1, -1.0 + upwind));
            }
            r
        });
        CsrMatrix::from_rows(n, rows.collect::<Vec<_>>()).unwrap()
    }

    fn solve(a: &CsrMatrix, choice: SolverChoice, budget: Option<usize>) -> SparseSolution {
        let b: Vec<f64> = (0..a.rows()).map(|i| ((i % 7) as f64) - 3.0).collect();
        let iterative = IterativeParams { max_iterations: Some(20_000), ..Default::default() };
        let params = SolverParams { choice, memory_budget: budget, iterative, ..Default::default() };
        solve_sparse(a, &[&b, &vec![1.0; a.rows()]], None, &params).unwrap()
    }

    #[test]
    fn auto_choice_follows_the_matrix() {
        let laplace = chain(2000, 0.0, 0.0);
        let s = solve(&laplace, SolverChoice::Auto, None);
        assert_eq!(s.report.method, SolverChoice::Cholesky, "{}", s.report.reason);
        assert!(s.report.factor_nonzeros.is_some() && s.report.iterations.is_empty());
        assert!(s.report.backward_error < 1e-15, "{}", s.report.backward_error);
        let dominant = chain(2000, 3.0, 0.0);
        let s = solve(&dominant, SolverChoice::Auto, None);
        assert_eq!(s.report.method, SolverChoice::ConjugateGradient, "{}", s.report.reason);
        let upwind = chain(2000, 0.0, 0.3);
        let s = solve(&upwind, SolverChoice::Auto, None);
        assert_eq!(s.report.method, SolverChoice::Lu, "{}", s.report.reason);
        // No memory for factors: the iterative fallbacks.
        assert_eq!(solve(&laplace, SolverChoice::Auto, Some(0)).report.method, SolverChoice::ConjugateGradient);
        assert_eq!(solve(&chain(200, 0.0, 0.3), SolverChoice::Auto, Some(0)).report.method, SolverChoice::Bicgstab);
        // An indefinite symmetric matrix: Cholesky fails, LU takes over and says so.
        let indefinite = chain(49, -1.0, 0.0); // eigenvalues 1 − 2cos(kπ/50): indefinite, not singular
        let s = solve(&indefinite, SolverChoice::Auto, None);
        assert_eq!(s.report.method, SolverChoice::Lu);
        assert!(s.report.reason.contains("not positive"), "{}", s.report.reason);
    }

    #[test]
    fn large_m_matrices_get_multigrid_with_the_direct_answer() {
        // The 5-point Dirichlet Laplacian of a 230 × 230 grid (52,900 unknowns), and for the
        // nonsymmetric one a convex-combination system on it: each directed edge's weight drawn
        // in [0.6, 1.4), the diagonal their sum (condition numbers about 2·10⁴).
        let m = 230usize;
        assert!(m * m >= MULTIGRID_MIN_UNKNOWNS);
        let grid = |random: bool| {
            let (lo, hi) = if random { (0.6, 1.4) } else { (1.0, 1.0) };
            crate::linalg::multigrid::tests::convex_system(m, 17, lo, hi)
        };
        for (a, symmetric) in [(grid(false), true), (grid(true), false)] {
            // Auto takes multigrid for the nonsymmetric one only (module docs, rule 2).
            let choice = if symmetric { SolverChoice::Multigrid } else { SolverChoice::Auto };
            let s = solve(&a, choice, None);
            assert_eq!(s.report.method, SolverChoice::Multigrid, "{}", s.report.reason);
            if !symmetric {
                assert!(s.report.reason.contains("nonsymmetric M-matrix"), "{}", s.report.reason);
            } else {
                assert_eq!(solve(&a, SolverChoice::Auto, None).report.method, SolverChoice::Cholesky);
            }
            assert!(s.report.iterations.iter().all(|&i| i <= 40), "symmetric {symmetric}: {:?}", s.report.iterations);
            let lu = solve(&a, SolverChoice::Lu, None);
            for (x, y) in lu.x.iter().zip(&s.x) {
                let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let diff = x.iter().zip(y).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                // Relative residual 1e-10 times the condition number.
                assert!(diff <= 2e-6 * scale, "difference {diff:e} at scale {scale:e}");
            }
        }
        // Not an M-matrix (a positive off-diagonal entry): the direct path.
        let mut other = grid(true);
        other.values[1] = 0.5;
        assert_ne!(solve(&other, SolverChoice::Auto, None).report.method, SolverChoice::Multigrid);
        // A multigrid solve that does not converge (one iteration allowed) falls back to LU and
        // says why; asked for explicitly, it is an error instead.
        let a = grid(true);
        let b: Vec<f64> = (0..a.rows()).map(|i| ((i % 7) as f64) - 3.0).collect();
        let one = IterativeParams { tolerance: 1e-10, max_iterations: Some(1) };
        let auto = SolverParams { iterative: one, ..Default::default() };
        let s = solve_sparse(&a, &[&b], None, &auto).unwrap();
        assert_eq!(s.report.method, SolverChoice::Lu, "{}", s.report.reason);
        assert!(s.report.reason.starts_with("multigrid failed"), "{}", s.report.reason);
        let forced = SolverParams { choice: SolverChoice::Multigrid, ..auto };
        assert!(matches!(
            solve_sparse(&a, &[&b], None, &forced),
            Err(SolveError::NotConverged { method: "multigrid", iterations: 1, .. })
        ));
    }

    #[test]
    fn lu_and_the_iterative_solvers_agree() {
        // Condition numbers about 1.6e4: a relative residual of 1e-11 (BiCGSTAB stagnates near
        // 5e-12 on the upwind one) bounds the relative error by 1.6e-7.
        for a in [chain(200, 0.0, 0.0), chain(200, 0.01, 0.2)] {
            let lu = solve(&a, SolverChoice::Lu, None);
            let params = SolverParams {
                choice: SolverChoice::Bicgstab,
                iterative: IterativeParams { tolerance: 1e-11, max_iterations: Some(20_000) },
                ..Default::default()
            };
            let b: Vec<f64> = (0..a.rows()).map(|i| ((i % 7) as f64) - 3.0).collect();
            let ones = vec![1.0; a.rows()];
            let it = solve_sparse(&a, &[&b, &ones], None, &params).unwrap();
            for (x, y) in lu.x.iter().zip(&it.x) {
                let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let diff = x.iter().zip(y).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
                assert!(diff <= 1.6e-7 * scale, "difference {diff:e} at scale {scale:e}");
            }
        }
    }

    #[test]
    fn forced_and_bad_requests_are_errors() {
        let upwind = chain(30, 0.0, 0.3);
        let b = vec![1.0; 30];
        let cholesky = SolverParams { choice: SolverChoice::Cholesky, ..Default::default() };
        assert!(matches!(solve_sparse(&upwind, &[&b], None, &cholesky), Err(SolveError::NotSymmetric { .. })));
        assert!(matches!(
            solve_sparse(&upwind, &[&b[..29]], None, &SolverParams::default()),
            Err(SolveError::Dimensions { len: 29, .. })
        ));
        let singular = CsrMatrix::from_rows(2, vec![vec![(0, 1.0), (1, 1.0)], vec![(0, 1.0), (1, 1.0)]]).unwrap();
        assert!(solve_sparse(&singular, &[&[1.0, 2.0]], None, &SolverParams::default()).is_err());
        let tiny = SolverParams {
            choice: SolverChoice::ConjugateGradient,
            iterative: IterativeParams { tolerance: 1e-14, max_iterations: Some(2) },
            ..Default::default()
        };
        let laplace = chain(300, 0.0, 0.0);
        assert!(matches!(
            solve_sparse(&laplace, &[&vec![1.0; 300]], None, &tiny),
            Err(SolveError::NotConverged { method: "cg", iterations: 2, .. })
        ));
    }
}
