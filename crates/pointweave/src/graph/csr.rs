//! Undirected graphs in compressed sparse row (CSR) form, and connected components.

use rayon::prelude::*;

use super::GraphError;
use crate::neighbourhood::Neighbourhoods;

/// The directed pair `a → b` as one sort key: row `a` first, then target `b`.
#[inline]
fn pair(a: u32, b: u32) -> u64 {
    (u64::from(a) << 32) | u64::from(b)
}

/// An undirected simple graph on the vertices `0..len()` in CSR form: the neighbours of vertex
/// `i` are `targets[offsets[i]..offsets[i + 1]]`, sorted ascending, without duplicates and
/// without `i` itself. Every edge `{i, j}` is stored twice, once in each row.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CsrGraph {
    /// `len() + 1` non-decreasing offsets into `targets`, starting at 0.
    pub offsets: Vec<usize>,
    /// Neighbour indices, row after row.
    pub targets: Vec<u32>,
}

impl CsrGraph {
    /// The undirected graph with the given edges on `vertices` vertices. Duplicate edges (in
    /// either direction) are merged and self-loops `{i, i}` are dropped.
    ///
    /// Cost: a parallel sort of the `2E` directed pairs, then one pass; the
    /// result does not depend on the number of threads or on the order of `edges`.
    ///
    /// # Errors
    /// [`GraphError::VertexOutOfRange`] naming the first edge with an endpoint `≥ vertices`;
    /// [`GraphError::TooManyVertices`] if `vertices > u32::MAX`.
    pub fn from_edges(vertices: usize, edges: &[[u32; 2]]) -> Result<Self, GraphError> {
        if vertices > u32::MAX as usize {
            return Err(GraphError::TooManyVertices { vertices });
        }
        if let Some((edge, e)) =
            edges.iter().enumerate().find(|(_, e)| e[0] as usize >= vertices || e[1] as usize >= vertices)
        {
            let vertex = if e[0] as usize >= vertices { e[0] } else { e[1] };
            return Err(GraphError::VertexOutOfRange { edge, vertex, vertices });
        }
        let pairs: Vec<u64> =
            edges.par_iter().filter(|e| e[0] != e[1]).flat_map_iter(|&[a, b]| [pair(a, b), pair(b, a)]).collect();
        Ok(Self::from_pairs(vertices, pairs))
    }

    /// The undirected kNN (or ball) graph of a neighbourhood: `{i, j}` is an edge when `j` is a
    /// neighbour of `i` or `i` a neighbour of `j` (thesis §2.1, "undirected kNN graph").
    pub fn from_neighbourhoods(neighbourhoods: &Neighbourhoods) -> Self {
        let n = neighbourhoods.len();
        let pairs: Vec<u64> = (0..n)
            .into_par_iter()
            .flat_map_iter(|i| {
                neighbourhoods
                    .of(i)
                    .iter()
                    .filter(move |&&j| j as usize != i)
                    .flat_map(move |&j| [pair(i as u32, j), pair(j, i as u32)])
            })
            .collect();
        Self::from_pairs(n, pairs)
    }

