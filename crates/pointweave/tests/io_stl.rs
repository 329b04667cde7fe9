//! Integration tests of STL reading and writing: binary and ascii round trips of the testkit
//! meshes (same topology, positions exact for ascii and to `f32` for binary), welding, facet
//! normals, binary/ascii detection, every kind of bad input (each a one-line
//! `IoError::Malformed` naming the file, the facet and the position), seeded random mutations
//! (must never panic), and the real CGAL STL files (`#[ignore]`, directory from
//! `POINTWEAVE_DATA`).

use std::path::PathBuf;

use pointweave::io::{self, stl, Dataset, IoError, WriteOptions};
use pointweave::mesh::topology_report;
use pointweave::{Point3, PointCloud, Polyline, TriMesh, Vector3};
use pointweave_testkit::files::{assert_malformed, write_bytes};
use pointweave_testkit::meshes::{icosphere, torus_mesh};
use pointweave_testkit::Rng;

const SEED_MUTATION_ASCII: u64 = 0x57_1000_0001;
const SEED_MUTATION_BINARY: u64 = 0x57_1000_0002;
const SEED_SOUP: u64 = 0x57_1000_0003;

const BINARY: WriteOptions = WriteOptions { ascii: false };
const ASCII: WriteOptions = WriteOptions { ascii: true };

fn to_dataset(mesh: &TriMesh) -> Dataset {
    let mut d = Dataset::from_cloud(PointCloud::from_positions(mesh.vertices.clone()));
    d.triangles = mesh.triangles.clone();
    d
}

fn to_mesh(d: &Dataset) -> TriMesh {
    TriMesh { vertices: d.cloud.positions.clone(), triangles: d.triangles.clone() }
}

