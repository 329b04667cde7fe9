//! The Laplacian of every input kind (ALGORITHMS.md §9.2) and the points each holds fixed.
//!
//! | input | stencil | default weights | fixed | shape dim |
//! |---|---|---|---|---|
//! | point cloud | symmetrized k nearest neighbours (k = 10); border points along the border | reciprocal distance | none | 2 |
//! | point cloud, Delaunay stencil | local Delaunay stars of the 16 nearest; open fans along the border | mean value | none | 2 |
//! | mesh | 1-rings; boundary vertices along their loop | mean value | boundary with `fixed_boundary` | 2 |
//! | polylines, curve networks | neighbours along every polyline | reciprocal (chord ratio) | junctions (by default) | 1 |
//! | 1D signal | path graph | uniform (second differences) | none | 0 |
//!
//! Choices and reasons:
//! * **Symmetrized kNN for clouds**: i and j are neighbours if either is among the other's k
//!   nearest. The stencil graph is then undirected, so a connected cloud has the constants as
//!   the only null space of L and the λ = ∞ limit is its centroid (§9.4); a one-sided kNN graph
//!   can have several closed classes.
//! * **Exact duplicate points of a cloud are smoothed as one**: a reciprocal weight at distance
//!   0 is infinite, and two copies of a point must stay one point. The graph is built on the
//!   distinct positions; each carries the data weight `ω² =` its multiplicity (so the SSE still
//!   counts every copy), and every copy receives its representative's result.
//! * **Mean value weights for meshes**: positive (row normalization always works, unlike
//!   cotangent) and they reproduce linear functions, so a flat region does not drift
//!   tangentially. Uniform and reciprocal weights use the edge graph and work on any mesh;
//!   mean value and cotangent need consistently oriented manifold 1-rings.
//! * **Borders are not pulled inwards.** A border point's neighbours all lie on one side, so its
//!   Laplacian row pulls it into the surface, along the surface, where the normal deviation
//!   budget does not see it (a clean disc's rim moved by 200 σ̂ at λ = 0.2). A mesh's boundary
//!   vertex therefore gets a curve row along its boundary loop instead (its two loop neighbours,
//!   chord-ratio weights: the rim is smoothed as a curve); a cloud's border points (neighbours
//!   leaving an angular gap over [`BORDER_GAP`] in their tangent plane, the opening-angle
//!   criterion of §5.1, or an open Delaunay fan) get a curve row over the border points among
//!   their neighbours. (Dropping their rows instead left the rim's noise in place: the RMS error
//!   of a noisy disc rose from 0.30‰ to 1.04‰ of the diagonal.)
//! * **Polyline ends and signal ends have no Laplacian row** (they are not fixed: they stay tied
//!   to their data only). A second difference does not exist there, and a one-sided row would
//!   pull the end inwards and shorten the curve; without it λ → ∞ gives the least-squares line
//!   (the histogram limit of §9.4). **Junctions** of a curve network (vertices on three or more
//!   polyline edges) are fixed by default, so the pieces keep meeting where they met;
//!   [`Junctions::Shared`] smooths them with every incident branch as neighbours.

use rayon::prelude::*;

use super::{Budget, FixedPoints, SmoothError, SmoothParams, TikhonovOptions};
use crate::graph::CsrGraph;
use crate::laplacian::{laplacian, Normalization, Stencils, WeightKind};
use crate::linalg::CsrMatrix;
use crate::mesh::{weld_duplicates, MeshTopology, WeldRule};
use crate::neighbourhood::{self, Neighbourhood};
use crate::progress::NoProgress;
use crate::spatial::KdTree;
use crate::types::{Point3, Polyline, TriMesh};

/// A Laplacian to smooth on, with its fixed points.
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothingGraph {
    /// The row-normalized Laplacian over the graph's vertices.
    pub laplacian: CsrMatrix,
    /// Vertices held fixed.
    pub fixed: Vec<u32>,
    /// Dimension of the shape: 0 signal, 1 curve, 2 surface.
    pub shape_dim: usize,
    /// For a cloud with exact duplicates: the input point of every graph vertex (its first
    /// copy); `None` when graph vertices are the input points.
    pub vertices: Option<Vec<u32>>,
    /// For such a cloud: the graph vertex of every input point.
    pub vertex_of: Option<Vec<u32>>,
    /// Data weights `ω` (the square roots of the multiplicities), when there are duplicates.
    pub weights: Option<Vec<f64>>,
    /// Negative off-diagonal weights (cotangent only).
    pub negative_weights: usize,
    /// Border points: clouds, those smoothed along the border (a curve row over their border
    /// neighbours); polylines and signals, the ends left without a row.
    pub unsmoothed: usize,
}

