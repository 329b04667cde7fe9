//! `pointweave info IN`: counts, bounding box, spacing and attributes.

use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::report::{emit, Timings};

/// Arguments of `info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// Input file (ply, obj, off, stl, xyz, pcd, las, laz).
    pub input: PathBuf,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `info`.
pub fn run(args: InfoArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let points = &data.cloud.positions;
    let n = points.len();
    let bbox = pointweave::Aabb::from_points(points);
    let non_finite = points.iter().filter(|p| !p.is_finite()).count();
    let duplicates = count_exact_duplicates(points);
    // Spacing needs at least two distinct finite points.
    let spacing = if non_finite == 0 && n >= 2 {
        timings.time("spacing", || {
            pointweave::spatial::KdTree::new(points)
                .ok()
                .and_then(|tree| pointweave::neighbourhood::average_spacing(&tree).ok())
        })
    } else {
        None
    };
    let report = json!({
        "command": "info",
        "input": args.input.display().to_string(),
        "points": n,
        "triangles": data.triangles.len(),
        "edges": data.edges.len(),
        "polylines": data.polylines.len(),
        "attributes": {
            "normals": data.cloud.normals.is_some(),
            "colors": data.cloud.colors.is_some(),
            "texcoords": data.texcoords.is_some(),
        },
        "bounding_box": bbox.map(|b| json!({"min": b.min.to_array(), "max": b.max.to_array(), "diagonal": b.diagonal()})),
        "average_spacing": spacing,
        "non_finite_points": non_finite,
        "exact_duplicate_points": duplicates,
        "quantization": data.quantization,
        "timings": timings.to_json(),
    });
    let mut summary = vec![format!(
        "{}: {} points, {} triangles, {} edges, {} polylines",
        args.input.display(),
        n,
        data.triangles.len(),
        data.edges.len(),
        data.polylines.len()
    )];
    let mut attrs = vec![];
    if data.cloud.normals.is_some() {
        attrs.push("normals");
    }
    if data.cloud.colors.is_some() {
        attrs.push("colors");
    }
    if data.texcoords.is_some() {
        attrs.push("texcoords");
    }
    summary.push(format!("attributes: {}", if attrs.is_empty() { "none".to_string() } else { attrs.join(", ") }));
    if let Some(b) = bbox {
        summary.push(format!(
            "bounding box: min {:?} max {:?} (diagonal {})",
            b.min.to_array(),
            b.max.to_array(),
            b.diagonal()
        ));
    }
    match spacing {
        Some(s) => summary.push(format!("average spacing: {s}")),
        None => summary.push("average spacing: n/a (fewer than two distinct finite points)".into()),
    }
    if duplicates > 0 {
        summary.push(format!("exact duplicate points: {duplicates}"));
    }
    if non_finite > 0 {
        summary.push(format!("non-finite points: {non_finite}"));
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}

/// Number of points that exactly repeat an earlier point (bitwise-equal coordinates).
fn count_exact_duplicates(points: &[pointweave::Point3]) -> usize {
    let mut keys: Vec<[u64; 3]> = points.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect();
    keys.sort_unstable();
    keys.windows(2).filter(|w| w[0] == w[1]).count()
}
