//! Stanford PLY.
//!
//! Reads ASCII, `binary_little_endian` and `binary_big_endian` files with any scalar
//! property types (`char uchar short ushort int uint float double` and the `int8 uint8
//! int16 uint16 int32 uint32 float32 float64` aliases). The `vertex` element gives the
//! positions from its `x y z` properties (other vertex properties are skipped); the `face`
//! element gives polygons from its `vertex_indices` (or `vertex_index`) list property, any
//! count and index types, fan-triangulated (around a corner that draws no zero-area
//! triangle where one does: see `src/io/fan.rs`). Every other element is skipped, list
//! properties included.
//!
//! Before anything is allocated, each element's claimed count is checked against the bytes
//! that follow the header, so a header claiming 10¹² vertices in a small file is an error,
//! not an allocation.
//!
//! Writes binary little endian: `double x y z`, optionally `uchar red green blue` and
//! `float nx ny nz`, and faces as `list uchar int vertex_indices`.

use super::fan::{Apices, Runs};
use super::VertexAttributes;
use crate::{Error, Result, TriMesh, Vec3};
use std::collections::HashSet;
use std::io::Write;

/// How the body of the file is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

impl Encoding {
    fn describe(self) -> &'static str {
        match self {
            Encoding::Ascii => "ASCII",
            Encoding::LittleEndian => "binary little-endian",
            Encoding::BigEndian => "binary big-endian",
        }
    }
}

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Size in bytes in a binary file.
    pub(super) fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

/// A property: a scalar or a list (count type, item type).
#[derive(Clone, Copy, Debug)]
pub(super) enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
pub(super) struct Property {
    pub(super) name: String,
    pub(super) kind: Kind,
}

#[derive(Clone, Debug)]
pub(super) struct Element {
    pub(super) name: String,
    pub(super) count: u64,
    pub(super) properties: Vec<Property>,
    /// Header line of the `element` declaration, for messages.
    line: usize,
}

impl Element {
    /// Smallest number of bytes one entry can take in the body: binary sizes (a list at
    /// least its count), or two characters (a digit and a separator) per value in ASCII.
    fn min_entry_bytes(&self, encoding: Encoding) -> usize {
        self.properties
            .iter()
            .map(|p| match (encoding, p.kind) {
                (Encoding::Ascii, _) => 2,
                (_, Kind::Scalar(t)) => t.size(),
                (_, Kind::List { count, .. }) => count.size(),
            })
            .sum()
    }

    /// Size of one entry in a binary file when every property is a scalar.
    fn fixed_size(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(t) => Some(t.size()),
                Kind::List { .. } => None,
            })
            .sum()
    }
}

#[derive(Debug)]
pub(super) struct Header {
    pub(super) encoding: Encoding,
    pub(super) elements: Vec<Element>,
    /// Byte offset of the body.
    pub(super) body_start: usize,
    /// Number of header lines (the body starts on the next line).
    pub(super) lines: usize,
}

