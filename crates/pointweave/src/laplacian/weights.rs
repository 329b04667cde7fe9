//! The weights of one stencil: a centre point and its neighbours (ALGORITHMS.md §3.1).
//!
//! A stencil is a centre `p` and neighbours `p_0 … p_{m−1}`. The weights that need an order
//! (cotangent, mean value, shape-preserving) take the neighbours as a ring in cyclic order around
//! the centre, *closed* (`p_{m−1}` and `p_0` are consecutive: an interior mesh vertex, a closed
//! Delaunay fan) or *open* (a boundary vertex, an open fan: the sector from `p_{m−1}` back to `p_0`
//! is missing). The weights are the raw `w^type` of the thesis; normalizing them to a convex
//! combination (dividing by their sum) is the matrix assembly's job.
//!
//! | kind | weight of neighbour `j` | sign | linear reproduction on a planar star |
//! |---|---|---|---|
//! | uniform (Tutte) | `1` | > 0 | no |
//! | reciprocal (Fujiwara) | `1 / |p_j − p|` | > 0 | no |
//! | cotangent | `½ (cot β_j + cot γ_j)`, the angles opposite edge `p p_j` in its two triangles | any: negative next to obtuse angles | yes |
//! | mean value (Floater 2003) | `(tan(α_{j−1}/2) + tan(α_j/2)) / |p_j − p|`, `α_j` the angle at `p` between `p_j` and `p_{j+1}` | > 0 | yes (star-shaped) |
//! | shape-preserving (Floater 1997) | sum of barycentric coordinates of `p` in the triangles of a local polar map | > 0 | yes (star-shaped, closed) |
//!
//! On an open ring the cotangent and mean value weights use the triangles that exist (the missing
//! sector contributes nothing); they are then not linearly reproducing. Shape-preserving weights
//! are defined for closed rings only. The computations use stable forms: `tan(α/2) = |a × b| /
//! (|a||b| + a · b)` and `cot θ = (a · b) / |a × b|`.

use std::f64::consts::TAU;

use crate::types::Point3;

/// Which weights to put on a stencil (ALGORITHMS.md §3.1; table in the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WeightKind {
    /// Tutte's uniform weights: every neighbour 1.
    Uniform,
    /// Fujiwara's reciprocal distances, `1 / |p_j − p|`.
    Reciprocal,
    /// Discrete harmonic (cotangent) weights; may be negative.
    Cotangent,
    /// Floater's mean value weights.
    MeanValue,
    /// Floater's shape-preserving weights (closed rings only).
    ShapePreserving,
}

impl WeightKind {
    /// Every kind, in the order of the module docs' table.
    pub const ALL: [WeightKind; 5] = [
        WeightKind::Uniform,
        WeightKind::Reciprocal,
        WeightKind::Cotangent,
        WeightKind::MeanValue,
        WeightKind::ShapePreserving,
    ];

    /// Whether the weights need the neighbours in cyclic order (a ring), not just as a set.
    pub fn needs_order(self) -> bool {
        matches!(self, WeightKind::Cotangent | WeightKind::MeanValue | WeightKind::ShapePreserving)
    }

    /// Whether the weights are positive on every valid stencil, so that their normalization is a
    /// convex combination (all kinds but cotangent).
    pub fn always_positive(self) -> bool {
        self != WeightKind::Cotangent
    }

    /// The kebab-case name used by the CLI and in reports.
    pub fn name(self) -> &'static str {
        match self {
            WeightKind::Uniform => "uniform",
            WeightKind::Reciprocal => "reciprocal",
            WeightKind::Cotangent => "cotangent",
            WeightKind::MeanValue => "mean-value",
            WeightKind::ShapePreserving => "shape-preserving",
        }
    }
}