/// How the stencils of a point cloud are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CloudStencil {
    /// The symmetrized k nearest neighbours (uniform or reciprocal weights).
    Knn {
        /// k (default 10).
        k: usize,
    },
    /// The local Delaunay neighbourhoods (rings, so mean value and cotangent weights apply;
    /// ALGORITHMS.md §2.3) of the projected k nearest neighbours; points with an open fan (the
    /// border) get no row. The stars of two points need not agree, so the stencil graph can be
    /// directed; the λ = ∞ limit then assumes what holds for symmetric stencils.
    Delaunay {
        /// k of the neighbourhoods the stars are taken from (16 is the surface default).
        k: usize,
    },
}

impl CloudStencil {
    /// The default kNN stencil: k = 10.
    pub const KNN: CloudStencil = CloudStencil::Knn { k: 10 };
    /// The default Delaunay stencil: stars of the 16 nearest neighbours.
    pub const DELAUNAY: CloudStencil = CloudStencil::Delaunay { k: 16 };

    /// The same stencil with another `k`.
    pub fn with_k(self, k: usize) -> CloudStencil {
        match self {
            CloudStencil::Knn { .. } => CloudStencil::Knn { k },
            CloudStencil::Delaunay { .. } => CloudStencil::Delaunay { k },
        }
    }

    /// The default weights of this stencil: reciprocal distances on kNN (no ring order), mean
    /// value on the Delaunay stars (positive, and exact on planar rings).
    pub fn default_weights(self) -> WeightKind {
        match self {
            CloudStencil::Knn { .. } => WeightKind::Reciprocal,
            CloudStencil::Delaunay { .. } => WeightKind::MeanValue,
        }
    }
}

impl Default for CloudStencil {
    fn default() -> Self {
        CloudStencil::KNN
    }
}

/// The default weights of a mesh's 1-rings: mean value (positive on every ring, unlike the
/// cotangent weights on obtuse triangles).
pub const MESH_WEIGHTS: WeightKind = WeightKind::MeanValue;
/// The default weights of polylines and curve networks: the chord-ratio reciprocal weights of
/// ALGORITHMS.md §9.2.
pub const CURVE_WEIGHTS: WeightKind = WeightKind::Reciprocal;

/// What to do with the junctions of a curve network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Junctions {
    /// Junctions do not move (the default).
    #[default]
    Fixed,
    /// Junctions are smoothed with all incident branches as neighbours.
    Shared,
}

fn normalized(points: &[Point3], stencils: &Stencils, kind: WeightKind) -> Result<(CsrMatrix, usize), SmoothError> {
    let l = laplacian(points, stencils, kind, Normalization::RowNormalized).map_err(SmoothError::Laplacian)?;
    Ok((l.matrix, l.negative_weights))
}

