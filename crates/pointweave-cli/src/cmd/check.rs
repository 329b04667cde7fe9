//! `pointweave check MESH`: the topology report of a triangle mesh.

use std::path::PathBuf;

use clap::Args;

use crate::args::common::CommonArgs;
use crate::report::{emit, Timings};

/// Arguments of `check`.
#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Mesh file (ply, obj, off).
    pub mesh: PathBuf,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `check`.
pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.mesh))?;
    let mesh = pointweave::TriMesh { vertices: data.cloud.positions, triangles: data.triangles };
    let report = timings
        .time("topology", || pointweave::mesh::topology_report(&mesh))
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
