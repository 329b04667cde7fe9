//! The 2D Delaunay triangulation of parameter points, as index triangles (ALGORITHMS.md §6.1
//! step 5): the connectivity that the parameterization methods lift to 3D.
//!
//! The Delaunay triangulation is built by `sweep_hull` (a private module: sweep-hull with exact
//! predicates, flat half-edge arrays). The constraint loops' edges are then forced in by flips
//! (the private `constrained_edges`) and the triangles split by a flood fill from the hull over the half-edge arrays. Where that path
//! refuses (a loop edge through another point, or two loop edges that cross), spade's
//! constrained bulk loader (exact predicates too) does the whole job instead: it splits the edge
//! at the point, or leaves the later edge out and counts a conflict. On the 1M-point disc with
//! four holes (428 of the 1,198 loop edges not Delaunay) the fast path gives the same
//! 1,850,080 triangles as spade in about a third of the time. Points whose
//! parameter positions coincide exactly (exact duplicates in 3D get identical weights and so
//! identical images) cannot all be vertices of a planar triangulation: the one with the smallest
//! index is kept and the others are listed as dropped.

use spade::{ConstrainedDelaunayTriangulation, DelaunayTriangulation, HasPosition, Point2, Triangulation};

use super::constrained_edges::force_edges;
use super::sweep_hull::{self, HalfEdges, SweepError, EMPTY};

/// Why the triangulation could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanarError {
    /// A parameter position is NaN, infinite or too large for the exact predicates.
    #[error("parameter position of point {point} is not finite or out of range ({u}, {v})")]
    BadPosition {
        /// The point.
        point: usize,
        /// Its first coordinate.
        u: f64,
        /// Its second coordinate.
        v: f64,
    },
    /// A constraint loop names a point that does not exist.
    #[error("constraint loop names point {index}, but there are only {points} points")]
    IndexOutOfRange {
        /// The bad index.
        index: usize,
        /// Number of points.
        points: usize,
    },
    /// Fewer than three distinct positions, or all of them collinear: no triangle.
    #[error("the {distinct} distinct parameter positions span no triangle")]
    NoTriangle {
        /// Number of distinct positions.
        distinct: usize,
    },
}

/// A planar triangulation of parameter points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanarTriangulation {
    /// Triangles as input indices, counter-clockwise in the plane, in a deterministic order
    /// (sorted by their smallest-first rotation).
    pub triangles: Vec<[u32; 3]>,
    /// Points left out because an earlier point has exactly the same position (ascending).
    pub dropped: Vec<u32>,
}

pub(crate) struct Vertex {
    pub(crate) position: Point2<f64>,
    pub(crate) index: u32,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// The Delaunay triangulation of `uv` (module docs). Cocircular ties are resolved by the
/// insertion order of the sweep (module docs), which depends only on the input, so the same input
/// always gives the same triangles.
///
/// # Errors
/// [`PlanarError`] for a non-finite position or fewer than three non-collinear distinct points.
pub fn delaunay_2d(uv: &[[f64; 2]]) -> Result<PlanarTriangulation, PlanarError> {
    let d = Distinct::new(uv)?;
    let distinct = d.vertices.len();
    let faces = match sweep_hull::triangulate(&d.positions()) {
        Ok(h) => d.input_triangles(&h.triangles),
        Err(SweepError::NoTriangle) => return Err(PlanarError::NoTriangle { distinct }),
        // Distinct points are always inserted (sweep_hull's docs); spade is the safety net.
        Err(SweepError::NotInserted(_)) => {
            let t: DelaunayTriangulation<Vertex> =
                DelaunayTriangulation::bulk_load(d.vertices).map_err(|_| PlanarError::NoTriangle { distinct })?;
            t.inner_faces().map(|f| f.vertices().map(|v| v.data().index)).collect()
        }
    };
    let triangles = counter_clockwise(uv, faces).ok_or(PlanarError::NoTriangle { distinct })?;
    Ok(PlanarTriangulation { triangles, dropped: d.dropped })
}

/// A constrained Delaunay triangulation split by its constraint loops.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ConstrainedTriangulation {
    /// Triangles reachable from the convex hull without crossing a constraint edge (outside
    /// every constraint loop), counter-clockwise, sorted as in [`PlanarTriangulation`].
    pub triangles: Vec<[u32; 3]>,
    /// The other triangles: those enclosed by constraint loops.
    pub enclosed: Vec<[u32; 3]>,
    /// Points left out as duplicates (see [`PlanarTriangulation::dropped`]).
    pub dropped: Vec<u32>,
    /// Constraint edges left out because they cross an earlier one (a loop that self-intersects
    /// or crosses another in the plane).
    pub conflicts: usize,
}