pub(super) fn parse_header(bytes: &[u8], source: &str) -> Result<Header> {
    let bad = |line: usize, msg: &str| Error::BadInput(format!("{source}:{line}: {msg}"));
    let magic_ok = bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r\n");
    if !magic_ok {
        return Err(Error::BadInput(format!(
            "{source}: not a PLY file (the first line is not 'ply')"
        )));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut names: HashSet<&str> = HashSet::new();
    let mut pos = 0usize;
    let mut line_no = 0usize;
    loop {
        if pos >= bytes.len() {
            return Err(bad(line_no, "truncated PLY header: no 'end_header' line"));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |k| pos + k);
        let raw = &bytes[pos..end];
        pos = end + 1;
        line_no += 1;
        let text =
            std::str::from_utf8(raw).map_err(|_| bad(line_no, "binary data in the PLY header"))?;
        let mut tokens = text.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let line = match keyword {
            "ply" if line_no == 1 => Ok(()),
            "comment" | "obj_info" => Ok(()),
            "format" if encoding.is_some() => Err("second 'format' line".to_string()),
            "format" => parse_format(tokens).map(|e| encoding = Some(e)),
            "element" => parse_element(tokens, line_no).and_then(|element| {
                // A set, not a scan of the earlier elements: a header of many small
                // elements made the scan quadratic (minutes for a 2 MB file).
                let name = tokens_name(text);
                if !names.insert(name) {
                    return Err(format!("second '{name}' element"));
                }
                elements.push(element);
                Ok(())
            }),
            "property" => match elements.last_mut() {
                None => Err("property before any element".to_string()),
                Some(element) => parse_property(tokens).map(|p| element.properties.push(p)),
            },
            "end_header" => break,
            other => Err(format!("unexpected '{other}' in the PLY header")),
        };
        line.map_err(|msg| bad(line_no, &msg))?;
    }
    let encoding = encoding.ok_or_else(|| bad(line_no, "PLY header has no 'format' line"))?;
    Ok(Header {
        encoding,
        elements,
        body_start: pos.min(bytes.len()),
        lines: line_no,
    })
}

/// The name word of an `element` line (its second word).
fn tokens_name(line: &str) -> &str {
    line.split_ascii_whitespace().nth(1).unwrap_or("")
}

/// The encoding named on a `format` line (the words after `format`).
fn parse_format<'a>(
    mut tokens: impl Iterator<Item = &'a str>,
) -> std::result::Result<Encoding, String> {
    match tokens.next() {
        Some("ascii") => Ok(Encoding::Ascii),
        Some("binary_little_endian") => Ok(Encoding::LittleEndian),
        Some("binary_big_endian") => Ok(Encoding::BigEndian),
        other => Err(format!(
            "unknown PLY format '{}' (expected ascii, binary_little_endian or binary_big_endian)",
            other.unwrap_or("")
        )),
    }
}

/// The element of an `element NAME COUNT` line (words after `element`; header line
/// `line`), without properties yet.
fn parse_element<'a>(
    mut tokens: impl Iterator<Item = &'a str>,
    line: usize,
) -> std::result::Result<Element, String> {
    let name = tokens.next().ok_or("element without a name")?;
    let count_text = tokens
        .next()
        .ok_or_else(|| format!("element '{name}' without a count"))?;
    let count: u64 = count_text
        .parse()
        .map_err(|_| format!("element '{name}' has a bad count '{count_text}'"))?;
    Ok(Element {
        name: name.to_string(),
        count,
        properties: Vec::new(),
        line,
    })
}

/// The property of a `property TYPE NAME` or `property list COUNT ITEM NAME` line (words
/// after `property`).
fn parse_property<'a>(
    mut tokens: impl Iterator<Item = &'a str>,
) -> std::result::Result<Property, String> {
    let type_name = tokens.next().ok_or("property without a type")?;
    let scalar = |name: Option<&str>| -> std::result::Result<Scalar, String> {
        let name = name.unwrap_or("");
        Scalar::from_name(name).ok_or_else(|| format!("unknown property type '{name}'"))
    };
    let kind = if type_name == "list" {
        let count = scalar(tokens.next())?;
        let item = scalar(tokens.next())?;
        if matches!(count, Scalar::F32 | Scalar::F64) {
            return Err("list count type must be an integer type".into());
        }
        Kind::List { count, item }
    } else {
        Kind::Scalar(scalar(Some(type_name))?)
    };
    let name = tokens.next().ok_or("property without a name")?;
    Ok(Property {
        name: name.to_string(),
        kind,
    })
}

/// Why a value could not be read.
pub(super) enum ValueError {
    /// The file ended.
    End,
    /// An ASCII token that is not a number.
    Bad(String),
}

