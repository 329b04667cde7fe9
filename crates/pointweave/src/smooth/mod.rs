//! Smoothing as Tikhonov regularization of the generalized Laplacian (thesis chapter 9;
//! ALGORITHMS.md §9): the smoothest result within a stated deviation from the data, for
//! anything defined on a graph — point clouds, meshes, polylines and curve networks, 1D
//! signals.
//!
//! ```text
//! minimise  Σ ω_i² ‖x_i − p_i‖²  +  λ ‖L X‖²
//! ```
//!
//! * [`tikhonov`]: the prepared problem ([`TikhonovSolver`]): normal equations of the free
//!   unknowns, fixed (Dirichlet) points, data weights, the symbolic Cholesky factor reused for
//!   every λ, conjugate gradients when the factor does not fit the memory budget.
//! * [`limit`]: the exact λ = ∞ limit (weighted centroid, harmonic map with fixed points,
//!   least-squares line of a path graph).
//! * [`lambda`]: λ from an SSE target (bracket and Illinois in log–log; the spectral route for
//!   small problems).
//! * [`spectral`]: the small-problem route of §9.5: one dense eigendecomposition, then `SSE(λ)`
//!   in closed form and every λ by dense products ([`SpectralTikhonov`]).
//! * [`noise`]: σ estimated from the data (normal residuals of the Laplacian, MAD).
//! * [`feature`]: the feature-preserving Laplacian L(f).
//! * [`max_norm`]: the smoothest result with every point within ε (iterative reweighting).
//! * [`average`]: smooth averaging of two clouds (paired, or their union).
//! * [`morph`]: the parameterization transformation, a disc mesh morphed into its convex
//!   combination map as λ goes from 0 to ∞.
//! * [`kinds`]: the Laplacian of each input kind (clouds, meshes, polylines, signals), with the
//!   points each fixes.
//!
//! [`smooth`] is the one-shot entry: a Laplacian, the data, and a [`Budget`] that says how much
//! the result may deviate. Our choices, with reasons:
//!
//! * **The budget is the knob, not λ.** A noise level `σ` per coordinate (given or estimated)
//!   budgets the **normal part** of the deviation: λ is chosen so that
//!   `Σ ω_i² Σ_k (a_ik · (x_i − p_i))² = c · σ² · Σ ω_i²`, where `a_ik` are the `c` normal axes
//!   of point `i` (the smallest principal axes of its neighbours; `c` = 1 for a surface in 3D or
//!   a curve in the plane, 2 for a curve in space; for a signal the value itself). That is the
//!   discrepancy principle (§9.5) applied to what smoothing can remove: the noise across the
//!   shape. Budgeting the full SSE `s·n·σ²` instead (the spec's first reading) charges the
//!   smoother for sliding points along the shape, which is harmless but varies with the
//!   sampling and the weights: measured on noisy circles (n = 400 and 2000, σ = 0.1 to 1
//!   spacing, reciprocal weights), full-SSE budgets of `nσ²` and `2nσ²` gave radial errors of
//!   0.16σ to 0.85σ, by turns over- and under-smoothing, where the normal budget gave 0.19σ to
//!   0.42σ, within 1.1 to 1.4 times the best λ of a sweep each time (whose normal deviation
//!   was 0.97 to 1.22 nσ²). An explicit `Budget::Sse` still targets the full SSE.
//! * **λ = ∞ is exact.** A target at or above the limit's SSE returns the limit itself.
//! * **SSE counts free points only**, weighted by `ω²` (fixed points do not deviate by choice).

pub mod average;
pub mod feature;
pub mod frames;
pub mod kinds;
pub mod lambda;
pub mod limit;
pub mod max_norm;
pub mod minimal;
pub mod morph;
pub mod noise;
pub mod quadrature;
pub mod spectral;
pub mod tikhonov;

use std::time::Instant;

