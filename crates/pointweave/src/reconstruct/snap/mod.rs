//! Volumetric snapping (thesis chapter 8, Algorithm 6): a closed, manifold, interpolating
//! triangulation of a closed point cloud of any genus.
//!
//! 1. **Delaunay cover**: the union of the local Delaunay fans of the points
//!    ([`crate::local_delaunay::delaunay_cover`]), a barrier between inside and outside.
//! 2. **Voxelization** ([`voxelize`](self)): every voxel a cover triangle touches is black (exact
//!    triangle/box test, no sampling gaps), then the black set is made *well-composed*
//!    (`well_composed`: only white voxels turn black) so that its boundary is a 2-manifold; before
//!    that, a morphological closing (`closing`) fills the gaps that the cover of a randomly
//!    sampled cloud has where its local triangulations disagree.
//! 3. **Outer-surface tracing** (`trace`): from the face on the −x side of the lexicographically
//!    first black voxel, a face walk over the outer boundary only (memory ∝ surface, not volume);
//!    one seed per black component, components enclosed by an earlier surface skipped (ray parity).
//! 4. **Snapping as collapses** (`collapse`): every grid vertex's nearest input point, each quad
//!    split along the diagonal with the closer snapped ends, then grid edges whose ends share a
//!    nearest point collapsed under the link condition. The mesh stays a closed 2-manifold of the
//!    traced surface's genus throughout, so the thesis's clean-up (degenerate, duplicate and
//!    opposite triangles, non-manifold edges and vertices) has nothing left to repair.
//! 5. **Optimization**: normal-guided edge flips ([`super::flips`]), removal of fold vertices,
//!    then the folds left (normal against the outward normals of their corners) are repaired in
//!    place where they can be (`patch`, ours: the disc of triangles around a fold re-triangulated
//!    by constrained Delaunay in its plane, with the same directed boundary); only if some stay
//!    does the smooth-snap iteration run: grid vertices within two rings of a fold are smoothed
//!    (umbrella step μ) and everything is snapped again; the iterate with the fewest folds is
//!    kept. On the 1M-point torus the 7 folds left after the removal are 7 patches, and the
//!    smooth-snap round (a whole second snapping, 10 s) is not needed; on the development-set
//!    clouds the patches lower the folds left on 10 models and the self-intersecting faces (of
//!    `metrics.py`) on all 8 looked at (e.g. refined_elephant 8 → 0, homer 16 → 4).
//!
//! **Choices** (ALGORITHMS.md leaves them open):
//! * Voxel size: `0.5 ×` the mean nearest-neighbour spacing by default ([`VoxelSize`]), the
//!   thesis's Delaunay-like setting; about four grid vertices per point, so nearly every point
//!   is some grid vertex's nearest point. Coarser grids (1–3 spacings) give decimated meshes with
//!   fewer points; thin parts then merge and tunnels narrower than about two voxels close (the
//!   genus drops), which the report shows. Finer grids can leak through gaps of the cover.
//! * Holes: a cloud with holes lets the outside in; the outer surface then wraps both sides of the
//!   sheet and the same points are reached from opposite sides. When more than
//!   [`SnapParams::leak_share`] of the used points are reached from both sides, the method refuses
//!   with [`SnapError::Holes`] and names `--method holes` instead of returning a double wall.
//!   Holes narrower than the fans of their rim (about three spacings in radius with k = 32) are
//!   bridged by the cover and come out closed over, without a warning; the boundary stage
//!   (`--method auto` runs it first) is the check for those.
//! * Default voxel 1.0 spacing and k = 32, not the thesis's 0.5 and 12: on randomly sampled
//!   clouds smaller k misses Delaunay neighbours, the fans leave gaps and a 0.5 grid leaks
//!   through them. When the grid leaks anyway, the same grid is tried with the closing, then a
//!   relative voxel size is coarsened by 1.5 up to [`SnapParams::coarsen_on_leak`] times before
//!   the cloud is declared to have holes. The closing is not the first attempt because it fills
//!   narrow slots and tunnels: starting with it changed the genus of anchor_dense (4 → 0), eight
//!   (2 → 0), knot (1 → 5), knot1 (4 → 3) and dino (1 → 0). On more than one thread the closing's
//!   surface is traced alongside the first attempt's (both tracers are sequential), so a leak
//!   costs no extra wall time; the result is the same on any thread count.
//! * Regular samplings first: 32-neighbour fans also reach across narrow gaps of the shape and
//!   bridge them (extra handles, closed tunnels). When the sampling is regular (`regular`: the
//!   median `d₈ / d₁` below 2.6, as for mesh vertices or a scanner's grid, against about 3.2 for a
//!   random sample), the first attempt uses fans of the 16 nearest neighbours (with normals from
//!   them) on a 0.7-spacing grid, and the default attempts follow only if it leaks
//!   ([`SnapParams::narrow_first`]). Of the 36 closed development-set vertex clouds this gives
//!   dino, double-torus-example, elephant, knot1 and triceratops their reference genus (24 right,
//!   was 19); random samples never take this path, so nothing is lost at 1M points.
//! * Unused points stay in the output as unreferenced vertices: vertices are the input points in
//!   input order, with their attributes.

mod closing;
mod collapse;
mod grid;
mod insert;
mod mates;
pub(crate) mod patch;
mod regular;
mod trace;
mod voxel_set;
mod voxelize;
mod well_composed;

use std::cell::OnceCell;
use std::time::Instant;

use rayon::prelude::*;
use rustc_hash::FxHashSet;

use self::collapse::{collapse_to_points, CollapseCounts, CollapseMesh};
use self::grid::{dir_vector, face_corners, pack, unpack, xyz_order, Grid, CELLS, MARGIN};
use self::voxel_set::{FaceSet, VoxelSet};
use crate::graph::UnionFind;
use crate::local_delaunay::{delaunay_cover, LocalDelaunayError};
use crate::mesh::{topology_report, MeshError, TopologyReport};
use crate::neighbourhood::{average_spacing, NeighbourhoodError};
use crate::normals::NormalsError;
use crate::progress::Progress;
use crate::spatial::{Neighbour, SpatialIndex};
use crate::surface::SurfaceSample;
use crate::types::{Aabb, Point3, TriMesh, Vector3};

use super::flips::flip_to_normals;
use super::meshless::{flipped_against, is_flipped};

