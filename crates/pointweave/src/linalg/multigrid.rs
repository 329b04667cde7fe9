//! Smoothed-aggregation multigrid for a one-parameter family of symmetric positive definite
//! systems `A(λ) = B + λ M`, used as the preconditioner of conjugate gradients (ALGORITHMS.md
//! §9.6: the normal equations `Ω² + λ LᵀL` of the smoothing chapter, solved for many λ).
//!
//! Jacobi-preconditioned CG needs about `√κ` iterations, and `κ(Ω² + λLᵀL)` grows like `λ`: at
//! the λ that noise removal on a million points needs (about 2,000), that is thousands of
//! iterations per solve. A multigrid V-cycle removes the smooth error modes that Jacobi cannot,
//! so the iteration count stays in the tens whatever λ.
//!
//! **Built once for the whole family.** The aggregates and prolongators depend only on `M`:
//! points are grouped by their strong connections in `M` (`|m_ij| ≥ θ √(m_ii m_jj)`, θ = 0.1,
//! which for `M = LᵀL` of a normalized Laplacian keeps the 1-ring and drops the weaker 2-ring),
//! the tentative prolongator is the normalized indicator of the aggregates (the constants, the
//! null space of a Laplacian), and it is smoothed by one damped Jacobi step of `M`,
//! `P = (I − ω D_M⁻¹ M) P₀`, ω = 4/(3 ρ(D_M⁻¹M)). Because `P` does not depend on λ, both Galerkin
//! products `B_c = PᵀBP` and `M_c = PᵀMP` are formed once and every λ only adds them:
//! `A_c(λ) = B_c + λ M_c` is exactly `Pᵀ A(λ) P`. (Smoothing `P` with `M` rather than with `A(λ)`
//! is what makes that possible; where λ is small enough for `B` to matter, `A(λ)` is well
//! conditioned and CG needs few iterations with any preconditioner.) Coarsening stops at 500
//! unknowns or when a level shrinks by less than a fifth; the coarsest system is factored densely.
//!
//! **Per λ** ([`MultigridHierarchy::at`]): the coarse matrices are summed, the spectral radius of
//! `D⁻¹A` estimated on every level by 15 power steps (times 1.1), and the coarsest level factored
//! by dense Cholesky. The V-cycle smooths by a Chebyshev polynomial of degree 3 in `D⁻¹A` on
//! `[ρ/30, 1.1 ρ]` before and after the coarse correction: the same polynomial both times, so the
//! cycle is a symmetric positive definite operator, as CG requires. Every product is a
//! row-parallel CSR product and every reduction is chunked in order: the result has the same bits
//! for any thread count.

use rayon::prelude::*;

use super::krylov::{axpy, dot, LinearOperator, Preconditioner};
use super::CsrMatrix;

/// Options of a [`MultigridHierarchy`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MultigridParams {
    /// Strength threshold θ of the aggregation (module docs). Default 0.1, which for `LᵀL`
    /// aggregates a point with its 1-ring; with candidates ([`Self::directions`] > 0) each
    /// aggregate carries three coarse unknowns and should be larger: [`CANDIDATE_STRENGTH`].
    pub strength: f64,
    /// Size at or below which a level is solved directly. Default 500.
    pub coarse_size: usize,
    /// Levels at most, the fine one included. Default 16.
    pub max_levels: usize,
    /// Degree of the Chebyshev smoother. Default 3.
    pub smoother_degree: usize,
    /// Directions of the candidates kept per aggregate besides the constant
    /// ([`MultigridHierarchy::build_with_candidates`]): 2 for a surface. Default 2.
    pub directions: usize,
}

impl Default for MultigridParams {
    fn default() -> Self {
        MultigridParams { strength: 0.1, coarse_size: 500, max_levels: 16, smoother_degree: 3, directions: 2 }
    }
}

/// The strength threshold for aggregates that carry the constant and two directions: 0.03
/// takes in most of the 2-ring of `LᵀL`, so that a level still shrinks about sevenfold.
/// (Measured on a 200k-point noisy sphere, `LᵀL` of its 10-NN Laplacian, CG to 1e-10 from zero:
/// at λ = 10³, 10⁴, 10⁵ constants only with θ = 0.1 took 40, 67, 110 iterations; the
/// candidates with θ = 0.03 took 27, 42, 58, and Jacobi 421, 1202, 3457. Wall time against
/// Jacobi: equal at 10³, 2.1× faster at 10⁴, 4.7× at 10⁵.)
pub const CANDIDATE_STRENGTH: f64 = 0.03;

/// Lanczos steps of a spectral radius estimate.
const LANCZOS_STEPS: usize = 20;

/// Safety factor on an estimated spectral radius.
const RADIUS_MARGIN: f64 = 1.1;

/// Lower end of the Chebyshev interval, as a fraction of its upper end.
const CHEBYSHEV_RATIO: f64 = 30.0;

/// Largest coarsest level factored densely (a coarsening that stalls above it is smoothed only).
const DENSE_LIMIT: usize = 2000;

/// Factor on the coarse correction of a nonsymmetric hierarchy (plain aggregation). A piecewise
/// constant prolongator represents smooth errors with the energy of a staircase, so the Galerkin
/// coarse operator is too stiff and its correction too short, by about the coarsening factor's
/// square root in 2D (Vaněk, Brezina; Notay's "over-correction"). Measured on the meshless
/// systems of the disc height field (`meshless_solvers`, 50k unknowns, BiCGSTAB to 1e-10):
/// 1.0 → 31 iterations, 1.3 → 25, 1.6 → 22, 2.0 → 18, 2.5 and 3.0 → 17.5.
const OVER_CORRECTION: f64 = 2.0;

/// First level of a nonsymmetric hierarchy that visits its coarser level twice per cycle (a
/// W-cycle from there down; the fine level visits level 1 once, the coarsest is solved exactly).
/// Plain aggregation loses accuracy level by level, and a V-cycle's iterations grow with the
/// number of levels (24 at 50k unknowns, 42 at 1M); doubling the visits where the levels are
/// small restores most of it for a few percent more work per cycle. Measured on the meshless
/// system of the 1M-point disc with four holes (`benches/compare_mesh.py`, 939,105 unknowns,
/// BiCGSTAB to 1e-10, 2 threads): V-cycle 38 + 35 iterations in 2.5–2.8 s; W from level 1 (this)
/// 21 + 21 in 1.6–1.7 s; W from level 2 only (levels 2 and 3) 21 + 21 in 1.6–1.7 s; W at every
/// level (from 0) 17 + 21 in 1.7 s; a second visit of level 1 alone 98 + 82 (the fine level's
/// over-correction then overshoots). The triangles of the meshless pipeline are unchanged. The
/// symmetric family keeps its V-cycle (a second visit would need a convergent cycle to stay
/// positive definite for CG).
const W_FROM_LEVEL: usize = 1;

/// Marks a point in no aggregate yet.
const UNSET: u32 = u32::MAX;

