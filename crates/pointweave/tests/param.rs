//! Integration tests of convex combination maps (ALGORITHMS.md §3.3–§3.4, §3.7): the maximum
//! principle, no flipped triangles on disc meshes for positive weights and a circle border,
//! linear reproduction of planar meshes, named errors for points that are not boundary connected
//! and for negative weights, and a component attached at two points collapsing onto a segment.

use pointweave::laplacian::{LaplacianError, Stencils, WeightKind};
use pointweave::linalg::{IterativeParams, SolverChoice};
use pointweave::mesh::{boundary_loops, orient_consistently};
use pointweave::neighbourhood::Neighbourhoods;
use pointweave::param::{
    border_positions, convex_combination_map, flipped_triangles, BorderShape, ConvexMapParams, ParamError, Spacing,
};
use pointweave::{Point3, TriMesh};
use pointweave_testkit::{meshes, Rng};

/// [`meshes::jittered_grid_disc`] (0.3 cells), lifted onto a bump when `curved`.
fn disc(n: usize, seed: u64, curved: bool) -> TriMesh {
    let mut mesh = meshes::jittered_grid_disc(n, 0.3, seed);
    if curved {
        for p in &mut mesh.vertices {
            p.z = 0.4 * (3.0 * p.x).sin() * (2.0 * p.y).cos();
        }
    }
    mesh
}

fn polygon_area(q: &[[f64; 2]]) -> f64 {
    let m = q.len();
    0.5 * (0..m).map(|k| q[k][0] * q[(k + 1) % m][1] - q[(k + 1) % m][0] * q[k][1]).sum::<f64>()
}

fn params(weights: WeightKind) -> ConvexMapParams {
    ConvexMapParams { weights, ..ConvexMapParams::default() }
}

/// §3.7 oracles 1 and 2 on flat and curved disc meshes at three scales: every free image strictly
/// inside the circle, no flipped triangle, and the images' areas summing to the border polygon's.
#[test]
fn positive_weights_on_a_circle_border_give_no_flipped_triangles() {
    for (case, (n, curved, scale)) in [(12, false, 1.0), (20, true, 1e-3), (16, true, 1e3)].into_iter().enumerate() {
        let mut mesh = disc(n, case as u64, curved);
        for p in &mut mesh.vertices {
            *p *= scale;
        }
        let loops = boundary_loops(&mesh).unwrap();
        assert_eq!(loops.len(), 1);
        let boundary = &loops[0].indices;
        let rings = Stencils::mesh_one_rings(&mesh).unwrap();
        for spacing in [Spacing::ChordLength, Spacing::Uniform, Spacing::Centripetal] {
            let positions = border_positions(&mesh.vertices, boundary, BorderShape::Circle, spacing).unwrap();
            let area = polygon_area(&positions);
            assert!(area > 0.0, "border must be counter-clockwise");
            for kind in
                [WeightKind::Uniform, WeightKind::Reciprocal, WeightKind::MeanValue, WeightKind::ShapePreserving]
            {
                let map = convex_combination_map(&mesh.vertices, &rings, boundary, &positions, &params(kind)).unwrap();
                let (flipped, total) = flipped_triangles(&map.uv, &mesh.triangles);
                assert_eq!(flipped, 0, "case {case} {kind:?} {spacing:?}");
                assert!((total - area).abs() < 1e-10 * area, "case {case} {kind:?}: {total} vs {area}");
                let outside = (0..mesh.vertices.len())
                    .filter(|i| !boundary.contains(&(*i as u32)))
                    .filter(|&i| map.uv[i][0].hypot(map.uv[i][1]) >= 1.0)
                    .count();
                assert_eq!(outside, 0, "maximum principle, case {case} {kind:?}");
                assert!(map.solve.relative_residual <= 1e-12);
            }
        }
    }
}

