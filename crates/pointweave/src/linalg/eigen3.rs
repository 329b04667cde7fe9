//! Closed-form eigen decomposition of a symmetric 3x3 matrix (the kernel of PCA normals).
//!
//! Algorithm ([`symmetric_eigen3`]):
//!
//! 1. Scale the matrix by its largest absolute entry (so 1e-12- and 1e12-scaled inputs behave
//!    alike) and shift it by `q = trace / 3`: `C = A/s - q I` has trace zero, and its eigenvalues
//!    `2 p cos(φ + 2πk/3)` follow from `p = ‖C‖_F / √6` and `det(C/p) / 2 = cos 3φ`
//!    (Smith, *CACM* 4(4), 1961). Centring at `trace / 3` keeps the precision of the small
//!    eigenvalues of nearly isotropic matrices.
//! 2. Of the largest and smallest eigenvalue take the one farther from the middle one (the
//!    *isolated* eigenvalue: its gap to the others is at least `1.5 p`, and the trigonometric
//!    formula is accurate to rounding for it). Its eigenvector is the longest cross product of two
//!    rows of `C − μ I`.
//! 3. The other two eigenvectors are found inside the plane orthogonal to it: the 2x2 restriction
//!    of `C` to an orthonormal basis of that plane is diagonalised by one exact Jacobi rotation.
//!    This step needs no eigenvalue, so it stays accurate when the two remaining eigenvalues are
//!    equal or nearly equal (there any orthonormal pair of the plane is a correct answer).
//! 4. The eigenvalues returned are the Rayleigh quotients `vᵀ A v` of the three orthonormal
//!    vectors (accurate to `O(ε ‖A‖)` even where `acos` lost half the digits).
//!
//! Fallback: if the cross products of step 2 collapse (a rounding accident; mathematically their
//! length is at least `0.75 p²`), cyclic Jacobi sweeps ([`symmetric_eigen3_jacobi`]) are used.
//! A multiple of the identity (including the zero matrix) returns the coordinate axes.
//!
//! Conventions of the result: `values` ascending; `vectors[i]` belongs to `values[i]`; the
//! vectors are orthonormal and right-handed (`vectors[2] = vectors[0] × vectors[1]`); the sign of
//! `vectors[0]` and `vectors[1]` is fixed by making their largest-magnitude component positive
//! (the first one, on ties), so the output is a deterministic function of the input.
//!
//! Cost: about 150 floating-point operations plus one `acos`, `cos` and three square roots;
//! no allocation, no branches on data except the degenerate cases.

use crate::types::Vector3;

/// Eigenvalues and eigenvectors of a symmetric 3x3 matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SymmetricEigen3 {
    /// Eigenvalues in ascending order, `values[0] ≤ values[1] ≤ values[2]`.
    pub values: [f64; 3],
    /// Unit eigenvectors, `vectors[i]` for `values[i]`; orthonormal and right-handed.
    pub vectors: [Vector3; 3],
}

impl SymmetricEigen3 {
    fn identity(values: [f64; 3]) -> Self {
        Self { values, vectors: [Vector3::X, Vector3::Y, Vector3::Z] }
    }

    fn non_finite() -> Self {
        Self::identity([f64::NAN; 3])
    }
}

/// The upper triangle of a symmetric matrix: `[a00, a01, a02, a11, a12, a22]`.
#[derive(Clone, Copy)]
struct Sym([f64; 6]);

impl Sym {
    fn from_upper(m: &[[f64; 3]; 3]) -> Self {
        Sym([m[0][0], m[0][1], m[0][2], m[1][1], m[1][2], m[2][2]])
    }

    #[inline]
    fn mul(&self, v: Vector3) -> Vector3 {
        let [a00, a01, a02, a11, a12, a22] = self.0;
        Vector3::new(
            a00 * v.x + a01 * v.y + a02 * v.z,
            a01 * v.x + a11 * v.y + a12 * v.z,
            a02 * v.x + a12 * v.y + a22 * v.z,
        )
    }

    #[inline]
    fn rayleigh(&self, v: Vector3) -> f64 {
        v.dot(self.mul(v))
    }
}

