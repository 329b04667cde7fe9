//! Repair of the black voxel set into a *well-composed* one (Latecki): no 2×2 layer with two
//! diagonal black and two diagonal white voxels, and no 2×2×2 block whose only two black (or
//! only two white) voxels are antipodal. The boundary surface of a well-composed set is a closed
//! 2-manifold when its faces are joined by their corner positions, so the traced quads need no
//! vertex copies and the snapped mesh starts from a true manifold.
//!
//! The repair only ever turns white voxels black (one per critical block, the choice fixed by a
//! table), so it cannot open a leak through the cover; it can close a one-voxel tunnel, which a
//! one-voxel tunnel was too thin to keep anyway. Critical blocks are found in parallel, then
//! repaired from a work list in a fixed order, each fill re-checking the eight blocks around the
//! filled voxel, so the result is deterministic.

use rayon::prelude::*;

use super::grid::{pack, unpack};
use super::voxel_set::VoxelSet;

/// For every occupancy mask of a 2×2×2 block (bit `ex + 2ey + 4ez`), the block index of the white
/// voxel to fill, or `None` when the block is not critical.
fn fill_table() -> [Option<u8>; 256] {
    let mut table = [None; 256];
    for (m, slot) in table.iter_mut().enumerate() {
        let m = m as u8;
        let black = |e: u8| m & (1 << e) != 0;
        // Edge configurations in the six 2×2 layers.
        'layers: for axis in 0..3u8 {
            let (p, q) = ((axis + 1) % 3, (axis + 2) % 3);
            for t in 0..2u8 {
                let cell = |bp: u8, bq: u8| (t << axis) | (bp << p) | (bq << q);
                let (c00, c11, c10, c01) = (cell(0, 0), cell(1, 1), cell(1, 0), cell(0, 1));
                let diag_black = black(c00) && black(c11) && !black(c10) && !black(c01);
                let anti_black = black(c10) && black(c01) && !black(c00) && !black(c11);
                if diag_black {
                    *slot = Some(c10.min(c01));
                    break 'layers;
                }
                if anti_black {
                    *slot = Some(c00.min(c11));
                    break 'layers;
                }
            }
        }
        if slot.is_some() {
            continue;
        }
        // Vertex configurations.
        for e in 0..4u8 {
            let pair = (1u8 << e) | (1u8 << (7 - e));
            if m == pair {
                *slot = Some(e ^ 1);
            } else if m == !pair {
                *slot = Some(e);
            }
        }
    }
    table
}

/// The cell of block index `e` of the block around corner `v`.
#[inline]
fn block_cell(v: [u64; 3], e: u8) -> u64 {
    pack(v[0] - 1 + u64::from(e & 1), v[1] - 1 + u64::from((e >> 1) & 1), v[2] - 1 + u64::from((e >> 2) & 1))
}

fn block_mask(black: &VoxelSet, v: [u64; 3]) -> u8 {
    (0..8u8).fold(0u8, |m, e| if black.contains(block_cell(v, e)) { m | (1 << e) } else { m })
}

