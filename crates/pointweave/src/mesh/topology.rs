//! The edge map and the vertex/face adjacencies of a triangle mesh.

use rayon::prelude::*;

use super::{validate_indices, MeshError};
use crate::types::TriMesh;

/// One use of an undirected edge by a triangle: the half-edge that starts at corner `corner` of
/// face `face`, i.e. runs from `triangles[face][corner]` to `triangles[face][(corner + 1) % 3]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EdgeUse {
    /// The triangle.
    pub face: u32,
    /// The corner (0, 1 or 2) at which the half-edge starts.
    pub corner: u8,
    /// Whether the half-edge runs from the smaller to the larger vertex index, i.e. from
    /// `edge[0]` to `edge[1]` of the sorted pair. Always `false` for a self-loop edge `[a, a]`
    /// (the reference's convention: the direction is `tail < head`).
    pub forward: bool,
}

/// Face → face adjacency through shared edges, in CSR form: the neighbours of face `f` are
/// `faces[offsets[f]..offsets[f + 1]]`, ascending, without repetition and without `f` itself.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FaceAdjacency {
    /// `F + 1` offsets into `faces`, starting at 0, non-decreasing.
    pub offsets: Vec<usize>,
    /// Neighbouring faces, face after face.
    pub faces: Vec<u32>,
}

impl FaceAdjacency {
    /// The faces sharing at least one edge with face `f`.
    pub fn of(&self, f: usize) -> &[u32] {
        &self.faces[self.offsets[f]..self.offsets[f + 1]]
    }
}

/// Topology of a triangle mesh: undirected edge map, vertex → faces and face → edges.
///
/// Built in O(V + F) plus the sorts of the half-edges that share their smaller vertex (a counting
/// sort by that vertex, then tiny per-vertex sorts); the result does not depend on the number of
/// threads. Positions are not used.
/// See the [module documentation](super) for the conventions (half-edges, edge numbering,
/// degenerate triangles).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshTopology {
    vertex_count: usize,
    triangles: Vec<[u32; 3]>,
    edges: Vec<[u32; 2]>,
    edge_offsets: Vec<usize>,
    edge_uses: Vec<EdgeUse>,
    face_edges: Vec<[u32; 3]>,
    vertex_face_offsets: Vec<usize>,
    vertex_faces: Vec<u32>,
}

impl MeshTopology {
    /// The topology of `mesh` (positions are ignored, so they need not be finite).
    ///
    /// # Errors
    /// [`MeshError::IndexOutOfRange`] naming the first bad face and corner, or
    /// [`MeshError::TooLarge`] for more than `u32::MAX` vertices or `u32::MAX / 3` faces.
    pub fn new(mesh: &TriMesh) -> Result<Self, MeshError> {
        Self::from_triangles(mesh.vertices.len(), &mesh.triangles)
    }

