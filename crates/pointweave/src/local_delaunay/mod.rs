//! Local Delaunay structures (thesis §2.3; ALGORITHMS.md §2.3): for every point, its
//! neighbours projected onto its PCA tangent plane and triangulated in 2D; the **Delaunay
//! neighbourhood** (the points joined to it, in counter-clockwise order around its normal), the
//! **Delaunay fan** (the triangles incident to it, lifted to the 3D points), whether the fan is
//! **open** (the point lies on the convex hull of its projected neighbours: the opening-angle
//! boundary test of §5.1), and the **Delaunay cover** (the union of all fans, deduplicated).
//!
//! Recipe per point `p_i`, with its `k` nearest neighbours (default `k = 12`, §2.3: 12–15) and
//! its PCA frame `(t1, t2, n)`:
//!
//! 1. `q_j = ((p_j − p_i) · t1, (p_j − p_i) · t2) / d_k` (`d_k` the largest neighbour distance:
//!    the Delaunay triangulation does not change under scaling, and unit-size coordinates keep
//!    the exact predicates far from their range limits at any scale of the cloud);
//! 2. the star of `q_i = 0` in the 2D Delaunay triangulation of `q_i` and the `q_j` (exact
//!    predicates; computed directly as a convex hull in the plane inverted about `q_i`, without
//!    building the triangulation: see `local_delaunay/star.rs`, which the tests check against spade's full
//!    triangulation); a neighbour whose projection coincides with a nearer one (or with `q_i`)
//!    is left out;
//! 3. the star's edges in counter-clockwise order: their targets are the Delaunay
//!    neighbourhood; consecutive targets form a fan triangle except across the gap of an open fan
//!    (`q_i` on the hull of its projected neighbours); the list of an open fan starts right after
//!    that gap, so that consecutive entries always form a fan triangle and the last and first do
//!    not.
//!
//! Counter-clockwise is around `n = t1 × t2`, the sign of the PCA normal, so orient the normals
//! first if the order should agree between neighbouring points. Every point is computed on its
//! own, in parallel, so the result is the same for any number of threads.
//!
//! Failure mode (§2.3): at sharp edges and corners the tangent plane is unreliable and the
//! projection folds, which gives wrong neighbourhoods; the thesis asks for dense sampling there.

mod star;

use rayon::prelude::*;
pub(crate) use star::FanShape;
use star::{delaunay_star, Projected, StarScratch};

use crate::neighbourhood::Neighbourhoods;
use crate::normals::LocalFrame;
use crate::types::Point3;

/// Default neighbourhood size for the local triangulations (ALGORITHMS.md §2.3: 12–15).
pub const DEFAULT_K: usize = 12;

/// Why the local Delaunay structures could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LocalDelaunayError {
    /// The neighbourhoods, frames and points differ in length.
    #[error("{points} points but {neighbourhoods} neighbourhoods and {frames} frames")]
    LengthMismatch {
        /// Number of points.
        points: usize,
        /// Number of neighbourhood rows.
        neighbourhoods: usize,
        /// Number of frames.
        frames: usize,
    },
    /// A neighbour index is out of range.
    #[error("point {point} has neighbour {neighbour}, but there are only {points} points")]
    NeighbourOutOfRange {
        /// The point.
        point: usize,
        /// The bad index.
        neighbour: u32,
        /// Number of points.
        points: usize,
    },
    /// A coordinate or frame vector is NaN or infinite.
    #[error("point {point} has a non-finite coordinate or frame")]
    NonFinite {
        /// The point.
        point: usize,
    },
}

/// The Delaunay neighbourhood of every point (see the module docs), in CSR form.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DelaunayNeighbourhoods {
    /// `len() + 1` offsets into `indices`.
    pub offsets: Vec<usize>,
    /// Delaunay neighbours of each point, counter-clockwise around its normal; for an open fan
    /// starting right after the gap.
    pub indices: Vec<u32>,
    /// Whether each point's fan is open (the point is on the hull of its projected neighbours).
    pub open: Vec<bool>,
    /// Whether each point's projected neighbourhood is collinear (no fan triangle at all; then
    /// also `open`). A sign of a curve-like or degenerate neighbourhood.
    pub collinear: Vec<bool>,
}

