//! glTF 2.0 (`.gltf` JSON) and binary glTF (`.glb`).
//!
//! Reading parses and validates the document with the `gltf` crate
//! ([`gltf::Gltf::from_slice`]; no `import` feature) and reads the accessors itself, with
//! every offset, stride and count checked against the bytes present, so a malformed file is
//! an error and never a panic or a huge allocation. Buffers come from the GLB `BIN` chunk,
//! base64 `data:` URIs, or external files relative to the glTF file's folder.
//!
//! Every triangle primitive (`TRIANGLES`, and `TRIANGLE_STRIP`/`TRIANGLE_FAN` converted to
//! triangles) of every mesh instance is read, with the node transforms of the scene graph
//! applied: the default scene, else all scenes, else every mesh untransformed. A transform
//! with negative determinant reverses the triangles, keeping them oriented outward.
//! Primitives of one mesh instance that share a `POSITION` accessor share vertices.
//! Missing indices mean sequential ones.
//!
//! Writing ([`write_glb`]) produces a GLB with one mesh: f32 positions (with accessor
//! min/max), u32 indices, and optionally `NORMAL` and `COLOR_0` (linear RGB floats converted
//! from the sRGB bytes). That is for meshes from other formats: a glTF/GLB input is written
//! back as its whole document (`gltf_document.rs`).