/// The voxel edge length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VoxelSize {
    /// A multiple of the mean nearest-neighbour spacing (scale-free; the default 0.5).
    Spacings(f64),
    /// An absolute length in the units of the points.
    Absolute(f64),
}

/// Parameters of [`snap`].
#[derive(Clone, Debug, PartialEq)]
pub struct SnapParams {
    /// Neighbours per point for the normals and the local Delaunay fans of the cover (32: with
    /// fewer, the fans of randomly sampled clouds miss Delaunay neighbours and the cover leaks).
    pub k: usize,
    /// Voxel size (`Spacings(1.0)`; the thesis's 0.5 leaks through the cover gaps of randomly
    /// sampled clouds).
    pub voxel: VoxelSize,
    /// Smooth-snap iterations at most (10).
    pub smooth_snap_iterations: usize,
    /// Umbrella step of the smooth-snap iteration (0.5).
    pub smooth_step: f64,
    /// Normal-guided edge flips before the smooth-snap iteration (on).
    pub edge_flips: bool,
    /// Share of used points reached from both sides above which the cloud is said to have holes
    /// (0.05).
    pub leak_share: f64,
    /// With a relative voxel size: how many times to retry at 1.5 × the voxel size when the
    /// outside leaks in (a closed but unevenly sampled cloud whose cover has gaps) before
    /// refusing with [`SnapError::Holes`] (2).
    pub coarsen_on_leak: usize,
    /// Close the gaps of the Delaunay cover with a morphological closing of the black voxels by
    /// the 3×3×3 box (`closing`; on). Off, a randomly sampled cloud of a million points
    /// leaks through the cover at one spacing.
    pub close_gaps: bool,
    /// Add to the cover, across every rim edge of every fan, the Delaunay mate triangle of the
    /// point's projected neighbours (`mates`; on): it closes the holes that nearly cocircular
    /// points leave in the union of fans.
    pub mate_triangles: bool,
    /// Insert the points no grid vertex snapped to into the triangle of a nearby vertex they
    /// project into (a 1→3 split, then normal-guided flips; on). Off, a scan with uneven density
    /// uses 85–90% of its points at the default grid; on, nearly all. Splits keep the mesh a closed
    /// manifold of the same genus. Only when the voxel asked for is at most one spacing: a
    /// coarser grid asks for a decimated mesh.
    pub insert_unused: bool,
    /// For a regular sampling (median `d₈ / d₁` below 2.6: mesh vertices, a scanner's grid), try
    /// first the cover of fans among the 16 nearest neighbours on a 0.7 × finer grid, and fall
    /// back to the default attempts if it leaks (on; only with a relative voxel size of at most
    /// one spacing). The wide fans reach across narrow gaps of the shape and bridge them.
    pub narrow_first: bool,
    /// Cap on the voxel tests of the voxelization (bounding-box cells summed over the cover
    /// triangles), against a voxel size far below the spacing (4·10⁹).
    pub max_voxel_tests: u64,
}

impl Default for SnapParams {
    fn default() -> Self {
        SnapParams {
            k: 32,
            voxel: VoxelSize::Spacings(1.0),
            coarsen_on_leak: 2,
            close_gaps: true,
            insert_unused: true,
            mate_triangles: true,
            narrow_first: true,
            smooth_snap_iterations: 10,
            smooth_step: 0.5,
            edge_flips: true,
            leak_share: 0.05,
            max_voxel_tests: 4_000_000_000,
        }
    }
}

/// Why [`snap`] failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SnapError {
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// Normals or neighbourhoods could not be computed (too few points, all identical, ...).
    #[error("normals: {0}")]
    Sample(#[from] NormalsError),
    /// The spacing could not be measured.
    #[error("spacing: {0}")]
    Spacing(#[from] NeighbourhoodError),
    /// The local Delaunay fans could not be built.
    #[error("Delaunay cover: {0}")]
    Cover(#[from] LocalDelaunayError),
    /// The points span more voxels per axis than the grid holds.
    #[error(
        "the points span {cells} voxels of size {voxel_size:e} along {axis}, more than the grid's {max}: use a \
         larger --voxel-size or --resolution"
    )]
    GridTooLarge {
        /// The axis (`x`, `y` or `z`).
        axis: char,
        /// Voxels needed.
        cells: u64,
        /// Voxels available.
        max: u64,
        /// The voxel size.
        voxel_size: f64,
    },
    /// The voxel size is so small against the cover that voxelizing it would not end in time.
    #[error(
        "voxel size {voxel_size:e} is {ratio:.3} × the point spacing: the voxelization would test {tests} voxels \
         (cap {cap}); use a larger --voxel-size or --resolution"
    )]
    TooFine {
        /// The voxel size.
        voxel_size: f64,
        /// Voxel size / spacing.
        ratio: f64,
        /// Voxel tests needed.
        tests: u64,
        /// The cap ([`SnapParams::max_voxel_tests`]).
        cap: u64,
    },
    /// The cloud is not closed: the outside leaked through a hole in the cover.
    #[error(
        "the cloud has holes: {double_sided} of the {used} points reached are reached from both sides (the outside \
         leaked in through a gap in the surface, e.g. around point {example}); volumetric snapping needs a closed \
         cloud — use --method holes for a cloud with boundaries, or, if the cloud is closed but unevenly sampled, a \
         larger --resolution (e.g. 1.5) so that the voxels close the gaps"
    )]
    Holes {
        /// Points reached from both sides.
        double_sided: usize,
        /// Points reached at all.
        used: usize,
        /// One such point.
        example: usize,
    },
    /// Even the last attempt's grid vertices could not all get points of their own, so the mesh
    /// would not be a closed manifold (it is not returned).
    #[error(
        "the snapped mesh would not be a closed manifold ({non_manifold_edges} non-manifold edges, \
         {degenerate_faces} degenerate triangles; {shared_points} grid vertices left sharing a point) at voxel size \
         {voxel_size:e}: the cloud is too sparse or uneven for this grid; try a larger --resolution"
    )]
    NotManifold {
        /// Non-manifold edges.
        non_manifold_edges: usize,
        /// Triangles with a repeated vertex.
        degenerate_faces: usize,
        /// Grid vertices that kept a point another vertex has.
        shared_points: usize,
        /// The voxel size of the last attempt.
        voxel_size: f64,
    },
    /// The cover gave no surface with enough points (fewer than 4 distinct points).
    #[error("no closed surface of at least 4 points was found (the cover has {cover_triangles} triangles)")]
    NoSurface {
        /// Triangles in the cover.
        cover_triangles: usize,
    },
    /// The output mesh failed its own check (a bug).
    #[error("output mesh: {0}")]
    Mesh(#[from] MeshError),
    /// The caller cancelled.
    #[error("cancelled")]
    Cancelled,
}

