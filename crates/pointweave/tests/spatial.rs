//! Spatial indices and neighbourhoods against the brute-force oracle (thesis §2.1, §2.4).
//!
//! Every accelerated index must return exactly what `BruteForce` returns — same neighbours, same
//! order, same squared distances — on seeded clouds chosen to stress ties, duplicates,
//! degenerate boxes and floating-point scale.

use pointweave::neighbourhood::{self, InvalidNeighbourhoods, Length, Neighbourhood, Neighbourhoods};
use pointweave::progress::NoProgress;
use pointweave::spatial::morton;
use pointweave::spatial::{
    BruteForce, Connectivity, HashGrid, HashGridError, KdTree, Neighbour, Octree, OctreeParams, SpatialIndex, VoxelKey,
};
use pointweave::{Aabb, Point3};
use pointweave_testkit::{shapes, Rng};

/// A uniform point in `[0, 1)³` (three `uniform()` draws).
fn point(rng: &mut Rng) -> Point3 {
    Point3::new(rng.uniform(), rng.uniform(), rng.uniform())
}

const SEED_UNIFORM: u64 = 0x5eed_0001;
const SEED_SPHERE: u64 = 0x5eed_0002;
const SEED_CLUSTERED: u64 = 0x5eed_0003;
const SEED_DUPLICATES: u64 = 0x5eed_0004;
const SEED_COLLINEAR: u64 = 0x5eed_0005;
const SEED_SCALES: u64 = 0x5eed_0006;
const SEED_QUERIES: u64 = 0x5eed_0007;
const SEED_THREADS: u64 = 0x5eed_0008;

fn uniform(n: usize, seed: u64) -> Vec<Point3> {
    shapes::uniform_cube(n, seed)
}

/// The named test clouds.
fn clouds() -> Vec<(&'static str, Vec<Point3>)> {
    let mut out = Vec::new();
    out.push(("uniform cube", uniform(1500, SEED_UNIFORM)));
    out.push(("sphere surface", shapes::sphere(1500, 2.0, SEED_SPHERE).points));
    let mut rng = Rng::new(SEED_CLUSTERED);
    let centres: Vec<Point3> = (0..8).map(|_| point(&mut rng) * 10.0).collect();
    out.push((
        "clustered",
        (0..1500).map(|_| centres[rng.below(centres.len())] + (point(&mut rng) - Point3::splat(0.5)) * 0.05).collect(),
    ));
    let mut rng = Rng::new(SEED_DUPLICATES);
    let mut dup = uniform(1350, SEED_DUPLICATES ^ 1);
    for _ in 0..150 {
        let p = dup[rng.below(dup.len())];
        let at = rng.below(dup.len() + 1);
        dup.insert(at, p);
    }
    out.push(("10% exact duplicates", dup));
    let mut grid = Vec::new();
    for z in 0..12 {
        for y in 0..12 {
            for x in 0..12 {
                grid.push(Point3::new(x as f64, y as f64, z as f64));
            }
        }
    }
    out.push(("integer grid", grid));
    out.push(("all identical", vec![Point3::new(1.5, -2.0, 3.0); 300]));
    let mut rng = Rng::new(SEED_COLLINEAR);
    let (a, d) = (Point3::new(1.0, 2.0, 3.0), Point3::new(0.3, -0.2, 0.9));
    out.push(("collinear", (0..1000).map(|_| a + d * (rng.uniform() * 100.0).floor() * 0.01).collect()));
    let base = uniform(1000, SEED_SCALES);
    out.push(("tiny scale 1e-9", base.iter().map(|p| *p * 1e-9).collect()));
    out.push(("huge scale 1e9", base.iter().map(|p| *p * 1e9).collect()));
    out.push((
        "UTM offset",
        base.iter().map(|p| *p * 100.0 + Point3::new(512_345.678, 5_612_345.125, 250.0)).collect(),
    ));
    out.push(("one point", vec![Point3::new(0.1, 0.2, 0.3)]));
    out.push(("two points", vec![Point3::ZERO, Point3::X]));
    out
}

/// Query points not in the set: random points in and around the bounding box.
fn outside_queries(points: &[Point3], count: usize) -> Vec<Point3> {
    let b = Aabb::from_points(points).unwrap();
    let size = b.size().max(Point3::splat(b.size().max_element().max(1e-300)));
    let mut rng = Rng::new(SEED_QUERIES);
    (0..count).map(|_| b.min - size * 0.25 + (point(&mut rng) * 1.5) * size).collect()
}

