//! Sparse direct solvers: Cholesky `A = L Lᵀ` for symmetric positive definite matrices, with a
//! symbolic factor (fill-reducing AMD ordering, elimination tree, supernodes) that is computed
//! once and reused for every matrix of the same pattern, and LU with partial pivoting and a
//! COLAMD column ordering for general square matrices (ALGORITHMS.md §2.6, §3.5, §6.4, §9.6).
//!
//! faer 0.24 does the factorizations; this file is the only place that names its types, so a
//! faer upgrade (every 0.x minor breaks its API) touches nothing else.
//!
//! Choices:
//! * Matrices come in as [`CsrMatrix`] and are never copied: the CSR arrays of `A` are the CSC
//!   arrays of `Aᵀ`. Cholesky reads the lower triangle of that CSC form, which for a symmetric `A`
//!   is `A`'s. LU factors `Aᵀ` and answers `A x = b` with the transposed solve.
//! * Indices are `u32` (half the memory of `usize` in the factors); more than `u32::MAX` stored
//!   entries is an error, not a truncation.
//! * A factorization of a singular or indefinite matrix is an error naming what failed. Every
//!   solve ends with up to [`REFINEMENT_STEPS`] steps of iterative refinement against the true
//!   `A` (cheap: one product and one pair of triangular solves each), so a nearly symmetric `A`
//!   factored through its lower triangle still gets the residual of `A` itself, and the final
//!   relative residual is measured, not assumed.
//! * faer parallelizes the numeric factorization over the current rayon pool; its kernels
//!   assign every output block to one thread with a fixed summation order, so the result does
//!   not depend on the thread count (tested bitwise).

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::CsrMatrix;

/// The fill-reducing ordering of a Cholesky factor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FillOrdering {
    /// Approximate minimum degree (the default): good for any pattern, but its cost grows
    /// with the disorder of the numbering (seconds at a million unknowns).
    #[default]
    Amd,
    /// The matrix's own numbering, for callers who numbered the unknowns well themselves (a
    /// curve numbered along itself is banded: no fill beyond the band, and no ordering cost).
    Natural,
}

/// Iterative refinement steps after a direct solve at most.
pub const REFINEMENT_STEPS: usize = 3;

/// Backward error below which refinement stops: a few units of round-off.
const REFINED_ENOUGH: f64 = 4.0 * f64::EPSILON;

/// Why a direct factorization failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DirectError {
    /// The matrix is not square.
    #[error("the matrix is {rows} x {cols}, not square")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// More stored entries than 32-bit indices address.
    #[error("{nonzeros} stored entries are more than the solver's 32-bit indices address")]
    TooLarge {
        /// Stored entries.
        nonzeros: usize,
    },
    /// A stored value is NaN or infinite.
    #[error("row {row} holds a non-finite value")]
    NonFinite {
        /// The row.
        row: usize,
    },
    /// The matrix given to a symbolic factor has another sparsity pattern.
    #[error("the matrix does not have the sparsity pattern the symbolic factor was computed for")]
    PatternMismatch,
    /// Cholesky met a non-positive pivot: the matrix is not positive definite.
    #[error("the matrix is not positive definite (Cholesky pivot {pivot} is not positive)")]
    NotPositiveDefinite {
        /// The pivot (in the fill-reducing order).
        pivot: usize,
    },
    /// LU found no usable pivot: the matrix is singular.
    #[error("the matrix is singular (no nonzero pivot at elimination step {step})")]
    Singular {
        /// The elimination step.
        step: usize,
    },
    /// The factor does not fit in memory.
    #[error("the factorization ran out of memory")]
    OutOfMemory,
}

impl From<faer::sparse::FaerError> for DirectError {
    fn from(_: faer::sparse::FaerError) -> Self {
        // faer's only failures here are allocation failures and index overflow.
        DirectError::OutOfMemory
    }
}