/// A binary STL: `header` padded to 80 bytes, `count`, then one record per triangle (normal
/// zero, attribute 0).
fn binary_stl(header: &[u8], count: u32, triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut out = vec![b' '; 80];
    out[..header.len()].copy_from_slice(header);
    out.extend(count.to_le_bytes());
    for t in triangles {
        out.extend([0u8; 12]);
        for v in t {
            for x in v {
                out.extend(x.to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

const FACET: &str =
    "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 1 0\n endloop\nendfacet\n";

// ---------------------------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------------------------

/// The icosphere and the torus come back from binary and ascii STL with the same vertex and
/// triangle counts, the same topology (χ, genus, closed, boundary loops) and the same corner
/// positions: bit-identical for ascii, the `f32` rounding of the original for binary.
#[test]
fn round_trip_testkit_meshes_binary_and_ascii() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = [("icosphere3", icosphere(3)), ("torus", torus_mesh(32, 12, 1.0, 0.3))];
    for (name, mesh) in &meshes {
        let original = topology_report(mesh).unwrap();
        for (options, kind) in [(BINARY, "binary"), (ASCII, "ascii")] {
            let path = dir.path().join(format!("{name}-{kind}.stl"));
            stl::write(&path, &to_dataset(mesh), &options).unwrap();
            // Dispatch through io::read (extension .stl) as users do.
            let back = io::read(&path).unwrap();
            assert_eq!(back.triangles.len(), mesh.triangles.len(), "{name} {kind}");
            assert_eq!(back.cloud.len(), mesh.vertices.len(), "{name} {kind}: welding must restore every vertex");
            assert!(back.cloud.normals.is_none() && back.cloud.colors.is_none());
            let report = topology_report(&to_mesh(&back)).unwrap();
            assert_eq!(report.euler_characteristic, original.euler_characteristic, "{name} {kind}");
            assert_eq!(report.genus, original.genus, "{name} {kind}");
            assert_eq!(report.closed, original.closed, "{name} {kind}");
            assert_eq!(report.boundary_loops, original.boundary_loops, "{name} {kind}");
            assert_eq!(report.edges, original.edges, "{name} {kind}");
            for (t, (a, b)) in mesh.triangles.iter().zip(&back.triangles).enumerate() {
                for k in 0..3 {
                    let p = mesh.vertices[a[k] as usize];
                    let q = back.cloud.positions[b[k] as usize];
                    let expect = if options.ascii { p } else { p.as_vec3().as_dvec3() };
                    assert_eq!(
                        q.to_array().map(f64::to_bits),
                        expect.to_array().map(f64::to_bits),
                        "{name} {kind}: triangle {t} corner {k}: {q} vs {p}"
                    );
                }
            }
            // A second round trip of what was read is the identity (indices included).
            let again_path = dir.path().join(format!("{name}-{kind}-again.stl"));
            stl::write(&again_path, &back, &options).unwrap();
            assert_eq!(stl::read(&again_path).unwrap(), back, "{name} {kind}");
        }
    }
}

/// Welding assigns indices in order of first occurrence and merges only bit-identical
/// coordinates, whatever the original indexing: a shuffled soup of the icosphere reads back with
/// the first-occurrence numbering.
#[test]
fn welding_follows_first_occurrence() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = icosphere(2);
    let mut data = to_dataset(&mesh);
    let mut rng = Rng::new(SEED_SOUP);
    rng.shuffle(&mut data.triangles);
    // Unreferenced vertex: dropped by STL.
    data.cloud.positions.push(Point3::new(5.0, 5.0, 5.0));
    let path = dir.path().join("soup.stl");
    stl::write(&path, &data, &ASCII).unwrap();
    let back = stl::read(&path).unwrap();
    let mut expect_index: Vec<Option<u32>> = vec![None; data.cloud.len()];
    let mut next = 0u32;
    for (t, tri) in data.triangles.iter().enumerate() {
        for k in 0..3 {
            let e = expect_index[tri[k] as usize].get_or_insert_with(|| {
                next += 1;
                next - 1
            });
            assert_eq!(back.triangles[t][k], *e, "triangle {t} corner {k}");
        }
    }
    assert_eq!(back.cloud.len(), mesh.vertices.len());
}

/// Written facet normals are the unit normals of the triangles (outward on the icosphere), zero
/// for a degenerate triangle; the binary header does not start with `solid` and the size is
/// `84 + 50·n`.
#[test]
fn written_facet_normals_and_binary_layout() {
    let dir = tempfile::tempdir().unwrap();
    let mut data = to_dataset(&icosphere(1));
    let n = data.triangles.len();
    data.triangles.push([0, 0, 1]); // degenerate: repeated index
    let path = dir.path().join("normals.stl");
    stl::write(&path, &data, &BINARY).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), 84 + 50 * (n + 1));
    assert!(!bytes[..5].eq_ignore_ascii_case(b"solid"));
    assert_eq!(u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize, n + 1);
    let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as f64;
    for (t, tri) in data.triangles.iter().enumerate() {
        let o = 84 + 50 * t;
        let normal = Vector3::new(f(o), f(o + 4), f(o + 8));
        if t == n {
            assert_eq!(normal, Vector3::ZERO);
            continue;
        }
        let [a, b, c] = tri.map(|i| data.cloud.positions[i as usize]);
        let expect = (b - a).cross(c - a).normalize();
        assert!((normal - expect).length() < 1e-6, "triangle {t}: {normal} vs {expect}");
        assert!(normal.dot((a + b + c) / 3.0) > 0.0, "triangle {t}: normal must point outward");
        assert_eq!(u16::from_le_bytes([bytes[o + 48], bytes[o + 49]]), 0);
    }

    let path = dir.path().join("normals-ascii.stl");
    stl::write(&path, &data, &ASCII).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("solid ") && text.trim_end().ends_with("endsolid pointweave"));
    assert_eq!(text.matches("facet normal").count(), n + 1);
    assert!(text.contains("facet normal 0 0 0\n"), "degenerate facet gets the zero normal");
}

