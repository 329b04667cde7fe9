//! `pointweave convert IN OUT`: format conversion (formats from the extensions).

use std::path::PathBuf;

use clap::Args;
use pointweave::io::Format;
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::report::{emit, Timings};

/// Arguments of `convert`.
#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// Input file.
    pub input: PathBuf,
    /// Output file; written atomically.
    pub output: PathBuf,
    /// Write text instead of binary where the format has both (PLY, PCD).
    #[arg(long)]
    pub ascii: bool,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `convert`.
pub fn run(args: ConvertArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    // Fail on an unknown output format before reading a possibly large input.
    pointweave::io::Format::from_path(&args.output)?;
    let mut timings = Timings::default();
    let mut data = timings.time("read", || super::read_input(&args.input))?;
    let format = pointweave::io::Format::from_path(&args.output)?;
    let holds_topology = matches!(format, Format::Ply | Format::Obj | Format::Off | Format::Stl);
    let mut dropped = None;
    if !holds_topology && (!data.triangles.is_empty() || !data.edges.is_empty() || !data.polylines.is_empty()) {
        dropped = Some(
            json!({"triangles": data.triangles.len(), "edges": data.edges.len(), "polylines": data.polylines.len()}),
        );
        if !args.common.quiet {
            eprintln!(
                "note: {:?} stores points only; {} triangles, {} edges and {} polylines are not written",
                format,
                data.triangles.len(),
                data.edges.len(),
                data.polylines.len()
            );
        }
        data.triangles.clear();
        data.edges.clear();
        data.polylines.clear();
    }
    let options = pointweave::io::WriteOptions { ascii: args.ascii };
    timings.time("write", || pointweave::io::write(&args.output, &data, &options))?;
    let report = json!({
        "command": "convert",
        "input": args.input.display().to_string(),
        "output": args.output.display().to_string(),
        "points": data.cloud.positions.len(),
        "triangles": data.triangles.len(),
        "edges": data.edges.len(),
        "polylines": data.polylines.len(),
        "dropped": dropped,
        "timings": timings.to_json(),
    });
    let summary = vec![format!(
        "wrote {} ({} points, {} triangles)",
        args.output.display(),
        data.cloud.positions.len(),
        data.triangles.len()
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}
