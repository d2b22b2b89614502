//! PLY (to be implemented).

use super::VertexAttributes;
use crate::{Error, Result, TriMesh};
use std::io::Write;

/// Parse a PLY file.
pub fn read(_bytes: &[u8], source: &str) -> Result<TriMesh> {
    Err(Error::BadInput(format!(
        "{source}: PLY reading is not implemented yet"
    )))
}

/// Write a PLY file.
pub fn write(
    _w: &mut dyn Write,
    _mesh: &TriMesh,
    _attributes: &VertexAttributes,
) -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "PLY writing is not implemented yet",
    ))
}
