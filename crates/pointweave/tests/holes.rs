//! Triangulation of clouds with holes by virtual points against ALGORITHMS.md §7.8: sheets with
//! 1–6 circular holes, flat and bent, clean and noisy: a manifold with h + 1 boundary loops and
//! χ = 1 − h, every point used, no triangle across a hole, and fewer needle triangles near the
//! holes than the naive (meshless) treatment.

use pointweave::progress::NoProgress;
use pointweave::reconstruct::{holes, meshless, HoleLayout, HolesParams, MeshlessParams};
use pointweave::{Point3, TriMesh};
use pointweave_testkit::shapes;

/// Hole layouts (centre, radius) inside the unit disc, 1 to 6 holes.
fn layout(h: usize) -> Vec<([f64; 2], f64)> {
    let all = [
        ([0.0, 0.0], 0.22),
        ([0.55, 0.1], 0.15),
        ([-0.5, 0.3], 0.17),
        ([0.05, -0.55], 0.16),
        ([-0.35, -0.4], 0.12),
        ([0.3, 0.55], 0.13),
    ];
    all[..h].to_vec()
}

/// Aspect ratio of a triangle: longest edge over the height onto it (2 / √3 ≈ 1.15 for an
/// equilateral triangle).
fn aspect(p: [Point3; 3]) -> f64 {
    let e = [p[0].distance(p[1]), p[1].distance(p[2]), p[2].distance(p[0])];
    let longest = e.iter().copied().fold(0.0f64, f64::max);
    let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length();
    if area2 == 0.0 {
        f64::INFINITY
    } else {
        longest * longest / area2
    }
}

/// Share of the triangles near the holes (a vertex within 3 spacings of a hole's rim, in the xy
/// plane) whose aspect ratio exceeds 10.
fn needles_near_holes(mesh: &TriMesh, holes: &[([f64; 2], f64)], spacing: f64) -> (f64, usize) {
    let near = |p: Point3| holes.iter().any(|&([cx, cy], r)| ((p.x - cx).hypot(p.y - cy) - r).abs() < 3.0 * spacing);
    let (mut count, mut bad) = (0usize, 0usize);
    for t in &mesh.triangles {
        let p = t.map(|i| mesh.vertices[i as usize]);
        if p.iter().any(|&q| near(q)) {
            count += 1;
            bad += usize::from(aspect(p) > 10.0);
        }
    }
    (bad as f64 / count.max(1) as f64, count)
}

#[test]
fn sheets_with_holes_keep_every_hole_open() {
    let n = 12000;
    let spacing = (std::f64::consts::PI / n as f64).sqrt();
    for h in 1..=6 {
        for (bent, noise, seed) in [(false, 0.0, 1u64), (true, 0.0, 2), (true, 0.1, 3)] {
            let hl = layout(h);
            let mut s = shapes::disc_with_holes(n, &hl, seed + 10 * h as u64);
            if !bent {
                for p in &mut s.points {
                    p.z = 0.0;
                }
                for v in &mut s.normals {
                    *v = Point3::Z;
                }
            }
            if noise > 0.0 {
                s = shapes::add_noise(&s, noise * spacing, seed);
            }
            let label = format!("{h} holes, bent {bent}, noise {noise}");
            let r = holes(&s.points, Some(&s.normals), &HolesParams::default(), &NoProgress).unwrap();
            let t = &r.triangulation.topology;
            let (needles, near) = needles_near_holes(&r.triangulation.mesh, &hl, spacing);
            let naive = meshless(&s.points, Some(&s.normals), &MeshlessParams::default(), &NoProgress).unwrap();
            let (naive_needles, _) = needles_near_holes(&naive.triangulation.mesh, &hl, spacing);
            println!(
                "{label}: loops {} χ {} used {}/{} virtual {} (discarded {}, outside {}) layouts {:?} flipped {} \
                 needles near holes {:.4} of {near} (naive {:.4}, naive loops {})",
                t.boundary_loops,
                t.euler_characteristic,
                t.referenced_vertices,
                s.points.len(),
                r.virtual_points,
                r.virtual_discarded,
                r.virtual_outside,
                r.holes.iter().map(|x| x.layout).collect::<Vec<_>>(),
                r.triangulation.flipped_against_normals,
                needles,
                naive_needles,
                naive.triangulation.topology.boundary_loops
            );
            assert_eq!(r.hole_loops.len(), h, "{label}: hole loops found");
            assert!(r.holes.iter().all(|x| x.layout != HoleLayout::Failed), "{label}: layout");
            assert!(t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{label}: not manifold");
            assert_eq!(t.boundary_loops, h + 1, "{label}: boundary loops");
            assert_eq!(t.euler_characteristic, 1 - h as i64, "{label}: Euler characteristic");
            if t.referenced_vertices != s.points.len() {
                let mut used = vec![false; s.points.len()];
                for tri in &r.triangulation.mesh.triangles {
                    for &i in tri {
                        used[i as usize] = true;
                    }
                }
                for (i, u) in used.iter().enumerate() {
                    if !u {
                        let p = s.points[i];
                        let d: Vec<String> = hl
                            .iter()
                            .map(|&([cx, cy], rad)| format!("{:.2}", ((p.x - cx).hypot(p.y - cy) - rad) / spacing))
                            .collect();
                        println!(
                            "UNUSED {i}: dropped {} loop {:?} rim offsets {d:?} uv {:?}",
                            r.triangulation.dropped.contains(&(i as u32)),
                            r.hole_loops.iter().position(|l| l.contains(&(i as u32))),
                            r.triangulation.uv[i]
                        );
                    }
                }
            }
            assert_eq!(t.referenced_vertices, s.points.len(), "{label}: unused points");
            if r.triangulation.flipped_against_normals > 0 {
                for tri in &r.triangulation.mesh.triangles {
                    let [a, b, c] = tri.map(|i| r.triangulation.mesh.vertices[i as usize]);
                    let nt = (b - a).cross(c - a);
                    let m: Point3 = tri.iter().map(|&i| s.normals[i as usize]).sum();
                    if nt.dot(m) <= 0.0 {
                        println!(
                            "FLIP {tri:?} loops {:?} uv {:?} rim added {}",
                            tri.map(|i| r.hole_loops.iter().position(|l| l.contains(&i))),
                            tri.map(|i| r.triangulation.uv[i as usize]),
                            r.rim_points_added
                        );
                    }
                }
            }
            assert_eq!(r.triangulation.flipped_against_normals, 0, "{label}: flipped triangles");
            if !bent {
                // No triangle across a hole: every centroid outside every hole.
                for tri in &r.triangulation.mesh.triangles {
                    let c = tri.iter().map(|&i| r.triangulation.mesh.vertices[i as usize]).sum::<Point3>() / 3.0;
                    for &([cx, cy], rad) in &hl {
                        assert!(
                            (c.x - cx).hypot(c.y - cy) >= rad,
                            "{label}: triangle {tri:?} spans a hole (centroid {:.2} spacings from the centre of a hole of radius {:.2})",
                            (c.x - cx).hypot(c.y - cy) / spacing,
                            rad / spacing
                        );
                    }
                }
            }
            assert!(needles <= naive_needles, "{label}: needles {needles} vs naive {naive_needles}");
        }
    }
}