impl DelaunayNeighbourhoods {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.open.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.open.is_empty()
    }

    /// The neighbourhoods of a larger point set (`SurfaceSample::extended`): point `i` keeps its
    /// fan here when `slot[i]` is `u32::MAX` and takes `fans[slot[i]]` otherwise (points beyond
    /// [`len`](Self::len) always take a new fan).
    pub(crate) fn extended_with(&self, slot: &[u32], fans: &[(Vec<u32>, FanShape)]) -> DelaunayNeighbourhoods {
        let mut out = DelaunayNeighbourhoods { offsets: Vec::with_capacity(slot.len() + 1), ..Default::default() };
        out.offsets.push(0);
        for (i, &s) in slot.iter().enumerate() {
            if s == u32::MAX {
                out.indices.extend_from_slice(self.of(i));
                out.open.push(self.open[i]);
                out.collinear.push(self.collinear[i]);
            } else {
                let (fan, shape) = &fans[s as usize];
                out.indices.extend_from_slice(fan);
                out.open.push(*shape != FanShape::Closed);
                out.collinear.push(*shape == FanShape::Collinear);
            }
            out.offsets.push(out.indices.len());
        }
        out
    }

    /// The Delaunay neighbours of point `i`, counter-clockwise.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The Delaunay fan of point `i`: triangles `[i, a, b]`, counter-clockwise around its normal.
    pub fn fan(&self, i: usize) -> impl Iterator<Item = [u32; 3]> + '_ {
        let nb = self.of(i);
        let m = nb.len();
        let count = if self.collinear[i] {
            0
        } else if self.open[i] {
            m.saturating_sub(1)
        } else {
            m
        };
        (0..count).map(move |j| [i as u32, nb[j], nb[(j + 1) % m]])
    }
}

/// The local Delaunay structures of `points` from their neighbourhoods (normally the `k`
/// nearest, [`DEFAULT_K`]) and PCA frames ([`crate::normals::PcaNormals::frames`]).
///
/// # Errors
/// [`LocalDelaunayError`] for inconsistent lengths, bad neighbour indices or non-finite input,
/// naming the point.
///
/// # Example
/// ```
/// use pointweave::local_delaunay::local_delaunay;
/// use pointweave::neighbourhood::{compute, Neighbourhood};
/// use pointweave::normals::pca_normals;
/// use pointweave::progress::NoProgress;
/// use pointweave::spatial::KdTree;
/// use pointweave::Point3;
/// // A 7 x 7 grid: the centre's Delaunay neighbourhood is closed, a corner's is open.
/// let p: Vec<Point3> = (0..49).map(|i| Point3::new((i % 7) as f64 + 0.01 * (i / 7) as f64, (i / 7) as f64, 0.0)).collect();
/// let nb = compute(&KdTree::new(&p).unwrap(), Neighbourhood::Knn { k: 12 }, &NoProgress).unwrap();
/// let pca = pca_normals(&p, &nb).unwrap();
/// let d = local_delaunay(&p, &nb, &pca.frames).unwrap();
/// assert!(!d.open[24] && d.open[0]);
/// ```
pub fn local_delaunay(
    points: &[Point3],
    neighbourhoods: &Neighbourhoods,
    frames: &[LocalFrame],
) -> Result<DelaunayNeighbourhoods, LocalDelaunayError> {
    let n = points.len();
    if neighbourhoods.len() != n || frames.len() != n {
        return Err(LocalDelaunayError::LengthMismatch {
            points: n,
            neighbourhoods: neighbourhoods.len(),
            frames: frames.len(),
        });
    }
    if let Some((point, neighbour)) = neighbourhoods.first_out_of_range(n) {
        return Err(LocalDelaunayError::NeighbourOutOfRange { point, neighbour, points: n });
    }
    if let Some(point) =
        (0..n).find(|&i| !points[i].is_finite() || !frames[i].tangent1.is_finite() || !frames[i].tangent2.is_finite())
    {
        return Err(LocalDelaunayError::NonFinite { point });
    }
    const CHUNK: usize = 2048;
    type ChunkOut = (Vec<usize>, Vec<u32>, Vec<FanShape>);
    let chunks: Vec<ChunkOut> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut lens = Vec::new();
            let mut indices = Vec::new();
            let mut shapes = Vec::new();
            let mut scratch = StarBuffers::default();
            let start = c * CHUNK;
            for (i, frame) in frames.iter().enumerate().take(((c + 1) * CHUNK).min(n)).skip(start) {
                let before = indices.len();
                let shape = point_fan(points, i, neighbourhoods.of(i), frame, &mut scratch, &mut indices);
                lens.push(indices.len() - before);
                shapes.push(shape);
            }
            (lens, indices, shapes)
        })
        .collect();
    let mut out = DelaunayNeighbourhoods { offsets: Vec::with_capacity(n + 1), ..Default::default() };
    out.offsets.push(0);
    for (lens, indices, shapes) in chunks {
        for l in lens {
            out.offsets.push(out.offsets.last().copied().unwrap_or(0) + l);
        }
        out.indices.extend(indices);
        out.open.extend(shapes.iter().map(|s| *s != FanShape::Closed));
        out.collinear.extend(shapes.iter().map(|s| *s == FanShape::Collinear));
    }
    Ok(out)
}

