//! Boundary-point detection by the opening-angle criterion (thesis §5.1, Fig. 5.1;
//! ALGORITHMS.md §5.1 and §10).
//!
//! A point's neighbours are projected onto its tangent plane; the largest angle between two
//! consecutive projected directions (wrap-around included) is its **opening angle**. The point is
//! a boundary point when the opening angle exceeds `γ`.
//!
//! Two neighbour sets (see [`Criterion`]):
//! * **Delaunay neighbourhoods** (default): the points joined to `p` in the 2D Delaunay
//!   triangulation of its projected `k` nearest neighbours (`local_delaunay`), already in
//!   counter-clockwise order. Far neighbours hidden behind nearer ones drop out, so an interior
//!   point sees evenly spread directions and a threshold close to π is safe: `γ = 0.9π` flags
//!   0.3% of the interior of a uniformly random sample and every point on a straight boundary
//!   (ALGORITHMS.md §5.1 table).
//! * **Raw kNN** (the PCL / Open3D test): all `k` neighbours, sorted by angle, `γ = π/2`; it needs
//!   `k ≥ 30` to keep interior false positives near 1%, and flags a band about `0.7 R` wide
//!   along every boundary (`R` the neighbourhood radius).
//!
//! **What is guaranteed** (ALGORITHMS.md §10, idealised dense sampling, neighbourhood radius `R`):
//! a straight or convex boundary gives an opening angle of π at every point on it, so it is found
//! for any `γ < π`; a convex corner of interior angle `α` gives `2π − α` (always found), a reflex
//! corner is missed when `α ≥ 2π − γ` (198° at `γ = 0.9π`, 270° at `γ = π/2`); a point on the rim of
//! a circular hole of radius `r` sees `2·arccos(R / 2r)`, so the hole is found when
//! `r > R / (2 cos(γ/2))`: `r > 3.2 R` at `γ = 0.9π` (with the default `k = 16`, `R` is about 2.3
//! mean spacings on an even sample, so holes wider than about 7 spacings in radius), and
//! `r > 0.71 R` at `γ = π/2`. Smaller holes are found in part or not at all.
//! [`hole_radius_bound`] computes the bound.
//!
//! **Second look** (ours, Delaunay criterion only; `second_look`). Real scans are not even
//! samples: rows of a laser scan or of a mesh's vertices are much denser along than across, and
//! sampling density jumps. Both fool a `k`-nearest neighbourhood: all `k` neighbours of a row
//! point may lie on its own row (a "flat" neighbourhood, opening angle near π), and a point on the
//! dense side of a jump sees only the dense side. Every candidate (opening angle above the
//! hysteresis threshold) is therefore measured again, in a tangent plane refitted on its 10
//! nearest neighbours when the normals were estimated (the 16-point plane tilts across thin
//! parts and steep flanks of coarse meshes), on its neighbours plus its reverse
//! neighbours; a flat neighbourhood (spread ratio below [`MIN_SPREAD`]) is enlarged to `2k`, `4k`,
//! … [`MAX_GROWTH`]`·k` (refitting the tangent plane when the normals were estimated); and a
//! remaining gap is probed: the nearest point within [`PROBE_REACH`] reaches, inside a 30° cone
//! about the gap's bisector and within 45° of the tangent plane, that has the candidate within
//! [`PROBE_SEEN`] of its own reach, is added and the star recomputed. On an even sample none of
//! this changes a boundary point (its reverse neighbours lie within the same reach, its half-disc
//! neighbourhood has spread 0.53, and across a real hole nothing sees it), so the guarantees
//! above hold unchanged; the figures it changes are in [`SecondLook`].
//!
//! **Exposure** (`exposed`). Detection flags a band about one to two spacings wide along a
//! noisy boundary. The loop vertices are the exposed points of that band: those touched by an
//! empty tangent-plane disc of radius [`EXPOSURE_ALPHA`] (3.5) times their shortest Delaunay
//! edge, i.e. the α-shape boundary of the local sample. 3.5 was chosen on the synthetic discs
//! with and without noise 0.1 × spacing (tests/boundary.rs): at 3.0 second-row points stay
//! (precision 0.947 on the disc with 4 holes, noise-free), at 4.0 rim points set back between
//! their neighbours go (recall 0.937 on the plain disc with noise); 3.5 gives precision
//! 0.962–0.996 and recall 0.961–0.982 on all seven discs. Scaling by the median edge instead
//! (α 2.5) scores slightly better on these even samples (precision 0.977–0.993) but drops the
//! rim rows of anisotropic mesh grids (recall 0.844 on CGAL's poly2x² + y² patch, 0.969 now).
//! Points on a crease of a folded sheet keep their place ([`EXPOSURE_FLATNESS`]).