/// A stream of values from the body of the file.
pub(super) trait Values {
    /// The next value, read as type `t`.
    fn value(&mut self, t: Scalar) -> std::result::Result<f64, ValueError>;
    /// Skip `n` values of type `t`.
    fn skip(&mut self, t: Scalar, n: u64) -> std::result::Result<(), ValueError>;
    /// Skip `n` whole entries of `size` bytes each (binary only; ASCII returns false).
    fn skip_fixed(&mut self, size: usize, n: u64) -> bool;
    /// Where the stream is, for messages: a line number or `None` for binary.
    fn line(&self) -> Option<usize>;
}

pub(super) struct Binary<'a> {
    pub(super) data: &'a [u8],
    pub(super) pos: usize,
    pub(super) big_endian: bool,
}

impl Binary<'_> {
    #[inline]
    fn take<const N: usize>(&mut self) -> std::result::Result<[u8; N], ValueError> {
        let end = self.pos.checked_add(N).ok_or(ValueError::End)?;
        let bytes: [u8; N] = self
            .data
            .get(self.pos..end)
            .and_then(|s| s.try_into().ok())
            .ok_or(ValueError::End)?;
        self.pos = end;
        Ok(bytes)
    }
}

macro_rules! endian {
    ($self:ident, $t:ty) => {{
        let b = $self.take::<{ std::mem::size_of::<$t>() }>()?;
        if $self.big_endian {
            <$t>::from_be_bytes(b)
        } else {
            <$t>::from_le_bytes(b)
        }
    }};
}

impl Values for Binary<'_> {
    #[inline]
    fn value(&mut self, t: Scalar) -> std::result::Result<f64, ValueError> {
        Ok(match t {
            Scalar::I8 => endian!(self, i8) as f64,
            Scalar::U8 => endian!(self, u8) as f64,
            Scalar::I16 => endian!(self, i16) as f64,
            Scalar::U16 => endian!(self, u16) as f64,
            Scalar::I32 => endian!(self, i32) as f64,
            Scalar::U32 => endian!(self, u32) as f64,
            Scalar::F32 => endian!(self, f32) as f64,
            Scalar::F64 => endian!(self, f64),
        })
    }

    fn skip(&mut self, t: Scalar, n: u64) -> std::result::Result<(), ValueError> {
        if self.skip_fixed(t.size(), n) {
            Ok(())
        } else {
            Err(ValueError::End)
        }
    }

    fn skip_fixed(&mut self, size: usize, n: u64) -> bool {
        let end = usize::try_from(n)
            .ok()
            .and_then(|n| n.checked_mul(size))
            .and_then(|len| self.pos.checked_add(len));
        match end {
            Some(end) if end <= self.data.len() => {
                self.pos = end;
                true
            }
            _ => {
                self.pos = self.data.len();
                false
            }
        }
    }

    fn line(&self) -> Option<usize> {
        None
    }
}

pub(super) struct Ascii<'a> {
    pub(super) data: &'a [u8],
    pub(super) pos: usize,
    pub(super) line: usize,
}

impl<'a> Ascii<'a> {
    #[inline]
    fn token(&mut self) -> Option<&'a [u8]> {
        let data = self.data;
        while let Some(&b) = data.get(self.pos) {
            if b == b'\n' {
                self.line += 1;
            } else if !b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while let Some(&b) = data.get(self.pos) {
            if b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        (self.pos > start).then(|| &data[start..self.pos])
    }
}

impl Values for Ascii<'_> {
    #[inline]
    fn value(&mut self, _t: Scalar) -> std::result::Result<f64, ValueError> {
        let token = self.token().ok_or(ValueError::End)?;
        std::str::from_utf8(token)
            .ok()
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| ValueError::Bad(String::from_utf8_lossy(token).into_owned()))
    }

    fn skip(&mut self, _t: Scalar, n: u64) -> std::result::Result<(), ValueError> {
        for _ in 0..n {
            self.token().ok_or(ValueError::End)?;
        }
        Ok(())
    }

    fn skip_fixed(&mut self, _size: usize, _n: u64) -> bool {
        false
    }

    fn line(&self) -> Option<usize> {
        Some(self.line)
    }
}

