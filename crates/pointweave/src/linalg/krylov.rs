//! Krylov solvers on [`CsrMatrix`]: Jacobi-preconditioned conjugate gradients for symmetric
//! positive definite systems and Jacobi-preconditioned BiCGSTAB for nonsymmetric ones (the
//! convex-combination systems of chapters 3, 6 and 7 are M-matrices, BiCGSTAB's home ground;
//! ALGORITHMS.md §2.6, §3.5).
//!
//! Both are deterministic whatever the thread count: the matrix–vector product is row-parallel
//! with each row summed in column order, and every dot product is summed over fixed chunks in
//! order. They stop when the relative residual `‖b − A x‖ / ‖b‖` is at most `tolerance` (checked
//! on the true residual at the end, not only on the recurrence) or after `max_iterations`, and
//! say which in the returned [`IterativeSolution`], never by panicking.

use rayon::prelude::*;

use super::CsrMatrix;

/// Restarts of BiCGSTAB from its current iterate when its residual recurrence has drifted from
/// the true residual, at most.
const MAX_RESTARTS: usize = 10;

/// Values per chunk of a deterministic parallel dot product.
const DOT_CHUNK: usize = 4096;

/// Stopping rule of the iterative solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterativeParams {
    /// Target relative residual `‖b − A x‖ / ‖b‖`. Default `1e-10`.
    pub tolerance: f64,
    /// Iteration limit; `None` is `max(100, 2n)`.
    pub max_iterations: Option<usize>,
}

impl Default for IterativeParams {
    fn default() -> Self {
        IterativeParams { tolerance: 1e-10, max_iterations: None }
    }
}

/// The result of an iterative solve.
#[derive(Clone, Debug, PartialEq)]
pub struct IterativeSolution {
    /// The approximate solution.
    pub x: Vec<f64>,
    /// Iterations done.
    pub iterations: usize,
    /// The true relative residual `‖b − A x‖ / ‖b‖` of `x` (0 for `b = 0`).
    pub relative_residual: f64,
    /// Whether `relative_residual ≤ tolerance`.
    pub converged: bool,
    /// Why the iteration stopped early without converging (a zero pivot of the recurrence, a
    /// zero diagonal entry), if it did.
    pub breakdown: Option<&'static str>,
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(DOT_CHUNK)
        .zip(b.par_chunks(DOT_CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum::<f64>())
        .collect();
    partial.iter().sum()
}

pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `y += alpha x`.
pub(crate) fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    y.par_iter_mut().zip(x).with_min_len(DOT_CHUNK).for_each(|(yi, xi)| *yi += alpha * xi);
}

pub(crate) fn residual(a: &CsrMatrix, x: &[f64], b: &[f64]) -> Vec<f64> {
    a.mul_vec(x).iter().zip(b).map(|(ax, bi)| bi - ax).collect()
}

/// The inverse diagonal (Jacobi preconditioner), or the first row without a usable diagonal.
fn inverse_diagonal(a: &CsrMatrix) -> Result<Vec<f64>, usize> {
    let diagonal: Vec<f64> = (0..a.rows()).map(|i| a.get(i, i)).collect();
    Jacobi::from_diagonal(&diagonal).map(|j| j.inv_diag)
}

fn finish(
    a: &CsrMatrix,
    b: &[f64],
    x: Vec<f64>,
    iterations: usize,
    tolerance: f64,
    breakdown: Option<&'static str>,
) -> IterativeSolution {
    let bn = norm(b);
    let relative_residual = if bn == 0.0 { norm(&residual(a, &x, b)) } else { norm(&residual(a, &x, b)) / bn };
    let converged = relative_residual <= tolerance;
    IterativeSolution {
        x,
        iterations,
        relative_residual,
        converged,
        breakdown: if converged { None } else { breakdown },
    }
}

