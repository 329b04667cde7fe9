//! Smoothing (chapter 9) against its mathematics: the oracles of ALGORITHMS.md §9.9.

// Tests index points and coordinates of several parallel arrays at once.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use pointweave::laplacian::{laplacian, Normalization, Stencils, WeightKind};
use pointweave::linalg::CsrMatrix;
use pointweave::smooth::kinds::{columns, points_of};
use pointweave::smooth::{
    cloud_laplacian, estimate_noise, feature_laplacian, lambda_for_sse, mesh_laplacian, polyline_laplacian,
    signal_laplacian, smooth, smooth_max_norm, Budget, CloudStencil, DeviationNorm, FeatureParams, FixedPoints,
    Junctions, LambdaSearchParams, MaxNormParams, SmoothError, SmoothParams, SmoothSolver, SolveMethod,
    TikhonovOptions, TikhonovSolver,
};
use pointweave::{Point3, Polyline, Vector3};
use pointweave_testkit::shapes::{add_noise, plane_patch, sphere};
use pointweave_testkit::Rng;

/// The uniform row-normalized Laplacian of the n-cycle: `L = I − (S + Sᵀ)/2`.
fn cycle_laplacian(n: usize) -> CsrMatrix {
    let points: Vec<Point3> = (0..n).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    let line = Polyline { indices: (0..n as u32).collect(), closed: true };
    let stencils = Stencils::from_polylines(n, &[line]).unwrap();
    laplacian(&points, &stencils, WeightKind::Uniform, Normalization::RowNormalized).unwrap().matrix
}

fn solver(l: &CsrMatrix, data: &[Vec<f64>]) -> TikhonovSolver {
    TikhonovSolver::new(l, data, &TikhonovOptions::default()).unwrap()
}

/// A closed curve: `n` points on the circle of radius 1 at non-uniform angles (gaps varying by
/// a factor ~4), with radial noise `sigma`. Returns points (z = 0) and their true angles.
fn nonuniform_circle(n: usize, sigma: f64, seed: u64) -> (Vec<Point3>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let gaps: Vec<f64> = (0..n).map(|i| 1.0 + 0.6 * (2.0 * PI * i as f64 / n as f64 * 3.0).sin()).collect();
    let total: f64 = gaps.iter().sum();
    let mut angle = 0.0f64;
    let mut points = Vec::new();
    let mut angles = Vec::new();
    for g in &gaps {
        let r = 1.0 + sigma * rng.normal();
        points.push(Point3::new(r * angle.cos(), r * angle.sin(), 0.0));
        angles.push(angle);
        angle += 2.0 * PI * g / total;
    }
    (points, angles)
}

fn closed_polyline_laplacian(points: &[Point3]) -> CsrMatrix {
    let line = Polyline { indices: (0..points.len() as u32).collect(), closed: true };
    polyline_laplacian(points, &[line], WeightKind::Reciprocal, Junctions::Fixed).unwrap().laplacian
}

#[test]
fn cycle_filter_factors_are_exact() {
    let n = 64;
    let l = cycle_laplacian(n);
    pointweave_testkit::oracles::assert_cycle_filter_factors(n, |signal, lambda| {
        solver(&l, &[signal.to_vec()]).solve(lambda).unwrap().x.remove(0)
    });
}

#[test]
fn lambda_zero_returns_the_data_exactly_and_infinity_the_centroid() {
    let (points, _) = nonuniform_circle(200, 0.02, 1);
    let l = closed_polyline_laplacian(&points);
    let data = columns(&points);
    let mut s = solver(&l, &data);
    let zero = s.solve(0.0).unwrap();
    assert_eq!(zero.x, data);
    assert_eq!(zero.sse, 0.0);
    assert_eq!(zero.method, SolveMethod::Data);
    let inf = s.solve(f64::INFINITY).unwrap();
    assert_eq!(inf.method, SolveMethod::Limit);
    for c in 0..3 {
        let mean = data[c].iter().sum::<f64>() / data[c].len() as f64;
        assert!(inf.x[c].iter().all(|&v| (v - mean).abs() < 1e-14));
    }
    // A very large finite λ approaches it (the slowest mode decays as 1/(1 + λμ₁²), μ₁ ≈ 5e-4).
    let big = s.solve(1e11).unwrap();
    for c in 0..2 {
        let mean = data[c].iter().sum::<f64>() / data[c].len() as f64;
        assert!(big.x[c].iter().all(|&v| (v - mean).abs() < 1e-3), "λ = 1e11 is near the centroid");
    }
    assert!((big.sse - inf.sse).abs() <= 1e-3 * inf.sse);
}

#[test]
fn weighted_centroid_is_the_limit_with_data_weights() {
    let (points, _) = nonuniform_circle(50, 0.0, 2);
    let l = closed_polyline_laplacian(&points);
    let data = columns(&points);
    let weights: Vec<f64> = (0..50).map(|i| 1.0 + (i % 5) as f64).collect();
    let opts = TikhonovOptions { weights: Some(weights.clone()), ..Default::default() };
    let mut s = TikhonovSolver::new(&l, &data, &opts).unwrap();
    let inf = s.solve(f64::INFINITY).unwrap();
    let total: f64 = weights.iter().map(|w| w * w).sum();
    let mean: f64 = (0..50).map(|i| weights[i] * weights[i] * data[0][i]).sum::<f64>() / total;
    assert!(inf.x[0].iter().all(|&v| (v - mean).abs() < 1e-14));
}

#[test]
fn sse_rises_and_roughness_falls_along_a_lambda_sweep() {
    let noisy = add_noise(&plane_patch(600, 3), 0.01, 4);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let mut s = solver(&g.laplacian, &columns(&noisy.points));
    let mut last = (0.0f64, f64::INFINITY);
    for e in -3..=8 {
        let x = s.solve(10f64.powi(e)).unwrap();
        assert!(x.sse >= last.0 * (1.0 - 1e-12), "SSE non-decreasing at λ = 1e{e}");
        assert!(x.roughness <= last.1 * (1.0 + 1e-12), "roughness non-increasing at λ = 1e{e}");
        last = (x.sse, x.roughness);
    }
    let inf = s.solve(f64::INFINITY).unwrap();
    assert!(inf.sse >= last.0 * (1.0 - 1e-9));
}

