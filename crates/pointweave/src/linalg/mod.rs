//! Dense and sparse linear algebra used by the stages (thesis §2.4.3, §3.5, §6.5, §9.7).
//!
//! * [`eigen3`]: closed-form eigen decomposition of symmetric 3x3 matrices, the kernel of PCA
//!   normals (one call per point, so it must be fast and robust for every input, including
//!   repeated eigenvalues, rank-deficient and zero matrices).
//! * [`sparse`]: CSR sparse matrices (plain data, parallel matrix–vector product), the form in
//!   which `laplacian` builds its matrices.
//! * [`krylov`]: Jacobi-preconditioned conjugate gradients (SPD) and BiCGSTAB (nonsymmetric),
//!   deterministic for any thread count, reporting iterations, residual and breakdowns.
//! * [`multigrid`]: smoothed-aggregation multigrid for the family `B + λM` (built once, a
//!   symmetric V-cycle per λ), the preconditioner of the smoothing chapter's large λ.
//! * [`single_precision`]: a CSR matrix with `f32` values, the cheaper fine-level operator of
//!   the multigrid cycle of a nonsymmetric solve.
//! * [`direct`]: sparse Cholesky (AMD ordering, reusable symbolic factor) and LU (COLAMD,
//!   partial pivoting) through faer.
//! * [`dense`]: the dense symmetric eigendecomposition through faer, for the small-problem
//!   spectral route of smoothing. With [`direct`], the only files that name faer types.
//! * [`solve`]: [`solve_sparse`], which picks among the four from the matrix (symmetry,
//!   diagonal dominance, the size of the factor against a memory budget) and reports what it
//!   used, why, its residual and its time.

pub mod dense;
pub mod direct;
pub mod eigen3;
pub mod krylov;
pub mod median;
pub mod multigrid;
pub mod single_precision;
pub mod solve;
pub mod sparse;

pub use dense::{symmetric_eigen, DenseError, SymmetricEigen};
pub use direct::{Cholesky, CholeskySymbolic, DirectError, FillOrdering, LuFactor};
pub use eigen3::{symmetric_eigen3, symmetric_eigen3_jacobi, symmetric_eigenvalues3, SymmetricEigen3};
pub use krylov::{
    bicgstab, conjugate_gradient, conjugate_gradient_block, preconditioned_conjugate_gradient_block, IterativeParams,
    IterativeSolution, Jacobi, LinearOperator, Preconditioner,
};
pub use median::median;
pub use multigrid::{Multigrid, MultigridHierarchy, MultigridParams, SmootherBounds, CANDIDATE_STRENGTH};
pub use single_precision::SinglePrecisionCsr;
pub use solve::{solve_sparse, SolveError, SolverChoice, SolverParams, SolverReport, SparseSolution};
pub use sparse::{CsrMatrix, SparseError};
