//! Spatial index benchmarks: pointweave's `KdTree` and `Octree` against kiddo's `ImmutableKdTree`
//! on 1M points, all-points kNN with k = 16 (the point itself excluded; kiddo asks for 17 and
//! drops the first). Run with `cargo bench -p pointweave-benches --bench spatial`; the rayon pool
//! uses every core (2 on the project's machines).
//!
//! Clouds: a uniform cube and a sphere surface (a 2-manifold sample, like real scans).

use std::num::NonZeroUsize;
use std::sync::OnceLock;

use divan::Bencher;
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use pointweave::neighbourhood::{self, Neighbourhood};
use pointweave::progress::NoProgress;
use pointweave::spatial::{morton, KdTree, Octree, SpatialIndex};
use pointweave::Point3;
use pointweave_testkit::shapes;
use rayon::prelude::*;

fn main() {
    divan::main();
}

const N: usize = 1_000_000;
const K: usize = 16;

/// Seeded clouds (testkit generators): the same clouds on every run.
fn cube() -> &'static [Point3] {
    static CLOUD: OnceLock<Vec<Point3>> = OnceLock::new();
    CLOUD.get_or_init(|| shapes::uniform_cube(N, 0xbe7c_0001))
}

/// Uniform on the sphere of radius 10 (z uniform in [-1, 1], angle uniform).
fn sphere() -> &'static [Point3] {
    static CLOUD: OnceLock<Vec<Point3>> = OnceLock::new();
    CLOUD.get_or_init(|| shapes::sphere(N, 10.0, 0xbe7c_0002).points)
}

fn cloud(name: &str) -> &'static [Point3] {
    match name {
        "cube" => cube(),
        _ => sphere(),
    }
}

const CLOUDS: &[&str] = &["cube", "sphere"];

fn all_knn(index: &dyn SpatialIndex) -> usize {
    let nb = neighbourhood::compute(index, Neighbourhood::Knn { k: K }, &NoProgress).unwrap();
    nb.indices.len()
}

/// kiddo all-points kNN in Morton order, results gathered back into point order like ours.
fn kiddo_all_knn(tree: &ImmutableKdTree<f64, 3>, points: &[Point3]) -> usize {
    let order = morton::order(points);
    let k = NonZeroUsize::new(K + 1).unwrap();
    let by_rank: Vec<Vec<u32>> = order
        .par_iter()
        .with_min_len(4096)
        .map(|&i| {
            let p = points[i as usize];
            let res = tree.query(&[p.x, p.y, p.z]).nearest_n::<SquaredEuclidean<f64>>(k).execute();
            res.into_iter().map(|r| r.item).filter(|&j| j != i).take(K).collect()
        })
        .collect();
    let mut out = vec![0u32; points.len() * K];
    for (&i, nb) in order.iter().zip(&by_rank) {
        out[i as usize * K..i as usize * K + nb.len()].copy_from_slice(nb);
    }
    out.len()
}

fn arrays(points: &[Point3]) -> &[[f64; 3]] {
    pointweave::types::as_arrays(points)
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn build_kdtree(bencher: Bencher, name: &str) {
    let points = cloud(name);
    bencher.bench(|| KdTree::new(points).unwrap());
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn build_kiddo(bencher: Bencher, name: &str) {
    let points = cloud(name);
    bencher.bench(|| ImmutableKdTree::<f64, 3>::new_from_slice(arrays(points)).unwrap());
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn build_octree(bencher: Bencher, name: &str) {
    let points = cloud(name);
    bencher.bench(|| Octree::new(points).unwrap());
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn knn16_all_kdtree(bencher: Bencher, name: &str) {
    let tree = KdTree::new(cloud(name)).unwrap();
    bencher.bench(|| all_knn(&tree));
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn knn16_all_kiddo(bencher: Bencher, name: &str) {
    let points = cloud(name);
    let tree = ImmutableKdTree::<f64, 3>::new_from_slice(arrays(points)).unwrap();
    bencher.bench(|| kiddo_all_knn(&tree, points));
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn knn16_all_octree(bencher: Bencher, name: &str) {
    let tree = Octree::new(cloud(name)).unwrap();
    bencher.bench(|| all_knn(&tree));
}

/// Build and query together: the figure the design note quotes for kiddo (1.6 s on 2 threads).
#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn build_and_knn16_kdtree(bencher: Bencher, name: &str) {
    let points = cloud(name);
    bencher.bench(|| all_knn(&KdTree::new(points).unwrap()));
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn build_and_knn16_kiddo(bencher: Bencher, name: &str) {
    let points = cloud(name);
    bencher.bench(|| kiddo_all_knn(&ImmutableKdTree::<f64, 3>::new_from_slice(arrays(points)).unwrap(), points));
}

/// Ball queries of radius 2 average spacings (about 30 neighbours), kd-tree vs octree.
#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn ball_all_kdtree(bencher: Bencher, name: &str) {
    let tree = KdTree::new(cloud(name)).unwrap();
    let kind = Neighbourhood::Ball { radius: neighbourhood::Length::Spacings(2.0) };
    bencher.bench(|| neighbourhood::compute(&tree, kind, &NoProgress).unwrap().indices.len());
}

#[divan::bench(args = CLOUDS, sample_count = 3, sample_size = 1)]
fn ball_all_octree(bencher: Bencher, name: &str) {
    let tree = Octree::new(cloud(name)).unwrap();
    let kind = Neighbourhood::Ball { radius: neighbourhood::Length::Spacings(2.0) };
    bencher.bench(|| neighbourhood::compute(&tree, kind, &NoProgress).unwrap().indices.len());
}
