//! Findings of the fuzz targets (fuzz/README.md), one named test each, with the input that
//! found it under testdata/fuzz/.

use std::path::PathBuf;

use pointweave::boundary::{boundary_loops, BoundaryParams};
use pointweave::progress::NoProgress;
use pointweave::Point3;

fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../testdata/fuzz").join(name)
}

/// The fuzz harness's cloud decoding: three little-endian f32 per point.
fn points(bytes: &[u8]) -> Vec<Point3> {
    bytes
        .chunks_exact(12)
        .take(400)
        .map(|c| {
            let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]) as f64;
            Point3::new(f(0), f(4), f(8))
        })
        .collect()
}

/// read_las: a header whose scale/offset turn a stored integer into a non-finite coordinate
/// was returned as a point (Dataset::validate failed); now a Malformed error naming the point.
#[test]
fn las_with_a_non_finite_coordinate_is_refused() {
    let path = asset("las-nonfinite-coordinate.las");
    let err = pointweave::io::read(&path).unwrap_err().to_string();
    assert!(err.contains("non-finite") && err.contains("point 1"), "{err}");
    assert!(err.contains("las-nonfinite-coordinate.las"), "{err}");
}

/// boundary_loops: a loop's confidence left [0, 1].
#[test]
fn boundary_loop_confidence_stays_in_the_unit_interval() {
    let pts = points(&std::fs::read(asset("boundary-confidence-range.f32")).unwrap());
    let Ok(r) = boundary_loops(&pts, None, &BoundaryParams::default(), &NoProgress) else {
        return;
    };
    for l in &r.loops {
        assert!((0.0..=1.0).contains(&l.confidence), "{l:?}");
    }
}

/// read_laz: a LASzip record with no items makes the `laz` crate panic; the reader turns it
/// into a Malformed error (its documented catch of decoder panics), never a crash.
#[test]
fn laz_without_laszip_items_is_an_error_not_a_crash() {
    let path = asset("laz-no-laszip-items.laz");
    let err = pointweave::io::read(&path).unwrap_err().to_string();
    assert!(err.contains("laz-no-laszip-items.laz") && err.contains("corrupt"), "{err}");
}

/// boundary_loops: a chain through coincident points panicked in graph::double_sweep_path (no
/// neighbour with a strictly smaller distance across a zero-length edge); the path now follows
/// Dijkstra's predecessors.
#[test]
fn boundary_chain_through_coincident_points_does_not_panic() {
    let pts = points(&std::fs::read(asset("boundary-coincident-chain.f32")).unwrap());
    if let Ok(r) = boundary_loops(&pts, None, &BoundaryParams::default(), &NoProgress) {
        assert!(r.loops.iter().all(|l| l.indices.iter().all(|&i| (i as usize) < pts.len())));
    }
}