use super::VertexAttributes;
use crate::{Error, Result, TriMesh, Vec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::json;
use gltf::mesh::Mode;
use nalgebra::{Matrix4, Quaternion, Translation3, UnitQuaternion};
use std::borrow::Cow;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// Parse a glTF or GLB file; `base` is the folder external buffers are relative to.
pub fn read(bytes: &[u8], source: &str, base: &Path) -> Result<TriMesh> {
    let gltf = parse(bytes, source)?;
    let buffers = load_buffers(&gltf, source, base)?;
    let doc = &gltf.document;
    let instances = mesh_instances(doc, source)?;
    let mut budget = Budget::new(bytes, &buffers);
    let mut out = TriMesh::default();
    let mut triangle_primitives = 0usize;
    for (mesh_index, matrix) in instances {
        let Some(mesh) = doc.meshes().nth(mesh_index) else {
            continue;
        };
        triangle_primitives +=
            read_instance(&mesh, &matrix, &buffers, source, &mut budget, &mut out)?;
    }
    if triangle_primitives == 0 {
        return Err(Error::BadInput(format!(
            "{source}: no triangle primitives in the scene ({} meshes in the file)",
            doc.meshes().len()
        )));
    }
    Ok(out)
}

/// Whether a primitive of this mode is read as triangles (lists, strips and fans).
pub(super) fn is_triangles(mode: Mode) -> bool {
    matches!(
        mode,
        Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
    )
}

/// What instancing may make of an input: the bounds [`read`] enforces.
struct Budget {
    /// Bytes of the file plus its buffers.
    input_bytes: usize,
    /// The most vertices plus triangles the scene may produce.
    limit: usize,
    /// The most mesh primitives the scene may visit.
    primitive_limit: usize,
    /// Mesh primitives visited so far.
    primitives_visited: usize,
}

impl Budget {
    /// The bounds for a file of `bytes` with these buffers.
    fn new(bytes: &[u8], buffers: &[Cow<[u8]>]) -> Budget {
        // Instancing multiplies the buffer data; bound what it may produce (vertices plus
        // triangles) by the size of the input, so a small file cannot demand a huge mesh: at
        // most 64 per input byte, or 4 Mi (about 100 MB of mesh) for inputs under 64 kB. (A
        // floor of 50 M let a 35 kB chain of nodes demand 1.2 GB, and more while the vectors
        // grew.)
        let input_bytes: usize = bytes.len() + buffers.iter().map(|b| b.len()).sum::<usize>();
        Budget {
            input_bytes,
            limit: input_bytes.saturating_mul(64).max(1 << 22),
            // Instancing also multiplies the primitives to visit, even empty ones that add
            // nothing to the mesh: many nodes of a mesh with many primitives took minutes.
            primitive_limit: input_bytes.max(1 << 20),
            primitives_visited: 0,
        }
    }

    /// Count one more primitive visited; an error past the limit.
    fn visit(&mut self, source: &str) -> Result<()> {
        self.primitives_visited += 1;
        if self.primitives_visited > self.primitive_limit {
            return Err(Error::BadInput(format!(
                "{source}: the scene instances more than {} mesh primitives, absurd \
                 for a {}-byte input",
                self.primitive_limit, self.input_bytes
            )));
        }
        Ok(())
    }

    /// An error if `out` already exceeds the vertex-plus-triangle limit.
    fn check_size(&self, out: &TriMesh, source: &str) -> Result<()> {
        if out.positions.len() + out.faces.len() > self.limit {
            return Err(Error::BadInput(format!(
                "{source}: the scene instances its meshes into more than {} vertices and \
                 triangles, absurd for a {}-byte input",
                self.limit, self.input_bytes
            )));
        }
        Ok(())
    }
}

/// Append the triangle primitives of one instance of `mesh` (under `matrix`) to `out`;
/// returns how many triangle primitives it has.
fn read_instance(
    mesh: &gltf::Mesh,
    matrix: &Matrix4<f64>,
    buffers: &[Cow<[u8]>],
    source: &str,
    budget: &mut Budget,
    out: &mut TriMesh,
) -> Result<usize> {
    let flip: bool = matrix.fixed_view::<3, 3>(0, 0).determinant() < 0.0;
    // Position accessor → (first vertex, vertex count) within this instance.
    let mut shared: HashMap<usize, (usize, usize)> = HashMap::new();
    let mut triangle_primitives = 0usize;
    for primitive in mesh.primitives() {
        budget.visit(source)?;
        if !is_triangles(primitive.mode()) {
            continue;
        }
        triangle_primitives += 1;
        budget.check_size(out, source)?;
        let at = format!("mesh {} primitive {}", mesh.index(), primitive.index());
        let Some(accessor) = primitive.get(&gltf::Semantic::Positions) else {
            return Err(Error::BadInput(format!(
                "{source}: {at} has no POSITION attribute"
            )));
        };
        let (first, count) = match shared.get(&accessor.index()) {
            Some(&known) => known,
            None => {
                let values = read_accessor(&accessor, buffers, source, 3)?;
                let known = (out.positions.len(), values.len() / 3);
                push_transformed(&values, matrix, &at, source, &mut out.positions)?;
                shared.insert(accessor.index(), known);
                known
            }
        };
        let triangles = primitive_triangles(&primitive, mesh.index(), buffers, source, count)?;
        out.faces.extend(triangles.into_iter().map(|[a, b, c]| {
            let face = if flip { [a, c, b] } else { [a, b, c] };
            face.map(|v| v + first)
        }));
    }
    Ok(triangle_primitives)
}

/// Append the positions `values` (x y z flattened) transformed by `matrix` to `positions`;
/// an error names the first non-finite one, before or after the transform.
fn push_transformed(
    values: &[f64],
    matrix: &Matrix4<f64>,
    at: &str,
    source: &str,
    positions: &mut Vec<Vec3>,
) -> Result<()> {
    for (k, p) in values.chunks_exact(3).enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            return Err(Error::BadInput(format!(
                "{source}: {at}: vertex {k} has a non-finite coordinate ({} {} {})",
                p[0], p[1], p[2]
            )));
        }
        let q = matrix.transform_point(&nalgebra::Point3::new(p[0], p[1], p[2]));
        if !(q.x.is_finite() && q.y.is_finite() && q.z.is_finite()) {
            return Err(Error::BadInput(format!(
                "{source}: {at}: vertex {k} has a non-finite coordinate after the node \
                 transforms ({} {} {})",
                q.x, q.y, q.z
            )));
        }
        positions.push(Vec3::new(q.x, q.y, q.z));
    }
    Ok(())
}