pub use average::{average_clouds, AverageResult, Pairing};
pub use feature::{feature_laplacian, FeatureLaplacian, FeatureParams};
pub use kinds::{
    cloud_laplacian, mesh_laplacian, polyline_laplacian, signal_laplacian, CloudStencil, Junctions, SmoothingGraph,
    CURVE_WEIGHTS, MESH_WEIGHTS,
};
pub use lambda::{lambda_for_sse, Deviation, Evaluation, LambdaSearch, LambdaSearchParams, ModelSummary, SearchRoute};
pub use max_norm::{smooth_max_norm, DeviationNorm, MaxNormParams, MaxNormResult};
pub use minimal::{minimal_surface, MinimalSurface, MinimalSurfaceParams, MinimalSurfaceStop};
pub use morph::ParameterizationMorph;
pub use noise::{estimate_noise, estimate_surface_noise, NoiseEstimate, SurfaceNoise};
pub use spectral::{SpectralRoot, SpectralTikhonov, SPECTRAL_MAX_FREE};
pub use tikhonov::{FixedPoints, SolveMethod, TikhonovOptions, TikhonovSolution, TikhonovSolver};

use crate::laplacian::LaplacianError;
use crate::linalg::{CsrMatrix, DirectError, SolveError};

/// Which linear solver the Tikhonov systems use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SmoothSolver {
    /// Cholesky with the reused symbolic factor when the factor fits the memory budget, else
    /// conjugate gradients (the default).
    #[default]
    Auto,
    /// Always Cholesky.
    Cholesky,
    /// Always Jacobi-preconditioned conjugate gradients (warm-started along a λ search).
    ConjugateGradient,
    /// Always conjugate gradients preconditioned by smoothed-aggregation multigrid
    /// (`linalg::multigrid`, built once for every λ).
    Multigrid,
}

/// Why smoothing failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SmoothError {
    /// Two inputs disagree in size.
    #[error("{what}: expected {expected}, found {found}")]
    LengthMismatch {
        /// What was measured.
        what: &'static str,
        /// The expected length.
        expected: usize,
        /// The length found.
        found: usize,
    },
    /// A minimal surface was asked of a mesh without boundary edges.
    #[error("the mesh has no boundary: a minimal surface needs a boundary to span")]
    NoBoundary,
    /// No data columns.
    #[error("no data to smooth")]
    NoData,
    /// A data value (or a fixed value) is NaN or infinite.
    #[error("point {point} has a non-finite coordinate")]
    NonFiniteData {
        /// The point.
        point: usize,
    },
    /// A Laplacian entry is NaN or infinite.
    #[error("Laplacian row {row} holds a non-finite value")]
    NonFiniteLaplacian {
        /// The row.
        row: usize,
    },
    /// A data weight is not positive and finite.
    #[error("point {point} has data weight {weight}; weights must be positive and finite")]
    BadWeight {
        /// The point.
        point: usize,
        /// The weight.
        weight: f64,
    },
    /// A fixed index is out of range.
    #[error("fixed point {index} does not exist ({points} points)")]
    FixedOutOfRange {
        /// The index.
        index: u32,
        /// Number of points.
        points: usize,
    },
    /// λ is negative or NaN.
    #[error("λ = {lambda} is not a non-negative number")]
    BadLambda {
        /// The value.
        lambda: f64,
    },
    /// A target (SSE, σ, tolerance) is negative or not finite.
    #[error("{what} {value} must be a non-negative finite number")]
    BadTarget {
        /// Which target.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// The λ = ∞ limit is not defined: a component without anchors whose rows do not sum to 0.
    #[error("the λ = ∞ limit is undefined: Laplacian row {point} sums to {row_sum}, not 0, in a component without fixed points")]
    NoLimit {
        /// A point of the component.
        point: usize,
        /// Its row sum.
        row_sum: f64,
    },
    /// Too many unsmoothed points for the exact λ = ∞ limit.
    #[error("the exact λ = ∞ limit with {unsmoothed} unsmoothed points is too large; give a finite λ or budget")]
    LimitTooLarge {
        /// Points with empty Laplacian rows.
        unsmoothed: usize,
    },
    /// The least-squares fit of the λ = ∞ limit is singular.
    #[error("the λ = ∞ limit is singular (the unsmoothed points do not determine it)")]
    LimitSingular,
    /// A direct factorization failed.
    #[error("Cholesky: {0}")]
    Direct(DirectError),
    /// A sparse solve (of the λ = ∞ limit) failed.
    #[error("{0}")]
    Solve(SolveError),
    /// Conjugate gradients did not converge.
    #[error("conjugate gradients did not converge at λ = {lambda} ({iterations} iterations, relative residual {residual:.2e})")]
    NotConverged {
        /// The λ.
        lambda: f64,
        /// Iterations done.
        iterations: usize,
        /// The residual reached.
        residual: f64,
    },
    /// The noise level cannot be estimated.
    #[error("cannot estimate the noise level: {why}")]
    NoNoiseEstimate {
        /// Why.
        why: &'static str,
    },
    /// L(f) needs a curve or a surface in a higher-dimensional space.
    #[error("the feature-preserving Laplacian needs a curve or surface (shape dimension 1 or 2) in a space of higher dimension (at most 3), not dimension {shape_dim} in {data_dim}")]
    FeatureDimension {
        /// The shape dimension.
        shape_dim: usize,
        /// The data dimension.
        data_dim: usize,
    },
    /// The Laplacian could not be built.
    #[error("{0}")]
    Laplacian(LaplacianError),
    /// The input does not suit smoothing as given (the message says what would).
    #[error("{0}")]
    Input(String),
}

