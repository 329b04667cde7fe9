//! The minimum spanning graph (MSG) of thesis §2.4.2: Kruskal's greedy pass over candidate edges
//! by increasing length, which also keeps an edge that closes a cycle when that cycle is long.
//!
//! An edge joining two components is always taken (so the MSG contains the minimum spanning
//! forest of the candidates); an edge `{u, v}` inside a component is taken when the shortest
//! path from `u` to `v` in the graph built so far has at least `min_cycle` edges, i.e. when the
//! smallest cycle it closes has more than `min_cycle` edges. Short cycles are local (triangles
//! and quads of the sampling); long ones go around holes and handles, which is what the MSG adds
//! to the MST (loops kept only above a length threshold). The threshold counts edges rather than
//! metres, so it is scale-free. The thesis notes (Fig. 5.3) that on boundary points MST and MSG
//! give incomplete loops; chapter 5's method replaces them there.
//!
//! The path test is a breadth-first search from `u` cut at depth `min_cycle − 1`, with visit
//! stamps so nothing is cleared between edges. Ties in length are broken by `(i, j)`; the pass is
//! sequential (each decision depends on the previous ones) and deterministic.

use super::{GraphError, UnionFind, WeightedEdge};

/// The minimum spanning graph of the candidate `edges` on `vertices` vertices, keeping
/// cycle-closing edges whose shortest cycle has more than `min_cycle` edges (see the module
/// docs). Returns the kept edges (`i < j`) in the order they were taken (ascending
/// `(weight, i, j)`).
///
/// # Errors
/// [`GraphError::VertexOutOfRange`], [`GraphError::NonFiniteWeight`] naming the first bad edge,
/// [`GraphError::TooManyVertices`].
///
/// # Example
/// ```
/// use pointweave::graph::{minimum_spanning_graph, WeightedEdge};
/// let e = |i, j, weight| WeightedEdge { i, j, weight };
/// // A square with one diagonal: the square's 4-cycle is long enough for min_cycle = 3, not 4.
/// let edges = [e(0, 1, 1.0), e(1, 2, 1.0), e(2, 3, 1.0), e(3, 0, 1.0), e(0, 2, 1.4)];
/// assert_eq!(minimum_spanning_graph(4, &edges, 3).unwrap().len(), 4);
/// assert_eq!(minimum_spanning_graph(4, &edges, 4).unwrap().len(), 3);
/// ```
pub fn minimum_spanning_graph(
    vertices: usize,
    edges: &[WeightedEdge],
    min_cycle: usize,
) -> Result<Vec<WeightedEdge>, GraphError> {
    if vertices > u32::MAX as usize {
        return Err(GraphError::TooManyVertices { vertices });
    }
    for (k, e) in edges.iter().enumerate() {
        for v in [e.i, e.j] {
            if v as usize >= vertices {
                return Err(GraphError::VertexOutOfRange { edge: k, vertex: v, vertices });
            }
        }
        if !e.weight.is_finite() {
            return Err(GraphError::NonFiniteWeight { edge: k, weight: e.weight });
        }
    }
    let mut sorted: Vec<WeightedEdge> = edges
        .iter()
        .filter(|e| e.i != e.j)
        .map(|e| WeightedEdge { i: e.i.min(e.j), j: e.i.max(e.j), weight: e.weight })
        .collect();
    sorted.sort_unstable_by(|a, b| a.weight.total_cmp(&b.weight).then((a.i, a.j).cmp(&(b.i, b.j))));
    sorted.dedup_by(|b, a| a.i == b.i && a.j == b.j);
    let mut sets = UnionFind::new(vertices);
    let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); vertices];
    let mut bfs = BoundedBfs::new(vertices);
    let mut kept = Vec::new();
    for e in sorted {
        let take = sets.union(e.i, e.j) || !bfs.within(&adjacency, e.i, e.j, min_cycle.saturating_sub(1));
        if take {
            adjacency[e.i as usize].push(e.j);
            adjacency[e.j as usize].push(e.i);
            kept.push(e);
        }
    }
    Ok(kept)
}

/// Breadth-first search cut at a depth, with visit stamps so nothing is cleared between calls.
struct BoundedBfs {
    stamp: Vec<u32>,
    round: u32,
    frontier: Vec<u32>,
    next: Vec<u32>,
}

impl BoundedBfs {
    fn new(vertices: usize) -> Self {
        Self { stamp: vec![0; vertices], round: 0, frontier: Vec::new(), next: Vec::new() }
    }