/// Parse and validate a glTF or GLB file (without loading its buffers).
pub(super) fn parse(bytes: &[u8], source: &str) -> Result<gltf::Gltf> {
    let bad = |msg: String| Error::BadInput(format!("{source}: {msg}"));
    let document_bytes = if bytes.starts_with(b"glTF") {
        glb_extent(bytes, source)?
    } else {
        let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
        if first != Some(&b'{') {
            return Err(bad(
                "not a glTF file (neither the GLB magic 'glTF' nor a JSON object)".into(),
            ));
        }
        bytes
    };
    let invalid = |e: gltf::Error| bad(format!("invalid glTF: {}", one_line(&e.to_string())));
    let unchecked = gltf::Gltf::from_slice_without_validation(document_bytes).map_err(invalid)?;
    // gltf-json's validation indexes the POSITION accessor without a bounds check (a
    // panic on a dangling reference): check those references first.
    let root = unchecked.document.into_json();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for (semantic, accessor) in &primitive.attributes {
                if accessor.value() >= root.accessors.len() {
                    return Err(bad(format!(
                        "invalid glTF: mesh {m} primitive {p}: attribute {} refers \
                         to accessor {}, but there are only {} accessors",
                        semantic.to_string(),
                        accessor.value(),
                        root.accessors.len()
                    )));
                }
            }
        }
    }
    Ok(gltf::Gltf {
        document: gltf::Document::from_json(root).map_err(invalid)?,
        blob: unchecked.blob,
    })
}

/// The triangles of a triangle primitive (`TRIANGLES`, strips and fans converted) over
/// `count` vertices, in primitive vertex indices; missing indices mean sequential ones.
/// Strips and fans skip their degenerate joint triangles; a list triangle that repeats a
/// vertex, or an index out of range, is an error.
pub(super) fn primitive_triangles(
    primitive: &gltf::Primitive,
    mesh: usize,
    buffers: &[Cow<[u8]>],
    source: &str,
    count: usize,
) -> Result<Vec<[usize; 3]>> {
    let bad = |msg: String| Error::BadInput(format!("{source}: {msg}"));
    let at = format!("mesh {mesh} primitive {}", primitive.index());
    let indices: Vec<usize> = match primitive.indices() {
        Some(acc) => {
            let raw = read_accessor(&acc, buffers, source, 1)?;
            let mut indices = Vec::with_capacity(raw.len());
            for (k, &v) in raw.iter().enumerate() {
                if !(v >= 0.0 && v < count as f64) {
                    return Err(bad(format!(
                        "{at}: index {k} refers to vertex {v}, out of range ({count} vertices)"
                    )));
                }
                indices.push(v as usize);
            }
            indices
        }
        None => (0..count).collect(),
    };
    let mut out = Vec::with_capacity(indices.len() / 3 + 2);
    let mut push = |t: usize, [a, b, c]: [usize; 3], strict: bool| -> Result<()> {
        if a == b || b == c || c == a {
            if strict {
                return Err(bad(format!(
                    "{at}: triangle {t} repeats a vertex ({a} {b} {c})"
                )));
            }
            return Ok(()); // strips and fans use degenerate triangles as joints
        }
        out.push([a, b, c]);
        Ok(())
    };
    match primitive.mode() {
        Mode::Triangles => {
            if indices.len() % 3 != 0 {
                return Err(bad(format!(
                    "{at}: {} indices is not a whole number of triangles",
                    indices.len()
                )));
            }
            for (t, tri) in indices.chunks_exact(3).enumerate() {
                push(t, [tri[0], tri[1], tri[2]], true)?;
            }
        }
        Mode::TriangleStrip => {
            for t in 0..indices.len().saturating_sub(2) {
                let (a, b, c) = (indices[t], indices[t + 1], indices[t + 2]);
                let tri = if t % 2 == 0 { [a, b, c] } else { [b, a, c] };
                push(t, tri, false)?;
            }
        }
        _ => {
            for t in 1..indices.len().saturating_sub(1) {
                push(t - 1, [indices[0], indices[t], indices[t + 1]], false)?;
            }
        }
    }
    Ok(out)
}

/// Collapse a possibly multi-line message to one line.
pub(super) fn one_line(s: &str) -> String {
    let s = s.split_whitespace().collect::<Vec<_>>().join(" ");
    if s.chars().count() > 300 {
        let cut: String = s.chars().take(300).collect();
        format!("{cut}…")
    } else {
        s
    }
}

/// Check the GLB header and return the bytes it declares.
pub(super) fn glb_extent<'a>(bytes: &'a [u8], source: &str) -> Result<&'a [u8]> {
    let word = |o: usize| {
        bytes
            .get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(Error::BadInput(format!(
            "{source}: truncated GLB: {} bytes, the header alone needs 12",
            bytes.len()
        )));
    };
    if version != 2 {
        return Err(Error::BadInput(format!(
            "{source}: unsupported GLB version {version} (only 2 is supported)"
        )));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(Error::BadInput(format!(
            "{source}: truncated GLB: the header declares {length} bytes, the file has {}",
            bytes.len()
        )));
    }
    if length < 20 {
        return Err(Error::BadInput(format!(
            "{source}: bad GLB: the header declares {length} bytes, too short for a JSON chunk"
        )));
    }
    Ok(&bytes[..length])
}

