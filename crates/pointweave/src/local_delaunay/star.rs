//! The Delaunay star of one point among its projected neighbours, without building the
//! triangulation.
//!
//! Only the triangles incident to the centre `O` are needed, and they follow from a convex hull:
//! inversion about `O` (`q ↦ q / |q|²`) maps the circles through `O` to lines, and the inside of
//! such a circle to the side of its line away from `O`. So a neighbour `b` is a Delaunay
//! neighbour of `O` exactly when its image `b'` is a vertex of `conv({O} ∪ {q'})`, two Delaunay
//! neighbours are consecutive in the fan exactly when their images are consecutive on that hull,
//! and `O` is on the hull of the projections (an open fan) exactly when some angular gap between
//! consecutive neighbours is at least π. The hull is found by Graham's scan in angular order
//! around `O`, from a vertex known to be on it: the nearest neighbour (its image is the farthest)
//! for a closed fan, the first neighbour after the gap for an open one.
//!
//! Every decision is an exact predicate on the projected coordinates (Shewchuk's adaptive
//! `orient2d` and `incircle`, the same predicates spade uses), never on rounded images: the turn
//! `orient(a', b', c')` has the sign of `incircle(a, b, c, O)` (multiply the rows of the 3 × 3
//! orientation determinant of the images by `|a|²`, `|b|²`, `|c|²`). So the result is the star of
//! the exact 2D Delaunay triangulation that spade computes, as the tests check, at a fraction of
//! the cost (no allocation, a sort of `k` angles and about `2k` predicates per point).
//! The closed scan starts at the neighbour of smallest projected `|q|²` in floating point; its
//! image is the farthest from `O` and so a hull vertex, unless two neighbours tie to within one
//! rounding of `|q|²` and a third lies within about `1e-8` radians of them, which sampled
//! surfaces do not produce (coincident projections are removed before).
//! Degenerate inputs resolve as follows: neighbours on one ray from `O` keep only the nearest (the
//! nearer one blocks the edge; on ties the first given); a neighbour projecting onto `O` is left
//! out; four cocircular points (a turn of exactly zero) keep the diagonal through `O`'s outer
//! neighbours, one of the valid Delaunay triangulations.

use std::cmp::Ordering;

use robust::{incircle, orient2d, Coord};

/// The shape of one point's fan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FanShape {
    /// `O` is strictly inside the hull of its projected neighbours.
    Closed,
    /// `O` is on the hull: the fan has a gap of at least π.
    Open,
    /// Every projection is on one line through `O`: no triangle.
    Collinear,
}

/// A projected neighbour: position relative to `O` and the caller's id.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Projected {
    /// Position in the tangent plane, `O` at the origin.
    pub q: [f64; 2],
    /// The neighbour's index.
    pub id: u32,
}

/// Scratch buffers reused from point to point.
#[derive(Default)]
pub(crate) struct StarScratch {
    sorted: Vec<Projected>,
    stack: Vec<Projected>,
}

const ORIGIN: Coord<f64> = Coord { x: 0.0, y: 0.0 };

fn coord(p: &Projected) -> Coord<f64> {
    Coord { x: p.q[0], y: p.q[1] }
}

/// `0` for the half-plane `y > 0` plus the ray `x > 0, y = 0`, `1` for the rest (angles in
/// `[0, π)` and `[π, 2π)`).
fn half(p: &Projected) -> u8 {
    u8::from(!(p.q[1] > 0.0 || (p.q[1] == 0.0 && p.q[0] > 0.0)))
}

fn norm2(p: &Projected) -> f64 {
    p.q[0] * p.q[0] + p.q[1] * p.q[1]
}

/// Whether `b'` is a strict left turn between `a'` and `c'` in the inverted plane (`b` stays on
/// the hull).
fn keeps(a: &Projected, b: &Projected, c: &Projected) -> bool {
    incircle(coord(a), coord(b), coord(c), ORIGIN) > 0.0
}

