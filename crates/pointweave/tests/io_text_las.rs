//! Integration tests for the OBJ, XYZ, PCD and LAS/LAZ readers and writers: exact round trips,
//! located one-line errors for bad input, and no panic on thousands of seeded random mutations.

use std::path::{Path, PathBuf};

use pointweave::io::{self, Dataset, IoError, Quantization, WriteOptions};
use pointweave::{Point3, PointCloud, Polyline, Vector3};
use pointweave_testkit::Rng;

fn bits(p: Point3) -> [u64; 3] {
    p.to_array().map(f64::to_bits)
}

fn assert_bit_exact(a: &[Point3], b: &[Point3]) {
    assert_eq!(a.len(), b.len());
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        assert_eq!(bits(*p), bits(*q), "point {i}: {p} vs {q}");
    }
}

/// A seeded cloud at `scale` with awkward (non-decimal) coordinates, unit normals and colours.
fn cloud(seed: u64, n: usize, scale: f64, normals: bool, colors: bool) -> PointCloud {
    let mut rng = Rng::new(seed);
    let positions: Vec<Point3> =
        (0..n).map(|_| Point3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * scale).collect();
    let normals = normals.then(|| {
        (0..n)
            .map(|_| Vector3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize())
            .collect()
    });
    let colors =
        colors.then(|| (0..n).map(|_| [rng.below(256) as u8, rng.below(256) as u8, rng.below(256) as u8]).collect());
    PointCloud { positions, normals, colors }
}

fn roundtrip(dir: &Path, name: &str, data: &Dataset, options: WriteOptions) -> Dataset {
    let path = dir.join(name);
    io::write(&path, data, &options).unwrap_or_else(|e| panic!("writing {name}: {e}"));
    io::read(&path).unwrap_or_else(|e| panic!("reading {name}: {e}"))
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Reads `bytes` as file `name` and returns the error message, checking it is a one-line
/// `Malformed` error that names the file.
fn malformed(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let path = write_file(dir, name, bytes);
    match io::read(&path) {
        Ok(d) => panic!("{name}: expected an error, read {} points", d.cloud.len()),
        Err(e @ IoError::Malformed { .. }) => {
            let message = e.to_string();
            assert!(!message.contains('\n'), "multi-line error: {message}");
            assert!(message.contains(name), "error does not name the file: {message}");
            message
        }
        Err(e) => panic!("{name}: expected Malformed, got {e}"),
    }
}

fn assert_contains(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "`{message}` lacks `{part}`");
    }
}

mod roundtrips {
    use super::*;

    #[test]
    fn xyz_with_and_without_attributes_at_three_scales() {
        let dir = tempfile::tempdir().unwrap();
        for (k, scale) in [1e-3, 1.0, 1e3].into_iter().enumerate() {
            for (normals, colors) in [(false, false), (true, false), (true, true)] {
                let c = cloud(11 + k as u64, 200, scale, normals, colors);
                let got = roundtrip(dir.path(), "a.xyz", &Dataset::from_cloud(c.clone()), WriteOptions::default());
                assert_bit_exact(&got.cloud.positions, &c.positions);
                assert_eq!(got.cloud, c);
            }
        }
    }

    #[test]
    fn obj_mesh_with_normals_texcoords_colours_and_polylines() {
        let dir = tempfile::tempdir().unwrap();
        let c = cloud(21, 60, 1.0, true, true);
        let mut rng = Rng::new(22);
        let triangles: Vec<[u32; 3]> =
            (0..80).map(|_| [rng.below(60) as u32, rng.below(60) as u32, rng.below(60) as u32]).collect();
        let texcoords: Vec<[f64; 2]> = (0..60).map(|_| [rng.uniform(), rng.uniform()]).collect();
        let polylines = vec![
            Polyline { indices: vec![0, 5, 7, 9], closed: true },
            Polyline { indices: vec![3, 4, 8], closed: false },
        ];
        for (normals, tex, colors) in
            [(true, true, true), (true, false, false), (false, true, false), (false, false, false)]
        {
            let data = Dataset {
                cloud: PointCloud {
                    positions: c.positions.clone(),
                    normals: normals.then(|| c.normals.clone().unwrap()),
                    colors: colors.then(|| c.colors.clone().unwrap()),
                },
                triangles: triangles.clone(),
                polylines: polylines.clone(),
                texcoords: tex.then(|| texcoords.clone()),
                ..Dataset::default()
            };
            let got = roundtrip(dir.path(), "m.obj", &data, WriteOptions::default());
            assert_bit_exact(&got.cloud.positions, &data.cloud.positions);
            assert_eq!(got, data, "normals {normals} texcoords {tex} colours {colors}");
        }
    }

