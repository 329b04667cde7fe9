//! The parameterization transformation (thesis Fig. 9.15):
//! `cargo run -p pointweave --example 04_morph -- [DISC_MESH] [OUT_PREFIX]`.
//!
//! Morphs a disc mesh into its convex combination map (mean value weights, circle border) by
//! smoothing with the boundary fixed on the circle, and writes one OBJ per λ:
//! `OUT_PREFIX-0.obj` (the shape) … `OUT_PREFIX-inf.obj` (the map, z = 0).

use std::path::PathBuf;

use pointweave::io::{Dataset, WriteOptions};
use pointweave::laplacian::WeightKind;
use pointweave::param::BorderShape;
use pointweave::smooth::ParameterizationMorph;
use pointweave::{PointCloud, TriMesh};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = PathBuf::from(args.next().unwrap_or_else(|| "testdata/patch-20.off".into()));
    let prefix = args.next().unwrap_or_else(|| "morph".into());
    let data = pointweave::io::read(&input)?;
    let mesh = TriMesh { vertices: data.cloud.positions.clone(), triangles: data.triangles.clone() };
    let mut morph = ParameterizationMorph::new(&mesh, WeightKind::MeanValue, BorderShape::Circle)?;
    for (name, lambda) in [("0", 0.0), ("1", 1.0), ("10", 10.0), ("100", 100.0), ("inf", f64::INFINITY)] {
        let vertices = morph.at(lambda)?;
        let out = PathBuf::from(format!("{prefix}-{name}.obj"));
        let frame = Dataset {
            cloud: PointCloud::from_positions(vertices),
            triangles: mesh.triangles.clone(),
            ..Dataset::default()
        };
        pointweave::io::write(&out, &frame, &WriteOptions::default())?;
        println!("λ = {lambda}: wrote {}", out.display());
    }
    Ok(())
}
