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

    /// The `rows × cols` matrix whose row `i` is what `row(i, out)` appends to `out` as
    /// `(column, value)` pairs (entries sorted by column and duplicates summed, exactly as in
    /// [`from_rows`](Self::from_rows)), built in parallel blocks of rows without an allocation
    /// per row; `scratch()` makes the working state `row` may reuse within a block. The result
    /// does not depend on the number of threads.
    ///
    /// # Errors
    /// The outer error is the first (lowest-row) error `row` returns; the inner one a
    /// [`SparseError`] for a column `≥ cols`, naming the row (a caller bug where the columns
    /// were checked before).
    pub fn try_from_row_fn<S, E, F>(
        rows: usize,
        cols: usize,
        scratch: impl Fn() -> S + Sync,
        row: F,
    ) -> Result<Result<Self, SparseError>, E>
    where
        E: Send,
        F: Fn(&mut S, usize, &mut Vec<(u32, f64)>) -> Result<(), E> + Sync,
    {
        const BLOCK: usize = 4096;
        type Block = Result<(Vec<usize>, Vec<u32>, Vec<f64>), SparseError>;
        let blocks: Vec<Result<Block, E>> = (0..rows.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let range = b * BLOCK..((b + 1) * BLOCK).min(rows);
                let (mut lengths, mut indices, mut values) = (Vec::with_capacity(range.len()), Vec::new(), Vec::new());
                let mut entries = Vec::new();
                let mut state = scratch();
                for i in range {
                    entries.clear();
                    row(&mut state, i, &mut entries)?;
                    entries.sort_by_key(|&(j, _)| j);
                    let start = indices.len();
                    for &(j, v) in &entries {
                        if j as usize >= cols {
                            let what = format!("row {i} has column {j}, but there are {cols} columns");
                            return Ok(Err(SparseError { what }));
                        }
                        if indices.len() > start && indices.last() == Some(&j) {
                            *values.last_mut().expect("an entry exists") += v;
                        } else {
                            indices.push(j);
                            values.push(v);
                        }
                    }
                    lengths.push(indices.len() - start);
                }
                Ok(Ok((lengths, indices, values)))
            })
            .collect();
        let mut built = Vec::with_capacity(blocks.len());
        for block in blocks {
            match block? {
                Ok(b) => built.push(b),
                Err(e) => return Ok(Err(e)),
            }
        }
        let nnz = built.iter().map(|b| b.1.len()).sum();
        let mut offsets = Vec::with_capacity(rows + 1);
        offsets.push(0);
        let mut at = 0;
        for (lengths, _, _) in &built {
            offsets.extend(lengths.iter().map(|&l| {
                at += l;
                at
            }));
        }
        // The blocks are copied into place in parallel (the first touch of the final arrays'
        // pages is the slow part at millions of entries).
        let (mut indices, mut values) = (vec![0u32; nnz], vec![0.0f64; nnz]);
        let mut pieces = Vec::with_capacity(built.len());
        let (mut rest_i, mut rest_v) = (indices.as_mut_slice(), values.as_mut_slice());
        for block in &built {
            let (head_i, tail_i) = std::mem::take(&mut rest_i).split_at_mut(block.1.len());
            let (head_v, tail_v) = std::mem::take(&mut rest_v).split_at_mut(block.2.len());
            pieces.push((head_i, head_v, block));
            (rest_i, rest_v) = (tail_i, tail_v);
        }
        pieces.into_par_iter().for_each(|(to_i, to_v, (_, from_i, from_v))| {
            to_i.copy_from_slice(from_i);
            to_v.copy_from_slice(from_v);
        });
        Ok(Ok(CsrMatrix { cols, offsets, indices, values }))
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

    /// `Aᵀ`, in CSR form (the rows of `Aᵀ` list their entries in increasing column order, as
    /// always). Sequential and exact: one counting pass and one scatter.
    pub fn transpose(&self) -> CsrMatrix {
        let mut counts = vec![0usize; self.cols + 1];
        for &j in &self.indices {
            counts[j as usize + 1] += 1;
        }
        for j in 0..self.cols {
            counts[j + 1] += counts[j];
        }
        let offsets = counts.clone();
        let mut next = counts;
        let mut indices = vec![0u32; self.nnz()];
        let mut values = vec![0.0; self.nnz()];
        for i in 0..self.rows() {
            let (cols, vals) = self.row(i);
            for (&j, &v) in cols.iter().zip(vals) {
                let at = next[j as usize];
                indices[at] = i as u32;
                values[at] = v;
                next[j as usize] += 1;
            }
        }
        CsrMatrix { cols: self.rows(), offsets, indices, values }
    }

    /// The Gram matrix `AᵀA` (`cols × cols`, symmetric), with the diagonal stored in every row
    /// even where it is zero (so that adding a diagonal keeps the pattern). Row `i` is
    /// `Σ_r a_ri · (row r of A)`, accumulated in increasing `r`: the same bits for any thread
    /// count. `transpose` must be `A`'s ([`CsrMatrix::transpose`]).
    pub fn gram(&self, transpose: &CsrMatrix) -> CsrMatrix {
        transpose.product(self, true)
    }

    /// `y_c = A x_c` for every vector of `xs` in one pass over the matrix (the matrix is read
    /// once for all of them, which is what a memory-bound product costs); rows in parallel, each
    /// row summed in column order, so the result does not depend on the number of threads.
    ///
    /// # Panics
    /// If a vector's length differs from `cols` (a caller bug).
    pub fn mul_vecs(&self, xs: &[&[f64]]) -> Vec<Vec<f64>> {
        let mut ys: Vec<Vec<f64>> = xs.iter().map(|_| vec![0.0; self.rows()]).collect();
        let mut outs: Vec<&mut [f64]> = ys.iter_mut().map(Vec::as_mut_slice).collect();
        self.mul_vecs_map_into(xs, &mut outs, |_, _, sum| sum);
        ys
    }

    /// `y_c[i] = map(i, c, (A x_c)[i])` for every vector of `xs`, written into `ys` (one slice of
    /// `rows` per vector), in one pass over the matrix: what [`mul_vecs`](Self::mul_vecs) does,
    /// without allocating and with an elementwise step fused in (for example
    /// `w_i x_c[i] + λ (A x_c)[i]`). Rows in parallel in blocks; the same bits for any thread
    /// count. Each row's entries are read once for up to four vectors at a time (one pass for
    /// the three coordinates).
    ///
    /// # Panics
    /// If a vector's length differs from `cols`, `ys` from `xs` in number, or an output's length
    /// from `rows` (caller bugs).
    pub fn mul_vecs_map_into(
        &self,
        xs: &[&[f64]],
        ys: &mut [&mut [f64]],
        map: impl Fn(usize, usize, f64) -> f64 + Sync,
    ) {
        mul_vecs_map_into(&self.offsets, &self.indices, &self.values, self.cols, xs, ys, map);
    }

    /// The product `A B` (`rows × other.cols`), rows in parallel: row `i` is
    /// `Σ_k a_ik · (row k of B)`, accumulated in increasing `k`, so the bits do not depend on the
    /// thread count (Gustavson's algorithm with a dense accumulator per thread).
    ///
    /// # Panics
    /// If `cols != other.rows()` (a caller bug).
    pub fn mul_mat(&self, other: &CsrMatrix) -> CsrMatrix {
        self.product(other, false)
    }

    /// `A B` by Gustavson's algorithm, rows in parallel, with every diagonal entry stored when
    /// `keep_diagonal` (square results).
    fn product(&self, other: &CsrMatrix, keep_diagonal: bool) -> CsrMatrix {
        assert_eq!(self.cols, other.rows(), "inner dimensions");
        let n = other.cols;
        let scratch = || (vec![0.0f64; n], vec![false; n], Vec::<u32>::new());
        let built = CsrMatrix::try_from_row_fn(self.rows(), n, scratch, |(acc, seen, touched), i, row| {
            touched.clear();
            if keep_diagonal {
                seen[i] = true;
                touched.push(i as u32);
            }
            let (ks, aks) = self.row(i);
            for (&k, &a_ik) in ks.iter().zip(aks) {
                let (cols, vals) = other.row(k as usize);
                for (&j, &v) in cols.iter().zip(vals) {
                    if !seen[j as usize] {
                        seen[j as usize] = true;
                        touched.push(j);
                    }
                    acc[j as usize] += a_ik * v;
                }
            }
            for &j in touched.iter() {
                row.push((j, acc[j as usize]));
                acc[j as usize] = 0.0;
                seen[j as usize] = false;
            }
            Ok::<(), std::convert::Infallible>(())
        });
        match built {
            Ok(m) => m.expect("columns are in range"),
            Err(never) => match never {},
        }
    }

    /// The square diagonal matrix with `diagonal` on its diagonal.
    pub fn from_diagonal(diagonal: &[f64]) -> CsrMatrix {
        let n = diagonal.len();
        CsrMatrix { cols: n, offsets: (0..=n).collect(), indices: (0..n as u32).collect(), values: diagonal.to_vec() }
    }

    /// The diagonal entries (0 where none is stored).
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.rows()).map(|i| self.get(i, i)).collect()
    }

    /// `A + s B` on the union of both patterns (same shape; row by row merge).
    ///
    /// # Panics
    /// If the shapes differ (a caller bug).
    pub fn add_scaled(&self, s: f64, other: &CsrMatrix) -> CsrMatrix {
        assert!(self.rows() == other.rows() && self.cols == other.cols, "shapes");
        let built = CsrMatrix::try_from_row_fn(
            self.rows(),
            self.cols,
            || (),
            |_, i, row| {
                let (ca, va) = self.row(i);
                let (cb, vb) = other.row(i);
                row.extend(ca.iter().copied().zip(va.iter().copied()));
                row.extend(cb.iter().copied().zip(vb.iter().map(|v| s * v)));
                Ok::<(), std::convert::Infallible>(())
            },
        );
        match built {
            Ok(m) => m.expect("columns are in range"),
            Err(never) => match never {},
        }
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

/// [`CsrMatrix::mul_vecs_map_into`] on the raw CSR arrays, for any stored value type that widens
/// to `f64` (the `f32` copy of [`super::single_precision::SinglePrecisionCsr`]); every product
/// and sum is taken in `f64`. The vectors go through the rows in groups of up to [`FUSED`], each
/// group by [`fused_rows`] with its width fixed at compile time (the vectors bound outside the
/// entry loop: one or two vectors, a solve's coordinates, are the common case).
pub(crate) fn mul_vecs_map_into<V: Copy + Into<f64> + Sync>(
    offsets: &[usize],
    indices: &[u32],
    values: &[V],
    cols: usize,
    xs: &[&[f64]],
    ys: &mut [&mut [f64]],
    map: impl Fn(usize, usize, f64) -> f64 + Sync,
) {
    const BLOCK: usize = 2048;
    let rows = offsets.len().saturating_sub(1);
    assert!(xs.iter().all(|x| x.len() == cols), "vector length");
    assert_eq!(xs.len(), ys.len(), "one output per vector");
    assert!(ys.iter().all(|y| y.len() == rows), "output length");
    // Block-major mutable views: blocks[b][c] is rows b·BLOCK.. of output c.
    let mut blocks: Vec<Vec<&mut [f64]>> = (0..rows.div_ceil(BLOCK)).map(|_| Vec::with_capacity(xs.len())).collect();
    for y in ys.iter_mut() {
        for (b, chunk) in y.chunks_mut(BLOCK).enumerate() {
            blocks[b].push(chunk);
        }
    }
    let csr = (offsets, indices, values);
    blocks.into_par_iter().enumerate().for_each(|(b, mut outs)| {
        let start = b * BLOCK;
        for group in (0..xs.len()).step_by(FUSED) {
            let width = FUSED.min(xs.len() - group);
            let (x, o) = (&xs[group..group + width], &mut outs[group..group + width]);
            let map = |i: usize, c: usize, sum: f64| map(i, group + c, sum);
            match width {
                1 => fused_rows::<V, 1>(csr, start, x, o, map),
                2 => fused_rows::<V, 2>(csr, start, x, o, map),
                3 => fused_rows::<V, 3>(csr, start, x, o, map),
                _ => fused_rows::<V, FUSED>(csr, start, x, o, map),
            }
        }
    });
}

/// Vectors per pass of [`mul_vecs_map_into`] (one pass over the matrix serves them all).
const FUSED: usize = 4;

/// Rows `start..start + outs[0].len()` of `A x_c` for the `W` vectors `xs` (`outs[c][r] =
/// map(i, c, Σ_j a_ij x_c[j])` for row `i = start + r`), each sum in the row's entry order.
fn fused_rows<V: Copy + Into<f64>, const W: usize>(
    (offsets, indices, values): (&[usize], &[u32], &[V]),
    start: usize,
    xs: &[&[f64]],
    outs: &mut [&mut [f64]],
    map: impl Fn(usize, usize, f64) -> f64,
) {
    let xs: &[&[f64]; W] = xs.try_into().expect("W vectors");
    let outs: &mut [&mut [f64]; W] = outs.try_into().expect("W outputs");
    for r in 0..outs[0].len() {
        let i = start + r;
        let range = offsets[i]..offsets[i + 1];
        let mut acc = [0.0f64; W];
        for (&j, &v) in indices[range.clone()].iter().zip(&values[range]) {
            let (j, v): (usize, f64) = (j as usize, v.into());
            for (a, x) in acc.iter_mut().zip(xs) {
                *a += v * x[j];
            }
        }
        for (c, (o, a)) in outs.iter_mut().zip(acc).enumerate() {
            o[r] = map(i, c, a);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transpose_and_gram_match_dense_products() {
        let a = CsrMatrix::from_rows(
            4,
            vec![vec![(0, 1.0), (2, -2.0)], vec![], vec![(1, 3.0), (3, 0.5)], vec![(0, 4.0), (1, 1.0), (3, -1.0)]],
        )
        .unwrap();
        let t = a.transpose();
        t.validate().unwrap();
        for i in 0..4 {
            for j in 0..4 {
                assert_eq!(t.get(j, i), a.get(i, j));
            }
        }
        let g = a.gram(&t);
        g.validate().unwrap();
        for i in 0..4 {
            assert!(g.row(i).0.contains(&(i as u32)), "diagonal stored");
            for j in 0..4 {
                let dense: f64 = (0..4).map(|r| a.get(r, i) * a.get(r, j)).sum();
                assert_eq!(g.get(i, j), dense);
            }
        }
        assert!(g.is_symmetric());
    }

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

    /// The parallel builder gives exactly `from_rows`'s matrix (several blocks, empty rows,
    /// duplicate columns) and reports the first failing row.
    #[test]
    fn row_fn_builder_matches_from_rows() {
        let n = 10_000;
        let entry = |i: usize, r: usize| ((i * 7919 + r * 104_729) % n) as u32;
        let make = |i: usize| -> Vec<(u32, f64)> {
            (0..i % 5).map(|r| (entry(i, r % 3), (i as f64).sin() + r as f64 * 0.25)).collect()
        };
        let expected = CsrMatrix::from_rows(n, (0..n).map(make)).unwrap();
        let built = CsrMatrix::try_from_row_fn::<_, (), _>(
            n,
            n,
            || (),
            |_, i, out| {
                out.extend(make(i));
                Ok(())
            },
        )
        .unwrap()
        .unwrap();
        built.validate().unwrap();
        assert_eq!(built, expected);
        let failing = CsrMatrix::try_from_row_fn(
            n,
            n,
            || (),
            |_, i, out| {
                if i % 4500 == 4499 {
                    return Err(i);
                }
                out.push((0, 1.0));
                Ok(())
            },
        );
        assert_eq!(failing.unwrap_err(), 4499);
        let wide = CsrMatrix::try_from_row_fn::<_, (), _>(
            2,
            2,
            || (),
            |_, i, out| {
                out.push((i as u32 + 1, 1.0));
                Ok(())
            },
        );
        assert!(wide.unwrap().unwrap_err().what.contains("row 1 has column 2"));
    }
}
