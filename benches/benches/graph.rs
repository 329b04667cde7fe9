//! Graph and local Delaunay benchmarks on a 1M-point sphere (testkit `sphere`, radius 10, seed
//! `0xbe7c_0003`), issue 3's three measurements: kNN graph + Euclidean MST (k = 16 candidates,
//! KdTree build included), the Gabriel subgraph of the undirected k = 8 graph (blockers: all
//! points), and the Delaunay cover (k = 12; PCA frames included, no orientation). Targets:
//! EMST under 2 s, cover under 6 s on 2 threads. Run with
//! `cargo bench -p pointweave-benches --bench graph`.

use std::sync::OnceLock;

use divan::Bencher;
use pointweave::graph::{euclidean_mst, gabriel_subgraph, CsrGraph};
use pointweave::local_delaunay::{delaunay_cover, local_delaunay};
use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::normals::pca_normals;
use pointweave::progress::NoProgress;
use pointweave::spatial::KdTree;
use pointweave::Point3;

fn main() {
    divan::main();
}

const N: usize = 1_000_000;

fn sphere() -> &'static [Point3] {
    static CLOUD: OnceLock<Vec<Point3>> = OnceLock::new();
    CLOUD.get_or_init(|| pointweave_testkit::shapes::sphere(N, 10.0, 0xbe7c_0003).points)
}

/// KdTree build + all-points kNN (k = 16) + EMST.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn knn16_and_emst_1m(bencher: Bencher) {
    let points = sphere();
    bencher.bench(|| {
        let tree = KdTree::new(points).unwrap();
        let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k: 16 }, &NoProgress).unwrap();
        euclidean_mst(points, &nb).unwrap().total_length
    });
}

/// Gabriel subgraph of the undirected k = 8 graph (graph built outside the timing).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn gabriel_of_knn8_1m(bencher: Bencher) {
    let points = sphere();
    let tree = KdTree::new(points).unwrap();
    let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k: 8 }, &NoProgress).unwrap();
    let edges: Vec<[u32; 2]> = CsrGraph::from_neighbourhoods(&nb).edges().collect();
    bencher.bench(|| gabriel_subgraph(points, &edges, &tree).unwrap().len());
}

/// KdTree + kNN (k = 12) + PCA frames + local Delaunay + cover.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn delaunay_cover_k12_1m(bencher: Bencher) {
    let points = sphere();
    bencher.bench(|| {
        let tree = KdTree::new(points).unwrap();
        let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k: 12 }, &NoProgress).unwrap();
        let pca = pca_normals(points, &nb).unwrap();
        let d = local_delaunay(points, &nb, &pca.frames).unwrap();
        delaunay_cover(&d).len()
    });
}
