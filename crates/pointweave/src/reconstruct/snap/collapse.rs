//! Snapping as edge collapses (ALGORITHMS.md §8.4–§8.5, our route to the clean-up's invariants).
//!
//! The thesis replaces every grid vertex by its nearest input point and then repairs what that
//! breaks (degenerate, duplicate and opposite triangles, non-manifold edges and vertices). We
//! reach the same mesh class without the breakage: the grid mesh is a closed 2-manifold, and
//! merging two adjacent grid vertices with the same nearest point is an *edge collapse*, done only
//! when the link condition holds (the common neighbours of the two ends are exactly the two
//! vertices opposite the edge, no triangle would be duplicated, no vertex would be left with
//! fewer than three neighbours). Such collapses keep the mesh a closed 2-manifold of the same
//! genus, so the clean-up has nothing left to do. A surviving triangle has three distinct nearest
//! points, which is the thesis's "3 distinct → keep" rule (Fig. 8.7).
//!
//! Vertices that still share a nearest point afterwards (their grid vertices were not connected,
//! or the link condition blocked the merge) are resolved one by one: collapsed into the
//! neighbour whose point is nearest, or, when no collapse is allowed, moved to the nearest input
//! point that no vertex uses yet. Collapses run in ascending vertex order, so the result is
//! deterministic.

/// The triangles of one vertex.
pub(crate) type FaceList = smallvec::SmallVec<[u32; 8]>;

/// A closed triangle mesh under edge collapses.
pub(crate) struct CollapseMesh {
    /// Triangles (dead ones keep their last indices).
    pub triangles: Vec<[u32; 3]>,
    /// Whether each triangle is alive.
    pub alive: Vec<bool>,
    /// The live triangles of every vertex (inline up to 8: a grid vertex is in 4–8 triangles, so
    /// building the mesh allocates nothing per vertex).
    pub faces_of: Vec<FaceList>,
    /// The vertex each vertex was merged into (itself while alive).
    pub merged_into: Vec<u32>,
}

impl CollapseMesh {
    /// A mesh of `vertex_count` vertices and `triangles`.
    pub(crate) fn new(vertex_count: usize, triangles: Vec<[u32; 3]>) -> Self {
        let mut faces_of = vec![FaceList::new(); vertex_count];
        for (f, t) in triangles.iter().enumerate() {
            for &v in t {
                faces_of[v as usize].push(f as u32);
            }
        }
        let alive = vec![true; triangles.len()];
        CollapseMesh { triangles, alive, faces_of, merged_into: (0..vertex_count as u32).collect() }
    }

    /// Whether vertex `v` is still a vertex of the mesh.
    pub(crate) fn is_alive(&self, v: u32) -> bool {
        self.merged_into[v as usize] == v && !self.faces_of[v as usize].is_empty()
    }