    /// The topology of `triangles` over `vertex_count` vertices.
    ///
    /// # Errors
    /// As [`MeshTopology::new`].
    pub fn from_triangles(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<Self, MeshError> {
        validate_indices(vertex_count, triangles)?;
        let nf = triangles.len();

        // Half-edge h = 3 f + k runs from corner k to corner k + 1 of face f. Order the half-edges
        // by (sorted vertex pair, h): a counting sort on the smaller vertex, then a small sort of
        // each bucket by (larger vertex, h). Linear apart from the tiny bucket sorts, sequential,
        // hence independent of the thread count.
        let ends = |h: usize| {
            let t = &triangles[h / 3];
            let (a, b) = (t[h % 3], t[(h + 1) % 3]);
            if a <= b {
                (a, b)
            } else {
                (b, a)
            }
        };
        let mut bucket_offsets = vec![0usize; vertex_count + 1];
        for h in 0..3 * nf {
            bucket_offsets[ends(h).0 as usize + 1] += 1;
        }
        for i in 1..bucket_offsets.len() {
            bucket_offsets[i] += bucket_offsets[i - 1];
        }
        // Entry: (larger vertex << 32) | (h << 1) | forward, so sorting a bucket sorts by
        // (larger vertex, h), and the sweep below need not look at the triangles again.
        let mut sorted = vec![0u64; 3 * nf];
        {
            let mut fill = bucket_offsets.clone();
            for h in 0..3 * nf {
                let t = &triangles[h / 3];
                let (a, b) = (t[h % 3], t[(h + 1) % 3]);
                let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
                sorted[fill[lo as usize]] = ((hi as u64) << 32) | ((h as u64) << 1) | u64::from(a < b);
                fill[lo as usize] += 1;
            }
        }
        let mut edges: Vec<[u32; 2]> = Vec::with_capacity(3 * nf / 2 + 1);
        let mut edge_offsets: Vec<usize> = Vec::with_capacity(3 * nf / 2 + 2);
        let mut edge_uses: Vec<EdgeUse> = Vec::with_capacity(3 * nf);
        let mut face_edges = vec![[0u32; 3]; nf];
        for lo in 0..vertex_count {
            let bucket = &mut sorted[bucket_offsets[lo]..bucket_offsets[lo + 1]];
            bucket.sort_unstable();
            let mut previous = u32::MAX as u64 + 1; // no vertex has this index
            for &entry in bucket.iter() {
                let (hi, h, forward) = (entry >> 32, ((entry & 0xFFFF_FFFF) >> 1) as usize, entry & 1 == 1);
                if hi != previous {
                    previous = hi;
                    edge_offsets.push(edge_uses.len());
                    edges.push([lo as u32, hi as u32]);
                }
                let (face, corner) = (h / 3, h % 3);
                edge_uses.push(EdgeUse { face: face as u32, corner: corner as u8, forward });
                face_edges[face][corner] = (edges.len() - 1) as u32;
            }
        }
        edge_offsets.push(edge_uses.len());
        drop(sorted);

        // Vertex -> faces (each face once per distinct vertex), faces ascending.
        let mut counts = vec![0usize; vertex_count + 1];
        for t in triangles {
            for (k, &v) in t.iter().enumerate() {
                if !t[..k].contains(&v) {
                    counts[v as usize + 1] += 1;
                }
            }
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let vertex_face_offsets = counts;
        let mut fill = vertex_face_offsets.clone();
        let mut vertex_faces = vec![0u32; *vertex_face_offsets.last().unwrap_or(&0)];
        for (f, t) in triangles.iter().enumerate() {
            for (k, &v) in t.iter().enumerate() {
                if !t[..k].contains(&v) {
                    vertex_faces[fill[v as usize]] = f as u32;
                    fill[v as usize] += 1;
                }
            }
        }

        Ok(Self {
            vertex_count,
            triangles: triangles.to_vec(),
            edges,
            edge_offsets,
            edge_uses,
            face_edges,
            vertex_face_offsets,
            vertex_faces,
        })
    }

    /// Number of vertices (referenced or not).
    pub fn num_vertices(&self) -> usize {
        self.vertex_count
    }

    /// Number of triangles.
    pub fn num_faces(&self) -> usize {
        self.triangles.len()
    }

    /// Number of distinct undirected edges (self-loop edges of degenerate triangles included).
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    /// The triangles the topology was built from.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// All edges as sorted vertex pairs `[min, max]`, in lexicographic order; edge ids index this.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// The sorted vertex pair of edge `e`.
    pub fn edge(&self, e: usize) -> [u32; 2] {
        self.edges[e]
    }

    /// The uses of edge `e` by triangles (the *incident faces* with the direction each uses),
    /// ascending by face then corner. An edge with one use is a boundary edge, with two an interior
    /// edge, with more a non-manifold edge.
    pub fn edge_uses(&self, e: usize) -> &[EdgeUse] {
        &self.edge_uses[self.edge_offsets[e]..self.edge_offsets[e + 1]]
    }

    /// Number of uses of edge `e` (see [`MeshTopology::edge_uses`]).
    pub fn edge_valence(&self, e: usize) -> usize {
        self.edge_offsets[e + 1] - self.edge_offsets[e]
    }

    /// Whether edge `e` is used by exactly one triangle.
    pub fn is_boundary_edge(&self, e: usize) -> bool {
        self.edge_valence(e) == 1
    }

    /// The id of the edge joining `a` and `b` (in either order), if any. O(log E).
    pub fn find_edge(&self, a: u32, b: u32) -> Option<usize> {
        let key = if a <= b { [a, b] } else { [b, a] };
        self.edges.binary_search(&key).ok()
    }

    /// The edges of face `f`: entry `k` is the edge of the half-edge from corner `k` to corner
    /// `k + 1`.
    pub fn face_edges(&self, f: usize) -> [u32; 3] {
        self.face_edges[f]
    }

    /// The half-edge of a use as `(tail, head)` vertex indices.
    pub fn half_edge(&self, edge_use: EdgeUse) -> (u32, u32) {
        let t = &self.triangles[edge_use.face as usize];
        let k = edge_use.corner as usize;
        (t[k], t[(k + 1) % 3])
    }

    /// The faces incident to vertex `v`, ascending, each once (also for degenerate triangles).
    pub fn vertex_faces(&self, v: usize) -> &[u32] {
        &self.vertex_faces[self.vertex_face_offsets[v]..self.vertex_face_offsets[v + 1]]
    }

    /// Number of vertices used by at least one triangle.
    pub fn referenced_vertices(&self) -> usize {
        self.vertex_face_offsets.windows(2).filter(|w| w[1] > w[0]).count()
    }

    /// Face → face adjacency through shared edges (all uses of an edge are mutually adjacent, so
    /// the faces around a non-manifold edge are all neighbours of each other). O(F) for meshes of
    /// bounded edge valence.
    pub fn face_adjacency(&self) -> FaceAdjacency {
        let per_face: Vec<Vec<u32>> = (0..self.num_faces())
            .into_par_iter()
            .map(|f| {
                let mut n: Vec<u32> = Vec::with_capacity(3);
                for &e in &self.face_edges[f] {
                    n.extend(self.edge_uses(e as usize).iter().map(|u| u.face).filter(|&g| g as usize != f));
                }
                n.sort_unstable();
                n.dedup();
                n
            })
            .collect();
        let mut offsets = Vec::with_capacity(per_face.len() + 1);
        offsets.push(0);
        let mut faces = Vec::with_capacity(per_face.iter().map(Vec::len).sum());
        for n in per_face {
            faces.extend_from_slice(&n);
            offsets.push(faces.len());
        }
        FaceAdjacency { offsets, faces }
    }

    /// Edges used by more than two triangles, ascending.
    pub fn non_manifold_edges(&self) -> Vec<u32> {
        (0..self.num_edges()).filter(|&e| self.edge_valence(e) > 2).map(|e| e as u32).collect()
    }

    /// Vertices whose incident faces do not form a single *fan*, ascending.
    ///
    /// The corners of the faces at a vertex are grouped into fans: two corners at `v` belong to
    /// the same fan when their faces share an edge incident to `v` (any number of faces on that
    /// edge, in any orientation; this transitively joins whole umbrellas). A vertex is non-manifold
    /// when its corners form more than one fan (a bow-tie or pinch vertex). This is exactly the
    /// reference's corner-graph definition (metrics.py). Unreferenced vertices have no fan and are
    /// not counted.
    pub fn non_manifold_vertices(&self) -> Vec<u32> {
        // Vertex by vertex (independent, so in parallel): the corners at v, and for each the
        // edge-end it occupies on its two edges; corners occupying the same end of the same edge
        // are in one fan. Equivalent to the global corner union-find of the reference
        // (`corner_fans`, kept as the test oracle) but with independent memory accesses.
        // Each face's vertices and edges side by side: one cache line per incident face.
        let records: Vec<[u32; 6]> = self
            .triangles
            .par_iter()
            .zip(self.face_edges.par_iter())
            .map(|(t, e)| [t[0], t[1], t[2], e[0], e[1], e[2]])
            .collect();
        let flags: Vec<bool> = (0..self.vertex_count)
            .into_par_iter()
            .with_min_len(4096)
            .map_init(
                || (Vec::new(), Vec::new()),
                |(ends, parent), v| self.fans_at(&records, v as u32, ends, parent) > 1,
            )
            .collect();
        (0..self.vertex_count).filter(|&v| flags[v]).map(|v| v as u32).collect()
    }

    /// Number of fans at vertex `v` (0 for an unreferenced vertex); `records` holds each face's
    /// vertices then edges, `ends` and `parent` are scratch buffers.
    fn fans_at(&self, records: &[[u32; 6]], v: u32, ends: &mut Vec<(u32, bool, u32)>, parent: &mut Vec<u32>) -> usize {
        // (edge, whether v is the smaller-index end of that use, corner slot)
        ends.clear();
        let mut corners = 0u32;
        for &f in self.vertex_faces(v as usize) {
            let r = &records[f as usize];
            let (t, fe) = ([r[0], r[1], r[2]], [r[3], r[4], r[5]]);
            for k in 0..3 {
                if t[k] != v {
                    continue;
                }
                // Half-edge k leaves v (v is its tail: the low end iff v <= head); half-edge
                // k - 1 enters v (v is its head: the low end iff tail > v; a self-loop's low end
                // is its tail, as in the reference).
                ends.push((fe[k], v <= t[(k + 1) % 3], corners));
                ends.push((fe[(k + 2) % 3], t[(k + 2) % 3] > v, corners));
                corners += 1;
            }
        }
        if corners <= 1 {
            return corners as usize;
        }
        ends.sort_unstable();
        parent.clear();
        parent.extend(0..corners);
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                parent[x as usize] = parent[parent[x as usize] as usize];
                x = parent[x as usize];
            }
            x
        }
        let mut fans = corners as usize;
        for w in ends.windows(2) {
            if (w[0].0, w[0].1) == (w[1].0, w[1].1) {
                let (a, b) = (find(parent, w[0].2), find(parent, w[1].2));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                    fans -= 1;
                }
            }
        }
        fans
    }

    /// The fan label (a union-find root) of every corner `3 f + k`, by the reference's global
    /// corner union-find (test oracle for `non_manifold_vertices`).
    #[cfg(test)]
    fn corner_fans(&self) -> Vec<u32> {
        let mut uf = crate::graph::UnionFind::new(3 * self.num_faces());
        // Corner of a use at the smaller (resp. larger) end of its edge; for a self-loop the
        // "smaller" end is the tail, as in the reference.
        let ends = |u: &EdgeUse| {
            let c = 3 * u.face + u.corner as u32;
            let next = 3 * u.face + (u.corner as u32 + 1) % 3;
            let (tail, head) = self.half_edge(*u);
            if tail <= head {
                (c, next)
            } else {
                (next, c)
            }
        };
        for e in 0..self.num_edges() {
            let uses = self.edge_uses(e);
            let (lo0, hi0) = ends(&uses[0]);
            for u in &uses[1..] {
                let (lo, hi) = ends(u);
                uf.union(lo, lo0);
                uf.union(hi, hi0);
            }
        }
        (0..3 * self.num_faces() as u32).map(|c| uf.find(c)).collect()
    }

    /// Connected components of faces, where two faces are connected when they share an edge
    /// (sharing only a vertex does not connect them, as in the reference). Returns the number of
    /// components and the component of every face; components are numbered 0, 1, … in order of
    /// their smallest face.
    pub fn face_components(&self) -> (usize, Vec<u32>) {
        let mut uf = crate::graph::UnionFind::new(self.num_faces());
        for e in 0..self.num_edges() {
            let uses = self.edge_uses(e);
            for u in &uses[1..] {
                uf.union(uses[0].face, u.face);
            }
        }
        // `labels` numbers sets in order of their smallest element, i.e. of their smallest face.
        (uf.set_count(), uf.labels())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles sharing the edge 1–2, consistently oriented.
    fn quad() -> MeshTopology {
        MeshTopology::from_triangles(4, &[[0, 1, 2], [2, 1, 3]]).unwrap()
    }

    #[test]
    fn edge_map_of_a_quad() {
        let t = quad();
        assert_eq!(t.edges(), &[[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]);
        let e = t.find_edge(2, 1).unwrap();
        assert_eq!(e, 2);
        assert_eq!(
            t.edge_uses(e),
            &[EdgeUse { face: 0, corner: 1, forward: true }, EdgeUse { face: 1, corner: 0, forward: false }]
        );
        assert_eq!(t.half_edge(t.edge_uses(e)[1]), (2, 1));
        assert!(t.is_boundary_edge(0) && !t.is_boundary_edge(2));
        assert_eq!(t.face_edges(1), [2, 3, 4]);
        assert_eq!(t.find_edge(0, 3), None);
        for f in 0..t.num_faces() {
            for (k, &e) in t.face_edges(f).iter().enumerate() {
                let tri = t.triangles()[f];
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                assert_eq!(t.edge(e as usize), [a.min(b), a.max(b)]);
            }
        }
    }

    #[test]
    fn vertex_faces_and_face_adjacency() {
        let t = quad();
        assert_eq!(t.vertex_faces(0), &[0]);
        assert_eq!(t.vertex_faces(1), &[0, 1]);
        assert_eq!(t.vertex_faces(3), &[1]);
        let adj = t.face_adjacency();
        assert_eq!(adj.of(0), &[1]);
        assert_eq!(adj.of(1), &[0]);
        assert_eq!(t.referenced_vertices(), 4);
        assert_eq!(t.face_components(), (1, vec![0, 0]));
    }

    #[test]
    fn degenerate_triangle_has_a_self_loop_and_lists_the_face_once() {
        let t = MeshTopology::from_triangles(2, &[[0, 0, 1]]).unwrap();
        assert_eq!(t.edges(), &[[0, 0], [0, 1]]);
        assert_eq!(t.edge_valence(1), 2);
        assert!(t.edge_uses(0).iter().all(|u| !u.forward));
        assert_eq!(t.vertex_faces(0), &[0]);
        assert_eq!(t.face_adjacency().of(0), &[] as &[u32]);
    }

    #[test]
    fn bowtie_vertex_is_non_manifold_and_faces_are_two_components() {
        // Two triangles touching only at vertex 0.
        let t = MeshTopology::from_triangles(5, &[[0, 1, 2], [0, 3, 4]]).unwrap();
        assert_eq!(t.non_manifold_vertices(), vec![0]);
        assert_eq!(t.face_components().0, 2);
        assert!(t.non_manifold_edges().is_empty());
    }

    #[test]
    fn fan_is_joined_across_a_non_manifold_edge() {
        // Three triangles on the edge 0–1: the edge is non-manifold, its end vertices are not.
        let t = MeshTopology::from_triangles(5, &[[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
        assert_eq!(t.non_manifold_edges(), vec![t.find_edge(0, 1).unwrap() as u32]);
        assert!(t.non_manifold_vertices().is_empty());
    }

    /// The reference's definition: distinct corner-fan labels per vertex.
    fn oracle_non_manifold_vertices(t: &MeshTopology) -> Vec<u32> {
        let fans = t.corner_fans();
        let mut labels: Vec<Vec<u32>> = vec![Vec::new(); t.num_vertices()];
        for (c, &fan) in fans.iter().enumerate() {
            labels[t.triangles()[c / 3][c % 3] as usize].push(fan);
        }
        (0..t.num_vertices() as u32)
            .filter(|&v| {
                let l = &mut labels[v as usize];
                l.sort_unstable();
                l.dedup();
                l.len() > 1
            })
            .collect()
    }

    #[test]
    fn local_fans_match_the_global_corner_union_find() {
        // Random triangle soups over few vertices: degenerate faces, self-loops, non-manifold
        // edges and pinch vertices all occur.
        const SEED: u64 = 0xFA45;
        let mut rng = pointweave_testkit::Rng::new(SEED);
        let mut next = |n: u32| rng.below(n as usize) as u32;
        let mut non_manifold_seen = 0;
        for trial in 0..300 {
            let nv = 3 + next(10);
            let nf = 1 + next(14) as usize;
            let tris: Vec<[u32; 3]> = (0..nf).map(|_| [next(nv), next(nv), next(nv)]).collect();
            let t = MeshTopology::from_triangles(nv as usize, &tris).unwrap();
            let expected = oracle_non_manifold_vertices(&t);
            non_manifold_seen += usize::from(!expected.is_empty());
            assert_eq!(t.non_manifold_vertices(), expected, "trial {trial}: {tris:?}");
        }
        assert!(non_manifold_seen > 30, "{non_manifold_seen}");
    }

    #[test]
    fn out_of_range_index_is_an_error() {
        assert_eq!(
            MeshTopology::from_triangles(3, &[[0, 1, 2], [2, 3, 0]]),
            Err(MeshError::IndexOutOfRange { face: 1, corner: 1, index: 3, vertices: 3 })
        );
    }

    #[test]
    fn empty_mesh() {
        let t = MeshTopology::from_triangles(2, &[]).unwrap();
        assert_eq!((t.num_edges(), t.referenced_vertices(), t.face_components().0), (0, 0, 0));
        assert!(t.non_manifold_vertices().is_empty());
    }
}