/// The λ-independent part of the multigrid for `A(λ) = B + λ M` (module docs).
#[derive(Clone, Debug)]
pub struct MultigridHierarchy {
    /// `prolongators[l]` maps level `l + 1` to level `l`; `restrictions[l]` is its transpose.
    prolongators: Vec<CsrMatrix>,
    restrictions: Vec<CsrMatrix>,
    /// `(B_l, M_l)` of the coarse levels `l = 1, 2, …` (index `l − 1`).
    coarse: Vec<(CsrMatrix, CsrMatrix)>,
    smoother_degree: usize,
    /// Whether the operators are symmetric ([`Self::build_single`] of a nonsymmetric matrix
    /// is not): it decides the smoother bounds and the factor of the coarsest level.
    symmetric: bool,
}

impl MultigridHierarchy {
    /// Builds the hierarchy of `B + λ M` (`B`, `M` square of the same size, symmetric, `B`
    /// positive definite and `M` positive semidefinite; not checked).
    ///
    /// # Panics
    /// If the shapes differ (a caller bug).
    pub fn build(b: &CsrMatrix, m: &CsrMatrix, params: &MultigridParams) -> Self {
        Self::build_with_candidates(b, m, &[], params)
    }

    /// [`build`](Self::build) with near-null-space candidates besides the constants: up to three
    /// vectors (the data coordinates of a surface, whose affine functions a Laplacian with linear
    /// precision nearly annihilates, so `LᵀL` does too). Each aggregate then gets the constant
    /// and the `params.directions` strongest directions of the candidates on it as coarse
    /// unknowns (module docs).
    ///
    /// # Panics
    /// If the shapes differ, a candidate's length differs from the size, or there are more than
    /// three (caller bugs).
    pub fn build_with_candidates(
        b: &CsrMatrix,
        m: &CsrMatrix,
        candidates: &[&[f64]],
        params: &MultigridParams,
    ) -> Self {
        Self::build_from(b, m, candidates, params, true, false)
    }

    /// The hierarchy of one square matrix `A` with a positive diagonal, symmetric or not: the
    /// convex-combination systems of chapters 3, 6 and 7 (M-matrices: nonpositive off-diagonal
    /// entries, rows weakly diagonally dominant, strictly where a row touches the fixed border).
    /// Use the cycle with `λ = 0` ([`Self::at`]`(0.0, a, …)`).
    ///
    /// * **Symmetric `A`:** the smoothed aggregation of [`Self::build`]`(a, a)`, a symmetric
    ///   positive definite cycle for conjugate gradients.
    /// * **Nonsymmetric `A`:** aggregates from the strength of the symmetric part
    ///   `S = (A + Aᵀ)/2`, but *plain* aggregation: the tentative prolongator is not smoothed,
    ///   and the coarse operators `A_c = P₀ᵀ A P₀` sum the entries between aggregates, so every
    ///   level is again an M-matrix with a positive diagonal. (Smoothing `P` with `S` fails: the
    ///   symmetric part of a row-dominant M-matrix is indefinite wherever a column's weights sum
    ///   to more than its row's, and measured on the meshless systems the Galerkin products lost
    ///   their positive diagonal two levels down.) The coarse correction is scaled by
    ///   2 (over-correction: a piecewise constant prolongator makes the coarse operator too stiff),
    ///   the levels from the first coarse one down are visited twice per cycle (a W-cycle there,
    ///   which keeps the iterations from growing with the levels), the smoothers use the Gershgorin bound whatever `bounds` says
    ///   (Lanczos assumes symmetry), and the coarsest level is factored by dense LU. The cycle is
    ///   a fixed nonsymmetric map: the preconditioner of
    ///   [`super::krylov::bicgstab_preconditioned`].
    ///
    /// Why multigrid: the Jacobi-preconditioned Krylov solvers need `O(√n)` iterations on these
    /// systems (their condition number grows like `n`), thousands at a million unknowns, and a
    /// sparse LU's factors grow like `n log n` (2.5 GB at a million); with the cycle BiCGSTAB
    /// needs about twenty iterations whatever `n`, in memory proportional to `nnz(A)`.
    ///
    /// # Panics
    /// If `a` is not square (a caller bug).
    pub fn build_single(a: &CsrMatrix, params: &MultigridParams) -> Self {
        assert_eq!(a.cols, a.rows(), "shapes");
        let symmetric = super::solve::asymmetric_row(a).is_none();
        Self::build_from(a, &symmetric_part(a), &[], params, symmetric, true)
    }

    fn build_from(
        b: &CsrMatrix,
        m: &CsrMatrix,
        candidates: &[&[f64]],
        params: &MultigridParams,
        symmetric: bool,
        single: bool,
    ) -> Self {
        assert!(b.rows() == m.rows() && b.cols == m.cols && m.cols == m.rows(), "shapes");
        assert!(candidates.len() <= 3 && candidates.iter().all(|c| c.len() == m.rows()), "candidates");
        let mut hierarchy = MultigridHierarchy {
            prolongators: Vec::new(),
            restrictions: Vec::new(),
            coarse: Vec::new(),
            smoother_degree: params.smoother_degree.max(1),
            symmetric,
        };
        let n = m.rows();
        let directions = if candidates.is_empty() { 0 } else { params.directions.min(3) };
        // Candidate rows: [constant, c1, c2, c3] per unknown (missing ones 0).
        let mut basis: Vec<[f64; 4]> = (0..n)
            .map(|i| {
                let c = |k: usize| candidates.get(k).map_or(0.0, |c| c[i]);
                [1.0, c(0), c(1), c(2)]
            })
            .collect();
        // Unknowns of each node: node k owns `node_start[k]..node_start[k + 1]`.
        let mut node_start: Vec<usize> = (0..=n).collect();
        // The level being coarsened is the last coarse one, or the fine `b`, `m` themselves:
        // borrowed, never copied (a copy of the fine matrices cost a second of page faults at
        // a million unknowns).
        let mut coarse: Vec<(CsrMatrix, CsrMatrix)> = Vec::new();
        loop {
            let (cur_b, cur_m) = coarse.last().map_or((b, m), |(x, y)| (x, y));
            if cur_m.rows() <= params.coarse_size.max(1) || coarse.len() + 1 >= params.max_levels.max(1) {
                break;
            }
            let nodes = node_start.len() - 1;
            let strength = node_strength(cur_m, &node_start);
            let (aggregate, count) = aggregate(&strength, params.strength);
            if count == 0 || count as f64 > 0.8 * nodes as f64 {
                break;
            }
            let (p0, next_basis, next_start) =
                tentative_prolongator(&aggregate, count, &node_start, &basis, directions);
            if p0.cols as f64 > 0.8 * cur_m.rows() as f64 {
                break;
            }
            // Plain aggregation for a nonsymmetric matrix (`build_single`).
            let p = if symmetric { smooth_prolongator(cur_m, p0) } else { p0 };
            let pt = p.transpose();
            let next_b = pt.mul_mat(&cur_b.mul_mat(&p));
            // For one matrix, `M` is the symmetric part of `B` on every level (`Pᵀ S P` is the
            // symmetric part of `Pᵀ A P`): no second triple product.
            let next_m = if single { symmetric_part(&next_b) } else { pt.mul_mat(&cur_m.mul_mat(&p)) };
            hierarchy.prolongators.push(p);
            hierarchy.restrictions.push(pt);
            coarse.push((next_b, next_m));
            (basis, node_start) = (next_basis, next_start);
        }
        hierarchy.coarse = coarse;
        hierarchy
    }

