//! Normal estimation benchmarks on a 1M-point sphere (testkit `sphere`, radius 10, seed
//! `0xbe7c_0003`): kNN (k = 16, KdTree build included) + PCA normals, PCA alone, MST orientation
//! alone (k = 16 graph), and the whole `estimate_normals` stage. Run with
//! `cargo bench -p pointweave-benches --bench normals`; the rayon pool uses every core (2 on the
//! project's machines). Peers (Open3D): `estimate_normals` ~10 s, `orient_normals_consistent_tangent_plane`
//! ~80 s on the same machine.

use std::sync::OnceLock;

use divan::Bencher;
use pointweave::neighbourhood::{self, Neighbourhood, Neighbourhoods};
use pointweave::normals::{estimate_normals, orient_mst, pca_normals, NormalParams};
use pointweave::progress::NoProgress;
use pointweave::spatial::KdTree;
use pointweave::{Point3, Vector3};

fn main() {
    divan::main();
}

const N: usize = 1_000_000;
const K: usize = 16;

fn sphere() -> &'static [Point3] {
    static CLOUD: OnceLock<Vec<Point3>> = OnceLock::new();
    CLOUD.get_or_init(|| pointweave_testkit::shapes::sphere(N, 10.0, 0xbe7c_0003).points)
}

fn knn() -> &'static Neighbourhoods {
    static NB: OnceLock<Neighbourhoods> = OnceLock::new();
    NB.get_or_init(|| {
        let tree = KdTree::new(sphere()).unwrap();
        neighbourhood::compute(&tree, Neighbourhood::Knn { k: K }, &NoProgress).unwrap()
    })
}

fn unoriented() -> &'static [Vector3] {
    static N: OnceLock<Vec<Vector3>> = OnceLock::new();
    N.get_or_init(|| pca_normals(sphere(), knn()).unwrap().normals)
}

/// KdTree build + all-points kNN (k = 16) + PCA normals.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn knn16_and_pca_1m(bencher: Bencher) {
    let points = sphere();
    bencher.bench(|| {
        let tree = KdTree::new(points).unwrap();
        let nb = neighbourhood::compute(&tree, Neighbourhood::Knn { k: K }, &NoProgress).unwrap();
        pca_normals(points, &nb).unwrap().normals.len()
    });
}

/// PCA normals from precomputed neighbourhoods.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn pca_only_1m(bencher: Bencher) {
    let (points, nb) = (sphere(), knn());
    bencher.bench(|| pca_normals(points, nb).unwrap().normals.len());
}

/// MST orientation (k = 16 graph) of precomputed unoriented normals.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn orient_mst_1m(bencher: Bencher) {
    let (points, nb) = (sphere(), knn());
    bencher
        .with_inputs(|| unoriented().to_vec())
        .bench_local_values(|mut normals| orient_mst(points, &mut normals, nb).unwrap().flipped);
}

/// The whole stage with default parameters (index, kNN k = 16, PCA, MST orientation).
#[divan::bench(sample_count = 2, sample_size = 1)]
fn estimate_normals_default_1m(bencher: Bencher) {
    let points = sphere();
    bencher.bench(|| estimate_normals(points, &NormalParams::default(), &NoProgress).unwrap().pca.normals.len());
}
