//! PCA normals, local frames and shape measures of neighbourhoods (thesis §2.4.3).
//!
//! For point `p_i` with neighbours `N_i` (which exclude `p_i`, see [`crate::neighbourhood`]), the
//! covariance is taken over `N_i ∪ {p_i}` — the thesis convention that a point belongs to its own
//! neighbourhood — so `m = |N_i| + 1` points:
//!
//! ```text
//! c = (1/m) Σ q_j,   C = (1/m) Σ (q_j − c)(q_j − c)ᵀ,   q_j = p_j − p_i
//! ```
//!
//! Coordinates are taken relative to `p_i` before anything is summed, so a cloud far from the
//! origin (UTM coordinates, 1e6 offsets) is as accurate as one at the origin. The eigenvalues
//! `λ0 ≤ λ1 ≤ λ2` of `C` are variances (units: length²). The normal is the eigenvector of `λ0`;
//! it is **unoriented** (its sign is that of the eigen solver, see
//! [`crate::linalg::symmetric_eigen3`]).

use rayon::prelude::*;

use super::NormalsError;
use crate::linalg::{symmetric_eigen3, symmetric_eigenvalues3};
use crate::neighbourhood::Neighbourhoods;
use crate::progress::Progress;
use crate::types::{Point3, Vector3};

/// Below this ratio `λ1 / λ2` a neighbourhood is [`NormalFlag::Collinear`] (ALGORITHMS.md §2.2).
pub const COLLINEAR_RATIO: f64 = 1e-6;

/// Fewest neighbours (centre not counted) from which a plane is fitted.
pub const MIN_NEIGHBOURS: usize = 2;

/// A neighbourhood whose spread `√λ2` is at most this fraction of the centre's largest absolute
/// coordinate (or exactly zero) is [`NormalFlag::Coincident`]: its points differ only by rounding.
pub const COINCIDENT_RELATIVE: f64 = 1e-12;

/// Smaller neighbourhood sizes (neighbours, centre not counted) tried by [`PcaScale::Adaptive`],
/// largest first.
pub const ADAPTIVE_SIZES: [usize; 4] = [6, 8, 12, 16];

/// Default `max_surface_variation` of [`PcaScale::Adaptive`]: a fit whose residual variance
/// `λ0` is 2% of the total, i.e. (for a disc-like neighbourhood of radius `r`, `λ1 ≈ λ2 ≈ r²/4`)
/// residuals of about `0.1 r` RMS off the plane. Clean and mildly noisy smooth surfaces stay far
/// below it at `k = 16` (sphere and torus of the tests: no point above it; σ = 0.002 noise on the
/// unit sphere: none), neighbourhoods reaching across a thin part exceed it. On elephant.off the
/// outward fraction is the same for every threshold in `[0.005, 0.04]` (see the module docs of
/// [`crate::normals`]).
pub const DEFAULT_MAX_SURFACE_VARIATION: f64 = 0.02;

/// A cloud is *clean* when at least this fraction of its whole-neighbourhood PCA fits is flat
/// (surface variation at most the [`PcaScale::Adaptive`] threshold, or
/// [`DEFAULT_MAX_SURFACE_VARIATION`]), and *noisy* otherwise. Clean and mildly noisy surfaces are
/// near 100% (sphere, torus, σ = 0.002 noisy sphere of the tests; elephant.off, bunny00), noise
/// of the order of the spacing near 0% (the 1M-point torus with noise 0.1% of the diagonal).
/// Used by [`PcaScale::Adaptive`] and [`crate::normals::consistency_for`].
pub const CLEAN_FLAT_FRACTION: f64 = 0.05;