use rayon::prelude::*;

use crate::linalg::median;
use crate::local_delaunay::{point_fan, DelaunayNeighbourhoods, StarBuffers};
use crate::neighbourhood::Neighbourhoods;
use crate::normals::pca::point_fit;
use crate::normals::LocalFrame;
use crate::spatial::{KdTree, Neighbour, SpatialIndex};
use crate::types::Point3;

/// Which neighbours the opening angle is measured on.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Criterion {
    /// Delaunay neighbourhoods of the `k` nearest neighbours (module docs).
    Delaunay,
    /// All `k` nearest neighbours (module docs).
    Knn,
}

impl Criterion {
    /// The default threshold for the criterion: `0.9π` (Delaunay) or `π/2` (kNN).
    pub fn default_gamma(self) -> f64 {
        match self {
            Criterion::Delaunay => 0.9 * std::f64::consts::PI,
            Criterion::Knn => std::f64::consts::FRAC_PI_2,
        }
    }

    /// The default neighbourhood size: 16 (Delaunay; the normals' neighbourhood is reused) or 30
    /// (kNN).
    pub fn default_k(self) -> usize {
        match self {
            Criterion::Delaunay => 16,
            Criterion::Knn => 30,
        }
    }
}

/// The smallest circular-hole radius that is guaranteed to be detected with threshold `gamma`
/// and neighbourhood radius `reach` (module docs): `reach / (2 cos(γ/2))`.
pub fn hole_radius_bound(reach: f64, gamma: f64) -> f64 {
    reach / (2.0 * (gamma / 2.0).cos())
}

/// Largest angular gap (radians) between consecutive directions `angles` taken in the cyclic
/// order given (`sorted`: already sorted counter-clockwise; otherwise they are sorted here).
/// Fewer than two directions give 2π.
fn largest_gap(angles: &mut [f64], sorted: bool) -> f64 {
    widest_gap(angles, sorted).gap
}

/// The largest gap of [`largest_gap`] and the direction of its bisector (for fewer than two
/// directions: 2π, opposite the only direction, or 0).
fn widest_gap(angles: &mut [f64], sorted: bool) -> Gap {
    if angles.len() < 2 {
        return Gap { gap: std::f64::consts::TAU, bisector: angles.first().map_or(0.0, |a| a + std::f64::consts::PI) };
    }
    if !sorted {
        angles.sort_unstable_by(f64::total_cmp);
    }
    let (mut gap, mut bisector) = (0.0f64, 0.0);
    let last = angles.len() - 1;
    for i in 0..=last {
        let d = (angles[(i + 1) % angles.len()] - angles[i]).rem_euclid(std::f64::consts::TAU);
        // The step from the last direction back to the first closes the turn: when every
        // direction is the same, it is the whole turn that is open.
        let d = if d == 0.0 && i == last { std::f64::consts::TAU } else { d };
        if d > gap {
            gap = d;
            bisector = angles[i] + 0.5 * d;
        }
    }
    Gap { gap, bisector }
}

/// The opening angle of every point (radians, in `[0, 2π]`) over the given neighbour lists
/// (ccw Delaunay neighbourhoods, or raw kNN rows that are sorted by angle here), projected onto
/// each point's tangent plane `frames[i]`.
pub(crate) fn opening_angles(points: &[Point3], frames: &[LocalFrame], neighbours: NeighbourLists<'_>) -> Vec<f64> {
    (0..points.len())
        .into_par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |angles: &mut Vec<f64>, i| {
            let (list, sorted) = match neighbours {
                NeighbourLists::Delaunay(d) => (d.of(i), true),
                NeighbourLists::Knn(nb) => (nb.of(i), false),
            };
            let p = points[i];
            let f = frames[i];
            angles.clear();
            angles.extend(list.iter().filter(|&&j| j as usize != i).filter_map(|&j| direction(points, p, &f, j)));
            largest_gap(angles, sorted)
        })
        .collect()
}