/// Makes `black` well-composed by adding voxels; `sorted` (the keys in ascending order) gets the
/// added keys too. Returns the number of voxels added, or `Err(added)` when more than `cap` would
/// be needed (the repair would be eating the volume: a sign of a far too fine grid).
pub(crate) fn make_well_composed(black: &mut VoxelSet, sorted: &mut Vec<u64>, cap: usize) -> Result<usize, usize> {
    let table = fill_table();
    // Critical corners, each reported once: by the lowest black voxel of its block.
    let mut work: Vec<u64> = sorted
        .par_iter()
        .flat_map_iter(|&cell| {
            let c = unpack(cell);
            let mut around = 0u32;
            for oz in 0..3u64 {
                for oy in 0..3u64 {
                    for ox in 0..3u64 {
                        let key = pack(c[0] + ox - 1, c[1] + oy - 1, c[2] + oz - 1);
                        if black.contains(key) {
                            around |= 1 << (ox + 3 * oy + 9 * oz);
                        }
                    }
                }
            }
            let mut out = Vec::new();
            for d in 0..8u8 {
                let (dx, dy, dz) = (u64::from(d & 1), u64::from((d >> 1) & 1), u64::from((d >> 2) & 1));
                let mut m = 0u8;
                for e in 0..8u8 {
                    let (ex, ey, ez) = (u64::from(e & 1), u64::from((e >> 1) & 1), u64::from((e >> 2) & 1));
                    // Offset of block cell e from this cell, plus one: dx − 1 + ex + 1.
                    let bit = (dx + ex) + 3 * (dy + ey) + 9 * (dz + ez);
                    if around & (1 << bit) != 0 {
                        m |= 1 << e;
                    }
                }
                let own = (1 - dx) + 2 * (1 - dy) + 4 * (1 - dz);
                if table[usize::from(m)].is_some() && u64::from(m.trailing_zeros()) == own {
                    out.push(pack(c[0] + dx, c[1] + dy, c[2] + dz));
                }
            }
            out
        })
        .collect();
    work.par_sort_unstable();
    work.dedup();
    work.reverse();
    let mut added = Vec::new();
    while let Some(v) = work.pop() {
        let vc = unpack(v);
        let m = block_mask(black, vc);
        let Some(e) = table[usize::from(m)] else { continue };
        let cell = block_cell(vc, e);
        black.insert(cell);
        added.push(cell);
        if added.len() > cap {
            return Err(added.len());
        }
        let c = unpack(cell);
        for d in (0..8u8).rev() {
            work.push(pack(c[0] + u64::from(d & 1), c[1] + u64::from((d >> 1) & 1), c[2] + u64::from((d >> 2) & 1)));
        }
    }
    let count = added.len();
    if count > 0 {
        sorted.extend(added);
        sorted.par_sort_unstable();
    }
    Ok(count)
}

/// Whether the set is well-composed (the test oracle of [`make_well_composed`]).
#[cfg(test)]
pub(crate) fn is_well_composed(black: &VoxelSet, keys: &[u64]) -> bool {
    let table = fill_table();
    keys.iter().all(|&cell| {
        let c = unpack(cell);
        (0..8u8).all(|d| {
            let v = [c[0] + u64::from(d & 1), c[1] + u64::from((d >> 1) & 1), c[2] + u64::from((d >> 2) & 1)];
            table[usize::from(block_mask(black, v))].is_none()
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_flags_exactly_the_critical_blocks() {
        let table = fill_table();
        // Two diagonal voxels of a layer, two antipodal voxels, and their complements.
        for m in [0b0000_1001u8, 0b1000_0001, 0b0110_0000, !0b1000_0001u8] {
            let e = table[usize::from(m)].expect("critical");
            assert_eq!(m & (1 << e), 0, "the fill is a white voxel");
        }
        // Full, empty, a face pair, an L: not critical.
        for m in [0u8, 255, 0b0000_0011, 0b0000_0111, 0b0011_0011] {
            assert!(table[usize::from(m)].is_none(), "{m:08b}");
        }
    }

    #[test]
    fn repair_makes_random_sets_well_composed_by_adding_only() {
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            state >> 33
        };
        for _ in 0..5 {
            let mut sorted: Vec<u64> = (0..300).map(|_| pack(4 + next() % 8, 4 + next() % 8, 4 + next() % 8)).collect();
            sorted.sort_unstable();
            sorted.dedup();
            let before = sorted.clone();
            let mut black = VoxelSet::from_keys(&sorted);
            let added = make_well_composed(&mut black, &mut sorted, 100_000).unwrap();
            assert!(before.iter().all(|&k| black.contains(k)));
            assert_eq!(black.len(), before.len() + added);
            assert_eq!(sorted.len(), black.len());
            assert!(sorted.iter().all(|&k| black.contains(k)));
            assert!(is_well_composed(&black, &sorted));
        }
    }
}
