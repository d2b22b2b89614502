//! The PLY document: the header as read (comments, `obj_info`, every element and property
//! with its type, in order) and every value of every element, written back in the input's
//! encoding (ASCII, binary little or big endian). Only `x y z` of the vertices change, and
//! `nx ny nz` around moved vertices (recomputed); vertices and faces added by hole filling
//! are appended: a new vertex's float and colour properties are extended harmonically from
//! its hole's loop (copied from the loop vertex it is reached from, with a warning, across
//! a seam), its other properties copied from a loop vertex; a new face takes the other
//! properties of the loop's majority face; a `tristrips` element gets one more strip,
//! `-1`-separated triangles.

use super::document::{hash_bits, polygon_corner, recompute_normals, Update};
use super::fan::Apices;
use super::fill_attributes::{fill_patches, loop_rows, majority};
use super::ply::{
    parse_header, Ascii, Binary, Element, Encoding, Kind, Scalar, ValueError, Values,
};
use crate::{Error, Result, Vec3};
use std::io::Write;

/// The values of one property of an element.
#[derive(Clone, Debug)]
enum Column {
    Scalar(Vec<f64>),
    /// Lists: `offsets[i]..offsets[i + 1]` are entry i's items.
    List {
        offsets: Vec<usize>,
        items: Vec<f64>,
    },
}

impl Column {
    fn new(kind: Kind) -> Column {
        match kind {
            Kind::Scalar(_) => Column::Scalar(Vec::new()),
            Kind::List { .. } => Column::List {
                offsets: vec![0],
                items: Vec::new(),
            },
        }
    }

    /// Entry `i`'s values (one for a scalar).
    fn values(&self, i: usize) -> &[f64] {
        match self {
            Column::Scalar(v) => std::slice::from_ref(&v[i]),
            Column::List { offsets, items } => &items[offsets[i]..offsets[i + 1]],
        }
    }
}

/// Every element and value of a PLY file.
#[derive(Clone, Debug)]
pub struct PlyDocument {
    encoding: Encoding,
    header: String,
    elements: Vec<Element>,
    columns: Vec<Vec<Column>>,
    /// The polygons fanned around another corner than their first.
    apices: Apices,
}

fn read_columns<V: Values>(
    elements: &[Element],
    values: &mut V,
) -> std::result::Result<Vec<Vec<Column>>, ValueError> {
    let mut out = Vec::with_capacity(elements.len());
    for e in elements {
        let mut columns: Vec<Column> = e.properties.iter().map(|p| Column::new(p.kind)).collect();
        for _ in 0..e.count {
            for (p, column) in e.properties.iter().zip(&mut columns) {
                match (p.kind, column) {
                    (Kind::Scalar(t), Column::Scalar(v)) => v.push(values.value(t)?),
                    (Kind::List { count, item }, Column::List { offsets, items }) => {
                        let n = super::ply::list_len(values.value(count)?)?;
                        for _ in 0..n {
                            items.push(values.value(item)?);
                        }
                        offsets.push(items.len());
                    }
                    _ => unreachable!("columns are made from their properties"),
                }
            }
        }
        out.push(columns);
    }
    Ok(out)
}

/// Parse a PLY file into its mesh ([`super::ply::read`]) and its document.
pub fn read_document(bytes: &[u8], source: &str) -> Result<(crate::TriMesh, PlyDocument)> {
    let (mesh, apices) = super::ply::read_fans(bytes, source)?;
    let header = parse_header(bytes, source)?;
    let body = &bytes[header.body_start..];
    let columns = match header.encoding {
        Encoding::Ascii => read_columns(
            &header.elements,
            &mut Ascii {
                data: body,
                pos: 0,
                line: header.lines + 1,
            },
        ),
        e => read_columns(
            &header.elements,
            &mut Binary {
                data: body,
                pos: 0,
                big_endian: e == Encoding::BigEndian,
            },
        ),
    }
    .map_err(|_| Error::BadInput(format!("{source}: the PLY body could not be read again")))?;
    let text = String::from_utf8_lossy(&bytes[..header.body_start]).into_owned();
    Ok((
        mesh,
        PlyDocument {
            encoding: header.encoding,
            header: text,
            elements: header.elements,
            columns,
            apices,
        },
    ))
}