/// The CSC column pointers (`u32`) of `Aᵀ`, that is `A`'s row offsets, after checking that `A`
/// is square, finite and addressable with `u32`.
fn column_pointers(a: &CsrMatrix) -> Result<Vec<u32>, DirectError> {
    let n = a.rows();
    if a.cols != n {
        return Err(DirectError::NotSquare { rows: n, cols: a.cols });
    }
    if a.nnz() >= u32::MAX as usize {
        return Err(DirectError::TooLarge { nonzeros: a.nnz() });
    }
    if let Some(row) = (0..n).find(|&i| !a.row(i).1.iter().all(|v| v.is_finite())) {
        return Err(DirectError::NonFinite { row });
    }
    Ok(a.offsets.iter().map(|&o| o as u32).collect())
}

fn pattern<'a>(n: usize, col_ptr: &'a [u32], a: &'a CsrMatrix) -> SymbolicSparseColMatRef<'a, u32> {
    SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, &a.indices)
}

/// Solves in place for every right-hand side, then refines each against `a` while its backward
/// error `‖r‖∞ / (‖A‖∞ ‖x‖∞ + ‖b‖∞)` is above [`REFINED_ENOUGH`] and shrinking. A backward-stable
/// factorization of `a` itself usually needs no step; the nearly symmetric matrices that
/// Cholesky reads through their lower triangle need one or two.
fn solve_refined(a: &CsrMatrix, rhs: &[&[f64]], solve: impl Fn(&mut [f64], usize)) -> Vec<Vec<f64>> {
    let n = a.rows();
    let k = rhs.len();
    if n == 0 {
        return vec![Vec::new(); k];
    }
    let mut x: Vec<f64> = rhs.iter().flat_map(|b| b.iter().copied()).collect();
    solve(&mut x, k);
    let mut columns: Vec<Vec<f64>> = x.chunks(n).map(<[f64]>::to_vec).collect();
    let a_norm = a.norm_inf();
    let backward = |x: &[f64], b: &[f64]| -> (Vec<f64>, f64) {
        let r = super::krylov::residual(a, x, b);
        let e = super::sparse::backward_error(a_norm, x, b, &r);
        (r, e)
    };
    for (c, b) in rhs.iter().enumerate() {
        let (mut r, mut error) = backward(&columns[c], b);
        for _ in 0..REFINEMENT_STEPS {
            if error.is_nan() || error <= REFINED_ENOUGH {
                break;
            }
            solve(&mut r, 1);
            let candidate: Vec<f64> = columns[c].iter().zip(&r).map(|(xi, di)| xi + di).collect();
            let (next_r, next_error) = backward(&candidate, b);
            if next_error.is_nan() || next_error >= error {
                break;
            }
            (columns[c], r, error) = (candidate, next_r, next_error);
        }
    }
    columns
}

/// The symbolic Cholesky factor of a sparsity pattern: the AMD ordering, the elimination tree
/// and the supernodes. Compute it once and [`CholeskySymbolic::factor`] every matrix with that
/// pattern (chapter 9's λ sweeps, the two coordinates of a map).
#[derive(Clone, Debug)]
pub struct CholeskySymbolic {
    symbolic: Arc<SymbolicCholesky<u32>>,
    col_ptr: Vec<u32>,
    row_idx: Vec<u32>,
}

impl CholeskySymbolic {
    /// Analyses the pattern of the square matrix `a` (only the structure is read; the values must
    /// be finite).
    ///
    /// # Errors
    /// [`DirectError`] for a matrix that is not square, too large, non-finite or does not fit.
    pub fn analyse(a: &CsrMatrix) -> Result<Self, DirectError> {
        Self::analyse_with(a, FillOrdering::Amd)
    }