/// The common start of both solvers: checks the dimensions, the initial guess, the Jacobi
/// preconditioner, `‖b‖` and the iteration limit; or the finished result for `b = 0` or a zero
/// diagonal entry.
fn start(
    a: &CsrMatrix,
    b: &[f64],
    x0: Option<&[f64]>,
    params: &IterativeParams,
) -> Result<(Vec<f64>, Vec<f64>, f64, usize), IterativeSolution> {
    let n = a.rows();
    assert!(a.cols == n && b.len() == n && x0.is_none_or(|x| x.len() == n), "dimensions");
    let x = x0.map_or_else(|| vec![0.0; n], <[f64]>::to_vec);
    let Ok(inv_diag) = inverse_diagonal(a) else {
        return Err(finish(a, b, x, 0, params.tolerance, Some("zero diagonal entry")));
    };
    let bn = norm(b);
    if bn == 0.0 {
        return Err(finish(a, b, vec![0.0; n], 0, params.tolerance, None));
    }
    Ok((x, inv_diag, bn, params.max_iterations.unwrap_or((2 * n).max(100))))
}

/// Solves `A x = b` for a symmetric positive definite `A` by conjugate gradients with the Jacobi
/// preconditioner, from `x0` (zero when `None`).
///
/// # Panics
/// If `A` is not square or the vector lengths differ from its size (caller bugs).
pub fn conjugate_gradient(a: &CsrMatrix, b: &[f64], x0: Option<&[f64]>, params: &IterativeParams) -> IterativeSolution {
    let (mut x, inv_diag, bn, max_iterations) = match start(a, b, x0, params) {
        Ok(s) => s,
        Err(done) => return done,
    };
    let mut r = residual(a, &x, b);
    let mut z: Vec<f64> = r.iter().zip(&inv_diag).map(|(ri, di)| ri * di).collect();
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    for it in 0..max_iterations {
        if norm(&r) <= params.tolerance * bn {
            return finish(a, b, x, it, params.tolerance, None);
        }
        let ap = a.mul_vec(&p);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            return finish(a, b, x, it, params.tolerance, Some("p·Ap ≤ 0: the matrix is not positive definite"));
        }
        let alpha = rz / pap;
        axpy(alpha, &p, &mut x);
        axpy(-alpha, &ap, &mut r);
        z.par_iter_mut().zip(&r).zip(&inv_diag).with_min_len(DOT_CHUNK).for_each(|((zi, ri), di)| *zi = ri * di);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        p.par_iter_mut().zip(&z).with_min_len(DOT_CHUNK).for_each(|(pi, zi)| *pi = zi + beta * *pi);
    }
    finish(a, b, x, max_iterations, params.tolerance, Some("iteration limit"))
}

/// An approximation `B ≈ A⁻¹` that a Krylov solver applies to each residual: symmetric positive
/// definite for conjugate gradients, any fixed linear map for BiCGSTAB. It must be deterministic
/// (the same bits for any thread count).
pub trait Preconditioner: Sync {
    /// `z = B r`.
    fn apply(&self, r: &[f64]) -> Vec<f64>;

    /// `z_c = B r_c` for several residuals at once (one pass over the matrices for all of them
    /// where the preconditioner can fuse them).
    fn apply_block(&self, rs: &[&[f64]]) -> Vec<Vec<f64>> {
        rs.iter().map(|r| self.apply(r)).collect()
    }
}

/// The Jacobi preconditioner `B = diag(A)⁻¹`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobi {
    inv_diag: Vec<f64>,
}

impl Jacobi {
    /// The inverse diagonal of `a`, or the first row without a usable (nonzero, finite) one.
    ///
    /// # Errors
    /// The row index.
    pub fn new(a: &CsrMatrix) -> Result<Self, usize> {
        inverse_diagonal(a).map(|inv_diag| Jacobi { inv_diag })
    }

