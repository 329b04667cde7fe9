//! Integration tests of the discrete Laplacians (ALGORITHMS.md §3.1–§3.4) on meshes: ordered
//! 1-rings, row sums, symmetry of the uniform and cotangent matrices, linear reproduction by mean
//! value, shape-preserving and cotangent weights on a planar mesh, and named errors.

use pointweave::laplacian::{
    laplacian, laplacian_rows, LaplacianError, Normalization, StencilError, Stencils, WeightKind,
};
use pointweave::{Point3, Polyline, TriMesh};
use pointweave_testkit::meshes;

fn jittered_grid(n: usize, seed: u64) -> TriMesh {
    meshes::jittered_grid_disc(n, 0.3, seed)
}

fn interior(mesh: &TriMesh, rings: &Stencils) -> Vec<bool> {
    (0..mesh.vertices.len()).map(|i| rings.closed[i]).collect()
}

#[test]
fn mesh_one_rings_are_counter_clockwise_closed_inside_and_open_on_the_boundary() {
    let mesh = meshes::grid_disc(3, 3);
    let rings = Stencils::mesh_one_rings(&mesh).unwrap();
    assert!(rings.ordered);
    for v in 0..mesh.vertices.len() {
        let p = mesh.vertices[v];
        let on_boundary = p.x == 0.0 || p.x == 1.0 || p.y == 0.0 || p.y == 1.0;
        assert_eq!(rings.closed[v], !on_boundary, "vertex {v}");
        let ring = rings.of(v);
        let pairs = if rings.closed[v] { ring.len() } else { ring.len() - 1 };
        for j in 0..pairs {
            let (a, b) = (mesh.vertices[ring[j] as usize] - p, mesh.vertices[ring[(j + 1) % ring.len()] as usize] - p);
            assert!(a.cross(b).z > 0.0, "vertex {v}: {ring:?} not counter-clockwise");
        }
    }
    // Interior vertex (1, 1) of the 3 x 3 grid has six neighbours.
    assert_eq!(rings.of(5).len(), 6);
    let sphere = meshes::icosphere(2);
    let rings = Stencils::mesh_one_rings(&sphere).unwrap();
    assert!(rings.closed.iter().all(|&c| c));
    assert!((0..sphere.vertices.len()).all(|v| (5..=6).contains(&rings.of(v).len())));
    assert!(matches!(Stencils::mesh_one_rings(&meshes::bowtie()), Err(LaplacianError::NonManifoldVertex { .. })));
    let flipped = meshes::with_flipped_face(&sphere, 3);
    assert_eq!(Stencils::mesh_one_rings(&flipped), Err(LaplacianError::InconsistentOrientation { edges: 3 }));
}

/// Row sums vanish, the unnormalized diagonal is the weight sum, the normalized one is 1, and
/// on a mesh (a symmetric neighbour relation) the uniform and cotangent `L^u` are symmetric
/// (`D − A` for uniform weights).
#[test]
fn row_sums_vanish_and_symmetric_weights_give_symmetric_matrices() {
    for mesh in [jittered_grid(12, 1), meshes::icosphere(3)] {
        let rings = Stencils::mesh_one_rings(&mesh).unwrap();
        let wanted = interior(&mesh, &rings);
        for kind in WeightKind::ALL {
            for normalization in [Normalization::Unnormalized, Normalization::RowNormalized] {
                let l = if kind == WeightKind::ShapePreserving {
                    laplacian_rows(&mesh.vertices, &rings, kind, normalization, &wanted).unwrap()
                } else {
                    laplacian(&mesh.vertices, &rings, kind, normalization).unwrap()
                };
                l.matrix.validate().unwrap();
                for (i, s) in l.matrix.row_sums().iter().enumerate() {
                    assert!(s.abs() < 1e-12 * l.matrix.get(i, i).abs().max(1.0), "{kind:?} row {i}: {s}");
                }
                if normalization == Normalization::RowNormalized {
                    assert!((0..l.matrix.rows()).all(|i| l.matrix.row(i).0.is_empty() || l.matrix.get(i, i) == 1.0));
                }
                if normalization == Normalization::Unnormalized
                    && matches!(kind, WeightKind::Uniform | WeightKind::Cotangent)
                {
                    let symmetric = (0..l.matrix.rows()).all(|i| {
                        let (cols, vals) = l.matrix.row(i);
                        cols.iter()
                            .zip(vals)
                            .all(|(&j, &v)| (l.matrix.get(j as usize, i) - v).abs() <= 1e-12 * v.abs().max(1.0))
                    });
                    assert!(symmetric, "{kind:?} L^u not symmetric");
                }
                if kind.always_positive() {
                    assert_eq!(l.negative_weights, 0, "{kind:?}");
                }
            }
        }
        let uniform = laplacian(&mesh.vertices, &rings, WeightKind::Uniform, Normalization::Unnormalized).unwrap();
        assert!((0..mesh.vertices.len()).all(|v| uniform.matrix.get(v, v) == rings.of(v).len() as f64));
    }
}

