//! Triangulation of point clouds with holes by virtual points (thesis chapter 7; ALGORITHMS.md
//! §7.4, the recommended approach).
//!
//! The meshless method (chapter 6) treats the points of a hole's rim as interior points: each is
//! a convex combination of neighbours that all lie on one side of it, so the map pulls the hole
//! shut and the planar triangulation spans it. [`holes`] keeps holes open and undistorted:
//! 1. **Sample and loops** as in [`super::meshless()`]: the outer loop goes to the border, every
//!    other closed loop is a hole (open chains are interior points, counted).
//! 2. **Hole polygons** (§7.4.1): each hole loop is projected onto its best-fit plane (PCA of the
//!    loop points and their `k` nearest neighbours, the plane's normal turned to the side of the
//!    loop's normals). When that projection is not simple (a strongly curved hole), the loop is
//!    laid out by its edge lengths and its turning angles measured in the tangent planes,
//!    normalized to a total of ±2π, and closed by spreading the gap along the length. A hole that
//!    is still not simple is left to the naive treatment and counted
//!    ([`HolesResult::holes_not_laid_out`]).
//! 3. **Virtual points** (§7.4.3): the polygon is filled by Weatherill–Hassan insertion
//!    ([`super::weatherill_hassan`]) at the spacing of its rim, and the points are lifted to 3D:
//!    their plane position plus a height over the plane that is harmonic (uniform weights on the
//!    fill triangulation) with the rim's heights as boundary values — the membrane spanned by the
//!    rim; for a laid-out loop the whole 3D position is that membrane. Before the fill, neighbours
//!    of the loop that project inside its polygon (rim points the boundary stage cut off) join
//!    the loop at the nearest edge ([`HolesResult::rim_points_added`]). Their normals are the
//!    plane's. A virtual point closer than half its spacing to a real point is discarded (real
//!    points left inside the loop by the boundary stage keep their place).
//! 4. **Parameterization** (§7.4.2, 7.4.5): the real and virtual points together get their
//!    neighbourhoods, Delaunay stars and weights afresh (the rim points now have closed fans, the
//!    "real and virtual neighbourhoods"), and one convex combination map with the outer loop on
//!    the border.
//! 5. **Triangulation**: the constrained Delaunay triangulation of the parameter points with
//!    every hole loop as constraint edges; the triangles enclosed by the loops and every triangle
//!    with a virtual vertex are deleted. With the loops as constraints each hole of the mesh is
//!    exactly its loop, even where the Delaunay triangulation of the parameter points would cut
//!    a corner of it. Triangles outside the loops that touch a virtual point (a virtual point
//!    that the map moved out of its hole) are deleted too and counted
//!    ([`HolesResult::virtual_outside`]). A real point that the map put inside a hole loop (the
//!    map folds there) is mirrored out across the loop's nearest edge in the plane and the
//!    triangulation is redone ([`HolesResult::points_moved_out`]). Folded diagonals are repaired by the same
//!    normal-guided flips as in the meshless method.
//!
//! **Safeguard**: a result that is not an edge- and vertex-manifold using every point (virtual
//! points that the map moved out of their hole delete real triangles; loops that cross in the
//! plane lose constraints) is not returned: the holes responsible — those with virtual points
//! outside, or whose loop crosses itself in the plane, else all — are given up (filled, as the
//! meshless method does; [`HolesResult::holes_abandoned`]) and the steps are run again.
//!
//! Output vertices are the input points in input order (virtual points are not in the mesh).

use std::time::Instant;

use rayon::prelude::*;

use crate::linalg::{solve_sparse, CsrMatrix, SolverParams};
use crate::param::convex_combination_map_from_rows_in_order;
use crate::progress::Progress;
use crate::spatial::{morton, SpatialIndex};
use crate::surface::SurfaceSample;
use crate::types::{Point3, TriMesh, Vector3};

use super::meshless::{
    border, finish, interior_rows, prepare, Finished, MeshlessError, MeshlessParams, Prepared, Triangulation,
};
use super::planar::constrained_2d;
use super::weatherill_hassan::{fill_polygon, FillParams};