/// A list length read as a number: a non-negative integer.
#[inline]
pub(super) fn list_len(n: f64) -> std::result::Result<u64, ValueError> {
    if n >= 0.0 && n.fract() == 0.0 {
        Ok(n as u64)
    } else {
        Err(ValueError::Bad(format!("{n} (not a list length)")))
    }
}

/// Skip one list property: its length, then that many items.
#[inline]
fn skip_list<V: Values>(
    values: &mut V,
    count: Scalar,
    item: Scalar,
) -> std::result::Result<(), ValueError> {
    let n = list_len(values.value(count)?)?;
    values.skip(item, n)
}

/// Which vertex coordinate (0, 1, 2) a vertex property holds, if any.
fn coordinate_slot(name: &str) -> Option<usize> {
    match name {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

/// Parse a PLY file (ASCII or binary); `source` names the file in messages.
pub fn read(bytes: &[u8], source: &str) -> Result<TriMesh> {
    Ok(read_fans(bytes, source)?.0)
}

/// [`read`], with the polygons fanned around another corner than their first.
pub(super) fn read_fans(bytes: &[u8], source: &str) -> Result<(TriMesh, Apices)> {
    let header = parse_header(bytes, source)?;
    let encoding = header.encoding;
    let body = &bytes[header.body_start..];
    let vertex = vertex_element(&header, source)?;
    let face = face_element(&header, source)?;
    check_counts(&header, body.len(), source)?;
    let num_vertices = vertex.count as usize; // fits: bounded by the file size
    let num_faces = face.map_or(0, |f| f.count as usize);
    let mut reader = Reader {
        source,
        encoding,
        num_vertices,
        positions: Vec::with_capacity(num_vertices),
        faces: Vec::with_capacity(num_faces),
        polygon: Vec::with_capacity(16),
        runs: Runs::default(),
        strips: face.is_some_and(|f| f.name == "tristrips"),
    };
    match encoding {
        Encoding::Ascii => reader.read_body(
            &header.elements,
            &mut Ascii {
                data: body,
                pos: 0,
                line: header.lines + 1,
            },
        )?,
        Encoding::LittleEndian | Encoding::BigEndian => reader.read_body(
            &header.elements,
            &mut Binary {
                data: body,
                pos: 0,
                big_endian: encoding == Encoding::BigEndian,
            },
        )?,
    }
    // The faces may come before the vertices: the apices are chosen once all are read.
    let mut apices = Apices::default();
    for (first, apex, n) in reader.runs.refan(&reader.positions, &mut reader.faces) {
        apices.insert(first, apex, n);
    }
    Ok((TriMesh::new(reader.positions, reader.faces), apices))
}

/// The `vertex` element; an error when there is none or it lacks a scalar x, y or z.
fn vertex_element<'h>(header: &'h Header, source: &str) -> Result<&'h Element> {
    let vertex = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .ok_or_else(|| Error::BadInput(format!("{source}: PLY header has no 'vertex' element")))?;
    let mut slots = [false; 3];
    for p in &vertex.properties {
        if let Some(k) = coordinate_slot(&p.name) {
            if let Kind::List { .. } = p.kind {
                return Err(Error::BadInput(format!(
                    "{source}:{}: vertex property '{}' is a list, expected a scalar",
                    vertex.line, p.name
                )));
            }
            slots[k] = true;
        }
    }
    if let Some(k) = slots.iter().position(|&s| !s) {
        return Err(Error::BadInput(format!(
            "{source}:{}: the vertex element has no '{}' property",
            vertex.line,
            ["x", "y", "z"][k]
        )));
    }
    Ok(vertex)
}

