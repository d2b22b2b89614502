//! A glTF/GLB file as a document: its JSON kept verbatim (names, extras, extensions, every
//! object and field, known to the `gltf` crate or not) and its buffers, beside the welded
//! mesh that is faired.
//!
//! **What is faired.** Each mesh once, in its own frame (node transforms are not applied),
//! with all its triangle primitives (`TRIANGLES`, strips and fans) welded together; every
//! node that instances it shares the result. The document's mesh is the concatenation of
//! these meshes, which never weld with each other (each is a group of
//! [`super::document::Weld::build_in_groups`]); the flow gives each connected component its
//! own time scale. Meshes that are skinned (instanced by a node with a skin), that have
//! morph targets, or that are Draco-compressed are kept as they are and not faired, with a
//! warning; so is a mesh sharing a `POSITION` accessor with one of them. Points and lines
//! are kept as they are.
//!
//! **Writing** (`fair IN.glb -o OUT.glb`, `--fill-holes`, `fair convert` to `.glb`) edits
//! the JSON: all buffers (GLB chunk, `data:` URIs, external files) become the one `BIN`
//! chunk, external images are embedded as buffer views, and every accessor whose values
//! change is pointed at new data appended to the chunk (as `f32` for `POSITION`, `NORMAL` and
//! `TANGENT`, in its own component type otherwise), with `min`/`max` recomputed for
//! `POSITION` (and wherever the file had them). `NORMAL` is recomputed by the document rule
//! of `recompute_normals`; `TANGENT` as described at [`tangent_frames`].
//!
//! **Hole filling.** Each patch of new faces goes into the primitive of the majority of the
//! input corners around it, whose indices are rewritten as a `TRIANGLES` list; its new
//! vertices are appended to that primitive's vertex arrays. `NORMAL` gets the area-weighted
//! vertex normal, `TANGENT` is recomputed, and every other attribute is interpolated
//! harmonically from the loop ([`super::fill_attributes`]) when every loop vertex has one
//! value of it; across a seam the new vertices copy the value of the loop vertex they are
//! reached from, and a warning names the hole. Integer attributes that are not normalised
//! (ids) are copied, never interpolated.

use super::document::{recompute_normals, Update};
use super::fill_attributes::{extend_from_loop, fill_patches, majority, FillPatch};
use super::gltf::{
    glb_extent, is_triangles, load_buffers, mesh_instances, one_line, parse, percent_decode,
    primitive_triangles, read_accessor,
};
use crate::mesh::union_find::UnionFind;
use crate::{Error, Result, TriMesh, Vec3};
use nalgebra::Matrix4;
use serde_json::{json, Value};
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A vertex attribute (besides `POSITION`) of a faired primitive.
#[derive(Clone, Debug)]
struct Attribute {
    semantic: String,
    accessor: usize,
}

/// A faired triangle primitive.
#[derive(Clone, Debug)]
struct Primitive {
    mesh: usize,
    index: usize,
    pool: usize,
    /// Its triangles are the document's file triangles `first_face..first_face + num_faces`.
    first_face: usize,
    num_faces: usize,
    attributes: Vec<Attribute>,
    /// The `TEXCOORD_n` its tangents follow (its material's normal texture's set, else 0).
    tangent_uv: usize,
}

impl Primitive {
    fn accessor(&self, semantic: &str) -> Option<usize> {
        self.attributes
            .iter()
            .find(|a| a.semantic == semantic)
            .map(|a| a.accessor)
    }
}

/// A `POSITION` accessor of faired primitives: file vertices `first..first + count`.
#[derive(Clone, Debug)]
struct Pool {
    accessor: usize,
    first: usize,
    count: usize,
}

/// The glTF part of a [`super::document::Document`].
#[derive(Clone, Debug)]
pub(crate) struct GltfDocument {
    json: Value,
    buffers: Vec<Vec<u8>>,
    gltf: gltf::Document,
    base: PathBuf,
    pools: Vec<Pool>,
    primitives: Vec<Primitive>,
    instances: Vec<(usize, Matrix4<f64>)>,
    /// The triangles of each mesh that is not faired, at its own positions (mesh index →
    /// mesh), for conversions.
    statics: BTreeMap<usize, TriMesh>,
    /// The scene flattened as before (node transforms applied), for readers of the scene.
    pub scene: TriMesh,
    /// Warnings for every write: what is kept but not faired.
    notes: Vec<String>,
    /// What a conversion to another format loses.
    pub lost: Vec<String>,
    /// Whether exact copies weld (a faired primitive has attributes besides `POSITION`).
    pub split: bool,
    /// The weld group (the mesh) of each file vertex.
    pub groups: Vec<usize>,
}

/// The document's JSON as read.
fn raw_json(bytes: &[u8], source: &str) -> Result<Value> {
    let text: Cow<[u8]> = if bytes.starts_with(b"glTF") {
        let glb = gltf::binary::Glb::from_slice(glb_extent(bytes, source)?).map_err(|e| {
            Error::BadInput(format!("{source}: bad GLB: {}", one_line(&e.to_string())))
        })?;
        Cow::Owned(glb.json.into_owned())
    } else {
        Cow::Borrowed(bytes)
    };
    serde_json::from_slice(&text)
        .map_err(|e| Error::BadInput(format!("{source}: invalid glTF JSON: {e}")))
}

/// Why each mesh that is not faired is kept as it is (mesh index → reason).
fn frozen_meshes(doc: &gltf::Document, json: &Value) -> BTreeMap<usize, &'static str> {
    let mut frozen = BTreeMap::new();
    for node in doc.nodes() {
        if let (Some(mesh), Some(_)) = (node.mesh(), node.skin()) {
            frozen.insert(mesh.index(), "skinned");
        }
    }
    for mesh in doc.meshes() {
        for p in mesh.primitives() {
            let draco = json["meshes"][mesh.index()]["primitives"][p.index()]["extensions"]
                .get("KHR_draco_mesh_compression")
                .is_some();
            if draco {
                frozen.insert(mesh.index(), "Draco-compressed");
            } else if p.morph_targets().len() > 0 {
                frozen.entry(mesh.index()).or_insert("morph-targeted");
            }
        }
    }
    // A mesh sharing a POSITION accessor with a frozen one is frozen too.
    loop {
        let accessors: Vec<usize> = doc
            .meshes()
            .filter(|m| frozen.contains_key(&m.index()))
            .flat_map(|m| m.primitives().collect::<Vec<_>>())
            .filter_map(|p| p.get(&gltf::Semantic::Positions).map(|a| a.index()))
            .collect();
        let before = frozen.len();
        for mesh in doc.meshes() {
            let shares = mesh.primitives().any(|p| {
                p.get(&gltf::Semantic::Positions)
                    .is_some_and(|a| accessors.contains(&a.index()))
            });
            if shares {
                frozen
                    .entry(mesh.index())
                    .or_insert("sharing vertices with a mesh not faired");
            }
        }
        if frozen.len() == before {
            return frozen;
        }
    }
}