/// The constrained Delaunay triangulation of `uv` with the closed `loops` (input indices, each
/// closing back to its first) as constraint edges, split into the triangles outside and inside
/// the loops. An edge through another point is split there by spade; an edge that crosses an
/// earlier constraint is left out and counted.
///
/// # Errors
/// [`PlanarError`] as for [`delaunay_2d`], and for a loop index out of range.
pub fn constrained_2d(uv: &[[f64; 2]], loops: &[&[u32]]) -> Result<ConstrainedTriangulation, PlanarError> {
    constrained_with(uv, loops, true)
}

/// [`constrained_2d`], with the sweep-hull path tried first or not (spade alone).
fn constrained_with(uv: &[[f64; 2]], loops: &[&[u32]], fast: bool) -> Result<ConstrainedTriangulation, PlanarError> {
    let Distinct { vertices, slot, dropped } = Distinct::new(uv)?;
    let distinct = vertices.len();
    let mut edges = Vec::new();
    for l in loops {
        let m = l.len();
        for k in 0..m {
            let (a, b) = (l[k] as usize, l[(k + 1) % m] as usize);
            if a >= uv.len() || b >= uv.len() {
                return Err(PlanarError::IndexOutOfRange { index: a.max(b), points: uv.len() });
            }
            let (a, b) = (slot[a] as usize, slot[b] as usize);
            if a != b {
                edges.push([a, b]);
            }
        }
    }
    let positions: Vec<[f64; 2]> = vertices.iter().map(|v| [v.position.x, v.position.y]).collect();
    let swept = fast.then(|| sweep_hull::triangulate(&positions).ok()).flatten().and_then(|mut h| {
        let blocked = force_edges(&mut h, &positions, &edges)?;
        let outside = outside_of_constraints(&h, &blocked);
        let faces = h.triangles.chunks_exact(3).map(|c| [c[0], c[1], c[2]].map(|k| vertices[k as usize].index));
        Some((faces.collect::<Vec<_>>(), outside, 0))
    });
    let (faces, outside, conflicts) = match swept {
        Some(s) => s,
        None => {
            let mut conflicts = 0;
            let cdt: ConstrainedDelaunayTriangulation<Vertex> =
                ConstrainedDelaunayTriangulation::try_bulk_load_cdt(vertices, edges, |_| conflicts += 1)
                    .map_err(|_| PlanarError::NoTriangle { distinct })?;
            let reached = reachable_from_hull(&cdt);
            let (faces, outside) =
                cdt.inner_faces().map(|f| (f.vertices().map(|v| v.data().index), reached[f.fix().index()])).unzip();
            (faces, outside, conflicts)
        }
    };
    if faces.is_empty() {
        return Err(PlanarError::NoTriangle { distinct });
    }
    let (mut out, mut enclosed) = (Vec::new(), Vec::new());
    for (t, o) in faces.into_iter().zip(outside) {
        if o {
            out.push(t);
        } else {
            enclosed.push(t);
        }
    }
    let triangles = counter_clockwise(uv, out).unwrap_or_default();
    let enclosed = counter_clockwise(uv, enclosed).unwrap_or_default();
    Ok(ConstrainedTriangulation { triangles, enclosed, dropped, conflicts })
}

/// For every triangle of `h`, whether it is reached from the triangles on the convex hull without
/// crossing a `blocked` (constraint) half-edge, the same rule as [`reachable_from_hull`].
fn outside_of_constraints(h: &HalfEdges, blocked: &[bool]) -> Vec<bool> {
    let tri = &h.triangles;
    let mut reached = vec![false; tri.len() / 3];
    let mut stack: Vec<u32> = Vec::new();
    for e in 0..tri.len() {
        if h.halfedges[e] == EMPTY && !blocked[e] && !reached[e / 3] {
            reached[e / 3] = true;
            stack.push((e / 3) as u32);
        }
    }
    while let Some(f) = stack.pop() {
        let f = f as usize;
        for (&twin, &fixed) in h.halfedges[3 * f..3 * f + 3].iter().zip(&blocked[3 * f..3 * f + 3]) {
            if fixed || twin == EMPTY {
                continue;
            }
            let g = twin as usize / 3;
            if !reached[g] {
                reached[g] = true;
                stack.push(g as u32);
            }
        }
    }
    reached
}