    /// Replaces `B` (the same size; the data weights of a reweighting): the aggregates and
    /// prolongators stay, the coarse `B_l` are formed again.
    ///
    /// # Panics
    /// If the size differs (a caller bug).
    pub fn replace_b(&mut self, b: &CsrMatrix) {
        for level in 0..self.prolongators.len() {
            let cur = if level == 0 { b } else { &self.coarse[level - 1].0 };
            let p = &self.prolongators[level];
            assert_eq!(cur.rows(), p.rows(), "size");
            self.coarse[level].0 = self.restrictions[level].mul_mat(&cur.mul_mat(p));
        }
    }

    /// Number of levels, the fine one included.
    pub fn levels(&self) -> usize {
        self.coarse.len() + 1
    }

    /// Unknowns per level, fine first (the fine size is the prolongators' row count, or `None`
    /// for a one-level hierarchy).
    pub fn sizes(&self) -> Vec<usize> {
        self.prolongators
            .first()
            .map(CsrMatrix::rows)
            .into_iter()
            .chain(self.coarse.iter().map(|(_, m)| m.rows()))
            .collect()
    }

    /// Stored entries of the coarse operators `M_l` together (the operator complexity is
    /// `1 + this / nnz(A)`).
    pub fn coarse_nonzeros(&self) -> usize {
        self.coarse.iter().map(|(_, m)| m.nnz()).sum()
    }

    /// The preconditioner for one λ, with `a` the fine matrix `B + λ M` (the caller's, borrowed),
    /// smoothing up to the spectral bound `bounds` says.
    /// `None` when the coarsest system is not numerically positive definite (then use Jacobi).
    pub fn at<'a>(&'a self, lambda: f64, a: &'a CsrMatrix, bounds: SmootherBounds) -> Option<Multigrid<'a>> {
        self.at_with(lambda, a, a, bounds)
    }

    /// [`at`](Self::at) with the fine-level products taken from `fine` (the same map as `a`, in a
    /// cheaper form, e.g. `Ω² + λ Lᵀ(L x)` through `L`); `a` serves the set-up only (diagonal,
    /// spectral bounds, and the coarsest level of a one-level hierarchy).
    pub fn at_with<'a>(
        &'a self,
        lambda: f64,
        a: &'a CsrMatrix,
        fine: &'a dyn LinearOperator,
        bounds: SmootherBounds,
    ) -> Option<Multigrid<'a>> {
        assert_eq!(fine.size(), a.rows(), "the fine operator's size");
        let mut operators: Vec<CsrMatrix> =
            self.coarse.iter().map(|(b, m)| if lambda == 0.0 { b.clone() } else { b.add_scaled(lambda, m) }).collect();
        let bounds = if self.symmetric { bounds } else { SmootherBounds::Gershgorin };
        let mut smoothers = Vec::with_capacity(self.levels());
        for level in 0..self.levels() {
            let op = if level == 0 { a } else { &operators[level - 1] };
            smoothers.push(Smoother::new(op, bounds)?);
        }
        let coarsest = if self.coarse.is_empty() { a } else { operators.last().expect("a coarse level") };
        let dense = if coarsest.rows() <= DENSE_LIMIT {
            if self.symmetric {
                DenseCholesky::factor(coarsest).map(DenseFactor::Cholesky)
            } else {
                DenseLu::factor(coarsest).map(DenseFactor::Lu)
            }
        } else {
            None
        };
        // Without a dense factor (a one-level hierarchy of a large matrix), the coarsest level is
        // only smoothed.
        if dense.is_none() && coarsest.rows() <= DENSE_LIMIT {
            return None;
        }
        operators.shrink_to_fit();
        Some(Multigrid { hierarchy: self, fine, operators, smoothers, coarsest: dense })
    }
}

/// `(A + Aᵀ) / 2`.
fn symmetric_part(a: &CsrMatrix) -> CsrMatrix {
    let mut s = a.add_scaled(1.0, &a.transpose());
    s.values.par_iter_mut().with_min_len(4096).for_each(|v| *v *= 0.5);
    s
}

/// The upper end of the Chebyshev smoothers' interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SmootherBounds {
    /// 1.1 × the Lanczos estimate of `ρ(D⁻¹A)` (at most the Gershgorin bound): the sharper
    /// smoother; an estimate that falls short of `ρ` by more than 10% makes the cycle
    /// indefinite, which CG detects (`r·Br < 0`).
    Estimated,
    /// The Gershgorin bound `max_i Σ_j |a_ij| / a_ii ≥ ρ(D⁻¹A)`: always positive definite.
    Gershgorin,
}

/// The multigrid V-cycle for one λ: a [`Preconditioner`].
pub struct Multigrid<'a> {
    hierarchy: &'a MultigridHierarchy,
    fine: &'a dyn LinearOperator,
    /// `A_l` of the coarse levels.
    operators: Vec<CsrMatrix>,
    smoothers: Vec<Smoother>,
    coarsest: Option<DenseFactor>,
}

impl std::fmt::Debug for Multigrid<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Multigrid").field("levels", &self.hierarchy.levels()).field("fine", &self.fine.size()).finish()
    }
}

impl<'a> Multigrid<'a> {
    fn operator(&self, level: usize) -> &(dyn LinearOperator + 'a) {
        if level == 0 {
            self.fine
        } else {
            &self.operators[level - 1]
        }
    }

    /// One cycle from a zero guess for each right-hand side (a V-cycle; for a nonsymmetric
    /// hierarchy a W-cycle from [`W_FROM_LEVEL`] down): approximations of `A_level⁻¹ b_c`,
    /// all columns through each matrix in one pass.
    fn cycle(&self, level: usize, bs: &[&[f64]]) -> Vec<Vec<f64>> {
        let a = self.operator(level);
        let smoother = &self.smoothers[level];
        let degree = self.hierarchy.smoother_degree;
        if level + 1 == self.hierarchy.levels() {
            if let Some(dense) = &self.coarsest {
                return bs.iter().map(|b| dense.solve(b)).collect();
            }
            let mut xs: Vec<Vec<f64>> = bs.iter().map(|b| vec![0.0; b.len()]).collect();
            for _ in 0..4 {
                smoother.smooth(a, bs, &mut xs, degree);
            }
            return xs;
        }
        let mut xs: Vec<Vec<f64>> = bs.iter().map(|b| vec![0.0; b.len()]).collect();
        smoother.smooth(a, bs, &mut xs, degree);
        let rs = residuals(a, &xs, bs);
        let coarse_rs = self.hierarchy.restrictions[level].mul_vecs(&as_slices(&rs));
        let mut coarse_xs = self.cycle(level + 1, &as_slices(&coarse_rs));
        if !self.hierarchy.symmetric && level >= W_FROM_LEVEL && level + 2 < self.hierarchy.levels() {
            // A second visit of the coarser level (W-cycle below the first coarse level): one
            // more cycle on the residual of the first visit's solution. Not at the coarsest
            // level, which is solved exactly.
            let r2 = residuals(self.operator(level + 1), &coarse_xs, &as_slices(&coarse_rs));
            let e2 = self.cycle(level + 1, &as_slices(&r2));
            for (x, e) in coarse_xs.iter_mut().zip(&e2) {
                axpy(1.0, e, x);
            }
        }
        let corrections = self.hierarchy.prolongators[level].mul_vecs(&as_slices(&coarse_xs));
        let scale = if self.hierarchy.symmetric { 1.0 } else { OVER_CORRECTION };
        for (x, c) in xs.iter_mut().zip(&corrections) {
            axpy(scale, c, x);
        }
        smoother.smooth(a, bs, &mut xs, degree);
        xs
    }
}

