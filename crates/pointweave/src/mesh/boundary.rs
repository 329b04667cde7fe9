//! Boundary loops of a triangle mesh: their number and the ordered vertex cycles.

use super::{EdgeUse, MeshTopology};
use crate::graph::UnionFind;
use crate::types::Polyline;

const NONE: u32 = u32::MAX;

impl MeshTopology {
    /// Number of boundary loops: the cyclomatic number `B_E − B_V + B_C` of the graph formed by the
    /// boundary edges (edges with one use), exactly as the reference counts them. O(E).
    ///
    /// On a vertex-manifold mesh every boundary vertex has exactly two boundary edges, the
    /// boundary graph is a disjoint union of simple cycles, and this is their number, equal to
    /// `boundary_loops().len()`. At non-manifold (pinch) vertices the cyclomatic number also
    /// counts cycles made of pieces of different fans' boundaries: three triangles touching
    /// pairwise at corners count 4 (their three boundaries and the hole they enclose), where
    /// [`MeshTopology::boundary_loops`] returns 3. In general `boundary_loops().len()` is at most
    /// this count (edge-disjoint cycles are independent in the cycle space).
    pub fn boundary_loop_count(&self) -> usize {
        let mut uf = UnionFind::new(self.num_vertices());
        let mut on_boundary = vec![false; self.num_vertices()];
        let (mut edges, mut vertices, mut components) = (0usize, 0usize, 0usize);
        for e in 0..self.num_edges() {
            if self.is_boundary_edge(e) {
                edges += 1;
                let [a, b] = self.edge(e);
                for v in [a, b] {
                    if !on_boundary[v as usize] {
                        on_boundary[v as usize] = true;
                        vertices += 1;
                        components += 1;
                    }
                }
                if uf.union(a, b) {
                    components -= 1;
                }
            }
        }
        edges + components - vertices
    }