/// For every face of `cdt` (by face index), whether it is reached from the faces on the convex
/// hull through edges that are not constraints (the outer face itself counts as reached).
pub(crate) fn reachable_from_hull<V: HasPosition<Scalar = f64>>(
    cdt: &ConstrainedDelaunayTriangulation<V>,
) -> Vec<bool> {
    let mut reached = vec![false; cdt.num_all_faces()];
    let mut stack = Vec::new();
    for f in cdt.inner_faces() {
        let on_hull = f.adjacent_edges().iter().any(|e| e.rev().face().is_outer() && !e.is_constraint_edge());
        if on_hull {
            reached[f.fix().index()] = true;
            stack.push(f.fix());
        }
    }
    if let Some(outer) = cdt.all_faces().find(|f| f.is_outer()) {
        reached[outer.fix().index()] = true;
    }
    while let Some(h) = stack.pop() {
        for e in cdt.face(h).adjacent_edges() {
            if e.is_constraint_edge() {
                continue;
            }
            if let Some(g) = e.rev().face().as_inner() {
                if !reached[g.fix().index()] {
                    reached[g.fix().index()] = true;
                    stack.push(g.fix());
                }
            }
        }
    }
    reached
}

/// The distinct positions of `uv` as spade vertices (module docs for the duplicate rule).
struct Distinct {
    vertices: Vec<Vertex>,
    /// Position in `vertices` of every input point (of the kept copy for a dropped duplicate).
    slot: Vec<u32>,
    dropped: Vec<u32>,
}

impl Distinct {
    fn new(uv: &[[f64; 2]]) -> Result<Self, PlanarError> {
        let ok = |c: f64| c.is_finite() && c.abs() <= spade::MAX_ALLOWED_VALUE;
        if let Some((point, p)) = uv.iter().enumerate().find(|(_, p)| !ok(p[0]) || !ok(p[1])) {
            return Err(PlanarError::BadPosition { point, u: p[0], v: p[1] });
        }
        // Coordinates below spade's smallest allowed magnitude become 0 (its own remedy).
        let position: Vec<Point2<f64>> =
            uv.iter().map(|p| spade::mitigate_underflow(Point2::new(p[0], p[1]))).collect();
        // Duplicates: sort the indices by position, keep the first of each run.
        let mut order: Vec<u32> = (0..uv.len() as u32).collect();
        let key = |i: u32| position[i as usize];
        order.sort_unstable_by(|&a, &b| {
            let (p, q) = (key(a), key(b));
            p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)).then(a.cmp(&b))
        });
        let mut dropped = Vec::new();
        let mut vertices = Vec::with_capacity(uv.len());
        let mut slot = vec![0u32; uv.len()];
        for (r, &i) in order.iter().enumerate() {
            if r > 0 && key(order[r - 1]) == key(i) {
                dropped.push(i);
                slot[i as usize] = vertices.len() as u32 - 1;
                continue;
            }
            slot[i as usize] = vertices.len() as u32;
            vertices.push(Vertex { position: key(i), index: i });
        }
        dropped.sort_unstable();
        Ok(Distinct { vertices, slot, dropped })
    }

    /// The kept positions, in `vertices` order.
    fn positions(&self) -> Vec<[f64; 2]> {
        self.vertices.iter().map(|v| [v.position.x, v.position.y]).collect()
    }

    /// Triangles over `vertices` positions (three per triangle) as input indices.
    fn input_triangles(&self, corners: &[u32]) -> Vec<[u32; 3]> {
        corners.chunks_exact(3).map(|c| [c[0], c[1], c[2]].map(|k| self.vertices[k as usize].index)).collect()
    }
}

/// The triangles rotated smallest index first and sorted, made counter-clockwise in `uv` (spade's
/// faces are; a wrong convention here would flip every lifted triangle, so it is checked on the
/// first). `None` when there are none.
fn counter_clockwise(uv: &[[f64; 2]], faces: Vec<[u32; 3]>) -> Option<Vec<[u32; 3]>> {
    let mut triangles: Vec<[u32; 3]> = faces.into_iter().map(rotate_smallest_first).collect();
    let &[a, b, c] = triangles.first()?;
    let [p, q, r] = [a, b, c].map(|i| uv[i as usize]);
    if (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]) < 0.0 {
        for t in &mut triangles {
            *t = rotate_smallest_first([t[0], t[2], t[1]]);
        }
    }
    triangles.sort_unstable();
    Some(triangles)
}