    /// The inverse of a given diagonal (of an operator not stored as a matrix), or the first
    /// entry that is not usable (zero or not finite).
    ///
    /// # Errors
    /// The index of that entry.
    pub fn from_diagonal(diagonal: &[f64]) -> Result<Self, usize> {
        diagonal
            .iter()
            .enumerate()
            .map(|(i, &d)| if d != 0.0 && d.is_finite() { Ok(1.0 / d) } else { Err(i) })
            .collect::<Result<Vec<f64>, usize>>()
            .map(|inv_diag| Jacobi { inv_diag })
    }
}

impl Preconditioner for Jacobi {
    fn apply(&self, r: &[f64]) -> Vec<f64> {
        let mut z = vec![0.0; r.len()];
        z.par_iter_mut().zip(r).zip(&self.inv_diag).with_min_len(DOT_CHUNK).for_each(|((zi, ri), di)| *zi = ri * di);
        z
    }
}

/// [`conjugate_gradient`] for several right-hand sides at once: the same recurrences, one per
/// column, with the products `A p` of all unconverged columns fused into one pass over the
/// matrix ([`CsrMatrix::mul_vecs`]); a column stops when it converges. For a memory-bound
/// matrix (the normal equations of chapter 9, three coordinates) this reads the matrix once per
/// iteration instead of three times.
///
/// # Panics
/// If `A` is not square or the vector lengths differ from its size (caller bugs).
pub fn conjugate_gradient_block(
    a: &CsrMatrix,
    rhs: &[&[f64]],
    x0: Option<&[&[f64]]>,
    params: &IterativeParams,
) -> Vec<IterativeSolution> {
    let n = a.rows();
    assert!(a.cols == n, "dimensions");
    match Jacobi::new(a) {
        Ok(jacobi) => preconditioned_conjugate_gradient_block(a, rhs, x0, params, &jacobi),
        Err(_) => rhs
            .iter()
            .enumerate()
            .map(|(c, b)| {
                let x = x0.map_or_else(|| vec![0.0; n], |x| x[c].to_vec());
                finish(a, b, x, 0, params.tolerance, Some("zero diagonal entry"))
            })
            .collect(),
    }
}

/// A square linear map applied to several vectors at once: a [`CsrMatrix`], or a product form
/// such as `Ω² + λ LᵀL` applied through `L` without forming the product.
pub trait LinearOperator: Sync {
    /// The size `n` of the `n × n` map.
    fn size(&self) -> usize;

    /// `y_c = A x_c` for every vector (deterministic for any thread count).
    fn apply_block(&self, xs: &[&[f64]]) -> Vec<Vec<f64>>;
}

impl LinearOperator for CsrMatrix {
    fn size(&self) -> usize {
        assert_eq!(self.rows(), self.cols, "a square matrix");
        self.rows()
    }

    fn apply_block(&self, xs: &[&[f64]]) -> Vec<Vec<f64>> {
        self.mul_vecs(xs)
    }
}

