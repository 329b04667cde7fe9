//! Folds repaired in place (ours): the triangles around each fold are re-triangulated in their
//! plane.
//!
//! After snapping and the fold-vertex removal a few triangles can still point against the
//! normals (7 of 2M on a 1M-point torus). The smooth-snap iteration of §8.6 repairs them by
//! moving the grid vertices near them and snapping the whole grid again, which at 1M points
//! costs as much as the first snap (10 s). Here each fold is repaired locally instead:
//!
//! 1. The **patch**: the triangles with a vertex on a folded triangle, grown by `rings` rings;
//!    patches that share an edge are one patch.
//! 2. It is used only if it is a **disc**: one boundary loop, every boundary vertex on two
//!    boundary edges, Euler characteristic 1.
//! 3. Its points are projected onto the plane of the mean of their normals; the boundary loop must
//!    project to a simple polygon, counter-clockwise about that normal (the mesh's orientation).
//! 4. The **constrained Delaunay triangulation** of the projected points inside the loop
//!    (`planar::constrained_2d`) replaces the patch when: it uses every point of the patch; its
//!    boundary is the loop, edge for edge and in the same direction; no new edge joins two loop
//!    vertices that are already joined outside the patch; and none of its triangles is folded.
//!
//! A replacement of a disc by a disc with the same directed boundary keeps the mesh a closed,
//! consistently oriented 2-manifold of the same genus, with the same vertices. A patch that fails
//! a check is tried again one ring larger (up to [`MAX_RINGS`]); folds left after that go to the
//! smooth-snap iteration as before.

use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

use crate::boundary::classify::crossings;
use crate::graph::UnionFind;
use crate::reconstruct::meshless::is_flipped;
use crate::reconstruct::planar::constrained_2d;
use crate::types::{Point3, Vector3};

/// Largest number of rings a patch grows to.
pub(crate) const MAX_RINGS: usize = 3;

/// Re-triangulates the patches around the folded triangles of `triangles` (module docs); returns
/// the number of patches replaced.
pub(crate) fn repair_folds(points: &[Point3], normals: &[Vector3], triangles: &mut Vec<[u32; 3]>) -> usize {
    let mut replaced = 0;
    for rings in 1..=MAX_RINGS {
        let folded: Vec<usize> =
            (0..triangles.len()).into_par_iter().filter(|&f| is_flipped(points, normals, triangles[f])).collect();
        if folded.is_empty() {
            break;
        }
        let faces_of = VertexFaces::new(points.len(), triangles);
        // The patch triangles: `rings` rings around the folded triangles' vertices.
        let mut vertices: FxHashSet<u32> = folded.iter().flat_map(|&f| triangles[f]).collect();
        let mut in_patch: FxHashSet<u32> = FxHashSet::default();
        for ring in 0..rings {
            let frontier: Vec<u32> = vertices.iter().copied().collect();
            for v in frontier {
                for &f in faces_of.of(v) {
                    if in_patch.insert(f) && ring + 1 < rings {
                        vertices.extend(triangles[f as usize]);
                    }
                }
            }
        }
        let mut patch: Vec<u32> = in_patch.into_iter().collect();
        patch.sort_unstable();
        // Patches that share an edge are one.
        let mut sets = UnionFind::new(patch.len());
        let mut edge_face: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        for (i, &f) in patch.iter().enumerate() {
            let t = triangles[f as usize];
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                if let Some(&j) = edge_face.get(&(b, a)) {
                    sets.union(i as u32, j);
                }
                edge_face.insert((a, b), i as u32);
            }
        }
        let mut groups: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
        for (i, &f) in patch.iter().enumerate() {
            groups.entry(sets.find(i as u32)).or_default().push(f);
        }
        let mut groups: Vec<Vec<u32>> = groups.into_values().collect();
        groups.sort_unstable();
        let mut changes: Vec<(Vec<u32>, Vec<[u32; 3]>)> = Vec::new();
        for group in groups {
            if let Some(new) = retriangulate(points, normals, triangles, &faces_of, &group) {
                changes.push((group, new));
            }
        }
        if changes.is_empty() {
            continue;
        }
        let mut dead = vec![false; triangles.len()];
        let mut added = Vec::new();
        for (group, new) in changes {
            for f in group {
                dead[f as usize] = true;
            }
            added.extend(new);
            replaced += 1;
        }
        let mut kept: Vec<[u32; 3]> = triangles.iter().zip(&dead).filter(|(_, &d)| !d).map(|(&t, _)| t).collect();
        kept.extend(added);
        *triangles = kept;
    }
    replaced
}

