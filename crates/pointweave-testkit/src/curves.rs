//! Open curves sampled in their true order, with noise across the curve: the ground truth of
//! curve reconstruction (ALGORITHMS.md §3.6.2, §14).

use pointweave::Point3;

use crate::Rng;

/// Points of a curve in their true order along it.
#[derive(Clone, Debug)]
pub struct CurveSample {
    /// The points, `points[i]` at the `i`-th position along the curve.
    pub points: Vec<Point3>,
    /// The smallest distance between two different arms (windings) of the clean curve in the
    /// sampled range, the scale the noise is measured against.
    pub min_gap: f64,
    /// Spacing along the curve (arc length between consecutive clean samples).
    pub spacing: f64,
}

/// Arc-length samples `0 = s_0 < … < s_{n−1} = L` of a curve given on a fine parameter grid:
/// the parameter values at equal arc length.
fn equal_arc(n: usize, grid: usize, lo: f64, hi: f64, curve: impl Fn(f64) -> Point3) -> (Vec<f64>, f64) {
    let ts: Vec<f64> = (0..=grid).map(|g| lo + (hi - lo) * g as f64 / grid as f64).collect();
    let mut arc = vec![0.0; grid + 1];
    for g in 1..=grid {
        arc[g] = arc[g - 1] + (curve(ts[g]) - curve(ts[g - 1])).length();
    }
    let total = arc[grid];
    let mut out = Vec::with_capacity(n);
    let mut g = 0;
    for i in 0..n {
        let target = total * i as f64 / (n - 1) as f64;
        while g + 1 < grid && arc[g + 1] < target {
            g += 1;
        }
        let span = arc[g + 1] - arc[g];
        let u = if span > 0.0 { ((target - arc[g]) / span).clamp(0.0, 1.0) } else { 0.0 };
        out.push(ts[g] + u * (ts[g + 1] - ts[g]));
    }
    (out, total / (n - 1) as f64)
}

/// The Fermat spiral with both arms, `r = ±√θ` for `θ ∈ [0, θ_max]`, joined smoothly at the
/// origin and sampled at `n` points equally spaced in arc length, from the tip of the `−` arm
/// through the centre to the tip of the `+` arm. Every point is moved across the curve (along the
/// normal, in the plane) by a uniform random offset in `[−f g, f g]` with `f = noise_fraction`
/// and `g` the gap between the arms where they are closest, at the outer tips
/// (`√(θ_max + π) − √θ_max`): with `f = 0.25` the noisy arms stay `g/2` apart.
pub fn fermat_spiral(n: usize, theta_max: f64, noise_fraction: f64, seed: u64) -> CurveSample {
    // Signed parameter: u < 0 on the − arm.
    let at = |u: f64| {
        let theta = u.abs();
        let r = u.signum() * theta.sqrt();
        Point3::new(r * theta.cos(), r * theta.sin(), 0.0)
    };
    let gap = |u: f64| (u.abs() + std::f64::consts::PI).sqrt() - u.abs().sqrt();
    let (us, spacing) = equal_arc(n, 40 * n.max(1000), -theta_max, theta_max, at);
    let mut rng = Rng::new(seed);
    let points = us
        .iter()
        .map(|&u| {
            let h = 1e-6;
            let tangent = (at(u + h) - at(u - h)).normalize_or_zero();
            let normal = Point3::new(-tangent.y, tangent.x, 0.0);
            at(u) + normal * (noise_fraction * gap(theta_max) * rng.range(-1.0, 1.0))
        })
        .collect();
    CurveSample { points, min_gap: gap(theta_max), spacing }
}

/// A helix `(R cos t, R sin t, c t)`, `turns` windings, `n` points equally spaced in arc length,
/// each displaced across the curve (in its normal plane) by Gaussian noise of standard deviation
/// `sigma` per direction, so that the true order stays the order of the clean samples (the gap
/// between windings is the pitch `2π c`).
pub fn helix(n: usize, turns: f64, radius: f64, pitch: f64, sigma: f64, seed: u64) -> CurveSample {
    let c = pitch / std::f64::consts::TAU;
    let t_max = turns * std::f64::consts::TAU;
    let mut rng = Rng::new(seed);
    // The helix has constant speed: equal steps in t are equal in arc length.
    let speed = (radius * radius + c * c).sqrt();
    let points = (0..n)
        .map(|i| {
            let t = t_max * i as f64 / (n - 1) as f64;
            let tangent = Point3::new(-radius * t.sin(), radius * t.cos(), c) / speed;
            let normal = Point3::new(-t.cos(), -t.sin(), 0.0);
            let binormal = tangent.cross(normal);
            Point3::new(radius * t.cos(), radius * t.sin(), c * t)
                + (normal * rng.normal() + binormal * rng.normal()) * sigma
        })
        .collect();
    CurveSample { points, min_gap: pitch, spacing: speed * t_max / (n - 1) as f64 }
}

/// Kendall's τ between the order `found` (point indices) and the true order `0, 1, …, n−1`,
/// taking `found` or its reverse, whichever is better: `1` when equal, by an `O(n log n)`
/// inversion count.
pub fn kendall_tau_to_identity(found: &[u32]) -> f64 {
    let n = found.len();
    if n < 2 {
        return 1.0;
    }
    fn inversions(v: &mut [u32], buf: &mut Vec<u32>) -> u64 {
        let n = v.len();
        if n < 2 {
            return 0;
        }
        let mid = n / 2;
        let mut count = inversions(&mut v[..mid], buf) + inversions(&mut v[mid..], buf);
        buf.clear();
        let (mut i, mut j) = (0, mid);
        while i < mid && j < n {
            if v[i] <= v[j] {
                buf.push(v[i]);
                i += 1;
            } else {
                buf.push(v[j]);
                count += (mid - i) as u64;
                j += 1;
            }
        }
        buf.extend_from_slice(&v[i..mid]);
        buf.extend_from_slice(&v[j..]);
        v.copy_from_slice(buf);
        count
    }
    let pairs = (n as f64) * (n as f64 - 1.0) / 2.0;
    let inv = inversions(&mut found.to_vec(), &mut Vec::with_capacity(n)) as f64;
    let tau = 1.0 - 2.0 * inv / pairs;
    tau.abs()
}