fn scale_of(points: &[Point3]) -> f64 {
    Aabb::from_points(points).unwrap().diagonal()
}

/// Checks one index against brute force on kNN, ball and hybrid queries.
fn assert_matches_brute_force(name: &str, index: &dyn SpatialIndex, points: &[Point3]) {
    let oracle = BruteForce::new(points).unwrap();
    let n = points.len();
    assert_eq!(index.points(), points, "{name}: points() must keep the original order");
    let diag = scale_of(points);
    let radii = [0.0, diag * 0.01, diag * 0.05, diag * 0.2, 1.0, 2f64.sqrt(), f64::INFINITY];
    let ks = [1, 2, 8, 16, n.saturating_sub(1), n, n + 3];
    let (mut got, mut want): (Vec<Neighbour>, Vec<Neighbour>) = (Vec::new(), Vec::new());
    let mut queries: Vec<(Point3, Option<u32>)> =
        (0..n).step_by((n / 60).max(1)).map(|i| (points[i], Some(i as u32))).collect();
    queries.extend((0..n).step_by((n / 20).max(1)).map(|i| (points[i], None)));
    queries.extend(outside_queries(points, 30).into_iter().map(|q| (q, None)));
    for &(q, exclude) in &queries {
        for &k in &ks {
            index.knn(q, k, f64::INFINITY, exclude, &mut got);
            oracle.knn(q, k, f64::INFINITY, exclude, &mut want);
            assert_eq!(got, want, "{name}: knn k={k} q={q} exclude={exclude:?}");
            for &r in &radii[1..4] {
                index.knn(q, k, r, exclude, &mut got);
                oracle.knn(q, k, r, exclude, &mut want);
                assert_eq!(got, want, "{name}: hybrid k={k} r={r} q={q}");
            }
        }
        for &r in &radii {
            index.ball(q, r, exclude, &mut got);
            oracle.ball(q, r, exclude, &mut want);
            assert_eq!(got, want, "{name}: ball r={r} q={q} exclude={exclude:?}");
        }
    }
}

#[test]
fn kdtree_equals_brute_force_on_all_clouds() {
    for (name, points) in clouds() {
        let tree = KdTree::new(&points).unwrap();
        assert_matches_brute_force(name, &tree, &points);
    }
}

#[test]
fn octree_equals_brute_force_on_all_clouds() {
    for (name, points) in clouds() {
        let tree = Octree::new(&points).unwrap();
        assert_matches_brute_force(name, &tree, &points);
        let coarse = Octree::with_params(&points, OctreeParams { granularity: 1, max_depth: 6 }).unwrap();
        assert_matches_brute_force(name, &coarse, &points);
    }
}

#[test]
fn empty_indices_answer_nothing_and_bad_points_are_named() {
    let mut out = vec![Neighbour { index: 7, distance_squared: 1.0 }];
    let kd = KdTree::new(&[]).unwrap();
    kd.knn(Point3::ZERO, 5, f64::INFINITY, None, &mut out);
    assert!(out.is_empty());
    let oc = Octree::new(&[]).unwrap();
    oc.ball(Point3::ZERO, 1.0, None, &mut out);
    assert!(out.is_empty());
    let bad = [Point3::ZERO, Point3::ONE, Point3::new(0.0, f64::NAN, 0.0)];
    assert_eq!(KdTree::new(&bad).unwrap_err(), pointweave::spatial::SpatialError::NonFinite { point: 2 });
    assert_eq!(Octree::new(&bad).unwrap_err(), pointweave::spatial::SpatialError::NonFinite { point: 2 });
}

#[test]
fn non_finite_queries_behave_like_brute_force() {
    let points = uniform(500, SEED_UNIFORM);
    let bf = BruteForce::new(&points).unwrap();
    let kd = KdTree::new(&points).unwrap();
    let oc = Octree::new(&points).unwrap();
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    for q in [Point3::new(f64::NAN, 0.0, 0.0), Point3::new(f64::INFINITY, 0.5, 0.5)] {
        bf.knn(q, 3, f64::INFINITY, None, &mut a);
        kd.knn(q, 3, f64::INFINITY, None, &mut b);
        oc.knn(q, 3, f64::INFINITY, None, &mut c);
        assert_eq!((&a, &a), (&b, &c), "q = {q}");
    }
}

