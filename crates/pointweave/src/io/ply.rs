//! PLY reading and writing (being written).

use std::path::Path;

use super::{Dataset, IoError, WriteOptions};

/// Reads a PLY file.
///
/// # Errors
/// See [`super::read`].
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    Err(IoError::Unsupported { path: path.to_path_buf(), message: "PLY reading is not implemented yet".into() })
}

/// Writes a PLY file atomically.
///
/// # Errors
/// See [`super::write`].
pub fn write(path: &Path, _data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    Err(IoError::Unsupported { path: path.to_path_buf(), message: "PLY writing is not implemented yet".into() })
}
