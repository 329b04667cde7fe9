//! Choosing λ from a deviation budget (ALGORITHMS.md §9.4–§9.5): the λ whose solution has
//! `SSE(λ) = Σ ω_i² ‖x_i − p_i‖² = S*`.
//!
//! `SSE(λ)` is continuous and non-decreasing, from 0 at λ = 0 to `S∞` at the exact limit, so a
//! target `S* < S∞` has exactly one λ*; a target `S* ≥ S∞` gives the limit itself. The search:
//!
//! 1. `S∞` from the exact limit (`super::limit`); where the limit is too large to compute, the
//!    bracket search below simply runs up to [`LAMBDA_MAX`].
//! 2. Bracket in `x = ln λ`, from λ = 1 (a normalized Laplacian makes λ unit-free), by factors
//!    of 10 until `f(x) = ln SSE − ln S*` changes sign.
//! 3. Illinois (modified regula falsi) on `f`: in log–log coordinates `SSE(λ)` is close to linear
//!    over the relevant range, so the secant steps converge in a handful of solves; the
//!    Illinois halving keeps the bracket shrinking from both sides. It stops when
//!    `|SSE/S* − 1| ≤ tolerance` (default 1e-3, the spec's 0.1 %).
//!
//! Every evaluation is one numeric refactorization with the symbolic factor reused, so a search
//! costs one analysis plus about ten numeric factorizations.

use super::tikhonov::{TikhonovSolution, TikhonovSolver};
use super::SmoothError;

/// Relative residual of the CG solves of trial λ: the SSE needs 1e-3, so 1e-7 is plenty.
const SEARCH_CG_TOLERANCE: f64 = 1e-7;

/// Smallest λ the bracket tries.
pub const LAMBDA_MIN: f64 = 1e-14;
/// Largest finite λ the bracket tries.
pub const LAMBDA_MAX: f64 = 1e14;

/// Which deviation the target is for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Deviation {
    /// The full `SSE = Σ ω_i² ‖x_i − p_i‖²` (the default).
    #[default]
    Full,
    /// Its normal part [`TikhonovSolution::normal_sse`] (needs
    /// [`TikhonovSolver::measure_normal`]; the full SSE where it is not set).
    Normal,
}

/// Parameters of [`lambda_for_sse`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LambdaSearchParams {
    /// The deviation the target is for (default the full SSE).
    pub deviation: Deviation,
    /// Relative tolerance on the SSE: stop at `|SSE/S* − 1| ≤ tolerance`. Default `1e-3`.
    pub tolerance: f64,
    /// Solves at most (the limit included). Default 60.
    pub max_evaluations: usize,
    /// The first λ tried. Default 1.
    pub start: f64,
}

impl Default for LambdaSearchParams {
    fn default() -> Self {
        LambdaSearchParams { deviation: Deviation::Full, tolerance: 1e-3, max_evaluations: 60, start: 1.0 }
    }
}

/// The outcome of a λ search.
#[derive(Clone, Debug, PartialEq)]
pub struct LambdaSearch {
    /// The solution at the λ found.
    pub solution: TikhonovSolution,
    /// The target `S*`.
    pub target: f64,
    /// `S∞`, the deviation of the exact limit (`None` when the limit could not be computed).
    pub limit_sse: Option<f64>,
    /// Every `(λ, deviation)` evaluated, in order.
    pub evaluations: Vec<(f64, f64)>,
    /// Whether the SSE meets the target within the tolerance. `false` only when the target lies
    /// outside what `[LAMBDA_MIN, LAMBDA_MAX]` reach (then the nearest end is returned) or the
    /// evaluation limit was hit.
    pub met: bool,
}

/// The solution whose SSE is `target` (module docs).
///
/// # Errors
/// [`SmoothError::BadTarget`] for a negative or non-finite target; the errors of
/// [`TikhonovSolver::solve`].
pub fn lambda_for_sse(
    solver: &mut TikhonovSolver,
    target: f64,
    params: &LambdaSearchParams,
) -> Result<LambdaSearch, SmoothError> {
    let tolerance = solver.cg_tolerance();
    solver.set_cg_tolerance(SEARCH_CG_TOLERANCE.max(tolerance));
    let search = search(solver, target, params);
    solver.set_cg_tolerance(tolerance);
    let mut search = search?;
    let iterative = matches!(
        search.solution.method,
        super::SolveMethod::ConjugateGradient | super::SolveMethod::MultigridConjugateGradient
    );
    if iterative && tolerance < SEARCH_CG_TOLERANCE {
        // The chosen λ again at the full tolerance (warm-started: a few iterations).
        let again = solver.solve(search.solution.lambda)?;
        let dev = match params.deviation {
            Deviation::Full => again.sse,
            Deviation::Normal => again.normal_sse.unwrap_or(again.sse),
        };
        search.met = search.met && (dev / target - 1.0).abs() <= params.tolerance.max(1e-12);
        search.solution = again;
    }
    Ok(search)
}

