//! Polygonal curve reconstruction (thesis §3.6.2; ALGORITHMS.md §3.6.2): orders unorganized
//! points sampled, with noise, from one open curve in 2D or 3D, by the one-dimensional convex
//! combination map.
//!
//! Pipeline of [`reconstruct_curve`]:
//! 1. **Duplicates**: exactly coincident points are found by sorting and share one parameter
//!    (they are adjacent in the output order); the rest works on distinct points, renumbered in
//!    Morton order for memory locality.
//! 2. **Neighbours**: the `k` nearest neighbours (default 6, the thesis's 4–8), symmetrized into
//!    the undirected kNN graph. A graph in several pieces is an error naming their number (the
//!    sample has gaps wider than the neighbourhoods reach, or holds several curves).
//! 3. **Ends**: given, or found as the two ends of a longest shortest path (a double sweep of
//!    Dijkstra with Euclidean edge lengths, which for an open curve runs from one tip to the
//!    other). Each end must have a one-sided neighbourhood: `|mean(p_j − p_i)| / mean|p_j − p_i|`
//!    at least [`END_ONE_SIDEDNESS`] (it is near 1 at a tip and near 0 inside a curve). When the
//!    found ends are not one-sided the points look like a closed curve, which the 1D map cannot
//!    order (it folds a loop onto a segment): that is an error, pointing to the boundary-loop
//!    machinery of chapters 4–5; user-given ends are not checked.
//! 4. **The map**: `t = 0` and `t = 1` at the ends, every other point the reciprocal-distance
//!    weighted average of its graph neighbours (`param::convex_combination_map` in one
//!    coordinate). The weights are symmetric on the symmetric graph, so the system gets a sparse
//!    Cholesky factor; the points are numbered by graph distance from the first end, which makes
//!    the matrix banded, so the factor needs no fill-reducing ordering (unless the caller's
//!    solver parameters ask for one other than the default).
//! 5. **Refinement** (ours, [`CurveParams::refine_passes`], default 2): the harmonic parameter
//!    orders the points globally, but inside a noisy band it fluctuates by about one spacing, so
//!    neighbours along the curve can swap. Each pass smooths the ordered points by a moving
//!    average over `2k + 1` of them and re-sorts the points by the arc length of their projection
//!    as the arc length of a local principal-direction fit ([`CurveParams::refine_window`]). For
//!    noise across the curve this recovers the true order exactly where the harmonic map alone
//!    swaps neighbours. Measured on the two-armed Fermat spiral with three windings per arm and
//!    uniform noise across the curve of amplitude `δ` = a quarter of the narrowest gap
//!    (`tests/curve.rs`): the order is exact (Kendall τ = 1) up to `δ` ≈ 3 spacings along the
//!    curve with the default window; at 4.8 spacings 6 of 6000 neighbours swap (window 24 fixes
//!    that case, but at 8 spacings even it leaves 8 swaps), because near the spiral's centre the
//!    curve bends too fast for a window long enough to average the noise. Sparser than about
//!    1.5 spacings per quarter gap, the k-nearest-neighbour graph joins the arms: the result
//!    then has a long edge and [`CurveOrder::longest_edge_ratio`] says so.
//! 6. **Diagnostics**: the longest edge of the result against the median edge; an edge much longer
//!    than the median usually means the order jumped between two nearby branches.
//!
//! The result does not depend on the thread count or, as a set of (point, position) pairs, on the
//! input order (ties are broken by point index only between exactly equal parameters).

use std::time::Instant;

use rayon::prelude::*;

use super::{convex_combination_map, ConvexMapParams, ParamError};
use crate::graph::{connected_components, farthest_vertex, CsrGraph};
use crate::laplacian::{Stencils, WeightKind};
use crate::linalg::{FillOrdering, SolverReport};
use crate::neighbourhood::{compute, Neighbourhood};
use crate::progress::NoProgress;
use crate::spatial::{morton, KdTree};
use crate::types::{Aabb, Point3};

/// Smallest one-sidedness of an end point found automatically (step 3 of the module docs).
pub const END_ONE_SIDEDNESS: f64 = 0.35;

/// Power-iteration steps for the principal direction of a refinement window. A window of
/// `2w + 1` points along a curve with noise of about a spacing has an eigenvalue ratio
/// `λ₂/λ₁ ≲ (noise / window length)²`, so the error of the chord start shrinks by that factor per
/// step; 6 steps leave it below 1e-12 for windows of 8 or more spacings.
const POWER_STEPS: usize = 6;