/// Boundary flags with hysteresis: points whose opening angle exceeds `gamma` are boundary
/// points, and so is every point above `low` that is joined to one through a chain of such points
/// along the neighbour lists.
pub(crate) fn hysteresis(angles: &[f64], gamma: f64, low: f64, lists: NeighbourLists<'_>) -> Vec<bool> {
    let mut flag: Vec<bool> = angles.iter().map(|&a| a > gamma).collect();
    if low >= gamma {
        return flag;
    }
    let mut stack: Vec<u32> = (0..angles.len() as u32).filter(|&i| flag[i as usize]).collect();
    while let Some(i) = stack.pop() {
        let list = match lists {
            NeighbourLists::Delaunay(d) => d.of(i as usize),
            NeighbourLists::Knn(nb) => nb.of(i as usize),
        };
        for &j in list {
            if !flag[j as usize] && angles[j as usize] > low {
                flag[j as usize] = true;
                stack.push(j);
            }
        }
    }
    flag
}

/// The neighbour lists [`opening_angles`] measures on.
#[derive(Clone, Copy, Debug)]
pub(crate) enum NeighbourLists<'a> {
    /// Counter-clockwise Delaunay neighbourhoods.
    Delaunay(&'a DelaunayNeighbourhoods),
    /// Raw kNN rows.
    Knn(&'a Neighbourhoods),
}

/// Smallest spread ratio `√(μ_min / μ_max)` of a neighbourhood's projected positions (2D
/// covariance eigenvalues `μ`) that counts as surrounding the point: a half disc gives 0.53, a
/// quarter disc 0.73, a 30° wedge about 0.3, the rows of an anisotropic sample (all `k`
/// neighbours on the point's own row) nearly 0.
pub const MIN_SPREAD: f64 = 0.25;
/// The second look enlarges a flat neighbourhood to at most this many times `k`.
pub const MAX_GROWTH: usize = 8;
/// The gap probe searches this many times the point's reach `R_p` (its `k`-th neighbour).
pub const PROBE_REACH: f64 = 8.0;
/// A probed point `q` sees `p` when `|pq|` is at most this many times `q`'s own reach.
pub const PROBE_SEEN: f64 = 1.5;
/// The probe's cone: within 30° of the gap's bisector (cos² 30° = 0.75).
const PROBE_COS2: f64 = 0.75;
/// Probes per candidate at most (each adds one point to its neighbourhood).
const MAX_PROBES: usize = 4;
/// With estimated normals, a candidate's tangent plane is refitted on its this many nearest
/// neighbours: the `k`-point fit of the normals (k = 16, chosen so that orientation propagates
/// well) reaches across thin parts and steep flanks of coarse meshes and tilts there, which makes
/// interior points look open. Measured on the vertex clouds of the 49 development-set meshes
/// (benches/eval_boundary_real.py --set all, estimated normals): 26 meet their targets with the
/// 16-point plane, 26 / 27 / 28 / 27 with 6 / 8 / 10 / 12 points; the synthetic discs of
/// tests/boundary.rs score the same with all of them.
const CANDIDATE_FIT: usize = 10;

/// What `second_look` did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct SecondLook {
    /// Candidates looked at again (opening angle above the hysteresis threshold).
    pub candidates: usize,
    /// Candidates whose neighbourhood gained reverse neighbours.
    pub with_reverse: usize,
    /// Candidates whose flat neighbourhood was enlarged.
    pub enlarged: usize,
    /// Candidates whose gap held a point that sees them (added by the probe).
    pub probed: usize,
    /// Candidates whose opening angle fell to the threshold or below (no longer boundary points).
    pub cleared: usize,
}

