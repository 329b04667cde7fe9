//! Meshless-parameterization triangulation of a disc-like point cloud (thesis chapter 6,
//! Floater–Reimers; ALGORITHMS.md §3.6.3 and §6).
//!
//! [`meshless`] runs:
//! 1. **Sample**: `k` nearest neighbours, normals and frames ([`SurfaceSample`]), and the local
//!    Delaunay neighbourhoods (the star of each point among its projected neighbours).
//! 2. **Boundary** (`boundary::boundary_loops_on`, chapter 5) on the same sample. The outer loop
//!    is the loop the boundary stage classifies as outer (it encloses all others in the cloud's
//!    plane); when none does (a strongly curved cloud), the longest closed loop. Other loops and
//!    open chains are *interior* here, as in the thesis's chapter 6; their count is reported
//!    ([`MeshlessResult::holes_ignored`]), and `reconstruct::holes` is the method for them.
//! 3. **Border**: the outer loop onto the unit circle by chord length (default; strictly convex,
//!    so every loop edge is an edge of the 2D hull and the mesh boundary is exactly the loop), the
//!    square, or the loop's own positions in its best-fit plane (for the planar reproduction
//!    oracle; not convex in general, and then the triangulation covers the hull of the border).
//! 4. **Weights** on the *projected* star of every interior point (centre at the origin of its
//!    tangent frame), so that they reproduce the projected centre: mean value by default (positive
//!    because a Delaunay star is star-shaped about its centre), shape-preserving or uniform on the
//!    same stars, or reciprocal distances on the `k` nearest neighbours (the Floater–Reimers
//!    choice). A point whose fan is open (it lies on the hull of its projected neighbours: a
//!    boundary point the detection missed, or a hole's rim) or whose star is degenerate gets
//!    reciprocal weights on its `k` nearest neighbours, still a convex combination
//!    ([`Triangulation::fallback_points`]).
//! 5. **Solve** (§6.3–§6.5): interior points first, boundary columns moved to the right-hand
//!    side (`param::convex_combination_map_from_rows`), then `linalg::solve_sparse`. Every
//!    weight kind here gives a nonsymmetric M-matrix (Delaunay and kNN stencils are not
//!    symmetric). Below 50,000 unknowns: a fill-reducing ordering (COLAMD) and one sparse LU
//!    serving both coordinates, as in the thesis. From 50,000 on: aggregation multigrid as the
//!    preconditioner of BiCGSTAB, both coordinates in lockstep, to a relative residual of
//!    1e-12 (at a million points the LU took two thirds of the run and 2.5 GB; the multigrid
//!    solve is 3.6 times faster in a third of the memory and gives the same triangles;
//!    benches/README.md). The report names the solver, why it was chosen, the iterations, the
//!    residuals and the times.
//! 6. **Triangulation**: the 2D Delaunay triangulation of all parameter points
//!    (`reconstruct::planar`), whose connectivity is the 3D mesh. It is planar by construction,
//!    so the mesh is a disc whatever the parameterization; a poor parameterization shows as long
//!    triangles and as diagonals folded against the normals. Those are repaired by
//!    normal-guided edge flips (`reconstruct::flips`; they keep every vertex and the boundary).
//!    A fold that no single flip mends (a vertex the map put beyond its neighbours) is then
//!    repaired as the snapping method repairs its folds: the disc of triangles around it is
//!    re-triangulated by constrained Delaunay in its plane (`snap`'s fold patches, one to three
//!    rings; same vertices, same boundary). On the 1M-point disc with four holes this removed the
//!    one triangle the flips left against the normals. What remains flipped is counted.
//!
//! Output vertices are the input points in input order; points with exactly the same parameter
//! position as an earlier one cannot be vertices and are listed as dropped. Exact 3D duplicates
//! are made so: each copy's row ties it to one representative (a copy on the outer loop, else the
//! one with the smallest index), so the mesh never has two vertices at one position.
//! The orientation follows the normals: the outer loop is oriented with the surface on its left
//! as seen from the normals, mapped counter-clockwise, and the planar triangles are
//! counter-clockwise.

