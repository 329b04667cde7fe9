//! Integration tests of `normals`: PCA accuracy on shapes with known normals, orientation,
//! degenerate inputs, scale and offset invariance, determinism, and real models (`#[ignore]`).

use pointweave::neighbourhood::{compute, Neighbourhood};
use pointweave::normals::{
    estimate_normals, estimate_normals_with_index, orient_mst, orient_mst_with_primary, pca_normals,
    pca_normals_scaled, Consistency, NormalFlag, NormalParams, NormalsError, Orientation, OrientationOutcome, PcaScale,
};
use pointweave::progress::NoProgress;
use pointweave::spatial::{BruteForce, KdTree};
use pointweave::{Point3, Vector3};
use pointweave_testkit::shapes::{self, Sample};

const SEED_SPHERE: u64 = 0x5EED_5FE2;
const SEED_TORUS: u64 = 0x5EED_7025;
const SEED_NOISE: u64 = 0x5EED_0015;
const SEED_PLANE: u64 = 0x5EED_71A2;

/// Accuracy of estimated normals against reference normals.
#[derive(Debug)]
struct Figures {
    /// Mean unoriented angle, degrees: `acos(|n · n_ref|)`.
    mean_unoriented_deg: f64,
    /// Largest unoriented angle, degrees.
    max_unoriented_deg: f64,
    /// Fraction with `n · n_ref > 0`.
    outward: f64,
}

fn figures(normals: &[Vector3], reference: &[Vector3]) -> Figures {
    assert_eq!(normals.len(), reference.len());
    let mut sum = 0.0;
    let mut max = 0.0f64;
    let mut out = 0usize;
    for (n, r) in normals.iter().zip(reference) {
        // atan2 of |sin| and |cos| stays accurate for tiny angles (acos does not).
        let c = n.dot(*r);
        let a = n.cross(*r).length().atan2(c.abs()).to_degrees();
        sum += a;
        max = max.max(a);
        out += (c > 0.0) as usize;
    }
    let len = normals.len() as f64;
    Figures { mean_unoriented_deg: sum / len, max_unoriented_deg: max, outward: out as f64 / len }
}

fn run(points: &[Point3], params: &NormalParams) -> pointweave::normals::NormalsResult {
    estimate_normals(points, params, &NoProgress).expect("normals")
}

#[test]
fn sphere_20k_accurate_and_outward() {
    let s = shapes::sphere(20_000, 1.0, SEED_SPHERE);
    let r = run(&s.points, &NormalParams::default());
    let f = figures(r.normals(), &s.normals);
    println!("sphere 20k: {f:?} timings {:?}", r.timings);
    assert!(f.mean_unoriented_deg < 1.0, "{f:?}");
    assert_eq!(f.outward, 1.0, "{f:?}");
    assert!(r.pca.flags.iter().all(|x| *x == NormalFlag::Ok));
    let OrientationOutcome::Mst(rep) = &r.orientation else { panic!("not oriented") };
    assert_eq!(rep.components, 1);
    // On a sphere of radius 1 sampled this densely the surface variation is small.
    let mean_sv = r.pca.surface_variation.iter().sum::<f64>() / 20_000.0;
    assert!(mean_sv < 0.01, "surface variation {mean_sv}");
}

#[test]
fn torus_20k_accurate_and_outward() {
    // R = 1, r = 0.5 (Open3D's default torus). PCA error grows with curvature: measured 1.03° for
    // r = 0.35 and 0.98° for r = 0.4 at k = 16, see the report.
    let s = shapes::torus(20_000, 1.0, 0.5, SEED_TORUS);
    let r = run(&s.points, &NormalParams::default());
    let f = figures(r.normals(), &s.normals);
    println!("torus 20k: {f:?}");
    assert!(f.mean_unoriented_deg < 1.0, "{f:?}");
    assert_eq!(f.outward, 1.0, "{f:?}");
}