/// A virtual point nearer than this times its spacing to a real point is discarded.
const VIRTUAL_CLEARANCE: f64 = 0.5;

/// Options of [`holes`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HolesParams {
    /// Sample, boundary, weights, border and solver options, as for [`super::meshless()`].
    pub meshless: MeshlessParams,
    /// Weatherill–Hassan options of the hole fill.
    pub fill: FillParams,
}

/// How a hole was laid out in the plane (module docs, step 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HoleLayout {
    /// Projected onto its best-fit plane.
    Projected,
    /// Laid out by edge lengths and turning angles.
    Unrolled,
    /// No simple layout found: left to the naive treatment (the hole is filled).
    Failed,
    /// Given up because the first result was broken there (module docs): filled.
    Abandoned,
}

/// One hole of [`HolesResult`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct HoleReport {
    /// Points of its loop.
    pub loop_points: usize,
    /// How it was laid out.
    pub layout: HoleLayout,
    /// Virtual points put into it.
    pub virtual_points: usize,
    /// Weatherill–Hassan passes.
    pub passes: usize,
    /// Triangles outside the hole loops that had one of its virtual points.
    pub virtual_outside: usize,
}

/// Result of [`holes`].
#[derive(Clone, Debug, PartialEq)]
pub struct HolesResult {
    /// The mesh and what both methods measure.
    pub triangulation: Triangulation,
    /// The hole loops (input indices), in the order of [`HolesResult::holes`].
    pub hole_loops: Vec<Vec<u32>>,
    /// Per hole: layout and virtual points.
    pub holes: Vec<HoleReport>,
    /// Real points near a hole that projected inside its loop (rim points the boundary stage
    /// cut off) and were added to the loop before the fill.
    pub rim_points_added: usize,
    /// Moves of real points that the map put inside a hole loop, out across the loop.
    pub points_moved_out: usize,
    /// Holes given up after a first result that was not a manifold using every point (their
    /// virtual points left them, or their loop crossed itself in the plane): filled as the
    /// meshless method would.
    pub holes_abandoned: usize,
    /// Holes without a simple planar layout, filled as the meshless method would.
    pub holes_not_laid_out: usize,
    /// Virtual points used in all.
    pub virtual_points: usize,
    /// Virtual points discarded for being too close to a real point.
    pub virtual_discarded: usize,
    /// Triangles outside the hole loops deleted because they had a virtual vertex.
    pub virtual_outside: usize,
    /// Constraint edges left out because hole loops cross in the parameter domain.
    pub constraint_conflicts: usize,
}

/// Triangulates the cloud `points`, whose boundary is an outer loop and any number of holes, with
/// the holes kept open (module docs).
///
/// # Errors
/// [`MeshlessError`], as for [`super::meshless()`].
pub fn holes(
    points: &[Point3],
    normals: Option<&[Vector3]>,
    params: &HolesParams,
    progress: &dyn Progress,
) -> Result<HolesResult, MeshlessError> {
    let mut stage_seconds = Vec::new();
    let prepared = prepare(points, normals, &params.meshless, progress, &mut stage_seconds)?;
    let mut abandon = vec![false; prepared.holes.len()];
    loop {
        let mut r = attempt(points, &prepared, &abandon, params, progress, stage_seconds.clone())?;
        let t = &r.triangulation.topology;
        let valid = t.edge_manifold
            && t.vertex_manifold
            && r.constraint_conflicts == 0
            && t.referenced_vertices + r.triangulation.dropped.len() == points.len();
        let open = (0..abandon.len()).filter(|&h| !abandon[h]).collect::<Vec<_>>();
        if valid || open.is_empty() {
            r.holes_abandoned = abandon.iter().filter(|&&a| a).count();
            return Ok(r);
        }
        // The culprits: holes whose virtual points left them, or whose loop crosses itself in
        // the plane; all remaining ones when none can be named.
        let culprits: Vec<usize> = open
            .iter()
            .copied()
            .filter(|&h| {
                r.holes[h].virtual_outside > 0 || {
                    let poly: Vec<[f64; 2]> = r.hole_loops[h].iter().map(|&i| r.triangulation.uv[i as usize]).collect();
                    crate::boundary::classify::crossings(&poly) > 0
                }
            })
            .collect();
        for h in if culprits.is_empty() { open } else { culprits } {
            abandon[h] = true;
        }
    }
}

