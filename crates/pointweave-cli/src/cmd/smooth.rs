//! `pointweave smooth IN -o OUT [--sigma auto|S | --sse S | --lambda L | --max-deviation E]
//! [--laplacian isotropic|feature] [--weights …] [--k K] [--fixed-boundary] [--fixed FILE]
//! [--data-weights FILE] [--shared-junctions]`:
//! Tikhonov smoothing on the generalized Laplacian within a stated deviation budget (thesis
//! chapter 9), for point clouds, meshes (faces kept), OBJ polylines and curve networks, and
//! one-column signals (`.csv`/`.txt`/`.dat` with one value per line).
//!
//! What is smoothed is decided by the input: a one-column text file is a signal; a file with
//! triangles is a mesh; one with polylines (OBJ `l`) is a curve network (points on no polyline
//! stay where they are); anything else is a point cloud. A curve whose points all have the same
//! `z` is smoothed in the plane (its noise has one normal direction there, not two).
//!
//! Normals: a cloud's normals are re-estimated on the smoothed points (PCA over 16 neighbours)
//! and flipped to agree with the input's; a mesh's become the area-weighted normals of its
//! smoothed faces. Colours and all other attributes are kept.
//!
//! `--fixed` and `--data-weights` name input points (0-based, in file order). A cloud's exact
//! duplicates are smoothed as one graph vertex (`pointweave::smooth::kinds`): an index is mapped
//! to its vertex, so holding one copy holds every copy, and the weights of the copies combine to
//! `ω = √(Σ ω_i²)` (their data terms add up, the copies having one position).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use pointweave::io::IoError;
use pointweave::laplacian::WeightKind;
use pointweave::progress::Progress;
use pointweave::smooth::kinds::{columns, points_of};
use pointweave::smooth::{
    cloud_laplacian, feature_laplacian, mesh_laplacian, polyline_laplacian, signal_laplacian, smooth, Budget,
    CloudStencil, FeatureParams, Junctions, SmoothSolver, SmoothingGraph, CURVE_WEIGHTS, MESH_WEIGHTS,
};
use pointweave::{Point3, TriMesh, Vector3};
use serde_json::json;

use crate::args::budget::BudgetArgs;
use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::args::UsageError;
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// Laplacian choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LaplacianArg {
    /// L(n): smooths everywhere alike (the default).
    Isotropic,
    /// L(f): does not smooth across sharp features (creases, corners).
    Feature,
}

/// Weight choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum WeightsArg {
    /// Equal weights.
    Uniform,
    /// Reciprocal distances (the default for clouds and curves: no sliding along the curve).
    Reciprocal,
    /// Cotangent weights (meshes; can be negative).
    Cotangent,
    /// Mean value weights (the default for meshes).
    MeanValue,
}

/// Cloud stencil choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StencilArg {
    /// Symmetrized k nearest neighbours (the default).
    Knn,
    /// Local Delaunay neighbourhoods.
    Delaunay,
}

/// Solver choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Cholesky with the symbolic factor reused for every λ, CG when the factor would not fit
    /// in memory (the default).
    Auto,
    /// Always sparse Cholesky.
    Cholesky,
    /// Always Jacobi-preconditioned conjugate gradients.
    Cg,
    /// Always conjugate gradients preconditioned by smoothed-aggregation multigrid.
    Multigrid,
}