/// Ranks per block of the sliding refinement windows (see `refine`).
const SLIDE_BLOCK: usize = 256;

/// Options of [`reconstruct_curve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurveParams {
    /// Neighbours per point. Default 6.
    pub k: usize,
    /// The two end points, or `None` (the default) to find them.
    pub ends: Option<[u32; 2]>,
    /// Projection refinement passes (module docs, step 5). Default 2; 0 keeps the order of the
    /// harmonic map.
    pub refine_passes: usize,
    /// Half-width `w` of the refinement windows in points (`2w + 1` points each). Default 16
    /// (module docs: what it reaches).
    pub refine_window: usize,
    /// The map's options (weights: reciprocal distance; solver automatic).
    pub map: ConvexMapParams,
}

impl Default for CurveParams {
    fn default() -> Self {
        CurveParams {
            k: 6,
            ends: None,
            refine_passes: 2,
            refine_window: 16,
            map: ConvexMapParams { weights: WeightKind::Reciprocal, ..ConvexMapParams::default() },
        }
    }
}

/// Why a curve could not be reconstructed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurveError {
    /// Fewer than two distinct points.
    #[error("a curve needs at least 2 distinct points, got {distinct}")]
    TooFewPoints {
        /// Distinct points.
        distinct: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// The point.
        point: usize,
    },
    /// `k` is zero.
    #[error("k must be at least 1")]
    ZeroK,
    /// A given end does not exist, or both ends are the same point.
    #[error("bad end points {ends:?} for {points} points (they must be two different existing points)")]
    BadEnds {
        /// The ends given.
        ends: [u32; 2],
        /// Number of points.
        points: usize,
    },
    /// The neighbourhood graph falls apart.
    #[error(
        "the {k}-nearest-neighbour graph has {pieces} separate pieces (point {point} is not connected to point \
         {other}): the sample has gaps wider than the neighbourhoods, or holds several curves; try a larger k"
    )]
    Disconnected {
        /// Number of pieces.
        pieces: usize,
        /// A point of the first piece.
        other: usize,
        /// A point in another piece.
        point: usize,
        /// The k used.
        k: usize,
    },
    /// No end points: the points look like a closed curve.
    #[error(
        "no curve ends found (the farthest-apart points {ends:?} have one-sidedness {one_sidedness:.2?}, below \
         {END_ONE_SIDEDNESS}): the points look like a closed curve, which the 1D map cannot order; give the ends \
         explicitly, or order closed curves with the boundary-loop machinery (chapters 4-5)"
    )]
    LooksClosed {
        /// The farthest-apart points.
        ends: [u32; 2],
        /// Their one-sidedness.
        one_sidedness: [f64; 2],
    },
    /// The map failed.
    #[error(transparent)]
    Map(#[from] ParamError),
}

/// An ordered curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveOrder {
    /// Every input point once, in order along the curve from `ends[0]` to `ends[1]`.
    pub order: Vec<u32>,
    /// Parameter of every input point in `[0, 1]`: after refinement the normalized arc length of
    /// its projection, else the harmonic map's value.
    pub t: Vec<f64>,
    /// The end points (input indices).
    pub ends: [u32; 2],
    /// Whether the ends were found (rather than given).
    pub ends_found: bool,
    /// One-sidedness of the two ends (1 at a clean tip).
    pub end_one_sidedness: [f64; 2],
    /// Points that coincide exactly with an earlier one.
    pub duplicates: usize,
    /// Edges of the undirected kNN graph.
    pub graph_edges: usize,
    /// The linear solve.
    pub solve: SolverReport,
    /// Points whose position in the order changed in the refinement passes.
    pub refined_moves: usize,
    /// Longest edge of the polyline over its median edge.
    pub longest_edge_ratio: f64,
    /// Wall time per stage in seconds: duplicates, neighbours, graph, ends, map, refine.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

impl CurveOrder {
    /// The ordered polyline (open).
    pub fn polyline(&self) -> crate::types::Polyline {
        crate::types::Polyline { indices: self.order.clone(), closed: false }
    }
}