/// §3.7 oracle 6: the direct solvers (Cholesky for the symmetric uniform, reciprocal and
/// cotangent systems, LU for all) and the iterative ones give the same map. The automatic choice
/// is Cholesky exactly for the symmetric weights.
#[test]
fn direct_and_iterative_solvers_agree() {
    let mesh = disc(18, 3, true);
    let boundary = boundary_loops(&mesh).unwrap()[0].indices.clone();
    let rings = Stencils::mesh_one_rings(&mesh).unwrap();
    let positions = border_positions(&mesh.vertices, &boundary, BorderShape::Circle, Spacing::ChordLength).unwrap();
    for kind in WeightKind::ALL {
        let symmetric = matches!(kind, WeightKind::Uniform | WeightKind::Reciprocal | WeightKind::Cotangent);
        let run = |choice: SolverChoice| {
            let mut p = ConvexMapParams { weights: kind, allow_negative_weights: true, ..ConvexMapParams::default() };
            p.solver.choice = choice;
            p.solver.iterative = IterativeParams { tolerance: 1e-13, max_iterations: Some(100_000) };
            convex_combination_map(&mesh.vertices, &rings, &boundary, &positions, &p)
                .unwrap_or_else(|e| panic!("{kind:?} {choice:?}: {e}"))
        };
        let auto = run(SolverChoice::Auto);
        let expected = if symmetric { SolverChoice::Cholesky } else { SolverChoice::Lu };
        assert_eq!(auto.solve.method, expected, "{kind:?}: {}", auto.solve.reason);
        assert!(auto.solve.backward_error < 1e-15, "{kind:?}: {:e}", auto.solve.backward_error);
        let mut others = vec![run(SolverChoice::Lu), run(SolverChoice::Bicgstab), run(SolverChoice::Multigrid)];
        if symmetric {
            others.push(run(SolverChoice::Cholesky));
            others.push(run(SolverChoice::ConjugateGradient));
        }
        for other in &others {
            let diff = auto
                .uv
                .iter()
                .zip(&other.uv)
                .map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs()))
                .fold(0.0f64, f64::max);
            // The border is the unit circle; the systems' condition numbers are below 1e3.
            assert!(diff < 1e-10, "{kind:?} auto vs {:?}: {diff:e}", other.solve.method);
        }
    }
}

/// §3.7 oracle 3: a planar mesh with its boundary fixed at its own positions is reproduced by
/// mean value, shape-preserving and (allowed to be negative) cotangent weights to 1e-10, not by
/// uniform ones.
#[test]
fn planar_meshes_are_reproduced_by_linearly_precise_weights() {
    let mesh = disc(16, 7, false);
    let boundary = boundary_loops(&mesh).unwrap()[0].indices.clone();
    let positions: Vec<[f64; 2]> =
        boundary.iter().map(|&i| [mesh.vertices[i as usize].x, mesh.vertices[i as usize].y]).collect();
    let rings = Stencils::mesh_one_rings(&mesh).unwrap();
    for kind in WeightKind::ALL {
        let p = ConvexMapParams { weights: kind, allow_negative_weights: true, ..ConvexMapParams::default() };
        let map = convex_combination_map(&mesh.vertices, &rings, &boundary, &positions, &p).unwrap();
        let worst = map
            .uv
            .iter()
            .zip(&mesh.vertices)
            .map(|(q, v)| (q[0] - v.x).abs().max((q[1] - v.y).abs()))
            .fold(0.0, f64::max);
        if kind == WeightKind::Uniform || kind == WeightKind::Reciprocal {
            assert!(worst > 1e-4, "{kind:?}: {worst}");
        } else {
            assert!(worst < 1e-10, "{kind:?}: {worst}");
        }
    }
}

/// Unordered stencils of `n` points: row `i` is `rows[i]`.
fn stencils(rows: &[Vec<u32>]) -> Stencils {
    let mut offsets = vec![0];
    let mut indices = Vec::new();
    for r in rows {
        indices.extend(r);
        offsets.push(indices.len());
    }
    let nb = Neighbourhoods { offsets, indices: indices.clone(), distances: vec![1.0; indices.len()] };
    Stencils::from_neighbourhoods(&nb)
}

fn scattered(n: usize, seed: u64) -> Vec<Point3> {
    let mut rng = Rng::new(seed);
    (0..n).map(|_| Point3::new(rng.uniform(), rng.uniform(), 0.1 * rng.uniform())).collect()
}