/// ALGORITHMS.md §3.4 linear reproduction on a planar mesh: affine functions are in the
/// kernel of the interior rows for mean value, shape-preserving and cotangent weights (to
/// 1e-12), not for uniform and reciprocal ones.
#[test]
fn affine_functions_are_harmonic_at_interior_vertices_of_a_planar_mesh() {
    let mesh = jittered_grid(16, 2);
    let rings = Stencils::mesh_one_rings(&mesh).unwrap();
    let wanted = interior(&mesh, &rings);
    let f: Vec<f64> = mesh.vertices.iter().map(|p| 2.0 * p.x - 3.0 * p.y + 0.5).collect();
    for kind in WeightKind::ALL {
        let l = laplacian_rows(&mesh.vertices, &rings, kind, Normalization::RowNormalized, &wanted).unwrap();
        let worst = l.matrix.mul_vec(&f).iter().map(|v| v.abs()).fold(0.0, f64::max);
        if matches!(kind, WeightKind::Uniform | WeightKind::Reciprocal) {
            assert!(worst > 1e-4, "{kind:?}: {worst}");
        } else {
            assert!(worst < 1e-12, "{kind:?}: {worst}");
        }
    }
}

#[test]
fn unordered_stencils_and_bad_input_are_named_errors() {
    let mesh = jittered_grid(4, 3);
    let nb = pointweave::neighbourhood::Neighbourhoods {
        offsets: (0..=mesh.vertices.len()).map(|i| 2 * i).collect(),
        indices: (0..mesh.vertices.len()).flat_map(|i| [((i + 1) % 25) as u32, ((i + 2) % 25) as u32]).collect(),
        distances: vec![1.0; 2 * mesh.vertices.len()],
    };
    let unordered = Stencils::from_neighbourhoods(&nb);
    assert_eq!(
        laplacian(&mesh.vertices, &unordered, WeightKind::MeanValue, Normalization::RowNormalized),
        Err(LaplacianError::NeedsOrder { kind: WeightKind::MeanValue })
    );
    laplacian(&mesh.vertices, &unordered, WeightKind::Reciprocal, Normalization::RowNormalized).unwrap();
    let rings = Stencils::mesh_one_rings(&mesh).unwrap();
    // Shape-preserving on every row fails at a boundary vertex, naming it.
    let err = laplacian(&mesh.vertices, &rings, WeightKind::ShapePreserving, Normalization::RowNormalized).unwrap_err();
    assert!(matches!(err, LaplacianError::Stencil { point: 0, source: StencilError::NeedsClosedRing { .. } }), "{err}");
    let mut nan = mesh.vertices.clone();
    nan[7].y = f64::NAN;
    assert_eq!(
        laplacian(&nan, &rings, WeightKind::Uniform, Normalization::Unnormalized),
        Err(LaplacianError::NonFinite { point: 7 })
    );
    let mut dup = mesh.vertices.clone();
    dup[6] = dup[5];
    let err = laplacian(&dup, &rings, WeightKind::Reciprocal, Normalization::Unnormalized).unwrap_err();
    assert!(matches!(err, LaplacianError::Stencil { source: StencilError::CoincidentNeighbour { .. }, .. }), "{err}");
    assert!(matches!(
        laplacian(&mesh.vertices[..3], &rings, WeightKind::Uniform, Normalization::Unnormalized),
        Err(LaplacianError::LengthMismatch { .. })
    ));
}

