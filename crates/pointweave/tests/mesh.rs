//! Integration tests of `pointweave::mesh`: topology reports of meshes of known topology, broken
//! meshes, boundary-loop ordering, and invariants on seeded random sub-meshes checked against
//! brute-force oracles.

use std::collections::{HashMap, HashSet};

use pointweave::mesh::{self, MeshError, MeshTopology, TopologyReport};
use pointweave::{Point3, Polyline, TriMesh};
use pointweave_testkit::meshes;
use pointweave_testkit::Rng;

fn report(m: &TriMesh) -> TopologyReport {
    mesh::topology_report(m).expect("valid mesh")
}

fn scaled(m: &TriMesh, s: f64) -> TriMesh {
    TriMesh { vertices: m.vertices.iter().map(|p| *p * s).collect(), triangles: m.triangles.clone() }
}

/// Everything a good closed/bounded manifold mesh must satisfy.
fn assert_good(r: &TopologyReport) {
    assert!(r.edge_manifold && r.vertex_manifold && r.consistently_oriented, "{r:?}");
    assert_eq!((r.degenerate_faces, r.duplicate_faces, r.unreferenced_vertices), (0, 0, 0), "{r:?}");
    assert_eq!((r.non_manifold_edges, r.non_manifold_vertices, r.inconsistently_oriented_edges), (0, 0, 0));
}

// ---------------------------------------------------------------- brute-force oracles

/// (V_referenced, E, F, boundary edges, non-manifold edges) by hashing.
fn brute_counts(m: &TriMesh) -> (usize, usize, usize, usize, usize) {
    let used: HashSet<u32> = m.triangles.iter().flatten().copied().collect();
    let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let boundary = edges.values().filter(|&&c| c == 1).count();
    let non_manifold = edges.values().filter(|&&c| c > 2).count();
    (used.len(), edges.len(), m.triangles.len(), boundary, non_manifold)
}

/// Components of faces sharing an edge, by O(F²) pairwise comparison and flood fill.
fn brute_components(m: &TriMesh) -> usize {
    let n = m.triangles.len();
    let edges_of = |t: &[u32; 3]| -> Vec<(u32, u32)> {
        (0..3).map(|k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))).collect()
    };
    let mut label = vec![usize::MAX; n];
    let mut count = 0;
    for s in 0..n {
        if label[s] != usize::MAX {
            continue;
        }
        label[s] = count;
        let mut stack = vec![s];
        while let Some(f) = stack.pop() {
            let ef = edges_of(&m.triangles[f]);
            for (g, tg) in m.triangles.iter().enumerate() {
                if label[g] == usize::MAX && edges_of(tg).iter().any(|e| ef.contains(e)) {
                    label[g] = count;
                    stack.push(g);
                }
            }
        }
        count += 1;
    }
    count
}

/// Checks that the loops walk every boundary edge once, in its face's direction, as closed cycles.
fn assert_loops_well_ordered(m: &TriMesh, loops: &[Polyline]) {
    let mut boundary: HashMap<(u32, u32), usize> = HashMap::new();
    let mut directed: HashSet<(u32, u32)> = HashSet::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *boundary.entry((a.min(b), a.max(b))).or_default() += 1;
            directed.insert((a, b));
        }
    }
    boundary.retain(|_, c| *c == 1);
    let mut walked = HashSet::new();
    for l in loops {
        assert!(l.closed, "open boundary polyline on a mesh without non-manifold edges: {l:?}");
        let n = l.indices.len();
        let distinct: HashSet<u32> = l.indices.iter().copied().collect();
        assert_eq!(distinct.len(), n, "loop repeats a vertex: {l:?}");
        for i in 0..n {
            let (a, b) = (l.indices[i], l.indices[(i + 1) % n]);
            let key = (a.min(b), a.max(b));
            assert!(boundary.contains_key(&key), "consecutive vertices {a}, {b} do not share a boundary edge");
            assert!(directed.contains(&(a, b)), "boundary edge {a} -> {b} walked against its face");
            assert!(walked.insert(key), "boundary edge {key:?} walked twice");
        }
    }
    assert_eq!(walked.len(), boundary.len(), "some boundary edges are on no loop");
}

// ---------------------------------------------------------------- meshes of known topology

#[test]
fn tetrahedron_report() {
    let r = report(&meshes::tetrahedron());
    assert_good(&r);
    assert_eq!((r.vertices, r.edges, r.faces, r.components), (4, 6, 4, 1));
    assert_eq!((r.euler_characteristic, r.genus, r.boundary_loops), (2, Some(0.0), 0));
    assert!(r.closed);
}

