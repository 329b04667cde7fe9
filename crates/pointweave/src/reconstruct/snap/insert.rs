//! Insertion of the points that no grid vertex snapped to.
//!
//! Snapping uses a point only when it is the nearest point of some grid vertex; where the
//! sampling is denser than the grid, points are skipped. Each such point `p` (ascending index)
//! is put into the mesh by a 1→3 split of a triangle it projects into: among the triangles
//! around its nearest used points (among its 16 nearest), the first whose plane projection of
//! `p` has all barycentric coordinates ≥ 0, whose normal agrees with `p`'s normal, with `p` within
//! one longest edge of it, and whose split folds none of the three new triangles against the
//! normals. A split keeps the mesh a closed manifold of the same genus and every vertex an input
//! point. Up to four passes: a point inserted gives its unused neighbours an anchor. Afterwards
//! the normal-guided flips ([`crate::reconstruct::flips`]) repair the diagonals the splits made
//! poor. Points with no such triangle stay unused.
//!
//! The fold check and the passes (measured on the 44 closed clouds of `benches/snap`): folds
//! left 49 → 22 in all (man 18 → 3, rotor_small 9 → 6, hand 1 → 0), points used 388,087 →
//! 387,826 (−0.07%; a single pass of 9 neighbours without the check inserted points whose
//! triangles then folded).

use super::collapse::FaceList;
use crate::progress::Progress;
use crate::reconstruct::meshless::is_flipped;
use crate::spatial::{Neighbour, SpatialIndex};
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
    let mut faces_of: Vec<FaceList> = vec![FaceList::new(); n];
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
    let mut pending = unused;
    for _ in 0..PASSES {
        let before = inserted;
        pending.retain(|&p| {
            let Some((f, np)) = split_target(points, sample, normals, &triangles, &faces_of, p, &mut near) else {
                return true;
            };
            split(&mut triangles, &mut faces_of, normals, f, p, np);
            inserted += 1;
            progress.advance(1);
            false
        });
        if inserted == before || pending.is_empty() {
            break;
        }
    }
    progress.finish();
    mesh.triangles = triangles;
    if inserted > 0 {
        crate::reconstruct::flips::flip_to_normals(mesh, normals);
    }
    inserted
}

/// Passes over the points still unused.
const PASSES: usize = 4;
/// Neighbours searched for used points around an unused one.
const NEAR: usize = 16;

/// The outward normal of unused point `p`: its own, turned to agree with that of its nearest
/// used neighbour in `near`.
fn outward_normal(
    sample: &SurfaceSample,
    normals: &[Vector3],
    faces_of: &[FaceList],
    p: u32,
    near: &[Neighbour],
) -> Option<Vector3> {
    let anchor = near.iter().find(|nb| !faces_of[nb.index as usize].is_empty())?;
    let own = sample.normals[p as usize];
    Some(if own.dot(normals[anchor.index as usize]) < 0.0 { -own } else { own })
}

/// The triangle unused point `p` is split into (module docs), if any, with `p`'s outward normal;
/// `near` is scratch.
fn split_target(
    points: &[Point3],
    sample: &SurfaceSample,
    normals: &mut [Vector3],
    triangles: &[[u32; 3]],
    faces_of: &[FaceList],
    p: u32,
    near: &mut Vec<Neighbour>,
) -> Option<(u32, Vector3)> {
    let q = points[p as usize];
    sample.tree.knn(q, NEAR, f64::INFINITY, Some(p), near);
    let np = outward_normal(sample, normals, faces_of, p, near)?;
    // p's normal, for the fold test of the new triangles only.
    normals[p as usize] = np;
    let mut chosen = None;
    'search: for nb in near.iter().filter(|nb| !faces_of[nb.index as usize].is_empty()) {
        for &f in &faces_of[nb.index as usize] {
            let t = triangles[f as usize];
            if t.contains(&p) || !projects_inside(t.map(|i| points[i as usize]), q, np) {
                continue;
            }
            let [a, b, c] = t;
            if [[a, b, p], [b, c, p], [c, a, p]].iter().all(|&n| !is_flipped(points, normals, n)) {
                chosen = Some((f, np));
                break 'search;
            }
        }
    }
    normals[p as usize] = Vector3::ZERO;
    chosen
}

/// Splits triangle `f` at point `p` (1→3) and gives `p` its outward normal `np`.
fn split(
    triangles: &mut Vec<[u32; 3]>,
    faces_of: &mut [FaceList],
    normals: &mut [Vector3],
    f: u32,
    p: u32,
    np: Vector3,
) {
    let [a, b, c] = triangles[f as usize];
    let g = triangles.len() as u32;
    triangles[f as usize] = [a, b, p];
    triangles.push([b, c, p]);
    triangles.push([c, a, p]);
    // a keeps f and gains g+1; b gains g; c loses f and gains g, g+1; p gets all three.
    faces_of[a as usize].push(g + 1);
    faces_of[b as usize].push(g);
    let fc = &mut faces_of[c as usize];
    fc.retain(|x| *x != f);
    fc.extend([g, g + 1]);
    faces_of[p as usize].extend([f, g, g + 1]);
    normals[p as usize] = np;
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
