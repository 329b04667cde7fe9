//! `pointweave param MESH -o OUT [--weights …] [--border circle|square] [--spacing …]`: a convex
//! combination map of a disc mesh (one boundary loop) onto a convex border, written as texture
//! coordinates (OBJ `vt` with `f v/vt`, or PLY `u`, `v` vertex properties). Faces stored with
//! mixed orientations are oriented consistently for the map (reported as `reoriented_faces`);
//! flipped triangles are counted against that orientation.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use pointweave::io::Dataset;
use pointweave::laplacian::WeightKind;
use pointweave::linalg::SolverChoice;
use pointweave::param::{map_disc_mesh, BorderShape, ConvexMapParams, DiscMapParams, Spacing};
use pointweave::progress::Progress;
use pointweave::TriMesh;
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
    /// Chosen from the matrix: Cholesky for symmetric weights (tutte, reciprocal, cotangent);
    /// for the others multigrid-preconditioned BiCGSTAB from 50,000 unknowns on, LU below;
    /// iterative when the factors would not fit in memory (the default).
    Auto,
    /// Sparse Cholesky (symmetric weights only).
    Cholesky,
    /// Sparse LU.
    Lu,
    /// Jacobi-preconditioned conjugate gradients (symmetric weights only).
    Cg,
    /// Jacobi-preconditioned BiCGSTAB (least memory).
    Bicgstab,
    /// Aggregation multigrid as the preconditioner of CG (symmetric weights) or BiCGSTAB: the
    /// fastest for large clouds, memory proportional to the matrix.
    Multigrid,
}

impl SolverArg {
    pub(crate) fn choice(self) -> SolverChoice {
        match self {
            SolverArg::Auto => SolverChoice::Auto,
            SolverArg::Cholesky => SolverChoice::Cholesky,
            SolverArg::Lu => SolverChoice::Lu,
            SolverArg::Cg => SolverChoice::ConjugateGradient,
            SolverArg::Bicgstab => SolverChoice::Bicgstab,
            SolverArg::Multigrid => SolverChoice::Multigrid,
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

/// Runs `param`.
pub fn run(args: ParamArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    pointweave::io::Format::from_path(&args.output.output)?;
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let name = args.input.display().to_string();
    let mesh = TriMesh { vertices: data.cloud.positions.clone(), triangles: data.triangles.clone() };
    let mut params = DiscMapParams {
        border: match args.border {
            Border::Circle => BorderShape::Circle,
            Border::Square => BorderShape::Square,
        },
        spacing: match args.spacing {
            SpacingArg::Uniform => Spacing::Uniform,
            SpacingArg::Chord => Spacing::ChordLength,
            SpacingArg::Centripetal => Spacing::Centripetal,
        },
        map: ConvexMapParams {
            weights: args.weights.kind(),
            allow_negative_weights: args.allow_negative,
            ..ConvexMapParams::default()
        },
    };
    params.map.solver.choice = args.solver.choice();
    // The solve reports no counts; a named spinner shows that it runs (seconds to minutes at 1M
    // vertices, depending on the solver).
    let bar = Bar::new(args.common.show_progress());
    bar.start("convex combination map", 0);
    let disc = timings.time("map", || map_disc_mesh(&mesh, &params));
    bar.finish();
    let disc = disc.map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let (map, d, flipped) = (&disc.map, &disc.distortion, disc.flipped_triangles);
    let out = Dataset { texcoords: Some(map.uv.clone()), ..data };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let report = json!({
        "command": "param",
        "input": name,
        "output": args.output.output.display().to_string(),
        "vertices": mesh.vertices.len(),
        "triangles": mesh.triangles.len(),
        "boundary_vertices": disc.boundary.len(),
        "weights": args.weights.kind().name(),
        "border": format!("{:?}", args.border).to_lowercase(),
        "spacing": format!("{:?}", args.spacing).to_lowercase(),
        "flipped_triangles": flipped,
        "reoriented_faces": disc.reoriented_faces,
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
