//! Boundary-point detection by the opening-angle criterion (thesis §5.1, Fig. 5.1;
//! ALGORITHMS.md §5.1 and §10).
//!
//! A point's neighbours are projected onto its tangent plane; the largest angle between two
//! consecutive projected directions (wrap-around included) is its **opening angle**. The point is
//! a boundary point when the opening angle exceeds `γ`.
//!
//! Two neighbour sets (see [`Criterion`]):
//! * **Delaunay neighbourhoods** (default): the points joined to `p` in the 2D Delaunay
//!   triangulation of its projected `k` nearest neighbours (`local_delaunay`), already in
//!   counter-clockwise order. Far neighbours hidden behind nearer ones drop out, so an interior
//!   point sees evenly spread directions and a threshold close to π is safe: `γ = 0.9π` flags
//!   0.3% of the interior of a uniformly random sample and every point on a straight boundary
//!   (ALGORITHMS.md §5.1 table).
//! * **Raw kNN** (the PCL / Open3D test): all `k` neighbours, sorted by angle, `γ = π/2`; it needs
//!   `k ≥ 30` to keep interior false positives near 1%, and flags a band about `0.7 R` wide
//!   along every boundary (`R` the neighbourhood radius).
//!
//! **What is guaranteed** (ALGORITHMS.md §10, idealised dense sampling, neighbourhood radius `R`):
//! a straight or convex boundary gives an opening angle of π at every point on it, so it is found
//! for any `γ < π`; a convex corner of interior angle `α` gives `2π − α` (always found), a reflex
//! corner is missed when `α ≥ 2π − γ` (198° at `γ = 0.9π`, 270° at `γ = π/2`); a point on the rim of
//! a circular hole of radius `r` sees `2·arccos(R / 2r)`, so the hole is found when
//! `r > R / (2 cos(γ/2))`: `r > 3.2 R` at `γ = 0.9π` (with the default `k = 16`, `R` is about 2.3
//! mean spacings on an even sample, so holes wider than about 7 spacings in radius), and
//! `r > 0.71 R` at `γ = π/2`. Smaller holes are found in part or not at all.
//! [`hole_radius_bound`] computes the bound.

use rayon::prelude::*;

use crate::local_delaunay::DelaunayNeighbourhoods;
use crate::neighbourhood::Neighbourhoods;
use crate::normals::LocalFrame;
use crate::types::Point3;

/// Which neighbours the opening angle is measured on.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Criterion {
    /// Delaunay neighbourhoods of the `k` nearest neighbours (module docs).
    Delaunay,
    /// All `k` nearest neighbours (module docs).
    Knn,
}

impl Criterion {
    /// The default threshold for the criterion: `0.9π` (Delaunay) or `π/2` (kNN).
    pub fn default_gamma(self) -> f64 {
        match self {
            Criterion::Delaunay => 0.9 * std::f64::consts::PI,
            Criterion::Knn => std::f64::consts::FRAC_PI_2,
        }
    }

    /// The default neighbourhood size: 16 (Delaunay; the normals' neighbourhood is reused) or 30
    /// (kNN).
    pub fn default_k(self) -> usize {
        match self {
            Criterion::Delaunay => 16,
            Criterion::Knn => 30,
        }
    }
}

/// The smallest circular-hole radius that is guaranteed to be detected with threshold `gamma`
/// and neighbourhood radius `reach` (module docs): `reach / (2 cos(γ/2))`.
pub fn hole_radius_bound(reach: f64, gamma: f64) -> f64 {
    reach / (2.0 * (gamma / 2.0).cos())
}

/// Largest angular gap (radians) between consecutive directions `angles` taken in the cyclic
/// order given (`sorted`: already sorted counter-clockwise; otherwise they are sorted here).
/// Fewer than two directions give 2π.
fn largest_gap(angles: &mut [f64], sorted: bool) -> f64 {
    if angles.len() < 2 {
        return std::f64::consts::TAU;
    }
    if !sorted {
        angles.sort_unstable_by(f64::total_cmp);
    }
    let mut gap = 0.0f64;
    let last = angles.len() - 1;
    for i in 0..=last {
        let d = (angles[(i + 1) % angles.len()] - angles[i]).rem_euclid(std::f64::consts::TAU);
        // The step from the last direction back to the first closes the turn: when every
        // direction is the same, it is the whole turn that is open.
        gap = gap.max(if d == 0.0 && i == last { std::f64::consts::TAU } else { d });
    }
    gap
}