#[test]
fn sse_target_is_met_to_a_tenth_of_a_percent() {
    // The circle of the spec's worked example: n = 400, σ = 0.02, reciprocal weights, S* = 2nσ².
    let (points, _) = nonuniform_circle(400, 0.02, 5);
    let l = closed_polyline_laplacian(&points);
    let data = columns(&points);
    let target = 2.0 * 400.0 * 0.02f64.powi(2);
    let mut s = solver(&l, &data);
    let search = lambda_for_sse(&mut s, target, &LambdaSearchParams::default()).unwrap();
    assert!(search.met);
    assert!((search.solution.sse / target - 1.0).abs() <= 1e-3, "SSE {} vs {target}", search.solution.sse);
    assert!(search.evaluations.len() <= 16, "{} solves", search.evaluations.len());
    // Targets at and above the limit give the limit.
    let limit = search.limit_sse.unwrap();
    let at = lambda_for_sse(&mut s, limit * 2.0, &LambdaSearchParams::default()).unwrap();
    assert_eq!(at.solution.lambda, f64::INFINITY);
    // A small target gives a small λ, still to 0.1 %.
    let small = lambda_for_sse(&mut s, target * 1e-4, &LambdaSearchParams::default()).unwrap();
    assert!(small.met && small.solution.lambda < search.solution.lambda);
}

#[test]
fn no_tangential_drift_on_a_nonuniformly_sampled_circle() {
    // The unit circle in arcs of 50 points alternating between gaps g and 3g (g = 2π/800):
    // steps in the density, where uniform weights pull points across. Radial noise 0.1 g.
    let n = 400;
    let sigma = 0.1 * 2.0 * PI / 800.0;
    let mut rng = Rng::new(6);
    let (mut points, mut angles, mut angle) = (Vec::new(), Vec::new(), 0.0f64);
    for i in 0..n {
        let r = 1.0 + sigma * rng.normal();
        points.push(Point3::new(r * angle.cos(), r * angle.sin(), 0.0));
        angles.push(angle);
        angle += 2.0 * PI / 800.0 * if (i / 50) % 2 == 0 { 1.0 } else { 3.0 };
    }
    let data: Vec<Vec<f64>> = columns(&points).into_iter().take(2).collect();
    let gap_ratio = |a: &[f64]| {
        let gaps: Vec<f64> = (0..n).map(|i| (a[(i + 1) % n] - a[i]).rem_euclid(2.0 * PI)).collect();
        gaps.iter().fold(0.0f64, |m, &g| m.max(g)) / gaps.iter().fold(f64::INFINITY, |m, &g| m.min(g))
    };
    let run = |kind: WeightKind| {
        let line = Polyline { indices: (0..n as u32).collect(), closed: true };
        let l = polyline_laplacian(&points, &[line], kind, Junctions::Fixed).unwrap().laplacian;
        let params = SmoothParams { budget: Budget::Sigma(sigma), shape_dim: 1, ..Default::default() };
        let r = smooth(&l, &data, &params).unwrap();
        assert!(r.met);
        let after: Vec<f64> = (0..n).map(|i| r.x[1][i].atan2(r.x[0][i])).collect();
        let rms = ((0..n).map(|i| (r.x[0][i].hypot(r.x[1][i]) - 1.0).powi(2)).sum::<f64>() / n as f64).sqrt();
        (gap_ratio(&after), rms)
    };
    let before = gap_ratio(&angles);
    let rms_before = ((0..n).map(|i| (points[i].x.hypot(points[i].y) - 1.0).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (ratio, rms) = run(WeightKind::Reciprocal);
    assert!((ratio / before - 1.0).abs() < 0.05, "reciprocal: gap ratio {before} -> {ratio}");
    assert!(rms < 0.6 * rms_before, "radial rms {rms_before} -> {rms}");
    // Uniform weights slide points along the curve at the density steps.
    let (uniform_ratio, _) = run(WeightKind::Uniform);
    assert!((uniform_ratio / before - 1.0).abs() > 2.0 * (ratio / before - 1.0).abs(), "uniform: {uniform_ratio}");
}

#[test]
fn reused_symbolic_factor_equals_a_fresh_factorization() {
    let noisy = add_noise(&sphere(800, 1.0, 7), 0.01, 8);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let data = columns(&noisy.points);
    let opts = TikhonovOptions { solver: SmoothSolver::Cholesky, ..Default::default() };
    let mut reused = TikhonovSolver::new(&g.laplacian, &data, &opts).unwrap();
    reused.solve(3.0).unwrap();
    reused.solve(0.2).unwrap();
    let again = reused.solve(17.0).unwrap();
    let fresh = TikhonovSolver::new(&g.laplacian, &data, &opts).unwrap().solve(17.0).unwrap();
    assert_eq!(again.method, SolveMethod::Cholesky);
    assert_eq!(again.x, fresh.x, "bitwise");
}

/// Dense least squares `min ‖A x − b‖` by Householder QR (the stacked form `[Ω; √λ L]`).
fn dense_least_squares(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let (m, n) = (a.len(), a[0].len());
    for k in 0..n {
        let norm = (k..m).map(|i| a[i][k] * a[i][k]).sum::<f64>().sqrt();
        let alpha = if a[k][k] > 0.0 { -norm } else { norm };
        let mut v: Vec<f64> = (k..m).map(|i| a[i][k]).collect();
        v[0] -= alpha;
        let vn: f64 = v.iter().map(|x| x * x).sum();
        if vn == 0.0 {
            continue;
        }
        for j in k..n {
            let d: f64 = (k..m).map(|i| v[i - k] * a[i][j]).sum::<f64>() * 2.0 / vn;
            for i in k..m {
                a[i][j] -= d * v[i - k];
            }
        }
        let d: f64 = (k..m).map(|i| v[i - k] * b[i]).sum::<f64>() * 2.0 / vn;
        for i in k..m {
            b[i] -= d * v[i - k];
        }
    }
    let mut x = vec![0.0; n];
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
        x[k] = (b[k] - s) / a[k][k];
    }
    x
}

#[test]
fn normal_equations_agree_with_the_stacked_least_squares_problem() {
    let noisy = add_noise(&plane_patch(120, 9), 0.02, 10);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let data = columns(&noisy.points);
    let n = data[0].len();
    let weights: Vec<f64> = (0..n).map(|i| 0.5 + (i % 3) as f64).collect();
    let fixed = vec![0u32, 7, 50];
    let opts = TikhonovOptions {
        weights: Some(weights.clone()),
        fixed: FixedPoints { indices: fixed.clone(), values: None },
        ..Default::default()
    };
    let lambda = 5.0;
    let x = TikhonovSolver::new(&g.laplacian, &data, &opts).unwrap().solve(lambda).unwrap();
    let free: Vec<usize> = (0..n).filter(|i| !fixed.contains(&(*i as u32))).collect();
    for c in 0..3 {
        // Rows: ω_i e_i (free i), √λ L_i (free rows) with the fixed columns moved to the right.
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (f, &i) in free.iter().enumerate() {
            let mut row = vec![0.0; free.len()];
            row[f] = weights[i];
            a.push(row);
            b.push(weights[i] * data[c][i]);
        }
        for &i in &free {
            let mut row = vec![0.0; free.len()];
            let mut rhs = 0.0;
            let (cols, vals) = g.laplacian.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                match free.iter().position(|&f| f == j as usize) {
                    Some(p) => row[p] = lambda.sqrt() * v,
                    None => rhs -= lambda.sqrt() * v * data[c][j as usize],
                }
            }
            a.push(row);
            b.push(rhs);
        }
        let reference = dense_least_squares(a, b);
        for (f, &i) in free.iter().enumerate() {
            assert!((x.x[c][i] - reference[f]).abs() <= 1e-8, "coordinate {c} point {i}");
        }
        for &i in &fixed {
            assert_eq!(x.x[c][i as usize], data[c][i as usize]);
        }
    }
}