/// The data of every buffer, cut to its declared length.
pub(super) fn load_buffers<'a>(
    gltf: &'a gltf::Gltf,
    source: &str,
    base: &Path,
) -> Result<Vec<Cow<'a, [u8]>>> {
    let bad = |msg: String| Error::BadInput(format!("{source}: {msg}"));
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let b = buffer.index();
        let data: Cow<[u8]> = match buffer.source() {
            gltf::buffer::Source::Bin => match gltf.blob.as_deref() {
                Some(blob) => Cow::Borrowed(blob),
                None => {
                    return Err(bad(format!(
                        "buffer {b} has no URI and the file has no GLB binary chunk"
                    )))
                }
            },
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                let Some(k) = uri.find(";base64,") else {
                    return Err(bad(format!(
                        "buffer {b}: only base64 data: URIs are supported"
                    )));
                };
                use base64::Engine;
                let payload = &uri[k + ";base64,".len()..];
                Cow::Owned(
                    base64::engine::general_purpose::STANDARD
                        .decode(payload.trim())
                        .map_err(|e| bad(format!("buffer {b}: bad base64 data URI: {e}")))?,
                )
            }
            gltf::buffer::Source::Uri(uri) => {
                if has_scheme(uri) {
                    return Err(bad(format!(
                        "buffer {b}: unsupported URI '{}' (only relative file paths and \
                         data: URIs)",
                        one_line(uri)
                    )));
                }
                let path = base.join(percent_decode(uri));
                Cow::Owned(read_buffer_file(&path, buffer.length()).map_err(|e| {
                    bad(format!("buffer {b}: cannot read '{}': {e}", path.display()))
                })?)
            }
        };
        let declared = buffer.length();
        if data.len() < declared {
            return Err(bad(format!(
                "buffer {b} has {} bytes, but its byteLength is {declared} (truncated)",
                data.len()
            )));
        }
        out.push(match data {
            Cow::Borrowed(d) => Cow::Borrowed(&d[..declared]),
            Cow::Owned(mut d) => {
                d.truncate(declared);
                Cow::Owned(d)
            }
        });
    }
    Ok(out)
}

/// At most `limit` bytes (the buffer's byteLength) of the regular file at `path`. A URI
/// naming a device or a pipe (`/dev/zero`, `/dev/stdin`, a FIFO) is refused before it is
/// opened: reading it would never end (or never start), and reading a whole regular file
/// would take as much memory as the file, not as the buffer declares.
fn read_buffer_file(path: &Path, limit: usize) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file",
        ));
    }
    let file = std::fs::File::open(path)?;
    let expected = usize::try_from(meta.len()).unwrap_or(usize::MAX).min(limit);
    let mut data = Vec::with_capacity(expected);
    file.take(limit as u64).read_to_end(&mut data)?;
    Ok(data)
}

/// True for URIs like `http://…` (a scheme of two or more letters; `C:` is a drive).
fn has_scheme(uri: &str) -> bool {
    match uri.find(':') {
        Some(k) if k >= 2 => uri[..k]
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c)),
        _ => false,
    }
}

/// Decode `%XX` escapes of a relative URI.
pub(super) fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' && k + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[k + 1..k + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                k += 3;
                continue;
            }
        }
        out.push(bytes[k]);
        k += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// The local transform of a node as an f64 matrix.
pub(super) fn local_matrix(node: &gltf::Node) -> Matrix4<f64> {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Matrix4::from_fn(|r, c| matrix[c][r] as f64),
        gltf::scene::Transform::Decomposed {
            translation: t,
            rotation: q,
            scale: s,
        } => {
            let q = Quaternion::new(q[3] as f64, q[0] as f64, q[1] as f64, q[2] as f64);
            let r = if q.norm() > 0.0 {
                UnitQuaternion::from_quaternion(q).to_homogeneous()
            } else {
                Matrix4::identity()
            };
            let t = Translation3::new(t[0] as f64, t[1] as f64, t[2] as f64).to_homogeneous();
            let s = Matrix4::new_nonuniform_scaling(&nalgebra::Vector3::new(
                s[0] as f64,
                s[1] as f64,
                s[2] as f64,
            ));
            t * r * s
        }
    }
}