/// One run of steps 2–5 with the holes in `abandon` left to the naive treatment.
fn attempt(
    points: &[Point3],
    prepared: &Prepared,
    abandon: &[bool],
    params: &HolesParams,
    progress: &dyn Progress,
    mut stage_seconds: Vec<(&'static str, f64)>,
) -> Result<HolesResult, MeshlessError> {
    let n = points.len();
    let Prepared { sample, outer_loop, holes: hole_loops, open_chains } = prepared;
    let (outer_loop, open_chains) = (outer_loop.clone(), *open_chains);
    let mut clock = Instant::now();
    let mut lap = |name: &'static str, stages: &mut Vec<(&'static str, f64)>| {
        stages.push((name, clock.elapsed().as_secs_f64()));
        clock = Instant::now();
    };

    // Virtual points of every hole.
    let mut aug_points = points.to_vec();
    let mut aug_normals = sample.normals.clone();
    let mut reports = Vec::with_capacity(hole_loops.len());
    let mut virtual_discarded = 0;
    let mut nearest = Vec::new();
    let mut hole_loops = hole_loops.clone();
    let before: usize = hole_loops.iter().map(Vec::len).sum();
    let mut virtual_range = Vec::with_capacity(hole_loops.len());
    for (h, l) in hole_loops.iter_mut().enumerate() {
        let start = aug_points.len();
        if abandon[h] {
            reports.push(HoleReport {
                loop_points: l.len(),
                layout: HoleLayout::Abandoned,
                virtual_points: 0,
                passes: 0,
                virtual_outside: 0,
            });
            virtual_range.push(start..start);
            continue;
        }
        let (report, fill) = virtual_points(sample, l, &params.fill, &params.meshless.solver);
        for (p, nv) in fill {
            // Discard virtual points that crowd a real one (module docs, step 3).
            sample.tree.knn(p.0, 1, f64::INFINITY, None, &mut nearest);
            let near = nearest.first().map(|nb| nb.distance_squared.sqrt()).unwrap_or(f64::INFINITY);
            if near < VIRTUAL_CLEARANCE * p.1 {
                virtual_discarded += 1;
                continue;
            }
            aug_points.push(p.0);
            aug_normals.push(nv);
        }
        reports.push(report);
        virtual_range.push(start..aug_points.len());
    }
    let virtual_total = aug_points.len() - n;
    lap("virtual points", &mut stage_seconds);

    // Parameterization of real and virtual points.
    let aug = sample.extended(&aug_points[n..], &aug_normals[n..], progress)?;
    let positions = border(points, &outer_loop, &params.meshless)?;
    let mut fixed = vec![false; aug_points.len()];
    for &i in &outer_loop {
        fixed[i as usize] = true;
    }
    let (rows, fallback_points) = interior_rows(&aug, &fixed, params.meshless.weights)?;
    lap("weights", &mut stage_seconds);
    // The solve reports no counts: a named stage (a spinner in the CLI) shows that it runs.
    progress.start("parameterization solve", 0);
    // Unknowns in Morton order, as in the meshless pipeline.
    let order = morton::order(&aug_points);
    let map = convex_combination_map_from_rows_in_order(
        &rows,
        &outer_loop,
        &positions,
        &params.meshless.solver,
        Some(&order),
    );
    progress.finish();
    let map = map?;
    lap("solve", &mut stage_seconds);

    // Constrained triangulation; holes and virtual points out. A real point that the map put
    // inside a hole loop (the map folds there) is moved out across the loop's nearest edge, and
    // the triangulation is redone (module docs, step 5).
    let laid_out: Vec<usize> = (0..hole_loops.len())
        .filter(|&h| !matches!(reports[h].layout, HoleLayout::Failed | HoleLayout::Abandoned))
        .collect();
    let rim_points_added = hole_loops.iter().map(Vec::len).sum::<usize>() - before;
    let mut uv = map.uv;
    // Real points the map put inside a laid-out hole loop are found by a point-in-polygon test
    // first and moved out before the first triangulation: on the 1M-point disc with four holes
    // two such points made the (1.8 s) triangulation run twice. The loop below still checks the
    // triangulation itself and redoes it if a point is cut off after all.
    let mut points_moved_out = move_out_of_holes(&mut uv, n, &hole_loops, &laid_out);
    let planar = loop {
        let constraints: Vec<&[u32]> = laid_out.iter().map(|&h| hole_loops[h].as_slice()).collect();
        let planar = constrained_2d(&uv, &constraints)?;
        let mut used = vec![false; n];
        for t in &planar.triangles {
            for &i in t {
                if (i as usize) < n {
                    used[i as usize] = true;
                }
            }
        }
        let mut cut_off: Vec<u32> =
            planar.enclosed.iter().flatten().copied().filter(|&i| (i as usize) < n && !used[i as usize]).collect();
        cut_off.sort_unstable();
        cut_off.dedup();
        let mut changed = false;
        if points_moved_out < 4 * n.max(1) {
            for &p in &cut_off {
                let q = uv[p as usize];
                let found = laid_out.iter().find_map(|&h| {
                    let poly: Vec<[f64; 2]> = hole_loops[h].iter().map(|&i| uv[i as usize]).collect();
                    (!hole_loops[h].contains(&p) && inside(&poly, q)).then_some(poly)
                });
                if let Some(poly) = found {
                    uv[p as usize] = pushed_out(&poly, q);
                    points_moved_out += 1;
                    changed = true;
                }
            }
        }
        if !changed {
            break planar;
        }
    };
    let mut virtual_outside = 0;
    let triangles: Vec<[u32; 3]> = planar
        .triangles
        .into_iter()
        .filter(|t| {
            let real = t.iter().all(|&i| (i as usize) < n);
            if !real {
                virtual_outside += 1;
                for &i in t.iter().filter(|&&i| i as usize >= n) {
                    if let Some(h) = virtual_range.iter().position(|r| r.contains(&(i as usize))) {
                        reports[h].virtual_outside += 1;
                    }
                }
            }
            real
        })
        .collect();
    let dropped: Vec<u32> = planar.dropped.into_iter().filter(|&i| (i as usize) < n).collect();
    let mesh = TriMesh { vertices: points.to_vec(), triangles };
    lap("triangulation", &mut stage_seconds);
    let Finished { mesh, edge_flips, fold_patches, flipped: flipped_against_normals, topology } =
        finish(mesh, &sample.normals, params.meshless.normal_flips, &mut stage_seconds)?;
    uv.truncate(n);
    let triangulation = Triangulation {
        mesh,
        uv,
        outer_loop,
        open_chains,
        fallback_points,
        dropped,
        flipped_against_normals,
        edge_flips,
        fold_patches,
        solve: map.solve,
        topology,
        stage_seconds,
    };
    Ok(HolesResult {
        triangulation,
        rim_points_added,
        points_moved_out,
        holes_abandoned: 0,
        holes_not_laid_out: reports.iter().filter(|r| r.layout == HoleLayout::Failed).count(),
        hole_loops,
        holes: reports,
        virtual_points: virtual_total,
        virtual_discarded,
        virtual_outside,
        constraint_conflicts: planar.conflicts,
    })
}