/// The distinct points in Morton order, with their exact duplicates: `members[runs[r]..runs[r +
/// 1]]` are the input indices (ascending) of the points at the position of the `r`-th distinct
/// point. One parallel sort by (Morton code, coordinate bits, index), so the order of distinct
/// points depends on their positions only.
fn distinct_in_morton_order(points: &[Point3]) -> (Vec<u32>, Vec<u32>) {
    let key = |p: &Point3| [p.x, p.y, p.z].map(|c| if c == 0.0 { 0 } else { c.to_bits() });
    let Some(bounds) = Aabb::from_points(points) else {
        return (Vec::new(), vec![0]);
    };
    let codes = morton::codes(points, &bounds);
    let mut keyed: Vec<(u64, [u64; 3], u32)> =
        points.par_iter().zip(codes).enumerate().map(|(i, (p, c))| (c, key(p), i as u32)).collect();
    keyed.par_sort_unstable();
    let mut runs = Vec::with_capacity(points.len() + 1);
    for (r, w) in keyed.iter().enumerate() {
        if r == 0 || (w.0, w.1) != (keyed[r - 1].0, keyed[r - 1].1) {
            runs.push(r as u32);
        }
    }
    runs.push(keyed.len() as u32);
    (keyed.into_iter().map(|k| k.2).collect(), runs)
}