/// Which part of each point's neighbourhood the plane is fitted to.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PcaScale {
    /// The whole neighbourhood.
    Full,
    /// Scale selection by flatness: the whole neighbourhood if its fit has surface variation
    /// `λ0/(λ0+λ1+λ2) ≤ max_surface_variation`; otherwise the largest prefix of the
    /// (distance-sorted) neighbourhood among [`ADAPTIVE_SIZES`] (sizes below the neighbourhood's)
    /// whose fit is that flat (and flagged [`NormalFlag::Ok`]); if none is: on a *clean* cloud
    /// (at least [`CLEAN_FLAT_FRACTION`] of the whole-neighbourhood fits flat) the flattest of
    /// these fits, on a *noisy* one the whole neighbourhood's fit.
    ///
    /// A neighbourhood that reaches across a thin part (both sides of an ear, a trunk, a leg) or
    /// a strongly curved region is far from flat, and a smaller one fits the near side only; on a
    /// smooth, densely sampled surface nothing changes. Picking the *flattest* prefix everywhere
    /// (the plain minimum-variation rule) was measured and rejected: on clean curved surfaces
    /// the smallest prefix is always the flattest (the curvature term of `λ0` grows faster than
    /// the spread) but its normal is noisier (sphere 0.37° → 0.57°, torus 0.89° → 1.13°).
    /// Why the fallback depends on the cloud: on a clean sparse model with thin parts the
    /// flattest prefix is the near side (elephant.off: mean error 9.5° with it, 12.2° with the
    /// whole neighbourhood); on noise of the order of the spacing nothing is flat, the smallest
    /// sample's variation is biased low and it would be picked nearly everywhere (1M-point torus
    /// with noise 0.1% of the diagonal: 42.5° against 26.1°; Open3D's and PCL's plain PCA give
    /// 27.0°). A flat prefix is still taken on a noisy cloud: there it is mostly chance (26.1°
    /// against 25.2° with [`PcaScale::Full`] on that torus), but on a cloud where *every*
    /// neighbourhood reaches across a thin part (a sheet thinner than the neighbourhood, scanned
    /// from both sides: no whole-neighbourhood fit is flat, so the cloud counts as noisy) it is
    /// the only right fit. Cost: up to [`ADAPTIVE_SIZES`]`.len() − 1` more fits per non-flat
    /// point (1M-point noisy torus: PCA 0.49 s → 0.97 s on 2 threads).
    Adaptive {
        /// Largest acceptable surface variation, in `[0, 1/3]`. Default
        /// [`DEFAULT_MAX_SURFACE_VARIATION`].
        max_surface_variation: f64,
    },
}

impl Default for PcaScale {
    fn default() -> Self {
        PcaScale::Adaptive { max_surface_variation: DEFAULT_MAX_SURFACE_VARIATION }
    }
}

impl PcaScale {
    /// Checks the parameter.
    ///
    /// # Errors
    /// [`NormalsError::InvalidParameter`] for a `max_surface_variation` outside `[0, 1/3]` or NaN.
    pub fn validate(&self) -> Result<(), NormalsError> {
        match *self {
            PcaScale::Full => Ok(()),
            PcaScale::Adaptive { max_surface_variation: v } if (0.0..=1.0 / 3.0).contains(&v) => Ok(()),
            PcaScale::Adaptive { max_surface_variation: v } => {
                Err(NormalsError::InvalidParameter(format!("max_surface_variation must be in [0, 1/3], got {v}")))
            }
        }
    }
}

/// Quality of one point's PCA normal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum NormalFlag {
    /// A plane was fitted; the normal, frame and measures are meaningful.
    Ok,
    /// Fewer than [`MIN_NEIGHBOURS`] neighbours. With one distinct neighbour the fallback of
    /// [`NormalFlag::Collinear`] is used along the line to it, otherwise that of
    /// [`NormalFlag::Coincident`].
    TooFewNeighbours,
    /// The neighbourhood lies on a line (`λ1/λ2 <` [`COLLINEAR_RATIO`]): only the line direction
    /// is known. Fallback: `tangent1` = the line direction, normal = the unit vector orthogonal to
    /// it nearest the coordinate axis least aligned with it (a deterministic choice, not a
    /// surface normal).
    Collinear,
    /// All points of the neighbourhood coincide (see [`COINCIDENT_RELATIVE`]). Fallback:
    /// normal `+z`, frame `(+x, +y)`.
    Coincident,
}

/// An orthonormal tangent frame: `(tangent1, tangent2, normal)` is right-handed, i.e.
/// `tangent2 = normal × tangent1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalFrame {
    /// Principal direction: eigenvector of the largest eigenvalue `λ2`.
    pub tangent1: Vector3,
    /// Second tangent, `normal × tangent1` (the eigenvector of `λ1` up to sign).
    pub tangent2: Vector3,
}