/// Why the weights of one stencil could not be computed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum StencilError {
    /// No neighbours at all.
    #[error("the stencil has no neighbours")]
    Empty,
    /// Neighbour `neighbour` (position in the stencil) coincides with the centre.
    #[error("neighbour {neighbour} of the stencil coincides with its centre")]
    CoincidentNeighbour {
        /// Position of the neighbour in the stencil.
        neighbour: usize,
    },
    /// A triangle of the ring (centre, `neighbour`, next) has zero area, so an angle-based weight
    /// is undefined.
    #[error("the triangle of the centre with neighbours {neighbour} and {next} is degenerate")]
    DegenerateTriangle {
        /// Position of the first neighbour of the triangle.
        neighbour: usize,
        /// Position of the second.
        next: usize,
    },
    /// Shape-preserving weights need a closed ring of at least three neighbours.
    #[error(
        "shape-preserving weights need a closed ring of at least 3 neighbours (got {neighbours}, closed: {closed})"
    )]
    NeedsClosedRing {
        /// Number of neighbours.
        neighbours: usize,
        /// Whether the ring was closed.
        closed: bool,
    },
    /// An ordered weight on an open ring of a single neighbour (no triangle).
    #[error("{kind:?} weights need at least one triangle, but the open ring has one neighbour")]
    NoTriangle {
        /// The requested kind.
        kind: WeightKind,
    },
}

/// Appends to `out` the weight of each neighbour of the stencil (`centre`, `ring`), in ring order.
/// `closed` says whether the ring closes (see the module docs); it is ignored by the kinds that
/// need no order.
///
/// # Errors
/// [`StencilError`] naming the neighbour or triangle that makes the weights undefined. On error
/// `out` is left as it was.
pub fn stencil_weights(
    kind: WeightKind,
    centre: Point3,
    ring: &[Point3],
    closed: bool,
    out: &mut Vec<f64>,
) -> Result<(), StencilError> {
    let m = ring.len();
    if m == 0 {
        return Err(StencilError::Empty);
    }
    if let Some(neighbour) = ring.iter().position(|&p| p == centre) {
        return Err(StencilError::CoincidentNeighbour { neighbour });
    }
    let start = out.len();
    let result = match kind {
        WeightKind::Uniform => {
            out.extend(std::iter::repeat_n(1.0, m));
            Ok(())
        }
        WeightKind::Reciprocal => {
            out.extend(ring.iter().map(|&p| 1.0 / (p - centre).length()));
            Ok(())
        }
        WeightKind::Cotangent | WeightKind::MeanValue => angle_weights(kind, centre, ring, closed, out),
        WeightKind::ShapePreserving => shape_preserving(centre, ring, closed, out),
    };
    if result.is_err() {
        out.truncate(start);
    }
    result
}

/// The triangles of the ring: `(j, j + 1)` for consecutive neighbours, wrapping when closed.
fn sectors(m: usize, closed: bool) -> impl Iterator<Item = (usize, usize)> {
    let count = if closed { m } else { m - 1 };
    (0..count).map(move |j| (j, (j + 1) % m))
}

/// The edge vectors from the centre to neighbours `a` and `b` and the length of their cross
/// product (twice the triangle's area), or the error naming a degenerate triangle.
fn sector(centre: Point3, ring: &[Point3], a: usize, b: usize) -> Result<(Point3, Point3, f64), StencilError> {
    let (da, db) = (ring[a] - centre, ring[b] - centre);
    let cross = da.cross(db).length();
    if cross == 0.0 || !cross.is_finite() {
        return Err(StencilError::DegenerateTriangle { neighbour: a, next: b });
    }
    Ok((da, db, cross))
}

