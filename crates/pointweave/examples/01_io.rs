//! Reading and writing: `cargo run -p pointweave --example 01_io -- IN OUT`.
//!
//! Reads any supported file (format from the extension), prints what it holds, and writes it in
//! the format of OUT (atomically).

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = PathBuf::from(args.next().unwrap_or_else(|| "testdata/bunny.off".into()));
    let output = args.next().map(PathBuf::from);
    let data = pointweave::io::read(&input)?;
    println!(
        "{}: {} points, {} triangles, normals: {}",
        input.display(),
        data.cloud.len(),
        data.triangles.len(),
        data.cloud.normals.is_some()
    );
    if let Some(bbox) = pointweave::Aabb::from_points(&data.cloud.positions) {
        println!("bounding box {:?} .. {:?}", bbox.min, bbox.max);
    }
    if let Some(output) = output {
        pointweave::io::write(&output, &data, &pointweave::io::WriteOptions::default())?;
        println!("wrote {}", output.display());
    }
    Ok(())
}