/// The search itself (module docs), at the solver's current CG tolerance.
fn search(solver: &mut TikhonovSolver, target: f64, params: &LambdaSearchParams) -> Result<LambdaSearch, SmoothError> {
    if !(target >= 0.0 && target.is_finite()) {
        return Err(SmoothError::BadTarget { what: "SSE target", value: target });
    }
    let mut evaluations = Vec::new();
    if target == 0.0 {
        let solution = solver.solve(0.0)?;
        return Ok(LambdaSearch { solution, target, limit_sse: None, evaluations, met: true });
    }
    let tol = params.tolerance.max(1e-12);
    let dev = |s: &TikhonovSolution| match params.deviation {
        Deviation::Full => s.sse,
        Deviation::Normal => s.normal_sse.unwrap_or(s.sse),
    };
    let meets = |sse: f64| (sse / target - 1.0).abs() <= tol;
    let limit = match solver.solve(f64::INFINITY) {
        Ok(s) => Some(s),
        Err(SmoothError::LimitTooLarge { .. }) => None,
        Err(e) => return Err(e),
    };
    let limit_sse = limit.as_ref().map(dev);
    if let Some(limit) = limit {
        evaluations.push((f64::INFINITY, dev(&limit)));
        if dev(&limit) <= target || meets(dev(&limit)) {
            let met = meets(dev(&limit)) || dev(&limit) <= target;
            return Ok(LambdaSearch { solution: limit, target, limit_sse, evaluations, met });
        }
    }
    let ln_target = target.ln();
    // f(λ) = ln SSE − ln S*; an SSE of exactly 0 counts as far below.
    let f_of = |sse: f64| if sse > 0.0 { sse.ln() - ln_target } else { -1e3 };
    let evaluate = |solver: &mut TikhonovSolver, lambda: f64, evaluations: &mut Vec<(f64, f64)>| {
        let s = solver.solve(lambda)?;
        evaluations.push((lambda, dev(&s)));
        Ok::<_, SmoothError>(s)
    };
    let budget = params.max_evaluations.max(3);
    let start = if params.start > 0.0 && params.start.is_finite() { params.start } else { 1.0 };
    let first = evaluate(solver, start, &mut evaluations)?;
    if meets(dev(&first)) {
        return Ok(LambdaSearch { solution: first, target, limit_sse, evaluations, met: true });
    }
    // Bracket.
    let mut a = (start.ln(), f_of(dev(&first)));
    let mut best = first;
    let step = 10f64.ln();
    let up = a.1 < 0.0;
    let mut previous: Option<(f64, f64)> = None;
    let b = loop {
        // A step of at least ×10 in the right direction, further (up to ×10⁴) where the secant
        // through the last two trials points further.
        let secant = previous.and_then(|(x0, f0): (f64, f64)| {
            let slope = (a.1 - f0) / (a.0 - x0);
            (slope.is_finite() && slope.abs() > 1e-12).then(|| -a.1 / slope)
        });
        let stride = secant.map_or(step, |d| d.abs().clamp(step, 4.0 * step));
        previous = Some(a);
        let x = if up { a.0 + stride } else { a.0 - stride };
        let lambda = x.exp();
        if !(LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda) || evaluations.len() >= budget {
            return Ok(LambdaSearch { solution: best, target, limit_sse, evaluations, met: false });
        }
        let s = evaluate(solver, lambda, &mut evaluations)?;
        let fx = f_of(dev(&s));
        if meets(dev(&s)) {
            return Ok(LambdaSearch { solution: s, target, limit_sse, evaluations, met: true });
        }
        let better = (dev(&s) / target - 1.0).abs() < (dev(&best) / target - 1.0).abs();
        if (fx < 0.0) != (a.1 < 0.0) {
            if better {
                best = s;
            }
            break (x, fx);
        }
        if better {
            best = s;
        }
        a = (x, fx);
    };
    // Illinois on the bracket [a, b].
    let (mut lo, mut hi) = if a.1 < 0.0 { (a, b) } else { (b, a) };
    let mut side = 0i8;
    // The bracket cannot shrink below round-off in ln λ; a deviation that is not continuous in λ
    // (it is, up to the solvers' accuracy) would otherwise spend the whole budget there.
    while evaluations.len() < budget && (hi.0 - lo.0).abs() > 1e-9 * (1.0 + lo.0.abs()) {
        let x = hi.0 - hi.1 * (hi.0 - lo.0) / (hi.1 - lo.1);
        let x = if x.is_finite() && x > lo.0.min(hi.0) && x < lo.0.max(hi.0) { x } else { 0.5 * (lo.0 + hi.0) };
        let s = evaluate(solver, x.exp(), &mut evaluations)?;
        let fx = f_of(dev(&s));
        if meets(dev(&s)) {
            return Ok(LambdaSearch { solution: s, target, limit_sse, evaluations, met: true });
        }
        if (dev(&s) / target - 1.0).abs() < (dev(&best) / target - 1.0).abs() {
            best = s;
        }
        if fx < 0.0 {
            lo = (x, fx);
            if side == -1 {
                hi.1 *= 0.5;
            }
            side = -1;
        } else {
            hi = (x, fx);
            if side == 1 {
                lo.1 *= 0.5;
            }
            side = 1;
        }
    }
    Ok(LambdaSearch { solution: best, target, limit_sse, evaluations, met: false })
}
