//! A model of `SSE(λ)` for every λ at once, from one Lanczos run (Gauss quadrature; Golub and
//! Meurant, *Matrices, Moments and Quadrature*), so that the λ search of [`super::lambda`] needs
//! two or three true solves instead of about ten.
//!
//! With `K = Ω_F⁻¹ M Ω_F⁻¹` (`M = L_FFᵀ L_FF`) and, per data column, `g = Ω_F⁻¹ (M p_F + L_FFᵀ
//! L_FC x_C)`, the deviation of the Tikhonov solution is `Ω_F D = −λ (I + λK)⁻¹ g`, so
//!
//! ```text
//! SSE(λ) = Σ_columns  gᵀ f_λ(K) g,      f_λ(μ) = λ² / (1 + λμ)²,
//! ```
//!
//! a quadratic form of a function of `K`: the integral of `f_λ` against the spectral measure of
//! `K` seen from `g`. `k` Lanczos steps from `g/‖g‖` give a tridiagonal `T_k` whose eigenvalues
//! `θ_j` and squared first eigenvector components `w_j` are the `k`-point Gauss rule of that
//! measure: `SSE_k(λ) = Σ ‖g‖² Σ_j w_j f_λ(θ_j) = Σ ‖g‖² e₁ᵀ f_λ(T_k) e₁`. One run serves
//! every λ, and the model is evaluated in that last form, `‖g‖² ‖(I/λ + T_k)⁻¹ e₁‖²`: one
//! tridiagonal solve, `O(k)` per λ, where the eigen-decomposition of `T_k` costs `O(k²)`
//! (checked every 10 steps of a run that lasts to `k` = 1500, the decompositions alone took
//! 17 s on a 2000-point closed curve, against 4 ms for the whole search without the model).
//! Every even derivative of `f_λ` is positive and every odd one negative, so the Gauss rule is a
//! lower bound and the Gauss–Radau rule with a node fixed at 0 (the bottom of the spectrum of the
//! positive semidefinite `K`) an upper bound (Golub and Meurant, Thm. 6.4). Their λ for the target bracket
//! the true λ*; the run stops when they agree to 1% (checked every 10 steps) or after
//! [`MAX_STEPS`], and the model is the Gauss rule. (A plain "the λ has stopped moving" test is
//! not enough: the low end of the spectrum, which decides large λ, appears late, and the
//! estimate can stall for tens of steps before it does.)
//!
//! Each step costs one product with `K` for all columns together, about one CG iteration; a
//! run needs about as many steps as a CG solve at λ* needs iterations (both resolve the
//! spectrum down to `1/λ*`). Finite-precision Lanczos loses orthogonality, which duplicates
//! converged Ritz values but leaves the quadrature accurate (Golub and Strakoš 1994); no
//! reorthogonalization is done. The search uses the model as a predictor only and always
//! evaluates the true SSE at the λ it returns (`super::lambda`).

use rayon::prelude::*;

use super::tikhonov::TikhonovSolver;

/// Lanczos steps at most.
pub const MAX_STEPS: usize = 1500;

/// Steps between two checks of the model's λ.
const CHECK_EVERY: usize = 10;

/// The run stops when the λ of the lower (Gauss) and of the upper (Gauss–Radau) model for the
/// target agree to this in `ln λ`.
const LAMBDA_AGREEMENT: f64 = 0.01;

/// The Gauss-quadrature model of `SSE(λ)` (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct SseModel {
    /// Per data column: `‖g‖²` and the tridiagonal of the rule (diagonal, off-diagonal).
    columns: Vec<(f64, Vec<f64>, Vec<f64>)>,
    /// Lanczos steps done.
    pub steps: usize,
}

impl SseModel {
    /// The model's SSE at `λ ≥ 0` (`f64::INFINITY` gives the model of the limit, infinite when
    /// the rule has a node at 0).
    pub fn sse(&self, lambda: f64) -> f64 {
        if lambda <= 0.0 {
            return 0.0;
        }
        self.columns.iter().map(|(g2, diagonal, off)| g2 * resolvent_norm2(diagonal, off, 1.0 / lambda)).sum()
    }