/// §9.2: on a polyline, reciprocal weights are the chord-ratio weights, so the row-normalized
/// Laplacian vanishes on a nonuniformly sampled straight line (the Laplacian vector is a
/// multiple of the second divided difference with respect to chord length) and is the
/// `h₋ h₊ / 2`-scaled second divided difference on a parabola; closed polylines wrap, networks
/// join at junctions, and the path graph with uniform weights gives second differences.
#[test]
fn polyline_curve_network_and_path_graph_stencils() {
    let ts = [0.0, 0.1, 0.35, 0.4, 0.9, 1.7, 1.75];
    let line: Vec<Point3> = ts.iter().map(|&t| Point3::new(1.0 + 2.0 * t, -t, 0.5 * t)).collect();
    let open = Polyline { indices: (0..7).collect(), closed: false };
    let stencils = Stencils::from_polylines(7, std::slice::from_ref(&open)).unwrap();
    assert_eq!(stencils.of(0), &[1]);
    assert_eq!(stencils.of(3), &[2, 4]);
    let l = laplacian(&line, &stencils, WeightKind::Reciprocal, Normalization::RowNormalized).unwrap();
    for i in 1..6 {
        let h_minus = ts[i] - ts[i - 1];
        let h_plus = ts[i + 1] - ts[i];
        assert!((l.matrix.get(i, i - 1) + h_plus / (h_minus + h_plus)).abs() < 1e-12, "row {i}");
        let lx: Point3 = (0..7).map(|j| line[j] * l.matrix.get(i, j)).sum();
        assert!(lx.length() < 1e-12, "row {i}: {lx:?}");
    }
    // A parabola y = x²: (L y)_i = −(h₋ h₊ / 2) · (second divided difference) = −h₋ h₊.
    let parabola: Vec<Point3> = ts.iter().map(|&t| Point3::new(t, t * t, 0.0)).collect();
    let l = laplacian(&parabola, &stencils, WeightKind::Reciprocal, Normalization::RowNormalized).unwrap();
    for i in 1..6 {
        let (h_minus, h_plus) = (ts[i] - ts[i - 1], ts[i + 1] - ts[i]);
        let ly: f64 = (0..7).map(|j| parabola[j].y * l.matrix.get(i, j)).sum();
        // Chord lengths are not the x steps on a parabola: compare with the chords.
        let (c_minus, c_plus) = ((parabola[i] - parabola[i - 1]).length(), (parabola[i + 1] - parabola[i]).length());
        let expected = parabola[i].y - (c_plus * parabola[i - 1].y + c_minus * parabola[i + 1].y) / (c_minus + c_plus);
        assert!((ly - expected).abs() < 1e-12 && expected < 0.0, "row {i}: {ly} vs {expected} ({h_minus}, {h_plus})");
    }
    // Closed: the ends become neighbours.
    let closed = Stencils::from_polylines(7, &[Polyline { indices: (0..7).collect(), closed: true }]).unwrap();
    assert_eq!(closed.of(0), &[1, 6]);
    // A network: two polylines meeting at vertex 3, one vertex (7) on none.
    let network =
        [Polyline { indices: vec![0, 1, 2, 3], closed: false }, Polyline { indices: vec![4, 5, 3, 6], closed: false }];
    let s = Stencils::from_polylines(8, &network).unwrap();
    assert_eq!(s.of(3), &[2, 5, 6]);
    assert!(s.of(7).is_empty());
    assert!(matches!(
        Stencils::from_polylines(3, &network),
        Err(LaplacianError::NeighbourOutOfRange { neighbour: 3, points: 3, .. })
    ));
    // Path graph, uniform weights: x_i − (x_{i−1} + x_{i+1}) / 2.
    let path = Stencils::path(5);
    let signal: Vec<Point3> = (0..5).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    let l = laplacian(&signal, &path, WeightKind::Uniform, Normalization::RowNormalized).unwrap();
    assert_eq!((l.matrix.get(2, 1), l.matrix.get(2, 2), l.matrix.get(2, 3)), (-0.5, 1.0, -0.5));
    assert_eq!((l.matrix.get(0, 0), l.matrix.get(0, 1)), (1.0, -1.0));
    // Ordered weights need rings, which curves do not have.
    assert!(matches!(
        laplacian(&signal, &path, WeightKind::MeanValue, Normalization::RowNormalized),
        Err(LaplacianError::NeedsOrder { .. })
    ));
}
