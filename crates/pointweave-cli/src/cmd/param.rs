//! `pointweave param MESH -o OUT [--weights …] [--border circle|square] [--spacing …]`: a convex
//! combination map of a disc mesh (one boundary loop) onto a convex border, written as texture
//! coordinates (OBJ `vt` with `f v/vt`, or PLY `u`, `v` vertex properties). Faces stored with
//! mixed orientations are oriented consistently for the map (reported as `reoriented_faces`);
//! flipped triangles are counted against that orientation.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::io::Dataset;
use pointweave::laplacian::{Stencils, WeightKind};
use pointweave::linalg::SolverChoice;
use pointweave::mesh::{boundary_loops, orient_consistently};
use pointweave::param::{
    border_positions, convex_combination_map, flipped_triangles, BorderShape, ConvexMapParams, Spacing,
};
use pointweave::progress::Progress;
use pointweave::{Point3, TriMesh};
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// Weight choices of the CLI.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Weights {
    /// Tutte's uniform weights.
    Tutte,
    /// Reciprocal edge lengths (Fujiwara).
    Reciprocal,
    /// Cotangent (discrete harmonic) weights; refused where negative unless --allow-negative.
    Cotangent,
    /// Floater's mean value weights (the default: positive and linearly reproducing).
    MeanValue,
    /// Floater's shape-preserving weights.
    ShapePreserving,
}

impl Weights {
    fn kind(self) -> WeightKind {
        match self {
            Weights::Tutte => WeightKind::Uniform,
            Weights::Reciprocal => WeightKind::Reciprocal,
            Weights::Cotangent => WeightKind::Cotangent,
            Weights::MeanValue => WeightKind::MeanValue,
            Weights::ShapePreserving => WeightKind::ShapePreserving,
        }
    }
}

/// Border shape choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Border {
    /// The unit circle (strictly convex: no dividing edge can fold the map).
    Circle,
    /// The unit square, corners at the boundary's quarter points.
    Square,
}

/// Border spacing choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SpacingArg {
    /// Equal steps.
    Uniform,
    /// Steps proportional to the boundary edge lengths (the default).
    Chord,
    /// Steps proportional to the square roots of the edge lengths.
    Centripetal,
}

/// Linear solver choices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// Chosen from the matrix: Cholesky for symmetric weights (tutte, reciprocal, cotangent),
    /// LU otherwise, iterative when the factors would not fit in memory (the default).
    Auto,
    /// Sparse Cholesky (symmetric weights only).
    Cholesky,
    /// Sparse LU.
    Lu,
    /// Jacobi-preconditioned conjugate gradients (symmetric weights only).
    Cg,
    /// Jacobi-preconditioned BiCGSTAB (least memory).
    Bicgstab,
}

impl SolverArg {
    pub(crate) fn choice(self) -> SolverChoice {
        match self {
            SolverArg::Auto => SolverChoice::Auto,
            SolverArg::Cholesky => SolverChoice::Cholesky,
            SolverArg::Lu => SolverChoice::Lu,
            SolverArg::Cg => SolverChoice::ConjugateGradient,
            SolverArg::Bicgstab => SolverChoice::Bicgstab,
        }
    }
}

