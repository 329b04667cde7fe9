//! Polygonal curve reconstruction (ALGORITHMS.md §3.6.2): the order of noisy samples of open
//! curves recovered exactly (Kendall τ = 1 against the true order), whatever the input order;
//! ends found at the tips; named errors for closed curves, separate pieces and bad input.

use pointweave::param::{reconstruct_curve, CurveError, CurveParams};
use pointweave::Point3;
use pointweave_testkit::curves::{fermat_spiral, helix, kendall_tau_to_identity};
use pointweave_testkit::Rng;

/// Shuffles `points`, reconstructs, and returns the found order in true positions.
fn order_in_truth(points: &[Point3], seed: u64, params: &CurveParams) -> (Vec<u32>, pointweave::param::CurveOrder) {
    let mut perm: Vec<u32> = (0..points.len() as u32).collect();
    Rng::new(seed).shuffle(&mut perm);
    let shuffled: Vec<Point3> = perm.iter().map(|&i| points[i as usize]).collect();
    let curve = reconstruct_curve(&shuffled, params).unwrap();
    (curve.order.iter().map(|&i| perm[i as usize]).collect(), curve)
}

#[test]
fn noisy_fermat_spirals_are_ordered_exactly() {
    // Uniform noise across the curve of amplitude `noise` × the narrowest gap (0.348); spacing
    // along the curve 109 / n: at n = 4000 the noise amplitude is 3.2 spacings.
    for (case, (n, noise)) in
        [(4000, 0.0), (2500, 0.25), (4000, 0.25), (8000, 0.1), (16000, 0.05)].into_iter().enumerate()
    {
        let sample = fermat_spiral(n, 6.0 * std::f64::consts::PI, noise, case as u64);
        let (truth, curve) = order_in_truth(&sample.points, 100 + case as u64, &CurveParams::default());
        let tau = kendall_tau_to_identity(&truth);
        let swaps = truth.windows(2).filter(|w| w[0].abs_diff(w[1]) != 1).count();
        println!(
            "spiral n {n} noise {noise}: tau {tau}, {swaps} breaks, {} refined moves, longest edge {:.2} x median, {}",
            curve.refined_moves,
            curve.longest_edge_ratio,
            curve.solve.method.name()
        );
        assert_eq!(tau, 1.0, "case {case}: {swaps} breaks");
        let tips = [truth[0], truth[n - 1]];
        assert!(tips == [0, n as u32 - 1] || tips == [n as u32 - 1, 0], "ends {tips:?}");
        assert!(curve.ends_found && curve.end_one_sidedness.iter().all(|&s| s > 0.8), "{:?}", curve.end_one_sidedness);
        assert!(curve.longest_edge_ratio < 4.0);
    }
}

#[test]
fn the_harmonic_map_alone_orders_clean_curves_and_refinement_fixes_noisy_ones() {
    let clean = fermat_spiral(4000, 4.0 * std::f64::consts::PI, 0.0, 9);
    let no_refine = CurveParams { refine_passes: 0, ..CurveParams::default() };
    let (truth, _) = order_in_truth(&clean.points, 1, &no_refine);
    assert_eq!(kendall_tau_to_identity(&truth), 1.0);
    let noisy = fermat_spiral(4000, 6.0 * std::f64::consts::PI, 0.25, 10);
    let (raw, _) = order_in_truth(&noisy.points, 2, &no_refine);
    let (refined, curve) = order_in_truth(&noisy.points, 2, &CurveParams::default());
    let breaks = |v: &[u32]| v.windows(2).filter(|w| w[0].abs_diff(w[1]) != 1).count();
    println!(
        "harmonic order: {} breaks; refined: {} breaks, {} moves",
        breaks(&raw),
        breaks(&refined),
        curve.refined_moves
    );
    assert_eq!(breaks(&refined), 0);
    assert!(breaks(&raw) > 0, "the harmonic map alone swaps neighbours in the noisy band");
    assert!(kendall_tau_to_identity(&raw) > 0.9999, "but orders globally");
}

#[test]
fn helices_duplicates_and_given_ends() {
    let sample = helix(20_000, 10.0, 1.0, 0.3, 0.002, 4);
    let (truth, curve) = order_in_truth(&sample.points, 5, &CurveParams::default());
    assert_eq!(kendall_tau_to_identity(&truth), 1.0);
    assert_eq!(curve.solve.method.name(), "cholesky");
    // Exact duplicates share a place and the order of the rest is unchanged.
    let mut points = sample.points.clone();
    points.extend_from_slice(&sample.points[100..150]);
    let curve = reconstruct_curve(&points, &CurveParams::default()).unwrap();
    assert_eq!(curve.duplicates, 50);
    assert_eq!(curve.order.len(), points.len());
    let truth: Vec<u32> = curve.order.iter().map(|&i| if i >= 20_000 { i - 20_000 + 100 } else { i }).collect();
    let mut dedup = truth.clone();
    dedup.dedup();
    assert_eq!(dedup.len(), 20_000);
    assert_eq!(kendall_tau_to_identity(&dedup), 1.0);
    // Given ends: the order runs from the first to the second.
    let given = CurveParams { ends: Some([19_999, 0]), ..CurveParams::default() };
    let curve = reconstruct_curve(&sample.points, &given).unwrap();
    assert_eq!((curve.order[0], *curve.order.last().unwrap()), (19_999, 0));
    assert!(!curve.ends_found);
    assert_eq!(curve.t[19_999], 0.0);
}

#[test]
fn closed_curves_pieces_and_bad_input_are_named_errors() {
    let circle: Vec<Point3> = (0..500)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 500.0;
            Point3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    assert!(matches!(reconstruct_curve(&circle, &CurveParams::default()), Err(CurveError::LooksClosed { .. })));
    let mut two: Vec<Point3> = (0..100).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    two.extend((0..100).map(|i| Point3::new(i as f64, 50.0, 0.0)));
    assert!(matches!(
        reconstruct_curve(&two, &CurveParams::default()),
        Err(CurveError::Disconnected { pieces: 2, .. })
    ));
    let mut nan = two.clone();
    nan[7].y = f64::NAN;
    assert_eq!(reconstruct_curve(&nan, &CurveParams::default()).unwrap_err(), CurveError::NonFinite { point: 7 });
    let same = vec![Point3::new(1.0, 2.0, 3.0); 5];
    assert_eq!(
        reconstruct_curve(&same, &CurveParams::default()).unwrap_err(),
        CurveError::TooFewPoints { distinct: 1 }
    );
    assert!(matches!(reconstruct_curve(&[], &CurveParams::default()), Err(CurveError::TooFewPoints { distinct: 0 })));
    let bad = CurveParams { ends: Some([3, 3]), ..CurveParams::default() };
    assert!(matches!(reconstruct_curve(&two[..100], &bad), Err(CurveError::BadEnds { .. })));
    let zero = CurveParams { k: 0, ..CurveParams::default() };
    assert_eq!(reconstruct_curve(&two, &zero).unwrap_err(), CurveError::ZeroK);
    // Two points and a huge k still work.
    let pair = [Point3::ZERO, Point3::new(1.0, 0.0, 0.0)];
    let huge = CurveParams { k: 1_000_000, ..CurveParams::default() };
    assert_eq!(reconstruct_curve(&pair, &huge).unwrap().order.len(), 2);
}
