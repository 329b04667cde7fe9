//! Filling a simple polygon with points at the spacing of its boundary: Weatherill–Hassan point
//! insertion into a constrained Delaunay triangulation (thesis Algorithm 5; ALGORITHMS.md §7.5,
//! after Weatherill & Hassan 1994). The holes method fills every hole with these *virtual* points.
//!
//! Every polygon vertex gets a spacing `d_v`, the mean of its two edge lengths. Each pass takes
//! the centroid `x` of every triangle inside the polygon, with `d_x` the mean spacing of the
//! triangle's vertices, and accepts it when it is farther than `α·d_x` from the three vertices
//! and farther than `β·d_x` from every point accepted before it in the same pass (a grid hash
//! finds those); the accepted points are then inserted with spacing `d_x`, the polygon's edges
//! kept as constraints (spade's constrained Delaunay insertion, the same triangulation as
//! Bowyer–Watson cavity insertion with constraints). Passes repeat until none is accepted, which
//! happens after about `log(diameter / spacing)` passes: every accepted point lies `α·d_x` from
//! the points around it, so the density is bounded. Triangle, candidate and insertion order are
//! spade's deterministic face order, so a polygon is always filled the same way.

use std::collections::HashMap;

use spade::{ConstrainedDelaunayTriangulation, HasPosition, Point2, Triangulation};

use super::planar::reachable_from_hull;

/// Options of [`fill_polygon`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FillParams {
    /// Density: a candidate must be farther than `alpha·d_x` from its triangle's vertices.
    /// Default 1.0 (the triangles end with edges of about √3 times the boundary spacing at the
    /// most, and most near it).
    pub alpha: f64,
    /// Separation: farther than `beta·d_x` from the candidates accepted before it in the pass.
    /// Default 0.5.
    pub beta: f64,
    /// Upper bound on the passes (a safeguard; never reached on a valid polygon). Default 100.
    pub max_passes: usize,
}

impl Default for FillParams {
    fn default() -> Self {
        FillParams { alpha: 1.0, beta: 0.5, max_passes: 100 }
    }
}

/// Why a polygon could not be filled.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FillError {
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// A vertex is NaN, infinite or too large for the exact predicates.
    #[error("polygon vertex {0} is not finite")]
    BadVertex(usize),
    /// Two vertices coincide.
    #[error("the polygon has coincident vertices")]
    Coincident,
    /// Edges cross: the polygon is not simple.
    #[error("the polygon is not simple ({0} edges cross another)")]
    NotSimple(usize),
    /// Invalid parameters.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
}

/// A filled polygon.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolygonFill {
    /// The inserted points (indices `m..` in `triangles`, `m` the polygon's vertex count), in
    /// insertion order.
    pub points: Vec<[f64; 2]>,
    /// The spacing of each inserted point.
    pub spacing: Vec<f64>,
    /// The triangles inside the polygon: polygon vertices are `0..m`, inserted points `m..`.
    pub triangles: Vec<[u32; 3]>,
    /// Passes run (the last one accepted nothing).
    pub passes: usize,
}

struct FillVertex {
    position: Point2<f64>,
    spacing: f64,
}