#[test]
fn icosphere_is_a_closed_sphere_at_every_scale() {
    for s in 0..4 {
        for scale in [1e-3, 1.0, 1e3] {
            let m = scaled(&meshes::icosphere(s), scale);
            let r = report(&m);
            assert_good(&r);
            let f = 20 * 4usize.pow(s);
            assert_eq!((r.faces, r.edges, r.referenced_vertices), (f, 3 * f / 2, f / 2 + 2));
            assert_eq!((r.euler_characteristic, r.genus, r.components), (2, Some(0.0), 1));
            assert!(r.closed);
            assert_eq!((r.boundary_edges, r.boundary_loops), (0, 0));
            assert!(mesh::boundary_loops(&m).unwrap().is_empty());
        }
    }
}

#[test]
fn torus_has_genus_one() {
    let m = meshes::torus_mesh(24, 12, 1.0, 0.3);
    let r = report(&m);
    assert_good(&r);
    assert_eq!((r.euler_characteristic, r.genus, r.boundary_loops, r.components), (0, Some(1.0), 0, 1));
    assert!(r.closed);
}

#[test]
fn double_torus_has_genus_two() {
    let r = report(&meshes::double_torus_mesh());
    assert_good(&r);
    assert_eq!((r.euler_characteristic, r.genus, r.components), (-2, Some(2.0), 1));
    assert!(r.closed);
}

#[test]
fn grid_disc_has_one_counter_clockwise_loop() {
    for (nx, ny) in [(1, 1), (5, 3), (12, 12)] {
        let m = meshes::grid_disc(nx, ny);
        let r = report(&m);
        assert_good(&r);
        assert_eq!((r.euler_characteristic, r.genus, r.boundary_loops), (1, Some(0.0), 1));
        assert_eq!(r.boundary_edges, 2 * (nx + ny));
        assert!(!r.closed);
        let loops = mesh::boundary_loops(&m).unwrap();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].indices.len(), 2 * (nx + ny));
        assert_loops_well_ordered(&m, &loops);
        // Shoelace area of the loop: +1 (the unit square, counter-clockwise seen from +z).
        let p: Vec<Point3> = loops[0].indices.iter().map(|&i| m.vertices[i as usize]).collect();
        let area: f64 = (0..p.len()).map(|i| p[i].x * p[(i + 1) % p.len()].y - p[(i + 1) % p.len()].x * p[i].y).sum();
        assert!((0.5 * area - 1.0).abs() < 1e-12, "signed area {}", 0.5 * area);
        // Starts at the tail of the first boundary edge (edge ids ascending): the edge 0-1.
        assert_eq!(&loops[0].indices[..2], &[0, 1]);
    }
}

#[test]
fn grid_with_holes_has_one_loop_per_hole() {
    // Remove two separated interior cells (both triangles) from a 9x9 grid: 3 loops, χ = -1.
    let m = meshes::grid_disc(9, 9);
    let cell = |i: usize, j: usize| 2 * (j * 9 + i);
    let removed: HashSet<usize> = [cell(2, 2), cell(2, 2) + 1, cell(6, 5), cell(6, 5) + 1].into_iter().collect();
    let holed = TriMesh {
        vertices: m.vertices.clone(),
        triangles: m.triangles.iter().enumerate().filter(|(f, _)| !removed.contains(f)).map(|(_, t)| *t).collect(),
    };
    let r = report(&holed);
    assert_good(&r);
    assert_eq!((r.boundary_loops, r.euler_characteristic, r.genus), (3, -1, Some(0.0)));
    let loops = mesh::boundary_loops(&holed).unwrap();
    assert_eq!(loops.iter().map(|l| l.indices.len()).collect::<Vec<_>>(), vec![36, 4, 4]);
    assert_loops_well_ordered(&holed, &loops);
}

// ---------------------------------------------------------------- broken meshes

#[test]
fn flipped_face_is_not_consistently_oriented() {
    let m = meshes::with_flipped_face(&meshes::icosphere(1), 7);
    let r = report(&m);
    assert!(!r.consistently_oriented);
    assert_eq!(r.inconsistently_oriented_edges, 3);
    assert!(r.edge_manifold && r.vertex_manifold && r.closed);
    assert_eq!((r.euler_characteristic, r.genus), (2, Some(0.0)));
}