/// Whether `q` lies inside the closed polygon `poly` (crossing rule).
/// Moves every real point (index `< n`) that lies inside a laid-out hole loop it is not on out
/// across the loop's nearest edge ([`pushed_out`]), in increasing index order, the first such
/// loop for each, as the triangulation check does; repeated while a moved point lands inside
/// another loop (at most four rounds). Returns the number of moves.
fn move_out_of_holes(uv: &mut [[f64; 2]], n: usize, hole_loops: &[Vec<u32>], laid_out: &[usize]) -> usize {
    let mut moved = 0;
    for _ in 0..4 {
        let polys: Vec<(usize, Vec<[f64; 2]>, [f64; 4])> = laid_out
            .iter()
            .map(|&h| {
                let poly: Vec<[f64; 2]> = hole_loops[h].iter().map(|&i| uv[i as usize]).collect();
                let bbox =
                    poly.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, q| {
                        [b[0].min(q[0]), b[1].min(q[1]), b[2].max(q[0]), b[3].max(q[1])]
                    });
                (h, poly, bbox)
            })
            .collect();
        let within = |q: [f64; 2], b: &[f64; 4]| q[0] >= b[0] && q[0] <= b[2] && q[1] >= b[1] && q[1] <= b[3];
        let found: Vec<(usize, usize)> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .filter_map(|p| {
                let q = uv[p];
                polys
                    .iter()
                    .position(|(h, poly, b)| within(q, b) && !hole_loops[*h].contains(&(p as u32)) && inside(poly, q))
                    .map(|k| (p, k))
            })
            .collect();
        if found.is_empty() {
            break;
        }
        for (p, k) in found {
            uv[p] = pushed_out(&polys[k].1, uv[p]);
            moved += 1;
        }
    }
    moved
}