    /// [`CholeskySymbolic::analyse`] with the given fill-reducing ordering.
    ///
    /// # Errors
    /// As [`CholeskySymbolic::analyse`].
    pub fn analyse_with(a: &CsrMatrix, ordering: FillOrdering) -> Result<Self, DirectError> {
        let col_ptr = column_pointers(a)?;
        // The natural order goes in as an explicit identity permutation: faer's `Identity`
        // skips the symmetrization that reading one side of a fully stored matrix needs.
        let identity: Vec<u32> = match ordering {
            FillOrdering::Amd => Vec::new(),
            FillOrdering::Natural => (0..a.rows() as u32).collect(),
        };
        let ordering = match ordering {
            FillOrdering::Amd => SymmetricOrdering::Amd,
            FillOrdering::Natural => SymmetricOrdering::Custom(PermRef::new_checked(&identity, &identity, a.rows())),
        };
        let symbolic =
            factorize_symbolic_cholesky(pattern(a.rows(), &col_ptr, a), Side::Lower, ordering, Default::default())?;
        Ok(CholeskySymbolic { symbolic: Arc::new(symbolic), col_ptr, row_idx: a.indices.clone() })
    }

    /// Order of the matrix.
    pub fn dimension(&self) -> usize {
        self.col_ptr.len() - 1
    }

    /// Stored entries of the factor `L` (the numeric factor needs 8 bytes for each).
    pub fn factor_nonzeros(&self) -> usize {
        self.symbolic.len_val()
    }

    /// The numeric factor of `a`, which must have the analysed pattern.
    ///
    /// # Errors
    /// [`DirectError::PatternMismatch`], [`DirectError::NotPositiveDefinite`] (for a symmetric
    /// matrix that is indefinite or singular), or the errors of [`CholeskySymbolic::analyse`].
    pub fn factor(&self, a: &CsrMatrix) -> Result<Cholesky, DirectError> {
        let col_ptr = column_pointers(a)?;
        if col_ptr != self.col_ptr || a.indices != self.row_idx {
            return Err(DirectError::PatternMismatch);
        }
        let n = a.rows();
        let matrix = SparseColMatRef::new(pattern(n, &col_ptr, a), &a.values);
        let mut values = Vec::new();
        values.try_reserve_exact(self.symbolic.len_val()).map_err(|_| DirectError::OutOfMemory)?;
        values.resize(self.symbolic.len_val(), 0.0);
        let par = Par::rayon(0);
        let mut scratch =
            MemBuffer::try_new(self.symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
                .map_err(|_| DirectError::OutOfMemory)?;
        self.symbolic
            .factorize_numeric_llt(
                &mut values,
                matrix,
                Side::Lower,
                Default::default(),
                par,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|e| match e {
                faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
                    DirectError::NotPositiveDefinite { pivot: index }
                }
            })?;
        Ok(Cholesky { symbolic: self.symbolic.clone(), values, n })
    }
}

/// A numeric Cholesky factor `A = L Lᵀ` (in the fill-reducing order of its symbolic factor).
#[derive(Clone, Debug)]
pub struct Cholesky {
    symbolic: Arc<SymbolicCholesky<u32>>,
    values: Vec<f64>,
    n: usize,
}

impl Cholesky {
    /// Solves `A x = b` for every `b` in `rhs`, refining against `a` (the matrix that was
    /// factored, or one close to it).
    ///
    /// # Panics
    /// If a right-hand side or `a` has the wrong dimension (a caller bug).
    pub fn solve(&self, a: &CsrMatrix, rhs: &[&[f64]]) -> Vec<Vec<f64>> {
        assert!(a.rows() == self.n && rhs.iter().all(|b| b.len() == self.n), "dimensions");
        solve_refined(a, rhs, |x, k| {
            if self.n > 0 {
                let par = Par::rayon(0);
                let mut scratch = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(k, par));
                LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
                    Conj::No,
                    MatMut::from_column_major_slice_mut(x, self.n, k),
                    par,
                    MemStack::new(&mut scratch),
                );
            }
        })
    }
}

/// A sparse LU factorization with partial pivoting of a general square matrix.
#[derive(Clone, Debug)]
pub struct LuFactor {
    lu: Option<Lu<u32, f64>>,
    n: usize,
}

