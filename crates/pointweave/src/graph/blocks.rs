//! Biconnected components (blocks) and cut vertices of an undirected graph (Hopcroft & Tarjan,
//! *Efficient algorithms for graph manipulation*, CACM 16(6), 1973), iteratively.
//!
//! A *block* is a maximal connected subgraph without a cut vertex of its own: a maximal
//! biconnected subgraph, or a bridge (a single edge whose removal disconnects its component).
//! Every edge lies in exactly one block; two blocks share at most one vertex, which is then a
//! *cut vertex* (removing it increases the number of connected components). Isolated vertices
//! belong to no block. Thesis §5.5 (BARYCENTRIC BICONNECT) and chapter 4 (Hamiltonian cycles of
//! biconnected outerplanar graphs, handled block by block) need exactly this.
//!
//! Algorithm: depth-first search with discovery times `disc` and low points `low` (the smallest
//! discovery time reachable by tree edges down and one back edge up), and a stack of edges. When
//! the search returns from a child `v` to its parent `u` with `low[v] ≥ disc[u]`, the edges on
//! the stack down to `{u, v}` form a block, and `u` is a cut vertex unless it is a DFS root with
//! a single child. The search keeps its own explicit stack of (vertex, next neighbour position),
//! so there is no recursion and no depth limit (a path of 10^7 vertices is fine). `O(V + E)`
//! time, `O(V + E)` memory.
//!
//! Determinism: roots are taken in increasing vertex order and neighbours in the (sorted) CSR
//! order, so the blocks and their order are a function of the graph alone.

use super::CsrGraph;

/// The blocks and cut vertices of a graph (see the module docs).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Blocks {
    /// The edges of each block, each edge as `[min, max]`, sorted; blocks in the order the
    /// search completes them.
    pub edges: Vec<Vec<[u32; 2]>>,
    /// The vertices of each block, sorted.
    pub vertices: Vec<Vec<u32>>,
    /// The cut vertices, sorted.
    pub cut_vertices: Vec<u32>,
}

impl Blocks {
    /// Number of blocks.
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// Whether there is no block (no edge in the graph).
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Whether block `b` is a bridge (a single edge).
    pub fn is_bridge(&self, b: usize) -> bool {
        self.edges[b].len() == 1
    }
}

/// One level of the explicit DFS stack.
struct Frame {
    vertex: u32,
    parent: u32,
    /// Position of the next neighbour to look at in the vertex's CSR row.
    next: usize,
}