/// Second look at the candidates (ours; module docs): every point whose opening angle exceeds
/// `low` is measured again on its `k` nearest neighbours **plus its reverse neighbours** (the
/// points that have it among their own `k` nearest: across a jump in sampling density the sparse
/// side's points see the dense edge, while the dense edge's `k` nearest all lie on the dense
/// side), and, when those neighbours are **flat** (spread ratio below [`MIN_SPREAD`]: the
/// point's own row of an anisotropic sample), on the `2k`, `4k`, … up to [`MAX_GROWTH`]`·k`
/// nearest until they are not (with a PCA frame of the enlarged set when `refit`, i.e. the
/// normals were estimated; otherwise, when `refit`, a frame of the [`CANDIDATE_FIT`] nearest).
/// `angles` are updated in place.
///
/// On an even sample a boundary point's reverse neighbours lie within about the same reach `R`
/// and its neighbourhood is a half disc (spread 0.53), so the hole bound of the module docs is
/// unchanged; only rows of an anisotropic sample see farther.
#[allow(clippy::too_many_arguments)]
pub(crate) fn second_look(
    points: &[Point3],
    tree: &KdTree,
    nb: &Neighbourhoods,
    frames: &[LocalFrame],
    refit: bool,
    angles: &mut [f64],
    gamma: f64,
    low: f64,
) -> SecondLook {
    let n = points.len();
    let candidate: Vec<bool> = angles.iter().map(|&a| a > low).collect();
    let ids: Vec<u32> = (0..n as u32).filter(|&i| candidate[i as usize]).collect();
    // Reverse neighbours of the candidates: pairs (candidate, point that lists it), sorted.
    let mut reverse: Vec<(u32, u32)> = (0..n as u32)
        .into_par_iter()
        .with_min_len(4096)
        .flat_map_iter(|j| {
            let candidate = &candidate;
            nb.of(j as usize).iter().filter(move |&&i| candidate[i as usize]).map(move |&i| (i, j))
        })
        .collect();
    reverse.par_sort_unstable();
    let k = nb.of(ids.first().map_or(0, |&i| i as usize)).len().max(1);
    let results: Vec<(f64, bool, bool, bool)> = ids
        .par_iter()
        .map_init(
            || (Vec::<u32>::new(), Vec::<Neighbour>::new(), StarBuffers::default(), Vec::<u32>::new(), Vec::new()),
            |(list, found, buffers, star, dirs), &i| {
                let iu = i as usize;
                let mut frame = frames[iu];
                let row = nb.of(iu);
                if refit && row.len() > CANDIDATE_FIT {
                    frame = point_fit(points, iu, &row[..CANDIDATE_FIT]).1;
                }
                list.clear();
                list.extend_from_slice(row);
                let mut enlarged = false;
                let mut size = list.len();
                while spread(points, iu, list, &frame) < MIN_SPREAD && size < MAX_GROWTH * k && size + 1 < n {
                    size = (2 * size).min(MAX_GROWTH * k).min(n - 1);
                    tree.knn(points[iu], size, f64::INFINITY, Some(i), found);
                    list.clear();
                    list.extend(found.iter().map(|f| f.index));
                    if refit {
                        frame = point_fit(points, iu, list).1;
                    }
                    enlarged = true;
                }
                let from = reverse.partition_point(|&(c, _)| c < i);
                let to = reverse.partition_point(|&(c, _)| c <= i);
                let before = list.len();
                list.extend(reverse[from..to].iter().map(|&(_, j)| j));
                list.sort_unstable();
                list.dedup();
                let with_reverse = list.len() > before;
                let p = points[iu];
                let normal = frame.tangent1.cross(frame.tangent2);
                let reach_p = nb.distances_of(iu).last().copied().unwrap_or(0.0);
                let mut angle = star_gap(points, iu, list, &frame, buffers, star, dirs);
                let mut probed = false;
                for _ in 0..MAX_PROBES {
                    if angle.gap <= low || reach_p == 0.0 {
                        break;
                    }
                    // Probe the middle of the gap: the nearest point within 30° of its bisector
                    // (and within 45° of the tangent plane) that has p within 1.5 times its reach.
                    let g = frame.tangent1 * angle.bisector.cos() + frame.tangent2 * angle.bisector.sin();
                    let hit = tree.nearest_where(p, PROBE_REACH * reach_p, |j| {
                        let ju = j as usize;
                        if ju == iu {
                            return false;
                        }
                        let d = points[ju] - p;
                        let h = d.dot(normal);
                        let along = d.dot(g);
                        let planar2 = d.length_squared() - h * h;
                        along > 0.0
                            && along * along >= PROBE_COS2 * planar2
                            && h * h <= planar2
                            && d.length() <= PROBE_SEEN * nb.distances_of(ju).last().copied().unwrap_or(0.0)
                    });
                    let Some(hit) = hit else { break };
                    list.push(hit.index);
                    probed = true;
                    angle = star_gap(points, iu, list, &frame, buffers, star, dirs);
                }
                (angle.gap, with_reverse, enlarged, probed)
            },
        )
        .collect();
    let mut counts = SecondLook { candidates: ids.len(), ..SecondLook::default() };
    for (&i, (angle, with_reverse, enlarged, probed)) in ids.iter().zip(results) {
        counts.with_reverse += usize::from(with_reverse);
        counts.enlarged += usize::from(enlarged);
        counts.probed += usize::from(probed);
        if angles[i as usize] > gamma && angle <= gamma {
            counts.cleared += 1;
        }
        angles[i as usize] = angle;
    }
    counts
}

