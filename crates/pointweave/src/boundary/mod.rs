//! Boundary points and closed, ordered boundary loops of point clouds (thesis chapter 5 and
//! appendix A; ALGORITHMS.md §5 and §10).
//!
//! [`boundary_loops`] runs the whole pipeline:
//! 1. **Normals and frames**: given normals (from the file; all finite and non-zero) are used as
//!    they are, with any tangent basis as the frame (the peers, too, take the file's normals);
//!    otherwise PCA normals on the `k` nearest neighbours, oriented by the minimum-spanning-tree
//!    propagation (`normals::estimate_normals`), which is most of the time at 1M points.
//! 2. **Detection** ([`detect`]): the opening-angle criterion, by default on the Delaunay
//!    neighbourhoods of the same `k` neighbours with `γ = 0.9π` (what that guarantees for holes and
//!    corners is in [`detect`]'s docs).
//! 3. **Loops** ([`loops`]): `G_k(B)`, its Gabriel subgraph, inner-edge removal, spur removal and
//!    the optimization step, then the Hamiltonian circuit of each component's main block by the 1D
//!    barycentric map, or a chain ordered by the same map and closed only when its ends meet.
//! 4. **One side** ([`sidedness`], ours): a loop or chain with the surface on both sides (two-sided
//!    vertices, or along a fold of the surface) is rejected and counted.
//! 5. **Classification** ([`classify`]): orientation (surface on the left), outer or hole, and
//!    simplicity; each loop gets a [`BoundaryLoop::confidence`] built from its diagnostics.
//!
//! **Exact duplicates** (the same position more than once, common in merged scans) run as one
//! point: the stage works on the distinct positions (neighbours recomputed among them, normals
//! kept), a loop visits a position once, by its first copy, and `boundary_points` / `detected`
//! list every copy. Left in, a copy at distance 0 empties the opening-angle test of its twin and
//! splits the boundary graph (a disc with 10% duplicates gave one open chain instead of a loop).
//!
//! Indices in the result refer to the input points. The result does not depend on the thread
//! count; under a permutation of the input the loops are the same as cyclic sets (ties between
//! exactly equal distances are broken by index, which can change them).

pub mod classify;
pub mod detect;
pub mod loops;
pub mod sidedness;

use std::time::Instant;

pub use detect::{hole_radius_bound, Criterion};
pub use loops::{LoopMethod, LoopParams};

use crate::local_delaunay::LocalDelaunayError;
use crate::mesh::{weld_map, WeldRule};
use crate::neighbourhood::Neighbourhoods;
use crate::normals::NormalsError;
use crate::progress::Progress;
use crate::surface::SurfaceSample;
use crate::types::{Point3, TriMesh, Vector3};

/// Options of [`boundary_loops`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoundaryParams {
    /// Neighbour set of the opening angle. Default [`Criterion::Delaunay`].
    pub criterion: Criterion,
    /// Neighbours per point (normals and detection). `None`: the criterion's default (16 for
    /// Delaunay, 30 for kNN).
    pub k: Option<usize>,
    /// Opening-angle threshold in radians. `None`: the criterion's default (0.9π, π/2).
    pub gamma: Option<f64>,
    /// Hysteresis threshold in radians: a point whose opening angle exceeds this is also a
    /// boundary point when a chain of such points joins it to one above `gamma` (concave rims,
    /// such as holes, open less than π, and jitter or noise lowers the angle further). `None`:
    /// `0.75π` for Delaunay, `gamma` (no hysteresis) for kNN.
    pub gamma_low: Option<f64>,
    /// Only detect: no loops (`boundary_points` are then the detected points).
    pub detect_only: bool,
    /// Loop extraction options.
    pub loops: LoopParams,
}

impl Default for BoundaryParams {
    fn default() -> Self {
        BoundaryParams {
            criterion: Criterion::Delaunay,
            k: None,
            gamma: None,
            gamma_low: None,
            detect_only: false,
            loops: LoopParams::default(),
        }
    }
}

