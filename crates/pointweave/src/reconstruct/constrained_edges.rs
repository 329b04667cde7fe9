//! Constraint edges forced into a Delaunay triangulation held as half-edges, by edge flips
//! (Sloan, "A fast algorithm for generating constrained Delaunay triangulations", 1993).
//!
//! For each constraint `a b` that is not yet an edge, the edges its segment crosses are collected
//! by walking from `a` to `b`; each is flipped when its quadrilateral is strictly convex (else it
//! waits at the back of the queue), and a new diagonal that still crosses `a b` goes back into the
//! queue. Once every constraint is present, Lawson flips restore the Delaunay property everywhere
//! except across constraints: the stack starts with every edge of every triangle a flip touched,
//! and each further flip adds the four sides of its quadrilateral. With exact predicates the
//! result is the constrained Delaunay triangulation (up to cocircular ties).
//!
//! The cases spade handles by changing the input are refused here (`None`), so that the caller
//! can hand them to spade: a constraint through another vertex (spade splits it there) and two
//! constraints that cross (spade drops the later one and counts a conflict).

use super::sweep_hull::{next, orient, prev, HalfEdges, EMPTY};

/// Forces `edges` (vertex index pairs) into `h` over `points`; returns for every half-edge
/// whether it lies on a constraint, or `None` for the refused cases (module docs).
pub(crate) fn force_edges(h: &mut HalfEdges, points: &[[f64; 2]], edges: &[[usize; 2]]) -> Option<Vec<bool>> {
    let mut out = vec![EMPTY; points.len()];
    for (e, &v) in h.triangles.iter().enumerate() {
        out[v as usize] = e as u32;
    }
    // Constraints by their (smaller, larger) end vertices, since a flip moves edges between
    // slots. A constraint crossing any other one, inserted yet or not, is a conflict.
    let mut fixed: Vec<(u32, u32)> = edges.iter().map(|&[a, b]| (a.min(b) as u32, a.max(b) as u32)).collect();
    fixed.sort_unstable();
    fixed.dedup();
    let mut touched: Vec<u32> = Vec::new();
    for &[a, b] in edges {
        let (a, b) = (a as u32, b as u32);
        if find_edge(h, &out, a, b).is_none() {
            insert(h, points, &mut out, &fixed, a, b, &mut touched)?;
        }
    }
    if !touched.is_empty() {
        restore_delaunay(h, points, &mut out, &fixed, touched);
    }
    let mut blocked = vec![false; h.triangles.len()];
    for &(a, b) in &fixed {
        let e = find_edge(h, &out, a, b)?;
        blocked[e as usize] = true;
        let twin = h.halfedges[e as usize];
        if twin != EMPTY {
            blocked[twin as usize] = true;
        }
    }
    Some(blocked)
}

/// Whether half-edge `e` lies on one of the sorted constraint pairs.
fn is_fixed(h: &HalfEdges, fixed: &[(u32, u32)], e: u32) -> bool {
    let (u, v) = ends(h, e);
    fixed.binary_search(&(u.min(v), u.max(v))).is_ok()
}

/// The half-edges leaving `a`, in rotation order (both ways from `out[a]` when `a` is on the hull).
fn outgoing(h: &HalfEdges, out: &[u32], a: u32) -> Vec<u32> {
    let first = out[a as usize];
    let mut list = vec![first];
    let mut e = first;
    loop {
        let t = h.halfedges[prev(e) as usize];
        if t == EMPTY {
            break;
        }
        if t == first {
            return list;
        }
        list.push(t);
        e = t;
    }
    let mut e = first;
    loop {
        let t = h.halfedges[e as usize];
        if t == EMPTY {
            return list;
        }
        e = next(t);
        list.push(e);
    }
}

fn find_edge(h: &HalfEdges, out: &[u32], a: u32, b: u32) -> Option<u32> {
    outgoing(h, out, a).into_iter().find(|&e| h.triangles[next(e) as usize] == b)
}

