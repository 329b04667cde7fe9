//! Neighbourhoods of all points as flat CSR arrays (thesis §2.4.1).
//!
//! The thesis includes p_i in its own neighbourhood; pointweave **excludes** it (the query point's
//! own index is skipped; exact duplicates of it are kept, at distance zero). Every later stage uses
//! neighbourhoods without the centre, as the weight formulas do.

use rayon::prelude::*;

use crate::progress::Progress;
use crate::spatial::{Neighbour, SpatialIndex};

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

    /// Distances of the neighbours of point `i`, in the order of [`Neighbourhoods::of`].
    pub fn distances_of(&self, i: usize) -> &[f64] {
        &self.distances[self.offsets[i]..self.offsets[i + 1]]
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
    let chunks: Vec<Result<Vec<Vec<Neighbour>>, NeighbourhoodError>> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            if progress.is_cancelled() {
                return Err(NeighbourhoodError::Cancelled);
            }
            let range = c * CHUNK..((c + 1) * CHUNK).min(n);
            let mut out = Vec::with_capacity(range.len());
            for i in range {
                let mut nb = Vec::new();
                if k == usize::MAX {
                    index.ball(points[i], radius, Some(i as u32), &mut nb);
                } else {
                    index.knn(points[i], k, radius, Some(i as u32), &mut nb);
                }
                out.push(nb);
            }
            progress.advance(out.len() as u64);
            Ok(out)
        })
        .collect();
    let mut result = Neighbourhoods { offsets: Vec::with_capacity(n + 1), indices: Vec::new(), distances: Vec::new() };
    result.offsets.push(0);
    for chunk in chunks {
        for nb in chunk? {
            result.indices.extend(nb.iter().map(|x| x.index));
            result.distances.extend(nb.iter().map(|x| x.distance_squared.sqrt()));
            result.offsets.push(result.indices.len());
        }
    }
    progress.finish();
    Ok(result)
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
    let nearest: Vec<Option<f64>> = (0..points.len())
        .into_par_iter()
        .with_min_len(CHUNK)
        .map_init(Vec::new, |nb, i| {
            // A few neighbours suffice unless the point has many exact duplicates.
            let mut k = 4usize;
            loop {
                index.knn(points[i], k, f64::INFINITY, Some(i as u32), nb);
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
    let (sum, count) = nearest.iter().flatten().fold((0.0, 0usize), |(s, c), d| (s + d, c + 1));
    if count == 0 {
        return Err(NeighbourhoodError::KTooLarge { k: 1, points: points.len() });
    }
    Ok(sum / count as f64)
}