/// Neighbourhoods built point by point with the oracle, in point order.
fn oracle_neighbourhoods(points: &[Point3], kind: Neighbourhood, spacing: f64) -> Neighbourhoods {
    let bf = BruteForce::new(points).unwrap();
    let mut result = Neighbourhoods { offsets: vec![0], indices: Vec::new(), distances: Vec::new() };
    let mut nb = Vec::new();
    for (i, p) in points.iter().enumerate() {
        match kind {
            Neighbourhood::Knn { k } => bf.knn(*p, k, f64::INFINITY, Some(i as u32), &mut nb),
            Neighbourhood::Ball { radius } => bf.ball(*p, radius.resolve(spacing), Some(i as u32), &mut nb),
            Neighbourhood::Hybrid { k, radius } => bf.knn(*p, k, radius.resolve(spacing), Some(i as u32), &mut nb),
        }
        result.indices.extend(nb.iter().map(|x| x.index));
        result.distances.extend(nb.iter().map(|x| x.distance_squared.sqrt()));
        result.offsets.push(result.indices.len());
    }
    result
}

#[test]
fn compute_equals_a_brute_force_build_for_every_kind() {
    for (name, points) in clouds() {
        if points.len() < 20 {
            continue;
        }
        let bf = BruteForce::new(&points).unwrap();
        let spacing = neighbourhood::average_spacing(&bf).ok();
        let kd = KdTree::new(&points).unwrap();
        let oc = Octree::new(&points).unwrap();
        let diag = scale_of(&points);
        let mut kinds = vec![Neighbourhood::Knn { k: 1 }, Neighbourhood::Knn { k: 16 }];
        if points.len() <= 1000 {
            kinds.push(Neighbourhood::Knn { k: points.len() - 1 });
        }
        if diag > 0.0 {
            kinds.push(Neighbourhood::Ball { radius: Length::Absolute(diag * 0.03) });
            kinds.push(Neighbourhood::Hybrid { k: 10, radius: Length::Absolute(diag * 0.05) });
        }
        if spacing.is_some() {
            kinds.push(Neighbourhood::Ball { radius: Length::Spacings(2.0) });
            kinds.push(Neighbourhood::Hybrid { k: 12, radius: Length::Spacings(1.5) });
        }
        for kind in kinds {
            let want = oracle_neighbourhoods(&points, kind, spacing.unwrap_or(0.0));
            want.validate(points.len()).unwrap();
            for (index_name, index) in [("kd", &kd as &dyn SpatialIndex), ("octree", &oc)] {
                let got = neighbourhood::compute(index, kind, &NoProgress).unwrap();
                got.validate(points.len()).unwrap();
                assert!(got == want, "{name}, {index_name}, {kind:?}");
            }
        }
    }
}

#[test]
fn compute_rejects_bad_parameters() {
    let points = uniform(50, SEED_UNIFORM);
    let kd = KdTree::new(&points).unwrap();
    use neighbourhood::NeighbourhoodError as E;
    assert_eq!(neighbourhood::compute(&kd, Neighbourhood::Knn { k: 0 }, &NoProgress), Err(E::ZeroK));
    assert_eq!(
        neighbourhood::compute(&kd, Neighbourhood::Knn { k: 50 }, &NoProgress),
        Err(E::KTooLarge { k: 50, points: 50 })
    );
    let bad = Neighbourhood::Ball { radius: Length::Absolute(-1.0) };
    assert_eq!(neighbourhood::compute(&kd, bad, &NoProgress), Err(E::BadRadius { radius: -1.0 }));
    let cancel = pointweave::progress::CancelFlag::default();
    cancel.cancel();
    assert_eq!(neighbourhood::compute(&kd, Neighbourhood::Knn { k: 3 }, &cancel), Err(E::Cancelled));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // Large enough for the parallel tree build (above its 32k-point threshold) and many chunks.
    let mut points = uniform(70_000, SEED_THREADS);
    points.extend_from_within(..5000);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let kd = KdTree::new(&points).unwrap();
            let oc = Octree::new(&points).unwrap();
            let knn = neighbourhood::compute(&kd, Neighbourhood::Knn { k: 16 }, &NoProgress).unwrap();
            let ball = neighbourhood::compute(&oc, Neighbourhood::Ball { radius: Length::Spacings(2.5) }, &NoProgress)
                .unwrap();
            let spacing = neighbourhood::average_spacing(&kd).unwrap();
            (kd.tree_order().to_vec(), knn, ball, spacing.to_bits(), morton::order(&points))
        })
    };
    let one = run(1);
    let two = run(2);
    assert!(one.0 == two.0, "tree layout differs");
    assert!(one.1 == two.1, "knn neighbourhoods differ");
    assert!(one.2 == two.2, "ball neighbourhoods differ");
    assert_eq!(one.3, two.3, "average spacing differs");
    assert!(one.4 == two.4, "Morton order differs");
    one.1.validate(points.len()).unwrap();
    one.2.validate(points.len()).unwrap();
    // Spot-check against the oracle.
    let bf = BruteForce::new(&points).unwrap();
    let mut want = Vec::new();
    for i in (0..points.len()).step_by(997) {
        bf.knn(points[i], 16, f64::INFINITY, Some(i as u32), &mut want);
        assert_eq!(one.1.of(i), want.iter().map(|x| x.index).collect::<Vec<_>>().as_slice(), "point {i}");
    }
}