/// Read a glTF or GLB file as a document: the file mesh (each faired mesh once, in its own
/// frame) and the glTF data. `base` is the folder of external buffers and images.
pub(crate) fn read_document(
    bytes: &[u8],
    source: &str,
    base: &Path,
    tolerance: Option<f64>,
) -> Result<(TriMesh, GltfDocument)> {
    let scene = super::gltf::read(bytes, source, base)?;
    let gltf = parse(bytes, source)?;
    let buffers: Vec<Vec<u8>> = load_buffers(&gltf, source, base)?
        .into_iter()
        .map(Cow::into_owned)
        .collect();
    let json = raw_json(bytes, source)?;
    let doc = gltf.document;
    let instances = mesh_instances(&doc, source)?;
    let frozen = frozen_meshes(&doc, &json);
    let cows: Vec<Cow<[u8]>> = buffers
        .iter()
        .map(|b| Cow::Borrowed(b.as_slice()))
        .collect();
    let Faired {
        mesh,
        pools,
        primitives,
    } = faired_primitives(&doc, &frozen, &cows, source)?;
    let statics = static_meshes(&doc, &frozen, &cows, source)?;
    if primitives.is_empty() {
        return Err(Error::BadInput(format!(
            "{source}: no mesh can be faired: every triangle mesh is skinned, morph-targeted \
             or compressed ({} meshes in the file)",
            doc.meshes().len()
        )));
    }
    let groups = vertex_groups(&pools, &primitives, mesh.num_vertices());
    let notes = frozen_notes(&frozen, &json, source);
    let split = primitives.iter().any(|p| !p.attributes.is_empty());
    let lost = conversion_losses(&json);
    let scene = welded_scene(&scene, split, tolerance);
    let document = GltfDocument {
        json,
        buffers,
        gltf: doc,
        base: base.to_path_buf(),
        pools,
        primitives,
        instances,
        statics,
        scene,
        notes,
        lost,
        split,
        groups,
    };
    Ok((mesh, document))
}

/// The faired part of a document as read: file vertices and triangles, with the
/// `POSITION` pools and primitives they come from.
struct Faired {
    mesh: TriMesh,
    pools: Vec<Pool>,
    primitives: Vec<Primitive>,
}

/// Read every triangle primitive of the meshes not in `frozen`, in file order
/// (primitives sharing a `POSITION` accessor share its pool of vertices).
fn faired_primitives(
    doc: &gltf::Document,
    frozen: &BTreeMap<usize, &str>,
    cows: &[Cow<[u8]>],
    source: &str,
) -> Result<Faired> {
    let mut out = Faired {
        mesh: TriMesh::default(),
        pools: Vec::new(),
        primitives: Vec::new(),
    };
    for m in doc.meshes().filter(|m| !frozen.contains_key(&m.index())) {
        for p in m.primitives().filter(|p| is_triangles(p.mode())) {
            read_primitive(&m, &p, cows, source, &mut out)?;
        }
    }
    Ok(out)
}

/// Read one faired primitive `p` of mesh `m` into `out`: its pool (read on first use),
/// the attribute counts checked against it, and its triangles.
fn read_primitive(
    m: &gltf::Mesh,
    p: &gltf::Primitive,
    cows: &[Cow<[u8]>],
    source: &str,
    out: &mut Faired,
) -> Result<()> {
    let Some(accessor) = p.get(&gltf::Semantic::Positions) else {
        return Err(Error::BadInput(format!(
            "{source}: mesh {} primitive {} has no POSITION attribute",
            m.index(),
            p.index()
        )));
    };
    let pool: usize = match out
        .pools
        .iter()
        .position(|q| q.accessor == accessor.index())
    {
        Some(k) => k,
        None => {
            let values = read_accessor(&accessor, cows, source, 3)?;
            out.pools.push(Pool {
                accessor: accessor.index(),
                first: out.mesh.positions.len(),
                count: values.len() / 3,
            });
            push_positions(&values, &mut out.mesh.positions);
            out.pools.len() - 1
        }
    };
    let Pool { first, count, .. } = out.pools[pool];
    check_attribute_counts(m, p, count, source)?;
    let triangles = primitive_triangles(p, m.index(), cows, source, count)?;
    out.primitives.push(Primitive {
        mesh: m.index(),
        index: p.index(),
        pool,
        first_face: out.mesh.faces.len(),
        num_faces: triangles.len(),
        attributes: p
            .attributes()
            .filter(|(s, _)| *s != gltf::Semantic::Positions)
            .map(|(s, a)| Attribute {
                semantic: s.to_string(),
                accessor: a.index(),
            })
            .collect(),
        tangent_uv: p
            .material()
            .normal_texture()
            .map_or(0, |t| t.tex_coord() as usize),
    });
    out.mesh
        .faces
        .extend(triangles.into_iter().map(|t| t.map(|v| v + first)));
    Ok(())
}

/// An error unless every attribute of primitive `p` has `count` elements (its
/// `POSITION`'s).
fn check_attribute_counts(
    m: &gltf::Mesh,
    p: &gltf::Primitive,
    count: usize,
    source: &str,
) -> Result<()> {
    for (semantic, a) in p.attributes() {
        if a.count() != count {
            return Err(Error::BadInput(format!(
                "{source}: mesh {} primitive {}: attribute {} has {} elements, but \
                 POSITION has {count}",
                m.index(),
                p.index(),
                semantic.to_string(),
                a.count()
            )));
        }
    }
    Ok(())
}

/// Append the positions `values` (x y z flattened) to `positions` as they are.
fn push_positions(values: &[f64], positions: &mut Vec<Vec3>) {
    positions.extend(values.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])));
}

