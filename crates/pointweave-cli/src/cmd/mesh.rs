//! `pointweave mesh IN -o OUT [--method auto|meshless|holes] [--weights …] [--border …] [--k K]
//! [--solver …]`: an interpolating triangulation of a point cloud. The output's vertices are the
//! input points, in input order and with their attributes (normals, colours); only triangles are
//! added.
//!
//! `snap` (chapter 8) needs a closed cloud of any genus: volumetric snapping gives a closed,
//! manifold mesh on most of the points (`--voxel-size` / `--resolution` set the grid; unused
//! points stay as unreferenced vertices). `auto` takes `snap` when the boundary stage finds no
//! closed boundary loop.
//!
//! `meshless` (thesis chapter 6) needs a disc-like cloud: one outer boundary. Other closed
//! boundary loops (holes) are treated as interior points by it, as in the thesis, and reported as
//! `holes_ignored`. `holes` (chapter 7) keeps every hole open with virtual points. `auto` runs
//! the holes pipeline, which is the meshless one when the boundary stage finds no hole, and
//! reports which of the two it was. A cloud that does not fit (no boundary, several pieces) is
//! refused with what was found.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::io::Dataset;
use pointweave::param::Spacing;
use pointweave::progress::Progress;
use pointweave::reconstruct::{
    holes, meshless, snap, HolesParams, MeshlessBorder, MeshlessError, MeshlessParams, MeshlessWeights, SnapParams,
    VoxelSize,
};
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::cmd::param::{SolverArg, SpacingArg};
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// Triangulation methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Chosen from the boundary loops found (meshless for a disc-like cloud, holes with holes, snap
    /// for a closed cloud).
    Auto,
    /// Meshless parameterization (disc-like clouds; other loops are treated as interior).
    Meshless,
    /// Virtual points in every hole, holes kept open (clouds with holes).
    Holes,
    /// Volumetric snapping (closed clouds of any genus): closed, manifold output.
    Snap,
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
    /// Voxel size of the snapping grid, absolute (snap; default: --resolution × the spacing).
    #[arg(long, conflicts_with = "resolution")]
    pub voxel_size: Option<f64>,
    /// Voxel size of the snapping grid in mean nearest-neighbour spacings (snap; 1.0). Larger
    /// values give decimated meshes (fewer points used; thin parts merge, narrow tunnels close).
    #[arg(long)]
    pub resolution: Option<f64>,
    /// Neighbours per point for the snapping's normals and Delaunay cover (snap; 32).
    #[arg(long)]
    pub snap_k: Option<usize>,
    /// Smooth-snap iterations at most while folded triangles remain (snap; 10).
    #[arg(long)]
    pub smooth_snap_iterations: Option<usize>,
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
    let (positions, normals) = (&data.cloud.positions, data.cloud.normals.as_deref());
    let mut snap_params = SnapParams::default();
    if let Some(h) = args.voxel_size {
        snap_params.voxel = VoxelSize::Absolute(h);
    }
    if let Some(r) = args.resolution {
        snap_params.voxel = VoxelSize::Spacings(r);
    }
    if let Some(k) = args.snap_k {
        snap_params.k = k;
    }
    if let Some(t) = args.smooth_snap_iterations {
        snap_params.smooth_snap_iterations = t;
    }
    let run_snap = || snap(positions, normals, &snap_params, &bar).map_err(|e| anyhow::anyhow!("{name}: {e}"));
    let outcome = timings.time("mesh", || -> anyhow::Result<Outcome> {
        let fail = |e: MeshlessError| anyhow::anyhow!("{name}: {e}");
        match args.method {
            MethodArg::Meshless => meshless(positions, normals, &params, &bar).map(Outcome::Meshless).map_err(fail),
            MethodArg::Snap => run_snap().map(Outcome::Snap),
            MethodArg::Holes | MethodArg::Auto => {
                match holes(positions, normals, &HolesParams { meshless: params, ..HolesParams::default() }, &bar) {
                    Ok(r) => Ok(Outcome::Holes(r)),
                    Err(MeshlessError::NoBoundary { .. }) if args.method == MethodArg::Auto => {
                        run_snap().map(Outcome::Snap)
                    }
                    Err(e) => Err(fail(e)),
                }
            }
        }
    });
    bar.finish();
    let outcome = outcome?;
    if let Outcome::Snap(r) = &outcome {
        let out = Dataset { triangles: r.mesh.triangles.clone(), edges: Vec::new(), polylines: Vec::new(), ..data };
        timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
        return report_snap(&args, &name, r, timings);
    }
    let n = data.cloud.positions.len();
    let tri = match &outcome {
        Outcome::Meshless(r) => &r.triangulation,
        Outcome::Holes(r) => &r.triangulation,
        Outcome::Snap(_) => unreachable!("written above"),
    };
    let out = Dataset { triangles: tri.mesh.triangles.clone(), edges: Vec::new(), polylines: Vec::new(), ..data };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let t = &tri.topology;
    let mut report = json!({
        "command": "mesh",
        "input": name,
        "output": args.output.output.display().to_string(),
        "points": n,
        "points_used": t.referenced_vertices,
        "points_dropped": tri.dropped.len(),
        "dropped": tri.dropped,
        "outer_loop_points": tri.outer_loop.len(),
        "open_chains": tri.open_chains,
        "weights": params.weights.name(),
        "fallback_points": tri.fallback_points,
        "edge_flips": tri.edge_flips,
        "fold_patches": tri.fold_patches,
        "flipped_against_normals": tri.flipped_against_normals,
        "solver": tri.solve,
        "topology": t,
        "stages": crate::report::stages_json(&tri.stage_seconds),
    });
    let fields = match &outcome {
        Outcome::Meshless(r) => json!({ "method": "meshless", "holes_ignored": r.holes_ignored }),
        Outcome::Holes(r) => json!({
            "method": if args.method == MethodArg::Auto && r.hole_loops.is_empty() { "meshless" } else { "holes" },
            "holes": r.holes,
            "holes_not_laid_out": r.holes_not_laid_out,
            "holes_abandoned": r.holes_abandoned,
            "virtual_points": r.virtual_points,
            "virtual_discarded": r.virtual_discarded,
            "virtual_outside": r.virtual_outside,
            "rim_points_added": r.rim_points_added,
            "points_moved_out": r.points_moved_out,
            "constraint_conflicts": r.constraint_conflicts,
        }),
        Outcome::Snap(_) => json!({}),
    };
    if let (Some(obj), serde_json::Value::Object(more)) = (report.as_object_mut(), fields) {
        obj.extend(more);
        obj.insert("peak_memory_bytes".into(), json!(peak_memory_bytes()));
        obj.insert("timings".into(), timings.to_json());
    }
    let (flipped, solver) = (tri.flipped_against_normals, tri.solve.method.name());
    let mut summary = vec![format!(
        "wrote {} ({} of {n} points, {} triangles, {} boundary loop(s), χ {}, {flipped} flipped against the normals; {solver} solve)",
        args.output.output.display(),
        t.referenced_vertices,
        t.faces,
        t.boundary_loops,
        t.euler_characteristic,
    )];
    match &outcome {
        Outcome::Meshless(r) if r.holes_ignored > 0 => summary.push(format!(
            "note: {} hole loop(s) were treated as interior points and filled (--method holes keeps them open)",
            r.holes_ignored
        )),
        Outcome::Holes(r) if r.holes_not_laid_out > 0 => {
            summary.push(format!("note: {} hole(s) have no simple planar layout and were filled", r.holes_not_laid_out))
        }
        _ => {}
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}

