#![no_main]
//! Boundary points and loops of an arbitrary small cloud (fuzz/README.md): a clean error, or a
//! result whose indices are in range, whose loops are simple index lists and whose boundary
//! points are sorted and unique.
use pointweave::boundary::{boundary_loops, BoundaryParams};
use pointweave::progress::NoProgress;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let points = pointweave_fuzz::points(data, 400);
    let Ok(r) = boundary_loops(&points, None, &BoundaryParams::default(), &NoProgress) else {
        return;
    };
    let n = points.len() as u32;
    assert!(r.boundary_points.windows(2).all(|w| w[0] < w[1]), "boundary points not sorted and unique");
    assert!(r.boundary_points.iter().all(|&i| i < n));
    assert!(r.detected.iter().all(|&i| i < n));
    for l in &r.loops {
        assert!(l.indices.iter().all(|&i| i < n), "loop index out of range");
        let mut seen = l.indices.clone();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), l.indices.len(), "a loop visits a point twice");
        assert!(l.length.is_finite() && l.length >= 0.0);
        assert!((0.0..=1.0).contains(&l.confidence));
    }
});