#[test]
fn average_spacing_of_a_regular_grid_is_the_step() {
    for (step, origin) in [(0.25, Point3::ZERO), (1e-3, Point3::new(1.0, 2.0, 3.0)), (7.5, Point3::splat(-1e3))] {
        let mut points = Vec::new();
        for z in 0..10 {
            for y in 0..10 {
                for x in 0..10 {
                    points.push(origin + Point3::new(x as f64, y as f64, z as f64) * step);
                }
            }
        }
        // Duplicates must not shrink the spacing.
        points.extend_from_within(..100);
        let kd = KdTree::new(&points).unwrap();
        let s = neighbourhood::average_spacing(&kd).unwrap();
        assert!((s - step).abs() <= 1e-12 * step, "step {step}: spacing {s}");
        if step == 0.25 {
            assert_eq!(s, 0.25);
        }
    }
    let identical = vec![Point3::ONE; 10];
    assert!(neighbourhood::average_spacing(&KdTree::new(&identical).unwrap()).is_err());
}

/// A position with many copies (the reference polyline square_ref.ply of the synthetic data
/// holds 100,000 copies of the origin): the spacing still follows its definition, checked
/// against a brute-force scan, and every copy counts once. Found by scripts/robustness.py:
/// asking again for every copy, with k growing past the copy count, was quadratic (hours).
#[test]
fn average_spacing_with_a_heavily_duplicated_position_matches_brute_force() {
    let mut points: Vec<Point3> = uniform(300, SEED_UNIFORM);
    points.extend(std::iter::repeat_n(Point3::new(0.5, 0.5, 0.5), 20_000));
    points.extend_from_within(..30);
    let s = neighbourhood::average_spacing(&KdTree::new(&points).unwrap()).unwrap();
    let distinct: Vec<Point3> = {
        let mut d = points.clone();
        d.sort_by(|a, b| a.to_array().partial_cmp(&b.to_array()).unwrap());
        d.dedup();
        d
    };
    let nearest = |p: Point3| distinct.iter().map(|q| q.distance(p)).filter(|&d| d > 0.0).fold(f64::INFINITY, f64::min);
    let want = points.iter().map(|&p| nearest(p)).sum::<f64>() / points.len() as f64;
    assert!((s - want).abs() <= 1e-12 * want, "spacing {s}, brute force {want}");
}

#[test]
fn validate_reports_each_broken_invariant() {
    let points = uniform(200, SEED_UNIFORM);
    let kd = KdTree::new(&points).unwrap();
    let good = neighbourhood::compute(&kd, Neighbourhood::Knn { k: 4 }, &NoProgress).unwrap();
    assert_eq!(good.validate(200), Ok(()));
    assert!(matches!(good.validate(199), Err(InvalidNeighbourhoods::OffsetCount { .. })));
    let mut bad = good.clone();
    bad.indices[5] = 200;
    assert_eq!(bad.validate(200), Err(InvalidNeighbourhoods::IndexOutOfRange { point: 1, neighbour: 200 }));
    let mut bad = good.clone();
    bad.indices[9] = 2;
    assert_eq!(bad.validate(200), Err(InvalidNeighbourhoods::SelfNeighbour { point: 2 }));
    let mut bad = good.clone();
    bad.distances.swap(4, 7);
    assert_eq!(bad.validate(200), Err(InvalidNeighbourhoods::Unsorted { point: 1, position: 1 }));
    let mut bad = good.clone();
    bad.indices[13] = bad.indices[12];
    assert!(matches!(bad.validate(200), Err(InvalidNeighbourhoods::Repeated { point: 3, .. })));
    let mut bad = good.clone();
    bad.offsets[3] = bad.offsets[2] - 1;
    assert_eq!(bad.validate(200), Err(InvalidNeighbourhoods::OffsetsDecrease { point: 2 }));
    let mut bad = good.clone();
    bad.distances[0] = f64::NAN;
    assert!(matches!(bad.validate(200), Err(InvalidNeighbourhoods::BadDistance { point: 0, position: 0, .. })));
    let mut bad = good;
    bad.distances.pop();
    assert!(matches!(bad.validate(200), Err(InvalidNeighbourhoods::DistanceCount { .. })));
}