impl HasPosition for FillVertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// Fills the simple polygon `polygon` (either orientation) with points (module docs).
///
/// # Errors
/// [`FillError`] for fewer than three vertices, non-finite or coincident vertices, crossing
/// edges, or parameters that are not positive.
pub fn fill_polygon(polygon: &[[f64; 2]], params: &FillParams) -> Result<PolygonFill, FillError> {
    let m = polygon.len();
    if m < 3 {
        return Err(FillError::TooFewVertices(m));
    }
    if !(params.alpha > 0.0 && params.beta > 0.0) {
        return Err(FillError::InvalidParameter(format!(
            "alpha and beta must be positive, got {} and {}",
            params.alpha, params.beta
        )));
    }
    let ok = |c: f64| c.is_finite() && c.abs() <= spade::MAX_ALLOWED_VALUE;
    if let Some(k) = polygon.iter().position(|p| !ok(p[0]) || !ok(p[1])) {
        return Err(FillError::BadVertex(k));
    }
    let dist = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let vertices: Vec<FillVertex> = (0..m)
        .map(|k| {
            let p = polygon[k];
            let d = 0.5 * (dist(p, polygon[(k + m - 1) % m]) + dist(p, polygon[(k + 1) % m]));
            FillVertex { position: spade::mitigate_underflow(Point2::new(p[0], p[1])), spacing: d }
        })
        .collect();
    let edges: Vec<[usize; 2]> = (0..m).map(|k| [k, (k + 1) % m]).collect();
    let mut conflicts = 0;
    let mut cdt: ConstrainedDelaunayTriangulation<FillVertex> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(vertices, edges, |_| conflicts += 1)
            .map_err(|_| FillError::NotSimple(0))?;
    if cdt.num_vertices() < m {
        return Err(FillError::Coincident);
    }
    if conflicts > 0 || cdt.num_constraints() < m {
        return Err(FillError::NotSimple(conflicts.max(m - cdt.num_constraints().min(m))));
    }
    let d_max = cdt.vertices().map(|v| v.data().spacing).fold(0.0f64, f64::max);
    let cell = params.beta * d_max;
    let mut passes = 0;
    loop {
        passes += 1;
        let outside = reachable_from_hull(&cdt);
        let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
        let mut accepted: Vec<(Point2<f64>, f64)> = Vec::new();
        for f in cdt.inner_faces() {
            if outside[f.fix().index()] {
                continue;
            }
            let vs = f.vertices();
            let x = Point2::new(
                vs.iter().map(|v| v.position().x).sum::<f64>() / 3.0,
                vs.iter().map(|v| v.position().y).sum::<f64>() / 3.0,
            );
            let dx = vs.iter().map(|v| v.data().spacing).sum::<f64>() / 3.0;
            let far = |q: Point2<f64>, r: f64| (x.x - q.x).hypot(x.y - q.y) > r;
            if !vs.iter().all(|v| far(v.position(), params.alpha * dx)) {
                continue;
            }
            let key = ((x.x / cell).floor() as i64, (x.y / cell).floor() as i64);
            let clear = (-1..=1).all(|i| {
                (-1..=1).all(|j| {
                    grid.get(&(key.0 + i, key.1 + j))
                        .is_none_or(|c| c.iter().all(|&a| far(accepted[a].0, params.beta * dx)))
                })
            });
            if clear {
                grid.entry(key).or_default().push(accepted.len());
                accepted.push((x, dx));
            }
        }
        if accepted.is_empty() || passes >= params.max_passes {
            break;
        }
        for (x, dx) in accepted {
            // Cannot fail: the centroid of a finite triangle is finite.
            let _ = cdt.insert(FillVertex { position: x, spacing: dx });
        }
    }
    let outside = reachable_from_hull(&cdt);
    let triangles = cdt
        .inner_faces()
        .filter(|f| !outside[f.fix().index()])
        .map(|f| f.vertices().map(|v| v.fix().index() as u32))
        .collect();
    let points = cdt.vertices().skip(m).map(|v| [v.position().x, v.position().y]).collect();
    let spacing = cdt.vertices().skip(m).map(|v| v.data().spacing).collect();
    Ok(PolygonFill { points, spacing, triangles, passes })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
        let mut c = false;
        let m = poly.len();
        for k in 0..m {
            let (a, b) = (poly[k], poly[(k + 1) % m]);
            if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
                c = !c;
            }
        }
        c
    }

    fn area(pts: &[[f64; 2]], t: [u32; 3]) -> f64 {
        let [p, q, r] = t.map(|i| pts[i as usize]);
        0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))
    }

    /// An L-shaped polygon (non-convex, area 3) with its edges sampled at spacing `h`.
    fn l_shape(h: f64) -> Vec<[f64; 2]> {
        let corners: [[f64; 2]; 6] = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        let mut out = Vec::new();
        for k in 0..corners.len() {
            let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
            let len: f64 = (b[0] - a[0]).hypot(b[1] - a[1]);
            let steps = (len / h).round() as usize;
            for s in 0..steps {
                let t = s as f64 / steps as f64;
                out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        out
    }

    #[test]
    fn fills_a_non_convex_polygon_inside_with_separated_points() {
        let h = 0.05;
        let poly = l_shape(h);
        let fill = fill_polygon(&poly, &FillParams::default()).unwrap();
        let all: Vec<[f64; 2]> = poly.iter().chain(&fill.points).copied().collect();
        // Inside, separated by at least β·(smallest spacing), and terminating quickly.
        assert!(fill.points.iter().all(|&p| inside(&poly, p)));
        let mut closest = f64::INFINITY;
        for (i, p) in all.iter().enumerate() {
            for q in &all[i + 1..] {
                closest = closest.min((p[0] - q[0]).hypot(p[1] - q[1]));
            }
        }
        assert!(closest >= 0.5 * h * 0.999, "closest pair {closest}");
        assert!(fill.passes < 20, "{} passes", fill.passes);
        // The triangles tile the polygon: positive areas summing to its area; about the boundary
        // density inside (area / (spacing² · √3/2 per point) within a factor of 2).
        let total: f64 = fill.triangles.iter().map(|&t| area(&all, t).abs()).sum();
        assert!((total - 3.0).abs() < 1e-9, "area {total}");
        let expected = 3.0 / (h * h * 0.866);
        let got = fill.points.len() as f64;
        assert!(got > 0.3 * expected && got < 1.2 * expected, "{got} points, about {expected} expected");
        // The same polygon is filled the same way.
        assert_eq!(fill, fill_polygon(&poly, &FillParams::default()).unwrap());
    }

    #[test]
    fn bad_polygons_are_refused() {
        assert_eq!(fill_polygon(&[[0.0, 0.0], [1.0, 0.0]], &FillParams::default()), Err(FillError::TooFewVertices(2)));
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(matches!(fill_polygon(&bow, &FillParams::default()), Err(FillError::NotSimple(_))));
        let nan = [[0.0, 0.0], [1.0, f64::NAN], [1.0, 1.0]];
        assert_eq!(fill_polygon(&nan, &FillParams::default()), Err(FillError::BadVertex(1)));
        let dup = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 0.0]];
        assert!(fill_polygon(&dup, &FillParams::default()).is_err());
    }
}