/// The largest gap of a star and the direction (radians, in the frame) of its bisector.
struct Gap {
    gap: f64,
    bisector: f64,
}

/// The Delaunay star of point `i` among `list` and its largest gap (`star`, `dirs`: buffers).
fn star_gap(
    points: &[Point3],
    i: usize,
    list: &[u32],
    frame: &LocalFrame,
    buffers: &mut StarBuffers,
    star: &mut Vec<u32>,
    dirs: &mut Vec<f64>,
) -> Gap {
    star.clear();
    point_fan(points, i, list, frame, buffers, star);
    let p = points[i];
    dirs.clear();
    dirs.extend(star.iter().filter_map(|&j| direction(points, p, frame, j)));
    widest_gap(dirs, true)
}

/// The direction (radians, in `frame`) from `p` to point `j` projected onto the tangent plane;
/// `None` when the projection is `p` itself.
fn direction(points: &[Point3], p: Point3, frame: &LocalFrame, j: u32) -> Option<f64> {
    let d = points[j as usize] - p;
    let (x, y) = (d.dot(frame.tangent1), d.dot(frame.tangent2));
    (x != 0.0 || y != 0.0).then(|| y.atan2(x))
}

/// Spread ratio `√(μ_min / μ_max)` of the projections of `list` onto `frame` (0 for fewer than
/// two distinct projections).
fn spread(points: &[Point3], i: usize, list: &[u32], frame: &LocalFrame) -> f64 {
    let p = points[i];
    let m = list.len() as f64;
    if list.len() < 2 {
        return 0.0;
    }
    let (mut sx, mut sy) = (0.0, 0.0);
    let proj: Vec<(f64, f64)> = list
        .iter()
        .map(|&j| {
            let d = points[j as usize] - p;
            let q = (d.dot(frame.tangent1), d.dot(frame.tangent2));
            sx += q.0;
            sy += q.1;
            q
        })
        .collect();
    let (mx, my) = (sx / m, sy / m);
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for (x, y) in proj {
        let (dx, dy) = (x - mx, y - my);
        a += dx * dx;
        b += dx * dy;
        c += dy * dy;
    }
    let half_trace = 0.5 * (a + c);
    let root = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (big, small) = (half_trace + root, (half_trace - root).max(0.0));
    if big <= 0.0 {
        0.0
    } else {
        (small / big).sqrt()
    }
}

/// Empty-disc radius, in shortest star-edge lengths, from which a point counts as exposed
/// (`exposed`).
pub const EXPOSURE_ALPHA: f64 = 3.5;
/// A star whose neighbours leave the tangent plane by more than this many median star-edge
/// lengths is not flat (a crease or fold); `exposed` keeps its point.
pub const EXPOSURE_FLATNESS: f64 = 0.5;