/// The permutation sorting `keys` ascending in the order of `f64::total_cmp` (ties by index),
/// through one parallel sort of (ordered bits, index) pairs.
fn sort_by_key(keys: &[f64]) -> Vec<u32> {
    let ordered = |k: f64| {
        let b = k.to_bits();
        if b >> 63 == 1 {
            !b
        } else {
            b | 1 << 63
        }
    };
    let mut keyed: Vec<(u64, u32)> = keys.par_iter().enumerate().map(|(i, &k)| (ordered(k), i as u32)).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

fn one_sidedness(points: &[Point3], graph: &CsrGraph, i: u32) -> f64 {
    let nb = graph.neighbours(i as usize);
    if nb.is_empty() {
        return 0.0;
    }
    let p = points[i as usize];
    let sum: Point3 = nb.iter().map(|&j| points[j as usize] - p).sum();
    let len: f64 = nb.iter().map(|&j| (points[j as usize] - p).length()).sum();
    if len == 0.0 {
        0.0
    } else {
        sum.length() / len
    }
}

/// The principal direction of the (scaled) covariance `c` by power iteration from `chord`,
/// oriented along `chord`: the window is long and thin (its first eigenvalue far above the
/// second), so a few steps converge.
fn principal_direction(c: [[f64; 3]; 3], chord: Point3) -> Point3 {
    let mut dir = chord.normalize_or_zero();
    if dir == Point3::ZERO {
        dir = Point3::X;
    }
    for _ in 0..POWER_STEPS {
        let v = Point3::new(
            c[0][0] * dir.x + c[0][1] * dir.y + c[0][2] * dir.z,
            c[1][0] * dir.x + c[1][1] * dir.y + c[1][2] * dir.z,
            c[2][0] * dir.x + c[2][1] * dir.y + c[2][2] * dir.z,
        );
        let len = v.length();
        if !(len > 0.0 && len.is_finite()) {
            break;
        }
        dir = v / len;
    }
    if dir.dot(chord) < 0.0 {
        -dir
    } else {
        dir
    }
}

/// One refinement pass (module docs, step 5): returns the new order and its parameters.
///
/// For the point of rank `r`, the window of ranks `r − w ..= r + w` gives a centroid `m_r` and a
/// principal direction `d_r` (oriented from the window's first point to its last); the point's
/// parameter is `A(r) + (p − m_r)·d_r`, with `A` the arc length of the centroid polyline. The
/// direction comes from `2w + 1` points, so its error, and the error it causes in the
/// parameter, shrinks with the window; the window is centred on the point, so the curvature of
/// the curve does not bias it to first order.
fn refine(points: &[Point3], order: &[u32], w: usize) -> (Vec<u32>, Vec<f64>) {
    let m = order.len();
    let q: Vec<Point3> = order.par_iter().map(|&i| points[i as usize]).collect();
    // Window sums slide along the ranks: in each block of `SLIDE_BLOCK` ranks they start afresh,
    // relative to the block's first point (so they stay small and exact enough), and are then
    // updated by the point entering and the point leaving the window. Blocks are fixed, so the
    // result does not depend on the thread count.
    let q = &q;
    let frames: Vec<(Point3, Point3)> = (0..m.div_ceil(SLIDE_BLOCK))
        .into_par_iter()
        .flat_map_iter(|block| {
            let first = block * SLIDE_BLOCK;
            let origin = q[first];
            let window = |r: usize| (r.saturating_sub(w), (r + w + 1).min(m));
            let (mut lo, mut hi) = window(first);
            let mut sum = Point3::ZERO;
            let mut sq = [0.0f64; 6];
            let add = |sum: &mut Point3, sq: &mut [f64; 6], p: Point3, sign: f64| {
                let d = p - origin;
                *sum += d * sign;
                for (v, x) in sq.iter_mut().zip([d.x * d.x, d.x * d.y, d.x * d.z, d.y * d.y, d.y * d.z, d.z * d.z]) {
                    *v += sign * x;
                }
            };
            for &p in &q[lo..hi] {
                add(&mut sum, &mut sq, p, 1.0);
            }
            let mut out = Vec::with_capacity(SLIDE_BLOCK);
            for r in first..(first + SLIDE_BLOCK).min(m) {
                let (new_lo, new_hi) = window(r);
                while hi < new_hi {
                    add(&mut sum, &mut sq, q[hi], 1.0);
                    hi += 1;
                }
                while lo < new_lo {
                    add(&mut sum, &mut sq, q[lo], -1.0);
                    lo += 1;
                }
                let count = (hi - lo) as f64;
                let mean = sum / count;
                // Covariance (times the count) about the window's centroid.
                let c = [
                    [sq[0] - count * mean.x * mean.x, sq[1] - count * mean.x * mean.y, sq[2] - count * mean.x * mean.z],
                    [sq[1] - count * mean.x * mean.y, sq[3] - count * mean.y * mean.y, sq[4] - count * mean.y * mean.z],
                    [sq[2] - count * mean.x * mean.z, sq[4] - count * mean.y * mean.z, sq[5] - count * mean.z * mean.z],
                ];
                let chord = q[hi - 1] - q[lo];
                out.push((origin + mean, principal_direction(c, chord)));
            }
            out
        })
        .collect();
    let mut arc = vec![0.0; m];
    for r in 1..m {
        arc[r] = arc[r - 1] + (frames[r].0 - frames[r - 1].0).length();
    }
    let s: Vec<f64> = (0..m).into_par_iter().map(|r| arc[r] + (q[r] - frames[r].0).dot(frames[r].1)).collect();
    let ranks = sort_by_key(&s);
    (ranks.iter().map(|&r| order[r as usize]).collect(), ranks.iter().map(|&r| s[r as usize]).collect())
}

/// Orders `points`, sampled from one open curve, along it (module docs).
///
/// # Errors
/// [`CurveError`]: too few distinct points, non-finite coordinates, bad ends, a disconnected
/// neighbourhood graph, no one-sided ends found (a closed curve), or a failed solve.
pub fn reconstruct_curve(points: &[Point3], params: &CurveParams) -> Result<CurveOrder, CurveError> {
    let n = points.len();
    if let Some(point) = points.iter().position(|p| !p.is_finite()) {
        return Err(CurveError::NonFinite { point });
    }
    if params.k == 0 {
        return Err(CurveError::ZeroK);
    }
    if let Some(ends) = params.ends {
        if ends[0] == ends[1] || ends.iter().any(|&e| e as usize >= n) {
            return Err(CurveError::BadEnds { ends, points: n });
        }
    }
    let mut clock = Instant::now();
    let mut stage_seconds = Vec::new();
    let mut lap = |name: &'static str| {
        stage_seconds.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let (members, runs) = distinct_in_morton_order(points);
    // Work in Morton order: neighbours are then close in memory for every later stage (the input
    // is often in scan or random order).
    let m = runs.len() - 1;
    if m < 2 {
        return Err(CurveError::TooFewPoints { distinct: m });
    }
    let distinct: Vec<u32> = runs[..m].iter().map(|&r| members[r as usize]).collect();
    let mut local = vec![0u32; n];
    for r in 0..m {
        for &i in &members[runs[r] as usize..runs[r + 1] as usize] {
            local[i as usize] = r as u32;
        }
    }
    if let Some(ends) = params.ends {
        if local[ends[0] as usize] == local[ends[1] as usize] {
            return Err(CurveError::BadEnds { ends, points: n });
        }
    }
    let q: Vec<Point3> = distinct.par_iter().map(|&i| points[i as usize]).collect();
    lap("duplicates");
    let k = params.k.min(m - 1);
    let tree = KdTree::new(&q).map_err(|_| CurveError::TooFewPoints { distinct: m })?;
    let nb = compute(&tree, Neighbourhood::Knn { k }, &NoProgress).map_err(|_| CurveError::ZeroK)?;
    drop(tree);
    lap("neighbours");
    let graph = CsrGraph::from_local_neighbourhoods(&nb);
    drop(nb);
    lap("graph");
    // The first sweep also proves the graph connected (every point reached).
    let (a, from_first) = farthest_vertex(&graph, &q, 0);
    if from_first.iter().any(|d| d.is_infinite()) {
        let components = connected_components(&graph);
        let point = components.labels.iter().position(|&l| l != 0).unwrap_or(0);
        return Err(CurveError::Disconnected {
            pieces: components.count,
            other: distinct[0] as usize,
            point: distinct[point] as usize,
            k,
        });
    }
    drop(from_first);
    let (b, from_a) = farthest_vertex(&graph, &q, a);
    let (ends_local, ends_found) = match params.ends {
        Some(e) => ([local[e[0] as usize], local[e[1] as usize]], false),
        None => {
            let mut e = [a, b];
            e.sort_unstable();
            (e, true)
        }
    };
    let end_one_sidedness = ends_local.map(|e| one_sidedness(&q, &graph, e));
    if ends_found && end_one_sidedness.iter().any(|&s| s < END_ONE_SIDEDNESS) {
        return Err(CurveError::LooksClosed {
            ends: ends_local.map(|e| distinct[e as usize]),
            one_sidedness: end_one_sidedness,
        });
    }
    lap("ends");
    // Number the points along the curve (by graph distance from an end of a longest shortest
    // path): the system is then banded, and its Cholesky factor needs no fill-reducing ordering
    // (AMD on a scrambled million-point curve costs seconds, the banded factor a fraction of one).
    let along = sort_by_key(&from_a);
    drop(from_a);
    let rank = morton::inverse(&along);
    let q_along: Vec<Point3> = along.par_iter().map(|&i| q[i as usize]).collect();
    let mut offsets = Vec::with_capacity(m + 1);
    offsets.push(0);
    for &i in &along {
        offsets.push(offsets.last().copied().unwrap_or(0) + graph.neighbours(i as usize).len());
    }
    let indices: Vec<u32> =
        along.par_iter().flat_map_iter(|&i| graph.neighbours(i as usize).iter().map(|&j| rank[j as usize])).collect();
    let stencils = Stencils { offsets, indices, closed: vec![false; m], ordered: false };
    let mut map_params = params.map;
    if map_params.solver.ordering == FillOrdering::Amd {
        map_params.solver.ordering = FillOrdering::Natural;
    }
    let ends_along = ends_local.map(|e| rank[e as usize]);
    let map = convex_combination_map(&q_along, &stencils, &ends_along, &[[0.0, 0.0], [1.0, 0.0]], &map_params)?;
    drop(stencils);
    let mut t_local: Vec<f64> = (0..m).into_par_iter().map(|i| map.uv[rank[i] as usize][0]).collect();
    let mut order_local = sort_by_key(&t_local);
    let harmonic_order = order_local.clone();
    lap("map");
    for _ in 0..params.refine_passes {
        let (order, s) = refine(&q, &order_local, params.refine_window.max(1));
        let total = s.last().copied().unwrap_or(0.0) - s.first().copied().unwrap_or(0.0);
        for (&i, &si) in order.iter().zip(&s) {
            t_local[i as usize] = if total > 0.0 { (si - s[0]) / total } else { 0.0 };
        }
        order_local = order;
    }
    lap("refine");
    let refined_moves = order_local.iter().zip(&harmonic_order).filter(|(a, b)| a != b).count();
    // Expand to all input points: duplicates follow their representative.
    let order: Vec<u32> = order_local
        .par_iter()
        .flat_map_iter(|&r| members[runs[r as usize] as usize..runs[r as usize + 1] as usize].iter().copied())
        .collect();
    let t: Vec<f64> = local.par_iter().map(|&r| t_local[r as usize]).collect();
    let mut edges: Vec<f64> = order
        .windows(2)
        .map(|w| (points[w[0] as usize] - points[w[1] as usize]).length())
        .filter(|&d| d > 0.0)
        .collect();
    let longest = edges.iter().copied().fold(0.0f64, f64::max);
    let longest_edge_ratio = crate::linalg::median(&mut edges).map_or(1.0, |median| longest / median);
    Ok(CurveOrder {
        order,
        t,
        ends: params.ends.unwrap_or(ends_local.map(|e| distinct[e as usize])),
        ends_found,
        end_one_sidedness,
        duplicates: n - m,
        graph_edges: graph.edge_count(),
        solve: map.solve,
        refined_moves,
        longest_edge_ratio,
        stage_seconds,
    })
}