/// PCA normals and per-point measures, one entry per point in every array.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PcaNormals {
    /// Unit normals (unoriented as computed here; oriented in place by the orientation step).
    /// Always unit length, also for flagged points (see [`NormalFlag`] for the fallbacks).
    pub normals: Vec<Vector3>,
    /// Local tangent frames, consistent with `normals` (see [`LocalFrame`]).
    pub frames: Vec<LocalFrame>,
    /// Covariance eigenvalues `[λ0, λ1, λ2]` ascending, in length² (variances, i.e. divided by
    /// the number of points of the neighbourhood, centre included); negatives from rounding are
    /// clamped to 0. Zero for a point without neighbours.
    pub eigenvalues: Vec<[f64; 3]>,
    /// Surface variation (curvature measure, Pauly et al.) `λ0 / (λ0 + λ1 + λ2)` ∈ `[0, 1/3]`:
    /// 0 on a plane, 1/3 for isotropic scatter; 0 when all eigenvalues are 0.
    pub surface_variation: Vec<f64>,
    /// Planarity `(λ1 − λ0) / λ2` ∈ `[0, 1]`: 1 for an isotropic disc, 0 for a line or a ball;
    /// 0 when `λ2 = 0`.
    pub planarity: Vec<f64>,
    /// Quality flag of each normal.
    pub flags: Vec<NormalFlag>,
    /// Number of neighbours (centre not counted) the plane was fitted to: the whole
    /// neighbourhood for [`PcaScale::Full`], the chosen prefix for [`PcaScale::Adaptive`].
    pub neighbours_used: Vec<u32>,
}

impl PcaNormals {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }

    /// Number of points with each flag, in the order `[Ok, TooFewNeighbours, Collinear,
    /// Coincident]`.
    pub fn flag_counts(&self) -> [usize; 4] {
        let mut c = [0; 4];
        for f in &self.flags {
            c[*f as usize] += 1;
        }
        c
    }

    /// Recomputes `tangent2 = normal × tangent1` for every point (after normals were flipped).
    pub fn refresh_frames(&mut self) {
        self.frames.par_iter_mut().zip(self.normals.par_iter()).for_each(|(f, n)| f.tangent2 = n.cross(f.tangent1));
    }
}

/// Result for one point.
#[derive(Clone, Copy)]
struct PointPca {
    normal: Vector3,
    tangent1: Vector3,
    eigenvalues: [f64; 3],
    flag: NormalFlag,
    used: u32,
}

impl PointPca {
    fn surface_variation(&self) -> f64 {
        let [l0, l1, l2] = self.eigenvalues;
        let sum = l0 + l1 + l2;
        if sum > 0.0 {
            l0 / sum
        } else {
            0.0
        }
    }
}

/// The unit vector orthogonal to the unit vector `t` nearest the coordinate axis least aligned
/// with `t` (first axis on ties).
fn orthogonal_to(t: Vector3) -> Vector3 {
    let a = t.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        Vector3::X
    } else if a.y <= a.z {
        Vector3::Y
    } else {
        Vector3::Z
    };
    (axis - t * t.dot(axis)).normalize()
}

fn line_fallback(direction: Vector3, eigenvalues: [f64; 3], flag: NormalFlag) -> PointPca {
    PointPca { normal: orthogonal_to(direction), tangent1: direction, eigenvalues, flag, used: 0 }
}

fn coincident_fallback(eigenvalues: [f64; 3], flag: NormalFlag) -> PointPca {
    PointPca { normal: Vector3::Z, tangent1: Vector3::X, eigenvalues, flag, used: 0 }
}

/// The PCA normal and tangent frame of point `i` fitted to `neighbours` (one point of
/// [`pca_normals`], same conventions and fallbacks), for callers that choose a point's neighbour
/// set themselves (`boundary::detect`'s second look).
pub(crate) fn point_fit(points: &[Point3], i: usize, neighbours: &[u32]) -> (Vector3, LocalFrame) {
    let r = point_pca_raw(points, i, neighbours);
    (r.normal, LocalFrame { tangent1: r.tangent1, tangent2: r.normal.cross(r.tangent1) })
}

fn point_pca(points: &[Point3], i: usize, neighbours: &[u32]) -> PointPca {
    let mut r = point_pca_raw(points, i, neighbours);
    r.used = neighbours.len() as u32;
    r
}