#[test]
fn noisy_sphere_is_oriented_outward() {
    let s = shapes::add_noise(&shapes::sphere(20_000, 1.0, SEED_SPHERE), 0.002, SEED_NOISE);
    let r = run(&s.points, &NormalParams { neighbourhood: Neighbourhood::Knn { k: 24 }, ..Default::default() });
    let f = figures(r.normals(), &s.normals);
    println!("noisy sphere (sigma 0.002): {f:?}");
    assert!(f.mean_unoriented_deg < 6.0, "{f:?}");
    assert_eq!(f.outward, 1.0, "{f:?}");
}

/// Noise of the order of the spacing (σ = spacing on a 50k-point torus, the regime of
/// `torus_n1000000_s0.001` scaled down): almost no fit is flat, so the cloud counts as noisy;
/// the adaptive scale keeps the whole neighbourhoods and orientation uses Hoppe's plain
/// consistency (the mirrored one flips steep edges between parallel normals) with the flux vote
/// deciding the side. Before these rules: 42° mean error and about half the normals inward on the
/// 1M cloud.
#[test]
fn noise_of_the_order_of_the_spacing_is_handled_as_noise() {
    let clean = shapes::torus(50_000, 1.0, 0.35, SEED_TORUS);
    // Area 4π² R r ≈ 13.8, so the spacing is about sqrt(13.8 / 50000) ≈ 0.017.
    let s = shapes::add_noise(&clean, 0.017, SEED_NOISE);
    let r = run(&s.points, &NormalParams::default());
    let f = figures(r.normals(), &s.normals);
    let OrientationOutcome::Mst(rep) = &r.orientation else { panic!("not oriented") };
    println!("torus 50k, sigma = spacing: {f:?}, {rep:?}");
    assert_eq!(rep.consistency, Consistency::Plain);
    assert_eq!(rep.flux_components, 1);
    let full = run(&s.points, &NormalParams { scale: PcaScale::Full, ..Default::default() });
    let g = figures(full.normals(), &s.normals);
    assert!(f.mean_unoriented_deg <= g.mean_unoriented_deg + 1.0, "adaptive {f:?} vs full {g:?}");
    assert!(f.outward >= 0.95, "{f:?}");
    // The clean torus is clean: mirrored consistency.
    let c = run(&clean.points, &NormalParams::default());
    let OrientationOutcome::Mst(rep) = &c.orientation else { panic!("not oriented") };
    assert_eq!(rep.consistency, Consistency::Mirrored);
}

/// The flux vote (step 6 of `orient_mst`) agrees with the root rule on a clean closed surface and
/// stays out of flat patches, where the flux is zero.
#[test]
fn flux_vote_decides_the_side_of_a_closed_surface() {
    let s = shapes::sphere(5_000, 1.0, SEED_SPHERE);
    let index = KdTree::new(&s.points).unwrap();
    let nb = compute(&index, Neighbourhood::Knn { k: 8 }, &NoProgress).unwrap();
    // All normals inward, consistently: the root rule turns the root outward (+x), the
    // propagation follows it, so everything ends outward; the flux agrees and reverses nothing.
    let mut normals: Vec<Vector3> = s.normals.iter().map(|n| -*n).collect();
    let rep = orient_mst(&s.points, &mut normals, &nb).unwrap();
    assert_eq!((rep.flux_components, rep.reversed_components), (1, 0));
    assert!(normals.iter().zip(&s.normals).all(|(a, b)| a.dot(*b) > 0.0));
    assert_eq!(rep.flipped, s.points.len());
    // A flat patch has no flux: the root rule stands.
    let plane = shapes::plane_patch(2_000, SEED_SPHERE);
    let index = KdTree::new(&plane.points).unwrap();
    let nb = compute(&index, Neighbourhood::Knn { k: 8 }, &NoProgress).unwrap();
    let mut normals = plane.normals.clone();
    let rep = orient_mst(&plane.points, &mut normals, &nb).unwrap();
    assert_eq!((rep.flux_components, rep.reversed_components), (0, 0));
}

/// A tilted plane patch: `plane_patch` rotated so that its normal is `(1, 2, 2)/3`.
fn tilted_plane(n: usize, scale: f64, offset: Vector3) -> Sample {
    let flat = shapes::plane_patch(n, SEED_PLANE);
    let nrm = Vector3::new(1.0, 2.0, 2.0) / 3.0;
    let t1 = Vector3::new(2.0, -2.0, 1.0) / 3.0;
    let t2 = nrm.cross(t1);
    let points = flat.points.iter().map(|p| offset + (t1 * p.x + t2 * p.y) * scale).collect();
    Sample { points, normals: vec![nrm; n] }
}

