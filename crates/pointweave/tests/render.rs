//! Renders checked by image statistics (not bytes): coverage against the projected area,
//! symmetry, where the highlighted pixels lie, what the views and options change, and that the
//! same input gives the same image.

use pointweave::io::Dataset;
use pointweave::render::{render, write_png, Image, Overlay, RenderError, RenderParams, Shading, View};
use pointweave::{Point3, PointCloud, Polyline, TriMesh};
use pointweave_testkit::meshes;

fn dataset(mesh: &TriMesh) -> Dataset {
    Dataset {
        triangles: mesh.triangles.clone(),
        ..Dataset::from_cloud(PointCloud::from_positions(mesh.vertices.clone()))
    }
}

fn params(view: View) -> RenderParams {
    RenderParams { view, width: 320, height: 240, ..RenderParams::default() }
}

fn pixel(img: &Image, x: u32, y: u32) -> [u8; 3] {
    let i = 3 * (y * img.width + x) as usize;
    [img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]]
}

fn mask(img: &Image, pred: impl Fn([u8; 3]) -> bool) -> Vec<(u32, u32)> {
    (0..img.height).flat_map(|y| (0..img.width).map(move |x| (x, y))).filter(|&(x, y)| pred(pixel(img, x, y))).collect()
}

const WHITE: [u8; 3] = [255, 255, 255];

/// A sphere fills a disc of the radius the camera fit gives (90% of the height), symmetric left
/// to right in the front view, lit brighter towards the light (upper left) than at the lower right.
#[test]
fn a_sphere_covers_its_projected_disc_symmetrically() {
    let sphere = meshes::icosphere(4);
    let (img, report) = render(&dataset(&sphere), None, &params(View::Front)).unwrap();
    assert_eq!((img.width, img.height, img.rgb.len()), (320, 240, 320 * 240 * 3));
    assert_eq!(report.boundary_edges, 0);
    let radius = 0.45 * 240.0;
    let expected = std::f64::consts::PI * radius * radius / (320.0 * 240.0);
    assert!((report.covered_fraction - expected).abs() < 0.02 * expected + 0.003, "{report:?} vs {expected}");
    let drawn = mask(&img, |c| c != WHITE);
    assert_eq!(drawn.len() as f64, (report.covered_fraction * 320.0 * 240.0).round());
    let mirrored = drawn.iter().filter(|&&(x, y)| pixel(&img, 319 - x, y) != WHITE).count();
    assert!(mirrored as f64 > 0.99 * drawn.len() as f64, "{mirrored} of {}", drawn.len());
    let lum = |c: [u8; 3]| c.iter().map(|&v| f64::from(v)).sum::<f64>();
    let (cx, cy) = (160.0, 120.0);
    let at = |dx: f64, dy: f64| lum(pixel(&img, (cx + dx * radius) as u32, (cy + dy * radius) as u32));
    assert!(at(-0.4, -0.5) > at(0.5, 0.5) + 30.0, "lit side {} vs far side {}", at(-0.4, -0.5), at(0.5, 0.5));
}

/// A disc mesh (a square grid) seen from the top: boundary edges red, on the rim, about 2.5 px
/// times its perimeter in pixels; the wireframe adds dark pixels inside.
#[test]
fn boundary_edges_of_a_disc_are_red_and_on_its_rim() {
    let disc = meshes::grid_disc(24, 24);
    let data = dataset(&disc);
    let (img, report) = render(&data, None, &params(View::Top)).unwrap();
    assert!(report.boundary_edges > 20, "{report:?}");
    let red = mask(&img, |c| c[0] > 180 && c[1] < 80 && c[2] < 80);
    assert!(!red.is_empty());
    // The grid disc is a square: red pixels lie on the edges of the drawn region's box.
    let drawn = mask(&img, |c| c != WHITE);
    let (x0, x1) = (drawn.iter().map(|p| p.0).min().unwrap(), drawn.iter().map(|p| p.0).max().unwrap());
    let (y0, y1) = (drawn.iter().map(|p| p.1).min().unwrap(), drawn.iter().map(|p| p.1).max().unwrap());
    let on_edge =
        red.iter().filter(|&&(x, y)| x.abs_diff(x0).min(x.abs_diff(x1)).min(y.abs_diff(y0)).min(y.abs_diff(y1)) <= 3);
    let on_edge = on_edge.count();
    assert!(on_edge as f64 > 0.98 * red.len() as f64, "{on_edge} of {} red pixels on the rim", red.len());
    let perimeter = 2 * (x1 - x0 + y1 - y0) as usize;
    assert!(red.len() > perimeter && red.len() < 4 * perimeter, "{} red pixels, perimeter {perimeter}", red.len());
    let (wired, _) = render(&data, None, &RenderParams { wireframe: true, ..params(View::Top) }).unwrap();
    let dark = |img: &Image| mask(img, |c| c.iter().all(|&v| v < 70)).len();
    assert!(dark(&wired) > 10 * (dark(&img) + 1), "wireframe {} vs {}", dark(&wired), dark(&img));
}