/// The `face` element (or else `tristrips`), if any; an error when it has no
/// `vertex_indices` (or `vertex_index`) list.
fn face_element<'h>(header: &'h Header, source: &str) -> Result<Option<&'h Element>> {
    let face = header
        .elements
        .iter()
        .find(|e| e.name == "face")
        .or_else(|| header.elements.iter().find(|e| e.name == "tristrips"));
    let Some(face) = face else {
        return Ok(None);
    };
    match face
        .properties
        .iter()
        .find(|p| p.name == "vertex_indices" || p.name == "vertex_index")
    {
        None => Err(Error::BadInput(format!(
            "{source}:{}: the face element has no 'vertex_indices' list property",
            face.line
        ))),
        Some(Property {
            kind: Kind::Scalar(_),
            name,
        }) => Err(Error::BadInput(format!(
            "{source}:{}: face property '{name}' is a scalar, expected a list",
            face.line
        ))),
        Some(_) => Ok(Some(face)),
    }
}

/// Check every claimed count against the `body_len` bytes present, before anything is
/// reserved.
fn check_counts(header: &Header, body_len: usize, source: &str) -> Result<()> {
    let ascii = header.encoding == Encoding::Ascii;
    let available = body_len as u64 + if ascii { 1 } else { 0 };
    let mut needed: u64 = 0;
    for e in &header.elements {
        let per_entry = e.min_entry_bytes(header.encoding) as u64;
        let total = e
            .count
            .checked_mul(per_entry)
            .and_then(|t| t.checked_add(needed));
        match total {
            Some(t) if t <= available => needed = t,
            _ => {
                return Err(Error::BadInput(format!(
                    "{source}:{}: the header claims {} '{}' entries (at least {} bytes each), \
                     but only {} bytes follow the header: truncated file or absurd count",
                    e.line, e.count, e.name, per_entry, body_len
                )))
            }
        }
    }
    Ok(())
}

struct Reader<'s> {
    source: &'s str,
    encoding: Encoding,
    num_vertices: usize,
    positions: Vec<Vec3>,
    faces: Vec<[usize; 3]>,
    polygon: Vec<usize>,
    /// The polygons of more than three corners, fanned from corner 0 until all are read.
    runs: Runs,
    /// The faces are a `tristrips` element (there is no `face` element).
    strips: bool,
}