#[test]
fn planes_at_three_scales_and_utm_offsets() {
    let params = NormalParams { orientation: Orientation::None, ..Default::default() };
    let mut reference = None;
    for scale in [1e-3, 1.0, 1e3] {
        for offset in [Vector3::ZERO, Vector3::new(5e5, 5.7e6, 120.0)] {
            let s = tilted_plane(2500, scale, offset);
            let r = run(&s.points, &params);
            let f = figures(r.normals(), &s.normals);
            println!("plane scale {scale:e} offset {offset:?}: max {:e} deg", f.max_unoriented_deg);
            assert!(r.pca.flags.iter().all(|x| *x == NormalFlag::Ok));
            // Exact up to rounding of the coordinates: relative rounding of a coordinate of
            // magnitude |offset| over a neighbourhood of diameter ~0.1 * scale.
            let coord_ulp = (offset.abs().max_element() + scale) * f64::EPSILON;
            let allowed_rad = 1e-12 + 100.0 * coord_ulp / (0.05 * scale);
            assert!(f.max_unoriented_deg.to_radians() <= allowed_rad, "scale {scale}, offset {offset:?}: {f:?}");
            assert!(r.pca.surface_variation.iter().all(|v| *v < 1e-12 + 1e3 * coord_ulp / scale));
            if offset == Vector3::ZERO && scale == 1.0 {
                reference = Some(r.normals().to_vec());
            }
        }
    }
    // UTM-offset metre-scale patch: as accurate as at the origin to 1e-7 rad.
    let s = tilted_plane(2500, 1.0, Vector3::new(5e5, 5.7e6, 120.0));
    let far = run(&s.points, &params);
    let near = reference.unwrap();
    for (a, b) in far.normals().iter().zip(&near) {
        assert!(1.0 - a.dot(*b).abs() < 1e-14, "{a:?} vs {b:?}");
    }
}

#[test]
fn viewpoint_orientation_points_at_the_viewer() {
    let s = tilted_plane(900, 1.0, Vector3::ZERO);
    let viewer = Point3::new(0.5, 0.5, 0.5) - Vector3::new(1.0, 2.0, 2.0) * 10.0;
    let r = run(&s.points, &NormalParams { orientation: Orientation::Viewpoint(viewer), ..Default::default() });
    assert!(r.normals().iter().zip(&s.points).all(|(n, p)| n.dot(viewer - *p) > 0.0));
    let OrientationOutcome::Viewpoint(rep) = r.orientation else { panic!("no viewpoint report") };
    assert_eq!(rep.tangential, 0);
}

#[test]
fn degenerate_inputs_give_documented_flags_and_errors() {
    // Collinear cloud: every neighbourhood is a line -> AllCollinear.
    let line: Vec<Point3> = (0..50).map(|i| Point3::new(1.0 + i as f64 * 0.1, 2.0, -1.0)).collect();
    let e = estimate_normals(&line, &NormalParams::default(), &NoProgress).unwrap_err();
    assert_eq!(e, NormalsError::AllCollinear { collinear: 50, other: 0 });
    // Too few points for k = 16.
    let few: Vec<Point3> = (0..10).map(|i| Point3::new(i as f64, (i * i) as f64, 0.0)).collect();
    assert_eq!(
        estimate_normals(&few, &NormalParams::default(), &NoProgress).unwrap_err(),
        NormalsError::TooFewPoints { points: 10, k: 16 }
    );
    // A plane plus a far-away line: the line's points are flagged collinear, the plane's Ok.
    let mut pts = tilted_plane(400, 1.0, Vector3::ZERO).points;
    pts.extend((0..20).map(|i| Point3::new(100.0 + i as f64 * 0.01, 0.0, 0.0)));
    let idx = BruteForce::new(&pts).unwrap();
    let nb = compute(&idx, Neighbourhood::Knn { k: 8 }, &NoProgress).unwrap();
    let pca = pca_normals(&pts, &nb).unwrap();
    assert!(pca.flags[..400].iter().all(|f| *f == NormalFlag::Ok));
    assert!(pca.flags[400..].iter().all(|f| *f == NormalFlag::Collinear));
    assert!(pca.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-12));
    // Ball neighbourhoods that catch nobody: TooFewNeighbours.
    let isolated = vec![Point3::ZERO, Point3::new(10.0, 0.0, 0.0), Point3::new(0.0, 10.0, 0.0)];
    let idx = BruteForce::new(&isolated).unwrap();
    let nb =
        compute(&idx, Neighbourhood::Ball { radius: pointweave::neighbourhood::Length::Absolute(1.0) }, &NoProgress)
            .unwrap();
    let pca = pca_normals(&isolated, &nb).unwrap();
    assert_eq!(pca.flags, vec![NormalFlag::TooFewNeighbours; 3]);
}

