//! Integration tests of PLY and OFF reading and writing: round trips (ascii, binary little and big
//! endian, with and without every attribute), hand-written files in every scalar type, every
//! kind of bad input (each must give a one-line `IoError::Malformed` naming the file, the element
//! and the position), seeded random mutations (must never panic), and the real data sets
//! (`#[ignore]`, directory from `POINTWEAVE_DATA`).

use std::path::PathBuf;

use pointweave::io::{self, off, ply, Dataset, IoError, WriteOptions};
use pointweave::{Point3, PointCloud, Polyline, Vector3};
use pointweave_testkit::files::{assert_malformed, write_bytes};
use pointweave_testkit::Rng;

const SEED_DATASET: u64 = 0x5eed_0001;
const SEED_LARGE: u64 = 0x5eed_0002;
const SEED_MUTATION: u64 = 0x5eed_0003;

fn dataset(seed: u64, n: usize, normals: bool, colours: bool, faces: bool, edges: bool) -> Dataset {
    let mut rng = Rng::new(seed);
    let positions: Vec<Point3> =
        (0..n).map(|_| Point3::new(rng.uniform() * 2.0 - 1.0, rng.uniform() * 1e-3, rng.uniform() * 1e3)).collect();
    let mut data = Dataset::from_cloud(PointCloud::from_positions(positions));
    if normals {
        data.cloud.normals = Some(
            (0..n)
                .map(|_| Vector3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5).normalize())
                .collect(),
        );
    }
    if colours {
        data.cloud.colors =
            Some((0..n).map(|_| [rng.below(256) as u8, rng.below(256) as u8, rng.below(256) as u8]).collect());
    }
    if faces {
        data.triangles = (0..2 * n).map(|_| [rng.below(n) as u32, rng.below(n) as u32, rng.below(n) as u32]).collect();
    }
    if edges {
        data.edges = (0..n).map(|_| [rng.below(n) as u32, rng.below(n) as u32]).collect();
    }
    data
}

fn assert_same(a: &Dataset, b: &Dataset) {
    assert_eq!(a.cloud.len(), b.cloud.len());
    for (p, q) in a.cloud.positions.iter().zip(&b.cloud.positions) {
        assert_eq!(p.to_array().map(f64::to_bits), q.to_array().map(f64::to_bits), "{p} vs {q}");
    }
    assert_eq!(a.cloud.normals, b.cloud.normals);
    assert_eq!(a.cloud.colors, b.cloud.colors);
    assert_eq!(a.triangles, b.triangles);
    assert_eq!(a.edges, b.edges);
}

// ---------------------------------------------------------------------------------------------
// Hand-written binary files
// ---------------------------------------------------------------------------------------------

