//! The Gabriel subgraph of a geometric graph (thesis §2.4.2, §5.3): an edge `{a, b}` is kept iff
//! no blocker point lies strictly inside the ball with diameter `ab`.
//!
//! The blocker set is any indexed point set: the cloud itself (the usual Gabriel graph
//! restricted to the given edges), or a subset such as the boundary points of §5.3. "Strictly
//! inside" is the predicate `(c − a) · (c − b) < 0` (Thales: `c` sees `ab` at an obtuse angle),
//! evaluated on the candidates of a ball query around the midpoint; points on the sphere (the
//! endpoints themselves, their exact duplicates, cocircular points) do not block. Edges are
//! tested in parallel, in the Morton order of their first endpoint (memory locality), and
//! returned in input order, so the result does not depend on the thread count or on the order of
//! the points. Cost: one ball query per edge.

use rayon::prelude::*;

use super::GraphError;
use crate::spatial::{morton, SpatialIndex};
use crate::types::Point3;

/// The edges of `edges` (pairs of indices into `points`) whose diametral ball contains no point
/// of `blockers` strictly inside, in input order.
///
/// # Errors
/// [`GraphError::VertexOutOfRange`] naming the first edge with an endpoint `≥ points.len()`.
///
/// # Example
/// ```
/// use pointweave::graph::gabriel_subgraph;
/// use pointweave::spatial::BruteForce;
/// use pointweave::Point3;
/// // The long side of an obtuse triangle is blocked by the third vertex.
/// let p = [Point3::new(0.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.0), Point3::new(1.0, 0.2, 0.0)];
/// let kept = gabriel_subgraph(&p, &[[0, 1], [0, 2], [1, 2]], &BruteForce::new(&p).unwrap()).unwrap();
/// assert_eq!(kept, vec![[0, 2], [1, 2]]);
/// ```
pub fn gabriel_subgraph(
    points: &[Point3],
    edges: &[[u32; 2]],
    blockers: &dyn SpatialIndex,
) -> Result<Vec<[u32; 2]>, GraphError> {
    let vertices = points.len();
    if let Some(edge) = edges.par_iter().position_first(|e| e[0] as usize >= vertices || e[1] as usize >= vertices) {
        let e = edges[edge];
        let vertex = if e[0] as usize >= vertices { e[0] } else { e[1] };
        return Err(GraphError::VertexOutOfRange { edge, vertex, vertices });
    }
    let blocker_points = blockers.points();
    // Test the edges in the Morton order of their first endpoint: consecutive ball queries then
    // touch the same part of the index (edges of a cloud in random order made every query a
    // cache miss). The flags go back to input order, so the order only changes the speed.
    let rank = morton::inverse(&morton::order(points));
    let mut by_rank: Vec<(u32, u32)> =
        edges.iter().enumerate().map(|(e, &[i, _])| (rank[i as usize], e as u32)).collect();
    by_rank.par_sort_unstable();
    let kept_in_rank_order: Vec<bool> = by_rank
        .par_iter()
        .map_init(Vec::new, |out, &(_, e)| {
            let [i, j] = edges[e as usize];
            let (a, b) = (points[i as usize], points[j as usize]);
            let centre = (a + b) * 0.5;
            // A little beyond the radius so rounding cannot hide a blocker; the predicate decides.
            let radius = a.distance(b) * 0.5 * (1.0 + 1e-9);
            blockers.ball(centre, radius, None, out);
            !out.iter().any(|nb| {
                let c = blocker_points[nb.index as usize];
                (c - a).dot(c - b) < 0.0
            })
        })
        .collect();
    let mut keep = vec![false; edges.len()];
    for (&(_, e), k) in by_rank.iter().zip(kept_in_rank_order) {
        keep[e as usize] = k;
    }
    Ok(edges.iter().zip(keep).filter(|(_, k)| *k).map(|(e, _)| *e).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{BruteForce, KdTree};
    use pointweave_testkit::shapes;

    #[test]
    fn matches_brute_force_with_the_cloud_and_a_subset_as_blockers() {
        for seed in 0..6u64 {
            let points =
                if seed % 2 == 0 { shapes::uniform_cube(300, seed) } else { shapes::sphere(300, 1.0, seed).points };
            let edges: Vec<[u32; 2]> = (0..300u32)
                .flat_map(|i| (i + 1..300).filter(move |j| (i * 31 + j * 17) % 11 == 0).map(move |j| [i, j]))
                .collect();
            let brute = |blockers: &[Point3]| -> Vec<[u32; 2]> {
                edges
                    .iter()
                    .filter(|&&[i, j]| {
                        let (a, b) = (points[i as usize], points[j as usize]);
                        !blockers.iter().any(|&c| (c - a).dot(c - b) < 0.0)
                    })
                    .copied()
                    .collect()
            };
            let all = KdTree::new(&points).unwrap();
            assert_eq!(gabriel_subgraph(&points, &edges, &all).unwrap(), brute(&points), "seed {seed}");
            let subset: Vec<Point3> = points.iter().step_by(3).copied().collect();
            let some = BruteForce::new(&subset).unwrap();
            assert_eq!(gabriel_subgraph(&points, &edges, &some).unwrap(), brute(&subset), "seed {seed}");
        }
    }

    #[test]
    fn points_on_the_sphere_and_duplicates_do_not_block() {
        // A square: the diagonal's ball has the other two corners on its sphere.
        let p = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 0.0),
        ];
        let index = KdTree::new(&p).unwrap();
        assert_eq!(gabriel_subgraph(&p, &[[0, 2], [0, 1], [4, 1]], &index).unwrap(), vec![[0, 2], [0, 1], [4, 1]]);
        assert!(gabriel_subgraph(&p, &[], &index).unwrap().is_empty());
        assert_eq!(
            gabriel_subgraph(&p, &[[0, 1], [2, 7]], &index),
            Err(GraphError::VertexOutOfRange { edge: 1, vertex: 7, vertices: 5 })
        );
    }
}
