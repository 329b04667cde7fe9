//! Hostile inputs across the readers (issue 9, item 2), as one table: absurd counts, enormous
//! lines, non-UTF-8 bytes, integer overflow and out-of-range indices, mixed line endings, files
//! that end mid-record. Every case gives either the expected data or a one-line error that names
//! the file and a position (line, byte, header, record), quickly and without a large allocation.
//! The per-format suites (io_ply_off.rs, io_text_las.rs, io_stl.rs) test each reader in depth;
//! this table is the cross-format summary, printed with `--nocapture`.

use std::time::Instant;

use pointweave::io;

enum Expect {
    /// Reads, with this many points.
    Points(usize),
    /// Fails with a message containing every needle.
    Error(&'static [&'static str]),
}

fn ply_binary_header(vertices: &str) -> Vec<u8> {
    format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
    )
    .into_bytes()
}

fn stl_binary(triangles: u32, body_triangles: usize) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&triangles.to_le_bytes());
    b.extend(std::iter::repeat_n(0u8, 50 * body_triangles));
    b
}

fn las_huge_count() -> Vec<u8> {
    // A LAS 1.2 header (227 bytes) claiming 2^32 − 1 points of format 0 with no data behind it.
    let mut h = vec![0u8; 227];
    h[..4].copy_from_slice(b"LASF");
    h[24] = 1;
    h[25] = 2;
    h[94..96].copy_from_slice(&227u16.to_le_bytes());
    h[96..100].copy_from_slice(&227u32.to_le_bytes());
    h[104] = 0;
    h[105..107].copy_from_slice(&20u16.to_le_bytes());
    h[107..111].copy_from_slice(&u32::MAX.to_le_bytes());
    for k in 0..3 {
        h[131 + 8 * k..139 + 8 * k].copy_from_slice(&0.001f64.to_le_bytes());
    }
    h
}

#[test]
fn hostile_inputs_give_a_located_one_line_error_or_the_data() {
    let dir = tempfile::tempdir().unwrap();
    let long_line = {
        let mut s = String::from("1 2 ");
        s.push_str(&"7".repeat(20_000_000));
        s.push('\n');
        s.into_bytes()
    };
    let cases: Vec<(&str, &str, Vec<u8>, Expect)> = vec![
        // Absurd counts: refused from the header, before any allocation.
        ("huge-count.ply", "absurd count", ply_binary_header("1000000000000"), Expect::Error(&["header", "1000000000000"])),
        ("huge-count.off", "absurd count", b"OFF\n1000000000000 0 0\n".to_vec(), Expect::Error(&["line 2"])),
        (
            "huge-count.pcd",
            "absurd count",
            b"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000000000000\nHEIGHT 1\nPOINTS 1000000000000\nDATA binary\n".to_vec(),
            Expect::Error(&["1000000000000"]),
        ),
        ("huge-count.stl", "absurd count", stl_binary(u32::MAX, 1), Expect::Error(&["huge-count.stl"])),
        ("huge-count.las", "absurd count", las_huge_count(), Expect::Error(&["huge-count.las"])),
        // Enormous lines: a 20 MB token is not a number, named by its line.
        ("long-line.xyz", "20 MB line", long_line.clone(), Expect::Error(&["line 1"])),
        ("long-line.obj", "20 MB line", [b"v ".to_vec(), long_line.clone()].concat(), Expect::Error(&["line 1"])),
        ("long-line.off", "20 MB line", [b"OFF\n".to_vec(), long_line].concat(), Expect::Error(&["line 2"])),
        // Non-UTF-8 bytes.
        ("latin1.xyz", "non-UTF-8", b"0 0 0\n1 1 1 caf\xe9\n".to_vec(), Expect::Error(&["line 2"])),
        ("latin1.obj", "non-UTF-8", b"v 0 0 0\n# caf\xe9\nv 1 0 0\n".to_vec(), Expect::Error(&["line 2"])),
        ("latin1.off", "non-UTF-8", b"OFF\n1 0 0\n0 0 \xff\n".to_vec(), Expect::Error(&["line 3"])),
        // Indices: integer overflow, negative, past the end.
        (
            "overflow.obj",
            "index overflow",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n".to_vec(),
            Expect::Error(&["line 4"]),
        ),
        ("negative.obj", "index out of range", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9\n".to_vec(), Expect::Error(&["line 4"])),
        (
            "overflow.off",
            "index overflow",
            b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999999999999999\n".to_vec(),
            Expect::Error(&["line 6"]),
        ),
        ("past.off", "index out of range", b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n".to_vec(), Expect::Error(&["line 6"])),
        (
            "overflow.ply",
            "index overflow",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999999999999\n".to_vec(),
            Expect::Error(&["face 0"]),
        ),
        // Mixed line endings are fine.
        ("mixed.xyz", "mixed line endings", b"0 0 0\r\n1 0 0\n0 1 0\r\n1 1 1\n".to_vec(), Expect::Points(4)),
        // A lone CR (classic Mac OS) is not a line break: the joined line is named.
        ("cr-only.xyz", "CR-only line ending", b"0 0 0\n0 1 0\r1 1 1\n".to_vec(), Expect::Error(&["line 2"])),
        ("mixed.obj", "mixed line endings", b"v 0 0 0\r\nv 1 0 0\nv 0 1 0\r\n".to_vec(), Expect::Points(3)),
        // Files that end mid-record.
        ("mid.xyz", "ends mid-record", b"0 0 0\n1 0".to_vec(), Expect::Error(&["line 2"])),
        ("mid.off", "ends mid-record", b"OFF\n3 0 0\n0 0 0\n1 0 0\n0 1".to_vec(), Expect::Error(&["line 5"])),
        (
            "mid.ply",
            "ends mid-record",
            [ply_binary_header("2"), vec![0u8; 12 + 5]].concat(),
            Expect::Error(&["vertex 1", "byte"]),
        ),
        ("mid.stl", "ends mid-record", stl_binary(2, 1), Expect::Error(&["mid.stl"])),
    ];
    let mut table = vec!["| file | case | outcome | ms |".to_string(), "|---|---|---|--:|".to_string()];
    let mut failures = Vec::new();
    for (name, case, bytes, expect) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).unwrap();
        let t = Instant::now();
        let got = io::read(&path);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let outcome = match &got {
            Ok(d) => format!("ok, {} points", d.cloud.positions.len()),
            Err(e) => format!("error: {e}").replace(dir.path().to_str().unwrap(), "…"),
        };
        let outcome_short: String = outcome.chars().take(140).collect();
        table.push(format!("| {name} | {case} | {} | {ms:.1} |", outcome_short.replace('|', "/")));
        let ok = match (&expect, &got) {
            (Expect::Points(n), Ok(d)) => d.cloud.positions.len() == *n,
            (Expect::Error(needles), Err(e)) => {
                let m = e.to_string();
                m.contains(name) && !m.contains('\n') && needles.iter().all(|s| m.contains(s))
            }
            _ => false,
        };
        if !ok || ms > 5000.0 {
            failures.push(format!("{name} ({case}): {outcome} in {ms:.0} ms"));
        }
    }
    println!("{}", table.join("\n"));
    assert!(failures.is_empty(), "unexpected outcomes:\n{}", failures.join("\n"));
}