/// A binary file whose header starts with `solid` (as many exporters write) is read as binary
/// because its size matches the count; an ascii file is read as ascii whatever its length.
#[test]
fn binary_with_solid_header_and_ascii_detection() {
    let dir = tempfile::tempdir().unwrap();
    let tris =
        [[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]];
    let path = write_bytes(dir.path(), "solidbin.stl", &binary_stl(b"solid exported by some CAD tool", 2, &tris));
    let d = stl::read(&path).unwrap();
    assert_eq!(d.cloud.positions, vec![Point3::ZERO, Point3::X, Point3::Y, Point3::new(1.0, 1.0, 0.0)]);
    assert_eq!(d.triangles, vec![[0, 1, 2], [1, 3, 2]]);

    // Zero triangles, binary.
    let path = write_bytes(dir.path(), "empty-bin.stl", &binary_stl(b"nothing", 0, &[]));
    let d = stl::read(&path).unwrap();
    assert!(d.triangles.is_empty() && d.cloud.is_empty());

    // Ascii with several solids, odd whitespace and upper-case keywords, no final endsolid.
    let text = format!("solid a\n{FACET}endsolid a\n\tSOLID b\r\n{}", FACET.to_uppercase().replace('\n', " \t\r\n"));
    let path = write_bytes(dir.path(), "multi.stl", text.as_bytes());
    let d = stl::read(&path).unwrap();
    assert_eq!(d.triangles, vec![[0, 1, 2], [0, 1, 2]]);
    assert_eq!(d.cloud.len(), 3);
}

// ---------------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------------

#[test]
fn bad_binary_files() {
    let dir = tempfile::tempdir().unwrap();
    let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    let path = write_bytes(dir.path(), "empty.stl", b"");
    assert_malformed(stl::read(&path), &path, "header", "empty file");

    let path = write_bytes(dir.path(), "short.stl", b"\x01\x02binary junk");
    assert_malformed(stl::read(&path), &path, "header", "too short for binary STL");

    // Count 1 but 3 records: disagrees with the size, and the header is not ascii.
    let path = write_bytes(dir.path(), "count.stl", &binary_stl(b"bin", 1, &[tri, tri, tri]));
    assert_malformed(
        stl::read(&path),
        &path,
        "header (byte 80)",
        "triangle count 1 needs 134 bytes but the file has 234",
    );

    // The same with a `solid` header: not valid ascii either, and the message says both.
    let path = write_bytes(dir.path(), "count-solid.stl", &binary_stl(b"solid x", 1, &[tri, tri, tri]));
    assert_malformed(stl::read(&path), &path, "header (byte 80)", "is not ascii STL either (line");

    // Truncated inside the third of 4 records.
    let mut bytes = binary_stl(b"bin", 4, &[tri, tri, tri, tri]);
    bytes.truncate(84 + 50 * 2 + 17);
    let path = write_bytes(dir.path(), "truncated.stl", &bytes);
    assert_malformed(stl::read(&path), &path, "facet 2 (byte 184)", "truncated binary STL");

    // NaN coordinate in facet 1, vertex 2.
    let mut bad = tri;
    bad[2][1] = f32::NAN;
    let path = write_bytes(dir.path(), "nan.stl", &binary_stl(b"bin", 2, &[tri, bad]));
    assert_malformed(stl::read(&path), &path, "facet 1 (byte 134)", "facet 1, vertex 2 has a non-finite coordinate");
}

/// A count of `u32::MAX` triangles (the largest a binary header can announce; 10^12 does not fit
/// in the `u32` field) in a small file fails at once with a clear error, before any allocation.
#[test]
fn huge_count_fails_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    for header in [&b"bin"[..], b"solid liar"] {
        let path = write_bytes(dir.path(), "huge.stl", &binary_stl(header, u32::MAX, &[tri]));
        let start = std::time::Instant::now();
        assert_malformed(stl::read(&path), &path, "facet 1 (byte 134)", "announces 4294967295 triangles");
        assert!(start.elapsed().as_secs_f64() < 1.0);
    }
}

