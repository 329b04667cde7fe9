//! OFF reading and writing (being written).

use std::path::Path;

use super::{Dataset, IoError, WriteOptions};

/// Reads a OFF file.
///
/// # Errors
/// See [`super::read`].
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    Err(IoError::Unsupported { path: path.to_path_buf(), message: "OFF reading is not implemented yet".into() })
}

/// Writes a OFF file atomically.
///
/// # Errors
/// See [`super::write`].
pub fn write(path: &Path, _data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    Err(IoError::Unsupported { path: path.to_path_buf(), message: "OFF writing is not implemented yet".into() })
}