#[test]
fn kdtree_and_brute_force_give_identical_normals() {
    let s = shapes::torus(1500, 1.0, 0.4, SEED_TORUS);
    let tree = KdTree::new(&s.points).unwrap();
    let bf = BruteForce::new(&s.points).unwrap();
    let p = NormalParams::default();
    let a = estimate_normals_with_index(&tree, &p, &NoProgress).unwrap();
    let b = estimate_normals_with_index(&bf, &p, &NoProgress).unwrap();
    assert_eq!(a.pca, b.pca);
}

#[test]
fn deterministic_across_thread_counts() {
    let s = shapes::torus(30_000, 1.0, 0.3, SEED_TORUS);
    let runs: Vec<_> = [1, 2]
        .iter()
        .map(|&t| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap();
            pool.install(|| run(&s.points, &NormalParams::default()))
        })
        .collect();
    let bits = |r: &pointweave::normals::NormalsResult| -> Vec<[u64; 3]> {
        r.normals().iter().map(|n| [n.x.to_bits(), n.y.to_bits(), n.z.to_bits()]).collect()
    };
    assert_eq!(bits(&runs[0]), bits(&runs[1]));
    assert_eq!(runs[0].pca, runs[1].pca);
    assert_eq!(runs[0].orientation, runs[1].orientation);
}

#[test]
fn orientation_repairs_random_signs_on_the_torus() {
    let s = shapes::torus(8000, 1.0, 0.4, SEED_TORUS);
    // True normals with pseudo-random signs.
    let mut normals: Vec<Vector3> =
        s.normals.iter().enumerate().map(|(i, n)| if (i * 2654435761) % 7 < 3 { -*n } else { *n }).collect();
    let tree = KdTree::new(&s.points).unwrap();
    let nb = compute(&tree, Neighbourhood::Knn { k: 12 }, &NoProgress).unwrap();
    let rep = orient_mst(&s.points, &mut normals, &nb).unwrap();
    assert_eq!(rep.components, 1);
    assert_eq!(rep.weak_tree_edges, 0);
    assert!(normals.iter().zip(&s.normals).all(|(a, b)| a.dot(*b) > 0.999));
}