/// The triangles of every vertex, in CSR form (built in two linear passes, no map).
struct VertexFaces {
    offsets: Vec<u32>,
    faces: Vec<u32>,
}

impl VertexFaces {
    fn new(vertex_count: usize, triangles: &[[u32; 3]]) -> Self {
        let mut offsets = vec![0u32; vertex_count + 1];
        for t in triangles {
            for &v in t {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..vertex_count {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut faces = vec![0u32; triangles.len() * 3];
        for (f, t) in triangles.iter().enumerate() {
            for &v in t {
                faces[fill[v as usize] as usize] = f as u32;
                fill[v as usize] += 1;
            }
        }
        VertexFaces { offsets, faces }
    }

    /// The triangles of `v`, ascending.
    fn of(&self, v: u32) -> &[u32] {
        &self.faces[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }
}

/// The re-triangulation of the patch `group` (triangle indices), or `None` when a check fails
/// (module docs).
fn retriangulate(
    points: &[Point3],
    normals: &[Vector3],
    triangles: &[[u32; 3]],
    faces_of: &VertexFaces,
    group: &[u32],
) -> Option<Vec<[u32; 3]>> {
    // Directed edges of the patch; the boundary ones have no reverse in it.
    let directed: FxHashSet<(u32, u32)> = group
        .iter()
        .flat_map(|&f| {
            let t = triangles[f as usize];
            [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
        })
        .collect();
    let boundary: Vec<(u32, u32)> = directed.iter().copied().filter(|&(a, b)| !directed.contains(&(b, a))).collect();
    let mut next: FxHashMap<u32, u32> = FxHashMap::default();
    for &(a, b) in &boundary {
        if next.insert(a, b).is_some() {
            return None;
        }
    }
    let start = boundary.iter().map(|e| e.0).min()?;
    let mut ring = vec![start];
    let mut at = next[&start];
    while at != start {
        if ring.len() > boundary.len() {
            return None;
        }
        ring.push(at);
        at = *next.get(&at)?;
    }
    if ring.len() != boundary.len() || ring.len() < 3 {
        return None;
    }
    let mut vertices: Vec<u32> = group.iter().flat_map(|&f| triangles[f as usize]).collect();
    vertices.sort_unstable();
    vertices.dedup();
    let edges = (directed.len() + boundary.len()) / 2;
    if vertices.len() as i64 - edges as i64 + group.len() as i64 != 1 {
        return None;
    }
    // The plane of the mean normal.
    let n = vertices.iter().map(|&v| normals[v as usize]).sum::<Vector3>().normalize_or_zero();
    if n == Vector3::ZERO {
        return None;
    }
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    let index: FxHashMap<u32, u32> = vertices.iter().enumerate().map(|(i, &v)| (v, i as u32)).collect();
    let origin = points[vertices[0] as usize];
    let uv: Vec<[f64; 2]> = vertices
        .iter()
        .map(|&v| {
            let d = points[v as usize] - origin;
            [d.dot(u), d.dot(w)]
        })
        .collect();
    let polygon: Vec<[f64; 2]> = ring.iter().map(|v| uv[index[v] as usize]).collect();
    if crate::boundary::classify::signed_area(&polygon) <= 0.0 || crossings(&polygon) > 0 {
        return None;
    }
    let local_ring: Vec<u32> = ring.iter().map(|v| index[v]).collect();
    let cdt = constrained_2d(&uv, &[&local_ring]).ok()?;
    if cdt.conflicts > 0 || !cdt.dropped.is_empty() {
        return None;
    }
    let new: Vec<[u32; 3]> = cdt.enclosed.iter().map(|t| t.map(|i| vertices[i as usize])).collect();
    // Every point used, the same directed boundary.
    let mut used: Vec<u32> = new.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    if used != vertices {
        return None;
    }
    let new_directed: FxHashSet<(u32, u32)> =
        new.iter().flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]).collect();
    if new_directed.len() != 3 * new.len() {
        return None;
    }
    let mut new_boundary: Vec<(u32, u32)> =
        new_directed.iter().copied().filter(|&(a, b)| !new_directed.contains(&(b, a))).collect();
    let mut old_boundary = boundary;
    new_boundary.sort_unstable();
    old_boundary.sort_unstable();
    if new_boundary != old_boundary {
        return None;
    }
    // No new edge between two loop vertices that are joined outside the patch already.
    let on_ring: FxHashSet<u32> = ring.iter().copied().collect();
    let in_group: FxHashSet<u32> = group.iter().copied().collect();
    for &(a, b) in &new_directed {
        if a < b
            && on_ring.contains(&a)
            && on_ring.contains(&b)
            && !directed.contains(&(a, b))
            && !directed.contains(&(b, a))
        {
            let joined = faces_of.of(a).iter().any(|&f| !in_group.contains(&f) && triangles[f as usize].contains(&b));
            if joined {
                return None;
            }
        }
    }
    if new.iter().any(|&t| is_flipped(points, normals, t)) {
        return None;
    }
    Some(new)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::topology_report;
    use crate::types::TriMesh;

    /// A closed box made of grids with one folded fan on its top: the fan's centre is pushed past
    /// a neighbour.
    #[test]
    fn a_fold_on_a_closed_mesh_is_replaced_by_a_disc_with_the_same_boundary() {
        // A 5×5 grid on z = 0 (top), the same grid at z = −1 (bottom), side walls: a closed box
        // made of a grid; then one interior top vertex is moved so that its fan folds.
        let n = 5usize;
        let mut points = Vec::new();
        for z in [0.0, -1.0] {
            for y in 0..n {
                for x in 0..n {
                    points.push(Point3::new(x as f64, y as f64, z));
                }
            }
        }
        let id = |x: usize, y: usize, layer: usize| (layer * n * n + y * n + x) as u32;
        let mut triangles = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let (a, b, c, d) = (id(x, y, 0), id(x + 1, y, 0), id(x + 1, y + 1, 0), id(x, y + 1, 0));
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
                let (a, b, c, d) = (id(x, y, 1), id(x + 1, y, 1), id(x + 1, y + 1, 1), id(x, y + 1, 1));
                triangles.push([a, c, b]);
                triangles.push([a, d, c]);
            }
        }
        // Side walls between the two layers along the grid's rim, outward.
        let rim: Vec<(usize, usize)> = (0..n - 1)
            .map(|x| (x, 0))
            .chain((0..n - 1).map(|y| (n - 1, y)))
            .chain((1..n).rev().map(|x| (x, n - 1)))
            .chain((1..n).rev().map(|y| (0, y)))
            .collect();
        for k in 0..rim.len() {
            let (p, q) = (rim[k], rim[(k + 1) % rim.len()]);
            let (a, b) = (id(p.0, p.1, 0), id(q.0, q.1, 0));
            let (c, d) = (id(p.0, p.1, 1), id(q.0, q.1, 1));
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
        let mesh = TriMesh { vertices: points.clone(), triangles: triangles.clone() };
        let before = topology_report(&mesh).unwrap();
        assert!(before.closed && before.consistently_oriented && before.edge_manifold);
        // Normals: away from the box's centre (every face of the closed box points along them).
        let centre = Point3::new(2.0, 2.0, -0.5);
        let normals: Vec<Vector3> = points.iter().map(|&p| (p - centre).normalize()).collect();
        assert_eq!(triangles.iter().filter(|&&t| is_flipped(&points, &normals, t)).count(), 0);
        // Fold: move top vertex (2, 2) past its neighbour (3, 2).
        points[id(2, 2, 0) as usize] = Point3::new(3.6, 2.2, 0.0);
        let folded = triangles.iter().filter(|&&t| is_flipped(&points, &normals, t)).count();
        assert!(folded > 0);
        let mut repaired = triangles.clone();
        let replaced = repair_folds(&points, &normals, &mut repaired);
        assert!(replaced >= 1);
        assert_eq!(repaired.iter().filter(|&&t| is_flipped(&points, &normals, t)).count(), 0);
        let after = topology_report(&TriMesh { vertices: points.clone(), triangles: repaired.clone() }).unwrap();
        assert!(after.closed && after.consistently_oriented && after.edge_manifold && after.vertex_manifold);
        assert_eq!(after.genus, before.genus);
        assert_eq!(after.referenced_vertices, before.referenced_vertices);
        // Nothing to repair: nothing changes.
        let mut same = repaired.clone();
        assert_eq!(repair_folds(&points, &normals, &mut same), 0);
        assert_eq!(same, repaired);
    }
}