    /// The same graph as [`from_neighbourhoods`](Self::from_neighbourhoods), built by
    /// scattering the reverse lists instead of sorting all pairs: faster when the points are
    /// numbered with locality (Morton or tree order), so that neighbours are near in memory; in
    /// random order every scattered entry is a cache miss and the sort is faster.
    pub fn from_local_neighbourhoods(neighbourhoods: &Neighbourhoods) -> Self {
        let n = neighbourhoods.len();
        // Reverse lists: `i` appears in the list of every neighbour `j` of `i`, in increasing `i`.
        let mut reverse_offsets = vec![0usize; n + 1];
        for &j in &neighbourhoods.indices {
            reverse_offsets[j as usize + 1] += 1;
        }
        for j in 0..n {
            reverse_offsets[j + 1] += reverse_offsets[j];
        }
        let mut fill = reverse_offsets.clone();
        let mut reverse = vec![0u32; neighbourhoods.indices.len()];
        for i in 0..n {
            for &j in neighbourhoods.of(i) {
                reverse[fill[j as usize]] = i as u32;
                fill[j as usize] += 1;
            }
        }
        drop(fill);
        // Row `i`: its own neighbours and its reverse list, merged, without duplicates or `i`.
        const BLOCK: usize = 4096;
        let blocks: Vec<(Vec<usize>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                let mut lengths = Vec::with_capacity(BLOCK);
                let mut targets = Vec::new();
                let mut row = Vec::new();
                for i in b * BLOCK..((b + 1) * BLOCK).min(n) {
                    row.clear();
                    row.extend_from_slice(neighbourhoods.of(i));
                    row.extend_from_slice(&reverse[reverse_offsets[i]..reverse_offsets[i + 1]]);
                    row.sort_unstable();
                    row.dedup();
                    let start = targets.len();
                    targets.extend(row.iter().copied().filter(|&j| j as usize != i));
                    lengths.push(targets.len() - start);
                }
                (lengths, targets)
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        let mut targets = Vec::with_capacity(blocks.iter().map(|b| b.1.len()).sum());
        for (lengths, block) in blocks {
            let mut at = targets.len();
            offsets.extend(lengths.iter().map(|&l| {
                at += l;
                at
            }));
            targets.extend_from_slice(&block);
        }
        Self { offsets, targets }
    }

    /// The graph of directed pairs `(row << 32) | target` (every edge in both directions, rows
    /// `< vertices`): one parallel sort and a sequential pass, all memory accesses in order. (A
    /// per-row scatter instead costs a cache miss per entry when the rows' targets are far apart,
    /// as in a cloud in random order.)
    fn from_pairs(vertices: usize, mut pairs: Vec<u64>) -> Self {
        pairs.par_sort_unstable();
        pairs.dedup();
        let mut offsets = Vec::with_capacity(vertices + 1);
        offsets.push(0usize);
        let mut p = 0;
        for v in 0..vertices as u64 {
            while p < pairs.len() && pairs[p] >> 32 == v {
                p += 1;
            }
            offsets.push(p);
        }
        let targets = pairs.par_iter().map(|&x| x as u32).collect();
        Self { offsets, targets }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether the graph has no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.targets.len() / 2
    }

    /// Neighbours of vertex `i`, ascending.
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.targets[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Breadth-first search from `root` over the vertices not yet `visited`, calling
    /// `visit(parent, child)` once per tree edge in BFS order (a vertex's children in adjacency
    /// order). Marks `root` and every reached vertex in `visited`; does nothing if `root` is
    /// already visited. `queue` is scratch space (cleared first), so repeated searches over all
    /// components reuse one allocation.
    ///
    /// # Panics
    /// If `visited.len() != self.len()` or `root` is not a vertex.
    pub fn bfs_tree(&self, root: u32, visited: &mut [bool], queue: &mut Vec<u32>, mut visit: impl FnMut(u32, u32)) {
        assert_eq!(visited.len(), self.len(), "bfs_tree: one visited flag per vertex");
        if visited[root as usize] {
            return;
        }
        visited[root as usize] = true;
        queue.clear();
        queue.push(root);
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head];
            head += 1;
            for &w in self.neighbours(v as usize) {
                if !visited[w as usize] {
                    visited[w as usize] = true;
                    visit(v, w);
                    queue.push(w);
                }
            }
        }
    }

    /// Degree of vertex `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.offsets[i + 1] - self.offsets[i]
    }

    /// Every undirected edge once, as `[i, j]` with `i < j`, in ascending order.
    pub fn edges(&self) -> impl Iterator<Item = [u32; 2]> + '_ {
        (0..self.len()).flat_map(move |i| {
            self.neighbours(i).iter().filter(move |&&j| (j as usize) > i).map(move |&j| [i as u32, j])
        })
    }

    /// Checks the CSR invariants: offsets start at 0, are non-decreasing and end at
    /// `targets.len()`; rows are strictly ascending, in range, without self-loops; every edge is
    /// stored in both directions.
    ///
    /// # Errors
    /// [`GraphError::Invalid`] describing the first violation.
    pub fn validate(&self) -> Result<(), GraphError> {
        let bad = |what: String| Err(GraphError::Invalid { what });
        if self.offsets.first() != Some(&0) {
            return bad("offsets must start with 0".into());
        }
        if self.offsets.last() != Some(&self.targets.len()) {
            return bad("last offset must equal the number of targets".into());
        }
        let n = self.len();
        for i in 0..n {
            if self.offsets[i + 1] < self.offsets[i] {
                return bad(format!("offsets decrease at vertex {i}"));
            }
            let row = self.neighbours(i);
            for (r, &j) in row.iter().enumerate() {
                if j as usize >= n {
                    return bad(format!("vertex {i} has neighbour {j} out of range"));
                }
                if j as usize == i {
                    return bad(format!("vertex {i} has a self-loop"));
                }
                if r > 0 && row[r - 1] >= j {
                    return bad(format!("row of vertex {i} is not strictly ascending"));
                }
                if self.neighbours(j as usize).binary_search(&(i as u32)).is_err() {
                    return bad(format!("edge {i}-{j} is stored in one direction only"));
                }
            }
        }
        Ok(())
    }
}

/// Connected components of a graph.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Components {
    /// Component label of every vertex, in `0..count`; components are numbered in the order of
    /// their smallest vertex.
    pub labels: Vec<u32>,
    /// Number of components (isolated vertices count as components).
    pub count: usize,
}

