//! One module per subcommand.

pub mod average;
pub mod boundary;
pub mod check;
pub mod convert;
pub mod curve;
pub mod graph;
pub mod info;
pub mod mesh;
pub mod normals;
pub mod param;
pub mod render;
pub mod smooth;

use std::path::Path;

use pointweave::io::Dataset;

/// Reads an input file; the library's error already names the file and the position.
pub fn read_input(path: &Path) -> anyhow::Result<Dataset> {
    Ok(pointweave::io::read(path)?)
}