/// The [`static_mesh`] of every frozen mesh, by mesh index.
fn static_meshes(
    doc: &gltf::Document,
    frozen: &BTreeMap<usize, &str>,
    cows: &[Cow<[u8]>],
    source: &str,
) -> Result<BTreeMap<usize, TriMesh>> {
    let mut statics = BTreeMap::new();
    for &m in frozen.keys() {
        if let Some(mesh) = doc.meshes().nth(m) {
            statics.insert(m, static_mesh(&mesh, cows, source)?);
        }
    }
    Ok(statics)
}

/// The flattened scene welded: every vertex its own key when the primitives `split` for
/// attributes, else one key for all, plus the `tolerance` weld.
fn welded_scene(scene: &TriMesh, split: bool, tolerance: Option<f64>) -> TriMesh {
    let keys: Vec<u64> = if split {
        (0..scene.num_vertices() as u64).collect()
    } else {
        vec![0; scene.num_vertices()]
    };
    super::document::Weld::build(scene, &keys, tolerance).apply(&scene.positions, &scene.faces)
}

/// The triangle primitives of a mesh that is not faired, at their own positions
/// (primitives sharing a `POSITION` accessor share vertices; Draco-compressed ones, whose
/// accessors hold no data, are left out).
fn static_mesh(mesh: &gltf::Mesh, buffers: &[Cow<[u8]>], source: &str) -> Result<TriMesh> {
    let mut out = TriMesh::default();
    let mut first_of: HashMap<usize, (usize, usize)> = HashMap::new();
    for p in mesh.primitives().filter(|p| is_triangles(p.mode())) {
        let Some(accessor) = p.get(&gltf::Semantic::Positions) else {
            continue;
        };
        if accessor.view().is_none() {
            continue;
        }
        let (first, count) = match first_of.get(&accessor.index()) {
            Some(&known) => known,
            None => {
                let values = read_accessor(&accessor, buffers, source, 3)?;
                let known = (out.positions.len(), values.len() / 3);
                push_positions(&values, &mut out.positions);
                first_of.insert(accessor.index(), known);
                known
            }
        };
        let triangles = primitive_triangles(&p, mesh.index(), buffers, source, count)?;
        out.faces
            .extend(triangles.into_iter().map(|t| t.map(|v| v + first)));
    }
    Ok(out)
}

impl GltfDocument {
    /// One weld key per file vertex. With attributes besides `POSITION` every vertex has its
    /// own (glTF splits a vertex only for its attributes, so exact copies weld); without,
    /// its `POSITION` accessor's, so that the exact copies in two primitives of one mesh
    /// weld (the primitives' seam is not a boundary) while a soup within one accessor stays
    /// apart.
    pub(crate) fn vertex_keys(&self, n: usize) -> Vec<u64> {
        if self.split {
            return (0..n as u64).collect();
        }
        let mut keys = vec![0; n];
        for (k, pool) in self.pools.iter().enumerate() {
            keys[pool.first..pool.first + pool.count].fill(k as u64);
        }
        keys
    }
}

/// The weld group of each file vertex: pools used by primitives of one mesh form a group.
fn vertex_groups(pools: &[Pool], primitives: &[Primitive], n: usize) -> Vec<usize> {
    let mut sets = UnionFind::new(pools.len());
    let mut first_pool: HashMap<usize, usize> = HashMap::new();
    for p in primitives {
        let first = *first_pool.entry(p.mesh).or_insert(p.pool);
        sets.union(first, p.pool);
    }
    let mut groups = vec![0; n];
    for (k, pool) in pools.iter().enumerate() {
        let g = sets.find(k);
        groups[pool.first..pool.first + pool.count].fill(g);
    }
    groups
}

/// The warning for each mesh kept but not faired.
fn frozen_notes(frozen: &BTreeMap<usize, &str>, json: &Value, source: &str) -> Vec<String> {
    frozen
        .iter()
        .map(|(&m, why)| {
            let name = json["meshes"][m]["name"]
                .as_str()
                .map_or(String::new(), |n| format!(" '{n}'"));
            format!("{source}: mesh {m}{name} is {why}: kept as it is, not faired")
        })
        .collect()
}

/// What writing the scene to another format loses, one phrase per kind of data.
fn conversion_losses(json: &Value) -> Vec<String> {
    let count = |key: &str| json[key].as_array().map_or(0, Vec::len);
    let mut semantics = std::collections::BTreeSet::new();
    let mut morph = 0;
    for m in json["meshes"].as_array().into_iter().flatten() {
        for p in m["primitives"].as_array().into_iter().flatten() {
            if let Some(a) = p["attributes"].as_object() {
                semantics.extend(a.keys().filter(|k| *k != "POSITION").cloned());
            }
            morph += p["targets"].as_array().map_or(0, Vec::len);
        }
    }
    let mut lost = Vec::new();
    if !semantics.is_empty() {
        let list: Vec<String> = semantics.into_iter().collect();
        lost.push(format!("vertex attributes {}", list.join(", ")));
    }
    let mut add = |n: usize, what: &str| {
        if n > 0 {
            lost.push(format!("{n} {what}"));
        }
    };
    add(count("scenes"), "scene(s)");
    add(
        count("nodes"),
        "node(s) with their transforms (applied to the positions)",
    );
    for (key, what) in [
        ("materials", "material(s)"),
        ("textures", "texture(s)"),
        ("images", "image(s)"),
        ("samplers", "sampler(s)"),
        ("cameras", "camera(s)"),
        ("skins", "skin(s)"),
        ("animations", "animation(s)"),
        ("extensionsUsed", "extension(s) used"),
    ] {
        add(count(key), what);
    }
    add(morph, "morph target(s)");
    lost
}

/// Where one vertex of a primitive's vertex arrays comes from when a write appends it.
#[derive(Clone, Copy, Debug)]
enum Origin {
    /// A copy of an input vertex: (primitive whose attributes are copied, its element).
    Copy(usize, usize),
    /// A vertex added by hole filling (its attributes come from its patch).
    New,
}

/// A vertex appended to a pool: the result vertex it is, and where its attributes come from.
#[derive(Clone, Copy, Debug)]
struct Appended {
    w: usize,
    origin: Origin,
}

/// How a write places the result: appended vertices, rewritten triangles, patches.
struct Plan {
    /// Per pool: the vertices appended after its own.
    appended: Vec<Vec<Appended>>,
    /// (pool, result vertex) → element, for the appended vertices.
    element: HashMap<(usize, usize), usize>,
    /// Per primitive: its new triangle list (pool elements) when it changed.
    triangles: Vec<Option<Vec<[usize; 3]>>>,
    /// Per patch: its primitive.
    patch_primitive: Vec<usize>,
    patches: Vec<FillPatch>,
}

