//! Choosing λ from a deviation budget (ALGORITHMS.md §9.4–§9.5): the λ whose solution has
//! `SSE(λ) = Σ ω_i² ‖x_i − p_i‖² = S*`.
//!
//! `SSE(λ)` is continuous and non-decreasing, from 0 at λ = 0 to `S∞` at the exact limit, so a
//! target `S* < S∞` has exactly one λ*; a target `S* ≥ S∞` gives the limit itself. The search:
//!
//! 1. `S∞` from the exact limit (`super::limit`); where the limit is too large to compute, the
//!    bracket search below simply runs up to [`LAMBDA_MAX`].
//! 2. On problems of at least [`MODEL_MIN_UNKNOWNS`] unknowns, up to four **model trials**
//!    (our addition to the thesis's search): one Lanczos run gives a Gauss-quadrature model of
//!    `SSE(λ)` for every λ (`super::quadrature`, about the cost of one CG solve), and each trial
//!    solves at the λ where the model meets the target, corrected by what the true solves so far
//!    measured against it: `h(x) = ln dev − ln model` at `x = ln λ`, constant after one trial and
//!    linear through the last two after that (for a normal-deviation target, `h` is mostly the
//!    normal share of the deviation, which drifts slowly with λ). Trials stay inside the bracket
//!    found so far. Measured on noisy spheres with `--sigma auto`: 200k points 4 trial solves
//!    instead of 8, 1M points 3 instead of 8.
//! 3. Otherwise, or when the trials do not meet it: bracket in `x = ln λ`, from λ = 1 (a
//!    normalized Laplacian makes λ unit-free) by factors of 10, or on from the last trial along
//!    the secant of the last two (half again past its root), until `f(x) = ln SSE − ln S*`
//!    changes sign.
//! 4. Illinois (modified regula falsi) on `f`: in log–log coordinates `SSE(λ)` is close to linear
//!    over the relevant range, so the secant steps converge in a handful of solves; the
//!    Illinois halving keeps the bracket shrinking from both sides. It stops when
//!    `|SSE/S* − 1| ≤ tolerance` (default 1e-3, the spec's 0.1 %).
//!
//! Every evaluation is one numeric refactorization with the symbolic factor reused (or one CG
//! solve, warm-started from the last), so a search costs one analysis plus three to ten
//! numeric factorizations.
//!
//! Small problems take the spectral route instead (`super::spectral`, ALGORITHMS.md §9.5 "GSVD
//! route"): after the limit of step 1, one dense eigendecomposition gives `SSE(λ)` in closed
//! form, Newton in `ln λ` finds the root to round-off, and one dense solve gives the solution
//! ([`SolveMethod::Spectral`](super::SolveMethod::Spectral)). It is taken for the full SSE
//! ([`Deviation::Full`]; the normal part is measured along the result's own normals, not a
//! closed form), the automatic solver choice ([`SmoothSolver::Auto`]; an explicit solver is
//! honoured) and at most [`SPECTRAL_MAX_FREE`] free unknowns: the measured break-even, above
//! which the `O(n³)` decomposition costs more than the ten sparse solves (the figures are in
//! `super::spectral`); should the decomposition fail, the search above runs.

use super::spectral::{SpectralTikhonov, SPECTRAL_MAX_FREE};
use super::tikhonov::{TikhonovSolution, TikhonovSolver};
use super::{SmoothError, SmoothSolver};

/// Relative residual of the CG solves of a search up to a condition bound of
/// [`SEARCH_KAPPA`] ([`search_cg_tolerance`]).
pub const SEARCH_CG_TOLERANCE: f64 = 1e-4;

/// Condition bound above which the search's CG tolerance falls like `1/κ`.
pub const SEARCH_KAPPA: f64 = 1e3;