fn inside(poly: &[[f64; 2]], q: [f64; 2]) -> bool {
    let m = poly.len();
    let mut c = false;
    for k in 0..m {
        let (a, b) = (poly[k], poly[(k + 1) % m]);
        if (a[1] > q[1]) != (b[1] > q[1]) && q[0] < a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) {
            c = !c;
        }
    }
    c
}

/// The position of `q` (inside the closed polygon `poly`) mirrored to the outside of the polygon's
/// nearest edge, at least a quarter of that edge's length away from it.
fn pushed_out(poly: &[[f64; 2]], q: [f64; 2]) -> [f64; 2] {
    let m = poly.len();
    let k = nearest_edge(poly, q);
    let (a, b) = (poly[k], poly[(k + 1) % m]);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy);
    if len == 0.0 {
        return q;
    }
    // The interior is on the left of each edge of a counter-clockwise polygon.
    let area: f64 = (0..m).map(|i| poly[i][0] * poly[(i + 1) % m][1] - poly[(i + 1) % m][0] * poly[i][1]).sum();
    let left = [-dy / len, dx / len];
    let out = if area > 0.0 { [-left[0], -left[1]] } else { left };
    let t = (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / (len * len)).clamp(0.0, 1.0);
    let foot = [a[0] + t * dx, a[1] + t * dy];
    let depth = (q[0] - foot[0]).hypot(q[1] - foot[1]).max(0.25 * len);
    [foot[0] + out[0] * depth, foot[1] + out[1] * depth]
}