    /// The λ in `[lo, hi]` at which the model's SSE is `target` (bisection on ln λ; the model is
    /// increasing in λ), or the nearer end when the target lies outside.
    pub fn lambda_for(&self, target: f64, lo: f64, hi: f64) -> f64 {
        let (mut a, mut b) = (lo.ln(), hi.ln());
        if self.sse(lo) >= target {
            return lo;
        }
        if self.sse(hi) <= target {
            return hi;
        }
        for _ in 0..200 {
            let mid = 0.5 * (a + b);
            if self.sse(mid.exp()) < target {
                a = mid;
            } else {
                b = mid;
            }
            if b - a < 1e-12 {
                break;
            }
        }
        (0.5 * (a + b)).exp()
    }
}

/// Runs the Lanczos process of the module docs for `solver` until the lower and upper model's λ
/// for `target` agree within `[lo, hi]`; `None` when there is
/// nothing to model (no free unknowns, or `g = 0` in every column: the data are already in the
/// null space and every λ gives SSE 0), or when the solver would factor at the model's lower
/// bound of λ* (then every solve of the search is direct, and cheaper than the run).
pub fn sse_model(solver: &mut TikhonovSolver, target: f64, lo: f64, hi: f64) -> Option<SseModel> {
    let starts = solver.quadrature_start_vectors();
    let n = starts.first().map_or(0, Vec::len);
    if n == 0 {
        return None;
    }
    struct Run {
        g2: f64,
        q: Vec<f64>,
        previous: Vec<f64>,
        beta_previous: f64,
        alphas: Vec<f64>,
        betas: Vec<f64>,
        done: bool,
    }
    let mut runs: Vec<Run> = starts
        .into_iter()
        .filter_map(|g| {
            let g2: f64 = g.iter().map(|v| v * v).sum();
            (g2 > 0.0 && g2.is_finite()).then(|| {
                let norm = g2.sqrt();
                Run {
                    g2,
                    q: g.iter().map(|v| v / norm).collect(),
                    previous: vec![0.0; n],
                    beta_previous: 0.0,
                    alphas: Vec::new(),
                    betas: Vec::new(),
                    done: false,
                }
            })
        })
        .collect();
    if runs.is_empty() {
        return None;
    }
    let model_of = |runs: &[Run], steps: usize| SseModel {
        columns: runs
            .iter()
            .map(|r| {
                let k = r.alphas.len();
                (r.g2, r.alphas.clone(), r.betas[..k.saturating_sub(1)].to_vec())
            })
            .collect(),
        steps,
    };
    // The Gauss–Radau rule with a node fixed at 0 (the bottom of K's spectrum), an upper bound
    // (module docs); a finished run's Gauss rule is exact and serves as both.
    let upper_of = |runs: &[Run], steps: usize| SseModel {
        columns: runs
            .iter()
            .map(|r| {
                let k = r.alphas.len();
                let (diagonal, off) = if r.done || r.betas.len() < k {
                    (r.alphas.clone(), r.betas[..k.saturating_sub(1)].to_vec())
                } else {
                    radau_rule(&r.alphas, &r.betas, 0.0)
                };
                (r.g2, diagonal, off)
            })
            .collect(),
        steps,
    };
    let max_steps = MAX_STEPS.min(n);
    for step in 1..=max_steps {
        let active: Vec<usize> = (0..runs.len()).filter(|&c| !runs[c].done).collect();
        if active.is_empty() {
            break;
        }
        let qs: Vec<&[f64]> = active.iter().map(|&c| runs[c].q.as_slice()).collect();
        let products = solver.apply_scaled_gram(&qs);
        for (&c, mut w) in active.iter().zip(products) {
            let run = &mut runs[c];
            let bp = run.beta_previous;
            w.par_iter_mut().zip(&run.previous).with_min_len(4096).for_each(|(wi, pi)| *wi -= bp * pi);
            let alpha: f64 = w.iter().zip(&run.q).map(|(a, b)| a * b).sum();
            w.par_iter_mut().zip(&run.q).with_min_len(4096).for_each(|(wi, qi)| *wi -= alpha * qi);
            run.alphas.push(alpha);
            let beta = w.iter().map(|v| v * v).sum::<f64>().sqrt();
            // An invariant subspace: the rule is exact.
            if beta <= 1e-13 * alpha.abs().max(f64::MIN_POSITIVE) || !beta.is_finite() {
                run.done = true;
                continue;
            }
            run.betas.push(beta);
            w.iter_mut().for_each(|v| *v /= beta);
            run.previous = std::mem::replace(&mut run.q, w);
            run.beta_previous = beta;
        }
        if step % CHECK_EVERY == 0 || runs.iter().all(|r| r.done) {
            let model = model_of(&runs, step);
            let upper = upper_of(&runs, step);
            if runs.iter().all(|r| r.done) {
                return Some(model);
            }
            let lambda_gauss = model.lambda_for(target, lo, hi);
            let lambda_radau = upper.lambda_for(target, lo, hi);
            // λ_radau ≤ λ* (the upper model's root): should the solver factor there, it factors
            // at every λ of the search, and a direct solve with the reused symbolic factor costs
            // a few products, far less than the run (a closed curve's runs never agree before
            // the step limit).
            if solver.solves_directly(lambda_radau) {
                return None;
            }
            if (lambda_gauss / lambda_radau).ln().abs() < LAMBDA_AGREEMENT {
                return Some(model);
            }
        }
    }
    Some(model_of(&runs, max_steps))
}