#[test]
fn duplicate_face_is_counted_and_breaks_edge_manifoldness() {
    let m = meshes::with_duplicate_face(&meshes::icosphere(1), 3);
    let r = report(&m);
    assert_eq!((r.duplicate_faces, r.non_manifold_edges), (1, 3));
    assert!(!r.edge_manifold);
    assert_eq!(r.genus, None);
    // A reversed copy is a duplicate too (same vertex set).
    let mut m = meshes::icosphere(1);
    let [a, b, c] = m.triangles[0];
    m.triangles.push([c, b, a]);
    assert_eq!(report(&m).duplicate_faces, 1);
}

#[test]
fn bowtie_is_not_vertex_manifold() {
    let m = meshes::bowtie();
    let r = report(&m);
    assert!(r.edge_manifold && !r.vertex_manifold && r.consistently_oriented);
    assert_eq!((r.non_manifold_vertices, r.components, r.boundary_loops, r.boundary_edges), (1, 2, 2, 6));
    assert_eq!(r.genus, None);
    let t = MeshTopology::new(&m).unwrap();
    assert_eq!(t.non_manifold_vertices(), vec![0]);
    let loops = t.boundary_loops();
    assert_eq!(loops.len(), 2);
    assert_loops_well_ordered(&m, &loops);
}

#[test]
fn three_faces_on_an_edge_is_not_edge_manifold() {
    let m = meshes::three_faces_on_edge();
    let r = report(&m);
    assert!(!r.edge_manifold);
    assert_eq!((r.non_manifold_edges, r.non_manifold_vertices, r.components), (1, 0, 1));
    assert_eq!(r.genus, None);
    // Every boundary edge is still walked exactly once (cycles and/or open paths).
    let loops = mesh::boundary_loops(&m).unwrap();
    let walked: usize = loops.iter().map(|l| l.indices.len() - usize::from(!l.closed)).sum();
    assert_eq!(walked, r.boundary_edges);
}

#[test]
fn unreferenced_vertex_is_reported_and_ignored_by_euler() {
    let mut m = meshes::icosphere(1);
    m.vertices.push(Point3::new(5.0, 5.0, 5.0));
    let r = report(&m);
    assert_eq!((r.vertices, r.referenced_vertices, r.unreferenced_vertices), (43, 42, 1));
    assert_eq!((r.euler_characteristic, r.genus), (2, Some(0.0)));
    assert!(r.vertex_manifold);
}

#[test]
fn degenerate_faces_by_index_and_by_area() {
    let mut m = meshes::grid_disc(4, 4);
    m.triangles.push([0, 0, 1]); // repeated index
    m.triangles.push([0, 1, 2]); // collinear along y = 0: zero area
    let r = report(&m);
    assert_eq!(r.degenerate_faces, 2);
    // The tolerance is relative to the bounding box: tiny but valid triangles are not degenerate.
    for scale in [1e-3, 1e3] {
        assert_eq!(report(&scaled(&meshes::grid_disc(4, 4), scale)).degenerate_faces, 0);
    }
}

#[test]
fn two_components() {
    let a = meshes::icosphere(1);
    let b = meshes::torus_mesh(12, 6, 1.0, 0.3);
    let offset = a.vertices.len() as u32;
    let mut m = a.clone();
    m.vertices.extend(b.vertices.iter().map(|p| *p + Point3::new(5.0, 0.0, 0.0)));
    m.triangles.extend(b.triangles.iter().map(|t| t.map(|i| i + offset)));
    let r = report(&m);
    assert_good(&r);
    assert_eq!((r.components, r.euler_characteristic), (2, 2));
    // Total genus of the disjoint union: 0 + 1.
    assert_eq!(r.genus, Some(1.0));
    let (n, labels) = MeshTopology::new(&m).unwrap().face_components();
    assert_eq!(n, 2);
    assert!(labels[..a.triangles.len()].iter().all(|&l| l == 0));
    assert!(labels[a.triangles.len()..].iter().all(|&l| l == 1));
}

#[test]
fn bad_indices_and_positions_are_errors_not_panics() {
    let mut m = meshes::tetrahedron();
    m.triangles[2][1] = 9;
    assert_eq!(
        mesh::topology_report(&m).unwrap_err(),
        MeshError::IndexOutOfRange { face: 2, corner: 1, index: 9, vertices: 4 }
    );
    assert!(mesh::boundary_loops(&m).is_err());
    let mut m = meshes::tetrahedron();
    m.vertices[3].x = f64::NEG_INFINITY;
    assert!(matches!(mesh::topology_report(&m), Err(MeshError::NonFiniteVertex { vertex: 3, .. })));
    // Topology itself does not need positions.
    assert!(MeshTopology::new(&m).is_ok());
}