/// §3.7 oracles 4 and 5. A cluster whose stencils only point into itself is not boundary
/// connected: an error naming its smallest point, not a singular solve. A cluster attached to
/// the rest only through two points maps onto the segment between their images.
#[test]
fn islands_are_errors_and_two_attached_components_collapse_onto_a_segment() {
    // Points 0..4 fixed on a square; 4..10 a chain leaning on the fixed points; 10..14 an island.
    let points = scattered(14, 3);
    let fixed = [0u32, 1, 2, 3];
    let positions = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut rows: Vec<Vec<u32>> = vec![vec![]; 14];
    rows[4] = vec![0, 5, 1];
    rows[5] = vec![4, 6, 2];
    rows[6] = vec![5, 7, 3];
    rows[7] = vec![6, 8, 0];
    rows[8] = vec![7, 9, 1];
    rows[9] = vec![8, 4, 2];
    rows[10] = vec![11, 12];
    rows[11] = vec![10, 13];
    rows[12] = vec![13, 11];
    rows[13] = vec![12, 10];
    let err = convex_combination_map(&points, &stencils(&rows), &fixed, &positions, &params(WeightKind::Uniform))
        .unwrap_err();
    assert_eq!(err, ParamError::NotBoundaryConnected { point: 10, count: 4 });
    // Attach the island to the chain at points 5 and 8 only: it lands on the segment 5–8.
    rows[10] = vec![11, 12, 5];
    rows[13] = vec![12, 10, 8];
    for kind in [WeightKind::Uniform, WeightKind::Reciprocal] {
        let map = convex_combination_map(&points, &stencils(&rows), &fixed, &positions, &params(kind)).unwrap();
        let (a, b) = (map.uv[5], map.uv[8]);
        for c in 10..14 {
            let q = map.uv[c];
            let cross = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
            assert!(cross.abs() < 1e-12, "{kind:?}: point {c} is {cross} off the segment");
        }
    }
}

#[test]
fn negative_weights_and_bad_fixed_data_are_named_errors() {
    // Interior rows shifted by 0.45 cells along x: triangles with obtuse angles opposite the
    // long diagonals, whose cotangent weights are negative.
    let mut mesh = meshes::grid_disc(6, 6);
    for p in &mut mesh.vertices {
        let row = (p.y * 6.0).round() as usize;
        if p.x > 0.0 && p.x < 1.0 && row % 2 == 1 {
            p.x += 0.45 / 6.0;
        }
    }
    let boundary = boundary_loops(&mesh).unwrap()[0].indices.clone();
    let positions = border_positions(&mesh.vertices, &boundary, BorderShape::Circle, Spacing::ChordLength).unwrap();
    let rings = Stencils::mesh_one_rings(&mesh).unwrap();
    let err = convex_combination_map(&mesh.vertices, &rings, &boundary, &positions, &params(WeightKind::Cotangent))
        .unwrap_err();
    assert!(matches!(err, ParamError::NegativeWeights { kind: WeightKind::Cotangent, .. }), "{err}");
    let forced =
        ConvexMapParams { weights: WeightKind::Cotangent, allow_negative_weights: true, ..ConvexMapParams::default() };
    let map = convex_combination_map(&mesh.vertices, &rings, &boundary, &positions, &forced).unwrap();
    assert!(map.negative_weights > 0);
    let p = params(WeightKind::MeanValue);
    assert!(matches!(
        convex_combination_map(&mesh.vertices, &rings, &boundary[1..], &positions, &p),
        Err(ParamError::FixedCount { .. })
    ));
    let mut repeated = boundary.clone();
    repeated[1] = repeated[0];
    assert!(matches!(
        convex_combination_map(&mesh.vertices, &rings, &repeated, &positions, &p),
        Err(ParamError::BadFixed { position: 1, .. })
    ));
}

