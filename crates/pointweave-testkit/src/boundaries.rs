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
/// with a kept triangle on one side only. With `alpha` of about three spacings this is the
/// outermost row of samples along every boundary (rim and holes) of an even sample: the ground
/// truth that a boundary detector should find.
pub fn alpha_boundary_xy(points: &[Point3], alpha: f64) -> Vec<bool> {
    boundary_of_kept_triangles(points, |[a, b, c]| {
        let ab = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let bc = ((b[0] - c[0]).powi(2) + (b[1] - c[1]).powi(2)).sqrt();
        let ca = ((c[0] - a[0]).powi(2) + (c[1] - a[1]).powi(2)).sqrt();
        let area2 = ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])).abs();
        area2 > 0.0 && ab * bc * ca / (2.0 * area2) <= alpha
    })
}

/// The vertices on edges with a `keep`-accepted Delaunay triangle (of the `xy` positions) on one
/// side only.
fn boundary_of_kept_triangles(points: &[Point3], keep: impl Fn([[f64; 2]; 3]) -> bool) -> Vec<bool> {
    let mut t: DelaunayTriangulation<Vertex> = DelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(points.len());
    for p in points {
        handles.push(t.insert(Vertex { position: Point2::new(p.x, p.y) }).expect("finite"));
    }
    let id: std::collections::HashMap<_, usize> = handles.iter().enumerate().map(|(i, h)| (*h, i)).collect();
    let kept = |f: spade::handles::FaceHandle<'_, spade::handles::InnerTag, Vertex, (), (), ()>| {
        keep(f.vertices().map(|v| [v.position().x, v.position().y]))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A jittered 6 × 6 grid: the truth is its 20 perimeter points; a 2 × 2 hole in the middle
    /// of a 10 × 10 grid adds the 8 points beside it.
    #[test]
    fn perimeter_of_a_grid_and_a_hole() {
        let grid = |m: usize, skip: &dyn Fn(usize, usize) -> bool| -> Vec<Point3> {
            (0..m * m)
                .filter(|&i| !skip(i % m, i / m))
                .map(|i| Point3::new((i % m) as f64 + 0.01 * ((i * 7) % 5) as f64, (i / m) as f64, 0.0))
                .collect()
        };
        let p = grid(6, &|_, _| false);
        let perimeter = |q: &Point3| q.x < 0.5 || q.x > 4.5 || q.y < 0.5 || q.y > 4.5;
        let expected: Vec<bool> = p.iter().map(perimeter).collect();
        assert_eq!(alpha_boundary_xy(&p, 1.0), expected);
        let holed = grid(10, &|x, y| (4..6).contains(&x) && (4..6).contains(&y));
        assert_eq!(alpha_boundary_xy(&holed, 1.0).iter().filter(|&&b| b).count(), 36 + 8);
        assert!((cyclic_kendall_tau(&[3, 4, 0, 1, 2]) - 1.0).abs() < 1e-12);
        assert!(cyclic_kendall_tau(&[0, 2, 1, 3, 4]) < 1.0);
    }
}
