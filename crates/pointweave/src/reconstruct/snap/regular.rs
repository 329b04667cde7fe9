//! How regular the sampling is, which decides whether the first attempt uses the narrow cover.
//!
//! The default cover takes each fan from the 32 nearest neighbours: in a randomly sampled cloud
//! (a Poisson process on the surface) a point's Delaunay neighbours are often farther than its
//! 16th nearest, and narrower fans leave gaps that let the outside in. But a neighbourhood that
//! wide also reaches across narrow gaps of the shape (between the strands of a knot, an
//! elephant's trunk and leg), and the fans there bridge the gap: the traced surface gets extra
//! handles or loses its tunnels. A regular sampling (the vertices of a good mesh, a scanner's
//! grid) has its Delaunay neighbours among its nearest few, so for it the fans of the 16 nearest
//! on a finer grid come first ([`NARROW_K`], [`NARROW_RESOLUTION`]); if they leak, the default
//! ladder follows.
//!
//! The measure is the median over the points of `d₈ / d₁`, the distance to the 8th nearest
//! neighbour over the distance to the nearest: about 3.2 for a Poisson process in the plane
//! (measured on the synthetic 20k clouds: 3.21–3.28), 1.4–2.5 on the vertex sets of the
//! development-set meshes, and 2.85–4.4 on the sparse CAD vertex sets (anchor, bull, handle,
//! joint, pinion, rotor_small) whose long thin triangles leave most of their faces unsampled. The
//! threshold [`REGULAR_MAX`] is 2.6.
//!
//! Measured on the 36 closed development-set vertex clouds (`benches/snap/run_all.sh`): with the
//! narrow first attempt (and the default k = 32 normals) dino, double-torus-example, elephant,
//! knot1 and triceratops get their reference genus; alone, fans of 16 with a 0.7 grid leak on
//! every random synthetic cloud, which the threshold keeps on the default path (no second
//! attempt, no time lost at 1M points).

use crate::linalg::median;
use crate::neighbourhood::Neighbourhoods;

/// Fans of the narrow cover: the 16 nearest neighbours.
pub(super) const NARROW_K: usize = 16;
/// Voxel size of the narrow attempt, in spacings.
pub(super) const NARROW_RESOLUTION: f64 = 0.7;
/// Median `d₈ / d₁` below which a sampling is regular.
pub(super) const REGULAR_MAX: f64 = 2.6;

/// The median over the points of `d₈ / d₁` (module docs), from neighbourhoods of at least 8
/// points; points with a duplicate (`d₁ = 0`) are left out. `None` when no point has 8
/// neighbours at a positive distance.
pub(super) fn sampling_regularity(nb: &Neighbourhoods) -> Option<f64> {
    let mut ratios: Vec<f64> = (0..nb.len())
        .filter_map(|i| {
            let d = nb.distances_of(i);
            let first = d.iter().position(|&x| x > 0.0)?;
            let (d1, d8) = (d[first], *d.get(first + 7)?);
            Some(d8 / d1)
        })
        .collect();
    median(&mut ratios)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::{compute, Neighbourhood};
    use crate::progress::NoProgress;
    use crate::spatial::KdTree;
    use crate::types::Point3;

    fn regularity(points: &[Point3]) -> f64 {
        let tree = KdTree::new(points).unwrap();
        let nb = compute(&tree, Neighbourhood::Knn { k: 16 }, &NoProgress).unwrap();
        sampling_regularity(&nb).unwrap()
    }

    /// A square grid is regular (d₈/d₁ = √2 inside); uniform random points in the square are not
    /// (a Poisson process: about 3.2).
    #[test]
    fn grids_are_regular_and_random_samples_are_not() {
        let grid: Vec<Point3> = (0..60 * 60).map(|i| Point3::new((i % 60) as f64, (i / 60) as f64, 0.0)).collect();
        let g = regularity(&grid);
        assert!((g - 2f64.sqrt()).abs() < 1e-9, "grid {g}");
        let mut rng = pointweave_testkit::Rng::new(7);
        let random: Vec<Point3> = (0..5000).map(|_| Point3::new(rng.uniform(), rng.uniform(), 0.0)).collect();
        let r = regularity(&random);
        assert!((2.9..3.6).contains(&r), "random {r}");
        assert!(g < REGULAR_MAX && r > REGULAR_MAX);
    }

    /// Duplicates are skipped, not divided by.
    #[test]
    fn duplicates_do_not_divide_by_zero() {
        let mut grid: Vec<Point3> = (0..30 * 30).map(|i| Point3::new((i % 30) as f64, (i / 30) as f64, 0.0)).collect();
        grid.extend(grid.clone());
        let g = regularity(&grid);
        assert!(g.is_finite() && g < REGULAR_MAX, "{g}");
    }
}