/// [`conjugate_gradient_block`] for any symmetric positive definite operator (for example the
/// product form of chapter 9's normal equations) and any symmetric positive definite
/// preconditioner (for example [`super::multigrid::Multigrid`]) instead of Jacobi's. The
/// preconditioner is applied to all unconverged columns at once
/// ([`Preconditioner::apply_block`]).
///
/// # Panics
/// If the vector lengths differ from the operator's size (caller bugs).
pub fn preconditioned_conjugate_gradient_block(
    a: &dyn LinearOperator,
    rhs: &[&[f64]],
    x0: Option<&[&[f64]]>,
    params: &IterativeParams,
    preconditioner: &dyn Preconditioner,
) -> Vec<IterativeSolution> {
    struct Column {
        x: Vec<f64>,
        r: Vec<f64>,
        p: Vec<f64>,
        rz: f64,
        bn: f64,
        done: Option<(usize, Option<&'static str>)>,
    }
    let n = a.size();
    assert!(rhs.iter().all(|b| b.len() == n), "dimensions");
    assert!(x0.is_none_or(|x| x.len() == rhs.len() && x.iter().all(|x| x.len() == n)), "dimensions");
    let max_iterations = params.max_iterations.unwrap_or((2 * n).max(100));
    let xs: Vec<Vec<f64>> = (0..rhs.len()).map(|c| x0.map_or_else(|| vec![0.0; n], |x| x[c].to_vec())).collect();
    let axs = a.apply_block(&xs.iter().map(Vec::as_slice).collect::<Vec<_>>());
    let rs: Vec<Vec<f64>> =
        axs.into_iter().zip(rhs).map(|(ax, b)| b.iter().zip(&ax).map(|(b, ax)| b - ax).collect()).collect();
    let zs = preconditioner.apply_block(&rs.iter().map(Vec::as_slice).collect::<Vec<_>>());
    let mut columns: Vec<Column> = xs
        .into_iter()
        .zip(rs)
        .zip(zs)
        .zip(rhs)
        .map(|(((x, r), z), b)| {
            let bn = norm(b);
            let rz = dot(&r, &z);
            // b = 0: the solution is 0, whatever the guess.
            let (x, done) = if bn == 0.0 { (vec![0.0; n], Some((0, None))) } else { (x, None) };
            Column { x, r, p: z, rz, bn, done }
        })
        .collect();
    for it in 0..max_iterations {
        for col in columns.iter_mut().filter(|c| c.done.is_none()) {
            if norm(&col.r) <= params.tolerance * col.bn {
                col.done = Some((it, None));
            }
        }
        let active: Vec<usize> = (0..columns.len()).filter(|&k| columns[k].done.is_none()).collect();
        if active.is_empty() {
            break;
        }
        let ps: Vec<&[f64]> = active.iter().map(|&k| columns[k].p.as_slice()).collect();
        let aps = a.apply_block(&ps);
        let mut stepped = Vec::with_capacity(active.len());
        for (&k, ap) in active.iter().zip(aps) {
            let col = &mut columns[k];
            let pap = dot(&col.p, &ap);
            if pap <= 0.0 || !pap.is_finite() {
                col.done = Some((it, Some("p·Ap ≤ 0: the matrix is not positive definite")));
                continue;
            }
            let alpha = col.rz / pap;
            axpy(alpha, &col.p, &mut col.x);
            axpy(-alpha, &ap, &mut col.r);
            stepped.push(k);
        }
        let rs: Vec<&[f64]> = stepped.iter().map(|&k| columns[k].r.as_slice()).collect();
        let zs = preconditioner.apply_block(&rs);
        for (&k, z) in stepped.iter().zip(zs) {
            let col = &mut columns[k];
            let rz_next = dot(&col.r, &z);
            if !(rz_next.is_finite() && rz_next >= 0.0) {
                col.done = Some((it, Some("r·Br < 0: the preconditioner is not positive definite")));
                continue;
            }
            let beta = rz_next / col.rz;
            col.rz = rz_next;
            col.p.par_iter_mut().zip(&z).with_min_len(DOT_CHUNK).for_each(|(pi, zi)| *pi = zi + beta * *pi);
        }
    }
    // The true residuals of all columns, in one pass.
    let xs: Vec<&[f64]> = columns.iter().map(|c| c.x.as_slice()).collect();
    let axs = a.apply_block(&xs);
    columns
        .into_iter()
        .zip(axs)
        .zip(rhs)
        .map(|((col, ax), b)| {
            let (iterations, breakdown) = col.done.unwrap_or((max_iterations, Some("iteration limit")));
            let rn = norm(&b.iter().zip(&ax).map(|(b, ax)| b - ax).collect::<Vec<_>>());
            let relative_residual = if col.bn == 0.0 { rn } else { rn / col.bn };
            let converged = relative_residual <= params.tolerance;
            IterativeSolution {
                x: col.x,
                iterations,
                relative_residual,
                converged,
                breakdown: if converged { None } else { breakdown },
            }
        })
        .collect()
}

/// Solves `A x = b` for a general square `A` by BiCGSTAB (van der Vorst) with the Jacobi
/// preconditioner, from `x0` (zero when `None`).
///
/// # Panics
/// If `A` is not square or the vector lengths differ from its size (caller bugs).
pub fn bicgstab(a: &CsrMatrix, b: &[f64], x0: Option<&[f64]>, params: &IterativeParams) -> IterativeSolution {
    let (x, inv_diag, _, _) = match start(a, b, x0, params) {
        Ok(s) => s,
        Err(done) => return done,
    };
    bicgstab_block_preconditioned(a, &[b], Some(&[&x]), &Jacobi { inv_diag }, params).pop().expect("one column")
}

/// [`bicgstab`] with any preconditioner `B ≈ A⁻¹` (right preconditioning: the iteration runs on
/// `A B y = b`, `x = B y`, so the residual it watches is the true one of `A`), for example the
/// aggregation multigrid of a convex-combination system
/// ([`super::multigrid::MultigridHierarchy::build_single`]). `B` need not be symmetric, but it
/// must be a fixed linear map.
///
/// # Panics
/// If `A` is not square or the vector lengths differ from its size (caller bugs).
pub fn bicgstab_preconditioned(
    a: &CsrMatrix,
    b: &[f64],
    x0: Option<&[f64]>,
    preconditioner: &dyn Preconditioner,
    params: &IterativeParams,
) -> IterativeSolution {
    let x0: Option<[&[f64]; 1]> = x0.map(|x| [x]);
    bicgstab_block_preconditioned(a, &[b], x0.as_ref().map(|x| x.as_slice()), preconditioner, params)
        .pop()
        .expect("one column")
}

/// [`bicgstab_preconditioned`] for several right-hand sides at once: one BiCGSTAB recurrence
/// per column, run in lockstep so that the preconditioner and the matrix are applied to all
/// unconverged columns in one pass ([`Preconditioner::apply_block`], [`CsrMatrix::mul_vecs`]).
/// Each column gets exactly the iterates it would get alone; a column stops when it converges.
/// For a memory-bound multigrid cycle and two coordinates this reads the matrices once per step
/// instead of twice.
///
/// # Panics
/// If `A` is not square or the vector lengths differ from its size (caller bugs).
pub fn bicgstab_block_preconditioned(
    a: &CsrMatrix,
    rhs: &[&[f64]],
    x0: Option<&[&[f64]]>,
    preconditioner: &dyn Preconditioner,
    params: &IterativeParams,
) -> Vec<IterativeSolution> {
    struct Column {
        x: Vec<f64>,
        r: Vec<f64>,
        r_hat: Vec<f64>,
        p: Vec<f64>,
        v: Vec<f64>,
        p_hat: Vec<f64>,
        s: Vec<f64>,
        rho: f64,
        alpha: f64,
        omega: f64,
        bn: f64,
        restarts: usize,
        /// Set when the column stops: its iterations and why (None: converged or b = 0).
        done: Option<(usize, Option<&'static str>)>,
    }
    let n = a.rows();
    assert!(a.cols == n && rhs.iter().all(|b| b.len() == n), "dimensions");
    assert!(x0.is_none_or(|x| x.len() == rhs.len() && x.iter().all(|x| x.len() == n)), "dimensions");
    let max_iterations = params.max_iterations.unwrap_or((2 * n).max(100));
    let tolerance = params.tolerance;
    let drifted = Some("residual recurrence drifted from the true residual");
    let mut columns: Vec<Column> = rhs
        .iter()
        .enumerate()
        .map(|(c, b)| {
            let bn = norm(b);
            let x = if bn == 0.0 { vec![0.0; n] } else { x0.map_or_else(|| vec![0.0; n], |x| x[c].to_vec()) };
            let r = residual(a, &x, b);
            Column {
                x,
                r_hat: r.clone(),
                r,
                p: vec![0.0; n],
                v: vec![0.0; n],
                p_hat: Vec::new(),
                s: Vec::new(),
                rho: 1.0,
                alpha: 1.0,
                omega: 1.0,
                bn,
                restarts: 0,
                done: (bn == 0.0).then_some((0, None)),
            }
        })
        .collect();
    for it in 0..max_iterations {
        // The first half-step of every active column: convergence check, p.
        for (c, col) in columns.iter_mut().enumerate().filter(|(_, c)| c.done.is_none()) {
            if norm(&col.r) <= tolerance * col.bn {
                // The recurrence says converged; the true residual decides. On nonnormal
                // matrices the two drift apart: restart from the current iterate.
                let true_r = residual(a, &col.x, rhs[c]);
                if norm(&true_r) <= tolerance * col.bn || col.restarts == MAX_RESTARTS {
                    col.done = Some((it, drifted));
                    continue;
                }
                col.restarts += 1;
                col.r = true_r;
                col.r_hat.clone_from(&col.r);
                (col.rho, col.alpha, col.omega) = (1.0, 1.0, 1.0);
                col.v.fill(0.0);
                col.p.fill(0.0);
            }
            let rho_next = dot(&col.r_hat, &col.r);
            if rho_next == 0.0 || col.omega == 0.0 {
                col.done = Some((it, Some("BiCGSTAB breakdown (rho or omega is 0)")));
                continue;
            }
            let beta = (rho_next / col.rho) * (col.alpha / col.omega);
            col.rho = rho_next;
            let omega = col.omega;
            let Column { p, r, v, .. } = col;
            p.par_iter_mut()
                .zip(&*r)
                .zip(&*v)
                .with_min_len(DOT_CHUNK)
                .for_each(|((pi, ri), vi)| *pi = ri + beta * (*pi - omega * vi));
        }
        let active: Vec<usize> = (0..columns.len()).filter(|&k| columns[k].done.is_none()).collect();
        if active.is_empty() {
            break;
        }
        let ps: Vec<&[f64]> = active.iter().map(|&k| columns[k].p.as_slice()).collect();
        let p_hats = preconditioner.apply_block(&ps);
        let vs = a.mul_vecs(&p_hats.iter().map(Vec::as_slice).collect::<Vec<_>>());
        // The second half-step: s, and the columns that converge on it.
        let mut second = Vec::with_capacity(active.len());
        for ((&k, p_hat), v) in active.iter().zip(p_hats).zip(vs) {
            let col = &mut columns[k];
            col.v = v;
            let rv = dot(&col.r_hat, &col.v);
            if rv == 0.0 || !rv.is_finite() {
                col.done = Some((it, Some("BiCGSTAB breakdown (r̂·v is 0)")));
                continue;
            }
            col.alpha = col.rho / rv;
            let alpha = col.alpha;
            let mut s = vec![0.0; n];
            s.par_iter_mut()
                .zip(&col.r)
                .zip(&col.v)
                .with_min_len(DOT_CHUNK)
                .for_each(|((si, ri), vi)| *si = ri - alpha * vi);
            if norm(&s) <= tolerance * col.bn {
                axpy(alpha, &p_hat, &mut col.x);
                col.r = residual(a, &col.x, rhs[k]);
                if norm(&col.r) <= tolerance * col.bn || col.restarts == MAX_RESTARTS {
                    col.done = Some((it + 1, drifted));
                }
                // Else drifted: the check at the next step restarts from x.
                continue;
            }
            col.p_hat = p_hat;
            col.s = s;
            second.push(k);
        }
        if second.is_empty() {
            continue;
        }
        let ss: Vec<&[f64]> = second.iter().map(|&k| columns[k].s.as_slice()).collect();
        let s_hats = preconditioner.apply_block(&ss);
        let ts = a.mul_vecs(&s_hats.iter().map(Vec::as_slice).collect::<Vec<_>>());
        for ((&k, s_hat), t) in second.iter().zip(s_hats).zip(ts) {
            let col = &mut columns[k];
            let tt = dot(&t, &t);
            col.omega = if tt == 0.0 { 0.0 } else { dot(&t, &col.s) / tt };
            let (alpha, omega) = (col.alpha, col.omega);
            axpy(alpha, &col.p_hat, &mut col.x);
            axpy(omega, &s_hat, &mut col.x);
            let Column { r, s, .. } = col;
            r.par_iter_mut().zip(&*s).zip(&t).with_min_len(DOT_CHUNK).for_each(|((ri, si), ti)| *ri = si - omega * ti);
        }
    }
    columns
        .into_iter()
        .zip(rhs)
        .map(|(col, b)| {
            let (iterations, breakdown) = col.done.unwrap_or((max_iterations, Some("iteration limit")));
            finish(a, b, col.x, iterations, tolerance, breakdown)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pointweave_testkit::Rng;

    /// Dense Gaussian elimination with partial pivoting: the reference.
    fn dense_solve(a: &CsrMatrix, b: &[f64]) -> Vec<f64> {
        let n = a.rows();
        let mut m: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| a.get(i, j)).chain([b[i]]).collect()).collect();
        for c in 0..n {
            let p = (c..n).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs())).unwrap();
            m.swap(c, p);
            let (top, rest) = m.split_at_mut(c + 1);
            let pivot = &top[c];
            for row in rest {
                let f = row[c] / pivot[c];
                for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                    *x -= f * p;
                }
            }
        }
        let mut x = vec![0.0; n];
        for r in (0..n).rev() {
            x[r] = (m[r][n] - (r + 1..n).map(|k| m[r][k] * x[k]).sum::<f64>()) / m[r][r];
        }
        x
    }

    /// A random graph Laplacian plus a positive diagonal (SPD), or a row-normalized convex
    /// combination system `I − W` with a random share of rows touching the fixed boundary
    /// (a nonsymmetric M-matrix).
    fn system(rng: &mut Rng, n: usize, symmetric: bool) -> CsrMatrix {
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for i in 0..n {
            for _ in 0..3 {
                let j = rng.below(n);
                if j != i {
                    let w = rng.range(0.1, 2.0);
                    rows[i].push((j as u32, -w));
                    if symmetric {
                        rows[j].push((i as u32, -w));
                    }
                }
            }
        }
        for (i, row) in rows.iter_mut().enumerate() {
            let off: f64 = row.iter().map(|e| -e.1).sum();
            if symmetric {
                row.push((i as u32, off + rng.range(0.01, 1.0)));
            } else {
                // Normalize to a convex combination; a third of the rows also lean on the boundary.
                let boundary = if i % 3 == 0 { rng.range(0.1, 1.0) } else { 0.0 };
                let scale = 1.0 / (off + boundary).max(1e-300);
                for e in row.iter_mut() {
                    e.1 *= scale;
                }
                row.push((i as u32, 1.0));
            }
        }
        CsrMatrix::from_rows(n, rows).unwrap()
    }

    #[test]
    fn both_solvers_agree_with_dense_elimination() {
        let mut rng = Rng::new(41);
        for case in 0..40 {
            let n = 5 + rng.below(120);
            let symmetric = case % 2 == 0;
            let a = system(&mut rng, n, symmetric);
            let b: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let want = dense_solve(&a, &b);
            let scale = want.iter().map(|v| v.abs()).fold(1e-300, f64::max);
            let params = IterativeParams::default();
            let mut runs = vec![("bicgstab", bicgstab(&a, &b, None, &params))];
            if symmetric {
                runs.push(("cg", conjugate_gradient(&a, &b, None, &params)));
            }
            for (name, s) in runs {
                assert!(s.converged, "case {case} {name}: {s:?}");
                let err = s.x.iter().zip(&want).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max) / scale;
                assert!(err < 1e-7, "case {case} {name}: error {err}, residual {}", s.relative_residual);
            }
        }
    }

    #[test]
    fn limits_and_breakdowns_are_reported_not_panicked() {
        let mut rng = Rng::new(42);
        let a = system(&mut rng, 200, true);
        let b: Vec<f64> = (0..200).map(|_| rng.range(-1.0, 1.0)).collect();
        let few = IterativeParams { tolerance: 1e-14, max_iterations: Some(2) };
        let s = conjugate_gradient(&a, &b, None, &few);
        assert!(!s.converged && s.iterations == 2 && s.breakdown == Some("iteration limit"), "{s:?}");
        let s = bicgstab(&a, &b, None, &few);
        assert!(!s.converged && s.breakdown.is_some(), "{s:?}");
        // Zero right-hand side: x = 0 at once.
        let s = bicgstab(&a, &vec![0.0; 200], None, &IterativeParams::default());
        assert!(s.converged && s.x.iter().all(|&v| v == 0.0));
        // A zero diagonal entry is named as the reason.
        let z = CsrMatrix::from_rows(2, vec![vec![(1, 1.0)], vec![(0, 1.0), (1, 1.0)]]).unwrap();
        let s = bicgstab(&z, &[1.0, 1.0], None, &IterativeParams::default());
        assert_eq!(s.breakdown, Some("zero diagonal entry"));
        // Indefinite: CG says so.
        let ind = CsrMatrix::from_rows(2, vec![vec![(0, 1.0)], vec![(1, -1.0)]]).unwrap();
        let s = conjugate_gradient(&ind, &[1.0, 1.0], None, &IterativeParams::default());
        assert!(!s.converged && s.breakdown.is_some_and(|m| m.contains("positive definite")), "{s:?}");
    }

    #[test]
    fn block_cg_matches_column_by_column_cg() {
        let mut rng = Rng::new(41);
        let a = system(&mut rng, 300, true);
        let rhs: Vec<Vec<f64>> = (0..3).map(|_| (0..300).map(|_| rng.range(-1.0, 1.0)).collect()).collect();
        let mut with_zero = rhs.clone();
        with_zero[1] = vec![0.0; 300];
        let params = IterativeParams { tolerance: 1e-12, max_iterations: None };
        for b in [&rhs, &with_zero] {
            let refs: Vec<&[f64]> = b.iter().map(Vec::as_slice).collect();
            let block = conjugate_gradient_block(&a, &refs, None, &params);
            for (c, s) in block.iter().enumerate() {
                let single = conjugate_gradient(&a, refs[c], None, &params);
                assert!(s.converged && single.converged);
                assert_eq!(s.iterations, single.iterations, "column {c}");
                for (u, v) in s.x.iter().zip(&single.x) {
                    assert!((u - v).abs() <= 1e-13 * (1.0 + v.abs()));
                }
            }
        }
    }

    #[test]
    fn block_bicgstab_matches_column_by_column_bicgstab() {
        let mut rng = Rng::new(44);
        let a = system(&mut rng, 400, false);
        let jacobi = Jacobi::new(&a).unwrap();
        let rhs: Vec<Vec<f64>> = (0..3).map(|_| (0..400).map(|_| rng.range(-1.0, 1.0)).collect()).collect();
        let mut with_zero = rhs.clone();
        with_zero[1] = vec![0.0; 400];
        let params = IterativeParams { tolerance: 1e-12, max_iterations: None };
        for b in [&rhs, &with_zero] {
            let refs: Vec<&[f64]> = b.iter().map(Vec::as_slice).collect();
            let block = bicgstab_block_preconditioned(&a, &refs, None, &jacobi, &params);
            for (c, s) in block.iter().enumerate() {
                let single = bicgstab(&a, refs[c], None, &params);
                assert!(s.converged && single.converged, "column {c}");
                assert_eq!(s, &single, "column {c}");
            }
        }
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let mut rng = Rng::new(43);
        let a = system(&mut rng, 30_000, false);
        let b: Vec<f64> = (0..30_000).map(|_| rng.range(-1.0, 1.0)).collect();
        let solve = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| bicgstab(&a, &b, None, &IterativeParams::default()))
        };
        let (one, three) = (solve(1), solve(3));
        assert!(one.converged);
        assert_eq!(one, three);
    }
}