/// The result of [`snap`].
#[derive(Clone, Debug)]
pub struct SnapResult {
    /// The mesh: every input point as a vertex (input order), the triangles on the used ones.
    pub mesh: TriMesh,
    /// Mean nearest-neighbour spacing of the points.
    pub spacing: f64,
    /// The voxel size used.
    pub voxel_size: f64,
    /// Triangles of the Delaunay cover.
    pub cover_triangles: usize,
    /// Black voxels (cover voxels plus the well-composed repair).
    pub black_voxels: usize,
    /// Voxels turned black by the well-composed repair.
    pub repair_voxels: usize,
    /// Voxels turned black by the closing of the cover's gaps ([`SnapParams::close_gaps`]).
    pub closing_voxels: usize,
    /// Faces of the traced outer surfaces.
    pub traced_faces: usize,
    /// Bytes held by the tracer: the black set and the visited-face map.
    pub tracer_bytes: usize,
    /// Traced outer surfaces kept (one per separate closed piece).
    pub surfaces: usize,
    /// Black components skipped because they lie inside an earlier surface.
    pub nested_skipped: usize,
    /// Surfaces dropped because they reached fewer than 4 distinct points.
    pub pieces_dropped: usize,
    /// Grid vertices of the traced surfaces.
    pub grid_vertices: usize,
    /// Input points that are vertices of the mesh.
    pub points_used: usize,
    /// Points reached from both sides (see [`SnapError::Holes`]).
    pub double_sided_points: usize,
    /// Vertices that shared a point after the collapses and were collapsed into a neighbour.
    pub duplicates_collapsed: usize,
    /// Vertices that shared a point and were moved to an unused point.
    pub duplicates_moved: usize,
    /// Vertices of folded triangles removed (collapsed into a neighbour) after the flips.
    pub fold_vertices_removed: usize,
    /// Patches around the folds left after that, re-triangulated in their plane (`patch`).
    pub fold_patches: usize,
    /// Edge flips made.
    pub edge_flips: usize,
    /// Points that no grid vertex snapped to, inserted afterwards into the triangle they
    /// project into ([`SnapParams::insert_unused`]).
    pub points_inserted: usize,
    /// Folded triangles before any optimization.
    pub folds_initial: usize,
    /// Folded triangles left (normal against the outward normals of the corners).
    pub folds: usize,
    /// Smooth-snap iterations run.
    pub smooth_snap_iterations: usize,
    /// Attempts that leaked before this one (0: the first grid held; see
    /// [`SnapParams::close_gaps`] and [`SnapParams::coarsen_on_leak`]).
    pub leak_retries: usize,
    /// Whether the cover's gaps were closed (the first attempt leaked).
    pub gaps_closed: bool,
    /// Neighbours the fans of the cover that held were built from: [`SnapParams::k`], or 16 for
    /// the narrow cover of a regular sampling ([`SnapParams::narrow_first`]).
    pub fan_neighbours: usize,
    /// The sampling's median `d₈ / d₁` (about 3.2 for random samples, below 2.6 regular; NaN
    /// when it could not be measured).
    pub sampling_regularity: f64,
    /// Topology of the output (the `pointweave check` report).
    pub topology: TopologyReport,
    /// Wall time per stage, seconds.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

/// Triangulates the closed cloud `points` by volumetric snapping (module docs). `normals`, if
/// given and all finite and non-zero, are used for the local Delaunay fans instead of estimated
/// ones.
///
/// # Errors
/// [`SnapError`]: bad parameters or input, a grid too large or too fine for the points, or a
/// cloud with holes.
pub fn snap(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    params: &SnapParams,
    progress: &dyn Progress,
) -> Result<SnapResult, SnapError> {
    check_params(params)?;
    let mut stages: Vec<(&'static str, f64)> = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut Vec<(&'static str, f64)>| {
        stages.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let sample = SurfaceSample::build(points, normals, params.k, progress)?;
    let spacing = average_spacing(&sample.tree)?;
    lap("normals", &mut stages);
    // A regular sampling tries the narrow cover on a finer grid first (`regular`).
    let regularity = regular::sampling_regularity(&sample.neighbourhoods);
    let narrow_first = params.narrow_first
        && sample.k > regular::NARROW_K
        && regularity.is_some_and(|r| r < regular::REGULAR_MAX)
        && matches!(params.voxel, VoxelSize::Spacings(r) if r <= 1.0);
    // The narrow cover on its own sample of the 16 nearest (normals too: on a small cloud 32
    // neighbours smooth the normals across thin parts). It is only a first try: if its sample
    // cannot be built, the default attempts run alone. The default cover is built when needed.
    let build = |on: &SurfaceSample| -> Result<(Vec<[Point3; 3]>, usize), SnapError> {
        progress.start("Delaunay cover", 0);
        let built = build_cover(on, params.mate_triangles);
        progress.finish();
        built
    };
    let narrow: Option<(SurfaceSample, Vec<[Point3; 3]>, usize)> = narrow_first
        .then(|| {
            let own = SurfaceSample::build(points, normals, regular::NARROW_K, progress).ok()?;
            let (t, c) = build(&own).ok()?;
            Some((own, t, c))
        })
        .flatten();
    let narrow_first = narrow.is_some();
    let full: OnceCell<(Vec<[Point3; 3]>, usize)> = OnceCell::new();
    let cover_of = |narrow_cover: bool| -> Result<(&SurfaceSample, &[[Point3; 3]], usize), SnapError> {
        if let (true, Some((own, t, c))) = (narrow_cover, &narrow) {
            return Ok((own, t, *c));
        }
        if full.get().is_none() {
            let _ = full.set(build(&sample)?);
        }
        let (t, c) = full.get().expect("set above");
        Ok((&sample, t, *c))
    };
    cover_of(narrow_first)?;
    lap("cover", &mut stages);
    if progress.is_cancelled() {
        return Err(SnapError::Cancelled);
    }

    let base = match params.voxel {
        VoxelSize::Spacings(r) => r * spacing,
        VoxelSize::Absolute(h) => h,
    };
    if !(base.is_finite() && base > 0.0) {
        return Err(SnapError::InvalidParameter(format!(
            "voxel size {base:e} (spacing {spacing:e}) must be positive and finite"
        )));
    }
    // Attempts (narrow cover?, voxel size, closing?): the narrow cover on a finer grid for a
    // regular sampling; then as asked; then, if the outside leaks in, with the cover's gaps
    // closed; then coarser (relative voxel sizes only).
    let mut attempts = Vec::new();
    if narrow_first {
        attempts.push((true, base * regular::NARROW_RESOLUTION, false));
    }
    attempts.push((false, base, false));
    if params.close_gaps {
        attempts.push((false, base, true));
    }
    if matches!(params.voxel, VoxelSize::Spacings(_)) {
        let mut h = base;
        for _ in 0..params.coarsen_on_leak {
            h *= 1.5;
            attempts.push((false, h, params.close_gaps));
        }
    }
    // Insertion fills the mesh up to every point; a grid asked coarser than the spacing asks for
    // a decimated mesh, so it gets none.
    let insert = params.insert_unused && base <= spacing * (1.0 + 1e-9);
    let mut last_leak = None;
    let mut voxels = None;
    for (attempt, &(narrow_cover, h, closing)) in attempts.iter().enumerate() {
        let last = attempt + 1 == attempts.len();
        let close_next = attempts.get(attempt + 1).is_some_and(|&(n, next, c)| n == narrow_cover && c && next == h);
        let at = (h, closing, last, close_next);
        let (on, triangles, count) = cover_of(narrow_cover)?;
        let cover = Cover { triangles, count, spacing, insert };
        match snap_at(points, on, &cover, at, &mut voxels, params, progress, &mut stages) {
            Ok(None) => {}
            Err(leak @ SnapError::Holes { .. }) => last_leak = Some(leak),
            Ok(Some(mut r)) => {
                r.leak_retries = attempt;
                r.gaps_closed = closing;
                r.fan_neighbours = on.k;
                r.sampling_regularity = regularity.unwrap_or(f64::NAN);
                return Ok(r);
            }
            Err(e) => return Err(e),
        }
    }
    let cover_triangles = full.get().map(|c| c.1).or(narrow.as_ref().map(|c| c.2)).unwrap_or(0);
    Err(last_leak.unwrap_or(SnapError::NoSurface { cover_triangles }))
}

/// The Delaunay cover of `sample` (its fans, with their Delaunay mates when `mates`) as point
/// triples, and its triangle count.
fn build_cover(sample: &SurfaceSample, mates: bool) -> Result<(Vec<[Point3; 3]>, usize), SnapError> {
    let points = sample.points();
    let dn = sample.delaunay()?;
    let mut cover: Vec<[u32; 3]> = delaunay_cover(dn).into_iter().map(|(t, _)| t).collect();
    if mates {
        cover.extend(mates::mate_triangles(sample, dn));
        cover.par_sort_unstable();
        cover.dedup();
    }
    let count = cover.len();
    Ok((cover.iter().map(|t| t.map(|i| points[i as usize])).collect(), count))
}

/// The traced outer surfaces of the voxels `sorted` (the cover's, sorted), after the closing
/// when `closing` and the well-composed repair, with what was counted on the way.
struct VoxelSurface {
    traced: Traced,
    tracer_bytes: usize,
    black_voxels: usize,
    repair_voxels: usize,
    closing_voxels: usize,
    /// [`back_to_back_share`] of the traced faces.
    back_to_back: f64,
}

/// Closing (when asked), well-composed repair and tracing of the voxels `sorted` at size `h`.
fn voxel_surface(mut sorted: Vec<u64>, closing: bool, h: f64) -> Result<VoxelSurface, SnapError> {
    let cover_voxels = sorted.len();
    if closing {
        sorted = closing::close(&sorted);
    }
    let closing_voxels = sorted.len() - cover_voxels;
    let mut black = VoxelSet::from_keys(&sorted);
    let cap = sorted.len().max(1000);
    let repair_voxels = match well_composed::make_well_composed(&mut black, &mut sorted, cap) {
        Ok(n) => n,
        Err(n) => {
            return Err(SnapError::InvalidParameter(format!(
                "the voxel grid needed more than {n} repair voxels to become well-composed: the voxel size {h:e} is \
                 far too fine for this cloud; use a larger --voxel-size or --resolution"
            )))
        }
    };
    let traced = trace_components(&black, &sorted);
    let back_to_back = back_to_back_share(&traced);
    let tracer_bytes = black.bytes() + traced.visited.bytes() + sorted.capacity() * 8;
    Ok(VoxelSurface { back_to_back, tracer_bytes, black_voxels: black.len(), repair_voxels, closing_voxels, traced })
}

/// The cover triangles and what was measured on the way to them.
struct Cover<'a> {
    triangles: &'a [[Point3; 3]],
    count: usize,
    spacing: f64,
    /// Whether to insert the unused points at the end.
    insert: bool,
}

/// Steps 2–5 at voxel size `h`, with or without the closing. A leak is `Err(Holes)`, or `Ok(None)`
/// when the quick test after tracing sees it on an attempt that is not the `last`. When the next
/// attempt is the same voxel size with the closing (`close_next`), its surface is traced
/// alongside and handed to it in `cache`.
#[allow(clippy::too_many_arguments)]
fn snap_at(
    points: &[Point3],
    sample: &SurfaceSample,
    cover: &Cover<'_>,
    (h, closing, last, close_next): (f64, bool, bool, bool),
    cache: &mut Option<(f64, Result<VoxelSurface, SnapError>)>,
    params: &SnapParams,
    progress: &dyn Progress,
    stages: &mut Vec<(&'static str, f64)>,
) -> Result<Option<SnapResult>, SnapError> {
    let (triangles, cover_triangles, spacing) = (cover.triangles, cover.count, cover.spacing);
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut Vec<(&'static str, f64)>| {
        stages.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    // The grid.
    let bbox = Aabb::from_points(points).ok_or(SnapError::NoSurface { cover_triangles })?;
    let grid = Grid { origin: bbox.min - Point3::splat(MARGIN as f64 * h), h };
    let size = bbox.size();
    for (axis, name) in [(0, 'x'), (1, 'y'), (2, 'z')] {
        let cells = (size[axis] / h).ceil() as u64 + 2 * MARGIN + 2;
        if !(size[axis] / h).is_finite() || cells >= CELLS {
            return Err(SnapError::GridTooLarge { axis: name, cells, max: CELLS, voxel_size: h });
        }
    }
    let tests = voxelize::bbox_volume(&grid, triangles);
    if tests > params.max_voxel_tests {
        return Err(SnapError::TooFine { voxel_size: h, ratio: h / spacing, tests, cap: params.max_voxel_tests });
    }
    progress.start("voxelization", 0);
    let cached = match cache.take() {
        Some((size, surface)) if size == h && closing => Some(surface),
        _ => None,
    };
    let sorted = if cached.is_some() { Vec::new() } else { voxelize::voxelize(&grid, triangles) };
    progress.finish();
    lap("voxelization", stages);
    if progress.is_cancelled() {
        return Err(SnapError::Cancelled);
    }

    // Outer surfaces, one per black component not enclosed by an earlier one. When the attempt
    // with the closing would follow at this voxel size, it is traced alongside (speculatively:
    // the tracer is sequential, so on two threads it costs no wall time, and a leak then costs
    // nothing more than the quick test).
    progress.start("surface tracing", 0);
    let speculate = !closing && !last && close_next && rayon::current_num_threads() > 1;
    let surface = match cached {
        Some(surface) => surface?,
        None if speculate => {
            let copy = sorted.clone();
            let (plain, closed) = rayon::join(|| voxel_surface(copy, false, h), || voxel_surface(sorted, true, h));
            *cache = Some((h, closed));
            plain?
        }
        None => voxel_surface(sorted, closing, h)?,
    };
    progress.finish();
    // A quick leak test before the costly part, when another attempt follows: an outer surface
    // that also wraps the inner side of the shell has, behind most faces, a traced face looking
    // the other way within a few voxels. (The last attempt decides by the points reached from
    // both sides, which names them.)
    if !last && surface.back_to_back > EARLY_LEAK_SHARE {
        lap("tracing", stages);
        return Ok(None);
    }
    let VoxelSurface { traced, tracer_bytes, black_voxels, repair_voxels, closing_voxels, .. } = surface;
    lap("tracing", stages);
    if progress.is_cancelled() {
        return Err(SnapError::Cancelled);
    }

    // The grid mesh: corners as vertices.
    let mut corners: Vec<u64> = traced.faces.par_iter().flat_map_iter(|&(c, d)| face_corners(c, d)).collect();
    corners.par_sort_unstable();
    corners.dedup();
    let vertex_of = |key: u64| corners.binary_search(&key).map(|i| i as u32).unwrap_or(u32::MAX);
    let quads: Vec<[u32; 4]> = traced.faces.par_iter().map(|&(c, d)| face_corners(c, d).map(vertex_of)).collect();
    let quad_dir: Vec<u8> = traced.faces.iter().map(|&(_, d)| d).collect();
    let quad_surface: Vec<u32> = traced.surface_of_face.clone();
    let traced_faces = quads.len();
    let grid_positions: Vec<Point3> = corners.par_iter().map(|&k| grid.corner_position(k)).collect();
    let vertex_surface: Vec<u32> = {
        let mut s = vec![0u32; corners.len()];
        for (q, &surf) in quads.iter().zip(&quad_surface) {
            for &v in q {
                s[v as usize] = surf;
            }
        }
        s
    };
    drop(corners);
    lap("grid mesh", stages);

    let grid_mesh = GridMesh { quads, quad_dir, vertex_surface, surfaces: traced.surfaces };
    let context = Context { points, sample, grid_mesh: &grid_mesh, point_count: points.len(), cover_triangles };
    progress.start("snapping", 0);
    let mut positions = grid_positions;
    let mut best = context.snap_once(&positions, params.edge_flips, params.leak_share)?;
    lap("snapping", stages);
    let folds_initial = best.folds_initial;
    let mut iterations = 0;
    let mut stalled = 0;
    while best.folds > 0 && iterations < params.smooth_snap_iterations {
        if progress.is_cancelled() {
            return Err(SnapError::Cancelled);
        }
        iterations += 1;
        context.smooth_near_folds(&mut positions, &best, params.smooth_step);
        let next = context.snap_once(&positions, params.edge_flips, 1.0)?;
        if next.folds < best.folds {
            best = next;
            stalled = 0;
        } else {
            stalled += 1;
            if stalled == 2 {
                break;
            }
        }
    }
    progress.finish();
    lap("smooth-snap", stages);

    let clock_insert = Instant::now();
    let mut mesh = TriMesh { vertices: points.to_vec(), triangles: std::mem::take(&mut best.triangles) };
    let inserted = if cover.insert { insert::insert_unused(&mut mesh, sample, &mut best.normals, progress) } else { 0 };
    let mut folds_after_insert = flipped_against(&mesh, &best.normals);
    if folds_after_insert > 0 && inserted > 0 {
        // Splits near creases can fold: the same repair as after snapping. (Without insertion
        // the mesh is the one that repair left already.)
        let (removed, patches) = repair_folds(points, &best.normals, &mut mesh.triangles);
        best.vertices_removed += removed;
        best.fold_patches += patches;
        folds_after_insert = flipped_against(&mesh, &best.normals);
    }
    stages.push(("insertion", clock_insert.elapsed().as_secs_f64()));
    let topology = topology_report(&mesh)?;
    lap("check", stages);
    // The collapses keep a closed manifold; what can still break it is a grid vertex left
    // sharing its point with another (no collapse allowed, no free point near). Such a mesh is
    // never returned: a coarser attempt follows, or the last one says so.
    let t = &topology;
    if !(t.closed && t.edge_manifold && t.vertex_manifold && t.consistently_oriented && t.degenerate_faces == 0) {
        if !last {
            return Ok(None);
        }
        return Err(SnapError::NotManifold {
            non_manifold_edges: t.non_manifold_edges,
            degenerate_faces: t.degenerate_faces,
            shared_points: best.counts.unresolved,
            voxel_size: h,
        });
    }
    Ok(Some(SnapResult {
        spacing,
        voxel_size: h,
        cover_triangles,
        black_voxels,
        repair_voxels,
        closing_voxels,
        traced_faces,
        tracer_bytes,
        surfaces: best.surfaces_kept,
        nested_skipped: traced.nested_skipped,
        pieces_dropped: best.pieces_dropped,
        grid_vertices: positions.len(),
        points_used: topology.referenced_vertices,
        double_sided_points: best.double_sided,
        duplicates_collapsed: best.counts.duplicates_collapsed,
        duplicates_moved: best.counts.duplicates_moved,
        fold_vertices_removed: best.vertices_removed,
        fold_patches: best.fold_patches,
        edge_flips: best.edge_flips,
        folds_initial,
        folds: folds_after_insert,
        points_inserted: inserted,
        smooth_snap_iterations: iterations,
        leak_retries: 0,
        gaps_closed: closing,
        fan_neighbours: 0,
        sampling_regularity: f64::NAN,
        topology,
        mesh,
        stage_seconds: stages.clone(),
    }))
}

fn check_params(p: &SnapParams) -> Result<(), SnapError> {
    let bad = |what: String| Err(SnapError::InvalidParameter(what));
    match p.voxel {
        VoxelSize::Spacings(r) if !(r.is_finite() && r > 0.0) => {
            return bad(format!("resolution {r} (voxel size in spacings) must be positive and finite"))
        }
        VoxelSize::Absolute(h) if !(h.is_finite() && h > 0.0) => {
            return bad(format!("voxel size {h} must be positive and finite"))
        }
        _ => {}
    }
    if p.k < 3 {
        return bad(format!("k = {} must be at least 3", p.k));
    }
    if !(p.smooth_step.is_finite() && p.smooth_step > 0.0 && p.smooth_step <= 1.0) {
        return bad(format!("smooth step {} must be in (0, 1]", p.smooth_step));
    }
    if !(p.leak_share.is_finite() && (0.0..=1.0).contains(&p.leak_share)) {
        return bad(format!("leak share {} must be in [0, 1]", p.leak_share));
    }
    Ok(())
}

/// Share of traced faces with a traced face looking the other way at most [`BACK_DEPTH`] voxels
/// behind them above which an attempt that is not the last is taken as leaking. Measured: closed
/// clouds 0.001–0.15, small models with thin parts (eight, double-torus-example, elk) 0.37–0.43,
/// leaking grids 0.71–0.79.
const EARLY_LEAK_SHARE: f64 = 0.6;
/// How far behind a face the early leak test looks, in voxels (the shell is 1–3 voxels thick).
const BACK_DEPTH: usize = 4;

/// The share of traced faces `(b, d)` with a traced face `(b − t·d, −d)`, `t < BACK_DEPTH`.
fn back_to_back_share(traced: &Traced) -> f64 {
    if traced.faces.is_empty() {
        return 0.0;
    }
    let hits = traced
        .faces
        .par_iter()
        .filter(|&&(b, d)| {
            let back = grid::opposite(d);
            let mut cell = b;
            for _ in 0..BACK_DEPTH {
                if traced.visited.get(cell) & (1 << back) != 0 {
                    return true;
                }
                cell = grid::step(cell, back);
            }
            false
        })
        .count();
    hits as f64 / traced.faces.len() as f64
}

/// The traced outer surfaces.
struct Traced {
    /// All faces, surface after surface.
    faces: Vec<(u64, u8)>,
    /// The surface of every face.
    surface_of_face: Vec<u32>,
    /// Number of surfaces.
    surfaces: usize,
    /// Components skipped as enclosed.
    nested_skipped: usize,
    /// Visited faces (for the memory figure).
    visited: FaceSet,
}

/// One seed per black component, in the order of the components' lexicographically first voxels;
/// a component whose seed ray (towards −x) crosses earlier surfaces an odd number of times lies
/// inside one of them and is skipped.
fn trace_components(black: &VoxelSet, sorted: &[u64]) -> Traced {
    let index_of = |key: u64| sorted.binary_search(&key).ok();
    let links: Vec<(u32, u32)> = sorted
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, &key)| {
            [0u8, 2, 4].into_iter().filter_map(move |d| index_of(grid::step(key, d)).map(|j| (i as u32, j as u32)))
        })
        .collect();
    let mut uf = UnionFind::new(sorted.len());
    for (a, b) in links {
        uf.union(a, b);
    }
    let labels = uf.labels();
    let mut first: Vec<Option<u64>> = vec![None; uf.set_count()];
    for (&key, &l) in sorted.iter().zip(&labels) {
        let slot = &mut first[l as usize];
        if slot.is_none_or(|f| xyz_order(key) < xyz_order(f)) {
            *slot = Some(key);
        }
    }
    let mut seeds: Vec<u64> = first.into_iter().flatten().collect();
    seeds.sort_unstable_by_key(|&k| xyz_order(k));
    let mut visited = FaceSet::default();
    let (mut faces, mut surface_of_face) = (Vec::new(), Vec::new());
    let (mut surfaces, mut nested_skipped) = (0u32, 0usize);
    for seed in seeds {
        let [i, j, k] = unpack(seed);
        // Parity of the x-faces of earlier surfaces on the ray from the seed towards −x.
        if surfaces > 0 {
            let crossings: u32 = (0..i).map(|x| (visited.get(pack(x, j, k)) & 0b11).count_ones()).sum();
            if crossings % 2 == 1 {
                nested_skipped += 1;
                continue;
            }
        }
        let found = trace::trace(black, (seed, 1), &mut visited);
        surface_of_face.extend(std::iter::repeat_n(surfaces, found.len()));
        faces.extend(found);
        surfaces += 1;
    }
    Traced { faces, surface_of_face, surfaces: surfaces as usize, nested_skipped, visited }
}

/// The repair of the folds that flips left: fold vertices removed, then the patches around what
/// is still folded re-triangulated in place (`patch`). Returns the vertices removed and the
/// patches replaced.
fn repair_folds(points: &[Point3], normals: &[Vector3], triangles: &mut Vec<[u32; 3]>) -> (usize, usize) {
    let folded = |t: [u32; 3]| is_flipped(points, normals, t);
    let removed = remove_fold_vertices(triangles, points.len(), &folded);
    let patches =
        if triangles.par_iter().any(|&t| folded(t)) { patch::repair_folds(points, normals, triangles) } else { 0 };
    (removed, patches)
}

/// Removes the folds that flips left by collapsing a vertex of each folded triangle into the
/// neighbour that leaves no new fold (link condition kept, so the mesh stays a closed manifold of
/// the same genus); a few passes. Returns the vertices removed.
fn remove_fold_vertices(
    triangles: &mut Vec<[u32; 3]>,
    point_count: usize,
    folded: &(dyn Fn([u32; 3]) -> bool + Sync),
) -> usize {
    if !triangles.par_iter().any(|&t| folded(t)) {
        return 0;
    }
    let mut mesh = CollapseMesh::new(point_count, std::mem::take(triangles));
    let mut scratch = collapse::Scratch::default();
    let mut nb = Vec::new();
    let mut removed = 0;
    // Strict passes (no new fold anywhere), then relaxed ones (fewer folds around the vertex):
    // each relaxed collapse lowers the number of folds, so they end.
    let mut strict = true;
    for pass in 0..8 {
        if pass == 4 {
            strict = false;
        }
        let bad: Vec<[u32; 3]> = (0..mesh.triangles.len())
            .into_par_iter()
            .filter(|&f| mesh.alive[f] && folded(mesh.triangles[f]))
            .map(|f| mesh.triangles[f])
            .collect();
        if bad.is_empty() {
            break;
        }
        let mut changed = false;
        for t in bad {
            if !t.iter().all(|&v| mesh.is_alive(v)) || !folded(t) {
                continue;
            }
            'vertex: for &u in &t {
                mesh.neighbours(u, &mut nb);
                for w in nb.clone() {
                    let done = if strict {
                        mesh.try_collapse_if(u, w, &mut scratch, |r| !folded(r))
                    } else {
                        mesh.try_collapse_reducing(u, w, &mut scratch, folded)
                    };
                    if done {
                        removed += 1;
                        changed = true;
                        break 'vertex;
                    }
                }
            }
        }
        if !changed {
            if !strict {
                break;
            }
            strict = false; // nothing more to gain without new folds: go on relaxed
        }
    }
    *triangles = mesh.live_triangles().map(|(_, t)| t).collect();
    removed
}