#[test]
fn bad_ascii_files() {
    let dir = tempfile::tempdir().unwrap();
    let check = |name: &str, text: &str, location: &str, message: &str| {
        let path = write_bytes(dir.path(), name, text.as_bytes());
        assert_malformed(stl::read(&path), &path, location, message);
    };
    check(
        "token.stl",
        &format!("solid t\n{FACET}facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 abc 0\n"),
        "line 12, facet 1",
        "vertex 1 y: \"abc\" is not a number",
    );
    check("normal.stl", "solid t\nfacet normal 0 x 1\n", "line 2, facet 0", "normal y: \"x\" is not a number");
    let two = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n";
    check("two.stl", two, "line 6, facet 0", "facet 0 has 2 vertices; STL facets are triangles");
    let four = FACET.replace("endloop", "vertex 1 1 0\n endloop");
    check("four.stl", &format!("solid t\n{FACET}{four}endsolid t\n"), "line 15, facet 1", "facet 1 has 4 vertices");
    check(
        "truncated.stl",
        &format!("solid t\n{FACET}facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0"),
        "(end of file), facet 1",
        "file ends inside facet 1 (started on line 9): expected vertex 1 z",
    );
    check(
        "nan.stl",
        &format!("solid t\n{FACET}{}", FACET.replace("vertex 0 1 0", "vertex 0 NaN 0")),
        "line 13, facet 1",
        "facet 1, vertex 2 has a non-finite coordinate (0, NaN, 0)",
    );
    check("inf.stl", &format!("solid t\n{}", FACET.replace("vertex 1 0 0", "vertex inf 0 0")), "facet 0", "vertex 1");
    check(
        "keyword.stl",
        "solid t\nfacet normal 0 0 1\nouter lop\n",
        "line 3, facet 0",
        "expected `loop`, found \"lop\"",
    );
    check("stray.stl", &format!("solid t\n{FACET}vertex 1 2 3\n"), "line 9, facet 1", "expected `facet` or `endsolid`");
    check("after.stl", &format!("solid t\n{FACET}endsolid t\ngarbage\n"), "line 10", "expected `solid`");
}

/// Missing `endsolid` at the end of the file is accepted.
#[test]
fn missing_endsolid_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_bytes(dir.path(), "noend.stl", format!("solid t\n{FACET}{FACET}").as_bytes());
    let d = stl::read(&path).unwrap();
    assert_eq!(d.triangles, vec![[0, 1, 2], [0, 1, 2]]);
}

#[test]
fn write_refuses_what_stl_cannot_store() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.stl");
    let unsupported = |r: Result<(), IoError>, fragment: &str| match r {
        Err(IoError::Unsupported { message, .. }) => assert!(message.contains(fragment), "{message}"),
        other => panic!("expected Unsupported ({fragment}), got {other:?}"),
    };
    let cloud = Dataset::from_cloud(PointCloud::from_positions(vec![Point3::ZERO, Point3::X, Point3::Y]));
    for options in [BINARY, ASCII] {
        unsupported(stl::write(&path, &cloud, &options), "STL stores triangles only");
    }
    let mut tri = cloud.clone();
    tri.triangles = vec![[0, 1, 2]];
    let mut with_edges = tri.clone();
    with_edges.edges = vec![[0, 1]];
    unsupported(stl::write(&path, &with_edges, &BINARY), "edges");
    let mut with_lines = tri.clone();
    with_lines.polylines = vec![Polyline { indices: vec![0, 1], closed: false }];
    unsupported(stl::write(&path, &with_lines, &ASCII), "polylines");
    let mut bad_index = tri.clone();
    bad_index.triangles = vec![[0, 1, 3]];
    unsupported(stl::write(&path, &bad_index, &BINARY), "triangle 0 refers to vertex 3");
    let mut huge = tri.clone();
    huge.cloud.positions[1].x = 1e300;
    unsupported(stl::write(&path, &huge, &BINARY), "point 1");
    assert!(!path.exists(), "failed writes leave no file");
    // Ascii stores it exactly.
    stl::write(&path, &huge, &ASCII).unwrap();
    assert_eq!(stl::read(&path).unwrap().cloud.positions[1].x, 1e300);
}

// ---------------------------------------------------------------------------------------------
// Random mutations
// ---------------------------------------------------------------------------------------------

fn mutate(rng: &mut Rng, bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for _ in 0..1 + rng.below(4) {
        if b.is_empty() {
            b.push(b's');
        }
        let i = rng.below(b.len());
        match rng.below(6) {
            0 => b[i] ^= 1 << rng.below(8),
            1 => b[i] = rng.below(256) as u8,
            2 => {
                b.remove(i);
            }
            3 => {
                let alphabet = b"0123456789 .e-\nfacetvrxnaNInf";
                b.insert(i, alphabet[rng.below(alphabet.len())]);
            }
            4 => b.truncate(i),
            _ => {
                // Overwrite the count field (binary) or a stretch with random bytes.
                let start = if rng.below(2) == 0 && b.len() >= 84 { 80 } else { i };
                for k in start..(start + 4).min(b.len()) {
                    b[k] = rng.below(256) as u8;
                }
            }
        }
    }
    b
}

