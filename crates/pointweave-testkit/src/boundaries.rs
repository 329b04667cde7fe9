//! Ground truth for boundary detection and loop ordering on samples of surfaces over the `xy`
//! plane (height fields with holes).

use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use crate::curves::kendall_tau_to_identity;
use pointweave::Point3;

struct Vertex {
    position: Point2<f64>,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// The points on the boundary of the `α`-shape of the `xy` positions: the 2D Delaunay triangles
/// with circumradius at most `alpha` are kept; a point is a boundary point when it ends an edge
/// with a kept triangle on one side only. With `alpha` of about two spacings this is the outermost
/// row of samples along every boundary (rim and holes) of an even sample: the ground truth that
/// a boundary detector should find.
pub fn alpha_boundary_xy(points: &[Point3], alpha: f64) -> Vec<bool> {
    let mut t: DelaunayTriangulation<Vertex> = DelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(points.len());
    for p in points {
        handles.push(t.insert(Vertex { position: Point2::new(p.x, p.y) }).expect("finite"));
    }
    let id: std::collections::HashMap<_, usize> = handles.iter().enumerate().map(|(i, h)| (*h, i)).collect();
    let kept = |f: spade::handles::FaceHandle<'_, spade::handles::InnerTag, Vertex, (), (), ()>| {
        let [a, b, c] = f.vertices().map(|v| v.position());
        let (ax, ay, bx, by, cx, cy) = (a.x, a.y, b.x, b.y, c.x, c.y);
        let ab = ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt();
        let bc = ((bx - cx).powi(2) + (by - cy).powi(2)).sqrt();
        let ca = ((cx - ax).powi(2) + (cy - ay).powi(2)).sqrt();
        let area2 = ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)).abs();
        area2 > 0.0 && ab * bc * ca / (2.0 * area2) <= alpha
    };
    let mut boundary = vec![false; points.len()];
    for e in t.undirected_edges() {
        let [d0, d1] = [e.as_directed(), e.as_directed().rev()];
        let side =
            |d: spade::handles::DirectedEdgeHandle<'_, Vertex, (), (), ()>| d.face().as_inner().is_some_and(kept);
        if side(d0) != side(d1) {
            for v in e.vertices() {
                if let Some(&i) = id.get(&v.fix()) {
                    boundary[i] = true;
                }
            }
        }
    }
    boundary
}

/// The boundary vertices of the restriction of the 2D Delaunay triangulation of the `xy`
/// positions to a known domain: a triangle is kept when its centroid is `inside` the domain; a
/// point is a boundary point when it ends an edge with a kept triangle on one side only. This is
/// the boundary a mesh of the sample over its true domain has (the ground truth of the real
/// models, whose boundary is their mesh's), with no size parameter.
pub fn domain_boundary_xy(points: &[Point3], inside: impl Fn([f64; 2]) -> bool) -> Vec<bool> {
    let mut t: DelaunayTriangulation<Vertex> = DelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(points.len());
    for p in points {
        handles.push(t.insert(Vertex { position: Point2::new(p.x, p.y) }).expect("finite"));
    }
    let id: std::collections::HashMap<_, usize> = handles.iter().enumerate().map(|(i, h)| (*h, i)).collect();
    let kept = |f: spade::handles::FaceHandle<'_, spade::handles::InnerTag, Vertex, (), (), ()>| {
        let [a, b, c] = f.vertices().map(|v| v.position());
        inside([(a.x + b.x + c.x) / 3.0, (a.y + b.y + c.y) / 3.0])
    };
    let mut boundary = vec![false; points.len()];
    for e in t.undirected_edges() {
        let [d0, d1] = [e.as_directed(), e.as_directed().rev()];
        let side =
            |d: spade::handles::DirectedEdgeHandle<'_, Vertex, (), (), ()>| d.face().as_inner().is_some_and(kept);
        if side(d0) != side(d1) {
            for v in e.vertices() {
                if let Some(&i) = id.get(&v.fix()) {
                    boundary[i] = true;
                }
            }
        }
    }
    boundary
}

/// Kendall's τ of a closed loop against the true cyclic order: `ranks[i]` is the true position
/// (in `0..m`) of the `i`-th loop vertex. The loop is aligned by rotating its smallest rank to the
/// front (both directions are tried; the better τ is returned).
pub fn cyclic_kendall_tau(ranks: &[u32]) -> f64 {
    if ranks.len() < 3 {
        return 1.0;
    }
    let mut best = 0.0f64;
    for reversed in [false, true] {
        let mut r = ranks.to_vec();
        if reversed {
            r.reverse();
        }
        let start = (0..r.len()).min_by_key(|&i| r[i]).unwrap_or(0);
        r.rotate_left(start);
        // Ranks relative to the sorted order of the loop's own vertices.
        let mut sorted: Vec<u32> = r.clone();
        sorted.sort_unstable();
        let rel: Vec<u32> = r.iter().map(|x| sorted.binary_search(x).unwrap_or(0) as u32).collect();
        best = best.max(kendall_tau_to_identity(&rel));
    }
    best
}