impl Preconditioner for Multigrid<'_> {
    fn apply(&self, r: &[f64]) -> Vec<f64> {
        self.cycle(0, &[r]).pop().expect("one column")
    }

    fn apply_block(&self, rs: &[&[f64]]) -> Vec<Vec<f64>> {
        self.cycle(0, rs)
    }
}

fn as_slices(columns: &[Vec<f64>]) -> Vec<&[f64]> {
    columns.iter().map(Vec::as_slice).collect()
}

/// `b_c − A x_c` for every column.
fn residuals(a: &dyn LinearOperator, xs: &[Vec<f64>], bs: &[&[f64]]) -> Vec<Vec<f64>> {
    a.apply_block(&as_slices(xs))
        .into_iter()
        .zip(bs)
        .map(|(ax, b)| {
            let mut r = ax;
            r.par_iter_mut().zip(*b).with_min_len(4096).for_each(|(ri, bi)| *ri = bi - *ri);
            r
        })
        .collect()
}

/// Chebyshev smoothing in `D⁻¹A` on `[hi/30, hi]`.
#[derive(Clone, Debug)]
struct Smoother {
    inv_diag: Vec<f64>,
    hi: f64,
}

impl Smoother {
    /// `None` for a diagonal entry that is not positive and finite.
    fn new(a: &CsrMatrix, bounds: SmootherBounds) -> Option<Self> {
        let inv_diag: Option<Vec<f64>> =
            a.diagonal().into_iter().map(|d| (d > 0.0 && d.is_finite()).then(|| 1.0 / d)).collect();
        let inv_diag = inv_diag?;
        let gershgorin =
            (0..a.rows()).map(|i| a.row(i).1.iter().map(|v| v.abs()).sum::<f64>() * inv_diag[i]).fold(0.0f64, f64::max);
        let hi = match bounds {
            SmootherBounds::Estimated => gershgorin.min(RADIUS_MARGIN * spectral_radius(a, &inv_diag)),
            SmootherBounds::Gershgorin => gershgorin,
        };
        (hi > 0.0 && hi.is_finite()).then_some(Smoother { inv_diag, hi })
    }

    /// `x ← x + q(D⁻¹A) D⁻¹ (b − A x)` for the Chebyshev polynomial `q` of the given degree
    /// (Saad, Iterative Methods, Alg. 12.1, on the Jacobi-preconditioned system), every column.
    fn smooth(&self, a: &dyn LinearOperator, bs: &[&[f64]], xs: &mut [Vec<f64>], degree: usize) {
        let lo = self.hi / CHEBYSHEV_RATIO;
        let theta = 0.5 * (self.hi + lo);
        let delta = 0.5 * (self.hi - lo);
        let sigma = theta / delta;
        let mut rho = 1.0 / sigma;
        let mut rs: Vec<Vec<f64>> = if xs.iter().all(|x| x.iter().all(|&v| v == 0.0)) {
            bs.iter().map(|b| b.to_vec()).collect()
        } else {
            residuals(a, xs, bs)
        };
        let mut ds: Vec<Vec<f64>> = rs
            .iter()
            .map(|r| r.par_iter().zip(&self.inv_diag).with_min_len(4096).map(|(ri, di)| ri * di / theta).collect())
            .collect();
        for _ in 1..degree {
            for (x, d) in xs.iter_mut().zip(&ds) {
                axpy(1.0, d, x);
            }
            let ads = a.apply_block(&as_slices(&ds));
            let rho_next = 1.0 / (2.0 * sigma - rho);
            let (c1, c2) = (rho_next * rho, 2.0 * rho_next / delta);
            for ((r, ad), d) in rs.iter_mut().zip(&ads).zip(ds.iter_mut()) {
                axpy(-1.0, ad, r);
                d.par_iter_mut()
                    .zip(&*r)
                    .zip(&self.inv_diag)
                    .with_min_len(4096)
                    .for_each(|((di, ri), inv)| *di = c1 * *di + c2 * ri * inv);
            }
            rho = rho_next;
        }
        for (x, d) in xs.iter_mut().zip(&ds) {
            axpy(1.0, d, x);
        }
    }
}