use std::time::Instant;

use crate::boundary::{boundary_loops_on, BoundaryError, BoundaryParams, LoopKind};
use crate::laplacian::{stencil_weights, WeightKind};
use crate::linalg::{CsrMatrix, SolverParams, SolverReport};
use crate::mesh::{topology_report, MeshError, TopologyReport};
use crate::normals::NormalsError;
use crate::param::{
    border_positions, convex_combination_map_from_rows_in_order, BorderError, BorderShape, ParamError, Spacing,
};
use crate::progress::Progress;
use crate::reconstruct::flips::flip_to_normals;
use crate::reconstruct::planar::{delaunay_2d, PlanarError};
use crate::spatial::morton;
use crate::surface::SurfaceSample;
use crate::types::{Point3, TriMesh, Vector3};

/// The weights of the interior points (module docs, step 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshlessWeights {
    /// Mean value weights on the projected Delaunay star (default).
    MeanValue,
    /// Shape-preserving weights on the projected Delaunay star.
    ShapePreserving,
    /// Uniform weights on the Delaunay neighbours.
    Uniform,
    /// Reciprocal distances to the `k` nearest neighbours (Floater–Reimers).
    Reciprocal,
}

impl MeshlessWeights {
    /// The kebab-case name used by the CLI and in reports.
    pub fn name(self) -> &'static str {
        match self {
            MeshlessWeights::MeanValue => "mean-value",
            MeshlessWeights::ShapePreserving => "shape-preserving",
            MeshlessWeights::Uniform => "uniform",
            MeshlessWeights::Reciprocal => "reciprocal",
        }
    }
}

/// Where the outer loop goes in the plane (module docs, step 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshlessBorder {
    /// The unit circle (default).
    Circle,
    /// The unit square, corners at the loop's quarter points.
    Square,
    /// The loop's own positions, projected onto its best-fit plane.
    Own,
}

/// Options of [`meshless`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshlessParams {
    /// Neighbours per point for normals, Delaunay stars and the boundary stage. Default 16.
    pub k: usize,
    /// Interior weights. Default mean value.
    pub weights: MeshlessWeights,
    /// Border shape. Default circle.
    pub border: MeshlessBorder,
    /// Spacing of the loop along the circle or square. Default chord length.
    pub spacing: Spacing,
    /// Options of the boundary stage (its `k` is replaced by this `k`).
    pub boundary: BoundaryParams,
    /// The linear solver (default automatic, with the default memory budget; iterative solves
    /// to a relative residual of [`MESHLESS_TOLERANCE`]).
    pub solver: SolverParams,
    /// Repair diagonals that fold against the normals by edge flips (`reconstruct::flips`), and
    /// the folds left after them by local re-triangulation (module docs, step 6). Default
    /// `true`; `false` gives the thesis's plain planar triangulation.
    pub normal_flips: bool,
}

/// Relative residual at which an iterative solve of the parameterization stops (the multigrid
/// path from 50,000 unknowns on). The mesh depends on the parameters only through the planar
/// Delaunay triangulation of the parameter points, so the solve needs to be accurate far below
/// their spacing, not to round-off. Measured on the 1M-point disc with four holes
/// (`benches/compare_mesh.py`, 939,105 unknowns): the triangles at 1e-10 (38 + 35 iterations)
/// and at 1e-9 (35 + 30) are exactly those at 1e-12 (44 + 40) and of LU; at 1e-8 (31 + 27)
/// 10 of 1.85M triangles differ. 1e-10 keeps a hundredfold margin over that and saves about a
/// seventh of the iterations. (`param`'s own default stays 1e-12: there the parameters are
/// the output.)
pub const MESHLESS_TOLERANCE: f64 = 1e-10;