/// Why the boundary could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BoundaryError {
    /// A coordinate is NaN or infinite.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// The point.
        point: usize,
    },
    /// Too few points for the neighbourhoods.
    #[error("boundary detection with k = {k} needs more than {k} points, got {points} (a smaller --k needs fewer; at least 4 points are needed with k = 3)")]
    TooFewPoints {
        /// Number of points.
        points: usize,
        /// The neighbourhood size.
        k: usize,
    },
    /// A parameter is out of range.
    #[error("{0}")]
    InvalidParameter(String),
    /// Normals were given, but not one per point.
    #[error("{normals} normals for {points} points")]
    NormalCount {
        /// Number of points.
        points: usize,
        /// Number of normals.
        normals: usize,
    },
    /// Normal estimation failed.
    #[error("normals: {0}")]
    Normals(#[from] NormalsError),
    /// The local Delaunay neighbourhoods failed.
    #[error("local Delaunay neighbourhoods: {0}")]
    LocalDelaunay(#[from] LocalDelaunayError),
}

/// Outer boundary, hole, or an open chain (see [`classify`] for the rule).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LoopKind {
    /// The closed loop that encloses all others (disc-like clouds).
    Outer,
    /// Any other closed loop.
    Hole,
    /// A chain that could not be closed.
    Open,
}

/// One boundary loop (or open chain).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BoundaryLoop {
    /// Input indices in order along the loop (the first is not repeated at the end).
    pub indices: Vec<u32>,
    /// Whether the loop is closed.
    pub closed: bool,
    /// Outer, hole or open.
    pub kind: LoopKind,
    /// Length of the polygon (closing edge included when closed).
    pub length: f64,
    /// How it was obtained.
    pub method: LoopMethod,
    /// Points of its graph component left out of the loop (band points, spurs).
    pub left_out: usize,
    /// Steps between consecutive indices that are not edges of the boundary graph (counted before
    /// the last vertex filters, so an estimate; at most the number of steps).
    pub non_edges: usize,
    /// Crossing pairs of edges in the projection onto the loop's plane (0 for a simple loop).
    pub crossings: usize,
    /// Share of the loop's vertices whose local surface lies on the loop's left (after the
    /// orientation vote; 1 when all agree).
    pub side_agreement: f64,
    /// `side_agreement × (1 − non_edges / steps)`, halved if the loop is not simple and again if it
    /// is open: near 1 for a clean loop.
    pub confidence: f64,
}

/// Result of [`boundary_loops`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct BoundaryResult {
    /// The boundary points: the vertices of the loops and chains (input indices, ascending).
    /// Detected points that the loop stage left out (the inner rows of a band, spurs, small
    /// pieces) are interior points, as in the thesis's optimization step.
    pub boundary_points: Vec<u32>,
    /// The points the opening-angle criterion flagged (input indices, ascending).
    pub detected: Vec<u32>,
    /// Loops and chains, outer first, then by decreasing length.
    pub loops: Vec<BoundaryLoop>,
    /// The neighbourhood size used.
    pub k: usize,
    /// The threshold used (radians).
    pub gamma: f64,
    /// The hysteresis threshold used (radians).
    pub gamma_low: f64,
    /// Median distance to the `k`-th neighbour (the `R` of the hole bound).
    pub median_reach: f64,
    /// Smallest hole radius guaranteed to be found at the median reach ([`hole_radius_bound`]).
    pub guaranteed_hole_radius: f64,
    /// What the detection's second look did (`detect::second_look`).
    pub second_look: detect::SecondLook,
    /// Counts of the graph stages.
    pub graph: loops::GraphCounts,
    /// Loops and chains rejected because the surface lies on both of their sides
    /// ([`sidedness`]).
    pub rejected: sidedness::Rejected,
    /// Wall time per stage in seconds: normals, detection, loops, classification.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

/// Default hysteresis threshold of the Delaunay criterion ([`BoundaryParams::gamma_low`]).
pub const DEFAULT_GAMMA_LOW: f64 = 0.75 * std::f64::consts::PI;

