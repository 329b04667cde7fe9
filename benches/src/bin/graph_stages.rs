//! Stage breakdown of the EMST benchmark (`benches/benches/graph.rs`): kd-tree build, kNN and
//! EMST timed separately, and the EMST's share of the divan figure.
//!
//! ```text
//! graph_stages [--n 1000000] [--k 16] [--runs 3]
//! ```
//!
//! On the testkit sphere (radius 10, seed `0xbe7c_0003`, the divan bench's cloud), in the global
//! rayon pool (`RAYON_NUM_THREADS` sets its size), each run times: kd-tree build, all-points kNN,
//! and `euclidean_mst` (candidate keys, filter-Kruskal, linking), and, for reference,
//! `minimum_spanning_forest` over the same candidate edges given as a prebuilt `WeightedEdge`
//! list (the list built outside its timing). Prints one JSON object: every run and the medians.

use std::time::Instant;

use pointweave::graph::{euclidean_mst, minimum_spanning_forest, CsrGraph, WeightedEdge};
use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::progress::NoProgress;
use pointweave::spatial::KdTree;
use serde_json::json;

fn arg(args: &[String], name: &str, default: usize) -> usize {
    args.windows(2).find(|w| w[0] == name).and_then(|w| w[1].parse().ok()).unwrap_or(default)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (n, k, runs) = (arg(&args, "--n", 1_000_000), arg(&args, "--k", 16), arg(&args, "--runs", 3).max(1));
    let points = pointweave_testkit::shapes::sphere(n, 10.0, 0xbe7c_0003).points;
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
