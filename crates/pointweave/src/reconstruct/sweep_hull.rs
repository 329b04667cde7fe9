//! The 2D Delaunay triangulation of distinct points by the sweep-hull algorithm, as half-edges.
//!
//! This is the fast path of [`super::planar`]: on the parameter points of a million-point cloud
//! it takes about a third of the time of spade's bulk loader, and its flat half-edge arrays make
//! the walks that follow (constraint edges present, flood fill from the hull) array scans instead
//! of handle lookups.
//!
//! The algorithm is Sinclair's sweep-hull in the form of Mapbox's Delaunator (ISC licence):
//! the points are inserted in order of their distance from the circumcentre of a small seed
//! triangle near the middle, so every new point lies outside the current convex hull; it is
//! joined to the hull edges it sees (found through an angular hash of the hull), and every new
//! triangle is made Delaunay by edge flips. Two departures from Delaunator, both for exactness:
//!
//! * **Exact predicates**: visibility uses `robust::orient2d` (as Delaunator does) and the flip
//!   test uses `robust::incircle` (Delaunator's is plain floating point). With both exact, every
//!   flipped quadrilateral is strictly convex, so no triangle folds, and the flips end in a
//!   Delaunay triangulation. Cocircular points are never flipped (an edge is flipped only when the
//!   fourth point is strictly inside), so ties are resolved by the insertion order, which depends
//!   only on the input: the same input always gives the same triangles.
//! * **No point is skipped**: Delaunator drops points within 2 ε of the previous one. Here the
//!   caller removes exact duplicates first; every other point is strictly outside the hull of the
//!   points nearer the centre (they all lie in the closed disc of its radius, and a point on that
//!   circle is outside every chord), so it sees a hull edge and is inserted. A point that sees
//!   none (only an exact duplicate can) is reported, never silently dropped.
//!
//! Triangles are clockwise in the usual y-up orientation, as in Delaunator; [`super::planar`]
//! turns them counter-clockwise.

use robust::{incircle, orient2d, Coord};

/// No twin: the half-edge lies on the convex hull.
pub(crate) const EMPTY: u32 = u32::MAX;

/// A triangulation as flat half-edge arrays: half-edge `e` starts at vertex `triangles[e]`, runs
/// to `triangles[next(e)]`, belongs to triangle `e / 3`, and `halfedges[e]` is its twin in the
/// neighbouring triangle (or [`EMPTY`] on the convex hull).
#[derive(Clone, Debug, Default)]
pub(crate) struct HalfEdges {
    /// Vertex indices, three per triangle (clockwise).
    pub(crate) triangles: Vec<u32>,
    /// Twin of every half-edge.
    pub(crate) halfedges: Vec<u32>,
}

impl HalfEdges {
    /// Whether the edge of half-edge `a` fails the Delaunay test: the vertex opposite it across
    /// the edge is strictly inside the circle of `a`'s triangle (false on the hull).
    pub(crate) fn is_illegal(&self, points: &[[f64; 2]], a: u32) -> bool {
        let b = self.halfedges[a as usize];
        b != EMPTY && {
            let [p0, pr, pl, p1] = [prev(a), a, next(a), prev(b)].map(|e| points[self.triangles[e as usize] as usize]);
            // Clockwise triangle (p0, pr, pl): p1 strictly inside its circle is negative.
            incircle(coord(p0), coord(pr), coord(pl), coord(p1)) < 0.0
        }
    }