/// How much the result may deviate from the data (module docs).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Budget {
    /// A λ given directly (`f64::INFINITY` for the limit).
    Lambda(f64),
    /// The SSE target `S*` given directly.
    Sse(f64),
    /// The noise level σ per coordinate: the normal part of the deviation is budgeted at
    /// `c σ² Σω²` (module docs).
    Sigma(f64),
    /// σ estimated from the data ([`estimate_noise`]), then as [`Budget::Sigma`].
    SigmaAuto,
    /// Every point within ε of its data point ([`smooth_max_norm`]).
    MaxDeviation {
        /// ε.
        epsilon: f64,
        /// The norm of a deviation.
        norm: DeviationNorm,
    },
}

/// Parameters of [`smooth`].
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothParams {
    /// The deviation budget (default: σ estimated from the data).
    pub budget: Budget,
    /// Dimension of the shape the data sample: 0 signal, 1 curve, 2 surface (default 2).
    pub shape_dim: usize,
    /// Weights, fixed points, solver.
    pub options: TikhonovOptions,
    /// The λ search.
    pub search: LambdaSearchParams,
}

impl Default for SmoothParams {
    fn default() -> Self {
        SmoothParams {
            budget: Budget::SigmaAuto,
            shape_dim: 2,
            options: TikhonovOptions::default(),
            search: LambdaSearchParams::default(),
        }
    }
}

