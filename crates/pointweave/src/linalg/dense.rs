//! Dense symmetric eigendecomposition `A = V diag(μ) Vᵀ` for the small-problem spectral route of
//! smoothing (ALGORITHMS.md §9.3, §9.5 "GSVD/SVD route, small n").
//!
//! faer 0.24 does the work (Householder tridiagonalization, then divide and conquer on the
//! tridiagonal matrix, then the back-transformation of the eigenvectors); this file and
//! [`super::direct`] are the only places that name faer types, so a faer upgrade touches
//! nothing else. Plain slices go in and come out.
//!
//! Cost and size: `O(n³)` time (about `9 n³` flops with eigenvectors) and `2 n²` doubles of
//! memory (the matrix and the eigenvectors), so it is meant for `n` in the thousands at most.
//! Accuracy: backward stable, the computed pair is exact for `A + δA` with
//! `‖δA‖₂ ≈ n ε ‖A‖₂`; eigenvalues therefore carry an absolute (not relative) error of that
//! size, which matters for eigenvalues near zero.
//!
//! Sequential: faer's parallel dense eigensolver does not give the same bits for every thread
//! count (measured: at n = 400, 1 and 4 threads differ in the last bits of nearly every
//! eigenvector entry), and the crate promises results independent of the thread count. The
//! sizes it serves (`crate::smooth::spectral`) are small enough that this costs nothing there.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors, EvdError};
use faer::{Mat, MatRef, Par};

/// Why a dense eigendecomposition failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DenseError {
    /// The slice does not hold `n × n` values.
    #[error("{len} values do not form a {n} x {n} matrix")]
    BadSize {
        /// The order asked for.
        n: usize,
        /// Values given.
        len: usize,
    },
    /// A value is NaN or infinite.
    #[error("entry ({row}, {col}) is not finite")]
    NonFinite {
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
    },
    /// The tridiagonal QR/divide-and-conquer iteration did not converge.
    #[error("the symmetric eigen iteration did not converge")]
    NoConvergence,
}

/// The eigendecomposition of a symmetric matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricEigen {
    /// Order `n`.
    pub n: usize,
    /// The eigenvalues `μ_0 ≤ μ_1 ≤ … ≤ μ_{n−1}`.
    pub values: Vec<f64>,
    /// The orthonormal eigenvectors, column major: eigenvector `k` (of `values[k]`) is
    /// `vectors[k n .. (k + 1) n]`.
    pub vectors: Vec<f64>,
}

impl SymmetricEigen {
    /// Eigenvector `k`, `n` values.
    pub fn vector(&self, k: usize) -> &[f64] {
        &self.vectors[k * self.n..(k + 1) * self.n]
    }
}

