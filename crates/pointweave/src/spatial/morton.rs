//! Morton (Z-order) codes: a locality-preserving order of points.
//!
//! Each coordinate is quantized to 21 bits inside a cube around the points' bounding box and
//! the bits of the three axes are interleaved into one `u64` (x in bit 0, y in bit 1, z in bit 2,
//! then the next bit of each axis). Sorting points by their code visits space along a Z-shaped
//! curve, so consecutive points are usually close: querying neighbourhoods in this order keeps
//! the index's nodes in cache (see [`crate::neighbourhood::compute`]).

use rayon::prelude::*;

use crate::types::{Aabb, Point3};

/// Bits per axis in a Morton code.
pub const BITS_PER_AXIS: u32 = 21;
/// Largest quantized coordinate, `2^21 - 1`.
pub const MAX_CELL: u32 = (1 << BITS_PER_AXIS) - 1;

/// Spreads the low 21 bits of `v` so that bit `i` lands at bit `3 i`.
#[inline]
fn spread(v: u32) -> u64 {
    let mut x = u64::from(v & MAX_CELL);
    x = (x | (x << 32)) & 0x001f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x001f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x << 2)) & 0x1249_2492_4924_9249;
    x
}

/// Inverse of [`spread`].
#[inline]
fn compact(v: u64) -> u32 {
    let mut x = v & 0x1249_2492_4924_9249;
    x = (x | (x >> 2)) & 0x10c3_0c30_c30c_30c3;
    x = (x | (x >> 4)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x >> 8)) & 0x001f_0000_ff00_00ff;
    x = (x | (x >> 16)) & 0x001f_0000_0000_ffff;
    x = (x | (x >> 32)) & u64::from(MAX_CELL);
    x as u32
}

/// Interleaves three 21-bit cell coordinates into a Morton code (higher bits are ignored).
///
/// ```
/// use pointweave::spatial::morton::{decode, encode};
/// assert_eq!(encode(1, 0, 0), 1);
/// assert_eq!(encode(0, 1, 0), 2);
/// assert_eq!(encode(0, 0, 1), 4);
/// assert_eq!(decode(encode(123, 456_789, 2_097_151)), [123, 456_789, 2_097_151]);
/// ```
#[inline]
pub fn encode(x: u32, y: u32, z: u32) -> u64 {
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

/// The three cell coordinates of a Morton code made by [`encode`].
#[inline]
pub fn decode(code: u64) -> [u32; 3] {
    [compact(code), compact(code >> 1), compact(code >> 2)]
}

/// Morton code of every point, quantized inside the cube with corner `bounds.min` and side the
/// largest extent of `bounds` (so cells are cubes). Coordinates outside `bounds` are clamped to
/// its faces; NaN coordinates map to cell 0. When `bounds` has zero size every code is 0.
/// Computed in parallel; O(n).
pub fn codes(points: &[Point3], bounds: &Aabb) -> Vec<u64> {
    let side = bounds.size().max_element();
    let scale = if side > 0.0 { f64::from(MAX_CELL) / side } else { 0.0 };
    let origin = bounds.min;
    points
        .par_iter()
        .with_min_len(4096)
        .map(|p| {
            // `as u32` saturates (negative and NaN give 0), then clamp to 21 bits.
            let cell = |v: f64| ((v * scale) as u32).min(MAX_CELL);
            let d = *p - origin;
            encode(cell(d.x), cell(d.y), cell(d.z))
        })
        .collect()
}

/// The permutation that sorts `points` by Morton code, ties broken by index: `order[r]` is the
/// index of the point of rank `r`. Uses the bounding box of the finite points. O(n log n),
/// parallel, and the same for any thread count (the sort keys are unique).
pub fn order(points: &[Point3]) -> Vec<u32> {
    let Some(bounds) = Aabb::from_points(points) else {
        return (0..points.len() as u32).collect();
    };
    let mut keyed: Vec<(u64, u32)> = codes(points, &bounds).into_iter().zip(0..points.len() as u32).collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// The inverse of a permutation such as [`order`]'s: `inverse(order)[order[r]] == r`, so for
/// Morton order it gives each point's rank.
pub fn inverse(order: &[u32]) -> Vec<u32> {
    let mut rank = vec![0u32; order.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i as usize] = r as u32;
    }
    rank
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_decode_round_trip() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..10_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let c = [(s & 0x1f_ffff) as u32, ((s >> 21) & 0x1f_ffff) as u32, ((s >> 42) & 0x1f_ffff) as u32];
            let code = encode(c[0], c[1], c[2]);
            assert_eq!(decode(code), c);
            assert!(code < 1 << 63);
        }
        assert_eq!(encode(MAX_CELL, MAX_CELL, MAX_CELL), (1 << 63) - 1);
    }

    #[test]
    fn codes_follow_z_order_on_a_2x2x2_grid() {
        let mut pts = Vec::new();
        for z in 0..2 {
            for y in 0..2 {
                for x in 0..2 {
                    pts.push(Point3::new(x as f64, y as f64, z as f64));
                }
            }
        }
        // x varies fastest in both the grid and the Z-order, so the order is the identity.
        assert_eq!(order(&pts), (0..8).collect::<Vec<u32>>());
        let b = Aabb::from_points(&pts).unwrap();
        let c = codes(&pts, &b);
        assert_eq!(c[7], encode(MAX_CELL, MAX_CELL, MAX_CELL));
        assert_eq!(c[0], 0);
    }

    #[test]
    fn order_is_a_permutation_and_handles_degenerate_input() {
        let pts = vec![Point3::splat(1e6); 5];
        assert_eq!(order(&pts), vec![0, 1, 2, 3, 4]);
        assert!(order(&[]).is_empty());
        let pts: Vec<Point3> = (0..1000).map(|i| Point3::new((i * 37 % 101) as f64, (i % 7) as f64, 0.5)).collect();
        let mut o = order(&pts);
        o.sort_unstable();
        assert_eq!(o, (0..1000).collect::<Vec<u32>>());
    }
}