/// What [`smooth`] produced and found.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothResult {
    /// The smoothed values, `s` columns of `n`.
    pub x: Vec<Vec<f64>>,
    /// The λ used (`f64::INFINITY`: the exact limit).
    pub lambda: f64,
    /// The SSE reached, `Σ_{free} ω_i² ‖x_i − p_i‖²` with the caller's weights.
    pub sse: f64,
    /// The normal part of the SSE, when it was the budgeted deviation.
    pub normal_sse: Option<f64>,
    /// The deviation the target is for: the normal part for noise levels (σ), the full SSE
    /// for an SSE target.
    pub deviation: Deviation,
    /// The target, when the budget set one (for [`SmoothResult::deviation`]).
    pub target_sse: Option<f64>,
    /// Whether the target (or the max-norm constraint) was met.
    pub met: bool,
    /// The noise estimate, for [`Budget::SigmaAuto`].
    pub noise: Option<NoiseEstimate>,
    /// The largest Euclidean deviation of a point.
    pub max_deviation: f64,
    /// `‖L P‖²` (free rows) of the data.
    pub roughness_before: f64,
    /// `‖L X‖²` of the result.
    pub roughness_after: f64,
    /// Solves done.
    pub solves: usize,
    /// The solver of the last solve.
    pub method: SolveMethod,
    /// Stored entries of `LᵀL`, when it was formed (for a factorization, multigrid or the
    /// spectral route; CG alone applies it through `L` and never forms it).
    pub gram_nonzeros: Option<usize>,
    /// Stored entries of the Cholesky factor, when one was analysed.
    pub factor_nonzeros: Option<usize>,
    /// The max-norm details, for [`Budget::MaxDeviation`].
    pub max_norm: Option<MaxNormSummary>,
    /// The λ search's solves, in order, for an SSE or σ budget (empty otherwise).
    pub evaluations: Vec<Evaluation>,
    /// The search's quadrature model, when one was built.
    pub model: Option<ModelSummary>,
    /// Seconds: preparation (Gram matrix), noise estimate, solves.
    pub seconds: SmoothSeconds,
}

/// The max-norm part of a [`SmoothResult`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MaxNormSummary {
    /// Reweighting rounds.
    pub rounds: usize,
    /// Times λ was divided by 10.
    pub lambda_reductions: usize,
    /// Points whose weight was raised.
    pub stiffened: usize,
}

/// Per-step seconds of [`smooth`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SmoothSeconds {
    /// Building the normal equations.
    pub prepare: f64,
    /// Estimating σ.
    pub noise: f64,
    /// λ search and solves.
    pub solve: f64,
}

