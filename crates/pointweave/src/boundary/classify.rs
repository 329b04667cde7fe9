//! Orientation, outer/hole classification, simplicity and diagnostics of extracted loops.
//!
//! * **Orientation**: every loop is turned so that the surface lies on its **left** when walked
//!   with the normals pointing up, the convention of mesh boundaries with counter-clockwise faces:
//!   seen from the normal side, an outer loop runs counter-clockwise and a hole clockwise. The side
//!   is a vote over the loop's vertices: the direction `n × t` (normal cross the loop direction)
//!   against the offset to the centroid of the vertex's non-boundary neighbours.
//! * **Outer or hole** (the rule): the loops are projected onto the best-fit plane of the whole
//!   cloud; the **outer** loop is the closed loop whose projection encloses every vertex of every
//!   other loop (so removing it leaves the rest inside) and encloses the largest area. When no
//!   loop encloses all others (a sphere or a tube with holes: the cloud is not disc-like), every
//!   loop is a hole. Open chains are never outer.
//! * **Simple**: no two non-adjacent edges of a closed loop cross in the projection onto the
//!   loop's own best-fit plane (checked with a uniform grid of edge boxes).

use crate::linalg::symmetric_eigen3;
use crate::types::{Point3, Vector3};

/// Best-fit plane basis `(centre, u, v)` of `points` (PCA; the two largest directions).
pub(crate) fn plane_basis(points: impl Iterator<Item = Point3> + Clone) -> (Point3, Vector3, Vector3) {
    let (mut sum, mut count) = (Point3::ZERO, 0usize);
    for p in points.clone() {
        sum += p;
        count += 1;
    }
    let centre = sum / count.max(1) as f64;
    let mut c = [[0.0; 3]; 3];
    for p in points {
        let d = (p - centre).to_array();
        for (a, row) in c.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate() {
                *v += d[a] * d[b];
            }
        }
    }
    let e = symmetric_eigen3(c);
    (centre, e.vectors[2], e.vectors[1])
}

/// Projection onto a plane basis.
pub(crate) fn project(p: Point3, basis: &(Point3, Vector3, Vector3)) -> [f64; 2] {
    let d = p - basis.0;
    [d.dot(basis.1), d.dot(basis.2)]
}

/// Signed area of a closed 2D polygon (positive counter-clockwise).
pub(crate) fn signed_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        * 0.5
}

/// Whether `q` is inside the closed polygon `poly` (even-odd rule).
pub(crate) fn inside(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let n = poly.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < (b[0] - a[0]) * (q[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (orient2d(a, b, c), orient2d(a, b, d));
    let (d3, d4) = (orient2d(c, d, a), orient2d(c, d, b));
    ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
}

/// The number of crossing pairs of non-adjacent edges of the closed polygon `poly` (0: simple),
/// found with a uniform grid over the edges' bounding boxes.
pub(crate) fn crossings(poly: &[[f64; 2]]) -> usize {
    let n = poly.len();
    if n < 4 {
        return 0;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in poly {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let mean_edge = (0..n).map(|i| dist(poly[i], poly[(i + 1) % n])).sum::<f64>() / n as f64;
    let cell = (mean_edge * 2.0).max((hi[0] - lo[0]).max(hi[1] - lo[1]) / 4096.0).max(f64::MIN_POSITIVE);
    let cells = |x: f64, a: usize| (((x - lo[a]) / cell) as i64).clamp(0, 1 << 20);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = std::collections::HashMap::new();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        for x in cells(a[0].min(b[0]), 0)..=cells(a[0].max(b[0]), 0) {
            for y in cells(a[1].min(b[1]), 1)..=cells(a[1].max(b[1]), 1) {
                grid.entry((x, y)).or_default().push(i);
            }
        }
    }
    let mut pairs = std::collections::HashSet::new();
    for edges in grid.values() {
        for (x, &i) in edges.iter().enumerate() {
            for &j in &edges[x + 1..] {
                let (i, j) = (i.min(j), i.max(j));
                if j == i + 1 || (i == 0 && j == n - 1) {
                    continue;
                }
                if segments_cross(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n]) {
                    pairs.insert((i, j));
                }
            }
        }
    }
    pairs.len()
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}