impl Default for MeshlessParams {
    fn default() -> Self {
        MeshlessParams {
            k: 16,
            weights: MeshlessWeights::MeanValue,
            border: MeshlessBorder::Circle,
            spacing: Spacing::ChordLength,
            boundary: BoundaryParams::default(),
            solver: {
                let mut solver = crate::param::ConvexMapParams::default().solver;
                solver.iterative.tolerance = MESHLESS_TOLERANCE;
                solver
            },
            normal_flips: true,
        }
    }
}

/// Why the cloud could not be triangulated by the meshless method.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshlessError {
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// Normals or neighbourhoods could not be computed (too few points, all identical, ...).
    #[error("normals: {0}")]
    Sample(#[from] NormalsError),
    /// The boundary stage failed.
    #[error("boundary: {0}")]
    Boundary(#[from] BoundaryError),
    /// No closed boundary loop: the method needs a disc-like cloud.
    #[error(
        "found no closed boundary loop ({open_chains} open chains): the cloud looks closed or its rim is too \
         sparse to follow; the meshless method needs a disc-like cloud with an outer boundary"
    )]
    NoBoundary {
        /// Open chains found instead.
        open_chains: usize,
    },
    /// The border map failed (a degenerate outer loop).
    #[error("border: {0}")]
    Border(#[from] BorderError),
    /// Points that no chain of neighbours joins to the outer boundary: several pieces.
    #[error(
        "point {point} and {} other points are not connected to the outer boundary through their neighbourhoods: \
         the cloud has several pieces (triangulate each piece on its own)", count - 1
    )]
    Disconnected {
        /// The smallest such point.
        point: usize,
        /// How many there are.
        count: usize,
    },
    /// The parameterization (weights or solve) failed.
    #[error("parameterization: {0}")]
    Param(ParamError),
    /// The planar triangulation failed.
    #[error("triangulation: {0}")]
    Planar(#[from] PlanarError),
    /// The output mesh failed its own check (a bug).
    #[error("output mesh: {0}")]
    Mesh(#[from] MeshError),
}

impl From<ParamError> for MeshlessError {
    fn from(e: ParamError) -> Self {
        match e {
            ParamError::NotBoundaryConnected { point, count } => MeshlessError::Disconnected { point, count },
            e => MeshlessError::Param(e),
        }
    }
}

/// What both parameterization methods return ([`meshless()`] and `reconstruct::holes`).
#[derive(Clone, Debug, PartialEq)]
pub struct Triangulation {
    /// The mesh: the input points as vertices (input order), the triangles.
    pub mesh: TriMesh,
    /// Parameter position of every point.
    pub uv: Vec<[f64; 2]>,
    /// The outer loop (input indices, surface on the left).
    pub outer_loop: Vec<u32>,
    /// Open boundary chains, treated as interior.
    pub open_chains: usize,
    /// Interior points that fell back to reciprocal kNN weights (open fan or degenerate star).
    pub fallback_points: usize,
    /// Points left out of the mesh (same parameter position as an earlier point), ascending.
    pub dropped: Vec<u32>,
    /// Triangles whose normal points against their vertices' normals (after the flips).
    pub flipped_against_normals: usize,
    /// Edges flipped to agree with the normals ([`MeshlessParams::normal_flips`]).
    pub edge_flips: usize,
    /// Patches around triangles still folded after the flips that were re-triangulated in their
    /// plane (`snap`'s fold repair; [`MeshlessParams::normal_flips`]).
    pub fold_patches: usize,
    /// The linear solve.
    pub solve: SolverReport,
    /// Topology of the output (the `pointweave check` report).
    pub topology: TopologyReport,
    /// Wall time per stage, seconds: normals, boundary, (virtual points,) weights, solve,
    /// triangulation, flips, check.
    pub stage_seconds: Vec<(&'static str, f64)>,
}

/// Result of [`meshless()`].
#[derive(Clone, Debug, PartialEq)]
pub struct MeshlessResult {
    /// The mesh and what the method measured.
    pub triangulation: Triangulation,
    /// Closed loops other than the outer one, treated as interior.
    pub holes_ignored: usize,
}

/// What [`finish`] did and found.
pub(crate) struct Finished {
    pub mesh: TriMesh,
    pub edge_flips: usize,
    pub fold_patches: usize,
    pub flipped: usize,
    pub topology: TopologyReport,
}

/// The last steps of both methods, timed into `stages`: if `flips`, the normal-guided flips and
/// then the repair of the folds they leave (a triangle around a vertex that the map put on the
/// wrong side of its neighbours cannot be mended by one flip: the disc of triangles around it is
/// re-triangulated in its plane, `snap::patch::repair_folds`, which keeps the vertices and the
/// boundary); then the count of triangles still flipped against `normals` and the topology
/// report.
pub(crate) fn finish(
    mut mesh: TriMesh,
    normals: &[Vector3],
    flips: bool,
    stages: &mut Vec<(&'static str, f64)>,
) -> Result<Finished, MeshlessError> {
    let clock = Instant::now();
    let (edge_flips, fold_patches) = if flips {
        let edge_flips = flip_to_normals(&mut mesh, normals);
        let patches = super::snap::patch::repair_folds(&mesh.vertices, normals, &mut mesh.triangles);
        (edge_flips, patches)
    } else {
        (0, 0)
    };
    stages.push(("flips", clock.elapsed().as_secs_f64()));
    let clock = Instant::now();
    let flipped = flipped_against(&mesh, normals);
    let topology = topology_report(&mesh)?;
    stages.push(("check", clock.elapsed().as_secs_f64()));
    Ok(Finished { mesh, edge_flips, fold_patches, flipped, topology })
}

/// Triangulates the disc-like cloud `points` by meshless parameterization (module docs).
/// `normals`, if given and all finite and non-zero, are used instead of estimated ones.
///
/// # Errors
/// [`MeshlessError`]: bad parameters or input (naming the point), no closed boundary, several
/// pieces, or a failed solve.
pub fn meshless(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    params: &MeshlessParams,
    progress: &dyn Progress,
) -> Result<MeshlessResult, MeshlessError> {
    let mut stage_seconds = Vec::new();
    let prepared = prepare(points, normals, params, progress, &mut stage_seconds)?;
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut Vec<(&'static str, f64)>| {
        stages.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };
    let Prepared { sample, outer_loop, holes, open_chains } = prepared;
    let holes_ignored = holes.len();
    let positions = border(points, &outer_loop, params)?;
    let mut fixed = vec![false; points.len()];
    for &i in &outer_loop {
        fixed[i as usize] = true;
    }
    let (rows, fallback_points) = interior_rows(&sample, &fixed, params.weights)?;
    lap("weights", &mut stage_seconds);
    // The solve reports no counts: a named stage (a spinner in the CLI) shows that it runs.
    progress.start("parameterization solve", 0);
    // Unknowns in Morton order (`convex_combination_map_from_rows_in_order`): cache locality
    // for the iterative solve of large clouds whatever the input's numbering.
    let order = morton::order(points);
    let map = convex_combination_map_from_rows_in_order(&rows, &outer_loop, &positions, &params.solver, Some(&order));
    progress.finish();
    let map = map?;
    lap("solve", &mut stage_seconds);
    let planar = delaunay_2d(&map.uv)?;
    let mesh = TriMesh { vertices: points.to_vec(), triangles: planar.triangles };
    lap("triangulation", &mut stage_seconds);
    let Finished { mesh, edge_flips, fold_patches, flipped: flipped_against_normals, topology } =
        finish(mesh, &sample.normals, params.normal_flips, &mut stage_seconds)?;
    let triangulation = Triangulation {
        mesh,
        uv: map.uv,
        outer_loop,
        open_chains,
        fallback_points,
        dropped: planar.dropped,
        flipped_against_normals,
        edge_flips,
        fold_patches,
        solve: map.solve,
        topology,
        stage_seconds,
    };
    Ok(MeshlessResult { triangulation, holes_ignored })
}

/// The linear system of a meshless parameterization, for callers that solve it themselves (the
/// solver benchmark): the unnormalized Laplacian rows of every point (empty for the fixed ones)
/// and the outer loop with its border positions, as `param::convex_combination_map_from_rows`
/// takes them.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshlessSystem {
    /// Rows of the free points (module docs, step 4).
    pub rows: CsrMatrix,
    /// The outer loop (fixed points).
    pub fixed: Vec<u32>,
    /// Their border positions.
    pub positions: Vec<[f64; 2]>,
    /// Points on fallback weights.
    pub fallback_points: usize,
}

/// Steps 1–4 of [`meshless`]: the system it solves.
///
/// # Errors
/// As [`meshless`].
pub fn meshless_system(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    params: &MeshlessParams,
    progress: &dyn Progress,
) -> Result<MeshlessSystem, MeshlessError> {
    let prepared = prepare(points, normals, params, progress, &mut Vec::new())?;
    let positions = border(points, &prepared.outer_loop, params)?;
    let mut fixed = vec![false; points.len()];
    for &i in &prepared.outer_loop {
        fixed[i as usize] = true;
    }
    let (rows, fallback_points) = interior_rows(&prepared.sample, &fixed, params.weights)?;
    Ok(MeshlessSystem { rows, fixed: prepared.outer_loop, positions, fallback_points })
}

/// The sample and the boundary loops of a cloud to be triangulated through a parameterization.
pub(crate) struct Prepared {
    /// Neighbourhoods, normals, frames.
    pub sample: SurfaceSample,
    /// The outer loop (module docs, step 2).
    pub outer_loop: Vec<u32>,
    /// The other closed loops.
    pub holes: Vec<Vec<u32>>,
    /// Open chains found.
    pub open_chains: usize,
}

/// Steps 1 and 2 of the module docs, appending `normals` and `boundary` to `stages`.
pub(crate) fn prepare(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    params: &MeshlessParams,
    progress: &dyn Progress,
    stages: &mut Vec<(&'static str, f64)>,
) -> Result<Prepared, MeshlessError> {
    if params.k < 3 {
        return Err(MeshlessError::InvalidParameter(format!("k must be at least 3, got {}", params.k)));
    }
    let sample = SurfaceSample::build(points, normals, params.k, progress)?;
    stages.push(("normals", sample.seconds));
    let clock = Instant::now();
    let boundary = boundary_loops_on(&sample, &params.boundary)?;
    let closed: Vec<&crate::boundary::BoundaryLoop> = boundary.loops.iter().filter(|l| l.closed).collect();
    let open_chains = boundary.loops.len() - closed.len();
    let outer = closed
        .iter()
        .position(|l| l.kind == LoopKind::Outer)
        .or_else(|| (0..closed.len()).max_by(|&a, &b| closed[a].length.total_cmp(&closed[b].length)))
        .ok_or(MeshlessError::NoBoundary { open_chains })?;
    let outer_loop = closed[outer].indices.clone();
    let holes = (0..closed.len()).filter(|&i| i != outer).map(|i| closed[i].indices.clone()).collect();
    stages.push(("boundary", clock.elapsed().as_secs_f64()));
    Ok(Prepared { sample, outer_loop, holes, open_chains })
}

/// Step 3: the border positions of the outer loop.
pub(crate) fn border(
    points: &[Point3],
    outer_loop: &[u32],
    params: &MeshlessParams,
) -> Result<Vec<[f64; 2]>, MeshlessError> {
    Ok(match params.border {
        MeshlessBorder::Circle => border_positions(points, outer_loop, BorderShape::Circle, params.spacing)?,
        MeshlessBorder::Square => border_positions(points, outer_loop, BorderShape::Square, params.spacing)?,
        MeshlessBorder::Own => own_positions(points, outer_loop),
    })
}

/// The unnormalized Laplacian rows of the free points (module docs, step 4) and the number of
/// points that fell back to reciprocal kNN weights.
pub(crate) fn interior_rows(
    sample: &SurfaceSample,
    fixed: &[bool],
    kind: MeshlessWeights,
) -> Result<(CsrMatrix, usize), MeshlessError> {
    let points = sample.points();
    let n = points.len();
    let delaunay = match kind {
        MeshlessWeights::Reciprocal => None,
        _ => Some(sample.delaunay().map_err(|e| MeshlessError::InvalidParameter(e.to_string()))?),
    };
    let star_kind = match kind {
        MeshlessWeights::MeanValue => WeightKind::MeanValue,
        MeshlessWeights::ShapePreserving => WeightKind::ShapePreserving,
        MeshlessWeights::Uniform => WeightKind::Uniform,
        MeshlessWeights::Reciprocal => WeightKind::Reciprocal,
    };
    let fallbacks = std::sync::atomic::AtomicUsize::new(0);
    let scratch = || (Vec::<Point3>::new(), Vec::<f64>::new());
    let rows = CsrMatrix::try_from_row_fn::<_, MeshlessError, _>(n, n, scratch, |(ring, w), i, row| {
        if fixed[i] {
            return Ok(());
        }
        // An exact duplicate follows its representative (a fixed copy, else the smallest index):
        // the same parameter position, so the planar triangulation drops it (module docs).
        let nb = sample.neighbourhoods.of(i);
        let dist = sample.neighbourhoods.distances_of(i);
        if let Some(&j) = nb
            .iter()
            .zip(dist)
            .take_while(|(_, &d)| d == 0.0)
            .map(|(j, _)| j)
            .filter(|&&j| fixed[j as usize] || (j as usize) < i)
            .min_by_key(|&&j| (!fixed[j as usize], j))
        {
            push_row(row, i, &[j], &[1.0]);
            return Ok(());
        }
        let centre = points[i];
        let frame = sample.frames[i];
        let mut star_ok = false;
        if let Some(d) = delaunay {
            if !d.open[i] {
                let nb = d.of(i);
                ring.clear();
                ring.extend(nb.iter().map(|&j| {
                    let v = points[j as usize] - centre;
                    Point3::new(v.dot(frame.tangent1), v.dot(frame.tangent2), 0.0)
                }));
                w.clear();
                if stencil_weights(star_kind, Point3::ZERO, ring, true, w).is_ok()
                    && w.iter().all(|x| x.is_finite() && *x > 0.0)
                {
                    push_row(row, i, nb, w);
                    star_ok = true;
                }
            }
        }
        if !star_ok {
            // Reciprocal distances on the k nearest neighbours (exact duplicates, at distance 0,
            // are left out: they have no finite weight).
            if delaunay.is_some() {
                fallbacks.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            let nb = sample.neighbourhoods.of(i);
            let dist = sample.neighbourhoods.distances_of(i);
            let (ids, ws): (Vec<u32>, Vec<f64>) =
                nb.iter().zip(dist).filter(|(_, &d)| d > 0.0).map(|(&j, &d)| (j, 1.0 / d)).unzip();
            push_row(row, i, &ids, &ws);
        }
        Ok(())
    })?
    .map_err(|e| MeshlessError::InvalidParameter(e.to_string()))?;
    Ok((rows, fallbacks.into_inner()))
}

/// Row `i` of the unnormalized Laplacian: `Σ w` on the diagonal, `−w_j` at each neighbour.
fn push_row(row: &mut Vec<(u32, f64)>, i: usize, neighbours: &[u32], weights: &[f64]) {
    if neighbours.is_empty() {
        return;
    }
    row.push((i as u32, weights.iter().sum()));
    row.extend(neighbours.iter().zip(weights).map(|(&j, &w)| (j, -w)));
}

/// The loop's points in the plane of their best fit (PCA of the loop points), oriented so that
/// the loop runs counter-clockwise.
fn own_positions(points: &[Point3], outer: &[u32]) -> Vec<[f64; 2]> {
    let basis = crate::boundary::classify::plane_basis(outer.iter().map(|&i| points[i as usize]));
    let mut uv: Vec<[f64; 2]> =
        outer.iter().map(|&i| crate::boundary::classify::project(points[i as usize], &basis)).collect();
    let m = uv.len();
    let area: f64 = (0..m).map(|k| uv[k][0] * uv[(k + 1) % m][1] - uv[(k + 1) % m][0] * uv[k][1]).sum();
    if area < 0.0 {
        for p in &mut uv {
            p[1] = -p[1];
        }
    }
    uv
}

/// The triangles whose normal `(b − a) × (c − a)` has a non-positive dot product with the sum of
/// their vertices' normals.
pub(crate) fn flipped_against(mesh: &TriMesh, normals: &[Vector3]) -> usize {
    mesh.triangles.iter().filter(|&&t| is_flipped(&mesh.vertices, normals, t)).count()
}

/// Whether triangle `t` of `points` points against the sum of its vertices' `normals`
/// (degenerate triangles count as flipped).
pub(crate) fn is_flipped(points: &[Point3], normals: &[Vector3], t: [u32; 3]) -> bool {
    let [a, b, c] = t.map(|i| points[i as usize]);
    let m: Vector3 = t.iter().map(|&i| normals[i as usize]).sum();
    (b - a).cross(c - a).dot(m) <= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid disc whose centre vertex sits beyond its neighbours (as a distorted map leaves it):
    /// the flips and the fold repair of `finish` leave no triangle against the normals, with the
    /// same vertices, one boundary loop and χ = 1; without `flips` nothing changes.
    #[test]
    fn finish_repairs_a_fold_that_flips_alone_cannot() {
        let side = 7;
        let mut vertices: Vec<Point3> =
            (0..side * side).map(|i| Point3::new((i % side) as f64, (i / side) as f64, 0.0)).collect();
        let id = |x: usize, y: usize| (y * side + x) as u32;
        let mut triangles = Vec::new();
        for y in 0..side - 1 {
            for x in 0..side - 1 {
                triangles.push([id(x, y), id(x + 1, y), id(x + 1, y + 1)]);
                triangles.push([id(x, y), id(x + 1, y + 1), id(x, y + 1)]);
            }
        }
        // The centre (3, 3) moved past its neighbours' ring.
        vertices[id(3, 3) as usize] = Point3::new(3.6, 4.7, 0.0);
        let normals = vec![Vector3::Z; vertices.len()];
        let mesh = TriMesh { vertices, triangles };
        let folded = flipped_against(&mesh, &normals);
        assert!(folded > 0);
        let mut stages = Vec::new();
        let plain = finish(mesh.clone(), &normals, false, &mut stages).unwrap();
        assert_eq!((plain.flipped, plain.edge_flips, plain.fold_patches), (folded, 0, 0));
        let done = finish(mesh.clone(), &normals, true, &mut stages).unwrap();
        assert_eq!(done.flipped, 0, "{} flips, {} patches", done.edge_flips, done.fold_patches);
        assert!(done.fold_patches >= 1, "{} flips", done.edge_flips);
        let t = &done.topology;
        assert!(t.edge_manifold && t.vertex_manifold && t.consistently_oriented);
        assert_eq!((t.boundary_loops, t.euler_characteristic, t.referenced_vertices), (1, 1, side * side));
        assert_eq!(done.mesh.vertices, mesh.vertices);
    }
}
