//! Outer-surface tracing with memory in the surface, not the volume (ALGORITHMS.md §8.3).
//!
//! A face `(b, d)` lies between black voxel `b` and white voxel `b + d`. From a face whose white
//! side is known to be exterior, a breadth-first walk crosses each of its four edges by the
//! four-case rule (side direction `s`): `b+s+d` black → concave turn to `(b+s+d, −s)`; else
//! `b+s` black → flat, `(b+s, d)`; else convex turn to `(b, s)`. The fourth (diagonal) case
//! cannot occur on a well-composed set. Only the black set and the visited faces (one byte of
//! direction bits per voxel) are stored, never the white space, and cavities are never reached:
//! the result is the outer surface of the component, closed and oriented outward.

use std::collections::VecDeque;

use super::grid::{opposite, side_directions, step};
use super::voxel_set::{FaceSet, VoxelSet};

/// The faces of one traced surface, `(voxel, direction)`, in discovery order.
pub(crate) type Faces = Vec<(u64, u8)>;

/// Traces the surface through the seed face; `visited` (voxel → direction bits) is shared
/// between surfaces so that a second seed on the same surface is recognised.
pub(crate) fn trace(black: &VoxelSet, seed: (u64, u8), visited: &mut FaceSet) -> Faces {
    let mut faces = Vec::new();
    let mut queue = VecDeque::new();
    if visited.insert(seed.0, seed.1) {
        queue.push_back(seed);
    }
    while let Some((b, d)) = queue.pop_front() {
        faces.push((b, d));
        for s in side_directions(d) {
            let bs = step(b, s);
            let bsd = step(bs, d);
            let next = if black.contains(bsd) {
                (bsd, opposite(s))
            } else if black.contains(bs) {
                (bs, d)
            } else {
                (b, s)
            };
            if visited.insert(next.0, next.1) {
                queue.push_back(next);
            }
        }
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::super::grid::{pack, unpack};
    use super::*;

    fn block(lo: [u64; 3], hi: [u64; 3], black: &mut rustc_hash::FxHashSet<u64>) {
        for k in lo[2]..hi[2] {
            for j in lo[1]..hi[1] {
                for i in lo[0]..hi[0] {
                    black.insert(pack(i, j, k));
                }
            }
        }
    }

    #[test]
    fn a_box_with_a_cavity_gives_its_outer_faces_only() {
        let mut black = rustc_hash::FxHashSet::default();
        block([5, 5, 5], [11, 10, 9], &mut black);
        black.remove(&pack(7, 7, 7)); // a one-voxel cavity, never reached
        let mut visited = FaceSet::default();
        let faces =
            trace(&VoxelSet::from_keys(&black.iter().copied().collect::<Vec<_>>()), (pack(5, 5, 5), 1), &mut visited);
        let (a, b, c) = (6u64, 5u64, 4u64);
        assert_eq!(faces.len() as u64, 2 * (a * b + b * c + a * c));
        for (cell, d) in &faces {
            assert!(black.contains(cell));
            assert!(!black.contains(&step(*cell, *d)));
            let [i, j, k] = unpack(*cell);
            assert!(!(i == 7 && j == 7 && k == 7));
        }
    }

    #[test]
    fn a_solid_torus_is_traced_whole() {
        // A square ring: 6×6 outline, 2 thick, 2 tall.
        let mut black = rustc_hash::FxHashSet::default();
        block([3, 3, 3], [9, 9, 5], &mut black);
        for j in 5..7 {
            for i in 5..7 {
                for k in 3..5 {
                    black.remove(&pack(i, j, k));
                }
            }
        }
        let mut visited = FaceSet::default();
        let faces =
            trace(&VoxelSet::from_keys(&black.iter().copied().collect::<Vec<_>>()), (pack(3, 3, 3), 1), &mut visited);
        // Outer sides 4·6·2, inner sides 4·2·2, top and bottom 2·(36 − 4).
        assert_eq!(faces.len(), 48 + 16 + 64);
    }
}