/// Whether segments `p q` and `r s` cross at a point interior to both.
fn cross_properly(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> bool {
    let (d1, d2) = (orient(p, q, r), orient(p, q, s));
    let (d3, d4) = (orient(r, s, p), orient(r, s, q));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Records `out` for the vertices of the triangle of `e` after a flip.
fn refresh(h: &HalfEdges, out: &mut [u32], e: u32) {
    let f = e - e % 3;
    for k in f..f + 3 {
        out[h.triangles[k as usize] as usize] = k;
    }
}

fn flip(h: &mut HalfEdges, out: &mut [u32], e: u32) {
    let twin = h.halfedges[e as usize];
    h.flip(e);
    refresh(h, out, e);
    refresh(h, out, twin);
}

fn ends(h: &HalfEdges, e: u32) -> (u32, u32) {
    (h.triangles[e as usize], h.triangles[next(e) as usize])
}

/// Inserts the missing edge `a b`; returns its half-edge leaving `a`.
fn insert(
    h: &mut HalfEdges,
    points: &[[f64; 2]],
    out: &mut [u32],
    fixed: &[(u32, u32)],
    a: u32,
    b: u32,
    touched: &mut Vec<u32>,
) -> Option<u32> {
    let (pa, pb) = (points[a as usize], points[b as usize]);
    let p = |v: u32| points[v as usize];
    // The triangle at `a` whose corner the segment leaves through (triangles are clockwise).
    let mut crossing = None;
    for e in outgoing(h, out, a) {
        let (v1, v2) = (h.triangles[next(e) as usize], h.triangles[prev(e) as usize]);
        for v in [v1, v2] {
            let d = [p(v)[0] - pa[0], p(v)[1] - pa[1]];
            if orient(pa, pb, p(v)) == 0.0 && d[0] * (pb[0] - pa[0]) + d[1] * (pb[1] - pa[1]) > 0.0 {
                return None; // a vertex on the segment
            }
        }
        if orient(pa, p(v1), pb) < 0.0 && orient(pa, pb, p(v2)) < 0.0 {
            crossing = Some(next(e));
            break;
        }
    }
    // Walk to `b`, collecting the crossed edges.
    let mut queue = std::collections::VecDeque::new();
    let mut x = crossing?;
    loop {
        if is_fixed(h, fixed, x) {
            return None; // crosses another constraint
        }
        queue.push_back(ends(h, x));
        let t = h.halfedges[x as usize];
        if t == EMPTY {
            return None;
        }
        let w = h.triangles[prev(t) as usize];
        if w == b {
            break;
        }
        let side = orient(pa, pb, p(w));
        if side == 0.0 {
            return None;
        }
        // `t` runs v2 -> v1; leave through v1 w when w and v1 are on opposite sides of a b.
        let v1 = h.triangles[next(t) as usize];
        x = if (side < 0.0) != (orient(pa, pb, p(v1)) < 0.0) { next(t) } else { prev(t) };
    }
    // Flip the crossed edges away (Sloan); a guard against a non-terminating queue.
    let mut budget = 64 * queue.len() * queue.len() + 64;
    // Queued by their end vertices: a flip moves the sides of its quadrilateral to other slots.
    while let Some((u, v)) = queue.pop_front() {
        budget = budget.checked_sub(1)?;
        let x = find_edge(h, out, u, v)?;
        let t = h.halfedges[x as usize];
        let [pr, pl, p0, p1] = [x, next(x), prev(x), prev(t)].map(|e| h.triangles[e as usize]);
        if !cross_properly(p(p0), p(p1), p(pr), p(pl)) {
            queue.push_back((u, v));
            continue;
        }
        flip(h, out, x);
        touched.extend([x, t]);
        // The new diagonal p0 p1 is prev(x).
        let (s, r) = ends(h, prev(x));
        if (s, r) == (a, b) || (s, r) == (b, a) {
            continue;
        }
        if cross_properly(pa, pb, p(s), p(r)) {
            queue.push_back((s, r));
        }
    }
    find_edge(h, out, a, b)
}

/// Lawson flips from the triangles of `touched` half-edges, never across a constraint.
fn restore_delaunay(h: &mut HalfEdges, points: &[[f64; 2]], out: &mut [u32], fixed: &[(u32, u32)], touched: Vec<u32>) {
    let mut stack: Vec<u32> = touched.iter().flat_map(|&e| [e, next(e), prev(e)]).collect();
    while let Some(e) = stack.pop() {
        if !h.is_illegal(points, e) || is_fixed(h, fixed, e) {
            continue;
        }
        let t = h.halfedges[e as usize];
        flip(h, out, e);
        // The sides of the quadrilateral are now in slots e, next(e), t, next(t) (HalfEdges::flip).
        stack.extend([e, next(e), t, next(t)]);
    }
}

#[cfg(test)]
mod tests {
    use super::super::sweep_hull::triangulate;
    use super::*;
    use robust::{incircle, Coord};

    /// Random points plus a zigzag polygon of long edges that Delaunay does not have.
    fn scene(seed: u64) -> (Vec<[f64; 2]>, Vec<[usize; 2]>) {
        let mut rng = pointweave_testkit::Rng::new(seed);
        let mut points: Vec<[f64; 2]> = (0..600).map(|_| [rng.uniform(), rng.uniform()]).collect();
        let first = points.len();
        let ring: Vec<[f64; 2]> = (0..9)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 9.0;
                let r = if k % 2 == 0 { 0.35 } else { 0.2 };
                [0.5 + r * a.cos(), 0.5 + r * a.sin()]
            })
            .collect();
        points.extend(ring);
        let edges = (0..9).map(|k| [first + k, first + (k + 1) % 9]).collect();
        (points, edges)
    }

    #[test]
    fn missing_edges_are_forced_and_the_rest_stays_delaunay() {
        for seed in [1, 2, 3] {
            let (points, edges) = scene(seed);
            let mut h = triangulate(&points).unwrap();
            let before = h.triangles.len();
            let missing = edges.iter().filter(|&&[a, b]| find_edge_slow(&h, a, b).is_none()).count();
            assert!(missing > 0);
            let blocked = force_edges(&mut h, &points, &edges).unwrap();
            assert_eq!(h.triangles.len(), before);
            for &[a, b] in &edges {
                let e = find_edge_slow(&h, a, b).expect("constraint present");
                assert!(blocked[e as usize]);
            }
            // Twins consistent, triangles clockwise, every non-constraint edge locally Delaunay.
            let p = |v: u32| points[v as usize];
            for e in 0..h.triangles.len() as u32 {
                let t = h.halfedges[e as usize];
                if t != EMPTY {
                    assert_eq!(h.halfedges[t as usize], e);
                    assert_eq!(h.triangles[t as usize], h.triangles[next(e) as usize]);
                }
                if e % 3 == 0 {
                    let [a, b, c] = [0, 1, 2].map(|k| p(h.triangles[(e + k) as usize]));
                    assert!(orient(a, b, c) < 0.0);
                }
                if !blocked[e as usize] && t != EMPTY {
                    let [p0, pr, pl, p1] = [prev(e), e, next(e), prev(t)].map(|k| p(h.triangles[k as usize]));
                    let c = |q: [f64; 2]| Coord { x: q[0], y: q[1] };
                    assert!(incircle(c(p0), c(pr), c(pl), c(p1)) >= 0.0, "edge {e} not Delaunay");
                }
            }
        }
    }

    #[test]
    fn constraints_through_a_vertex_or_crossing_are_refused() {
        let points: Vec<[f64; 2]> =
            (0..5).flat_map(|i| (0..5).map(move |j| [i as f64, j as f64 + 0.01 * i as f64])).collect();
        let mut h = triangulate(&points).unwrap();
        // (0,0) to (4, 4.04) passes through no vertex, (0,0) to (0,4) through (0,1), (0,2), (0,3).
        assert!(force_edges(&mut h.clone(), &points, &[[0, 4]]).is_none());
        assert!(force_edges(&mut h, &points, &[[0, 24], [4, 20]]).is_none());
    }

    fn find_edge_slow(h: &HalfEdges, a: usize, b: usize) -> Option<u32> {
        (0..h.triangles.len() as u32).find(|&e| {
            let (p, q) = (h.triangles[e as usize] as usize, h.triangles[next(e) as usize] as usize);
            (p, q) == (a, b) || (p, q) == (b, a)
        })
    }
}
