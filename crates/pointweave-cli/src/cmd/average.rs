//! `pointweave average A B -o OUT [--paired] [--sigma auto|S | --sse S | --lambda L |
//! --max-deviation E] [--k K] [--weights uniform|reciprocal]`: the smooth average of two point
//! clouds (thesis §9.8.6). With `--paired` (the same number of points, point i of A matching
//! point i of B) the result has one point per pair; otherwise both clouds are smoothed together
//! as one and the result holds A's points then B's. A noise level σ is each input's.
//! Attributes of A are kept (paired), or of both when their attributes match (union).

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::io::Dataset;
use pointweave::laplacian::WeightKind;
use pointweave::smooth::{average_clouds, Budget, CloudStencil, Pairing, SmoothParams, SmoothSolver, TikhonovOptions};
use pointweave::PointCloud;
use serde_json::json;

use crate::args::budget::BudgetArgs;
use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::progress::Bar;
use crate::report::{emit, Timings};
use pointweave::progress::Progress;

/// Weight choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum WeightsArg {
    /// Equal weights.
    Uniform,
    /// Reciprocal distances (the default).
    Reciprocal,
}

/// Arguments of `average`.
#[derive(Args, Debug)]
pub struct AverageArgs {
    /// The first cloud.
    pub first: PathBuf,
    /// The second cloud.
    pub second: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Point i of the first cloud corresponds to point i of the second.
    #[arg(long)]
    pub paired: bool,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Neighbours per point (symmetrized kNN).
    #[arg(long, default_value_t = 10)]
    pub k: usize,
    /// Weights.
    #[arg(long, value_enum, default_value_t = WeightsArg::Reciprocal)]
    pub weights: WeightsArg,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `average`.
///
/// # Errors
/// Unreadable inputs, bad arguments, paired clouds of different sizes, failed solves, or an
/// unwritable output.
pub fn run(args: AverageArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    let budget = args.budget.budget()?;
    if matches!(budget, Budget::MaxDeviation { .. }) {
        crate::usage_bail!("--max-deviation is not available for averaging (each point has two data points)");
    }
    pointweave::io::Format::from_path(&args.output.output)?;
    let mut timings = Timings::default();
    let a = timings.time("read", || super::read_input(&args.first))?;
    let b = timings.time("read", || super::read_input(&args.second))?;
    let pairing = if args.paired { Pairing::Paired } else { Pairing::Union };
    if args.paired && a.cloud.len() != b.cloud.len() {
        anyhow::bail!(
            "--paired needs clouds of the same size, but {} has {} points and {} has {}",
            args.first.display(),
            a.cloud.len(),
            args.second.display(),
            b.cloud.len()
        );
    }
    let kind = match args.weights {
        WeightsArg::Uniform => WeightKind::Uniform,
        WeightsArg::Reciprocal => WeightKind::Reciprocal,
    };
    let params = SmoothParams {
        budget,
        options: TikhonovOptions { solver: SmoothSolver::Auto, ..Default::default() },
        ..Default::default()
    };
    let bar = Bar::new(args.common.show_progress());
    bar.start("averaging", 0);
    let result = timings.time("average", || {
        average_clouds(&a.cloud.positions, &b.cloud.positions, pairing, CloudStencil::Knn { k: args.k }, kind, &params)
    });
    bar.finish();
    let result = result.map_err(|e| anyhow::anyhow!("{} + {}: {e}", args.first.display(), args.second.display()))?;
    let cloud = match pairing {
        Pairing::Paired => {
            PointCloud { positions: result.points.clone(), normals: None, colors: a.cloud.colors.clone() }
        }
        Pairing::Union => {
            let colors = match (&a.cloud.colors, &b.cloud.colors) {
                (Some(x), Some(y)) => Some(x.iter().chain(y).copied().collect()),
                _ => None,
            };
            PointCloud { positions: result.points.clone(), normals: None, colors }
        }
    };
    let out = Dataset::from_cloud(cloud);
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let s = &result.smoothing;
    let lambda = super::smooth::lambda_json(s.lambda);
    let report = json!({
        "command": "average",
        "inputs": [args.first.display().to_string(), args.second.display().to_string()],
        "output": args.output.output.display().to_string(),
        "pairing": pairing,
        "points": result.points.len(),
        "budget": budget,
        "sigma_estimated": s.noise.map(|e| e.sigma),
        "lambda": lambda,
        "sse": s.sse,
        "normal_sse": s.normal_sse,
        "deviation": s.deviation,
        "target_sse": s.target_sse,
        "target_met": s.met,
        "roughness_before": s.roughness_before,
        "roughness_after": s.roughness_after,
        "solves": s.solves,
        "solver": s.method,
        "stages": s.seconds,
        "timings": timings.to_json(),
    });
    let summary = vec![format!(
        "wrote {} ({} points, {}, λ = {})",
        args.output.output.display(),
        result.points.len(),
        if args.paired { "one per pair" } else { "both clouds smoothed together" },
        super::smooth::lambda_text(s.lambda)
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}