/// The traced grid surface as quads.
struct GridMesh {
    /// Corner indices, counter-clockwise seen from outside.
    quads: Vec<[u32; 4]>,
    /// The outward direction of each quad.
    quad_dir: Vec<u8>,
    /// The surface of every grid vertex.
    vertex_surface: Vec<u32>,
    /// Number of surfaces.
    surfaces: usize,
}

/// What stays fixed across the smooth-snap iterations.
struct Context<'a> {
    points: &'a [Point3],
    sample: &'a SurfaceSample,
    grid_mesh: &'a GridMesh,
    point_count: usize,
    /// Triangles of the cover, for the error when no surface is left.
    cover_triangles: usize,
}

/// One snapping of the grid mesh.
struct Snapped {
    /// Output triangles (input indices).
    triangles: Vec<[u32; 3]>,
    /// Outward unit normals of the used points (zero elsewhere).
    normals: Vec<Vector3>,
    /// Input point of every grid vertex (after the collapses: of the vertex it ended in), or
    /// `u32::MAX` for a dropped surface.
    point_of_grid: Vec<u32>,
    counts: CollapseCounts,
    edge_flips: usize,
    /// Vertices of folded triangles collapsed into a neighbour.
    vertices_removed: usize,
    /// Patches around folds re-triangulated in their plane (`patch`).
    fold_patches: usize,
    folds_initial: usize,
    folds: usize,
    /// Input points of the folded triangles.
    fold_points: Vec<u32>,
    double_sided: usize,
    surfaces_kept: usize,
    pieces_dropped: usize,
}