/// Arguments of `smooth`.
#[derive(Args, Debug)]
pub struct SmoothArgs {
    /// Input: point cloud, mesh, OBJ polylines, or a one-column signal (csv/txt/dat).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// The Laplacian.
    #[arg(long, value_enum, default_value_t = LaplacianArg::Isotropic)]
    pub laplacian: LaplacianArg,
    /// L(f): neighbours whose normals (tangents) differ by more than this many degrees are cut.
    #[arg(long, default_value_t = 35.0, value_name = "DEG")]
    pub theta_max: f64,
    /// L(f): damping scale in degrees.
    #[arg(long, default_value_t = 15.0, value_name = "DEG")]
    pub theta_sigma: f64,
    /// Weights (default: reciprocal for clouds and curves, mean-value for meshes, uniform for
    /// signals).
    #[arg(long, value_enum)]
    pub weights: Option<WeightsArg>,
    /// Stencils of a point cloud: the symmetrized k nearest neighbours, or the local Delaunay
    /// stars of the projected k nearest (rings: mean value weights).
    #[arg(long, value_enum, default_value_t = StencilArg::Knn)]
    pub stencil: StencilArg,
    /// Neighbours per point of a cloud (default 10 for knn, 16 for delaunay).
    #[arg(long)]
    pub k: Option<usize>,
    /// Meshes: keep the boundary vertices where they are.
    #[arg(long)]
    pub fixed_boundary: bool,
    /// Meshes: the discrete minimal surface spanning the mesh's boundary instead of a smoothing
    /// (cotangent harmonic maps with the boundary fixed, repeated until no vertex moves by more
    /// than 1e-6 of the diagonal; faces kept). No budget flags.
    #[arg(long, conflicts_with_all = ["sigma", "sse", "lambda", "max_deviation", "fixed", "data_weights", "laplacian", "weights"])]
    pub minimal_surface: bool,
    /// Hold the input points listed in FILE exactly where they are (0-based indices).
    ///
    /// FILE is text: 0-based input point indices, one per line or whitespace separated, `#`
    /// comments ignored. These are Dirichlet points: not smoothed, bit for bit their input
    /// position in the output. With --fixed-boundary both sets are held. A cloud's exact
    /// duplicates move as one: holding one copy holds them all.
    #[arg(long, value_name = "FILE")]
    pub fixed: Option<PathBuf>,
    /// Per-point data weights ω_i from FILE (one per input point and line).
    ///
    /// FILE is text: one positive finite number per input point, in input order, one per line
    /// (`#` comments and blank lines ignored). The data term becomes Σ ω_i² ‖x_i − p_i‖²: a
    /// heavier point stays closer to its input. Budgets count the weighted deviation (--sse
    /// the weighted SSE; --sigma's target becomes c·σ²·Σ ω_i² over the free points).
    #[arg(long, value_name = "FILE")]
    pub data_weights: Option<PathBuf>,
    /// Curve networks: smooth the junctions too (by default they stay fixed).
    #[arg(long)]
    pub shared_junctions: bool,
    /// Linear solver.
    #[arg(long, value_enum, default_value_t = SolverArg::Auto)]
    pub solver: SolverArg,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// What kind of input is smoothed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Cloud,
    Mesh,
    Curves,
    Signal,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Cloud => "point cloud",
            Kind::Mesh => "mesh",
            Kind::Curves => "curves",
            Kind::Signal => "signal",
        }
    }
}

fn weight_kind(args: &SmoothArgs, kind: Kind) -> Result<WeightKind, UsageError> {
    let w = match (args.weights, kind) {
        (Some(WeightsArg::Uniform), _) => WeightKind::Uniform,
        (Some(WeightsArg::Reciprocal), _) => WeightKind::Reciprocal,
        (Some(WeightsArg::Cotangent), Kind::Mesh) => WeightKind::Cotangent,
        (Some(WeightsArg::MeanValue), Kind::Mesh) => WeightKind::MeanValue,
        (Some(WeightsArg::Cotangent), Kind::Cloud) if args.stencil == StencilArg::Delaunay => WeightKind::Cotangent,
        (Some(WeightsArg::MeanValue), Kind::Cloud) if args.stencil == StencilArg::Delaunay => WeightKind::MeanValue,
        (Some(w @ (WeightsArg::Cotangent | WeightsArg::MeanValue)), k) => {
            return Err(UsageError(format!(
            "--weights {}: only meshes have the ordered 1-rings these weights need; a {} takes uniform or reciprocal",
            w.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default(),
            k.name()
        )))
        }
        (None, Kind::Mesh) => MESH_WEIGHTS,
        (None, Kind::Cloud) => cloud_stencil(args).default_weights(),
        (None, Kind::Signal) => WeightKind::Uniform,
        (None, Kind::Curves) => CURVE_WEIGHTS,
    };
    if kind == Kind::Signal && w != WeightKind::Uniform {
        return Err(UsageError("a signal's samples are equally spaced: only --weights uniform applies".into()));
    }
    Ok(w)
}

/// The cloud stencil of `--stencil` and `--k` (the library's default k when not given).
fn cloud_stencil(args: &SmoothArgs) -> CloudStencil {
    let stencil = match args.stencil {
        StencilArg::Knn => CloudStencil::KNN,
        StencilArg::Delaunay => CloudStencil::DELAUNAY,
    };
    args.k.map_or(stencil, |k| stencil.with_k(k))
}

