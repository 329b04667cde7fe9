//! Boundary points and loops against ground truth (ALGORITHMS.md §5.9): discs with holes (flat
//! and curved height fields), spheres with holes, closed clouds, noise and shuffling.

use pointweave::boundary::{boundary_loops, BoundaryParams, BoundaryResult, LoopKind};
use pointweave::progress::NoProgress;
use pointweave::Point3;
use pointweave_testkit::boundaries::{alpha_boundary_xy, cyclic_kendall_tau};
use pointweave_testkit::shapes;

/// A true boundary: a circle in the xy plane (centre, radius); the rim is the unit circle.
#[derive(Clone, Copy, Debug)]
struct TrueBoundary {
    centre: [f64; 2],
    radius: f64,
}

impl TrueBoundary {
    fn distance(&self, p: Point3) -> f64 {
        ((p.x - self.centre[0]).hypot(p.y - self.centre[1]) - self.radius).abs()
    }
    fn angle(&self, p: Point3) -> f64 {
        (p.y - self.centre[1]).atan2(p.x - self.centre[0])
    }
}

struct Scores {
    precision: f64,
    recall: f64,
    taus: Vec<f64>,
}

/// Checks the loops against the truth and returns the scores (asserting the structure: one
/// closed, simple loop per true boundary, the rim outer).
fn score(points: &[Point3], truth: &[bool], boundaries: &[TrueBoundary], r: &BoundaryResult, label: &str) -> Scores {
    let detected: Vec<bool> = {
        let mut d = vec![false; points.len()];
        for &i in &r.boundary_points {
            d[i as usize] = true;
        }
        d
    };
    let tp = (0..points.len()).filter(|&i| detected[i] && truth[i]).count() as f64;
    let precision = tp / r.boundary_points.len().max(1) as f64;
    let recall = tp / truth.iter().filter(|&&t| t).count().max(1) as f64;
    let closed: Vec<_> = r.loops.iter().filter(|l| l.closed).collect();
    let summary: Vec<String> = r
        .loops
        .iter()
        .map(|l| {
            format!(
                "{:?}/{:?}/{} pts/len {:.3}/x{}/conf {:.2}",
                l.kind,
                l.method,
                l.indices.len(),
                l.length,
                l.crossings,
                l.confidence
            )
        })
        .collect();
    println!("{label}: precision {precision:.4} recall {recall:.4}, loops {summary:?}, graph {:?}", r.graph);
    assert_eq!(
        closed.len(),
        boundaries.len(),
        "{label}: {} closed loops for {} boundaries",
        closed.len(),
        boundaries.len()
    );
    assert_eq!(r.loops.len(), boundaries.len(), "{label}: extra open chains");
    let mut taus = Vec::new();
    let mut matched = vec![false; boundaries.len()];
    for l in &closed {
        assert_eq!(l.crossings, 0, "{label}: loop not simple");
        // The true boundary the loop follows: the nearest one for most of its points.
        let mut votes = vec![0usize; boundaries.len()];
        for &i in &l.indices {
            let p = points[i as usize];
            let b = (0..boundaries.len())
                .min_by(|&a, &c| boundaries[a].distance(p).total_cmp(&boundaries[c].distance(p)))
                .unwrap();
            votes[b] += 1;
        }
        let b = (0..boundaries.len()).max_by_key(|&b| votes[b]).unwrap();
        assert!(!matched[b], "{label}: two loops follow boundary {b}");
        matched[b] = true;
        assert_eq!(l.kind == LoopKind::Outer, b == 0, "{label}: the rim must be the outer loop, holes holes");
        // Cyclic order against the angular order around the true boundary's centre.
        let angles: Vec<f64> = l.indices.iter().map(|&i| boundaries[b].angle(points[i as usize])).collect();
        let mut by_angle: Vec<usize> = (0..angles.len()).collect();
        by_angle.sort_by(|&x, &y| angles[x].total_cmp(&angles[y]));
        let mut ranks = vec![0u32; angles.len()];
        for (rank, &x) in by_angle.iter().enumerate() {
            ranks[x] = rank as u32;
        }
        taus.push(cyclic_kendall_tau(&ranks));
    }
    println!("{label}: taus {taus:?}");
    Scores { precision, recall, taus }
}

