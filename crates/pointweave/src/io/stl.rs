//! STL reading and writing (being written).

use std::path::Path;

use super::{Dataset, IoError, WriteOptions};

/// Reads an STL file.
///
/// # Errors
/// See [`super::read`].
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    Err(IoError::Unsupported { path: path.to_path_buf(), message: "STL reading is not implemented yet".into() })
}

/// Writes an STL file atomically.
///
/// # Errors
/// See [`super::write`].
pub fn write(path: &Path, _data: &Dataset, _options: &WriteOptions) -> Result<(), IoError> {
    Err(IoError::Unsupported { path: path.to_path_buf(), message: "STL writing is not implemented yet".into() })
}