/// The Laplacian of a point cloud (module docs). `kind` must be uniform or reciprocal (the
/// stencils are unordered).
///
/// # Errors
/// [`SmoothError::Input`] for fewer points than `k + 1` distinct positions, non-finite
/// coordinates or an ordered weight kind; [`SmoothError::Laplacian`].
pub fn cloud_laplacian(
    points: &[Point3],
    stencil: CloudStencil,
    kind: WeightKind,
) -> Result<SmoothingGraph, SmoothError> {
    if let Some(i) = points.iter().position(|p| !p.is_finite()) {
        return Err(SmoothError::NonFiniteData { point: i });
    }
    let k = match stencil {
        CloudStencil::Knn { k } => {
            if kind.needs_order() {
                return Err(SmoothError::Input(format!(
                    "{} weights need ordered rings; kNN stencils take uniform or reciprocal weights (use the Delaunay stencil)",
                    kind.name()
                )));
            }
            k
        }
        CloudStencil::Delaunay { k } => k,
    };
    let least = if matches!(stencil, CloudStencil::Delaunay { .. }) { 3 } else { 1 };
    if k < least {
        // k = 0 would give an empty Laplacian: every λ "smooths" nothing, silently.
        return Err(SmoothError::Input(format!("the stencil needs k of at least {least} neighbours, got {k}")));
    }
    let welded = weld_duplicates(&TriMesh { vertices: points.to_vec(), triangles: Vec::new() }, WeldRule::Exact)
        .expect("no triangles to check");
    let unique = &welded.mesh.vertices;
    if unique.len() < k + 1 {
        return Err(SmoothError::Input(format!(
            "smoothing with k = {k} neighbours needs at least {} distinct points, but the cloud has {}{}",
            k + 1,
            unique.len(),
            if welded.merged > 0 { format!(" ({} exact duplicates merged)", welded.merged) } else { String::new() }
        )));
    }
    let (laplacian, negative_weights, unsmoothed) = match stencil {
        CloudStencil::Knn { .. } => {
            let tree = KdTree::new(unique).map_err(|e| SmoothError::Input(e.to_string()))?;
            // One query serves both the stencils (the first k) and the border test.
            let wide = k.max(BORDER_NEIGHBOURS).min(unique.len() - 1);
            let all = neighbourhood::compute(&tree, Neighbourhood::Knn { k: wide }, &NoProgress)
                .map_err(|e| SmoothError::Input(e.to_string()))?;
            let border = opening_angle_border(unique, &all);
            let nb = all.truncated(k);
            drop(all);
            let graph = CsrGraph::from_neighbourhoods(&nb);
            let (laplacian, negative_weights) = normalized(unique, &Stencils::from_graph(&graph), kind)?;
            let neighbours = |i: usize| laplacian.row(i).0.to_vec();
            let (laplacian, along) = border_rows(laplacian.clone(), unique, &border, &neighbours);
            (laplacian, negative_weights, along)
        }
        CloudStencil::Delaunay { .. } => {
            let sample = crate::surface::SurfaceSample::build(unique, None, k, &NoProgress)
                .map_err(|e| SmoothError::Input(e.to_string()))?;
            let delaunay = sample.delaunay().map_err(|e| SmoothError::Input(e.to_string()))?;
            let stencils = Stencils::from_delaunay(delaunay);
            // Points whose fan is open are on the border (or see a gap).
            let border: Vec<bool> = delaunay.open.clone();
            let interior: Vec<bool> = border.iter().map(|&b| !b).collect();
            let l = crate::laplacian::laplacian_rows(unique, &stencils, kind, Normalization::RowNormalized, &interior)
                .map_err(SmoothError::Laplacian)?;
            // Border points (no row so far): a row along the border over their fans' neighbours.
            let (laplacian, along) = border_rows(l.matrix, unique, &border, &|i| stencils.of(i).to_vec());
            (laplacian, l.negative_weights, along)
        }
    };
    let (vertices, vertex_of, weights) = if welded.merged == 0 {
        (None, None, None)
    } else {
        let mut count = vec![0u32; unique.len()];
        for &v in &welded.new_index {
            count[v as usize] += 1;
        }
        let mut first = vec![u32::MAX; unique.len()];
        for (i, &v) in welded.new_index.iter().enumerate() {
            if first[v as usize] == u32::MAX {
                first[v as usize] = i as u32;
            }
        }
        (Some(first), Some(welded.new_index), Some(count.iter().map(|&c| f64::from(c).sqrt()).collect()))
    };
    Ok(SmoothingGraph {
        laplacian,
        fixed: Vec::new(),
        shape_dim: 2,
        vertices,
        vertex_of,
        weights,
        negative_weights,
        unsmoothed,
    })
}