/// Smooths `data` (`s` columns of `n` values) on the Laplacian `laplacian` within `params`'s
/// budget (module docs).
///
/// # Errors
/// [`SmoothError`]: inconsistent input, a budget that is not a non-negative number, a noise
/// estimate without neighbours, failed solves.
///
/// # Example
/// ```
/// use pointweave::laplacian::{laplacian, Normalization, Stencils, WeightKind};
/// use pointweave::smooth::{smooth, Budget, SmoothParams};
/// use pointweave::Point3;
/// // A noisy 1D signal on a path graph, smoothed to the SSE of a known noise level.
/// let n = 200;
/// let signal: Vec<f64> = (0..n).map(|i| (i as f64 / 30.0).sin() + if i % 2 == 0 { 0.05 } else { -0.05 }).collect();
/// let points: Vec<Point3> = (0..n).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
/// let l = laplacian(&points, &Stencils::path(n), WeightKind::Uniform, Normalization::RowNormalized).unwrap();
/// let params = SmoothParams { budget: Budget::Sigma(0.05), shape_dim: 0, ..Default::default() };
/// let r = smooth(&l.matrix, &[signal], &params).unwrap();
/// assert!(r.met && (r.sse / (n as f64 * 0.05 * 0.05) - 1.0).abs() <= 1e-3);
/// assert!(r.roughness_after < r.roughness_before);
/// ```
pub fn smooth(laplacian: &CsrMatrix, data: &[Vec<f64>], params: &SmoothParams) -> Result<SmoothResult, SmoothError> {
    let start = Instant::now();
    // Surfaces are numbered in Morton order inside the solver (cache-friendly for any input
    // order); curves and signals keep their own, banded order.
    let mut options = params.options.clone();
    options.morton |= params.shape_dim == 2 && data.len() == 3;
    let mut solver = TikhonovSolver::new(laplacian, data, &options)?;
    let prepare = start.elapsed().as_secs_f64();
    let codimension = data.len().saturating_sub(params.shape_dim).max(1);
    let mut noise = None;
    let noise_start = Instant::now();
    let target = match params.budget {
        Budget::Lambda(_) | Budget::MaxDeviation { .. } => None,
        Budget::Sse(s) => Some(s),
        Budget::Sigma(sigma) => {
            if !(sigma >= 0.0 && sigma.is_finite()) {
                return Err(SmoothError::BadTarget { what: "noise level σ", value: sigma });
            }
            Some(codimension as f64 * sigma * sigma * solver.weight_total())
        }
        Budget::SigmaAuto => {
            let estimate = if params.shape_dim == 2 && data.len() == 3 {
                // A surface in space: plane fits at the scale where they see the noise.
                let points = kinds::points_of(data);
                let tree = crate::spatial::KdTree::new(&points).map_err(|e| SmoothError::Input(e.to_string()))?;
                let s = noise::estimate_surface_noise(&tree)?;
                NoiseEstimate { sigma: s.sigma, codimension: 1, samples: s.samples, neighbours: Some(s.neighbours) }
            } else {
                estimate_noise(laplacian, data, params.shape_dim)?
            };
            noise = Some(estimate);
            Some(estimate.codimension as f64 * estimate.sigma.powi(2) * solver.weight_total())
        }
    };
    let noise_seconds = noise_start.elapsed().as_secs_f64();
    // A noise level budgets the normal part of the deviation (module docs).
    let mut search = params.search;
    if matches!(params.budget, Budget::Sigma(_) | Budget::SigmaAuto) && params.shape_dim > 0 {
        // The normals are read over the symmetrized stencil (a row's neighbours and the points
        // whose rows hold it): a border point's own row runs along the border only, too few and
        // too collinear points to fix a normal (the measure then jumped between axes).
        let t = laplacian.transpose();
        let pattern = CsrMatrix::from_rows(
            laplacian.cols,
            (0..laplacian.rows()).map(|i| {
                let mut row: Vec<(u32, f64)> = laplacian.row(i).0.iter().map(|&j| (j, 1.0)).collect();
                row.extend(t.row(i).0.iter().map(|&j| (j, 1.0)));
                row
            }),
        )
        .map_err(|e| SmoothError::Input(e.to_string()))?;
        solver.measure_normal(pattern, codimension)?;
        search.deviation = Deviation::Normal;
    }
    let solve_start = Instant::now();
    let initial = solver.weights2().to_vec();
    let mut evaluations = Vec::new();
    let mut model = None;
    let (solution, met, solves, max_norm) = match params.budget {
        Budget::Lambda(lambda) => (solver.solve(lambda)?, true, 1, None),
        Budget::MaxDeviation { epsilon, norm } => {
            let p = MaxNormParams { epsilon, norm, codimension, max_rounds: 30 };
            let r = smooth_max_norm(&mut solver, &p)?;
            let summary =
                MaxNormSummary { rounds: r.rounds, lambda_reductions: r.lambda_reductions, stiffened: r.stiffened };
            (r.solution, true, r.solves, Some(summary))
        }
        _ => {
            let target = target.expect("set above");
            let search = lambda_for_sse(&mut solver, target, &search)?;
            let solves = search.evaluations.len().max(1);
            evaluations = search.evaluations;
            model = search.model;
            (search.solution, search.met, solves, None)
        }
    };
    // SSE and roughness with the caller's weights (max-norm changed them).
    solver.set_weights2(&initial)?;
    let sse = solver.sse(&solution.x);
    let normal_sse = solver.normal_sse(&solution.x);
    let roughness_before = solver.roughness(solver.data());
    let roughness_after = solver.roughness(&solution.x);
    let max_deviation = (0..solver.len())
        .map(|i| data.iter().zip(&solution.x).map(|(p, x)| (x[i] - p[i]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    Ok(SmoothResult {
        lambda: solution.lambda,
        sse,
        normal_sse,
        deviation: search.deviation,
        target_sse: target,
        met,
        noise,
        max_deviation,
        roughness_before,
        roughness_after,
        solves,
        method: solution.method,
        gram_nonzeros: solver.gram_nonzeros(),
        factor_nonzeros: solver.factor_nonzeros(),
        max_norm,
        evaluations,
        model,
        seconds: SmoothSeconds { prepare, noise: noise_seconds, solve: solve_start.elapsed().as_secs_f64() },
        x: solution.x,
    })
}