/// The eigendecomposition of the symmetric `n × n` matrix `a` (row major; only its lower
/// triangle is read, so a matrix that is symmetric up to round-off is taken as its lower
/// triangle mirrored). Eigenvalues ascending, eigenvectors orthonormal (module docs).
///
/// # Errors
/// [`DenseError`] for a slice of the wrong length, a non-finite entry in the lower triangle, or
/// an iteration that does not converge.
pub fn symmetric_eigen(n: usize, a: &[f64]) -> Result<SymmetricEigen, DenseError> {
    if a.len() != n.checked_mul(n).ok_or(DenseError::BadSize { n, len: a.len() })? {
        return Err(DenseError::BadSize { n, len: a.len() });
    }
    for row in 0..n {
        if let Some(col) = (0..=row).find(|&col| !a[row * n + col].is_finite()) {
            return Err(DenseError::NonFinite { row, col });
        }
    }
    if n == 0 {
        return Ok(SymmetricEigen { n, values: Vec::new(), vectors: Vec::new() });
    }
    // Row major `a` read as column major is `aᵀ`: its upper triangle is `a`'s lower one. Mirror it
    // so that faer, which reads the lower triangle, sees `a`'s lower triangle.
    let at = MatRef::from_column_major_slice(a, n, n);
    let lower = Mat::from_fn(n, n, |i, j| if i >= j { at[(j, i)] } else { 0.0 });
    let mut values = Diag::<f64>::zeros(n);
    let mut vectors = Mat::<f64>::zeros(n, n);
    // Not Par::rayon: module docs.
    let par = Par::Seq;
    let scratch = self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, par, Default::default());
    let mut buffer = MemBuffer::new(scratch);
    self_adjoint_evd(
        lower.as_ref(),
        values.as_mut(),
        Some(vectors.as_mut()),
        par,
        MemStack::new(&mut buffer),
        Default::default(),
    )
    .map_err(|e| match e {
        EvdError::NoConvergence => DenseError::NoConvergence,
    })?;
    let values: Vec<f64> = (0..n).map(|k| values.column_vector()[k]).collect();
    let mut flat = Vec::with_capacity(n * n);
    for k in 0..n {
        flat.extend_from_slice(vectors.col_as_slice(k));
    }
    Ok(SymmetricEigen { n, values, vectors: flat })
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointweave_testkit::Rng;

    fn random_symmetric(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = Rng::new(seed);
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let v = rng.range(-1.0, 1.0);
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
        }
        a
    }

    #[test]
    fn decomposition_reproduces_the_matrix() {
        for n in [1usize, 2, 7, 60, 150] {
            let a = random_symmetric(n, n as u64);
            let e = symmetric_eigen(n, &a).unwrap();
            assert!(e.values.windows(2).all(|w| w[0] <= w[1]), "ascending");
            let norm = a.iter().map(|v| v.abs()).fold(0.0, f64::max) * n as f64;
            for i in 0..n {
                for j in 0..n {
                    let r: f64 = (0..n).map(|k| e.vector(k)[i] * e.values[k] * e.vector(k)[j]).sum();
                    assert!((r - a[i * n + j]).abs() <= 1e-13 * norm, "n {n} ({i}, {j})");
                    let o: f64 = (0..n).map(|k| e.vector(i)[k] * e.vector(j)[k]).sum();
                    assert!((o - f64::from(u8::from(i == j))).abs() <= 1e-13 * n as f64, "orthonormal");
                }
            }
        }
    }

    #[test]
    fn known_spectrum_of_the_path_laplacian() {
        // Tridiagonal (−1, 2, −1): μ_k = 2 − 2 cos(kπ/(n + 1)).
        let n = 40;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = 2.0;
            if i + 1 < n {
                a[i * n + i + 1] = -1.0;
                a[(i + 1) * n + i] = -1.0;
            }
        }
        let e = symmetric_eigen(n, &a).unwrap();
        for k in 0..n {
            let exact = 2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            assert!((e.values[k] - exact).abs() <= 1e-14, "{k}: {} vs {exact}", e.values[k]);
        }
    }

    #[test]
    fn only_the_lower_triangle_is_read_and_bad_input_is_named() {
        let n = 5;
        let a = random_symmetric(n, 3);
        let mut b = a.clone();
        b[3] = f64::NAN; // (0, 3): upper triangle
        assert_eq!(symmetric_eigen(n, &a).unwrap(), symmetric_eigen(n, &b).unwrap());
        b[3 * n] = f64::INFINITY; // (3, 0)
        assert_eq!(symmetric_eigen(n, &b), Err(DenseError::NonFinite { row: 3, col: 0 }));
        assert_eq!(symmetric_eigen(3, &a), Err(DenseError::BadSize { n: 3, len: 25 }));
        assert_eq!(symmetric_eigen(0, &[]).unwrap().values, Vec::<f64>::new());
    }

    #[test]
    fn result_does_not_depend_on_the_thread_count() {
        for n in [300, 400, 700] {
            let a = random_symmetric(n, 11);
            let run = |threads: usize| {
                rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| symmetric_eigen(n, &a))
            };
            let (one, four) = (run(1).unwrap(), run(4).unwrap());
            let diff = one.values.iter().zip(&four.values).filter(|(a, b)| a != b).count();
            let vdiff = one.vectors.iter().zip(&four.vectors).filter(|(a, b)| a != b).count();
            assert!(diff == 0 && vdiff == 0, "n {n}: {diff} values, {vdiff} vector entries differ");
        }
    }
}
