//! Convex combination maps (thesis chapter 3; ALGORITHMS.md §3.3–§3.6): fixed points (a
//! boundary loop on a convex border) and every free point the weighted average of its
//! neighbours, `u_i = Σ_j λ_ij u_j` with `λ_ij = w_ij / Σ_k w_ik`.
//!
//! * [`border`]: border maps (circle or square; uniform, chord-length or centripetal spacing).
//! * [`convex_combination_map`]: the interior solve, with the checks of §3.3 before it: every
//!   free point must be *boundary connected* (a directed path through the stencils to a fixed
//!   point; otherwise the matrix is singular, and the error names the smallest point that is
//!   not), and weights must be positive unless negative ones (cotangent) are explicitly allowed.
//!   The system `(I − W_II) U_I = W_IB U_B` is one matrix for both coordinates.
//! * [`curve`]: polygonal curve reconstruction, the 1D map (§3.6.2): unorganized points of an open
//!   curve in their order along it.
//! * [`flipped_triangles`]: the triangles of a mesh whose image is reversed or degenerate.
//! * [`disc`]: the whole pipeline for a disc mesh (checks, orientation, border, map, quality),
//!   as the CLI's `param` and the Python `parameterize` run it.
//!
//! The theorems the tests check (§3.4): the maximum principle (every free image in the convex
//! hull of the fixed ones); Floater's injectivity for meshes (positive weights, boundary onto a
//! convex polygon, no dividing edge: no flipped triangle); linear reproduction (a planar mesh
//! whose boundary is fixed at its own positions is reproduced by mean value, shape-preserving
//! and cotangent weights); and a component attached at two points collapsing onto a segment.
//!
//! Solver: `linalg::solve_sparse`, which chooses from the matrix and reports its choice. The
//! system is assembled from the *unnormalized* Laplacian rows `Σ_j w_ij (u_i − u_j) = 0` (the
//! same solution as the row-normalized form): with weights that are symmetric on a symmetric
//! stencil (uniform, reciprocal and cotangent weights on mesh 1-rings) the interior block is
//! then symmetric positive definite (an irreducibly diagonally dominant M-matrix for positive
//! weights; the Dirichlet stiffness matrix for cotangent weights) and gets a sparse Cholesky
//! factor, several times cheaper than the LU that the nonsymmetric mean-value and
//! shape-preserving systems need. One factorization serves both coordinates. Iterative solves
//! (when the factors would not fit in memory) start from the barycentre of the fixed images and
//! run to a relative residual of `1e-12`.

pub mod border;
pub mod curve;
pub mod disc;

use rayon::prelude::*;
use std::time::Instant;

pub use border::{border_positions, BorderError, BorderShape, Spacing};
pub use curve::{reconstruct_curve, CurveError, CurveOrder, CurveParams};
pub use disc::{map_disc_mesh, DiscMap, DiscMapError, DiscMapParams, Distortion};

use crate::laplacian::{laplacian_rows, LaplacianError, Normalization, Stencils, WeightKind};
use crate::linalg::{solve_sparse, CsrMatrix, IterativeParams, SolveError, SolverParams, SolverReport};
use crate::types::Point3;

/// Options of [`convex_combination_map`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvexMapParams {
    /// The weights. Default mean value (positive, linearly reproducing).
    pub weights: WeightKind,
    /// Accept negative weights (cotangent weights on obtuse triangles); the map is then no
    /// longer a convex combination and may fold. Default `false`: they are an error.
    pub allow_negative_weights: bool,
    /// The solver (default automatic; iterative solves to a relative residual of `1e-12`).
    pub solver: SolverParams,
}

impl Default for ConvexMapParams {
    fn default() -> Self {
        ConvexMapParams {
            weights: WeightKind::MeanValue,
            allow_negative_weights: false,
            solver: SolverParams {
                iterative: IterativeParams { tolerance: 1e-12, max_iterations: None },
                ..SolverParams::default()
            },
        }
    }
}