#[test]
fn json_field_names_are_stable() {
    let v = serde_json::to_value(report(&meshes::grid_disc(2, 2))).unwrap();
    let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    for k in [
        "vertices",
        "referenced_vertices",
        "faces",
        "edges",
        "components",
        "boundary_edges",
        "boundary_loops",
        "euler_characteristic",
        "genus",
        "edge_manifold",
        "vertex_manifold",
        "closed",
        "consistently_oriented",
        "degenerate_faces",
        "duplicate_faces",
        "unreferenced_vertices",
        "non_manifold_edges",
        "non_manifold_vertices",
    ] {
        assert!(keys.contains(&k), "missing {k} in {keys:?}");
    }
    assert_eq!(v["genus"], serde_json::json!(0));
}

// ---------------------------------------------------------------- random sub-meshes

/// Removes each face of `m` with probability `p` (seeded).
fn random_subset(m: &TriMesh, p: f64, seed: u64) -> TriMesh {
    let mut rng = Rng::new(seed);
    TriMesh {
        vertices: m.vertices.clone(),
        triangles: m.triangles.iter().filter(|_| rng.uniform() >= p).copied().collect(),
    }
}

#[test]
fn random_sub_meshes_of_an_icosphere_match_brute_force() {
    const SEED: u64 = 0x5EED_ED6E;
    let sphere = meshes::icosphere(2);
    let mut rng = Rng::new(SEED);
    let mut pinched = 0;
    for trial in 0..40 {
        let p = [0.02, 0.1, 0.3, 0.6, 0.9][trial % 5];
        let m = random_subset(&sphere, p, rng.next_u64());
        let r = report(&m);
        let (v, e, f, b, nm) = brute_counts(&m);
        assert_eq!((r.referenced_vertices, r.edges, r.faces, r.boundary_edges, r.non_manifold_edges), (v, e, f, b, nm));
        assert_eq!(r.euler_characteristic, v as i64 - e as i64 + f as i64, "trial {trial}");
        assert_eq!(r.components, brute_components(&m), "trial {trial}");
        assert_eq!(r.unreferenced_vertices, sphere.vertices.len() - v);
        assert!(r.consistently_oriented && r.edge_manifold);
        // A sub-surface of the sphere is planar: genus 0 whenever it is defined.
        if r.vertex_manifold {
            assert_eq!(r.genus, Some(0.0), "trial {trial}: {r:?}");
        } else {
            assert_eq!(r.genus, None);
        }
        // Loops: every boundary edge once, in face direction, as simple closed cycles; as many
        // as the cyclomatic count on a vertex-manifold mesh, never more otherwise.
        let loops = mesh::boundary_loops(&m).unwrap();
        assert_loops_well_ordered(&m, &loops);
        if r.vertex_manifold {
            assert_eq!(loops.len(), r.boundary_loops, "trial {trial}");
        } else {
            assert!(loops.len() <= r.boundary_loops, "trial {trial}");
            pinched += 1;
        }
    }
    assert!(pinched > 0 && pinched < 40, "the trials should cover both cases ({pinched} pinched)");
}

#[test]
fn adjacency_matches_brute_force_on_a_random_sub_mesh() {
    const SEED: u64 = 0xAD_0123;
    let m = random_subset(&meshes::icosphere(2), 0.25, SEED);
    let t = MeshTopology::new(&m).unwrap();
    let adj = t.face_adjacency();
    for (f, tf) in m.triangles.iter().enumerate() {
        let mut expected: Vec<u32> = (0..m.triangles.len())
            .filter(|&g| {
                g != f
                    && (0..3).any(|k| {
                        let (a, b) = (tf[k], tf[(k + 1) % 3]);
                        let tg = &m.triangles[g];
                        (0..3).any(|l| {
                            let (c, d) = (tg[l], tg[(l + 1) % 3]);
                            (a, b) == (c, d) || (a, b) == (d, c)
                        })
                    })
            })
            .map(|g| g as u32)
            .collect();
        expected.sort_unstable();
        assert_eq!(adj.of(f), expected.as_slice(), "face {f}");
        for (k, &e) in t.face_edges(f).iter().enumerate() {
            let uses = t.edge_uses(e as usize);
            assert!(uses.iter().any(|u| u.face as usize == f && u.corner as usize == k));
            assert_eq!(
                t.half_edge(*uses.iter().find(|u| u.face as usize == f && u.corner as usize == k).unwrap()),
                (tf[k], tf[(k + 1) % 3])
            );
        }
    }
    for v in 0..m.vertices.len() {
        let expected: Vec<u32> =
            (0..m.triangles.len()).filter(|&f| m.triangles[f].contains(&(v as u32))).map(|f| f as u32).collect();
        assert_eq!(t.vertex_faces(v), expected.as_slice(), "vertex {v}");
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    const SEED: u64 = 77;
    let m = random_subset(&meshes::icosphere(4), 0.2, SEED);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            let t = MeshTopology::new(&m).unwrap();
            (t.clone(), report(&m), t.boundary_loops(), t.face_adjacency())
        })
    };
    assert_eq!(run(1), run(2));
}

