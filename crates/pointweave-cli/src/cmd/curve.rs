//! `pointweave curve IN -o OUT [--k K] [--ends I,J] [--refine-passes P] [--refine-window W]`:
//! orders unorganized points sampled (with noise) from one open curve in 2D or 3D by the 1D
//! convex combination map (thesis §3.6.2) and writes the polyline: the input points, in input
//! order and with their attributes, plus one `l` polyline (OBJ) or edge list (PLY) through them
//! in curve order. Closed curves are refused with a clear error: they need the boundary-loop
//! machinery of chapters 4–5, which is not available yet.

use std::path::PathBuf;

use clap::Args;
use pointweave::io::Dataset;
use pointweave::param::{reconstruct_curve, CurveParams};
use pointweave::progress::Progress;
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::args::UsageError;
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// Longest edge over the median edge above which the summary warns of a jump between branches.
const JUMP_WARNING: f64 = 5.0;

/// Arguments of `curve`.
#[derive(Args, Debug)]
pub struct CurveArgs {
    /// Input points (any point format; faces and edges are ignored).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Neighbours per point in the map (the thesis uses 4 to 8).
    #[arg(long, default_value_t = 6)]
    pub k: usize,
    /// The two end points as input indices `I,J` (the order runs from I to J); found
    /// automatically when omitted.
    #[arg(long, value_name = "I,J")]
    pub ends: Option<String>,
    /// Refinement passes after the map (0: the map's order as it is).
    #[arg(long, default_value_t = 2)]
    pub refine_passes: usize,
    /// Half-width of the refinement windows, in points.
    #[arg(long, default_value_t = 16)]
    pub refine_window: usize,
    #[command(flatten)]
    pub common: CommonArgs,
}

fn parse_ends(s: &str) -> Result<[u32; 2], UsageError> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse::<u32>(), b.parse::<u32>()) {
            (Ok(a), Ok(b)) => Ok([a, b]),
            _ => Err(UsageError(format!("--ends {s}: expected two point indices I,J"))),
        },
        _ => Err(UsageError(format!("--ends {s}: expected two point indices I,J"))),
    }
}

/// Runs `curve`.
///
/// # Errors
/// Unreadable input, bad arguments, a cloud that is not one open curve, or an unwritable output.
pub fn run(args: CurveArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    pointweave::io::Format::from_path(&args.output.output)?;
    let ends = args.ends.as_deref().map(parse_ends).transpose()?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let name = args.input.display().to_string();
    let params = CurveParams {
        k: args.k,
        ends,
        refine_passes: args.refine_passes,
        refine_window: args.refine_window,
        ..CurveParams::default()
    };
    let bar = Bar::new(args.common.show_progress());
    bar.start("curve reconstruction", 0);
    let curve = timings.time("curve", || reconstruct_curve(&data.cloud.positions, &params));
    bar.finish();
    let curve = curve.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let out = Dataset {
        triangles: Vec::new(),
        edges: Vec::new(),
        polylines: vec![curve.polyline()],
        texcoords: None,
        ..data
    };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let jump = curve.longest_edge_ratio > JUMP_WARNING;
    let report = json!({
        "command": "curve",
        "input": name,
        "output": args.output.output.display().to_string(),
        "points": out.cloud.positions.len(),
        "duplicates": curve.duplicates,
        "k": args.k,
        "ends": curve.ends,
        "ends_found": curve.ends_found,
        "end_one_sidedness": curve.end_one_sidedness,
        "graph_edges": curve.graph_edges,
        "refined_moves": curve.refined_moves,
        "longest_edge_ratio": curve.longest_edge_ratio,
        "suspect_jump": jump,
        "solver": curve.solve,
        "stages": crate::report::stages_json(&curve.stage_seconds),
        "timings": timings.to_json(),
    });
    let mut summary = vec![format!(
        "wrote {} ({} points in curve order from {} to {}, ends {}; longest edge {:.1} x the median)",
        args.output.output.display(),
        out.cloud.positions.len(),
        curve.ends[0],
        curve.ends[1],
        if curve.ends_found { "found" } else { "given" },
        curve.longest_edge_ratio
    )];
    if jump {
        summary.push(format!(
            "warning: the longest edge is {:.1} times the median: the order probably jumps between nearby \
             branches (the sampling is sparse for k = {}); check the result or sample more densely",
            curve.longest_edge_ratio, args.k
        ));
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}