    /// Flips the edge of half-edge `a` (which must have a twin `b`): the two triangles
    /// `(pr, pl, p0)` and `(pl, pr, p1)` become `(p1, pl, p0)` and `(p0, pr, p1)`, and the new
    /// diagonal `p0 p1` is the pair `prev(a)`, `prev(b)`. Returns the old twin of `prev(b)`.
    pub(crate) fn flip(&mut self, a: u32) -> u32 {
        let (tri, he) = (&mut self.triangles, &mut self.halfedges);
        let b = he[a as usize];
        let (ar, bl) = (prev(a), prev(b));
        let (p0, p1) = (tri[ar as usize], tri[bl as usize]);
        tri[a as usize] = p1;
        tri[b as usize] = p0;
        let (hbl, har) = (he[bl as usize], he[ar as usize]);
        he[a as usize] = hbl;
        he[b as usize] = har;
        he[ar as usize] = bl;
        he[bl as usize] = ar;
        if hbl != EMPTY {
            he[hbl as usize] = a;
        }
        if har != EMPTY {
            he[har as usize] = b;
        }
        hbl
    }
}

/// The half-edge after `e` in its triangle.
#[inline]
pub(crate) fn next(e: u32) -> u32 {
    if e % 3 == 2 {
        e - 2
    } else {
        e + 1
    }
}

/// The half-edge before `e` in its triangle.
#[inline]
pub(crate) fn prev(e: u32) -> u32 {
    if e.is_multiple_of(3) {
        e + 2
    } else {
        e - 1
    }
}

/// Why no triangulation was built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SweepError {
    /// Fewer than three points, or all collinear.
    NoTriangle,
    /// This point saw no edge of the hull: it duplicates an earlier point.
    NotInserted(u32),
}

#[inline]
fn coord(p: [f64; 2]) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

/// Positive when `a, b, c` run counter-clockwise (y up), exactly.
#[inline]
pub(crate) fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    orient2d(coord(a), coord(b), coord(c))
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dy * dy
}

/// Offset from `a` to the circumcentre of `a, b, c` (infinite for collinear points).
fn circumdelta(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (ex, ey) = (c[0] - a[0], c[1] - a[1]);
    let (bl, cl) = (dx * dx + dy * dy, ex * ex + ey * ey);
    let d = 0.5 / (dx * ey - dy * ex);
    ((ey * bl - dy * cl) * d, (dx * cl - ex * bl) * d)
}

/// The point nearest `p` other than points at `p` itself (smallest index on ties).
fn nearest(points: &[[f64; 2]], p: [f64; 2]) -> Option<usize> {
    let mut best: Option<(f64, usize)> = None;
    for (i, &q) in points.iter().enumerate() {
        let d = dist2(p, q);
        if d > 0.0 && best.is_none_or(|(b, _)| d < b) {
            best = Some((d, i));
        }
    }
    best.map(|(_, i)| i)
}

/// The seed: the point nearest the bounding-box centre, its nearest neighbour, and the point
/// making the smallest circumcircle with them, in clockwise order.
fn seed(points: &[[f64; 2]]) -> Option<[usize; 3]> {
    let (lo, hi) = points.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    });
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
    let i0 = nearest(points, centre)?;
    let i1 = nearest(points, points[i0])?;
    let (p0, p1) = (points[i0], points[i1]);
    let mut best: Option<(f64, usize)> = None;
    for (i, &p) in points.iter().enumerate() {
        if i == i0 || i == i1 || orient(p0, p1, p) == 0.0 {
            continue;
        }
        let (x, y) = circumdelta(p0, p1, p);
        let r = x * x + y * y;
        if r.is_finite() && best.is_none_or(|(b, _)| r < b) {
            best = Some((r, i));
        }
    }
    let (_, i2) = best?;
    Some(if orient(p0, p1, points[i2]) > 0.0 { [i0, i2, i1] } else { [i0, i1, i2] })
}

/// The advancing convex hull: a doubly linked list of hull vertices (`next[v] == EMPTY` once
/// `v` is no longer on it), the hull half-edge leaving each, and an angular hash about `centre`.
struct Hull {
    prev: Vec<u32>,
    next: Vec<u32>,
    tri: Vec<u32>,
    hash: Vec<u32>,
    start: u32,
    centre: [f64; 2],
}