/// The largest eigenvalue of a symmetric positive semidefinite matrix by power iteration.
fn largest_eigenvalue(a: &CsrMatrix) -> f64 {
    let n = a.rows();
    let mut v: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64 * 0.1).collect();
    let mut lambda = 0.0;
    for _ in 0..2000 {
        let w = a.mul_vec(&v);
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        lambda = w.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() / v.iter().map(|x| x * x).sum::<f64>();
        v = w.into_iter().map(|x| x / norm).collect();
    }
    lambda
}

#[test]
fn condition_number_bound_holds() {
    let noisy = add_noise(&sphere(300, 1.0, 11), 0.02, 12);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let l = &g.laplacian;
    let c_max = {
        let t = l.transpose();
        (0..t.rows())
            .map(|j| {
                let (cols, vals) = t.row(j);
                cols.iter().zip(vals).filter(|&(&i, _)| i as usize != j).map(|(_, v)| -v).sum::<f64>()
            })
            .fold(0.0, f64::max)
    };
    let s = solver(l, &columns(&noisy.points));
    for lambda in [0.5, 10.0, 300.0] {
        let a = s.system_matrix(lambda);
        // Ω = I: the smallest eigenvalue is at least 1, so κ ≤ the largest.
        let kappa = largest_eigenvalue(&a);
        let bound = 1.0 + 2.0 * lambda * (1.0 + c_max);
        assert!(kappa <= bound * (1.0 + 1e-9), "λ {lambda}: κ {kappa} > bound {bound}");
    }
}

