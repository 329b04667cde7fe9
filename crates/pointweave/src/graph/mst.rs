//! Minimum spanning forests by Kruskal's algorithm: parallel sort, then union–find.
//!
//! Ties are broken deterministically by the key `(weight, i, j)` with `i < j` (weights compared
//! with `f64::total_cmp`), so the forest is unique and does not depend on the input order or the
//! number of threads. Cost: `O(E log E)` for the (parallel, unstable, on unique 128-bit keys) sort,
//! then `O(E α(V))` for the sequential union–find pass.

use rayon::prelude::*;

use super::union_find::UnionFind;
use super::GraphError;

/// An undirected weighted edge `{i, j}`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WeightedEdge {
    /// One endpoint.
    pub i: u32,
    /// The other endpoint.
    pub j: u32,
    /// The weight (any finite value; smaller is preferred).
    pub weight: f64,
}

/// A minimum spanning forest: one minimum spanning tree per connected component of the input.
#[derive(Clone, Debug, PartialEq)]
pub struct SpanningForest {
    /// Tree edges with `i < j`, in the order they were accepted (ascending `(weight, i, j)`).
    pub edges: Vec<WeightedEdge>,
    /// Number of trees (connected components of the input graph, isolated vertices included).
    pub components: usize,
    /// Component label of every vertex, in `0..components`, numbered in the order of each
    /// component's smallest vertex.
    pub labels: Vec<u32>,
    /// Sum of the tree edge weights, added in acceptance order.
    pub total_weight: f64,
}

