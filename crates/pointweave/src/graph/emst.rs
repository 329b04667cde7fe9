//! The Euclidean minimum spanning tree of a point cloud (thesis §2.4.2), from a kNN candidate
//! graph.
//!
//! 1. Candidates: the edges of a neighbourhood (normally the `k` nearest neighbours, `k = 16`),
//!    weighted by their Euclidean length, read from the rows' `distances` (the
//!    [`Neighbourhoods`] invariant: `|p_i − p_j|` computed as in the spatial indices, bitwise
//!    equal to `Point3::distance`). Looking the points up instead cost about 40% of the EMST on
//!    a 1M-point cloud in random order, every lookup a cache miss.
//! 2. Kruskal over the candidates ([`super::minimum_spanning_forest`]: filter-Kruskal, union–find,
//!    deterministic `(length, i, j)` ties).
//! 3. If the candidate graph is not connected (separate clusters farther apart than their
//!    `k`-th neighbours), the forest is linked by the cut property: the shortest edge leaving a
//!    component is in the minimum spanning tree of the complete graph. Repeatedly the *smallest*
//!    component (fewest points, smallest point index on ties; kept in a heap) is joined to its
//!    nearest point outside it, found exactly: by kNN queries of growing `k` when the component is small (among its
//!    `|C| + 1` nearest neighbours any point has one outside `C`), or with a kd-tree of all other
//!    points when it is large. Each round costs `O(|C|² log n)` or `O(n log n)`, whichever is
//!    smaller.
//!
//! The result is the exact Euclidean MST whenever every EMST edge inside a component is a
//! candidate. That holds for a kNN graph when each EMST edge joins one of the `k` nearest
//! neighbours of an endpoint, which in practice is the case for `k ≥ 8` on surface samples (the
//! EMST has maximum degree 12 in 3D and its edges are short); the tests compare total lengths
//! with a dense Prim on seeded clouds. Ties between equal lengths are broken by `(i, j)`, so the
//! tree is unique.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use super::mst::{edge_key, forest_from_keys};
use super::{GraphError, UnionFind, WeightedEdge};
use crate::neighbourhood::Neighbourhoods;
use crate::spatial::{morton, KdTree, Neighbour, SpatialIndex};
use crate::types::Point3;

/// A Euclidean minimum spanning tree (or forest, for an empty or one-point cloud).
#[derive(Clone, Debug, PartialEq)]
pub struct Emst {
    /// Tree edges `i < j` with their lengths: the candidate edges first, in ascending
    /// `(length, i, j)`, then the linking edges in the order they were added.
    pub edges: Vec<WeightedEdge>,
    /// Sum of the edge lengths.
    pub total_length: f64,
    /// Connected components of the candidate graph (1 when it was connected).
    pub candidate_components: usize,
    /// Number of edges added by the linking step (`candidate_components − 1` for a non-empty
    /// cloud).
    pub linking_edges: usize,
}

/// The Euclidean minimum spanning tree of `points` over the candidate edges of `candidates`
/// (see the module docs), linked into one tree if the candidates leave several components.
///
/// # Errors
/// [`GraphError::Invalid`] when `candidates` does not have one row per point or names a point out
/// of range; [`GraphError::TooManyVertices`] beyond `u32::MAX` points;
/// [`GraphError::Invalid`] also for a point with a NaN or infinite coordinate.
///
/// # Example
/// ```
/// use pointweave::graph::euclidean_mst;
/// use pointweave::neighbourhood::{compute, Neighbourhood};
/// use pointweave::progress::NoProgress;
/// use pointweave::spatial::KdTree;
/// use pointweave::Point3;
/// // Two clusters of three points, 100 apart: k = 2 cannot see across, the linking step joins them.
/// let p: Vec<Point3> = [0.0, 1.0, 2.0, 100.0, 101.0, 102.0].iter().map(|&x| Point3::new(x, 0.0, 0.0)).collect();
/// let index = KdTree::new(&p).unwrap();
/// let nb = compute(&index, Neighbourhood::Knn { k: 2 }, &NoProgress).unwrap();
/// let t = euclidean_mst(&p, &nb).unwrap();
/// assert_eq!((t.edges.len(), t.candidate_components, t.linking_edges), (5, 2, 1));
/// assert_eq!(t.total_length, 102.0);
/// ```
pub fn euclidean_mst(points: &[Point3], candidates: &Neighbourhoods) -> Result<Emst, GraphError> {
    let n = points.len();
    if n > u32::MAX as usize {
        return Err(GraphError::TooManyVertices { vertices: n });
    }
    if candidates.len() != n {
        return Err(GraphError::Invalid { what: format!("{} neighbourhood rows for {n} points", candidates.len()) });
    }
    if let Some((point, neighbour)) = candidates.first_out_of_range(n) {
        return Err(GraphError::Invalid {
            what: format!("point {point} has neighbour {neighbour} but there are only {n} points"),
        });
    }
    if let Some(point) = points.iter().position(|p| !p.is_finite()) {
        return Err(GraphError::Invalid { what: format!("point {point} has a non-finite coordinate") });
    }
    // Each undirected candidate once, as a sort key: from i's row when i < j, or when j < i and
    // i is not in j's row (halves the sort for mutual neighbours).
    // Rows visited in Morton order: the rows `j` looked up by the mutual-neighbour check are then
    // those of points visited just before (in cache), not random ones. The keys are sorted, so
    // the visiting order does not change the tree.
    let order = morton::order(points);
    let keys: Vec<u128> = order
        .par_iter()
        .flat_map_iter(|&i| {
            let i = i as usize;
            let range = candidates.offsets[i]..candidates.offsets[i + 1];
            candidates.indices[range.clone()]
                .iter()
                .zip(&candidates.distances[range])
                .filter(move |&(&j, _)| {
                    let j = j as usize;
                    j > i || (j < i && !candidates.of(j).contains(&(i as u32)))
                })
                .map(move |(&j, &d)| {
                    let (a, b) = if (i as u32) < j { (i as u32, j) } else { (j, i as u32) };
                    edge_key(d, a, b)
                })
        })
        .collect();
    let forest = forest_from_keys(n, keys);
    let candidate_components = forest.components;
    let mut tree = forest.edges;
    let mut linking_edges = 0;
    if candidate_components > 1 {
        let links = link_components(points, &forest.labels, candidate_components)?;
        linking_edges = links.len();
        tree.extend(links);
    }
    let total_length = tree.iter().map(|e| e.weight).sum();
    Ok(Emst { edges: tree, total_length, candidate_components, linking_edges })
}