fn resolve(points: &[Point3], params: &BoundaryParams) -> Result<(usize, f64), BoundaryError> {
    if let Some(point) = crate::types::first_non_finite(points) {
        return Err(BoundaryError::NonFinite { point });
    }
    let k = params.k.unwrap_or_else(|| params.criterion.default_k());
    let gamma = params.gamma.unwrap_or_else(|| params.criterion.default_gamma());
    if k < 3 {
        return Err(BoundaryError::InvalidParameter(format!("k must be at least 3, got {k}")));
    }
    if !(gamma > 0.0 && gamma < std::f64::consts::TAU) {
        return Err(BoundaryError::InvalidParameter(format!("gamma must be in (0, 2π) radians, got {gamma}")));
    }
    if params.loops.k == 0 {
        return Err(BoundaryError::InvalidParameter("the loop graph's k must be at least 1".into()));
    }
    if points.len() <= k {
        return Err(BoundaryError::TooFewPoints { points: points.len(), k });
    }
    Ok((k, gamma))
}

/// The boundary points and the ordered boundary loops of `points` (module docs). `normals`, if
/// given and all finite and non-zero, are used instead of estimated ones (otherwise they only
/// decide the signs of the estimate, and so the loops' orientation).
///
/// # Errors
/// [`BoundaryError`]: non-finite coordinates, too few points, bad parameters or normal count,
/// and the errors of normal estimation (e.g. all points identical or collinear).
pub fn boundary_loops(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    params: &BoundaryParams,
    progress: &dyn Progress,
) -> Result<BoundaryResult, BoundaryError> {
    let (k, _) = resolve(points, params)?;
    if let Some(given) = normals {
        if given.len() != points.len() {
            return Err(BoundaryError::NormalCount { points: points.len(), normals: given.len() });
        }
    }
    let sample = SurfaceSample::build(points, normals, k, progress)?;
    boundary_loops_on(&sample, params)
}

/// [`boundary_loops`] on a sample built already (its `k` replaces `params.k`): the meshless
/// triangulation runs the boundary stage on the neighbourhoods and normals it uses itself.
///
/// # Errors
/// As [`boundary_loops`] (bad parameters, too few points).
pub fn boundary_loops_on(sample: &SurfaceSample, params: &BoundaryParams) -> Result<BoundaryResult, BoundaryError> {
    resolve(sample.points(), &BoundaryParams { k: Some(sample.k), ..*params })?;
    // Exact duplicates: the stage runs on the distinct positions (module docs).
    let cloud = TriMesh { vertices: sample.points().to_vec(), triangles: Vec::new() };
    let (new_index, kept) = weld_map(&cloud, WeldRule::Exact);
    if kept.len() == new_index.len() {
        return boundary_loops_distinct(sample, params);
    }
    let clock = Instant::now();
    let distinct = sample.restricted(&kept, &crate::progress::NoProgress)?;
    let mut r = boundary_loops_distinct(&distinct, params)?;
    r.stage_seconds.insert(1, ("duplicates", clock.elapsed().as_secs_f64()));
    // Loops visit each position once, by its first copy; the point lists name every copy.
    for l in &mut r.loops {
        for i in &mut l.indices {
            *i = kept[*i as usize];
        }
    }
    let every_copy = |ids: &[u32]| -> Vec<u32> {
        let mut flagged = vec![false; kept.len()];
        for &i in ids {
            flagged[i as usize] = true;
        }
        (0..new_index.len() as u32).filter(|&i| flagged[new_index[i as usize] as usize]).collect()
    };
    r.boundary_points = every_copy(&r.boundary_points);
    r.detected = every_copy(&r.detected);
    Ok(r)
}