    #[test]
    fn obj_edges_read_back_as_two_vertex_polylines() {
        let dir = tempfile::tempdir().unwrap();
        let data =
            Dataset { cloud: cloud(23, 4, 1.0, false, false), edges: vec![[0, 1], [2, 3]], ..Dataset::default() };
        let got = roundtrip(dir.path(), "e.obj", &data, WriteOptions::default());
        assert_eq!(
            got.polylines,
            vec![Polyline { indices: vec![0, 1], closed: false }, Polyline { indices: vec![2, 3], closed: false }]
        );
    }

    #[test]
    fn pcd_ascii_and_binary_with_and_without_attributes() {
        let dir = tempfile::tempdir().unwrap();
        for ascii in [true, false] {
            for (normals, colors) in [(false, false), (true, false), (false, true), (true, true)] {
                for (k, scale) in [1e-3, 1.0, 1e3].into_iter().enumerate() {
                    let c = cloud(31 + k as u64, 150, scale, normals, colors);
                    let got = roundtrip(dir.path(), "p.pcd", &Dataset::from_cloud(c.clone()), WriteOptions { ascii });
                    assert_bit_exact(&got.cloud.positions, &c.positions);
                    assert_eq!(got.cloud, c, "ascii {ascii} normals {normals} colours {colors}");
                }
            }
        }
    }

    /// UTM-like coordinates with millimetre detail: x ≈ 5e5, y ≈ 5.7e6, z ≈ 100.
    fn utm(seed: u64, n: usize, colors: bool) -> PointCloud {
        let mut rng = Rng::new(seed);
        let mm = |rng: &mut Rng, base: f64, spread: f64| ((base + rng.range(0.0, spread)) * 1000.0).round() / 1000.0;
        let positions = (0..n)
            .map(|_| {
                Point3::new(mm(&mut rng, 500_000.0, 850.0), mm(&mut rng, 5_700_000.0, 1200.0), mm(&mut rng, 90.0, 25.0))
            })
            .collect();
        let colors = colors.then(|| (0..n).map(|i| [(i % 256) as u8, (i * 7 % 256) as u8, 255]).collect());
        PointCloud { positions, normals: None, colors }
    }

