//! Discrete Laplacians (thesis chapter 3; ALGORITHMS.md §3.1–§3.2): the weights of a point's
//! stencil and the generalized Laplacian matrix they make. This module builds matrices and never
//! solves; solving is `linalg`'s.
//!
//! * [`weights`]: the five weight kinds on one stencil ([`WeightKind`], [`stencil_weights`]), with
//!   their signs and which of them reproduce linear functions.
//! * [`stencils`]: where the stencils come from ([`Stencils`]): mesh 1-rings in cyclic order,
//!   Delaunay neighbourhoods of a point cloud (rings; closed unless the fan is open), or plain
//!   neighbourhoods such as the kNN (unordered: only the uniform and reciprocal weights apply).
//! * [`laplacian`] assembles, for every point `i` with stencil weights `w_ij`, either the
//!   unnormalized matrix `L^u` (`L^u_ii = Σ_j w_ij`, `L^u_ij = −w_ij`; with uniform weights on a
//!   symmetric graph the combinatorial Laplacian `D − A`) or the row-normalized `L = D⁻¹ L^u`
//!   (`L_ii = 1`, `L_ij = −w_ij / Σ_k w_ik`, rows summing to 0: `x_i − Σ_j λ_ij x_j`, the form of
//!   convex combination maps and of chapter 9's `L(n)`).
//!
//! Cotangent weights can be negative (next to obtuse angles); the result counts them, and the
//! convex-combination stages refuse them unless forced. A point without neighbours gets an
//! all-zero row (it is left alone by smoothing; a convex combination map needs it fixed).

pub mod stencils;
pub mod weights;

use rayon::prelude::*;

pub use stencils::Stencils;
pub use weights::{stencil_weights, StencilError, WeightKind};

use crate::linalg::CsrMatrix;
use crate::mesh::MeshError;
use crate::types::Point3;

/// Which form of the Laplacian to build (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Normalization {
    /// `L^u`: diagonal `Σ_j w_ij`, off-diagonal `−w_ij`.
    Unnormalized,
    /// `L = D⁻¹ L^u`: diagonal 1, off-diagonal `−w_ij / Σ_k w_ik`.
    RowNormalized,
}

/// Why a Laplacian could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LaplacianError {
    /// Stencils and points differ in number.
    #[error("{points} points but {stencils} stencils")]
    LengthMismatch {
        /// Number of points.
        points: usize,
        /// Number of stencils.
        stencils: usize,
    },
    /// A stencil names a point that does not exist.
    #[error("point {point} has neighbour {neighbour}, but there are only {points} points")]
    NeighbourOutOfRange {
        /// The point.
        point: usize,
        /// The bad index.
        neighbour: u32,
        /// Number of points.
        points: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinite {
        /// The point.
        point: usize,
    },
    /// The weight kind needs rings in cyclic order, but the stencils are unordered.
    #[error("{} weights need neighbours in cyclic order (mesh 1-rings or Delaunay neighbourhoods), not an unordered neighbourhood", kind.name())]
    NeedsOrder {
        /// The requested kind.
        kind: WeightKind,
    },
    /// The weights of one point's stencil are undefined.
    #[error("point {point}: {source}")]
    Stencil {
        /// The point.
        point: usize,
        /// What is wrong with its stencil (positions are within the stencil).
        source: StencilError,
    },
    /// The weights of a point sum to zero or less, so the row cannot be normalized.
    #[error("the weights of point {point} sum to {sum}, so its row cannot be normalized")]
    NonPositiveSum {
        /// The point.
        point: usize,
        /// The sum.
        sum: f64,
    },
    /// The mesh is invalid.
    #[error("mesh: {0}")]
    Mesh(MeshError),
    /// Triangles on both sides of some edges are oriented oppositely.
    #[error("the mesh is not consistently oriented: {edges} edges are used in the same direction by both their triangles (reorient it first)")]
    InconsistentOrientation {
        /// Number of such edges.
        edges: usize,
    },
    /// A mesh vertex whose faces do not form a single consistently oriented fan.
    #[error("vertex {vertex} is not manifold (its faces do not form one consistently oriented fan)")]
    NonManifoldVertex {
        /// The vertex.
        vertex: usize,
    },
}

/// A generalized Laplacian matrix with what was found while building it.
#[derive(Clone, Debug, PartialEq)]
pub struct Laplacian {
    /// The `n × n` matrix, diagonal entries stored in every non-empty row.
    pub matrix: CsrMatrix,
    /// The weight kind used.
    pub kind: WeightKind,
    /// The form built.
    pub normalization: Normalization,
    /// Number of negative off-diagonal weights (only cotangent weights produce them).
    pub negative_weights: usize,
    /// Points without neighbours (all-zero rows).
    pub empty_rows: usize,
}