/// The opening angle of every point (radians, in `[0, 2π]`) over the given neighbour lists
/// (ccw Delaunay neighbourhoods, or raw kNN rows that are sorted by angle here), projected onto
/// each point's tangent plane `frames[i]`.
pub(crate) fn opening_angles(points: &[Point3], frames: &[LocalFrame], neighbours: NeighbourLists<'_>) -> Vec<f64> {
    (0..points.len())
        .into_par_iter()
        .with_min_len(1024)
        .map_init(Vec::new, |angles: &mut Vec<f64>, i| {
            let (list, sorted) = match neighbours {
                NeighbourLists::Delaunay(d) => (d.of(i), true),
                NeighbourLists::Knn(nb) => (nb.of(i), false),
            };
            let p = points[i];
            let f = frames[i];
            angles.clear();
            angles.extend(list.iter().filter(|&&j| j as usize != i).filter_map(|&j| {
                let d = points[j as usize] - p;
                let (x, y) = (d.dot(f.tangent1), d.dot(f.tangent2));
                (x != 0.0 || y != 0.0).then(|| y.atan2(x))
            }));
            largest_gap(angles, sorted)
        })
        .collect()
}

/// Boundary flags with hysteresis: points whose opening angle exceeds `gamma` are boundary
/// points, and so is every point above `low` that is joined to one through a chain of such points
/// along the neighbour lists.
pub(crate) fn hysteresis(angles: &[f64], gamma: f64, low: f64, lists: NeighbourLists<'_>) -> Vec<bool> {
    let mut flag: Vec<bool> = angles.iter().map(|&a| a > gamma).collect();
    if low >= gamma {
        return flag;
    }
    let mut stack: Vec<u32> = (0..angles.len() as u32).filter(|&i| flag[i as usize]).collect();
    while let Some(i) = stack.pop() {
        let list = match lists {
            NeighbourLists::Delaunay(d) => d.of(i as usize),
            NeighbourLists::Knn(nb) => nb.of(i as usize),
        };
        for &j in list {
            if !flag[j as usize] && angles[j as usize] > low {
                flag[j as usize] = true;
                stack.push(j);
            }
        }
    }
    flag
}

/// The neighbour lists [`opening_angles`] measures on.
#[derive(Clone, Copy, Debug)]
pub(crate) enum NeighbourLists<'a> {
    /// Counter-clockwise Delaunay neighbourhoods.
    Delaunay(&'a DelaunayNeighbourhoods),
    /// Raw kNN rows.
    Knn(&'a Neighbourhoods),
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn gaps_of_known_direction_sets() {
        let mut four = [0.0, PI / 2.0, PI, -PI / 2.0];
        assert!((largest_gap(&mut four, false) - PI / 2.0).abs() < 1e-12);
        let mut half = [0.0, 0.5, 1.0, PI];
        assert!((largest_gap(&mut half, false) - PI).abs() < 1e-12);
        assert_eq!(largest_gap(&mut [1.0], true), 2.0 * PI);
        // Counter-clockwise input is not re-sorted: the wrap-around gap counts.
        let mut ccw = [3.0, -3.0, -1.0, 1.0];
        let g = largest_gap(&mut ccw, true);
        assert!((g - 2.0).abs() < 1e-12, "{g}");
        // All neighbours in one direction (duplicates along a ray): the whole turn is open.
        assert_eq!(largest_gap(&mut [0.5, 0.5, 0.5], false), 2.0 * PI);
        assert_eq!(largest_gap(&mut [0.5, 0.5], true), 2.0 * PI);
    }

    #[test]
    fn hole_bound_matches_the_appendix() {
        assert!((hole_radius_bound(1.0, PI / 2.0) - 1.0 / 2f64.sqrt()).abs() < 1e-12);
        assert!((hole_radius_bound(1.0, 0.9 * PI) - 3.196).abs() < 1e-3);
    }
}
