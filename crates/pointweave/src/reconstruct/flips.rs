//! Normal-guided edge flips: the repair of a parameterization's bad diagonals.
//!
//! The planar triangulation of a parameterization is a valid disc whatever the map, but where the
//! map is distorted (coarse samples of curved parts, thin protrusions) it can choose the diagonal
//! of a quad that folds in 3D: a triangle whose normal disagrees with the surface normals at its
//! corners. The quality of a triangle is the smallest cosine between its unit normal and the
//! normals of its three vertices. An interior edge whose two triangles have a quality below
//! [`FLIP_BELOW`] is flipped when the other diagonal does not exist yet and raises the smaller
//! quality of the pair. Each flip raises the sorted vector of all qualities lexicographically, so
//! the process ends; it is run from a stack seeded with the edges in sorted order, so it is
//! deterministic. A flip keeps every vertex, every boundary edge and the orientation, so the mesh
//! stays a manifold with the same boundary loops and Euler characteristic.

use rustc_hash::FxHashMap;

use crate::types::{TriMesh, Vector3};

/// Quality (cosine) below which a pair of triangles is repaired: 0.5, normals more than 60° off.
pub const FLIP_BELOW: f64 = 0.5;

/// Flips edges of `mesh` towards agreement with `normals` (module docs); returns the flips made.
pub fn flip_to_normals(mesh: &mut TriMesh, normals: &[Vector3]) -> usize {
    let quality = |t: [u32; 3]| -> f64 {
        let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
        let n = (b - a).cross(c - a);
        let len = n.length();
        if len == 0.0 || !len.is_finite() {
            return -1.0;
        }
        let n = n / len;
        t.iter().map(|&i| n.dot(normals[i as usize])).fold(f64::INFINITY, f64::min)
    };
    let key = |a: u32, b: u32| (a.min(b), a.max(b));
    // The first two faces of every edge and its use count (an edge is flipped only with exactly
    // two): no allocation per edge.
    let mut faces_of: FxHashMap<(u32, u32), EdgeFaces> =
        FxHashMap::with_capacity_and_hasher(mesh.triangles.len() * 3 / 2, Default::default());
    for (f, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            faces_of.entry(key(t[k], t[(k + 1) % 3])).or_default().push(f);
        }
    }
    let mut q: Vec<f64> = mesh.triangles.iter().map(|&t| quality(t)).collect();
    let mut stack: Vec<(u32, u32)> = {
        let mut bad: Vec<(u32, u32)> = faces_of
            .iter()
            .filter(|(_, fs)| fs.len() == 2 && fs.faces().iter().any(|&f| q[f] < FLIP_BELOW))
            .map(|(&e, _)| e)
            .collect();
        bad.sort_unstable_by(|a, b| b.cmp(a));
        bad
    };
    let mut flips = 0;
    let limit = 10 * mesh.triangles.len() + 100;
    let mut steps = 0;
    while let Some(e) = stack.pop() {
        steps += 1;
        if steps > limit {
            break;
        }
        let Some(fs) = faces_of.get(&e) else { continue };
        if fs.len() != 2 {
            continue;
        }
        let (f1, f2) = (fs.faces()[0], fs.faces()[1]);
        let before = q[f1].min(q[f2]);
        if before >= FLIP_BELOW {
            continue;
        }
        // Orient: f1 = (a, b, c) with a → b its use of the edge; f2 then uses b → a and has d.
        let t1 = mesh.triangles[f1];
        let k = (0..3).find(|&k| key(t1[k], t1[(k + 1) % 3]) == e).expect("edge of f1");
        let (a, b, c) = (t1[k], t1[(k + 1) % 3], t1[(k + 2) % 3]);
        let t2 = mesh.triangles[f2];
        let Some(d) = t2.iter().copied().find(|&v| v != a && v != b) else { continue };
        let uses_ba = (0..3).any(|k| t2[k] == b && t2[(k + 1) % 3] == a);
        if !uses_ba || c == d || faces_of.contains_key(&key(c, d)) {
            continue;
        }
        let (n1, n2) = ([a, d, c], [d, b, c]);
        let (q1, q2) = (quality(n1), quality(n2));
        if q1.min(q2) <= before + 1e-12 {
            continue;
        }
        // Apply: replace edge (a, b) by (c, d) and update the faces of the outer edges.
        faces_of.remove(&e);
        let mut new_edge = EdgeFaces::default();
        new_edge.push(f1);
        new_edge.push(f2);
        faces_of.insert(key(c, d), new_edge);
        for (edge, from, to) in [((a, d), f2, f1), ((b, c), f1, f2)] {
            if let Some(list) = faces_of.get_mut(&key(edge.0, edge.1)) {
                list.replace(from, to);
            }
        }
        mesh.triangles[f1] = n1;
        mesh.triangles[f2] = n2;
        q[f1] = q1;
        q[f2] = q2;
        flips += 1;
        for (x, y) in [(a, d), (d, b), (b, c), (c, a)] {
            stack.push(key(x, y));
        }
    }
    flips
}

/// The first two faces of an edge and how many faces use it.
#[derive(Clone, Copy, Debug, Default)]
struct EdgeFaces {
    first: [usize; 2],
    count: usize,
}

impl EdgeFaces {
    fn push(&mut self, f: usize) {
        if self.count < 2 {
            self.first[self.count] = f;
        }
        self.count += 1;
    }

    fn len(&self) -> usize {
        self.count
    }

    fn faces(&self) -> &[usize] {
        &self.first[..self.count.min(2)]
    }

    fn replace(&mut self, from: usize, to: usize) {
        let n = self.count.min(2);
        for f in &mut self.first[..n] {
            if *f == from {
                *f = to;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology_report;
    use crate::types::Point3;

    #[test]
    fn a_folded_diagonal_is_flipped_and_the_topology_kept() {
        // A dented quad 0-1-2-3 triangulated along the diagonal (1, 3), which folds triangle
        // (1, 2, 3) against the normals (all +z); the diagonal (0, 2) does not.
        let p = |x: f64, y: f64| Point3::new(x, y, 0.0);
        let vertices = vec![p(0.0, 0.0), p(2.0, 0.0), p(1.0, 0.2), p(1.0, 2.0)];
        let mut mesh = TriMesh { vertices, triangles: vec![[0, 1, 3], [1, 2, 3]] };
        let normals = vec![Vector3::Z; 4];
        let before = topology_report(&mesh).unwrap();
        assert_eq!(flip_to_normals(&mut mesh, &normals), 1);
        let mut t: Vec<[u32; 3]> = mesh.triangles.clone();
        t.sort_unstable();
        assert_eq!(t, vec![[1, 2, 0], [2, 3, 0]]);
        let after = topology_report(&mesh).unwrap();
        assert!(after.consistently_oriented && after.edge_manifold);
        assert_eq!(
            (after.boundary_loops, after.euler_characteristic, after.referenced_vertices),
            (before.boundary_loops, before.euler_characteristic, before.referenced_vertices)
        );
        // Good triangles are left alone.
        assert_eq!(flip_to_normals(&mut mesh, &normals), 0);
    }
}
