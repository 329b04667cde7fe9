//! The 2D Delaunay triangulation of parameter points, as index triangles (ALGORITHMS.md §6.1
//! step 5): the connectivity that the parameterization methods lift to 3D.
//!
//! spade's bulk loader with its exact predicates does the work; each vertex carries its input
//! index, so the triangles name input points whatever order spade keeps them in. Points whose
//! parameter positions coincide exactly (exact duplicates in 3D get identical weights and so
//! identical images) cannot all be vertices of a planar triangulation: the one with the smallest
//! index is kept and the others are listed as dropped.

use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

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

struct Vertex {
    position: Point2<f64>,
    index: u32,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// The Delaunay triangulation of `uv` (module docs). Cocircular ties are resolved by spade's
/// deterministic rule, so the same input always gives the same triangles.
///
/// # Errors
/// [`PlanarError`] for a non-finite position or fewer than three non-collinear distinct points.
pub fn delaunay_2d(uv: &[[f64; 2]]) -> Result<PlanarTriangulation, PlanarError> {
    let ok = |c: f64| c.is_finite() && c.abs() <= spade::MAX_ALLOWED_VALUE;
    if let Some((point, p)) = uv.iter().enumerate().find(|(_, p)| !ok(p[0]) || !ok(p[1])) {
        return Err(PlanarError::BadPosition { point, u: p[0], v: p[1] });
    }
    // Coordinates below spade's smallest allowed magnitude become 0 (its own remedy).
    let position: Vec<Point2<f64>> = uv.iter().map(|p| spade::mitigate_underflow(Point2::new(p[0], p[1]))).collect();
    // Duplicates: sort the indices by position, keep the first of each run.
    let mut order: Vec<u32> = (0..uv.len() as u32).collect();
    let key = |i: u32| position[i as usize];
    order.sort_unstable_by(|&a, &b| {
        let (p, q) = (key(a), key(b));
        p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)).then(a.cmp(&b))
    });
    let mut dropped = Vec::new();
    let mut vertices = Vec::with_capacity(uv.len());
    for (r, &i) in order.iter().enumerate() {
        if r > 0 && key(order[r - 1]) == key(i) {
            dropped.push(i);
            continue;
        }
        vertices.push(Vertex { position: key(i), index: i });
    }
    dropped.sort_unstable();
    let distinct = vertices.len();
    let t: DelaunayTriangulation<Vertex> =
        DelaunayTriangulation::bulk_load(vertices).map_err(|_| PlanarError::NoTriangle { distinct })?;
    let mut triangles: Vec<[u32; 3]> = t
        .inner_faces()
        .map(|f| {
            let [a, b, c] = f.vertices().map(|v| v.data().index);
            rotate_smallest_first([a, b, c])
        })
        .collect();
    if triangles.is_empty() {
        return Err(PlanarError::NoTriangle { distinct });
    }
    // spade's faces are counter-clockwise; make sure (a wrong convention here would flip every
    // lifted triangle).
    if let Some(&[a, b, c]) = triangles.first() {
        let [p, q, r] = [a, b, c].map(|i| uv[i as usize]);
        if (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]) < 0.0 {
            for t in &mut triangles {
                *t = rotate_smallest_first([t[0], t[2], t[1]]);
            }
        }
    }
    triangles.sort_unstable();
    Ok(PlanarTriangulation { triangles, dropped })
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
    fn bad_input_is_an_error() {
        assert_eq!(delaunay_2d(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), Err(PlanarError::NoTriangle { distinct: 3 }));
        assert_eq!(delaunay_2d(&[[0.0, 0.0], [1.0, 1.0]]), Err(PlanarError::NoTriangle { distinct: 2 }));
        assert!(matches!(delaunay_2d(&[[0.0, f64::NAN]]), Err(PlanarError::BadPosition { point: 0, .. })));
    }
}
