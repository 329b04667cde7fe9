//! Normals: `cargo run -p pointweave --example 03_normals -- [IN] [OUT.ply]`.
//!
//! PCA normals on 16 nearest neighbours, oriented by minimum-spanning-tree propagation, written
//! with the points.

use std::path::PathBuf;

use pointweave::normals::{estimate_normals, NormalParams};
use pointweave::progress::NoProgress;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let input = PathBuf::from(args.next().unwrap_or_else(|| "testdata/bunny.xyz".into()));
    let output = args.next().map(PathBuf::from);
    let mut data = pointweave::io::read(&input)?;
    let result = estimate_normals(&data.cloud.positions, &NormalParams::default(), &NoProgress)?;
    println!("orientation: {:?}", result.orientation);
    println!("timings: {:?}", result.timings);
    data.cloud.normals = Some(result.normals().to_vec());
    if let Some(output) = output {
        pointweave::io::write(&output, &data, &pointweave::io::WriteOptions::default())?;
        println!("wrote {}", output.display());
    }
    Ok(())
}
