//! Neighbourhoods of all points as flat CSR arrays (thesis §2.4.1).
//!
//! The thesis includes p_i in its own neighbourhood; pointweave **excludes** it (the query point's
//! own index is skipped; exact duplicates of it are kept, at distance zero). Every later stage uses
//! neighbourhoods without the centre, as the weight formulas do.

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