/// An estimate of the spectral radius of `D⁻¹A` (`inv_diag` = `D⁻¹`, `A` symmetric with a
/// positive diagonal, so `D⁻¹A` is similar to the symmetric `D^{-1/2} A D^{-1/2}`): the largest
/// Ritz value of [`LANCZOS_STEPS`] Lanczos steps from a fixed pseudo-random start. Ritz values
/// approach the ends of the spectrum from inside, much faster than a power iteration.
fn spectral_radius(a: &CsrMatrix, inv_diag: &[f64]) -> f64 {
    let n = a.rows();
    if n == 0 {
        return 0.0;
    }
    let root: Vec<f64> = inv_diag.iter().map(|v| v.sqrt()).collect();
    let apply = |q: &[f64]| -> Vec<f64> {
        let y: Vec<f64> = q.iter().zip(&root).map(|(qi, ri)| qi * ri).collect();
        a.mul_vec(&y).iter().zip(&root).map(|(v, ri)| v * ri).collect()
    };
    let mut q: Vec<f64> = (0..n as u64)
        .map(|i| ((i.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as f64 / (1u64 << 24) as f64) - 0.3)
        .collect();
    let norm = dot(&q, &q).sqrt();
    q.iter_mut().for_each(|v| *v /= norm);
    let mut previous = vec![0.0; n];
    let (mut alphas, mut betas) = (Vec::new(), Vec::new());
    let mut beta_previous = 0.0;
    for _ in 0..LANCZOS_STEPS.min(n) {
        let mut w = apply(&q);
        axpy(-beta_previous, &previous, &mut w);
        let alpha = dot(&q, &w);
        axpy(-alpha, &q, &mut w);
        alphas.push(alpha);
        let beta = dot(&w, &w).sqrt();
        if beta <= 1e-12 * alpha.abs().max(1e-300) || !beta.is_finite() {
            break;
        }
        betas.push(beta);
        w.iter_mut().for_each(|v| *v /= beta);
        previous = std::mem::replace(&mut q, w);
        beta_previous = beta;
    }
    betas.truncate(alphas.len().saturating_sub(1));
    largest_tridiagonal_eigenvalue(&alphas, &betas)
}

/// The largest eigenvalue of the symmetric tridiagonal matrix with diagonal `alphas` and
/// off-diagonal `betas`, by bisection on the Sturm count.
fn largest_tridiagonal_eigenvalue(alphas: &[f64], betas: &[f64]) -> f64 {
    let k = alphas.len();
    if k == 0 {
        return 0.0;
    }
    let radius =
        |i: usize| (if i > 0 { betas[i - 1].abs() } else { 0.0 }) + (if i + 1 < k { betas[i].abs() } else { 0.0 });
    let mut lo = (0..k).map(|i| alphas[i] - radius(i)).fold(f64::INFINITY, f64::min);
    let mut hi = (0..k).map(|i| alphas[i] + radius(i)).fold(f64::NEG_INFINITY, f64::max);
    // Number of eigenvalues below x.
    let below = |x: f64| {
        let mut count = 0;
        let mut d = 1.0;
        for i in 0..k {
            let b2 = if i > 0 { betas[i - 1] * betas[i - 1] } else { 0.0 };
            d = alphas[i] - x - if i > 0 { b2 / d } else { 0.0 };
            if d == 0.0 {
                d = -1e-300;
            }
            if d < 0.0 {
                count += 1;
            }
        }
        count
    };
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) >= k {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Aggregates of the strong-connection graph of `m` (module docs): the aggregate of each point
/// ([`UNSET`] for a point with no strong connection, which the coarse levels do not see) and the
/// number of aggregates. Sequential in index order, so deterministic; points numbered along
/// space (Morton order) give compact aggregates.
#[allow(clippy::needless_range_loop)] // several arrays indexed by the point at once
fn aggregate(m: &CsrMatrix, theta: f64) -> (Vec<u32>, usize) {
    let n = m.rows();
    let diag = m.diagonal();
    let diag = &diag;
    let strong = |i: usize| {
        let (cols, vals) = m.row(i);
        let di = diag[i];
        cols.iter().zip(vals).filter(move |&(&j, &v)| {
            let j = j as usize;
            j != i && di > 0.0 && diag[j] > 0.0 && v.abs() >= theta * (di * diag[j]).sqrt()
        })
    };
    let mut agg = vec![UNSET; n];
    let mut count = 0u32;
    // Pass 1: a point whose strong neighbours are all free starts an aggregate with them.
    for i in 0..n {
        if agg[i] != UNSET {
            continue;
        }
        let (mut has, mut taken) = (false, false);
        for (&j, _) in strong(i) {
            has = true;
            if agg[j as usize] != UNSET {
                taken = true;
                break;
            }
        }
        if !has || taken {
            continue;
        }
        agg[i] = count;
        for (&j, _) in strong(i) {
            agg[j as usize] = count;
        }
        count += 1;
    }
    // Pass 2: the rest join the aggregate of their strongest aggregated neighbour (from pass 1).
    let first = agg.clone();
    for i in 0..n {
        if agg[i] != UNSET {
            continue;
        }
        let best =
            strong(i).filter(|(&j, _)| first[j as usize] != UNSET).fold(
                None::<(f64, u32)>,
                |best, (&j, &v)| match best {
                    Some((b, _)) if b >= v.abs() => best,
                    _ => Some((v.abs(), j)),
                },
            );
        if let Some((_, j)) = best {
            agg[i] = first[j as usize];
        }
    }
    // Pass 3: points left with strong neighbours (all taken in pass 2) start their own.
    for i in 0..n {
        if agg[i] == UNSET && strong(i).next().is_some() {
            agg[i] = count;
            for (&j, _) in strong(i) {
                if agg[j as usize] == UNSET {
                    agg[j as usize] = count;
                }
            }
            count += 1;
        }
    }
    (agg, count as usize)
}

/// The node-level strength matrix: entry `(I, J)` is the Frobenius norm of the block of `m`
/// between the unknowns of nodes `I` and `J` (for one unknown per node, `|m_ij|`).
fn node_strength(m: &CsrMatrix, node_start: &[usize]) -> CsrMatrix {
    let nodes = node_start.len() - 1;
    if nodes == m.rows() {
        let mut s = m.clone();
        s.values.iter_mut().for_each(|v| *v = v.abs());
        return s;
    }
    let mut node_of = vec![0u32; m.rows()];
    for k in 0..nodes {
        node_of[node_start[k]..node_start[k + 1]].iter_mut().for_each(|v| *v = k as u32);
    }
    let mut s = CsrMatrix::try_from_row_fn(
        nodes,
        nodes,
        || (),
        |_, k, row| {
            for i in node_start[k]..node_start[k + 1] {
                let (cols, vals) = m.row(i);
                row.extend(cols.iter().zip(vals).map(|(&j, &v)| (node_of[j as usize], v * v)));
            }
            Ok::<(), std::convert::Infallible>(())
        },
    )
    .unwrap_or_else(|never| match never {})
    .expect("nodes are in range");
    s.values.iter_mut().for_each(|v| *v = v.sqrt());
    s
}

/// The tentative prolongator of the aggregates: for each aggregate, an orthonormal basis of the
/// constant candidate and the `directions` strongest directions of the others on its unknowns
/// (Gram–Schmidt against the constant, then the principal axes of the rest); the coarse
/// candidates (the basis's coefficients of every candidate) and the coarse nodes (one per
/// aggregate, owning its basis vectors).
fn tentative_prolongator(
    aggregate: &[u32],
    count: usize,
    node_start: &[usize],
    basis: &[[f64; 4]],
    directions: usize,
) -> (CsrMatrix, Vec<[f64; 4]>, Vec<usize>) {
    let n = basis.len();
    if directions == 0 && node_start.len() == n + 1 {
        if let Some(fast) = constant_prolongator(aggregate, count, basis) {
            return fast;
        }
    }
    // Unknowns per aggregate, in increasing order.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (node, &a) in aggregate.iter().enumerate() {
        if a != UNSET {
            members[a as usize].extend(node_start[node]..node_start[node + 1]);
        }
    }
    let mut entries: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let mut next_basis = Vec::with_capacity(count * (1 + directions));
    let mut next_start = vec![0usize];
    for dofs in &members {
        let col0 = next_basis.len() as u32;
        let mut vectors: Vec<Vec<f64>> = Vec::new();
        let q0: Vec<f64> = dofs.iter().map(|&i| basis[i][0]).collect();
        let norm0 = dot_small(&q0, &q0).sqrt();
        let q0: Option<Vec<f64>> = (norm0 > 0.0 && norm0.is_finite()).then(|| q0.iter().map(|v| v / norm0).collect());
        if let Some(q0) = &q0 {
            vectors.push(q0.clone());
        }
        if directions > 0 {
            let mut rest: [Vec<f64>; 3] = std::array::from_fn(|k| dofs.iter().map(|&i| basis[i][k + 1]).collect());
            if let Some(q0) = &q0 {
                for c in rest.iter_mut() {
                    let d = dot_small(q0, c);
                    c.iter_mut().zip(q0).for_each(|(ci, qi)| *ci -= d * qi);
                }
            }
            let mut gram = [[0.0; 3]; 3];
            for a in 0..3 {
                for b in 0..3 {
                    gram[a][b] = dot_small(&rest[a], &rest[b]);
                }
            }
            let eigen = super::symmetric_eigen3(gram);
            let top = eigen.values[2];
            for k in (0..3).rev().take(directions) {
                let mu = eigen.values[k];
                if !(mu > 1e-8 * top && mu > 0.0 && mu.is_finite()) {
                    continue;
                }
                let e = eigen.vectors[k];
                let scale = 1.0 / mu.sqrt();
                let v: Vec<f64> =
                    (0..dofs.len()).map(|r| scale * (e.x * rest[0][r] + e.y * rest[1][r] + e.z * rest[2][r])).collect();
                vectors.push(v);
            }
        }
        for (k, v) in vectors.iter().enumerate() {
            let mut coarse = [0.0; 4];
            for (c, value) in coarse.iter_mut().enumerate() {
                *value = dofs.iter().zip(v).map(|(&i, vi)| vi * basis[i][c]).sum();
            }
            next_basis.push(coarse);
            for (r, &i) in dofs.iter().enumerate() {
                entries[i].push((col0 + k as u32, v[r]));
            }
        }
        next_start.push(next_basis.len());
    }
    let cols = next_basis.len();
    let p0 = CsrMatrix::from_rows(cols, entries).expect("columns are in range");
    (p0, next_basis, next_start)
}

/// [`tentative_prolongator`] for the constant candidate alone and one unknown per node, in
/// linear time: unknown `i` of aggregate `I` gets `c_i / ‖c_I‖` in column `I` (`c` the coarse
/// coefficients of the constant), and the coarse constant is `‖c_I‖`: the same matrix, bit for
/// bit, as the general path. `None` (take the general path) if an aggregate's norm is zero.
fn constant_prolongator(
    aggregate: &[u32],
    count: usize,
    basis: &[[f64; 4]],
) -> Option<(CsrMatrix, Vec<[f64; 4]>, Vec<usize>)> {
    let n = basis.len();
    let mut squares = vec![0.0; count];
    for (i, &a) in aggregate.iter().enumerate() {
        if a != UNSET {
            squares[a as usize] += basis[i][0] * basis[i][0];
        }
    }
    let norms: Vec<f64> = squares.iter().map(|s| s.sqrt()).collect();
    if !norms.iter().all(|&v| v > 0.0 && v.is_finite()) {
        return None;
    }
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0);
    let (mut indices, mut values) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for (i, &a) in aggregate.iter().enumerate() {
        if a != UNSET {
            indices.push(a);
            values.push(basis[i][0] / norms[a as usize]);
        }
        offsets.push(indices.len());
    }
    let next_basis = norms.iter().map(|&v| [v, 0.0, 0.0, 0.0]).collect();
    Some((CsrMatrix { cols: count, offsets, indices, values }, next_basis, (0..=count).collect()))
}

