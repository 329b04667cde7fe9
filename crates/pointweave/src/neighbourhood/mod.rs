//! Neighbourhoods of all points as flat CSR arrays (thesis §2.4.1).
//!
//! The thesis includes p_i in its own neighbourhood; pointweave **excludes** it (the query point's
//! own index is skipped; exact duplicates of it are kept, at distance zero). Every later stage uses
//! neighbourhoods without the centre, as the weight formulas do.

use rayon::prelude::*;

use crate::progress::Progress;
use crate::spatial::{morton, SpatialIndex};

/// A length given either in the data's units or relative to the average point spacing.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Length {
    /// In the units of the coordinates.
    Absolute(f64),
    /// As a multiple of the average spacing (mean nearest-neighbour distance).
    Spacings(f64),
}

/// Which neighbourhood to compute for each point.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Neighbourhood {
    /// The `k` nearest neighbours.
    Knn {
        /// Number of neighbours (the centre is not counted).
        k: usize,
    },
    /// All points within a radius (inclusive).
    Ball {
        /// The radius.
        radius: Length,
    },
    /// All points within a radius, capped at the `k` nearest of them.
    Hybrid {
        /// Largest number of neighbours.
        k: usize,
        /// The radius.
        radius: Length,
    },
}

impl Default for Neighbourhood {
    fn default() -> Self {
        Neighbourhood::Knn { k: 16 }
    }
}

/// Neighbourhoods of all points in CSR form: the neighbours of point `i` are
/// `indices[offsets[i]..offsets[i + 1]]`, sorted by distance then index, with their Euclidean
/// distances in `distances` at the same positions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Neighbourhoods {
    /// `n + 1` offsets into `indices`, starting at 0, non-decreasing.
    pub offsets: Vec<usize>,
    /// Neighbour indices, point after point.
    pub indices: Vec<u32>,
    /// Euclidean distance of each entry of `indices` to its centre point.
    pub distances: Vec<f64>,
}

impl Neighbourhoods {
    /// Number of centre points.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether there are no centre points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Neighbour indices of point `i`.
    pub fn of(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The first (nearest) `k` neighbours of every point: the kNN neighbourhoods for a smaller
    /// `k`, from a query with a larger one (equal to querying `k` directly, ties included,
    /// because results are sorted by distance then index).
    pub fn truncated(&self, k: usize) -> Neighbourhoods {
        let mut out = Neighbourhoods { offsets: Vec::with_capacity(self.offsets.len()), ..Default::default() };
        out.offsets.push(0);
        for i in 0..self.len() {
            let r = self.offsets[i]..self.offsets[i + 1];
            let take = r.len().min(k);
            out.indices.extend_from_slice(&self.indices[r.start..r.start + take]);
            out.distances.extend_from_slice(&self.distances[r.start..r.start + take]);
            out.offsets.push(out.indices.len());
        }
        out
    }

    /// Distances of the neighbours of point `i`, in the order of [`Neighbourhoods::of`].
    pub fn distances_of(&self, i: usize) -> &[f64] {
        &self.distances[self.offsets[i]..self.offsets[i + 1]]
    }

    /// The first neighbour index `≥ n_points`, as `(point, neighbour)`: the cheap check every
    /// stage that indexes a point array with these neighbours makes first (parallel; the first
    /// in storage order, so the same whatever the thread count).
    pub fn first_out_of_range(&self, n_points: usize) -> Option<(usize, u32)> {
        let pos = self.indices.par_iter().position_first(|&j| j as usize >= n_points)?;
        Some((self.offsets.partition_point(|&o| o <= pos) - 1, self.indices[pos]))
    }

    /// Checks the CSR invariants for a cloud of `n_points` points: `n_points + 1` offsets starting
    /// at 0, non-decreasing, ending at the number of entries; one distance per index; every
    /// neighbour index in range, not the centre itself and not repeated; distances finite,
    /// non-negative and non-decreasing within each neighbourhood. O(total · log k).
    ///
    /// (Ties in index order are not checked: two squared distances that differ can have the same
    /// square root, so the stored distances cannot tell such ties apart.)
    ///
    /// # Errors
    /// The first violated invariant as an [`InvalidNeighbourhoods`] variant naming the point.
    pub fn validate(&self, n_points: usize) -> Result<(), InvalidNeighbourhoods> {
        if self.offsets.len() != n_points + 1 {
            return Err(InvalidNeighbourhoods::OffsetCount { expected: n_points + 1, found: self.offsets.len() });
        }
        if self.offsets[0] != 0 {
            return Err(InvalidNeighbourhoods::OffsetStart { found: self.offsets[0] });
        }
        if self.distances.len() != self.indices.len() {
            return Err(InvalidNeighbourhoods::DistanceCount {
                indices: self.indices.len(),
                distances: self.distances.len(),
            });
        }
        if let Some(point) = self.offsets.windows(2).position(|w| w[1] < w[0]) {
            return Err(InvalidNeighbourhoods::OffsetsDecrease { point });
        }
        if self.offsets[n_points] != self.indices.len() {
            return Err(InvalidNeighbourhoods::OffsetEnd {
                found: self.offsets[n_points],
                entries: self.indices.len(),
            });
        }
        let mut scratch = Vec::new();
        for point in 0..n_points {
            let (idx, dist) = (self.of(point), self.distances_of(point));
            for (position, (&neighbour, &d)) in idx.iter().zip(dist).enumerate() {
                if neighbour as usize >= n_points {
                    return Err(InvalidNeighbourhoods::IndexOutOfRange { point, neighbour });
                }
                if neighbour as usize == point {
                    return Err(InvalidNeighbourhoods::SelfNeighbour { point });
                }
                if !(d.is_finite() && d >= 0.0) {
                    return Err(InvalidNeighbourhoods::BadDistance { point, position, distance: d });
                }
                if position > 0 && d < dist[position - 1] {
                    return Err(InvalidNeighbourhoods::Unsorted { point, position });
                }
            }
            scratch.clear();
            scratch.extend_from_slice(idx);
            scratch.sort_unstable();
            if let Some(w) = scratch.windows(2).find(|w| w[0] == w[1]) {
                return Err(InvalidNeighbourhoods::Repeated { point, neighbour: w[0] });
            }
        }
        Ok(())
    }
}

/// Why neighbourhoods could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NeighbourhoodError {
    /// `k` is zero.
    #[error("k must be at least 1")]
    ZeroK,
    /// `k` is at least the number of points, so no point can have `k` others.
    #[error("k = {k} needs at least {} points, but the cloud has {points}", k + 1)]
    KTooLarge {
        /// The requested k.
        k: usize,
        /// Number of points.
        points: usize,
    },
    /// The radius is not a positive finite number.
    #[error("radius {radius} must be positive and finite")]
    BadRadius {
        /// The radius given (after resolving a relative length).
        radius: f64,
    },
    /// The operation was cancelled through its progress callback.
    #[error("cancelled")]
    Cancelled,
}