/// λ in a JSON report: the number, or `"inf"` for the limit.
pub(crate) fn lambda_json(lambda: f64) -> serde_json::Value {
    if lambda.is_finite() {
        json!(lambda)
    } else {
        json!("inf")
    }
}

/// λ in a summary line.
pub(crate) fn lambda_text(lambda: f64) -> String {
    if lambda.is_finite() {
        format!("{lambda:.4e}")
    } else {
        "∞".into()
    }
}

/// Area-weighted vertex normals of a mesh (zero for unreferenced vertices).
fn mesh_normals(mesh: &TriMesh) -> Vec<Vector3> {
    let mut n = vec![Vector3::ZERO; mesh.vertices.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n.into_iter().map(|v| v.normalize_or_zero()).collect()
}

/// PCA normals of the smoothed cloud, flipped to agree with the input's.
fn cloud_normals(points: &[Point3], old: &[Vector3]) -> anyhow::Result<Vec<Vector3>> {
    use pointweave::neighbourhood::{compute, Neighbourhood};
    let tree = pointweave::spatial::KdTree::new(points)?;
    let k = 16.min(points.len().saturating_sub(1)).max(1);
    let nb = compute(&tree, Neighbourhood::Knn { k }, &pointweave::progress::NoProgress)?;
    let pca = pointweave::normals::pca_normals(points, &nb)?;
    Ok(pca.normals.iter().zip(old).map(|(&n, &o)| if n.dot(o) < 0.0 { -n } else { n }).collect())
}

/// The non-empty lines of a text file with their 1-based numbers, `#` comments cut off and
/// whitespace trimmed, and the number of lines.
fn content_lines(path: &Path, bytes: &[u8]) -> Result<(Vec<(usize, String)>, usize), IoError> {
    // A final line end does not start another line.
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let mut out = Vec::new();
    let mut count = 0;
    for (i, raw) in body.split(|&b| b == b'\n').enumerate() {
        count = i + 1;
        let text = std::str::from_utf8(raw)
            .map_err(|_| IoError::malformed(path, format!("line {count}"), "not UTF-8 text"))?;
        let text = text.split('#').next().unwrap_or("").trim();
        if !text.is_empty() {
            out.push((count, text.to_string()));
        }
    }
    Ok((out, count))
}

/// A `--data-weights` file: each weight with its line, and the number of lines.
type WeightsFile = (Vec<(f64, usize)>, usize);

/// Parses a `--data-weights` file: one positive finite weight per line whose square is a
/// positive finite number too (the solver works with `ω²`).
fn parse_weights(path: &Path) -> Result<WeightsFile, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
    let (lines, count) = content_lines(path, &bytes)?;
    let mut weights = Vec::with_capacity(lines.len());
    for (line, text) in lines {
        let bad = |message: String| IoError::malformed(path, format!("line {line}"), message);
        let fields: Vec<&str> = text.split_whitespace().collect();
        if fields.len() != 1 {
            return Err(bad(format!("expected one weight per line, found {} fields", fields.len())));
        }
        let token = fields[0];
        let w: f64 = token.parse().map_err(|_| bad(format!("`{token}` is not a number")))?;
        if !w.is_finite() {
            return Err(bad(format!("weight {token} is not finite")));
        }
        if w <= 0.0 {
            return Err(bad(format!("weight {token} is not positive (data weights must be positive and finite)")));
        }
        let w2 = w * w;
        if !(w2.is_finite() && w2 > 0.0) {
            return Err(bad(format!("weight {token} is out of range (its square must be a positive finite number)")));
        }
        weights.push((w, line));
    }
    Ok((weights, count))
}

/// The weights of a `--data-weights` file, one per input point (`n` of them).
fn check_weights(path: &Path, file: WeightsFile, n: usize, noun: &str) -> Result<Vec<f64>, IoError> {
    let (weights, lines) = file;
    if let Some(&(_, line)) = weights.get(n) {
        return Err(IoError::malformed(
            path,
            format!("line {line}"),
            format!("weight {} for an input of {n} {noun} (give one weight per input point)", n + 1),
        ));
    }
    if weights.len() < n {
        return Err(IoError::malformed(
            path,
            format!("line {}", lines.max(1)),
            format!(
                "the file ends after {} weights, but the input has {n} {noun} (give one weight per input point)",
                weights.len()
            ),
        ));
    }
    Ok(weights.into_iter().map(|(w, _)| w).collect())
}

