//! End-to-end tests of the `pointweave` binary: exit codes, one-line errors, JSON reports,
//! atomic outputs and determinism across thread counts.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pointweave_testkit::shapes;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pointweave"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

fn write_xyz(path: &Path, points: &[pointweave::Point3]) {
    let mut s = String::new();
    for p in points {
        s.push_str(&format!("{} {} {}\n", p.x, p.y, p.z));
    }
    std::fs::write(path, s).unwrap();
}

/// Asserts a failure with exit code 1, a single-line message naming `needle`, and no panic trace.
fn assert_input_error(o: &Output, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "expected exit 1, stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "expected one line, got: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(needle), "`{needle}` not in: {err}");
    assert!(!err.contains("panicked") && !err.contains("internal error"), "{err}");
}

/// No file and no temporary file is left in `dir` except `keep`.
fn assert_dir_holds_only(dir: &Path, keep: &[&str]) {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    let mut want: Vec<String> = keep.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want);
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(run(&[]).status.code(), Some(2));
    assert_eq!(run(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(run(&["normals", "in.xyz"]).status.code(), Some(2), "missing -o");
    assert_eq!(run(&["normals", "in.xyz", "-o", "x.ply", "--k", "abc"]).status.code(), Some(2));
    assert_eq!(run(&["--help"]).status.code(), Some(0));
    // Flag combinations that make no sense are usage errors too, reported before any work.
    let bunny = repo_file("testdata/bunny.xyz");
    let b = bunny.to_str().unwrap();
    for extra in [
        &["--orient", "viewpoint"][..],
        &["--orient", "none", "--orient-k", "4"],
        &["--pca-scale", "full", "--max-surface-variation", "0.1"],
        &["--radius=-1"],
        &["-j", "0"],
    ] {
        let mut a = vec!["normals", b, "-o", "/nonexistent-dir/x.ply"];
        a.extend_from_slice(extra);
        let o = run(&a);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{extra:?}: {}", stderr(&o));
    }
}

#[test]
fn info_reports_counts_and_spacing() {
    let o = run(&["info", repo_file("testdata/bunny.off").to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["points"], 1839);
    assert_eq!(r["triangles"], 3674);
    let s = r["average_spacing"].as_f64().unwrap();
    assert!(s > 0.0 && s < r["bounding_box"]["diagonal"].as_f64().unwrap() / 10.0);
}

#[test]
fn check_reports_the_bunny_as_a_closed_genus_0_surface() {
    let o = run(&["check", repo_file("testdata/bunny.off").to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "vertices",
        "faces",
        "edges",
        "components",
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
    ] {
        assert!(r.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(r["euler_characteristic"], 2);
    assert_eq!(r["genus"], 0);
    assert_eq!(r["closed"], true);
    assert_eq!(r["boundary_loops"], 0);
}

#[test]
fn normals_on_a_sphere_point_outward_and_are_deterministic_across_threads() {
    let dir = tempfile::tempdir().unwrap();
    let sample = shapes::sphere(4000, 1.0, 11);
    let input = dir.path().join("sphere.xyz");
    write_xyz(&input, &sample.points);
    let mut outputs = vec![];
    for j in ["1", "2"] {
        let out = dir.path().join(format!("n{j}.ply"));
        let o = run(&["normals", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "-j", j, "--json"]);
        assert!(o.status.success(), "{}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["points"], 4000);
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert!(outputs[0] == outputs[1], "-j 1 and -j 2 outputs differ");
    let data = pointweave::io::read(&dir.path().join("n1.ply")).unwrap();
    let normals = data.cloud.normals.unwrap();
    let outward = normals.iter().zip(&sample.points).filter(|(n, p)| n.dot(**p) > 0.0).count();
    assert_eq!(outward, 4000, "every normal of a clean sphere points outward");
}

#[test]
fn bad_inputs_give_one_line_errors_and_leave_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = |name: &str| d.join(name);
    std::fs::write(p("empty.ply"), b"").unwrap();
    std::fs::write(p("empty.xyz"), b"").unwrap();
    std::fs::write(p("nan.xyz"), b"0 0 0\n1 0 0\nnan 1 0\n0 1 1\n").unwrap();
    std::fs::write(p("words.xyz"), b"0 0 0\n1 zero 0\n").unwrap();
    std::fs::write(
        p("huge.ply"),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0",
    )
    .unwrap();
    std::fs::write(
        p("truncated.ply"),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0\0\0\0\0\0\0\0\0\0\0",
    )
    .unwrap();
    std::fs::write(p("faces.off"), b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n").unwrap();
    std::fs::write(p("lying.off"), b"OFF\n5 0 0\n0 0 0\n1 0 0\n").unwrap();
    std::fs::write(p("unknown.abc"), b"1 2 3\n").unwrap();
    let few: Vec<pointweave::Point3> = (0..5).map(|i| pointweave::Point3::new(i as f64, (i * i) as f64, 0.0)).collect();
    write_xyz(&p("few.xyz"), &few);
    write_xyz(&p("same.xyz"), &vec![pointweave::Point3::new(1.0, 2.0, 3.0); 50]);
    let line: Vec<pointweave::Point3> =
        (0..50).map(|i| pointweave::Point3::new(i as f64, 2.0 * i as f64, 0.0)).collect();
    write_xyz(&p("line.xyz"), &line);
    let before: Vec<String> = {
        let mut v: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    let out = p("out.ply");
    let out_s = out.to_str().unwrap();
    let cases: &[(&str, &str)] = &[
        ("empty.ply", "empty.ply"),
        ("empty.xyz", "empty.xyz"),
        ("nan.xyz", "nan.xyz"),
        ("words.xyz", "line 2"),
        ("huge.ply", "huge.ply"),
        ("truncated.ply", "truncated.ply"),
        ("faces.off", "faces.off"),
        ("lying.off", "lying.off"),
        ("unknown.abc", "unknown file format"),
        ("few.xyz", "k = 16"),
        ("same.xyz", "identical"),
        ("line.xyz", "collinear"),
    ];
    for (file, needle) in cases {
        let o = run(&["normals", p(file).to_str().unwrap(), "-o", out_s]);
        assert_input_error(&o, needle);
    }
    let keep: Vec<&str> = before.iter().map(String::as_str).collect();
    assert_dir_holds_only(d, &keep);
    // Unknown output formats are refused before any work.
    let o = run(&["convert", repo_file("testdata/bunny.xyz").to_str().unwrap(), p("out.abc").to_str().unwrap()]);
    assert_input_error(&o, "unknown file format");
    // A missing input names the file.
    let o = run(&["info", p("missing.ply").to_str().unwrap()]);
    assert_input_error(&o, "missing.ply");
}

#[test]
fn convert_round_trips_through_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let src = repo_file("testdata/bunny.off");
    let original = pointweave::io::read(&src).unwrap();
    for ext in ["ply", "obj", "off"] {
        for ascii in [false, true] {
            let out = dir.path().join(format!("b{ascii}.{ext}"));
            let mut args = vec!["convert", src.to_str().unwrap(), out.to_str().unwrap(), "--quiet"];
            if ascii {
                args.push("--ascii");
            }
            let o = run(&args);
            assert!(o.status.success(), "{ext}: {}", stderr(&o));
            let back = pointweave::io::read(&out).unwrap();
            assert_eq!(back.cloud.positions, original.cloud.positions, "{ext}");
            assert_eq!(back.triangles, original.triangles, "{ext}");
        }
    }
    for ext in ["xyz", "pcd", "las", "laz"] {
        let out = dir.path().join(format!("b.{ext}"));
        let o = run(&["convert", src.to_str().unwrap(), out.to_str().unwrap(), "--quiet"]);
        // Point formats keep the points and say on stderr that the triangles are not written.
        assert!(o.status.success(), "{ext}: {}", stderr(&o));
        let back = pointweave::io::read(&out).unwrap();
        assert_eq!(back.cloud.positions.len(), original.cloud.positions.len(), "{ext}");
        assert!(back.triangles.is_empty());
        assert!(stderr(&o).is_empty(), "--quiet prints nothing");
        for (a, b) in back.cloud.positions.iter().zip(&original.cloud.positions) {
            assert!((*a - *b).abs().max_element() <= 1e-3, "{ext}: {a} vs {b}");
        }
    }
}

#[test]
fn graph_kinds_write_edges_and_report_them() {
    let dir = tempfile::tempdir().unwrap();
    let input = repo_file("testdata/bunny.xyz");
    let input = input.to_str().unwrap();
    let mut edges_of = std::collections::BTreeMap::new();
    for kind in ["knn", "mst", "msg", "gabriel"] {
        let out = dir.path().join(format!("{kind}.ply"));
        let o = run(&["graph", input, "-o", out.to_str().unwrap(), "--kind", kind, "--json", "--quiet"]);
        assert!(o.status.success(), "{kind}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let edges = r["edges"].as_u64().unwrap() as usize;
        assert_eq!(r["kind"], kind);
        assert_eq!(r["components"], 1, "{kind}");
        let back = pointweave::io::read(&out).unwrap();
        assert_eq!(back.edges.len(), edges, "{kind}");
        assert_eq!(back.cloud.len(), 1839);
        edges_of.insert(kind, edges);
    }
    // A tree, a tree plus long cycles, a subgraph of the kNN graph.
    assert_eq!(edges_of["mst"], 1838);
    assert!(edges_of["msg"] > edges_of["mst"]);
    assert!(edges_of["gabriel"] < edges_of["knn"]);
    // The Delaunay cover is written as triangles on the input points.
    let cover = dir.path().join("cover.ply");
    let o = run(&["graph", input, "-o", cover.to_str().unwrap(), "--kind", "delaunay-cover", "--json", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let back = pointweave::io::read(&cover).unwrap();
    assert_eq!(back.triangles.len(), r["triangles"].as_u64().unwrap() as usize);
    assert!(back.triangles.len() > 3000, "{r}");
    let share = r["consistent_share"].as_f64().unwrap();
    assert!(share > 0.5 && share <= 1.0, "{r}");
    // OBJ output and determinism across thread counts.
    let a = dir.path().join("a.obj");
    let b = dir.path().join("b.obj");
    for (path, j) in [(&a, "1"), (&b, "2")] {
        let o = run(&["graph", input, "-o", path.to_str().unwrap(), "--kind", "msg", "-j", j, "--quiet"]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // Usage errors.
    let out = dir.path().join("x.ply");
    let out = out.to_str().unwrap();
    assert_eq!(run(&["graph", input, "-o", out, "--kind", "knn", "--min-cycle", "5"]).status.code(), Some(2));
    assert_eq!(run(&["graph", input, "-o", out, "--kind", "msg", "--min-cycle", "2"]).status.code(), Some(2));
    assert_eq!(run(&["graph", input, "-o", out]).status.code(), Some(2), "missing --kind");
}

#[test]
fn param_maps_a_disc_mesh_without_flips_and_refuses_other_topologies() {
    let dir = tempfile::tempdir().unwrap();
    let mut mesh = pointweave_testkit::meshes::grid_disc(10, 10);
    // A bump that vanishes on the boundary: the boundary stays the unit square with even
    // spacing, so the square border's corners land on the grid's corners (no dividing edge on a
    // side of the square).
    for p in &mut mesh.vertices {
        p.z = 5.0 * p.x * (1.0 - p.x) * p.y * (1.0 - p.y);
    }
    let input = dir.path().join("disc.off");
    let data = pointweave::io::Dataset {
        cloud: pointweave::PointCloud::from_positions(mesh.vertices.clone()),
        triangles: mesh.triangles.clone(),
        ..Default::default()
    };
    pointweave::io::write(&input, &data, &pointweave::io::WriteOptions::default()).unwrap();
    let input = input.to_str().unwrap();
    for (weights, border, ext) in
        [("tutte", "circle", "obj"), ("mean-value", "square", "ply"), ("shape-preserving", "circle", "ply")]
    {
        let out = dir.path().join(format!("{weights}.{ext}"));
        let o = run(&["param", input, "-o", out.to_str().unwrap(), "--weights", weights, "--border", border, "--json"]);
        assert!(o.status.success(), "{weights}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["flipped_triangles"], 0, "{weights}");
        assert_eq!(r["boundary_vertices"], 40);
        assert!(r["solver"]["relative_residual"].as_f64().unwrap() <= 1e-12);
        let back = pointweave::io::read(&out).unwrap();
        let uv = back.texcoords.expect("texture coordinates written");
        let (flipped, _) = pointweave::param::flipped_triangles(&uv, &back.triangles);
        assert_eq!(flipped, 0, "{weights} read back");
    }
    // A closed mesh, a point cloud, and cotangent weights that go negative: one-line errors, no output.
    let out = dir.path().join("no.obj");
    let out = out.to_str().unwrap();
    assert_input_error(
        &run(&["param", repo_file("testdata/bunny.off").to_str().unwrap(), "-o", out]),
        "0 boundary loops",
    );
    assert_input_error(&run(&["param", repo_file("testdata/bunny.xyz").to_str().unwrap(), "-o", out]), "no triangles");
    assert_eq!(run(&["param", input, "-o", out, "--weights", "harmonic"]).status.code(), Some(2));
    assert_dir_holds_only(dir.path(), &["disc.off", "tutte.obj", "mean-value.ply", "shape-preserving.ply"]);
}

#[test]
fn curve_orders_a_shuffled_noisy_spiral_and_refuses_closed_curves() {
    let dir = tempfile::tempdir().unwrap();
    let sample = pointweave_testkit::curves::fermat_spiral(2500, 6.0 * std::f64::consts::PI, 0.25, 3);
    let mut perm: Vec<u32> = (0..2500).collect();
    pointweave_testkit::Rng::new(4).shuffle(&mut perm);
    let shuffled: Vec<pointweave::Point3> = perm.iter().map(|&i| sample.points[i as usize]).collect();
    let input = dir.path().join("spiral.xyz");
    let data = pointweave::io::Dataset::from_cloud(pointweave::PointCloud::from_positions(shuffled));
    pointweave::io::write(&input, &data, &pointweave::io::WriteOptions::default()).unwrap();
    let input = input.to_str().unwrap();
    let out = dir.path().join("spiral.obj");
    let o = run(&["curve", input, "-o", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["points"], 2500);
    assert_eq!(r["suspect_jump"], false);
    let back = pointweave::io::read(&out).unwrap();
    assert_eq!(back.cloud.positions.len(), 2500, "the input points, in input order");
    assert_eq!(back.polylines.len(), 1);
    let truth: Vec<u32> = back.polylines[0].indices.iter().map(|&i| perm[i as usize]).collect();
    assert_eq!(pointweave_testkit::curves::kendall_tau_to_identity(&truth), 1.0);
    // Given ends: the polyline runs from the first to the second.
    let ends = format!("{},{}", back.polylines[0].indices[2499], back.polylines[0].indices[0]);
    let o = run(&["curve", input, "-o", out.to_str().unwrap(), "--ends", &ends, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let back2 = pointweave::io::read(&out).unwrap();
    let reversed: Vec<u32> = back.polylines[0].indices.iter().rev().copied().collect();
    assert_eq!(back2.polylines[0].indices, reversed);
    // A closed curve and bad --ends: one-line errors, no output.
    let circle: Vec<pointweave::Point3> = (0..400)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 400.0;
            pointweave::Point3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let closed = dir.path().join("circle.xyz");
    let data = pointweave::io::Dataset::from_cloud(pointweave::PointCloud::from_positions(circle));
    pointweave::io::write(&closed, &data, &pointweave::io::WriteOptions::default()).unwrap();
    let no = dir.path().join("no.obj");
    let no = no.to_str().unwrap();
    assert_input_error(&run(&["curve", closed.to_str().unwrap(), "-o", no]), "closed curve");
    assert_input_error(&run(&["curve", input, "-o", no, "--ends", "1,1"]), "bad end points");
    assert_eq!(run(&["curve", input, "-o", no, "--ends", "1"]).status.code(), Some(2));
    assert_dir_holds_only(dir.path(), &["spiral.xyz", "spiral.obj", "circle.xyz"]);
}

#[test]
fn boundary_writes_loops_as_obj_ply_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let holes = [([0.45, 0.0], 0.13), ([-0.45, 0.05], 0.14)];
    let s = shapes::disc_with_holes(20_000, &holes, 7);
    let input = dir.path().join("disc.xyz");
    write_xyz(&input, &s.points);
    let input = input.to_str().unwrap();
    let json_out = dir.path().join("loops.json");
    let o = run(&["boundary", input, "-o", json_out.to_str().unwrap(), "--json", "-j", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["closed_loops"], 3, "{r}");
    assert_eq!(r["open_chains"], 0);
    let file: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json_out).unwrap()).unwrap();
    let loops = file["loops"].as_array().unwrap();
    assert_eq!(loops[0]["kind"], "outer");
    assert!(loops[1..].iter().all(|l| l["kind"] == "hole" && l["closed"] == true));
    // OBJ: the input points and one closed polyline per loop; PLY: the loops' edges.
    let obj = dir.path().join("loops.obj");
    let o = run(&["boundary", input, "-o", obj.to_str().unwrap(), "-j", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let back = pointweave::io::read(&obj).unwrap();
    assert_eq!(back.cloud.positions.len(), s.points.len());
    assert_eq!(back.polylines.len(), 3);
    assert!(back.polylines.iter().all(|p| p.closed));
    let first: Vec<u32> = loops[0]["indices"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as u32).collect();
    assert_eq!(back.polylines[0].indices, first, "same loops for 1 and 2 threads");
    let ply = dir.path().join("loops.ply");
    assert!(run(&["boundary", input, "-o", ply.to_str().unwrap()]).status.success());
    let edges = pointweave::io::read(&ply).unwrap().edges.len();
    let total: usize = loops.iter().map(|l| l["indices"].as_array().unwrap().len()).sum();
    assert_eq!(edges, total, "a closed loop of m points has m edges");
    // Points only: the detected points as a cloud; loops in a point format are refused.
    let pts = dir.path().join("b.xyz");
    assert!(run(&["boundary", input, "-o", pts.to_str().unwrap(), "--points-only"]).status.success());
    assert!(!pointweave::io::read(&pts).unwrap().cloud.positions.is_empty());
    let o = run(&["boundary", input, "-o", dir.path().join("l.xyz").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let tiny = dir.path().join("tiny.xyz");
    write_xyz(&tiny, &s.points[..5]);
    assert_input_error(
        &run(&["boundary", tiny.to_str().unwrap(), "-o", dir.path().join("t.obj").to_str().unwrap()]),
        "needs more than",
    );
}

#[test]
fn mesh_triangulates_the_sample_and_keeps_holes_open() {
    let dir = tempfile::tempdir().unwrap();
    // The README's sample: one boundary loop, every point used, the same bytes for 1 and 2 threads.
    let sample = repo_file("testdata/mesh_with_border.xyz");
    let (one, two) = (dir.path().join("one.ply"), dir.path().join("two.ply"));
    let o = run(&["mesh", sample.to_str().unwrap(), "-o", one.to_str().unwrap(), "--json", "-j", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (r["method"].as_str(), r["points"].as_u64(), r["points_used"].as_u64()),
        (Some("meshless"), Some(548), Some(548))
    );
    let t = &r["topology"];
    assert_eq!((t["boundary_loops"].as_u64(), t["euler_characteristic"].as_i64()), (Some(1), Some(1)), "{t}");
    assert!(t["edge_manifold"] == true && t["vertex_manifold"] == true && t["consistently_oriented"] == true);
    assert!(run(&["mesh", sample.to_str().unwrap(), "-o", two.to_str().unwrap(), "-j", "2"]).status.success());
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap(), "output depends on the thread count");
    let back = pointweave::io::read(&one).unwrap();
    assert_eq!(back.cloud.positions.len(), 548);
    assert_eq!(back.triangles.len() as u64, t["faces"].as_u64().unwrap());
    // A disc with two holes: auto keeps them open (3 loops, χ = −1); meshless fills them.
    let holes = [([0.45, 0.0], 0.13), ([-0.45, 0.05], 0.14)];
    let s = shapes::disc_with_holes(20_000, &holes, 7);
    let input = dir.path().join("disc.xyz");
    write_xyz(&input, &s.points);
    let out = dir.path().join("disc.obj");
    let o = run(&["mesh", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["method"], "holes");
    assert_eq!(
        (r["topology"]["boundary_loops"].as_u64(), r["topology"]["euler_characteristic"].as_i64()),
        (Some(3), Some(-1))
    );
    assert_eq!(r["points_used"].as_u64(), Some(s.points.len() as u64));
    let o = run(&["mesh", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--method", "meshless", "--json"]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!((r["holes_ignored"].as_u64(), r["topology"]["boundary_loops"].as_u64()), (Some(2), Some(1)));
}

#[test]
fn mesh_refuses_clouds_that_do_not_fit_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let sphere = dir.path().join("sphere.xyz");
    write_xyz(&sphere, &shapes::sphere(3000, 1.0, 5).points);
    let out = dir.path().join("out.ply");
    assert_input_error(
        &run(&["mesh", sphere.to_str().unwrap(), "-o", out.to_str().unwrap(), "--method", "meshless"]),
        "disc-like",
    );
    let flat = dir.path().join("flat.xyz");
    write_xyz(&flat, &shapes::plane_patch(2000, 5).points);
    assert_input_error(
        &run(&["mesh", flat.to_str().unwrap(), "-o", out.to_str().unwrap(), "--method", "snap"]),
        "--method holes",
    );
    let tiny = dir.path().join("tiny.xyz");
    write_xyz(&tiny, &shapes::sphere(5, 1.0, 5).points);
    assert_input_error(&run(&["mesh", tiny.to_str().unwrap(), "-o", out.to_str().unwrap()]), "too few");
    assert_dir_holds_only(dir.path(), &["sphere.xyz", "tiny.xyz", "flat.xyz"]);
}

#[test]
fn mesh_auto_snaps_a_closed_cloud_into_a_closed_manifold() {
    let dir = tempfile::tempdir().unwrap();
    let torus = dir.path().join("torus.xyz");
    write_xyz(&torus, &shapes::torus(5000, 1.0, 0.4, 5).points);
    let out = dir.path().join("torus.ply");
    let o = run(&["mesh", torus.to_str().unwrap(), "-o", out.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["method"], "snap");
    let t = &r["topology"];
    assert_eq!(
        (t["closed"].as_bool(), t["edge_manifold"].as_bool(), t["vertex_manifold"].as_bool()),
        (Some(true), Some(true), Some(true))
    );
    assert_eq!(t["genus"], 1);
    assert_eq!(r["folds"], 0);
    assert!(r["points_used"].as_u64().unwrap() >= 4750, "{r}");
    for key in ["voxel_size", "tracer_bytes", "traced_faces", "stages", "peak_memory_bytes"] {
        assert!(!r[key].is_null(), "{key}");
    }
    // The written mesh: every input point a vertex, in order, the triangles on them.
    let back = pointweave::io::read(&out).unwrap();
    assert_eq!(back.cloud.positions.len(), 5000);
    assert_eq!(back.triangles.len() as u64, t["faces"].as_u64().unwrap());
    // A coarser grid uses fewer points.
    let o = run(&[
        "mesh",
        torus.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--method",
        "snap",
        "--resolution",
        "2",
        "--json",
    ]);
    let coarse: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(coarse["points_used"].as_u64() < r["points_used"].as_u64(), "{coarse}");
}

#[test]
fn a_decoder_panic_caught_by_the_reader_prints_one_line_and_no_internal_error() {
    // The `laz` crate panics on this fuzz finding; the reader turns it into an error, and the
    // panic hook must not print an "internal error" line for it.
    let o = run(&["info", repo_file("testdata/fuzz/laz-no-laszip-items.laz").to_str().unwrap()]);
    assert_input_error(&o, "corrupt data");
}

/// Issue 9, determinism: every command that writes a file writes the same bytes with 1 and 2
/// threads, and again on a repeated run.
#[test]
fn every_command_writes_the_same_bytes_for_any_thread_count_and_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let holes = [([0.45, 0.0], 0.13), ([-0.45, 0.05], 0.14)];
    write_xyz(&dir.path().join("disc.xyz"), &shapes::disc_with_holes(6000, &holes, 3).points);
    write_xyz(&dir.path().join("sphere.xyz"), &shapes::sphere(3000, 1.0, 4).points);
    let spiral = pointweave_testkit::curves::fermat_spiral(2500, 6.0 * std::f64::consts::PI, 0.25, 3);
    write_xyz(&dir.path().join("spiral.xyz"), &spiral.points);
    let disc_mesh = repo_file("testdata/patch-20.off").to_str().unwrap().to_string();
    let bunny = repo_file("testdata/bunny.off").to_str().unwrap().to_string();
    write_xyz(&dir.path().join("noisy.xyz"), &shapes::add_noise(&shapes::sphere(3000, 1.0, 5), 0.01, 6).points);
    let signal: String =
        (0..500).map(|i| format!("{}\n", (i as f64 / 40.0).sin() + 0.1 * ((i * 7919) % 13) as f64 / 13.0)).collect();
    std::fs::write(dir.path().join("signal.csv"), signal).unwrap();
    let cases: Vec<(&str, Vec<String>, &str)> = vec![
        ("convert", vec![bunny.clone()], "ply"),
        ("normals", vec![d("sphere.xyz")], "ply"),
        ("graph-knn", vec![d("sphere.xyz"), "--kind".into(), "knn".into()], "ply"),
        ("graph-mst", vec![d("sphere.xyz"), "--kind".into(), "mst".into()], "ply"),
        ("graph-msg", vec![d("sphere.xyz"), "--kind".into(), "msg".into()], "ply"),
        ("graph-gabriel", vec![d("sphere.xyz"), "--kind".into(), "gabriel".into()], "ply"),
        ("graph-cover", vec![d("sphere.xyz"), "--kind".into(), "delaunay-cover".into()], "ply"),
        ("param", vec![disc_mesh.clone()], "obj"),
        ("curve", vec![d("spiral.xyz")], "obj"),
        ("boundary", vec![d("disc.xyz")], "json"),
        ("boundary-obj", vec![d("disc.xyz")], "obj"),
        ("mesh-meshless", vec![d("disc.xyz"), "--method".into(), "meshless".into()], "ply"),
        ("mesh-holes", vec![d("disc.xyz"), "--method".into(), "holes".into()], "ply"),
        ("mesh-snap", vec![d("sphere.xyz"), "--method".into(), "snap".into()], "ply"),
        ("smooth-cloud", vec![d("noisy.xyz")], "ply"),
        ("smooth-cholesky", vec![d("noisy.xyz"), "--solver".into(), "cholesky".into()], "ply"),
        ("smooth-feature", vec![d("noisy.xyz"), "--laplacian".into(), "feature".into()], "ply"),
        ("smooth-delaunay", vec![d("noisy.xyz"), "--stencil".into(), "delaunay".into()], "ply"),
        ("smooth-mesh", vec![bunny.clone(), "--sigma".into(), "0.001".into()], "off"),
        ("smooth-signal", vec![d("signal.csv")], "csv"),
        ("smooth-maxdev", vec![d("noisy.xyz"), "--max-deviation".into(), "0.01".into()], "xyz"),
        ("average", vec![d("noisy.xyz"), d("sphere.xyz")], "ply"),
        ("average-paired", vec![d("noisy.xyz"), d("sphere.xyz"), "--paired".into()], "ply"),
        ("render", vec![bunny.clone(), "--shading".into(), "smooth".into(), "--size".into(), "200x150".into()], "png"),
        ("render-cloud", vec![d("disc.xyz"), "--view".into(), "top".into(), "--size".into(), "200x150".into()], "png"),
    ];
    for (name, args, ext) in cases {
        let command = name.split('-').next().unwrap();
        let mut outputs = Vec::new();
        for (run_no, j) in ["1", "2", "2"].iter().enumerate() {
            let out = d(&format!("{name}.{run_no}.{ext}"));
            let mut a: Vec<&str> = vec![command];
            if command == "convert" {
                a.push(&args[0]);
                a.push(&out);
            } else {
                a.extend(args.iter().map(String::as_str));
                a.extend(["-o", &out]);
            }
            a.extend(["-j", j, "--quiet"]);
            let o = run(&a);
            assert!(o.status.success(), "{name}: {}", stderr(&o));
            outputs.push(std::fs::read(&out).unwrap());
        }
        assert_eq!(outputs[0], outputs[1], "{name}: -j 1 and -j 2 differ");
        assert_eq!(outputs[1], outputs[2], "{name}: two runs differ");
    }
}

/// `render`: a PNG of the requested size for a mesh, a cloud with its boundary loops (JSON of
/// `boundary`) and curves; a non-PNG output name is a usage error; a broken overlay is refused
/// without touching an existing image.
#[test]
fn render_writes_pngs_and_refuses_what_it_cannot_draw() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let cloud = repo_file("testdata/mesh_with_border.xyz").to_str().unwrap().to_string();
    assert!(run(&["boundary", &cloud, "-o", &p("loops.json"), "-q"]).status.success());
    assert!(run(&["boundary", &cloud, "-o", &p("loops.obj"), "-q"]).status.success());
    for (input, extra) in [
        (repo_file("testdata/bunny.off").to_str().unwrap().to_string(), vec!["--view", "front", "--wireframe"]),
        (cloud.clone(), vec!["--loops", "LOOPS_JSON", "--view", "top"]),
        (cloud.clone(), vec!["--loops", "LOOPS_OBJ", "--point-size", "2"]),
        (p("loops.obj"), vec![]),
    ] {
        let out = p("img.png");
        let (lj, lo) = (p("loops.json"), p("loops.obj"));
        let mut a = vec!["render", input.as_str(), "-o", out.as_str(), "--size", "300x200", "--json"];
        a.extend(extra.iter().map(|&x| match x {
            "LOOPS_JSON" => lj.as_str(),
            "LOOPS_OBJ" => lo.as_str(),
            other => other,
        }));
        let o = run(&a);
        assert!(o.status.success(), "{a:?}: {}", stderr(&o));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!((report["width"].as_u64(), report["height"].as_u64()), (Some(300), Some(200)));
        assert!(report["drawn"]["covered_fraction"].as_f64().unwrap() > 0.01, "{report}");
        let bytes = std::fs::read(&out).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        if a.contains(&"LOOPS_JSON") || extra.contains(&"LOOPS_JSON") {
            assert!(report["drawn"]["segments"].as_u64().unwrap() > 10, "{report}");
        }
    }
    let o = run(&["render", &cloud, "-o", &p("img.jpg")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    std::fs::write(p("keep.png"), b"old image").unwrap();
    std::fs::write(p("bad.json"), b"{\"loops\": [{\"indices\": [0, -1]}]}").unwrap();
    let o = run(&["render", &cloud, "-o", &p("keep.png"), "--loops", &p("bad.json")]);
    assert_input_error(&o, "loop 0 has an index that is not a point index");
    let o = run(&["render", &cloud, "-o", &p("keep.png"), "--loops", &p("loops.json"), "--size", "0x10"]);
    assert_input_error(&o, "width and height must be 1 to 16384");
    assert_eq!(std::fs::read(p("keep.png")).unwrap(), b"old image");
}

/// Issue 9: Ctrl-C (SIGINT) stops a long run at once with exit code 130, leaves no temporary
/// file, and does not touch an existing output.
#[test]
fn sigint_stops_a_long_run_and_leaves_the_existing_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("big.xyz");
    write_xyz(&input, &shapes::disc_height_field(400_000, 9).points);
    let out = dir.path().join("out.ply");
    std::fs::write(&out, b"the previous result").unwrap();
    let child = bin()
        .args(["mesh", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "-j", "2"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let started = std::time::Instant::now();
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let waited = started.elapsed().as_secs_f64();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    assert!(waited < 2.0, "took {waited} s to stop");
    assert_eq!(std::fs::read(&out).unwrap(), b"the previous result");
    assert_dir_holds_only(dir.path(), &["big.xyz", "out.ply"]);
}

/// Issue 8: `smooth` on each input kind, with its budgets, reports and refusals.
#[test]
fn smooth_meets_its_budgets_on_every_input_kind() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let json = |o: &Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", stderr(o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    // A noisy sphere: σ given and estimated; the radial error drops, SSE meets its target.
    let truth = shapes::sphere(6000, 1.0, 8);
    let noisy = shapes::add_noise(&truth, 0.005, 9);
    write_xyz(&dir.path().join("noisy.xyz"), &noisy.points);
    let rms = |path: &str| {
        let c = pointweave::io::read(Path::new(path)).unwrap().cloud.positions;
        (c.iter().map(|p| (p.length() - 1.0).powi(2)).sum::<f64>() / c.len() as f64).sqrt()
    };
    let before = rms(&d("noisy.xyz"));
    for sigma in ["0.005", "auto"] {
        let r = json(&run(&["smooth", &d("noisy.xyz"), "-o", &d("out.ply"), "--sigma", sigma, "--json"]));
        assert_eq!(r["kind"], "point cloud");
        assert_eq!(r["target_met"], true);
        // A noise level budgets the normal part of the deviation.
        assert_eq!(r["deviation"], "normal");
        let (sse, target) = (r["normal_sse"].as_f64().unwrap(), r["target_sse"].as_f64().unwrap());
        assert!((sse / target - 1.0).abs() <= 1e-3, "σ {sigma}: SSE {sse} vs {target}");
        assert!(rms(&d("out.ply")) < 0.6 * before, "σ {sigma}");
        assert_eq!(r["sigma"]["estimated"], sigma == "auto");
        for key in ["lambda", "max_deviation", "roughness_before", "roughness_after", "solver", "solves", "stages"] {
            assert!(!r[key].is_null(), "{key} missing: {r}");
        }
    }
    // Max deviation: every point within E of its input.
    let r = json(&run(&["smooth", &d("noisy.xyz"), "-o", &d("maxdev.xyz"), "--max-deviation", "0.004", "--json"]));
    let out = pointweave::io::read(Path::new(&d("maxdev.xyz"))).unwrap().cloud.positions;
    let worst = out.iter().zip(&noisy.points).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
    assert!(worst <= 0.004 * (1.0 + 1e-6), "max deviation {worst}");
    assert!(r["max_deviation"].as_f64().unwrap() <= 0.004 * (1.0 + 1e-6));
    // λ = ∞ on a closed cloud: its centroid.
    let r = json(&run(&["smooth", &d("noisy.xyz"), "-o", &d("inf.xyz"), "--lambda", "inf", "--json"]));
    assert_eq!(r["lambda"], "inf");
    let out = pointweave::io::read(Path::new(&d("inf.xyz"))).unwrap().cloud.positions;
    assert!(out.windows(2).all(|w| w[0] == w[1]));
    // A mesh keeps its faces; the bunny with its boundary fixed keeps those vertices.
    let bunny = repo_file("testdata/patch-20.off");
    let input = pointweave::io::read(&bunny).unwrap();
    let r = json(&run(&[
        "smooth",
        bunny.to_str().unwrap(),
        "-o",
        &d("mesh.off"),
        "--lambda",
        "5",
        "--fixed-boundary",
        "--json",
    ]));
    assert_eq!((r["kind"].as_str(), r["weights"].as_str()), (Some("mesh"), Some("mean-value")));
    let out = pointweave::io::read(Path::new(&d("mesh.off"))).unwrap();
    assert_eq!(out.triangles, input.triangles);
    let mesh = pointweave::TriMesh { vertices: input.cloud.positions.clone(), triangles: input.triangles.clone() };
    let boundary: Vec<u32> =
        pointweave::mesh::boundary_loops(&mesh).unwrap().into_iter().flat_map(|l| l.indices).collect();
    assert!(!boundary.is_empty() && r["fixed"].as_u64() == Some(boundary.len() as u64));
    for &v in &boundary {
        assert_eq!(out.cloud.positions[v as usize], input.cloud.positions[v as usize]);
    }
    assert!(out.cloud.positions.iter().zip(&input.cloud.positions).any(|(a, b)| a != b));
    // Polylines: a noisy planar zigzag-free curve stays in its plane, keeps its polyline.
    let mut obj = String::new();
    for i in 0..200 {
        let t = i as f64 / 199.0 * 3.0;
        let noise = 0.002 * (((i * 7919) % 17) as f64 / 17.0 - 0.5);
        obj.push_str(&format!("v {} {} 0.5\n", t, t.sin() + noise));
    }
    obj.push_str(&format!("l {}\n", (1..=200).map(|i| i.to_string()).collect::<Vec<_>>().join(" ")));
    std::fs::write(dir.path().join("curve.obj"), obj).unwrap();
    let r = json(&run(&["smooth", &d("curve.obj"), "-o", &d("curve.out.obj"), "--sigma", "0.0006", "--json"]));
    assert_eq!((r["kind"].as_str(), r["dimensions"].as_u64()), (Some("curves"), Some(2)));
    let out = pointweave::io::read(Path::new(&d("curve.out.obj"))).unwrap();
    assert_eq!(out.polylines.len(), 1);
    assert!(out.cloud.positions.iter().all(|p| p.z == 0.5));
    // A signal: one value per line in, one per line out.
    let signal: String =
        (0..400).map(|i| format!("{}\n", (i as f64 / 30.0).sin() + if i % 2 == 0 { 0.05 } else { -0.05 })).collect();
    std::fs::write(dir.path().join("signal.csv"), format!("value\n{signal}")).unwrap();
    let r = json(&run(&["smooth", &d("signal.csv"), "-o", &d("signal.out.csv"), "--sigma", "0.05", "--json"]));
    assert_eq!(r["kind"], "signal");
    let out = pointweave::io::signal::read_signal(Path::new(&d("signal.out.csv"))).unwrap();
    assert_eq!(out.len(), 400);
    let wiggle: f64 = out.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    let clean: f64 = (1..400).map(|i| ((i as f64 / 30.0).sin() - ((i - 1) as f64 / 30.0).sin()).abs()).sum();
    assert!(wiggle < 1.1 * clean, "the ±0.05 alternation is smoothed out (variation {wiggle}, clean {clean})");
    // Refusals: usage errors exit 2, input errors 1, nothing written.
    let fresh = tempfile::tempdir().unwrap();
    let o = fresh.path().join("o.ply");
    let o = o.to_str().unwrap();
    for bad in [
        vec!["smooth", &d("noisy.xyz"), "-o", o, "--sigma", "loud"],
        vec!["smooth", &d("noisy.xyz"), "-o", o, "--sigma", "0.1", "--lambda", "3"],
        vec!["smooth", &d("noisy.xyz"), "-o", o, "--weights", "mean-value"],
        vec!["smooth", &d("noisy.xyz"), "-o", o, "--fixed-boundary"],
        vec!["smooth", &d("noisy.xyz"), "-o", o, "--lambda", "-1"],
        vec!["smooth", &d("signal.csv"), "-o", o, "--laplacian", "feature"],
        vec!["smooth", &d("curve.obj"), "-o", o, "--k", "12"],
        vec!["smooth", &d("noisy.xyz"), "-o", o, "--weights", "cotangent", "--stencil", "knn"],
    ] {
        assert_eq!(run(&bad).status.code(), Some(2), "{bad:?}: {}", stderr(&run(&bad)));
    }
    let tiny = fresh.path().join("tiny.xyz");
    write_xyz(&tiny, &shapes::sphere(6, 1.0, 1).points);
    assert_input_error(&run(&["smooth", tiny.to_str().unwrap(), "-o", o]), "at least 11 distinct points");
    assert_dir_holds_only(fresh.path(), &["tiny.xyz"]);
}

/// Issue 8: `average` of two clouds, paired and as a union.
#[test]
fn average_of_identical_clouds_is_smoothing_with_half_the_lambda() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let noisy = shapes::add_noise(&shapes::sphere(2000, 1.0, 11), 0.01, 12);
    write_xyz(&dir.path().join("a.xyz"), &noisy.points);
    assert!(run(&["smooth", &d("a.xyz"), "-o", &d("half.xyz"), "--lambda", "2", "--quiet"]).status.success());
    let half = pointweave::io::read(Path::new(&d("half.xyz"))).unwrap().cloud.positions;
    for (mode, extra) in [("paired", vec!["--paired"]), ("union", vec![])] {
        let out = d(&format!("{mode}.xyz"));
        let input = d("a.xyz");
        let mut a = vec!["average", &input, &input, "-o", &out, "--lambda", "4", "--json"];
        a.extend(extra.iter().copied());
        let o = run(&a);
        assert!(o.status.success(), "{mode}: {}", stderr(&o));
        let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(r["pairing"], mode);
        let got = pointweave::io::read(Path::new(&out)).unwrap().cloud.positions;
        assert_eq!(got.len(), if mode == "paired" { 2000 } else { 4000 });
        for (i, p) in got.iter().enumerate() {
            assert!((*p - half[i % 2000]).length() < 1e-9, "{mode}: point {i}");
        }
    }
    write_xyz(&dir.path().join("b.xyz"), &noisy.points[..1000]);
    assert_input_error(&run(&["average", &d("a.xyz"), &d("b.xyz"), "-o", &d("x.ply"), "--paired"]), "same size");
    let o = run(&["average", &d("a.xyz"), &d("b.xyz"), "-o", &d("x.ply"), "--max-deviation", "0.1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.path().join("x.ply").exists());
}

/// Issue 8: `smooth --fixed FILE` holds the listed input points bit for bit (with
/// --fixed-boundary, the union), also through a cloud's merged duplicates; the rest moves.
#[test]
fn smooth_holds_fixed_points_exactly_and_maps_them_through_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let json = |o: &Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", stderr(o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    // A noisy sphere with one exact duplicate appended: point 3000 is a copy of point 7, and the
    // two are one graph vertex.
    let mut points = shapes::add_noise(&shapes::sphere(3000, 1.0, 21), 0.01, 22).points;
    points.push(points[7]);
    write_xyz(&dir.path().join("dup.xyz"), &points);
    let input = pointweave::io::read(Path::new(&d("dup.xyz"))).unwrap().cloud.positions;
    std::fs::write(d("fixed.txt"), "# held points\n3000\n  12 500\t40 # the fourth\n\n500\n").unwrap();
    let r = json(&run(&[
        "smooth",
        &d("dup.xyz"),
        "-o",
        &d("held.xyz"),
        "--lambda",
        "5",
        "--fixed",
        &d("fixed.txt"),
        "--json",
    ]));
    assert_eq!(r["fixed_points"], 5, "3000 and its copy 7, 12, 500, 40: {r}");
    assert_eq!(r["fixed"], 4, "graph vertices: {r}");
    assert_eq!(r["data_weights"], false);
    let out = pointweave::io::read(Path::new(&d("held.xyz"))).unwrap().cloud.positions;
    assert_eq!(out.len(), input.len());
    for i in [7, 12, 40, 500, 3000] {
        assert_eq!(out[i], input[i], "point {i} is held");
    }
    let moved = out.iter().zip(&input).filter(|(a, b)| a != b).count();
    assert!(moved >= input.len() - 5, "only the held points stay: {moved} moved");
    // Without --fixed nothing is held.
    let r = json(&run(&["smooth", &d("dup.xyz"), "-o", &d("free.xyz"), "--lambda", "5", "--json"]));
    assert_eq!((r["fixed_points"].as_u64(), r["fixed"].as_u64()), (Some(0), Some(0)));
    let free = pointweave::io::read(Path::new(&d("free.xyz"))).unwrap().cloud.positions;
    assert_ne!(free[12], input[12]);
    // A mesh: --fixed and --fixed-boundary hold the union (one listed vertex is on the boundary).
    let patch = repo_file("testdata/patch-20.off");
    let mesh_in = pointweave::io::read(&patch).unwrap();
    let mesh = pointweave::TriMesh { vertices: mesh_in.cloud.positions.clone(), triangles: mesh_in.triangles.clone() };
    let boundary: Vec<u32> =
        pointweave::mesh::boundary_loops(&mesh).unwrap().into_iter().flat_map(|l| l.indices).collect();
    let interior: Vec<u32> = (0..mesh.vertices.len() as u32).filter(|v| !boundary.contains(v)).take(3).collect();
    assert_eq!(interior.len(), 3);
    std::fs::write(d("mesh-fixed.txt"), format!("{} {} {}\n{}\n", interior[0], interior[1], interior[2], boundary[0]))
        .unwrap();
    let r = json(&run(&[
        "smooth",
        patch.to_str().unwrap(),
        "-o",
        &d("mesh.off"),
        "--lambda",
        "5",
        "--fixed-boundary",
        "--fixed",
        &d("mesh-fixed.txt"),
        "--json",
    ]));
    assert_eq!(r["fixed_points"].as_u64(), Some(boundary.len() as u64 + 3), "{r}");
    let out = pointweave::io::read(Path::new(&d("mesh.off"))).unwrap();
    assert_eq!(out.triangles, mesh_in.triangles);
    for &v in boundary.iter().chain(&interior) {
        assert_eq!(out.cloud.positions[v as usize], mesh_in.cloud.positions[v as usize], "vertex {v}");
    }
    let moved = out.cloud.positions.iter().zip(&mesh_in.cloud.positions).filter(|(a, b)| a != b).count();
    assert_eq!(moved, mesh.vertices.len() - boundary.len() - 3);
}

/// Issue 8: `smooth --data-weights FILE` multiplies each point's data term by ω_i²: a point of
/// weight 1000 stays far closer to its input than with uniform weights, and a file of ones is
/// no file at all.
#[test]
fn smooth_data_weights_pull_a_heavy_point_to_its_data() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let json = |o: &Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", stderr(o));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let n = 3000;
    let noisy = shapes::add_noise(&shapes::sphere(n, 1.0, 31), 0.01, 32);
    write_xyz(&dir.path().join("noisy.xyz"), &noisy.points);
    let input = pointweave::io::read(Path::new(&d("noisy.xyz"))).unwrap().cloud.positions;
    let heavy = 1234;
    let weights: String = (0..n).map(|i| if i == heavy { "1000\n".to_string() } else { "1\n".to_string() }).collect();
    std::fs::write(d("heavy.txt"), format!("# one weight per point\n{weights}")).unwrap();
    std::fs::write(d("ones.txt"), "1\n".repeat(n)).unwrap();
    let smooth = |extra: &[&str], out: &str| {
        let (input, out) = (d("noisy.xyz"), d(out));
        let mut a = vec!["smooth", &input, "-o", &out, "--lambda", "5", "--json"];
        a.extend_from_slice(extra);
        let r = json(&run(&a));
        (r, pointweave::io::read(Path::new(&out)).unwrap().cloud.positions)
    };
    let (r, uniform) = smooth(&[], "uniform.xyz");
    assert_eq!(r["data_weights"], false);
    let (r, weighted) = smooth(&["--data-weights", &d("heavy.txt")], "heavy.xyz");
    assert_eq!(r["data_weights"], true);
    let deviation = |x: &[pointweave::Point3], i: usize| (x[i] - input[i]).length();
    let (free, held) = (deviation(&uniform, heavy), deviation(&weighted, heavy));
    assert!(free > 1e-3, "uniform weights move the point ({free})");
    assert!(held < 0.01 * free, "weight 1000: deviation {held}, uniform {free}");
    // The other points barely notice one heavy neighbour.
    let far = (0..n).filter(|&i| (input[i] - input[heavy]).length() > 0.3).collect::<Vec<_>>();
    let (a, b): (f64, f64) =
        far.iter().fold((0.0, 0.0), |(a, b), &i| (a + deviation(&uniform, i), b + deviation(&weighted, i)));
    assert!((a / b - 1.0).abs() < 1e-3, "far points: {a} vs {b}");
    // All ones: bit for bit the unweighted result.
    smooth(&["--data-weights", &d("ones.txt")], "ones.xyz");
    assert_eq!(std::fs::read(d("ones.xyz")).unwrap(), std::fs::read(d("uniform.xyz")).unwrap());
}

/// Issue 8: every malformed `--data-weights` or `--fixed` file is a one-line input error
/// (exit 1) naming the line and the problem, and nothing is written.
#[test]
fn smooth_refuses_malformed_weight_and_fixed_files_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let n = 500;
    write_xyz(&dir.path().join("cloud.xyz"), &shapes::add_noise(&shapes::sphere(n, 1.0, 41), 0.01, 42).points);
    let ones = |k: usize| "1\n".repeat(k);
    let weight_cases: Vec<(String, String)> = vec![
        (ones(n - 1), format!("line {}: the file ends after {} weights, but the input has {n} points", n - 1, n - 1)),
        (format!("# weights\n{}", ones(n + 1)), format!("line {}: weight {} for an input of {n} points", n + 2, n + 1)),
        ("# weights\n1\nabc\n".into(), "line 3: `abc` is not a number".into()),
        ("1\n0\n".into(), "line 2: weight 0 is not positive".into()),
        ("\n\n-2.5\n".into(), "line 3: weight -2.5 is not positive".into()),
        ("1\n1\n1\ninf\n".into(), "line 4: weight inf is not finite".into()),
        ("NaN # no\n".into(), "line 1: weight NaN is not finite".into()),
        ("1 2\n".into(), "line 1: expected one weight per line, found 2 fields".into()),
        ("1\n1e200\n".into(), "line 2: weight 1e200 is out of range".into()),
        ("1\n1e-200\n".into(), "line 2: weight 1e-200 is out of range".into()),
        ("".into(), format!("line 1: the file ends after 0 weights, but the input has {n} points")),
    ];
    let fixed_cases: Vec<(String, String)> = vec![
        ("1 2\nx\n".into(), "line 2: `x` is not a point index".into()),
        ("# fixed\n\n-3\n".into(), "line 3: index -3 is negative".into()),
        (
            format!("0\n{n}\n"),
            format!("line 2: index {n} is out of range: the input has {n} points, numbered 0 to {}", n - 1),
        ),
        ("1.5\n".into(), "line 1: `1.5` is not a point index".into()),
        ("7 99999999999\n".into(), "line 1: index 99999999999 is out of range".into()),
    ];
    let fresh = tempfile::tempdir().unwrap();
    let out = fresh.path().join("out.xyz");
    let out = out.to_str().unwrap();
    for (flag, cases) in [("--data-weights", weight_cases), ("--fixed", fixed_cases)] {
        for (k, (content, needle)) in cases.iter().enumerate() {
            let file = d(&format!("case{k}.txt"));
            std::fs::write(&file, content).unwrap();
            let o = run(&["smooth", &d("cloud.xyz"), "-o", out, "--lambda", "1", flag, &file]);
            assert_input_error(&o, &format!("{file}: {needle}"));
            assert_dir_holds_only(fresh.path(), &[]);
        }
    }
    // A file that cannot be read is named too.
    let missing = d("missing.txt");
    for flag in ["--data-weights", "--fixed"] {
        assert_input_error(&run(&["smooth", &d("cloud.xyz"), "-o", out, flag, &missing]), &missing);
        assert_dir_holds_only(fresh.path(), &[]);
    }
}

#[test]
fn smooth_minimal_surface_lowers_the_area_keeps_the_boundary_and_refuses_closed_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("minimal.off");
    let input = repo_file("testdata/mesh_with_border.off");
    let o = run(&["smooth", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--minimal-surface", "--json", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["mode"], "minimal-surface");
    assert!(report["area_after"].as_f64().unwrap() < report["area_before"].as_f64().unwrap());
    assert!(report["iterations"].as_u64().unwrap() >= 1);
    // Same faces, and the boundary vertices where they were.
    let before = pointweave::io::read(&input).unwrap();
    let after = pointweave::io::read(&out).unwrap();
    assert_eq!(before.triangles, after.triangles);
    let mesh = pointweave::TriMesh { vertices: before.cloud.positions.clone(), triangles: before.triangles.clone() };
    let loops = pointweave::mesh::boundary_loops(&mesh).unwrap();
    assert_eq!(loops.len(), 1);
    let mut moved = 0;
    for (i, (p, q)) in before.cloud.positions.iter().zip(&after.cloud.positions).enumerate() {
        if loops[0].indices.contains(&(i as u32)) {
            assert!((*p - *q).length() < 1e-5, "boundary vertex {i} moved");
        } else if (*p - *q).length() > 1e-9 {
            moved += 1;
        }
    }
    assert!(moved > 100, "{moved} interior vertices moved");
    // A closed mesh has nothing to span; a cloud is not a mesh; budgets do not apply.
    let closed = run(&[
        "smooth",
        repo_file("testdata/bunny.off").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--minimal-surface",
    ]);
    assert_eq!(closed.status.code(), Some(1));
    assert!(stderr(&closed).contains("no boundary"), "{}", stderr(&closed));
    let cloud = run(&[
        "smooth",
        repo_file("testdata/bunny.xyz").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--minimal-surface",
    ]);
    assert_eq!(cloud.status.code(), Some(2));
    let budget =
        run(&["smooth", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--minimal-surface", "--lambda", "3"]);
    assert_eq!(budget.status.code(), Some(2));
}
