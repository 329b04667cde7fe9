//! `pointweave graph IN -o OUT --kind knn|mst|msg|gabriel`: graphs on the points, written as
//! edges (PLY `edge` element, or OBJ two-vertex `l` lines) on the input points.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};
use pointweave::graph::{
    connected_components, euclidean_mst, gabriel_subgraph, minimum_spanning_graph, CsrGraph, WeightedEdge,
};
use pointweave::io::Dataset;
use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::spatial::KdTree;
use serde_json::json;

use crate::args::common::CommonArgs;
use crate::args::output::OutputArgs;
use crate::progress::Bar;
use crate::report::{emit, Timings};

/// Which graph to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// The undirected kNN graph: i–j when either is among the other's k nearest.
    Knn,
    /// The Euclidean minimum spanning tree (from the kNN graph, linked exactly where it is not connected).
    Mst,
    /// The minimum spanning graph: the MST plus edges that close cycles of more than --min-cycle edges.
    Msg,
    /// The Gabriel subgraph of the kNN graph (no point strictly inside an edge's diametral ball).
    Gabriel,
}

/// Arguments of `graph`.
#[derive(Args, Debug)]
pub struct GraphArgs {
    /// Input point cloud (or mesh: its vertices are used).
    pub input: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
    /// The graph to build.
    #[arg(long, value_enum)]
    pub kind: Kind,
    /// Neighbours per point of the kNN (candidate) graph (default 16 for mst and msg, 8 for knn
    /// and gabriel).
    #[arg(long, short = 'k')]
    pub k: Option<usize>,
    /// With --kind msg: an edge closing a cycle is kept when the cycle has more than this many
    /// edges (default 12).
    #[arg(long, value_name = "EDGES")]
    pub min_cycle: Option<usize>,
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `graph`.
pub fn run(args: GraphArgs) -> anyhow::Result<()> {
    args.common.apply()?;
    pointweave::io::Format::from_path(&args.output.output)?;
    if args.min_cycle.is_some() && args.kind != Kind::Msg {
        crate::usage_bail!("--min-cycle applies to --kind msg only");
    }
    let k = args.k.unwrap_or(match args.kind {
        Kind::Mst | Kind::Msg => 16,
        Kind::Knn | Kind::Gabriel => 8,
    });
    let min_cycle = args.min_cycle.unwrap_or(12);
    if min_cycle < 3 {
        crate::usage_bail!("--min-cycle must be at least 3 (a triangle), got {min_cycle}");
    }
    let mut timings = Timings::default();
    let data = timings.time("read", || super::read_input(&args.input))?;
    let points = &data.cloud.positions;
    let name = args.input.display().to_string();
    let bar = Bar::new(args.common.show_progress());
    let mut stages = serde_json::Map::new();
    let t = Instant::now();
    let index = KdTree::new(points).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let nb =
        neighbourhood::compute(&index, Neighbourhood::Knn { k }, &bar).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    stages.insert("knn_seconds".into(), json!(t.elapsed().as_secs_f64()));
    let t = Instant::now();
    let mut extra = serde_json::Map::new();
    let edges: Vec<[u32; 2]> = match args.kind {
        Kind::Knn => CsrGraph::from_neighbourhoods(&nb).edges().collect(),
        Kind::Mst => {
            let tree = euclidean_mst(points, &nb).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            extra.insert("total_length".into(), json!(tree.total_length));
            extra.insert("candidate_components".into(), json!(tree.candidate_components));
            extra.insert("linking_edges".into(), json!(tree.linking_edges));
            tree.edges.iter().map(|e| [e.i, e.j]).collect()
        }
        Kind::Msg => {
            let candidates: Vec<WeightedEdge> = CsrGraph::from_neighbourhoods(&nb)
                .edges()
                .map(|[i, j]| WeightedEdge { i, j, weight: points[i as usize].distance(points[j as usize]) })
                .collect();
            let msg = minimum_spanning_graph(points.len(), &candidates, min_cycle)
                .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            extra.insert("min_cycle".into(), json!(min_cycle));
            msg.iter().map(|e| [e.i, e.j]).collect()
        }
        Kind::Gabriel => {
            let knn: Vec<[u32; 2]> = CsrGraph::from_neighbourhoods(&nb).edges().collect();
            extra.insert("candidate_edges".into(), json!(knn.len()));
            gabriel_subgraph(points, &knn, &index)
        }
    };
    stages.insert("graph_seconds".into(), json!(t.elapsed().as_secs_f64()));
    let graph = CsrGraph::from_edges(points.len(), &edges).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let components = connected_components(&graph);
    let out = Dataset { cloud: data.cloud.clone(), edges, ..Dataset::default() };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let kind = format!("{:?}", args.kind).to_lowercase();
    let mut report = json!({
        "command": "graph",
        "kind": kind,
        "input": name,
        "output": args.output.output.display().to_string(),
        "points": points.len(),
        "k": k,
        "edges": out.edges.len(),
        "components": components.count,
        "timings": timings.to_json(),
        "stage_timings": stages,
    });
    if let Some(obj) = report.as_object_mut() {
        obj.extend(extra);
    }
    let summary = vec![format!(
        "wrote {} ({kind} graph: {} points, {} edges, {} components)",
        args.output.output.display(),
        points.len(),
        out.edges.len(),
        components.count
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}