/// Parses a `--fixed` file: 0-based point indices, whitespace separated, each with its line.
fn parse_fixed(path: &Path) -> Result<Vec<(u64, usize)>, IoError> {
    let bytes = std::fs::read(path).map_err(|e| IoError::os(path, e))?;
    let (lines, _) = content_lines(path, &bytes)?;
    let mut indices = Vec::new();
    for (line, text) in lines {
        for token in text.split_whitespace() {
            let i = token.parse::<u64>().map_err(|_| {
                let message = if token.parse::<i64>().is_ok() {
                    format!("index {token} is negative (indices are 0-based)")
                } else {
                    format!("`{token}` is not a point index (a non-negative integer)")
                };
                IoError::malformed(path, format!("line {line}"), message)
            })?;
            indices.push((i, line));
        }
    }
    Ok(indices)
}

/// The indices of a `--fixed` file, each below the number of input points `n`.
fn check_fixed(path: &Path, indices: Vec<(u64, usize)>, n: usize, noun: &str) -> Result<Vec<u32>, IoError> {
    indices
        .into_iter()
        .map(|(i, line)| match u32::try_from(i) {
            Ok(v) if (v as usize) < n => Ok(v),
            _ => Err(IoError::malformed(
                path,
                format!("line {line}"),
                format!("index {i} is out of range: the input has {n} {noun}, numbered 0 to {}", n.saturating_sub(1)),
            )),
        })
        .collect()
}