/// ALGORITHMS.md §3.7 on all 12 real disc meshes of DATASETS.md (oriented consistently first):
/// zero flipped triangles for Tutte,
/// reciprocal, mean value and shape-preserving weights with a chord-length circle border, and the
/// maximum principle. Prints one line per mesh.
#[test]
#[ignore = "needs POINTWEAVE_DATA"]
fn real_disc_meshes_map_without_flipped_triangles() {
    let Some(dir) = std::env::var_os("POINTWEAVE_DATA") else {
        eprintln!("note: POINTWEAVE_DATA is not set; skipping");
        return;
    };
    for name in [
        "cylinder_locally_refined",
        "mushroom",
        "three_peaks",
        "cylinder",
        "poly2x^2+y^2-0.062500",
        "plane",
        "patch-01",
        "mesh_with_border",
        "oblong-shuffled",
        "patch-30",
        "patch-20",
        "nefertiti",
    ] {
        let path = std::path::Path::new(&dir).join(format!("cgal/data/meshes/{name}.off"));
        let data = pointweave::io::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let stored = TriMesh { vertices: data.cloud.positions, triangles: data.triangles };
        // oblong-shuffled stores its faces with random orientations: the mesh one-rings refuse
        // it as it is, and it maps once oriented consistently.
        if name == "oblong-shuffled" {
            assert!(matches!(Stencils::mesh_one_rings(&stored), Err(LaplacianError::InconsistentOrientation { .. })));
        }
        let oriented = orient_consistently(&stored).unwrap();
        let mesh = oriented.mesh;
        let loops = boundary_loops(&mesh).unwrap();
        assert_eq!(loops.len(), 1, "{name}");
        let boundary = &loops[0].indices;
        let rings = Stencils::mesh_one_rings(&mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
        let positions = border_positions(&mesh.vertices, boundary, BorderShape::Circle, Spacing::ChordLength).unwrap();
        let mut line = format!("{name}: {} vertices, {} faces reoriented", mesh.vertices.len(), oriented.flipped_faces);
        for kind in [WeightKind::Uniform, WeightKind::Reciprocal, WeightKind::MeanValue, WeightKind::ShapePreserving] {
            let map = convex_combination_map(&mesh.vertices, &rings, boundary, &positions, &params(kind))
                .unwrap_or_else(|e| panic!("{name} {kind:?}: {e}"));
            // Unreferenced vertices (not in any triangle) are free points without a stencil only
            // if the file has them; the disc meshes do not.
            let (flipped, _) = flipped_triangles(&map.uv, &mesh.triangles);
            assert_eq!(flipped, 0, "{name} {kind:?}");
            let outside = (0..mesh.vertices.len())
                .filter(|i| !boundary.contains(&(*i as u32)) && map.uv[*i][0].hypot(map.uv[*i][1]) >= 1.0)
                .count();
            assert_eq!(outside, 0, "{name} {kind:?}");
            line += &format!(", {}: {} {:.1e}", kind.name(), map.solve.method.name(), map.solve.relative_residual);
        }
        println!("{line}");
    }
}

/// The whole disc pipeline (`param::map_disc_mesh`, what the CLI and the Python package run):
/// a disc with some faces stored reversed maps without flips onto the unit circle, the reversed
/// faces counted; closed meshes, meshes without faces and unreferenced vertices are refused
/// with the reason.
#[test]
fn the_disc_pipeline_orients_maps_and_refuses_what_is_not_a_disc() {
    use pointweave::param::{map_disc_mesh, DiscMapError, DiscMapParams};
    let mut mesh = disc(400, 3, true);
    for f in [3, 10, 50] {
        mesh = meshes::with_flipped_face(&mesh, f);
    }
    let d = map_disc_mesh(&mesh, &DiscMapParams::default()).unwrap();
    assert_eq!(d.flipped_triangles, 0);
    assert_eq!(d.reoriented_faces, 3);
    for &b in &d.boundary {
        let [u, v] = d.map.uv[b as usize];
        assert!((u.hypot(v) - 1.0).abs() < 1e-12, "boundary vertex {b} at radius {}", u.hypot(v));
    }
    assert!(d.distortion.mean_angle_error_degrees > 0.0 && d.distortion.max_log2_area_ratio.is_finite());
    let closed = meshes::icosphere(2);
    assert_eq!(map_disc_mesh(&closed, &DiscMapParams::default()), Err(DiscMapError::LoopCount { loops: 0 }));
    let e = map_disc_mesh(&closed, &DiscMapParams::default()).unwrap_err().to_string();
    assert!(e.contains("cut it open first"), "{e}");
    let none = TriMesh { vertices: mesh.vertices.clone(), triangles: Vec::new() };
    assert_eq!(map_disc_mesh(&none, &DiscMapParams::default()), Err(DiscMapError::NoTriangles));
    let mut extra = mesh.clone();
    extra.vertices.push(Point3::new(9.0, 9.0, 9.0));
    let v = extra.vertices.len() - 1;
    assert_eq!(map_disc_mesh(&extra, &DiscMapParams::default()), Err(DiscMapError::Unreferenced { vertex: v }));
}