/// One value of type `t` in the file's encoding (integers wrap like C casts, so -1 is the
/// all-ones `uint`).
fn put(out: &mut Vec<u8>, encoding: Encoding, t: Scalar, v: f64) {
    macro_rules! bytes {
        ($x:expr) => {
            if encoding == Encoding::BigEndian {
                out.extend_from_slice(&$x.to_be_bytes())
            } else {
                out.extend_from_slice(&$x.to_le_bytes())
            }
        };
    }
    if encoding == Encoding::Ascii {
        let text = match t {
            Scalar::F32 => format!("{:?}", v as f32),
            Scalar::F64 => format!("{v:?}"),
            _ => format!("{}", v as i64),
        };
        out.extend_from_slice(text.as_bytes());
        out.push(b' ');
        return;
    }
    match t {
        Scalar::I8 => bytes!(v as i64 as i8),
        Scalar::U8 => bytes!(v as i64 as u8),
        Scalar::I16 => bytes!(v as i64 as i16),
        Scalar::U16 => bytes!(v as i64 as u16),
        Scalar::I32 => bytes!(v as i64 as i32),
        Scalar::U32 => bytes!(v as i64 as u32),
        Scalar::F32 => bytes!(v as f32),
        Scalar::F64 => bytes!(v),
    }
}

impl PlyDocument {
    fn element(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }

    fn property(&self, e: usize, name: &str) -> Option<usize> {
        self.elements[e]
            .properties
            .iter()
            .position(|p| p.name == name)
    }

    /// One key per file vertex: the values of its properties other than `x y z`.
    pub(crate) fn vertex_keys(&self) -> Vec<u64> {
        let Some(e) = self.element("vertex") else {
            return Vec::new();
        };
        let others: Vec<&Column> = self.elements[e]
            .properties
            .iter()
            .zip(&self.columns[e])
            .filter(|(p, _)| !matches!(p.name.as_str(), "x" | "y" | "z"))
            .map(|(_, c)| c)
            .collect();
        (0..self.elements[e].count as usize)
            .map(|i| {
                hash_bits(
                    others
                        .iter()
                        .flat_map(|c| c.values(i).iter().map(|v| v.to_bits())),
                )
            })
            .collect()
    }

    /// What the file holds besides vertex positions and face indices, one phrase per kind.
    pub(crate) fn contents(&self) -> Vec<String> {
        let mut out = Vec::new();
        for e in &self.elements {
            let extra: Vec<&str> = e
                .properties
                .iter()
                .map(|p| p.name.as_str())
                .filter(|n| !matches!(*n, "x" | "y" | "z" | "vertex_indices" | "vertex_index"))
                .collect();
            match e.name.as_str() {
                "vertex" | "face" | "tristrips" => {
                    if !extra.is_empty() {
                        out.push(format!("{} properties {}", e.name, extra.join(", ")));
                    }
                }
                _ => out.push(format!("element '{}' ({} entries)", e.name, e.count)),
            }
        }
        let notes = self
            .header
            .lines()
            .filter(|l| l.starts_with("comment") || l.starts_with("obj_info"))
            .count();
        if notes > 0 {
            out.push(format!("{notes} header comment/obj_info line(s)"));
        }
        out
    }

