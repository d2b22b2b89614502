//! STL (to be implemented).

use crate::{Error, Result, TriMesh};
use std::io::Write;

/// Parse a STL file.
pub fn read(_bytes: &[u8], source: &str) -> Result<TriMesh> {
    Err(Error::BadInput(format!(
        "{source}: STL reading is not implemented yet"
    )))
}

/// Write a STL file.
pub fn write(_w: &mut dyn Write, _mesh: &TriMesh) -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "STL writing is not implemented yet",
    ))
}