/// [`boundary_loops_on`] on a sample without exact duplicates.
fn boundary_loops_distinct(sample: &SurfaceSample, params: &BoundaryParams) -> Result<BoundaryResult, BoundaryError> {
    let points = sample.points();
    let (k, gamma) = resolve(points, &BoundaryParams { k: Some(sample.k), ..*params })?;
    let mut stage_seconds = vec![("normals", sample.seconds)];
    let mut clock = Instant::now();
    let mut lap = |name: &'static str| {
        stage_seconds.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let tree = &sample.tree;
    let (n, frames, nb) = (&sample.normals, &sample.frames, &sample.neighbourhoods);
    let delaunay = match params.criterion {
        Criterion::Delaunay => Some(sample.delaunay()?),
        Criterion::Knn => None,
    };
    let lists = match &delaunay {
        Some(d) => detect::NeighbourLists::Delaunay(d),
        None => detect::NeighbourLists::Knn(nb),
    };
    let mut angles = detect::opening_angles(points, frames, lists);
    let low = params.gamma_low.unwrap_or(match params.criterion {
        Criterion::Delaunay => DEFAULT_GAMMA_LOW.min(gamma),
        Criterion::Knn => gamma,
    });
    let second_look = match params.criterion {
        Criterion::Delaunay => {
            detect::second_look(points, tree, nb, frames, !sample.normals_given, &mut angles, gamma, low)
        }
        Criterion::Knn => detect::SecondLook::default(),
    };
    let is_boundary = detect::hysteresis(&angles, gamma, low, lists);
    let boundary_points: Vec<u32> = (0..points.len() as u32).filter(|&i| is_boundary[i as usize]).collect();
    let median_reach = median_reach(nb);
    lap("detection");
    if params.detect_only {
        return Ok(BoundaryResult {
            detected: boundary_points.clone(),
            boundary_points,
            loops: Vec::new(),
            k,
            gamma,
            gamma_low: low,
            median_reach,
            guaranteed_hole_radius: hole_radius_bound(median_reach, gamma),
            second_look,
            graph: loops::GraphCounts::default(),
            rejected: sidedness::Rejected::default(),
            stage_seconds,
        });
    }
    let b: Vec<Point3> = boundary_points.iter().map(|&i| points[i as usize]).collect();
    let bn: Vec<Vector3> = boundary_points.iter().map(|&i| n[i as usize]).collect();
    let (mut raw, mut graph) = loops::extract(&b, &bn, &boundary_points, tree, nb, &is_boundary, &params.loops);
    if let Some(d) = &delaunay {
        // Loop vertices are the exposed points (the outermost row; detect::exposed).
        raw.retain_mut(|r| {
            let before = r.vertices.len();
            r.vertices.retain(|&v| detect::exposed(points, frames, d, boundary_points[v as usize] as usize));
            r.left_out += before - r.vertices.len();
            graph.unexposed += before - r.vertices.len();
            let keep = r.vertices.len() >= params.loops.min_points.max(3);
            graph.small_components += usize::from(!keep);
            keep
        });
    }
    let (raw, cuts, dropped) = loops::split_jumps(raw, &b, params.loops.close_factor, params.loops.min_points.max(3));
    graph.chain_cuts = cuts;
    graph.small_components += dropped;
    // A boundary has the surface on one side (folds and loops across the surface go).
    let (raw, rejected) = sidedness::one_sided(points, n, nb, &boundary_points, raw);
    lap("loops");
    let mut result_loops = finish_loops(points, n, nb, &is_boundary, &boundary_points, raw);
    sort_loops(&mut result_loops);
    let detected = boundary_points;
    let mut boundary_points: Vec<u32> = result_loops.iter().flat_map(|l| l.indices.iter().copied()).collect();
    boundary_points.sort_unstable();
    boundary_points.dedup();
    lap("classification");
    Ok(BoundaryResult {
        boundary_points,
        detected,
        loops: result_loops,
        k,
        gamma,
        gamma_low: low,
        median_reach,
        guaranteed_hole_radius: hole_radius_bound(median_reach, gamma),
        second_look,
        graph,
        rejected,
        stage_seconds,
    })
}

fn median_reach(nb: &Neighbourhoods) -> f64 {
    let mut reach: Vec<f64> = (0..nb.len()).filter_map(|i| nb.distances_of(i).last().copied()).collect();
    crate::linalg::median(&mut reach).unwrap_or(0.0)
}

