//! `pointweave normals IN -o OUT`: PCA normals, oriented by MST propagation (default), towards a
//! viewpoint, or not at all.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::neighbourhood::{Length, Neighbourhood};
use pointweave::normals::{NormalParams, Orientation, OrientationOutcome, PcaScale};
use pointweave::Point3;
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// How to orient the normals.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Orient {
    /// Consistent orientation by propagation along a minimum spanning tree (Hoppe), outward per component.
    Mst,
    /// Every normal points towards `--viewpoint`.
    Viewpoint,
    /// Unoriented (the sign of each normal is arbitrary).
    None,
}

/// How much of each neighbourhood the plane is fitted to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Scale {
    /// The whole neighbourhood.
    Full,
    /// The largest flat enough prefix among 16/12/8/6 neighbours.
    Adaptive,
}

/// Arguments of `normals`.
#[derive(Args, Debug)]
pub struct NormalsArgs {
    /// Input point cloud (or mesh: its vertices are used).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Neighbours per point (default 16). With --radius: at most this many within the radius.
    #[arg(long, short = 'k')]
    pub k: Option<usize>,
    /// Ball neighbourhood radius, in the units of the coordinates.
    #[arg(long, conflicts_with = "radius_spacings")]
    pub radius: Option<f64>,
    /// Ball neighbourhood radius as a multiple of the average point spacing.
    #[arg(long, value_name = "FACTOR")]
    pub radius_spacings: Option<f64>,
    /// Orientation method (default: mst, or viewpoint when --viewpoint is given).
    #[arg(long, value_enum)]
    pub orient: Option<Orient>,
    /// Fit the plane to the whole neighbourhood (`full`: plain fixed-size PCA), or shrink it to
    /// 12, 8 or 6 neighbours where the full fit is not flat (`adaptive`, the default: thin parts
    /// and sharp bends get normals from their own side).
    #[arg(long, value_enum, default_value_t = Scale::Adaptive)]
    pub pca_scale: Scale,
    /// With --pca-scale adaptive: the largest surface variation λ0/(λ0+λ1+λ2) accepted as flat
    /// (default 0.02; range 0 to 1/3).
    #[arg(long, value_name = "S")]
    pub max_surface_variation: Option<f64>,
    /// With --orient mst: neighbours per point in the orientation graph (default: the PCA k, at
    /// most 16).
    #[arg(long, value_name = "K")]
    pub orient_k: Option<usize>,
    /// With --orient mst: nearest neighbours whose edges build the spanning tree (default 6);
    /// the other edges of the orientation graph only join what these leave apart.
    #[arg(long, value_name = "K")]
    pub orient_primary_k: Option<usize>,
    /// Viewpoint `x,y,z` for --orient viewpoint.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    pub viewpoint: Option<Point3>,
    #[command(flatten)]
    pub common: CommonArgs,
}

fn parse_point(s: &str) -> Result<Point3, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected x,y,z, got `{s}`"));
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p.parse::<f64>().map_err(|_| format!("`{p}` is not a number"))?;
        if !slot.is_finite() {
            return Err(format!("`{p}` is not finite"));
        }
    }
    Ok(Point3::from_array(v))
}

/// The neighbourhood selected by the flags.
fn neighbourhood(args: &NormalsArgs) -> anyhow::Result<Neighbourhood> {
    let radius = match (args.radius, args.radius_spacings) {
        (Some(r), _) => Some(Length::Absolute(r)),
        (None, Some(f)) => Some(Length::Spacings(f)),
        (None, None) => None,
    };
    if let Some(Length::Absolute(r) | Length::Spacings(r)) = radius {
        if !(r.is_finite() && r > 0.0) {
            crate::usage_bail!("the radius must be a positive number, got {r}");
        }
    }
    Ok(match (radius, args.k) {
        (None, k) => Neighbourhood::Knn { k: k.unwrap_or(16) },
        (Some(radius), None) => Neighbourhood::Ball { radius },
        (Some(radius), Some(k)) => Neighbourhood::Hybrid { k, radius },
    })
}

/// Runs `normals`.
pub fn run(args: NormalsArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    pointweave::io::Format::from_path(&args.output.output)?;
    let neighbourhood = neighbourhood(&args)?;
    let orient = match (args.orient, args.viewpoint) {
        (Some(Orient::Viewpoint), None) => crate::usage_bail!("--orient viewpoint needs --viewpoint x,y,z"),
        (Some(Orient::Viewpoint) | None, Some(v)) => Orientation::Viewpoint(v),
        (Some(Orient::Mst) | None, None) => Orientation::Mst { k: args.orient_k, primary_k: args.orient_primary_k },
        (Some(Orient::None), None) => Orientation::None,
        (Some(o), Some(_)) => crate::usage_bail!("--viewpoint only applies to --orient viewpoint, not {o:?}"),
    };
    if !matches!(orient, Orientation::Mst { .. }) && (args.orient_k.is_some() || args.orient_primary_k.is_some()) {
        crate::usage_bail!("--orient-k and --orient-primary-k apply to --orient mst only");
    }
    let scale = match (args.pca_scale, args.max_surface_variation) {
        (Scale::Full, None) => PcaScale::Full,
        (Scale::Full, Some(_)) => crate::usage_bail!("--max-surface-variation applies to --pca-scale adaptive only"),
        (Scale::Adaptive, None) => PcaScale::default(),
        (Scale::Adaptive, Some(s)) => PcaScale::Adaptive { max_surface_variation: s },
    };
    let mut timings = Timings::default();
    let mut data = timings.time("read", || super::read_input(&args.input))?;
    let params = NormalParams { neighbourhood, scale, orientation: orient };
    let bar = Bar::new(args.common.show_progress());
    let result = timings
        .time("normals", || pointweave::normals::estimate_normals(&data.cloud.positions, &params, &bar))
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.input.display()))?;
    data.cloud.normals = Some(result.normals().to_vec());
    timings.time("write", || pointweave::io::write(&args.output.output, &data, &args.output.options()))?;
    let mut flags = std::collections::BTreeMap::<String, usize>::new();
    for f in &result.pca.flags {
        *flags.entry(format!("{f:?}")).or_default() += 1;
    }
    let report = json!({
        "command": "normals",
        "input": args.input.display().to_string(),
        "output": args.output.output.display().to_string(),
        "points": data.cloud.positions.len(),
        "neighbourhood": params.neighbourhood,
        "pca_scale": params.scale,
        "orientation": result.orientation,
        "flags": flags,
        "timings": timings.to_json(),
        "stage_timings": result.timings,
    });
    let orientation = match &result.orientation {
        OrientationOutcome::None => "unoriented".to_string(),
        OrientationOutcome::Mst(r) => {
            format!("oriented by MST propagation: {} components, {} normals flipped", r.components, r.flipped)
        }
        OrientationOutcome::Viewpoint(r) => format!("oriented towards the viewpoint: {} normals flipped", r.flipped),
    };
    let mut summary = vec![format!(
        "wrote {} ({} points with normals; {orientation})",
        args.output.output.display(),
        data.cloud.positions.len(),
    )];
    let degenerate =
        flags.iter().filter(|(k, _)| k.as_str() != "Ok").map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>();
    if !degenerate.is_empty() {
        summary.push(format!("degenerate neighbourhoods: {}", degenerate.join(", ")));
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}
