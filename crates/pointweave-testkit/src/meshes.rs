//! Small triangle meshes of known topology, and deliberately broken variants for topology tests.
//!
//! All good meshes are consistently oriented: every triangle is counter-clockwise seen from
//! outside (closed meshes) or from `+z` (the grid). Deterministic; no randomness involved.
//!
//! | mesh | V | E | F | χ | genus | boundary loops |
//! |---|---|---|---|---|---|---|
//! | [`tetrahedron`] | 4 | 6 | 4 | 2 | 0 | 0 |
//! | [`icosphere`]`(s)` | 10·4ˢ+2 | 30·4ˢ | 20·4ˢ | 2 | 0 | 0 |
//! | [`torus_mesh`]`(nu, nv, ..)` | nu·nv | 3·nu·nv | 2·nu·nv | 0 | 1 | 0 |
//! | [`grid_disc`]`(nx, ny)` | (nx+1)(ny+1) | 3nxny+nx+ny | 2·nx·ny | 1 | 0 | 1 |
//! | [`double_torus_mesh`]`()` (nu×nv = 24×12 per torus) | 2·nu·nv | 6·nu·nv + 6 | 4·nu·nv + 4 | −2 | 2 | 0 |

use pointweave::{Point3, TriMesh, Vector3};

/// The regular tetrahedron with vertices `(1,1,1)`, `(1,-1,-1)`, `(-1,1,-1)`, `(-1,-1,1)`
/// (centroid at the origin, circumradius √3), faces oriented outward.
pub fn tetrahedron() -> TriMesh {
    TriMesh {
        vertices: vec![
            Point3::new(1.0, 1.0, 1.0),
            Point3::new(1.0, -1.0, -1.0),
            Point3::new(-1.0, 1.0, -1.0),
            Point3::new(-1.0, -1.0, 1.0),
        ],
        triangles: vec![[0, 2, 3], [0, 3, 1], [0, 1, 2], [1, 3, 2]],
    }
}