/// A broken invariant found by [`Neighbourhoods::validate`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum InvalidNeighbourhoods {
    /// The number of offsets is not `n + 1`.
    #[error("expected {expected} offsets (points + 1), found {found}")]
    OffsetCount {
        /// `n + 1`.
        expected: usize,
        /// The number of offsets.
        found: usize,
    },
    /// The first offset is not 0.
    #[error("the first offset is {found}, not 0")]
    OffsetStart {
        /// The first offset.
        found: usize,
    },
    /// The last offset is not the number of entries.
    #[error("the last offset is {found} but there are {entries} entries")]
    OffsetEnd {
        /// The last offset.
        found: usize,
        /// The length of `indices`.
        entries: usize,
    },
    /// `offsets[point + 1] < offsets[point]`.
    #[error("offsets decrease after point {point}")]
    OffsetsDecrease {
        /// The point whose range ends before it starts.
        point: usize,
    },
    /// `indices` and `distances` differ in length.
    #[error("{indices} neighbour indices but {distances} distances")]
    DistanceCount {
        /// Length of `indices`.
        indices: usize,
        /// Length of `distances`.
        distances: usize,
    },
    /// A neighbour index is not a point of the cloud.
    #[error("point {point} has neighbour {neighbour}, which is out of range")]
    IndexOutOfRange {
        /// The centre point.
        point: usize,
        /// The bad neighbour index.
        neighbour: u32,
    },
    /// A point is its own neighbour.
    #[error("point {point} is listed as its own neighbour")]
    SelfNeighbour {
        /// The point.
        point: usize,
    },
    /// A neighbour appears twice in one neighbourhood.
    #[error("point {point} lists neighbour {neighbour} more than once")]
    Repeated {
        /// The centre point.
        point: usize,
        /// The repeated neighbour.
        neighbour: u32,
    },
    /// A distance is negative or not finite.
    #[error("point {point} has distance {distance} at position {position}")]
    BadDistance {
        /// The centre point.
        point: usize,
        /// Position within the neighbourhood.
        position: usize,
        /// The bad distance.
        distance: f64,
    },
    /// Distances decrease within a neighbourhood.
    #[error("the neighbours of point {point} are not sorted by distance at position {position}")]
    Unsorted {
        /// The centre point.
        point: usize,
        /// Position of the first entry closer than its predecessor.
        position: usize,
    },
}