#[test]
fn fixed_boundary_limit_is_the_harmonic_map() {
    // A bumpy grid with its boundary fixed on a plane: λ = ∞ gives the flat harmonic surface
    // (uniform weights reproduce linear functions on a grid).
    let m = 12;
    let mut points = Vec::new();
    for j in 0..m {
        for i in 0..m {
            let (x, y) = (i as f64, j as f64);
            let z = if i == 0 || j == 0 || i == m - 1 || j == m - 1 { 0.3 * x + 0.1 * y } else { (x * y).sin() };
            points.push(Point3::new(x, y, z));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..m - 1 {
        for i in 0..m - 1 {
            let v = (j * m + i) as u32;
            triangles.push([v, v + 1, v + m as u32 + 1]);
            triangles.push([v, v + m as u32 + 1, v + m as u32]);
        }
    }
    let mesh = pointweave::TriMesh { vertices: points.clone(), triangles };
    // Uniform weights: on this grid each vertex's six neighbours average to it, so linear
    // functions are harmonic (mean value weights would be computed on the bumpy 3D rings).
    let g = mesh_laplacian(&mesh, WeightKind::Uniform, true).unwrap();
    assert_eq!(g.fixed.len(), 4 * (m - 1));
    let opts = TikhonovOptions { fixed: FixedPoints { indices: g.fixed.clone(), values: None }, ..Default::default() };
    let mut s = TikhonovSolver::new(&g.laplacian, &columns(&points), &opts).unwrap();
    let x = s.solve(f64::INFINITY).unwrap();
    for (i, p) in points.iter().enumerate() {
        assert!((x.x[2][i] - (0.3 * p.x + 0.1 * p.y)).abs() < 1e-10, "vertex {i}");
        assert!((x.x[0][i] - p.x).abs() < 1e-10 && (x.x[1][i] - p.y).abs() < 1e-10);
    }
    assert!(x.roughness < 1e-18);
}

#[test]
fn signal_limit_is_the_least_squares_line() {
    let n = 100;
    let mut rng = Rng::new(13);
    let y: Vec<f64> = (0..n).map(|i| 0.5 * i as f64 - 3.0 + 4.0 * (i as f64 / 9.0).sin() + rng.normal()).collect();
    let g = signal_laplacian(n);
    let mut s = solver(&g.laplacian, std::slice::from_ref(&y));
    let x = s.solve(f64::INFINITY).unwrap();
    // The least-squares line.
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let (mt, my) = (t.iter().sum::<f64>() / n as f64, y.iter().sum::<f64>() / n as f64);
    let slope = t.iter().zip(&y).map(|(a, b)| (a - mt) * (b - my)).sum::<f64>()
        / t.iter().map(|a| (a - mt).powi(2)).sum::<f64>();
    for i in 0..n {
        let line = my + slope * (t[i] - mt);
        assert!((x.x[0][i] - line).abs() < 1e-9, "sample {i}: {} vs {line}", x.x[0][i]);
    }
}

#[test]
fn noise_estimate_recovers_the_noise_level() {
    for (name, sample, sigma) in [
        // Spacings: plane 1/63, sphere 0.046; noise 0.1 to 0.2 spacings.
        ("plane", plane_patch(4000, 14), 0.002),
        ("sphere", sphere(6000, 1.0, 15), 0.005),
        ("sphere, more noise", sphere(6000, 1.0, 16), 0.009),
    ] {
        let noisy = add_noise(&sample, sigma, 17);
        let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
        let e = estimate_noise(&g.laplacian, &columns(&noisy.points), 2).unwrap();
        assert!((e.sigma / sigma - 1.0).abs() < 0.15, "{name}: σ̂ = {} for σ = {sigma}", e.sigma);
    }
    // A signal.
    let n = 5000;
    let mut rng = Rng::new(18);
    let y: Vec<f64> = (0..n).map(|i| (i as f64 / 200.0).sin() + 0.1 * rng.normal()).collect();
    let e = estimate_noise(&signal_laplacian(n).laplacian, &[y], 0).unwrap();
    assert!((e.sigma / 0.1 - 1.0).abs() < 0.1, "signal σ̂ = {}", e.sigma);
    // A curve in the plane.
    // A curve in the plane: spacing 0.006 to 0.015, σ = 0.001.
    let (points, _) = nonuniform_circle(600, 0.001, 19);
    let l = closed_polyline_laplacian(&points);
    let data: Vec<Vec<f64>> = columns(&points).into_iter().take(2).collect();
    let e = estimate_noise(&l, &data, 1).unwrap();
    assert!((e.sigma / 0.001 - 1.0).abs() < 0.15, "circle σ̂ = {}", e.sigma);
}

#[test]
fn surface_noise_estimate_holds_from_light_to_heavy_noise() {
    use pointweave::smooth::estimate_surface_noise;
    use pointweave::spatial::KdTree;
    use pointweave_testkit::shapes::torus;
    // σ from 0.05 to 2 spacings (measured: within 0.96 to 1.00 on all three).
    let n = 40_000;
    let shapes = [
        ("plane", plane_patch(n, 14), 1.0),
        ("sphere", sphere(n, 1.0, 15), 4.0 * PI),
        ("torus", torus(n, 1.0, 0.35, 3), 4.0 * PI * PI * 0.35),
    ];
    for (name, shape, area) in &shapes {
        let h = (area / n as f64).sqrt();
        for fraction in [0.05, 0.3, 1.4, 2.0] {
            let noisy = add_noise(shape, fraction * h, 17);
            let e = estimate_surface_noise(&KdTree::new(&noisy.points).unwrap()).unwrap();
            let ratio = e.sigma / (fraction * h);
            assert!((ratio - 1.0).abs() < 0.1, "{name}, σ = {fraction} h: σ̂/σ = {ratio} (k = {})", e.neighbours);
        }
    }
}

#[test]
fn smoothing_a_noisy_sphere_reduces_the_error() {
    let truth = sphere(5000, 1.0, 20);
    let noisy = add_noise(&truth, 0.01, 21);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    for budget in [Budget::Sigma(0.01), Budget::SigmaAuto] {
        let params = SmoothParams { budget, ..Default::default() };
        let r = smooth(&g.laplacian, &columns(&noisy.points), &params).unwrap();
        assert!(r.met);
        let out = points_of(&r.x);
        let rms =
            |pts: &[Point3]| (pts.iter().map(|p| (p.length() - 1.0).powi(2)).sum::<f64>() / pts.len() as f64).sqrt();
        let (before, after) = (rms(&noisy.points), rms(&out));
        assert!(after < 0.6 * before, "{budget:?}: radial rms {before} -> {after}");
        // No shrinkage beyond the noise: the mean radius stays.
        let mean: f64 = out.iter().map(|p| p.length()).sum::<f64>() / out.len() as f64;
        assert!((mean - 1.0).abs() < 0.003, "{budget:?}: mean radius {mean}");
    }
}

#[test]
fn max_norm_constraint_holds_on_termination() {
    let (points, _) = nonuniform_circle(300, 0.02, 22);
    let l = closed_polyline_laplacian(&points);
    let data: Vec<Vec<f64>> = columns(&points).into_iter().take(2).collect();
    for (eps, norm) in
        [(0.02, DeviationNorm::Euclidean), (0.01, DeviationNorm::PerCoordinate), (0.05, DeviationNorm::Euclidean)]
    {
        let mut s = solver(&l, &data);
        let r = smooth_max_norm(&mut s, &MaxNormParams { epsilon: eps, norm, codimension: 1, max_rounds: 30 }).unwrap();
        assert!(r.max_deviation <= eps * (1.0 + 1e-6), "ε {eps}: max deviation {}", r.max_deviation);
        for i in 0..300 {
            let d = [(r.solution.x[0][i] - data[0][i]).abs(), (r.solution.x[1][i] - data[1][i]).abs()];
            let dev = match norm {
                DeviationNorm::Euclidean => d[0].hypot(d[1]),
                DeviationNorm::PerCoordinate => d[0].max(d[1]),
            };
            assert!(dev <= eps * (1.0 + 1e-6));
        }
        // And it did smooth.
        assert!(r.solution.roughness < 0.5 * s.roughness(&data), "ε {eps}");
    }
}

#[test]
fn feature_laplacian_keeps_the_corners_of_a_noisy_square() {
    // Spacing 0.02, noise 0.1 spacing.
    let per_side = 50;
    let sigma = 0.002;
    let mut rng = Rng::new(23);
    let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut points = Vec::new();
    for s in 0..4 {
        let (a, b) = (corners[s], corners[(s + 1) % 4]);
        for k in 0..per_side {
            let t = k as f64 / per_side as f64;
            points.push(Point3::new(
                a[0] + t * (b[0] - a[0]) + sigma * rng.normal(),
                a[1] + t * (b[1] - a[1]) + sigma * rng.normal(),
                0.0,
            ));
        }
    }
    let l = closed_polyline_laplacian(&points);
    let data: Vec<Vec<f64>> = columns(&points).into_iter().take(2).collect();
    let lf = feature_laplacian(&l, &data, 1, &FeatureParams::default()).unwrap();
    assert!(lf.corners >= 2, "{} corners left unsmoothed", lf.corners);
    let params = SmoothParams { budget: Budget::Sigma(sigma), shape_dim: 1, ..Default::default() };
    let r = smooth(&lf.matrix, &data, &params).unwrap();
    for s in 0..4 {
        let i = s * per_side;
        let moved = (r.x[0][i] - data[0][i]).hypot(r.x[1][i] - data[1][i]);
        assert!(moved < 2.0 * sigma, "corner {s} moved {moved}");
    }
    // The isotropic Laplacian rounds them off.
    let iso = smooth(&l, &data, &SmoothParams { budget: Budget::Lambda(r.lambda), shape_dim: 1, ..Default::default() })
        .unwrap();
    let worst = (0..4)
        .map(|s| {
            let i = s * per_side;
            (iso.x[0][i] - data[0][i]).hypot(iso.x[1][i] - data[1][i])
        })
        .fold(0.0, f64::max);
    assert!(worst > 2.0 * sigma, "isotropic smoothing moves a corner by {worst}");
    // And the sides got straighter under L(f).
    let off_side = |x: &[Vec<f64>]| {
        (0..4 * per_side)
            .filter(|i| i % per_side > 3 && i % per_side < per_side - 3)
            .map(|i| {
                let s = i / per_side;
                match s {
                    0 => x[1][i].abs(),
                    1 => (x[0][i] - 1.0).abs(),
                    2 => (x[1][i] - 1.0).abs(),
                    _ => x[0][i].abs(),
                }
            })
            .sum::<f64>()
    };
    // (measured: data 0.278, L(f) 0.176, isotropic 0.165)
    assert!(off_side(&r.x) < 0.7 * off_side(&data));
    assert!(off_side(&r.x) < 1.2 * off_side(&iso.x), "L(f) straightens the sides about as well as L(n)");
}

#[test]
fn duplicates_in_a_cloud_move_together() {
    let noisy = add_noise(&plane_patch(500, 24), 0.01, 25);
    let mut points = noisy.points.clone();
    for i in 0..50 {
        points.push(points[i * 3]);
    }
    let g = cloud_laplacian(&points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    assert_eq!(g.vertices.as_ref().unwrap().len(), 500);
    let data = g.restrict(&columns(&points));
    let opts = TikhonovOptions { weights: g.weights.clone(), ..Default::default() };
    let mut s = TikhonovSolver::new(&g.laplacian, &data, &opts).unwrap();
    let x = g.expand(s.solve(4.0).unwrap().x);
    for i in 0..50 {
        for c in 0..3 {
            assert_eq!(x[c][500 + i], x[c][i * 3]);
        }
    }
}

#[test]
fn curve_network_junctions_stay_and_ends_are_not_pulled_in() {
    // Three noisy spokes from a common centre (vertex 0).
    let mut rng = Rng::new(26);
    let mut points = vec![Point3::ZERO];
    let mut lines = Vec::new();
    for s in 0..3 {
        let dir = Vector3::new((s as f64 * 2.1).cos(), (s as f64 * 2.1).sin(), 0.0);
        let mut idx = vec![0u32];
        for k in 1..=40 {
            let p = dir * (k as f64 * 0.05) + Vector3::new(rng.normal(), rng.normal(), 0.0) * 0.003;
            idx.push(points.len() as u32);
            points.push(p);
        }
        lines.push(Polyline { indices: idx, closed: false });
    }
    let g = polyline_laplacian(&points, &lines, WeightKind::Reciprocal, Junctions::Fixed).unwrap();
    assert_eq!(g.fixed, vec![0]);
    let opts = TikhonovOptions { fixed: FixedPoints { indices: g.fixed.clone(), values: None }, ..Default::default() };
    let data: Vec<Vec<f64>> = columns(&points).into_iter().take(2).collect();
    let mut s = TikhonovSolver::new(&g.laplacian, &data, &opts).unwrap();
    let inf = s.solve(f64::INFINITY).unwrap();
    assert_eq!((inf.x[0][0], inf.x[1][0]), (0.0, 0.0));
    // Each spoke becomes the least-squares line through the junction: the ends stay far out.
    for line in &lines {
        let end = *line.indices.last().unwrap() as usize;
        let r = inf.x[0][end].hypot(inf.x[1][end]);
        assert!((r - 2.0).abs() < 0.05, "end at radius {r}");
    }
}

#[test]
fn cg_and_cholesky_agree() {
    let noisy = add_noise(&sphere(1500, 1.0, 27), 0.01, 28);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let data = columns(&noisy.points);
    let cg_opts = TikhonovOptions { solver: SmoothSolver::ConjugateGradient, ..Default::default() };
    let mut cg = TikhonovSolver::new(&g.laplacian, &data, &cg_opts).unwrap();
    let mut chol = solver(&g.laplacian, &data);
    for lambda in [1.0, 50.0] {
        let a = cg.solve(lambda).unwrap();
        let b = chol.solve(lambda).unwrap();
        assert_eq!(a.method, SolveMethod::ConjugateGradient);
        for c in 0..3 {
            for i in 0..a.x[c].len() {
                assert!((a.x[c][i] - b.x[c][i]).abs() < 1e-7);
            }
        }
    }
    // The budget forces CG in the automatic choice.
    let tiny = TikhonovOptions { memory_budget: Some(1), ..Default::default() };
    let r = TikhonovSolver::new(&g.laplacian, &data, &tiny).unwrap().solve(3.0).unwrap();
    assert_eq!(r.method, SolveMethod::ConjugateGradient);
}

#[test]
fn multigrid_cg_agrees_with_cholesky_with_weights_fixed_points_and_a_reweighting() {
    let noisy = add_noise(&sphere(8000, 1.0, 31), 0.01, 32);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let data = columns(&noisy.points);
    let mut rng = Rng::new(33);
    let weights: Vec<f64> = (0..noisy.points.len()).map(|_| 0.5 + rng.uniform()).collect();
    let fixed = FixedPoints { indices: (0..8000).step_by(97).collect(), values: None };
    let options = |solver| TikhonovOptions {
        solver,
        weights: Some(weights.clone()),
        fixed: fixed.clone(),
        morton: true,
        ..Default::default()
    };
    let mut mg = TikhonovSolver::new(&g.laplacian, &data, &options(SmoothSolver::Multigrid)).unwrap();
    let mut chol = TikhonovSolver::new(&g.laplacian, &data, &options(SmoothSolver::Cholesky)).unwrap();
    let check = |mg: &mut TikhonovSolver, chol: &mut TikhonovSolver, lambda: f64| {
        let a = mg.solve(lambda).unwrap();
        let b = chol.solve(lambda).unwrap();
        assert_eq!(a.method, SolveMethod::MultigridConjugateGradient);
        let worst = (0..3)
            .flat_map(|c| a.x[c].iter().zip(&b.x[c]).map(|(x, y)| (x - y).abs()).collect::<Vec<_>>())
            .fold(0.0f64, f64::max);
        assert!(worst < 1e-7, "λ {lambda}: max difference {worst}");
        assert!((a.sse / b.sse - 1.0).abs() < 1e-8);
        for &i in &fixed.indices {
            assert_eq!(a.x[0][i as usize], data[0][i as usize]);
        }
    };
    for lambda in [10.0, 3000.0] {
        check(&mut mg, &mut chol, lambda);
    }
    // New data weights keep the hierarchy's aggregates and re-form its coarse weight matrices.
    let heavier: Vec<f64> =
        weights.iter().enumerate().map(|(i, w)| w * w * if i % 5 == 0 { 9.0 } else { 1.0 }).collect();
    mg.set_weights2(&heavier).unwrap();
    chol.set_weights2(&heavier).unwrap();
    check(&mut mg, &mut chol, 3000.0);
    assert!(mg.multigrid_sizes().is_some_and(|s| s.len() >= 2 && s[1] < s[0] / 3));
}

#[test]
fn the_quadrature_model_bounds_the_sse_from_below_and_saves_solves_in_the_search() {
    use pointweave::smooth::lambda::{LAMBDA_MAX, LAMBDA_MIN};
    use pointweave::smooth::quadrature::sse_model;
    let n = 6000;
    let noisy = add_noise(&sphere(n, 1.0, 41), 0.01, 42);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let data = columns(&noisy.points);
    // Two thirds of the noise's full SSE.
    let target = 2.0 * n as f64 * 1e-4;
    let mut exact = solver(&g.laplacian, &data);
    let model = sse_model(&mut exact, target, LAMBDA_MIN, LAMBDA_MAX).expect("a model");
    assert!(model.steps < n / 10, "{} Lanczos steps", model.steps);
    let predicted = model.lambda_for(target, LAMBDA_MIN, LAMBDA_MAX);
    let at_prediction = exact.solve(predicted).unwrap().sse;
    assert!((at_prediction / target - 1.0).abs() < 0.01, "SSE {at_prediction} at the model's λ, target {target}");
    // Gauss quadrature of a function with positive even derivatives: a lower bound.
    for lambda in [0.1 * predicted, predicted, 3.0 * predicted] {
        let sse = exact.solve(lambda).unwrap().sse;
        assert!(model.sse(lambda) <= sse * (1.0 + 1e-9), "λ {lambda}: model {} above {sse}", model.sse(lambda));
    }
    let search = |model: bool| {
        let params = LambdaSearchParams { model, ..Default::default() };
        lambda_for_sse(&mut solver(&g.laplacian, &data), target, &params).unwrap()
    };
    let (with, without) = (search(true), search(false));
    assert!(with.met && without.met);
    assert!(
        with.evaluations.len() + 3 <= without.evaluations.len(),
        "solves with the model {:?}, without {:?}",
        with.evaluations,
        without.evaluations
    );
    assert!((with.solution.lambda / without.solution.lambda - 1.0).abs() < 0.03);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let noisy = add_noise(&sphere(3000, 1.0, 29), 0.01, 30);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
            smooth(&g.laplacian, &columns(&noisy.points), &SmoothParams::default()).unwrap().x
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_input_gets_named_errors() {
    let l = cycle_laplacian(10);
    let good = vec![vec![1.0; 10]];
    let mut nan = good.clone();
    nan[0][3] = f64::NAN;
    assert_eq!(
        TikhonovSolver::new(&l, &nan, &TikhonovOptions::default()).unwrap_err(),
        SmoothError::NonFiniteData { point: 3 }
    );
    let short = vec![vec![1.0; 9]];
    assert!(matches!(
        TikhonovSolver::new(&l, &short, &TikhonovOptions::default()),
        Err(SmoothError::LengthMismatch { .. })
    ));
    let mut w = vec![1.0; 10];
    w[4] = 0.0;
    let opts = TikhonovOptions { weights: Some(w), ..Default::default() };
    assert!(matches!(TikhonovSolver::new(&l, &good, &opts), Err(SmoothError::BadWeight { point: 4, .. })));
    let opts = TikhonovOptions { fixed: FixedPoints { indices: vec![10], values: None }, ..Default::default() };
    assert!(matches!(TikhonovSolver::new(&l, &good, &opts), Err(SmoothError::FixedOutOfRange { index: 10, .. })));
    let mut s = solver(&l, &good);
    assert!(matches!(s.solve(-1.0), Err(SmoothError::BadLambda { .. })));
    assert!(matches!(s.solve(f64::NAN), Err(SmoothError::BadLambda { .. })));
    assert!(matches!(
        smooth(&l, &good, &SmoothParams { budget: Budget::Sigma(-1.0), ..Default::default() }),
        Err(SmoothError::BadTarget { .. })
    ));
    // Too few points for k, and all points identical.
    let few: Vec<Point3> = (0..5).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    let e = cloud_laplacian(&few, CloudStencil::default(), WeightKind::Reciprocal).unwrap_err();
    assert!(e.to_string().contains("at least 11 distinct points"), "{e}");
    let same = vec![Point3::new(1.0, 2.0, 3.0); 50];
    let e = cloud_laplacian(&same, CloudStencil::default(), WeightKind::Reciprocal).unwrap_err();
    assert!(e.to_string().contains("49 exact duplicates"), "{e}");
    // Constant data: the noise is 0 and the result is the data.
    let r = smooth(&l, &good, &SmoothParams { shape_dim: 0, ..Default::default() }).unwrap();
    assert_eq!(r.x, good);
}

#[test]
fn averaging_identical_clouds_equals_smoothing_one_with_half_the_lambda() {
    use pointweave::smooth::{average_clouds, Pairing};
    let noisy = add_noise(&sphere(1500, 1.0, 31), 0.01, 32);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let lambda = 6.0;
    let one = solver(&g.laplacian, &columns(&noisy.points)).solve(lambda / 2.0).unwrap();
    let params = SmoothParams { budget: Budget::Lambda(lambda), ..Default::default() };
    for pairing in [Pairing::Paired, Pairing::Union] {
        let avg = average_clouds(
            &noisy.points,
            &noisy.points,
            pairing,
            CloudStencil::default(),
            WeightKind::Reciprocal,
            &params,
        )
        .unwrap();
        let expected = points_of(&one.x);
        let n = noisy.points.len();
        assert_eq!(avg.points.len(), if pairing == Pairing::Paired { n } else { 2 * n });
        for (i, p) in avg.points.iter().enumerate() {
            assert!((*p - expected[i % n]).length() < 1e-9, "{pairing:?} point {i}");
        }
    }
    // Two noisy scans of one sphere average closer to it than either.
    let other = add_noise(&sphere(1500, 1.0, 31), 0.01, 33);
    let rms = |pts: &[Point3]| (pts.iter().map(|p| (p.length() - 1.0).powi(2)).sum::<f64>() / pts.len() as f64).sqrt();
    let params = SmoothParams { budget: Budget::Sigma(0.01), ..Default::default() };
    let avg = average_clouds(
        &noisy.points,
        &other.points,
        Pairing::Paired,
        CloudStencil::default(),
        WeightKind::Reciprocal,
        &params,
    )
    .unwrap();
    assert!(avg.smoothing.met);
    assert!(rms(&avg.points) < 0.5 * rms(&noisy.points).min(rms(&other.points)));
    let e = average_clouds(
        &noisy.points,
        &other.points[..10],
        Pairing::Paired,
        CloudStencil::default(),
        WeightKind::Reciprocal,
        &params,
    );
    assert!(matches!(e, Err(SmoothError::LengthMismatch { .. })));
}

#[test]
fn the_parameterization_morph_ends_in_the_convex_combination_map() {
    use pointweave::param::{border_positions, convex_combination_map, BorderShape, ConvexMapParams, Spacing};
    use pointweave::smooth::ParameterizationMorph;
    let mesh =
        pointweave::io::read(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../testdata/patch-20.off")))
            .unwrap();
    let mesh = pointweave::TriMesh { vertices: mesh.cloud.positions, triangles: mesh.triangles };
    let mut morph = ParameterizationMorph::new(&mesh, WeightKind::MeanValue, BorderShape::Circle).unwrap();
    let uv = border_positions(&mesh.vertices, &morph.boundary, BorderShape::Circle, Spacing::ChordLength).unwrap();
    let map = convex_combination_map(
        &mesh.vertices,
        &Stencils::mesh_one_rings(&mesh).unwrap(),
        &morph.boundary,
        &uv,
        &ConvexMapParams::default(),
    )
    .unwrap();
    let end = morph.at(f64::INFINITY).unwrap();
    for (i, p) in end.iter().enumerate() {
        assert!(
            (p.x - map.uv[i][0]).abs() < 1e-9 && (p.y - map.uv[i][1]).abs() < 1e-9 && p.z.abs() < 1e-12,
            "vertex {i}"
        );
    }
    let start = morph.at(0.0).unwrap();
    let on_boundary: std::collections::HashSet<u32> = morph.boundary.iter().copied().collect();
    for (i, p) in start.iter().enumerate() {
        if !on_boundary.contains(&(i as u32)) {
            assert_eq!(*p, mesh.vertices[i]);
        }
    }
    // In between, the interior moves steadily from the shape towards the map.
    let distance = |pts: &[Point3]| pts.iter().zip(&end).map(|(a, b)| (*a - *b).length()).sum::<f64>();
    let mut last = distance(&start);
    for lambda in [0.1, 1.0, 10.0, 100.0, 1e4] {
        let d = distance(&morph.at(lambda).unwrap());
        assert!(d < last, "λ {lambda}: {d} ≥ {last}");
        last = d;
    }
    let disc_error = ParameterizationMorph::new(
        &pointweave::TriMesh { vertices: mesh.vertices.clone(), triangles: Vec::new() },
        WeightKind::MeanValue,
        BorderShape::Circle,
    );
    assert!(disc_error.is_err());
}

/// Issue 9's degenerate clouds through the cloud smoothing of `pointweave smooth` (σ estimated):
/// a valid result or a named error, never a panic.
#[test]
fn degenerate_clouds_give_a_smoothed_cloud_or_a_named_error() {
    use pointweave_testkit::shapes::degenerate_clouds;
    for (name, points) in degenerate_clouds() {
        let expect: Result<(), &str> = match name {
            "collinear" => Err("no neighbourhood spans a plane"),
            "NaN mixed in" => Err("point 7"),
            "all identical" => Err("499 exact duplicates merged"),
            "10% exact duplicates" | "two far-apart clusters" | "scale 1e-9" | "scale 1e9" | "UTM-like offset" => {
                Ok(())
            }
            _ => Err("distinct points"),
        };
        let outcome = cloud_laplacian(&points, CloudStencil::default(), WeightKind::Reciprocal).and_then(|g| {
            let params = SmoothParams {
                options: TikhonovOptions { weights: g.weights.clone(), ..Default::default() },
                ..Default::default()
            };
            let r = smooth(&g.laplacian, &g.restrict(&columns(&points)), &params)?;
            Ok((g.expand(r.x.clone()), r))
        });
        println!(
            "| {name} | {} |",
            match &outcome {
                Ok((_, r)) => format!(
                    "ok: λ {:.3e}, σ̂ {:.3e}, max deviation {:.3e}",
                    r.lambda,
                    r.noise.map_or(0.0, |e| e.sigma),
                    r.max_deviation
                ),
                Err(e) => format!("error: {e}"),
            }
        );
        match (expect, outcome) {
            (Ok(()), Ok((x, r))) => {
                assert!(r.met, "{name}");
                assert_eq!(x[0].len(), points.len());
                assert!(x.iter().all(|c| c.iter().all(|v| v.is_finite())), "{name}");
                // No point wanders: every one stays within half a spacing of its data (the
                // clouds are clean, so the budget is the curvature residual).
                let tree = pointweave::spatial::KdTree::new(&points).unwrap();
                let spacing = pointweave::neighbourhood::average_spacing(&tree).unwrap();
                assert!(r.max_deviation <= 0.5 * spacing, "{name}: {} vs spacing {spacing}", r.max_deviation);
            }
            (Err(needle), Err(e)) => assert!(e.to_string().contains(needle), "{name}: {e}"),
            (expect, got) => panic!("{name}: expected {expect:?}, got {:?}", got.map(|g| g.1.lambda)),
        }
    }
}

#[test]
fn far_from_the_origin_the_result_is_the_same_up_to_the_offset() {
    let noisy = add_noise(&sphere(3000, 1.0, 40), 0.01, 41);
    let offset = Vector3::new(5e6, -3e6, 7e5);
    let shifted: Vec<Point3> = noisy.points.iter().map(|p| *p + offset).collect();
    let run = |pts: &[Point3]| {
        let g = cloud_laplacian(pts, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
        let params = SmoothParams { budget: Budget::Sigma(0.01), ..Default::default() };
        let r = smooth(&g.laplacian, &columns(pts), &params).unwrap();
        (points_of(&r.x), r.lambda)
    };
    let (a, la) = run(&noisy.points);
    let (b, lb) = run(&shifted);
    assert!((la / lb - 1.0).abs() < 1e-2, "λ {la} vs {lb}");
    let worst = a.iter().zip(&b).map(|(p, q)| (*q - offset - *p).length()).fold(0.0, f64::max);
    assert!(worst < 1e-4 * 0.01, "largest difference {worst}");
}

#[test]
fn delaunay_stencils_smooth_a_cloud_with_mean_value_weights() {
    let truth = sphere(5000, 1.0, 50);
    let noisy = add_noise(&truth, 0.01, 51);
    assert!(cloud_laplacian(&noisy.points, CloudStencil::Knn { k: 10 }, WeightKind::MeanValue).is_err());
    let g = cloud_laplacian(&noisy.points, CloudStencil::Delaunay { k: 16 }, WeightKind::MeanValue).unwrap();
    g.laplacian.validate().unwrap();
    let r = smooth(
        &g.laplacian,
        &columns(&noisy.points),
        &SmoothParams { budget: Budget::Sigma(0.01), ..Default::default() },
    )
    .unwrap();
    assert!(r.met);
    let rms = |pts: &[Point3]| (pts.iter().map(|p| (p.length() - 1.0).powi(2)).sum::<f64>() / pts.len() as f64).sqrt();
    let (before, after) = (rms(&noisy.points), rms(&points_of(&r.x)));
    assert!(after < 0.6 * before, "radial rms {before} -> {after}");
}

/// A stencil of no neighbours (k = 0 for kNN, under 3 for Delaunay) is refused: its Laplacian
/// is empty and every budget would "smooth" nothing.
#[test]
fn a_stencil_without_neighbours_is_refused() {
    use pointweave::laplacian::WeightKind;
    use pointweave::smooth::{cloud_laplacian, CloudStencil};
    let points = pointweave_testkit::shapes::sphere(300, 1.0, 3).points;
    for stencil in [CloudStencil::Knn { k: 0 }, CloudStencil::Delaunay { k: 2 }] {
        let kind =
            if matches!(stencil, CloudStencil::Knn { .. }) { WeightKind::Reciprocal } else { WeightKind::MeanValue };
        let Err(e) = cloud_laplacian(&points, stencil, kind) else { panic!("{stencil:?} was accepted") };
        let e = e.to_string();
        assert!(e.contains("needs k of at least"), "{e}");
    }
    assert!(cloud_laplacian(&points, CloudStencil::Knn { k: 1 }, WeightKind::Reciprocal).is_ok());
}

#[test]
fn the_search_tolerance_of_cg_measures_the_sse_ten_times_finer_than_the_search_needs() {
    use pointweave::smooth::lambda::search_cg_tolerance;
    // Light to strong smoothing (the strong end by multigrid): the SSE and the roughness at the
    // search's CG tolerance against tight solves, from a cold start (the search warm-starts).
    let noisy = add_noise(&sphere(20_000, 1.0, 51), 0.01, 52);
    let g = cloud_laplacian(&noisy.points, CloudStencil::default(), WeightKind::Reciprocal).unwrap();
    let data = columns(&noisy.points);
    for lambda in [30.0, 300.0, 3e3, 3e4, 3e5] {
        let with = |solver: SmoothSolver| TikhonovOptions { solver, ..Default::default() };
        let tight =
            TikhonovSolver::new(&g.laplacian, &data, &with(SmoothSolver::Cholesky)).unwrap().solve(lambda).unwrap();
        let iterative = if lambda < 1e4 { SmoothSolver::ConjugateGradient } else { SmoothSolver::Multigrid };
        let mut loose_solver = TikhonovSolver::new(&g.laplacian, &data, &with(iterative)).unwrap();
        loose_solver.set_cg_tolerance_rule(Some(search_cg_tolerance));
        let loose = loose_solver.solve(lambda).unwrap();
        let sse = (loose.sse / tight.sse - 1.0).abs();
        let roughness = (loose.roughness / tight.roughness - 1.0).abs();
        assert!(
            sse <= 1e-4 && roughness <= 1e-3,
            "λ {lambda} ({:?}): SSE off by {sse:e}, roughness by {roughness:e}",
            loose.method
        );
    }
}
