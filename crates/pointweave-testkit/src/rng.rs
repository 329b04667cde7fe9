//! A small deterministic pseudo-random number generator owned by the project.
//!
//! [`Rng`] is xoshiro256** (Blackman & Vigna, 2018) whose 256-bit state is filled from the 64-bit
//! seed by SplitMix64. No external crate is involved, so the sequence can never change under us.
//!
//! # Stability
//!
//! **The exact output sequence of every method is frozen.** Tests across the workspace compare
//! against numbers drawn from named seeds, so changing any formula below (even an "equivalent"
//! rewrite that changes rounding or the number of draws consumed) is a breaking change. The test
//! `first_outputs_are_frozen` pins the first values for seed 0 and seed 42.

use pointweave::Vector3;

/// `2^-53`: the spacing of `f64` values in `[0.5, 1)` divided by 2; maps 53 random bits to `[0, 1)`.
const F64_UNIT: f64 = 1.0 / (1u64 << 53) as f64;

/// One SplitMix64 step: advances `state` by the golden-ratio increment and returns the mixed value.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Deterministic PRNG: xoshiro256** seeded through SplitMix64.
///
/// Cheap to clone (32 bytes); cloning duplicates the stream. Not cryptographically secure.
///
/// # Example
/// ```
/// use pointweave_testkit::Rng;
/// let mut a = Rng::new(7);
/// let mut b = Rng::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let u = a.uniform();
/// assert!((0.0..1.0).contains(&u));
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose state is four consecutive SplitMix64 outputs of `seed`.
    ///
    /// Every seed (including 0) gives a valid, non-zero state.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)];
        // SplitMix64 is a bijection of its counter, so four outputs cannot all be zero; keep the
        // guard anyway because an all-zero xoshiro state would be stuck forever.
        debug_assert!(s.iter().any(|&w| w != 0));
        Self { s }
    }

    /// The next 64 uniformly distributed bits (one xoshiro256** step).
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform `f64` in `[0, 1)`: the top 53 bits of [`Rng::next_u64`] times `2^-53`.
    /// Consumes one `next_u64`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * F64_UNIT
    }

    /// A uniform `f64` in `[lo, hi)`, computed as `lo + (hi - lo) * uniform()`.
    /// Consumes one `next_u64`. With `lo == hi` it returns `lo`; with `lo > hi` the interval is
    /// `(hi, lo]`.
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// A standard normal deviate (mean 0, variance 1) by the Box–Muller transform:
    /// `sqrt(-2 ln(1 - u1)) * cos(2π u2)` with `u1, u2` from [`Rng::uniform`].
    ///
    /// Consumes exactly two `next_u64` per call; no value is cached between calls (so the stream
    /// position is simple to reason about). `1 - u1` lies in `(0, 1]`, so the logarithm is finite.
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// A direction uniformly distributed on the unit sphere (Archimedes' hat-box theorem):
    /// `z = range(-1, 1)`, `φ = 2π uniform()`, result `(sqrt(1 - z²) cos φ, sqrt(1 - z²) sin φ, z)`.
    ///
    /// Consumes exactly two `next_u64`. The result has unit length up to rounding (~1e-16).
    pub fn unit_vector(&mut self) -> Vector3 {
        let z = self.range(-1.0, 1.0);
        let phi = std::f64::consts::TAU * self.uniform();
        let rho = (1.0 - z * z).max(0.0).sqrt();
        Vector3::new(rho * phi.cos(), rho * phi.sin(), z)
    }

    /// A uniform integer in `0..n` without modulo bias (Lemire's multiply-high method with
    /// rejection). Consumes one or (rarely) more `next_u64`.
    ///
    /// # Panics
    /// If `n == 0` (the range would be empty).
    pub fn below(&mut self, n: usize) -> usize {
        assert!(n > 0, "Rng::below(0): empty range");
        let n = n as u64;
        let threshold = n.wrapping_neg() % n; // (2^64 - n) mod n
        loop {
            let m = (self.next_u64() as u128) * (n as u128);
            if (m as u64) >= threshold {
                return (m >> 64) as usize;
            }
        }
    }

    /// Shuffles `items` in place uniformly at random (Fisher–Yates, from the last position down:
    /// for `i = len-1 .. 1`, swap `items[i]` with `items[below(i + 1)]`).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i + 1);
            items.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // Reference values of SplitMix64 from seed 1234567 (Vigna's splitmix64.c).
        let mut s = 1234567u64;
        assert_eq!(splitmix64(&mut s), 6457827717110365317);
        assert_eq!(splitmix64(&mut s), 3203168211198807973);
    }

    #[test]
    fn xoshiro_reference_values() {
        // xoshiro256** from the raw state [1, 2, 3, 4] (reference implementation).
        let mut r = Rng { s: [1, 2, 3, 4] };
        let got: Vec<u64> = (0..4).map(|_| r.next_u64()).collect();
        assert_eq!(got, [11520, 0, 1509978240, 1215971899390074240]);
    }

    #[test]
    fn first_outputs_are_frozen() {
        let mut r = Rng::new(0);
        let got: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(got, FROZEN_SEED0);
        let mut r = Rng::new(42);
        let got: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(got, FROZEN_SEED42);
    }

    const FROZEN_SEED0: [u64; 3] = [11091344671253066420, 13793997310169335082, 1900383378846508768];
    const FROZEN_SEED42: [u64; 3] = [1546998764402558742, 6990951692964543102, 12544586762248559009];

    #[test]
    fn same_seed_same_stream_different_seed_different_stream() {
        let mut a = Rng::new(2024);
        let mut b = Rng::new(2024);
        let mut c = Rng::new(2025);
        let va: Vec<u64> = (0..16).map(|_| a.next_u64()).collect();
        let vb: Vec<u64> = (0..16).map(|_| b.next_u64()).collect();
        let vc: Vec<u64> = (0..16).map(|_| c.next_u64()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn uniform_moments() {
        let mut r = Rng::new(11);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.uniform()).collect();
        assert!(xs.iter().all(|x| (0.0..1.0).contains(x)));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // sd of the mean = sqrt(1/12 / n) ≈ 6.5e-4; allow 5σ.
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "var {var}");
    }

    #[test]
    fn normal_moments() {
        let mut r = Rng::new(12);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        assert!(xs.iter().all(|x| x.is_finite()));
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let kurt = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / (var * var);
        assert!(mean.abs() < 0.012, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
        assert!((kurt - 3.0).abs() < 0.1, "kurtosis {kurt}");
    }

    #[test]
    fn unit_vectors_are_unit_and_balanced() {
        let mut r = Rng::new(13);
        let n = 100_000;
        let mut sum = Vector3::ZERO;
        for _ in 0..n {
            let v = r.unit_vector();
            assert!((v.length() - 1.0).abs() < 1e-12);
            sum += v;
        }
        // Each coordinate has variance 1/3; sd of the mean ≈ 1.8e-3.
        assert!((sum / n as f64).abs().max_element() < 1e-2, "mean {sum:?}");
    }

    #[test]
    fn below_is_in_range_and_covers() {
        let mut r = Rng::new(14);
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[r.below(7)] += 1;
        }
        // Expected 10_000 each, sd ≈ 93.
        assert!(counts.iter().all(|&c| (9_500..10_500).contains(&c)), "{counts:?}");
        assert_eq!(r.below(1), 0);
    }

    #[test]
    fn shuffle_is_a_permutation_and_deterministic() {
        let mut a: Vec<u32> = (0..100).collect();
        let mut b = a.clone();
        Rng::new(15).shuffle(&mut a);
        Rng::new(15).shuffle(&mut b);
        assert_eq!(a, b);
        assert_ne!(a, (0..100).collect::<Vec<_>>());
        let mut sorted = a.clone();
        sorted.sort();
        assert_eq!(sorted, (0..100).collect::<Vec<_>>());
        let mut empty: [u8; 0] = [];
        Rng::new(1).shuffle(&mut empty);
    }

    #[test]
    fn range_bounds() {
        let mut r = Rng::new(16);
        for _ in 0..10_000 {
            let x = r.range(-3.0, 5.0);
            assert!((-3.0..5.0).contains(&x));
        }
        assert_eq!(r.range(2.0, 2.0), 2.0);
    }
}