/// Every mesh instance to read with its world transform: the default scene, else all
/// scenes, else every mesh with the identity.
///
/// A node is one instance however many scenes list it (a node has at most one parent, so
/// one world transform): a root that an earlier scene already reached is skipped. Reading
/// it again made the work scenes × nodes (minutes for a 700 kB file of 20 000 scenes over
/// one 20 000-node chain) and only duplicated its triangles.
pub(super) fn mesh_instances(
    doc: &gltf::Document,
    source: &str,
) -> Result<Vec<(usize, Matrix4<f64>)>> {
    let scenes: Vec<gltf::Scene> = match doc.default_scene() {
        Some(scene) => vec![scene],
        None => doc.scenes().collect(),
    };
    if scenes.is_empty() {
        return Ok(doc
            .meshes()
            .map(|m| (m.index(), Matrix4::identity()))
            .collect());
    }
    let mut instances = Vec::new();
    // The 1-based ordinal of the scene that reached each node (0: not reached yet).
    let mut reached_in = vec![0usize; doc.nodes().len()];
    for (ordinal, scene) in scenes.into_iter().enumerate() {
        let ordinal = ordinal + 1;
        // Depth first, in document order (the stack pops the last pushed first).
        let mut stack: Vec<(gltf::Node, Matrix4<f64>)> = scene
            .nodes()
            .filter(|n| reached_in.get(n.index()).is_none_or(|&s| s == 0))
            .map(|n| (n, Matrix4::identity()))
            .collect();
        stack.reverse();
        while let Some((node, parent)) = stack.pop() {
            let seen = reached_in.get_mut(node.index());
            match seen {
                Some(seen) if *seen == 0 => *seen = ordinal,
                _ => {
                    return Err(Error::BadInput(format!(
                        "{source}: scene {}: node {} is reached twice (the node graph has a \
                         cycle, a node with two parents or a scene root with a parent)",
                        scene.index(),
                        node.index()
                    )))
                }
            }
            let world = parent * local_matrix(&node);
            if let Some(mesh) = node.mesh() {
                instances.push((mesh.index(), world));
            }
            let first_child = stack.len();
            stack.extend(node.children().map(|child| (child, world)));
            stack[first_child..].reverse();
        }
    }
    Ok(instances)
}

/// Size in bytes of one component.
fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