/// Cotangent and mean value weights: each triangle (centre, `p_a`, `p_b`) adds its share to the
/// weights of `a` and `b`.
fn angle_weights(
    kind: WeightKind,
    centre: Point3,
    ring: &[Point3],
    closed: bool,
    out: &mut Vec<f64>,
) -> Result<(), StencilError> {
    let m = ring.len();
    // A closed ring of two neighbours has two triangles on the same pair: keep only one.
    let closed = closed && m > 2;
    if m == 1 {
        return Err(StencilError::NoTriangle { kind });
    }
    let base = out.len();
    out.extend(std::iter::repeat_n(0.0, m));
    let w = &mut out[base..];
    for (a, b) in sectors(m, closed) {
        let (da, db, cross) = sector(centre, ring, a, b)?;
        match kind {
            WeightKind::MeanValue => {
                let (la, lb) = (da.length(), db.length());
                let half_tan = cross / (la * lb + da.dot(db));
                w[a] += half_tan / la;
                w[b] += half_tan / lb;
            }
            _ => {
                // Edge (centre, a) is opposite the angle at b; edge (centre, b) the angle at a.
                let cot = |apex: Point3, x: Point3, y: Point3| {
                    let (u, v) = (x - apex, y - apex);
                    u.dot(v) / u.cross(v).length()
                };
                w[a] += 0.5 * cot(ring[b], centre, ring[a]);
                w[b] += 0.5 * cot(ring[a], centre, ring[b]);
            }
        }
    }
    Ok(())
}