impl Length {
    /// The length in coordinate units, given the average spacing of the cloud.
    pub fn resolve(self, average_spacing: f64) -> f64 {
        match self {
            Length::Absolute(r) => r,
            Length::Spacings(f) => f * average_spacing,
        }
    }

    /// Whether resolving needs the average spacing.
    pub fn needs_spacing(self) -> bool {
        matches!(self, Length::Spacings(_))
    }
}

/// Points per parallel work chunk (progress is reported and cancellation checked per chunk).
const CHUNK: usize = 4096;

/// Computes the neighbourhood `kind` of every indexed point, in parallel.
///
/// The result does not depend on the number of threads: each point's neighbours are computed
/// independently and written to its own CSR slot. A relative radius ([`Length::Spacings`]) is
/// resolved with [`average_spacing`] first.
///
/// # Errors
/// [`NeighbourhoodError::ZeroK`], [`NeighbourhoodError::KTooLarge`] (k ≥ number of points),
/// [`NeighbourhoodError::BadRadius`], [`NeighbourhoodError::Cancelled`].
pub fn compute(
    index: &dyn SpatialIndex,
    kind: Neighbourhood,
    progress: &dyn Progress,
) -> Result<Neighbourhoods, NeighbourhoodError> {
    let n = index.len();
    let (k, radius) = match kind {
        Neighbourhood::Knn { k } => (k, None),
        Neighbourhood::Ball { radius } => (usize::MAX, Some(radius)),
        Neighbourhood::Hybrid { k, radius } => (k, Some(radius)),
    };
    if k == 0 {
        return Err(NeighbourhoodError::ZeroK);
    }
    if k != usize::MAX && k >= n {
        return Err(NeighbourhoodError::KTooLarge { k, points: n });
    }
    let radius = match radius {
        None => f64::INFINITY,
        Some(r) => {
            let spacing = if r.needs_spacing() { average_spacing(index)? } else { 0.0 };
            let r = r.resolve(spacing);
            if !(r.is_finite() && r > 0.0) {
                return Err(NeighbourhoodError::BadRadius { radius: r });
            }
            r
        }
    };
    progress.start("neighbourhoods", n as u64);
    let points = index.points();
    // Query in Morton order: consecutive queries touch the same part of the index (cache
    // locality); each point's result is written back to its own slot below, so the output is
    // the same as querying in point order.
    let order = morton::order(points);
    let chunks: Vec<Result<Chunk, NeighbourhoodError>> = order
        .par_chunks(CHUNK)
        .map(|ids| {
            if progress.is_cancelled() {
                return Err(NeighbourhoodError::Cancelled);
            }
            let expected = if k == usize::MAX { 16 } else { k.min(64) };
            let mut chunk = Chunk {
                starts: Vec::with_capacity(ids.len() + 1),
                indices: Vec::with_capacity(ids.len() * expected),
                distances: Vec::with_capacity(ids.len() * expected),
            };
            chunk.starts.push(0);
            let mut nb = Vec::new();
            for &i in ids {
                if k == usize::MAX {
                    index.ball(points[i as usize], radius, Some(i), &mut nb);
                } else {
                    index.knn(points[i as usize], k, radius, Some(i), &mut nb);
                }
                chunk.indices.extend(nb.iter().map(|e| e.index));
                chunk.distances.extend(nb.iter().map(|e| e.distance_squared.sqrt()));
                chunk.starts.push(chunk.indices.len());
            }
            progress.advance(ids.len() as u64);
            Ok(chunk)
        })
        .collect();
    let chunks = chunks.into_iter().collect::<Result<Vec<Chunk>, _>>()?;
    let rank = morton::inverse(&order);
    // The neighbours of point `i` as (chunk, range within the chunk's columns).
    let row_of = |i: usize| {
        let r = rank[i] as usize;
        let c = &chunks[r / CHUNK];
        (c, c.starts[r % CHUNK]..c.starts[r % CHUNK + 1])
    };
    let uniform = k != usize::MAX && chunks.iter().all(|c| c.indices.len() == k * (c.starts.len() - 1));
    let offsets: Vec<usize> = if uniform {
        // The common case (kNN without a radius): every point has exactly k neighbours.
        (0..=n).map(|i| i * k).collect()
    } else {
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        for i in 0..n {
            offsets.push(offsets[i] + row_of(i).1.len());
        }
        offsets
    };
    let total = offsets[n];
    let mut indices = vec![0u32; total];
    let mut distances = vec![0f64; total];
    // Split the outputs at block boundaries (CHUNK points each) and fill the blocks in parallel.
    let mut blocks = Vec::with_capacity(n.div_ceil(CHUNK));
    let (mut rest_i, mut rest_d) = (&mut indices[..], &mut distances[..]);
    for b in 0..n.div_ceil(CHUNK) {
        let len = offsets[((b + 1) * CHUNK).min(n)] - offsets[b * CHUNK];
        let (bi, ri) = std::mem::take(&mut rest_i).split_at_mut(len);
        let (bd, rd) = std::mem::take(&mut rest_d).split_at_mut(len);
        blocks.push((b, bi, bd));
        (rest_i, rest_d) = (ri, rd);
    }
    blocks.into_par_iter().for_each(|(b, bi, bd)| {
        let mut at = 0;
        for i in b * CHUNK..((b + 1) * CHUNK).min(n) {
            let (c, range) = row_of(i);
            let len = range.len();
            bi[at..at + len].copy_from_slice(&c.indices[range.clone()]);
            bd[at..at + len].copy_from_slice(&c.distances[range]);
            at += len;
        }
    });
    progress.finish();
    Ok(Neighbourhoods { offsets, indices, distances })
}