/// One component at the start of `b` (long enough), normalised if asked.
#[inline]
fn component(b: &[u8], t: DataType, normalized: bool) -> f64 {
    match t {
        DataType::I8 => {
            let v = b[0] as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = b[0] as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

/// The bytes of a buffer view.
fn view_bytes<'b>(
    view: &gltf::buffer::View,
    buffers: &'b [Cow<[u8]>],
    source: &str,
) -> Result<&'b [u8]> {
    let buffer = view.buffer().index();
    let data = buffers.get(buffer).map(|d| d.as_ref()).unwrap_or(&[]);
    view.offset()
        .checked_add(view.length())
        .and_then(|end| data.get(view.offset()..end))
        .ok_or_else(|| {
            Error::BadInput(format!(
                "{source}: buffer view {} (offset {}, length {}) exceeds buffer {buffer} ({} bytes)",
                view.index(),
                view.offset(),
                view.length(),
                data.len()
            ))
        })
}

/// `count` elements of `size` bytes, `stride` apart, from `offset` in `data`: checks that
/// they fit.
fn fits(data: &[u8], offset: usize, stride: usize, size: usize, count: usize) -> bool {
    if count == 0 {
        return offset <= data.len();
    }
    (count - 1)
        .checked_mul(stride)
        .and_then(|s| s.checked_add(offset))
        .and_then(|s| s.checked_add(size))
        .is_some_and(|end| end <= data.len())
}

/// Read an accessor of `dims` components per element as f64 values (flattened),
/// sparse substitution included; every access is bounds-checked first.
pub(super) fn read_accessor(
    accessor: &gltf::Accessor,
    buffers: &[Cow<[u8]>],
    source: &str,
    dims: usize,
) -> Result<Vec<f64>> {
    check_dimensions(accessor, source, dims)?;
    let mut values: Vec<f64> = match accessor.view() {
        Some(view) => dense_values(accessor, &view, buffers, source, dims)?,
        None => {
            // No data: all zeros plus sparse values. Bound the count by the input size.
            let count = accessor.count();
            let total_bytes: usize = buffers.iter().map(|b| b.len()).sum();
            if count > total_bytes {
                return Err(accessor_error(
                    accessor,
                    source,
                    format!(
                        "claims {count} elements without a buffer view, more than the \
                         {total_bytes} bytes of buffer data (absurd count)"
                    ),
                ));
            }
            vec![0.0; count * dims]
        }
    };
    if let Some(sparse) = accessor.sparse() {
        apply_sparse(accessor, &sparse, buffers, source, dims, &mut values)?;
    }
    Ok(values)
}

/// The error `msg` about `accessor` of `source`.
fn accessor_error(accessor: &gltf::Accessor, source: &str, msg: String) -> Error {
    Error::BadInput(format!("{source}: accessor {}: {msg}", accessor.index()))
}

/// An error unless the accessor's elements have `dims` components.
fn check_dimensions(accessor: &gltf::Accessor, source: &str, dims: usize) -> Result<()> {
    let found: usize = match accessor.dimensions() {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        _ => 0,
    };
    if found != dims {
        return Err(accessor_error(
            accessor,
            source,
            format!(
                "has type {:?}, expected {}",
                accessor.dimensions(),
                ["SCALAR", "VEC2", "VEC3", "VEC4"][dims.clamp(1, 4) - 1]
            ),
        ));
    }
    Ok(())
}

/// The values an accessor stores in its buffer view (stride and bounds checked).
fn dense_values(
    accessor: &gltf::Accessor,
    view: &gltf::buffer::View,
    buffers: &[Cow<[u8]>],
    source: &str,
    dims: usize,
) -> Result<Vec<f64>> {
    let t: DataType = accessor.data_type();
    let normalized: bool = accessor.normalized();
    let c: usize = component_size(t);
    let size: usize = c * dims;
    let count: usize = accessor.count();
    let data = view_bytes(view, buffers, source)?;
    let stride: usize = view.stride().unwrap_or(size);
    if stride < size {
        return Err(accessor_error(
            accessor,
            source,
            format!("byte stride {stride} is smaller than an element ({size} bytes)"),
        ));
    }
    if !fits(data, accessor.offset(), stride, size, count) {
        return Err(accessor_error(
            accessor,
            source,
            format!(
                "claims {count} elements from offset {} (stride {stride}), but buffer view \
                 {} has only {} bytes (truncated file or absurd count)",
                accessor.offset(),
                view.index(),
                data.len()
            ),
        ));
    }
    let mut values: Vec<f64> = Vec::with_capacity(count * dims);
    for e in 0..count {
        let start = accessor.offset() + e * stride;
        let element = &data[start..start + size];
        for k in 0..dims {
            values.push(component(&element[k * c..], t, normalized));
        }
    }
    Ok(values)
}

/// Substitute an accessor's sparse values into `values` (indices and values bounds
/// checked).
fn apply_sparse(
    accessor: &gltf::Accessor,
    sparse: &gltf::accessor::sparse::Sparse,
    buffers: &[Cow<[u8]>],
    source: &str,
    dims: usize,
    values: &mut [f64],
) -> Result<()> {
    let bad = |msg: String| accessor_error(accessor, source, msg);
    let t: DataType = accessor.data_type();
    let normalized: bool = accessor.normalized();
    let c: usize = component_size(t);
    let size: usize = c * dims;
    let count: usize = accessor.count();
    let n: usize = sparse.count();
    if n > count {
        return Err(bad(format!(
            "sparse count {n} exceeds the accessor's count {count}"
        )));
    }
    let indices = sparse.indices();
    let index_size: usize = match indices.index_type() {
        gltf::accessor::sparse::IndexType::U8 => 1,
        gltf::accessor::sparse::IndexType::U16 => 2,
        gltf::accessor::sparse::IndexType::U32 => 4,
    };
    let index_data = view_bytes(&indices.view(), buffers, source)?;
    let value_view = sparse.values().view();
    let value_data = view_bytes(&value_view, buffers, source)?;
    if !fits(index_data, indices.offset(), index_size, index_size, n)
        || !fits(value_data, sparse.values().offset(), size, size, n)
    {
        return Err(bad(format!(
            "sparse data for {n} elements exceeds its buffer views"
        )));
    }
    for k in 0..n {
        let o = indices.offset() + k * index_size;
        let e: usize = little_endian_index(&index_data[o..o + index_size]);
        if e >= count {
            return Err(bad(format!(
                "sparse index {e} out of range ({count} elements)"
            )));
        }
        let start = sparse.values().offset() + k * size;
        let element = &value_data[start..start + size];
        for j in 0..dims {
            values[e * dims + j] = component(&element[j * c..], t, normalized);
        }
    }
    Ok(())
}

/// An unsigned little-endian index of 1, 2 or 4 bytes (`b.len()`).
fn little_endian_index(b: &[u8]) -> usize {
    match b.len() {
        1 => b[0] as usize,
        2 => u16::from_le_bytes([b[0], b[1]]) as usize,
        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize,
    }
}

/// sRGB byte to linear float (glTF vertex colours are linear).
fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f64 / 255.0;
    let l = if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    };
    l as f32
}

