//! Findings of the fuzz targets (fuzz/README.md), one named test each, with the input that
//! found it under testdata/fuzz/.

use std::path::PathBuf;

use pointweave::boundary::{boundary_loops, BoundaryParams};
use pointweave::progress::NoProgress;
use pointweave::Point3;

fn asset(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../testdata/fuzz").join(name)
}

/// The fuzz target's cloud decoding (at most 400 points, as in fuzz/fuzz_targets/boundary_loops.rs).
fn points(bytes: &[u8]) -> Vec<Point3> {
    pointweave_testkit::shapes::points_from_f32_le(bytes, 400)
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

/// boundary_loops: a loop's confidence left [0, 1]. The input is 60 points at 36 distinct
/// positions; since exact duplicates run as one point, the default k = 16 neighbours span half
/// the cloud and find no loop, so the loop the finding was about is asked for with k = 8.
#[test]
fn boundary_loop_confidence_stays_in_the_unit_interval() {
    let pts = points(&std::fs::read(asset("boundary-confidence-range.f32")).unwrap());
    for k in [None, Some(8)] {
        let r = boundary_loops(&pts, None, &BoundaryParams { k, ..BoundaryParams::default() }, &NoProgress)
            .expect("a valid cloud");
        if k.is_some() {
            assert!(!r.loops.is_empty(), "k = {k:?}");
        }
        for l in &r.loops {
            assert!((0.0..=1.0).contains(&l.confidence), "{l:?}");
        }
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

/// read_laz: a 501-byte LAZ file whose point record claims a huge length made the decoder
/// allocate 4.3 GB for one chunk (an OOM abort); chunks are now capped at 16 MiB of records, and
/// the file is an error that names it, without a large allocation.
#[test]
fn laz_with_a_huge_record_length_is_an_error_not_an_oom() {
    let path = asset("laz-huge-record-length.laz");
    let err = pointweave::io::read(&path).unwrap_err().to_string();
    assert!(err.contains("laz-huge-record-length.laz"), "{err}");
}

/// boundary_loops: a chain through coincident points panicked in graph::double_sweep_path (no
/// neighbour with a strictly smaller distance across a zero-length edge); the path now follows
/// Dijkstra's predecessors.
#[test]
fn boundary_chain_through_coincident_points_does_not_panic() {
    let pts = points(&std::fs::read(asset("boundary-coincident-chain.f32")).unwrap());
    let r = boundary_loops(&pts, None, &BoundaryParams::default(), &NoProgress).expect("a valid cloud");
    println!("{} loops: {:?}", r.loops.len(), r.loops.iter().map(|l| (l.closed, l.indices.len())).collect::<Vec<_>>());
    assert!(!r.loops.is_empty(), "the chain that crashed is found");
    assert!(r.loops.iter().all(|l| l.indices.iter().all(|&i| (i as usize) < pts.len())));
}

/// snap: 300 scattered points gave a "closed" mesh with 3 non-manifold edges and 2 degenerate
/// triangles. A grid vertex that shared its point with another could neither collapse nor move
/// (its 16 nearest points were all taken), and the mesh was returned anyway. Now the search for
/// a free point widens, and a mesh that is not a closed, oriented manifold is never returned
/// (a coarser attempt follows, or `NotManifold`).
#[test]
fn snap_never_returns_a_mesh_that_is_not_a_closed_manifold() {
    let pts = points(&std::fs::read(asset("snap-crash-d94e9bdd.f32")).unwrap());
    let r = pointweave::reconstruct::snap(&pts, None, &pointweave::reconstruct::SnapParams::default(), &NoProgress);
    let Ok(r) = r else { return };
    pointweave_testkit::oracles::assert_snap_promises(&r, &pts);
}