    #[test]
    fn las_and_laz_keep_utm_coordinates_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["u.las", "u.laz"] {
            for colors in [false, true] {
                let c = utm(41, 5000, colors);
                let got = roundtrip(dir.path(), name, &Dataset::from_cloud(c.clone()), WriteOptions::default());
                assert_bit_exact(&got.cloud.positions, &c.positions);
                assert_eq!(got.cloud.colors, c.colors);
                // Writing back with the recorded quantization reproduces the same integers.
                let q = got.quantization.expect("LAS records its quantization");
                let again = roundtrip(dir.path(), name, &got, WriteOptions::default());
                assert_eq!(again.quantization, Some(q));
                assert_bit_exact(&again.cloud.positions, &c.positions);
            }
        }
    }

    #[test]
    fn laz_is_compressed_and_las_with_given_quantization_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let q = Quantization { scale: [0.01, 0.01, 0.001], offset: [400_000.0, 5_000_000.0, 0.0] };
        let mut rng = Rng::new(42);
        let positions: Vec<Point3> = (0..3000)
            .map(|_| {
                let n = [rng.below(1 << 30) as f64, rng.below(1 << 30) as f64, rng.below(1 << 20) as f64];
                Point3::new((40_000_000.0 + n[0]) / 100.0, (500_000_000.0 + n[1]) / 100.0, n[2] / 1000.0)
            })
            .collect();
        let data =
            Dataset { quantization: Some(q), ..Dataset::from_cloud(PointCloud::from_positions(positions.clone())) };
        let las = roundtrip(dir.path(), "q.las", &data, WriteOptions::default());
        let laz = roundtrip(dir.path(), "q.laz", &data, WriteOptions::default());
        assert_eq!(las.quantization, Some(q));
        assert_bit_exact(&las.cloud.positions, &positions);
        assert_bit_exact(&laz.cloud.positions, &positions);
        let size = |n: &str| std::fs::metadata(dir.path().join(n)).unwrap().len();
        assert!(size("q.laz") < size("q.las"), "laz {} las {}", size("q.laz"), size("q.las"));
    }

    #[test]
    fn las_refuses_what_it_cannot_store() {
        let dir = tempfile::tempdir().unwrap();
        let far = Dataset::from_cloud(PointCloud::from_positions(vec![Point3::ZERO, Point3::new(1e7, 0.0, 0.0)]));
        let e = io::write(&dir.path().join("f.las"), &far, &WriteOptions::default()).unwrap_err();
        assert!(matches!(e, IoError::Unsupported { .. }), "{e}");
        let q = Quantization { scale: [0.001; 3], offset: [0.0; 3] };
        let out = Dataset { quantization: Some(q), ..far.clone() };
        let e = io::write(&dir.path().join("f.las"), &out, &WriteOptions::default()).unwrap_err().to_string();
        assert_contains(&e, &["point 1", "does not fit"]);
        let with_normals = Dataset::from_cloud(cloud(43, 5, 1.0, true, false));
        assert!(matches!(
            io::write(&dir.path().join("n.las"), &with_normals, &WriteOptions::default()),
            Err(IoError::Unsupported { .. })
        ));
        assert!(!dir.path().join("f.las").exists() && !dir.path().join("n.las").exists());
    }

    #[test]
    fn point_formats_refuse_triangles() {
        let dir = tempfile::tempdir().unwrap();
        let data = Dataset { cloud: cloud(44, 3, 1.0, false, false), triangles: vec![[0, 1, 2]], ..Dataset::default() };
        for name in ["t.xyz", "t.pcd", "t.las"] {
            let e = io::write(&dir.path().join(name), &data, &WriteOptions::default()).unwrap_err();
            assert!(matches!(e, IoError::Unsupported { .. }), "{name}: {e}");
        }
    }
}

mod bad_input {
    use super::*;

    const PCD_HEAD: &str = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";

