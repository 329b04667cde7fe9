//! Meshless triangulation against its mathematics (ALGORITHMS.md §6.9): disc height fields clean
//! and noisy (a disc: manifold, one boundary loop equal to the detected loop, χ = 1, every point
//! used, no triangle flipped against the normals, close to the true surface), planar
//! reproduction with the border at its own positions (the Delaunay triangulation of the input),
//! solver agreement, and the errors for clouds the method does not fit.

use pointweave::linalg::{SolverChoice, SolverParams};
use pointweave::mesh::MeshTopology;
use pointweave::progress::NoProgress;
use pointweave::reconstruct::{
    delaunay_2d, meshless, MeshlessBorder, MeshlessError, MeshlessParams, MeshlessResult, MeshlessWeights,
    MESHLESS_TOLERANCE,
};
use pointweave::Point3;
use pointweave_testkit::shapes::{self, height_field};

/// The largest coordinate difference between two parameterizations of the same points.
fn max_uv_difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(p, q)| (p[0] - q[0]).abs().max((p[1] - q[1]).abs())).fold(0.0f64, f64::max)
}

/// The triangles as sorted vertex triples, sorted: equal for the same triangulation whatever the
/// order and orientation of its faces.
fn canonical(triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut s: Vec<[u32; 3]> = triangles
        .iter()
        .map(|t| {
            let mut t = *t;
            t.sort_unstable();
            t
        })
        .collect();
    s.sort_unstable();
    s
}

/// Largest vertical distance between the mesh and the height field: sampled on every triangle
/// (mesh → surface) and at the vertices (surface points of the sample, which are the vertices: 0).
/// For a mesh over the graph of `f` the vertical distance bounds the true distance from above.
fn max_vertical_deviation(r: &MeshlessResult) -> f64 {
    let v = &r.triangulation.mesh.vertices;
    let mut worst = 0.0f64;
    for t in &r.triangulation.mesh.triangles {
        let [a, b, c] = t.map(|i| v[i as usize]);
        for (u, w) in [(1.0 / 3.0, 1.0 / 3.0), (0.5, 0.25), (0.25, 0.5), (0.25, 0.25)] {
            let p = a + (b - a) * u + (c - a) * w;
            worst = worst.max((p.z - height_field(p.x, p.y)).abs());
        }
    }
    worst
}

fn assert_disc(r: &MeshlessResult, n: usize, label: &str) {
    let t = &r.triangulation.topology;
    println!(
        "{label}: {} faces, loops {}, χ {}, fallback {}, flipped {}, dropped {}, solver {} (factor nnz {:?}), stages {:?}",
        t.faces,
        t.boundary_loops,
        t.euler_characteristic,
        r.triangulation.fallback_points,
        r.triangulation.flipped_against_normals,
        r.triangulation.dropped.len(),
        r.triangulation.solve.method.name(),
        r.triangulation.solve.factor_nonzeros,
        r.triangulation.stage_seconds
    );
    assert!(t.edge_manifold && t.vertex_manifold, "{label}: not manifold");
    assert!(t.consistently_oriented, "{label}: inconsistent orientation");
    assert_eq!(t.boundary_loops, 1, "{label}: boundary loops");
    assert_eq!(t.euler_characteristic, 1, "{label}: Euler characteristic");
    assert_eq!(t.referenced_vertices, n, "{label}: unused points");
    assert_eq!(t.degenerate_faces + t.duplicate_faces, 0, "{label}: degenerate or duplicate faces");
    assert_eq!(r.triangulation.flipped_against_normals, 0, "{label}: triangles flipped against the normals");
    // The mesh boundary is the outer loop, as a cyclic sequence.
    let topo = MeshTopology::new(&r.triangulation.mesh).unwrap();
    let loops = topo.boundary_loops();
    assert_eq!(loops.len(), 1);
    let got = &loops[0].indices;
    assert_eq!(got.len(), r.triangulation.outer_loop.len(), "{label}: mesh boundary vs outer loop");
    let start = got.iter().position(|&i| i == r.triangulation.outer_loop[0]).expect("loop start on the boundary");
    let m = got.len();
    let forward = (0..m).all(|k| got[(start + k) % m] == r.triangulation.outer_loop[k]);
    let backward = (0..m).all(|k| got[(start + m - k) % m] == r.triangulation.outer_loop[k]);
    assert!(forward || backward, "{label}: mesh boundary is not the outer loop in order");
}

#[test]
fn disc_height_fields_give_a_disc() {
    for (n, sigma_spacings, seed) in [(4000, 0.0, 1), (4000, 0.1, 2), (20000, 0.0, 3)] {
        let clean = shapes::disc_height_field(n, seed);
        let spacing = (std::f64::consts::PI / n as f64).sqrt();
        let sample =
            if sigma_spacings > 0.0 { shapes::add_noise(&clean, sigma_spacings * spacing, seed) } else { clean };
        for (normals, tag) in [(Some(&sample.normals[..]), "given"), (None, "estimated")] {
            let label = format!("n {n} σ {sigma_spacings} {tag}");
            let r = meshless(&sample.points, normals, &MeshlessParams::default(), &NoProgress).unwrap();
            assert_disc(&r, n, &label);
            let dev = max_vertical_deviation(&r);
            // Bounding-box diagonal of the disc height field: about 2√2.
            println!("{label}: max deviation {dev:.2e} ({:.3}% of the diagonal)", 100.0 * dev / 8f64.sqrt());
            assert!(dev <= 0.01 * 8f64.sqrt(), "{label}: deviation {dev}");
        }
    }
}