/// Why a convex combination map could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The weights or the matrix could not be built.
    #[error(transparent)]
    Laplacian(#[from] LaplacianError),
    /// Fixed indices and positions differ in number.
    #[error("{fixed} fixed points but {positions} positions")]
    FixedCount {
        /// Number of fixed indices.
        fixed: usize,
        /// Number of positions.
        positions: usize,
    },
    /// A fixed index is out of range or repeated.
    #[error("fixed entry {position} (point {point}) is out of range or repeated")]
    BadFixed {
        /// Position in the fixed list.
        position: usize,
        /// The point.
        point: u32,
    },
    /// A fixed position is NaN or infinite.
    #[error("fixed point {point} has a non-finite position")]
    NonFinitePosition {
        /// The point.
        point: u32,
    },
    /// A free point with no directed path to a fixed point: the system is singular.
    #[error(
        "point {point} is not boundary connected: no chain of neighbours leads from it to a fixed point ({count} such points)"
    )]
    NotBoundaryConnected {
        /// The smallest such point.
        point: usize,
        /// How many there are.
        count: usize,
    },
    /// Negative weights where a convex combination is required.
    #[error("{} weights are negative at point {point} ({count} negative weights in all); they do not give a convex combination (allow them explicitly to use them anyway)", kind.name())]
    NegativeWeights {
        /// The first point with a negative weight.
        point: usize,
        /// How many negative weights.
        count: usize,
        /// The weight kind.
        kind: WeightKind,
    },
    /// The linear solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// A convex combination map.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvexMap {
    /// Parameter position of every point (fixed points at their given positions).
    pub uv: Vec<[f64; 2]>,
    /// The linear solve: method, why, residual, times.
    pub solve: SolverReport,
    /// Time to build the weights and the system, seconds.
    pub assembly_seconds: f64,
    /// Negative weights used (only with `allow_negative_weights`).
    pub negative_weights: usize,
}

/// The convex combination map of `points` over `stencils` with the points `fixed[k]` at
/// `positions[k]` (module docs).
///
/// # Errors
/// [`ParamError`]: inconsistent fixed data, weights that cannot be built (naming the point), a
/// free point that is not boundary connected, negative weights unless allowed, or a solve that
/// does not converge.
pub fn convex_combination_map(
    points: &[Point3],
    stencils: &Stencils,
    fixed: &[u32],
    positions: &[[f64; 2]],
    params: &ConvexMapParams,
) -> Result<ConvexMap, ParamError> {
    let start = Instant::now();
    let n = points.len();
    let free = free_mask(n, fixed, positions)?;
    let l = laplacian_rows(points, stencils, params.weights, Normalization::Unnormalized, &free)?;
    if l.negative_weights > 0 && !params.allow_negative_weights {
        let point = (0..n)
            .find(|&i| {
                let (cols, vals) = l.matrix.row(i);
                cols.iter().zip(vals).any(|(&j, &v)| j as usize != i && v > 0.0)
            })
            .unwrap_or(0);
        return Err(ParamError::NegativeWeights { point, count: l.negative_weights, kind: params.weights });
    }
    let weights_seconds = start.elapsed().as_secs_f64();
    let mut map = convex_combination_map_from_rows(&l.matrix, fixed, positions, &params.solver)?;
    map.assembly_seconds += weights_seconds;
    map.negative_weights = l.negative_weights;
    Ok(map)
}

/// Which points are free (not in `fixed`), after checking the fixed data.
fn free_mask(n: usize, fixed: &[u32], positions: &[[f64; 2]]) -> Result<Vec<bool>, ParamError> {
    if fixed.len() != positions.len() {
        return Err(ParamError::FixedCount { fixed: fixed.len(), positions: positions.len() });
    }
    let mut free = vec![true; n];
    for (k, &p) in fixed.iter().enumerate() {
        if p as usize >= n || !free[p as usize] {
            return Err(ParamError::BadFixed { position: k, point: p });
        }
        if !positions[k].iter().all(|c| c.is_finite()) {
            return Err(ParamError::NonFinitePosition { point: p });
        }
        free[p as usize] = false;
    }
    Ok(free)
}