impl GltfDocument {
    /// The primitive of file triangle `t`.
    fn primitive_of(&self, t: usize) -> usize {
        self.primitives.partition_point(|p| p.first_face <= t) - 1
    }

    /// The primitive each patch of new faces goes into: the majority of its loop corners'.
    fn patch_primitives(&self, patches: &[FillPatch]) -> Vec<usize> {
        patches
            .iter()
            .map(|patch| {
                majority(patch.corners.iter().map(|&(t, _)| self.primitive_of(t))).unwrap_or(0)
            })
            .collect()
    }

    /// Lay out the result: appended vertices per pool and the triangles that change.
    fn plan(&self, update: &Update) -> Plan {
        let patches = fill_patches(update.result, update.file_faces.len());
        let patch_primitive = self.patch_primitives(&patches);
        let mut plan = Plan {
            appended: vec![Vec::new(); self.pools.len()],
            element: HashMap::new(),
            triangles: vec![None; self.primitives.len()],
            patch_primitive,
            patches: Vec::new(),
        };
        let welded = update.weld.num_welded();
        let n_file = update.file.len();
        // Split pinched corners: the copy goes into the corner's pool.
        let mut changed: HashMap<(usize, usize), usize> = HashMap::new();
        for &(t, c, v) in &update.corner_changes {
            let prim = self.primitive_of(t);
            let element = update.file_faces[t][c] - self.pools[self.primitives[prim].pool].first;
            let pool = self.primitives[prim].pool;
            let e = plan.append(
                self,
                pool,
                welded + (v - n_file),
                Origin::Copy(prim, element),
            );
            changed.insert((t, c), e);
        }
        for (t, _) in changed.keys() {
            let prim = self.primitive_of(*t);
            plan.triangles[prim].get_or_insert_with(|| self.own_triangles(prim, update.file_faces));
        }
        for (&(t, c), &e) in &changed {
            let prim = self.primitive_of(t);
            let local = t - self.primitives[prim].first_face;
            if let Some(list) = plan.triangles[prim].as_mut() {
                list[local][c] = e;
            }
        }
        for (k, patch) in patches.iter().enumerate() {
            let prim = plan.patch_primitive[k];
            let pool = self.primitives[prim].pool;
            let mut loop_element: HashMap<usize, usize> = HashMap::new();
            for &(t, c) in &patch.corners {
                let w = update.result.faces[t][c];
                let tp = self.primitive_of(t);
                let in_pool = self.primitives[tp].pool == pool;
                let element = match changed.get(&(t, c)) {
                    Some(&e) => e,
                    None => update.file_faces[t][c] - self.pools[self.primitives[tp].pool].first,
                };
                if in_pool {
                    loop_element.entry(w).or_insert(element);
                }
            }
            for &(t, c) in &patch.corners {
                let w = update.result.faces[t][c];
                if let std::collections::hash_map::Entry::Vacant(slot) = loop_element.entry(w) {
                    let tp = self.primitive_of(t);
                    let element =
                        update.file_faces[t][c] - self.pools[self.primitives[tp].pool].first;
                    slot.insert(plan.append(self, pool, w, Origin::Copy(tp, element)));
                }
            }
            let mut list = plan.triangles[prim]
                .take()
                .unwrap_or_else(|| self.own_triangles(prim, update.file_faces));
            for &i in &patch.faces {
                let face = update.result.faces[i].map(|w| match loop_element.get(&w) {
                    Some(&e) => e,
                    None => plan.append(self, pool, w, Origin::New),
                });
                list.push(face);
            }
            plan.triangles[prim] = Some(list);
        }
        plan.patches = patches;
        plan
    }

    /// A primitive's own triangles in pool elements.
    fn own_triangles(&self, prim: usize, file_faces: &[[usize; 3]]) -> Vec<[usize; 3]> {
        let p = &self.primitives[prim];
        let first = self.pools[p.pool].first;
        file_faces[p.first_face..p.first_face + p.num_faces]
            .iter()
            .map(|f| f.map(|v| v - first))
            .collect()
    }
}

impl Plan {
    /// The element of result vertex `w` appended to `pool` (appended on first use).
    fn append(&mut self, doc: &GltfDocument, pool: usize, w: usize, origin: Origin) -> usize {
        if let Some(&e) = self.element.get(&(pool, w)) {
            return e;
        }
        let e = doc.pools[pool].count + self.appended[pool].len();
        self.appended[pool].push(Appended { w, origin });
        self.element.insert((pool, w), e);
        e
    }
}

/// The values of one accessor as they will be written.
struct Values {
    data: Vec<f64>,
    dims: usize,
    /// Whether anything differs from the file (then the accessor is rewritten).
    changed: bool,
}

fn io_error(e: Error) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidData, e.to_string())
}