/// The relative residual of the CG solves of a search at condition bound `κ` (of the system for
/// the deviation, so relative to how far smoothing moves the points):
/// `1e-4 · min(1, 10³/κ)`. The search needs each SSE to a tenth of its 1e-3 tolerance; the
/// SSE's error at a fixed residual grows faster than κ. Measured on a noisy 20k sphere (10-NN,
/// σ 1% of the radius, Jacobi CG from zero; SSE error against Cholesky):
///
/// ```text
/// λ      κ bound   residual 1e-4   1e-5      1e-6      1e-8 (the former fixed tolerance)
/// 30     1.7e2     3.2e-6          7.5e-8    1.6e-8
/// 300    1.7e3     6.4e-5          9.5e-7    2.4e-9
/// 3000   1.7e4     1.1e-3          1.9e-5    4.1e-7
/// ```
///
/// so a fixed 1e-4 is enough for light smoothing only; the rule gives 5.9e-5 and 5.9e-6 at the
/// last two rows (test `the_search_tolerance_of_cg_...`). On the 200k sphere of the benchmark
/// (σ auto, λ* = 276) the search took 144 CG iterations instead of 463 at 1e-8, with the same
/// λ to 1e-4 and the normal SSE to 1e-5. [`LambdaSearchParams::polish`] solves the chosen λ
/// again at the solver's own tolerance.
pub fn search_cg_tolerance(kappa: f64) -> f64 {
    SEARCH_CG_TOLERANCE * (SEARCH_KAPPA / kappa).min(1.0)
}

/// Unknowns from which the search starts from the quadrature model: below, a solve costs so
/// little that the model's Lanczos run does not pay.
pub const MODEL_MIN_UNKNOWNS: usize = 2000;

/// Model-predicted trials before the search falls back to bracketing and Illinois.
const MODEL_TRIALS: usize = 4;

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
    /// The first λ tried without a model. Default 1.
    pub start: f64,
    /// Predict λ from the quadrature model of `SSE(λ)` (`super::quadrature`) on problems of at
    /// least [`MODEL_MIN_UNKNOWNS`] unknowns. Default on.
    pub model: bool,
    /// Solve the chosen λ again at the solver's own CG tolerance (default 1e-10) when the search
    /// used CG at [`search_cg_tolerance`]. Default off: it costs about one more solve and moves
    /// the result by about 1e-8 of its displacement.
    pub polish: bool,
    /// Which search runs (default [`SearchRoute::Auto`]).
    pub route: SearchRoute,
}

impl Default for LambdaSearchParams {
    fn default() -> Self {
        LambdaSearchParams {
            deviation: Deviation::Full,
            tolerance: 1e-3,
            max_evaluations: 60,
            start: 1.0,
            model: true,
            polish: false,
            route: SearchRoute::Auto,
        }
    }
}

/// Which λ search [`lambda_for_sse`] runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SearchRoute {
    /// The spectral route up to [`SPECTRAL_MAX_FREE`] free unknowns of a full-SSE target with
    /// the automatic solver (the measured break-even, `super::spectral`), the sparse search
    /// otherwise.
    #[default]
    Auto,
    /// Bracket and Illinois, one sparse solve per trial (started from the quadrature model when
    /// [`LambdaSearchParams::model`] is on).
    Sparse,
    /// The closed form of the dense GSVD whatever the size (`O(n³)` time, `O(n²)` memory), the
    /// sparse search should the decomposition fail.
    Spectral,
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
    /// Every solve, in order (on the spectral route: the limit and the final solve; its
    /// closed-form trials are not solves).
    pub evaluations: Vec<Evaluation>,
    /// The quadrature model of `SSE(λ)`, when one was built.
    pub model: Option<ModelSummary>,
    /// Whether the SSE meets the target within the tolerance. `false` only when the target lies
    /// outside what `[LAMBDA_MIN, LAMBDA_MAX]` reach (then the nearest end is returned) or the
    /// evaluation limit was hit.
    pub met: bool,
}