/// A value of a PLY scalar type, for hand-encoding binary bodies.
#[derive(Clone, Copy)]
enum V {
    I8(i8),
    U8(u8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    F32(f32),
    F64(f64),
}

fn encode(values: &[V], big: bool) -> Vec<u8> {
    let mut out = Vec::new();
    macro_rules! put {
        ($v:expr) => {
            if big {
                out.extend_from_slice(&$v.to_be_bytes())
            } else {
                out.extend_from_slice(&$v.to_le_bytes())
            }
        };
    }
    for v in values {
        match *v {
            V::I8(x) => put!(x),
            V::U8(x) => put!(x),
            V::I16(x) => put!(x),
            V::U16(x) => put!(x),
            V::I32(x) => put!(x),
            V::U32(x) => put!(x),
            V::F32(x) => put!(x),
            V::F64(x) => put!(x),
        }
    }
    out
}

fn binary_file(header_body: &str, big: bool, values: &[V]) -> Vec<u8> {
    let format = if big { "binary_big_endian" } else { "binary_little_endian" };
    let mut bytes = format!("ply\nformat {format} 1.0\n{header_body}end_header\n").into_bytes();
    bytes.extend(encode(values, big));
    bytes
}

/// Every scalar type, a skipped vertex list, an unknown element with a list, faces with
/// `ushort` counts and `uint` indices named `vertex_index`, and edges: decoded identically from
/// little- and big-endian files.
#[test]
fn binary_every_scalar_type_both_endiannesses() {
    let header = "comment every type\nobj_info hand written\n\
element vertex 4\nproperty char c\nproperty float x\nproperty int16 s\nproperty double y\nproperty uint u\n\
property float32 z\nproperty list uchar float64 extra\nproperty float nx\nproperty float ny\nproperty float nz\n\
property uint8 red\nproperty uchar green\nproperty uchar blue\nproperty ushort us\n\
element material 2\nproperty list int int ids\nproperty double w\n\
element face 2\nproperty uchar flags\nproperty list ushort uint vertex_index\nproperty int32 i32\n\
element edge 1\nproperty uint vertex1\nproperty int8 pad\nproperty uint vertex2\n";
    let mut values = Vec::new();
    let pts = [[1.5f32, 2.25f64 as f32, -3.0], [1e6, 0.1, 7.0], [-0.5, -4.0, 1e-3], [0.0, 0.0, 1.0]];
    for (i, p) in pts.iter().enumerate() {
        values.extend([V::I8(-1), V::F32(p[0]), V::I16(-300), V::F64(p[1] as f64), V::U32(7), V::F32(p[2])]);
        values.push(V::U8(i as u8));
        values.extend((0..i).map(|k| V::F64(k as f64)));
        values.extend([V::F32(0.0), V::F32(0.0), V::F32(1.0)]);
        values.extend([V::U8(10 * i as u8), V::U8(20), V::U8(255), V::U16(65535)]);
    }
    values.extend([V::I32(2), V::I32(5), V::I32(6), V::F64(1.0), V::I32(0), V::F64(2.0)]);
    values.extend([V::U8(9), V::U16(4), V::U32(0), V::U32(1), V::U32(2), V::U32(3), V::I32(-5)]);
    values.extend([V::U8(0), V::U16(3), V::U32(3), V::U32(2), V::U32(1), V::I32(0)]);
    values.extend([V::U32(3), V::I8(0), V::U32(0)]);
    let dir = tempfile::tempdir().unwrap();
    let mut results = Vec::new();
    for big in [false, true] {
        let path = write_bytes(dir.path(), &format!("all-{big}.ply"), &binary_file(header, big, &values));
        results.push(ply::read(&path).unwrap());
    }
    let d = &results[0];
    let expect: Vec<Point3> = pts.iter().map(|p| Point3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect();
    assert_eq!(d.cloud.positions, expect);
    assert_eq!(d.cloud.normals.as_ref().unwrap(), &vec![Vector3::Z; 4]);
    assert_eq!(d.cloud.colors.as_ref().unwrap()[3], [30, 20, 255]);
    assert_eq!(d.triangles, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
    assert_eq!(d.edges, vec![[3, 0]]);
    assert_same(&results[0], &results[1]);
}

/// Big-endian file with double coordinates, float colours in [0, 1] and a face list with
/// `int` count and `short` indices (hand-encoded, then written back and compared).
#[test]
fn big_endian_double_coordinates_and_float_colours() {
    let header = "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
property float red\nproperty float green\nproperty float blue\n\
element face 1\nproperty list int short vertex_indices\n";
    let mut values = Vec::new();
    let pts = [[512_345.678_912_3, 5_678_901.234_567_8, 123.000_1], [1.0, 2.0, 3.0], [-7.5, 0.0, 1e-9]];
    for p in pts {
        values.extend([V::F64(p[0]), V::F64(p[1]), V::F64(p[2]), V::F32(1.0), V::F32(0.5), V::F32(0.0)]);
    }
    values.extend([V::I32(3), V::I16(2), V::I16(1), V::I16(0)]);
    let dir = tempfile::tempdir().unwrap();
    let path = write_bytes(dir.path(), "be.ply", &binary_file(header, true, &values));
    let d = ply::read(&path).unwrap();
    assert_eq!(d.cloud.positions, pts.map(Point3::from_array).to_vec());
    assert_eq!(d.cloud.colors, Some(vec![[255, 128, 0]; 3]));
    assert_eq!(d.triangles, vec![[2, 1, 0]]);
    for ascii in [false, true] {
        let out = dir.path().join(format!("out-{ascii}.ply"));
        ply::write(&out, &d, &WriteOptions { ascii }).unwrap();
        assert_same(&d, &ply::read(&out).unwrap());
    }
}

/// Ascii with every type name, CRLF line ends, a vertex list property, unknown elements before
/// and after the vertices, and pentagons fan-triangulated.
#[test]
fn ascii_with_unknown_elements_and_polygons() {
    let text =
        "ply\r\nformat ascii 1.0\r\ncomment c\r\nelement camera 1\r\nproperty float f\r\nproperty list uchar int l\r\n\
element vertex 5\r\nproperty int8 a\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
property list uint8 int16 junk\r\nproperty uint16 b\r\n\
element face 2\r\nproperty list uchar int vertex_indices\r\nproperty uchar red\r\n\
element extra 2\r\nproperty double q\r\nend_header\r\n\
1.5 3 1 2 3\r\n\
-1 0 0 0 0 7\r\n1 1 0 0 2 1 2 8\r\n\r\n  2 1 1 0 0 9\r\n3 0 1 0 1 3 10\r\n4 0 0 1 0 0\r\n\
5 0 1 2 3 4 255\r\n3 4 3 2 0\r\n1\r\n2\r\n";
    let dir = tempfile::tempdir().unwrap();
    let path = write_bytes(dir.path(), "a.ply", text.as_bytes());
    let d = io::read(&path).unwrap();
    assert_eq!(d.cloud.len(), 5);
    assert_eq!(d.cloud.positions[1], Point3::new(1.0, 0.0, 0.0));
    assert_eq!(d.cloud.positions[3], Point3::new(0.0, 1.0, 0.0));
    assert_eq!(d.cloud.positions[4], Point3::new(0.0, 0.0, 1.0));
    assert!(d.cloud.normals.is_none() && d.cloud.colors.is_none());
    assert_eq!(d.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [4, 3, 2]]);
}

/// A colored tetrahedron as CGAL writes it: normals, colours, an int id, face colours and an edge
/// element with an extra float property.
#[test]
fn ascii_cgal_style_tetrahedron() {
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n\
property double nx\nproperty double ny\nproperty double nz\nproperty uchar red\nproperty uchar green\n\
property uchar blue\nproperty int id\nelement face 4\nproperty list uchar int vertex_indices\n\
property uchar red\nproperty uchar green\nproperty uchar blue\nproperty int label\nelement edge 6\n\
property int vertex1\nproperty int vertex2\nproperty float confidence\nend_header\n\
0 0 0 -0.5 -0.5 -0.5 255 255 0 0\n0 0 1 -0.5 -0.5 0 0 255 255 1\n0 1 0 -0.5 0 -0.5 128 0 255 2\n\
1 0 0 0 -0.5 -0.5 255 128 0 3\n3 0 1 2 255 0 0 -1\n3 0 3 1 0 255 0 1\n3 1 3 2 0 0 255 -1\n3 0 2 3 255 0 255 0\n\
0 1 0.1\n0 2 0.2\n0 3 0.3\n1 2 0.4\n1 3 0.5\n2 3 0.6\n";
    let dir = tempfile::tempdir().unwrap();
    let path = write_bytes(dir.path(), "tetra.ply", text.as_bytes());
    let d = ply::read(&path).unwrap();
    assert_eq!(d.cloud.colors.as_ref().unwrap()[2], [128, 0, 255]);
    assert_eq!(d.cloud.normals.as_ref().unwrap()[3], Vector3::new(0.0, -0.5, -0.5));
    assert_eq!(d.triangles.len(), 4);
    assert_eq!(d.edges, vec![[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]);
}

// ---------------------------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------------------------

#[test]
fn ply_round_trip_every_attribute_combination() {
    let dir = tempfile::tempdir().unwrap();
    for mask in 0..16u32 {
        let [normals, colours, faces, edges] = [0, 1, 2, 3].map(|b| mask & (1 << b) != 0);
        let data = dataset(SEED_DATASET + mask as u64, 57, normals, colours, faces, edges);
        for ascii in [false, true] {
            let path = dir.path().join(format!("rt-{mask}-{ascii}.ply"));
            ply::write(&path, &data, &WriteOptions { ascii }).unwrap();
            let back = ply::read(&path).unwrap();
            assert_same(&data, &back);
            let head = std::fs::read(&path).unwrap();
            let head = String::from_utf8_lossy(&head[..200.min(head.len())]).into_owned();
            assert!(head.contains(if ascii { "format ascii" } else { "format binary_little_endian" }));
            assert!(head.contains("property double x"));
        }
    }
}

#[test]
fn off_round_trip_with_and_without_attributes() {
    let dir = tempfile::tempdir().unwrap();
    for mask in 0..8u32 {
        let [normals, colours, faces] = [0, 1, 2].map(|b| mask & (1 << b) != 0);
        let data = dataset(SEED_DATASET + 100 + mask as u64, 41, normals, colours, faces, false);
        let path = dir.path().join(format!("rt-{mask}.off"));
        off::write(&path, &data, &WriteOptions::default()).unwrap();
        assert_same(&data, &off::read(&path).unwrap());
    }
}

/// UTM-like coordinates (10^6 offsets) with sub-millimetre detail survive every format exactly.
#[test]
fn large_coordinates_survive_exactly() {
    let mut rng = Rng::new(SEED_LARGE);
    let positions: Vec<Point3> = (0..500)
        .map(|_| {
            Point3::new(
                500_000.0 + rng.uniform() * 1000.0 + 1e-4 * rng.uniform(),
                5_600_000.0 + rng.uniform() * 1000.0 + 3e-5,
                1e6 + rng.uniform() * 1e-4,
            )
        })
        .collect();
    let data = Dataset::from_cloud(PointCloud::from_positions(positions));
    let dir = tempfile::tempdir().unwrap();
    for (name, ascii) in [("l.ply", false), ("la.ply", true), ("l.off", false)] {
        let path = dir.path().join(name);
        io::write(&path, &data, &WriteOptions { ascii }).unwrap();
        let back = io::read(&path).unwrap();
        assert_same(&data, &back);
    }
}

#[test]
fn polylines_are_written_as_edges() {
    let mut data = dataset(SEED_DATASET + 200, 6, false, false, false, false);
    data.edges = vec![[0, 5]];
    data.polylines = vec![
        Polyline { indices: vec![0, 1, 2], closed: false },
        Polyline { indices: vec![3, 4, 5], closed: true },
        Polyline { indices: vec![1], closed: false },
    ];
    let dir = tempfile::tempdir().unwrap();
    for ascii in [false, true] {
        let path = dir.path().join(format!("poly-{ascii}.ply"));
        ply::write(&path, &data, &WriteOptions { ascii }).unwrap();
        let back = ply::read(&path).unwrap();
        assert_eq!(back.edges, vec![[0, 5], [0, 1], [1, 2], [3, 4], [4, 5], [5, 3]]);
        assert!(back.polylines.is_empty());
    }
}

#[test]
fn writers_reject_inconsistent_or_unstorable_data() {
    let dir = tempfile::tempdir().unwrap();
    let mut data = dataset(SEED_DATASET + 300, 4, false, false, false, false);
    data.triangles = vec![[0, 1, 4]];
    for name in ["bad.ply", "bad.off"] {
        let path = dir.path().join(name);
        let e = io::write(&path, &data, &WriteOptions::default()).unwrap_err();
        assert!(matches!(e, IoError::Unsupported { .. }) && e.to_string().contains("triangle 0"), "{e}");
        assert!(!path.exists(), "a failed write leaves no file");
    }
    let mut data = dataset(SEED_DATASET + 301, 4, false, false, false, true);
    let path = dir.path().join("edges.off");
    assert!(matches!(off::write(&path, &data, &WriteOptions::default()), Err(IoError::Unsupported { .. })));
    data.edges.clear();
    data.cloud.positions[2].y = f64::NAN;
    let e = ply::write(&dir.path().join("nan.ply"), &data, &WriteOptions::default()).unwrap_err();
    assert!(e.to_string().contains("point 2"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// OFF reading
// ---------------------------------------------------------------------------------------------

#[test]
fn off_headers_comments_and_colours() {
    let dir = tempfile::tempdir().unwrap();
    let text = "#this is a comment\n# another\nCOFF\n\n4 1 0\n-1 -1 0 0.9 0.0 0.0 #red\n0 -1 0 0.0 0.0 0.9\n\
1 -1 0 0.9 0 0#red\n\n1 0 0 255 0 0 255\n4 0 1 2 3 0.1 0.2 0.3 1\n";
    let d = off::read(&write_bytes(dir.path(), "c.off", text.as_bytes())).unwrap();
    assert_eq!(d.cloud.colors, Some(vec![[230, 0, 0], [0, 0, 230], [230, 0, 0], [255, 0, 0]]));
    assert_eq!(d.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    let text = "NOFF 2 0\n0 0 0 0 0 1\n1 2 3 1 0 0\n";
    let d = off::read(&write_bytes(dir.path(), "n.off", text.as_bytes())).unwrap();
    assert_eq!(d.cloud.normals, Some(vec![Vector3::Z, Vector3::X]));
    let text = "CNOFF\r\n1 0 0\r\n1 2 3 0 1 0 10 20 30\r\n";
    let d = off::read(&write_bytes(dir.path(), "cn.off", text.as_bytes())).unwrap();
    assert_eq!(d.cloud.normals, Some(vec![Vector3::Y]));
    assert_eq!(d.cloud.colors, Some(vec![[10, 20, 30]]));
}

// ---------------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------------

const ASCII_HEAD: &str =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uchar int vertex_indices\nend_header\n";
const BIN_HEAD: &str = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uchar int vertex_indices\n";

fn bin_body(face: &[V]) -> Vec<V> {
    let mut v: Vec<V> = (0..9).map(|i| V::F32(i as f32)).collect();
    v.extend_from_slice(face);
    v
}

#[test]
fn bad_ply_files_give_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let check = |name: &str, bytes: &[u8], location: &str, message: &str| {
        let path = write_bytes(d, name, bytes);
        assert_malformed(ply::read(&path), &path, location, message);
    };
    let ascii = |body: &str| format!("{ASCII_HEAD}{body}").into_bytes();
    let tri = [V::U8(3), V::I32(0), V::I32(1), V::I32(2)];

    check("empty.ply", b"", "header", "empty file");
    check("magic.ply", b"plx\nformat ascii 1.0\nend_header\n", "line 1", "missing PLY magic");
    check("garbled.ply", &[0x89, b'P', b'N', b'G', 0, 1, 2, b'\n'], "line 1", "missing PLY magic");
    check("noend.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n", "line 4", "end_header");
    check("nofmt.ply", b"ply\nelement vertex 0\nend_header\n", "header", "format");
    check("badfmt.ply", b"ply\nformat binary_middle_endian 1.0\nend_header\n", "line 2", "unknown PLY format");
    check("keyword.ply", b"ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n", "line 3", "elemnt");
    check(
        "type.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty int64 x\nend_header\n",
        "line 4",
        "unsupported property type `int64`",
    );
    check(
        "strtype.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar string name\nend_header\n",
        "line 4",
        "unsupported property type `string`",
    );
    check(
        "utf8.ply",
        b"ply\nformat ascii 1.0\ncomment caf\xe9\nelement vertex 0\nend_header\n",
        "line 3",
        "not valid UTF-8",
    );
    check(
        "noxyz.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n",
        "header",
        "`x`, `y` and `z`",
    );
    check(
        "count.ply",
        b"ply\nformat ascii 1.0\nelement vertex -3\nend_header\n",
        "line 3",
        "not a non-negative integer",
    );
    // Header lies about its counts.
    check("fewer.ply", &ascii("0 0 0\n1 0 0\n"), "vertex 2", "file ends after 2 of 3");
    check("fewerface.ply", &ascii("0 0 0\n1 0 0\n0 1 0\n"), "face 0", "file ends after 0 of 1");
    check("extra.ply", &ascii("0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n"), "line 14", "extra data");
    check("extrabin.ply", &[binary_file(BIN_HEAD, false, &bin_body(&tri)), vec![0]].concat(), "byte", "extra data");
    // Truncated binary body: the first record that does not fit is named with its byte offset.
    let full = binary_file(BIN_HEAD, false, &bin_body(&tri));
    let body_start = full.len() - 9 * 4 - 13;
    check("trunc-vertex.ply", &full[..body_start + 20], &format!("vertex 1 (byte {})", body_start + 12), "truncated");
    check("trunc-face.ply", &full[..full.len() - 2], "face 0 (byte", "truncated");
    // Values.
    check("token.ply", &ascii("0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n"), "line 11, vertex 1", "`zero` is not a number");
    check("short.ply", &ascii("0 0 0\n1 0\n0 1 0\n3 0 1 2\n"), "line 11, vertex 1", "record ends before property `z`");
    check("long.ply", &ascii("0 0 0\n1 0 0 9\n0 1 0\n3 0 1 2\n"), "line 11, vertex 1", "extra value `9`");
    check("nan.ply", &ascii("0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n"), "vertex 2", "vertex 2 has a non-finite");
    check("inf.ply", &ascii("0 0 0\n1 0 0\n0 -inf 0\n3 0 1 2\n"), "line 12, vertex 2", "non-finite");
    let mut nan = bin_body(&tri);
    nan[4] = V::F32(f32::NAN);
    check("nanbin.ply", &binary_file(BIN_HEAD, true, &nan), "vertex 1 (byte", "vertex 1 has a non-finite");
    // Faces.
    check("past.ply", &ascii("0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"), "line 13, face 0", "face 0 refers to vertex 3");
    let past = [V::U8(3), V::I32(0), V::I32(7), V::I32(2)];
    check("pastbin.ply", &binary_file(BIN_HEAD, false, &bin_body(&past)), "face 0 (byte", "refers to vertex 7");
    check("neg.ply", &ascii("0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"), "face 0", "negative vertex index -1");
    let neg = [V::U8(3), V::I32(0), V::I32(-2), V::I32(2)];
    check("negbin.ply", &binary_file(BIN_HEAD, true, &bin_body(&neg)), "face 0", "negative vertex index -2");
    check("two.ply", &ascii("0 0 0\n1 0 0\n0 1 0\n2 0 1\n"), "face 0", "face 0 has 2 vertices");
    let two = [V::U8(2), V::I32(0), V::I32(1)];
    check("twobin.ply", &binary_file(BIN_HEAD, false, &bin_body(&two)), "face 0", "face 0 has 2 vertices");
    check("listascii.ply", &ascii("0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n"), "face 0", "announces 200 entries");
    // Absurd counts must fail before allocating.
    let huge = "element vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\n";
    check("huge.ply", &binary_file(huge, false, &bin_body(&[])), "header", "1000000000000 vertices");
    let huge = huge.replace("1000000000000", "4000000000");
    check("huge4g.ply", &binary_file(&huge, false, &bin_body(&[])), "vertex 3 (byte", "4000000000");
    let huge_face = "element vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
element face 1000000000000\nproperty list uint uint vertex_indices\n";
    check("hugeface.ply", &binary_file(huge_face, false, &[V::U32(3)]), "face 1 (byte", "truncated");
    let huge_ascii = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n\
property float z\nend_header\n0 0 0\n";
    check("hugeascii.ply", huge_ascii.as_bytes(), "line 9 (end of file), vertex 1", "file ends after 1 of 4000000000");
    let list = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
element face 1\nproperty list uint int vertex_indices\n";
    check(
        "list.ply",
        &binary_file(list, false, &bin_body(&[V::U32(4_000_000_000), V::I32(0)])),
        "face 0 (byte",
        "announces 4000000000 entries",
    );
    let flist = "element vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
element face 0\nproperty list float int vertex_indices\n";
    check("floatcount.ply", &binary_file(flist, false, &[]), "line 8", "floating-point count type");
}

#[test]
fn bad_off_files_give_located_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let check = |name: &str, text: &[u8], location: &str, message: &str| {
        let path = write_bytes(d, name, text);
        assert_malformed(off::read(&path), &path, location, message);
    };
    check("empty.off", b"", "header", "empty file");
    check("comments.off", b"# only\n\n  # comments\n", "header", "empty file");
    check("magic.off", b"PLY\n3 1 0\n", "line 1", "missing OFF magic");
    check("garbled.off", b"\xff\xfeO\0F\0F\0\n", "line 1", "missing OFF magic");
    check("variant.off", b"4OFF\n", "line 1", "unsupported OFF variant");
    check("nocounts.off", b"OFF\n", "line 2", "counts");
    check("counts.off", b"OFF\n3\n", "line 2", "counts");
    check("negcount.off", b"OFF\n-3 1 0\n", "line 2", "not a non-negative integer");
    let tri = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
    check("fewer.off", b"OFF\n3 1 0\n0 0 0\n1 0 0\n", "vertex 2", "file ends after 2 of 3");
    check("fewerface.off", tri.as_bytes(), "face 0", "file ends after 0 of 1");
    check("extra.off", format!("{tri}3 0 1 2\n3 0 1 2\n").as_bytes(), "line 7", "extra data");
    check("token.off", b"OFF\n1 0 0\n0 0x 0\n", "line 3, vertex 0", "`0x` is not a number");
    check("short.off", b"OFF 1 0 0\n0 0\n", "line 2, vertex 0", "expected 3 values");
    check("utf8.off", b"OFF 1 0 0\n0 \xff 0\n", "line 2, vertex 0", "is not a number");
    check("nan.off", b"OFF 2 0 0\n0 0 0\n0 NaN 0\n", "line 3, vertex 1", "vertex 1 has a non-finite");
    check("inf.off", b"OFF 2 0 0\n0 0 0\n0 0 inf\n", "vertex 1", "non-finite");
    check("past.off", format!("{tri}3 0 1 3\n").as_bytes(), "line 6, face 0", "face 0 refers to vertex 3");
    check("neg.off", format!("{tri}3 0 -1 2\n").as_bytes(), "face 0", "negative vertex index -1");
    check("two.off", format!("{tri}2 0 1\n").as_bytes(), "face 0", "face 0 has 2 vertices");
    check("list.off", format!("{tri}1000000 0 1 2\n").as_bytes(), "face 0", "announces 1000000 vertices");
    check("facecolour.off", format!("{tri}3 0 1 2 1 2 3 4 5\n").as_bytes(), "face 0", "at most a 4-value colour");
    check("huge.off", b"OFF\n4000000000 1000000000000 0\n0 0 0\n", "vertex 1", "file ends after 1 of 4000000000");
    check(
        "hugeface.off",
        b"OFF\n3 1000000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
        "line 7 (end of file), face 1",
        "file ends after 1 of 1000000000000",
    );
}

// Fix the location of the too-many-vertices error (named at the counts line).
#[test]
fn off_too_many_vertices_names_the_counts_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_bytes(dir.path(), "hugev.off", b"OFF\n100000000000000 0 0\n");
    assert_malformed(off::read(&path), &path, "line 2", "at most 2^32 - 1");
}

// ---------------------------------------------------------------------------------------------
// Robustness: seeded random mutations never panic
// ---------------------------------------------------------------------------------------------

fn mutate(rng: &mut Rng, original: &[u8]) -> Vec<u8> {
    let mut b = original.to_vec();
    for _ in 0..1 + rng.below(4) {
        match rng.below(6) {
            0 if !b.is_empty() => {
                let i = rng.below(b.len());
                b[i] = rng.next_u64() as u8;
            }
            1 if !b.is_empty() => {
                let i = rng.below(b.len());
                b[i] ^= 1 << rng.below(8);
            }
            2 => b.truncate(rng.below(b.len() + 1)),
            3 => {
                let i = rng.below(b.len() + 1);
                let junk: Vec<u8> = (0..1 + rng.below(8)).map(|_| rng.next_u64() as u8).collect();
                b.splice(i..i, junk);
            }
            4 if !b.is_empty() => {
                let i = rng.below(b.len());
                let j = (i + 1 + rng.below(16)).min(b.len());
                b.drain(i..j);
            }
            _ => {
                // Replace a digit run with an extreme number.
                let extremes: [&[u8]; 6] = [b"4294967295", b"-1", b"1e308", b"nan", b"99999999999999999999", b"0"];
                let i = rng.below(b.len() + 1);
                b.splice(i..i, extremes[rng.below(extremes.len())].iter().copied());
            }
        }
    }
    b
}

#[test]
fn random_mutations_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let mut data = dataset(SEED_MUTATION, 6, true, true, true, true);
    data.triangles.truncate(4);
    data.edges.truncate(3);
    let mut originals = Vec::new();
    for (name, ascii) in [("m.ply", false), ("ma.ply", true), ("m.off", false)] {
        let path = dir.path().join(name);
        if name.ends_with(".off") {
            data.edges.clear();
        }
        io::write(&path, &data, &WriteOptions { ascii }).unwrap();
        originals.push((name, std::fs::read(&path).unwrap()));
    }
    // A binary file with a list in the vertex element and an unknown element takes the slow path.
    let header = "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n\
property list uchar short l\nelement thing 1\nproperty list ushort double d\n";
    let values = [
        V::F32(1.0),
        V::F32(2.0),
        V::F32(3.0),
        V::U8(1),
        V::I16(5),
        V::F32(4.0),
        V::F32(5.0),
        V::F32(6.0),
        V::U8(0),
        V::U16(1),
        V::F64(0.5),
    ];
    originals.push(("slow.ply", binary_file(header, true, &values)));
    let mut rng = Rng::new(SEED_MUTATION);
    let mut outcomes = [0usize; 2];
    for round in 0..3000 {
        let (name, original) = &originals[round % originals.len()];
        let bytes = mutate(&mut rng, original);
        let path = dir.path().join(format!("mut-{name}"));
        std::fs::write(&path, &bytes).unwrap();
        let result = std::panic::catch_unwind(|| io::read(&path));
        match result {
            Ok(Ok(d)) => {
                outcomes[0] += 1;
                // Whatever was accepted is consistent.
                assert!(d.cloud.validate().is_ok());
                assert!(d.cloud.first_non_finite().is_none());
                let n = d.cloud.len() as u32;
                assert!(d.triangles.iter().flatten().chain(d.edges.iter().flatten()).all(|&v| v < n));
            }
            Ok(Err(e)) => {
                outcomes[1] += 1;
                assert!(!e.to_string().contains('\n'), "round {round}: multi-line error {e}");
            }
            Err(_) => panic!("round {round} ({name}, seed {SEED_MUTATION:#x}) panicked on {:?}", bytes),
        }
    }
    assert!(outcomes[1] > 1000, "most mutations should be rejected: {outcomes:?}");
}

// ---------------------------------------------------------------------------------------------
// Real data
// ---------------------------------------------------------------------------------------------

/// Reads every `.ply` and `.off` under `$POINTWEAVE_DATA`, checks indices, and round-trips each
/// through binary PLY and OFF. The one file whose header lies (`prim.off`) must be rejected.
#[test]
#[ignore = "needs POINTWEAVE_DATA"]
fn real_data_reads_and_round_trips() {
    let Some(root) = std::env::var_os("POINTWEAVE_DATA") else {
        eprintln!("POINTWEAVE_DATA is not set; skipping");
        return;
    };
    let mut files = Vec::new();
    let mut stack = vec![PathBuf::from(root)];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for entry in entries.flatten() {
            let p = entry.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(p.extension().and_then(|e| e.to_str()), Some("ply" | "off")) {
                files.push(p);
            }
        }
    }
    files.sort();
    let out = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for f in &files {
        match io::read(f) {
            Ok(d) => {
                let n = d.cloud.len() as u32;
                assert!(d.triangles.iter().flatten().all(|&v| v < n), "{}", f.display());
                let path = out.path().join("rt.ply");
                ply::write(&path, &d, &WriteOptions::default()).unwrap();
                assert_same(&d, &ply::read(&path).unwrap());
                if d.edges.is_empty() && d.texcoords.is_none() {
                    let path = out.path().join("rt.off");
                    off::write(&path, &d, &WriteOptions::default()).unwrap();
                    assert_same(&d, &off::read(&path).unwrap());
                }
            }
            // CGAL's prim.off announces 7 faces but holds 8: rejected on purpose.
            Err(e) if f.ends_with("prim.off") => {
                assert!(e.to_string().contains("extra data"), "{e}");
            }
            Err(e) => failures.push(e.to_string()),
        }
    }
    eprintln!("read {} files, {} rejected", files.len(), failures.len());
    for f in &failures {
        eprintln!("  {f}");
    }
    assert!(failures.is_empty(), "{} of {} files could not be read", failures.len(), files.len());
}