impl Reader<'_> {
    /// An error at entry `index` of `element`, with the line for ASCII files.
    fn error(&self, values: &dyn Values, element: &Element, index: u64, msg: &str) -> Error {
        let at = match values.line() {
            Some(line) => format!("{}:{line}", self.source),
            None => self.source.to_string(),
        };
        Error::BadInput(format!(
            "{at}: {} {index} of {}: {msg}",
            element.name, element.count
        ))
    }

    fn value_error(
        &self,
        values: &dyn Values,
        element: &Element,
        index: u64,
        property: &Property,
        e: ValueError,
    ) -> Error {
        match e {
            ValueError::End => self.error(
                values,
                element,
                index,
                &format!(
                    "truncated {} PLY: the file ends inside property '{}'",
                    self.encoding.describe(),
                    property.name
                ),
            ),
            ValueError::Bad(token) => self.error(
                values,
                element,
                index,
                &format!("bad value '{token}' for property '{}'", property.name),
            ),
        }
    }

    fn read_body<V: Values>(&mut self, elements: &[Element], values: &mut V) -> Result<()> {
        for element in elements {
            match element.name.as_str() {
                "vertex" => self.read_vertices(element, values)?,
                "face" => self.read_faces(element, values)?,
                "tristrips" if self.strips => self.read_faces(element, values)?,
                _ => self.skip_element(element, values)?,
            }
        }
        Ok(())
    }

    fn skip_element<V: Values>(&mut self, element: &Element, values: &mut V) -> Result<()> {
        if element.properties.is_empty() || element.count == 0 {
            return Ok(());
        }
        if let Some(size) = element.fixed_size() {
            if values.skip_fixed(size, element.count) {
                return Ok(());
            }
            if values.line().is_none() {
                // Binary and too short: report it like a read would.
                return Err(self.error(
                    values,
                    element,
                    0,
                    &format!(
                        "truncated {} PLY: the file ends inside the {} '{}' entries",
                        self.encoding.describe(),
                        element.count,
                        element.name
                    ),
                ));
            }
        }
        for i in 0..element.count {
            for p in &element.properties {
                let r = match p.kind {
                    Kind::Scalar(t) => values.skip(t, 1),
                    Kind::List { count, item } => skip_list(values, count, item),
                };
                r.map_err(|e| self.value_error(values, element, i, p, e))?;
            }
        }
        Ok(())
    }

    fn read_vertices<V: Values>(&mut self, element: &Element, values: &mut V) -> Result<()> {
        let slots: Vec<Option<usize>> = element
            .properties
            .iter()
            .map(|p| coordinate_slot(&p.name))
            .collect();
        for i in 0..element.count {
            let mut c = [0.0f64; 3];
            for (p, slot) in element.properties.iter().zip(&slots) {
                let r = match (p.kind, slot) {
                    (Kind::Scalar(t), Some(k)) => values.value(t).map(|v| c[*k] = v),
                    (Kind::Scalar(t), None) => values.skip(t, 1),
                    (Kind::List { count, item }, _) => skip_list(values, count, item),
                };
                r.map_err(|e| self.value_error(values, element, i, p, e))?;
            }
            if !c.iter().all(|x| x.is_finite()) {
                return Err(self.error(
                    values,
                    element,
                    i,
                    &format!("non-finite coordinate ({}, {}, {})", c[0], c[1], c[2]),
                ));
            }
            self.positions.push(Vec3::new(c[0], c[1], c[2]));
        }
        Ok(())
    }

    fn read_faces<V: Values>(&mut self, element: &Element, values: &mut V) -> Result<()> {
        let is_indices = |p: &Property| p.name == "vertex_indices" || p.name == "vertex_index";
        let target = element.properties.iter().position(is_indices);
        let n = self.num_vertices;
        for i in 0..element.count {
            for (k, p) in element.properties.iter().enumerate() {
                match p.kind {
                    Kind::List { count, item } if Some(k) == target => {
                        let len = values
                            .value(count)
                            .map_err(|e| self.value_error(values, element, i, p, e))?;
                        if self.strips {
                            self.read_strip(values, element, i, p, len, item)?;
                            continue;
                        }
                        if !(len >= 3.0 && len.fract() == 0.0) {
                            return Err(self.error(
                                values,
                                element,
                                i,
                                &format!("face has {len} vertices, needs at least 3"),
                            ));
                        }
                        self.polygon.clear();
                        for _ in 0..len as u64 {
                            let v = values
                                .value(item)
                                .map_err(|e| self.value_error(values, element, i, p, e))?;
                            if !(v >= 0.0 && v.fract() == 0.0 && v < n as f64) {
                                return Err(self.error(
                                    values,
                                    element,
                                    i,
                                    &format!(
                                        "vertex index {v} out of range (the file has {n} vertices)"
                                    ),
                                ));
                            }
                            self.polygon.push(v as usize);
                        }
                        if let Some(v) = repeated(&self.polygon) {
                            return Err(self.error(
                                values,
                                element,
                                i,
                                &format!("repeats vertex {v}"),
                            ));
                        }
                        let poly = &self.polygon;
                        self.runs.polygon(self.faces.len(), poly.len());
                        for j in 1..poly.len() - 1 {
                            self.faces.push([poly[0], poly[j], poly[j + 1]]);
                        }
                    }
                    Kind::Scalar(t) => values
                        .skip(t, 1)
                        .map_err(|e| self.value_error(values, element, i, p, e))?,
                    Kind::List { count, item } => skip_list(values, count, item)
                        .map_err(|e| self.value_error(values, element, i, p, e))?,
                }
            }
        }
        Ok(())
    }
}

