//! The local surface model of a point cloud that the surface stages share (boundary loops,
//! meshless triangulation): a kd-tree of the points, their `k` nearest neighbours, unit normals
//! and tangent frames, and on request the local Delaunay neighbourhoods built from them.
//!
//! Normals come from the file when every one is finite and non-zero (used as they are, with any
//! tangent basis as the frame: the peers, too, take the file's normals); otherwise PCA normals on
//! the `k` nearest neighbours, oriented by the minimum-spanning-tree propagation
//! (`normals::estimate_normals`), with the signs of the file's normals, if any, deciding the side.
//! Building it once lets a pipeline run the boundary stage and its own stage on the same
//! neighbourhoods.

use std::sync::OnceLock;
use std::time::Instant;

use crate::local_delaunay::{local_delaunay, DelaunayNeighbourhoods, LocalDelaunayError};
use crate::neighbourhood::{Neighbourhood, Neighbourhoods};
use crate::normals::{LocalFrame, NormalParams, NormalsError};
use crate::progress::Progress;
use crate::spatial::{KdTree, SpatialIndex};
use crate::types::{Point3, Vector3};

/// Points with their neighbourhoods, normals and frames (module docs).
#[derive(Clone, Debug)]
pub struct SurfaceSample {
    /// The kd-tree (it owns a copy of the points).
    pub tree: KdTree,
    /// The `k` nearest neighbours of every point.
    pub neighbourhoods: Neighbourhoods,
    /// Unit normals.
    pub normals: Vec<Vector3>,
    /// Tangent frames (orthonormal to the normals).
    pub frames: Vec<LocalFrame>,
    /// Whether the normals are the given ones (`false`: estimated).
    pub normals_given: bool,
    /// The neighbourhood size.
    pub k: usize,
    /// Wall time of the build, seconds.
    pub seconds: f64,
    /// The local Delaunay neighbourhoods, built on first use.
    delaunay: OnceLock<Result<DelaunayNeighbourhoods, LocalDelaunayError>>,
}

impl SurfaceSample {
    /// Builds the sample of `points` with `k` neighbours (module docs for the normals).
    ///
    /// # Errors
    /// [`NormalsError`]: non-finite coordinates, too few points for `k`, all points identical or
    /// collinear, or a normal count that differs from the point count.
    pub fn build(
        points: &[Point3],
        normals: Option<&[Vector3]>,
        k: usize,
        progress: &dyn Progress,
    ) -> Result<Self, NormalsError> {
        let start = Instant::now();
        if let Some(point) = crate::types::first_non_finite(points) {
            return Err(NormalsError::NonFinite { point });
        }
        if let Some(given) = normals {
            if given.len() != points.len() {
                return Err(NormalsError::NormalsMismatch { points: points.len(), normals: given.len() });
            }
        }
        if points.len() <= k {
            return Err(NormalsError::TooFewPoints { points: points.len(), k });
        }
        let tree = KdTree::new(points)?;
        let usable = normals.filter(|g| g.iter().all(|v| v.is_finite() && v.length_squared() > 0.0));
        let (normals_out, frames, neighbourhoods) = match usable {
            Some(given) => {
                let nb = crate::neighbourhood::compute(&tree, Neighbourhood::Knn { k }, progress)?;
                let n: Vec<Vector3> = given.iter().map(|v| v.normalize()).collect();
                let frames = n
                    .iter()
                    .map(|v| {
                        let (tangent1, tangent2) = v.any_orthonormal_pair();
                        LocalFrame { tangent1, tangent2 }
                    })
                    .collect();
                (n, frames, nb)
            }
            None => {
                let params = NormalParams { neighbourhood: Neighbourhood::Knn { k }, ..NormalParams::default() };
                let estimated = crate::normals::estimate_normals_with_index(&tree, &params, progress)?;
                let mut n: Vec<Vector3> = estimated.normals().to_vec();
                if let Some(given) = normals {
                    for (e, g) in n.iter_mut().zip(given) {
                        if e.dot(*g) < 0.0 {
                            *e = -*e;
                        }
                    }
                }
                (n, estimated.pca.frames, estimated.neighbourhoods)
            }
        };
        Ok(SurfaceSample {
            tree,
            neighbourhoods,
            normals: normals_out,
            frames,
            normals_given: usable.is_some(),
            k,
            seconds: start.elapsed().as_secs_f64(),
            delaunay: OnceLock::new(),
        })
    }

    /// The sample restricted to the points `keep` (ascending input indices): their own normals and
    /// frames (and `normals_given`), with the `k` nearest neighbours recomputed among them. Point
    /// `i` of the result is point `keep[i]` of `self`. The boundary stage runs on the distinct
    /// positions this way when a cloud has exact duplicates.
    ///
    /// # Errors
    /// [`NormalsError::TooFewPoints`] when `keep` has no more than `k` points.
    pub fn restricted(&self, keep: &[u32], progress: &dyn Progress) -> Result<Self, NormalsError> {
        let start = Instant::now();
        if keep.len() <= self.k {
            return Err(NormalsError::TooFewPoints { points: keep.len(), k: self.k });
        }
        let points: Vec<Point3> = keep.iter().map(|&i| self.points()[i as usize]).collect();
        let tree = KdTree::new(&points)?;
        let neighbourhoods = crate::neighbourhood::compute(&tree, Neighbourhood::Knn { k: self.k }, progress)?;
        Ok(SurfaceSample {
            tree,
            neighbourhoods,
            normals: keep.iter().map(|&i| self.normals[i as usize]).collect(),
            frames: keep.iter().map(|&i| self.frames[i as usize]).collect(),
            normals_given: self.normals_given,
            k: self.k,
            seconds: start.elapsed().as_secs_f64(),
            delaunay: OnceLock::new(),
        })
    }

    /// The points.
    pub fn points(&self) -> &[Point3] {
        self.tree.points()
    }

    /// The local Delaunay neighbourhoods of the sample (`local_delaunay`), computed on the first
    /// call and kept.
    ///
    /// # Errors
    /// [`LocalDelaunayError`] (it cannot fail on a sample built by [`SurfaceSample::build`]).
    pub fn delaunay(&self) -> Result<&DelaunayNeighbourhoods, LocalDelaunayError> {
        self.delaunay
            .get_or_init(|| local_delaunay(self.points(), &self.neighbourhoods, &self.frames))
            .as_ref()
            .map_err(Clone::clone)
    }
}