/// Orientation, kind, length and diagnostics of every raw loop (see [`classify`]).
fn finish_loops(
    points: &[Point3],
    normals: &[Vector3],
    nb: &Neighbourhoods,
    is_boundary: &[bool],
    b_ids: &[u32],
    raw: Vec<loops::RawLoop>,
) -> Vec<BoundaryLoop> {
    let mut out: Vec<BoundaryLoop> = raw
        .into_iter()
        .map(|r| {
            let mut indices: Vec<u32> = r.vertices.iter().map(|&v| b_ids[v as usize]).collect();
            let m = indices.len();
            // Orientation vote: the surface should lie on the left of the direction of travel.
            let mut votes = [0usize; 2];
            for i in 0..m {
                if !r.closed && (i == 0 || i + 1 == m) {
                    continue;
                }
                let (u, v, w) = (indices[(i + m - 1) % m], indices[i], indices[(i + 1) % m]);
                let inner: Vec<Point3> = nb
                    .of(v as usize)
                    .iter()
                    .filter(|&&j| !is_boundary[j as usize])
                    .map(|&j| points[j as usize])
                    .collect();
                if inner.is_empty() {
                    continue;
                }
                let c = inner.iter().copied().sum::<Point3>() / inner.len() as f64;
                let pv = points[v as usize];
                let left = normals[v as usize].cross(points[w as usize] - points[u as usize]);
                votes[usize::from(left.dot(c - pv) < 0.0)] += 1;
            }
            if votes[1] > votes[0] {
                indices.reverse();
                votes.swap(0, 1);
            }
            let side_agreement =
                if votes[0] + votes[1] == 0 { 1.0 } else { votes[0] as f64 / (votes[0] + votes[1]) as f64 };
            let steps = if r.closed { m } else { m.saturating_sub(1) };
            let length: f64 =
                (0..steps).map(|i| points[indices[i] as usize].distance(points[indices[(i + 1) % m] as usize])).sum();
            let basis = classify::plane_basis(indices.iter().map(|&i| points[i as usize]));
            let poly: Vec<[f64; 2]> = indices.iter().map(|&i| classify::project(points[i as usize], &basis)).collect();
            let crossings = if r.closed { classify::crossings(&poly) } else { 0 };
            // Counted on the loop before thinning and the exposure filter, which drop vertices:
            // at most the final loop's steps (a fuzz finding had 10 of 9).
            let non_edges = r.non_edges.min(steps);
            let mut confidence = side_agreement * (1.0 - non_edges as f64 / steps.max(1) as f64);
            if crossings > 0 {
                confidence *= 0.5;
            }
            if !r.closed {
                confidence *= 0.5;
            }
            BoundaryLoop {
                indices,
                closed: r.closed,
                kind: if r.closed { LoopKind::Hole } else { LoopKind::Open },
                length,
                method: r.method,
                left_out: r.left_out,
                non_edges,
                crossings,
                side_agreement,
                confidence,
            }
        })
        .collect();
    // The outer loop: in the projection onto the cloud's plane, the closed loop of largest area
    // that encloses every vertex of every other loop.
    let basis = classify::plane_basis(points.iter().copied());
    let polys: Vec<Vec<[f64; 2]>> = out
        .iter()
        .map(|l| l.indices.iter().map(|&i| classify::project(points[i as usize], &basis)).collect())
        .collect();
    let mut best: Option<(usize, f64)> = None;
    for (a, l) in out.iter().enumerate() {
        if !l.closed || polys[a].len() < 3 {
            continue;
        }
        let encloses = (0..out.len()).filter(|&o| o != a).all(|o| {
            let step = (polys[o].len() / 64).max(1);
            polys[o].iter().step_by(step).all(|&q| classify::inside(&polys[a], q))
        });
        let area = classify::signed_area(&polys[a]).abs();
        if encloses && best.is_none_or(|(_, ba)| area > ba) {
            best = Some((a, area));
        }
    }
    if let Some((a, _)) = best {
        out[a].kind = LoopKind::Outer;
    }
    out
}

/// Outer first, then closed before open, then by decreasing length (ties: smallest first index).
fn sort_loops(loops: &mut [BoundaryLoop]) {
    loops.sort_by(|x, y| {
        (y.kind == LoopKind::Outer)
            .cmp(&(x.kind == LoopKind::Outer))
            .then(y.closed.cmp(&x.closed))
            .then(y.length.total_cmp(&x.length))
            .then(x.indices.iter().min().cmp(&y.indices.iter().min()))
    });
}