/// `‖(εI + T)⁻¹ e₁‖²` for the symmetric tridiagonal `T` (`diagonal`, `off`: one entry fewer)
/// and `ε ≥ 0`: the Gauss rule of `f_λ` at `λ = 1/ε` (module docs), by the Thomas algorithm,
/// stable without pivoting for the positive definite `εI + T`. Infinite when a pivot is not
/// positive (`T` singular at `ε = 0`, or round-off below the bottom of its spectrum).
pub fn resolvent_norm2(diagonal: &[f64], off: &[f64], epsilon: f64) -> f64 {
    let k = diagonal.len();
    if k == 0 {
        return 0.0;
    }
    // Forward elimination of (εI + T) y = e₁: c the eliminated super-diagonal, d the right side.
    let mut c = vec![0.0; k];
    let mut d = vec![0.0; k];
    let mut pivot = epsilon + diagonal[0];
    for i in 0..k {
        if i > 0 {
            pivot = epsilon + diagonal[i] - off[i - 1] * c[i - 1];
        }
        if !(pivot > 0.0 && pivot.is_finite()) {
            return f64::INFINITY;
        }
        if i + 1 < k {
            c[i] = off[i] / pivot;
        }
        d[i] = if i == 0 { 1.0 / pivot } else { -off[i - 1] * d[i - 1] / pivot };
    }
    let mut y = d[k - 1];
    let mut total = y * y;
    for i in (0..k - 1).rev() {
        y = d[i] - c[i] * y;
        total += y * y;
    }
    total
}