/// `TANGENT` after a move, per vertex (a MikkTSpace-like accumulation, not MikkTSpace
/// itself): every triangle adds its UV tangent `t = (e₁ Δv₂ − e₂ Δv₁)/r` and bitangent
/// `b = (e₂ Δu₁ − e₁ Δu₂)/r`, `r = Δu₁ Δv₂ − Δu₂ Δv₁` (area-weighted, as the edges are not
/// normalised), to each of its corners; the vertex's tangent is the sum made orthogonal to
/// its normal (Gram–Schmidt) and normalised. The handedness `w` is the file's where the
/// vertex had a tangent, else the sign of `(n × t) · b`. A vertex whose UVs are degenerate
/// keeps its old tangent, made orthogonal to the new normal. Only `dirty` elements change.
fn tangent_frames(
    triangles: &[[usize; 3]],
    positions: &[Vec3],
    uvs: &[f64],
    normals: &[Vec3],
    old: &Values,
    dirty: &[bool],
) -> Vec<f64> {
    let n = positions.len();
    let mut t_sum = vec![Vec3::zeros(); n];
    let mut b_sum = vec![Vec3::zeros(); n];
    for f in triangles {
        if !f.iter().any(|&v| dirty[v]) {
            continue;
        }
        let [p0, p1, p2] = f.map(|v| positions[v]);
        let uv = |v: usize| (uvs[2 * v], uvs[2 * v + 1]);
        let ((u0, v0), (u1, v1), (u2, v2)) = (uv(f[0]), uv(f[1]), uv(f[2]));
        let (e1, e2) = (p1 - p0, p2 - p0);
        let (du1, dv1, du2, dv2) = (u1 - u0, v1 - v0, u2 - u0, v2 - v0);
        let r = du1 * dv2 - du2 * dv1;
        if r.is_nan() || r.abs() <= 1e-300 {
            continue;
        }
        let t = (e1 * dv2 - e2 * dv1) / r;
        let b = (e2 * du1 - e1 * du2) / r;
        for &v in f {
            t_sum[v] += t;
            b_sum[v] += b;
        }
    }
    let mut out = old.data.clone();
    out.resize(4 * n, 0.0);
    for v in (0..n).filter(|&v| dirty[v]) {
        let normal = normals[v].try_normalize(0.0).unwrap_or(Vec3::z());
        let stored = Vec3::new(out[4 * v], out[4 * v + 1], out[4 * v + 2]);
        let ortho = |t: Vec3| (t - normal * normal.dot(&t)).try_normalize(1e-12);
        let tangent = ortho(t_sum[v])
            .or_else(|| ortho(stored))
            .or_else(|| ortho(Vec3::x()))
            .or_else(|| ortho(Vec3::y()))
            .unwrap_or(Vec3::x());
        let w = if v < old.data.len() / 4 && out[4 * v + 3] != 0.0 {
            out[4 * v + 3].signum()
        } else if normal.cross(&tangent).dot(&b_sum[v]) < 0.0 {
            -1.0
        } else {
            1.0
        };
        out[4 * v..4 * v + 4].copy_from_slice(&[tangent.x, tangent.y, tangent.z, w]);
    }
    out
}

impl GltfDocument {
    /// The values of accessor `a` as read.
    fn read_values(&self, a: usize) -> std::io::Result<Values> {
        let accessor = self.gltf.accessors().nth(a).ok_or_else(|| {
            std::io::Error::new(std::io::ErrorKind::InvalidData, format!("no accessor {a}"))
        })?;
        let dims = accessor.dimensions().multiplicity();
        let cows: Vec<Cow<[u8]>> = self
            .buffers
            .iter()
            .map(|b| Cow::Borrowed(b.as_slice()))
            .collect();
        let data = read_accessor(&accessor, &cows, "glTF", dims).map_err(io_error)?;
        Ok(Values {
            data,
            dims,
            changed: false,
        })
    }

    /// Whether accessor `a` holds floats or normalised integers (values that interpolate).
    fn interpolates(&self, a: usize) -> bool {
        self.gltf
            .accessors()
            .nth(a)
            .is_some_and(|acc| acc.normalized() || acc.data_type() == gltf::accessor::DataType::F32)
    }

    /// Every vertex accessor of the faired primitives with its pool (first user's).
    fn vertex_accessors(&self) -> BTreeMap<usize, (usize, String)> {
        let mut out = BTreeMap::new();
        for p in &self.primitives {
            for a in &p.attributes {
                out.entry(a.accessor)
                    .or_insert((p.pool, a.semantic.clone()));
            }
        }
        out
    }

