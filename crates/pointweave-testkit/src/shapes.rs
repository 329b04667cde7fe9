//! Seeded synthetic point samples of known surfaces, with their exact normals.
//!
//! Every generator is a pure function of its arguments (the seed included): the same call gives
//! bit-identical output on every machine and every run. See the crate documentation for the list
//! of generators with their formulas.
//!
//! Normals are the true unit normals of the underlying surface at each (unperturbed) sample:
//! outward for closed surfaces (sphere, torus, double torus), the `+z`-ish side for open surfaces
//! (plane patch, height fields).

use pointweave::{Point3, Vector3};

use crate::Rng;

/// Points sampled on a surface with the surface's true unit normal at each point.
///
/// Invariant: `points.len() == normals.len()`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sample {
    /// Sample positions.
    pub points: Vec<Point3>,
    /// Unit normals, one per point (outward for closed surfaces, `+z` side for open ones).
    pub normals: Vec<Vector3>,
}

impl Sample {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The sample as a [`pointweave::PointCloud`] with normals (no colours).
    pub fn to_cloud(&self) -> pointweave::PointCloud {
        pointweave::PointCloud { positions: self.points.clone(), normals: Some(self.normals.clone()), colors: None }
    }
}

/// `n` points uniformly distributed (by area) on the sphere of `radius` centred at the origin.
///
/// Point `i` is `radius * u_i` with `u_i` = [`Rng::unit_vector`] (two draws per point); its normal
/// is the outward `p_i / |p_i|` (that is `u_i`, or `-u_i` for a negative `radius`).
pub fn sphere(n: usize, radius: f64, seed: u64) -> Sample {
    let mut rng = Rng::new(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    let sign = if radius < 0.0 { -1.0 } else { 1.0 };
    for _ in 0..n {
        let u = rng.unit_vector();
        points.push(u * radius);
        normals.push(u * sign);
    }
    Sample { points, normals }
}

/// `n` points uniformly distributed by area on the torus around the `z` axis with tube centre
/// radius `major` (R) and tube radius `minor` (r):
///
/// `p(u, v) = ((R + r cos v) cos u, (R + r cos v) sin u, r sin v)`, normal
/// `(cos v cos u, cos v sin u, sin v)` (outward).
///
/// The area element is `r (R + r cos v) du dv`, so `u` is uniform in `[0, 2π)` and `v` is drawn by
/// rejection: `v` uniform in `[0, 2π)`, accepted with probability `(R + r cos v) / (R + r)`.
///
/// # Panics
/// Unless `0 < minor < major` (a ring torus) and both are finite.
pub fn torus(n: usize, major: f64, minor: f64, seed: u64) -> Sample {
    assert!(
        minor > 0.0 && minor < major && major.is_finite(),
        "torus: need 0 < minor < major, got major = {major}, minor = {minor}"
    );
    let mut rng = Rng::new(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    let tau = std::f64::consts::TAU;
    for _ in 0..n {
        let u = tau * rng.uniform();
        let v = loop {
            let v = tau * rng.uniform();
            if rng.uniform() * (major + minor) < major + minor * v.cos() {
                break v;
            }
        };
        let (su, cu) = u.sin_cos();
        let (sv, cv) = v.sin_cos();
        let rho = major + minor * cv;
        points.push(Point3::new(rho * cu, rho * su, minor * sv));
        normals.push(Vector3::new(cv * cu, cv * su, sv));
    }
    Sample { points, normals }
}

/// Exact signed distance from `p` to the torus of [`torus`] (`major` R, `minor` r, axis `z`):
/// `sqrt((sqrt(x² + y²) - R)² + z²) - r`, negative inside the solid torus.
pub fn torus_signed_distance(p: Point3, major: f64, minor: f64) -> f64 {
    (p.x.hypot(p.y) - major).hypot(p.z) - minor
}

/// `n` points uniformly distributed on the circle of `radius` around the origin in the plane
/// `z = 0` (angle `2π · uniform()`), with the outward in-plane unit normal `(cos θ, sin θ, 0)`.
/// For curve tests (1D reconstruction, boundary loops, polyline smoothing).
pub fn circle(n: usize, radius: f64, seed: u64) -> Sample {
    let mut rng = Rng::new(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    for _ in 0..n {
        let (s, c) = (std::f64::consts::TAU * rng.uniform()).sin_cos();
        points.push(Point3::new(radius * c, radius * s, 0.0));
        normals.push(Vector3::new(c, s, 0.0) * if radius < 0.0 { -1.0 } else { 1.0 });
    }
    Sample { points, normals }
}

/// The genus-2 implicit function of [`double_torus`]:
/// `F(x, y, z) = (x (x-1)² (x-2) + y²)² + z² - c` with `c = DOUBLE_TORUS_C`.
pub fn double_torus_implicit(p: Point3) -> f64 {
    let g = double_torus_g(p.x, p.y);
    g * g + p.z * p.z - DOUBLE_TORUS_C
}

/// Gradient of [`double_torus_implicit`] (points outward on the zero set; never zero there).
pub fn double_torus_gradient(p: Point3) -> Vector3 {
    let g = double_torus_g(p.x, p.y);
    // h(x) = x (x-1)^2 (x-2) = ((x-1)^2 - 1)(x-1)^2, so h'(x) = 2 (x-1) (2 (x-1)^2 - 1).
    let t = p.x - 1.0;
    let dh = 2.0 * t * (2.0 * t * t - 1.0);
    Vector3::new(2.0 * g * dh, 2.0 * g * 2.0 * p.y, 2.0 * p.z)
}

/// The constant `c` of [`double_torus_implicit`]: `0.01` (so `|g| ≤ 0.1` on the surface).
pub const DOUBLE_TORUS_C: f64 = 0.01;

/// `g(x, y) = x (x-1)² (x-2) + y²`, whose zero set is a figure-eight curve in the plane.
fn double_torus_g(x: f64, y: f64) -> f64 {
    let t = (x - 1.0) * (x - 1.0);
    (t - 1.0) * t + y * y
}

/// Half-width `δ` of the shell `|F| / |∇F| < δ` from which [`double_torus`] draws its candidates.
const DOUBLE_TORUS_SHELL: f64 = 5e-4;
/// Rectangle `[x0, x1] × [y0, y1]` containing every column that meets the shell (those have
/// `|g| ≤ 0.1019`, hence `x ∈ [-0.0456, 2.0456]` and `|y| ≤ 0.594`).
const DOUBLE_TORUS_RECT: [f64; 4] = [-0.05, 2.05, -0.6, 0.6];
/// Upper bound of `|∇g| = |(h'(x), 2y)|` over [`DOUBLE_TORUS_RECT`] (`|h'| ≤ 2.55`, `|2y| ≤ 1.2`).
const DOUBLE_TORUS_GRAD_G_MAX: f64 = 2.9;
/// Upper bound of `|g|` on columns that meet the shell.
const DOUBLE_TORUS_G_MAX: f64 = 0.11;

/// `n` points on the genus-2 surface `F(x, y, z) = (x (x-1)² (x-2) + y²)² + z² - 0.01 = 0`, with
/// normals `∇F / |∇F|` (outward: `F < 0` inside).
///
/// Why genus 2: `g(x, y) = x (x-1)² (x-2) + y²` has zero set a figure-eight through `(0,0)`,
/// `(1,0)` and `(2,0)`; its minimum inside each lobe is `-1/4` (at `(1 ± 1/√2, 0)`) and its only
/// other critical value is `0` (the saddle at `(1,0)`). The solid `F ≤ 0` is the set
/// `|g| ≤ sqrt(0.01 - z²)`, a thickening of the planar region `|g| ≤ 0.1` — a disc with two
/// holes (the lobe interiors where `g < -0.1`). The thickened disc with two holes is a solid of
/// genus 2. Since `±0.1` are regular values of `g` and `∇F = (2g ∇g, 2z)` vanishes only where
/// `z = 0` and `g ∇g = 0`, the surface is smooth. Extent: `x ∈ [-0.045, 2.045]`, `|y| ≤ 0.592`,
/// `|z| ≤ 0.1` — a thin shape; the tube is thinnest (half-thickness ≈ 0.05 in-plane) at the ends,
/// where the largest principal curvature is about 40.
///
/// Sampling (approximately uniform by area): candidates are uniform in the thin shell
/// `|F| / |∇F| < δ = 5e-4` (a first-order distance estimate; a symmetric shell has volume `2δ·area`
/// up to `O(δ²κ²)`), each then projected onto `F = 0` by Newton steps along the gradient,
/// `p ← p - F ∇F / |∇F|²`, until `|F| < 1e-15` (at most 50 steps). Measured: ball counts of radius
/// 0.01 agree within 3% between the thin ends, the saddle, the top and the sides. Residuals `|F|`
/// are below `1e-14`.
///
/// The shell is sampled column by column so that few candidates are wasted: `(x, y)` uniform in
/// the rectangle `[-0.05, 2.05] × [-0.6, 0.6]`; the shell meets that column (for `z ≥ 0`) inside a
/// window `[z_lo, z_hi]` derived from `|z² - (c - g²)| < 2δ (|g||∇g| + z)`; the column is kept with
/// probability `(z_hi - z_lo) / L_max` (a global bound on window lengths), `z` is uniform in the
/// window with a random sign, and the exact shell test decides. The result is uniform in the shell.
pub fn double_torus(n: usize, seed: u64) -> Sample {
    let mut rng = Rng::new(seed);
    let delta = DOUBLE_TORUS_SHELL;
    let [x0, x1, y0, y1] = DOUBLE_TORUS_RECT;
    let b_max = 2.0 * delta * DOUBLE_TORUS_G_MAX * DOUBLE_TORUS_GRAD_G_MAX;
    let l_max = 2.0 * delta + (2.0 * b_max).sqrt();
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    while points.len() < n {
        let (x, y) = (rng.range(x0, x1), rng.range(y0, y1));
        let g = double_torus_g(x, y);
        let a = DOUBLE_TORUS_C - g * g;
        let t = x - 1.0;
        let grad_g = (2.0 * t * (2.0 * t * t - 1.0)).hypot(2.0 * y);
        let b = 2.0 * delta * g.abs() * grad_g;
        let r_hi = delta * delta + a + b;
        if r_hi < 0.0 {
            continue; // the column misses the shell
        }
        debug_assert!(g.abs() <= DOUBLE_TORUS_G_MAX && grad_g <= DOUBLE_TORUS_GRAD_G_MAX);
        let z_hi = delta + r_hi.sqrt();
        let r_lo = delta * delta + a - b;
        let z_lo = if r_lo > 0.0 { (r_lo.sqrt() - delta).max(0.0) } else { 0.0 };
        let len = z_hi - z_lo;
        debug_assert!(len <= l_max * (1.0 + 1e-12), "window {len} exceeds bound {l_max}");
        if rng.uniform() * l_max >= len {
            continue;
        }
        let mut z = z_lo + len * rng.uniform();
        if rng.uniform() < 0.5 {
            z = -z;
        }
        let mut p = Point3::new(x, y, z);
        let f = double_torus_implicit(p);
        if f.abs() >= delta * double_torus_gradient(p).length() {
            continue;
        }
        let mut converged = false;
        for _ in 0..50 {
            let f = double_torus_implicit(p);
            if f.abs() < 1e-15 {
                converged = true;
                break;
            }
            let grad = double_torus_gradient(p);
            let g2 = grad.length_squared();
            if g2 == 0.0 {
                break;
            }
            p -= grad * (f / g2);
        }
        if !converged && double_torus_implicit(p).abs() > 1e-14 {
            continue; // never observed; keeps the residual guarantee unconditional
        }
        points.push(p);
        normals.push(double_torus_gradient(p).normalize());
    }
    Sample { points, normals }
}

/// `n` points on a jittered grid on the unit square `[0, 1]² × {0}`, normals `+z`.
///
/// The square is cut into `rows = max(1, round(sqrt(n)))` rows of height `1 / rows`; row `j` gets
/// `k_j = n / rows` points, plus one for the first `n % rows` rows, in cells of width `1 / k_j`.
/// Each point sits at its cell centre moved by a uniform jitter of up to ±0.35 cell in `x` and `y`
/// (so points stay at least 0.3 cell apart along a row and inside the open square). The count is
/// exactly `n`.
pub fn plane_patch(n: usize, seed: u64) -> Sample {
    let mut rng = Rng::new(seed);
    let mut points = Vec::with_capacity(n);
    if n > 0 {
        let rows = ((n as f64).sqrt().round() as usize).max(1);
        let per = n / rows;
        let extra = n % rows;
        for j in 0..rows {
            let k = per + usize::from(j < extra);
            for i in 0..k {
                let x = (i as f64 + 0.5 + rng.range(-0.35, 0.35)) / k as f64;
                let y = (j as f64 + 0.5 + rng.range(-0.35, 0.35)) / rows as f64;
                points.push(Point3::new(x, y, 0.0));
            }
        }
    }
    let normals = vec![Vector3::Z; points.len()];
    Sample { points, normals }
}

/// Amplitude `a` of the height field `z = a sin(2x) cos(2y)` used by [`disc_height_field`].
pub const HEIGHT_FIELD_AMPLITUDE: f64 = 0.2;

/// The height field `f(x, y) = 0.2 sin(2x) cos(2y)` of [`disc_height_field`].
pub fn height_field(x: f64, y: f64) -> f64 {
    HEIGHT_FIELD_AMPLITUDE * (2.0 * x).sin() * (2.0 * y).cos()
}

/// Upward unit normal of the graph of [`height_field`]: `(-f_x, -f_y, 1) / |(-f_x, -f_y, 1)|` with
/// `f_x = 0.4 cos(2x) cos(2y)` and `f_y = -0.4 sin(2x) sin(2y)`.
pub fn height_field_normal(x: f64, y: f64) -> Vector3 {
    let a = 2.0 * HEIGHT_FIELD_AMPLITUDE;
    let fx = a * (2.0 * x).cos() * (2.0 * y).cos();
    let fy = -a * (2.0 * x).sin() * (2.0 * y).sin();
    Vector3::new(-fx, -fy, 1.0).normalize()
}

/// `n` points on the height field `z = 0.2 sin(2x) cos(2y)` over the unit disc `x² + y² ≤ 1`, with
/// upward unit normals ([`height_field_normal`]).
///
/// The `(x, y)` positions are a jittered sunflower (Vogel) spiral, which fills the disc evenly
/// with an exact count: point `i` is at radius `sqrt((i + 0.5) / n)` and angle
/// `i · π (3 - √5) + θ₀` (`θ₀` uniform from the seed), then moved by a uniform jitter of up to
/// ±0.25 · `sqrt(π / n)` in `x` and `y` (the mean spacing is `sqrt(π / n)`); a jitter that would
/// leave the closed unit disc is redrawn (after 16 tries the unjittered point is used). The
/// boundary of the disc is sampled as densely as the interior.
pub fn disc_height_field(n: usize, seed: u64) -> Sample {
    let mut rng = Rng::new(seed);
    let mut points = Vec::with_capacity(n);
    let mut normals = Vec::with_capacity(n);
    if n == 0 {
        return Sample { points, normals };
    }
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let theta0 = std::f64::consts::TAU * rng.uniform();
    let spacing = (std::f64::consts::PI / n as f64).sqrt();
    let jitter = 0.25 * spacing;
    for i in 0..n {
        let r = ((i as f64 + 0.5) / n as f64).sqrt();
        let (s, c) = (i as f64 * golden + theta0).sin_cos();
        let (bx, by) = (r * c, r * s);
        let (mut x, mut y) = (bx, by);
        for attempt in 0..=16 {
            if attempt == 16 {
                (x, y) = (bx, by);
                break;
            }
            x = bx + rng.range(-jitter, jitter);
            y = by + rng.range(-jitter, jitter);
            if x * x + y * y <= 1.0 {
                break;
            }
        }
        points.push(Point3::new(x, y, height_field(x, y)));
        normals.push(height_field_normal(x, y));
    }
    Sample { points, normals }
}

/// The points of [`disc_height_field`]`(n, seed)` that lie outside every hole, in their original
/// order. A hole `([cx, cy], radius)` removes the points with `(x - cx)² + (y - cy)² < radius²`
/// (measured in the `xy` plane). The count is therefore at most `n`; holes that do not overlap
/// each other or the rim give one extra boundary loop each.
pub fn disc_with_holes(n: usize, holes: &[([f64; 2], f64)], seed: u64) -> Sample {
    let full = disc_height_field(n, seed);
    let keep = |p: &Point3| {
        holes.iter().all(|&([cx, cy], r)| {
            let (dx, dy) = (p.x - cx, p.y - cy);
            dx * dx + dy * dy >= r * r
        })
    };
    let (points, normals) = full.points.iter().zip(&full.normals).filter(|(p, _)| keep(p)).unzip();
    Sample { points, normals }
}

/// A copy of `sample` with every coordinate perturbed by independent Gaussian noise of standard
/// deviation `sigma` (same unit as the coordinates). Normals are kept unchanged (they remain the
/// true normals of the unperturbed surface points). Three [`Rng::normal`] draws per point, in
/// `x, y, z` order.
pub fn add_noise(sample: &Sample, sigma: f64, seed: u64) -> Sample {
    let mut rng = Rng::new(seed);
    let points =
        sample.points.iter().map(|p| *p + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma).collect();
    Sample { points, normals: sample.normals.clone() }
}

/// `sample` scaled about the origin by `factor`. Normals are unchanged for `factor > 0`; for
/// `factor < 0` (a point reflection) they are negated so that outward stays outward.
pub fn scaled(sample: &Sample, factor: f64) -> Sample {
    let sign = if factor < 0.0 { -1.0 } else { 1.0 };
    Sample {
        points: sample.points.iter().map(|p| *p * factor).collect(),
        normals: sample.normals.iter().map(|n| *n * sign).collect(),
    }
}

/// `sample` translated by `offset`; normals unchanged.
pub fn translated(sample: &Sample, offset: Vector3) -> Sample {
    Sample { points: sample.points.iter().map(|p| *p + offset).collect(), normals: sample.normals.clone() }
}

/// A sample with exact duplicates and the index of the original each point copies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Duplicated {
    /// The first `n` points are the input unchanged; the rest are exact copies.
    pub sample: Sample,
    /// `sources[i]` is the index in the input of the point `sample.points[i]` equals
    /// (`sources[i] == i` for `i < n`).
    pub sources: Vec<u32>,
}

/// [`with_duplicates`] that also reports which input point each output point copies.
///
/// `round(fraction · n)` distinct input points (clamped to `n`) are chosen uniformly at random
/// (the first entries of a seeded shuffle of `0..n`) and their exact copies (position and normal)
/// are appended in that shuffled order.
pub fn with_duplicates_traced(sample: &Sample, fraction: f64, seed: u64) -> Duplicated {
    let n = sample.points.len();
    let count = ((fraction.max(0.0) * n as f64).round() as usize).min(n);
    let mut order: Vec<u32> = (0..n as u32).collect();
    Rng::new(seed).shuffle(&mut order);
    let mut out = sample.clone();
    let mut sources: Vec<u32> = (0..n as u32).collect();
    for &i in &order[..count] {
        out.points.push(sample.points[i as usize]);
        out.normals.push(sample.normals[i as usize]);
        sources.push(i);
    }
    Duplicated { sample: out, sources }
}

/// `sample` followed by exact copies of `round(fraction · n)` distinct randomly chosen points
/// (see [`with_duplicates_traced`] for the exact rule and for the source indices).
pub fn with_duplicates(sample: &Sample, fraction: f64, seed: u64) -> Sample {
    with_duplicates_traced(sample, fraction, seed).sample
}

/// `n` points uniformly distributed in the unit cube `[0, 1)³` (three [`Rng::uniform`] draws per
/// point, `x, y, z`). A volume sample has no normals, so this returns bare points.
pub fn uniform_cube(n: usize, seed: u64) -> Vec<Point3> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| Point3::new(rng.uniform(), rng.uniform(), rng.uniform())).collect()
}

