//! glTF 2.0 / GLB (to be implemented).

use super::VertexAttributes;
use crate::{Error, Result, TriMesh};
use std::io::Write;
use std::path::Path;

/// Parse a glTF or GLB file; `base` is the folder external buffers are relative to.
pub fn read(_bytes: &[u8], source: &str, _base: &Path) -> Result<TriMesh> {
    Err(Error::BadInput(format!(
        "{source}: glTF reading is not implemented yet"
    )))
}

/// Write a GLB file.
pub fn write_glb(
    _w: &mut dyn Write,
    _mesh: &TriMesh,
    _attributes: &VertexAttributes,
) -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "GLB writing is not implemented yet",
    ))
}