/// The convex combination map for weights assembled by the caller: `rows` is the `n × n`
/// unnormalized Laplacian (row `i` of a free point holds `Σ_j w_ij` on the diagonal and `−w_ij`
/// at each neighbour `j`; the rows of fixed points are ignored), as `laplacian_rows` builds it.
/// The meshless triangulation uses it with weights computed on projected stars. A free point
/// must reach a fixed one through the nonzero entries (boundary connected).
///
/// # Errors
/// As [`convex_combination_map`], without the weight errors: inconsistent fixed data, a free row
/// whose diagonal is not positive (`LaplacianError::NonPositiveSum`), a free point that is not
/// boundary connected, or a failed solve.
pub fn convex_combination_map_from_rows(
    rows: &CsrMatrix,
    fixed: &[u32],
    positions: &[[f64; 2]],
    solver: &SolverParams,
) -> Result<ConvexMap, ParamError> {
    convex_combination_map_from_rows_in_order(rows, fixed, positions, solver, None)
}

/// [`convex_combination_map_from_rows`] with the unknowns numbered in the order of `order` (a
/// permutation of the points, e.g. `spatial::morton::order` of their positions) instead of the
/// points' own: the same map, but a numbering with spatial locality keeps an iterative solve's
/// reads of the vectors in cache. On the meshless system of a 1M-point disc in a random
/// numbering the multigrid solve took 13.2 s, in Morton order 6.1 s (`meshless_solvers`
/// bench); a direct solve reorders anyway. `None` is the points' order.
///
/// # Errors
/// As [`convex_combination_map_from_rows`].
///
/// # Panics
/// If `order` is not a permutation of the points (a caller bug).
pub fn convex_combination_map_from_rows_in_order(
    rows: &CsrMatrix,
    fixed: &[u32],
    positions: &[[f64; 2]],
    solver: &SolverParams,
    order: Option<&[u32]>,
) -> Result<ConvexMap, ParamError> {
    let start = Instant::now();
    let n = rows.rows();
    let free = free_mask(n, fixed, positions)?;
    let mut fixed_slot = vec![u32::MAX; n];
    for (k, &p) in fixed.iter().enumerate() {
        fixed_slot[p as usize] = k as u32;
    }
    let l = rows;
    // A free point whose weights do not sum to a positive value (possible with cotangent
    // weights) has no convex combination: the same error as the row normalization gives.
    if let Some(point) = (0..n).find(|&i| {
        free[i] && !l.row(i).0.is_empty() && {
            let d = l.get(i, i);
            d.is_nan() || d <= 0.0
        }
    }) {
        return Err(LaplacianError::NonPositiveSum { point, sum: l.get(point, point) }.into());
    }
    check_boundary_connected(l, &free)?;
    // Renumber the free points 0..m and split each row into the system and the right-hand side.
    let mut unknown = vec![u32::MAX; n];
    let mut free_points = Vec::new();
    if let Some(order) = order {
        assert_eq!(order.len(), n, "one entry per point");
    }
    let numbering: Box<dyn Iterator<Item = usize>> = match order {
        Some(order) => Box::new(order.iter().map(|&i| i as usize)),
        None => Box::new(0..n),
    };
    for i in numbering.filter(|&i| free[i]) {
        assert_eq!(unknown[i], u32::MAX, "a permutation");
        unknown[i] = free_points.len() as u32;
        free_points.push(i);
    }
    let m = free_points.len();
    let a = CsrMatrix::try_from_row_fn::<_, (), _>(
        m,
        m,
        || (),
        |_, r, row| {
            let (cols, vals) = l.row(free_points[r]);
            row.extend(
                cols.iter().zip(vals).filter(|&(&j, _)| free[j as usize]).map(|(&j, &v)| (unknown[j as usize], v)),
            );
            Ok(())
        },
    )
    .expect("the rows cannot fail")
    .expect("renumbered columns are in range");
    // Right-hand sides: minus the weighted fixed positions, summed in column order; both
    // coordinates in one pass over the rows.
    let sums: Vec<[f64; 2]> = free_points
        .par_iter()
        .with_min_len(4096)
        .map(|&i| {
            let (cols, vals) = l.row(i);
            cols.iter().zip(vals).filter(|&(&j, _)| !free[j as usize]).fold([0.0, 0.0], |acc, (&j, &v)| {
                let q = positions[fixed_slot[j as usize] as usize];
                [acc[0] - v * q[0], acc[1] - v * q[1]]
            })
        })
        .collect();
    let rhs: [Vec<f64>; 2] = [0, 1].map(|c| sums.iter().map(|s| s[c]).collect());
    let centre = positions.iter().fold([0.0, 0.0], |c, q| [c[0] + q[0], c[1] + q[1]]);
    let k = positions.len().max(1) as f64;
    let mut uv: Vec<[f64; 2]> = (0..n)
        .map(|i| if free[i] { [centre[0] / k, centre[1] / k] } else { positions[fixed_slot[i] as usize] })
        .collect();
    let assembly_seconds = start.elapsed().as_secs_f64();
    let x0: Vec<Vec<f64>> = (0..2).map(|c| vec![centre[c] / k; m]).collect();
    let solution = solve_sparse(&a, &[&rhs[0], &rhs[1]], Some(&[&x0[0], &x0[1]]), solver)?;
    for (c, x) in solution.x.iter().enumerate() {
        for (r, &i) in free_points.iter().enumerate() {
            uv[i][c] = x[r];
        }
    }
    Ok(ConvexMap { uv, solve: solution.report, assembly_seconds, negative_weights: 0 })
}