/// Maps an `f64` to a `u64` whose unsigned order is `f64::total_cmp`.
#[inline]
fn ordered_bits(w: f64) -> u64 {
    let b = w.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// Inverse of [`ordered_bits`].
#[inline]
fn from_ordered_bits(b: u64) -> f64 {
    if b >> 63 == 1 {
        f64::from_bits(b & !(1 << 63))
    } else {
        f64::from_bits(!b)
    }
}

/// The minimum spanning forest of the graph on `vertices` vertices with the given edges
/// (Kruskal). Self-loops are ignored; parallel edges are allowed (the lightest one wins).
///
/// # Errors
/// [`GraphError::VertexOutOfRange`] for an endpoint `≥ vertices`, [`GraphError::NonFiniteWeight`]
/// for a NaN or infinite weight (each naming the first offending edge), and
/// [`GraphError::TooManyVertices`].
///
/// # Example
/// ```
/// use pointweave::graph::{minimum_spanning_forest, WeightedEdge};
/// let e = |i, j, weight| WeightedEdge { i, j, weight };
/// let f = minimum_spanning_forest(4, &[e(0, 1, 1.0), e(1, 2, 2.0), e(0, 2, 0.5), e(2, 3, 1.0)]).unwrap();
/// assert_eq!(f.edges.len(), 3);
/// assert_eq!(f.total_weight, 2.5);
/// ```
pub fn minimum_spanning_forest(vertices: usize, edges: &[WeightedEdge]) -> Result<SpanningForest, GraphError> {
    if vertices > u32::MAX as usize {
        return Err(GraphError::TooManyVertices { vertices });
    }
    let bad = edges
        .par_iter()
        .position_first(|e| e.i as usize >= vertices || e.j as usize >= vertices || !e.weight.is_finite());
    if let Some(edge) = bad {
        let e = edges[edge];
        if !e.weight.is_finite() {
            return Err(GraphError::NonFiniteWeight { edge, weight: e.weight });
        }
        let vertex = if e.i as usize >= vertices { e.i } else { e.j };
        return Err(GraphError::VertexOutOfRange { edge, vertex, vertices });
    }
    let keys: Vec<u128> = edges
        .par_iter()
        .filter(|e| e.i != e.j)
        .map(|e| {
            let (i, j) = if e.i < e.j { (e.i, e.j) } else { (e.j, e.i) };
            edge_key(e.weight, i, j)
        })
        .collect();
    Ok(forest_from_keys(vertices, keys))
}

/// The sort key of edge `{i, j}` (`i < j`) of weight `w`: `(w, i, j)` in `f64::total_cmp` order.
#[inline]
pub(crate) fn edge_key(w: f64, i: u32, j: u32) -> u128 {
    (ordered_bits(w) as u128) << 64 | (i as u128) << 32 | j as u128
}

/// [`minimum_spanning_forest`] from validated, unique [`edge_key`]s (endpoints `< vertices`,
/// finite weights, `i < j`).
pub(crate) fn forest_from_keys(vertices: usize, keys: Vec<u128>) -> SpanningForest {
    let mut uf = UnionFind::new(vertices);
    let mut tree = Vec::with_capacity(vertices.saturating_sub(1));
    let mut total_weight = 0.0;
    filter_kruskal(keys, &mut uf, &mut tree, &mut total_weight);
    let labels = uf.labels();
    SpanningForest { edges: tree, components: uf.set_count(), labels, total_weight }
}

/// Below this many edges [`filter_kruskal`] sorts them all at once.
const FILTER_SMALL: usize = 1 << 20;

/// Kruskal over `keys` (`(weight bits, i, j)`, unique) in ascending order, accepting into `tree`.
///
/// Filter-Kruskal (Osipov, Sanders & Singler, ALENEX 2009): split at a sampled median key,
/// process the lighter half first (recursively), then drop the heavier edges whose endpoints are
/// already connected, before sorting what is left of them. Minimum spanning trees of kNN graphs
/// use mostly the shortest edges, so most heavy edges are filtered out unsorted. The accepted
/// edges and their order are exactly those of plain Kruskal on the whole sorted list.
fn filter_kruskal(mut keys: Vec<u128>, uf: &mut UnionFind, tree: &mut Vec<WeightedEdge>, total_weight: &mut f64) {
    if uf.set_count() <= 1 || keys.is_empty() {
        return;
    }
    if keys.len() > FILTER_SMALL {
        let step = keys.len() / 1024;
        let mut sample: Vec<u128> = (0..1024).map(|s| keys[s * step]).collect();
        sample.sort_unstable();
        let pivot = sample[sample.len() / 2];
        let (light, heavy): (Vec<u128>, Vec<u128>) = keys.into_par_iter().partition(|&k| k <= pivot);
        if !light.is_empty() && !heavy.is_empty() {
            filter_kruskal(light, uf, tree, total_weight);
            if uf.set_count() <= 1 {
                return;
            }
            let roots: Vec<u32> = (0..uf.len() as u32).map(|v| uf.find(v)).collect();
            let heavy: Vec<u128> = heavy
                .into_par_iter()
                .filter(|&k| roots[((k >> 32) as u32) as usize] != roots[(k as u32) as usize])
                .collect();
            filter_kruskal(heavy, uf, tree, total_weight);
            return;
        }
        keys = light.into_iter().chain(heavy).collect();
    }
    keys.par_sort_unstable();
    for key in keys {
        let (i, j) = ((key >> 32) as u32, key as u32);
        if uf.union(i, j) {
            let weight = from_ordered_bits((key >> 64) as u64);
            *total_weight += weight;
            tree.push(WeightedEdge { i, j, weight });
            if uf.set_count() == 1 {
                break;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Above `FILTER_SMALL` edges the filter path runs; it must accept exactly what plain Kruskal
    /// on the fully sorted list accepts, in the same order.
    #[test]
    fn filter_kruskal_equals_plain_kruskal() {
        let mut rng = pointweave_testkit::Rng::new(8);
        let n = 60_000u32;
        let m = FILTER_SMALL + FILTER_SMALL / 2;
        // Coarse weights (many ties, broken by (i, j)) on a sparse random multigraph with
        // self-loops.
        let edges: Vec<WeightedEdge> = (0..m)
            .map(|_| {
                let i = (rng.uniform() * f64::from(n)) as u32 % n;
                let j = (rng.uniform() * f64::from(n)) as u32 % n;
                WeightedEdge { i, j, weight: (rng.uniform() * 100.0).floor() }
            })
            .collect();
        let forest = minimum_spanning_forest(n as usize, &edges).unwrap();
        let mut keys: Vec<u128> =
            edges.iter().filter(|e| e.i != e.j).map(|e| edge_key(e.weight, e.i.min(e.j), e.i.max(e.j))).collect();
        keys.sort_unstable();
        let mut uf = UnionFind::new(n as usize);
        let mut plain = Vec::new();
        for k in keys {
            let (i, j) = ((k >> 32) as u32, k as u32);
            if uf.union(i, j) {
                plain.push(WeightedEdge { i, j, weight: from_ordered_bits((k >> 64) as u64) });
            }
        }
        assert_eq!(forest.edges, plain);
        assert_eq!(forest.components, uf.set_count());
    }

    fn e(i: u32, j: u32, weight: f64) -> WeightedEdge {
        WeightedEdge { i, j, weight }
    }

    /// Brute-force oracle: the minimum total weight over all spanning trees of a small graph.
    fn brute_force_min_weight(n: usize, edges: &[WeightedEdge]) -> Option<f64> {
        let m = edges.len();
        let mut best: Option<f64> = None;
        for mask in 0u32..(1 << m) {
            if mask.count_ones() as usize != n - 1 {
                continue;
            }
            let mut uf = UnionFind::new(n);
            let mut w = 0.0;
            let mut ok = true;
            for (b, ed) in edges.iter().enumerate() {
                if mask >> b & 1 == 1 {
                    ok &= uf.union(ed.i, ed.j);
                    w += ed.weight;
                }
            }
            if ok && best.is_none_or(|x| w < x) {
                best = Some(w);
            }
        }
        best
    }

    #[test]
    fn ordered_bits_roundtrip_and_order() {
        let xs = [-1e300, -2.0, -0.0, 0.0, 1e-300, 0.5, 1.0, 3e10];
        for w in xs.windows(2) {
            assert!(ordered_bits(w[0]) < ordered_bits(w[1]));
        }
        for x in xs {
            assert_eq!(from_ordered_bits(ordered_bits(x)).to_bits(), x.to_bits());
        }
    }

    #[test]
    fn matches_brute_force_on_seeded_random_graphs() {
        const SEED: u64 = 0x5EED_0057;
        let mut rng = pointweave_testkit::Rng::new(SEED);
        for _case in 0..200 {
            let n = 2 + rng.below(6);
            let m = rng.below(12);
            let edges: Vec<_> =
                (0..m).map(|_| e(rng.below(n) as u32, rng.below(n) as u32, rng.below(5) as f64)).collect();
            let f = minimum_spanning_forest(n, &edges).unwrap();
            let mut uf = UnionFind::new(n);
            for ed in &edges {
                uf.union(ed.i, ed.j);
            }
            assert_eq!(f.components, uf.set_count());
            assert_eq!(f.edges.len(), n - f.components);
            if f.components == 1 {
                assert_eq!(Some(f.total_weight), brute_force_min_weight(n, &edges));
            }
        }
    }

    #[test]
    fn ties_are_broken_by_indices_regardless_of_order() {
        let a = [e(2, 3, 1.0), e(0, 1, 1.0), e(1, 2, 1.0), e(3, 0, 1.0), e(0, 2, 1.0)];
        let mut b = a;
        b.reverse();
        for ed in b.iter_mut() {
            std::mem::swap(&mut ed.i, &mut ed.j);
        }
        let fa = minimum_spanning_forest(4, &a).unwrap();
        let fb = minimum_spanning_forest(4, &b).unwrap();
        assert_eq!(fa, fb);
        assert_eq!(fa.edges.iter().map(|x| (x.i, x.j)).collect::<Vec<_>>(), vec![(0, 1), (0, 2), (0, 3)]);
    }

    #[test]
    fn errors_name_the_edge() {
        assert!(matches!(
            minimum_spanning_forest(3, &[e(0, 1, 1.0), e(1, 2, f64::NAN)]),
            Err(GraphError::NonFiniteWeight { edge: 1, .. })
        ));
        assert!(matches!(
            minimum_spanning_forest(3, &[e(0, 5, 1.0)]),
            Err(GraphError::VertexOutOfRange { edge: 0, vertex: 5, vertices: 3 })
        ));
        let f = minimum_spanning_forest(3, &[e(1, 1, 0.0)]).unwrap();
        assert_eq!((f.components, f.labels), (3, vec![0, 1, 2]));
    }
}