    /// Write the document with `update`'s result as GLB (module documentation).
    pub(crate) fn write(
        &self,
        w: &mut dyn Write,
        update: &Update,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<()> {
        warnings.extend(self.notes.iter().cloned());
        let plan = self.plan(update);
        let mut values = self.attribute_values(update, &plan, warnings)?;
        let positions = self.pool_positions(update, &plan);
        self.recompute_pool_normals(update, &plan, &mut values)?;
        self.recompute_tangents(update, &plan, &positions, &mut values)?;
        let mut glb = Glb::new(self, warnings);
        for (k, pool) in self.pools.iter().enumerate() {
            let moved = !plan.appended[k].is_empty()
                || (pool.first..pool.first + pool.count).any(|v| update.file_moved(v));
            if moved {
                let data: Vec<f64> = positions[k].iter().flat_map(|p| [p.x, p.y, p.z]).collect();
                glb.rewrite_accessor(pool.accessor, &data, 3, true, true);
            }
        }
        for (a, v) in &values {
            if v.changed {
                let semantic = &self.vertex_accessors()[a].1;
                let float = semantic == "NORMAL" || semantic == "TANGENT";
                glb.rewrite_accessor(*a, &v.data, v.dims, float, false);
            }
        }
        for (k, triangles) in plan.triangles.iter().enumerate() {
            if let Some(list) = triangles {
                glb.rewrite_indices(&self.primitives[k], list);
            }
        }
        glb.finish(w)
    }

    /// New positions of each pool's elements (appended ones after the pool's own).
    fn pool_positions(&self, update: &Update, plan: &Plan) -> Vec<Vec<Vec3>> {
        self.pools
            .iter()
            .enumerate()
            .map(|(k, pool)| {
                let mut out = update.positions[pool.first..pool.first + pool.count].to_vec();
                out.extend(
                    plan.appended[k]
                        .iter()
                        .map(|a| update.result.positions[a.w]),
                );
                out
            })
            .collect()
    }

    /// The result vertex of element `e` of pool `k`.
    fn result_vertex(&self, update: &Update, plan: &Plan, k: usize, e: usize) -> usize {
        let pool = &self.pools[k];
        if e < pool.count {
            update.weld.to_welded[pool.first + e]
        } else {
            plan.appended[k][e - pool.count].w
        }
    }

    /// Every vertex accessor's values, grown by the appended vertices: copies copy their
    /// source's values, new vertices get their patch's interpolated values.
    fn attribute_values(
        &self,
        update: &Update,
        plan: &Plan,
        warnings: &mut Vec<String>,
    ) -> std::io::Result<BTreeMap<usize, Values>> {
        let mut values = BTreeMap::new();
        for (&a, _) in self.vertex_accessors().iter() {
            values.insert(a, self.read_values(a)?);
        }
        let patch_rows = self.patch_rows(update, plan, &values, warnings);
        for (&a, (pool, semantic)) in self.vertex_accessors().iter() {
            if plan.appended[*pool].is_empty() {
                continue;
            }
            let dims = values[&a].dims;
            let mut rows: Vec<f64> = Vec::new();
            for appended in &plan.appended[*pool] {
                let row = match appended.origin {
                    Origin::Copy(prim, e) => self.primitives[prim]
                        .accessor(semantic)
                        .and_then(|s| values.get(&s))
                        .filter(|v| v.dims == dims)
                        .map(|v| v.data[e * dims..(e + 1) * dims].to_vec()),
                    Origin::New => patch_rows
                        .get(&(semantic.clone(), appended.w))
                        .filter(|r| r.len() == dims)
                        .cloned(),
                };
                rows.extend(row.unwrap_or_else(|| vec![0.0; dims]));
            }
            let v = values.get_mut(&a).expect("every vertex accessor was read");
            v.data.extend(rows);
            v.changed = true;
        }
        Ok(values)
    }

    /// The interpolated (or, across a seam, copied) values of every new vertex, by
    /// (semantic, result vertex), for the attributes of each patch's primitive.
    fn patch_rows(
        &self,
        update: &Update,
        plan: &Plan,
        values: &BTreeMap<usize, Values>,
        warnings: &mut Vec<String>,
    ) -> HashMap<(String, usize), Vec<f64>> {
        let mut out = HashMap::new();
        for (k, patch) in plan.patches.iter().enumerate() {
            let prim = &self.primitives[plan.patch_primitive[k]];
            let mut seams = Vec::new();
            for attribute in &prim.attributes {
                let s = attribute.semantic.as_str();
                if s == "NORMAL" || s == "TANGENT" {
                    continue;
                }
                let dims = values[&attribute.accessor].dims;
                let corner_value = |t: usize, c: usize| {
                    let prim = &self.primitives[self.primitive_of(t)];
                    let v = values.get(&prim.accessor(s)?).filter(|v| v.dims == dims)?;
                    let e = update.file_faces[t][c] - self.pools[prim.pool].first;
                    Some(v.data[e * dims..(e + 1) * dims].to_vec())
                };
                let interpolate = self.interpolates(attribute.accessor);
                let (rows, seam) =
                    extend_from_loop(update.result, patch, &corner_value, interpolate);
                if seam {
                    seams.push(s.to_string());
                }
                out.extend(rows.into_iter().map(|(w, r)| ((s.to_string(), w), r)));
            }
            if !seams.is_empty() {
                warnings.push(format!(
                    "{}: filled hole {k} crosses a seam of {} (a loop vertex has several \
                     values): its new vertices copy the values of the loop vertex they are \
                     reached from",
                    update.output.display(),
                    seams.join(", ")
                ));
            }
        }
        out
    }

    /// `NORMAL` after the move: the document rule for the input's vertices, the
    /// area-weighted vertex normal for appended ones.
    fn recompute_pool_normals(
        &self,
        update: &Update,
        plan: &Plan,
        values: &mut BTreeMap<usize, Values>,
    ) -> std::io::Result<()> {
        let mut base: BTreeMap<usize, usize> = BTreeMap::new();
        let mut slots: Vec<Vec3> = Vec::new();
        for p in &self.primitives {
            let Some(a) = p.accessor("NORMAL") else {
                continue;
            };
            if base.contains_key(&a) || values[&a].dims != 3 {
                continue;
            }
            base.insert(a, slots.len());
            let count = self.pools[p.pool].count;
            slots.extend(
                values[&a].data[..3 * count]
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0], c[1], c[2])),
            );
        }
        if base.is_empty() {
            return Ok(());
        }
        let changed: std::collections::HashSet<(usize, usize)> = update
            .corner_changes
            .iter()
            .map(|&(t, c, _)| (t, c))
            .collect();
        let mut corner_slot = vec![u32::MAX; 3 * update.file_faces.len()];
        for (t, f) in update.file_faces.iter().enumerate() {
            let prim = &self.primitives[self.primitive_of(t)];
            let Some(&b) = prim.accessor("NORMAL").and_then(|a| base.get(&a)) else {
                continue;
            };
            for c in (0..3).filter(|&c| !changed.contains(&(t, c))) {
                corner_slot[3 * t + c] = (b + f[c] - self.pools[prim.pool].first) as u32;
            }
        }
        let recomputed = recompute_normals(update, &corner_slot, &slots);
        let vertex_normals = update.result.vertex_normals();
        for (&a, &b) in &base {
            let pool = self.vertex_accessors()[&a].0;
            let count = self.pools[pool].count;
            let v = values.get_mut(&a).expect("every vertex accessor was read");
            for e in 0..count {
                if let Some(n) = recomputed.get(&(b + e)) {
                    v.data[3 * e..3 * e + 3].copy_from_slice(&[n.x, n.y, n.z]);
                    v.changed = true;
                }
            }
            for (k, appended) in plan.appended[pool].iter().enumerate() {
                let n = vertex_normals[appended.w]
                    .try_normalize(0.0)
                    .unwrap_or(Vec3::z());
                let e = count + k;
                v.data[3 * e..3 * e + 3].copy_from_slice(&[n.x, n.y, n.z]);
            }
        }
        Ok(())
    }

    /// `TANGENT` after the move ([`tangent_frames`]) for the elements around changed faces.
    fn recompute_tangents(
        &self,
        update: &Update,
        plan: &Plan,
        positions: &[Vec<Vec3>],
        values: &mut BTreeMap<usize, Values>,
    ) -> std::io::Result<()> {
        let dirty_result = dirty_vertices(update);
        let vertex_normals = update.result.vertex_normals();
        let accessors = self.vertex_accessors();
        for (&a, (pool, semantic)) in &accessors {
            if semantic != "TANGENT" || values[&a].dims != 4 {
                continue;
            }
            let users: Vec<usize> = (0..self.primitives.len())
                .filter(|&k| self.primitives[k].accessor("TANGENT") == Some(a))
                .collect();
            let first = &self.primitives[users[0]];
            let uv_semantic = format!("TEXCOORD_{}", first.tangent_uv);
            let n = positions[*pool].len();
            let Some(uvs) = first
                .accessor(&uv_semantic)
                .and_then(|u| values.get(&u))
                .filter(|u| u.dims == 2 && u.data.len() == 2 * n)
            else {
                continue;
            };
            let normals: Vec<Vec3> = match first.accessor("NORMAL").and_then(|x| values.get(&x)) {
                Some(v) if v.dims == 3 && v.data.len() == 3 * n => v
                    .data
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0], c[1], c[2]))
                    .collect(),
                _ => (0..n)
                    .map(|e| vertex_normals[self.result_vertex(update, plan, *pool, e)])
                    .collect(),
            };
            let triangles: Vec<[usize; 3]> = users
                .iter()
                .flat_map(|&k| {
                    plan.triangles[k]
                        .clone()
                        .unwrap_or_else(|| self.own_triangles(k, update.file_faces))
                })
                .collect();
            let dirty: Vec<bool> = (0..n)
                .map(|e| dirty_result[self.result_vertex(update, plan, *pool, e)])
                .collect();
            if !dirty.iter().any(|&d| d) {
                continue;
            }
            let old = &values[&a];
            let data = tangent_frames(
                &triangles,
                &positions[*pool],
                &uvs.data,
                &normals,
                old,
                &dirty,
            );
            let v = values.get_mut(&a).expect("every vertex accessor was read");
            v.data = data;
            v.changed = true;
        }
        Ok(())
    }
}