/// Floater's shape-preserving weights (GoTools `PrPrmShpPres`, ALGORITHMS.md §3.1): a local polar
/// map keeping the distances and scaling the angles to sum to 2π, then for each neighbour `j` the
/// barycentric coordinates of the centre in the triangle of `j` and the opposite ring segment
/// crossed by the line from `j` through the centre.
fn shape_preserving(centre: Point3, ring: &[Point3], closed: bool, out: &mut Vec<f64>) -> Result<(), StencilError> {
    let m = ring.len();
    if !closed || m < 3 {
        return Err(StencilError::NeedsClosedRing { neighbours: m, closed });
    }
    let mut angles = Vec::with_capacity(m);
    for (a, b) in sectors(m, true) {
        let (da, db, cross) = sector(centre, ring, a, b)?;
        angles.push(cross.atan2(da.dot(db)));
    }
    let scale = TAU / angles.iter().sum::<f64>();
    let mut u = Vec::with_capacity(m);
    let mut a = 0.0f64;
    for (j, p) in ring.iter().enumerate() {
        let r = (*p - centre).length();
        u.push([r * a.cos(), r * a.sin()]);
        a += angles[j] * scale;
    }
    let cross2 = |p: [f64; 2], q: [f64; 2]| p[0] * q[1] - p[1] * q[0];
    let base = out.len();
    out.extend(std::iter::repeat_n(0.0, m));
    let w = &mut out[base..];
    for j in 0..m {
        // The ring segment (l, l + 1) crossed by the ray from u_j through the origin: going
        // counter-clockwise from j, the first segment from the left of the line (u_j, origin)
        // to its right (the first crossing is at the angle of u_j plus π, beyond the origin).
        let uj = u[j];
        let found = (1..m - 1).map(|s| ((j + s) % m, (j + s + 1) % m)).find(|&(l, r)| {
            let (cl, cr) = (cross2(uj, u[l]), cross2(uj, u[r]));
            cl >= 0.0 && cr <= 0.0 && cl != cr
        });
        let Some((l, r)) = found else {
            return Err(StencilError::DegenerateTriangle { neighbour: j, next: (j + 1) % m });
        };
        // Barycentric coordinates of the origin in (u_j, u_l, u_r).
        let area = cross2([u[l][0] - uj[0], u[l][1] - uj[1]], [u[r][0] - uj[0], u[r][1] - uj[1]]);
        if area == 0.0 {
            return Err(StencilError::DegenerateTriangle { neighbour: l, next: r });
        }
        let bj = cross2(u[l], u[r]) / area;
        let bl = cross2(u[r], uj) / area;
        let br = cross2(uj, u[l]) / area;
        w[j] += bj;
        w[l] += bl;
        w[r] += br;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::Vector3;
    use pointweave_testkit::Rng;

    /// A random rigid placement: an orthonormal frame and an offset.
    fn frame(rng: &mut Rng) -> (Vector3, Vector3, Vector3, Point3) {
        let n = Vector3::new(rng.normal(), rng.normal(), rng.normal()).normalize();
        let t1 = n.any_orthonormal_vector();
        let t2 = n.cross(t1);
        (t1, t2, n, Point3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), rng.range(-5.0, 5.0)))
    }

    /// A random star-shaped planar ring of `m` neighbours around the centre (every angular gap
    /// below `max_gap`), placed in 3D at `scale`, with heights `z` off the plane (0: planar).
    fn random_star(rng: &mut Rng, m: usize, scale: f64, z: f64, max_gap: f64) -> (Point3, Vec<Point3>) {
        let angles = loop {
            let mut a: Vec<f64> = (0..m).map(|_| rng.uniform() * TAU).collect();
            a.sort_by(f64::total_cmp);
            let gaps = (0..m).map(|j| if j + 1 < m { a[j + 1] - a[j] } else { a[0] + TAU - a[j] });
            if gaps.fold(0.0f64, f64::max) < max_gap && a.windows(2).all(|w| w[1] - w[0] > 1e-3) {
                break a;
            }
        };
        let (t1, t2, n, o) = frame(rng);
        let ring = angles
            .iter()
            .map(|&a| {
                let r = scale * rng.range(0.3, 1.0);
                o + t1 * (r * a.cos()) + t2 * (r * a.sin()) + n * (scale * z * rng.range(-1.0, 1.0))
            })
            .collect();
        (o, ring)
    }

    fn weights(kind: WeightKind, c: Point3, ring: &[Point3], closed: bool) -> Vec<f64> {
        let mut w = Vec::new();
        stencil_weights(kind, c, ring, closed, &mut w).unwrap();
        w
    }

    /// `|Σ w_j (p_j − p)| / (Σ w_j · max |p_j − p|)`: zero for linearly reproducing weights.
    fn reproduction_error(c: Point3, ring: &[Point3], w: &[f64]) -> f64 {
        let sum: f64 = w.iter().sum();
        let reach = ring.iter().map(|p| p.distance(c)).fold(0.0, f64::max);
        let v = ring.iter().zip(w).fold(Vector3::ZERO, |acc, (p, &wj)| acc + (*p - c) * wj);
        v.length() / (sum.abs() * reach)
    }

    /// ALGORITHMS.md §3.4 / §3.7 oracle 3: on planar star-shaped rings at three scales, mean
    /// value, shape-preserving and cotangent weights reproduce the centre exactly; uniform and
    /// reciprocal weights do not.
    #[test]
    fn mean_value_shape_preserving_and_cotangent_reproduce_planar_stars() {
        let mut rng = Rng::new(31);
        let mut worst = [0.0f64; 5];
        for case in 0..3000 {
            let m = 3 + rng.below(10);
            let scale = [1e-3, 1.0, 1e3][case % 3];
            let (c, ring) = random_star(&mut rng, m, scale, 0.0, 0.9 * std::f64::consts::PI);
            for (k, kind) in WeightKind::ALL.into_iter().enumerate() {
                let e = reproduction_error(c, &ring, &weights(kind, c, &ring, true));
                worst[k] = worst[k].max(e);
                if kind.always_positive() {
                    assert!(weights(kind, c, &ring, true).iter().all(|&w| w > 0.0), "{kind:?} case {case}");
                }
            }
        }
        println!("worst relative reproduction error (uniform, reciprocal, cot, mv, sp): {worst:?}");
        for k in [2, 3, 4] {
            assert!(worst[k] < 1e-10, "{:?}: {}", WeightKind::ALL[k], worst[k]);
        }
        assert!(worst[0] > 0.1 && worst[1] > 0.1, "{worst:?}");
    }

    /// Positive kinds stay positive on non-planar rings (a cone or saddle), open rings included
    /// for the kinds defined there; normalized weights do not change under rigid motion and
    /// scaling.
    #[test]
    fn positive_kinds_are_positive_and_normalized_weights_are_invariant() {
        let mut rng = Rng::new(32);
        for case in 0..2000 {
            let m = 3 + rng.below(9);
            let (c, ring) = random_star(&mut rng, m, 1.0, 0.3, 0.9 * std::f64::consts::PI);
            let closed = case % 4 != 0;
            for kind in WeightKind::ALL {
                if kind == WeightKind::ShapePreserving && !closed {
                    continue;
                }
                let w = weights(kind, c, &ring, closed);
                if kind.always_positive() {
                    assert!(w.iter().all(|&x| x > 0.0), "{kind:?} case {case}: {w:?}");
                }
                // Move and scale everything: the normalized weights stay.
                let (t1, t2, n, o) = frame(&mut rng);
                let s = 7.5;
                let map = |p: Point3| o + (t1 * (p - c).x + t2 * (p - c).y + n * (p - c).z) * s;
                let moved: Vec<Point3> = ring.iter().map(|&p| map(p)).collect();
                let w2 = weights(kind, map(c), &moved, closed);
                let (s1, s2): (f64, f64) = (w.iter().sum(), w2.iter().sum());
                for (a, b) in w.iter().zip(&w2) {
                    assert!((a / s1 - b / s2).abs() < 1e-9, "{kind:?} case {case}: {w:?} vs {w2:?}");
                }
            }
        }
    }

    #[test]
    fn cotangent_weights_turn_negative_next_to_obtuse_angles_and_match_the_formula() {
        // Both triangles on the edge from the centre to (1, 0) have an obtuse angle opposite it,
        // at (0.5, ±0.1).
        let c = Point3::ZERO;
        let ring = [
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.5, 0.1, 0.0),
            Point3::new(-1.0, 0.0, 0.0),
            Point3::new(0.5, -0.1, 0.0),
        ];
        let w = weights(WeightKind::Cotangent, c, &ring, true);
        // Edge to (1,0): opposite angles at (0,0.2) and at (0,−1).
        let cot = |apex: Point3, x: Point3, y: Point3| (x - apex).dot(y - apex) / (x - apex).cross(y - apex).length();
        let expected = 0.5 * (cot(ring[1], c, ring[0]) + cot(ring[3], c, ring[0]));
        assert!((w[0] - expected).abs() < 1e-15);
        assert!(w[0] < 0.0, "{w:?}");
        assert!(reproduction_error(c, &ring, &w) < 1e-12);
    }

    #[test]
    fn undefined_stencils_are_named() {
        let c = Point3::ZERO;
        let p = |x: f64, y: f64| Point3::new(x, y, 0.0);
        let mut w = vec![9.0];
        assert_eq!(stencil_weights(WeightKind::Uniform, c, &[], true, &mut w), Err(StencilError::Empty));
        assert_eq!(
            stencil_weights(WeightKind::Reciprocal, c, &[p(1.0, 0.0), c], false, &mut w),
            Err(StencilError::CoincidentNeighbour { neighbour: 1 })
        );
        assert_eq!(
            stencil_weights(WeightKind::MeanValue, c, &[p(1.0, 0.0), p(2.0, 0.0), p(0.0, 1.0)], false, &mut w),
            Err(StencilError::DegenerateTriangle { neighbour: 0, next: 1 })
        );
        assert_eq!(
            stencil_weights(WeightKind::ShapePreserving, c, &[p(1.0, 0.0), p(0.0, 1.0), p(-1.0, 0.0)], false, &mut w),
            Err(StencilError::NeedsClosedRing { neighbours: 3, closed: false })
        );
        assert_eq!(
            stencil_weights(WeightKind::Cotangent, c, &[p(1.0, 0.0)], false, &mut w),
            Err(StencilError::NoTriangle { kind: WeightKind::Cotangent })
        );
        assert_eq!(w, vec![9.0], "errors leave the output alone");
        // Kinds without order accept a single neighbour.
        stencil_weights(WeightKind::Reciprocal, c, &[p(0.0, 2.0)], false, &mut w).unwrap();
        assert_eq!(w, vec![9.0, 0.5]);
    }
}