impl LuFactor {
    /// Factors `a` (COLAMD column ordering, partial pivoting).
    ///
    /// # Errors
    /// [`DirectError::Singular`] for a structurally or numerically singular matrix, and the
    /// input errors of [`CholeskySymbolic::analyse`].
    pub fn factor(a: &CsrMatrix) -> Result<Self, DirectError> {
        let col_ptr = column_pointers(a)?;
        let n = a.rows();
        if n == 0 {
            return Ok(LuFactor { lu: None, n });
        }
        let structure = pattern(n, &col_ptr, a);
        let symbolic = SymbolicLu::try_new(structure)?;
        let lu =
            Lu::try_new_with_symbolic(symbolic, SparseColMatRef::new(structure, &a.values)).map_err(|e| match e {
                faer::sparse::linalg::LuError::SymbolicSingular { index } => DirectError::Singular { step: index },
                faer::sparse::linalg::LuError::Generic(g) => g.into(),
            })?;
        let factor = LuFactor { lu: Some(lu), n };
        // Partial pivoting meets an exactly zero column of the Schur complement without failing
        // and leaves infinities in the factors: find out with a probe solve.
        let probe = vec![1.0; n];
        let x = factor.solve(a, &[&probe]);
        if let Some(step) = x[0].iter().position(|v| !v.is_finite()) {
            return Err(DirectError::Singular { step });
        }
        Ok(factor)
    }