impl Components {
    /// Vertex count of each component.
    pub fn sizes(&self) -> Vec<usize> {
        let mut sizes = vec![0usize; self.count];
        for &l in &self.labels {
            sizes[l as usize] += 1;
        }
        sizes
    }
}

/// Connected components by breadth-first search (iterative, `O(V + E)`).
pub fn connected_components(graph: &CsrGraph) -> Components {
    let n = graph.len();
    let mut labels = vec![u32::MAX; n];
    let mut visited = vec![false; n];
    let mut queue = Vec::new();
    let mut count = 0u32;
    for s in 0..n {
        if visited[s] {
            continue;
        }
        labels[s] = count;
        graph.bfs_tree(s as u32, &mut visited, &mut queue, |_, w| labels[w as usize] = count);
        count += 1;
    }
    Components { labels, count: count as usize }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_edges_merges_duplicates_and_drops_loops() {
        let g = CsrGraph::from_edges(5, &[[0, 1], [1, 0], [2, 2], [3, 1], [1, 3], [4, 0]]).unwrap();
        g.validate().unwrap();
        assert_eq!(g.neighbours(0), &[1, 4]);
        assert_eq!(g.neighbours(1), &[0, 3]);
        assert_eq!(g.neighbours(2), &[] as &[u32]);
        assert_eq!(g.edge_count(), 3);
        assert_eq!(g.edges().collect::<Vec<_>>(), vec![[0, 1], [0, 4], [1, 3]]);
        assert!(matches!(
            CsrGraph::from_edges(3, &[[0, 1], [1, 7]]),
            Err(GraphError::VertexOutOfRange { edge: 1, vertex: 7, vertices: 3 })
        ));
    }

    #[test]
    fn from_neighbourhoods_is_symmetric_union() {
        // 0 -> {1}, 1 -> {2}, 2 -> {1}, 3 -> {2}
        let nb = Neighbourhoods { offsets: vec![0, 1, 2, 3, 4], indices: vec![1, 2, 1, 2], distances: vec![1.0; 4] };
        let g = CsrGraph::from_neighbourhoods(&nb);
        g.validate().unwrap();
        assert_eq!(g.neighbours(1), &[0, 2]);
        assert_eq!(g.neighbours(2), &[1, 3]);
        assert_eq!(g.edge_count(), 3);
        let c = connected_components(&g);
        assert_eq!(c.count, 1);
        assert_eq!(CsrGraph::from_local_neighbourhoods(&nb), g);
    }

    /// Both constructions give the same graph on a larger random neighbourhood with self
    /// entries and repeated neighbours (several blocks).
    #[test]
    fn local_construction_matches_the_sorting_one() {
        let n = 10_000usize;
        let mut state = 12345u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as usize
        };
        let mut offsets = vec![0];
        let mut indices = Vec::new();
        for i in 0..n {
            for _ in 0..next() % 7 {
                let j = if next() % 10 == 0 { i } else { (i + next() % 50) % n };
                indices.push(j as u32);
            }
            offsets.push(indices.len());
        }
        let distances = vec![1.0; indices.len()];
        let nb = Neighbourhoods { offsets, indices, distances };
        let g = CsrGraph::from_neighbourhoods(&nb);
        g.validate().unwrap();
        assert_eq!(CsrGraph::from_local_neighbourhoods(&nb), g);
    }

    #[test]
    fn components_are_numbered_by_smallest_vertex() {
        let g = CsrGraph::from_edges(6, &[[5, 3], [1, 4], [4, 2]]).unwrap();
        let c = connected_components(&g);
        assert_eq!(c.labels, vec![0, 1, 1, 2, 1, 2]);
        assert_eq!(c.count, 3);
        assert_eq!(c.sizes(), vec![1, 3, 2]);
    }

    #[test]
    fn bfs_tree_visits_each_reached_vertex_once_in_bfs_order() {
        // Path 0-1-2 with a chord 0-2, plus the separate edge 3-4.
        let g = CsrGraph::from_edges(5, &[[0, 1], [1, 2], [0, 2], [3, 4]]).unwrap();
        let (mut visited, mut queue, mut edges) = (vec![false; 5], Vec::new(), Vec::new());
        g.bfs_tree(1, &mut visited, &mut queue, |p, c| edges.push((p, c)));
        assert_eq!(edges, vec![(1, 0), (1, 2)]);
        assert_eq!(visited, vec![true, true, true, false, false]);
        g.bfs_tree(2, &mut visited, &mut queue, |p, c| edges.push((p, c)));
        assert_eq!(edges.len(), 2, "an already visited root adds nothing");
        g.bfs_tree(4, &mut visited, &mut queue, |p, c| edges.push((p, c)));
        assert_eq!(edges[2..], [(4, 3)]);
    }

    #[test]
    fn validate_catches_one_way_edge() {
        let g = CsrGraph { offsets: vec![0, 1, 1], targets: vec![1] };
        assert!(g.validate().is_err());
    }
}
