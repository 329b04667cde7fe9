//! Accuracy and orientation of the normals stage under variants of its defaults, on synthetic
//! shapes and (with `POINTWEAVE_DATA`) the vertex clouds of bunny00 and elephant. The figures
//! quoted in the `pointweave::normals` module docs come from here.
//!
//! `cargo run --release -p pointweave-benches --bin normals_variants` (add
//! `POINTWEAVE_DATA=DIR` for the real models).

use pointweave::neighbourhood::Neighbourhood;
use pointweave::normals::{estimate_normals, NormalParams, Orientation, PcaScale};
use pointweave::progress::NoProgress;
use pointweave::{Point3, Vector3};
use pointweave_testkit::shapes;

/// Area-weighted vertex normals of a mesh, flipped so that the enclosed volume is positive.
fn vertex_cloud(path: &std::path::Path) -> Result<(Vec<Point3>, Vec<Vector3>), Box<dyn std::error::Error>> {
    let data = pointweave::io::read(path)?;
    let v = data.cloud.positions;
    let mut normals = vec![Vector3::ZERO; v.len()];
    let mut volume = 0.0;
    for t in &data.triangles {
        let [a, b, c] = t.map(|i| v[i as usize]);
        let face = (b - a).cross(c - a);
        volume += a.dot(b.cross(c)) / 6.0;
        for &i in t {
            normals[i as usize] += face;
        }
    }
    let sign = if volume < 0.0 { -1.0 } else { 1.0 };
    Ok((v, normals.iter().map(|n| n.normalize_or_zero() * sign).collect()))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cases: Vec<(String, Vec<Point3>, Vec<Vector3>)> = Vec::new();
    let s = shapes::sphere(20_000, 1.0, 0x5eed_0001);
    cases.push(("sphere 20k".into(), s.points.clone(), s.normals.clone()));
    let t = shapes::torus(20_000, 1.0, 0.5, 0x5eed_0002);
    cases.push(("torus 20k".into(), t.points, t.normals));
    let ns = shapes::add_noise(&s, 0.002, 0x5eed_0003);
    cases.push(("noisy sphere".into(), ns.points, ns.normals));
    if let Some(dir) = std::env::var_os("POINTWEAVE_DATA") {
        for m in ["bunny00", "elephant"] {
            let (p, n) = vertex_cloud(&std::path::PathBuf::from(&dir).join(format!("cgal/data/meshes/{m}.off")))?;
            cases.push((m.into(), p, n));
        }
    }
    println!("| shape | k | PCA scale | tree k | mean unoriented ° | max ° | outward % | neighbours used |");
    println!("|---|---:|---|---:|---:|---:|---:|---:|");
    for (name, points, reference) in &cases {
        // Vertices without faces have no reference normal and are not scored.
        let keep: Vec<usize> = (0..points.len()).filter(|&i| reference[i] != Vector3::ZERO).collect();
        for k in [16usize, 24] {
            for scale in [PcaScale::Full, PcaScale::default()] {
                for primary in [6usize, 8, 16] {
                    let params = NormalParams {
                        neighbourhood: Neighbourhood::Knn { k },
                        scale,
                        orientation: Orientation::Mst { k: None, primary_k: Some(primary) },
                    };
                    let r = estimate_normals(points, &params, &NoProgress)?;
                    let (mut sum, mut max, mut out) = (0.0, 0.0f64, 0usize);
                    for &i in &keep {
                        let (n, g) = (r.normals()[i], reference[i]);
                        let a = n.cross(g).length().atan2(n.dot(g).abs()).to_degrees();
                        sum += a;
                        max = max.max(a);
                        out += usize::from(n.dot(g) > 0.0);
                    }
                    let used = r.pca.neighbours_used.iter().map(|&u| u as f64).sum::<f64>() / points.len() as f64;
                    let scale_name = if matches!(scale, PcaScale::Full) { "full" } else { "adaptive" };
                    println!(
                        "| {name} | {k} | {scale_name} | {primary} | {:.3} | {:.1} | {:.3} | {used:.1} |",
                        sum / keep.len() as f64,
                        max,
                        100.0 * out as f64 / keep.len() as f64
                    );
                }
            }
        }
    }
    Ok(())
}