#[test]
fn morton_order_improves_locality() {
    let points = uniform(20_000, SEED_UNIFORM);
    let order = morton::order(&points);
    let mean_step = |ids: &mut dyn Iterator<Item = usize>| {
        let v: Vec<usize> = ids.collect();
        v.windows(2).map(|w| (points[w[0]] - points[w[1]]).length()).sum::<f64>() / (v.len() - 1) as f64
    };
    let z = mean_step(&mut order.iter().map(|&i| i as usize));
    let plain = mean_step(&mut (0..points.len()));
    assert!(z * 10.0 < plain, "Morton step {z} vs random order {plain}");
}

#[test]
fn hash_grid_keys_round_trip_and_out_of_range_is_an_error() {
    let mut rng = Rng::new(SEED_UNIFORM);
    for _ in 0..1000 {
        let (i, j, k) = (rng.below(1 << 21) as u32, rng.below(1 << 21) as u32, rng.below(1 << 21) as u32);
        let key = VoxelKey::new(i, j, k).unwrap();
        assert_eq!(VoxelKey::unpack(key.pack()), key);
    }
    let points = uniform(5000, SEED_UNIFORM);
    let grid = HashGrid::from_points(&points, 0.1).unwrap();
    // Every point's voxel is occupied and contains it.
    for p in &points {
        let key = grid.key_of(*p).unwrap();
        assert!(grid.contains(key));
        let lo = grid.cell_min(key);
        assert!(p.cmpge(lo).all() && p.cmplt(lo + Point3::splat(0.1 + 1e-12)).all());
    }
    // A 1x1x1 cube of 0.1 cells: at most 11^3 voxels, and 5000 uniform points fill nearly all 1000 inner ones.
    assert!(grid.len() <= 1331 && grid.len() >= 990, "{}", grid.len());
    let keys = grid.sorted_keys();
    assert!(keys.windows(2).all(|w| w[0].pack() < w[1].pack()));
    // Face neighbours of every inner voxel against the hand-built six keys that are occupied; with
    // ~5 points per cell nearly every inner voxel has all six occupied.
    let mut full = 0;
    for (i, j, k) in (1..9).flat_map(|i| (1..9).flat_map(move |j| (1..9).map(move |k| (i, j, k)))) {
        let key = VoxelKey::new(i, j, k).unwrap();
        let mut expected: Vec<u64> =
            [(i - 1, j, k), (i + 1, j, k), (i, j - 1, k), (i, j + 1, k), (i, j, k - 1), (i, j, k + 1)]
                .into_iter()
                .map(|(a, b, c)| VoxelKey::new(a, b, c).unwrap())
                .filter(|n| grid.contains(*n))
                .map(VoxelKey::pack)
                .collect();
        expected.sort_unstable();
        let mut got: Vec<u64> =
            grid.occupied_neighbours(key, Connectivity::Face6).into_iter().map(VoxelKey::pack).collect();
        got.sort_unstable();
        assert_eq!(got, expected, "voxel ({i}, {j}, {k})");
        full += usize::from(got.len() == 6);
    }
    assert!(full >= 8 * 8 * 8 * 9 / 10, "only {full} of 512 inner voxels have six occupied face neighbours");
    // Out of range: 2^21 cells of 1e-3 is about 2097 units.
    let far = [Point3::ZERO, Point3::new(0.0, 0.0, 3000.0)];
    match HashGrid::from_points(&far, 1e-3) {
        Err(HashGridError::PointOutOfRange { point: Some(1), axis: 'z', .. }) => {}
        other => panic!("expected an out-of-range error for point 1, got {other:?}"),
    }
    assert!(VoxelKey::new(1 << 21, 0, 0).is_err());
}
