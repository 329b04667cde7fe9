//! A sparse matrix with its values rounded to `f32`: a cheaper copy of a matrix for the parts of
//! a solve that only need an approximation of it.
//!
//! A matrix–vector product of a large sparse matrix is limited by the memory it reads, not by
//! its arithmetic: per stored entry a CSR matrix reads a `u32` column and an `f64` value. With
//! the values in `f32` that is 8 bytes instead of 12, and the products of the multigrid cycle's
//! fine level (its smoothing sweeps and residuals, two of the three fine products of every
//! preconditioned BiCGSTAB half-step) read a third less. Measured on the meshless system of the
//! 1M-point disc (7.0M entries, two vectors, 2 threads): 7.2 ms per product in `f64`, 5.1 ms
//! with `f32` values.
//!
//! Products and sums are still taken in `f64` (only the stored values are rounded), so the map
//! is the *linear* map of a matrix `Ã` with `|ã_ij − a_ij| ≤ 2⁻²⁴ |a_ij|`, applied exactly as a
//! `f64` matrix would be. A preconditioner built on it is a fixed linear map, as the Krylov
//! solvers assume; only the outer iteration needs the exact matrix, and it keeps it.

use super::krylov::LinearOperator;
use super::sparse::{mul_vecs_map_into, CsrMatrix};
use rayon::prelude::*;

/// The pattern of a [`CsrMatrix`] (borrowed) with `f32` copies of its values (module docs).
#[derive(Clone, Debug)]
pub struct SinglePrecisionCsr<'a> {
    pattern: &'a CsrMatrix,
    values: Vec<f32>,
}

impl<'a> SinglePrecisionCsr<'a> {
    /// The `f32` copy of `a` (values rounded to nearest), or `None` when a finite value of `a` is
    /// beyond the `f32` range (it would round to an infinity) or a nonzero one below it (it would
    /// round to zero, dropping the entry): then the copy is not the small perturbation of `a`
    /// the module docs describe, and the caller keeps `a`.
    pub fn new(a: &'a CsrMatrix) -> Option<Self> {
        let values: Vec<f32> = a.values.par_iter().with_min_len(4096).map(|&v| v as f32).collect();
        let faithful = a
            .values
            .par_iter()
            .zip(&values)
            .with_min_len(4096)
            .all(|(&v, &r)| (r.is_finite() || !v.is_finite()) && (r != 0.0 || v == 0.0));
        faithful.then_some(SinglePrecisionCsr { pattern: a, values })
    }

    /// The rounded values, in the order of the pattern's entries.
    pub fn values(&self) -> &[f32] {
        &self.values
    }
}

impl LinearOperator for SinglePrecisionCsr<'_> {
    fn size(&self) -> usize {
        self.pattern.size()
    }

    fn apply_block(&self, xs: &[&[f64]]) -> Vec<Vec<f64>> {
        let rows = self.pattern.rows();
        let mut ys: Vec<Vec<f64>> = xs.iter().map(|_| vec![0.0; rows]).collect();
        let mut outs: Vec<&mut [f64]> = ys.iter_mut().map(Vec::as_mut_slice).collect();
        let a = self.pattern;
        mul_vecs_map_into(&a.offsets, &a.indices, &self.values, a.cols, xs, &mut outs, |_, _, sum| sum);
        ys
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_product_is_the_f64_product_of_the_rounded_matrix() {
        // A 3x3 matrix with values that f32 cannot hold exactly.
        let a = CsrMatrix::from_rows(
            3,
            vec![vec![(0, 1.0 + 1e-12), (2, -0.1)], vec![(1, 3.3)], vec![(0, -1.0 / 3.0), (2, 2.0)]],
        )
        .expect("valid");
        let single = SinglePrecisionCsr::new(&a).expect("moderate values");
        let rounded = CsrMatrix { values: a.values.iter().map(|&v| f64::from(v as f32)).collect(), ..a.clone() };
        let magnitudes = CsrMatrix { values: a.values.iter().map(|v| v.abs()).collect(), ..a.clone() };
        let xs: [Vec<f64>; 5] = [
            vec![1.0, 2.0, 3.0],
            vec![-0.7, 0.25, 1e-3],
            vec![0.1, 0.2, 0.3],
            vec![-3.0, 0.5, 7.0],
            vec![1e3, -1e-3, 0.0],
        ];
        for width in 1..=5 {
            let cols: Vec<&[f64]> = xs[..width].iter().map(Vec::as_slice).collect();
            let got = single.apply_block(&cols);
            assert_eq!(got, rounded.mul_vecs(&cols), "width {width}");
            // Within the rounding of the values: |Ãx − Ax| ≤ 2⁻²⁴ |A| |x| (plus f64 round-off).
            let abs_cols: Vec<Vec<f64>> = cols.iter().map(|x| x.iter().map(|v| v.abs()).collect()).collect();
            let bound = magnitudes.mul_vecs(&abs_cols.iter().map(Vec::as_slice).collect::<Vec<_>>());
            for ((g, e), b) in got.iter().zip(a.mul_vecs(&cols)).zip(&bound) {
                for ((g, e), b) in g.iter().zip(e).zip(b) {
                    assert!((g - e).abs() <= b * (f64::from(f32::EPSILON) / 2.0) * (1.0 + 1e-9) + 1e-15, "{g} vs {e}");
                }
            }
        }
        assert_eq!(single.size(), 3);
        assert_eq!(single.values().len(), a.nnz());
    }

    #[test]
    fn values_f32_cannot_hold_are_refused() {
        let big = CsrMatrix::from_rows(2, vec![vec![(0, 1.0), (1, 1e300)], vec![(1, 2.0)]]).expect("valid");
        assert!(SinglePrecisionCsr::new(&big).is_none());
        let tiny = CsrMatrix::from_rows(2, vec![vec![(0, 1.0), (1, -1e-300)], vec![(1, 2.0)]]).expect("valid");
        assert!(SinglePrecisionCsr::new(&tiny).is_none());
        let zero = CsrMatrix::from_rows(2, vec![vec![(0, 1.0), (1, 0.0)], vec![(1, 2.0)]]).expect("valid");
        assert!(SinglePrecisionCsr::new(&zero).is_some());
    }
}
