//! Brute-force oracles, small statistics and approximate asserts for tests.
//!
//! The kNN oracles follow the query semantics of `pointweave::spatial` exactly: squared distances
//! computed as `(p - q).length_squared()`, results sorted by `(distance², index)` with
//! `f64::total_cmp`, so accelerated indices can be compared with `assert_eq!`.

use pointweave::{Point3, Vector3};

/// Angle between `a` and `b` in degrees, in `[0, 180]`, computed robustly as
/// `atan2(|a × b|, a · b)` (accurate for nearly parallel vectors too). Orientation matters:
/// opposite vectors give 180. Scale-invariant; a zero vector gives 0 (`atan2(0, 0)`), NaN input
/// gives NaN.
pub fn angle_between_deg(a: Vector3, b: Vector3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Angle between the lines spanned by `a` and `b` in degrees, in `[0, 90]`:
/// `min(θ, 180 - θ)` with `θ` = [`angle_between_deg`]. Use it for normals whose sign is unknown.
pub fn unoriented_angle_deg(a: Vector3, b: Vector3) -> f64 {
    let t = angle_between_deg(a, b);
    t.min(180.0 - t)
}

/// Arithmetic mean; NaN for an empty slice. Summed left to right (deterministic).
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.iter().sum::<f64>() / values.len() as f64
}

/// Median (mean of the two middle values for an even count); NaN for an empty slice. Sorts a
/// copy with `f64::total_cmp` (NaNs sort last).
pub fn median(values: &[f64]) -> f64 {
    quantile(values, 0.5)
}

/// The `q`-quantile (`q` in `[0, 1]`) with linear interpolation between order statistics
/// (position `q (n - 1)`, the "type 7" rule of R and NumPy's default); NaN for an empty slice.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let pos = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
}

/// Largest value; NaN for an empty slice (NaN inputs are ignored unless all are NaN).
pub fn max(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NAN, f64::max)
}

/// The `k` nearest neighbours of `points[i]` among `points`, excluding index `i` itself (but not
/// its duplicates), sorted by `(distance², index)`. Fewer than `k` if there are fewer other points.
/// O(n log n).
///
/// # Panics
/// If `i` is out of range or `points.len() > u32::MAX`.
pub fn brute_knn(points: &[Point3], i: usize, k: usize) -> Vec<u32> {
    brute_knn_query(points, points[i], k, Some(i as u32)).into_iter().map(|(j, _)| j).collect()
}

/// The `k` nearest points to `query` (skipping index `exclude`), as `(index, distance²)` sorted by
/// `(distance², index)`.
///
/// # Panics
/// If `points.len() > u32::MAX`.
pub fn brute_knn_query(points: &[Point3], query: Point3, k: usize, exclude: Option<u32>) -> Vec<(u32, f64)> {
    let mut all = all_distances(points, query, exclude);
    all.truncate(k);
    all
}

/// All points within distance `radius` (inclusive, compared as `d² <= radius²`) of `query`,
/// skipping `exclude`, as `(index, distance²)` sorted by `(distance², index)`.
///
/// # Panics
/// If `points.len() > u32::MAX`.
pub fn brute_ball(points: &[Point3], query: Point3, radius: f64, exclude: Option<u32>) -> Vec<(u32, f64)> {
    let r2 = radius * radius;
    let mut all = all_distances(points, query, exclude);
    all.retain(|&(_, d2)| d2 <= r2);
    all
}

fn all_distances(points: &[Point3], query: Point3, exclude: Option<u32>) -> Vec<(u32, f64)> {
    assert!(points.len() <= u32::MAX as usize, "too many points for u32 indices");
    let mut all: Vec<(u32, f64)> = points
        .iter()
        .enumerate()
        .filter(|&(j, _)| Some(j as u32) != exclude)
        .map(|(j, p)| (j as u32, (*p - query).length_squared()))
        .collect();
    all.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    all
}

/// Whether `|a - b| <= abs + rel · max(|a|, |b|)` (both tolerances non-negative). NaN is never
/// close; equal infinities are.
pub fn is_close(a: f64, b: f64, rel: f64, abs: f64) -> bool {
    if a == b {
        return true;
    }
    let diff = (a - b).abs();
    diff.is_finite() && diff <= abs + rel * a.abs().max(b.abs())
}