/// Appends the Delaunay neighbourhood of point `i` among `neighbours` (projected with `frame`),
/// counter-clockwise, to `out` and returns the shape of its fan. One point of
/// [`local_delaunay`], also for callers that choose a point's neighbour set themselves
/// (`boundary::detect`'s second look).
pub(crate) fn point_fan(
    points: &[Point3],
    i: usize,
    neighbours: &[u32],
    frame: &LocalFrame,
    scratch: &mut StarBuffers,
    out: &mut Vec<u32>,
) -> FanShape {
    let centre = points[i];
    let reach = neighbours.iter().map(|&j| points[j as usize].distance(centre)).fold(0.0f64, f64::max);
    if reach == 0.0 {
        return FanShape::Collinear;
    }
    let inv = 1.0 / reach;
    scratch.projected.clear();
    scratch.projected.extend(neighbours.iter().filter(|&&j| j as usize != i).map(|&j| {
        let d = points[j as usize] - centre;
        Projected { q: [d.dot(frame.tangent1) * inv, d.dot(frame.tangent2) * inv], id: j }
    }));
    delaunay_star(&scratch.projected, &mut scratch.star, out)
}

/// Buffers reused from point to point.
#[derive(Default)]
pub(crate) struct StarBuffers {
    projected: Vec<Projected>,
    star: StarScratch,
}