/// The results of one chunk of queries (in Morton order), already in the output's columns: the
/// neighbours of its `j`-th query are `indices[starts[j]..starts[j + 1]]`, at the distances
/// `distances[starts[j]..starts[j + 1]]`.
struct Chunk {
    starts: Vec<usize>,
    indices: Vec<u32>,
    distances: Vec<f64>,
}

/// The average spacing: mean distance from each point to its nearest neighbour at a non-zero
/// distance (exact duplicates are skipped, so 10% duplicated points do not shrink the spacing).
/// Points whose every other point is a duplicate are left out of the mean. The per-point
/// distances are computed in parallel and summed in point order, so the value does not depend on
/// the number of threads.
///
/// # Errors
/// [`NeighbourhoodError::KTooLarge`] when there are fewer than two distinct points.
pub fn average_spacing(index: &dyn SpatialIndex) -> Result<f64, NeighbourhoodError> {
    let points = index.points();
    let order = morton::order(points);
    // One query per distinct position, by its first copy in Morton order: the copies of a
    // position share its answer, and a position with m copies needs a query of k > m, so asking
    // for every copy would be quadratic (100,000 copies of the origin took hours).
    let mut first: rustc_hash::FxHashMap<[u64; 3], u32> = rustc_hash::FxHashMap::default();
    let representative: Vec<u32> = order
        .iter()
        .enumerate()
        .map(|(rank, &i)| {
            *first.entry(points[i as usize].to_array().map(|c| (c + 0.0).to_bits())).or_insert(rank as u32)
        })
        .collect();
    let copies = {
        let mut c = vec![0u32; order.len()];
        for &r in &representative {
            c[r as usize] += 1;
        }
        c
    };
    let by_rank: Vec<Option<f64>> = order
        .par_iter()
        .enumerate()
        .with_min_len(CHUNK)
        .map_init(Vec::new, |nb, (rank, &i)| {
            if representative[rank] != rank as u32 {
                return None; // filled in from the representative below
            }
            // A few neighbours suffice unless the point has many exact duplicates.
            let mut k = 4usize.max(copies[rank] as usize + 3);
            loop {
                index.knn(points[i as usize], k, f64::INFINITY, Some(i), nb);
                if let Some(d) = nb.iter().find(|x| x.distance_squared > 0.0) {
                    return Some(d.distance_squared.sqrt());
                }
                if nb.len() < k {
                    return None;
                }
                k *= 4;
            }
        })
        .collect();
    let by_rank: Vec<Option<f64>> = representative.iter().map(|&r| by_rank[r as usize]).collect();
    let mut nearest = vec![None; points.len()];
    for (&i, d) in order.iter().zip(by_rank) {
        nearest[i as usize] = d;
    }
    let (sum, count) = nearest.iter().flatten().fold((0.0, 0usize), |(s, c), d| (s + d, c + 1));
    if count == 0 {
        return Err(NeighbourhoodError::KTooLarge { k: 1, points: points.len() });
    }
    Ok(sum / count as f64)
}