/// Result vertices around a changed face (a vertex moved, or the face is new).
fn dirty_vertices(update: &Update) -> Vec<bool> {
    let result = update.result;
    let old = update.file_faces.len();
    let mut dirty = vec![false; result.num_vertices()];
    for (i, f) in result.faces.iter().enumerate() {
        if i >= old || f.iter().any(|&v| update.moved(v)) {
            for &v in f {
                dirty[v] = true;
            }
        }
    }
    dirty
}

/// The JSON and binary chunk of the GLB being written.
struct Glb {
    json: Value,
    bin: Vec<u8>,
}

/// Bytes of one component of a glTF component type.
fn component_bytes(component: u64) -> usize {
    match component {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    }
}

/// Encode `v` as glTF component type `component`, normalised if asked.
fn encode(out: &mut Vec<u8>, v: f64, component: u64, normalized: bool) {
    let int = |max: f64, min: f64| {
        let x = if normalized { v * max } else { v };
        x.round().clamp(min, max)
    };
    match component {
        5120 => out.push(int(127.0, -127.0) as i8 as u8),
        5121 => out.push(int(255.0, 0.0) as u8),
        5122 => out.extend_from_slice(&(int(32767.0, -32767.0) as i16).to_le_bytes()),
        5123 => out.extend_from_slice(&(int(65535.0, 0.0) as u16).to_le_bytes()),
        5125 => out.extend_from_slice(&(int(u32::MAX as f64, 0.0) as u32).to_le_bytes()),
        _ => out.extend_from_slice(&(v as f32).to_le_bytes()),
    }
}

/// The raw (stored) value of `v` in `component`, for accessor bounds.
fn stored(v: f64, component: u64, normalized: bool) -> f64 {
    let mut b = Vec::new();
    encode(&mut b, v, component, normalized);
    match component {
        5120 => b[0] as i8 as f64,
        5121 => b[0] as f64,
        5122 => i16::from_le_bytes([b[0], b[1]]) as f64,
        5123 => u16::from_le_bytes([b[0], b[1]]) as f64,
        5125 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
    }
}

impl Glb {
    /// The document's JSON with every buffer merged into the binary chunk (buffer 0) and
    /// external images embedded.
    fn new(doc: &GltfDocument, warnings: &mut Vec<String>) -> Glb {
        let mut glb = Glb {
            json: doc.json.clone(),
            bin: Vec::new(),
        };
        let mut base = Vec::new();
        for b in &doc.buffers {
            base.push(glb.bin.len());
            glb.bin.extend_from_slice(b);
            glb.pad();
        }
        for view in glb.json["bufferViews"].as_array_mut().into_iter().flatten() {
            rebase(view, &base);
            if let Some(meshopt) = view
                .get_mut("extensions")
                .and_then(|e| e.get_mut("EXT_meshopt_compression"))
            {
                rebase(meshopt, &base);
            }
        }
        glb.embed_images(doc, warnings);
        glb
    }

    fn pad(&mut self) {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
    }