    /// Write the document in its encoding with `update` applied.
    pub(crate) fn write(
        &self,
        w: &mut dyn Write,
        update: &Update,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        let vertex = self.element("vertex");
        let faces = self.element("face").or_else(|| self.element("tristrips"));
        let strips = faces.is_some_and(|f| self.elements[f].name == "tristrips");
        if strips && !update.corner_changes.is_empty() {
            warnings.push(format!(
                "{}: {} triangle corners moved to split pinched vertices cannot be rewritten \
                 in a tristrips element; the strips keep the pinched vertices (the added \
                 copies sit at the same positions)",
                update.output.display(),
                update.corner_changes.len()
            ));
        }
        let added = |e: usize| -> usize {
            if Some(e) == vertex {
                update.new_positions.len()
            } else if Some(e) == faces {
                match (strips, update.new_faces.is_empty()) {
                    (_, true) => 0,
                    (true, false) => 1,
                    (false, false) => update.new_faces.len(),
                }
            } else {
                0
            }
        };
        let mut out = Vec::with_capacity(1 << 16);
        let mut k = 0;
        for line in self.header.lines() {
            if line.split_ascii_whitespace().next() == Some("element") {
                let e = &self.elements[k];
                writeln!(out, "element {} {}", e.name, e.count as usize + added(k))?;
                k += 1;
            } else {
                writeln!(out, "{line}")?;
            }
        }
        let rows = Rows::new(self, update, vertex, faces, strips, warnings);
        for e in 0..self.elements.len() {
            for i in 0..self.elements[e].count as usize + added(e) {
                for (j, p) in self.elements[e].properties.iter().enumerate() {
                    let values = rows.values(e, j, i);
                    match p.kind {
                        Kind::Scalar(t) => put(&mut out, self.encoding, t, values[0]),
                        Kind::List { count, item } => {
                            put(&mut out, self.encoding, count, values.len() as f64);
                            for &v in values.iter() {
                                put(&mut out, self.encoding, item, v);
                            }
                        }
                    }
                }
                if self.encoding == Encoding::Ascii {
                    out.pop();
                    out.push(b'\n');
                }
                if out.len() >= 1 << 16 {
                    w.write_all(&out)?;
                    out.clear();
                }
            }
        }
        w.write_all(&out)
    }
}

impl PlyDocument {
    /// The vertex properties new vertices take from their loop (scalars besides `x y z`
    /// and `nx ny nz`: floats, and colours stored as integers) and, per added vertex, their
    /// values: harmonic inside one chart, copied across a seam (with a warning), rounded for
    /// integer types.
    fn loop_rows(
        &self,
        update: &Update,
        vertex: Option<usize>,
        warnings: &mut Vec<String>,
    ) -> (Vec<usize>, Vec<Option<Vec<f64>>>) {
        let added = update.new_positions.len();
        let Some(e) = vertex.filter(|_| added > 0) else {
            return (Vec::new(), Vec::new());
        };
        let skip = ["x", "y", "z", "nx", "ny", "nz"];
        let properties: Vec<usize> = (self.elements[e].properties.iter().enumerate())
            .filter(|(_, p)| match p.kind {
                Kind::Scalar(t) => {
                    !skip.contains(&p.name.as_str())
                        && (!is_integer(t) || COLOUR_NAMES.contains(&p.name.as_str()))
                }
                Kind::List { .. } => false,
            })
            .map(|(j, _)| j)
            .collect();
        if properties.is_empty() {
            return (properties, Vec::new());
        }
        let corner_value = |t: usize, c: usize| {
            let v = update.file_faces[t][c];
            Some(
                properties
                    .iter()
                    .map(|&j| self.columns[e][j].values(v)[0])
                    .collect(),
            )
        };
        let rows = loop_rows(update, &corner_value, "vertex properties", warnings);
        let rows = rows
            .into_iter()
            .map(|row| {
                row.map(|mut r| {
                    for (x, &j) in r.iter_mut().zip(&properties) {
                        if matches!(self.elements[e].properties[j].kind, Kind::Scalar(t) if is_integer(t))
                        {
                            *x = x.round();
                        }
                    }
                    r
                })
            })
            .collect();
        (properties, rows)
    }

    /// Per new face, the entry of face element `e` whose other properties it takes: the
    /// majority of the loop's faces (by their values; ties: the first in the file).
    fn face_sources(&self, update: &Update, e: usize) -> Vec<Option<usize>> {
        let element = &self.elements[e];
        let others: Vec<usize> = (element.properties.iter().enumerate())
            .filter(|(_, p)| !matches!(p.name.as_str(), "vertex_indices" | "vertex_index"))
            .map(|(j, _)| j)
            .collect();
        let Some(indices) = (element.properties.iter())
            .position(|p| matches!(p.name.as_str(), "vertex_indices" | "vertex_index"))
        else {
            return Vec::new();
        };
        if others.is_empty() || update.new_faces.is_empty() {
            return Vec::new();
        }
        let Column::List { offsets, .. } = &self.columns[e][indices] else {
            return Vec::new();
        };
        let mut first_triangle = Vec::with_capacity(offsets.len());
        let mut t = 0;
        for w in offsets.windows(2) {
            first_triangle.push(t);
            t += (w[1] - w[0]).saturating_sub(2);
        }
        let mut first_with: std::collections::HashMap<Vec<u64>, usize> = Default::default();
        let mut representative = |entry: usize| {
            let key: Vec<u64> = others
                .iter()
                .flat_map(|&j| self.columns[e][j].values(entry).iter().map(|x| x.to_bits()))
                .collect();
            *first_with.entry(key).or_insert(entry)
        };
        let old = update.file_faces.len();
        let mut out = vec![None; update.new_faces.len()];
        for patch in fill_patches(update.result, old) {
            let chosen = majority(patch.corners.iter().map(|&(t, c)| {
                representative(polygon_corner(&first_triangle, &self.apices, t, c).0)
            }));
            for &i in &patch.faces {
                out[i - old] = chosen;
            }
        }
        out
    }
}