/// Whether `(d2, i, j)` orders before `(e2, k, l)`.
fn shorter(a: (f64, u32, u32), b: (f64, u32, u32)) -> bool {
    a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))).is_lt()
}

/// Edges joining the components (`labels` in `0..count`) into one tree, by repeatedly linking the
/// smallest component to its nearest outside point (see the module docs).
fn link_components(points: &[Point3], labels: &[u32], count: usize) -> Result<Vec<WeightedEdge>, GraphError> {
    let n = points.len();
    let index = KdTree::new(points).map_err(|e| GraphError::Invalid { what: e.to_string() })?;
    let mut sets = UnionFind::new(count);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); count];
    for (i, &l) in labels.iter().enumerate() {
        members[l as usize].push(i as u32);
    }
    let mut links = Vec::with_capacity(count - 1);
    let mut out: Vec<Neighbour> = Vec::new();
    // Components by (size, smallest point), smallest first; entries of merged-away or grown
    // components are stale and skipped when popped. Labels number components by their smallest
    // point, so the members lists start sorted and `first` is their first entry.
    let mut first: Vec<u32> = members.iter().map(|m| m[0]).collect();
    let mut queue: BinaryHeap<Reverse<(usize, u32, u32)>> =
        (0..count as u32).map(|r| Reverse((members[r as usize].len(), first[r as usize], r))).collect();
    while sets.set_count() > 1 {
        let (root, size) = loop {
            let Reverse((size, _, r)) = queue.pop().expect("a live component is queued");
            if sets.find(r) == r && members[r as usize].len() == size {
                break (r, size);
            }
        };
        let component = &members[root as usize];
        let inside = |sets: &mut UnionFind, j: u32| sets.find(labels[j as usize]) == root;
        let mut best: Option<(f64, u32, u32)> = None;
        if size * size <= n {
            for &p in component {
                let mut k = 2usize.min(n - 1);
                loop {
                    index.knn(points[p as usize], k, f64::INFINITY, Some(p), &mut out);
                    if let Some(nb) = out.iter().find(|nb| !inside(&mut sets, nb.index)) {
                        let (a, b) = (p.min(nb.index), p.max(nb.index));
                        let cand = (nb.distance_squared, a, b);
                        if best.is_none_or(|b| shorter(cand, b)) {
                            best = Some(cand);
                        }
                        break;
                    }
                    k = (2 * k).min(n - 1);
                }
            }
        } else {
            let others: Vec<u32> = (0..n as u32).filter(|&j| !inside(&mut sets, j)).collect();
            let other_points: Vec<Point3> = others.iter().map(|&j| points[j as usize]).collect();
            let other_index = KdTree::new(&other_points).map_err(|e| GraphError::Invalid { what: e.to_string() })?;
            for &p in component {
                // All nearest at the minimum distance, so that the (i, j) tie rule can be applied.
                other_index.knn(points[p as usize], 1, f64::INFINITY, None, &mut out);
                let d2 = out[0].distance_squared;
                other_index.ball(points[p as usize], d2.sqrt() * (1.0 + 1e-12), None, &mut out);
                for nb in out.iter().filter(|nb| nb.distance_squared == d2) {
                    let q = others[nb.index as usize];
                    let (a, b) = (p.min(q), p.max(q));
                    let cand = (d2, a, b);
                    if best.is_none_or(|b| shorter(cand, b)) {
                        best = Some(cand);
                    }
                }
            }
        }
        let (d2, a, b) = best.expect("a point outside the component exists");
        let outside = if sets.find(labels[a as usize]) == root { b } else { a };
        let other = sets.find(labels[outside as usize]);
        sets.union(root, other);
        let merged = sets.find(root);
        let (keep, gone) = if merged == root { (root, other) } else { (other, root) };
        let moved = std::mem::take(&mut members[gone as usize]);
        members[keep as usize].extend(moved);
        first[keep as usize] = first[keep as usize].min(first[gone as usize]);
        queue.push(Reverse((members[keep as usize].len(), first[keep as usize], keep)));
        let weight = d2.sqrt();
        if !weight.is_finite() {
            return Err(GraphError::NonFiniteWeight { edge: links.len(), weight });
        }
        links.push(WeightedEdge { i: a, j: b, weight });
    }
    Ok(links)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbourhood::{compute, Neighbourhood};
    use crate::progress::NoProgress;
    use pointweave_testkit::{shapes, Rng};

    /// Dense Prim on the complete graph: the reference total length.
    fn prim(points: &[Point3]) -> f64 {
        let n = points.len();
        if n < 2 {
            return 0.0;
        }
        let mut dist = vec![f64::INFINITY; n];
        let mut done = vec![false; n];
        dist[0] = 0.0;
        let mut total = 0.0;
        for _ in 0..n {
            let u = (0..n).filter(|&v| !done[v]).min_by(|&a, &b| dist[a].total_cmp(&dist[b])).unwrap();
            done[u] = true;
            total += dist[u];
            for v in 0..n {
                if !done[v] {
                    dist[v] = dist[v].min(points[u].distance(points[v]));
                }
            }
        }
        total
    }

    fn emst(points: &[Point3], k: usize) -> Emst {
        let index = KdTree::new(points).unwrap();
        let nb = compute(&index, Neighbourhood::Knn { k: k.min(points.len() - 1) }, &NoProgress).unwrap();
        euclidean_mst(points, &nb).unwrap()
    }

    fn assert_spanning_tree(points: &[Point3], t: &Emst) {
        assert_eq!(t.edges.len(), points.len() - 1);
        let mut sets = UnionFind::new(points.len());
        for e in &t.edges {
            assert!(e.i < e.j);
            assert!(sets.union(e.i, e.j), "cycle through {e:?}");
            assert_eq!(e.weight, points[e.i as usize].distance(points[e.j as usize]));
        }
    }

    #[test]
    fn equals_dense_prim_on_seeded_clouds() {
        let mut rng = Rng::new(3);
        for case in 0..60 {
            let n = 2 + (rng.uniform() * 300.0) as usize;
            let points = match case % 3 {
                0 => shapes::uniform_cube(n, case as u64),
                1 => shapes::sphere(n, 1.0, case as u64).points,
                _ => {
                    // Clusters far apart: the k-graph is disconnected, the linking step is exact.
                    let c = shapes::uniform_cube(n, case as u64);
                    c.iter().enumerate().map(|(i, p)| *p + Point3::splat(10.0 * (i % 4) as f64)).collect()
                }
            };
            let t = emst(&points, 16);
            assert_spanning_tree(&points, &t);
            let reference = prim(&points);
            assert!(
                (t.total_length - reference).abs() <= 1e-9 * reference.max(1.0),
                "case {case}: {} vs {reference}",
                t.total_length
            );
        }
    }

    #[test]
    fn many_small_components_and_one_large() {
        // A dense blob plus isolated outliers: both branches of the linking step.
        // Twelve clusters of ten points (k = 8 cannot leave a cluster), 20 apart, and a blob.
        let mut points = shapes::uniform_cube(400, 9);
        for c in 0..12 {
            for p in shapes::uniform_cube(10, 100 + c) {
                points.push(p + Point3::new(20.0 * (c + 1) as f64, 0.0, 0.0));
            }
        }
        let t = emst(&points, 8);
        assert_spanning_tree(&points, &t);
        assert!(t.candidate_components > 1);
        assert_eq!(t.linking_edges, t.candidate_components - 1);
        assert!((t.total_length - prim(&points)).abs() < 1e-9 * t.total_length);
        // Two equal halves far apart: the large-component branch.
        let mut two = shapes::uniform_cube(300, 4);
        two.extend(shapes::uniform_cube(300, 5).iter().map(|p| *p + Point3::X * 50.0));
        let t = emst(&two, 8);
        assert_spanning_tree(&two, &t);
        assert!((t.total_length - prim(&two)).abs() < 1e-9 * t.total_length);
    }

    #[test]
    fn degenerate_inputs() {
        let one = [Point3::ZERO];
        let nb = Neighbourhoods { offsets: vec![0, 0], indices: vec![], distances: vec![] };
        let t = euclidean_mst(&one, &nb).unwrap();
        assert!(t.edges.is_empty() && t.total_length == 0.0);
        // Duplicates: zero-length edges, still a tree.
        let dup = vec![Point3::ONE; 10];
        let t = emst(&dup, 3);
        assert_spanning_tree(&dup, &t);
        assert_eq!(t.total_length, 0.0);
        let bad = Neighbourhoods { offsets: vec![0, 1], indices: vec![5], distances: vec![1.0] };
        assert!(matches!(euclidean_mst(&one, &bad), Err(GraphError::Invalid { .. })));
    }
}
