//! `pointweave boundary IN -o OUT [--points-only] [--criterion delaunay|knn] [--k K] [--gamma DEG]
//! [--gamma-low DEG] [--loop-k K]`: boundary points and closed, ordered boundary loops of a point
//! cloud (thesis chapter 5).
//!
//! OUT by extension: OBJ (the input points, then one `l` polyline per loop; a closed loop repeats
//! its first index at the end), PLY (the input points and an `edge` element), or JSON
//! (`{"loops":[{"indices":[...],"closed":true,"kind":"outer"|"hole"|"open","length":L,...}],
//! "boundary_points":[...]}`); indices refer to the input points. With `--points-only` no loops
//! are built: JSON lists the detected points, any point format gets the detected points as a
//! cloud (with their attributes).

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::boundary::{boundary_loops, BoundaryParams, BoundaryResult, Criterion, LoopParams};
use pointweave::io::Dataset;
use pointweave::progress::Progress;
use pointweave::{PointCloud, Polyline};
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::args::UsageError;
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// The neighbour set of the opening-angle test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CriterionArg {
    /// Delaunay neighbourhoods of the k nearest neighbours (default; k 16, 162°).
    Delaunay,
    /// All k nearest neighbours, as PCL and Open3D do (k 30, 90°).
    Knn,
}

/// Arguments of `boundary`.
#[derive(Args, Debug)]
pub struct BoundaryArgs {
    /// Input points (any point format; the normals, if present, decide the loops' orientation).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Only detect boundary points; build no loops.
    #[arg(long)]
    pub points_only: bool,
    /// Neighbour set of the opening-angle test.
    #[arg(long, value_enum, default_value = "delaunay")]
    pub criterion: CriterionArg,
    /// Neighbours per point (default: 16 for delaunay, 30 for knn).
    #[arg(long)]
    pub k: Option<usize>,
    /// Opening-angle threshold in degrees (default: 162 for delaunay, 90 for knn).
    #[arg(long, value_name = "DEG")]
    pub gamma: Option<f64>,
    /// Hysteresis threshold in degrees for points joined to boundary points (default: 135 for
    /// delaunay, none for knn).
    #[arg(long, value_name = "DEG")]
    pub gamma_low: Option<f64>,
    /// Neighbours per boundary point in the loop graph.
    #[arg(long, default_value_t = 6)]
    pub loop_k: usize,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `boundary`.
///
/// # Errors
/// Unreadable input, bad arguments, a failed stage, or an unwritable output.
pub fn run(args: BoundaryArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    let ext = args.output.output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let json_out = ext == "json";
    if !json_out {
        pointweave::io::Format::from_path(&args.output.output)?;
        if !args.points_only && !matches!(ext.as_str(), "obj" | "ply") {
            return Err(UsageError(format!(
                "{}: loops are written as OBJ, PLY or JSON (use --points-only for a point file)",
                args.output.output.display()
            ))
            .into());
        }
    }
    for (name, v) in [("--gamma", args.gamma), ("--gamma-low", args.gamma_low)] {
        if let Some(v) = v {
            if !(v > 0.0 && v < 360.0) {
                return Err(UsageError(format!("{name} {v}: expected degrees in (0, 360)")).into());
            }
        }
    }
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let name = args.input.display().to_string();
    let params = BoundaryParams {
        criterion: match args.criterion {
            CriterionArg::Delaunay => Criterion::Delaunay,
            CriterionArg::Knn => Criterion::Knn,
        },
        k: args.k,
        gamma: args.gamma.map(f64::to_radians),
        gamma_low: args.gamma_low.map(f64::to_radians),
        detect_only: args.points_only,
        loops: LoopParams { k: args.loop_k, ..LoopParams::default() },
    };
    let bar = Bar::new(args.common.show_progress());
    let result = timings
        .time("boundary", || boundary_loops(&data.cloud.positions, data.cloud.normals.as_deref(), &params, &bar));
    bar.finish();
    let result = result.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    timings.time("write", || write_output(&args, data, &result))?;
    let closed = result.loops.iter().filter(|l| l.closed).count();
    let report = json!({
        "command": "boundary",
        "input": name,
        "output": args.output.output.display().to_string(),
        "boundary_points": result.boundary_points.len(),
        "detected": result.detected.len(),
        "k": result.k,
        "gamma_degrees": result.gamma.to_degrees(),
        "gamma_low_degrees": result.gamma_low.to_degrees(),
        "median_reach": result.median_reach,
        "guaranteed_hole_radius": result.guaranteed_hole_radius,
        "loops": result.loops.iter().map(loop_summary).collect::<Vec<_>>(),
        "closed_loops": closed,
        "open_chains": result.loops.len() - closed,
        "graph": result.graph,
        "second_look": result.second_look,
        "rejected": result.rejected,
        "stages": crate::report::stages_json(&result.stage_seconds),
        "timings": timings.to_json(),
    });
    let summary = vec![format!(
        "wrote {} ({} boundary points; {closed} closed loops, {} open chains)",
        args.output.output.display(),
        result.boundary_points.len(),
        result.loops.len() - closed
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}

fn loop_summary(l: &pointweave::boundary::BoundaryLoop) -> serde_json::Value {
    json!({
        "points": l.indices.len(), "closed": l.closed, "kind": l.kind, "length": l.length, "method": l.method,
        "left_out": l.left_out, "non_edges": l.non_edges, "crossings": l.crossings,
        "side_agreement": l.side_agreement, "confidence": l.confidence,
    })
}

fn write_output(args: &BoundaryArgs, data: Dataset, result: &BoundaryResult) -> anyhow::Result<()> {
    let path = &args.output.output;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "json" {
        let body = json!({
            "loops": result.loops.iter().map(|l| json!({
                "indices": l.indices, "closed": l.closed, "kind": l.kind, "length": l.length,
                "method": l.method, "confidence": l.confidence,
            })).collect::<Vec<_>>(),
            "boundary_points": result.boundary_points,
        });
        let text = serde_json::to_string(&body)?;
        pointweave::io::atomic::write_atomic(path, |w| {
            w.write_all(text.as_bytes()).map_err(pointweave::io::atomic::os_err(path))
        })?;
        return Ok(());
    }
    let out = if args.points_only {
        let pick = |i: &u32| *i as usize;
        let ids: Vec<usize> = result.boundary_points.iter().map(pick).collect();
        let cloud = &data.cloud;
        Dataset::from_cloud(PointCloud {
            positions: ids.iter().map(|&i| cloud.positions[i]).collect(),
            normals: cloud.normals.as_ref().map(|n| ids.iter().map(|&i| n[i]).collect()),
            colors: cloud.colors.as_ref().map(|c| ids.iter().map(|&i| c[i]).collect()),
        })
    } else if ext == "ply" {
        let mut edges = Vec::new();
        for l in &result.loops {
            let n = l.indices.len();
            let steps = if l.closed { n } else { n.saturating_sub(1) };
            edges.extend((0..steps).map(|i| [l.indices[i], l.indices[(i + 1) % n]]));
        }
        Dataset { triangles: Vec::new(), edges, polylines: Vec::new(), texcoords: None, ..data }
    } else {
        let polylines =
            result.loops.iter().map(|l| Polyline { indices: l.indices.clone(), closed: l.closed }).collect();
        Dataset { triangles: Vec::new(), edges: Vec::new(), polylines, texcoords: None, ..data }
    };
    pointweave::io::write(path, &out, &args.output.options())?;
    Ok(())
}
