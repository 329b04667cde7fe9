#![no_main]
//! Interpolating triangulation (`reconstruct::holes`, which is the meshless method when no hole
//! is found) of an arbitrary small cloud (fuzz/README.md): a clean error, or a mesh that
//! validates, is edge- and vertex-manifold and consistently oriented, and uses every point but the
//! ones reported as dropped.
use pointweave::progress::NoProgress;
use pointweave::reconstruct::{holes, HolesParams};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let points = pointweave_fuzz::points(data, 400);
    let Ok(r) = holes(&points, None, &HolesParams::default(), &NoProgress) else {
        return;
    };
    pointweave::mesh::validate(&r.triangulation.mesh).expect("the mesh validates");
    let t = &r.triangulation.topology;
    assert!(t.edge_manifold && t.vertex_manifold, "not manifold: {t:?}");
    assert!(t.consistently_oriented, "inconsistent orientation");
    assert_eq!(t.referenced_vertices + r.triangulation.dropped.len(), points.len(), "points lost: {t:?}");
    assert!(r.triangulation.uv.iter().all(|p| p[0].is_finite() && p[1].is_finite()));
});
