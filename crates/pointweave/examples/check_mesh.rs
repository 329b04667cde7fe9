//! Prints the topology report of a mesh file as JSON (what `pointweave check MESH --json` prints).
//!
//! ```text
//! cargo run --release -p pointweave --example check_mesh -- [--no-weld] MESH
//! ```
//!
//! Like the reference (`../shared/peers/metrics.py mesh`), vertices with equal `f32` positions are
//! welded first ([`pointweave::mesh::topology_report_welded`]); `--no-weld` reports the file as
//! written.
//!
//! Reads any format [`pointweave::io::read`] knows; polygons are fan-triangulated on reading.
//! Exit code 1 with a one-line message on stderr for unreadable or invalid input.

use std::process::ExitCode;

use pointweave::{mesh, TriMesh};

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let no_weld = args.iter().any(|a| a == "--no-weld");
    args.retain(|a| a != "--no-weld");
    let [path] = args.as_slice() else {
        eprintln!("usage: check_mesh [--no-weld] MESH");
        return ExitCode::from(2);
    };
    let data = match pointweave::io::read(std::path::Path::new(path)) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let m = TriMesh { vertices: data.cloud.positions, triangles: data.triangles };
    let report =
        if no_weld { mesh::topology_report(&m) } else { mesh::topology_report_welded(&m, mesh::WeldRule::F32) };
    match report {
        Ok(report) => {
            println!("{}", serde_json::to_string_pretty(&report).expect("a report always serializes"));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {path}: {e}");
            ExitCode::from(1)
        }
    }
}
