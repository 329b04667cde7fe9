//! The `pointweave` command-line tool: one file per subcommand under `cmd/`, shared flag groups
//! under `args/`.
//!
//! Exit codes: 0 success, 1 bad input or failure (one-line cause on stderr), 2 usage error.

mod args;
mod cmd;
mod progress;
mod report;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Point cloud processing with linear algebra and graph theory.
#[derive(Parser, Debug)]
#[command(name = "pointweave", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Counts, bounding box, spacing and attributes of a point cloud or mesh.
    Info(cmd::info::InfoArgs),
    /// Converts between formats (chosen from the extensions).
    Convert(cmd::convert::ConvertArgs),
    /// Estimates (and orients) normals with PCA on k-nearest or ball neighbourhoods.
    Normals(cmd::normals::NormalsArgs),
    /// Reports the topology of a triangle mesh (manifoldness, boundary loops, genus, ...).
    Check(cmd::check::CheckArgs),
    /// Builds a graph on the points (kNN, Euclidean MST, minimum spanning graph, Gabriel) and writes its edges.
    Graph(cmd::graph::GraphArgs),
    /// Maps a disc mesh (one boundary loop) onto a circle or square by a convex combination map; writes texture coordinates.
    Param(cmd::param::ParamArgs),
    /// Orders points sampled from one open curve along it (1D convex combination map) and writes the polyline.
    Curve(cmd::curve::CurveArgs),
    /// Boundary points and closed, ordered boundary loops of a point cloud (OBJ/PLY/JSON).
    Boundary(cmd::boundary::BoundaryArgs),
    /// Interpolating triangulation of a point cloud (meshless parameterization for disc-like clouds).
    Mesh(cmd::mesh::MeshArgs),
    /// Smooths a cloud, mesh, curve network or signal within a deviation budget (Tikhonov on the Laplacian).
    Smooth(cmd::smooth::SmoothArgs),
    /// The smooth average of two point clouds (paired point for point, or smoothed together).
    Average(cmd::average::AverageArgs),
    /// Renders a cloud, mesh or curves (and boundary loops over them) into a PNG image.
    Render(cmd::render::RenderArgs),
}

/// The message of the last panic (see the hook in `main`).
static LAST_PANIC: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // Panics are bugs, never the user's fault; report them in one line instead of a trace. The
    // hook only records the message: a panic that the library catches itself (the LAS/LAZ
    // decoder's, turned into a "corrupt data" error) must not print anything; one that reaches
    // here is reported below.
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let place = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = Some(format!("{place}: {msg}"));
        }
    }));
    // Ctrl-C stops at once: the temporary file of a write in progress is removed (an existing
    // output is never touched before the final rename), and the exit code is 130.
    let _ = ctrlc::set_handler(|| {
        pointweave::io::atomic::remove_unfinished();
        eprintln!("error: interrupted");
        std::process::exit(130);
    });
    let result = std::panic::catch_unwind(|| run(cli));
    match result {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(if e.is::<args::UsageError>() { 2 } else { 1 })
        }
        Err(_) => {
            let what = LAST_PANIC.lock().ok().and_then(|m| m.clone()).unwrap_or_default();
            eprintln!("error: internal error{what} (please report this bug)");
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Info(a) => cmd::info::run(a),
        Command::Convert(a) => cmd::convert::run(a),
        Command::Normals(a) => cmd::normals::run(a),
        Command::Check(a) => cmd::check::run(a),
        Command::Graph(a) => cmd::graph::run(a),
        Command::Param(a) => cmd::param::run(a),
        Command::Curve(a) => cmd::curve::run(a),
        Command::Smooth(a) => cmd::smooth::run(a),
        Command::Average(a) => cmd::average::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Boundary(a) => cmd::boundary::run(a),
        Command::Mesh(a) => cmd::mesh::run(a),
    }
}

/// The error chain on one line: `outer: inner: innermost`, without repeating a cause already
/// contained in its context.
fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out.replace('\n', " ")
}