/// Appends the Delaunay neighbours of `O` among `neighbours` to `out`, counter-clockwise, and
/// returns the fan's shape. The ring starts right after the gap of an open fan, or at the
/// smallest id of a closed one, like [`super::DelaunayNeighbourhoods`] documents. `neighbours`
/// is in the caller's priority order (nearest first): it decides which of several coincident
/// projections is kept.
pub(crate) fn delaunay_star(neighbours: &[Projected], scratch: &mut StarScratch, out: &mut Vec<u32>) -> FanShape {
    let sorted = &mut scratch.sorted;
    sorted.clear();
    sorted.extend(neighbours.iter().filter(|p| p.q != [0.0, 0.0]).copied());
    // Angular order (exact), then nearest first on a ray; the sort is stable, so coincident
    // projections keep the caller's order.
    sorted.sort_by(|a, b| {
        half(a).cmp(&half(b)).then_with(|| {
            let o = orient2d(ORIGIN, coord(a), coord(b));
            if o > 0.0 {
                Ordering::Less
            } else if o < 0.0 {
                Ordering::Greater
            } else {
                norm2(a).total_cmp(&norm2(b))
            }
        })
    });
    sorted.dedup_by(|later, earlier| {
        half(later) == half(earlier) && orient2d(ORIGIN, coord(earlier), coord(later)) == 0.0
    });
    let m = sorted.len();
    if m == 0 {
        return FanShape::Collinear;
    }
    // The gap: a consecutive pair (a, b) whose counter-clockwise sector is at least π.
    let gap = (0..m).find(|&j| {
        let (a, b) = (&sorted[j], &sorted[(j + 1) % m]);
        m == 1 || orient2d(ORIGIN, coord(a), coord(b)) <= 0.0
    });
    if (0..m).all(|j| orient2d(ORIGIN, coord(&sorted[j]), coord(&sorted[(j + 1) % m])) == 0.0) {
        // One ray, or two opposite rays: every point on a line through O.
        out.extend(sorted.iter().map(|p| p.id));
        return FanShape::Collinear;
    }
    let stack = &mut scratch.stack;
    stack.clear();
    let (start, len, shape) = match gap {
        Some(g) => ((g + 1) % m, m, FanShape::Open),
        None => {
            let nearest = (0..m)
                .min_by(|&a, &b| norm2(&sorted[a]).total_cmp(&norm2(&sorted[b])).then(sorted[a].id.cmp(&sorted[b].id)));
            (nearest.unwrap_or(0), m + 1, FanShape::Closed)
        }
    };
    for r in 0..len {
        let c = sorted[(start + r) % m];
        while stack.len() >= 2 && !keeps(&stack[stack.len() - 2], &stack[stack.len() - 1], &c) {
            stack.pop();
        }
        stack.push(c);
    }
    if shape == FanShape::Closed {
        // The start was pushed again at the end to close the scan.
        stack.pop();
        let first = (0..stack.len()).min_by_key(|&j| stack[j].id).unwrap_or(0);
        out.extend((0..stack.len()).map(|j| stack[(first + j) % stack.len()].id));
    } else {
        out.extend(stack.iter().map(|p| p.id));
    }
    shape
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointweave_testkit::Rng;
    use spade::{DelaunayTriangulation, Point2, Triangulation};

    /// The reference: spade's full triangulation of `O` and the neighbours (inserted in order,
    /// coincident points skipped), read off as the ccw out-edges of `O`, rotated like
    /// [`delaunay_star`] documents.
    fn spade_star(neighbours: &[Projected]) -> (Vec<u32>, FanShape) {
        let mut tri: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
        let origin = tri.insert(Point2::new(0.0, 0.0)).unwrap();
        let mut owner = vec![u32::MAX];
        for p in neighbours {
            let h = tri.insert(Point2::new(p.q[0], p.q[1])).unwrap();
            if h.index() == owner.len() {
                owner.push(p.id);
            }
        }
        let ring: Vec<(u32, bool)> =
            tri.vertex(origin).out_edges().map(|e| (owner[e.to().index()], e.face().is_outer())).collect();
        let m = ring.len();
        if m == 0 || tri.num_inner_faces() == 0 {
            return (ring.iter().map(|&(j, _)| j).collect(), FanShape::Collinear);
        }
        let gap = ring.iter().position(|&(_, outer)| outer);
        let start = match gap {
            Some(g) => (g + 1) % m,
            None => (0..m).min_by_key(|&j| ring[j].0).unwrap_or(0),
        };
        let ids = (0..m).map(|j| ring[(start + j) % m].0).collect();
        (ids, if gap.is_some() { FanShape::Open } else { FanShape::Closed })
    }

    fn star(neighbours: &[Projected]) -> (Vec<u32>, FanShape) {
        let mut out = Vec::new();
        let shape = delaunay_star(neighbours, &mut StarScratch::default(), &mut out);
        (out, shape)
    }

    fn projected(q: &[[f64; 2]]) -> Vec<Projected> {
        q.iter().enumerate().map(|(id, &q)| Projected { q, id: id as u32 }).collect()
    }

    /// Random neighbourhoods in general position, closed and open (all points in a half-plane
    /// or a narrow wedge), 1 to 40 points: the same ring, in the same order, and the same shape
    /// as spade's full triangulation.
    #[test]
    fn equals_the_star_of_the_full_triangulation_on_random_neighbourhoods() {
        let mut rng = Rng::new(77);
        let mut shapes = [0usize; 3];
        for case in 0..20_000 {
            let m = 1 + (rng.uniform() * 40.0) as usize;
            let wedge = match case % 4 {
                0 => std::f64::consts::TAU,
                1 => std::f64::consts::PI,
                2 => 0.6,
                _ => 5.0,
            };
            let rot = rng.uniform() * std::f64::consts::TAU;
            let q: Vec<[f64; 2]> = (0..m)
                .map(|_| {
                    let a = rot + rng.uniform() * wedge;
                    let r = 0.05 + rng.uniform();
                    [r * a.cos(), r * a.sin()]
                })
                .collect();
            let p = projected(&q);
            let (want, want_shape) = spade_star(&p);
            let (got, got_shape) = star(&p);
            assert_eq!((&got, got_shape), (&want, want_shape), "case {case}: {q:?}");
            shapes[got_shape as usize] += 1;
        }
        println!("closed, open, collinear: {shapes:?}");
        assert!(shapes[0] > 1000 && shapes[1] > 1000 && shapes[2] > 100, "{shapes:?}");
    }

    /// Whether every fan triangle `(O, a, b)` of a star has no neighbour strictly inside its
    /// circumcircle (the Delaunay property, with exact predicates).
    fn is_delaunay_star(neighbours: &[Projected], ring: &[u32], shape: FanShape) -> bool {
        let at = |id: u32| neighbours.iter().find(|p| p.id == id).map(coord).unwrap();
        let m = ring.len();
        let count = match shape {
            FanShape::Closed => m,
            FanShape::Open => m - 1,
            FanShape::Collinear => 0,
        };
        (0..count).all(|j| {
            let (a, b) = (at(ring[j]), at(ring[(j + 1) % m]));
            orient2d(ORIGIN, a, b) > 0.0 && neighbours.iter().all(|p| incircle(ORIGIN, a, b, coord(p)) <= 0.0)
        })
    }

    /// Degenerate neighbourhoods: points of a grid (many cocircular quadruples, rays with several
    /// points, the centre on grid lines), coincident projections, points at `O`, collinear sets.
    /// The star has spade's shape, is a valid Delaunay star (each fan triangle ccw with an empty
    /// circumcircle), and names no neighbour twice. Its ring may differ from spade's where
    /// cocircular points leave a choice.
    #[test]
    fn degenerate_neighbourhoods_give_valid_delaunay_stars() {
        let mut rng = Rng::new(78);
        for case in 0..5_000 {
            let m = 1 + (rng.uniform() * 30.0) as usize;
            let span = 1 + (rng.uniform() * 4.0) as i32;
            let q: Vec<[f64; 2]> = (0..m)
                .map(|_| {
                    let x = (rng.uniform() * f64::from(2 * span + 1)) as i32 - span;
                    let y = if case % 5 == 0 { 0 } else { (rng.uniform() * f64::from(2 * span + 1)) as i32 - span };
                    [f64::from(x), f64::from(y)]
                })
                .collect();
            let p = projected(&q);
            let (want, want_shape) = spade_star(&p);
            let (got, got_shape) = star(&p);
            assert_eq!(got_shape, want_shape, "case {case}: {q:?}: {got:?} vs {want:?}");
            assert!(is_delaunay_star(&p, &got, got_shape), "case {case}: {q:?}: {got:?}");
            let mut sorted_got = got.clone();
            sorted_got.sort_unstable();
            sorted_got.dedup();
            assert_eq!(sorted_got.len(), got.len(), "case {case}: repeated neighbour {got:?}");
        }
        // Exact cases.
        assert_eq!(star(&projected(&[])), (vec![], FanShape::Collinear));
        assert_eq!(star(&projected(&[[0.0, 0.0]])), (vec![], FanShape::Collinear));
        assert_eq!(star(&projected(&[[1.0, 0.0], [2.0, 0.0], [-1.0, 0.0]])), (vec![0, 2], FanShape::Collinear));
        // Coincident projections: the first given is kept.
        let (ring, shape) = star(&projected(&[[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [-1.0, -1.0]]));
        assert_eq!((ring, shape), (vec![0, 1, 3], FanShape::Closed));
    }
}