/// Two parallel grids (spacing 1) at `z = 0` and `z = 1.5`: the 8 nearest neighbours of an
/// interior point lie in its own grid (4 at distance 1, 4 at √2), the 9th is across the gap. The
/// `k = 16` fit mixes both sheets; the adaptive one must pick the 8-prefix, which is exactly flat.
#[test]
fn adaptive_scale_fits_one_side_of_a_thin_slab() {
    let m = 20;
    let mut points = Vec::new();
    for z in [0.0, 1.5] {
        for i in 0..m * m {
            points.push(Point3::new((i % m) as f64, (i / m) as f64, z));
        }
    }
    let tree = KdTree::new(&points).unwrap();
    let nb = compute(&tree, Neighbourhood::Knn { k: 16 }, &NoProgress).unwrap();
    let full = pca_normals_scaled(&points, &nb, PcaScale::Full, &NoProgress).unwrap();
    let adaptive = pca_normals_scaled(&points, &nb, PcaScale::default(), &NoProgress).unwrap();
    let interior = |i: usize| {
        let (x, y) = ((i % (m * m)) % m, (i % (m * m)) / m);
        (3..m - 3).contains(&x) && (3..m - 3).contains(&y)
    };
    let mut checked = 0;
    for i in (0..points.len()).filter(|&i| interior(i)) {
        assert!(full.surface_variation[i] > 0.02, "point {i}: the full fit should see both sheets");
        assert_eq!(adaptive.neighbours_used[i], 8, "point {i}");
        assert!(adaptive.surface_variation[i] < 1e-15, "point {i}: {}", adaptive.surface_variation[i]);
        assert!(1.0 - adaptive.normals[i].z.abs() < 1e-14, "point {i}: {:?}", adaptive.normals[i]);
        checked += 1;
    }
    assert_eq!(checked, 2 * 14 * 14);
    // Full is the plain fit; the estimate_normals default uses Adaptive.
    assert_eq!(
        full,
        pca_normals(&points, &nb)
            .map(|mut p| {
                p.neighbours_used = vec![16; points.len()];
                p
            })
            .unwrap()
    );
    assert!(full.neighbours_used.iter().all(|&u| u == 16));
    // Invalid thresholds are rejected.
    for bad in [-0.1, 0.5, f64::NAN] {
        let scale = PcaScale::Adaptive { max_surface_variation: bad };
        assert!(matches!(pca_normals_scaled(&points, &nb, scale, &NoProgress), Err(NormalsError::InvalidParameter(_))));
        let p = NormalParams { scale, ..Default::default() };
        assert!(matches!(estimate_normals(&points, &p, &NoProgress), Err(NormalsError::InvalidParameter(_))));
    }
}

/// Primary edges build the tree; secondary edges only join parts. Two 4×4 grids (spacing 1)
/// with a gap of 4 with a 16-neighbour graph: the 6-nearest graph leaves them apart, so exactly one
/// secondary edge joins them and there is one component; with `primary_k` = all it is the plain
/// [`orient_mst`].
#[test]
fn primary_edges_build_the_tree_and_secondary_edges_connect() {
    let mut points = Vec::new();
    for x0 in [0.0, 7.0] {
        for i in 0..16 {
            points.push(Point3::new(x0 + (i % 4) as f64, (i / 4) as f64, 0.0));
        }
    }
    let scrambled: Vec<Vector3> = (0..32).map(|i| if (i * 5) % 3 == 0 { -Vector3::Z } else { Vector3::Z }).collect();
    let tree = KdTree::new(&points).unwrap();
    let nb = compute(&tree, Neighbourhood::Knn { k: 16 }, &NoProgress).unwrap();
    let nb6 = compute(&tree, Neighbourhood::Knn { k: 6 }, &NoProgress).unwrap();
    let mut n6 = scrambled.clone();
    assert_eq!(orient_mst(&points, &mut n6, &nb6).unwrap().components, 2);
    let mut n = scrambled.clone();
    let rep = orient_mst_with_primary(&points, &mut n, &nb, 6).unwrap();
    assert_eq!(rep.components, 1);
    assert!(n.iter().all(|v| *v == n[0]), "one consistent side");
    let mut a = scrambled.clone();
    let mut b = scrambled;
    assert_eq!(orient_mst_with_primary(&points, &mut a, &nb, 16).unwrap(), orient_mst(&points, &mut b, &nb).unwrap());
    assert_eq!(a, b);
}

mod real_models {
    //! Vertex clouds of real meshes, reference normals = area-weighted vertex normals of the mesh.
    use super::*;
    use std::path::PathBuf;

    fn data_dir() -> Option<PathBuf> {
        match std::env::var_os("POINTWEAVE_DATA") {
            Some(d) => Some(PathBuf::from(d)),
            None => {
                println!("POINTWEAVE_DATA is not set: skipping the real-model normals test");
                None
            }
        }
    }