    /// Append `data` as a buffer view (element stride `stride` when set); its index.
    fn view(&mut self, data: &[u8], target: Option<u64>, stride: Option<usize>) -> usize {
        let offset = self.bin.len();
        self.bin.extend_from_slice(data);
        self.pad();
        let mut view = json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()});
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        if let Some(s) = stride {
            view["byteStride"] = json!(s);
        }
        push(&mut self.json, "bufferViews", view)
    }

    /// Embed every image with a relative file URI as a buffer view.
    fn embed_images(&mut self, doc: &GltfDocument, warnings: &mut Vec<String>) {
        let count = self.json["images"].as_array().map_or(0, Vec::len);
        for i in 0..count {
            let Some(uri) = self.json["images"][i]["uri"].as_str().map(str::to_string) else {
                continue;
            };
            if uri.starts_with("data:") {
                continue;
            }
            let path = doc.base.join(percent_decode(&uri));
            let lower = uri.to_ascii_lowercase();
            let mime = [
                (".png", "image/png"),
                (".jpg", "image/jpeg"),
                (".jpeg", "image/jpeg"),
                (".webp", "image/webp"),
                (".ktx2", "image/ktx2"),
            ]
            .iter()
            .find(|(ext, _)| lower.ends_with(ext))
            .map(|(_, m)| *m);
            match (std::fs::read(&path), mime) {
                (Ok(bytes), Some(mime)) => {
                    let view = self.view(&bytes, None, None);
                    let image = &mut self.json["images"][i];
                    image.as_object_mut().map(|o| o.remove("uri"));
                    image["bufferView"] = json!(view);
                    image["mimeType"] = json!(mime);
                }
                (read, _) => warnings.push(format!(
                    "image {i} '{}' is not embedded ({}); its URI is kept",
                    one_line(&uri),
                    match read {
                        Err(e) => format!("cannot read {}: {e}", path.display()),
                        Ok(_) => "unknown image type".into(),
                    }
                )),
            }
        }
    }

    /// Point accessor `a` at new data: `values` (`dims` per element), as `f32` when `float`
    /// (or when it was), else in its own component type; bounds recomputed when `bounds` or
    /// when it had them; sparse storage dropped.
    fn rewrite_accessor(
        &mut self,
        a: usize,
        values: &[f64],
        dims: usize,
        float: bool,
        bounds: bool,
    ) {
        let accessor = &self.json["accessors"][a];
        let mut component = accessor["componentType"].as_u64().unwrap_or(5126);
        let mut normalized = accessor["normalized"].as_bool().unwrap_or(false);
        if float {
            component = 5126;
            normalized = false;
        }
        let had_bounds = accessor.get("min").is_some() || accessor.get("max").is_some();
        let size = component_bytes(component) * dims;
        let stride = size.div_ceil(4) * 4;
        let count = values.len() / dims;
        let mut data = Vec::with_capacity(stride * count);
        let mut lo = vec![f64::INFINITY; dims];
        let mut hi = vec![f64::NEG_INFINITY; dims];
        for row in values.chunks_exact(dims) {
            for (k, &x) in row.iter().enumerate() {
                encode(&mut data, x, component, normalized);
                let s = stored(x, component, normalized);
                lo[k] = lo[k].min(s);
                hi[k] = hi[k].max(s);
            }
            data.resize(data.len() + stride - size, 0);
        }
        let view = self.view(&data, Some(34962), (stride != size).then_some(stride));
        let accessor = &mut self.json["accessors"][a];
        if let Some(o) = accessor.as_object_mut() {
            o.remove("sparse");
            o.remove("byteOffset");
            o.remove("min");
            o.remove("max");
        }
        accessor["bufferView"] = json!(view);
        accessor["count"] = json!(count);
        accessor["componentType"] = json!(component);
        accessor["normalized"] = json!(normalized);
        if !normalized {
            accessor.as_object_mut().map(|o| o.remove("normalized"));
        }
        if (bounds || had_bounds) && count > 0 {
            accessor["min"] = json!(lo);
            accessor["max"] = json!(hi);
        }
    }

    /// Give primitive `p` a new `TRIANGLES` index list.
    fn rewrite_indices(&mut self, p: &Primitive, triangles: &[[usize; 3]]) {
        let mut data = Vec::with_capacity(12 * triangles.len());
        for &v in triangles.iter().flatten() {
            data.extend_from_slice(&(v as u32).to_le_bytes());
        }
        let view = self.view(&data, Some(34963), None);
        let accessor = push(
            &mut self.json,
            "accessors",
            json!({"bufferView": view, "componentType": 5125, "count": 3 * triangles.len(),
                   "type": "SCALAR"}),
        );
        let primitive = &mut self.json["meshes"][p.mesh]["primitives"][p.index];
        primitive["indices"] = json!(accessor);
        primitive["mode"] = json!(4);
    }

    /// Write the GLB: the JSON chunk (space padded), then the binary chunk.
    fn finish(mut self, w: &mut dyn Write) -> std::io::Result<()> {
        if self.bin.is_empty() {
            self.json.as_object_mut().map(|o| o.remove("buffers"));
        } else {
            self.json["buffers"] = json!([{"byteLength": self.bin.len()}]);
        }
        let mut text = serde_json::to_vec(&self.json).map_err(std::io::Error::other)?;
        while text.len() % 4 != 0 {
            text.push(b' ');
        }
        let bin_chunk = if self.bin.is_empty() {
            0
        } else {
            8 + self.bin.len()
        };
        let total = 12 + 8 + text.len() + bin_chunk;
        let total = u32::try_from(total).map_err(|_| {
            std::io::Error::other(format!("{total} bytes exceed the 4 GiB limit of GLB"))
        })?;
        w.write_all(b"glTF")?;
        w.write_all(&2u32.to_le_bytes())?;
        w.write_all(&total.to_le_bytes())?;
        w.write_all(&(text.len() as u32).to_le_bytes())?;
        w.write_all(b"JSON")?;
        w.write_all(&text)?;
        if !self.bin.is_empty() {
            w.write_all(&(self.bin.len() as u32).to_le_bytes())?;
            w.write_all(b"BIN\0")?;
            w.write_all(&self.bin)?;
        }
        Ok(())
    }
}

/// Point a buffer view (or its meshopt extension) at buffer 0, offset by its buffer's base.
fn rebase(view: &mut Value, base: &[usize]) {
    let buffer = view["buffer"].as_u64().unwrap_or(0) as usize;
    let offset = view["byteOffset"].as_u64().unwrap_or(0) as usize;
    view["buffer"] = json!(0);
    view["byteOffset"] = json!(offset + base.get(buffer).copied().unwrap_or(0));
}

/// Append `value` to the top-level array `key`; its index.
fn push(json: &mut Value, key: &str, value: Value) -> usize {
    if !json[key].is_array() {
        json[key] = json!([]);
    }
    let array = json[key].as_array_mut().expect("just made an array");
    array.push(value);
    array.len() - 1
}

impl GltfDocument {
    /// The scene of `result` (this document's mesh after fairing or filling) flattened:
    /// every instance of every mesh with its node transform, as the flattened reader reads
    /// the file; meshes not faired at their own positions.
    pub(crate) fn flatten(&self, result: &TriMesh, old_faces: usize) -> TriMesh {
        let patches = fill_patches(result, old_faces);
        let patch_primitive = self.patch_primitives(&patches);
        let mut faces_of_mesh: HashMap<usize, Vec<usize>> = HashMap::new();
        for p in &self.primitives {
            faces_of_mesh
                .entry(p.mesh)
                .or_default()
                .extend(p.first_face..p.first_face + p.num_faces);
        }
        for (patch, &prim) in patches.iter().zip(&patch_primitive) {
            faces_of_mesh
                .entry(self.primitives[prim].mesh)
                .or_default()
                .extend(&patch.faces);
        }
        let mut out = TriMesh::default();
        for (mesh, matrix) in &self.instances {
            let flip = matrix.fixed_view::<3, 3>(0, 0).determinant() < 0.0;
            let transform = |p: &Vec3| {
                let q = matrix.transform_point(&nalgebra::Point3::new(p.x, p.y, p.z));
                Vec3::new(q.x, q.y, q.z)
            };
            if let Some(part) = self.statics.get(mesh) {
                let first = out.positions.len();
                out.positions.extend(part.positions.iter().map(transform));
                out.faces.extend(part.faces.iter().map(|f| {
                    let f = f.map(|v| v + first);
                    if flip {
                        [f[0], f[2], f[1]]
                    } else {
                        f
                    }
                }));
            }
            let Some(faces) = faces_of_mesh.get(mesh) else {
                continue;
            };
            let mut index: HashMap<usize, usize> = HashMap::new();
            for &i in faces {
                let f = result.faces[i].map(|w| {
                    *index.entry(w).or_insert_with(|| {
                        out.positions.push(transform(&result.positions[w]));
                        out.positions.len() - 1
                    })
                });
                out.faces.push(if flip { [f[0], f[2], f[1]] } else { f });
            }
        }
        if out.faces.is_empty() {
            return result.clone();
        }
        out
    }
}