/// Eigen decomposition of the symmetric matrix `m` (closed form, see the module docs).
///
/// Only the upper triangle (`m[0][1]`, `m[0][2]`, `m[1][2]` and the diagonal) is read; the lower
/// triangle is assumed to mirror it. A matrix with a NaN or infinite entry gives NaN eigenvalues
/// and the coordinate axes as vectors.
///
/// Accuracy (tested against nalgebra on seeded random matrices, including rank-1, rank-2,
/// repeated eigenvalues, diagonal, zero and 1e-12/1e12-scaled ones): eigenvalues to about
/// `1e-14 ‖A‖`, residuals `‖A v − λ v‖` to about `1e-14 ‖A‖`, eigenvectors of an eigenvalue with
/// gap `g` to about `1e-15 ‖A‖ / g`.
///
/// # Example
/// ```
/// use pointweave::linalg::symmetric_eigen3;
/// let e = symmetric_eigen3([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 1.0]]);
/// assert_eq!(e.values, [1.0, 2.0, 3.0]);
/// assert!((e.vectors[0].z.abs() - 1.0).abs() < 1e-15);
/// ```
pub fn symmetric_eigen3(m: [[f64; 3]; 3]) -> SymmetricEigen3 {
    let (b, c, scale, p2, [mu_min, mu_mid, mu_max]) = match smith(&m) {
        Smith::NonFinite => return SymmetricEigen3::non_finite(),
        Smith::Zero => return SymmetricEigen3::identity([0.0; 3]),
        Smith::Isotropic { b, scale, .. } => return finish(&b, scale, [Vector3::X, Vector3::Y, Vector3::Z]),
        Smith::General { b, c, scale, p2, mu, .. } => (b, c, scale, p2, mu),
    };
    let [c00, c01, c02, c11, c12, c22] = c.0;
    let iso = if mu_max - mu_mid >= mu_mid - mu_min { mu_max } else { mu_min };

    let r0 = Vector3::new(c00 - iso, c01, c02);
    let r1 = Vector3::new(c01, c11 - iso, c12);
    let r2 = Vector3::new(c02, c12, c22 - iso);
    let (x01, x02, x12) = (r0.cross(r1), r0.cross(r2), r1.cross(r2));
    let (l01, l02, l12) = (x01.length_squared(), x02.length_squared(), x12.length_squared());
    let (best, len2) = if l01 >= l02 && l01 >= l12 {
        (x01, l01)
    } else if l02 >= l12 {
        (x02, l02)
    } else {
        (x12, l12)
    };
    // `len2` is NaN-free here (finite input); the comparison also catches a collapse to 0.
    if len2.is_nan() || len2 <= 1e-3 * p2 * p2 / 36.0 {
        return symmetric_eigen3_jacobi(m);
    }
    let v = best / len2.sqrt();

    // Orthonormal basis (u, w) of the plane orthogonal to v.
    let u = if v.x.abs() > v.y.abs() {
        Vector3::new(-v.z, 0.0, v.x) / (v.x * v.x + v.z * v.z).sqrt()
    } else {
        Vector3::new(0.0, v.z, -v.y) / (v.y * v.y + v.z * v.z).sqrt()
    };
    let w = v.cross(u);
    let (cu, cw) = (c.mul(u), c.mul(w));
    let m00 = u.dot(cu);
    let m11 = w.dot(cw);
    let m01 = 0.5 * (u.dot(cw) + w.dot(cu));
    let (e1, e2) = if m01 == 0.0 {
        (u, w)
    } else {
        // One Jacobi rotation diagonalises the 2x2 block exactly (Golub & Van Loan, Alg. 8.5.1).
        let tau = (m11 - m00) / (2.0 * m01);
        let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
        let cs = 1.0 / (1.0 + t * t).sqrt();
        let sn = t * cs;
        ((u * cs - w * sn).normalize(), (u * sn + w * cs).normalize())
    };
    finish(&b, scale, [v, e1, e2])
}

