//! Normals: PCA normals, local frames, shape measures and consistent orientation
//! (thesis §2.4.3; ALGORITHMS.md §2.2).
//!
//! * [`pca_normals`] — per point, the covariance of its neighbourhood **with the centre point
//!   included** (the thesis convention; [`crate::neighbourhood`] itself excludes the centre),
//!   recentred at the point for precision far from the origin; the normal is the eigenvector of
//!   the smallest eigenvalue ([`crate::linalg::symmetric_eigen3`]). Also the local frame, the
//!   surface variation `λ0/(λ0+λ1+λ2)`, the planarity `(λ1−λ0)/λ2` and a [`NormalFlag`] per point
//!   (`TooFewNeighbours`, `Collinear` when `λ1/λ2 < 1e-6`, `Coincident`), with documented
//!   fallback normals so every normal is a unit vector.
//!   With [`PcaScale::Adaptive`] (the default) a point whose neighbourhood is far from flat
//!   (surface variation above [`DEFAULT_MAX_SURFACE_VARIATION`], e.g. reaching across a thin
//!   part) is fitted to the largest flat-enough prefix of [`ADAPTIVE_SIZES`] instead.
//! * [`orient_mst`] — Hoppe's minimum-spanning-tree propagation per connected component, with a
//!   deterministic outward choice per component; by default the tree is built from the edges to
//!   the [`DEFAULT_PRIMARY_K`] nearest neighbours, the other edges of the `k = 16` graph only
//!   join what those leave apart ([`orient_mst_with_primary`]); [`orient_towards_viewpoint`].
//! * [`estimate_normals`] / [`estimate_normals_with_index`] — the whole stage: spatial index,
//!   neighbourhoods, PCA and orientation, with per-stage timings.
//!
//! Assumptions and failure modes: PCA normals need a neighbourhood smaller than the local
//! feature size and larger than the noise; at sharp edges the normal is a blend of the faces.
//! Orientation is reliable on closed, densely sampled surfaces; thin sheets, sharp edges and
//! gaps wider than the neighbourhood break it (see [`orient`]). All results are deterministic
//! for any number of threads.
//!
//! # Measured defaults
//!
//! Mean unoriented error against the reference normals and fraction oriented outward, kNN
//! `k = 16` (`benches/src/bin/normals_variants.rs`; sphere and torus: testkit, 20 000
//! points, torus `R = 1, r = 0.5`; noisy: the sphere plus σ = 0.002 Gaussian noise; bunny00 and
//! elephant: vertices of the CGAL meshes, reference = area-weighted vertex normals):
//!
//! | shape (points)       | before: `Full`, tree on all 16 | `Full`, primary 6 | `Adaptive`, primary 16 | **default**: `Adaptive`, primary 6 |
//! |----------------------|------------------|------------------|-----------------|-----------------|
//! | sphere (20 000)      | 0.372°, 100%     | 0.372°, 100%     | 0.372°, 100%    | 0.372°, 100%    |
//! | torus (20 000)       | 0.891°, 100%     | 0.891°, 100%     | 0.891°, 100%    | 0.891°, 100%    |
//! | noisy sphere         | 1.424°, 100%     | 1.424°, 100%     | 1.424°, 100%    | 1.424°, 100%    |
//! | bunny00 (37 706)     | 3.125°, 100%     | 3.125°, 100%     | 3.118°, 100%    | 3.118°, 100%    |
//! | elephant (2 775)     | 15.01°, 98.59%   | 15.01°, 99.57%   | 9.54°, 98.99%   | 9.54°, 99.86%   |
//!
//! (Primary 8: elephant 99.75% with `Adaptive`, 98.74% with `Full`. With `k = 24` the default
//! still gives elephant 99.86%, `Full` 99.14%; the noisy sphere at `k = 24`: 0.962°, 100%.)
//! On the sphere, torus and noisy sphere no neighbourhood exceeds the surface-variation
//! threshold, so the normals are bitwise those of `Full`; on elephant the mean neighbourhood
//! used is 8.8 points (the trunk, tusks, ears and legs), on bunny00 15.9. Rejected: the plain
//! "flattest prefix" rule (sphere 0.57°, torus 1.13°: above the 1° requirement; noisy sphere
//! max 52°), see [`PcaScale::Adaptive`]; a robust re-fit (fit, drop neighbours with residual
//! above 2.5× the median, refit) at every point: sphere 0.44°, torus 1.11°, bunny00 3.30°,
//! elephant 99.50% with `Full` and 99.82% with `Adaptive` — worse everywhere.
//!
//! Cost (1M-point sphere, interleaved runs of both settings in one session): whole stage 8.60 s with the previous defaults, 8.85 s
//! with these (+3%): PCA unchanged (1.24 s; no neighbourhood exceeds the threshold), orientation
//! 4.80 s → 5.13 s (the primary-edge test).

