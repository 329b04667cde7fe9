//! Smoothing under a max-norm constraint (ALGORITHMS.md §9.7): the smoothest result with every
//! point within ε of its data point, by iterative reweighting of the Tikhonov problem.
//!
//! 1. λ from the SSE rule with `S* = c·ε²·Σω²` (the budget the tolerance would allow if every
//!    point used it fully in its `c` normal directions), solved with equal weights.
//! 2. Points that deviate by more than ε get their weight `ω_i²` multiplied by
//!    `max(4, (dev_i/ε)⁴)` (that is `ω_i` by `max(2, (dev_i/ε)²)`); while more than half the
//!    rounds remain, points well inside (dev < ε/2) relax back towards their first weight by a
//!    factor 4 in `ω²`, so the constraint is not bought with needless stiffness.
//! 3. Repeat (one numeric refactorization each, same pattern) until no point violates.
//!
//! If violators remain after [`MaxNormParams::max_rounds`] rounds, λ is divided by 10 and the
//! rounds go on (λ → 0 returns the data itself, which meets any ε ≥ 0, so the loop ends); the
//! result says how often. The final maximum deviation is measured, not assumed. The distance
//! is Euclidean per point, or per coordinate (the coordinates then decouple in the constraint
//! but still share λ).
//!
//! A heuristic, not the QP optimum: it guarantees the constraint, not the least roughness.

use super::lambda::{lambda_for_sse, LambdaSearchParams};
use super::tikhonov::{TikhonovSolution, TikhonovSolver};
use super::SmoothError;

/// How the deviation of a point is measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeviationNorm {
    /// `‖x_i − p_i‖₂` (the default).
    #[default]
    Euclidean,
    /// `max_c |x_ic − p_ic|`.
    PerCoordinate,
}

/// Parameters of [`smooth_max_norm`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaxNormParams {
    /// The tolerance ε (data units).
    pub epsilon: f64,
    /// The norm of a point's deviation.
    pub norm: DeviationNorm,
    /// Normal directions per point `c` for the starting λ's SSE budget (module docs).
    pub codimension: usize,
    /// Reweighting rounds per λ before λ is reduced (default 30).
    pub max_rounds: usize,
}

/// The outcome of [`smooth_max_norm`].
#[derive(Clone, Debug, PartialEq)]
pub struct MaxNormResult {
    /// The final solution (at the final weights).
    pub solution: TikhonovSolution,
    /// The largest deviation over the free points, measured.
    pub max_deviation: f64,
    /// Solves done (the starting λ search included).
    pub solves: usize,
    /// Reweighting rounds.
    pub rounds: usize,
    /// How often λ was divided by 10 because reweighting alone did not converge.
    pub lambda_reductions: usize,
    /// Points whose weight ended above its starting weight.
    pub stiffened: usize,
}

/// The deviation of every point of `x` from the solver's data.
fn deviations(solver: &TikhonovSolver, x: &[Vec<f64>], norm: DeviationNorm) -> Vec<f64> {
    let data = solver.data();
    (0..solver.len())
        .map(|i| {
            let d = data.iter().zip(x).map(|(p, x)| (x[i] - p[i]).abs());
            match norm {
                DeviationNorm::Euclidean => d.map(|v| v * v).sum::<f64>().sqrt(),
                DeviationNorm::PerCoordinate => d.fold(0.0, f64::max),
            }
        })
        .collect()
}

/// The smoothest solution found within ε of the data (module docs).
///
/// # Errors
/// [`SmoothError::BadTarget`] for a negative or non-finite ε; the errors of the solves.
pub fn smooth_max_norm(solver: &mut TikhonovSolver, params: &MaxNormParams) -> Result<MaxNormResult, SmoothError> {
    let eps = params.epsilon;
    if !(eps >= 0.0 && eps.is_finite()) {
        return Err(SmoothError::BadTarget { what: "maximum deviation", value: eps });
    }
    let initial: Vec<f64> = solver.weights2().to_vec();
    let target = params.codimension.max(1) as f64 * eps * eps * solver.weight_total();
    let search = lambda_for_sse(solver, target, &LambdaSearchParams::default())?;
    let mut solves = search.evaluations.len().max(1);
    let mut lambda = search.solution.lambda;
    if lambda == f64::INFINITY {
        // Reweighting needs a finite λ; start where the limit is numerically reached.
        lambda = search.evaluations.iter().map(|e| e.lambda).filter(|l| l.is_finite()).fold(1e6, f64::max);
    }
    let mut solution = if search.solution.lambda.is_finite() {
        search.solution
    } else {
        solves += 1;
        solver.solve(lambda)?
    };
    let is_free: Vec<bool> = {
        let mut f = vec![false; solver.len()];
        for &i in &solver.free {
            f[i as usize] = true;
        }
        f
    };
    let mut weights = initial.clone();
    let mut rounds = 0;
    let mut lambda_reductions = 0;
    let max_rounds = params.max_rounds.max(1);
    let limit = eps * (1.0 + 1e-9);
    let mut round_at_lambda = 0;
    loop {
        let dev = deviations(solver, &solution.x, params.norm);
        let violators: Vec<usize> = (0..dev.len()).filter(|&i| is_free[i] && dev[i] > limit).collect();
        if violators.is_empty() {
            let max_deviation = (0..dev.len()).filter(|&i| is_free[i]).map(|i| dev[i]).fold(0.0, f64::max);
            let stiffened = (0..weights.len()).filter(|&i| weights[i] > initial[i]).count();
            return Ok(MaxNormResult { solution, max_deviation, solves, rounds, lambda_reductions, stiffened });
        }
        if round_at_lambda >= max_rounds {
            lambda /= 10.0;
            lambda_reductions += 1;
            round_at_lambda = 0;
            if lambda < 1e-12 {
                lambda = 0.0;
            }
        }
        for &i in &violators {
            let ratio = dev[i] / eps.max(f64::MIN_POSITIVE);
            weights[i] *= ratio.powi(4).clamp(4.0, 1e8);
        }
        if round_at_lambda < max_rounds / 2 {
            for i in 0..weights.len() {
                if is_free[i] && dev[i] < 0.5 * eps && weights[i] > initial[i] {
                    weights[i] = (weights[i] / 4.0).max(initial[i]);
                }
            }
        }
        // Keep the weights within a range the factorization resolves.
        let cap = initial.iter().fold(0.0f64, |m, &w| m.max(w)) * 1e12;
        weights.iter_mut().for_each(|w| *w = w.min(cap));
        solver.set_weights2(&weights)?;
        solution = solver.solve(lambda)?;
        solves += 1;
        rounds += 1;
        round_at_lambda += 1;
    }
}