fn dot_small(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `P = (I − ω D⁻¹ M) P₀`, ω = 4/(3 ρ(D⁻¹M)) (module docs).
fn smooth_prolongator(m: &CsrMatrix, p0: CsrMatrix) -> CsrMatrix {
    let n = m.rows();
    let diag = m.diagonal();
    let inv_diag: Vec<f64> = diag.iter().map(|&d| if d > 0.0 && d.is_finite() { 1.0 / d } else { 0.0 }).collect();
    let omega = {
        let rho = spectral_radius_with_zeros(m, &inv_diag);
        if rho > 0.0 && rho.is_finite() {
            4.0 / (3.0 * rho)
        } else {
            0.0
        }
    };
    let smoother = CsrMatrix::try_from_row_fn(
        n,
        n,
        || (),
        |_, i, row| {
            row.push((i as u32, 1.0));
            let (cols, vals) = m.row(i);
            row.extend(cols.iter().zip(vals).map(|(&j, &v)| (j, -omega * inv_diag[i] * v)));
            Ok::<(), std::convert::Infallible>(())
        },
    )
    .unwrap_or_else(|never| match never {})
    .expect("columns are in range");
    smoother.mul_mat(&p0)
}

/// [`spectral_radius`] where rows without a positive diagonal (`inv_diag` 0) are left out.
fn spectral_radius_with_zeros(m: &CsrMatrix, inv_diag: &[f64]) -> f64 {
    if inv_diag.iter().all(|&v| v > 0.0) {
        return spectral_radius(m, inv_diag);
    }
    // Rows without a diagonal are zero rows of a Gram matrix: give them a unit diagonal, which
    // leaves the radius of the rest unchanged (their eigenvalue is 1 ≤ the rest's ≥ 1).
    let patched: Vec<f64> = inv_diag.iter().map(|&v| if v > 0.0 { v } else { 1.0 }).collect();
    let shifted = m.add_scaled(
        1.0,
        &CsrMatrix::from_diagonal(&inv_diag.iter().map(|&v| if v > 0.0 { 0.0 } else { 1.0 }).collect::<Vec<_>>()),
    );
    spectral_radius(&shifted, &patched)
}

/// Dense Cholesky factor `A = R Rᵀ` (lower triangle, row-major) of a small SPD matrix.
/// The dense factor of the coarsest level.
#[derive(Clone, Debug)]
enum DenseFactor {
    Cholesky(DenseCholesky),
    Lu(DenseLu),
}

impl DenseFactor {
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        match self {
            DenseFactor::Cholesky(f) => f.solve(b),
            DenseFactor::Lu(f) => f.solve(b),
        }
    }
}

/// The square `a` as a dense row-major array (the coarsest level's factors start from it).
fn dense_row_major(a: &CsrMatrix) -> Vec<f64> {
    let n = a.rows();
    let mut d = vec![0.0; n * n];
    for i in 0..n {
        let (cols, vals) = a.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            d[i * n + j as usize] = v;
        }
    }
    d
}

/// Dense LU with partial pivoting (row-major `L\U` in place, `perm[k]` the original row of
/// pivot row `k`).
#[derive(Clone, Debug)]
struct DenseLu {
    n: usize,
    lu: Vec<f64>,
    perm: Vec<usize>,
}

impl DenseLu {
    /// `None` for a zero or non-finite pivot (numerically singular).
    fn factor(a: &CsrMatrix) -> Option<Self> {
        let n = a.rows();
        let mut lu = dense_row_major(a);
        let mut perm: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let p = (k..n).max_by(|&x, &y| lu[x * n + k].abs().total_cmp(&lu[y * n + k].abs())).expect("k < n");
            let pivot = lu[p * n + k];
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            if p != k {
                for c in 0..n {
                    lu.swap(p * n + c, k * n + c);
                }
                perm.swap(p, k);
            }
            let (top, rest) = lu.split_at_mut((k + 1) * n);
            let pivot_row = &top[k * n..];
            for row in rest.chunks_exact_mut(n) {
                let f = row[k] / pivot;
                row[k] = f;
                if f != 0.0 {
                    for (x, u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                        *x -= f * u;
                    }
                }
            }
        }
        Some(DenseLu { n, lu, perm })
    }

    #[allow(clippy::needless_range_loop)] // triangular solves read y and the factor by index
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut y: Vec<f64> = self.perm.iter().map(|&p| b[p]).collect();
        for i in 0..n {
            let s: f64 = (0..i).map(|k| self.lu[i * n + k] * y[k]).sum();
            y[i] -= s;
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|k| self.lu[i * n + k] * y[k]).sum();
            y[i] = (y[i] - s) / self.lu[i * n + i];
        }
        y
    }
}

#[derive(Clone, Debug)]
struct DenseCholesky {
    n: usize,
    l: Vec<f64>,
}

impl DenseCholesky {
    /// `None` for a pivot that is not positive (not numerically positive definite).
    fn factor(a: &CsrMatrix) -> Option<Self> {
        let n = a.rows();
        let mut l = dense_row_major(a);
        for j in 0..n {
            let mut d = l[j * n + j];
            for k in 0..j {
                d -= l[j * n + k] * l[j * n + k];
            }
            if !(d > 0.0 && d.is_finite()) {
                return None;
            }
            let d = d.sqrt();
            l[j * n + j] = d;
            for i in j + 1..n {
                let mut s = l[i * n + j];
                for k in 0..j {
                    s -= l[i * n + k] * l[j * n + k];
                }
                l[i * n + j] = s / d;
            }
        }
        Some(DenseCholesky { n, l })
    }