/// [`PcaScale::Adaptive`] for one point (see there) whose whole-neighbourhood fit `full` is not
/// flat enough: the largest flat prefix, else (`flattest_fallback`) the flattest Ok fit or
/// (otherwise) `full`.
fn point_pca_adaptive(
    points: &[Point3],
    i: usize,
    neighbours: &[u32],
    max_sv: f64,
    full: PointPca,
    flattest_fallback: bool,
) -> PointPca {
    if flattest_fallback {
        // Every prefix's exact fit competes (clean clouds: few points get here).
        let mut best = full;
        let mut best_sv = if full.flag == NormalFlag::Ok { full.surface_variation() } else { f64::INFINITY };
        for &k in ADAPTIVE_SIZES.iter().rev() {
            if k >= neighbours.len() {
                continue;
            }
            let r = point_pca(points, i, &neighbours[..k]);
            if r.flag != NormalFlag::Ok {
                continue;
            }
            let sv = r.surface_variation();
            if sv <= max_sv {
                return r;
            }
            if sv < best_sv {
                best = r;
                best_sv = sv;
            }
        }
        return best;
    }
    // Only a flat prefix can replace `full`: screen the prefixes by their surface variation
    // from one pass of running moments and closed-form eigenvalues (error far below
    // `SCREEN_SLACK`), and fit exactly only those that pass. The decision is the one exact fits
    // of every prefix would give.
    let sizes = prefix_screen(points, i, neighbours);
    for (k, sv) in sizes.into_iter().flatten() {
        if sv <= max_sv + SCREEN_SLACK {
            let r = point_pca(points, i, &neighbours[..k]);
            if is_flat(&r, max_sv) {
                return r;
            }
        }
    }
    full
}

/// Slack of the screening in [`point_pca_adaptive`]: the estimated surface variation of a prefix
/// may exceed the threshold by this much and the prefix is still fitted exactly. The estimate's
/// error is about `1e-8` at worst (see [`crate::linalg::symmetric_eigenvalues3`]).
const SCREEN_SLACK: f64 = 1e-6;

/// For each size of [`ADAPTIVE_SIZES`] below `neighbours.len()`, largest first, the size and an
/// estimate of the surface variation of the fit to the centre and that prefix: running sums of
/// `q = p_j − p_i` and `q qᵀ` in one pass, covariance `S₂/m − q̄ q̄ᵀ`, eigenvalues in closed form.
fn prefix_screen(points: &[Point3], i: usize, neighbours: &[u32]) -> [Option<(usize, f64)>; ADAPTIVE_SIZES.len()] {
    let mut out = [None; ADAPTIVE_SIZES.len()];
    let centre = points[i];
    let largest = ADAPTIVE_SIZES.iter().rev().copied().find(|&k| k < neighbours.len());
    let Some(largest) = largest else { return out };
    let (mut s1, mut s2) = (Vector3::ZERO, [0.0f64; 6]);
    let mut slot = 0;
    for (count, &j) in neighbours[..largest].iter().enumerate() {
        let q = points[j as usize] - centre;
        s1 += q;
        s2[0] += q.x * q.x;
        s2[1] += q.x * q.y;
        s2[2] += q.x * q.z;
        s2[3] += q.y * q.y;
        s2[4] += q.y * q.z;
        s2[5] += q.z * q.z;
        let k = count + 1;
        if ADAPTIVE_SIZES.contains(&k) {
            let inv = 1.0 / (k + 1) as f64;
            let m = s1 * inv;
            let c = [
                [s2[0] * inv - m.x * m.x, s2[1] * inv - m.x * m.y, s2[2] * inv - m.x * m.z],
                [0.0, s2[3] * inv - m.y * m.y, s2[4] * inv - m.y * m.z],
                [0.0, 0.0, s2[5] * inv - m.z * m.z],
            ];
            let v = symmetric_eigenvalues3(c).map(|x| x.max(0.0));
            let sum = v[0] + v[1] + v[2];
            let sv = if sum > 0.0 { v[0] / sum } else { 0.0 };
            out[slot] = Some((k, sv));
            slot += 1;
        }
    }
    out[..slot].reverse();
    out
}