/// Arguments of `param`.
#[derive(Args, Debug)]
pub struct ParamArgs {
    /// Input triangle mesh with exactly one boundary loop.
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// Interior weights.
    #[arg(long, value_enum, default_value = "mean-value")]
    pub weights: Weights,
    /// Shape of the parameter domain.
    #[arg(long, value_enum, default_value = "circle")]
    pub border: Border,
    /// Spacing of the boundary vertices along the border.
    #[arg(long, value_enum, default_value = "chord")]
    pub spacing: SpacingArg,
    /// Use negative (cotangent) weights instead of refusing them; the map may then fold.
    #[arg(long)]
    pub allow_negative: bool,
    /// Linear solver.
    #[arg(long, value_enum, default_value = "auto")]
    pub solver: SolverArg,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Angle and area distortion of a map, per triangle against the 3D mesh.
struct Distortion {
    mean_angle_error_degrees: f64,
    max_angle_error_degrees: f64,
    /// Mean of `|log2 r|` with `r` the triangle's share of the parameter area over its share of
    /// the 3D area.
    mean_log2_area_ratio: f64,
    max_log2_area_ratio: f64,
}

fn distortion(mesh: &TriMesh, uv: &[[f64; 2]]) -> Distortion {
    let lift = |q: [f64; 2]| Point3::new(q[0], q[1], 0.0);
    let angles = |p: [Point3; 3]| -> [f64; 3] {
        let at = |a: Point3, b: Point3, c: Point3| (b - a).angle_between(c - a);
        [at(p[0], p[1], p[2]), at(p[1], p[2], p[0]), at(p[2], p[0], p[1])]
    };
    let area = |p: [Point3; 3]| 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
    let (mut a3, mut a2) = (Vec::new(), Vec::new());
    let (mut sum_angle, mut max_angle) = (0.0f64, 0.0f64);
    for t in &mesh.triangles {
        let p = t.map(|i| mesh.vertices[i as usize]);
        let q = t.map(|i| lift(uv[i as usize]));
        for (x, y) in angles(p).iter().zip(angles(q)) {
            let e = (x - y).abs().to_degrees();
            sum_angle += e;
            max_angle = max_angle.max(e);
        }
        a3.push(area(p));
        a2.push(area(q));
    }
    let (t3, t2): (f64, f64) = (a3.iter().sum(), a2.iter().sum());
    let logs: Vec<f64> = a3.iter().zip(&a2).map(|(x, y)| ((y / t2) / (x / t3)).log2().abs()).collect();
    let faces = mesh.triangles.len().max(1) as f64;
    Distortion {
        mean_angle_error_degrees: sum_angle / (3.0 * faces),
        max_angle_error_degrees: max_angle,
        mean_log2_area_ratio: logs.iter().sum::<f64>() / faces,
        max_log2_area_ratio: logs.iter().copied().fold(0.0, f64::max),
    }
}

/// Runs `param`.
pub fn run(args: ParamArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    pointweave::io::Format::from_path(&args.output.output)?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let name = args.input.display().to_string();
    if data.triangles.is_empty() {
        anyhow::bail!("{name}: no triangles: param needs a disc mesh (one boundary loop)");
    }
    let stored = TriMesh { vertices: data.cloud.positions.clone(), triangles: data.triangles.clone() };
    pointweave::mesh::validate(&stored).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    // Faces stored with mixed orientations are made consistent first (the majority orientation
    // is kept); the written faces are the input's, only the map uses the oriented copy.
    let oriented =
        timings.time("orient", || orient_consistently(&stored)).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let mesh = oriented.mesh;
    let loops = timings.time("boundary", || boundary_loops(&mesh)).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    if loops.len() != 1 {
        anyhow::bail!(
            "{name}: found {} boundary loops; param maps disc meshes, which have exactly one{}",
            loops.len(),
            if loops.is_empty() { " (this mesh is closed: cut it open first)" } else { "" }
        );
    }
    let boundary = &loops[0].indices;
    let referenced = {
        let mut r = vec![false; mesh.vertices.len()];
        mesh.triangles.iter().flatten().for_each(|&i| r[i as usize] = true);
        r
    };
    if let Some(v) = referenced.iter().position(|&r| !r) {
        anyhow::bail!(
            "{name}: vertex {v} is in no triangle, so it has no place in the map (remove unreferenced vertices first)"
        );
    }
    let rings =
        timings.time("rings", || Stencils::mesh_one_rings(&mesh)).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let shape = match args.border {
        Border::Circle => BorderShape::Circle,
        Border::Square => BorderShape::Square,
    };
    let spacing = match args.spacing {
        SpacingArg::Uniform => Spacing::Uniform,
        SpacingArg::Chord => Spacing::ChordLength,
        SpacingArg::Centripetal => Spacing::Centripetal,
    };
    let positions =
        border_positions(&mesh.vertices, boundary, shape, spacing).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let mut params = ConvexMapParams {
        weights: args.weights.kind(),
        allow_negative_weights: args.allow_negative,
        ..ConvexMapParams::default()
    };
    params.solver.choice = args.solver.choice();
    // The solve reports no counts; a named spinner shows that it runs (seconds to minutes at 1M
    // vertices, depending on the solver).
    let bar = Bar::new(args.common.show_progress());
    bar.start("convex combination map", 0);
    let map = timings.time("map", || convex_combination_map(&mesh.vertices, &rings, boundary, &positions, &params));
    bar.finish();
    let map = map.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let (flipped, _) = flipped_triangles(&map.uv, &mesh.triangles);
    let d = distortion(&mesh, &map.uv);
    let out = Dataset { texcoords: Some(map.uv.clone()), ..data };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let report = json!({
        "command": "param",
        "input": name,
        "output": args.output.output.display().to_string(),
        "vertices": mesh.vertices.len(),
        "triangles": mesh.triangles.len(),
        "boundary_vertices": boundary.len(),
        "weights": args.weights.kind().name(),
        "border": format!("{:?}", args.border).to_lowercase(),
        "spacing": format!("{:?}", args.spacing).to_lowercase(),
        "flipped_triangles": flipped,
        "reoriented_faces": oriented.flipped_faces,
        "negative_weights": map.negative_weights,
        "solver": map.solve,
        "mean_angle_error_degrees": d.mean_angle_error_degrees,
        "max_angle_error_degrees": d.max_angle_error_degrees,
        "mean_log2_area_ratio": d.mean_log2_area_ratio,
        "max_log2_area_ratio": d.max_log2_area_ratio,
        "timings": timings.to_json(),
    });
    let summary = vec![format!(
        "wrote {} ({} vertices, {} flipped triangles, {} weights on a {:?} border; {} solve, residual {:.1e}, mean angle error {:.2}°)",
        args.output.output.display(),
        mesh.vertices.len(),
        flipped,
        args.weights.kind().name(),
        args.border,
        map.solve.method.name(),
        map.solve.relative_residual,
        d.mean_angle_error_degrees
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}