/// 600 mutations each of a binary and an ascii file (seeded): reading must return `Ok` or an
/// error, never panic; successful reads give in-range indices and finite positions.
#[test]
fn random_mutations_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let data = to_dataset(&icosphere(1));
    for (seed, options) in [(SEED_MUTATION_BINARY, BINARY), (SEED_MUTATION_ASCII, ASCII)] {
        let path = dir.path().join("base.stl");
        stl::write(&path, &data, &options).unwrap();
        let base = std::fs::read(&path).unwrap();
        let mut rng = Rng::new(seed);
        let (mut ok, mut err) = (0, 0);
        for i in 0..600 {
            let bytes = mutate(&mut rng, &base);
            let path = write_bytes(dir.path(), &format!("m{i}.stl"), &bytes);
            match stl::read(&path) {
                Ok(d) => {
                    ok += 1;
                    assert!(d.cloud.first_non_finite().is_none());
                    assert!(d.triangles.iter().flatten().all(|&v| (v as usize) < d.cloud.len()));
                }
                Err(e) => {
                    err += 1;
                    assert!(!e.to_string().contains('\n'), "{e}");
                }
            }
            std::fs::remove_file(&path).unwrap();
        }
        assert!(ok > 0 && err > 0, "mutations should produce both outcomes (ok {ok}, err {err})");
    }
}

// ---------------------------------------------------------------------------------------------
// Real data
// ---------------------------------------------------------------------------------------------

/// The CGAL STL files read, and our topology report agrees with the reference metrics. The
/// expected values were obtained once with
/// `python3 /work/shared/peers/metrics.py mesh FILE --json OUT --no-selfint`
/// (which welds bit-identical f32 positions, as our reader does): pig.stl (binary, header
/// padded with spaces): V 8642, F 16848, E 25920, 17 components, 448 boundary loops, χ −430, open;
/// sphere.stl (binary, header `FileType: Binary`): V 162, F 320, E 480, 1 component, 0 loops,
/// χ 2, closed.
#[test]
#[ignore = "needs POINTWEAVE_DATA"]
fn real_cgal_stl_files_match_reference_metrics() {
    let Some(root) = std::env::var_os("POINTWEAVE_DATA") else {
        eprintln!("POINTWEAVE_DATA is not set; skipping");
        return;
    };
    let meshes = PathBuf::from(root).join("cgal/data/meshes");
    // (file, V, F, E, components, boundary loops, χ, closed) as reported by metrics.py.
    let expected =
        [("pig.stl", 8642, 16848, 25920, 17, 448, -430, false), ("sphere.stl", 162, 320, 480, 1, 0, 2, true)];
    let dir = tempfile::tempdir().unwrap();
    for (name, v, f, e, components, loops, chi, closed) in expected {
        let path = meshes.join(name);
        let data = stl::read(&path).unwrap_or_else(|err| panic!("{err}"));
        let report = topology_report(&to_mesh(&data)).unwrap();
        eprintln!("{name}: {report:?}");
        assert_eq!(report.referenced_vertices, v, "{name}");
        assert_eq!(report.faces, f, "{name}");
        assert_eq!(report.edges, e, "{name}");
        assert_eq!(report.components, components, "{name}");
        assert_eq!(report.boundary_loops, loops, "{name}");
        assert_eq!(report.euler_characteristic, chi, "{name}");
        assert_eq!(report.closed, closed, "{name}");
        // The file is binary f32: a binary round trip is exact, an ascii one too.
        for options in [BINARY, ASCII] {
            let out = dir.path().join(name);
            stl::write(&out, &data, &options).unwrap();
            assert_eq!(stl::read(&out).unwrap(), data, "{name} ascii={}", options.ascii);
        }
    }
}