    /// The boundary loops as ordered vertex cycles, walking every boundary edge once in the
    /// direction its triangle uses it (so the loops of a consistently oriented, counter-clockwise
    /// mesh run counter-clockwise seen from outside, with the surface on their left).
    ///
    /// Each returned [`Polyline`] is a *simple* cycle (no repeated vertex), `closed = true`, not
    /// repeating its first vertex; consecutive vertices (and the last and first) are joined by a
    /// boundary edge. Loops are returned in order of their first boundary edge (edge ids ascending)
    /// and each starts at the tail of that edge, so the output is deterministic.
    ///
    /// The walk, from vertex `v` reached through the boundary half-edge `u → v` of face `f`:
    /// 1. **same fan**: turn around `v` from `f` across interior edges (each used by exactly two
    ///    triangles in opposite directions) to the boundary half-edge leaving `v` in the same fan
    ///    — the unique continuation on a manifold, and the one that keeps the fans of a
    ///    non-manifold (bow-tie) boundary vertex apart;
    /// 2. otherwise the unused boundary half-edge leaving `v` with the smallest head index (then
    ///    edge id);
    /// 3. otherwise (inconsistent orientation) the unused boundary half-edge *entering* `v` with
    ///    the smallest tail index, walked backwards.
    ///
    /// Whenever the walk reaches a vertex already on the current path, the cycle closed there is
    /// split off as a loop, so a boundary that passes a vertex twice yields two loops (matching
    /// [`MeshTopology::boundary_loop_count`]). When the walk cannot continue before closing, which
    /// only happens at a vertex with an odd number of boundary edges (around a non-manifold edge),
    /// the remaining path is returned as an open polyline (`closed = false`). On a vertex-manifold
    /// mesh the loops are exactly the boundary components and their number is
    /// [`MeshTopology::boundary_loop_count`]; otherwise it can be smaller (see there).
    /// O(E + Σ fan sizes).
    pub fn boundary_loops(&self) -> Vec<Polyline> {
        let nv = self.num_vertices();
        // Boundary half-edges, by edge id; CSR by tail and by head, each sorted by the other end
        // then by edge id.
        let boundary: Vec<u32> = (0..self.num_edges() as u32).filter(|&e| self.is_boundary_edge(e as usize)).collect();
        if boundary.is_empty() {
            return Vec::new();
        }
        let use_of = |e: u32| self.edge_uses(e as usize)[0];
        let ends = |e: u32| self.half_edge(use_of(e));
        let csr = |key: &dyn Fn(u32) -> (u32, u32)| {
            let mut offsets = vec![0usize; nv + 1];
            for &e in &boundary {
                offsets[key(e).0 as usize + 1] += 1;
            }
            for i in 1..=nv {
                offsets[i] += offsets[i - 1];
            }
            let mut fill = offsets.clone();
            let mut items = vec![0u32; boundary.len()];
            for &e in &boundary {
                let v = key(e).0 as usize;
                items[fill[v]] = e;
                fill[v] += 1;
            }
            for v in 0..nv {
                items[offsets[v]..offsets[v + 1]].sort_by_key(|&e| (key(e).1, e));
            }
            (offsets, items)
        };
        let (out_offsets, out_edges) = csr(&|e| ends(e));
        let (in_offsets, in_edges) = csr(&|e| {
            let (t, h) = ends(e);
            (h, t)
        });

        let mut used = vec![false; self.num_edges()];
        let mut position = vec![NONE; nv]; // index of a vertex in the current path
        let mut loops = Vec::new();
        let mut out_cursor = out_offsets[..nv].to_vec();
        let mut in_cursor = in_offsets[..nv].to_vec();

        for &start in &boundary {
            if used[start as usize] {
                continue;
            }
            let (tail, _) = ends(start);
            let mut path: Vec<u32> = vec![tail];
            position[tail as usize] = 0;
            // The current boundary edge and whether it is walked along its face's direction.
            let mut current = Some((start, true));
            while let Some((e, along)) = current {
                used[e as usize] = true;
                let (t, h) = ends(e);
                let v = if along { h } else { t };
                let p = position[v as usize];
                if p != NONE {
                    // Closed a cycle at v: split it off.
                    let cycle = path.split_off(p as usize);
                    for &w in &cycle {
                        position[w as usize] = NONE;
                    }
                    loops.push(Polyline { indices: cycle, closed: true });
                }
                position[v as usize] = path.len() as u32;
                path.push(v);
                current = self
                    .same_fan_successor(use_of(e), along, &used)
                    .map(|n| (n, true))
                    .or_else(|| {
                        first_unused(&out_edges, &mut out_cursor[v as usize], out_offsets[v as usize + 1], &used)
                            .map(|n| (n, true))
                    })
                    .or_else(|| {
                        first_unused(&in_edges, &mut in_cursor[v as usize], in_offsets[v as usize + 1], &used)
                            .map(|n| (n, false))
                    });
            }
            for &w in &path {
                position[w as usize] = NONE;
            }
            if path.len() > 1 {
                loops.push(Polyline { indices: path, closed: false });
            }
        }
        loops
    }

    /// The unused boundary edge leaving the head of the boundary half-edge `arrival` within the
    /// same fan, found by turning around that vertex across consistently oriented interior edges.
    fn same_fan_successor(&self, arrival: EdgeUse, along: bool, used: &[bool]) -> Option<u32> {
        if !along {
            return None;
        }
        let (_, v) = self.half_edge(arrival);
        let (mut face, mut corner) = (arrival.face as usize, (arrival.corner as usize + 1) % 3);
        // At most one step per face around v (plus one), so the turn always terminates.
        for _ in 0..=self.vertex_faces(v as usize).len() {
            let t = self.triangles()[face];
            if t[corner] != v {
                return None; // degenerate triangle: no well-defined turn
            }
            let e = self.face_edges(face)[corner];
            let uses = self.edge_uses(e as usize);
            match uses {
                [_] => return (!used[e as usize]).then_some(e),
                [a, b] => {
                    if a.forward == b.forward {
                        return None; // inconsistently oriented interior edge
                    }
                    let other = if (a.face as usize, a.corner as usize) == (face, corner) { *b } else { *a };
                    let (ot, oh) = self.half_edge(other);
                    if oh != v || ot == v {
                        return None;
                    }
                    // `other` runs w -> v; the half-edge leaving v in its face starts at the next corner.
                    face = other.face as usize;
                    corner = (other.corner as usize + 1) % 3;
                    if face == arrival.face as usize {
                        return None;
                    }
                }
                _ => return None, // non-manifold edge
            }
        }
        None
    }
}

