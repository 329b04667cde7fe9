#![no_main]
//! Volumetric snapping (`reconstruct::snap`) of an arbitrary small cloud (fuzz/README.md): a
//! clean error, or a mesh that validates, is closed, edge- and vertex-manifold and consistently
//! oriented, whose vertices are the input points unchanged.
use pointweave::progress::NoProgress;
use pointweave::reconstruct::{snap, SnapParams};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let points = pointweave_fuzz::points(data, 400);
    let Ok(r) = snap(&points, None, &SnapParams::default(), &NoProgress) else {
        return;
    };
    pointweave_testkit::oracles::assert_snap_promises(&r, &points);
});
