//! Volumetric snapping (thesis chapter 8) against the oracles of ALGORITHMS.md §8.10: closed
//! manifold output, the genus of the shape, interpolation, points used, no folds, the tracer's
//! memory growing like h⁻², leak detection, determinism, and clear errors on clouds that do not fit.

use pointweave::progress::NoProgress;
use pointweave::reconstruct::{snap, SnapError, SnapParams, SnapResult, VoxelSize};
use pointweave::types::Point3;
use pointweave_testkit::shapes;

fn check_closed(name: &str, points: &[Point3], r: &SnapResult, genus: f64) {
    let t = &r.topology;
    assert!(t.closed && t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{name}: {t:?}");
    assert_eq!(t.components, 1, "{name}");
    assert_eq!(t.genus, Some(genus), "{name}: {t:?}");
    assert_eq!(t.degenerate_faces + t.duplicate_faces, 0, "{name}");
    // Interpolation: the vertices are the input points, unchanged and in order.
    assert_eq!(r.mesh.vertices, points, "{name}");
    let used = r.points_used as f64 / points.len() as f64;
    assert!(used >= 0.99, "{name}: {:.3} of the points used", used);
    assert_eq!(r.folds, 0, "{name}: folds left");
}

#[test]
fn sphere_torus_and_double_torus_give_closed_manifolds_of_their_genus() {
    let cases = [
        ("sphere", shapes::sphere(5000, 1.0, 1), 0.0, 0.0025),
        ("torus", shapes::torus(8000, 1.0, 0.4, 2), 1.0, 0.0022),
        ("double torus", shapes::double_torus(10000, 3), 2.0, 0.0012),
    ];
    for (name, sample, genus, sigma) in cases {
        for (label, s) in [("clean", sample.clone()), ("noisy", shapes::add_noise(&sample, sigma, 9))] {
            let r = snap(&s.points, None, &SnapParams::default(), &NoProgress).unwrap();
            check_closed(&format!("{name} {label}"), &s.points, &r, genus);
            assert_eq!(r.surfaces, 1);
        }
    }
}

#[test]
fn coarser_grids_use_fewer_points_and_the_tracer_grows_like_h_to_the_minus_two() {
    let s = shapes::sphere(6000, 1.0, 4);
    let mut used = Vec::new();
    let mut fit = Vec::new();
    for res in [1.0, 1.5, 2.25] {
        let r = snap(
            &s.points,
            None,
            &SnapParams { voxel: VoxelSize::Spacings(res), ..SnapParams::default() },
            &NoProgress,
        )
        .unwrap();
        check_closed_at(&s.points, &r);
        used.push(r.points_used);
        fit.push((r.voxel_size.ln(), (r.traced_faces as f64).ln()));
    }
    assert!(used[0] > used[1] && used[1] > used[2], "{used:?}");
    // Least-squares slope of log(faces) against log(h).
    let n = fit.len() as f64;
    let (mx, my) = (fit.iter().map(|p| p.0).sum::<f64>() / n, fit.iter().map(|p| p.1).sum::<f64>() / n);
    let slope =
        fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / fit.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    assert!((slope + 2.0).abs() < 0.2, "exponent {slope}");
}

fn check_closed_at(points: &[Point3], r: &SnapResult) {
    let t = &r.topology;
    assert!(t.closed && t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{t:?}");
    assert_eq!(t.genus, Some(0.0));
    assert_eq!(r.mesh.vertices, points);
}

#[test]
fn a_sphere_with_a_hole_is_refused_and_named() {
    let s = shapes::sphere(5000, 1.0, 5);
    // A cap of angular radius 0.35 (about 14 spacings) removed around +z.
    let kept: Vec<Point3> = s.points.iter().copied().filter(|p| p.z < 0.35f64.cos()).collect();
    match snap(&kept, None, &SnapParams::default(), &NoProgress) {
        Err(SnapError::Holes { double_sided, used, .. }) => assert!(double_sided * 20 > used, "{double_sided}/{used}"),
        other => panic!("expected Holes, got {:?}", other.map(|r| r.topology)),
    }
    // The same with a hole of six spacings and no coarsening (a hole of three spacings is bridged by the
    // Delaunay fans of its rim with k = 32 and comes out closed: a known limit, see the module docs).
    let spacing = 0.025;
    let small: Vec<Point3> = s.points.iter().copied().filter(|p| (*p - Point3::Z).length() > 6.0 * spacing).collect();
    let strict = SnapParams { coarsen_on_leak: 0, ..SnapParams::default() };
    let e = snap(&small, None, &strict, &NoProgress).map(|r| r.topology).unwrap_err();
    assert!(matches!(e, SnapError::Holes { .. }), "{e}");
    assert!(e.to_string().contains("--method holes"), "{e}");
}

#[test]
fn two_separate_spheres_give_two_closed_pieces_and_a_nested_one_is_skipped() {
    let a = shapes::sphere(3000, 1.0, 6);
    let b = shapes::translated(&a, Point3::new(3.0, 0.5, 0.0));
    let mut points = a.points.clone();
    points.extend(&b.points);
    let r = snap(&points, None, &SnapParams::default(), &NoProgress).unwrap();
    let t = &r.topology;
    assert!(t.closed && t.edge_manifold && t.vertex_manifold, "{t:?}");
    assert_eq!((t.components, r.surfaces), (2, 2));
    assert_eq!(t.euler_characteristic, 4);
    // A small sphere inside a big one: only the outer surface.
    let inner = shapes::sphere(800, 0.3, 7);
    let mut nested = shapes::sphere(8000, 1.0, 8).points;
    nested.extend(&inner.points);
    let r = snap(&nested, None, &SnapParams::default(), &NoProgress).unwrap();
    assert_eq!((r.topology.components, r.surfaces, r.nested_skipped), (1, 1, 1), "{:?}", r.topology);
}

#[test]
fn the_output_does_not_depend_on_the_thread_count() {
    let s = shapes::torus(4000, 1.0, 0.4, 11);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| snap(&s.points, None, &SnapParams::default(), &NoProgress).unwrap().mesh.triangles)
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(2));
}