    #[allow(clippy::needless_range_loop)] // triangular solves read y and the factor by index
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut y = b.to_vec();
        for i in 0..n {
            let mut s = y[i];
            for k in 0..i {
                s -= self.l[i * n + k] * y[k];
            }
            y[i] = s / self.l[i * n + i];
        }
        for i in (0..n).rev() {
            let mut s = y[i];
            for k in i + 1..n {
                s -= self.l[k * n + i] * y[k];
            }
            y[i] = s / self.l[i * n + i];
        }
        y
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::linalg::krylov::{conjugate_gradient_block, preconditioned_conjugate_gradient_block};
    use crate::linalg::IterativeParams;

    /// The 5-point Laplacian of an `m × m` grid with Neumann ends (rows sum to zero).
    fn grid_laplacian(m: usize) -> CsrMatrix {
        let id = |x: usize, y: usize| (y * m + x) as u32;
        let rows = (0..m * m).map(|i| {
            let (x, y) = (i % m, i / m);
            let mut row = Vec::new();
            let mut degree = 0.0;
            for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx >= 0 && ny >= 0 && (nx as usize) < m && (ny as usize) < m {
                    row.push((id(nx as usize, ny as usize), -1.0));
                    degree += 1.0;
                }
            }
            row.push((i as u32, degree));
            row
        });
        CsrMatrix::from_rows(m * m, rows.collect::<Vec<_>>()).unwrap()
    }

    fn family(m: usize) -> (CsrMatrix, CsrMatrix) {
        let l = grid_laplacian(m);
        let gram = l.gram(&l.transpose());
        let weights: Vec<f64> = (0..m * m).map(|i| 1.0 + 0.5 * ((i * 7919) % 13) as f64 / 13.0).collect();
        (CsrMatrix::from_diagonal(&weights), gram)
    }

    /// A convex-combination system on the interior of an `(m + 2)²` grid: each point's four
    /// directed weights drawn in `[lo, hi)` (so `w_ij ≠ w_ji` unless `lo == hi`), rows
    /// unnormalized (diagonal = the weight sum), the border's columns moved out (rows next to it
    /// strictly dominant): the kind of M-matrix the meshless parameterization solves. With
    /// `lo == hi == 1` it is the symmetric 5-point Dirichlet Laplacian. Shared with the tests of
    /// `solve`.
    pub(crate) fn convex_system(m: usize, seed: u64, lo: f64, hi: f64) -> CsrMatrix {
        let mut rng = pointweave_testkit::Rng::new(seed);
        let id = |x: usize, y: usize| (y * m + x) as u32;
        let rows: Vec<Vec<(u32, f64)>> = (0..m * m)
            .map(|i| {
                let (x, y) = (i % m, i / m);
                let mut row = Vec::new();
                let mut sum = 0.0;
                for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                    let w = if lo == hi { lo } else { rng.range(lo, hi) };
                    sum += w;
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx >= 0 && ny >= 0 && (nx as usize) < m && (ny as usize) < m {
                        row.push((id(nx as usize, ny as usize), -w));
                    }
                }
                row.push((i as u32, sum));
                row
            })
            .collect();
        CsrMatrix::from_rows(m * m, rows).unwrap()
    }

    #[test]
    fn dense_lu_solves_a_nonsymmetric_system_that_needs_pivoting() {
        // A zero in the first pivot position forces a row swap.
        let a = CsrMatrix::from_rows(
            3,
            vec![vec![(1, 2.0), (2, 1.0)], vec![(0, 3.0), (1, -1.0), (2, 4.0)], vec![(0, 1.0), (1, 5.0), (2, -2.0)]],
        )
        .unwrap();
        let lu = DenseLu::factor(&a).expect("nonsingular");
        let b = [1.0, -2.0, 3.5];
        let x = lu.solve(&b);
        for (ax, bi) in a.mul_vec(&x).iter().zip(&b) {
            assert!((ax - bi).abs() <= 1e-13, "{ax} vs {bi}");
        }
        let singular = CsrMatrix::from_rows(2, vec![vec![(0, 1.0), (1, 2.0)], vec![(0, 2.0), (1, 4.0)]]).unwrap();
        assert!(DenseLu::factor(&singular).is_none());
    }

    #[test]
    fn single_matrix_multigrid_solves_a_nonsymmetric_convex_combination_system_in_few_iterations() {
        use crate::linalg::krylov::{bicgstab, bicgstab_preconditioned};
        for (m, seed) in [(40usize, 1u64), (120, 2)] {
            let a = convex_system(m, seed, 0.5, 2.0);
            let n = a.rows();
            let h = MultigridHierarchy::build_single(&a, &MultigridParams { coarse_size: 50, ..Default::default() });
            assert!(!h.symmetric && h.levels() >= 3, "levels {}", h.levels());
            // Plain aggregation keeps every level an M-matrix with a positive diagonal.
            for (c, _) in &h.coarse {
                for i in 0..c.rows() {
                    let (cols, vals) = c.row(i);
                    for (&j, &v) in cols.iter().zip(vals) {
                        assert!(if j as usize == i { v > 0.0 } else { v <= 0.0 }, "coarse ({i},{j}) = {v}");
                    }
                }
            }
            let mg = h.at(0.0, &a, SmootherBounds::Estimated).expect("a usable cycle");
            let b: Vec<f64> = (0..n).map(|i| ((i * 37) % 19) as f64 - 9.0).collect();
            let params = IterativeParams { tolerance: 1e-12, max_iterations: Some(10 * n) };
            let with = bicgstab_preconditioned(&a, &b, None, &mg, &params);
            let jacobi = bicgstab(&a, &b, None, &params);
            assert!(with.converged && jacobi.converged, "{} {}", with.relative_residual, jacobi.relative_residual);
            assert!(with.iterations <= 25, "m {m}: {} iterations", with.iterations);
            assert!(
                with.iterations * 4 < jacobi.iterations,
                "m {m}: {} vs Jacobi {}",
                with.iterations,
                jacobi.iterations
            );
            let scale = jacobi.x.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let diff = with.x.iter().zip(&jacobi.x).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(diff <= 1e-8 * scale, "m {m}: difference {diff}");
        }
    }

    #[test]
    fn the_constant_prolongator_is_the_general_one_bit_for_bit() {
        let l = grid_laplacian(25);
        let (agg, count) = aggregate(&node_strength(&l, &(0..=625).collect::<Vec<_>>()), 0.1);
        let basis: Vec<[f64; 4]> = (0..625).map(|i| [1.0 + (i % 5) as f64 * 0.25, 0.0, 0.0, 0.0]).collect();
        let fast = constant_prolongator(&agg, count, &basis).expect("positive norms");
        // The general path, forced by a node layout that is not one unknown per node… of the
        // same numbers: one node per unknown but passed through the candidates code.
        let n = basis.len();
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
        for (i, &a) in agg.iter().enumerate() {
            if a != UNSET {
                members[a as usize].push(i);
            }
        }
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for (k, m) in members.iter().enumerate() {
            let norm = m.iter().map(|&i| basis[i][0] * basis[i][0]).sum::<f64>().sqrt();
            for &i in m {
                rows[i].push((k as u32, basis[i][0] / norm));
            }
            assert_eq!(fast.1[k][0], norm);
        }
        assert_eq!(fast.0, CsrMatrix::from_rows(count, rows).unwrap());
        assert_eq!(fast.2, (0..=count).collect::<Vec<_>>());
    }

    #[test]
    fn single_matrix_multigrid_of_a_symmetric_matrix_is_the_pair_hierarchy() {
        let l = grid_laplacian(30).add_scaled(1.0, &CsrMatrix::from_diagonal(&vec![1e-3; 900]));
        let params = MultigridParams { coarse_size: 40, ..Default::default() };
        let single = MultigridHierarchy::build_single(&l, &params);
        let pair = MultigridHierarchy::build(&l, &l, &params);
        assert!(single.symmetric);
        // The first level is the same matrix; below it the coarse M of the single hierarchy is
        // the symmetric part of B_c rather than a second triple product (equal up to rounding,
        // which may move an aggregate on a tie).
        assert_eq!(single.prolongators[0], pair.prolongators[0]);
        assert_eq!(single.coarse[0].0, pair.coarse[0].0);
        assert!(single.levels() >= 3 && pair.levels() >= 3);
    }

    #[test]
    fn mul_mat_and_add_scaled_match_dense_products() {
        let a =
            CsrMatrix::from_rows(3, vec![vec![(0, 1.0), (2, 2.0)], vec![(1, -1.0)], vec![(0, 3.0), (1, 4.0)]]).unwrap();
        let b = CsrMatrix::from_rows(2, vec![vec![(1, 5.0)], vec![(0, 2.0), (1, 1.0)], vec![(0, -1.0)]]).unwrap();
        let ab = a.mul_mat(&b);
        let dense = |m: &CsrMatrix| {
            (0..m.rows()).map(|i| (0..m.cols).map(|j| m.get(i, j)).collect::<Vec<_>>()).collect::<Vec<_>>()
        };
        assert_eq!(dense(&ab), vec![vec![-2.0, 5.0], vec![-2.0, -1.0], vec![8.0, 19.0]]);
        ab.validate().unwrap();
        let s = a.add_scaled(2.0, &CsrMatrix::from_diagonal(&[1.0, 1.0, 1.0]));
        assert_eq!(dense(&s), vec![vec![3.0, 0.0, 2.0], vec![0.0, 1.0, 0.0], vec![3.0, 4.0, 2.0]]);
        s.validate().unwrap();
    }

    #[test]
    fn galerkin_operators_of_the_family_equal_the_triple_product_at_every_lambda() {
        let (b, m) = family(24);
        let h = MultigridHierarchy::build(&b, &m, &MultigridParams { coarse_size: 20, ..Default::default() });
        assert!(h.levels() >= 3, "levels {}", h.levels());
        for lambda in [0.5, 30.0] {
            let a = b.add_scaled(lambda, &m);
            let p = &h.prolongators[0];
            let direct = p.transpose().mul_mat(&a.mul_mat(p));
            let summed = h.coarse[0].0.add_scaled(lambda, &h.coarse[0].1);
            for i in 0..direct.rows() {
                for j in 0..direct.cols {
                    let (x, y) = (direct.get(i, j), summed.get(i, j));
                    assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "({i},{j}) {x} vs {y}");
                }
            }
        }
    }

    #[test]
    fn the_v_cycle_is_a_symmetric_positive_definite_operator() {
        let (b, m) = family(20);
        let h = MultigridHierarchy::build(&b, &m, &MultigridParams { coarse_size: 30, ..Default::default() });
        let a = b.add_scaled(100.0, &m);
        let mg = h.at(100.0, &a, SmootherBounds::Estimated).expect("positive definite");
        let n = a.rows();
        let u: Vec<f64> = (0..n).map(|i| ((i * 31) % 17) as f64 - 8.0).collect();
        let v: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let (bu, bv) = (mg.apply(&u), mg.apply(&v));
        let (uv, vu) = (dot(&u, &bv), dot(&v, &bu));
        assert!((uv - vu).abs() <= 1e-9 * uv.abs().max(vu.abs()), "{uv} vs {vu}");
        assert!(dot(&u, &bu) > 0.0 && dot(&v, &bv) > 0.0);
    }

    #[test]
    fn multigrid_cg_converges_in_far_fewer_iterations_than_jacobi_cg_to_the_same_solution() {
        let m = 64;
        let (b, gram) = family(m);
        let n = b.rows();
        // The grid coordinates: affine functions are near-null vectors of LᵀL.
        let xs: Vec<f64> = (0..n).map(|i| (i % m) as f64).collect();
        let ys: Vec<f64> = (0..n).map(|i| (i / m) as f64).collect();
        let constants = MultigridHierarchy::build(&b, &gram, &MultigridParams::default());
        let candidates = MultigridHierarchy::build_with_candidates(
            &b,
            &gram,
            &[&xs, &ys],
            &MultigridParams { strength: CANDIDATE_STRENGTH, ..Default::default() },
        );
        assert!(constants.levels() >= 2 && candidates.levels() >= 2);
        let rhs: Vec<f64> = (0..n).map(|i| ((i % m) as f64 / 64.0).sin() + ((i / m) as f64 / 9.0).cos()).collect();
        // Jacobi CG's recurrence drifts from the true residual near 1e-10 at λ = 10⁴.
        let params = IterativeParams { tolerance: 1e-8, max_iterations: Some(20_000) };
        for lambda in [10.0, 1e4] {
            let a = b.add_scaled(lambda, &gram);
            let with_jacobi = &conjugate_gradient_block(&a, &[&rhs], None, &params)[0];
            assert!(with_jacobi.converged);
            let mut counts = Vec::new();
            for h in [&constants, &candidates] {
                let mg = h.at(lambda, &a, SmootherBounds::Estimated).expect("positive definite");
                let with_mg = &preconditioned_conjugate_gradient_block(&a, &[&rhs], None, &params, &mg)[0];
                assert!(with_mg.converged, "λ {lambda}: {:?}", with_mg.breakdown);
                assert!(
                    with_mg.iterations * 8 <= with_jacobi.iterations,
                    "λ {lambda}: multigrid {} vs Jacobi {} iterations",
                    with_mg.iterations,
                    with_jacobi.iterations
                );
                let scale = with_jacobi.x.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                for (x, y) in with_mg.x.iter().zip(&with_jacobi.x) {
                    assert!((x - y).abs() <= 1e-5 * scale, "{x} vs {y}");
                }
                counts.push(with_mg.iterations);
            }
            if lambda > 1e3 {
                assert!(counts[1] < counts[0], "candidates {} vs constants {} iterations", counts[1], counts[0]);
            }
        }
    }

    #[test]
    fn the_cycle_has_the_same_bits_on_one_and_on_two_threads() {
        let (b, m) = family(40);
        let h = MultigridHierarchy::build(&b, &m, &MultigridParams::default());
        let a = b.add_scaled(50.0, &m);
        let r: Vec<f64> = (0..a.rows()).map(|i| (i as f64 * 0.37).sin()).collect();
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| h.at(50.0, &a, SmootherBounds::Estimated).unwrap().apply(&r))
        };
        assert_eq!(run(1), run(2));
    }
}
