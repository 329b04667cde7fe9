//! `pointweave check MESH`: the topology report of a triangle mesh.

use std::path::PathBuf;

use clap::Args;
use pointweave::mesh::WeldRule;

use crate::args::common::CommonArgs;
use crate::report::{emit, Timings};

/// Arguments of `check`.
#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Mesh file (ply, obj, off, stl).
    pub mesh: PathBuf,
    /// Which vertices to merge before the analysis: `exact` (bit-identical positions: duplicated
    /// seam vertices), `f32` (positions equal in single precision, as ../shared/peers/metrics.py
    /// does), or `none` (the connectivity exactly as written).
    #[arg(long, value_enum, default_value_t = Weld::Exact)]
    pub weld: Weld,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Vertex welding before the topology analysis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Weld {
    /// Merge bit-identical positions.
    Exact,
    /// Merge positions equal in `f32`.
    F32,
    /// No merging.
    None,
}

/// Runs `check`.
pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.mesh))?;
    let mesh = pointweave::TriMesh { vertices: data.cloud.positions, triangles: data.triangles };
    let report = timings
        .time("topology", || match args.weld {
            Weld::Exact => pointweave::mesh::topology_report_welded(&mesh, WeldRule::Exact),
            Weld::F32 => pointweave::mesh::topology_report_welded(&mesh, WeldRule::F32),
            Weld::None => pointweave::mesh::topology_report(&mesh),
        })
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.mesh.display()))?;
    let mut json = serde_json::to_value(&report)?;
    if let Some(obj) = json.as_object_mut() {
        obj.insert("command".into(), "check".into());
        obj.insert("input".into(), args.mesh.display().to_string().into());
        obj.insert("timings".into(), timings.to_json());
    }
    let yes = |b: bool| if b { "yes" } else { "no" };
    let genus = report.genus.map(|g| g.to_string()).unwrap_or_else(|| "n/a (not manifold)".into());
    let summary = vec![
        format!(
            "{}: {} vertices ({} referenced), {} faces, {} edges, {} components",
            args.mesh.display(),
            report.vertices,
            report.referenced_vertices,
            report.faces,
            report.edges,
            report.components
        ),
        format!(
            "boundary loops: {}, Euler characteristic: {}, genus: {}",
            report.boundary_loops, report.euler_characteristic, genus
        ),
        format!(
            "edge-manifold: {}, vertex-manifold: {}, closed: {}, consistently oriented: {}",
            yes(report.edge_manifold),
            yes(report.vertex_manifold),
            yes(report.closed),
            yes(report.consistently_oriented)
        ),
        format!(
            "degenerate faces: {}, duplicate faces: {}, unreferenced vertices: {}",
            report.degenerate_faces, report.duplicate_faces, report.unreferenced_vertices
        ),
    ];
    emit(args.common.json, args.common.quiet, &json, &summary)
}