/// The first unused edge of `items[*cursor..end]`, advancing the cursor past used ones.
fn first_unused(items: &[u32], cursor: &mut usize, end: usize, used: &[bool]) -> Option<u32> {
    while *cursor < end && used[items[*cursor] as usize] {
        *cursor += 1;
    }
    (*cursor < end).then(|| items[*cursor])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn topo(n: usize, t: &[[u32; 3]]) -> MeshTopology {
        MeshTopology::from_triangles(n, t).unwrap()
    }

    #[test]
    fn single_triangle_loop_follows_the_face() {
        let t = topo(3, &[[0, 2, 1]]);
        assert_eq!(t.boundary_loop_count(), 1);
        // The first boundary edge is [0, 1], used as 1 -> 0: the loop starts at 1.
        assert_eq!(t.boundary_loops(), vec![Polyline { indices: vec![1, 0, 2], closed: true }]);
    }

    #[test]
    fn quad_fan_loop() {
        // Four triangles around the centre 4: the boundary is the square 0-1-2-3.
        let t = topo(5, &[[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]);
        assert_eq!(t.boundary_loops(), vec![Polyline { indices: vec![0, 1, 2, 3], closed: true }]);
    }

    #[test]
    fn bowtie_gives_two_loops() {
        let t = topo(5, &[[0, 1, 2], [0, 3, 4]]);
        assert_eq!(t.boundary_loop_count(), 2);
        let loops = t.boundary_loops();
        assert_eq!(
            loops,
            vec![Polyline { indices: vec![0, 1, 2], closed: true }, Polyline { indices: vec![0, 3, 4], closed: true }]
        );
    }

    #[test]
    fn bowtie_through_the_middle_of_a_walk_is_split_by_fans() {
        // Same bow-tie but the pinch vertex has the largest index, so walks start elsewhere.
        let t = topo(5, &[[4, 0, 1], [4, 2, 3]]);
        let loops = t.boundary_loops();
        assert_eq!(loops.len(), 2);
        assert_eq!(loops[0].indices, vec![0, 1, 4]);
        assert_eq!(loops[1].indices, vec![2, 3, 4]);
    }

    #[test]
    fn inconsistent_orientation_is_walked_backwards() {
        // Two triangles sharing edge 1-2 in the same direction: boundary 0-1, 2-0, 1-3, 3-2.
        let t = topo(4, &[[0, 1, 2], [1, 2, 3]]);
        let loops = t.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert!(loops[0].closed);
        assert_eq!(loops[0].indices.len(), 4);
        assert_eq!(t.boundary_loop_count(), 1);
    }

    #[test]
    fn three_faces_on_an_edge_give_open_paths_and_cycles_covering_every_edge() {
        let t = topo(5, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]);
        let loops = t.boundary_loops();
        let edges: usize = loops.iter().map(|l| if l.closed { l.indices.len() } else { l.indices.len() - 1 }).sum();
        assert_eq!(edges, 6);
        assert_eq!(t.boundary_loop_count(), 2);
    }

    #[test]
    fn three_triangles_touching_at_corners_count_four_cycles_but_walk_three() {
        // Triangles 0-1-2, 2-3-4, 4-5-0 touch pairwise at 2, 4 and 0 and enclose the hole 0-2-4.
        let t = topo(6, &[[0, 1, 2], [2, 3, 4], [4, 5, 0]]);
        assert_eq!(t.boundary_loop_count(), 4);
        let loops = t.boundary_loops();
        assert_eq!(
            loops.iter().map(|l| l.indices.clone()).collect::<Vec<_>>(),
            vec![vec![0, 1, 2], vec![0, 4, 5], vec![2, 3, 4]]
        );
    }

    #[test]
    fn closed_mesh_has_no_loops() {
        let t = topo(4, &[[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]);
        assert!(t.boundary_loops().is_empty());
        assert_eq!(t.boundary_loop_count(), 0);
    }
}