/// One solve of a λ search.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Evaluation {
    /// λ (`f64::INFINITY`: the limit, serialized as `"inf"`).
    #[serde(serialize_with = "lambda_or_inf")]
    pub lambda: f64,
    /// The deviation reached (the full or the normal SSE, as the search measures it).
    pub deviation: f64,
    /// How it was solved.
    pub method: super::SolveMethod,
    /// CG iterations (the most of any column; 0 for direct solves).
    pub iterations: usize,
    /// Seconds.
    pub seconds: f64,
}

/// λ as a number, or the string `"inf"` for the limit (JSON has no infinity).
fn lambda_or_inf<S: serde::Serializer>(lambda: &f64, serializer: S) -> Result<S::Ok, S::Error> {
    if lambda.is_finite() {
        serializer.serialize_f64(*lambda)
    } else {
        serializer.serialize_str("inf")
    }
}

impl Evaluation {
    fn of(s: &TikhonovSolution, deviation: f64) -> Self {
        Evaluation {
            lambda: s.lambda,
            deviation,
            method: s.method,
            iterations: s.iterations.iter().copied().max().unwrap_or(0),
            seconds: s.seconds,
        }
    }
}

/// The quadrature model of a λ search (`super::quadrature`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ModelSummary {
    /// Lanczos steps.
    pub steps: usize,
    /// Seconds to build it.
    pub seconds: f64,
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
    let route = match params.route {
        SearchRoute::Auto if takes_spectral_route(solver, params) => SearchRoute::Spectral,
        SearchRoute::Auto => SearchRoute::Sparse,
        route => route,
    };
    let rule = solver.cg_tolerance_rule();
    solver.set_cg_tolerance_rule(Some(search_cg_tolerance));
    let search = search(solver, target, params, route);
    solver.set_cg_tolerance_rule(rule);
    let mut search = search?;
    let iterative = matches!(
        search.solution.method,
        super::SolveMethod::ConjugateGradient | super::SolveMethod::MultigridConjugateGradient
    );
    if params.polish && iterative && rule.is_none() {
        // The chosen λ again at the solver's tolerance (warm-started).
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
fn search(
    solver: &mut TikhonovSolver,
    target: f64,
    params: &LambdaSearchParams,
    route: SearchRoute,
) -> Result<LambdaSearch, SmoothError> {
    if !(target >= 0.0 && target.is_finite()) {
        return Err(SmoothError::BadTarget { what: "SSE target", value: target });
    }
    let mut evaluations = Vec::new();
    let mut summary: Option<ModelSummary> = None;
    if target == 0.0 {
        let solution = solver.solve(0.0)?;
        return Ok(LambdaSearch { solution, target, limit_sse: None, evaluations, model: summary, met: true });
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
        evaluations.push(Evaluation::of(&limit, dev(&limit)));
        if dev(&limit) <= target || meets(dev(&limit)) {
            let met = meets(dev(&limit)) || dev(&limit) <= target;
            return Ok(LambdaSearch { solution: limit, target, limit_sse, evaluations, model: summary, met });
        }
    }
    if route == SearchRoute::Spectral {
        if let Ok(spectral) = SpectralTikhonov::new(solver) {
            // The root of the closed form (∞ where round-off puts it at or above the exact limit's
            // SSE: the largest finite λ then), solved once.
            let root = spectral.lambda_for_sse(target);
            let lambda = if root.lambda.is_finite() { root.lambda.clamp(LAMBDA_MIN, LAMBDA_MAX) } else { LAMBDA_MAX };
            let solution = spectral.solve(lambda)?;
            evaluations.push(Evaluation::of(&solution, dev(&solution)));
            let met = meets(dev(&solution));
            return Ok(LambdaSearch { solution, target, limit_sse, evaluations, model: summary, met });
        }
    }
    let ln_target = target.ln();
    // f(λ) = ln SSE − ln S*; an SSE of exactly 0 counts as far below.
    let f_of = |sse: f64| if sse > 0.0 { sse.ln() - ln_target } else { -1e3 };
    let evaluate = |solver: &mut TikhonovSolver, lambda: f64, evaluations: &mut Vec<Evaluation>| {
        let s = solver.solve(lambda)?;
        evaluations.push(Evaluation::of(&s, dev(&s)));
        Ok::<_, SmoothError>(s)
    };
    let closer = |s: &TikhonovSolution, best: &Option<TikhonovSolution>| {
        best.as_ref().is_none_or(|b| (dev(s) / target - 1.0).abs() < (dev(b) / target - 1.0).abs())
    };
    let budget = params.max_evaluations.max(3);
    // Model phase (`super::quadrature`): the λ where the model, scaled by what the last true
    // evaluation measured against it, meets the target; kept inside the bracket found so far.
    let mut below: Option<(f64, f64)> = None;
    let mut above: Option<(f64, f64)> = None;
    let mut best: Option<TikhonovSolution> = None;
    let mut trail: Vec<(f64, f64)> = Vec::new();
    let model = if params.model && solver.free_count() >= MODEL_MIN_UNKNOWNS {
        // A normal target is met where the full SSE is larger (by the tangential part), at a λ
        // several times the full target's (3.2× on a noisy 1M sphere, 12.7× on a 200k one); the
        // trials' miss h corrects for it. Running the Lanczos process on past the agreement at
        // the target, so that the model also holds at those λ, did not save a trial: three
        // trials on the 1M sphere and four on the 200k one either way, with 3× the steps
        // (model 25.5 s against 8.7 s at 1M).
        let start = std::time::Instant::now();
        let model = super::quadrature::sse_model(solver, target, LAMBDA_MIN, LAMBDA_MAX);
        summary = model.as_ref().map(|m| ModelSummary { steps: m.steps, seconds: start.elapsed().as_secs_f64() });
        model
    } else {
        None
    };
    if let Some(model) = &model {
        // h(x) = ln dev − ln model at x = ln λ: what the model misses (the normal share of the
        // deviation for a normal target, the quadrature error). Constant after one trial,
        // linear through the last two after two.
        let mut misses: Vec<(f64, f64)> = Vec::new();
        for _ in 0..MODEL_TRIALS {
            if evaluations.len() >= budget {
                break;
            }
            let (lo, hi) = (below.map_or(LAMBDA_MIN.ln(), |b| b.0), above.map_or(LAMBDA_MAX.ln(), |a| a.0));
            let miss = |x: f64| match misses.as_slice() {
                [] => 0.0,
                [(_, h)] => *h,
                [.., (x1, h1), (x2, h2)] => h2 + (h2 - h1) / (x2 - x1) * (x - x2),
            };
            let g = |x: f64| model.sse(x.exp()).max(f64::MIN_POSITIVE).ln() + miss(x) - ln_target;
            // The linear miss is trusted within ×1000 of the last trial only.
            let (lo, hi) = match trail.last() {
                Some(&(x, _)) => (lo.max(x - 1000f64.ln()), hi.min(x + 1000f64.ln())),
                None => (lo, hi),
            };
            // The first sign change of g on a grid over the window, then bisection (g need not
            // be monotone: the model saturates at large λ while a linear miss keeps falling).
            const GRID: usize = 64;
            let grid: Vec<f64> = (0..=GRID).map(|k| lo + (hi - lo) * k as f64 / GRID as f64).collect();
            let change = grid.windows(2).find(|w| g(w[0]) < 0.0 && g(w[1]) >= 0.0);
            let x = match change {
                Some(w) => {
                    let (mut a, mut b) = (w[0], w[1]);
                    for _ in 0..100 {
                        let mid = 0.5 * (a + b);
                        if g(mid) < 0.0 {
                            a = mid;
                        } else {
                            b = mid;
                        }
                        if b - a < 1e-12 {
                            break;
                        }
                    }
                    0.5 * (a + b)
                }
                None if below.is_some() && above.is_some() => 0.5 * (lo + hi),
                None => break,
            };
            if !(x > lo && x < hi) || trail.iter().any(|t| (t.0 - x).abs() < 1e-12) {
                break;
            }
            let s = evaluate(solver, x.exp(), &mut evaluations)?;
            if meets(dev(&s)) {
                return Ok(LambdaSearch { solution: s, target, limit_sse, evaluations, model: summary, met: true });
            }
            let fx = f_of(dev(&s));
            if fx < 0.0 {
                below = Some((x, fx));
            } else {
                above = Some((x, fx));
            }
            trail.push((x, fx));
            let m = model.sse(x.exp());
            if m > 0.0 && dev(&s) > 0.0 {
                misses.push((x, dev(&s).ln() - m.ln()));
            }
            if closer(&s, &best) {
                best = Some(s);
            }
        }
    }
    let b = if let (Some(lo), Some(hi)) = (below, above) {
        // Bracketed by the model phase: on to Illinois.
        trail.clear();
        Some((lo, hi))
    } else {
        None
    };
    let (a, b) = match b {
        Some((lo, hi)) => (lo, hi),
        None => {
            // Bracket, from the last model trial or from `params.start`.
            let (mut a, mut previous) = match trail.len() {
                0 => {
                    let start = if params.start > 0.0 && params.start.is_finite() { params.start } else { 1.0 };
                    let first = evaluate(solver, start, &mut evaluations)?;
                    if meets(dev(&first)) {
                        return Ok(LambdaSearch {
                            solution: first,
                            target,
                            limit_sse,
                            evaluations,
                            model: summary,
                            met: true,
                        });
                    }
                    let a = (start.ln(), f_of(dev(&first)));
                    if closer(&first, &best) {
                        best = Some(first);
                    }
                    (a, None)
                }
                k => (trail[k - 1], (k >= 2).then(|| trail[k - 2])),
            };
            let step = 10f64.ln();
            let up = a.1 < 0.0;
            let from_model = !trail.is_empty();
            let b = loop {
                // A step of at least ×10 in the right direction, further (up to ×10⁴) where the
                // secant through the last two trials points further.
                let secant = previous.and_then(|(x0, f0): (f64, f64)| {
                    let slope = (a.1 - f0) / (a.0 - x0);
                    (slope.is_finite() && slope.abs() > 1e-12).then(|| -a.1 / slope)
                });
                // After model trials the secant is trusted closer: half again past its root.
                let stride = match (secant, from_model) {
                    (Some(d), true) => (1.5 * d.abs()).clamp(1.5f64.ln(), 4.0 * step),
                    (Some(d), false) => d.abs().clamp(step, 4.0 * step),
                    (None, _) => step,
                };
                previous = Some(a);
                let x = if up { a.0 + stride } else { a.0 - stride };
                let lambda = x.exp();
                if !(LAMBDA_MIN..=LAMBDA_MAX).contains(&lambda) || evaluations.len() >= budget {
                    let solution = best.expect("one evaluation at least");
                    return Ok(LambdaSearch { solution, target, limit_sse, evaluations, model: summary, met: false });
                }
                let s = evaluate(solver, lambda, &mut evaluations)?;
                let fx = f_of(dev(&s));
                if meets(dev(&s)) {
                    return Ok(LambdaSearch { solution: s, target, limit_sse, evaluations, model: summary, met: true });
                }
                if closer(&s, &best) {
                    best = Some(s);
                }
                if (fx < 0.0) != (a.1 < 0.0) {
                    break (x, fx);
                }
                a = (x, fx);
            };
            (a, b)
        }
    };
    let mut best = best.expect("one evaluation at least");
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
            return Ok(LambdaSearch { solution: s, target, limit_sse, evaluations, model: summary, met: true });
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
    Ok(LambdaSearch { solution: best, target, limit_sse, evaluations, model: summary, met: false })
}

/// Whether [`lambda_for_sse`] takes the spectral route (module docs).
fn takes_spectral_route(solver: &TikhonovSolver, params: &LambdaSearchParams) -> bool {
    params.deviation == Deviation::Full
        && solver.solver_choice() == SmoothSolver::Auto
        && (1..=SPECTRAL_MAX_FREE).contains(&solver.free_count())
}