    #[test]
    fn empty_files() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["e.xyz", "e.obj", "e.pcd", "e.las", "e.laz"] {
            let m = malformed(dir.path(), name, b"");
            assert_contains(&m, &["empty"]);
        }
        assert_contains(&malformed(dir.path(), "c.xyz", b"# only a comment\n\n"), &["no points"]);
        assert_contains(&malformed(dir.path(), "c.obj", b"# only a comment\ng x\n"), &["no vertices"]);
    }

    #[test]
    fn non_numeric_tokens_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        assert_contains(&malformed(dir.path(), "n.xyz", b"1 2 3\n4 five 6\n"), &["line 2", "`five`"]);
        assert_contains(&malformed(dir.path(), "n.obj", b"v 0 0 0\nv 1 0 x\n"), &["vertex 2 (line 2)", "`x`"]);
        assert_contains(
            &malformed(dir.path(), "f.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 a\n"),
            &["face 1 (line 4)", "`a`"],
        );
        let pcd = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 z\n");
        assert_contains(&malformed(dir.path(), "n.pcd", pcd.as_bytes()), &["point 1 (line 12)", "`z`"]);
    }

    #[test]
    fn wrong_column_counts_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        assert_contains(
            &malformed(dir.path(), "w.xyz", b"1 2 3\n4 5 6\n7 8\n"),
            &["line 3", "expected 3 columns like line 1, found 2"],
        );
        assert_contains(&malformed(dir.path(), "w4.xyz", b"1 2 3 4\n"), &["line 1", "3, 6 or 9"]);
        assert_contains(&malformed(dir.path(), "c.xyz", b"1 2 3 0 0 1 10 20 300\n"), &["line 1", "`300`"]);
        assert_contains(&malformed(dir.path(), "w.obj", b"v 1 2\n"), &["vertex 1 (line 1)", "2 values"]);
        let pcd = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6 7\n");
        assert_contains(&malformed(dir.path(), "w.pcd", pcd.as_bytes()), &["point 1 (line 12)", "expected 3 values"]);
    }

    #[test]
    fn non_finite_coordinates_name_the_point() {
        let dir = tempfile::tempdir().unwrap();
        assert_contains(
            &malformed(dir.path(), "nan.xyz", b"1 2 3\n# c\nNaN 2 3\n"),
            &["point 1 (line 3)", "non-finite"],
        );
        assert_contains(&malformed(dir.path(), "inf.xyz", b"1 2 inf\n"), &["point 0 (line 1)", "non-finite"]);
        assert_contains(
            &malformed(dir.path(), "nan.obj", b"v 0 0 0\nv nan 0 0\n"),
            &["vertex 2 (line 2)", "non-finite"],
        );
        let pcd = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 -inf 6\n");
        assert_contains(&malformed(dir.path(), "inf.pcd", pcd.as_bytes()), &["point 1 (line 12)", "non-finite"]);
        // Binary: the error names the point and its byte offset.
        let mut bin = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n").into_bytes();
        let body = bin.len();
        for v in [1.0f32, 2.0, 3.0, f32::NAN, 5.0, 6.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        let m = malformed(dir.path(), "nan.pcd", &bin);
        assert_contains(&m, &[&format!("point 1 (byte {})", body + 12), "non-finite"]);
        // Organized clouds drop NaN points but still refuse infinities.
        let org = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n1 2 3\nnan nan nan\n4 5 6\n7 8 9\n");
        let path = write_file(dir.path(), "org.pcd", org.as_bytes());
        assert_eq!(io::read(&path).unwrap().cloud.len(), 3);
        let org = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 2\nPOINTS 4\nDATA ascii\n1 2 3\ninf 0 0\n4 5 6\n7 8 9\n");
        assert_contains(&malformed(dir.path(), "orginf.pcd", org.as_bytes()), &["point 1 (line 12)"]);
    }

    #[test]
    fn obj_face_indices_out_of_range_or_zero() {
        let dir = tempfile::tempdir().unwrap();
        let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n";
        let m = malformed(dir.path(), "past.obj", format!("{head}f 1 2 3\nf 1 2 4\n").as_bytes());
        assert_contains(&m, &["face 2 (line 6)", "vertex index 4", "3 vertices defined so far"]);
        let m = malformed(dir.path(), "zero.obj", format!("{head}f 0 1 2\n").as_bytes());
        assert_contains(&m, &["face 1 (line 5)", "index 0"]);
        let m = malformed(dir.path(), "neg.obj", format!("{head}f -1 -2 -4\n").as_bytes());
        assert_contains(&m, &["face 1 (line 5)", "vertex index -4"]);
        let m = malformed(dir.path(), "vn.obj", format!("{head}f 1//1 2//2 3//1\n").as_bytes());
        assert_contains(&m, &["face 1 (line 5)", "normal index 2"]);
        let m = malformed(dir.path(), "line.obj", format!("{head}l 1 9\n").as_bytes());
        assert_contains(&m, &["polyline 1 (line 5)", "vertex index 9"]);
        let m = malformed(dir.path(), "two.obj", format!("{head}f 1 2\n").as_bytes());
        assert_contains(&m, &["face 1 (line 5)", "at least 3"]);
    }

    #[test]
    fn pcd_header_lying_about_points() {
        let dir = tempfile::tempdir().unwrap();
        let fewer = format!("{PCD_HEAD}WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n");
        assert_contains(&malformed(dir.path(), "few.pcd", fewer.as_bytes()), &["after 2 points", "POINTS 3"]);
        let more = format!("{PCD_HEAD}WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n4 5 6\n");
        assert_contains(&malformed(dir.path(), "more.pcd", more.as_bytes()), &["line 12", "more data records"]);
        let mismatch = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n4 5 6\n");
        assert_contains(&malformed(dir.path(), "mis.pcd", mismatch.as_bytes()), &["header line 9", "WIDTH 2"]);
        let mut bin = format!("{PCD_HEAD}WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA binary\n").into_bytes();
        let body = bin.len();
        bin.extend_from_slice(&[0u8; 12 * 2 + 5]);
        let m = malformed(dir.path(), "trunc.pcd", &bin);
        assert_contains(&m, &[&format!("point 2 (byte {})", body + 24), "truncated", "POINTS 3"]);
    }

    #[test]
    fn pcd_claiming_a_trillion_points_fails_before_allocating() {
        let dir = tempfile::tempdir().unwrap();
        for data in ["ascii", "binary", "binary_compressed"] {
            let text = format!("{PCD_HEAD}WIDTH 1000000000000\nHEIGHT 1\nPOINTS 1000000000000\nDATA {data}\n1 2 3\n");
            let start = std::time::Instant::now();
            let m = malformed(dir.path(), &format!("huge_{data}.pcd"), text.as_bytes());
            assert!(start.elapsed().as_secs_f64() < 5.0, "{data}: took {:?}", start.elapsed());
            assert!(m.contains("POINTS") || m.contains("uncompressed"), "{m}");
        }
    }

    #[test]
    fn mixed_line_endings_are_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = write_file(dir.path(), "m.xyz", b"1 2 3\r\n4 5 6\n7 8 9\r\n");
        assert_eq!(io::read(&path).unwrap().cloud.len(), 3);
        let path = write_file(dir.path(), "m.obj", b"v 0 0 0\r\nv 1 0 0\nv 0 1 0\r\nf 1 2 \\\r\n 3\r\nl 1 2 3 1\n");
        let d = io::read(&path).unwrap();
        assert_eq!((d.cloud.len(), d.triangles.len(), d.polylines[0].closed), (3, 1, true));
        let pcd = format!("{PCD_HEAD}WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n")
            .replace("WIDTH 2\n", "WIDTH 2\r\n");
        let pcd = pcd.replacen("\n1 2 3\n", "\n1 2 3\r\n", 1);
        let path = write_file(dir.path(), "m.pcd", pcd.as_bytes());
        assert_eq!(io::read(&path).unwrap().cloud.positions[1], Point3::new(4.0, 5.0, 6.0));
        // A binary body after a `DATA binary\r\n` line starts after the `\n`.
        let mut bin = format!("{PCD_HEAD}WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\r\n").into_bytes();
        for v in [1.0f32, 2.0, 3.0] {
            bin.extend_from_slice(&v.to_le_bytes());
        }
        let path = write_file(dir.path(), "crlf.pcd", &bin);
        assert_eq!(io::read(&path).unwrap().cloud.positions, vec![Point3::new(1.0, 2.0, 3.0)]);
    }

    #[test]
    fn non_utf8_bytes_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        assert_contains(&malformed(dir.path(), "u.xyz", b"1 2 3\n4 5 \xff6\n"), &["line 2", "UTF-8"]);
        assert_contains(&malformed(dir.path(), "u.obj", b"v 0 0 0\n# caf\xe9\n"), &["line 2", "UTF-8"]);
        let mut pcd = PCD_HEAD.as_bytes().to_vec();
        pcd.extend_from_slice(b"WIDTH \xc3\x28\n");
        assert_contains(&malformed(dir.path(), "u.pcd", &pcd), &["line 7", "UTF-8"]);
    }

    #[test]
    fn truncated_las_and_laz() {
        let dir = tempfile::tempdir().unwrap();
        let data = Dataset::from_cloud(cloud(51, 2000, 100.0, false, true));
        for name in ["t.las", "t.laz"] {
            let path = dir.path().join(name);
            io::write(&path, &data, &WriteOptions::default()).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            for cut in [bytes.len() - 1, bytes.len() * 2 / 3, bytes.len() / 2, 400, 200, 50] {
                let m = malformed(dir.path(), &format!("cut_{cut}_{name}"), &bytes[..cut]);
                if name == "t.las" && cut > 400 {
                    assert_contains(&m, &["truncated", "byte"]);
                }
            }
        }
    }

    #[test]
    fn las_claiming_huge_point_count_fails_fast() {
        let dir = tempfile::tempdir().unwrap();
        let data = Dataset::from_cloud(cloud(52, 10, 1.0, false, false));
        let path = dir.path().join("h.las");
        io::write(&path, &data, &WriteOptions::default()).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[107..111].copy_from_slice(&u32::MAX.to_le_bytes()); // legacy number of point records
        let m = malformed(dir.path(), "huge.las", &bytes);
        assert_contains(&m, &["truncated", "point 10"]);
    }
}

