//! The crossover of the two λ searches of chapter 9 (`pointweave::smooth::spectral` module
//! docs): the sparse search (a reused symbolic Cholesky or warm-started CG, started from the
//! quadrature model) against the closed form of the dense GSVD, for a full-SSE target `nσ²`,
//! the solver built beforehand. Three problems per size: a closed curve with non-uniform
//! spacing (σ 0.02), an open arc with fixed ends (σ 0.02), a noisy sphere with its 10-NN
//! Laplacian (σ 0.01). The measured break-even is what sets `SPECTRAL_MAX_FREE`. Run with
//! `cargo bench -p pointweave-benches --bench smooth` (the sizes above 1000 take seconds per
//! search on the spectral route; `DIVAN_FILTER`-style filters pick one, e.g.
//! `cargo bench -p pointweave-benches --bench smooth -- spectral`).

use std::f64::consts::PI;

use divan::Bencher;
use pointweave::laplacian::WeightKind;
use pointweave::linalg::CsrMatrix;
use pointweave::smooth::kinds::columns;
use pointweave::smooth::{
    cloud_laplacian, lambda_for_sse, polyline_laplacian, CloudStencil, FixedPoints, Junctions, LambdaSearchParams,
    SearchRoute, TikhonovOptions, TikhonovSolver,
};
use pointweave::{Point3, Polyline};
use pointweave_testkit::shapes::{add_noise, sphere};
use pointweave_testkit::Rng;

fn main() {
    divan::main();
}

const SIZES: [usize; 5] = [48, 128, 250, 1000, 2000];

/// One problem: its Laplacian, data columns, options and noise level.
struct Problem {
    laplacian: CsrMatrix,
    data: Vec<Vec<f64>>,
    options: TikhonovOptions,
    sigma: f64,
}

/// `n` points on the unit circle (closed) or three quarters of it (open), gaps varying by a
/// factor ~4, radial noise `sigma`.
fn curve(n: usize, closed: bool, sigma: f64, seed: u64) -> Problem {
    let mut rng = Rng::new(seed);
    let span = if closed { 2.0 * PI } else { 1.5 * PI };
    let gaps: Vec<f64> = (0..n).map(|i| 1.0 + 0.6 * (6.0 * PI * i as f64 / n as f64).sin()).collect();
    let total: f64 = gaps.iter().sum();
    let mut angle = 0.0f64;
    let points: Vec<Point3> = gaps
        .iter()
        .map(|g| {
            let r = 1.0 + sigma * rng.normal();
            let p = Point3::new(r * angle.cos(), r * angle.sin(), 0.0);
            angle += span * g / if closed { total } else { total - gaps[n - 1] };
            p
        })
        .collect();
    let line = Polyline { indices: (0..n as u32).collect(), closed };
    let graph = polyline_laplacian(&points, &[line], WeightKind::Reciprocal, Junctions::Fixed).unwrap();
    let options = TikhonovOptions { fixed: FixedPoints { indices: graph.fixed, values: None }, ..Default::default() };
    Problem { laplacian: graph.laplacian, data: columns(&points), options, sigma }
}

fn cloud(n: usize, sigma: f64, seed: u64) -> Problem {
    let points = add_noise(&sphere(n, 1.0, seed), sigma, seed + 1).points;
    let graph = cloud_laplacian(&points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let options = TikhonovOptions { morton: true, ..Default::default() };
    Problem { laplacian: graph.laplacian, data: columns(&points), options, sigma }
}

fn search(bencher: Bencher, problem: &Problem, route: SearchRoute) {
    let n = problem.data[0].len();
    let target = n as f64 * problem.sigma * problem.sigma;
    let params = LambdaSearchParams { route, ..Default::default() };
    bencher
        .with_inputs(|| TikhonovSolver::new(&problem.laplacian, &problem.data, &problem.options).unwrap())
        .bench_local_values(|mut solver| {
            let found = lambda_for_sse(&mut solver, target, &params).unwrap();
            assert!(found.met, "the search met its target");
            found.solution.lambda
        });
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn closed_curve_sparse(bencher: Bencher, n: usize) {
    search(bencher, &curve(n, true, 0.02, 11), SearchRoute::Sparse);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn closed_curve_spectral(bencher: Bencher, n: usize) {
    search(bencher, &curve(n, true, 0.02, 11), SearchRoute::Spectral);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn open_arc_sparse(bencher: Bencher, n: usize) {
    search(bencher, &curve(n, false, 0.02, 12), SearchRoute::Sparse);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn open_arc_spectral(bencher: Bencher, n: usize) {
    search(bencher, &curve(n, false, 0.02, 12), SearchRoute::Spectral);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn sphere_cloud_sparse(bencher: Bencher, n: usize) {
    search(bencher, &cloud(n, 0.01, 13), SearchRoute::Sparse);
}

#[divan::bench(args = SIZES, sample_count = 3, sample_size = 1)]
fn sphere_cloud_spectral(bencher: Bencher, n: usize) {
    search(bencher, &cloud(n, 0.01, 13), SearchRoute::Spectral);
}

/// The 10-NN Laplacian of a 1M-point noisy sphere, points in Morton order (as the solver orders
/// a surface's unknowns), for the per-iteration costs of CG.
fn big() -> &'static (CsrMatrix, CsrMatrix, Vec<Vec<f64>>) {
    static BIG: std::sync::OnceLock<(CsrMatrix, CsrMatrix, Vec<Vec<f64>>)> = std::sync::OnceLock::new();
    BIG.get_or_init(|| {
        let points = add_noise(&sphere(1_000_000, 1.0, 3), 0.002, 4).points;
        let points: Vec<Point3> =
            pointweave::spatial::morton::order(&points).into_iter().map(|k| points[k as usize]).collect();
        let graph = cloud_laplacian(&points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
        let t = graph.laplacian.transpose();
        (graph.laplacian, t, columns(&points))
    })
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn lap_mul_vecs_1m(bencher: Bencher) {
    let (l, _, x) = big();
    let xs: Vec<&[f64]> = x.iter().map(Vec::as_slice).collect();
    bencher.bench(|| l.mul_vecs(&xs));
}

/// One product-form CG operator step at 1M, `w x + λ Lᵀ (L x)` for three columns, into
/// preallocated outputs: `mul_vecs` through `L`, then `mul_vecs_map_into` through `Lᵀ` with the
/// diagonal term fused (what `NormalOperator::apply_block` does).
#[divan::bench(sample_count = 5, sample_size = 1)]
fn normal_operator_step_1m(bencher: Bencher) {
    let (l, t, x) = big();
    let xs: Vec<&[f64]> = x.iter().map(Vec::as_slice).collect();
    let mut out: Vec<Vec<f64>> = vec![vec![0.0; t.rows()]; 3];
    bencher.bench_local(|| {
        let lx = l.mul_vecs(&xs);
        let lx: Vec<&[f64]> = lx.iter().map(Vec::as_slice).collect();
        let mut outs: Vec<&mut [f64]> = out.iter_mut().map(Vec::as_mut_slice).collect();
        t.mul_vecs_map_into(&lx, &mut outs, |i, c, sum| xs[c][i] + 10.0 * sum);
    });
}
