//! Sparse matrices in compressed sparse row (CSR) form: plain data, built row by row, with a
//! parallel matrix–vector product.
//!
//! Row `i` holds the columns `indices[offsets[i]..offsets[i + 1]]`, strictly increasing, and their
//! values. The solvers (later: faer behind this module) convert from this form; the stages that
//! build matrices (`laplacian`) only ever produce it.

use rayon::prelude::*;

/// A sparse `rows × cols` matrix in CSR form (see the module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CsrMatrix {
    /// Number of columns.
    pub cols: usize,
    /// `rows + 1` non-decreasing offsets into `indices` and `values`, starting at 0.
    pub offsets: Vec<usize>,
    /// Column of each stored entry, strictly increasing within a row.
    pub indices: Vec<u32>,
    /// Value of each stored entry.
    pub values: Vec<f64>,
}

/// A violated [`CsrMatrix`] invariant.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("invalid sparse matrix: {what}")]
pub struct SparseError {
    /// The first violation found.
    pub what: String,
}

impl CsrMatrix {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }

    /// Columns and values of row `i`.
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let r = self.offsets[i]..self.offsets[i + 1];
        (&self.indices[r.clone()], &self.values[r])
    }

    /// The stored value at `(i, j)`, or 0.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (cols, vals) = self.row(i);
        cols.binary_search(&(j as u32)).map_or(0.0, |p| vals[p])
    }

    /// The matrix with rows given as `(column, value)` lists: entries of one row are sorted by
    /// column and duplicates summed.
    ///
    /// # Errors
    /// [`SparseError`] for a column `≥ cols`, naming the row.
    pub fn from_rows(cols: usize, rows: impl IntoIterator<Item = Vec<(u32, f64)>>) -> Result<Self, SparseError> {
        let mut m = CsrMatrix { cols, offsets: vec![0], ..Default::default() };
        for (i, mut row) in rows.into_iter().enumerate() {
            row.sort_by_key(|&(j, _)| j);
            for (j, v) in row {
                if j as usize >= cols {
                    return Err(SparseError { what: format!("row {i} has column {j}, but there are {cols} columns") });
                }
                if m.indices.len() > *m.offsets.last().unwrap_or(&0) && m.indices.last() == Some(&j) {
                    *m.values.last_mut().expect("an entry exists") += v;
                } else {
                    m.indices.push(j);
                    m.values.push(v);
                }
            }
            m.offsets.push(m.indices.len());
        }
        Ok(m)
    }

    /// `y = A x`, rows in parallel (each row summed in column order, so the result does not
    /// depend on the number of threads).
    ///
    /// # Panics
    /// If `x.len() != cols` (a caller bug).
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        assert_eq!(x.len(), self.cols, "vector length");
        (0..self.rows())
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                let (cols, vals) = self.row(i);
                cols.iter().zip(vals).map(|(&j, &v)| v * x[j as usize]).sum()
            })
            .collect()
    }

    /// The maximum absolute row sum `‖A‖∞`.
    pub fn norm_inf(&self) -> f64 {
        (0..self.rows()).map(|i| self.row(i).1.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
    }

    /// The sum of each row's values.
    pub fn row_sums(&self) -> Vec<f64> {
        (0..self.rows()).map(|i| self.row(i).1.iter().sum()).collect()
    }

    /// Whether the matrix equals its transpose exactly (square, same pattern, same values).
    pub fn is_symmetric(&self) -> bool {
        self.rows() == self.cols
            && (0..self.rows()).all(|i| {
                let (cols, vals) = self.row(i);
                cols.iter().zip(vals).all(|(&j, &v)| self.get(j as usize, i) == v)
            })
    }

    /// Checks the invariants of the module docs.
    ///
    /// # Errors
    /// [`SparseError`] naming the first violation.
    pub fn validate(&self) -> Result<(), SparseError> {
        let bad = |what: String| Err(SparseError { what });
        if self.offsets.first() != Some(&0) {
            return bad("offsets must start at 0".into());
        }
        if self.offsets.last() != Some(&self.indices.len()) || self.indices.len() != self.values.len() {
            return bad("offsets, indices and values disagree in length".into());
        }
        for i in 0..self.rows() {
            if self.offsets[i] > self.offsets[i + 1] {
                return bad(format!("offsets decrease at row {i}"));
            }
            let (cols, _) = self.row(i);
            if let Some(w) = cols.windows(2).find(|w| w[0] >= w[1]) {
                return bad(format!("row {i}: columns {} and {} out of order", w[0], w[1]));
            }
            if let Some(&j) = cols.iter().find(|&&j| j as usize >= self.cols) {
                return bad(format!("row {i} has column {j}, but there are {} columns", self.cols));
            }
        }
        Ok(())
    }
}

/// The normwise backward error `‖r‖∞ / (‖A‖∞ ‖x‖∞ + ‖b‖∞)` of `x` with residual `r = b − A x`
/// (0 when `A`, `x` and `b` vanish).
pub(crate) fn backward_error(a_norm: f64, x: &[f64], b: &[f64], r: &[f64]) -> f64 {
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = a_norm * max_abs(x) + max_abs(b);
    if scale == 0.0 {
        0.0
    } else {
        max_abs(r) / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_sorted_summed_and_multiplied() {
        let m = CsrMatrix::from_rows(3, vec![vec![(2, 1.0), (0, 2.0), (2, 0.5)], vec![], vec![(1, -1.0)]]).unwrap();
        m.validate().unwrap();
        assert_eq!((m.rows(), m.nnz()), (3, 3));
        assert_eq!(m.get(0, 2), 1.5);
        assert_eq!(m.get(1, 1), 0.0);
        assert_eq!(m.mul_vec(&[1.0, 2.0, 3.0]), vec![6.5, 0.0, -2.0]);
        assert_eq!(m.row_sums(), vec![3.5, 0.0, -1.0]);
        assert!(!m.is_symmetric());
        assert!(CsrMatrix::from_rows(2, vec![vec![(2, 1.0)]]).is_err());
        let bad = CsrMatrix { cols: 2, offsets: vec![0, 2], indices: vec![1, 0], values: vec![1.0, 1.0] };
        assert!(bad.validate().is_err());
    }
}