    /// The distinct neighbours of `v`, ascending.
    pub(crate) fn neighbours(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        for &f in &self.faces_of[v as usize] {
            out.extend(self.triangles[f as usize].iter().copied().filter(|&w| w != v));
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The vertex `v` ended up in.
    pub(crate) fn resolve(&self, mut v: u32) -> u32 {
        while self.merged_into[v as usize] != v {
            v = self.merged_into[v as usize];
        }
        v
    }

    /// Collapses edge `(u, v)` into `v` if the link condition allows it; returns whether it did.
    pub(crate) fn try_collapse(&mut self, u: u32, v: u32, scratch: &mut Scratch) -> bool {
        if u == v {
            return false;
        }
        // The faces on the edge: exactly two on a manifold edge.
        let mut shared = [0u32; 2];
        let mut count = 0;
        for &f in &self.faces_of[u as usize] {
            if self.triangles[f as usize].contains(&v) {
                if count == 2 {
                    return false;
                }
                shared[count] = f;
                count += 1;
            }
        }
        if count != 2 {
            return false;
        }
        let opposite =
            |f: u32| -> u32 { self.triangles[f as usize].iter().copied().find(|&w| w != u && w != v).unwrap_or(u) };
        let (a, b) = (opposite(shared[0]), opposite(shared[1]));
        if a == b {
            return false;
        }
        // Link condition: the common neighbours of u and v are exactly a and b. Neighbours are
        // marked with a generation stamp instead of being sorted (this runs millions of times).
        let generation = scratch.next_generation(self.faces_of.len());
        let mut nv_count = 0usize;
        for &f in &self.faces_of[v as usize] {
            for w in self.triangles[f as usize] {
                if w != v && scratch.of_v[w as usize] != generation {
                    scratch.of_v[w as usize] = generation;
                    nv_count += 1;
                }
            }
        }
        let (mut nu_count, mut common) = (0usize, 0usize);
        for &f in &self.faces_of[u as usize] {
            for w in self.triangles[f as usize] {
                if w != u && scratch.of_u[w as usize] != generation {
                    scratch.of_u[w as usize] = generation;
                    nu_count += 1;
                    if scratch.of_v[w as usize] == generation {
                        if w != a && w != b {
                            return false;
                        }
                        common += 1;
                    }
                }
            }
        }
        if common != 2 {
            return false;
        }
        // Nobody may drop below three neighbours (that would be a pillow or a needle).
        if self.faces_of[a as usize].len() < 4 || self.faces_of[b as usize].len() < 4 || nu_count + nv_count < 7 {
            return false;
        }
        for &f in &shared {
            self.alive[f as usize] = false;
            for w in self.triangles[f as usize] {
                self.faces_of[w as usize].retain(|g| *g != f);
            }
        }
        let moved = std::mem::take(&mut self.faces_of[u as usize]);
        for &f in &moved {
            for w in self.triangles[f as usize].iter_mut() {
                if *w == u {
                    *w = v;
                }
            }
        }
        self.faces_of[v as usize].extend(moved);
        self.merged_into[u as usize] = v;
        true
    }

    /// Collapses `(u, v)` into `v` if the link condition allows it and every triangle that
    /// changes (those of `u` not on the edge, with `u` renamed `v`) passes `accept`.
    pub(crate) fn try_collapse_if(
        &mut self,
        u: u32,
        v: u32,
        scratch: &mut Scratch,
        accept: impl Fn([u32; 3]) -> bool,
    ) -> bool {
        let ok = self.faces_of[u as usize].iter().all(|&f| {
            let t = self.triangles[f as usize];
            t.contains(&v) || accept(t.map(|w| if w == u { v } else { w }))
        });
        ok && self.try_collapse(u, v, scratch)
    }

    /// Collapses `(u, v)` into `v` if the link condition allows it and fewer of the triangles that
    /// change are `bad` afterwards than before (the two on the edge count as before, not after).
    pub(crate) fn try_collapse_reducing(
        &mut self,
        u: u32,
        v: u32,
        scratch: &mut Scratch,
        bad: impl Fn([u32; 3]) -> bool,
    ) -> bool {
        let faces = &self.faces_of[u as usize];
        let before = faces.iter().filter(|&&f| bad(self.triangles[f as usize])).count();
        let after = faces
            .iter()
            .map(|&f| self.triangles[f as usize])
            .filter(|t| !t.contains(&v) && bad(t.map(|w| if w == u { v } else { w })))
            .count();
        after < before && self.try_collapse(u, v, scratch)
    }

    /// The live triangles.
    pub(crate) fn live_triangles(&self) -> impl Iterator<Item = (usize, [u32; 3])> + '_ {
        self.triangles.iter().enumerate().filter(|(f, _)| self.alive[*f]).map(|(f, &t)| (f, t))
    }
}

/// Reused buffers of [`CollapseMesh::try_collapse`]: generation stamps of the neighbours of the
/// two ends of an edge.
#[derive(Default)]
pub(crate) struct Scratch {
    of_u: Vec<u32>,
    of_v: Vec<u32>,
    generation: u32,
}

impl Scratch {
    /// A fresh stamp for a mesh of `vertices` vertices (the stamps are reset when it wraps).
    fn next_generation(&mut self, vertices: usize) -> u32 {
        if self.of_u.len() < vertices {
            self.of_u.resize(vertices, 0);
            self.of_v.resize(vertices, 0);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.of_u.fill(0);
            self.of_v.fill(0);
            self.generation = 1;
        }
        self.generation
    }
}

/// What the snapping collapses did.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct CollapseCounts {
    /// Grid edges collapsed because both ends snap to the same point.
    pub same_point: usize,
    /// Vertices that shared a point with another vertex, collapsed into a neighbour.
    pub duplicates_collapsed: usize,
    /// Vertices moved to an unused point instead.
    pub duplicates_moved: usize,
    /// Vertices that still share a point (0 unless something is badly wrong).
    pub unresolved: usize,
}