    /// Whether `v` is within `depth` edges of `u` in `adjacency`.
    fn within(&mut self, adjacency: &[Vec<u32>], u: u32, v: u32, depth: usize) -> bool {
        self.round += 1;
        let round = self.round;
        self.frontier.clear();
        self.frontier.push(u);
        self.stamp[u as usize] = round;
        for _ in 0..depth {
            self.next.clear();
            for &x in &self.frontier {
                for &y in &adjacency[x as usize] {
                    if y == v {
                        return true;
                    }
                    if self.stamp[y as usize] != round {
                        self.stamp[y as usize] = round;
                        self.next.push(y);
                    }
                }
            }
            if self.next.is_empty() {
                return false;
            }
            std::mem::swap(&mut self.frontier, &mut self.next);
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::minimum_spanning_forest;
    use pointweave_testkit::Rng;

    /// Unbounded BFS distance (edges) in the graph of `edges`, `usize::MAX` if unreachable.
    fn distance(n: usize, edges: &[[u32; 2]], u: u32, v: u32) -> usize {
        let mut adj = vec![Vec::new(); n];
        for e in edges {
            adj[e[0] as usize].push(e[1]);
            adj[e[1] as usize].push(e[0]);
        }
        let mut dist = vec![usize::MAX; n];
        dist[u as usize] = 0;
        let mut queue = std::collections::VecDeque::from([u]);
        while let Some(x) = queue.pop_front() {
            for &y in &adj[x as usize] {
                if dist[y as usize] == usize::MAX {
                    dist[y as usize] = dist[x as usize] + 1;
                    queue.push_back(y);
                }
            }
        }
        dist[v as usize]
    }

    /// Checks the definition edge by edge: in ascending order, an edge is kept iff its endpoints
    /// are at least `min_cycle` apart (or disconnected) in the graph of the kept earlier edges.
    #[test]
    fn every_decision_follows_the_definition_and_contains_the_mst() {
        let mut rng = Rng::new(41);
        for case in 0..150 {
            let n = 3 + (rng.uniform() * 40.0) as usize;
            let mut edges = Vec::new();
            for i in 0..n as u32 {
                for j in i + 1..n as u32 {
                    if rng.uniform() < 0.25 {
                        // Coarse weights make ties; the (i, j) rule resolves them.
                        edges.push(WeightedEdge { i, j, weight: (rng.uniform() * 8.0).floor() });
                    }
                }
            }
            let min_cycle = 3 + case % 6;
            let msg = minimum_spanning_graph(n, &edges, min_cycle).unwrap();
            let mut order = edges.clone();
            order.sort_by(|a, b| a.weight.total_cmp(&b.weight).then((a.i, a.j).cmp(&(b.i, b.j))));
            let mut built: Vec<[u32; 2]> = Vec::new();
            let mut expected = Vec::new();
            for e in &order {
                let d = distance(n, &built, e.i, e.j);
                if d >= min_cycle {
                    built.push([e.i, e.j]);
                    expected.push(*e);
                }
            }
            assert_eq!(msg, expected, "case {case}");
            let mst = minimum_spanning_forest(n, &edges).unwrap();
            for t in &mst.edges {
                assert!(msg.iter().any(|m| m.i == t.i && m.j == t.j), "case {case}: MST edge {t:?} missing");
            }
        }
    }

    #[test]
    fn a_ring_closes_only_when_its_loop_is_long_enough() {
        // Points on a circle, candidates = each point to its two successors.
        let n = 24u32;
        let p = |i: u32| {
            let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
            (a.cos(), a.sin())
        };
        let len = |i: u32, j: u32| ((p(i).0 - p(j).0).powi(2) + (p(i).1 - p(j).1).powi(2)).sqrt();
        let edges: Vec<WeightedEdge> =
            (0..n).map(|i| WeightedEdge { i, j: (i + 1) % n, weight: len(i, (i + 1) % n) }).collect();
        assert_eq!(minimum_spanning_graph(n as usize, &edges, 10).unwrap().len(), n as usize);
        assert_eq!(minimum_spanning_graph(n as usize, &edges, n as usize).unwrap().len(), n as usize - 1);
        let bad = [WeightedEdge { i: 0, j: 99, weight: 1.0 }];
        assert!(matches!(
            minimum_spanning_graph(3, &bad, 3),
            Err(GraphError::VertexOutOfRange { edge: 0, vertex: 99, .. })
        ));
    }
}