pub mod orient;
pub mod pca;

pub use orient::{
    orient_mst, orient_mst_with, orient_mst_with_primary, orient_towards_viewpoint, Consistency, OrientationReport,
    ViewpointReport,
};
pub use pca::{
    pca_normals, pca_normals_scaled, pca_normals_with_progress, LocalFrame, NormalFlag, PcaNormals, PcaScale,
    ADAPTIVE_SIZES, CLEAN_FLAT_FRACTION, DEFAULT_MAX_SURFACE_VARIATION,
};

use std::time::Instant;

use crate::graph::GraphError;
use crate::neighbourhood::{self, Neighbourhood, NeighbourhoodError, Neighbourhoods};
use crate::progress::Progress;
use crate::spatial::{KdTree, SpatialError, SpatialIndex};
use crate::types::{Point3, Vector3};

/// Largest automatic orientation `k` ([`Orientation::Mst`] with `k: None`).
pub const MAX_AUTO_ORIENTATION_K: usize = 16;

/// Default primary neighbours of the orientation graph ([`Orientation::Mst`] with
/// `primary_k: None`). Edges to the 6 nearest neighbours rarely cross a thin part; with all 16
/// the tree takes cross edges on elephant.off (see the module docs: 98.99% → 99.86% outward).
pub const DEFAULT_PRIMARY_K: usize = 6;

/// How to orient the PCA normals.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Orientation {
    /// Leave the signs of the eigen solver (unoriented normals).
    None,
    /// Minimum-spanning-tree propagation over the symmetrized kNN graph ([`orient_mst`]).
    Mst {
        /// Neighbours per point in the orientation graph. `None` (the default): the
        /// neighbourhood's `k` capped at [`MAX_AUTO_ORIENTATION_K`] (for a ball neighbourhood,
        /// [`MAX_AUTO_ORIENTATION_K`]); a kNN neighbourhood with at least this many neighbours is
        /// reused, otherwise a kNN query is made.
        k: Option<usize>,
        /// Primary neighbours per point ([`orient_mst_with_primary`]): edges to the first
        /// `primary_k` neighbours build the tree, the others of the `k`-graph only connect what
        /// they leave apart. `None` (the default): [`DEFAULT_PRIMARY_K`].
        primary_k: Option<usize>,
    },
    /// Towards a viewpoint ([`orient_towards_viewpoint`]), in the units of the coordinates.
    Viewpoint(Point3),
}

impl Default for Orientation {
    fn default() -> Self {
        Orientation::Mst { k: None, primary_k: None }
    }
}

/// Parameters of [`estimate_normals`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormalParams {
    /// Neighbourhood used for PCA. Default `Knn { k: 16 }`.
    pub neighbourhood: Neighbourhood,
    /// Which part of each neighbourhood the plane is fitted to. Default [`PcaScale::Adaptive`]
    /// with [`DEFAULT_MAX_SURFACE_VARIATION`]; [`PcaScale::Full`] is the plain fixed-`k` PCA.
    pub scale: PcaScale,
    /// Orientation step. Default `Mst { k: None }`.
    pub orientation: Orientation,
}