/// The eigenvalues of the symmetric matrix `m`, ascending, from step 1 of the module docs alone
/// (no eigenvectors, no Rayleigh quotients): about a third of the cost of [`symmetric_eigen3`].
///
/// Accuracy: `O(ε ‖A‖)` where the eigenvalues are well separated; near a repeated eigenvalue the
/// `acos` loses up to half the digits (errors up to about `1e-8 ‖A‖`). Meant for screening (is a
/// fit flat enough?), not for results: [`symmetric_eigen3`] gives the accurate values. Reads the
/// upper triangle only; a non-finite entry gives NaN.
///
/// # Example
/// ```
/// use pointweave::linalg::symmetric_eigenvalues3;
/// let v = symmetric_eigenvalues3([[2.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 1.0]]);
/// assert!((v[0] - 1.0).abs() < 1e-12 && (v[1] - 2.0).abs() < 1e-12 && (v[2] - 3.0).abs() < 1e-12);
/// ```
pub fn symmetric_eigenvalues3(m: [[f64; 3]; 3]) -> [f64; 3] {
    match smith(&m) {
        Smith::NonFinite => [f64::NAN; 3],
        Smith::Zero => [0.0; 3],
        Smith::Isotropic { scale, q, .. } => [q * scale; 3],
        Smith::General { scale, q, mu, .. } => mu.map(|x| (q + x) * scale),
    }
}

/// Step 1 of the module docs, shared by [`symmetric_eigen3`] and [`symmetric_eigenvalues3`].
enum Smith {
    /// An entry is NaN or infinite.
    NonFinite,
    /// The zero matrix.
    Zero,
    /// A multiple of the identity (at rounding level after scaling): `A = q · scale · I`.
    Isotropic { b: Sym, scale: f64, q: f64 },
    /// `b = A / scale`, `c = b − q I`, `p2 = ‖c‖²_F`, and the eigenvalues `mu` (ascending) of `c`.
    General { b: Sym, c: Sym, scale: f64, q: f64, p2: f64, mu: [f64; 3] },
}

fn smith(m: &[[f64; 3]; 3]) -> Smith {
    let a = Sym::from_upper(m);
    // `f64::max` ignores NaN, so a NaN entry is checked for explicitly.
    let scale = a.0.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    if !scale.is_finite() || a.0.iter().any(|x| x.is_nan()) {
        return Smith::NonFinite;
    }
    if scale == 0.0 {
        return Smith::Zero;
    }
    let inv = 1.0 / scale;
    let b = Sym(a.0.map(|x| x * inv));
    let [b00, b01, b02, b11, b12, b22] = b.0;
    let q = (b00 + b11 + b22) / 3.0;
    let c = Sym([b00 - q, b01, b02, b11 - q, b12, b22 - q]);
    let [c00, c01, c02, c11, c12, c22] = c.0;
    let p2 = c00 * c00 + c11 * c11 + c22 * c22 + 2.0 * (c01 * c01 + c02 * c02 + c12 * c12);
    // After scaling some entry has magnitude 1, so a multiple of the identity shows as p2 at
    // rounding level.
    if p2 <= 1e-30 {
        return Smith::Isotropic { b, scale, q };
    }
    let p = (p2 / 6.0).sqrt();
    let ip = 1.0 / p;
    let (d00, d01, d02, d11, d12, d22) = (c00 * ip, c01 * ip, c02 * ip, c11 * ip, c12 * ip, c22 * ip);
    let det = d00 * (d11 * d22 - d12 * d12) - d01 * (d01 * d22 - d12 * d02) + d02 * (d01 * d12 - d11 * d02);
    let r = (det * 0.5).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let mu_max = 2.0 * p * phi.cos();
    let mu_min = 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let mu_mid = -(mu_max + mu_min);
    Smith::General { b, c, scale, q, p2, mu: [mu_min, mu_mid, mu_max] }
}