/// The edge `(k, k + 1)` of the closed polygon nearest to `q`.
fn nearest_edge(poly: &[[f64; 2]], q: [f64; 2]) -> usize {
    let m = poly.len();
    let distance = |k: usize| {
        let (a, b) = (poly[k], poly[(k + 1) % m]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 { (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
        (q[0] - a[0] - t * dx).hypot(q[1] - a[1] - t * dy)
    };
    (0..m).min_by(|&a, &b| distance(a).total_cmp(&distance(b))).unwrap_or(0)
}

/// A virtual point: position and spacing.
type Virtual = ((Point3, f64), Vector3);

/// The virtual points of one hole (module docs, steps 2 and 3).
fn virtual_points(
    sample: &SurfaceSample,
    hole: &mut Vec<u32>,
    fill: &FillParams,
    solver: &SolverParams,
) -> (HoleReport, Vec<Virtual>) {
    let points = sample.points();
    let failed = |layout, m| {
        (HoleReport { loop_points: m, layout, virtual_points: 0, passes: 0, virtual_outside: 0 }, Vec::new())
    };
    // Best-fit plane of the loop and its neighbours, normal on the side of the loop's normals.
    let around = hole.iter().flat_map(|&i| {
        std::iter::once(i).chain(sample.neighbourhoods.of(i as usize).iter().copied()).map(|j| points[j as usize])
    });
    let (centre, e1, mut e2) = crate::boundary::classify::plane_basis(around);
    let mean_normal: Vector3 = hole.iter().map(|&i| sample.normals[i as usize]).sum();
    if e1.cross(e2).dot(mean_normal) < 0.0 {
        e2 = -e2;
    }
    let normal = e1.cross(e2).normalize_or_zero();
    let basis = (centre, e1, e2);
    let projected: Vec<[f64; 2]> =
        hole.iter().map(|&i| crate::boundary::classify::project(points[i as usize], &basis)).collect();
    let (layout, polygon) = if crate::boundary::classify::crossings(&projected) == 0 {
        (HoleLayout::Projected, enclose_neighbours(sample, hole, projected, &basis))
    } else {
        match unrolled(points, &sample.normals, hole) {
            Some(p) if crate::boundary::classify::crossings(&p) == 0 => (HoleLayout::Unrolled, p),
            _ => return failed(HoleLayout::Failed, hole.len()),
        }
    };
    let Ok(f) = fill_polygon(&polygon, fill) else {
        return failed(HoleLayout::Failed, hole.len());
    };
    let m = hole.len();
    // Harmonic interpolation over the fill triangulation (uniform weights): the height over the
    // plane for a projected layout, all three coordinates for an unrolled one.
    let rim: Vec<Point3> = hole.iter().map(|&i| points[i as usize]).collect();
    let values: Vec<Vec<f64>> = match layout {
        HoleLayout::Projected => vec![rim.iter().map(|p| (*p - centre).dot(normal)).collect()],
        _ => (0..3).map(|c| rim.iter().map(|p| p.to_array()[c]).collect()).collect(),
    };
    let Some(inner) = harmonic(m, f.points.len(), &f.triangles, &values, solver) else {
        return failed(HoleLayout::Failed, m);
    };
    let out: Vec<Virtual> = (0..f.points.len())
        .map(|v| {
            let p = match layout {
                HoleLayout::Projected => centre + e1 * f.points[v][0] + e2 * f.points[v][1] + normal * inner[0][v],
                _ => Point3::new(inner[0][v], inner[1][v], inner[2][v]),
            };
            ((p, f.spacing[v]), normal)
        })
        .collect();
    (HoleReport { loop_points: m, layout, virtual_points: out.len(), passes: f.passes, virtual_outside: 0 }, out)
}

/// Neighbours of the loop's points that project inside its polygon (rim points the loop cut
/// off) join the loop at the nearest edge, so that the loop bounds the real points; an insertion
/// that would make the polygon cross itself is undone. Returns the polygon of the new loop.
fn enclose_neighbours(
    sample: &SurfaceSample,
    hole: &mut Vec<u32>,
    mut polygon: Vec<[f64; 2]>,
    basis: &(Point3, Vector3, Vector3),
) -> Vec<[f64; 2]> {
    let points = sample.points();
    for _ in 0..4 {
        let mut on_loop = vec![false; points.len()];
        for &i in hole.iter() {
            on_loop[i as usize] = true;
        }
        let mut candidates: Vec<u32> = hole
            .iter()
            .flat_map(|&i| sample.neighbourhoods.of(i as usize).iter().copied())
            .filter(|&j| !on_loop[j as usize])
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
        let mut added = 0;
        for c in candidates {
            let q = crate::boundary::classify::project(points[c as usize], basis);
            if !inside(&polygon, q) {
                continue;
            }
            let k = nearest_edge(&polygon, q) + 1;
            polygon.insert(k, q);
            if crate::boundary::classify::crossings(&polygon) > 0 {
                polygon.remove(k);
                continue;
            }
            hole.insert(k, c);
            added += 1;
        }
        if added == 0 {
            break;
        }
    }
    polygon
}

/// The loop laid out in the plane by its edge lengths and its turning angles in the tangent
/// planes, normalized to a total of ±2π, the closing gap spread along the length.
fn unrolled(points: &[Point3], normals: &[Vector3], hole: &[u32]) -> Option<Vec<[f64; 2]>> {
    let m = hole.len();
    let p = |k: usize| points[hole[k % m] as usize];
    let mut turn = Vec::with_capacity(m);
    for k in 0..m {
        let nk = normals[hole[k] as usize];
        let flat = |v: Vector3| v - nk * v.dot(nk);
        let a = flat(p(k) - p(k + m - 1));
        let b = flat(p(k + 1) - p(k));
        turn.push(a.cross(b).dot(nk).atan2(a.dot(b)));
    }
    let total: f64 = turn.iter().sum();
    if total.abs() < 1e-9 || !total.is_finite() {
        return None;
    }
    let scale = std::f64::consts::TAU * total.signum() / total;
    let lengths: Vec<f64> = (0..m).map(|k| p(k).distance(p(k + 1))).collect();
    let length: f64 = lengths.iter().sum();
    let mut out = Vec::with_capacity(m);
    let (mut x, mut y, mut heading) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..m {
        out.push([x, y]);
        x += lengths[k] * heading.cos();
        y += lengths[k] * heading.sin();
        heading += turn[(k + 1) % m] * scale;
    }
    // (x, y) is the gap at the end; remove it in proportion to the length travelled.
    let mut travelled = 0.0;
    for (k, q) in out.iter_mut().enumerate() {
        let t = travelled / length;
        q[0] -= t * x;
        q[1] -= t * y;
        travelled += lengths[k];
    }
    Some(out)
}

/// Harmonic values (uniform weights) at the `count` inner vertices `m..m + count` of the fill
/// triangulation `triangles`, for each list of rim values (`values[c][0..m]`).
fn harmonic(
    m: usize,
    count: usize,
    triangles: &[[u32; 3]],
    values: &[Vec<f64>],
    solver: &SolverParams,
) -> Option<Vec<Vec<f64>>> {
    if count == 0 {
        return Some(vec![Vec::new(); values.len()]);
    }
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); m + count];
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            neighbours[a as usize].push(b);
            neighbours[b as usize].push(a);
        }
    }
    for l in &mut neighbours {
        l.sort_unstable();
        l.dedup();
    }
    let a = CsrMatrix::from_rows(
        count,
        (m..m + count).map(|v| {
            let mut row = vec![((v - m) as u32, neighbours[v].len() as f64)];
            row.extend(neighbours[v].iter().filter(|&&j| j as usize >= m).map(|&j| (j - m as u32, -1.0)));
            row
        }),
    )
    .ok()?;
    let rhs: Vec<Vec<f64>> = values
        .iter()
        .map(|vals| {
            (m..m + count)
                .map(|v| neighbours[v].iter().filter(|&&j| (j as usize) < m).map(|&j| vals[j as usize]).sum())
                .collect()
        })
        .collect();
    let refs: Vec<&[f64]> = rhs.iter().map(|r| r.as_slice()).collect();
    solve_sparse(&a, &refs, None, solver).ok().map(|s| s.x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_inside_hole_loops_are_moved_out_and_the_loops_stay() {
        // Two square holes (loops 0..4 and 4..8), real points 8.. : two inside the first, one
        // inside the second, one outside both; point 11 lies in hole 1, which is not laid out.
        let mut uv = vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [3.0, 0.0],
            [4.0, 0.0],
            [4.0, 1.0],
            [3.0, 1.0],
            [0.5, 0.4],
            [0.2, 0.9],
            [5.0, 5.0],
            [3.5, 0.5],
        ];
        let loops = vec![vec![0, 1, 2, 3], vec![4, 5, 6, 7]];
        let before = uv.clone();
        let square = |h: usize, uv: &[[f64; 2]]| loops[h].iter().map(|&i| uv[i as usize]).collect::<Vec<_>>();
        let moved = move_out_of_holes(&mut uv, 12, &loops, &[0]);
        assert_eq!(moved, 2);
        assert!(!inside(&square(0, &uv), uv[8]) && !inside(&square(0, &uv), uv[9]));
        assert_eq!(uv[..8], before[..8], "loop points stay");
        assert_eq!(uv[10], before[10]);
        assert_eq!(uv[11], before[11], "hole 1 is not laid out");
        // Point 9 is nearest the top edge: it crosses it and keeps its x.
        assert!(uv[9][1] > 1.0 && (uv[9][0] - 0.2).abs() < 1e-12, "{:?}", uv[9]);
        // Both holes laid out: the point in hole 1 moves too; nothing is left inside.
        let mut all = before.clone();
        assert_eq!(move_out_of_holes(&mut all, 12, &loops, &[0, 1]), 3);
        assert_eq!(move_out_of_holes(&mut all, 12, &loops, &[0, 1]), 0);
    }
}