/// Replaces the row of every border point that has at least two border points among its
/// `neighbours` by a curve row over those (reciprocal distances, row-normalized): the border is
/// smoothed as the curve it is, not pulled into the surface. A border point with fewer border
/// neighbours (an isolated false positive, the tip of a spike) keeps its row of `l`. Returns the
/// matrix and the number of rows replaced.
fn border_rows(
    l: CsrMatrix,
    points: &[Point3],
    border: &[bool],
    neighbours: &(dyn Fn(usize) -> Vec<u32> + Sync),
) -> (CsrMatrix, usize) {
    let n = l.rows();
    let rows: Vec<(Vec<(u32, f64)>, bool)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (cols, vals) = l.row(i);
            let keep = || (cols.iter().copied().zip(vals.iter().copied()).collect(), false);
            if !border[i] {
                return keep();
            }
            let along: Vec<u32> =
                neighbours(i).into_iter().filter(|&j| j as usize != i && border[j as usize]).collect();
            if along.len() < 2 {
                return keep();
            }
            let w: Vec<f64> = along.iter().map(|&j| 1.0 / (points[j as usize] - points[i]).length()).collect();
            let total: f64 = w.iter().sum();
            if !(total.is_finite() && total > 0.0) {
                return keep();
            }
            let mut row: Vec<(u32, f64)> = along.iter().zip(&w).map(|(&j, &wj)| (j, -wj / total)).collect();
            row.push((i as u32, 1.0));
            (row, true)
        })
        .collect();
    let replaced = rows.iter().filter(|r| r.1).count();
    (CsrMatrix::from_rows(n, rows.into_iter().map(|r| r.0)).expect("columns are in range"), replaced)
}

/// The points on the border of an open cloud: the opening-angle criterion (ALGORITHMS.md §5.1)
/// on each point's [`BORDER_NEIGHBOURS`] nearest neighbours projected onto their best-fit plane:
/// a point whose neighbours leave an angular gap wider than [`BORDER_GAP`] around it is on the
/// border. (With 24 neighbours an interior point leaves such a gap with probability about 1e-4
/// even under uniformly random angles; with 10 and a right angle it was one point in five on a
/// noisy sphere.)
fn opening_angle_border(points: &[Point3], nb: &neighbourhood::Neighbourhoods) -> Vec<bool> {
    (0..points.len())
        .into_par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |angles: &mut Vec<f64>, i| {
            let p = points[i];
            let neighbours = nb.of(i);
            if neighbours.len() < 3 {
                return false;
            }
            let cov = super::frames::scatter(
                std::iter::once(p).chain(neighbours.iter().map(|&j| points[j as usize])).map(|q| q.to_array()),
            );
            let e = crate::linalg::symmetric_eigen3(cov);
            let (u, v) = (e.vectors[2], e.vectors[1]);
            angles.clear();
            angles.extend(neighbours.iter().map(|&j| {
                let d = points[j as usize] - p;
                d.dot(v).atan2(d.dot(u))
            }));
            angles.sort_by(f64::total_cmp);
            let wrap = angles[0] + std::f64::consts::TAU - angles[angles.len() - 1];
            let gap = angles.windows(2).map(|w| w[1] - w[0]).fold(wrap, f64::max);
            gap > BORDER_GAP
        })
        .collect()
}

/// Angular gap (radians) above which a cloud point counts as on the border: 5π/6 (a point on a
/// straight border leaves about π).
pub const BORDER_GAP: f64 = 5.0 * std::f64::consts::PI / 6.0;

/// Neighbours of the border test.
pub const BORDER_NEIGHBOURS: usize = 24;