/// Up to `max` points decoded from `bytes`, 12 bytes each (three little-endian `f32`; NaN and
/// infinities kept): the cloud encoding of the `boundary_loops` fuzz target and of its
/// regression inputs under testdata/fuzz/.
pub fn points_from_f32_le(bytes: &[u8], max: usize) -> Vec<Point3> {
    bytes
        .chunks_exact(12)
        .take(max)
        .map(|c| {
            let f = |i: usize| f64::from(f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]));
            Point3::new(f(0), f(4), f(8))
        })
        .collect()
}

/// The degenerate clouds of issue 9's table, by name, each derived from the 2000-point
/// [`disc_height_field`] (seed 3): 0–3 points, all identical, collinear, 10% exact duplicates
/// (every tenth point repeated at the end), two far-apart copies (offset 10⁴ in x), the disc
/// scaled by 1e-9 and 1e9, shifted by a UTM-like offset (5·10⁶ on every axis), a NaN at point 7,
/// and 10 points (fewer than k = 16 neighbours).
pub fn degenerate_clouds() -> Vec<(&'static str, Vec<Point3>)> {
    let disc = disc_height_field(2000, 3).points;
    let mut duplicated = disc.clone();
    duplicated.extend(disc.iter().step_by(10).copied());
    let mut clusters = disc.clone();
    clusters.extend(disc.iter().map(|p| *p + Point3::new(1e4, 0.0, 0.0)));
    let scaled = |s: f64, o: f64| disc.iter().map(|p| *p * s + Point3::splat(o)).collect::<Vec<_>>();
    let mut with_nan = disc.clone();
    with_nan[7].x = f64::NAN;
    vec![
        ("0 points", vec![]),
        ("1 point", vec![Point3::ZERO]),
        ("2 points", vec![Point3::ZERO, Point3::X]),
        ("3 points", vec![Point3::ZERO, Point3::X, Point3::Y]),
        ("all identical", vec![Point3::splat(1.5); 500]),
        ("collinear", (0..500).map(|i| Point3::new(i as f64, 2.0 * i as f64, 0.0)).collect()),
        ("10% exact duplicates", duplicated),
        ("two far-apart clusters", clusters),
        ("scale 1e-9", scaled(1e-9, 0.0)),
        ("scale 1e9", scaled(1e9, 0.0)),
        ("UTM-like offset", scaled(1.0, 5e6)),
        ("NaN mixed in", with_nan),
        ("k larger than n", disc[..10].to_vec()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_unit(s: &Sample) {
        assert_eq!(s.points.len(), s.normals.len());
        for (i, n) in s.normals.iter().enumerate() {
            assert!((n.length() - 1.0).abs() < 1e-12, "normal {i} has length {}", n.length());
        }
    }

    #[test]
    fn sphere_on_surface_outward_and_uniform() {
        let radius = 2.5;
        let n = 20_000;
        let s = sphere(n, radius, 1);
        assert_eq!(s.len(), n);
        assert_unit(&s);
        for (p, nm) in s.points.iter().zip(&s.normals) {
            assert!((p.length() - radius).abs() < 1e-12 * radius);
            assert!(nm.dot(*p) > 0.0);
            assert!((*nm * radius - *p).length() < 1e-12);
        }
        // Fraction in the upper hemisphere: binomial(n, 1/2), sd = 0.5 / sqrt(n).
        let up = s.points.iter().filter(|p| p.z > 0.0).count() as f64 / n as f64;
        assert!((up - 0.5).abs() < 3.0 * 0.5 / (n as f64).sqrt(), "upper fraction {up}");
        // Uniform on a sphere means z is uniform in [-r, r] (Archimedes): check the band |z| < r/2.
        let band = s.points.iter().filter(|p| p.z.abs() < radius / 2.0).count() as f64 / n as f64;
        assert!((band - 0.5).abs() < 3.0 * 0.5 / (n as f64).sqrt(), "band fraction {band}");
    }

    #[test]
    fn negative_radius_keeps_outward_normals() {
        let s = sphere(100, -1.0, 3);
        for (p, nm) in s.points.iter().zip(&s.normals) {
            assert!(nm.dot(*p) > 0.0);
        }
    }

    #[test]
    fn torus_on_surface_outward_and_area_uniform() {
        let (big, small) = (1.0, 0.4);
        let n = 40_000;
        let s = torus(n, big, small, 2);
        assert_eq!(s.len(), n);
        assert_unit(&s);
        for (p, nm) in s.points.iter().zip(&s.normals) {
            let rho = (p.x * p.x + p.y * p.y).sqrt();
            let residual = (rho - big).powi(2) + p.z * p.z - small * small;
            assert!(residual.abs() < 1e-12, "residual {residual}");
            // Outward: away from the tube centre circle.
            let centre = Point3::new(p.x / rho * big, p.y / rho * big, 0.0);
            let radial = (*p - centre).normalize();
            assert!((nm.dot(radial) - 1.0).abs() < 1e-12);
        }
        // Area-uniform: the outer half (cos v > 0, i.e. rho > R) carries area fraction
        // (π R + 2 r) / (2 π R) = 1/2 + r / (π R).
        let expected = 0.5 + small / (std::f64::consts::PI * big);
        let outer = s.points.iter().filter(|p| (p.x * p.x + p.y * p.y).sqrt() > big).count() as f64 / n as f64;
        let sd = (expected * (1.0 - expected) / n as f64).sqrt();
        assert!((outer - expected).abs() < 4.0 * sd, "outer fraction {outer}, expected {expected}");
    }

    #[test]
    fn circle_and_torus_distance() {
        let c = circle(500, 3.0, 22);
        assert_eq!(c.len(), 500);
        assert_unit(&c);
        for (p, nm) in c.points.iter().zip(&c.normals) {
            assert!((p.length() - 3.0).abs() < 1e-14 && p.z == 0.0);
            assert!((*nm * 3.0 - *p).length() < 1e-14);
        }
        let t = torus(1000, 2.0, 0.5, 23);
        assert!(t.points.iter().all(|p| torus_signed_distance(*p, 2.0, 0.5).abs() < 1e-14));
        for (p, nm) in t.points.iter().zip(&t.normals) {
            let d = torus_signed_distance(*p + *nm * 0.1, 2.0, 0.5);
            assert!((d - 0.1).abs() < 1e-12, "moving 0.1 along the normal gives distance {d}");
        }
        assert!((torus_signed_distance(Point3::new(2.0, 0.0, 0.0), 2.0, 0.5) + 0.5).abs() < 1e-15);
    }

    #[test]
    fn generators_are_scale_free() {
        // Scaling by 1e-3 and 1e3 keeps normals and relative geometry (no hidden absolute constants).
        let s = torus(2000, 1.0, 0.4, 24);
        for factor in [1e-3, 1e3] {
            let t = scaled(&s, factor);
            assert_eq!(t.normals, s.normals);
            for (p, q) in t.points.iter().zip(&s.points) {
                assert!((*p - *q * factor).length() <= 1e-15 * factor);
                assert!(torus_signed_distance(*p, factor, 0.4 * factor).abs() < 1e-12 * factor);
            }
        }
        let flipped = scaled(&s, -2.0);
        // A point reflection: normals are negated and still point out of the (symmetric) torus.
        for (p, nm) in flipped.points.iter().zip(&flipped.normals) {
            assert!((torus_signed_distance(*p + *nm * 0.01, 2.0, 0.8) - 0.01).abs() < 1e-12);
        }
    }

    #[test]
    fn double_torus_residual_normals_and_extent() {
        let n = 5_000;
        let s = double_torus(n, 3);
        assert_eq!(s.len(), n);
        assert_unit(&s);
        for (p, nm) in s.points.iter().zip(&s.normals) {
            let f = double_torus_implicit(*p);
            assert!(f.abs() < 1e-12, "residual {f} at {p:?}");
            assert!(nm.dot(double_torus_gradient(*p)) > 0.0);
            // Outward: stepping along the normal leaves the solid.
            assert!(double_torus_implicit(*p + *nm * 1e-4) > 0.0);
            assert!(double_torus_implicit(*p - *nm * 1e-4) < 0.0);
            assert!(p.x > -0.05 && p.x < 2.05 && p.y.abs() < 0.6 && p.z.abs() <= 0.1 + 1e-12);
        }
        // Symmetric under x -> 2 - x: both halves get about half the points.
        let left = s.points.iter().filter(|p| p.x < 1.0).count() as f64 / n as f64;
        assert!((left - 0.5).abs() < 3.0 * 0.5 / (n as f64).sqrt(), "left fraction {left}");
        // Both lobe holes stay empty: no point near the lobe minima (1 ± 1/√2, 0) in the plane.
        for cx in [1.0 - 0.5f64.sqrt(), 1.0 + 0.5f64.sqrt()] {
            assert!(s.points.iter().all(|p| (p.x - cx).hypot(p.y) > 0.1));
        }
    }

    #[test]
    fn double_torus_density_is_uniform_by_area() {
        // Ball counts of radius 0.01 (expected about 8.6 at n = 100k, area ≈ 3.7e-4 · n / 8.6)
        // must agree between regions of very different curvature and slope: the thin ends, the
        // saddle, the flat top/bottom and the rest. A naive projection of random points fails this.
        let n = 40_000;
        let s = double_torus(n, 21);
        let rho2 = 0.01f64 * 0.01 * 2.0; // radius 0.01·√2, about 6.9 expected neighbours
        let mut sums = [(0.0f64, 0usize); 4];
        for (qi, q) in s.points.iter().enumerate().step_by(40) {
            let c = s.points.iter().enumerate().filter(|&(j, p)| j != qi && (*p - *q).length_squared() <= rho2).count();
            let region = if q.x < 0.15 || q.x > 1.85 {
                0
            } else if (q.x - 1.0).abs() < 0.15 {
                1
            } else if q.z.abs() > 0.07 {
                2
            } else {
                3
            };
            sums[region].0 += c as f64;
            sums[region].1 += 1;
        }
        let means: Vec<f64> = sums.iter().map(|&(s, c)| s / c as f64).collect();
        let overall = sums.iter().map(|x| x.0).sum::<f64>() / sums.iter().map(|x| x.1).sum::<usize>() as f64;
        for (r, m) in means.iter().enumerate() {
            assert!((m / overall - 1.0).abs() < 0.1, "region {r}: mean count {m} vs overall {overall} ({means:?})");
        }
    }

    #[test]
    fn plane_patch_counts_and_bounds() {
        for n in [0, 1, 2, 7, 100, 1_001] {
            let s = plane_patch(n, 4);
            assert_eq!(s.len(), n);
            assert_unit(&s);
            for p in &s.points {
                assert!(p.x > 0.0 && p.x < 1.0 && p.y > 0.0 && p.y < 1.0 && p.z == 0.0);
            }
            assert!(s.normals.iter().all(|v| *v == Vector3::Z));
        }
        // Even coverage: every cell of a 4x4 partition holds points.
        let s = plane_patch(400, 5);
        let mut cells = [0usize; 16];
        for p in &s.points {
            cells[(p.x * 4.0) as usize * 4 + (p.y * 4.0) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| (15..=35).contains(&c)), "{cells:?}");
    }

    #[test]
    fn disc_height_field_on_surface_with_upward_normals() {
        let n = 3_000;
        let s = disc_height_field(n, 6);
        assert_eq!(s.len(), n);
        assert_unit(&s);
        for (p, nm) in s.points.iter().zip(&s.normals) {
            assert!(p.x * p.x + p.y * p.y <= 1.0);
            assert!((p.z - height_field(p.x, p.y)).abs() < 1e-15);
            assert!(nm.z > 0.0);
            // The normal is orthogonal to both tangent vectors (1, 0, f_x) and (0, 1, f_y).
            let h = 1e-6;
            let fx = (height_field(p.x + h, p.y) - height_field(p.x - h, p.y)) / (2.0 * h);
            let fy = (height_field(p.x, p.y + h) - height_field(p.x, p.y - h)) / (2.0 * h);
            assert!(nm.dot(Vector3::new(1.0, 0.0, fx)).abs() < 1e-8);
            assert!(nm.dot(Vector3::new(0.0, 1.0, fy)).abs() < 1e-8);
        }
        // The rim is sampled: some points within one spacing of the unit circle in every octant.
        let spacing = (std::f64::consts::PI / n as f64).sqrt();
        for k in 0..8 {
            let lo = k as f64 * std::f64::consts::FRAC_PI_4 - std::f64::consts::PI;
            let hi = lo + std::f64::consts::FRAC_PI_4;
            assert!(s.points.iter().any(|p| {
                let a = p.y.atan2(p.x);
                a >= lo && a < hi && p.x.hypot(p.y) > 1.0 - spacing
            }));
        }
        // Even: minimum pairwise xy distance is not tiny (brute force on a subset).
        let mut min_d = f64::INFINITY;
        for i in 0..400 {
            for j in 0..n {
                if i != j {
                    min_d = min_d.min((s.points[i] - s.points[j]).truncate().length());
                }
            }
        }
        assert!(min_d > 0.2 * spacing, "min distance {min_d} vs spacing {spacing}");
    }

    #[test]
    fn disc_with_holes_removes_exactly_the_hole_points() {
        let n = 4_000;
        let holes = [([0.4, 0.0], 0.2), ([-0.3, -0.3], 0.15)];
        let full = disc_height_field(n, 7);
        let s = disc_with_holes(n, &holes, 7);
        assert_unit(&s);
        let inside = |p: &Point3| holes.iter().any(|&([cx, cy], r)| (p.x - cx).hypot(p.y - cy) < r);
        assert_eq!(s.len(), full.points.iter().filter(|p| !inside(p)).count());
        assert!(s.points.iter().all(|p| !inside(p)));
        // About n * (hole area / disc area) points removed.
        let removed = (n - s.len()) as f64;
        let expected = n as f64 * (0.2f64.powi(2) + 0.15f64.powi(2));
        assert!((removed - expected).abs() < 0.1 * expected, "removed {removed}, expected {expected}");
        assert_eq!(disc_with_holes(n, &[], 7), full);
    }

    #[test]
    fn noise_scale_translate_duplicates() {
        let s = sphere(10_000, 1.0, 8);
        let noisy = add_noise(&s, 0.01, 9);
        assert_eq!(noisy.normals, s.normals);
        let d: Vec<f64> = noisy.points.iter().zip(&s.points).flat_map(|(a, b)| (*a - *b).to_array()).collect();
        let var = d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64;
        assert!((var.sqrt() - 0.01).abs() < 3e-4, "sd {}", var.sqrt());

        let big = scaled(&s, 1e3);
        assert!(big.points.iter().all(|p| (p.length() - 1e3).abs() < 1e-9));
        assert_eq!(big.normals, s.normals);
        let off = Vector3::new(1.0, -2.0, 3.0);
        let moved = translated(&s, off);
        assert!(moved.points.iter().zip(&s.points).all(|(a, b)| *a == *b + off));

        let dup = with_duplicates_traced(&s, 0.1, 10);
        assert_eq!(dup.sample.len(), 11_000);
        assert_eq!(dup.sources.len(), 11_000);
        assert_eq!(&dup.sample.points[..10_000], &s.points[..]);
        for (i, &src) in dup.sources.iter().enumerate() {
            assert_eq!(dup.sample.points[i], s.points[src as usize]);
            assert_eq!(dup.sample.normals[i], s.normals[src as usize]);
        }
        let mut copied = dup.sources[10_000..].to_vec();
        copied.sort();
        copied.dedup();
        assert_eq!(copied.len(), 1_000, "duplicated sources are distinct");
        assert_eq!(with_duplicates(&s, 0.1, 10), dup.sample);
        assert_eq!(with_duplicates(&s, 5.0, 10).len(), 20_000);
    }

    #[test]
    fn uniform_cube_bounds_and_balance() {
        let pts = uniform_cube(10_000, 11);
        assert_eq!(pts.len(), 10_000);
        assert!(pts.iter().all(|p| p.min_element() >= 0.0 && p.max_element() < 1.0));
        let low = pts.iter().filter(|p| p.x < 0.5).count() as f64 / 1e4;
        assert!((low - 0.5).abs() < 0.015);
    }

    #[test]
    fn seeds_are_deterministic_and_distinct() {
        type Gen = fn(u64) -> Sample;
        let gens: [(&str, Gen); 7] = [
            ("sphere", |s| sphere(200, 1.0, s)),
            ("torus", |s| torus(200, 1.0, 0.3, s)),
            ("double_torus", |s| double_torus(200, s)),
            ("plane_patch", |s| plane_patch(200, s)),
            ("disc_height_field", |s| disc_height_field(200, s)),
            ("disc_with_holes", |s| disc_with_holes(200, &[([0.0, 0.0], 0.3)], s)),
            ("circle", |s| circle(200, 1.0, s)),
        ];
        for (name, g) in gens {
            assert_eq!(g(100), g(100), "{name}: same seed must give the same sample");
            assert_ne!(g(100).points, g(101).points, "{name}: different seeds must differ");
        }
        assert_eq!(uniform_cube(50, 1), uniform_cube(50, 1));
        assert_ne!(uniform_cube(50, 1), uniform_cube(50, 2));
    }
}