    /// Solves `A x = b` for every `b` in `rhs`, refining against `a` (the factored matrix).
    ///
    /// # Panics
    /// If a right-hand side or `a` has the wrong dimension (a caller bug).
    pub fn solve(&self, a: &CsrMatrix, rhs: &[&[f64]]) -> Vec<Vec<f64>> {
        assert!(a.rows() == self.n && rhs.iter().all(|b| b.len() == self.n), "dimensions");
        solve_refined(a, rhs, |x, k| {
            if let Some(lu) = &self.lu {
                // `lu` factors Aᵀ (the CSR arrays of A read as CSC): A x = b is its transposed solve.
                lu.solve_transpose_in_place(MatMut::from_column_major_slice_mut(x, self.n, k));
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 2D grid Laplacian (5-point stencil) with Dirichlet boundary, `m × m` unknowns, plus
    /// `shift` on the diagonal.
    fn grid(m: usize, shift: f64) -> CsrMatrix {
        let id = |x: usize, y: usize| (y * m + x) as u32;
        let rows = (0..m * m).map(|i| {
            let (x, y) = (i % m, i / m);
            let mut r = vec![(i as u32, 4.0 + shift)];
            if x > 0 {
                r.push((id(x - 1, y), -1.0));
            }
            if x + 1 < m {
                r.push((id(x + 1, y), -1.0));
            }
            if y > 0 {
                r.push((id(x, y - 1), -1.0));
            }
            if y + 1 < m {
                r.push((id(x, y + 1), -1.0));
            }
            r
        });
        CsrMatrix::from_rows(m * m, rows.collect::<Vec<_>>()).unwrap()
    }

    fn relative_residual(a: &CsrMatrix, x: &[f64], b: &[f64]) -> f64 {
        super::super::krylov::norm(&super::super::krylov::residual(a, x, b)) / super::super::krylov::norm(b)
    }

    #[test]
    fn cholesky_solves_and_reuses_its_symbolic_factor() {
        let a = grid(30, 0.0);
        let b: Vec<f64> = (0..900).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        let symbolic = CholeskySymbolic::analyse(&a).unwrap();
        assert_eq!(symbolic.dimension(), 900);
        assert!(symbolic.factor_nonzeros() >= (a.nnz() + 900) / 2);
        let x = symbolic.factor(&a).unwrap().solve(&a, &[&b]);
        assert!(relative_residual(&a, &x[0], &b) < 1e-13);
        // Same pattern, other values: the symbolic factor is reused.
        let a2 = grid(30, 0.5);
        let x2 = symbolic.factor(&a2).unwrap().solve(&a2, &[&b, &x[0]]);
        assert!(relative_residual(&a2, &x2[0], &b) < 1e-13);
        assert!(relative_residual(&a2, &x2[1], &x[0]) < 1e-13);
        // Another pattern is refused.
        assert_eq!(symbolic.factor(&grid(29, 0.0)).unwrap_err(), DirectError::PatternMismatch);
    }

    #[test]
    fn natural_ordering_gives_the_same_solution() {
        let a = grid(20, 0.0);
        let b: Vec<f64> = (0..400).map(|i| (i as f64 * 0.1).sin()).collect();
        let amd = CholeskySymbolic::analyse(&a).unwrap().factor(&a).unwrap().solve(&a, &[&b]);
        let natural = CholeskySymbolic::analyse_with(&a, FillOrdering::Natural).unwrap();
        let x = natural.factor(&a).unwrap().solve(&a, &[&b]);
        assert!(relative_residual(&a, &x[0], &b) < 1e-13);
        let diff = x[0].iter().zip(&amd[0]).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(diff < 1e-12, "{diff:e}");
    }

    #[test]
    fn cholesky_refuses_an_indefinite_matrix() {
        let a = grid(10, -6.0);
        let e = CholeskySymbolic::analyse(&a).unwrap().factor(&a).unwrap_err();
        assert!(matches!(e, DirectError::NotPositiveDefinite { .. }), "{e:?}");
    }

    #[test]
    fn lu_solves_a_nonsymmetric_system() {
        // Row-normalized grid Laplacian with an upwind term: nonsymmetric, diagonally dominant.
        let base = grid(25, 0.1);
        let rows = (0..base.rows()).map(|i| {
            let (c, v) = base.row(i);
            c.iter().zip(v).map(|(&j, &x)| (j, if (j as usize) == i + 1 { 1.5 * x } else { x })).collect::<Vec<_>>()
        });
        let a = CsrMatrix::from_rows(625, rows.collect::<Vec<_>>()).unwrap();
        assert!(!a.is_symmetric());
        let b: Vec<f64> = (0..625).map(|i| (i as f64 * 0.37).sin()).collect();
        let x = LuFactor::factor(&a).unwrap().solve(&a, &[&b]);
        assert!(relative_residual(&a, &x[0], &b) < 1e-13);
    }

    #[test]
    fn lu_reports_singular_matrices() {
        // Structurally singular: an empty row.
        let a = CsrMatrix::from_rows(3, vec![vec![(0, 1.0)], vec![], vec![(2, 1.0)]]).unwrap();
        assert!(matches!(LuFactor::factor(&a), Err(DirectError::Singular { .. })));
        // Numerically singular: two equal rows.
        let a =
            CsrMatrix::from_rows(3, vec![vec![(0, 1.0), (1, 2.0)], vec![(0, 1.0), (1, 2.0)], vec![(2, 1.0)]]).unwrap();
        assert!(matches!(LuFactor::factor(&a), Err(DirectError::Singular { .. })), "{:?}", LuFactor::factor(&a));
        let nan = CsrMatrix::from_rows(1, vec![vec![(0, f64::NAN)]]).unwrap();
        assert_eq!(LuFactor::factor(&nan).unwrap_err(), DirectError::NonFinite { row: 0 });
        let wide = CsrMatrix::from_rows(2, vec![vec![(1, 1.0)]]).unwrap();
        assert_eq!(LuFactor::factor(&wide).unwrap_err(), DirectError::NotSquare { rows: 1, cols: 2 });
    }

    #[test]
    fn factors_do_not_depend_on_the_thread_count() {
        let a = grid(60, 0.0);
        let b: Vec<f64> = (0..3600).map(|i| (i as f64).cos()).collect();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let c = CholeskySymbolic::analyse(&a).unwrap().factor(&a).unwrap().solve(&a, &[&b]);
                let l = LuFactor::factor(&a).unwrap().solve(&a, &[&b]);
                (c, l)
            })
        };
        assert_eq!(run(1), run(3));
    }
}