/// Asserts `|a - b| <= abs + rel · max(|a|, |b|)`.
///
/// # Panics
/// With a message giving both values, the difference, the relative difference and the tolerance.
#[track_caller]
pub fn assert_close(a: f64, b: f64, rel: f64, abs: f64) {
    if !is_close(a, b, rel, abs) {
        let diff = (a - b).abs();
        let scale = a.abs().max(b.abs());
        panic!(
            "assert_close failed: a = {a:e}, b = {b:e}, |a - b| = {diff:e} (relative {:e}) exceeds \
             tolerance {:e} = abs {abs:e} + rel {rel:e} x {scale:e}",
            diff / scale,
            abs + rel * scale
        );
    }
}

/// Asserts that two point lists have the same length and that `|a[i] - b[i]| <= tol` (Euclidean
/// distance, same unit as the coordinates) for every `i`.
///
/// # Panics
/// With the lengths, or with the first offending index, both points, their distance, the number
/// of offending points and the largest distance.
#[track_caller]
pub fn assert_points_close(a: &[Point3], b: &[Point3], tol: f64) {
    assert_eq!(a.len(), b.len(), "assert_points_close: lengths differ ({} vs {})", a.len(), b.len());
    let mut first = None;
    let mut bad = 0usize;
    let mut worst = 0.0f64;
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        let d = (*p - *q).length();
        worst = worst.max(d);
        if d.is_nan() || d > tol {
            bad += 1;
            first.get_or_insert((i, *p, *q, d));
        }
    }
    if let Some((i, p, q, d)) = first {
        panic!(
            "assert_points_close failed: {bad} of {} points differ by more than {tol:e}; first at index {i}: \
             {p:?} vs {q:?} (distance {d:e}); largest distance {worst:e}",
            a.len()
        );
    }
}

/// What volumetric snapping promises of every mesh it returns (the fuzz target `snap` and its
/// regression tests): it validates, is closed, edge- and vertex-manifold and consistently
/// oriented, its vertices are the input `points` unchanged, and `points_used` counts the
/// referenced ones.
///
/// # Panics
/// When any of these does not hold.
pub fn assert_snap_promises(r: &pointweave::reconstruct::SnapResult, points: &[Point3]) {
    pointweave::mesh::validate(&r.mesh).expect("the mesh validates");
    let t = &r.topology;
    assert!(t.closed && t.edge_manifold && t.vertex_manifold, "not a closed manifold: {t:?}");
    assert!(t.consistently_oriented, "inconsistent orientation");
    assert_eq!(r.mesh.vertices, points, "vertices are not the input points");
    assert_eq!(t.referenced_vertices, r.points_used);
}