// ---------------------------------------------------------------- size and real data

/// `cargo test -p pointweave --release --test mesh -- --ignored million --nocapture`
#[test]
#[ignore = "1M faces: run in release"]
fn million_faces_timing() {
    let m = meshes::torus_mesh(1000, 500, 1.0, 0.3); // 1,000,000 triangles
    let t0 = std::time::Instant::now();
    let topology = MeshTopology::new(&m).unwrap();
    let t1 = t0.elapsed();
    let r = TopologyReport::from_topology(&topology, &m.vertices).unwrap();
    let t2 = t0.elapsed();
    let loops = topology.boundary_loops();
    let t3 = t0.elapsed();
    println!("1M faces: topology {t1:?}, report total {t2:?}, boundary loops total {t3:?}");
    let t = std::time::Instant::now();
    let _ = topology.face_components();
    println!("  components {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let _ = topology.non_manifold_vertices();
    println!("  non-manifold vertices {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let _ = topology.boundary_loop_count();
    println!("  loop count {:?}", t.elapsed());
    let t = std::time::Instant::now();
    let _ = topology.referenced_vertices();
    println!("  referenced {:?}", t.elapsed());
    assert_eq!((r.genus, r.faces, loops.len()), (Some(1.0), 1_000_000, 0));
    // The same mesh with vertices and faces in random order (no index locality).
    const SEED: u64 = 1_000_000;
    let mut rng = Rng::new(SEED);
    let mut permutation: Vec<u32> = (0..m.vertices.len() as u32).collect();
    rng.shuffle(&mut permutation);
    let mut vertices = m.vertices.clone();
    for (old, &new) in permutation.iter().enumerate() {
        vertices[new as usize] = m.vertices[old];
    }
    let mut triangles: Vec<[u32; 3]> = m.triangles.iter().map(|t| t.map(|i| permutation[i as usize])).collect();
    rng.shuffle(&mut triangles);
    let shuffled = TriMesh { vertices, triangles };
    let t0 = std::time::Instant::now();
    let r2 = mesh::topology_report(&shuffled).unwrap();
    let t1 = t0.elapsed();
    let r3 = mesh::topology_report_welded(&shuffled, mesh::WeldRule::F32).unwrap();
    println!("shuffled: report {t1:?}, welded report total {:?}", t0.elapsed());
    assert_eq!(r2, r);
    assert_eq!(r3, r);
}

/// Reads `name` below `$POINTWEAVE_DATA`, or prints a note and returns `None`.
fn data_mesh(name: &str) -> Option<TriMesh> {
    let Some(dir) = std::env::var_os("POINTWEAVE_DATA") else {
        eprintln!("note: POINTWEAVE_DATA is not set; skipping the real-data test for {name}");
        return None;
    };
    let path = std::path::Path::new(&dir).join(name);
    let data = pointweave::io::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    Some(TriMesh { vertices: data.cloud.positions, triangles: data.triangles })
}

#[test]
#[ignore = "needs POINTWEAVE_DATA"]
fn real_meshes_have_their_catalogued_topology() {
    // (file, boundary loops, genus) from DATASETS.md; these files have no duplicated vertices.
    for (name, loops, genus) in [
        ("bunny/bunny.off", 0, 0.0),
        ("cgal/data/meshes/elephant.off", 0, 3.0),
        ("cgal/data/meshes/pig.off", 7, 0.0),
        ("cgal/data/meshes/head.off", 3, 0.0),
        ("cgal/data/meshes/mushroom.off", 1, 0.0),
        ("cgal/data/meshes/double-torus-example.off", 0, 2.0),
        ("cgal/data/meshes/cheese.off", 0, 133.0),
    ] {
        let Some(m) = data_mesh(name) else { return };
        let r = report(&m);
        assert_eq!((r.boundary_loops, r.genus), (loops, Some(genus)), "{name}: {r:?}");
        assert_eq!(mesh::topology_report_welded(&m, mesh::WeldRule::F32).unwrap(), r, "{name}: nothing to weld");
        let walked = mesh::boundary_loops(&m).unwrap();
        assert_eq!(walked.len(), loops, "{name}");
        assert_loops_well_ordered(&m, &walked);
    }
}

#[test]
#[ignore = "needs POINTWEAVE_DATA"]
fn welding_mirrors_the_reference_on_duplicated_seam_vertices() {
    // oblong-shuffled.off duplicates two seam vertices: a disc as written, a sphere once welded
    // (metrics.py welds); diplodocus.off's two duplicates make two non-manifold edges when welded.
    let Some(m) = data_mesh("cgal/data/meshes/oblong-shuffled.off") else { return };
    let as_written = report(&m);
    assert_eq!((as_written.boundary_loops, as_written.euler_characteristic, as_written.closed), (1, 1, false));
    let welded = mesh::topology_report_welded(&m, mesh::WeldRule::F32).unwrap();
    assert_eq!((welded.welded_duplicate_vertices, welded.euler_characteristic, welded.genus), (2, 2, Some(0.0)));
    assert!(welded.closed && welded.vertices == as_written.vertices);
    let Some(m) = data_mesh("cgal/data/meshes/diplodocus.off") else { return };
    let welded = mesh::topology_report_welded(&m, mesh::WeldRule::F32).unwrap();
    assert_eq!((welded.welded_duplicate_vertices, welded.non_manifold_edges, welded.genus), (2, 2, None));
}

#[test]
fn orient_consistently_undoes_random_flips_and_refuses_a_moebius_strip() {
    let mut rng = pointweave_testkit::Rng::new(0x0e1e_0001);
    for base in [pointweave_testkit::meshes::icosphere(3), pointweave_testkit::meshes::grid_disc(9, 7)] {
        let mut shuffled = base.clone();
        let mut flipped = 0;
        for t in &mut shuffled.triangles {
            if rng.uniform() < 0.3 {
                t.swap(0, 1);
                flipped += 1;
            }
        }
        assert!(!report(&shuffled).consistently_oriented);
        let fixed = mesh::orient_consistently(&shuffled).unwrap();
        assert_eq!(fixed.flipped_faces, flipped, "the majority orientation is kept");
        assert_eq!(
            fixed
                .mesh
                .triangles
                .iter()
                .map(|t| {
                    let mut s = *t;
                    s.sort();
                    s
                })
                .collect::<Vec<_>>(),
            shuffled
                .triangles
                .iter()
                .map(|t| {
                    let mut s = *t;
                    s.sort();
                    s
                })
                .collect::<Vec<_>>()
        );
        let r = report(&fixed.mesh);
        assert!(r.consistently_oriented, "{r:?}");
        // Same orientation as the unshuffled mesh, face for face.
        for (a, b) in fixed.mesh.triangles.iter().zip(&base.triangles) {
            let rot = |t: [u32; 3]| [t, [t[1], t[2], t[0]], [t[2], t[0], t[1]]];
            assert!(rot(*a).contains(b), "{a:?} vs {b:?}");
        }
    }
    // A Möbius strip: a band of 6 quads whose ends are glued with a half twist.
    let n = 6;
    let vertices: Vec<Point3> = (0..n)
        .flat_map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            let h = a / 2.0;
            let c = Point3::new(a.cos(), a.sin(), 0.0);
            let d = Point3::new(a.cos() * h.cos(), a.sin() * h.cos(), h.sin()) * 0.3;
            [c - d, c + d]
        })
        .collect();
    let mut triangles = Vec::new();
    for i in 0..n as u32 {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = if i + 1 < n as u32 { (2 * i + 2, 2 * i + 3) } else { (1, 0) };
        triangles.push([a, c, b]);
        triangles.push([b, c, d]);
    }
    let strip = TriMesh { vertices, triangles };
    assert!(matches!(mesh::orient_consistently(&strip), Err(mesh::MeshError::NonOrientable { .. })));
}