/// Whether point `i` is **exposed** (an α-shape boundary point of its own neighbourhood): in its
/// tangent plane, some disc of radius at least [`EXPOSURE_ALPHA`] times the length of its
/// shortest Delaunay star edge touches it and holds none of its neighbours. The largest such
/// empty disc is the farthest vertex of its Voronoi cell, i.e. the largest circumradius of its
/// fan triangles, and unbounded for an open fan. An outermost-row point is exposed (an open fan,
/// or on a hole's rim a fan triangle across the hole whose circumcircle is about the hole); a
/// point of the second row is not (its empty discs are about one spacing wide), nor is a rim
/// point set back by more than about a seventh of its shortest edge from the chord of its two rim
/// neighbours (circumradius `c²/2δ` for neighbours at `c` and set-back `δ`). The shortest edge,
/// not the median, is the scale so that a rim sampled more densely along than across (a mesh
/// grid's rows) still counts as exposed; a star that is not flat ([`EXPOSURE_FLATNESS`]: a point
/// on a crease of a folded sheet, where one tangent plane is wrong) is kept.
pub(crate) fn exposed(points: &[Point3], frames: &[LocalFrame], d: &DelaunayNeighbourhoods, i: usize) -> bool {
    if d.open[i] {
        return true;
    }
    let p = points[i];
    let f = frames[i];
    let project = |j: u32| {
        let v = points[j as usize] - p;
        (v.dot(f.tangent1), v.dot(f.tangent2))
    };
    let mut lengths: Vec<f64> = d.of(i).iter().map(|&j| points[j as usize].distance(p)).collect();
    let Some(median) = median(&mut lengths) else {
        return true;
    };
    let shortest = lengths.iter().copied().fold(f64::INFINITY, f64::min);
    let normal = f.tangent1.cross(f.tangent2);
    let off_plane = d.of(i).iter().map(|&j| (points[j as usize] - p).dot(normal).abs()).fold(0.0, f64::max);
    if off_plane > EXPOSURE_FLATNESS * median {
        // A crease or a fold: one tangent plane does not describe the star, keep the point.
        return true;
    }
    let alpha = EXPOSURE_ALPHA * shortest;
    d.fan(i).any(|[_, a, b]| {
        let (ax, ay) = project(a);
        let (bx, by) = project(b);
        let cross = (ax * by - ay * bx).abs();
        let (la, lb, lab) =
            ((ax * ax + ay * ay).sqrt(), (bx * bx + by * by).sqrt(), ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt());
        // Circumradius |a||b||a − b| / (2 |a × b|) >= alpha, without dividing.
        la * lb * lab >= 2.0 * alpha * cross
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn gaps_of_known_direction_sets() {
        let mut four = [0.0, PI / 2.0, PI, -PI / 2.0];
        assert!((largest_gap(&mut four, false) - PI / 2.0).abs() < 1e-12);
        let mut half = [0.0, 0.5, 1.0, PI];
        assert!((largest_gap(&mut half, false) - PI).abs() < 1e-12);
        assert_eq!(largest_gap(&mut [1.0], true), 2.0 * PI);
        // Counter-clockwise input is not re-sorted: the wrap-around gap counts.
        let mut ccw = [3.0, -3.0, -1.0, 1.0];
        let g = largest_gap(&mut ccw, true);
        assert!((g - 2.0).abs() < 1e-12, "{g}");
        // All neighbours in one direction (duplicates along a ray): the whole turn is open.
        assert_eq!(largest_gap(&mut [0.5, 0.5, 0.5], false), 2.0 * PI);
        assert_eq!(largest_gap(&mut [0.5, 0.5], true), 2.0 * PI);
    }

    #[test]
    fn hole_bound_matches_the_appendix() {
        assert!((hole_radius_bound(1.0, PI / 2.0) - 1.0 / 2f64.sqrt()).abs() < 1e-12);
        assert!((hole_radius_bound(1.0, 0.9 * PI) - 3.196).abs() < 1e-3);
    }
}