/// Faces seen from their back are drawn in the back colour (orange): a sphere with its faces
/// reversed is orange where the consistent one is blue-grey.
#[test]
fn back_faces_have_their_own_colour() {
    let sphere = meshes::icosphere(3);
    let mut inside_out = sphere.clone();
    for t in &mut inside_out.triangles {
        t.swap(1, 2);
    }
    let blueish = |img: &Image| mask(img, |c| c != WHITE && c[2] > c[0]).len();
    let (out, _) = render(&dataset(&sphere), None, &params(View::Iso)).unwrap();
    let (inv, _) = render(&dataset(&inside_out), None, &params(View::Iso)).unwrap();
    let drawn = mask(&out, |c| c != WHITE).len();
    assert!(blueish(&out) as f64 > 0.95 * drawn as f64);
    assert!((blueish(&inv) as f64) < 0.05 * drawn as f64);
}

/// Clouds are splats; the overlay's loops are drawn in the palette's first colour (amber) and
/// land where the loop is; smooth shading, views and the splat radius change the image; the
/// same input gives the same image.
#[test]
fn clouds_overlays_views_and_determinism() {
    let disc = meshes::grid_disc(30, 30);
    let cloud = Dataset::from_cloud(PointCloud::from_positions(disc.vertices.clone()));
    let (img, report) = render(&cloud, None, &params(View::Top)).unwrap();
    assert_eq!(report.points, disc.vertices.len());
    assert!(report.point_radius >= 0.75 && report.covered_fraction > 0.05, "{report:?}");
    let rim: Vec<u32> = pointweave::mesh::boundary_loops(&disc).unwrap()[0].indices.clone();
    let overlay = Overlay {
        points: disc.vertices.clone(),
        polylines: vec![Polyline { indices: rim, closed: true }],
        edges: vec![],
    };
    let (with, r2) = render(&cloud, Some(&overlay), &params(View::Top)).unwrap();
    assert!(r2.segments > 20);
    let amber = mask(&with, |c| c[0] > 200 && c[1] > 120 && c[1] < 200 && c[2] < 60);
    assert!(amber.len() > 100, "{} amber pixels", amber.len());
    assert!(mask(&img, |c| c[0] > 200 && c[1] > 120 && c[1] < 200 && c[2] < 60).is_empty());
    let small = render(&cloud, None, &RenderParams { point_radius: Some(1.0), ..params(View::Top) }).unwrap().1;
    let big = render(&cloud, None, &RenderParams { point_radius: Some(4.0), ..params(View::Top) }).unwrap().1;
    assert!(big.covered_fraction > 4.0 * small.covered_fraction, "{big:?} {small:?}");
    let torus = dataset(&meshes::torus_mesh(40, 20, 1.0, 0.3));
    let a = render(&torus, None, &params(View::Iso)).unwrap().0;
    assert_eq!(a, render(&torus, None, &params(View::Iso)).unwrap().0);
    assert_ne!(a, render(&torus, None, &params(View::Top)).unwrap().0);
    assert_ne!(a, render(&torus, None, &RenderParams { shading: Shading::Smooth, ..params(View::Iso) }).unwrap().0);
    // The top view of a torus shows its hole: the centre pixel is background.
    let top = render(&torus, None, &params(View::Top)).unwrap().0;
    assert_eq!(pixel(&top, 160, 120), WHITE);
    assert_ne!(pixel(&top, 160, 120 - 90), WHITE);
}

#[test]
fn bad_input_is_refused_and_png_round_trips() {
    let empty = Dataset::default();
    assert_eq!(render(&empty, None, &RenderParams::default()).unwrap_err(), RenderError::NoPoints);
    let mut d = dataset(&meshes::tetrahedron());
    assert!(matches!(
        render(&d, None, &RenderParams { width: 0, ..RenderParams::default() }),
        Err(RenderError::BadSize { .. })
    ));
    d.triangles.push([0, 1, 9]);
    assert!(matches!(render(&d, None, &RenderParams::default()), Err(RenderError::IndexOutOfRange { index: 9, .. })));
    d.triangles.pop();
    d.cloud.positions[2] = Point3::new(f64::NAN, 0.0, 0.0);
    assert_eq!(render(&d, None, &RenderParams::default()).unwrap_err(), RenderError::NonFinite { point: 2 });
    for radius in [0.0, -1.0, f64::NAN, 1e9] {
        let p = RenderParams { point_radius: Some(radius), ..RenderParams::default() };
        assert!(matches!(render(&d, None, &p), Err(RenderError::BadPointRadius { .. })), "{radius}");
    }
    // The largest splat on a small image is clipped to it (it used to loop over the whole brush).
    let one = Dataset::from_cloud(PointCloud::from_positions(vec![Point3::ONE]));
    let p = RenderParams {
        point_radius: Some(pointweave::render::MAX_POINT_RADIUS),
        width: 40,
        height: 30,
        ..RenderParams::default()
    };
    assert_eq!(render(&one, None, &p).unwrap().1.covered_fraction, 1.0);
    let (img, report) = render(&one, None, &params(View::Iso)).unwrap();
    assert!(report.covered_fraction > 0.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.png");
    write_png(&path, &img).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (320, 240));
    assert_eq!(&buf[..info.buffer_size()], img.rgb.as_slice());
}