fn invalid(msg: String) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, msg)
}

/// The JSON document and binary chunk of a GLB being written.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    /// Append `data` to the binary chunk (padded to 4 bytes) as a buffer view of buffer 0,
    /// and describe it by an accessor.
    fn add(
        &mut self,
        data: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        target: json::buffer::Target,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> json::Index<json::Accessor> {
        use json::validation::Checked::Valid;
        use json::validation::USize64;
        let offset = self.bin.len();
        self.bin.extend_from_slice(data);
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let view = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(data.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: Default::default(),
            extras: Default::default(),
            target: Some(Valid(target)),
        });
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: Some(USize64(0)),
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: Default::default(),
            extras: Default::default(),
            type_: Valid(type_),
            min: bounds.map(|(lo, _)| json::Value::from(lo.to_vec())),
            max: bounds.map(|(_, hi)| json::Value::from(hi.to_vec())),
            normalized: false,
            sparse: None,
        })
    }
}

/// Write a GLB with one mesh, one node and one scene: f32 positions (accessor min/max),
/// u32 triangle indices, and optionally `NORMAL` and `COLOR_0` (linear RGB floats).
pub fn write_glb(
    w: &mut dyn Write,
    mesh: &TriMesh,
    attributes: &VertexAttributes,
) -> std::io::Result<()> {
    let n = mesh.num_vertices();
    if u32::try_from(n).is_err() {
        return Err(invalid(format!("{n} vertices do not fit glTF u32 indices")));
    }
    let mut builder = Builder::new();
    // One scratch buffer for every array's bytes.
    let mut data: Vec<u8> = Vec::with_capacity(12 * n);
    let semantics = builder.add_vertex_arrays(mesh, attributes, &mut data)?;
    let indices = builder.add_indices(mesh, &mut data);
    drop(data);
    let Builder { mut root, bin } = builder;
    push_scene(&mut root, semantics, indices, bin.len());
    write_container(w, &root, bin)
}

/// The `POSITION` etc. accessors of the one primitive written.
type Semantics = std::collections::BTreeMap<
    json::validation::Checked<json::mesh::Semantic>,
    json::Index<json::Accessor>,
>;

impl Builder {
    /// An empty document naming this program as its generator.
    fn new() -> Builder {
        Builder {
            root: json::Root {
                asset: json::Asset {
                    generator: Some(format!("fair {}", env!("CARGO_PKG_VERSION"))),
                    ..Default::default()
                },
                ..Default::default()
            },
            bin: Vec::new(),
        }
    }

