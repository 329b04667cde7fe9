//! `pointweave mesh IN -o OUT [--method auto|meshless] [--weights …] [--border …] [--k K]
//! [--solver …]`: an interpolating triangulation of a point cloud. The output's vertices are the
//! input points, in input order and with their attributes (normals, colours); only triangles are
//! added.
//!
//! `meshless` (thesis chapter 6) needs a disc-like cloud: one outer boundary. Other closed
//! boundary loops (holes) are treated as interior points by it, as in the thesis, and reported as
//! `holes_ignored`; `auto` picks by the number of closed boundary loops found (meshless for one).
//! A cloud that does not fit (no boundary, several pieces) is refused with what was found.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::io::Dataset;
use pointweave::param::Spacing;
use pointweave::progress::Progress;
use pointweave::reconstruct::{meshless, MeshlessBorder, MeshlessParams, MeshlessWeights};
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::cmd::param::{SolverArg, SpacingArg};
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// Triangulation methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Chosen from the boundary loops found (meshless for a disc-like cloud).
    Auto,
    /// Meshless parameterization (disc-like clouds; other loops are treated as interior).
    Meshless,
}

/// Interior weight choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MeshWeights {
    /// Mean value weights on the projected Delaunay star (the default).
    MeanValue,
    /// Shape-preserving weights on the projected Delaunay star.
    ShapePreserving,
    /// Uniform weights on the Delaunay neighbours.
    Uniform,
    /// Reciprocal distances to the k nearest neighbours (Floater–Reimers).
    Reciprocal,
}

/// Border choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MeshBorder {
    /// The unit circle (the default: strictly convex, the mesh boundary is exactly the loop).
    Circle,
    /// The unit square, corners at the loop's quarter points.
    Square,
    /// The loop's own positions in its best-fit plane (planar clouds).
    Own,
}

/// Arguments of `mesh`.
#[derive(Args, Debug)]
pub struct MeshArgs {
    /// Input points (any point format; normals in the file are used when all are valid).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Triangulation method.
    #[arg(long, value_enum, default_value = "auto")]
    pub method: MethodArg,
    /// Interior weights (meshless).
    #[arg(long, value_enum, default_value = "mean-value")]
    pub weights: MeshWeights,
    /// Where the outer boundary goes in the plane (meshless).
    #[arg(long, value_enum, default_value = "circle")]
    pub border: MeshBorder,
    /// Spacing of the boundary along the circle or square.
    #[arg(long, value_enum, default_value = "chord")]
    pub spacing: SpacingArg,
    /// Neighbours per point (normals, Delaunay neighbourhoods, boundary).
    #[arg(long, default_value_t = 16)]
    pub k: usize,
    /// Linear solver.
    #[arg(long, value_enum, default_value = "auto")]
    pub solver: SolverArg,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `mesh`.
///
/// # Errors
/// Unreadable input, bad arguments, a cloud the method does not fit, or an unwritable output.
pub fn run(args: MeshArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    pointweave::io::Format::from_path(&args.output.output)?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let name = args.input.display().to_string();
    let mut params = MeshlessParams {
        k: args.k,
        weights: match args.weights {
            MeshWeights::MeanValue => MeshlessWeights::MeanValue,
            MeshWeights::ShapePreserving => MeshlessWeights::ShapePreserving,
            MeshWeights::Uniform => MeshlessWeights::Uniform,
            MeshWeights::Reciprocal => MeshlessWeights::Reciprocal,
        },
        border: match args.border {
            MeshBorder::Circle => MeshlessBorder::Circle,
            MeshBorder::Square => MeshlessBorder::Square,
            MeshBorder::Own => MeshlessBorder::Own,
        },
        spacing: match args.spacing {
            SpacingArg::Uniform => Spacing::Uniform,
            SpacingArg::Chord => Spacing::ChordLength,
            SpacingArg::Centripetal => Spacing::Centripetal,
        },
        ..MeshlessParams::default()
    };
    params.solver.choice = args.solver.choice();
    let bar = Bar::new(args.common.show_progress());
    let result = timings.time("mesh", || meshless(&data.cloud.positions, data.cloud.normals.as_deref(), &params, &bar));
    bar.finish();
    let result = result.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let n = data.cloud.positions.len();
    let out = Dataset { triangles: result.mesh.triangles.clone(), edges: Vec::new(), polylines: Vec::new(), ..data };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let t = &result.topology;
    let report = json!({
        "command": "mesh",
        "input": name,
        "output": args.output.output.display().to_string(),
        "method": "meshless",
        "points": n,
        "points_used": t.referenced_vertices,
        "points_dropped": result.dropped.len(),
        "dropped": result.dropped,
        "outer_loop_points": result.outer_loop.len(),
        "holes_ignored": result.holes_ignored,
        "open_chains": result.open_chains,
        "weights": params.weights.name(),
        "fallback_points": result.fallback_points,
        "flipped_against_normals": result.flipped_against_normals,
        "solver": result.solve,
        "topology": t,
        "peak_memory_bytes": peak_memory_bytes(),
        "stages": result.stage_seconds.iter().map(|(k, v)| (k.to_string(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "timings": timings.to_json(),
    });
    let mut summary = vec![format!(
        "wrote {} ({} of {n} points, {} triangles, {} boundary loop(s), χ {}, {} flipped against the normals; {} solve)",
        args.output.output.display(),
        t.referenced_vertices,
        t.faces,
        t.boundary_loops,
        t.euler_characteristic,
        result.flipped_against_normals,
        result.solve.method.name()
    )];
    if result.holes_ignored > 0 {
        summary.push(format!(
            "note: {} hole loop(s) were treated as interior points (the meshless method fills holes)",
            result.holes_ignored
        ));
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}

/// Peak resident memory of this process so far (`VmHWM` on Linux; `null` elsewhere).
fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