/// The values written for each entry: the document's, with positions, normals and added
/// entries from the update.
struct Rows<'a> {
    doc: &'a PlyDocument,
    update: &'a Update<'a>,
    vertex: Option<usize>,
    faces: Option<usize>,
    strips: bool,
    /// Property index of x, y, z and nx, ny, nz in the vertex element.
    xyz: [Option<usize>; 3],
    nxyz: [Option<usize>; 3],
    normals: std::collections::HashMap<usize, Vec3>,
    new_normals: Vec<Vec3>,
    strip: Vec<f64>,
    /// Polygon entries whose corners now use an added vertex: entry → (item, vertex).
    face_changes: std::collections::HashMap<usize, Vec<(usize, usize)>>,
    /// Vertex properties whose values new vertices get from their loop, and those values
    /// (per added vertex, in that order; `None`: copied from the source vertex).
    loop_properties: Vec<usize>,
    loop_rows: Vec<Option<Vec<f64>>>,
    /// Per new face: the face entry whose other properties it takes (the loop's majority).
    face_source: Vec<Option<usize>>,
}

/// Colour-like vertex properties: interpolated though stored as integers.
const COLOUR_NAMES: [&str; 8] = [
    "red",
    "green",
    "blue",
    "alpha",
    "diffuse_red",
    "diffuse_green",
    "diffuse_blue",
    "diffuse_alpha",
];

fn is_integer(t: Scalar) -> bool {
    !matches!(t, Scalar::F32 | Scalar::F64)
}

/// Where the corners of the document's triangles are in a polygon `face` column: entry →
/// (item, new vertex) for each changed corner (fan triangulation: triangle k of a polygon
/// has items 0, k, k + 1, or apex, apex + k, apex + k + 1 for the polygons in `apices`).
fn polygon_changes(
    column: &Column,
    apices: &Apices,
    changes: &[(usize, usize, usize)],
) -> std::collections::HashMap<usize, Vec<(usize, usize)>> {
    let mut out: std::collections::HashMap<usize, Vec<(usize, usize)>> = Default::default();
    let Column::List { offsets, .. } = column else {
        return out;
    };
    let mut first_triangle = Vec::with_capacity(offsets.len());
    let mut t = 0;
    for w in offsets.windows(2) {
        first_triangle.push(t);
        t += (w[1] - w[0]).saturating_sub(2);
    }
    for &(t, c, v) in changes {
        let (entry, item) = polygon_corner(&first_triangle, apices, t, c);
        out.entry(entry).or_default().push((item, v));
    }
    out
}