/// The Gauss–Radau rule with a node fixed at `a`, as its tridiagonal (diagonal, off-diagonal):
/// `T_k` extended by the next off-diagonal `β_k` (`betas` has `k` entries) and the diagonal
/// `a + δ_k`, where `(T_k − aI) δ = β_k² e_k` (Golub 1973).
pub fn radau_rule(alphas: &[f64], betas: &[f64], a: f64) -> (Vec<f64>, Vec<f64>) {
    let k = alphas.len();
    assert_eq!(betas.len(), k, "the next off-diagonal");
    // Tridiagonal solve (Thomas) of (T_k − aI) δ = β_k² e_k.
    let mut c = vec![0.0; k];
    let mut d = vec![0.0; k];
    let rhs = |i: usize| if i + 1 == k { betas[k - 1] * betas[k - 1] } else { 0.0 };
    let mut denominator = alphas[0] - a;
    c[0] = if k > 1 { betas[0] / denominator } else { 0.0 };
    d[0] = rhs(0) / denominator;
    for i in 1..k {
        denominator = alphas[i] - a - betas[i - 1] * c[i - 1];
        if i + 1 < k {
            c[i] = betas[i] / denominator;
        }
        d[i] = (rhs(i) - betas[i - 1] * d[i - 1]) / denominator;
    }
    let delta_last = d[k - 1];
    let mut extended = alphas.to_vec();
    extended.push(a + delta_last);
    (extended, betas.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Gauss rule of the tridiagonal `T` (diagonal `alphas`, off-diagonal `betas`): its
    /// eigenvalues and the squares of its eigenvectors' first components (Golub–Welsch), by the
    /// implicit QL iteration tracking only the first row of the eigenvector matrix (O(k²)).
    pub fn gauss_rule(alphas: &[f64], betas: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let n = alphas.len();
        let mut d = alphas.to_vec();
        let mut e: Vec<f64> = (0..n).map(|i| if i + 1 < n { betas[i] } else { 0.0 }).collect();
        let mut z = vec![0.0; n];
        if n > 0 {
            z[0] = 1.0;
        }
        for l in 0..n {
            let mut iterations = 0;
            loop {
                let mut m = l;
                while m + 1 < n {
                    let dd = d[m].abs() + d[m + 1].abs();
                    if e[m].abs() <= f64::EPSILON * dd {
                        break;
                    }
                    m += 1;
                }
                if m == l || iterations >= 60 {
                    break;
                }
                iterations += 1;
                let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
                let mut r = g.hypot(1.0);
                g = d[m] - d[l] + e[l] / (g + r.copysign(g));
                let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
                let mut underflow = false;
                for i in (l..m).rev() {
                    let f = s * e[i];
                    let b = c * e[i];
                    r = f.hypot(g);
                    e[i + 1] = r;
                    if r == 0.0 {
                        d[i + 1] -= p;
                        e[m] = 0.0;
                        underflow = true;
                        break;
                    }
                    s = f / r;
                    c = g / r;
                    g = d[i + 1] - p;
                    r = (d[i] - g) * s + 2.0 * c * b;
                    p = s * r;
                    d[i + 1] = g + p;
                    g = c * r - b;
                    let zf = z[i + 1];
                    z[i + 1] = s * z[i] + c * zf;
                    z[i] = c * z[i] - s * zf;
                }
                if underflow {
                    continue;
                }
                d[l] -= p;
                e[l] = g;
                e[m] = 0.0;
            }
        }
        let weights = z.iter().map(|v| v * v).collect();
        (d, weights)
    }

    #[test]
    fn the_gauss_rule_of_a_tridiagonal_matrix_matches_its_dense_eigen_decomposition() {
        // T = tridiag(-1, 2, -1) of size 6: eigenvalues 2 − 2 cos(jπ/7), first components
        // √(2/7) sin(jπ/7).
        let k = 6;
        let (nodes, weights) = gauss_rule(&vec![2.0; k], &vec![-1.0; k - 1]);
        let mut pairs: Vec<(f64, f64)> = nodes.into_iter().zip(weights).collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (j, (theta, w)) in pairs.iter().enumerate() {
            let t = (j + 1) as f64 * std::f64::consts::PI / 7.0;
            assert!((theta - (2.0 - 2.0 * t.cos())).abs() < 1e-12, "{theta}");
            assert!((w - 2.0 / 7.0 * t.sin().powi(2)).abs() < 1e-12, "{w}");
        }
        let total: f64 = pairs.iter().map(|p| p.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_radau_rule_has_its_fixed_node_and_brackets_the_integral_with_the_gauss_rule() {
        // The measure of T = tridiag(-1, 2, -1) of size 40 seen from e1, and f = λ²/(1 + λμ)².
        let n = 40;
        let (exact_nodes, exact_weights) = gauss_rule(&vec![2.0; n], &vec![-1.0; n - 1]);
        let lambda = 30.0;
        let f = |mu: f64| (lambda / (1.0 + lambda * mu)).powi(2);
        let exact: f64 = exact_nodes.iter().zip(&exact_weights).map(|(&m, &w)| w * f(m)).sum();
        for k in [3, 6, 10] {
            let (gn, gw) = gauss_rule(&vec![2.0; k], &vec![-1.0; k - 1]);
            let (rd, ro) = radau_rule(&vec![2.0; k], &vec![-1.0; k], 0.0);
            let (rn, rw) = gauss_rule(&rd, &ro);
            assert!(rn.iter().any(|&x| x.abs() < 1e-10), "a node at 0: {rn:?}");
            let gauss: f64 = gn.iter().zip(&gw).map(|(&m, &w)| w * f(m)).sum();
            let radau: f64 = rn.iter().zip(&rw).map(|(&m, &w)| w * f(m)).sum();
            assert!(gauss <= exact && exact <= radau, "k {k}: {gauss} ≤ {exact} ≤ {radau}");
            // The tridiagonal solves give the same rules.
            let by_solve = resolvent_norm2(&vec![2.0; k], &vec![-1.0; k - 1], 1.0 / lambda);
            assert!((by_solve / gauss - 1.0).abs() < 1e-12, "k {k}: {by_solve} vs {gauss}");
            let by_solve = resolvent_norm2(&rd, &ro, 1.0 / lambda);
            assert!((by_solve / radau - 1.0).abs() < 1e-10, "k {k}: {by_solve} vs {radau}");
        }
    }
}