/// Whether a fit is flat enough for [`PcaScale::Adaptive`] to keep it.
fn is_flat(p: &PointPca, max_sv: f64) -> bool {
    p.flag == NormalFlag::Ok && p.surface_variation() <= max_sv
}

fn point_pca_raw(points: &[Point3], i: usize, neighbours: &[u32]) -> PointPca {
    let centre = points[i];
    let m = (neighbours.len() + 1) as f64;
    let mut sum = Vector3::ZERO;
    for &j in neighbours {
        sum += points[j as usize] - centre;
    }
    let mean = sum / m;
    // The centre contributes q = 0, i.e. (0 − mean)(0 − mean)ᵀ.
    let (mut c00, mut c01, mut c02, mut c11, mut c12, mut c22) =
        (mean.x * mean.x, mean.x * mean.y, mean.x * mean.z, mean.y * mean.y, mean.y * mean.z, mean.z * mean.z);
    for &j in neighbours {
        let d = points[j as usize] - centre - mean;
        c00 += d.x * d.x;
        c01 += d.x * d.y;
        c02 += d.x * d.z;
        c11 += d.y * d.y;
        c12 += d.y * d.z;
        c22 += d.z * d.z;
    }
    let inv = 1.0 / m;
    let cov = [[c00 * inv, c01 * inv, c02 * inv], [c01 * inv, c11 * inv, c12 * inv], [c02 * inv, c12 * inv, c22 * inv]];
    let eig = symmetric_eigen3(cov);
    let values = eig.values.map(|v| v.max(0.0));
    let coord = centre.abs().max_element();
    let coincident = values[2] == 0.0 || values[2].sqrt() <= COINCIDENT_RELATIVE * coord;
    if neighbours.len() < MIN_NEIGHBOURS {
        // Zero or one neighbour: a line to a distinct neighbour, otherwise nothing.
        if !coincident {
            return line_fallback(eig.vectors[2], values, NormalFlag::TooFewNeighbours);
        }
        return coincident_fallback(values, NormalFlag::TooFewNeighbours);
    }
    if coincident {
        return coincident_fallback(values, NormalFlag::Coincident);
    }
    if values[1] < COLLINEAR_RATIO * values[2] {
        return line_fallback(eig.vectors[2], values, NormalFlag::Collinear);
    }
    PointPca { normal: eig.vectors[0], tangent1: eig.vectors[2], eigenvalues: values, flag: NormalFlag::Ok, used: 0 }
}

/// Points per parallel chunk (progress and cancellation granularity).
const CHUNK: usize = 4096;

/// PCA normals of every point from its neighbourhood (see the module docs for the conventions).
///
/// Runs in parallel; each point is computed independently, so the result is bitwise identical
/// for any number of threads. Cost: `O(n k)`.
///
/// # Errors
/// [`NormalsError::NeighbourhoodMismatch`] if `neighbourhoods` does not have one entry per point,
/// [`NormalsError::NeighbourOutOfRange`] for a neighbour index `≥ points.len()`,
/// [`NormalsError::NonFinite`] for a point with a NaN or infinite coordinate.
///
/// # Example
/// ```
/// use pointweave::neighbourhood::{compute, Neighbourhood};
/// use pointweave::normals::{pca_normals, NormalFlag};
/// use pointweave::progress::NoProgress;
/// use pointweave::spatial::BruteForce;
/// use pointweave::Point3;
///
/// let points: Vec<Point3> = (0..25).map(|i| Point3::new((i % 5) as f64, (i / 5) as f64, 2.0)).collect();
/// let index = BruteForce::new(&points).unwrap();
/// let nb = compute(&index, Neighbourhood::Knn { k: 8 }, &NoProgress).unwrap();
/// let pca = pca_normals(&points, &nb).unwrap();
/// assert!(pca.flags.iter().all(|f| *f == NormalFlag::Ok));
/// assert!(pca.normals.iter().all(|n| (n.z.abs() - 1.0).abs() < 1e-12));
/// ```
pub fn pca_normals(points: &[Point3], neighbourhoods: &Neighbourhoods) -> Result<PcaNormals, NormalsError> {
    pca_normals_with_progress(points, neighbourhoods, &crate::progress::NoProgress)
}