/// The blocks and cut vertices of `graph` (see the module docs).
///
/// # Example
/// ```
/// use pointweave::graph::{biconnected_components, CsrGraph};
/// // Two triangles sharing vertex 2: two blocks, one cut vertex.
/// let g = CsrGraph::from_edges(5, &[[0, 1], [1, 2], [2, 0], [2, 3], [3, 4], [4, 2]]).unwrap();
/// let b = biconnected_components(&g);
/// assert_eq!(b.len(), 2);
/// assert_eq!(b.cut_vertices, vec![2]);
/// ```
pub fn biconnected_components(graph: &CsrGraph) -> Blocks {
    const UNSEEN: u32 = u32::MAX;
    let n = graph.len();
    let mut disc = vec![UNSEEN; n];
    let mut low = vec![0u32; n];
    let mut is_cut = vec![false; n];
    let mut time = 0u32;
    let mut stack: Vec<Frame> = Vec::new();
    let mut edge_stack: Vec<[u32; 2]> = Vec::new();
    let mut out = Blocks::default();
    for root in 0..n as u32 {
        if disc[root as usize] != UNSEEN || graph.degree(root as usize) == 0 {
            continue;
        }
        disc[root as usize] = time;
        low[root as usize] = time;
        time += 1;
        let mut root_children = 0usize;
        stack.push(Frame { vertex: root, parent: UNSEEN, next: 0 });
        while let Some(frame) = stack.last_mut() {
            let u = frame.vertex;
            let row = graph.neighbours(u as usize);
            if frame.next < row.len() {
                let v = row[frame.next];
                frame.next += 1;
                if v == frame.parent {
                    // The tree edge back to the parent (simple graph: exactly one).
                    continue;
                }
                let (ui, vi) = (u as usize, v as usize);
                if disc[vi] == UNSEEN {
                    edge_stack.push([u, v]);
                    disc[vi] = time;
                    low[vi] = time;
                    time += 1;
                    if u == root {
                        root_children += 1;
                    }
                    stack.push(Frame { vertex: v, parent: u, next: 0 });
                } else if disc[vi] < disc[ui] {
                    // A back edge to an ancestor (seen once, from the lower end).
                    edge_stack.push([u, v]);
                    low[ui] = low[ui].min(disc[vi]);
                }
                continue;
            }
            // `u` is finished: report to its parent.
            let parent = frame.parent;
            stack.pop();
            if parent == UNSEEN {
                continue;
            }
            let (pi, ui) = (parent as usize, u as usize);
            low[pi] = low[pi].min(low[ui]);
            if low[ui] >= disc[pi] {
                if parent != root {
                    is_cut[pi] = true;
                }
                let mut edges = Vec::new();
                while let Some(e) = edge_stack.pop() {
                    edges.push([e[0].min(e[1]), e[0].max(e[1])]);
                    if e == [parent, u] {
                        break;
                    }
                }
                edges.sort_unstable();
                let mut vertices: Vec<u32> = edges.iter().flatten().copied().collect();
                vertices.sort_unstable();
                vertices.dedup();
                out.edges.push(edges);
                out.vertices.push(vertices);
            }
        }
        if root_children >= 2 {
            is_cut[root as usize] = true;
        }
    }
    out.cut_vertices = (0..n as u32).filter(|&v| is_cut[v as usize]).collect();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::connected_components;

    /// Components of `g` without vertex `w` (w gets its own label, ignored by the callers).
    fn components_without(g: &CsrGraph, w: usize) -> Vec<u32> {
        let edges: Vec<[u32; 2]> = g.edges().filter(|e| e[0] as usize != w && e[1] as usize != w).collect();
        let h = CsrGraph::from_edges(g.len(), &edges).unwrap();
        connected_components(&h).labels
    }

    /// Brute force: cut vertices by removal; blocks as the classes of "no vertex separates the
    /// two edges" within a connected component.
    fn brute(g: &CsrGraph) -> (Vec<Vec<[u32; 2]>>, Vec<u32>) {
        let n = g.len();
        let base = connected_components(g);
        let count_without = |w: usize| {
            let labels = components_without(g, w);
            let mut seen: Vec<u32> = (0..n).filter(|&v| v != w).map(|v| labels[v]).collect();
            seen.sort_unstable();
            seen.dedup();
            seen.len()
        };
        let cut: Vec<u32> = (0..n).filter(|&w| count_without(w) > base.count).map(|w| w as u32).collect();
        let edges: Vec<[u32; 2]> = g.edges().collect();
        // Signature of each edge: its component, then for every w the component of G − w it
        // hangs in (through its endpoint other than w).
        let mut signature: Vec<Vec<u32>> = edges.iter().map(|e| vec![base.labels[e[0] as usize]]).collect();
        for w in 0..n {
            let labels = components_without(g, w);
            for (e, s) in edges.iter().zip(&mut signature) {
                let x = if e[0] as usize == w { e[1] } else { e[0] };
                s.push(labels[x as usize]);
            }
        }
        let mut classes: Vec<(Vec<u32>, Vec<[u32; 2]>)> = Vec::new();
        for (e, s) in edges.iter().zip(signature) {
            match classes.iter_mut().find(|(t, _)| *t == s) {
                Some((_, list)) => list.push(*e),
                None => classes.push((s, vec![*e])),
            }
        }
        let mut blocks: Vec<Vec<[u32; 2]>> = classes.into_iter().map(|(_, l)| l).collect();
        blocks.sort();
        (blocks, cut)
    }

    #[test]
    fn matches_brute_force_on_random_graphs() {
        let mut rng = pointweave_testkit::Rng::new(5);
        for case in 0..400 {
            let n = 1 + (rng.uniform() * 14.0) as usize;
            let edges = pointweave_testkit::graphs::random_edges(&mut rng, n, [0.1, 0.2, 0.35, 0.6][case % 4]);
            let g = CsrGraph::from_edges(n, &edges).unwrap();
            let got = biconnected_components(&g);
            let (blocks, cut) = brute(&g);
            let mut mine = got.edges.clone();
            mine.sort();
            assert_eq!(mine, blocks, "case {case}: edges {edges:?}");
            assert_eq!(got.cut_vertices, cut, "case {case}: edges {edges:?}");
            for (e, v) in got.edges.iter().zip(&got.vertices) {
                let mut w: Vec<u32> = e.iter().flatten().copied().collect();
                w.sort_unstable();
                w.dedup();
                assert_eq!(&w, v);
            }
        }
    }

    #[test]
    fn small_cases() {
        let empty = biconnected_components(&CsrGraph::from_edges(3, &[]).unwrap());
        assert!(empty.is_empty() && empty.cut_vertices.is_empty());
        // A path 0-1-2: two bridges, cut vertex 1.
        let path = biconnected_components(&CsrGraph::from_edges(3, &[[0, 1], [1, 2]]).unwrap());
        assert_eq!(path.len(), 2);
        assert!(path.is_bridge(0) && path.is_bridge(1));
        assert_eq!(path.cut_vertices, vec![1]);
        // A cycle: one block, no cut vertex.
        let cycle = biconnected_components(&CsrGraph::from_edges(4, &[[0, 1], [1, 2], [2, 3], [3, 0]]).unwrap());
        assert_eq!(cycle.len(), 1);
        assert_eq!(cycle.vertices[0], vec![0, 1, 2, 3]);
        assert!(cycle.cut_vertices.is_empty());
    }

    #[test]
    fn a_long_path_needs_no_recursion() {
        let n = 2_000_000u32;
        let edges: Vec<[u32; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
        let b = biconnected_components(&CsrGraph::from_edges(n as usize, &edges).unwrap());
        assert_eq!(b.len(), n as usize - 1);
        assert_eq!(b.cut_vertices.len(), n as usize - 2);
    }
}
