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
use pointweave::progress::Progress;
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
    /// The Delaunay cover: the union of the local Delaunay fans (written as triangles).
    DelaunayCover,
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
        Kind::DelaunayCover => pointweave::local_delaunay::DEFAULT_K,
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
    // The graph stages report no counts; a named spinner shows which one runs (the cover's
    // normal estimation reports its own stages).
    let stage = match args.kind {
        Kind::Knn => "knn graph",
        Kind::Mst => "spanning tree",
        Kind::Msg => "spanning graph",
        Kind::Gabriel => "gabriel test",
        Kind::DelaunayCover => "delaunay cover",
    };
    bar.start(stage, 0);
    let mut extra = serde_json::Map::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let edges: Vec<[u32; 2]> = match args.kind {
        Kind::DelaunayCover => {
            triangles =
                delaunay_cover(points, &index, &nb, &bar, &mut extra).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
            Vec::new()
        }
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
            gabriel_subgraph(points, &knn, &index).map_err(|e| anyhow::anyhow!("{name}: {e}"))?
        }
    };
    bar.finish();
    stages.insert("graph_seconds".into(), json!(t.elapsed().as_secs_f64()));
    let mut all_edges = edges.clone();
    all_edges.extend(triangles.iter().flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]]));
    let graph = CsrGraph::from_edges(points.len(), &all_edges).map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    let components = connected_components(&graph);
    let out = Dataset { cloud: data.cloud.clone(), edges, triangles, ..Dataset::default() };
    timings.time("write", || pointweave::io::write(&args.output.output, &out, &args.output.options()))?;
    let kind = match args.kind {
        Kind::DelaunayCover => "delaunay-cover".to_string(),
        k => format!("{k:?}").to_lowercase(),
    };
    let mut report = json!({
        "command": "graph",
        "kind": kind,
        "input": name,
        "output": args.output.output.display().to_string(),
        "points": points.len(),
        "k": k,
        "edges": graph.edge_count(),
        "triangles": out.triangles.len(),
        "components": components.count,
        "timings": timings.to_json(),
        "stage_timings": stages,
    });
    if let Some(obj) = report.as_object_mut() {
        obj.extend(extra);
    }
    let summary = vec![format!(
        "wrote {} ({kind}: {} points, {} edges, {} triangles, {} components)",
        args.output.output.display(),
        points.len(),
        graph.edge_count(),
        out.triangles.len(),
        components.count
    )];
    emit(args.common.json, args.common.quiet, &report, &summary)
}

/// The Delaunay cover of `points` from the kNN neighbourhoods `nb`: normals (default estimate,
/// oriented) give the tangent frames; each cover triangle is written counter-clockwise around
/// the normal of its first vertex. Adds `open_fans`, `collinear_fans`, `consistent_triangles`
/// (in all three vertices' fans) and their share to `extra`.
fn delaunay_cover(
    points: &[pointweave::Point3],
    index: &KdTree,
    nb: &pointweave::neighbourhood::Neighbourhoods,
    bar: &Bar,
    extra: &mut serde_json::Map<String, serde_json::Value>,
) -> anyhow::Result<Vec<[u32; 3]>> {
    let params = pointweave::normals::NormalParams::default();
    let normals = pointweave::normals::estimate_normals_with_index(index, &params, bar)?;
    bar.start("delaunay cover", 0);
    let d = pointweave::local_delaunay::local_delaunay(points, nb, &normals.pca.frames)?;
    let cover = pointweave::local_delaunay::delaunay_cover(&d);
    let consistent = cover.iter().filter(|(_, c)| *c == 3).count();
    extra.insert("open_fans".into(), json!(d.open.iter().filter(|&&o| o).count()));
    extra.insert("collinear_fans".into(), json!(d.collinear.iter().filter(|&&c| c).count()));
    extra.insert("consistent_triangles".into(), json!(consistent));
    extra.insert("consistent_share".into(), json!(consistent as f64 / cover.len().max(1) as f64));
    let n = normals.normals();
    Ok(cover
        .into_iter()
        .map(|([a, b, c], _)| {
            let (pa, pb, pc) = (points[a as usize], points[b as usize], points[c as usize]);
            if (pb - pa).cross(pc - pa).dot(n[a as usize]) < 0.0 {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect())
}