    /// Add the positions and the optional normals and colours, each an f32 `VEC3`
    /// accessor; `data` is scratch space.
    fn add_vertex_arrays(
        &mut self,
        mesh: &TriMesh,
        attributes: &VertexAttributes,
        data: &mut Vec<u8>,
    ) -> std::io::Result<Semantics> {
        use json::accessor::{ComponentType as C, Type as T};
        use json::buffer::Target::ArrayBuffer;
        use json::validation::Checked::Valid;
        let n = mesh.num_vertices();
        let bounds = position_bytes(mesh, data)?;
        let positions = self.add(data, n, C::F32, T::Vec3, ArrayBuffer, Some(bounds));
        let mut semantics = Semantics::new();
        semantics.insert(Valid(json::mesh::Semantic::Positions), positions);
        if let Some(normals) = attributes.normals {
            data.clear();
            for nrm in normals {
                for x in [nrm.x, nrm.y, nrm.z] {
                    data.extend_from_slice(&(x as f32).to_le_bytes());
                }
            }
            let acc = self.add(data, n, C::F32, T::Vec3, ArrayBuffer, None);
            semantics.insert(Valid(json::mesh::Semantic::Normals), acc);
        }
        if let Some(colors) = attributes.colors {
            data.clear();
            for rgb in colors {
                for &c in rgb {
                    data.extend_from_slice(&srgb_to_linear(c).to_le_bytes());
                }
            }
            let acc = self.add(data, n, C::F32, T::Vec3, ArrayBuffer, None);
            semantics.insert(Valid(json::mesh::Semantic::Colors(0)), acc);
        }
        Ok(semantics)
    }

    /// Add the triangle corners as a u32 `SCALAR` index accessor; `data` is scratch space.
    fn add_indices(&mut self, mesh: &TriMesh, data: &mut Vec<u8>) -> json::Index<json::Accessor> {
        use json::accessor::{ComponentType as C, Type as T};
        use json::buffer::Target::ElementArrayBuffer;
        data.clear();
        data.reserve(12 * mesh.num_faces());
        for f in &mesh.faces {
            for &v in f {
                data.extend_from_slice(&(v as u32).to_le_bytes());
            }
        }
        self.add(
            data,
            3 * mesh.num_faces(),
            C::U32,
            T::Scalar,
            ElementArrayBuffer,
            None,
        )
    }
}

/// Fill `data` with the positions as little-endian f32 and return their bounds (zeros
/// for no vertices); an error names a vertex that does not fit f32.
fn position_bytes(mesh: &TriMesh, data: &mut Vec<u8>) -> std::io::Result<([f32; 3], [f32; 3])> {
    data.clear();
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for (v, p) in mesh.positions.iter().enumerate() {
        let q = [p.x as f32, p.y as f32, p.z as f32];
        if !q.iter().all(|x| x.is_finite()) {
            return Err(invalid(format!(
                "vertex {v} ({}, {}, {}) does not fit f32",
                p.x, p.y, p.z
            )));
        }
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
            data.extend_from_slice(&q[k].to_le_bytes());
        }
    }
    if mesh.num_vertices() == 0 {
        return Ok(([0.0; 3], [0.0; 3]));
    }
    Ok((lo, hi))
}

/// Add the mesh (one triangle primitive with these accessors), its node, the default
/// scene and the one buffer of `bin_len` bytes to `root`.
fn push_scene(
    root: &mut json::Root,
    semantics: Semantics,
    indices: json::Index<json::Accessor>,
    bin_len: usize,
) {
    use json::validation::Checked::Valid;
    use json::validation::USize64;
    let primitive = json::mesh::Primitive {
        attributes: semantics,
        extensions: Default::default(),
        extras: Default::default(),
        indices: Some(indices),
        material: None,
        mode: Valid(Mode::Triangles),
        targets: None,
    };
    let mesh_index = root.push(json::Mesh {
        extensions: Default::default(),
        extras: Default::default(),
        primitives: vec![primitive],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(mesh_index),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: Default::default(),
        extras: Default::default(),
        nodes: vec![node],
    });
    root.scene = Some(scene);
    root.buffers.push(json::Buffer {
        byte_length: USize64::from(bin_len),
        extensions: Default::default(),
        extras: Default::default(),
        uri: None,
    });
}

/// Serialise `root` and write it with the binary chunk `bin` as a GLB container.
fn write_container(w: &mut dyn Write, root: &json::Root, bin: Vec<u8>) -> std::io::Result<()> {
    let json_text = json::serialize::to_vec(root)
        .map_err(|e| invalid(format!("cannot serialise the glTF JSON: {e}")))?;
    let total = 12 + 8 + json_text.len().div_ceil(4) * 4 + 8 + bin.len();
    let length = u32::try_from(total)
        .map_err(|_| invalid(format!("{total} bytes exceed the 4 GiB limit of GLB")))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length,
        },
        json: Cow::Owned(json_text),
        bin: Some(Cow::Owned(bin)),
    };
    glb.to_writer(w)
        .map_err(|e| std::io::Error::other(format!("cannot write GLB: {e}")))
}