/// The icosphere: the regular icosahedron inscribed in the unit sphere, with every triangle split
/// into four `subdivisions` times (edge midpoints shared between neighbours, pushed out onto the
/// unit sphere). Closed, genus 0, outward oriented; `10·4ˢ + 2` vertices and `20·4ˢ` triangles.
/// All vertices have length 1 (up to rounding).
///
/// # Panics
/// If `subdivisions > 10` (more than 20 million triangles; surely a mistake in a test).
pub fn icosphere(subdivisions: u32) -> TriMesh {
    assert!(subdivisions <= 10, "icosphere: {subdivisions} subdivisions is too many");
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut vertices: Vec<Point3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&a| Point3::from_array(a).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<Point3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                let m = ((vertices[a as usize] + vertices[b as usize]) * 0.5).normalize();
                vertices.push(m);
                (vertices.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for &[a, b, c] in &triangles {
            let ab = midpoint(a, b, &mut vertices);
            let bc = midpoint(b, c, &mut vertices);
            let ca = midpoint(c, a, &mut vertices);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    TriMesh { vertices, triangles }
}

/// The torus around the `z` axis with tube centre radius `major` (R) and tube radius `minor` (r),
/// as an `nu × nv` grid in the angles: vertex `i·nv + j` is
/// `((R + r cos v_j) cos u_i, (R + r cos v_j) sin u_i, r sin v_j)` with `u_i = 2π i / nu`,
/// `v_j = 2π j / nv`. Each grid cell `(i, j)` gives the triangles `[a, b, c]` and `[a, c, d]`
/// with `a = (i, j)`, `b = (i+1, j)`, `c = (i+1, j+1)`, `d = (i, j+1)` (indices mod `nu`, `nv`):
/// counter-clockwise in `(u, v)`, which is outward because `∂p/∂u × ∂p/∂v` points away from the
/// tube centre. Closed, genus 1, `nu·nv` vertices, `2·nu·nv` triangles.
///
/// # Panics
/// Unless `nu ≥ 3`, `nv ≥ 3` and `0 < minor < major`.
pub fn torus_mesh(nu: usize, nv: usize, major: f64, minor: f64) -> TriMesh {
    assert!(nu >= 3 && nv >= 3, "torus_mesh: need nu, nv >= 3, got {nu} x {nv}");
    assert!(minor > 0.0 && minor < major, "torus_mesh: need 0 < minor < major, got {major}, {minor}");
    let tau = std::f64::consts::TAU;
    let mut vertices = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let (su, cu) = (tau * i as f64 / nu as f64).sin_cos();
        for j in 0..nv {
            let (sv, cv) = (tau * j as f64 / nv as f64).sin_cos();
            let rho = major + minor * cv;
            vertices.push(Point3::new(rho * cu, rho * su, minor * sv));
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    TriMesh { vertices, triangles }
}

/// A triangulated unit square `[0, 1]² × {0}` of `nx × ny` cells: vertex `j·(nx+1) + i` is at
/// `(i / nx, j / ny, 0)` for `i ∈ 0..=nx`, `j ∈ 0..=ny`; each cell is split along its diagonal
/// from `(i, j)` to `(i+1, j+1)` into two triangles, counter-clockwise seen from `+z`. A topological
/// disc: one boundary loop of `2(nx + ny)` edges, `(nx+1)(ny+1)` vertices, `2·nx·ny` triangles.
///
/// # Panics
/// If `nx == 0` or `ny == 0`.
pub fn grid_disc(nx: usize, ny: usize) -> TriMesh {
    assert!(nx >= 1 && ny >= 1, "grid_disc: need at least one cell per side, got {nx} x {ny}");
    let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            vertices.push(Point3::new(i as f64 / nx as f64, j as f64 / ny as f64, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut triangles = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    TriMesh { vertices, triangles }
}

/// [`grid_disc`]`(n, n)` with every interior vertex moved in the plane by up to `jitter` cells
/// along each axis (seeded; `jitter < 0.5` keeps every triangle counter-clockwise).
pub fn jittered_grid_disc(n: usize, jitter: f64, seed: u64) -> TriMesh {
    let mut mesh = grid_disc(n, n);
    let mut rng = crate::Rng::new(seed);
    let h = 1.0 / n as f64;
    for p in &mut mesh.vertices {
        if p.x > 0.0 && p.x < 1.0 && p.y > 0.0 && p.y < 1.0 {
            p.x += rng.range(-jitter, jitter) * h;
            p.y += rng.range(-jitter, jitter) * h;
        }
    }
    mesh
}

/// Grid size (`nu × nv`) of each torus in [`double_torus_mesh`].
pub const DOUBLE_TORUS_MESH_GRID: (usize, usize) = (24, 12);

/// A closed, consistently oriented genus-2 mesh: the connected sum of two tori.
///
/// Torus A is [`torus_mesh`]`(24, 12, 1.0, 0.4)` (centred at the origin); torus B is its mirror
/// image in the plane `x = 1.5` (centred at `(3, 0, 0)`, triangle order reversed so it stays
/// outward). The grid cell `(i, j) = (0, 0)` of each — the outer equator cell facing the other
/// torus, spanning `u ∈ [0, 2π/24]`, `v ∈ [0, 2π/12]` — is removed, and the two square holes are
/// joined by a straight tube of 4 quads (8 triangles) along `x`. `2·288` vertices, `2·574 + 8`
/// triangles, Euler characteristic `-2`, genus 2.
pub fn double_torus_mesh() -> TriMesh {
    let (nu, nv) = DOUBLE_TORUS_MESH_GRID;
    let a = torus_mesh(nu, nv, 1.0, 0.4);
    let offset = a.vertices.len() as u32;
    let mirror_x = 3.0;
    let mut vertices = a.vertices.clone();
    vertices.extend(a.vertices.iter().map(|p| Point3::new(mirror_x - p.x, p.y, p.z)));
    let mut triangles = Vec::with_capacity(2 * a.triangles.len() + 4);
    // Cell (0, 0) produces the first two triangles of torus_mesh.
    for &[p, q, r] in &a.triangles[2..] {
        triangles.push([p, q, r]);
        triangles.push([offset + p, offset + r, offset + q]);
    }
    // Hole of A: cell corners a=(0,0), b=(1,0), c=(1,1), d=(0,1). The removed triangles used the
    // half-edges a→b, b→c, c→d, d→a, so the rest of A uses b→a, c→b, d→c, a→d, and the tube must
    // use a→b, b→c, c→d, d→a on A's side. B is mirrored (reversed), so its side is traversed the
    // other way: the tube uses b'→a' etc. on B's side. Quad for the A-edge x→y: [x, y, y', x'].
    let id = |i: usize, j: usize| (i * nv + j) as u32;
    let ring = [id(0, 0), id(1, 0), id(1, 1), id(0, 1)];
    for k in 0..4 {
        let x = ring[k];
        let y = ring[(k + 1) % 4];
        let (xb, yb) = (x + offset, y + offset);
        triangles.push([x, y, yb]);
        triangles.push([x, yb, xb]);
    }
    TriMesh { vertices, triangles }
}

/// `mesh` with triangle `face` reversed (`[a, b, c]` → `[a, c, b]`): breaks consistent orientation
/// along its three edges while keeping the mesh manifold.
///
/// # Panics
/// If `face` is out of range.
pub fn with_flipped_face(mesh: &TriMesh, face: usize) -> TriMesh {
    let mut out = mesh.clone();
    let [a, b, c] = out.triangles[face];
    out.triangles[face] = [a, c, b];
    out
}

/// `mesh` with an exact copy of triangle `face` appended (index `mesh.triangles.len()`): its three
/// edges become shared by more than two faces.
///
/// # Panics
/// If `face` is out of range.
pub fn with_duplicate_face(mesh: &TriMesh, face: usize) -> TriMesh {
    let mut out = mesh.clone();
    out.triangles.push(mesh.triangles[face]);
    out
}

/// A vertex-non-manifold "bowtie": two triangles in the plane `z = 0` that share only vertex 0 at
/// the origin (`[0, 1, 2]` on the `+x` side and `[0, 3, 4]` on the `-x` side), both
/// counter-clockwise from `+z`. Edge-manifold and consistently oriented but not vertex-manifold
/// (the faces around vertex 0 form two fans); 5 vertices, 6 edges, all of them boundary edges.
pub fn bowtie() -> TriMesh {
    TriMesh {
        vertices: vec![
            Point3::ZERO,
            Point3::new(1.0, -0.5, 0.0),
            Point3::new(1.0, 0.5, 0.0),
            Point3::new(-1.0, 0.5, 0.0),
            Point3::new(-1.0, -0.5, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 3, 4]],
    }
}

/// Three triangles sharing the edge `0–1` (a "book" with three pages): edge-non-manifold.
/// Vertices 0 and 1 are `(0,0,0)` and `(1,0,0)`; pages end at `(0.5, 1, 0)`, `(0.5, -0.5, 0.87)`
/// and `(0.5, -0.5, -0.87)`.
pub fn three_faces_on_edge() -> TriMesh {
    TriMesh {
        vertices: vec![
            Point3::ZERO,
            Point3::X,
            Point3::new(0.5, 1.0, 0.0),
            Point3::new(0.5, -0.5, 0.866),
            Point3::new(0.5, -0.5, -0.866),
        ],
        triangles: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    }
}

/// Unnormalized face normal `(b - a) × (c - a)` (length = twice the area).
pub fn face_normal(mesh: &TriMesh, face: usize) -> Vector3 {
    let [a, b, c] = mesh.triangles[face].map(|i| mesh.vertices[i as usize]);
    (b - a).cross(c - a)
}

/// Signed volume enclosed by a closed mesh, `Σ a · (b × c) / 6` (positive when oriented outward).
pub fn signed_volume(mesh: &TriMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.vertices[i as usize]);
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// Independent topology oracle: (V, E, F, boundary edges, max faces per edge,
    /// consistently oriented).
    fn topo(m: &TriMesh) -> (usize, usize, usize, usize, usize, bool) {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        let mut undirected: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *directed.entry((a, b)).or_default() += 1;
                *undirected.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let boundary = undirected.values().filter(|&&c| c == 1).count();
        let max = undirected.values().copied().max().unwrap_or(0);
        let oriented = directed.values().all(|&c| c == 1);
        (m.vertices.len(), undirected.len(), m.triangles.len(), boundary, max, oriented)
    }

    fn euler(m: &TriMesh) -> i64 {
        let (v, e, f, ..) = topo(m);
        v as i64 - e as i64 + f as i64
    }

    fn assert_closed_oriented(m: &TriMesh) {
        let (_, _, _, boundary, max, oriented) = topo(m);
        assert_eq!(boundary, 0);
        assert_eq!(max, 2);
        assert!(oriented);
        for t in &m.triangles {
            assert!(t.iter().all(|&i| (i as usize) < m.vertices.len()));
        }
    }

    #[test]
    fn tetrahedron_closed_outward() {
        let m = tetrahedron();
        assert_closed_oriented(&m);
        assert_eq!(euler(&m), 2);
        for f in 0..4 {
            let [a, b, c] = m.triangles[f].map(|i| m.vertices[i as usize]);
            assert!(face_normal(&m, f).dot((a + b + c) / 3.0) > 0.0);
        }
        // Regular tetrahedron of edge 2√2: volume = (2√2)³ / (6√2) = 8/3.
        assert!((signed_volume(&m) - 8.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn icosphere_counts_orientation_and_radius() {
        for s in 0..4u32 {
            let m = icosphere(s);
            let p = 4usize.pow(s);
            assert_eq!(topo(&m).0, 10 * p + 2);
            assert_eq!(topo(&m).1, 30 * p);
            assert_eq!(topo(&m).2, 20 * p);
            assert_closed_oriented(&m);
            assert_eq!(euler(&m), 2);
            assert!(m.vertices.iter().all(|v| (v.length() - 1.0).abs() < 1e-14));
            for f in 0..m.triangles.len() {
                let c = m.triangles[f].map(|i| m.vertices[i as usize]);
                assert!(face_normal(&m, f).dot(c[0] + c[1] + c[2]) > 0.0, "face {f} points inward");
            }
        }
        // Volume converges to 4π/3 from below.
        let v = signed_volume(&icosphere(4));
        assert!(v < 4.0 / 3.0 * std::f64::consts::PI && v > 0.99 * 4.0 / 3.0 * std::f64::consts::PI);
    }

    #[test]
    fn torus_mesh_genus_one_outward() {
        let (big, small) = (2.0, 0.5);
        let m = torus_mesh(16, 8, big, small);
        assert_closed_oriented(&m);
        assert_eq!(topo(&m), (128, 384, 256, 0, 2, true));
        assert_eq!(euler(&m), 0);
        for f in 0..m.triangles.len() {
            let c = m.triangles[f].map(|i| m.vertices[i as usize]);
            let centroid = (c[0] + c[1] + c[2]) / 3.0;
            let axis = Vector3::new(centroid.x, centroid.y, 0.0).normalize() * big;
            assert!(face_normal(&m, f).dot(centroid - axis) > 0.0, "face {f} points inward");
        }
        // Volume tends to 2π² R r².
        let v = signed_volume(&torus_mesh(64, 32, big, small));
        let exact = 2.0 * std::f64::consts::PI.powi(2) * big * small * small;
        assert!((v - exact).abs() < 0.02 * exact, "{v} vs {exact}");
    }

    #[test]
    fn grid_disc_is_a_disc() {
        let (nx, ny) = (5, 3);
        let m = grid_disc(nx, ny);
        let (v, e, f, boundary, max, oriented) = topo(&m);
        assert_eq!((v, f), ((nx + 1) * (ny + 1), 2 * nx * ny));
        assert_eq!(e, 3 * nx * ny + nx + ny);
        assert_eq!(boundary, 2 * (nx + ny));
        assert_eq!(max, 2);
        assert!(oriented);
        assert_eq!(euler(&m), 1);
        for f in 0..m.triangles.len() {
            let n = face_normal(&m, f);
            assert!(n.z > 0.0 && n.x == 0.0 && n.y == 0.0);
        }
        // Total area 1.
        let area: f64 = (0..m.triangles.len()).map(|f| face_normal(&m, f).length() / 2.0).sum();
        assert!((area - 1.0).abs() < 1e-12);
    }

    #[test]
    fn double_torus_mesh_genus_two() {
        let m = double_torus_mesh();
        assert_closed_oriented(&m);
        assert_eq!(euler(&m), -2);
        let (nu, nv) = DOUBLE_TORUS_MESH_GRID;
        assert_eq!(m.vertices.len(), 2 * nu * nv);
        assert_eq!(m.triangles.len(), 2 * (2 * nu * nv - 2) + 8);
        // Outward: enclosed volume is about twice that of one torus.
        let one = signed_volume(&torus_mesh(nu, nv, 1.0, 0.4));
        let v = signed_volume(&m);
        assert!(v > 1.9 * one && v < 2.1 * one, "{v} vs 2 x {one}");
        // No two vertices coincide (the tube has positive length).
        for (i, p) in m.vertices.iter().enumerate() {
            for q in &m.vertices[i + 1..] {
                assert!((*p - *q).length() > 1e-3);
            }
        }
    }

    #[test]
    fn broken_meshes_are_broken_as_advertised() {
        let m = icosphere(1);
        let flipped = with_flipped_face(&m, 7);
        let (_, _, _, boundary, max, oriented) = topo(&flipped);
        assert_eq!((boundary, max, oriented), (0, 2, false));

        let dup = with_duplicate_face(&m, 3);
        assert_eq!(dup.triangles.len(), m.triangles.len() + 1);
        assert_eq!(topo(&dup).4, 3);

        let b = bowtie();
        let (v, e, f, boundary, max, oriented) = topo(&b);
        assert_eq!((v, e, f, boundary, max, oriented), (5, 6, 2, 6, 1, true));
        assert!(face_normal(&b, 0).z > 0.0 && face_normal(&b, 1).z > 0.0);

        let t = three_faces_on_edge();
        assert_eq!(topo(&t).4, 3);
        assert!((0..3).all(|f| face_normal(&t, f).length() > 0.5));
    }
}