/// The Laplacian of a triangle mesh (module docs); `fixed_boundary` holds the boundary
/// vertices.
///
/// # Errors
/// [`SmoothError::Laplacian`] for an invalid mesh, one whose 1-rings are not manifold or
/// consistently oriented (mean value, cotangent), or a degenerate stencil (naming the vertex).
pub fn mesh_laplacian(mesh: &TriMesh, kind: WeightKind, fixed_boundary: bool) -> Result<SmoothingGraph, SmoothError> {
    let topology =
        MeshTopology::new(mesh).map_err(|e| SmoothError::Laplacian(crate::laplacian::LaplacianError::Mesh(e)))?;
    let stencils = if kind.needs_order() {
        Stencils::mesh_one_rings(mesh).map_err(SmoothError::Laplacian)?
    } else {
        let graph = CsrGraph::from_edges(mesh.vertices.len(), topology.edges()).expect("edges are in range");
        Stencils::from_graph(&graph)
    };
    let (laplacian, negative_weights) = normalized(&mesh.vertices, &stencils, kind)?;
    // Boundary vertices: a curve row along their boundary loop (chord-ratio weights).
    let loops = crate::mesh::boundary_loops(mesh)
        .map_err(|e| SmoothError::Laplacian(crate::laplacian::LaplacianError::Mesh(e)))?;
    let mut along = vec![None; mesh.vertices.len()];
    for l in &loops {
        let v = &l.indices;
        let m = v.len();
        if m >= 3 {
            for k in 0..m {
                along[v[k] as usize] = Some((v[(k + m - 1) % m], v[(k + 1) % m]));
            }
        }
    }
    let laplacian = if along.iter().any(Option::is_some) {
        let rows: Vec<Vec<(u32, f64)>> = (0..mesh.vertices.len())
            .map(|i| match along[i] {
                Some((a, b)) => {
                    let p = mesh.vertices[i];
                    let (ha, hb) = ((mesh.vertices[a as usize] - p).length(), (mesh.vertices[b as usize] - p).length());
                    if ha > 0.0 && hb > 0.0 && a != b {
                        vec![(i as u32, 1.0), (a, -hb / (ha + hb)), (b, -ha / (ha + hb))]
                    } else {
                        Vec::new()
                    }
                }
                None => {
                    let (c, v) = laplacian.row(i);
                    c.iter().copied().zip(v.iter().copied()).collect()
                }
            })
            .collect();
        CsrMatrix::from_rows(mesh.vertices.len(), rows).expect("columns are in range")
    } else {
        laplacian
    };
    let mut fixed = Vec::new();
    if fixed_boundary {
        for e in 0..topology.num_edges() {
            if topology.is_boundary_edge(e) {
                fixed.extend(topology.edge(e));
            }
        }
        fixed.sort_unstable();
        fixed.dedup();
    }
    Ok(SmoothingGraph {
        laplacian,
        fixed,
        shape_dim: 2,
        vertices: None,
        vertex_of: None,
        weights: None,
        negative_weights,
        unsmoothed: 0,
    })
}

/// Removes the rows of the points in `drop` (they keep no smoothing term).
fn without_rows(l: CsrMatrix, drop: &[bool]) -> CsrMatrix {
    let n = l.rows();
    let rows: Vec<Vec<(u32, f64)>> = (0..n)
        .into_par_iter()
        .map(|i| {
            if drop[i] {
                Vec::new()
            } else {
                let (c, v) = l.row(i);
                c.iter().copied().zip(v.iter().copied()).collect()
            }
        })
        .collect();
    CsrMatrix::from_rows(l.cols, rows).expect("columns are in range")
}

/// The Laplacian of polylines or a curve network on `points` (module docs).
///
/// # Errors
/// [`SmoothError::Laplacian`] for an index out of range or two consecutive vertices at the same
/// position (a reciprocal weight at distance 0).
pub fn polyline_laplacian(
    points: &[Point3],
    polylines: &[Polyline],
    kind: WeightKind,
    junctions: Junctions,
) -> Result<SmoothingGraph, SmoothError> {
    let stencils = Stencils::from_polylines(points.len(), polylines).map_err(SmoothError::Laplacian)?;
    let (l, negative_weights) = normalized(points, &stencils, kind)?;
    let degree = |i: usize| stencils.of(i).len();
    let ends: Vec<bool> = (0..points.len()).map(|i| degree(i) == 1).collect();
    let fixed: Vec<u32> = match junctions {
        Junctions::Fixed => (0..points.len()).filter(|&i| degree(i) >= 3).map(|i| i as u32).collect(),
        Junctions::Shared => Vec::new(),
    };
    Ok(SmoothingGraph {
        laplacian: without_rows(l, &ends),
        fixed,
        shape_dim: 1,
        vertices: None,
        vertex_of: None,
        weights: None,
        negative_weights,
        unsmoothed: ends.iter().filter(|&&e| e).count(),
    })
}

/// The Laplacian of a 1D signal of `n` samples: second differences on the path graph, the two
/// end rows dropped (the Whittaker–Henderson smoother; module docs).
pub fn signal_laplacian(n: usize) -> SmoothingGraph {
    let points: Vec<Point3> = (0..n).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    let (l, _) = normalized(&points, &Stencils::path(n), WeightKind::Uniform).expect("a path graph has weights");
    let ends: Vec<bool> = (0..n).map(|i| i == 0 || i + 1 == n).collect();
    SmoothingGraph {
        laplacian: without_rows(l, &ends),
        fixed: Vec::new(),
        shape_dim: 0,
        vertices: None,
        vertex_of: None,
        weights: None,
        negative_weights: 0,
        unsmoothed: ends.iter().filter(|&&e| e).count().min(n),
    }
}