/// Reverse breadth-first search from the fixed points along the directed edges `i → j` of the
/// free rows (`j ≠ i` with a nonzero weight in row `i`): every free point must be reached.
fn check_boundary_connected(rows: &CsrMatrix, free: &[bool]) -> Result<(), ParamError> {
    let n = free.len();
    let neighbours = |i: usize| {
        let (cols, vals) = rows.row(i);
        let keep = free[i];
        cols.iter().zip(vals).filter(move |&(&j, &v)| keep && j as usize != i && v != 0.0).map(|(&j, _)| j)
    };
    // Reverse adjacency: for each j, the points i with j in their stencil.
    let mut count = vec![0usize; n + 1];
    for i in 0..n {
        for j in neighbours(i) {
            count[j as usize + 1] += 1;
        }
    }
    for j in 0..n {
        count[j + 1] += count[j];
    }
    let mut fill = count.clone();
    let mut reverse = vec![0u32; count[n]];
    for i in 0..n {
        for j in neighbours(i) {
            reverse[fill[j as usize]] = i as u32;
            fill[j as usize] += 1;
        }
    }
    let mut reached: Vec<bool> = free.iter().map(|&f| !f).collect();
    let mut queue: Vec<u32> = (0..n as u32).filter(|&i| !free[i as usize]).collect();
    while let Some(j) = queue.pop() {
        for &i in &reverse[count[j as usize]..count[j as usize + 1]] {
            if !reached[i as usize] {
                reached[i as usize] = true;
                queue.push(i);
            }
        }
    }
    let unreached: Vec<usize> = (0..n).filter(|&i| !reached[i]).collect();
    match unreached.first() {
        Some(&point) => Err(ParamError::NotBoundaryConnected { point, count: unreached.len() }),
        None => Ok(()),
    }
}

/// The number of triangles whose image under `uv` is clockwise or degenerate (signed area ≤ 0),
/// and the sum of the signed areas (equal to the border polygon's area when nothing folds).
pub fn flipped_triangles(uv: &[[f64; 2]], triangles: &[[u32; 3]]) -> (usize, f64) {
    let mut flipped = 0;
    let mut total = 0.0;
    for t in triangles {
        let [a, b, c] = t.map(|i| uv[i as usize]);
        let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
        total += area;
        if area <= 0.0 {
            flipped += 1;
        }
    }
    (flipped, total)
}