impl Reader<'_> {
    /// One `tristrips` list of `len` indices: strips separated by -1, triangle k of a strip
    /// (a, b, c) for even k and (b, a, c) for odd k, so all keep the first one's
    /// orientation; triangles repeating a vertex (the stitches between strips) are skipped.
    fn read_strip<V: Values>(
        &mut self,
        values: &mut V,
        element: &Element,
        i: u64,
        p: &Property,
        len: f64,
        item: Scalar,
    ) -> Result<()> {
        let n = self.num_vertices;
        let len = list_len(len).map_err(|e| self.value_error(values, element, i, p, e))?;
        let mut strip: Vec<usize> = Vec::new();
        for k in 0..=len {
            let v = if k == len {
                -1.0
            } else {
                values
                    .value(item)
                    .map_err(|e| self.value_error(values, element, i, p, e))?
            };
            if v == -1.0 || (item == Scalar::U32 && v == u32::MAX as f64) {
                for t in 0..strip.len().saturating_sub(2) {
                    let (a, b, c) = (strip[t], strip[t + 1], strip[t + 2]);
                    if a != b && b != c && a != c {
                        self.faces
                            .push(if t % 2 == 0 { [a, b, c] } else { [b, a, c] });
                    }
                }
                strip.clear();
            } else if v >= 0.0 && v.fract() == 0.0 && v < n as f64 {
                strip.push(v as usize);
            } else {
                return Err(self.error(
                    values,
                    element,
                    i,
                    &format!("strip index {v} out of range (the file has {n} vertices)"),
                ));
            }
        }
        Ok(())
    }
}

/// A vertex that occurs twice in `polygon`, if any (also used by the OFF reader).
pub(super) fn repeated(polygon: &[usize]) -> Option<usize> {
    if polygon.len() <= 16 {
        for (k, &v) in polygon.iter().enumerate() {
            if polygon[k + 1..].contains(&v) {
                return Some(v);
            }
        }
        None
    } else {
        let mut sorted = polygon.to_vec();
        sorted.sort_unstable();
        sorted.windows(2).find(|w| w[0] == w[1]).map(|w| w[0])
    }
}

/// Write binary little-endian PLY: `double x y z`, then `uchar red green blue` and
/// `float nx ny nz` when given, and faces as `list uchar int vertex_indices`.
pub fn write(
    w: &mut dyn Write,
    mesh: &TriMesh,
    attributes: &VertexAttributes,
) -> std::io::Result<()> {
    if mesh.num_vertices() > i32::MAX as usize {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!(
                "{} vertices do not fit PLY 'int' vertex indices",
                mesh.num_vertices()
            ),
        ));
    }
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by fair {}\n\
         element vertex {}\nproperty double x\nproperty double y\nproperty double z\n",
        env!("CARGO_PKG_VERSION"),
        mesh.num_vertices()
    );
    if attributes.colors.is_some() {
        header.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    if attributes.normals.is_some() {
        header.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.num_faces()
    ));
    w.write_all(header.as_bytes())?;

    const CHUNK: usize = 1 << 16;
    let mut buf: Vec<u8> = Vec::with_capacity(CHUNK + 64);
    for (v, p) in mesh.positions.iter().enumerate() {
        for c in [p.x, p.y, p.z] {
            buf.extend_from_slice(&c.to_le_bytes());
        }
        if let Some(colors) = attributes.colors {
            buf.extend_from_slice(&colors[v]);
        }
        if let Some(normals) = attributes.normals {
            let n = normals[v];
            for c in [n.x, n.y, n.z] {
                buf.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        if buf.len() >= CHUNK {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    for f in &mesh.faces {
        buf.push(3);
        for &v in f {
            buf.extend_from_slice(&(v as i32).to_le_bytes());
        }
        if buf.len() >= CHUNK {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    w.write_all(&buf)
}