#[test]
fn every_weight_kind_gives_a_disc() {
    let sample = shapes::disc_height_field(3000, 7);
    for weights in [
        MeshlessWeights::MeanValue,
        MeshlessWeights::ShapePreserving,
        MeshlessWeights::Uniform,
        MeshlessWeights::Reciprocal,
    ] {
        let params = MeshlessParams { weights, ..MeshlessParams::default() };
        let r = meshless(&sample.points, Some(&sample.normals), &params, &NoProgress).unwrap();
        assert_disc(&r, 3000, weights.name());
    }
}

#[test]
fn planar_cloud_with_its_own_border_is_reproduced() {
    // A flat disc: with mean value weights on the projected Delaunay stars and the boundary at
    // its own positions, the map reproduces the points and the mesh is their Delaunay
    // triangulation.
    let flat: Vec<Point3> =
        shapes::disc_height_field(2000, 11).points.iter().map(|p| Point3::new(p.x, p.y, 0.0)).collect();
    let params = MeshlessParams { border: MeshlessBorder::Own, ..MeshlessParams::default() };
    let r = meshless(&flat, None, &params, &NoProgress).unwrap();
    // The own border is the loop's projection in its best-fit plane: a rigid motion of the xy
    // positions (up to a reflection). Compare distances, which a rigid motion keeps.
    let i0 = r.triangulation.outer_loop[0] as usize;
    let mut worst = 0.0f64;
    for (i, p) in flat.iter().enumerate() {
        let d3 = p.distance(flat[i0]);
        let d2 = (r.triangulation.uv[i][0] - r.triangulation.uv[i0][0])
            .hypot(r.triangulation.uv[i][1] - r.triangulation.uv[i0][1]);
        worst = worst.max((d3 - d2).abs());
    }
    assert!(worst < 1e-10, "reproduction error {worst}");
    // The triangulation is the Delaunay triangulation of the input (over the hull of the
    // border, which is the hull of the points for this convex disc).
    let xy: Vec<[f64; 2]> = flat.iter().map(|p| [p.x, p.y]).collect();
    let reference = delaunay_2d(&xy).unwrap();
    assert_eq!(canonical(&r.triangulation.mesh.triangles), canonical(&reference.triangles));
}

#[test]
fn direct_and_iterative_solves_agree() {
    let sample = shapes::disc_height_field(3000, 5);
    let direct = meshless(&sample.points, Some(&sample.normals), &MeshlessParams::default(), &NoProgress).unwrap();
    let mut params = MeshlessParams::default();
    params.solver = SolverParams { choice: SolverChoice::Bicgstab, ..params.solver };
    let iterative = meshless(&sample.points, Some(&sample.normals), &params, &NoProgress).unwrap();
    assert_eq!(iterative.triangulation.solve.method, SolverChoice::Bicgstab);
    let worst = max_uv_difference(&direct.triangulation.uv, &iterative.triangulation.uv);
    println!("direct {} vs BiCGSTAB: max difference {worst:.2e}", direct.triangulation.solve.method.name());
    assert!(worst < 1e-8, "solvers differ by {worst}");
}

#[test]
fn multigrid_and_direct_solves_give_the_same_map_and_triangulation() {
    // Forced multigrid on a small cloud, and the automatic choice on one above
    // MULTIGRID_MIN_UNKNOWNS: the same parameters as LU to well below the spacing, and the
    // same triangles.
    for (n, choice) in [(3000, SolverChoice::Multigrid), (60_000, SolverChoice::Auto)] {
        let sample = shapes::disc_height_field(n, 6);
        let mut lu = MeshlessParams::default();
        lu.solver.choice = SolverChoice::Lu;
        let direct = meshless(&sample.points, Some(&sample.normals), &lu, &NoProgress).unwrap();
        // To round-off (1e-12), and at the pipeline's default stopping rule
        // (MESHLESS_TOLERANCE = 1e-10): parameters within 1e-9, respectively within 1e-5 of the
        // parameter spacing √(π/n) of LU's, and LU's triangles.
        for (tolerance, bound) in [(1e-12, 1e-9), (MESHLESS_TOLERANCE, 1e-5 * (std::f64::consts::PI / n as f64).sqrt())]
        {
            let mut params = MeshlessParams::default();
            params.solver.choice = choice;
            params.solver.iterative.tolerance = tolerance;
            let mg = meshless(&sample.points, Some(&sample.normals), &params, &NoProgress).unwrap();
            let report = &mg.triangulation.solve;
            assert_eq!(report.method, SolverChoice::Multigrid, "n {n}: {}", report.reason);
            assert!(report.iterations.iter().all(|&i| i <= 40), "n {n}: {:?}", report.iterations);
            assert!(report.relative_residual <= tolerance, "n {n}: {}", report.relative_residual);
            let worst = max_uv_difference(&direct.triangulation.uv, &mg.triangulation.uv);
            println!(
                "n {n}, tolerance {tolerance:e}: {:?} iterations, max difference to LU {worst:.2e}",
                report.iterations
            );
            assert!(worst < bound, "n {n}, tolerance {tolerance:e}: multigrid differs from LU by {worst}");
            assert_eq!(
                canonical(&mg.triangulation.mesh.triangles),
                canonical(&direct.triangulation.mesh.triangles),
                "n {n}, tolerance {tolerance:e}"
            );
        }
    }
}