/// Collapses `mesh` so that every live vertex has its own point (module docs). `point_of[v]` is
/// the input point of grid vertex `v` and is updated for moved vertices; `distance(p, q)`
/// measures input points and `alternatives(v, k)` lists the `k` nearest candidate points for
/// moving `v`, nearest first; `k` grows (16, 64, 256, ...) until a free point turns up or every
/// point has been offered.
pub(crate) fn collapse_to_points(
    mesh: &mut CollapseMesh,
    point_of: &mut [u32],
    point_count: usize,
    distance: impl Fn(u32, u32) -> f64,
    alternatives: impl Fn(u32, usize) -> Vec<u32>,
) -> CollapseCounts {
    let mut counts = CollapseCounts::default();
    let mut scratch = Scratch::default();
    let mut nb = Vec::new();
    let n = point_of.len() as u32;
    // Same-point collapses: each vertex absorbs its same-point neighbours until none is left
    // that the link condition admits (a merge brings new neighbours, so it looks again); then
    // one more sweep for merges that earlier collapses made admissible.
    let mut same = Vec::new();
    for sweep in 0..2 {
        let mut changed = 0;
        for u in 0..n {
            if !mesh.is_alive(u) {
                continue;
            }
            loop {
                // The neighbours of u with u's point, ascending (what filtering the sorted
                // neighbour list gives, without sorting all of them).
                same.clear();
                for &f in &mesh.faces_of[u as usize] {
                    same.extend(
                        mesh.triangles[f as usize]
                            .iter()
                            .copied()
                            .filter(|&w| w != u && point_of[w as usize] == point_of[u as usize]),
                    );
                }
                same.sort_unstable();
                same.dedup();
                let before = changed;
                for &w in &same {
                    if mesh.is_alive(w) && mesh.try_collapse(w, u, &mut scratch) {
                        changed += 1;
                    }
                }
                if changed == before {
                    break;
                }
            }
        }
        counts.same_point += changed;
        if changed == 0 || sweep == 1 {
            break;
        }
    }
    // Vertices sharing a point: the first (ascending) keeps it.
    let mut owner = vec![u32::MAX; point_count];
    let mut duplicates = Vec::new();
    for v in 0..n {
        if mesh.is_alive(v) {
            let p = point_of[v as usize] as usize;
            if owner[p] == u32::MAX {
                owner[p] = v;
            } else {
                duplicates.push(v);
            }
        }
    }
    for u in duplicates {
        if !mesh.is_alive(u) {
            continue;
        }
        let pu = point_of[u as usize];
        if owner[pu as usize] == u {
            continue;
        }
        mesh.neighbours(u, &mut nb);
        let mut candidates = nb.clone();
        candidates.sort_by(|&a, &b| {
            distance(pu, point_of[a as usize]).total_cmp(&distance(pu, point_of[b as usize])).then(a.cmp(&b))
        });
        if candidates.iter().any(|&w| mesh.try_collapse(u, w, &mut scratch)) {
            counts.duplicates_collapsed += 1;
            continue;
        }
        let mut free = None;
        let mut k = 16;
        while free.is_none() {
            let offered = alternatives(u, k.min(point_count));
            free = offered.iter().copied().find(|&p| owner[p as usize] == u32::MAX);
            if k >= point_count || offered.len() < k.min(point_count) {
                break;
            }
            k *= 4;
        }
        match free {
            Some(p) => {
                point_of[u as usize] = p;
                owner[p as usize] = u;
                counts.duplicates_moved += 1;
            }
            None => counts.unresolved += 1,
        }
    }
    counts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An octahedron: 6 vertices, 8 triangles, every vertex of degree 4.
    fn octahedron() -> Vec<[u32; 3]> {
        vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
    }

    #[test]
    fn the_link_condition_refuses_what_would_break_the_manifold() {
        let mut mesh = CollapseMesh::new(6, octahedron());
        let mut s = Scratch::default();
        // Collapsing 0-2 gives a closed 5-vertex mesh (a triangular bipyramid).
        assert!(mesh.try_collapse(0, 2, &mut s));
        let live: Vec<_> = mesh.live_triangles().map(|(_, t)| t).collect();
        assert_eq!(live.len(), 6);
        let topo = crate::mesh::MeshTopology::from_triangles(6, &live).unwrap();
        assert_eq!(topo.referenced_vertices() as i64 - topo.num_edges() as i64 + topo.num_faces() as i64, 2);
        // Non-adjacent vertices do not collapse; a collapse that leaves a degree-2 vertex neither.
        assert!(!mesh.try_collapse(1, 0, &mut s));
        assert!(!mesh.try_collapse(4, 5, &mut s));
        // 4-2 gives a tetrahedron; after that every collapse would leave a vertex of degree 2.
        assert!(mesh.try_collapse(4, 2, &mut s));
        assert_eq!(mesh.live_triangles().count(), 4);
        for (u, v) in [(1, 2), (2, 3), (3, 5), (5, 1)] {
            assert!(!mesh.try_collapse(u, v, &mut s), "{u}-{v}");
        }
    }

    #[test]
    fn every_vertex_ends_with_its_own_point() {
        let mut mesh = CollapseMesh::new(6, octahedron());
        // 0 and 2 share a point; 1 and 3 (not adjacent) share another.
        let mut point_of = vec![0u32, 1, 0, 1, 2, 3];
        let counts = collapse_to_points(&mut mesh, &mut point_of, 5, |a, b| f64::from(a.abs_diff(b)), |_, _| vec![4]);
        assert_eq!(counts.same_point, 1);
        assert_eq!(counts.unresolved, 0);
        let live: Vec<u32> = (0..6).filter(|&v| mesh.is_alive(v)).collect();
        let mut points: Vec<u32> = live.iter().map(|&v| point_of[v as usize]).collect();
        points.sort_unstable();
        points.dedup();
        assert_eq!(points.len(), live.len());
    }
}
