//! `pointweave render IN -o OUT.png [--loops LOOPS] [--view iso|front|back|top|bottom|left|right]
//! [--size WxH] [--shading flat|smooth] [--wireframe] [--point-size PX]`: a headless render of a
//! cloud (splats shaded by normal or depth), a mesh (boundary edges red, non-manifold magenta)
//! or curves, with boundary loops or other curves overlaid (`pointweave::render`).
//!
//! `--loops` takes what `pointweave boundary` writes: JSON (indices into IN's points), OBJ `l`
//! lines or PLY edges (with their own vertices); any file with polylines or edges will do.

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use pointweave::render::{render, write_png, Overlay, RenderParams, Shading, View, MAX_POINT_RADIUS};
use pointweave::{Point3, Polyline};
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::report::{emit, Timings};

/// Shading choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadingArg {
    /// One colour per face.
    Flat,
    /// Interpolated vertex normals.
    Smooth,
}

/// Arguments of `render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Input cloud, mesh or curves (ply, obj, off, stl, xyz, pcd, las, laz).
    pub input: PathBuf,
    /// Output image (.png).
    #[arg(long, short = 'o', value_name = "OUT.png")]
    pub output: PathBuf,
    /// Curves to draw over the input: boundary loops (JSON from `pointweave boundary`, OBJ `l`
    /// lines, PLY edges) or any file with polylines or edges.
    #[arg(long, value_name = "LOOPS")]
    pub loops: Option<PathBuf>,
    /// Where the camera looks from: iso (from +x −y +z), front (−y), back (+y), top (+z),
    /// bottom (−z), left (−x), right (+x); z up, y up for top and bottom.
    #[arg(long, default_value = "iso", value_parser = parse_view)]
    pub view: View,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x768", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Shading of triangles.
    #[arg(long, value_enum, default_value = "flat")]
    pub shading: ShadingArg,
    /// Draw every triangle edge.
    #[arg(long)]
    pub wireframe: bool,
    /// Radius of cloud points in pixels (default: from the point count and the image size).
    #[arg(long, value_name = "PX")]
    pub point_size: Option<f64>,
    #[command(flatten)]
    pub common: CommonArgs,
}

fn parse_view(s: &str) -> Result<View, String> {
    View::from_name(s).ok_or_else(|| format!("unknown view `{s}` (one of {})", View::names()))
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(|| format!("expected WIDTHxHEIGHT, got `{s}`"))?;
    let parse = |v: &str| v.trim().parse::<u32>().map_err(|_| format!("`{v}` is not a pixel count"));
    Ok((parse(w)?, parse(h)?))
}

/// The overlay in `path`: boundary JSON (indices into `points`) or a file with curves.
fn read_overlay(path: &Path, points: &[Point3]) -> anyhow::Result<Overlay> {
    let name = path.display();
    if path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("json")) {
        let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{name}: not JSON ({e})"))?;
        let loops = v.get("loops").and_then(|l| l.as_array()).ok_or_else(|| {
            anyhow::anyhow!("{name}: no \"loops\" array (expected the JSON of `pointweave boundary`)")
        })?;
        let mut polylines = Vec::new();
        for (k, l) in loops.iter().enumerate() {
            let indices = l
                .get("indices")
                .and_then(|i| i.as_array())
                .ok_or_else(|| anyhow::anyhow!("{name}: loop {k} has no \"indices\" array"))?
                .iter()
                .map(|i| i.as_u64().and_then(|i| u32::try_from(i).ok()))
                .collect::<Option<Vec<u32>>>()
                .ok_or_else(|| anyhow::anyhow!("{name}: loop {k} has an index that is not a point index"))?;
            let closed = l.get("closed").and_then(|c| c.as_bool()).unwrap_or(true);
            polylines.push(Polyline { indices, closed });
        }
        return Ok(Overlay { points: points.to_vec(), polylines, edges: Vec::new() });
    }
    let d = pointweave::io::read(path)?;
    if d.polylines.is_empty() && d.edges.is_empty() {
        anyhow::bail!("{name}: no polylines or edges to draw over the input");
    }
    Ok(Overlay { points: d.cloud.positions, polylines: d.polylines, edges: d.edges })
}

/// Runs `render`.
///
/// # Errors
/// Unreadable input or overlay, bad arguments, or an unwritable output.
pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    if !args.output.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        crate::usage_bail!("the output of render is a PNG image: name it OUT.png, got {}", args.output.display());
    }
    if let Some(r) = args.point_size {
        if !(r > 0.0 && r <= MAX_POINT_RADIUS) {
            crate::usage_bail!("--point-size must be a radius in pixels, 0 to {MAX_POINT_RADIUS}, got {r}");
        }
    }
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let overlay = match &args.loops {
        Some(p) => Some(timings.time("read overlay", || read_overlay(p, &data.cloud.positions))?),
        None => None,
    };
    let params = RenderParams {
        view: args.view,
        width: args.size.0,
        height: args.size.1,
        shading: match args.shading {
            ShadingArg::Flat => Shading::Flat,
            ShadingArg::Smooth => Shading::Smooth,
        },
        wireframe: args.wireframe,
        point_radius: args.point_size,
        ..RenderParams::default()
    };
    let name = args.input.display().to_string();
    let (image, drawn) = timings
        .time("render", || render(&data, overlay.as_ref(), &params))
        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    timings.time("write", || write_png(&args.output, &image))?;
    let report = json!({
        "command": "render",
        "input": name,
        "output": args.output.display().to_string(),
        "width": image.width,
        "height": image.height,
        "view": params.view,
        "shading": params.shading,
        "drawn": drawn,
        "overlay_curves": overlay.as_ref().map(|o| o.polylines.len() + o.edges.len()),
        "timings": timings.to_json(),
    });
    let summary = vec![format!(
        "wrote {} ({}x{}: {} triangles, {} points, {} segments, {} boundary edges; {:.0}% of the pixels drawn)",
        args.output.display(),
        image.width,
        image.height,
        drawn.triangles,
        drawn.points,
        drawn.segments,
        drawn.boundary_edges,
        100.0 * drawn.covered_fraction
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}