    /// Vertices and area-weighted vertex normals, flipped if the mesh is inward-oriented
    /// (negative signed volume).
    pub(super) fn vertex_cloud(path: &std::path::Path) -> (Vec<Point3>, Vec<Vector3>) {
        let data = pointweave::io::read(path).expect("read mesh");
        let v = data.cloud.positions;
        let mut normals = vec![Vector3::ZERO; v.len()];
        let mut volume = 0.0;
        for t in &data.triangles {
            let [a, b, c] = t.map(|i| v[i as usize]);
            let face = (b - a).cross(c - a); // length = twice the area
            volume += a.dot(b.cross(c)) / 6.0;
            for &i in t {
                normals[i as usize] += face;
            }
        }
        let sign = if volume < 0.0 { -1.0 } else { 1.0 };
        (v, normals.iter().map(|n| n.normalize_or_zero() * sign).collect())
    }

    fn check_model(relative: &str, params: &NormalParams, min_outward: f64) {
        let Some(dir) = data_dir() else { return };
        let path = dir.join(relative);
        if !path.exists() {
            println!("{} missing: skipping", path.display());
            return;
        }
        let (points, reference) = vertex_cloud(&path);
        // Skip vertices without faces (zero reference normal).
        let r = run(&points, params);
        let keep: Vec<usize> = (0..points.len()).filter(|&i| reference[i] != Vector3::ZERO).collect();
        let est: Vec<Vector3> = keep.iter().map(|&i| r.normals()[i]).collect();
        let refn: Vec<Vector3> = keep.iter().map(|&i| reference[i]).collect();
        let f = figures(&est, &refn);
        let OrientationOutcome::Mst(rep) = &r.orientation else { panic!("not oriented") };
        println!(
            "{relative} ({} points, {params:?}): {f:?}; components {}, sizes {:?}, weak tree edges {}, flags {:?}",
            points.len(),
            rep.components,
            &rep.component_sizes[..rep.component_sizes.len().min(8)],
            rep.weak_tree_edges,
            r.pca.flag_counts()
        );
        assert!(f.outward >= min_outward, "{relative}: only {:.3}% outward", 100.0 * f.outward);
    }

    #[test]
    #[ignore = "needs POINTWEAVE_DATA (real meshes)"]
    fn bunny00_vertex_normals_outward() {
        check_model("cgal/data/meshes/bunny00.off", &NormalParams::default(), 0.995);
    }

    #[test]
    #[ignore = "needs POINTWEAVE_DATA (real meshes)"]
    fn elephant_vertex_normals_outward() {
        // 2775 vertices: the trunk, tusks and ears are only a few spacings thick, and k = 16
        // neighbourhoods span both sides. Measured (see the `normals` module docs): the defaults
        // (adaptive PCA scale, orientation tree on the 6 nearest) give 99.86% outward (mean
        // unoriented error 9.5°); fixed k = 16 PCA with the tree on all 16 gave 98.59% (15.0°);
        // k = 6 everywhere 99.82% (9.3°).
        let path = "cgal/data/meshes/elephant.off";
        check_model(path, &NormalParams::default(), 0.995);
        check_model(path, &NormalParams { neighbourhood: Neighbourhood::Knn { k: 6 }, ..Default::default() }, 0.995);
        // Each of the two changes alone.
        let full = NormalParams { scale: PcaScale::Full, ..Default::default() };
        check_model(path, &full, 0.995);
        let all_edges = Orientation::Mst { k: None, primary_k: Some(16) };
        check_model(path, &NormalParams { orientation: all_edges, ..Default::default() }, 0.985);
    }
}

/// On a clean, densely sampled sphere every full 16-neighbour fit is flat, so the adaptive scale
/// keeps it: the default normals equal plain fixed-size PCA bit for bit (the speed comparison of
/// the two lives in `benches/benches/normals.rs`, the accuracy table of all variants in
/// `benches/src/bin/normals_variants.rs`).
#[test]
fn adaptive_scale_keeps_full_fits_on_a_smooth_sphere() {
    let points = shapes::sphere(20_000, 10.0, 0xbe7c_0003).points;
    let full = NormalParams { scale: PcaScale::Full, ..Default::default() };
    let a = run(&points, &full);
    let b = run(&points, &NormalParams::default());
    assert_eq!(a.pca.normals, b.pca.normals);
    assert!(b.pca.neighbours_used.iter().all(|&u| u == 16));
}