/// The generalized Laplacian of `points` over `stencils` with `kind` weights (module docs).
/// Rows are computed in parallel; the result does not depend on the thread count.
///
/// # Errors
/// [`LaplacianError`] for inconsistent input, an ordered kind on unordered stencils, a stencil
/// whose weights are undefined (naming the point and the neighbour or triangle), or, when
/// normalizing, a row whose weights do not sum to a positive value.
///
/// # Example
/// ```
/// use pointweave::laplacian::{laplacian, Normalization, Stencils, WeightKind};
/// use pointweave::{Point3, TriMesh};
/// // A square split into four triangles around its centre (vertex 4).
/// let v = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
/// let mesh = TriMesh {
///     vertices: v.iter().map(|p| Point3::new(p[0], p[1], 0.0)).collect(),
///     triangles: vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
/// };
/// let rings = Stencils::mesh_one_rings(&mesh).unwrap();
/// let l = laplacian(&mesh.vertices, &rings, WeightKind::MeanValue, Normalization::RowNormalized).unwrap();
/// // The centre is the average of the four corners: row 4 is (−¼, −¼, −¼, −¼, 1).
/// assert!((l.matrix.get(4, 0) + 0.25).abs() < 1e-15 && l.matrix.get(4, 4) == 1.0);
/// ```
pub fn laplacian(
    points: &[Point3],
    stencils: &Stencils,
    kind: WeightKind,
    normalization: Normalization,
) -> Result<Laplacian, LaplacianError> {
    laplacian_rows(points, stencils, kind, normalization, &vec![true; points.len()])
}

/// [`laplacian`] with only the rows of the points where `wanted` is `true`; the other rows are
/// empty (and not counted in `empty_rows`). A convex combination map needs only the rows of its
/// free (interior) points, whose stencils may admit weights that the fixed points' do not (for
/// example shape-preserving weights, defined on closed rings only).
///
/// # Errors
/// As [`laplacian`], for the wanted rows; [`LaplacianError::LengthMismatch`] also when `wanted`
/// has the wrong length.
pub fn laplacian_rows(
    points: &[Point3],
    stencils: &Stencils,
    kind: WeightKind,
    normalization: Normalization,
    wanted: &[bool],
) -> Result<Laplacian, LaplacianError> {
    let n = points.len();
    stencils.check(n)?;
    if wanted.len() != n {
        return Err(LaplacianError::LengthMismatch { points: n, stencils: wanted.len() });
    }
    if let Some(point) = points.iter().position(|p| !p.is_finite()) {
        return Err(LaplacianError::NonFinite { point });
    }
    if kind.needs_order() && !stencils.ordered {
        return Err(LaplacianError::NeedsOrder { kind });
    }
    let scratch = || (Vec::<Point3>::new(), Vec::<f64>::new());
    let matrix = CsrMatrix::try_from_row_fn(n, n, scratch, |(ring, w), i, row| {
        let nb = stencils.of(i);
        if nb.is_empty() || !wanted[i] {
            return Ok(());
        }
        ring.clear();
        ring.extend(nb.iter().map(|&j| points[j as usize]));
        w.clear();
        stencil_weights(kind, points[i], ring, stencils.closed[i], w)
            .map_err(|source| LaplacianError::Stencil { point: i, source })?;
        let sum: f64 = w.iter().sum();
        let scale = match normalization {
            Normalization::Unnormalized => 1.0,
            Normalization::RowNormalized if sum > 0.0 && sum.is_finite() => 1.0 / sum,
            Normalization::RowNormalized => return Err(LaplacianError::NonPositiveSum { point: i, sum }),
        };
        let diagonal = match normalization {
            Normalization::Unnormalized => sum,
            Normalization::RowNormalized => 1.0,
        };
        row.extend(nb.iter().zip(w.iter()).map(|(&j, &wj)| (j, -wj * scale)));
        row.push((i as u32, diagonal));
        Ok(())
    })?
    .expect("columns were checked");
    // A stencil listing a neighbour twice gives one summed entry, as before.
    let negative_weights = (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let (cols, vals) = matrix.row(i);
            cols.iter().zip(vals).filter(|&(&j, &v)| j as usize != i && v > 0.0).count()
        })
        .sum();
    let empty_rows = (0..n).filter(|&i| wanted[i] && matrix.offsets[i] == matrix.offsets[i + 1]).count();
    Ok(Laplacian { matrix, kind, normalization, negative_weights, empty_rows })
}