impl Context<'_> {
    fn nearest(&self, q: Point3) -> u32 {
        let mut out: Vec<Neighbour> = Vec::with_capacity(1);
        self.sample.tree.knn(q, 1, f64::INFINITY, None, &mut out);
        out.first().map_or(0, |n| n.index)
    }

    /// Snaps the grid mesh at `positions` (module docs, steps 4–5 without the iteration).
    fn snap_once(&self, positions: &[Point3], flips: bool, leak_share: f64) -> Result<Snapped, SnapError> {
        let gm = self.grid_mesh;
        let mut point_of: Vec<u32> = positions.par_iter().map(|&g| self.nearest(g)).collect();
        // Surfaces reaching fewer than 4 distinct points are dropped.
        let mut distinct: Vec<(u32, u32)> =
            point_of.iter().zip(&gm.vertex_surface).map(|(&p, &s)| (s, p)).collect::<Vec<_>>();
        distinct.par_sort_unstable();
        distinct.dedup();
        let mut per_surface = vec![0usize; gm.surfaces];
        for &(s, _) in &distinct {
            per_surface[s as usize] += 1;
        }
        let kept: Vec<bool> = per_surface.iter().map(|&c| c >= 4).collect();
        let surfaces_kept = kept.iter().filter(|&&k| k).count();
        if surfaces_kept == 0 {
            return Err(SnapError::NoSurface { cover_triangles: self.cover_triangles });
        }
        // Points reached from both sides: the outward grid normals of their grid vertices cancel.
        let mut normal_sum = vec![Vector3::ZERO; positions.len()];
        for (q, &d) in gm.quads.iter().zip(&gm.quad_dir) {
            for &v in q {
                normal_sum[v as usize] += dir_vector(d);
            }
        }
        let mut per_point: Vec<(Vector3, f64)> = vec![(Vector3::ZERO, 0.0); self.point_count];
        for (v, &p) in point_of.iter().enumerate() {
            if kept[gm.vertex_surface[v] as usize] {
                let e = &mut per_point[p as usize];
                e.0 += normal_sum[v].normalize_or_zero();
                e.1 += 1.0;
            }
        }
        let two_sided: Vec<u32> = (0..self.point_count as u32)
            .filter(|&p| {
                let (s, c) = per_point[p as usize];
                c >= 2.0 && s.length() < 0.3 * c
            })
            .collect();
        let used_before_collapse = per_point.iter().filter(|e| e.1 > 0.0).count();
        drop(per_point);
        // A leak is decided here, before the costly part.
        if two_sided.len() as f64 > leak_share * used_before_collapse as f64 {
            return Err(SnapError::Holes {
                double_sided: two_sided.len(),
                used: used_before_collapse,
                example: two_sided.first().map_or(0, |&p| p as usize),
            });
        }
        // Triangles: each quad along the diagonal with the closer snapped ends.
        let pts = self.points;
        let mut triangles = Vec::with_capacity(2 * gm.quads.len());
        let mut tri_dir = Vec::with_capacity(2 * gm.quads.len());
        for (q, &d) in gm.quads.iter().zip(&gm.quad_dir) {
            if !kept[gm.vertex_surface[q[0] as usize] as usize] {
                continue;
            }
            let p = q.map(|v| pts[point_of[v as usize] as usize]);
            let first = (p[0] - p[2]).length_squared() <= (p[1] - p[3]).length_squared();
            if first {
                triangles.push([q[0], q[1], q[2]]);
                triangles.push([q[0], q[2], q[3]]);
            } else {
                triangles.push([q[0], q[1], q[3]]);
                triangles.push([q[1], q[2], q[3]]);
            }
            tri_dir.extend([d, d]);
        }
        let mut mesh = CollapseMesh::new(positions.len(), triangles);
        let counts = collapse_to_points(
            &mut mesh,
            &mut point_of,
            self.point_count,
            |a, b| (pts[a as usize] - pts[b as usize]).length_squared(),
            |v, k| {
                let mut out = Vec::new();
                self.sample.tree.knn(positions[v as usize], k, f64::INFINITY, None, &mut out);
                out.into_iter().map(|n| n.index).collect()
            },
        );
        // Output triangles, and the outward normal of every used point from its grid triangles.
        let mut out = Vec::new();
        let mut outward: Vec<(Vector3, bool)> = vec![(Vector3::ZERO, false); self.point_count];
        for (f, t) in mesh.live_triangles() {
            let tri = t.map(|v| point_of[v as usize]);
            for &p in &tri {
                let e = &mut outward[p as usize];
                e.0 += dir_vector(tri_dir[f]);
                e.1 = true;
            }
            out.push(tri);
        }
        let normals: Vec<Vector3> = outward
            .par_iter()
            .zip(&self.sample.normals)
            .map(|(&(o, used), &n)| {
                if !used {
                    Vector3::ZERO
                } else if n.dot(o) < 0.0 {
                    -n
                } else {
                    n
                }
            })
            .collect();
        drop(outward);
        let mut tmp = TriMesh { vertices: pts.to_vec(), triangles: out };
        let folds_initial = flipped_against(&tmp, &normals);
        let edge_flips = if flips && folds_initial > 0 { flip_to_normals(&mut tmp, &normals) } else { 0 };
        let (vertices_removed, fold_patches) = repair_folds(pts, &normals, &mut tmp.triangles);
        let folded = |t: [u32; 3]| is_flipped(pts, &normals, t);
        let fold_points: Vec<u32> =
            tmp.triangles.iter().filter(|&&t| folded(t)).flat_map(|t| t.iter().copied()).collect();
        let folds = fold_points.len() / 3;
        let point_of_grid: Vec<u32> = (0..positions.len() as u32)
            .map(|v| {
                if kept[gm.vertex_surface[v as usize] as usize] {
                    point_of[mesh.resolve(v) as usize]
                } else {
                    u32::MAX
                }
            })
            .collect();
        Ok(Snapped {
            normals,
            vertices_removed,
            fold_patches,
            triangles: tmp.triangles,
            point_of_grid,
            counts,
            edge_flips,
            folds_initial,
            folds,
            fold_points,
            double_sided: two_sided.len(),
            surfaces_kept,
            pieces_dropped: gm.surfaces - surfaces_kept,
        })
    }

    /// The umbrella step on the grid vertices within two rings of a fold.
    fn smooth_near_folds(&self, positions: &mut [Point3], snapped: &Snapped, mu: f64) {
        let gm = self.grid_mesh;
        let fold_points: FxHashSet<u32> = snapped.fold_points.iter().copied().collect();
        let mut marked: Vec<bool> =
            snapped.point_of_grid.iter().map(|p| *p != u32::MAX && fold_points.contains(p)).collect();
        for _ in 0..2 {
            let mut next = marked.clone();
            for q in &gm.quads {
                if q.iter().any(|&v| marked[v as usize]) {
                    for &v in q {
                        next[v as usize] = true;
                    }
                }
            }
            marked = next;
        }
        for _ in 0..2 {
            let mut sum = vec![(Vector3::ZERO, 0u32); positions.len()];
            for q in &gm.quads {
                for e in 0..4 {
                    let (a, b) = (q[e] as usize, q[(e + 1) % 4] as usize);
                    if marked[a] {
                        sum[a].0 += positions[b];
                        sum[a].1 += 1;
                    }
                    if marked[b] {
                        sum[b].0 += positions[a];
                        sum[b].1 += 1;
                    }
                }
            }
            for (v, (s, c)) in sum.into_iter().enumerate() {
                if marked[v] && c > 0 {
                    // Every grid edge is in two quads: the sum counts each neighbour twice.
                    let mean = s / f64::from(c);
                    positions[v] += (mean - positions[v]) * mu;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere as a closed triangle soup.
    fn uv_sphere(rings: usize, segments: usize) -> Vec<[Point3; 3]> {
        let p = |r: usize, s: usize| {
            let theta = std::f64::consts::PI * r as f64 / rings as f64;
            let phi = std::f64::consts::TAU * s as f64 / segments as f64;
            Point3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
        };
        let mut out = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let (a, b, c, d) = (p(r, s), p(r + 1, s), p(r + 1, s + 1), p(r, s + 1));
                out.push([a, b, c]);
                out.push([a, c, d]);
            }
        }
        out
    }

    #[test]
    fn a_closed_surface_gives_only_its_outer_side() {
        let tris = uv_sphere(40, 80);
        let h = 0.02;
        let grid = Grid { origin: Point3::splat(-1.0 - MARGIN as f64 * h), h };
        let mut sorted = voxelize::voxelize(&grid, &tris);
        let mut black = VoxelSet::from_keys(&sorted);
        well_composed::make_well_composed(&mut black, &mut sorted, 1 << 20).unwrap();
        let traced = trace_components(&black, &sorted);
        assert_eq!(traced.surfaces, 1);
        // Every traced face's white side is outside the unit sphere (by more than a voxel's diagonal
        // the inner side would be at radius < 1).
        let inner = traced
            .faces
            .iter()
            .filter(|&&(c, d)| {
                let [i, j, k] = unpack(grid::step(c, d));
                let centre = grid.origin + (Point3::new(i as f64, j as f64, k as f64) + 0.5) * h;
                centre.length() < 1.0
            })
            .count();
        assert_eq!(inner, 0, "{} faces", traced.faces.len());
    }
}