/// Runs `smooth`.
///
/// # Errors
/// Unreadable input, bad arguments, an input the smoothing cannot handle (named), failed
/// solves, or an unwritable output.
pub fn run(args: SmoothArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    let budget = args.budget.budget()?;
    let signal_in = pointweave::io::signal::is_signal_file(&args.input);
    if !signal_in {
        pointweave::io::Format::from_path(&args.output.output)?;
    }
    let name = args.input.display().to_string();
    // The point files are parsed before the input is read (their indices and count are checked
    // against it once read).
    let weights_file = args.data_weights.as_deref().map(parse_weights).transpose()?;
    let fixed_file = args.fixed.as_deref().map(parse_fixed).transpose()?;
    let mut timings = Timings::default();
    let bar = Bar::new(args.common.show_progress());
    // Read.
    let (dataset, signal) = if signal_in {
        let values = timings.time("read", || pointweave::io::signal::read_signal(&args.input))?;
        (None, Some(values))
    } else {
        (Some(timings.time("read", || super::read_input(&args.input))?), None)
    };
    let kind = match (&dataset, &signal) {
        (_, Some(_)) => Kind::Signal,
        (Some(d), _) if !d.triangles.is_empty() => Kind::Mesh,
        (Some(d), _) if !d.polylines.is_empty() => Kind::Curves,
        _ => Kind::Cloud,
    };
    if args.minimal_surface {
        let Some(mut d) = dataset.filter(|_| kind == Kind::Mesh) else {
            crate::usage_bail!("--minimal-surface applies to meshes; the input is a {}", kind.name());
        };
        return minimal_surface_run(&args, &name, &mut d, timings, &bar);
    }
    let weights = weight_kind(&args, kind)?;
    if args.fixed_boundary && kind != Kind::Mesh {
        crate::usage_bail!("--fixed-boundary applies to meshes; the input is a {}", kind.name());
    }
    if (args.stencil != StencilArg::Knn || args.k.is_some()) && kind != Kind::Cloud {
        crate::usage_bail!("--stencil and --k apply to point clouds; the input is a {}", kind.name());
    }
    if args.shared_junctions && kind != Kind::Curves {
        crate::usage_bail!("--shared-junctions applies to polylines; the input is a {}", kind.name());
    }
    if kind == Kind::Signal && args.laplacian == LaplacianArg::Feature {
        crate::usage_bail!("--laplacian feature needs a curve or surface (normals or tangents); a signal has neither");
    }
    let points = match (&dataset, &signal) {
        (_, Some(v)) => v.len(),
        (Some(d), _) => d.cloud.positions.len(),
        _ => unreachable!("one of the two was read"),
    };
    let noun = if kind == Kind::Signal { "samples" } else { "points" };
    let data_weights = match (weights_file, &args.data_weights) {
        (Some(file), Some(path)) => Some(check_weights(path, file, points, noun)?),
        _ => None,
    };
    let fixed_input = match (fixed_file, &args.fixed) {
        (Some(indices), Some(path)) => check_fixed(path, indices, points, noun)?,
        _ => Vec::new(),
    };
    // The Laplacian.
    bar.start("laplacian", 0);
    let planar = dataset.as_ref().is_some_and(|d| {
        let z = d.cloud.positions.first().map_or(0.0, |p| p.z);
        kind == Kind::Curves && d.cloud.positions.iter().all(|p| p.z == z)
    });
    let graph: anyhow::Result<SmoothingGraph> = timings.time("laplacian", || {
        Ok(match kind {
            Kind::Signal => signal_laplacian(signal.as_ref().map_or(0, Vec::len)),
            Kind::Mesh => {
                let d = dataset.as_ref().expect("read");
                let mesh = TriMesh { vertices: d.cloud.positions.clone(), triangles: d.triangles.clone() };
                mesh_laplacian(&mesh, weights, args.fixed_boundary)?
            }
            Kind::Curves => {
                let d = dataset.as_ref().expect("read");
                let junctions = if args.shared_junctions { Junctions::Shared } else { Junctions::Fixed };
                polyline_laplacian(&d.cloud.positions, &d.polylines, weights, junctions)?
            }
            Kind::Cloud => {
                let d = dataset.as_ref().expect("read");
                cloud_laplacian(&d.cloud.positions, cloud_stencil(&args), weights)?
            }
        })
    });
    bar.finish();
    let mut graph = graph.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    graph.hold_input_points(&fixed_input, points).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    if let Some(w) = &data_weights {
        graph.weigh_input_points(w, points).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    }
    let held = graph.held_input_points(points);
    let full: Vec<Vec<f64>> = match (&dataset, &signal) {
        (_, Some(v)) => vec![v.clone()],
        (Some(d), _) => {
            let mut c = columns(&d.cloud.positions);
            if planar {
                c.truncate(2);
            }
            c
        }
        _ => unreachable!("one of the two was read"),
    };
    let data = graph.restrict(&full);
    let mut corners = None;
    if args.laplacian == LaplacianArg::Feature {
        let p = FeatureParams { theta_sigma_degrees: args.theta_sigma, theta_max_degrees: args.theta_max };
        let lf = timings
            .time("feature", || feature_laplacian(&graph.laplacian, &data, graph.shape_dim, &p))
            .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        corners = Some(lf.corners);
        graph.laplacian = lf.matrix;
    }
    let solver = match args.solver {
        SolverArg::Auto => SmoothSolver::Auto,
        SolverArg::Cholesky => SmoothSolver::Cholesky,
        SolverArg::Cg => SmoothSolver::ConjugateGradient,
        SolverArg::Multigrid => SmoothSolver::Multigrid,
    };
    let mut params = graph.smooth_params(budget);
    params.options.solver = solver;
    bar.start("smoothing", 0);
    let result = timings.time("smooth", || smooth(&graph.laplacian, &data, &params));
    bar.finish();
    let result = result.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let x = graph.expand(result.x.clone());
    // Write.
    match (dataset, &signal) {
        (_, Some(_)) => {
            timings.time("write", || pointweave::io::signal::write_signal(&args.output.output, &x[0]))?;
        }
        (Some(mut d), _) => {
            let mut columns = x;
            if planar {
                columns.push(d.cloud.positions.iter().map(|p| p.z).collect());
            }
            d.cloud.positions = points_of(&columns);
            if d.cloud.normals.is_some() {
                let normals = timings.time("normals", || -> anyhow::Result<Vec<Vector3>> {
                    if kind == Kind::Mesh {
                        Ok(mesh_normals(&TriMesh {
                            vertices: d.cloud.positions.clone(),
                            triangles: d.triangles.clone(),
                        }))
                    } else {
                        cloud_normals(&d.cloud.positions, d.cloud.normals.as_deref().unwrap_or(&[]))
                    }
                })?;
                d.cloud.normals = Some(normals);
            }
            timings.time("write", || pointweave::io::write(&args.output.output, &d, &args.output.options()))?;
        }
        _ => unreachable!("one of the two was read"),
    }
    let n = full[0].len();
    let lambda = lambda_json(result.lambda);
    let sigma = match (budget, &result.noise) {
        (Budget::Sigma(s), _) => json!({"value": s, "estimated": false}),
        (_, Some(e)) => json!({"value": e.sigma, "estimated": true, "samples": e.samples}),
        _ => json!(null),
    };
    let report = json!({
        "command": "smooth",
        "input": name,
        "output": args.output.output.display().to_string(),
        "kind": kind.name(),
        "points": n,
        "graph_vertices": data[0].len(),
        "dimensions": data.len(),
        "shape_dimension": graph.shape_dim,
        "fixed": graph.fixed.len(),
        "fixed_points": held,
        "data_weights": data_weights.is_some(),
        "border_points": graph.unsmoothed,
        "laplacian": match args.laplacian { LaplacianArg::Isotropic => "isotropic", LaplacianArg::Feature => "feature" },
        "weights": weights.name(),
        "stencil": if kind == Kind::Cloud { json!(match args.stencil { StencilArg::Knn => "knn", StencilArg::Delaunay => "delaunay" }) } else { json!(null) },
        "corners_unsmoothed": corners,
        "budget": budget,
        "sigma": sigma,
        "lambda": lambda,
        "sse": result.sse,
        "normal_sse": result.normal_sse,
        "deviation": result.deviation,
        "target_sse": result.target_sse,
        "target_met": result.met,
        "max_deviation": result.max_deviation,
        "rms_deviation": (result.sse / n.max(1) as f64).sqrt(),
        "roughness_before": result.roughness_before,
        "roughness_after": result.roughness_after,
        "solves": result.solves,
        "solver": result.method,
        "gram_nonzeros": result.gram_nonzeros,
        "factor_nonzeros": result.factor_nonzeros,
        "max_norm": result.max_norm,
        "stages": result.seconds,
        "search": {"model": result.model, "solves": result.evaluations},
        "timings": timings.to_json(),
    });
    let mut summary = vec![format!(
        "wrote {} ({} {}, λ = {}, SSE {:.4e}{}, max deviation {:.4e}; roughness {:.3e} -> {:.3e})",
        args.output.output.display(),
        n,
        if kind == Kind::Signal { "samples" } else { "points" },
        lambda_text(result.lambda),
        result.sse,
        match (result.target_sse, result.normal_sse) {
            (Some(t), Some(normal)) => format!(", normal part {normal:.4e} of target {t:.4e}"),
            (Some(t), None) => format!(" of target {t:.4e}"),
            _ => String::new(),
        },
        result.max_deviation,
        result.roughness_before,
        result.roughness_after
    )];
    if args.fixed.is_some() {
        summary.push(format!("{held} {noun} held fixed"));
    }
    if let Some(e) = &result.noise {
        summary.push(format!("estimated noise σ = {:.4e} (from {} normal residuals)", e.sigma, e.samples));
    }
    if !result.met {
        summary.push("warning: the SSE target was not reached within λ ∈ [1e-14, 1e14]".into());
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}

/// `smooth --minimal-surface`: the minimal surface spanning the mesh's boundary.
fn minimal_surface_run(
    args: &SmoothArgs,
    name: &str,
    d: &mut pointweave::io::Dataset,
    mut timings: Timings,
    bar: &Bar,
) -> anyhow::Result<()> {
    let mesh = TriMesh { vertices: d.cloud.positions.clone(), triangles: d.triangles.clone() };
    let result = timings.time("minimal_surface", || {
        pointweave::smooth::minimal_surface(&mesh, &pointweave::smooth::MinimalSurfaceParams::default(), bar)
    })?;
    d.cloud.positions = result.positions.clone();
    if d.cloud.normals.is_some() {
        d.cloud.normals =
            Some(mesh_normals(&TriMesh { vertices: result.positions.clone(), triangles: d.triangles.clone() }));
    }
    timings.time("write", || pointweave::io::write(&args.output.output, d, &args.output.options()))?;
    let (before, after) = (result.areas[0], *result.areas.last().expect("the area before the first step"));
    let report = json!({
        "command": "smooth",
        "input": name,
        "output": args.output.output.display().to_string(),
        "kind": "mesh",
        "mode": "minimal-surface",
        "points": result.positions.len(),
        "iterations": result.iterations,
        "converged": result.converged,
        "stop": result.stop,
        "last_move": result.last_move,
        "area_before": before,
        "area_after": after,
        "timings": timings.to_json(),
    });
    let mut summary = vec![format!(
        "wrote {} (minimal surface of {} points: area {before:.6e} -> {after:.6e} in {} harmonic maps)",
        args.output.output.display(),
        result.positions.len(),
        result.iterations
    )];
    if !result.converged {
        summary.push(format!(
            "warning: vertices still moved by {:.2e} of the diagonal after {} steps",
            result.last_move, result.iterations
        ));
    }
    emit(args.common.json, args.common.quiet, &report, &summary)
}