#[test]
fn clouds_that_do_not_fit_are_refused_with_the_reason() {
    // Closed: a sphere has no boundary.
    let sphere = shapes::sphere(3000, 1.0, 3);
    let e = meshless(&sphere.points, None, &MeshlessParams::default(), &NoProgress).unwrap_err();
    assert!(matches!(e, MeshlessError::NoBoundary { .. }), "{e}");
    assert!(e.to_string().contains("disc-like"), "{e}");
    // Two far-apart discs: the second is not connected to the first one's outer boundary.
    let a = shapes::disc_height_field(2000, 4);
    let mut two = a.points.clone();
    two.extend(a.points.iter().map(|p| *p + Point3::new(10.0, 0.0, 0.0)));
    let e = meshless(&two, None, &MeshlessParams::default(), &NoProgress).unwrap_err();
    assert!(matches!(e, MeshlessError::Disconnected { count: 2000, .. }), "{e}");
    assert!(e.to_string().contains("several pieces"), "{e}");
    // Too few points, NaN.
    let e = meshless(&a.points[..10], None, &MeshlessParams::default(), &NoProgress).unwrap_err();
    assert!(e.to_string().contains("too few"), "{e}");
    let mut nan = a.points.clone();
    nan[17].y = f64::NAN;
    let e = meshless(&nan, None, &MeshlessParams::default(), &NoProgress).unwrap_err();
    assert!(e.to_string().contains("point 17"), "{e}");
}

/// Issue 9's degenerate-geometry table, `mesh` column (the holes pipeline, which `pointweave mesh`
/// runs by default): a valid mesh or an error that names the problem.
#[test]
fn degenerate_clouds_give_a_mesh_or_a_named_error() {
    use pointweave::reconstruct::{holes, HolesParams};
    #[derive(Debug)]
    enum Expect {
        /// A manifold disc-like mesh with this many boundary loops, every point used but the
        /// reported duplicates.
        Mesh(usize),
        /// An error whose message contains this.
        Error(&'static str),
    }
    let mut cases: Vec<(&str, Vec<Point3>, Expect)> = shapes::degenerate_clouds()
        .into_iter()
        .map(|(name, pts)| {
            let expect = match name {
                "all identical" => Expect::Error("identical"),
                "collinear" => Expect::Error("plane"),
                "10% exact duplicates" | "scale 1e-9" | "scale 1e9" | "UTM-like offset" => Expect::Mesh(1),
                "two far-apart clusters" => Expect::Error("several pieces"),
                "NaN mixed in" => Expect::Error("point 7"),
                _ => Expect::Error("too few"),
            };
            (name, pts, expect)
        })
        .collect();
    cases.push(("closed (sphere)", shapes::sphere(2000, 1.0, 5).points, Expect::Error("disc-like")));
    for (name, pts, expect) in cases {
        let result = holes(&pts, None, &HolesParams::default(), &NoProgress);
        let outcome = match &result {
            Ok(r) => format!(
                "ok: {} triangles, {} loops, χ {}, {} dropped",
                r.triangulation.mesh.triangles.len(),
                r.triangulation.topology.boundary_loops,
                r.triangulation.topology.euler_characteristic,
                r.triangulation.dropped.len()
            ),
            Err(e) => format!("error: {e}"),
        };
        println!("| {name} | {outcome} |");
        match (expect, result) {
            (Expect::Mesh(loops), Ok(r)) => {
                let t = &r.triangulation.topology;
                assert!(t.edge_manifold && t.vertex_manifold && t.consistently_oriented, "{name}: {outcome}");
                assert_eq!(t.boundary_loops, loops, "{name}");
                assert_eq!(t.referenced_vertices + r.triangulation.dropped.len(), pts.len(), "{name}: {outcome}");
                assert_eq!(t.degenerate_faces, 0, "{name}: degenerate faces");
                // No two vertices of the mesh at one position.
                let mut used: Vec<[u64; 3]> = (0..pts.len())
                    .filter(|&i| !r.triangulation.dropped.contains(&(i as u32)))
                    .map(|i| pts[i].to_array().map(f64::to_bits))
                    .collect();
                let before = used.len();
                used.sort_unstable();
                used.dedup();
                assert_eq!(used.len(), before, "{name}: coincident vertices in the mesh");
            }
            (Expect::Error(needle), Err(e)) => assert!(e.to_string().contains(needle), "{name}: {e}"),
            (expect, _) => panic!("{name}: expected {expect:?}, got {outcome}"),
        }
    }
}
