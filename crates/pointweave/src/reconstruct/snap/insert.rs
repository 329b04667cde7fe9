//! Insertion of the points that no grid vertex snapped to.
//!
//! Snapping uses a point only when it is the nearest point of some grid vertex; where the
//! sampling is denser than the grid, points are skipped. Each such point `p` (ascending index)
//! is put into the mesh by a 1→3 split of a triangle it projects into: among the triangles
//! around its nearest used points (up to eight), the first whose plane projection of `p` has all
//! barycentric coordinates ≥ 0 and whose normal agrees with `p`'s normal, and `p` is within one
//! longest edge of it. A split keeps the mesh a closed manifold of the same genus and every
//! vertex an input point. Afterwards the normal-guided flips ([`crate::reconstruct::flips`])
//! repair the diagonals the splits made poor. Points with no such triangle stay unused.

use crate::progress::Progress;
use crate::spatial::SpatialIndex;
use crate::surface::SurfaceSample;
use crate::types::{Point3, TriMesh, Vector3};

/// Inserts the unused points of `mesh` (module docs); `normals` are the outward normals of the
/// used points and get those of the inserted ones. Returns the number inserted.
pub(crate) fn insert_unused(
    mesh: &mut TriMesh,
    sample: &SurfaceSample,
    normals: &mut [Vector3],
    progress: &dyn Progress,
) -> usize {
    let n = mesh.vertices.len();
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            faces_of[v as usize].push(f as u32);
        }
    }
    let unused: Vec<u32> = (0..n as u32).filter(|&v| faces_of[v as usize].is_empty()).collect();
    if unused.is_empty() {
        return 0;
    }
    progress.start("inserting unused points", unused.len() as u64);
    let points = &mesh.vertices;
    let mut triangles = std::mem::take(&mut mesh.triangles);
    let mut inserted = 0;
    let mut near = Vec::new();
    for &p in &unused {
        let q = points[p as usize];
        sample.tree.knn(q, 9, f64::INFINITY, Some(p), &mut near);
        let Some(anchor) = near.iter().find(|nb| !faces_of[nb.index as usize].is_empty()) else { continue };
        let own = sample.normals[p as usize];
        let outward = normals[anchor.index as usize];
        let np = if own.dot(outward) < 0.0 { -own } else { own };
        let mut chosen = None;
        'search: for nb in near.iter().filter(|nb| !faces_of[nb.index as usize].is_empty()) {
            for &f in &faces_of[nb.index as usize] {
                let t = triangles[f as usize];
                if t.contains(&p) {
                    continue;
                }
                if projects_inside(t.map(|i| points[i as usize]), q, np) {
                    chosen = Some(f);
                    break 'search;
                }
            }
        }
        let Some(f) = chosen else { continue };
        let [a, b, c] = triangles[f as usize];
        let g = triangles.len() as u32;
        triangles[f as usize] = [a, b, p];
        triangles.push([b, c, p]);
        triangles.push([c, a, p]);
        // a keeps f and gains g+1; b gains g; c loses f and gains g, g+1; p gets all three.
        faces_of[a as usize].push(g + 1);
        faces_of[b as usize].push(g);
        let fc = &mut faces_of[c as usize];
        fc.retain(|&x| x != f);
        fc.extend([g, g + 1]);
        faces_of[p as usize].extend([f, g, g + 1]);
        normals[p as usize] = np;
        inserted += 1;
        progress.advance(1);
    }
    progress.finish();
    mesh.triangles = triangles;
    if inserted > 0 {
        crate::reconstruct::flips::flip_to_normals(mesh, normals);
    }
    inserted
}

/// Whether `q` projects into triangle `t` (barycentric coordinates ≥ 0), the triangle faces the
/// same way as `normal`, and `q` is no farther from its plane than its longest edge.
fn projects_inside(t: [Point3; 3], q: Point3, normal: Vector3) -> bool {
    let [a, b, c] = t;
    let n = (b - a).cross(c - a);
    let area2 = n.length_squared();
    if area2 == 0.0 || !area2.is_finite() || n.dot(normal) <= 0.0 {
        return false;
    }
    let longest = (b - a).length().max((c - b).length()).max((a - c).length());
    let height = (q - a).dot(n) / area2.sqrt();
    if height.abs() > longest {
        return false;
    }
    let w = |x: Point3, y: Point3| (y - x).cross(q - x).dot(n);
    w(a, b) >= 0.0 && w(b, c) >= 0.0 && w(c, a) >= 0.0
}