/// Wall-clock seconds spent in each step of [`estimate_normals`].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormalsTimings {
    /// Building the spatial index (0 for [`estimate_normals_with_index`]).
    pub index_seconds: f64,
    /// Neighbourhood queries (both the PCA and, if separate, the orientation graph).
    pub neighbourhood_seconds: f64,
    /// PCA.
    pub pca_seconds: f64,
    /// Orientation.
    pub orientation_seconds: f64,
}

/// What the orientation step did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum OrientationOutcome {
    /// Not oriented.
    #[default]
    None,
    /// Minimum-spanning-tree propagation.
    Mst(OrientationReport),
    /// Towards a viewpoint.
    Viewpoint(ViewpointReport),
}

/// Result of [`estimate_normals`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NormalsResult {
    /// Normals (oriented as requested), frames, eigenvalues, measures and flags.
    pub pca: PcaNormals,
    /// The neighbourhoods used for PCA (reusable by later stages).
    pub neighbourhoods: Neighbourhoods,
    /// What the orientation step did.
    pub orientation: OrientationOutcome,
    /// Per-step timings.
    pub timings: NormalsTimings,
}

impl NormalsResult {
    /// The normals.
    pub fn normals(&self) -> &[Vector3] {
        &self.pca.normals
    }
}

/// Why normals could not be estimated or oriented.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NormalsError {
    /// Fewer points than a neighbourhood needs (`k + 1` for kNN, 3 otherwise).
    #[error("{points} points are too few for neighbourhoods of k = {k} (need at least {})", k + 1)]
    TooFewPoints {
        /// Number of points.
        points: usize,
        /// Neighbours per point required.
        k: usize,
    },
    /// All points are identical: there is no surface.
    #[error("all {points} points are identical")]
    AllIdentical {
        /// Number of points.
        points: usize,
    },
    /// No neighbourhood spans a plane (all are collinear, coincident or too small).
    #[error("no neighbourhood spans a plane ({collinear} collinear, {other} coincident or too small)")]
    AllCollinear {
        /// Points flagged collinear.
        collinear: usize,
        /// Points flagged coincident or with too few neighbours.
        other: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// Index of the point (`points.len()` for a viewpoint).
        point: usize,
    },
    /// A normal has a NaN or infinite component.
    #[error("normal {point} has a non-finite component")]
    NonFiniteNormal {
        /// Index of the point.
        point: usize,
    },
    /// The neighbourhoods do not have one entry per point.
    #[error("{neighbourhoods} neighbourhoods given for {points} points")]
    NeighbourhoodMismatch {
        /// Number of points.
        points: usize,
        /// Number of neighbourhoods.
        neighbourhoods: usize,
    },
    /// The normals do not have one entry per point.
    #[error("{normals} normals given for {points} points")]
    NormalsMismatch {
        /// Number of points.
        points: usize,
        /// Number of normals.
        normals: usize,
    },
    /// A neighbourhood names a point that does not exist.
    #[error("point {point} has neighbour {neighbour}, which is out of range")]
    NeighbourOutOfRange {
        /// The centre point.
        point: usize,
        /// The bad neighbour index.
        neighbour: usize,
    },
    /// Invalid parameters (e.g. an orientation `k` of 0).
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// The spatial index could not be built.
    #[error(transparent)]
    Spatial(#[from] SpatialError),
    /// The neighbourhoods could not be computed.
    #[error(transparent)]
    Neighbourhood(#[from] NeighbourhoodError),
    /// The orientation graph could not be built.
    #[error(transparent)]
    Graph(#[from] GraphError),
    /// Cancelled through the progress callback.
    #[error("cancelled")]
    Cancelled,
}

/// Estimates (and orients) normals of `points`: builds a [`KdTree`], then runs
/// [`estimate_normals_with_index`].
///
/// # Errors
/// See [`estimate_normals_with_index`].
///
/// # Example
/// ```
/// use pointweave::normals::{estimate_normals, NormalParams};
/// use pointweave::progress::NoProgress;
/// use pointweave::Point3;
///
/// // 400 points on the unit sphere (a Fibonacci lattice).
/// let n = 400;
/// let points: Vec<Point3> = (0..n)
///     .map(|i| {
///         let z = 1.0 - (2 * i + 1) as f64 / n as f64;
///         let r = (1.0 - z * z).sqrt();
///         let phi = i as f64 * 2.399963229728653;
///         Point3::new(r * phi.cos(), r * phi.sin(), z)
///     })
///     .collect();
/// let result = estimate_normals(&points, &NormalParams::default(), &NoProgress).unwrap();
/// assert!(points.iter().zip(result.normals()).all(|(p, n)| p.dot(*n) > 0.95));
/// ```
pub fn estimate_normals(
    points: &[Point3],
    params: &NormalParams,
    progress: &dyn Progress,
) -> Result<NormalsResult, NormalsError> {
    check_input(points, params)?;
    let t = Instant::now();
    let tree = KdTree::new(points)?;
    let index_seconds = t.elapsed().as_secs_f64();
    let mut result = estimate_normals_with_index(&tree, params, progress)?;
    result.timings.index_seconds = index_seconds;
    Ok(result)
}

fn check_input(points: &[Point3], params: &NormalParams) -> Result<(), NormalsError> {
    if let Some(point) = crate::types::first_non_finite(points) {
        return Err(NormalsError::NonFinite { point });
    }
    let k = match params.neighbourhood {
        Neighbourhood::Knn { k } | Neighbourhood::Hybrid { k, .. } => k,
        Neighbourhood::Ball { .. } => MIN_BALL_POINTS - 1,
    };
    if k == 0 {
        return Err(NeighbourhoodError::ZeroK.into());
    }
    if points.len() <= k.max(MIN_BALL_POINTS - 1) {
        return Err(NormalsError::TooFewPoints { points: points.len(), k: k.max(MIN_BALL_POINTS - 1) });
    }
    if points.iter().all(|p| *p == points[0]) {
        return Err(NormalsError::AllIdentical { points: points.len() });
    }
    if let Orientation::Mst { k: Some(0), .. } = params.orientation {
        return Err(NormalsError::InvalidParameter("orientation k must be at least 1".into()));
    }
    params.scale.validate()?;
    if let Orientation::Mst { primary_k: Some(0), .. } = params.orientation {
        return Err(NormalsError::InvalidParameter("orientation primary_k must be at least 1".into()));
    }
    Ok(())
}

/// Fewest points for any neighbourhood to span a plane.
const MIN_BALL_POINTS: usize = 3;

/// The first `k` neighbours of every point (neighbourhoods are sorted by distance).
/// The edge consistency [`estimate_normals`] orients with: [`Consistency::Mirrored`] on clean
/// clouds (most fits flat: steep edges are curvature or thin parts, and the mirror handles both),
/// [`Consistency::Plain`] on noisy ones (most fits not flat: noise of the order of the spacing,
/// where steep edges between parallel normals are noise and the mirror would flip them).
///
/// Measured with the defaults: elephant.off (clean, sparse, thin parts) 99.85% outward with the
/// mirror, 98.8% plain; the 1M-point torus with noise 0.1% of the diagonal
/// (`torus_n1000000_s0.001`, almost no flat fit) 98.1% outward plain, 60% with the mirror. A
/// per-edge choice (mirror only between two flat fits, or scaled by how much of the edge's
/// steepness the normals' angle explains) was tried and was worse on elephant (98.8%).
pub fn consistency_for(pca: &PcaNormals, scale: PcaScale) -> Consistency {
    let max_sv = match scale {
        PcaScale::Adaptive { max_surface_variation } => max_surface_variation,
        PcaScale::Full => DEFAULT_MAX_SURFACE_VARIATION,
    };
    let flat = (0..pca.len()).filter(|&i| pca.flags[i] == NormalFlag::Ok && pca.surface_variation[i] <= max_sv).count();
    if flat as f64 >= CLEAN_FLAT_FRACTION * pca.len() as f64 {
        Consistency::Mirrored
    } else {
        Consistency::Plain
    }
}

fn truncated(nb: &Neighbourhoods, k: usize) -> Neighbourhoods {
    let mut out = Neighbourhoods {
        offsets: Vec::with_capacity(nb.offsets.len()),
        indices: Vec::with_capacity(nb.len() * k),
        distances: Vec::with_capacity(nb.len() * k),
    };
    out.offsets.push(0);
    for i in 0..nb.len() {
        let (idx, dist) = (nb.of(i), nb.distances_of(i));
        let m = idx.len().min(k);
        out.indices.extend_from_slice(&idx[..m]);
        out.distances.extend_from_slice(&dist[..m]);
        out.offsets.push(out.indices.len());
    }
    out
}

/// Estimates (and orients) normals of the points of `index`: neighbourhoods
/// (`params.neighbourhood`), [`pca_normals`], then the orientation of `params.orientation`.
/// Frames are updated after orientation (`tangent2 = normal × tangent1`).
///
/// # Errors
/// [`NormalsError::NonFinite`], [`NormalsError::TooFewPoints`] (fewer than `k + 1` points),
/// [`NormalsError::AllIdentical`], [`NormalsError::AllCollinear`] (no point got a plane),
/// [`NormalsError::InvalidParameter`], [`NormalsError::Neighbourhood`] (e.g. a bad radius),
/// [`NormalsError::Cancelled`].
pub fn estimate_normals_with_index(
    index: &dyn SpatialIndex,
    params: &NormalParams,
    progress: &dyn Progress,
) -> Result<NormalsResult, NormalsError> {
    let points = index.points();
    check_input(points, params)?;
    let mut timings = NormalsTimings::default();
    let t = Instant::now();
    let neighbourhoods = neighbourhood::compute(index, params.neighbourhood, progress).map_err(|e| match e {
        NeighbourhoodError::Cancelled => NormalsError::Cancelled,
        e => e.into(),
    })?;
    timings.neighbourhood_seconds = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut pca = pca_normals_scaled(points, &neighbourhoods, params.scale, progress)?;
    timings.pca_seconds = t.elapsed().as_secs_f64();
    let [ok, too_few, collinear, coincident] = pca.flag_counts();
    if ok == 0 {
        return Err(NormalsError::AllCollinear { collinear, other: too_few + coincident });
    }

    let orientation = match params.orientation {
        Orientation::None => OrientationOutcome::None,
        Orientation::Viewpoint(v) => {
            let t = Instant::now();
            let r = orient_towards_viewpoint(points, &mut pca.normals, v)?;
            timings.orientation_seconds = t.elapsed().as_secs_f64();
            OrientationOutcome::Viewpoint(r)
        }
        Orientation::Mst { k, primary_k } => {
            let own_k = match params.neighbourhood {
                Neighbourhood::Knn { k } => Some(k),
                _ => None,
            };
            let k = k.unwrap_or_else(|| own_k.unwrap_or(MAX_AUTO_ORIENTATION_K).min(MAX_AUTO_ORIENTATION_K));
            let k = k.min(points.len() - 1);
            let separate;
            let graph = match own_k {
                Some(own) if own == k => &neighbourhoods,
                Some(own) if own > k => {
                    separate = truncated(&neighbourhoods, k);
                    &separate
                }
                _ => {
                    let t = Instant::now();
                    separate =
                        neighbourhood::compute(index, Neighbourhood::Knn { k }, progress).map_err(|e| match e {
                            NeighbourhoodError::Cancelled => NormalsError::Cancelled,
                            e => e.into(),
                        })?;
                    timings.neighbourhood_seconds += t.elapsed().as_secs_f64();
                    &separate
                }
            };
            if progress.is_cancelled() {
                return Err(NormalsError::Cancelled);
            }
            let t = Instant::now();
            progress.start("orient normals", 0);
            let rule = consistency_for(&pca, params.scale);
            let primary_k = primary_k.unwrap_or(DEFAULT_PRIMARY_K);
            let r = orient_mst_with(points, &mut pca.normals, graph, primary_k, rule)?;
            progress.finish();
            timings.orientation_seconds = t.elapsed().as_secs_f64();
            OrientationOutcome::Mst(r)
        }
    };
    if !matches!(orientation, OrientationOutcome::None) {
        pca.refresh_frames();
    }
    Ok(NormalsResult { pca, neighbourhoods, orientation, timings })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::{CancelFlag, NoProgress};

    #[test]
    fn input_errors() {
        let p = NormalParams::default();
        let few = vec![Point3::ZERO; 5];
        assert_eq!(
            estimate_normals(&few, &p, &NoProgress).unwrap_err(),
            NormalsError::TooFewPoints { points: 5, k: 16 }
        );
        let same = vec![Point3::ONE; 40];
        assert_eq!(estimate_normals(&same, &p, &NoProgress).unwrap_err(), NormalsError::AllIdentical { points: 40 });
        let line: Vec<Point3> = (0..40).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(
            estimate_normals(&line, &p, &NoProgress).unwrap_err(),
            NormalsError::AllCollinear { collinear: 40, other: 0 }
        );
        let mut bad = line.clone();
        bad[7].y = f64::INFINITY;
        assert_eq!(estimate_normals(&bad, &p, &NoProgress).unwrap_err(), NormalsError::NonFinite { point: 7 });
        let grid: Vec<Point3> = (0..100).map(|i| Point3::new((i % 10) as f64, (i / 10) as f64, 0.0)).collect();
        let zero_k = NormalParams { orientation: Orientation::Mst { k: Some(0), primary_k: None }, ..p };
        assert!(matches!(estimate_normals(&grid, &zero_k, &NoProgress), Err(NormalsError::InvalidParameter(_))));
        let cancel = CancelFlag::default();
        cancel.cancel();
        assert_eq!(estimate_normals(&grid, &p, &cancel).unwrap_err(), NormalsError::Cancelled);
    }

    #[test]
    fn truncation_and_separate_orientation_graph() {
        let grid: Vec<Point3> = (0..100).map(|i| Point3::new((i % 10) as f64, (i / 10) as f64, 0.0)).collect();
        for params in [
            NormalParams {
                neighbourhood: Neighbourhood::Knn { k: 20 },
                orientation: Orientation::Mst { k: None, primary_k: None },
                ..Default::default()
            },
            NormalParams {
                neighbourhood: Neighbourhood::Knn { k: 8 },
                orientation: Orientation::Mst { k: Some(12), primary_k: None },
                ..Default::default()
            },
            NormalParams {
                neighbourhood: Neighbourhood::Ball { radius: neighbourhood::Length::Absolute(1.5) },
                orientation: Orientation::Mst { k: None, primary_k: None },
                ..Default::default()
            },
        ] {
            let r = estimate_normals(&grid, &params, &NoProgress).unwrap();
            // A flat patch: the root is the largest x (and smallest index), at x = 9; its normal
            // is ±z with n_x ≈ 0, so the side comes from the centroid rule, and all agree.
            assert!(r.normals().iter().all(|n| n.dot(r.normals()[0]) > 0.999_999), "{params:?}");
            let OrientationOutcome::Mst(rep) = &r.orientation else { panic!("no report") };
            assert_eq!(rep.components, 1);
            for (n, f) in r.pca.normals.iter().zip(&r.pca.frames) {
                assert!((f.tangent1.cross(f.tangent2) - *n).length() < 1e-12);
            }
        }
    }
}
