//! Stage breakdowns of the graph benchmarks (`benches/benches/graph.rs`): kd-tree build, kNN and
//! EMST timed separately; and the Delaunay cover's stages (kNN k = 12, PCA frames, local
//! Delaunay, cover) with, as the in-process reference, spade's full 2D Delaunay triangulation
//! built per point over the same projections (what `local_delaunay` did before its star
//! computation), checked to give the same neighbourhoods.
//!
//! ```text
//! graph_stages [--n 1000000] [--k 16] [--runs 3] [--cover]
//! ```
//!
//! On the testkit sphere (radius 10, seed `0xbe7c_0003`, the divan bench's cloud), in the global
//! rayon pool (`RAYON_NUM_THREADS` sets its size), each run times: kd-tree build, all-points kNN,
//! and `euclidean_mst` (candidate keys, filter-Kruskal, linking), and, for reference,
//! `minimum_spanning_forest` over the same candidate edges given as a prebuilt `WeightedEdge`
//! list (the list built outside its timing). With `--cover` it times the cover's stages instead.
//! Prints one JSON object: every run and the medians.

use std::time::Instant;

use pointweave::graph::{euclidean_mst, minimum_spanning_forest, CsrGraph, WeightedEdge};
use pointweave::local_delaunay::{delaunay_cover, local_delaunay, DelaunayNeighbourhoods};
use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::normals::{pca_normals, LocalFrame};
use pointweave::progress::NoProgress;
use pointweave::spatial::KdTree;
use pointweave::Point3;
use rayon::prelude::*;
use serde_json::json;
use spade::{DelaunayTriangulation, Point2, Triangulation};

fn arg(args: &[String], name: &str, default: usize) -> usize {
    args.windows(2).find(|w| w[0] == name).and_then(|w| w[1].parse().ok()).unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Point `i`'s Delaunay neighbours by spade's full triangulation of its projected neighbours
/// (the projection of `local_delaunay`), as a sorted set.
fn spade_neighbours(points: &[Point3], i: usize, neighbours: &[u32], frame: &LocalFrame) -> Vec<u32> {
    let centre = points[i];
    let reach = neighbours.iter().map(|&j| points[j as usize].distance(centre)).fold(0.0f64, f64::max);
    if reach == 0.0 {
        return Vec::new();
    }
    let inv = 1.0 / reach;
    let mut tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
    let origin = tri.insert(Point2::new(0.0, 0.0)).expect("finite");
    let mut owner = vec![u32::MAX];
    for &j in neighbours {
        let d = points[j as usize] - centre;
        if let Ok(h) = tri.insert(Point2::new(d.dot(frame.tangent1) * inv, d.dot(frame.tangent2) * inv)) {
            if h.index() == owner.len() {
                owner.push(j);
            }
        }
    }
    let mut out: Vec<u32> = tri.vertex(origin).out_edges().map(|e| owner[e.to().index()]).collect();
    out.sort_unstable();
    out
}

fn sorted_row(d: &DelaunayNeighbourhoods, i: usize) -> Vec<u32> {
    let mut r = d.of(i).to_vec();
    r.sort_unstable();
    r
}

fn cover_runs(points: &[Point3], runs: usize) -> Vec<serde_json::Value> {
    let tree = KdTree::new(points).expect("finite points");
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k: 12 }, &NoProgress).expect("valid k");
            let knn = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let pca = pca_normals(points, &nb).expect("valid");
            let frames = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let d = local_delaunay(points, &nb, &pca.frames).expect("valid");
            let star = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let cover = delaunay_cover(&d);
            let cover_time = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let reference: Vec<Vec<u32>> = (0..points.len())
                .into_par_iter()
                .map(|i| spade_neighbours(points, i, nb.of(i), &pca.frames[i]))
                .collect();
            let spade_time = t.elapsed().as_secs_f64();
            let differing = (0..points.len()).filter(|&i| sorted_row(&d, i) != reference[i]).count();
            json!({
                "knn12_s": knn, "pca_frames_s": frames, "local_delaunay_s": star, "cover_s": cover_time,
                "spade_per_point_s": spade_time, "spade_over_star": spade_time / star,
                "cover_triangles": cover.len(), "neighbourhoods_differing_from_spade": differing,
            })
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (n, k, runs) = (arg(&args, "--n", 1_000_000), arg(&args, "--k", 16), arg(&args, "--runs", 3).max(1));
    let points = pointweave_testkit::shapes::sphere(n, 10.0, 0xbe7c_0003).points;
    if args.iter().any(|a| a == "--cover") {
        let rows = cover_runs(&points, runs);
        let col = |name: &str| median(rows.iter().map(|r| r[name].as_f64().unwrap_or(f64::NAN)).collect());
        let names = ["knn12_s", "pca_frames_s", "local_delaunay_s", "cover_s", "spade_per_point_s", "spade_over_star"];
        let medians: serde_json::Map<String, serde_json::Value> =
            names.iter().map(|&m| (m.to_string(), json!(col(m)))).collect();
        let report = json!({ "n": n, "threads": rayon::current_num_threads(), "median": medians, "runs": rows });
        println!("{}", serde_json::to_string_pretty(&report).expect("serializable"));
        return;
    }
    let mut rows = Vec::new();
    for _ in 0..runs {
        let t = Instant::now();
        let tree = KdTree::new(&points).expect("finite points");
        let build = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k }, &NoProgress).expect("valid k");
        let knn = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let emst = euclidean_mst(&points, &nb).expect("valid candidates");
        let emst_time = t.elapsed().as_secs_f64();
        let edges: Vec<WeightedEdge> = CsrGraph::from_neighbourhoods(&nb)
            .edges()
            .map(|[i, j]| WeightedEdge { i, j, weight: points[i as usize].distance(points[j as usize]) })
            .collect();
        let t = Instant::now();
        let kruskal = minimum_spanning_forest(n, &edges).expect("valid edges");
        let kruskal_time = t.elapsed().as_secs_f64();
        rows.push(json!({
            "build_s": build, "knn_s": knn, "emst_s": emst_time, "kruskal_s": kruskal_time,
                        "candidate_components": emst.candidate_components,
            "same_length": emst.candidate_components > 1 || emst.total_length == kruskal.total_weight,
            "total_length": emst.total_length,
        }));
    }
    let col = |name: &str| median(rows.iter().map(|r| r[name].as_f64().unwrap_or(f64::NAN)).collect());
    let report = json!({
        "n": n, "k": k, "threads": rayon::current_num_threads(),
        "median": {
            "build_s": col("build_s"), "knn_s": col("knn_s"), "emst_s": col("emst_s"),
            "kruskal_s": col("kruskal_s"),
            "build_knn_emst_s": col("build_s") + col("knn_s") + col("emst_s"),
        },
        "runs": rows,
    });
    println!("{}", serde_json::to_string_pretty(&report).expect("serializable"));
}