/// Sorts three orthonormal vectors by their Rayleigh quotients in `b`, fixes signs and
/// handedness, and rescales the eigenvalues by `scale`.
fn finish(b: &Sym, scale: f64, vectors: [Vector3; 3]) -> SymmetricEigen3 {
    let mut pairs = vectors.map(|v| (b.rayleigh(v), v));
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let v0 = canonical_sign(pairs[0].1);
    let v1 = canonical_sign(pairs[1].1);
    let v2 = v0.cross(v1).normalize();
    SymmetricEigen3 { values: [pairs[0].0 * scale, pairs[1].0 * scale, pairs[2].0 * scale], vectors: [v0, v1, v2] }
}

/// Flips `v` so that its largest-magnitude component (the first one on ties) is positive.
fn canonical_sign(v: Vector3) -> Vector3 {
    let a = v.abs();
    let c = if a.x >= a.y && a.x >= a.z {
        v.x
    } else if a.y >= a.z {
        v.y
    } else {
        v.z
    };
    if c < 0.0 {
        -v
    } else {
        v
    }
}

/// Eigen decomposition of the symmetric matrix `m` by cyclic Jacobi rotations.
///
/// Slower than [`symmetric_eigen3`] (several sweeps of three rotations) but unconditionally
/// robust; it is the fallback of the closed form and an independent oracle in tests. Same
/// conventions (upper triangle read, ascending values, orthonormal right-handed vectors with
/// canonical signs, NaN values for non-finite input).
pub fn symmetric_eigen3_jacobi(m: [[f64; 3]; 3]) -> SymmetricEigen3 {
    let sym = Sym::from_upper(&m);
    let scale = sym.0.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    if !scale.is_finite() {
        return SymmetricEigen3::non_finite();
    }
    if scale == 0.0 {
        return SymmetricEigen3::identity([0.0; 3]);
    }
    let b = Sym(sym.0.map(|x| x / scale));
    let [b00, b01, b02, b11, b12, b22] = b.0;
    let mut a = [[b00, b01, b02], [b01, b11, b12], [b02, b12, b22]];
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _sweep in 0..50 {
        let off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        if off <= 1e-36 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let tau = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            // A <- Jᵀ A J with J the rotation in the (p, q) plane.
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            for k in 0..3 {
                a[p][k] = c * rp[k] - s * rq[k];
                a[q][k] = s * rp[k] + c * rq[k];
            }
            for row in v.iter_mut() {
                let (vkp, vkq) = (row[p], row[q]);
                row[p] = c * vkp - s * vkq;
                row[q] = s * vkp + c * vkq;
            }
        }
    }
    let cols = [0, 1, 2].map(|j| Vector3::new(v[0][j], v[1][j], v[2][j]).normalize());
    finish(&b, scale, cols)
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // matrix index loops read best as indices
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_only_match_the_full_decomposition() {
        let mut rng = Rng::new(11);
        for case in 0..2000 {
            let d = match case % 4 {
                0 => [signed(&mut rng), signed(&mut rng), signed(&mut rng)],
                1 => [0.0, rng.uniform(), rng.uniform()],
                2 => [1e-3 * rng.uniform(), 1.0, 1.0 + 1e-3 * rng.uniform()],
                _ => [1e-6, 0.5 * rng.uniform(), 1.0],
            };
            let scale = [1e-9, 1.0, 1e9][case % 3];
            let m = from_spectrum(&mut rng, d.map(|x| x * scale));
            let full = symmetric_eigen3(m).values;
            let quick = symmetric_eigenvalues3(m);
            let tol = 1e-7 * norm(&m).max(f64::MIN_POSITIVE);
            for k in 0..3 {
                assert!((full[k] - quick[k]).abs() <= tol, "case {case}: {full:?} vs {quick:?}");
            }
            assert!(quick[0] <= quick[1] && quick[1] <= quick[2], "case {case}: {quick:?}");
        }
        assert_eq!(symmetric_eigenvalues3([[0.0; 3]; 3]), [0.0; 3]);
        assert!(symmetric_eigenvalues3([[f64::NAN, 0.0, 0.0], [0.0; 3], [0.0; 3]])[0].is_nan());
        assert_eq!(symmetric_eigenvalues3([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 2.0]]), [2.0; 3]);
    }

    use pointweave_testkit::Rng;

    /// Uniform in `[-1, 1)`.
    fn signed(rng: &mut Rng) -> f64 {
        rng.range(-1.0, 1.0)
    }

    /// Q diag(d) Qᵀ with a random rotation Q.
    fn from_spectrum(rng: &mut Rng, d: [f64; 3]) -> [[f64; 3]; 3] {
        let a = rng.unit_vector();
        let b = a.cross(rng.unit_vector()).normalize();
        let c = a.cross(b);
        let q = [a, b, c];
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = (0..3).map(|k| q[k][i] * d[k] * q[k][j]).sum();
            }
        }
        for i in 0..3 {
            for j in 0..i {
                m[i][j] = m[j][i];
            }
        }
        m
    }

    fn norm(m: &[[f64; 3]; 3]) -> f64 {
        m.iter().flatten().map(|x| x * x).sum::<f64>().sqrt()
    }

    fn reference(m: &[[f64; 3]; 3]) -> ([f64; 3], [Vector3; 3]) {
        let nm = nalgebra::Matrix3::from_fn(|i, j| m[i][j]);
        let e = nalgebra::SymmetricEigen::new(nm);
        let mut idx = [0usize, 1, 2];
        idx.sort_by(|&i, &j| e.eigenvalues[i].total_cmp(&e.eigenvalues[j]));
        let vals = idx.map(|i| e.eigenvalues[i]);
        let vecs = idx.map(|i| {
            let c = e.eigenvectors.column(i);
            Vector3::new(c[0], c[1], c[2])
        });
        (vals, vecs)
    }

    fn check(m: [[f64; 3]; 3], what: &str) {
        for (name, e) in [("closed", symmetric_eigen3(m)), ("jacobi", symmetric_eigen3_jacobi(m))] {
            let a = norm(&m).max(f64::MIN_POSITIVE);
            let tol = 2e-14 * a;
            let (rv, rvec) = reference(&m);
            // Ascending, matching nalgebra.
            for i in 0..3 {
                assert!((e.values[i] - rv[i]).abs() <= tol, "{what}/{name}: value {i}: {:?} vs {rv:?}", e.values);
            }
            assert!(e.values[0] <= e.values[1] && e.values[1] <= e.values[2], "{what}/{name}: not sorted");
            // Orthonormal, right-handed.
            for i in 0..3 {
                for j in 0..3 {
                    let d = e.vectors[i].dot(e.vectors[j]);
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((d - want).abs() < 1e-14, "{what}/{name}: not orthonormal {i}{j}: {d}");
                }
            }
            assert!(e.vectors[0].cross(e.vectors[1]).dot(e.vectors[2]) > 0.0, "{what}/{name}: left-handed");
            // Residuals.
            let s = Sym::from_upper(&m);
            for i in 0..3 {
                let r = (s.mul(e.vectors[i]) - e.vectors[i] * e.values[i]).length();
                assert!(r <= 4.0 * tol, "{what}/{name}: residual {i} = {r:e} (‖A‖ = {a:e})");
            }
            // Vectors of well-separated eigenvalues agree with the reference up to sign.
            for i in 0..3 {
                let gap = (0..3).filter(|&j| j != i).map(|j| (rv[j] - rv[i]).abs()).fold(f64::INFINITY, f64::min);
                if gap > 1e-6 * a {
                    let d = 1.0 - e.vectors[i].dot(rvec[i]).abs();
                    let allowed = (1e-13 * a / gap).powi(2).max(1e-15);
                    assert!(d <= allowed, "{what}/{name}: vector {i} off by {d:e} (gap {gap:e})");
                }
            }
        }
    }

    #[test]
    fn diagonal_zero_identity_and_non_finite() {
        let e = symmetric_eigen3([[0.0; 3]; 3]);
        assert_eq!(e.values, [0.0; 3]);
        assert_eq!(e.vectors, [Vector3::X, Vector3::Y, Vector3::Z]);
        let e = symmetric_eigen3([[3.0, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 3.0]]);
        assert_eq!(e.values, [3.0; 3]);
        let e = symmetric_eigen3([[5.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 2.0]]);
        assert_eq!(e.values, [-1.0, 2.0, 5.0]);
        assert_eq!(e.vectors, [Vector3::Y, Vector3::Z, Vector3::X]);
        let lone = symmetric_eigen3([[f64::NAN, 0.0, 0.0], [0.0; 3], [0.0; 3]]);
        assert!(lone.values.iter().all(|v| v.is_nan()), "{lone:?}");
        let e = symmetric_eigen3([[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(e.values.iter().all(|v| v.is_nan()));
        let e = symmetric_eigen3([[f64::INFINITY, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(e.values.iter().all(|v| v.is_nan()));
        check([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0 + 1e-15]], "near identity");
        check([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "diagonal repeated");
    }

    #[test]
    fn agrees_with_nalgebra_on_seeded_random_matrices() {
        let mut rng = Rng::new(0x5EED_E163);
        for case in 0..4000 {
            let kind = case % 8;
            let scale = [1.0, 1e-12, 1e12, 1e-3, 1e3][case % 5];
            let m = match kind {
                // General symmetric.
                0 => {
                    let mut m = [[0.0; 3]; 3];
                    for i in 0..3 {
                        for j in i..3 {
                            m[i][j] = signed(&mut rng) * scale;
                            m[j][i] = m[i][j];
                        }
                    }
                    m
                }
                // Rank 1.
                1 => {
                    let d = [0.0, 0.0, scale * (0.5 + rng.uniform())];
                    from_spectrum(&mut rng, d)
                }
                // Rank 2 (a planar neighbourhood covariance).
                2 => {
                    let d = [0.0, scale * rng.uniform(), scale];
                    from_spectrum(&mut rng, d)
                }
                // Two equal eigenvalues.
                3 => {
                    let x = signed(&mut rng) * scale;
                    let d = [x, x, signed(&mut rng) * scale];
                    from_spectrum(&mut rng, d)
                }
                4 => {
                    let x = signed(&mut rng) * scale;
                    let d = [signed(&mut rng) * scale, x, x];
                    from_spectrum(&mut rng, d)
                }
                // Nearly equal eigenvalues.
                5 => {
                    let x = rng.uniform() * scale;
                    let d = [x, x * (1.0 + 1e-9 * rng.uniform()), scale];
                    from_spectrum(&mut rng, d)
                }
                // Diagonal.
                6 => {
                    let mut m = [[0.0; 3]; 3];
                    for (i, row) in m.iter_mut().enumerate() {
                        row[i] = signed(&mut rng) * scale;
                    }
                    m
                }
                // Covariance-like, thin plane far from isotropic, plus triple eigenvalue.
                _ => {
                    if case % 16 == 7 {
                        let x = signed(&mut rng) * scale;
                        from_spectrum(&mut rng, [x, x, x])
                    } else {
                        from_spectrum(&mut rng, [1e-10 * scale, 0.3 * scale, scale])
                    }
                }
            };
            check(m, &format!("case {case} kind {kind}"));
        }
    }

    #[test]
    fn planar_covariance_gives_plane_normal() {
        // Points on the plane z = 0.3 x - 0.2 y: the normal is (−0.3, 0.2, 1) normalised.
        let n = Vector3::new(-0.3, 0.2, 1.0).normalize();
        let mut rng = Rng::new(7);
        let pts: Vec<Vector3> = (0..30)
            .map(|_| {
                let (x, y) = (signed(&mut rng), signed(&mut rng));
                Vector3::new(x, y, 0.3 * x - 0.2 * y)
            })
            .collect();
        let c = pts.iter().sum::<Vector3>() / pts.len() as f64;
        let mut m = [[0.0; 3]; 3];
        for p in &pts {
            let d = *p - c;
            let d = [d.x, d.y, d.z];
            for i in 0..3 {
                for j in 0..3 {
                    m[i][j] += d[i] * d[j];
                }
            }
        }
        let e = symmetric_eigen3(m);
        assert!(e.values[0].abs() < 1e-14 * e.values[2]);
        assert!(1.0 - e.vectors[0].dot(n).abs() < 1e-15);
    }
}