fn holes(count: usize) -> Vec<([f64; 2], f64)> {
    let all = [
        ([0.45, 0.0], 0.13),
        ([-0.45, 0.05], 0.14),
        ([0.0, 0.45], 0.12),
        ([0.05, -0.45], 0.15),
        ([0.4, 0.42], 0.1),
        ([-0.42, -0.4], 0.11),
        ([-0.4, 0.42], 0.1),
        ([0.0, 0.0], 0.13),
    ];
    all[..count].to_vec()
}

fn run_disc(n: usize, hole_count: usize, noise: f64, flat: bool, seed: u64) -> Scores {
    let hs = holes(hole_count);
    let mut s = shapes::disc_with_holes(n, &hs, seed);
    if flat {
        for p in &mut s.points {
            p.z = 0.0;
        }
    }
    let spacing = (std::f64::consts::PI / n as f64).sqrt();
    let noisy = if noise > 0.0 { shapes::add_noise(&s, noise * spacing, seed + 100) } else { s.clone() };
    // Ground truth: the outermost row along every boundary, as the boundary of the α-shape with
    // α = 3 spacings of the xy positions of the data (what the cloud shows; with noise, points
    // move across the row by about their jitter). The same row of the noise-free positions is
    // scored too and printed.
    let truth = alpha_boundary_xy(&noisy.points, 3.0 * spacing);
    let mut boundaries = vec![TrueBoundary { centre: [0.0, 0.0], radius: 1.0 }];
    boundaries.extend(hs.iter().map(|&(c, r)| TrueBoundary { centre: c, radius: r }));
    let r = boundary_loops(&noisy.points, None, &BoundaryParams::default(), &NoProgress).unwrap();
    let label = format!("disc n={n} holes={hole_count} noise={noise} flat={flat}");
    if noise > 0.0 {
        let clean_truth = alpha_boundary_xy(&s.points, 3.0 * spacing);
        let clean = score(&s.points, &clean_truth, &boundaries, &r, &format!("{label} (noise-free row)"));
        println!("{label}: against the noise-free row: precision {:.3} recall {:.3}", clean.precision, clean.recall);
    }
    score(&s.points, &truth, &boundaries, &r, &label)
}

/// Jittered discs, flat and curved, with 0, 4 and 8 holes of radius above the detection bound,
/// noise-free and with Gaussian noise of 0.1 spacing: exactly one closed, simple loop per true
/// boundary, the rim outer, each in the true cyclic order (τ ≥ 0.98), and precision and recall
/// of the outermost row of the data at least 0.95.
#[test]
fn discs_with_holes_give_one_loop_per_boundary() {
    let cases = [
        (20_000, 0, 0.0, true),
        (20_000, 0, 0.1, true),
        (20_000, 4, 0.0, false),
        (20_000, 4, 0.1, false),
        (20_000, 8, 0.0, true),
        (40_000, 8, 0.0, false),
        (40_000, 8, 0.1, false),
    ];
    for (n, holes, noise, flat) in cases {
        let s = run_disc(n, holes, noise, flat, 7);
        assert!(s.taus.iter().all(|&t| t >= 0.98), "taus {:?}", s.taus);
        println!("holes {holes} noise {noise}: precision {:.3} recall {:.3}", s.precision, s.recall);
        assert!(s.recall >= 0.95, "recall {}", s.recall);
        assert!(s.precision >= 0.95, "precision {}", s.precision);
    }
}