/// The result of any method.
enum Outcome {
    Meshless(pointweave::reconstruct::MeshlessResult),
    Holes(pointweave::reconstruct::HolesResult),
    Snap(pointweave::reconstruct::SnapResult),
}

/// The report of a snapping run.
fn report_snap(
    args: &MeshArgs,
    name: &str,
    r: &pointweave::reconstruct::SnapResult,
    timings: Timings,
) -> anyhow::Result<()> {
    let t = &r.topology;
    let n = r.mesh.vertices.len();
    let report = json!({
        "command": "mesh",
        "method": "snap",
        "input": name,
        "output": args.output.output.display().to_string(),
        "points": n,
        "points_used": r.points_used,
        "points_unused": n - r.points_used,
        "spacing": r.spacing,
        "voxel_size": r.voxel_size,
        "resolution": r.voxel_size / r.spacing,
        "cover_triangles": r.cover_triangles,
        "black_voxels": r.black_voxels,
        "repair_voxels": r.repair_voxels,
        "closing_voxels": r.closing_voxels,
        "traced_faces": r.traced_faces,
        "tracer_bytes": r.tracer_bytes,
        "grid_vertices": r.grid_vertices,
        "surfaces": r.surfaces,
        "nested_skipped": r.nested_skipped,
        "pieces_dropped": r.pieces_dropped,
        "double_sided_points": r.double_sided_points,
        "duplicates_collapsed": r.duplicates_collapsed,
        "duplicates_moved": r.duplicates_moved,
        "edge_flips": r.edge_flips,
        "fold_vertices_removed": r.fold_vertices_removed,
        "fold_patches": r.fold_patches,
        "folds_initial": r.folds_initial,
        "folds": r.folds,
        "smooth_snap_iterations": r.smooth_snap_iterations,
        "leak_retries": r.leak_retries,
        "gaps_closed": r.gaps_closed,
        "fan_neighbours": r.fan_neighbours,
        "sampling_regularity": r.sampling_regularity,
        "topology": t,
        "stages": crate::report::stages_json(&r.stage_seconds),
        "peak_memory_bytes": peak_memory_bytes(),
        "timings": timings.to_json(),
    });
    let genus = t.genus.map_or("none".to_string(), |g| format!("{g}"));
    let summary = vec![format!(
        "wrote {} (snap: {} of {n} points, {} triangles, closed {}, manifold {}, genus {genus}, {} folds; voxel {:.3} spacings)",
        args.output.output.display(),
        r.points_used,
        t.faces,
        t.closed,
        t.edge_manifold && t.vertex_manifold,
        r.folds,
        r.voxel_size / r.spacing,
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}

/// Peak resident memory of this process so far (`VmHWM` on Linux; `null` elsewhere).
fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
