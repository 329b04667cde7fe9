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

/// A given normal as the sample uses it: normalized, with any tangent basis as its frame.
fn given_normal(v: Vector3) -> (Vector3, LocalFrame) {
    let normal = v.normalize();
    let (tangent1, tangent2) = normal.any_orthonormal_pair();
    (normal, LocalFrame { tangent1, tangent2 })
}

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
                let (n, frames) = given.iter().map(|&v| given_normal(v)).unzip();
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

    /// The sample of these points followed by `extra_points` with their `extra_normals` (the
    /// virtual points of `reconstruct::holes`), equal to building it from scratch with the normals
    /// and frames of `self` kept for the first points, but much cheaper when the extra points are
    /// few: a point's `k` nearest neighbours (sorted by distance, then index) change only when an
    /// extra point lies within its `k`-th neighbour distance, since the extra points come after
    /// all others; only those points and the extra ones are queried again. Likewise, if the local
    /// Delaunay neighbourhoods of `self` were built, the new sample starts with them and refits
    /// only the fans whose neighbours changed (a fan depends on the point, its neighbours and its
    /// frame only). Extra normals are treated as given normals are in [`SurfaceSample::build`]:
    /// normalized, with any tangent basis as the frame.
    ///
    /// # Errors
    /// [`NormalsError::NonFinite`] for a non-finite extra point or normal (named by its index in
    /// the extended sample); [`NormalsError::NormalsMismatch`] when the two extra slices differ in
    /// length.
    pub fn extended(
        &self,
        extra_points: &[Point3],
        extra_normals: &[Vector3],
        progress: &dyn Progress,
    ) -> Result<Self, NormalsError> {
        use rayon::prelude::*;
        let start = Instant::now();
        let n = self.points().len();
        if extra_points.len() != extra_normals.len() {
            return Err(NormalsError::NormalsMismatch { points: extra_points.len(), normals: extra_normals.len() });
        }
        if let Some(e) = (0..extra_points.len()).find(|&e| {
            !(extra_points[e].is_finite() && extra_normals[e].is_finite() && extra_normals[e].length_squared() > 0.0)
        }) {
            return Err(NormalsError::NonFinite { point: n + e });
        }
        let mut all = self.points().to_vec();
        all.extend_from_slice(extra_points);
        let total = all.len();
        let tree = KdTree::new(&all)?;
        let k = self.k;
        // The first points whose neighbourhood an extra point enters (a slightly larger limit than
        // the k-th distance: the stored distances are rounded square roots).
        let requery: Vec<u32> = if extra_points.is_empty() {
            Vec::new()
        } else {
            let extra_tree = KdTree::new(extra_points)?;
            (0..n as u32)
                .into_par_iter()
                .with_min_len(4096)
                .map_init(Vec::new, |found, i| {
                    let reach = self.neighbourhoods.distances_of(i as usize).last().copied().unwrap_or(f64::INFINITY);
                    extra_tree.knn(all[i as usize], 1, reach * (1.0 + 1e-9), None, found);
                    (!found.is_empty()).then_some(i)
                })
                .flatten()
                .collect()
        };
        let queried: Vec<u32> = requery.iter().copied().chain(n as u32..total as u32).collect();
        progress.start("neighbourhoods", queried.len() as u64);
        let fresh: Vec<Vec<crate::spatial::Neighbour>> = queried
            .par_iter()
            .with_min_len(256)
            .map_init(Vec::new, |found, &i| {
                tree.knn(all[i as usize], k, f64::INFINITY, Some(i), found);
                found.clone()
            })
            .collect();
        progress.finish();
        // Row of each point: its old neighbours or its entry in `fresh`.
        let mut slot = vec![u32::MAX; total];
        for (q, &i) in queried.iter().enumerate() {
            slot[i as usize] = q as u32;
        }
        let mut neighbourhoods = Neighbourhoods { offsets: Vec::with_capacity(total + 1), ..Default::default() };
        neighbourhoods.offsets.push(0);
        for (i, &s) in slot.iter().enumerate() {
            if s == u32::MAX {
                neighbourhoods.indices.extend_from_slice(self.neighbourhoods.of(i));
                neighbourhoods.distances.extend_from_slice(self.neighbourhoods.distances_of(i));
            } else {
                let row = &fresh[s as usize];
                neighbourhoods.indices.extend(row.iter().map(|e| e.index));
                neighbourhoods.distances.extend(row.iter().map(|e| e.distance_squared.sqrt()));
            }
            neighbourhoods.offsets.push(neighbourhoods.indices.len());
        }
        let mut normals = self.normals.clone();
        let mut frames = self.frames.clone();
        for &v in extra_normals {
            let (normal, frame) = given_normal(v);
            normals.push(normal);
            frames.push(frame);
        }
        let delaunay = OnceLock::new();
        if let Some(Ok(old)) = self.delaunay.get() {
            let fans: Vec<(Vec<u32>, crate::local_delaunay::FanShape)> = queried
                .par_iter()
                .with_min_len(256)
                .map_init(crate::local_delaunay::StarBuffers::default, |scratch, &i| {
                    let i = i as usize;
                    let mut out = Vec::new();
                    let shape =
                        crate::local_delaunay::point_fan(&all, i, neighbourhoods.of(i), &frames[i], scratch, &mut out);
                    (out, shape)
                })
                .collect();
            let _ = delaunay.set(Ok(old.extended_with(&slot, &fans)));
        }
        Ok(SurfaceSample {
            tree,
            neighbourhoods,
            normals,
            frames,
            normals_given: self.normals_given,
            k,
            seconds: start.elapsed().as_secs_f64(),
            delaunay,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use pointweave_testkit::{shapes, Rng};

    /// Extending a sample by points gives what building it from scratch gives: the same
    /// neighbourhoods, normals, frames and Delaunay fans, whether or not the smaller sample's fans
    /// were built first. Unit normals (a plane's), so that normalizing them again changes no bit.
    #[test]
    fn an_extended_sample_equals_the_sample_built_from_scratch() {
        let plane = shapes::plane_patch(2500, 3);
        let mut rng = Rng::new(11);
        // A cluster of extra points inside, and a few outside the patch.
        let mut extra: Vec<Point3> =
            (0..60).map(|_| Point3::new(rng.range(0.3, 0.45), rng.range(0.5, 0.6), 0.0)).collect();
        extra.extend((0..5).map(|i| Point3::new(1.05 + 0.01 * i as f64, 0.5, 0.0)));
        let extra_normals = vec![Vector3::Z; extra.len()];
        let all: Vec<Point3> = plane.points.iter().chain(&extra).copied().collect();
        let all_normals = vec![Vector3::Z; all.len()];
        let reference = SurfaceSample::build(&all, Some(&all_normals), 12, &NoProgress).expect("sample");
        for fans_first in [false, true] {
            let base = SurfaceSample::build(&plane.points, Some(&plane.normals), 12, &NoProgress).expect("sample");
            if fans_first {
                base.delaunay().expect("fans");
            }
            let extended = base.extended(&extra, &extra_normals, &NoProgress).expect("extended");
            assert_eq!(extended.points(), reference.points());
            assert_eq!(extended.neighbourhoods, reference.neighbourhoods, "fans first: {fans_first}");
            assert_eq!(extended.normals, reference.normals);
            assert_eq!(extended.frames, reference.frames);
            assert_eq!(extended.delaunay().expect("fans"), reference.delaunay().expect("fans"));
            assert_eq!(extended.k, 12);
        }
        // Points near the cluster did change neighbours (the test exercises the re-query).
        let base = SurfaceSample::build(&plane.points, Some(&plane.normals), 12, &NoProgress).expect("sample");
        let changed =
            (0..plane.points.len()).filter(|&i| base.neighbourhoods.of(i) != reference.neighbourhoods.of(i)).count();
        assert!(changed > 60, "{changed}");
    }

    #[test]
    fn bad_extra_points_are_named() {
        let plane = shapes::plane_patch(200, 1);
        let base = SurfaceSample::build(&plane.points, Some(&plane.normals), 8, &NoProgress).expect("sample");
        let nan = [Point3::new(0.5, 0.5, 0.0), Point3::new(f64::NAN, 0.0, 0.0)];
        match base.extended(&nan, &[Vector3::Z; 2], &NoProgress) {
            Err(NormalsError::NonFinite { point }) => assert_eq!(point, 201),
            other => panic!("{other:?}"),
        }
        match base.extended(&nan[..1], &[Vector3::ZERO], &NoProgress) {
            Err(NormalsError::NonFinite { point }) => assert_eq!(point, 200),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            base.extended(&nan[..1], &[], &NoProgress),
            Err(NormalsError::NormalsMismatch { points: 1, normals: 0 })
        ));
        let same = base.extended(&[], &[], &NoProgress).expect("no extra points");
        assert_eq!(same.neighbourhoods, base.neighbourhoods);
    }
}