#[test]
fn clouds_that_do_not_fit_get_clear_errors() {
    // Too few points for the neighbourhoods.
    let few: Vec<Point3> = shapes::sphere(20, 1.0, 1).points;
    assert!(matches!(snap(&few, None, &SnapParams::default(), &NoProgress), Err(SnapError::Sample(_))));
    // A flat patch encloses nothing: the outside reaches both sides.
    let flat = shapes::plane_patch(3000, 2);
    let e = snap(&flat.points, None, &SnapParams::default(), &NoProgress).map(|r| r.topology).unwrap_err();
    assert!(matches!(e, SnapError::Holes { .. }), "{e}");
    // A voxel far below the spacing is refused before any work, naming the ratio.
    let s = shapes::sphere(2000, 1.0, 3);
    let tiny = SnapParams { voxel: VoxelSize::Spacings(1e-4), ..SnapParams::default() };
    let e = snap(&s.points, None, &tiny, &NoProgress).map(|r| r.topology).unwrap_err();
    assert!(matches!(e, SnapError::TooFine { .. } | SnapError::GridTooLarge { .. }), "{e}");
    // Bad parameters.
    for bad in [VoxelSize::Spacings(0.0), VoxelSize::Absolute(f64::NAN), VoxelSize::Spacings(-1.0)] {
        let p = SnapParams { voxel: bad, ..SnapParams::default() };
        assert!(matches!(snap(&s.points, None, &p, &NoProgress), Err(SnapError::InvalidParameter(_))));
    }
    // NaN coordinates name the point.
    let mut nan = s.points.clone();
    nan[17].y = f64::NAN;
    let e = snap(&nan, None, &SnapParams::default(), &NoProgress).map(|r| r.topology).unwrap_err();
    assert!(e.to_string().contains("17"), "{e}");
}

/// Issue 9's degenerate clouds (disc height fields, so open: snapping must refuse them) and closed
/// variants of them (a sphere with duplicates, at tiny and huge scales, with a UTM-like offset).
#[test]
fn degenerate_clouds_give_a_closed_mesh_or_a_named_error() {
    let mut cases: Vec<(String, Vec<Point3>, &str)> = shapes::degenerate_clouds()
        .into_iter()
        .map(|(name, pts)| {
            let expect = match name {
                "all identical" => "identical",
                "collinear" => "plane",
                "NaN mixed in" => "point 7",
                "10% exact duplicates" | "scale 1e-9" | "scale 1e9" | "UTM-like offset" | "two far-apart clusters" => {
                    "--method holes"
                }
                _ => "too few",
            };
            (name.to_string(), pts, expect)
        })
        .collect();
    let sphere = shapes::sphere(3000, 1.0, 12);
    cases.push(("sphere, 10% duplicates".into(), shapes::with_duplicates(&sphere, 0.1, 3).points, "closed"));
    cases.push(("sphere at 1e-9".into(), shapes::scaled(&sphere, 1e-9).points, "closed"));
    cases.push(("sphere at 1e9".into(), shapes::scaled(&sphere, 1e9).points, "closed"));
    cases.push((
        "sphere at a UTM-like offset".into(),
        shapes::translated(&sphere, Point3::new(5e5, 5e6, 100.0)).points,
        "closed",
    ));
    for (name, pts, expect) in cases {
        match snap(&pts, None, &SnapParams::default(), &NoProgress) {
            Ok(r) => {
                let t = &r.topology;
                assert_eq!(expect, "closed", "{name}: got a mesh {t:?}");
                assert!(t.closed && t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{name}: {t:?}");
                assert_eq!(t.genus, Some(0.0), "{name}");
                assert_eq!(r.mesh.vertices, pts, "{name}");
                // Exact duplicates: never two vertices at one position.
                let mut used: Vec<[u64; 3]> =
                    r.mesh.triangles.iter().flatten().map(|&i| pts[i as usize].to_array().map(f64::to_bits)).collect();
                used.sort_unstable();
                used.dedup();
                assert_eq!(used.len(), t.referenced_vertices, "{name}: a position used twice");
                println!("{name}: ok, {} of {} points, {} triangles", r.points_used, pts.len(), t.faces);
            }
            Err(e) => {
                assert!(e.to_string().contains(expect), "{name}: `{expect}` not in: {e}");
                println!("{name}: {e}");
            }
        }
    }
}

/// The vertex positions of the OFF file at `path`.
fn off_vertices(path: &std::path::Path) -> Vec<Point3> {
    pointweave::io::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).cloud.positions
}