impl SmoothingGraph {
    /// Holds the input points `fixed` (besides the graph's own fixed points): a cloud's
    /// duplicate holds its graph vertex, so every copy of it.
    ///
    /// # Errors
    /// [`SmoothError::FixedOutOfRange`] for an index that is not an input point (of `points`).
    pub fn hold_input_points(&mut self, fixed: &[u32], points: usize) -> Result<(), SmoothError> {
        if let Some(&index) = fixed.iter().find(|&&i| i as usize >= points) {
            return Err(SmoothError::FixedOutOfRange { index, points });
        }
        self.fixed.extend(fixed.iter().map(|&i| self.vertex_of.as_ref().map_or(i, |of| of[i as usize])));
        self.fixed.sort_unstable();
        self.fixed.dedup();
        Ok(())
    }

    /// Gives the input points the data weights `ω_i`: a cloud's copies merged into one graph
    /// vertex weigh `√Σ ω_i²` together (the same data term as the copies apart; unit weights
    /// give the multiplicity weights the graph starts with).
    ///
    /// # Errors
    /// [`SmoothError::LengthMismatch`] unless there is one weight per input point (`points`);
    /// [`SmoothError::BadWeight`] for a weight that is not positive and finite, or whose square
    /// is not.
    pub fn weigh_input_points(&mut self, weights: &[f64], points: usize) -> Result<(), SmoothError> {
        if weights.len() != points {
            return Err(SmoothError::LengthMismatch { what: "data weights", expected: points, found: weights.len() });
        }
        if let Some((point, &weight)) =
            weights.iter().enumerate().find(|(_, &w)| !(w > 0.0 && w.is_finite() && (w * w).is_finite() && w * w > 0.0))
        {
            return Err(SmoothError::BadWeight { point, weight });
        }
        self.weights = Some(match &self.vertex_of {
            None => weights.to_vec(),
            Some(of) => {
                let mut w2 = vec![0.0; self.laplacian.rows()];
                for (&v, &wi) in of.iter().zip(weights) {
                    w2[v as usize] += wi * wi;
                }
                w2.into_iter().map(f64::sqrt).collect()
            }
        });
        Ok(())
    }

    /// The number of the `points` input points the graph holds fixed (every copy of a fixed
    /// duplicate).
    pub fn held_input_points(&self, points: usize) -> usize {
        let mut held = vec![false; self.laplacian.rows()];
        for &v in &self.fixed {
            held[v as usize] = true;
        }
        match &self.vertex_of {
            None => held.iter().filter(|&&h| h).count(),
            Some(of) => of.iter().take(points).filter(|&&v| held[v as usize]).count(),
        }
    }

    /// `data` (`s` columns over the input points) restricted to the graph's vertices.
    pub fn restrict(&self, data: &[Vec<f64>]) -> Vec<Vec<f64>> {
        match &self.vertices {
            None => data.to_vec(),
            Some(v) => data.iter().map(|c| v.iter().map(|&i| c[i as usize]).collect()).collect(),
        }
    }

    /// Results over the graph's vertices expanded to every input point.
    pub fn expand(&self, x: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        match &self.vertex_of {
            None => x,
            Some(of) => x.iter().map(|c| of.iter().map(|&v| c[v as usize]).collect()).collect(),
        }
    }

    /// The [`SmoothParams`] of smoothing on this graph within `budget`: its shape dimension,
    /// data weights (copies merged) and fixed points, the default solver and λ search.
    pub fn smooth_params(&self, budget: Budget) -> SmoothParams {
        SmoothParams {
            budget,
            shape_dim: self.shape_dim,
            options: TikhonovOptions {
                weights: self.weights.clone(),
                fixed: FixedPoints { indices: self.fixed.clone(), values: None },
                ..Default::default()
            },
            ..Default::default()
        }
    }
}

/// Coordinates as `s = 3` columns.
pub fn columns(points: &[Point3]) -> Vec<Vec<f64>> {
    vec![
        points.iter().map(|p| p.x).collect(),
        points.iter().map(|p| p.y).collect(),
        points.iter().map(|p| p.z).collect(),
    ]
}

/// Points from `s = 3` columns.
pub fn points_of(columns: &[Vec<f64>]) -> Vec<Point3> {
    (0..columns[0].len()).map(|i| Point3::new(columns[0][i], columns[1][i], columns[2][i])).collect()
}