impl Hull {
    fn key(&self, p: [f64; 2]) -> usize {
        let (dx, dy) = (p[0] - self.centre[0], p[1] - self.centre[1]);
        let q = dx / (dx.abs() + dy.abs());
        let a = (if dy > 0.0 { 3.0 - q } else { 1.0 + q }) / 4.0;
        let len = self.hash.len();
        // NaN (a point at the centre) and 1.0 both land in range.
        ((len as f64 * a).floor() as usize).min(len - 1)
    }

    fn hash_edge(&mut self, p: [f64; 2], v: u32) {
        let k = self.key(p);
        self.hash[k] = v;
    }

    /// The first hull edge (by its start vertex) that `p` sees strictly, walking forward from
    /// the hashed start, and whether the walk may also go backward from it.
    fn visible_edge(&self, p: [f64; 2], points: &[[f64; 2]]) -> Option<(u32, bool)> {
        let key = self.key(p);
        let len = self.hash.len();
        let mut start = self.start;
        for j in 0..len {
            let s = self.hash[(key + j) % len];
            if s != EMPTY && self.next[s as usize] != EMPTY {
                start = s;
                break;
            }
        }
        let start = self.prev[start as usize];
        let mut e = start;
        while orient(p, points[e as usize], points[self.next[e as usize] as usize]) <= 0.0 {
            e = self.next[e as usize];
            if e == start {
                return None;
            }
        }
        Some((e, e == start))
    }
}

struct Builder<'a> {
    points: &'a [[f64; 2]],
    t: HalfEdges,
    stack: Vec<u32>,
}

impl Builder<'_> {
    fn add(&mut self, v: [u32; 3], twins: [u32; 3]) -> u32 {
        let t = self.t.triangles.len() as u32;
        self.t.triangles.extend_from_slice(&v);
        self.t.halfedges.extend_from_slice(&twins);
        for (k, &tw) in twins.iter().enumerate() {
            if tw != EMPTY {
                self.t.halfedges[tw as usize] = t + k as u32;
            }
        }
        t
    }

    /// Flips `a` and the edges the flips expose until all are locally Delaunay; returns the
    /// half-edge that now plays the role of `prev(a)` (the new hull-side edge).
    fn legalize(&mut self, mut a: u32, hull: &mut Hull) -> u32 {
        loop {
            let ar = prev(a);
            if !self.t.is_illegal(self.points, a) {
                match self.stack.pop() {
                    Some(e) => {
                        a = e;
                        continue;
                    }
                    None => return ar,
                }
            }
            let b = self.t.halfedges[a as usize];
            let bl = prev(b);
            if self.t.flip(a) == EMPTY {
                // The flipped edge was on the hull's other side: repoint the hull's record.
                let mut e = hull.start;
                loop {
                    if hull.tri[e as usize] == bl {
                        hull.tri[e as usize] = a;
                        break;
                    }
                    e = hull.prev[e as usize];
                    if e == hull.start {
                        break;
                    }
                }
            }
            self.stack.push(next(b));
        }
    }
}

/// The Delaunay triangulation of `points`, which must be distinct and finite (module docs).
pub(crate) fn triangulate(points: &[[f64; 2]]) -> Result<HalfEdges, SweepError> {
    let n = points.len();
    if n < 3 || n >= EMPTY as usize / 6 {
        return Err(SweepError::NoTriangle);
    }
    let [i0, i1, i2] = seed(points).ok_or(SweepError::NoTriangle)?;
    let (dx, dy) = circumdelta(points[i0], points[i1], points[i2]);
    let centre = [points[i0][0] + dx, points[i0][1] + dy];
    let mut order: Vec<(f64, u32)> = points.iter().enumerate().map(|(i, &p)| (dist2(centre, p), i as u32)).collect();
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // The sweep runs on the points renumbered in insertion order: consecutive insertions touch
    // nearby entries of the point and hull arrays (a third faster at 1M points than indexing
    // the input order), and the triangles are numbered back at the end.
    let mut rank = vec![0u32; n];
    for (r, &(_, i)) in order.iter().enumerate() {
        rank[i as usize] = r as u32;
    }
    let sorted: Vec<[f64; 2]> = order.iter().map(|&(_, i)| points[i as usize]).collect();
    let seeds = [i0, i1, i2].map(|i| rank[i]);
    let mut t = sweep(&sorted, seeds, centre).map_err(|e| match e {
        SweepError::NotInserted(r) => SweepError::NotInserted(order[r as usize].1),
        e => e,
    })?;
    for v in &mut t.triangles {
        *v = order[*v as usize].1;
    }
    Ok(t)
}