/// The same loops, as cyclic sets, after shuffling the input.
#[test]
fn loops_do_not_depend_on_the_input_order() {
    let s = shapes::disc_with_holes(20_000, &holes(3), 3);
    let params = BoundaryParams::default();
    let a = boundary_loops(&s.points, None, &params, &NoProgress).unwrap();
    let n = s.points.len();
    let perm: Vec<usize> = (0..n).map(|i| (i * 7919 + 13) % n).collect();
    assert_eq!(
        {
            let mut p = perm.clone();
            p.sort_unstable();
            p
        },
        (0..n).collect::<Vec<_>>()
    );
    let shuffled: Vec<Point3> = perm.iter().map(|&i| s.points[i]).collect();
    let b = boundary_loops(&shuffled, None, &params, &NoProgress).unwrap();
    let sets = |r: &BoundaryResult, map: &dyn Fn(u32) -> u32| {
        let mut v: Vec<Vec<u32>> = r
            .loops
            .iter()
            .map(|l| {
                let mut x: Vec<u32> = l.indices.iter().map(|&i| map(i)).collect();
                x.sort_unstable();
                x
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(a.loops.len(), 4, "{:?}", a.loops.iter().map(|l| (l.kind, l.indices.len())).collect::<Vec<_>>());
    assert_eq!(sets(&a, &|i| i), sets(&b, &|i| perm[i as usize] as u32));
}

/// Exact duplicates (10% of the points copied, the copies spread through the input) give the
/// same loops, as sets of positions, as the cloud without them; every copy of a loop vertex is a
/// boundary point. Found by scripts/robustness.py: on a uniformly random disc the copies used to
/// split the boundary graph into one open chain.
#[test]
fn exact_duplicates_give_the_loops_of_the_distinct_points() {
    let s = shapes::disc_with_holes(20_000, &holes(4), 5);
    let params = BoundaryParams::default();
    let a = boundary_loops(&s.points, None, &params, &NoProgress).unwrap();
    let mut rng = pointweave_testkit::Rng::new(11);
    let mut with_copies = s.points.clone();
    for _ in 0..s.points.len() / 10 {
        let p = s.points[rng.below(s.points.len())];
        let at = rng.below(with_copies.len() + 1);
        with_copies.insert(at, p);
    }
    let b = boundary_loops(&with_copies, None, &params, &NoProgress).unwrap();
    let key = |p: Point3| p.to_array().map(f64::to_bits);
    let sets = |r: &BoundaryResult, pts: &[Point3]| {
        let mut v: Vec<Vec<[u64; 3]>> = r
            .loops
            .iter()
            .map(|l| {
                assert!(l.closed, "an open chain of {} points", l.indices.len());
                let mut x: Vec<[u64; 3]> = l.indices.iter().map(|&i| key(pts[i as usize])).collect();
                x.sort_unstable();
                let before = x.len();
                x.dedup();
                assert_eq!(x.len(), before, "a loop visits a position twice");
                x
            })
            .collect();
        v.sort();
        v
    };
    assert_eq!(b.loops.len(), 5);
    assert_eq!(sets(&a, &s.points), sets(&b, &with_copies));
    let on_loops: std::collections::HashSet<[u64; 3]> =
        b.loops.iter().flat_map(|l| l.indices.iter().map(|&i| key(with_copies[i as usize]))).collect();
    let expected: Vec<u32> =
        (0..with_copies.len() as u32).filter(|&i| on_loops.contains(&key(with_copies[i as usize]))).collect();
    assert_eq!(b.boundary_points, expected);
    assert!(b.stage_seconds.iter().any(|(name, _)| *name == "duplicates"));
}

/// A closed cloud has no boundary loops.
#[test]
fn closed_sphere_has_no_loops() {
    let s = shapes::sphere(20_000, 1.0, 4);
    let r = boundary_loops(&s.points, None, &BoundaryParams::default(), &NoProgress).unwrap();
    println!("sphere: {} detected, loops {}", r.detected.len(), r.loops.len());
    assert!(r.loops.is_empty(), "{} loops", r.loops.len());
    assert!(r.boundary_points.is_empty());
}

/// Bad input gives named errors.
#[test]
fn bad_input_is_refused() {
    use pointweave::boundary::BoundaryError;
    let few = [Point3::ZERO, Point3::X];
    assert!(matches!(
        boundary_loops(&few, None, &BoundaryParams::default(), &NoProgress),
        Err(BoundaryError::TooFewPoints { .. })
    ));
    let mut s = shapes::disc_height_field(500, 1).points;
    s[17].y = f64::NAN;
    assert_eq!(
        boundary_loops(&s, None, &BoundaryParams::default(), &NoProgress),
        Err(BoundaryError::NonFinite { point: 17 })
    );
    let ok = shapes::disc_height_field(500, 1).points;
    let bad = BoundaryParams { gamma: Some(7.0), ..BoundaryParams::default() };
    assert!(matches!(boundary_loops(&ok, None, &bad, &NoProgress), Err(BoundaryError::InvalidParameter(_))));
    let normals = vec![pointweave::Vector3::Z; 3];
    assert!(matches!(
        boundary_loops(&ok, Some(&normals), &BoundaryParams::default(), &NoProgress),
        Err(BoundaryError::NormalCount { .. })
    ));
}

/// A sphere with three round caps cut off: three closed hole loops (no loop encloses the others
/// in projection, so none is outer), each simple and following one cap rim.
#[test]
fn sphere_with_holes_gives_one_hole_loop_per_cap() {
    let caps = [
        pointweave::Vector3::Z,
        pointweave::Vector3::new(1.0, 0.0, -0.3).normalize(),
        pointweave::Vector3::new(-0.5, -0.8, -0.2).normalize(),
    ];
    let cos = 0.3f64.cos();
    let s = shapes::sphere(30_000, 1.0, 9);
    let points: Vec<Point3> =
        s.points.iter().copied().filter(|p| caps.iter().all(|c| p.normalize().dot(*c) < cos)).collect();
    let r = boundary_loops(&points, None, &BoundaryParams::default(), &NoProgress).unwrap();
    let summary: Vec<_> = r.loops.iter().map(|l| (l.kind, l.closed, l.indices.len(), l.crossings)).collect();
    println!("sphere with 3 holes: {summary:?} {:?}", r.rejected);
    assert_eq!(r.loops.len(), 3, "{summary:?}");
    let mut followed = Vec::new();
    for l in &r.loops {
        assert!(l.closed && l.crossings == 0 && l.kind == LoopKind::Hole, "{summary:?}");
        let centre = l.indices.iter().map(|&i| points[i as usize]).sum::<Point3>().normalize();
        let cap = (0..3).max_by(|&a, &b| centre.dot(caps[a]).total_cmp(&centre.dot(caps[b]))).unwrap();
        followed.push(cap);
    }
    followed.sort_unstable();
    assert_eq!(followed, vec![0, 1, 2]);
}

/// Given (true) normals replace the estimate: the same boundaries are found, and the loops run
/// with the surface on their left around the given normals (the rim counter-clockwise seen from
/// above, the holes clockwise).
#[test]
fn given_normals_are_used_and_orient_the_loops() {
    let hs = holes(4);
    let s = shapes::disc_with_holes(20_000, &hs, 7);
    let r = boundary_loops(&s.points, Some(&s.normals), &BoundaryParams::default(), &NoProgress).unwrap();
    assert_eq!(r.loops.len(), 5);
    for l in &r.loops {
        assert!(l.closed && l.crossings == 0);
        let poly: Vec<[f64; 2]> = l.indices.iter().map(|&i| [s.points[i as usize].x, s.points[i as usize].y]).collect();
        let area: f64 = (0..poly.len())
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>();
        assert_eq!(area > 0.0, l.kind == LoopKind::Outer, "{:?} with signed area {area}", l.kind);
    }
}

/// The vertices of a committed mesh (testdata/) and the mesh's own boundary loops.
fn mesh_cloud(name: &str) -> (Vec<Point3>, Vec<pointweave::Polyline>) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata").join(name);
    let data = pointweave::io::read(&path).unwrap();
    let mesh = pointweave::TriMesh { vertices: data.cloud.positions.clone(), triangles: data.triangles };
    let truth = pointweave::mesh::boundary_loops(&mesh).unwrap();
    (data.cloud.positions, truth)
}

/// Real meshes with one boundary (CGAL demo data, testdata/README.md): the cloud of their
/// vertices gives one closed outer loop whose points match the mesh's boundary vertices
/// (precision and recall at least 0.9, the bar for real models) in the mesh's cyclic
/// order (Kendall tau at least 0.98 on the shared points).
#[test]
fn vertices_of_real_meshes_give_the_mesh_boundary() {
    for name in ["patch-20.off", "mesh_with_border.off"] {
        let (points, truth) = mesh_cloud(name);
        assert_eq!(truth.len(), 1, "{name}: the mesh has one boundary loop");
        let r = boundary_loops(&points, None, &BoundaryParams::default(), &NoProgress).unwrap();
        assert_eq!(r.loops.len(), 1, "{name}: {} loops", r.loops.len());
        let l = &r.loops[0];
        assert!(l.closed && l.kind == LoopKind::Outer, "{name}: {:?} {:?}", l.closed, l.kind);
        let mut is_true = vec![false; points.len()];
        for &i in &truth[0].indices {
            is_true[i as usize] = true;
        }
        let hits = r.boundary_points.iter().filter(|&&i| is_true[i as usize]).count();
        let precision = hits as f64 / r.boundary_points.len() as f64;
        let recall = hits as f64 / truth[0].indices.len() as f64;
        // Cyclic order on the shared points.
        let mut position = vec![u32::MAX; points.len()];
        for (rank, &i) in truth[0].indices.iter().filter(|i| l.indices.contains(i)).enumerate() {
            position[i as usize] = rank as u32;
        }
        let ranks: Vec<u32> = l.indices.iter().map(|&i| position[i as usize]).filter(|&p| p != u32::MAX).collect();
        let tau = cyclic_kendall_tau(&ranks);
        println!("{name}: {} points, precision {precision:.3} recall {recall:.3} tau {tau:.3}", points.len());
        assert!(precision >= 0.9 && recall >= 0.9, "{name}: precision {precision:.3} recall {recall:.3}");
        assert!(tau >= 0.98, "{name}: tau {tau}");
    }
}

/// Degenerate clouds (issue 9's table, boundary column): each gives the expected valid result
/// (its loop count) or the expected named error, never a panic. Printed as a table with
/// `--nocapture`.
#[test]
fn degenerate_clouds_give_a_result_or_a_named_error() {
    use pointweave::boundary::BoundaryError;
    /// What a case must give.
    #[derive(Debug)]
    enum Expect {
        Loops(usize),
        TooFewPoints,
        Normals,
        NonFinite(usize),
    }
    let cases = shapes::degenerate_clouds().into_iter().map(|(name, pts)| {
        let expect = match name {
            "all identical" | "collinear" => Expect::Normals,
            "10% exact duplicates" | "scale 1e-9" | "scale 1e9" | "UTM-like offset" => Expect::Loops(1),
            "two far-apart clusters" => Expect::Loops(2),
            "NaN mixed in" => Expect::NonFinite(7),
            _ => Expect::TooFewPoints,
        };
        (name, pts, expect)
    });
    for (name, pts, expect) in cases {
        let result = boundary_loops(&pts, None, &BoundaryParams::default(), &NoProgress);
        let outcome = match &result {
            Ok(r) => format!("ok: {} loops, {} boundary points", r.loops.len(), r.boundary_points.len()),
            Err(e) => format!("error: {e}"),
        };
        println!("| {name} | {outcome} |");
        match (expect, result) {
            (Expect::Loops(count), Ok(r)) => {
                let n = pts.len() as u32;
                assert_eq!(r.loops.len(), count, "{name}");
                assert!(r.loops.iter().all(|l| l.closed), "{name}: {outcome}");
                assert!(r.boundary_points.iter().all(|&i| i < n), "{name}");
                for l in &r.loops {
                    assert!(l.indices.iter().all(|&i| i < n) && (0.0..=1.0).contains(&l.confidence), "{name}");
                }
            }
            (Expect::TooFewPoints, Err(BoundaryError::TooFewPoints { points, .. })) => assert_eq!(points, pts.len()),
            (Expect::Normals, Err(BoundaryError::Normals(_))) => {}
            (Expect::NonFinite(point), Err(e)) => assert_eq!(e, BoundaryError::NonFinite { point }, "{name}"),
            (expect, _) => panic!("{name}: expected {expect:?}, got {outcome}"),
        }
    }
}