/// [`pca_normals`] reporting progress (stage `"pca normals"`) and honouring cancellation.
///
/// # Errors
/// As [`pca_normals`], plus [`NormalsError::Cancelled`].
pub fn pca_normals_with_progress(
    points: &[Point3],
    neighbourhoods: &Neighbourhoods,
    progress: &dyn Progress,
) -> Result<PcaNormals, NormalsError> {
    pca_normals_scaled(points, neighbourhoods, PcaScale::Full, progress)
}

/// [`pca_normals_with_progress`] with a choice of [`PcaScale`]: [`PcaScale::Full`] is
/// [`pca_normals`]; [`PcaScale::Adaptive`] gives the same result wherever the whole
/// neighbourhood is flat enough and fits up to [`ADAPTIVE_SIZES`]`.len()` more prefixes at the
/// other points (so its cost grows only with the number of non-flat neighbourhoods). Bitwise
/// identical for any number of threads.
///
/// # Errors
/// As [`pca_normals_with_progress`], plus [`NormalsError::InvalidParameter`] from
/// [`PcaScale::validate`].
pub fn pca_normals_scaled(
    points: &[Point3],
    neighbourhoods: &Neighbourhoods,
    scale: PcaScale,
    progress: &dyn Progress,
) -> Result<PcaNormals, NormalsError> {
    scale.validate()?;
    let n = points.len();
    if neighbourhoods.len() != n {
        return Err(NormalsError::NeighbourhoodMismatch { points: n, neighbourhoods: neighbourhoods.len() });
    }
    if let Some(point) = crate::types::first_non_finite(points) {
        return Err(NormalsError::NonFinite { point });
    }
    if let Some((point, neighbour)) = neighbourhoods.first_out_of_range(n) {
        return Err(NormalsError::NeighbourOutOfRange { point, neighbour: neighbour as usize });
    }
    progress.start("pca normals", n as u64);
    let chunks: Vec<Result<Vec<PointPca>, NormalsError>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            if progress.is_cancelled() {
                return Err(NormalsError::Cancelled);
            }
            let range = c * CHUNK..((c + 1) * CHUNK).min(n);
            let out: Vec<PointPca> = range.map(|i| point_pca(points, i, neighbourhoods.of(i))).collect();
            if matches!(scale, PcaScale::Full) {
                progress.advance(out.len() as u64);
            }
            Ok(out)
        })
        .collect();
    let mut chunks = chunks.into_iter().collect::<Result<Vec<_>, _>>()?;
    if let PcaScale::Adaptive { max_surface_variation: t } = scale {
        // Second pass over the fits that are not flat. On a clean cloud (most fits flat) they
        // take the flattest prefix when none is flat enough; on a noisy one the whole
        // neighbourhood (see `PcaScale::Adaptive`).
        let flat: usize = chunks.iter().map(|c| c.iter().filter(|p| is_flat(p, t)).count()).sum();
        let clean = flat as f64 >= CLEAN_FLAT_FRACTION * n as f64;
        let done: Vec<Result<(), NormalsError>> = chunks
            .par_iter_mut()
            .enumerate()
            .map(|(c, chunk)| {
                if progress.is_cancelled() {
                    return Err(NormalsError::Cancelled);
                }
                for (j, p) in chunk.iter_mut().enumerate() {
                    if !is_flat(p, t) {
                        let i = c * CHUNK + j;
                        *p = point_pca_adaptive(points, i, neighbourhoods.of(i), t, *p, clean);
                    }
                }
                progress.advance(chunk.len() as u64);
                Ok(())
            })
            .collect();
        done.into_iter().collect::<Result<Vec<()>, _>>()?;
    }
    let mut result = PcaNormals {
        normals: Vec::with_capacity(n),
        frames: Vec::with_capacity(n),
        eigenvalues: Vec::with_capacity(n),
        surface_variation: Vec::with_capacity(n),
        planarity: Vec::with_capacity(n),
        flags: Vec::with_capacity(n),
        neighbours_used: Vec::with_capacity(n),
    };
    for chunk in chunks {
        for p in chunk {
            let [l0, l1, l2] = p.eigenvalues;
            let sum = l0 + l1 + l2;
            result.normals.push(p.normal);
            result.frames.push(LocalFrame { tangent1: p.tangent1, tangent2: p.normal.cross(p.tangent1) });
            result.eigenvalues.push(p.eigenvalues);
            result.surface_variation.push(if sum > 0.0 { l0 / sum } else { 0.0 });
            result.planarity.push(if l2 > 0.0 { (l1 - l0) / l2 } else { 0.0 });
            result.flags.push(p.flag);
            result.neighbours_used.push(p.used);
        }
    }
    progress.finish();
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nb_all(n: usize) -> Neighbourhoods {
        let mut nb = Neighbourhoods { offsets: vec![0], indices: vec![], distances: vec![] };
        for i in 0..n {
            for j in 0..n {
                if i != j {
                    nb.indices.push(j as u32);
                    nb.distances.push(0.0);
                }
            }
            nb.offsets.push(nb.indices.len());
        }
        nb
    }

    #[test]
    fn tilted_square_and_frames() {
        let n = Vector3::new(1.0, 2.0, 2.0) / 3.0;
        let t = orthogonal_to(n);
        let s = n.cross(t);
        let pts: Vec<Point3> =
            [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.3)].iter().map(|(a, b)| t * *a + s * *b).collect();
        let pca = pca_normals(&pts, &nb_all(5)).unwrap();
        for i in 0..5 {
            assert_eq!(pca.flags[i], NormalFlag::Ok);
            assert!(1.0 - pca.normals[i].dot(n).abs() < 1e-14);
            let f = pca.frames[i];
            assert!((f.tangent1.cross(f.tangent2) - pca.normals[i]).length() < 1e-14);
            assert!(pca.surface_variation[i] < 1e-15);
            assert!(pca.planarity[i] > 0.0 && pca.planarity[i] <= 1.0);
        }
    }

    #[test]
    fn degenerate_flags_and_fallbacks() {
        // Collinear.
        let line: Vec<Point3> = (0..4).map(|i| Point3::new(i as f64, 2.0 * i as f64, 0.0)).collect();
        let pca = pca_normals(&line, &nb_all(4)).unwrap();
        let dir = Vector3::new(1.0, 2.0, 0.0).normalize();
        for i in 0..4 {
            assert_eq!(pca.flags[i], NormalFlag::Collinear);
            assert!(pca.normals[i].dot(dir).abs() < 1e-12);
            assert!((pca.normals[i].length() - 1.0).abs() < 1e-12);
            assert!((pca.normals[i] - Vector3::Z).length() < 1e-12, "nearest the z axis: {:?}", pca.normals[i]);
        }
        // Coincident.
        let same = vec![Point3::new(1.0, 1.0, 1.0); 3];
        let pca = pca_normals(&same, &nb_all(3)).unwrap();
        assert!(pca.flags.iter().all(|f| *f == NormalFlag::Coincident));
        assert!(pca.normals.iter().all(|n| *n == Vector3::Z));
        // Too few neighbours.
        let two = vec![Point3::ZERO, Point3::X];
        let pca = pca_normals(&two, &nb_all(2)).unwrap();
        assert_eq!(pca.flags, vec![NormalFlag::TooFewNeighbours; 2]);
        assert!(pca.normals[0].dot(Vector3::X).abs() < 1e-15);
        let one = vec![Point3::ZERO];
        let pca = pca_normals(&one, &nb_all(1)).unwrap();
        assert_eq!(pca.flags, vec![NormalFlag::TooFewNeighbours]);
        assert_eq!(pca.eigenvalues, vec![[0.0; 3]]);
        assert_eq!(pca.flag_counts(), [0, 1, 0, 0]);
    }

    #[test]
    fn input_errors_name_the_point() {
        let pts = vec![Point3::ZERO, Point3::X, Point3::Y];
        let mut nb = nb_all(3);
        assert!(matches!(
            pca_normals(&pts[..2], &nb),
            Err(NormalsError::NeighbourhoodMismatch { points: 2, neighbourhoods: 3 })
        ));
        nb.indices[3] = 9; // point 1's second neighbour
        assert!(matches!(pca_normals(&pts, &nb), Err(NormalsError::NeighbourOutOfRange { point: 1, neighbour: 9 })));
        let bad = vec![Point3::ZERO, Point3::new(0.0, f64::NAN, 0.0), Point3::Y];
        assert!(matches!(pca_normals(&bad, &nb_all(3)), Err(NormalsError::NonFinite { point: 1 })));
    }
}