/// The sweep over `points` in insertion order, from the seed triangle `seeds` (clockwise) whose
/// circumcentre is `centre`.
fn sweep(points: &[[f64; 2]], [v0, v1, v2]: [u32; 3], centre: [f64; 2]) -> Result<HalfEdges, SweepError> {
    let n = points.len();
    let (i0, i1, i2) = (v0 as usize, v1 as usize, v2 as usize);

    let hash_len = ((n as f64).sqrt().ceil() as usize).max(1);
    let mut hull = Hull {
        prev: vec![0; n],
        next: vec![0; n],
        tri: vec![0; n],
        hash: vec![EMPTY; hash_len],
        start: i0 as u32,
        centre,
    };
    hull.next[i0] = v1;
    hull.prev[i2] = v1;
    hull.next[i1] = v2;
    hull.prev[i0] = v2;
    hull.next[i2] = v0;
    hull.prev[i1] = v0;
    hull.tri[i0] = 0;
    hull.tri[i1] = 1;
    hull.tri[i2] = 2;
    for v in [v0, v1, v2] {
        hull.hash_edge(points[v as usize], v);
    }

    let max_triangles = 2 * n - 5;
    let mut b = Builder {
        points,
        t: HalfEdges {
            triangles: Vec::with_capacity(3 * max_triangles),
            halfedges: Vec::with_capacity(3 * max_triangles),
        },
        stack: Vec::new(),
    };
    b.add([v0, v1, v2], [EMPTY; 3]);

    for i in 0..n as u32 {
        if i == v0 || i == v1 || i == v2 {
            continue;
        }
        let p = points[i as usize];
        let (mut e, walk_back) = hull.visible_edge(p, points).ok_or(SweepError::NotInserted(i))?;

        let t = b.add([e, i, hull.next[e as usize]], [EMPTY, EMPTY, hull.tri[e as usize]]);
        hull.tri[i as usize] = b.legalize(t + 2, &mut hull);
        hull.tri[e as usize] = t;

        // Forward along the hull while p sees the edges.
        let mut m = hull.next[e as usize];
        loop {
            let q = hull.next[m as usize];
            if orient(p, points[m as usize], points[q as usize]) <= 0.0 {
                break;
            }
            let t = b.add([m, i, q], [hull.tri[i as usize], EMPTY, hull.tri[m as usize]]);
            hull.tri[i as usize] = b.legalize(t + 2, &mut hull);
            hull.next[m as usize] = EMPTY;
            m = q;
        }
        // Backward from the first visible edge.
        if walk_back {
            loop {
                let q = hull.prev[e as usize];
                if orient(p, points[q as usize], points[e as usize]) <= 0.0 {
                    break;
                }
                let t = b.add([q, i, e], [EMPTY, hull.tri[e as usize], hull.tri[q as usize]]);
                b.legalize(t + 2, &mut hull);
                hull.tri[q as usize] = t;
                hull.next[e as usize] = EMPTY;
                e = q;
            }
        }
        hull.prev[i as usize] = e;
        hull.next[i as usize] = m;
        hull.prev[m as usize] = i;
        hull.next[e as usize] = i;
        hull.start = e;
        hull.hash_edge(p, i);
        hull.hash_edge(points[e as usize], e);
    }
    Ok(b.t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every triangle clockwise with positive area, twins consistent, every point used, the
    /// Euler count of a triangulated convex region, and the empty-circle property checked by
    /// brute force against every point.
    fn check(points: &[[f64; 2]], t: &HalfEdges) {
        let m = t.triangles.len() / 3;
        for f in 0..m {
            let [a, b, c] = [0, 1, 2].map(|k| points[t.triangles[3 * f + k] as usize]);
            assert!(orient(a, b, c) < 0.0, "triangle {f} is not clockwise");
            for (i, &p) in points.iter().enumerate() {
                if !t.triangles[3 * f..3 * f + 3].contains(&(i as u32)) {
                    assert!(incircle(coord(a), coord(b), coord(c), coord(p)) >= 0.0, "point {i} inside triangle {f}");
                }
            }
        }
        let mut hull_edges = 0;
        for e in 0..t.triangles.len() as u32 {
            let tw = t.halfedges[e as usize];
            if tw == EMPTY {
                hull_edges += 1;
                continue;
            }
            assert_eq!(t.halfedges[tw as usize], e);
            assert_eq!(t.triangles[tw as usize], t.triangles[next(e) as usize]);
        }
        let mut used = vec![false; points.len()];
        t.triangles.iter().for_each(|&v| used[v as usize] = true);
        assert!(used.iter().all(|&u| u));
        // Triangles of a point set with h points on its hull boundary: 2n - 2 - h.
        assert_eq!(m, 2 * points.len() - 2 - hull_edges);
    }

    #[test]
    fn random_points_give_the_delaunay_triangulation() {
        let mut rng = pointweave_testkit::Rng::new(7);
        let points: Vec<[f64; 2]> = (0..400).map(|_| [rng.uniform(), rng.uniform()]).collect();
        check(&points, &triangulate(&points).unwrap());
    }

    #[test]
    fn grids_with_cocircular_points_and_collinear_hulls() {
        // Every cell of a grid is cocircular and the hull sides are collinear runs.
        let points: Vec<[f64; 2]> = (0..15).flat_map(|i| (0..11).map(move |j| [i as f64, j as f64])).collect();
        let t = triangulate(&points).unwrap();
        check(&points, &t);
        assert_eq!(t.triangles.len() / 3, 2 * 14 * 10);
        // The same input gives the same triangles.
        assert_eq!(t.triangles, triangulate(&points).unwrap().triangles);
        // Points on one circle, and a circle with its centre.
        let ring: Vec<[f64; 2]> = (0..64)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 64.0;
                [a.cos(), a.sin()]
            })
            .collect();
        check(&ring, &triangulate(&ring).unwrap());
        let mut wheel = ring.clone();
        wheel.push([0.0, 0.0]);
        check(&wheel, &triangulate(&wheel).unwrap());
    }

    #[test]
    fn near_degenerate_points_are_handled_exactly() {
        // Points a few ulps off a line and off a circle, where a floating-point incircle errs.
        let mut rng = pointweave_testkit::Rng::new(3);
        let mut points: Vec<[f64; 2]> = (0..200).map(|k| [k as f64 * 0.01, k as f64 * 0.01 * (1.0 + 1e-15)]).collect();
        points.extend((0..200).map(|_| [rng.range(0.0, 2.0), rng.range(0.0, 2.0)]));
        check(&points, &triangulate(&points).unwrap());
        let tiny: Vec<[f64; 2]> =
            (0..50).flat_map(|i| (0..50).map(move |j| [1.0 + i as f64 * 1e-12, 1.0 + j as f64 * 1e-12])).collect();
        check(&tiny, &triangulate(&tiny).unwrap());
    }

    #[test]
    fn degenerate_input_is_refused() {
        assert_eq!(triangulate(&[[0.0, 0.0], [1.0, 1.0]]).unwrap_err(), SweepError::NoTriangle);
        let line: Vec<[f64; 2]> = (0..10).map(|k| [k as f64, 2.0 * k as f64]).collect();
        assert_eq!(triangulate(&line).unwrap_err(), SweepError::NoTriangle);
        let dup = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 1.0]];
        assert!(matches!(triangulate(&dup), Err(SweepError::NotInserted(_))));
    }
}