/// The cyclic rotation of `t` that starts at its smallest index (orientation kept).
fn rotate_smallest_first(t: [u32; 3]) -> [u32; 3] {
    let k = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
    [t[k], t[(k + 1) % 3], t[(k + 2) % 3]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(uv: &[[f64; 2]], t: [u32; 3]) -> f64 {
        let [p, q, r] = t.map(|i| uv[i as usize]);
        0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    }

    #[test]
    fn square_with_centre_gives_four_ccw_triangles() {
        let uv = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        let t = delaunay_2d(&uv).unwrap();
        assert_eq!(t.triangles.len(), 4);
        assert!(t.dropped.is_empty());
        let total: f64 = t.triangles.iter().map(|&f| area(&uv, f)).sum();
        assert!(t.triangles.iter().all(|&f| area(&uv, f) > 0.0));
        assert!((total - 1.0).abs() < 1e-15);
    }

    #[test]
    fn duplicates_are_dropped_and_named() {
        let uv = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
        let t = delaunay_2d(&uv).unwrap();
        assert_eq!(t.dropped, vec![3, 4]);
        assert_eq!(t.triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn constraint_loops_split_inside_from_outside() {
        // A square with a square hole: 8 triangles in the ring, 2 enclosed by the hole loop.
        let uv = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0], [1.0, 1.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.0]];
        let hole: &[u32] = &[4, 7, 6, 5];
        let t = constrained_2d(&uv, &[hole]).unwrap();
        assert_eq!((t.triangles.len(), t.enclosed.len(), t.conflicts), (8, 2, 0));
        let ring: f64 = t.triangles.iter().map(|&f| area(&uv, f)).sum();
        assert!((ring - 12.0).abs() < 1e-12 && t.triangles.iter().all(|&f| area(&uv, f) > 0.0));
        // Without the loop, nothing is enclosed; a crossing loop is counted as a conflict.
        assert_eq!(constrained_2d(&uv, &[]).unwrap().enclosed.len(), 0);
        let bow: &[u32] = &[4, 6, 5, 7];
        assert!(constrained_2d(&uv, &[bow]).unwrap().conflicts > 0);
        assert!(matches!(constrained_2d(&uv, &[&[0, 9, 1]]), Err(PlanarError::IndexOutOfRange { index: 9, .. })));
    }

    #[test]
    fn the_sweep_hull_path_agrees_with_spade() {
        // Jittered points in a disc and a star-shaped hole loop of long edges, most of them not
        // Delaunay edges, so they must be forced in; then the same with a crossing loop, which
        // only spade's path handles (a conflict).
        let mut rng = pointweave_testkit::Rng::new(11);
        let mut uv: Vec<[f64; 2]> = (0..3000)
            .map(|k| {
                let (r, a) = (((k as f64 + 0.5) / 3000.0).sqrt(), k as f64 * 2.399963);
                [r * a.cos() + 0.004 * rng.uniform(), r * a.sin() + 0.004 * rng.uniform()]
            })
            .collect();
        let first = uv.len() as u32;
        uv.extend((0..14).map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 14.0;
            let r = if k % 2 == 0 { 0.45 } else { 0.25 };
            [0.1 + r * a.cos(), r * a.sin()]
        }));
        let hole: Vec<u32> = (first..first + 14).rev().collect();
        let fast = constrained_with(&uv, &[&hole], true).unwrap();
        let slow = constrained_with(&uv, &[&hole], false).unwrap();
        assert_eq!(fast, slow);
        assert!(!fast.enclosed.is_empty() && fast.conflicts == 0);
        let crossing: Vec<u32> = vec![first, first + 7, first + 3, first + 10];
        let t = constrained_2d(&uv, &[&crossing]).unwrap();
        assert_eq!(t, constrained_with(&uv, &[&crossing], false).unwrap());
        assert!(t.conflicts > 0);
    }

    #[test]
    fn power_of_two_scalings_give_the_same_triangles() {
        // Scaling by a power of two is exact, so every predicate keeps its sign: the same
        // triangles at the ends of the allowed range (near 2^200 and 2^-140).
        let mut rng = pointweave_testkit::Rng::new(5);
        let uv: Vec<[f64; 2]> = (0..500).map(|_| [rng.uniform() + 0.5, rng.uniform() + 0.5]).collect();
        let reference = delaunay_2d(&uv).unwrap();
        for scale in [2f64.powi(199), 2f64.powi(-139)] {
            let scaled: Vec<[f64; 2]> = uv.iter().map(|p| [p[0] * scale, p[1] * scale]).collect();
            assert_eq!(delaunay_2d(&scaled).unwrap(), reference, "scale {scale:e}");
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(delaunay_2d(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), Err(PlanarError::NoTriangle { distinct: 3 }));
        assert_eq!(delaunay_2d(&[[0.0, 0.0], [1.0, 1.0]]), Err(PlanarError::NoTriangle { distinct: 2 }));
        assert!(matches!(delaunay_2d(&[[0.0, f64::NAN]]), Err(PlanarError::BadPosition { point: 0, .. })));
    }
}
