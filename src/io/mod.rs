//! Mesh files: OBJ, PLY, OFF, STL and glTF/GLB, chosen by extension, read into a
//! validated [`TriMesh`] and written atomically (temporary file beside the target, then
//! rename), so a failed run never leaves a partial file.
//!
//! Readers keep the file's vertex order and its unreferenced vertices (STL, which has no
//! shared vertices, is welded on identical positions), so a result that only moves
//! vertices can be written back with the input's numbering.

mod atomic;
pub mod document;
mod fan;
mod fill_attributes;
mod float_text;
pub mod gltf;
mod gltf_document;
pub mod obj;
pub mod obj_document;
mod obj_fill;
pub mod off;
mod off_document;
pub mod ply;
pub mod ply_document;
pub mod stl;

pub use atomic::{block_atomic_writes, write_atomically};

use crate::mesh::validate::{validate, ValidationReport};
use crate::{Error, Result, TriMesh, Vec3};
use std::path::Path;

/// The file formats, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// Stanford PLY (`.ply`): ASCII and binary in, binary little endian out.
    Ply,
    /// Object File Format (`.off`).
    Off,
    /// STL (`.stl`): ASCII and binary in, binary out.
    Stl,
    /// glTF 2.0 (`.gltf` JSON with buffers, read only).
    Gltf,
    /// Binary glTF (`.glb`).
    Glb,
}

impl Format {
    /// The format's usual name (`OBJ`, `PLY`, `OFF`, `STL`, `glTF`, `GLB`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Obj => "OBJ",
            Format::Ply => "PLY",
            Format::Off => "OFF",
            Format::Stl => "STL",
            Format::Gltf => "glTF",
            Format::Glb => "GLB",
        }
    }

    /// The format for writing `path`: as [`Format::from_path`], but `.gltf` (which would
    /// need separate buffer files) is refused in favour of `.glb`. A usage error (exit code
    /// 2), raised before any work is done.
    pub fn writable_from_path(path: &Path) -> Result<Format> {
        match Format::from_path(path)? {
            Format::Gltf => Err(Error::input(
                path,
                "writing .gltf is not supported; write .glb (binary glTF) instead",
            )),
            format => Ok(format),
        }
    }

    /// The format for `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("obj") => Ok(Format::Obj),
            Some("ply") => Ok(Format::Ply),
            Some("off") => Ok(Format::Off),
            Some("stl") => Ok(Format::Stl),
            Some("gltf") => Ok(Format::Gltf),
            Some("glb") => Ok(Format::Glb),
            Some(other) => Err(Error::input(
                path,
                format!(
                    "unknown extension '.{other}' (supported: .obj .ply .off .stl .gltf .glb)"
                ),
            )),
            None => Err(Error::input(
                path,
                "no file extension to choose a format by (supported: .obj .ply .off .stl .gltf .glb)",
            )),
        }
    }
}

/// Optional per-vertex data written beside the positions.
#[derive(Clone, Copy, Debug, Default)]
pub struct VertexAttributes<'a> {
    /// Unit normals, one per vertex.
    pub normals: Option<&'a [Vec3]>,
    /// sRGB colours, one per vertex.
    pub colors: Option<&'a [[u8; 3]]>,
}

/// A mesh read from a file, with the counted warnings of its validation.
#[derive(Clone, Debug)]
pub struct ReadMesh {
    /// The mesh, in the file's vertex order.
    pub mesh: TriMesh,
    /// Zero-area faces, duplicate faces and unreferenced vertices found.
    pub report: ValidationReport,
}

/// Read and validate a mesh; the format is chosen by extension.
///
/// Errors ([`Error::BadInput`]) name the file and, where it applies, the line or element:
/// missing or empty file, unknown extension, malformed or truncated content, absurd header
/// counts, non-finite coordinates, indices out of range, faces with a repeated vertex, a
/// mesh without faces.
///
/// Vertex copies split for their attributes are welded ([`document`]); the mesh is the
/// file's own when there are none.
pub fn read_mesh(path: &Path) -> Result<ReadMesh> {
    let (document, report) = document::read_document(path, &document::ReadOptions::default())?;
    Ok(ReadMesh {
        mesh: document.scene_mesh(),
        report,
    })
}

/// Read and validate a mesh exactly as the file numbers it, without welding.
pub fn read_file_mesh(path: &Path) -> Result<ReadMesh> {
    let format = Format::from_path(path)?;
    let bytes = std::fs::read(path).map_err(|e| Error::input(path, format!("cannot read: {e}")))?;
    if bytes.is_empty() {
        return Err(Error::input(path, "empty file"));
    }
    let source = path.display().to_string();
    let mesh = match format {
        Format::Obj => obj::read(&bytes, &source)?,
        Format::Ply => ply::read(&bytes, &source)?,
        Format::Off => off::read(&bytes, &source)?,
        Format::Stl => stl::read(&bytes, &source)?,
        Format::Gltf | Format::Glb => {
            gltf::read(&bytes, &source, path.parent().unwrap_or(Path::new(".")))?
        }
    };
    let report = validate(&mesh, &source)?;
    Ok(ReadMesh { mesh, report })
}

/// Write `mesh` to `path` (format by extension), atomically.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    write_mesh_with(path, mesh, &VertexAttributes::default())
}

/// Write `mesh` with optional per-vertex normals and colours (where the format holds them:
/// PLY and GLB both; OBJ colours only; OFF and STL neither), atomically.
pub fn write_mesh_with(path: &Path, mesh: &TriMesh, attributes: &VertexAttributes) -> Result<()> {
    let format = Format::writable_from_path(path)?;
    let n = mesh.num_vertices();
    if attributes.normals.is_some_and(|a| a.len() != n)
        || attributes.colors.is_some_and(|a| a.len() != n)
    {
        return Err(Error::Output(format!(
            "{}: vertex attributes must have one entry per vertex ({n})",
            path.display()
        )));
    }
    write_atomically(path, |w| match format {
        Format::Obj => obj::write(w, mesh, attributes),
        Format::Ply => ply::write(w, mesh, attributes),
        Format::Off => off::write(w, mesh),
        Format::Stl => stl::write(w, mesh),
        Format::Glb | Format::Gltf => gltf::write_glb(w, mesh, attributes),
    })
}