impl<'a> Rows<'a> {
    fn new(
        doc: &'a PlyDocument,
        update: &'a Update<'a>,
        vertex: Option<usize>,
        faces: Option<usize>,
        strips: bool,
        warnings: &mut Vec<String>,
    ) -> Rows<'a> {
        let names =
            |list: [&str; 3]| vertex.map_or([None; 3], |e| list.map(|n| doc.property(e, n)));
        let xyz = names(["x", "y", "z"]);
        let nxyz = names(["nx", "ny", "nz"]);
        let (normals, new_normals) = if nxyz.iter().all(Option::is_some) {
            let e = vertex.expect("normals are vertex properties");
            let column = |k: usize| match &doc.columns[e][nxyz[k].expect("checked")] {
                Column::Scalar(v) => v,
                Column::List { .. } => unreachable!("normal components are scalars"),
            };
            let (x, y, z) = (column(0), column(1), column(2));
            let slots: Vec<Vec3> = (0..x.len()).map(|i| Vec3::new(x[i], y[i], z[i])).collect();
            let corner_slot: Vec<u32> = update
                .file_faces
                .iter()
                .flatten()
                .map(|&v| v as u32)
                .collect();
            let all = update.result.vertex_normals();
            let welded = update.weld.num_welded();
            (
                recompute_normals(update, &corner_slot, &slots),
                all[welded..].to_vec(),
            )
        } else {
            Default::default()
        };
        let strip = update
            .new_faces
            .iter()
            .flat_map(|f| [-1.0, f[0] as f64, f[1] as f64, f[2] as f64])
            .skip(1)
            .collect();
        let face_changes = match (faces, strips) {
            (Some(e), false) => doc.elements[e]
                .properties
                .iter()
                .position(|p| matches!(p.name.as_str(), "vertex_indices" | "vertex_index"))
                .map(|j| polygon_changes(&doc.columns[e][j], &doc.apices, &update.corner_changes))
                .unwrap_or_default(),
            _ => Default::default(),
        };
        let (loop_properties, loop_rows) = doc.loop_rows(update, vertex, warnings);
        let face_source = match (faces, strips) {
            (Some(e), false) => doc.face_sources(update, e),
            _ => Vec::new(),
        };
        Rows {
            loop_properties,
            loop_rows,
            face_source,
            face_changes,
            doc,
            update,
            vertex,
            faces,
            strips,
            xyz,
            nxyz,
            normals,
            new_normals,
            strip,
        }
    }

    /// Property `j` of entry `i` of element `e`.
    fn values(&self, e: usize, j: usize, i: usize) -> std::borrow::Cow<'_, [f64]> {
        use std::borrow::Cow;
        let count = self.doc.elements[e].count as usize;
        if Some(e) == self.vertex {
            let file = self.update.positions.len();
            let p = if i < file {
                self.update.positions[i]
            } else {
                self.update.new_positions[i - file]
            };
            if let Some(k) = self.xyz.iter().position(|&x| x == Some(j)) {
                return Cow::Owned(vec![p[k]]);
            }
            if let Some(k) = self.nxyz.iter().position(|&x| x == Some(j)) {
                let n = if i < file {
                    self.normals.get(&i).copied()
                } else {
                    self.new_normals.get(i - file).copied()
                };
                if let Some(n) = n {
                    return Cow::Owned(vec![n[k]]);
                }
            }
            if i >= file {
                let k = self.loop_properties.iter().position(|&p| p == j);
                if let (Some(k), Some(Some(row))) = (k, self.loop_rows.get(i - file)) {
                    return Cow::Owned(vec![row[k]]);
                }
            }
            let source = if i < file {
                i
            } else {
                self.update.sources[i - file]
            };
            return Cow::Borrowed(self.doc.columns[e][j].values(source));
        }
        let name = self.doc.elements[e].properties[j].name.as_str();
        let indices = matches!(name, "vertex_indices" | "vertex_index");
        if i < count {
            let values = self.doc.columns[e][j].values(i);
            return match self.face_changes.get(&i) {
                Some(changes) if indices && Some(e) == self.faces => {
                    let mut list = values.to_vec();
                    for &(item, v) in changes {
                        list[item] = v as f64;
                    }
                    Cow::Owned(list)
                }
                _ => Cow::Borrowed(values),
            };
        }
        debug_assert_eq!(Some(e), self.faces);
        match (indices, self.strips) {
            (true, true) => Cow::Borrowed(&self.strip),
            (true, false) => {
                Cow::Owned(self.update.new_faces[i - count].map(|v| v as f64).to_vec())
            }
            (false, _) => match self.doc.elements[e].properties[j].kind {
                Kind::Scalar(_) => match self.face_source.get(i - count) {
                    Some(&Some(entry)) => Cow::Borrowed(self.doc.columns[e][j].values(entry)),
                    _ => Cow::Owned(vec![0.0]),
                },
                Kind::List { .. } => Cow::Owned(Vec::new()),
            },
        }
    }
}