/// A regular sampling (mesh vertices) gets the narrow cover first: the 231 vertices of CGAL's
/// double torus come out genus 2 (with the 32-neighbour fans the two tunnels closed: genus 0),
/// while a random sample keeps the default fans.
#[test]
fn regular_samplings_get_the_narrow_cover_and_keep_their_tunnels() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata");
    let points = off_vertices(&dir.join("double-torus-example.off"));
    let r = snap(&points, None, &SnapParams::default(), &NoProgress).unwrap();
    let t = &r.topology;
    assert!(t.closed && t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{t:?}");
    assert_eq!(t.genus, Some(2.0), "{t:?}");
    assert_eq!((r.fan_neighbours, r.leak_retries), (16, 0));
    assert!(r.sampling_regularity < 2.6, "{}", r.sampling_regularity);
    assert!(r.points_used as f64 >= 0.95 * points.len() as f64, "{} used", r.points_used);
    // Without the narrow first attempt the wide fans bridge the tunnels.
    let wide = snap(&points, None, &SnapParams { narrow_first: false, ..SnapParams::default() }, &NoProgress).unwrap();
    assert_eq!((wide.fan_neighbours, wide.topology.genus), (32, Some(0.0)));
    // A random sample: d8/d1 about 3.2, the default fans, no attempt lost.
    let torus = shapes::torus(6000, 1.0, 0.4, 5);
    let r = snap(&torus.points, None, &SnapParams::default(), &NoProgress).unwrap();
    assert_eq!((r.fan_neighbours, r.leak_retries), (32, 0));
    assert!(r.sampling_regularity > 2.9, "{}", r.sampling_regularity);
    check_closed("random torus", &torus.points, &r, 1.0);
}

/// The vertices of the closed development-set meshes that snapping handles: closed, edge- and
/// vertex-manifold, the reference genus, at least 90% of the points used. Not yet handled (the
/// issue 7 note has the figures): the sparse CAD vertex sets whose cover leaks (anchor, bull,
/// handle, helmet, joint, pinion, pinion_small), elk and man (extra handles), hand and
/// rotor_small (88% and 85% of the points used), 3torus (19 points).
#[test]
#[ignore = "needs POINTWEAVE_DATA"]
fn closed_development_set_vertex_clouds_give_their_genus() {
    let Some(dir) = std::env::var_os("POINTWEAVE_DATA") else {
        eprintln!("note: POINTWEAVE_DATA is not set; skipping");
        return;
    };
    let dir = std::path::Path::new(&dir);
    for (name, genus) in [
        ("cgal/data/meshes/refined_elephant.off", 3.0),
        ("cgal/data/meshes/bunny00.off", 0.0),
        ("cgal/data/meshes/armadillo.off", 0.0),
        ("cgal/data/meshes/diplodocus.off", 0.0),
        ("cgal/data/meshes/fandisk_large.off", 0.0),
        ("cgal/data/meshes/bear.off", 0.0),
        ("cgal/data/meshes/bear_bis.off", 0.0),
        ("cgal/data/meshes/homer.off", 0.0),
        ("cgal/data/meshes/dino.off", 0.0),
        ("cgal/data/meshes/anchor_dense.off", 4.0),
        ("cgal/data/meshes/retinal.off", 0.0),
        ("cgal/data/meshes/knot1.off", 1.0),
        ("cgal/data/meshes/triceratops.off", 0.0),
        ("cgal/data/meshes/elephant.off", 3.0),
        ("cgal/data/meshes/knot.off", 1.0),
        ("cgal/data/meshes/blobby-shuffled.off", 0.0),
        ("cgal/data/meshes/blobby.off", 0.0),
        ("bunny/bunny.off", 0.0),
        ("cgal/data/meshes/ellipe0.003.off", 0.0),
        ("cgal/data/meshes/sphere966.off", 0.0),
        ("cgal/data/meshes/cube-meshed.off", 0.0),
        ("cgal/data/meshes/larger_sphere.off", 0.0),
        ("cgal/data/meshes/double-torus-example.off", 2.0),
        ("cgal/data/meshes/eight.off", 2.0),
    ] {
        let points = off_vertices(&dir.join(name));
        let r = snap(&points, None, &SnapParams::default(), &NoProgress).unwrap_or_else(|e| panic!("{name}: {e}"));
        let t = &r.topology;
        assert!(t.closed && t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{name}: {t:?}");
        assert_eq!(t.genus, Some(genus), "{name}: {t:?}");
        assert_eq!(r.mesh.vertices, points, "{name}");
        let used = r.points_used as f64 / points.len() as f64;
        assert!(used >= 0.9, "{name}: {used:.3} of the points used");
    }
}
