//! The set of black voxels, as 8×8×8 blocks of bits, and the set of traced faces, as 8×8×8
//! blocks of one byte of direction bits per voxel.
//!
//! The black voxels of a cover are a shell a few voxels thick, tens of millions of them at a
//! million points. A hash set of voxel keys spends a cache miss on nearly every lookup, and the
//! well-composed repair (27 lookups per voxel), the tracer (two per crossed edge) and the leak
//! test make billions of them. Keyed by blocks of 8³ voxels instead, the hash map has a hundred
//! times fewer entries and stays in cache, and a lookup is one probe plus a bit test. Only
//! blocks that hold a black voxel are stored, so the memory still grows with the surface
//! (h⁻²), not the volume: 64 bytes per block and about 13 for its map entry. The tracer's visited
//! faces ([`FaceSet`]) are blocked the same way, 512 bytes per block of the surface.

use rustc_hash::FxHashMap;

use super::grid::{pack, unpack};

/// The block of `key` and the position of `key` in it (0..512).
#[inline]
fn split(key: u64) -> (u64, usize) {
    let [i, j, k] = unpack(key);
    (pack(i >> 3, j >> 3, k >> 3), ((i & 7) | ((j & 7) << 3) | ((k & 7) << 6)) as usize)
}

/// Blocks of 8³ voxels stored as `B`, only those that were written to.
#[derive(Clone, Debug, Default)]
struct Blocks<B> {
    index: FxHashMap<u64, u32>,
    blocks: Vec<B>,
}

impl<B: Copy + Default> Blocks<B> {
    /// The block of `key`, if stored, and `key`'s position in it.
    #[inline]
    fn get(&self, key: u64) -> (Option<&B>, usize) {
        let (block, at) = split(key);
        (self.index.get(&block).map(|&b| &self.blocks[b as usize]), at)
    }

    /// The block of `key` (created empty if new) and `key`'s position in it.
    #[inline]
    fn get_mut(&mut self, key: u64) -> (&mut B, usize) {
        let (block, at) = split(key);
        let next = self.blocks.len() as u32;
        let b = *self.index.entry(block).or_insert(next);
        if b == next {
            self.blocks.push(B::default());
        }
        (&mut self.blocks[b as usize], at)
    }

    /// Bytes held (map entries with their control byte, and the blocks).
    fn bytes(&self) -> usize {
        self.index.capacity() * 13 + self.blocks.capacity() * std::mem::size_of::<B>()
    }
}

/// A set of voxel keys ([`super::grid::pack`]): one bit per voxel.
#[derive(Clone, Debug, Default)]
pub(crate) struct VoxelSet {
    blocks: Blocks<[u64; 8]>,
    len: usize,
}

impl VoxelSet {
    /// The set of `keys` (any order, repeats allowed).
    pub(crate) fn from_keys(keys: &[u64]) -> Self {
        let mut set = VoxelSet::default();
        set.blocks.index.reserve(keys.len() / 64 + 16);
        for &k in keys {
            set.insert(k);
        }
        set
    }

    /// Whether `key` is in the set.
    #[inline]
    pub(crate) fn contains(&self, key: u64) -> bool {
        let (block, bit) = self.blocks.get(key);
        block.is_some_and(|words| words[bit >> 6] & (1 << (bit & 63)) != 0)
    }

    /// Adds `key`; returns whether it was new.
    pub(crate) fn insert(&mut self, key: u64) -> bool {
        let (words, bit) = self.blocks.get_mut(key);
        let (word, mask) = (&mut words[bit >> 6], 1 << (bit & 63));
        let new = *word & mask == 0;
        *word |= mask;
        self.len += usize::from(new);
        new
    }

    /// Number of voxels in the set.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Bytes held.
    pub(crate) fn bytes(&self) -> usize {
        self.blocks.bytes()
    }
}

/// Faces `(voxel, direction)` as six direction bits per voxel, in blocks of 8³ voxels.
#[derive(Clone, Debug, Default)]
pub(crate) struct FaceSet {
    blocks: Blocks<FaceBlock>,
}

/// The direction bytes of one block.
#[derive(Clone, Copy, Debug)]
struct FaceBlock([u8; 512]);

impl Default for FaceBlock {
    fn default() -> Self {
        FaceBlock([0; 512])
    }
}

impl FaceSet {
    /// The direction bits of `voxel` (bit `d` for the face towards direction `d`).
    #[inline]
    pub(crate) fn get(&self, voxel: u64) -> u8 {
        let (block, at) = self.blocks.get(voxel);
        block.map_or(0, |b| b.0[at])
    }

    /// Adds face `(voxel, d)`; returns whether it was new.
    #[inline]
    pub(crate) fn insert(&mut self, voxel: u64, d: u8) -> bool {
        let (block, at) = self.blocks.get_mut(voxel);
        let bits = &mut block.0[at];
        let new = *bits & (1 << d) == 0;
        *bits |= 1 << d;
        new
    }

    /// Bytes held.
    pub(crate) fn bytes(&self) -> usize {
        self.blocks.bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustc_hash::FxHashSet;

    /// The same membership as a hash set of keys, across block borders and at the grid's edges.
    #[test]
    fn agrees_with_a_hash_set() {
        let mut rng = pointweave_testkit::Rng::new(0x0b10c);
        let mut keys = Vec::new();
        for _ in 0..20_000 {
            let c =
                [0u64, 1, 2].map(|_| (rng.uniform() * 40.0) as u64 + if rng.uniform() < 0.1 { 2_000_000 } else { 0 });
            keys.push(pack(c[0], c[1], c[2]));
        }
        let (first, second) = keys.split_at(10_000);
        let mut set = VoxelSet::from_keys(first);
        let mut reference: FxHashSet<u64> = first.iter().copied().collect();
        for &k in second {
            assert_eq!(set.insert(k), reference.insert(k));
        }
        assert_eq!(set.len(), reference.len());
        for x in 0..44u64 {
            for y in 0..44u64 {
                for z in [0u64, 7, 8, 15, 39, 2_000_003] {
                    let k = pack(x, y, z);
                    assert_eq!(set.contains(k), reference.contains(&k), "{x} {y} {z}");
                }
            }
        }
        for &k in &keys {
            assert!(set.contains(k));
        }
        // Faces: the bits of each voxel, as a map of bytes.
        let mut faces = FaceSet::default();
        let mut bytes = rustc_hash::FxHashMap::<u64, u8>::default();
        for (n, &k) in keys.iter().enumerate() {
            let d = (n % 6) as u8;
            let e = bytes.entry(k).or_insert(0);
            assert_eq!(faces.insert(k, d), *e & (1 << d) == 0);
            *e |= 1 << d;
        }
        for &k in &keys {
            assert_eq!(faces.get(k), bytes[&k]);
        }
        assert_eq!(faces.get(pack(100, 100, 100)), 0);
    }
}