mod fuzz {
    use super::*;

    /// One random edit: flip, overwrite with an interesting token, insert, delete, duplicate or
    /// truncate.
    fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) {
        const TOKENS: &[&[u8]] = &[
            b"nan",
            b"-inf",
            b"0",
            b"-1",
            b"99999999999999999999",
            b"4294967296",
            b"\r",
            b"\n",
            b"/",
            b"//",
            b"\\\n",
            b"#",
            b",",
            b" ",
            b"\xff",
            b"\xc3",
            b"1e308",
            b"-0",
            b"DATA binary\n",
            b"POINTS 7\n",
            b"f 1 2 3\n",
        ];
        let n = bytes.len();
        match rng.below(7) {
            0 if n > 0 => {
                let i = rng.below(n);
                bytes[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => {
                let i = rng.below(n);
                bytes[i] = rng.next_u64() as u8;
            }
            2 => {
                let token = TOKENS[rng.below(TOKENS.len())];
                let i = rng.below(n + 1);
                bytes.splice(i..i, token.iter().copied());
            }
            3 if n > 0 => {
                let i = rng.below(n);
                let len = rng.below(16.min(n - i)) + 1;
                bytes.drain(i..i + len);
            }
            4 if n > 0 => {
                let i = rng.below(n);
                let len = rng.below(64.min(n - i)) + 1;
                let copy: Vec<u8> = bytes[i..i + len].to_vec();
                let j = rng.below(n + 1);
                bytes.splice(j..j, copy);
            }
            5 => bytes.truncate(rng.below(n + 1)),
            _ if n >= 4 => {
                // Overwrite four bytes with a random little-endian integer (counts, offsets).
                let i = rng.below(n - 3);
                let v = [0u32, 1, 0xffff_ffff, 0x7fff_ffff, rng.next_u64() as u32][rng.below(5)];
                bytes[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
            _ => bytes.push(rng.next_u64() as u8),
        }
    }

    fn no_panic_on_mutations(name: &str, data: &Dataset, options: WriteOptions, seed: u64, rounds: usize) {
        let dir = tempfile::tempdir().unwrap();
        let original = dir.path().join(name);
        io::write(&original, data, &options).unwrap();
        let valid = std::fs::read(&original).unwrap();
        no_panic_on_mutated_bytes(name, &valid, seed, rounds);
    }

    fn no_panic_on_mutated_bytes(name: &str, valid: &[u8], seed: u64, rounds: usize) {
        let dir = tempfile::tempdir().unwrap();
        let original = write_file(dir.path(), name, valid);
        io::read(&original).expect("the unmutated file reads");
        let mut rng = Rng::new(seed);
        let (mut ok, mut failed) = (0usize, 0usize);
        for round in 0..rounds {
            let mut bytes = valid.to_vec();
            for _ in 0..=rng.below(4) {
                mutate(&mut rng, &mut bytes);
            }
            // A fresh file per round: rewriting one file in place makes ext4 flush on every
            // truncation, which is slow on a busy disk.
            let target = write_file(dir.path(), &format!("m{round}_{name}"), &bytes);
            let result = std::panic::catch_unwind(|| io::read(&target));
            std::fs::remove_file(&target).unwrap();
            match result {
                Ok(Ok(d)) => {
                    d.cloud.validate().unwrap();
                    ok += 1;
                }
                Ok(Err(e)) => {
                    assert!(!e.to_string().contains('\n'), "{name} round {round}: multi-line error {e}");
                    failed += 1;
                }
                Err(_) => {
                    let keep = std::env::temp_dir().join(format!("pointweave_fuzz_{seed}_{round}_{name}"));
                    std::fs::write(&keep, &bytes).unwrap();
                    panic!("{name}: seed {seed} round {round} panicked; input kept at {}", keep.display());
                }
            }
        }
        println!("{name}: {rounds} mutations, {ok} read, {failed} rejected");
        assert!(failed > 0, "{name}: no mutation was rejected");
    }

    fn mesh() -> Dataset {
        let c = cloud(61, 12, 1.0, true, true);
        let mut rng = Rng::new(62);
        Dataset {
            triangles: (0..10).map(|_| [rng.below(12) as u32, rng.below(12) as u32, rng.below(12) as u32]).collect(),
            polylines: vec![Polyline { indices: vec![0, 1, 2], closed: true }],
            texcoords: Some((0..12).map(|_| [rng.uniform(), rng.uniform()]).collect()),
            cloud: c,
            ..Dataset::default()
        }
    }

    #[test]
    fn xyz_mutations_never_panic() {
        let data = Dataset::from_cloud(cloud(63, 12, 1.0, true, true));
        no_panic_on_mutations("f.xyz", &data, WriteOptions::default(), 0x0058_595a, 3000);
    }

    #[test]
    fn obj_mutations_never_panic() {
        no_panic_on_mutations("f.obj", &mesh(), WriteOptions::default(), 0x004f_424a, 3000);
    }

    #[test]
    fn pcd_mutations_never_panic() {
        let data = Dataset::from_cloud(cloud(64, 10, 1.0, true, true));
        no_panic_on_mutations("a.pcd", &data, WriteOptions { ascii: true }, 0x5043_4441, 3000);
        no_panic_on_mutations("b.pcd", &data, WriteOptions { ascii: false }, 0x5043_4442, 3000);
        // binary_compressed (LZF, stored as literal runs plus one back reference).
        let mut soa = Vec::new();
        for i in 0..30 {
            soa.extend_from_slice(&(i as f32 * 0.5).to_le_bytes());
        }
        let mut lzf = Vec::new();
        for chunk in soa.chunks(32) {
            lzf.push(chunk.len() as u8 - 1);
            lzf.extend_from_slice(chunk);
        }
        // A long back reference: 12 bytes from 12 back (length 7 + 3 + 2, distance 11 + 1).
        lzf.extend_from_slice(&[7 << 5, 3, 11]);
        soa.extend_from_within(soa.len() - 12..);
        let mut file =
            format!("{}WIDTH 11\nHEIGHT 1\nPOINTS 11\nDATA binary_compressed\n", bad_input_head()).into_bytes();
        file.extend_from_slice(&(lzf.len() as u32).to_le_bytes());
        file.extend_from_slice(&(soa.len() as u32).to_le_bytes());
        file.extend_from_slice(&lzf);
        no_panic_on_mutated_bytes("c.pcd", &file, 0x5043_4443, 3000);
    }

    fn bad_input_head() -> &'static str {
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    }

    #[test]
    fn las_and_laz_mutations_never_panic() {
        let data = Dataset::from_cloud(cloud(65, 30, 10.0, false, true));
        no_panic_on_mutations("f.las", &data, WriteOptions::default(), 0x004c_4153, 2000);
        no_panic_on_mutations("f.laz", &data, WriteOptions::default(), 0x004c_415a, 2000);
    }
}