/// The Delaunay cover: every fan triangle as a sorted index triple, deduplicated and sorted,
/// with the number of fans it occurs in (1 to 3).
pub fn delaunay_cover(d: &DelaunayNeighbourhoods) -> Vec<([u32; 3], u8)> {
    let mut all: Vec<[u32; 3]> = (0..d.len())
        .into_par_iter()
        .flat_map_iter(|i| {
            d.fan(i).map(|mut t| {
                t.sort_unstable();
                t
            })
        })
        .collect();
    all.par_sort_unstable();
    let mut out: Vec<([u32; 3], u8)> = Vec::new();
    for t in all {
        match out.last_mut() {
            Some((last, count)) if *last == t => *count = count.saturating_add(1),
            _ => out.push((t, 1)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::{compute, Neighbourhood};
    use crate::normals::{estimate_normals, pca_normals, NormalParams};
    use crate::progress::NoProgress;
    use crate::spatial::KdTree;
    use pointweave_testkit::shapes;
    use spade::{DelaunayTriangulation, Point2, Triangulation};

    fn structures(points: &[Point3], k: usize) -> DelaunayNeighbourhoods {
        let nb = compute(&KdTree::new(points).unwrap(), Neighbourhood::Knn { k }, &NoProgress).unwrap();
        let pca = pca_normals(points, &nb).unwrap();
        local_delaunay(points, &nb, &pca.frames).unwrap()
    }

    /// Whether two cyclic sequences are equal up to rotation.
    fn same_ring(a: &[u32], b: &[u32]) -> bool {
        a.len() == b.len()
            && (a.is_empty()
                || b.iter()
                    .position(|&x| x == a[0])
                    .is_some_and(|s| (0..a.len()).all(|j| a[j] == b[(s + j) % b.len()])))
    }

    #[test]
    fn interior_points_of_a_plane_match_the_global_delaunay_triangulation() {
        let s = shapes::plane_patch(3000, 7);
        let d = structures(&s.points, 16);
        let mut global: DelaunayTriangulation<Point2<f64>> = DelaunayTriangulation::new();
        for p in &s.points {
            global.insert(Point2::new(p.x, p.y)).unwrap();
        }
        let mut checked = 0;
        for v in global.vertices() {
            let i = v.index();
            let p = s.points[i];
            if !(0.15..=0.85).contains(&p.x) || !(0.15..=0.85).contains(&p.y) {
                continue;
            }
            let mut expected: Vec<u32> = v.out_edges().map(|e| e.to().index() as u32).collect();
            // The plane's PCA normal is ±z; counter-clockwise around -z is clockwise in (x, y).
            let frame_normal_up = {
                let nb = d.of(i);
                let (a, b) = (s.points[nb[0] as usize] - p, s.points[nb[1] as usize] - p);
                a.cross(b).z > 0.0
            };
            if !frame_normal_up {
                expected.reverse();
            }
            assert!(!d.open[i], "interior point {i} has an open fan");
            assert!(same_ring(d.of(i), &expected), "point {i}: {:?} vs {expected:?}", d.of(i));
            checked += 1;
        }
        assert!(checked > 1000, "{checked}");
    }

    /// Brute force: the largest angular gap between the projected neighbours around the point
    /// (in its frame); open iff it exceeds π. Cases within 1e-9 of π are ambiguous and skipped.
    #[test]
    fn open_fans_are_exactly_the_hull_points_of_their_projections() {
        for (seed, points) in [(3u64, shapes::plane_patch(2500, 3).points), (4, shapes::sphere(3000, 1.0, 4).points)] {
            let nb = compute(&KdTree::new(&points).unwrap(), Neighbourhood::Knn { k: 12 }, &NoProgress).unwrap();
            let pca = pca_normals(&points, &nb).unwrap();
            let d = local_delaunay(&points, &nb, &pca.frames).unwrap();
            let mut opens = 0;
            for i in 0..points.len() {
                let f = &pca.frames[i];
                let mut angles: Vec<f64> = nb
                    .of(i)
                    .iter()
                    .map(|&j| {
                        let q = points[j as usize] - points[i];
                        q.dot(f.tangent2).atan2(q.dot(f.tangent1))
                    })
                    .collect();
                angles.sort_by(f64::total_cmp);
                let mut gap = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
                for w in angles.windows(2) {
                    gap = gap.max(w[1] - w[0]);
                }
                if (gap - std::f64::consts::PI).abs() < 1e-9 {
                    continue;
                }
                assert_eq!(d.open[i], gap > std::f64::consts::PI, "seed {seed}, point {i}: gap {gap}");
                opens += usize::from(d.open[i]);
                // Fans of open points have one triangle fewer than neighbours.
                let m = d.of(i).len();
                assert_eq!(d.fan(i).count(), if d.open[i] { m - 1 } else { m }, "point {i}");
            }
            println!("seed {seed}: {opens} open fans of {}", points.len());
        }
    }

    /// What holds on a randomly sampled sphere at the default k = 12: the triangles present in
    /// all three of their vertices' fans form an edge-manifold set, and they are most of the
    /// cover (measured 73.2%). They do not close (358 holes here) because a point's 12 nearest
    /// neighbours often miss one of its Delaunay neighbours on a random sample; the tests on the
    /// even sphere and at k = 30 below show the oracle's closed form where it holds.
    #[test]
    fn consistent_cover_of_a_sphere_is_edge_manifold() {
        let s = shapes::sphere(4000, 1.0, 5);
        let r = estimate_normals(&s.points, &NormalParams::default(), &NoProgress).unwrap();
        let nb = compute(&KdTree::new(&s.points).unwrap(), Neighbourhood::Knn { k: DEFAULT_K }, &NoProgress).unwrap();
        let d = local_delaunay(&s.points, &nb, &r.pca.frames).unwrap();
        // Random sampling leaves a few lopsided neighbourhoods whose point is on the hull of its
        // projected neighbours (an open fan on a closed surface).
        let open = d.open.iter().filter(|&&o| o).count();
        println!("sphere 4000: {open} open fans");
        assert!(open < 40, "{open} open fans");
        let cover = delaunay_cover(&d);
        let consistent: Vec<[u32; 3]> = cover.iter().filter(|(_, c)| *c == 3).map(|(t, _)| *t).collect();
        let share = consistent.len() as f64 / cover.len() as f64;
        println!("sphere 4000: {} cover triangles, {:.2}% consistent", cover.len(), 100.0 * share);
        assert!(share > 0.7, "consistent share {share}");
        // Each triangle is in at most three fans.
        assert!(cover.iter().all(|&(_, c)| (1..=3).contains(&c)));
        let mesh = crate::TriMesh { vertices: s.points.clone(), triangles: consistent };
        let report = crate::mesh::topology_report(&mesh).unwrap();
        assert!(report.edge_manifold, "{report:?}");
        assert_eq!(report.degenerate_faces, 0);
    }

    /// Whether triangle `t` is a face of the convex hull of `points` (all points on one closed
    /// side of its plane), and the deepest violation otherwise.
    fn hull_face_violation(points: &[Point3], t: [u32; 3]) -> f64 {
        let [a, b, c] = t.map(|i| points[i as usize]);
        let n = (b - a).cross(c - a).normalize();
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for p in points {
            let d = (*p - a).dot(n);
            lo = lo.min(d);
            hi = hi.max(d);
        }
        lo.abs().min(hi)
    }

    /// The Fibonacci sphere: evenly spread points, no two closer than about the spacing.
    fn fibonacci_sphere(n: usize) -> Vec<Point3> {
        (0..n)
            .map(|i| {
                let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                Point3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect()
    }

    /// A cover: triangles with the number of fans they are in.
    type Cover = Vec<([u32; 3], u8)>;

    /// The cover of a sphere sample and its consistent part (triangles in all three fans).
    fn sphere_cover(points: &[Point3], k: usize) -> (Cover, Vec<[u32; 3]>) {
        let r = estimate_normals(points, &NormalParams::default(), &NoProgress).unwrap();
        let nb = compute(&KdTree::new(points).unwrap(), Neighbourhood::Knn { k }, &NoProgress).unwrap();
        let d = local_delaunay(points, &nb, &r.pca.frames).unwrap();
        let cover = delaunay_cover(&d);
        let consistent = cover.iter().filter(|(_, c)| *c == 3).map(|(t, _)| *t).collect();
        (cover, consistent)
    }

    /// ALGORITHMS.md §2.3's oracle in the form that holds. The Delaunay triangulation of points
    /// on a sphere is their convex hull (2n − 4 faces), so every cover triangle can be checked
    /// exactly by brute force. On an evenly spread sample at the default k = 12: every consistent
    /// triangle is a hull face, the consistent part is 99.6% of the cover and edge-manifold, and
    /// its only holes are the nearly cocircular quads (4-edge loops), where the two tangent
    /// planes at the ends of one diagonal choose it and the two at the other ends choose the
    /// other (each of the quad's four triangles is then in exactly two fans). Adding the two hull
    /// triangles of each quad closes it: a closed genus-0 manifold with all 2n − 4 hull faces.
    #[test]
    fn consistent_cover_of_an_even_sphere_is_its_delaunay_triangulation_up_to_cocircular_quads() {
        let points = fibonacci_sphere(4000);
        let (cover, consistent) = sphere_cover(&points, DEFAULT_K);
        let share = consistent.len() as f64 / cover.len() as f64;
        println!("fibonacci 4000: {} cover triangles, {:.2}% consistent", cover.len(), 100.0 * share);
        assert!(share > 0.99, "consistent share {share}");
        assert!(consistent.iter().all(|&t| hull_face_violation(&points, t) <= 1e-12));
        let report =
            crate::mesh::topology_report(&crate::TriMesh { vertices: points.clone(), triangles: consistent.clone() })
                .unwrap();
        assert!(report.edge_manifold, "{report:?}");
        assert_eq!(report.boundary_edges, 4 * report.boundary_loops, "holes are quads: {report:?}");
        let others: Vec<&([u32; 3], u8)> = cover.iter().filter(|(_, c)| *c != 3).collect();
        assert!(others.iter().all(|(_, c)| *c == 2));
        assert_eq!(others.len(), 4 * report.boundary_loops);
        let mut closed = consistent;
        closed.extend(others.iter().map(|(t, _)| *t).filter(|&t| hull_face_violation(&points, t) <= 1e-12));
        assert_eq!(closed.len(), 2 * points.len() - 4);
        let report = crate::mesh::topology_report(&crate::TriMesh { vertices: points, triangles: closed }).unwrap();
        assert!(report.closed && report.edge_manifold && report.vertex_manifold, "{report:?}");
        assert_eq!(report.euler_characteristic, 2);
    }

    /// On a randomly sampled sphere the cover needs more neighbours: with k = 12 a point's 12
    /// nearest neighbours often miss some of its Delaunay neighbours, so fans disagree (73%
    /// consistent, 278 hull faces in no fan); with k = 30 the cover contains every hull face,
    /// 99.0% of it is consistent, and consistent triangles that are not hull faces are rare and
    /// nearly cocircular (measured: 1 of 7961, 4e-5 from the plane at spacing 0.056).
    #[test]
    fn cover_of_a_random_sphere_contains_its_delaunay_triangulation_at_k_30() {
        let points = shapes::sphere(4000, 1.0, 5).points;
        let (cover, consistent) = sphere_cover(&points, 30);
        let share = consistent.len() as f64 / cover.len() as f64;
        let hull_faces = cover.iter().filter(|(t, _)| hull_face_violation(&points, *t) <= 1e-12).count();
        let off_hull: Vec<f64> =
            consistent.iter().map(|&t| hull_face_violation(&points, t)).filter(|&v| v > 1e-12).collect();
        println!(
            "random 4000, k = 30: {:.2}% consistent, {hull_faces} hull faces, off-hull {off_hull:?}",
            100.0 * share
        );
        assert_eq!(hull_faces, 2 * points.len() - 4);
        assert!(share > 0.99, "consistent share {share}");
        assert!(off_hull.len() * 1000 <= consistent.len() && off_hull.iter().all(|&v| v < 1e-3), "{off_hull:?}");
    }

    #[test]
    fn degenerate_neighbourhoods_and_errors() {
        // Collinear points: no triangle, every fan open.
        let line: Vec<Point3> = (0..10).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        let nb = compute(&KdTree::new(&line).unwrap(), Neighbourhood::Knn { k: 4 }, &NoProgress).unwrap();
        let pca = pca_normals(&line, &nb).unwrap();
        let d = local_delaunay(&line, &nb, &pca.frames).unwrap();
        assert!(d.open.iter().all(|&o| o) && d.collinear.iter().all(|&c| c));
        assert!((0..10).all(|i| d.fan(i).count() == 0));
        assert!(matches!(
            local_delaunay(&line, &nb, &pca.frames[..3]),
            Err(LocalDelaunayError::LengthMismatch { points: 10, frames: 3, .. })
        ));
        // Coincident points are left out of the ring.
        let mut dup = shapes::plane_patch(400, 2).points;
        dup.extend(dup.clone());
        let d = structures(&dup, 16);
        for i in 0..d.len() {
            let ring = d.of(i);
            let mut sorted = ring.to_vec();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), ring.len(), "point {i}");
        }
    }
}
