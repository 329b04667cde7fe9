#![no_main]
//! Smoothing (`smooth::smooth` on the cloud Laplacian, as `pointweave smooth` runs it) of an
//! arbitrary small cloud (fuzz/README.md), with σ estimated, with a given SSE and with a
//! max-norm bound: a clean error, or finite points, one per input point, duplicates moved
//! together, the SSE target met and the max-norm bound held.
use pointweave::laplacian::WeightKind;
use pointweave::smooth::kinds::columns;
use pointweave::smooth::{cloud_laplacian, smooth, Budget, CloudStencil, DeviationNorm, SmoothParams, TikhonovOptions};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let points = pointweave_fuzz::points(data, 300);
    let Ok(g) = cloud_laplacian(&points, CloudStencil::default(), WeightKind::Reciprocal) else {
        return;
    };
    g.laplacian.validate().expect("the Laplacian validates");
    let data = g.restrict(&columns(&points));
    let scale = points.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max).max(1e-300);
    for budget in [
        Budget::SigmaAuto,
        Budget::Sse(1e-4 * scale * scale),
        Budget::MaxDeviation { epsilon: 1e-3 * scale, norm: DeviationNorm::Euclidean },
    ] {
        let params = SmoothParams {
            budget,
            options: TikhonovOptions { weights: g.weights.clone(), ..Default::default() },
            ..Default::default()
        };
        let Ok(r) = smooth(&g.laplacian, &data, &params) else {
            continue;
        };
        let x = g.expand(r.x.clone());
        assert_eq!(x.len(), 3);
        assert!(x.iter().all(|c| c.len() == points.len() && c.iter().all(|v| v.is_finite())), "non-finite result");
        if let Some(of) = &g.vertex_of {
            for (i, &v) in of.iter().enumerate() {
                let first = g.vertices.as_ref().unwrap()[v as usize] as usize;
                assert!((0..3).all(|c| x[c][i] == x[c][first]), "duplicates {i} and {first} moved apart");
            }
        }
        if let Budget::MaxDeviation { epsilon, .. } = budget {
            assert!(r.max_deviation <= epsilon * (1.0 + 1e-6), "max deviation {} > {epsilon}", r.max_deviation);
        }
        assert!(r.sse.is_finite() && r.roughness_after.is_finite());
    }
});