/// The Tikhonov filter-factor oracle of ALGORITHMS.md §9.9 on the n-cycle (`n ≥ 64`) with the
/// uniform row-normalized Laplacian `L = I − (S + Sᵀ)/2`: the Fourier mode
/// `cos(2πki/n)` is an eigenvector of `LᵀL` with eigenvalue `μ_k²`, `μ_k = 1 − cos(2πk/n)`, so the
/// smoothed signal is the mode times `1/(1 + λμ_k²)`. `solve(signal, λ)` returns the smoothed
/// signal; every entry must agree to `1e-12` for `k ∈ {1, 3, 10, 32}` and
/// `λ ∈ {0.1, 1, 37, 10⁴}`.
///
/// # Panics
/// On the first entry that does not agree, naming `k`, `λ` and the index.
pub fn assert_cycle_filter_factors(n: usize, mut solve: impl FnMut(&[f64], f64) -> Vec<f64>) {
    use std::f64::consts::PI;
    assert!(n >= 64, "the modes up to k = 32 need n ≥ 64");
    for k in [1usize, 3, 10, 32] {
        let signal: Vec<f64> = (0..n).map(|i| (2.0 * PI * (k * i) as f64 / n as f64).cos()).collect();
        let mu = 1.0 - (2.0 * PI * k as f64 / n as f64).cos();
        for lambda in [0.1, 1.0, 37.0, 1e4] {
            let x = solve(&signal, lambda);
            let factor = 1.0 / (1.0 + lambda * mu * mu);
            for (i, (x, s)) in x.iter().zip(&signal).enumerate() {
                assert!((x - factor * s).abs() <= 1e-12, "k {k} λ {lambda} i {i}: {x} vs {}", factor * s);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rng;

    #[test]
    fn angles() {
        assert_close(angle_between_deg(Vector3::X, Vector3::Y), 90.0, 1e-14, 0.0);
        assert_close(angle_between_deg(Vector3::X, -Vector3::X), 180.0, 1e-14, 0.0);
        assert_eq!(angle_between_deg(Vector3::X, Vector3::X * 3.0), 0.0);
        assert_close(unoriented_angle_deg(Vector3::X, -Vector3::X), 0.0, 0.0, 1e-12);
        assert_close(unoriented_angle_deg(Vector3::X, Vector3::new(-1.0, 1.0, 0.0)), 45.0, 1e-12, 0.0);
        // Nearly parallel: 1e-9 rad must not be lost to acos rounding.
        let tiny = angle_between_deg(Vector3::X, Vector3::new(1.0, 1e-9, 0.0));
        assert_close(tiny, 1e-9f64.to_degrees(), 1e-6, 0.0);
    }

    #[test]
    fn statistics() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        assert_eq!(median(&[5.0, 1.0, 3.0]), 3.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(mean(&[]).is_nan() && median(&[]).is_nan());
        assert_eq!(quantile(&[0.0, 10.0], 0.9), 9.0);
        assert_eq!(max(&[1.0, 7.0, -2.0]), 7.0);
    }

    #[test]
    fn knn_oracle_order_and_exclusion() {
        let pts = [
            Point3::ZERO,
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0), // tie with 1: smaller index first
            Point3::ZERO,               // duplicate of 0: distance 0, returned
            Point3::new(3.0, 0.0, 0.0),
        ];
        assert_eq!(brute_knn(&pts, 0, 3), vec![3, 1, 2]);
        assert_eq!(brute_knn(&pts, 0, 10), vec![3, 1, 2, 4]);
        assert_eq!(brute_knn(&pts, 4, 1), vec![1]);
        let ball = brute_ball(&pts, Point3::ZERO, 1.0, None);
        assert_eq!(ball.iter().map(|x| x.0).collect::<Vec<_>>(), vec![0, 3, 1, 2]);
        // Against a random set: result distances are non-decreasing and nothing closer was left out.
        let mut rng = Rng::new(99);
        let cloud: Vec<Point3> = (0..300).map(|_| Point3::new(rng.uniform(), rng.uniform(), rng.uniform())).collect();
        let knn = brute_knn_query(&cloud, cloud[17], 12, Some(17));
        assert!(knn.windows(2).all(|w| w[0].1 <= w[1].1));
        let kth = knn.last().unwrap().1;
        let closer = cloud.iter().enumerate().filter(|&(j, p)| j != 17 && (*p - cloud[17]).length_squared() < kth);
        assert_eq!(closer.count(), 11);
    }

    #[test]
    fn close_asserts() {
        assert_close(1.0, 1.0 + 1e-10, 1e-9, 0.0);
        assert_close(0.0, 1e-13, 0.0, 1e-12);
        assert!(!is_close(f64::NAN, f64::NAN, 1.0, 1.0));
        assert!(is_close(f64::INFINITY, f64::INFINITY, 0.0, 0.0));
        let msg = std::panic::catch_unwind(|| assert_close(1.0, 2.0, 1e-3, 0.0)).unwrap_err();
        let msg = msg.downcast_ref::<String>().unwrap();
        assert!(msg.contains("a = 1e0") && msg.contains("b = 2e0"), "{msg}");
        assert_points_close(&[Point3::X], &[Point3::X + Vector3::splat(1e-12)], 1e-9);
        let msg = std::panic::catch_unwind(|| {
            assert_points_close(&[Point3::X, Point3::Y], &[Point3::X, Point3::Z], 1e-9);
        })
        .unwrap_err();
        assert!(msg.downcast_ref::<String>().unwrap().contains("index 1"));
    }
}
