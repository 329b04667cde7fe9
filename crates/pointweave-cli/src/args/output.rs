//! Flags for commands that write a file.

use std::path::PathBuf;

use clap::Args;

/// Output file and encoding.
#[derive(Args, Debug, Clone)]
pub struct OutputArgs {
    /// Output file; the format comes from the extension (ply, obj, off, stl, xyz, pcd, las, laz).
    #[arg(short = 'o', long = "output", value_name = "OUT")]
    pub output: PathBuf,
    /// Write text instead of binary where the format has both (PLY, PCD).
    #[arg(long)]
    pub ascii: bool,
}

impl OutputArgs {
    /// The library's write options.
    pub fn options(&self) -> pointweave::io::WriteOptions {
        pointweave::io::WriteOptions { ascii: self.ascii }
    }
}
