//! glTF/GLB documents (issue 11, item 3): scenes, nodes, materials, textures, images,
//! samplers, cameras, extensions and extras survive fairing, hole filling and conversion to
//! GLB; positions go back into their accessors with min/max; normals and tangents are
//! recomputed; each mesh is faired once in its own frame; morph-targeted meshes are kept
//! and named in a warning. Every GLB written is checked by the Khronos glTF validator
//! (`gltf-validator` from npm, found in `target/gltf-validator` or `$FAIR_GLTF_VALIDATOR`;
//! skipped with a note when node or the package is missing).

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "support/run_in.rs"]
mod run_in;
use run_in::fair;

/// The folder holding the `gltf-validator` package, if installed.
fn validator_package() -> Option<PathBuf> {
    let candidates = [
        std::env::var("FAIR_GLTF_VALIDATOR").ok().map(PathBuf::from),
        Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("target/gltf-validator")),
    ];
    candidates
        .into_iter()
        .flatten()
        .find(|p| p.join("node_modules/gltf-validator/package.json").exists())
}

/// Errors the Khronos validator reports for `file` (`None`, with a note, when it is not
/// installed). Warnings and infos are printed, not counted.
fn validator_errors(file: &Path) -> Option<usize> {
    let Some(package) = validator_package() else {
        eprintln!(
            "note: gltf-validator not installed (npm install --prefix target/gltf-validator \
             gltf-validator); validation of {} skipped",
            file.display()
        );
        return None;
    };
    let script = "const v = require('gltf-validator'); const fs = require('fs');\n\
        v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[1])))\n\
        .then(r => { for (const m of r.issues.messages) console.error(m.severity, m.code, m.pointer || '', m.message);\n\
        console.log(r.issues.numErrors); })\n\
        .catch(e => { console.error(e); process.exit(3); });";
    let out = Command::new("node")
        .current_dir(&package)
        .env("NODE_PATH", package.join("node_modules"))
        .args(["-e", script, &file.display().to_string()])
        .output();
    let Ok(out) = out else {
        eprintln!("note: node not available; validation skipped");
        return None;
    };
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "validator failed: {err}");
    eprintln!("validator on {}:\n{err}", file.display());
    let errors: usize = String::from_utf8_lossy(&out.stdout).trim().parse().unwrap();
    // Severity 0 is an error; show them in the assertion message.
    let listed: Vec<&str> = err.lines().filter(|l| l.starts_with("0 ")).collect();
    assert_eq!(errors, listed.len(), "{err}");
    if errors > 0 {
        eprintln!("{}", listed.join("\n"));
    }
    Some(errors)
}

fn assert_valid(file: &Path) {
    if let Some(errors) = validator_errors(file) {
        assert_eq!(
            errors,
            0,
            "the validator reports errors in {}",
            file.display()
        );
    }
}

/// A GLB or glTF being built: JSON and binary data.
struct Builder {
    json: Value,
    bin: Vec<u8>,
}

impl Builder {
    fn push(&mut self, key: &str, value: Value) -> usize {
        if !self.json[key].is_array() {
            self.json[key] = json!([]);
        }
        let a = self.json[key].as_array_mut().unwrap();
        a.push(value);
        a.len() - 1
    }

    fn view(&mut self, bytes: &[u8], target: Option<u64>) -> usize {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let mut v = json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.push("bufferViews", v)
    }

    /// An f32 accessor of `dims` components (`bounds`: with min/max).
    fn floats(&mut self, values: &[f64], dims: usize, bounds: bool) -> usize {
        let mut bytes = Vec::new();
        let mut lo = vec![f32::INFINITY; dims];
        let mut hi = vec![f32::NEG_INFINITY; dims];
        for row in values.chunks(dims) {
            for (k, &x) in row.iter().enumerate() {
                let x = x as f32;
                bytes.extend_from_slice(&x.to_le_bytes());
                lo[k] = lo[k].min(x);
                hi[k] = hi[k].max(x);
            }
        }
        let view = self.view(&bytes, Some(34962));
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][dims - 1];
        let mut a = json!({"bufferView": view, "componentType": 5126,
                           "count": values.len() / dims, "type": kind});
        if bounds {
            a["min"] = json!(lo);
            a["max"] = json!(hi);
        }
        self.push("accessors", a)
    }

    /// An unsigned short SCALAR vertex accessor (not normalised), its elements 4 bytes apart
    /// (vertex attribute elements must be aligned to 4 bytes).
    fn ushorts(&mut self, values: &[u16]) -> usize {
        let bytes: Vec<u8> = values
            .iter()
            .flat_map(|v| [v.to_le_bytes(), [0, 0]].concat())
            .collect();
        let view = self.view(&bytes, Some(34962));
        self.json["bufferViews"][view]["byteStride"] = json!(4);
        self.push(
            "accessors",
            json!({"bufferView": view, "componentType": 5123, "count": values.len(),
                   "type": "SCALAR"}),
        )
    }

    fn indices(&mut self, faces: &[[usize; 3]]) -> usize {
        let bytes: Vec<u8> = faces
            .iter()
            .flatten()
            .flat_map(|&v| (v as u32).to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(34963));
        self.push(
            "accessors",
            json!({"bufferView": view, "componentType": 5125, "count": 3 * faces.len(),
                   "type": "SCALAR"}),
        )
    }

    fn glb(&self) -> Vec<u8> {
        let mut json = self.json.clone();
        json["buffers"] = json!([{"byteLength": self.bin.len()}]);
        let mut text = serde_json::to_vec(&json).unwrap();
        while text.len() % 4 != 0 {
            text.push(b' ');
        }
        let mut out = b"glTF".to_vec();
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&((28 + text.len() + self.bin.len()) as u32).to_le_bytes());
        out.extend_from_slice(&(text.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&text);
        out.extend_from_slice(&(self.bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&self.bin);
        out
    }
}

/// A 4×4 RGB PNG.
fn png() -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, 4, 4);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().unwrap();
    let data: Vec<u8> = (0..48).map(|k| (k * 5) as u8).collect();
    writer.write_image_data(&data).unwrap();
    writer.finish().unwrap();
    out
}

const SEGMENTS: usize = 24;
const RINGS: usize = 12;

type Sphere = (Vec<[f64; 3]>, Vec<[f64; 2]>, Vec<[usize; 3]>);

/// A noisy UV sphere with a split seam (column `SEGMENTS` is a copy of column 0 with
/// u = 1): positions, UVs, triangles. `hole: Some(s)`: the six faces around ring 6,
/// segment `s` are left out (for `s = 0` those of both seam copies).
fn sphere(hole: Option<usize>) -> Sphere {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    let id = |r: usize, s: usize| -> usize {
        match r {
            0 => 0,
            r if r == RINGS => 1 + (RINGS - 1) * (SEGMENTS + 1),
            r => 1 + (r - 1) * (SEGMENTS + 1) + s,
        }
    };
    let point = |r: usize, s: usize| {
        let (th, ph) = (
            std::f64::consts::PI * r as f64 / RINGS as f64,
            2.0 * std::f64::consts::PI * (s % SEGMENTS) as f64 / SEGMENTS as f64,
        );
        let k = r * 31 + s % SEGMENTS;
        let rho = 1.0 + 0.04 * (((k * 7919) % 101) as f64 / 100.0 - 0.5);
        [
            rho * th.sin() * ph.cos(),
            rho * th.sin() * ph.sin(),
            rho * th.cos(),
        ]
    };
    positions.push(point(0, 0));
    uvs.push([0.5, 0.0]);
    for r in 1..RINGS {
        for s in 0..=SEGMENTS {
            positions.push(point(r, s));
            uvs.push([s as f64 / SEGMENTS as f64, r as f64 / RINGS as f64]);
        }
    }
    positions.push(point(RINGS, 0));
    uvs.push([0.5, 1.0]);
    let centres = match hole {
        Some(0) => vec![id(6, 0), id(6, SEGMENTS)],
        Some(s) => vec![id(6, s)],
        None => Vec::new(),
    };
    let mut faces = Vec::new();
    for r in 0..RINGS {
        for s in 0..SEGMENTS {
            let (a, b, c, d) = (id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s + 1));
            let mut add = |f: [usize; 3]| {
                if !f.iter().any(|v| centres.contains(v)) {
                    faces.push(f);
                }
            };
            if r != 0 {
                add([a, b, d]);
            }
            if r != RINGS - 1 {
                add([b, c, d]);
            }
        }
    }
    (positions, uvs, faces)
}

/// Unit normals of `positions` (the sphere's centre is the origin) and the tangents along
/// increasing longitude (w = 1).
fn sphere_frames(positions: &[[f64; 3]]) -> (Vec<f64>, Vec<f64>) {
    let mut normals = Vec::new();
    let mut tangents = Vec::new();
    for p in positions {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        normals.extend([p[0] / n, p[1] / n, p[2] / n]);
        let t = (p[0] * p[0] + p[1] * p[1]).sqrt();
        if t > 1e-9 {
            tangents.extend([-p[1] / t, p[0] / t, 0.0, 1.0]);
        } else {
            tangents.extend([1.0, 0.0, 0.0, 1.0]);
        }
    }
    (normals, tangents)
}

/// The textured two-node scene: a sphere mesh (POSITION, NORMAL, TANGENT, TEXCOORD_0, a PBR
/// material with an embedded PNG; its faces in two primitives with two materials) instanced
/// by two nodes, a flat-shaded box with a child holding a morph-targeted quad, and a camera
/// node; extras and an extension. `external`: buffer and image as files beside a `.gltf`.
fn scene(hole: Option<usize>) -> Builder {
    let mut b = Builder {
        json: json!({
            "asset": {"version": "2.0", "generator": "fair test"},
            "extras": {"author": "test", "tags": [1, 2]},
            "extensionsUsed": ["KHR_materials_emissive_strength"],
            "scene": 0,
        }),
        bin: Vec::new(),
    };
    let (positions, uvs, faces) = sphere(hole);
    let flat: Vec<f64> = positions.iter().flatten().copied().collect();
    let (normals, tangents) = sphere_frames(&positions);
    let uv: Vec<f64> = uvs.iter().flatten().copied().collect();
    let pos = b.floats(&flat, 3, true);
    let nrm = b.floats(&normals, 3, false);
    let tan = b.floats(&tangents, 4, false);
    let tex = b.floats(&uv, 2, false);
    let half = faces.len() / 2;
    let first = b.indices(&faces[..half]);
    let second = b.indices(&faces[half..]);
    let image_view = b.view(&png(), None);
    b.push(
        "images",
        json!({"bufferView": image_view, "mimeType": "image/png", "name": "skin"}),
    );
    b.push(
        "samplers",
        json!({"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 33648}),
    );
    b.push(
        "textures",
        json!({"sampler": 0, "source": 0, "name": "skin"}),
    );
    b.push(
        "materials",
        json!({"name": "skin", "pbrMetallicRoughness": {
                   "baseColorTexture": {"index": 0}, "metallicFactor": 0.1,
                   "roughnessFactor": 0.8},
               "normalTexture": {"index": 0, "scale": 0.5},
               "emissiveFactor": [0.1, 0.0, 0.0],
               "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2.0}},
               "extras": {"shader": "custom"}}),
    );
    b.push(
        "materials",
        json!({"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0]}}),
    );
    let attributes = json!({"POSITION": pos, "NORMAL": nrm, "TANGENT": tan, "TEXCOORD_0": tex});
    b.push(
        "meshes",
        json!({"name": "sphere", "primitives": [
                  {"attributes": attributes, "indices": first, "material": 0},
                  {"attributes": attributes, "indices": second, "material": 1}],
               "extras": {"lod": 0}}),
    );
    // The box: 24 vertices, one normal per face.
    let mut box_positions = Vec::new();
    let mut box_normals = Vec::new();
    let mut box_faces = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let base = box_positions.len() / 3;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for (a, c) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign * 0.5;
                p[u] = a * 0.5;
                p[v] = c * 0.5;
                box_positions.extend(p);
                let mut n = [0.0; 3];
                n[axis] = sign;
                box_normals.extend(n);
            }
            let quad = if sign > 0.0 {
                [[0, 1, 2], [0, 2, 3]]
            } else {
                [[0, 2, 1], [0, 3, 2]]
            };
            box_faces.extend(quad.map(|f| f.map(|k| base + k)));
        }
    }
    let bp = b.floats(&box_positions, 3, true);
    let bn = b.floats(&box_normals, 3, false);
    let bi = b.indices(&box_faces);
    b.push(
        "meshes",
        json!({"name": "box", "primitives": [{"attributes": {"POSITION": bp, "NORMAL": bn},
                                              "indices": bi}]}),
    );
    let quad = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let qp = b.floats(&quad, 3, true);
    let delta = [0.0, 0.0, 0.1, 0.0, 0.0, 0.2, 0.0, 0.0, 0.3, 0.0, 0.0, 0.4];
    let qd = b.floats(&delta, 3, true);
    let qi = b.indices(&[[0, 1, 2], [0, 2, 3]]);
    b.push(
        "meshes",
        json!({"name": "wave", "weights": [0.5], "primitives": [
                  {"attributes": {"POSITION": qp}, "indices": qi,
                   "targets": [{"POSITION": qd}]}]}),
    );
    // A skinned tetrahedron: one joint, every vertex fully bound to it.
    let tet = [0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.3];
    let tp = b.floats(&tet, 3, true);
    let ti = b.indices(&[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]);
    let joints_view = b.view(&[0u8; 16], Some(34962));
    let tj = b.push(
        "accessors",
        json!({"bufferView": joints_view, "componentType": 5121, "count": 4, "type": "VEC4"}),
    );
    let tw = b.floats(&[1.0, 0.0, 0.0, 0.0].repeat(4), 4, false);
    let identity = [
        1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let inverse_bind_view = b.view(
        &identity
            .iter()
            .flat_map(|&x: &f64| (x as f32).to_le_bytes())
            .collect::<Vec<u8>>(),
        None,
    );
    let ib = b.push(
        "accessors",
        json!({"bufferView": inverse_bind_view, "componentType": 5126, "count": 1,
               "type": "MAT4"}),
    );
    b.push(
        "meshes",
        json!({"name": "arm", "primitives": [{"attributes": {"POSITION": tp, "JOINTS_0": tj,
                                                              "WEIGHTS_0": tw},
                                              "indices": ti}]}),
    );
    b.push("skins", json!({"joints": [6], "inverseBindMatrices": ib}));
    b.push(
        "cameras",
        json!({"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01,
                                                       "aspectRatio": 1.5}}),
    );
    for node in [
        json!({"name": "sphere A", "mesh": 0, "translation": [3.0, 0.0, 0.0],
               "scale": [2.0, 2.0, 2.0], "extras": {"pick": true}}),
        json!({"name": "sphere B", "mesh": 0, "rotation": [0.0, 0.0, 0.38268343, 0.9238795]}),
        json!({"name": "box", "mesh": 1, "translation": [0.0, -3.0, 0.0], "children": [3]}),
        json!({"name": "wave", "mesh": 2, "translation": [0.0, 1.0, 0.0]}),
        json!({"name": "eye", "camera": 0, "translation": [0.0, 0.0, 10.0]}),
        json!({"name": "arm", "mesh": 3, "skin": 0}),
        json!({"name": "bone", "translation": [0.0, 0.0, 1.0]}),
    ] {
        b.push("nodes", node);
    }
    b.push(
        "scenes",
        json!({"name": "main", "nodes": [0, 1, 2, 4, 5, 6]}),
    );
    b
}

/// JSON and binary chunk of a GLB.
fn read_glb(path: &Path) -> (Value, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    let word = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let json: Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin = if bytes.len() > 20 + json_len {
        let n = word(20 + json_len);
        bytes[28 + json_len..28 + json_len + n].to_vec()
    } else {
        Vec::new()
    };
    (json, bin)
}

/// The f32 values of accessor `a` (tightly packed or with a stride).
fn floats(json: &Value, bin: &[u8], a: usize) -> Vec<f64> {
    let acc = &json["accessors"][a];
    assert_eq!(acc["componentType"], 5126, "accessor {a} is not f32: {acc}");
    let dims = match acc["type"].as_str().unwrap() {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        _ => 4,
    };
    let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    let stride = view["byteStride"].as_u64().unwrap_or(4 * dims as u64) as usize;
    let mut out = Vec::new();
    for e in 0..acc["count"].as_u64().unwrap() as usize {
        for k in 0..dims {
            let o = start + e * stride + 4 * k;
            out.push(f32::from_le_bytes(bin[o..o + 4].try_into().unwrap()) as f64);
        }
    }
    out
}

/// The u32/u16 values of index accessor `a`.
fn indices(json: &Value, bin: &[u8], a: usize) -> Vec<usize> {
    let acc = &json["accessors"][a];
    let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    let size = if acc["componentType"] == 5125 { 4 } else { 2 };
    (0..acc["count"].as_u64().unwrap() as usize)
        .map(|k| {
            let o = start + size * k;
            if size == 4 {
                u32::from_le_bytes(bin[o..o + 4].try_into().unwrap()) as usize
            } else {
                u16::from_le_bytes(bin[o..o + 2].try_into().unwrap()) as usize
            }
        })
        .collect()
}

fn attribute(json: &Value, mesh: usize, prim: usize, semantic: &str) -> usize {
    json["meshes"][mesh]["primitives"][prim]["attributes"][semantic]
        .as_u64()
        .unwrap() as usize
}

/// The accessor's min/max are exactly the bounds of its (f32) values.
fn assert_bounds(json: &Value, bin: &[u8], a: usize) {
    let values = floats(json, bin, a);
    let acc = &json["accessors"][a];
    for k in 0..3 {
        let column = values.iter().skip(k).step_by(3);
        let lo = column.clone().copied().fold(f64::INFINITY, f64::min);
        let hi = column.copied().fold(f64::NEG_INFINITY, f64::max);
        // Compared as f32: the values are f32, and serde_json's default parser may miss the
        // last bit of an f64.
        assert_eq!(
            acc["min"][k].as_f64().unwrap() as f32,
            lo as f32,
            "min of accessor {a}"
        );
        assert_eq!(
            acc["max"][k].as_f64().unwrap() as f32,
            hi as f32,
            "max of accessor {a}"
        );
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Fairing a GLB scene keeps every object besides the data it rewrites; the sphere mesh is
/// faired once for both its nodes, in its own frame (as the same sphere alone), its seam
/// copies stay together, its normals and tangents are recomputed; the box keeps flat
/// normals per face; the morph-targeted quad is kept bit for bit with a warning.
#[test]
fn glb_scene_survives_fairing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("scene.glb"), scene(None).glb()).unwrap();
    assert_valid(&d.join("scene.glb"));
    let out = fair(d, &["scene.glb", "-o", "out.glb"]);
    let warnings = String::from_utf8_lossy(&out.stderr);
    for kept in [
        "mesh 2 'wave' is morph-targeted: kept as it is, not faired",
        "mesh 3 'arm' is skinned: kept as it is, not faired",
    ] {
        assert!(warnings.contains(kept), "{kept} missing in: {warnings}");
    }
    assert!(!warnings.contains("not kept"), "{warnings}");
    assert_valid(&d.join("out.glb"));
    let (before, bin_before) = read_glb(&d.join("scene.glb"));
    let (after, bin) = read_glb(&d.join("out.glb"));
    for key in [
        "asset",
        "extras",
        "extensionsUsed",
        "scene",
        "scenes",
        "nodes",
        "meshes",
        "materials",
        "textures",
        "images",
        "samplers",
        "cameras",
        "skins",
    ] {
        assert_eq!(before[key], after[key], "{key} changed");
    }
    assert_eq!(after["buffers"].as_array().unwrap().len(), 1);
    // The image's bytes are kept.
    let image = |json: &Value, bin: &[u8]| {
        let v = &json["bufferViews"][json["images"][0]["bufferView"].as_u64().unwrap() as usize];
        let o = v["byteOffset"].as_u64().unwrap() as usize;
        bin[o..o + v["byteLength"].as_u64().unwrap() as usize].to_vec()
    };
    assert_eq!(image(&before, &bin_before), image(&after, &bin));

    // The sphere moved, with exact bounds, seam copies together, unit normals, unit
    // tangents orthogonal to them with w = 1.
    let pos = attribute(&after, 0, 0, "POSITION");
    let p = floats(&after, &bin, pos);
    let p0 = floats(&before, &bin_before, pos);
    let moved = p
        .chunks(3)
        .zip(p0.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(moved > p.len() / 6, "only {moved} sphere vertices moved");
    assert_bounds(&after, &bin, pos);
    for r in 1..RINGS {
        let row = 1 + (r - 1) * (SEGMENTS + 1);
        assert_eq!(
            p[3 * row..3 * row + 3],
            p[3 * (row + SEGMENTS)..3 * (row + SEGMENTS) + 3],
            "seam copy of ring {r}"
        );
    }
    let n = floats(&after, &bin, attribute(&after, 0, 0, "NORMAL"));
    let t = floats(&after, &bin, attribute(&after, 0, 0, "TANGENT"));
    assert_ne!(
        n,
        floats(&before, &bin_before, attribute(&before, 0, 0, "NORMAL"))
    );
    for (nv, tv) in n.chunks(3).zip(t.chunks(4)) {
        assert!((norm(nv) - 1.0).abs() < 1e-6, "normal {nv:?}");
        assert!((norm(&tv[..3]) - 1.0).abs() < 1e-6, "tangent {tv:?}");
        let dot: f64 = nv.iter().zip(tv).map(|(a, b)| a * b).sum();
        assert!(dot.abs() < 1e-5, "tangent {tv:?} not orthogonal to {nv:?}");
        assert_eq!(tv[3], 1.0);
    }
    // Tangents still follow increasing longitude (u) away from the poles.
    for (k, (q, tv)) in p.chunks(3).zip(t.chunks(4)).enumerate() {
        let along = [-q[1], q[0], 0.0];
        if norm(&along) > 0.3 {
            let dot: f64 = along.iter().zip(tv).map(|(a, b)| a * b).sum::<f64>() / norm(&along);
            assert!(dot > 0.9, "tangent {k} {tv:?} does not follow u");
        }
    }

    // Faired once, in its own frame: the same meshes under one untransformed node each
    // fair to bitwise the same positions (the node transforms and the instancing play no
    // part).
    let mut plain = scene(None);
    for node in plain.json["nodes"].as_array_mut().unwrap() {
        let node = node.as_object_mut().unwrap();
        for key in ["translation", "rotation", "scale", "children"] {
            node.remove(key);
        }
    }
    plain.json["scenes"] = json!([{"nodes": [0, 1, 2, 3, 4, 5, 6]}]);
    std::fs::write(d.join("plain.glb"), plain.glb()).unwrap();
    fair(d, &["plain.glb", "-o", "plain_out.glb"]);
    let (pj, pb) = read_glb(&d.join("plain_out.glb"));
    assert_eq!(floats(&pj, &pb, attribute(&pj, 0, 0, "POSITION")), p);

    // The box: faired (its corners move), and it keeps its hard edges: each corner's normal
    // is that of the faces using that copy (a corner used by one triangle of its side gets
    // that triangle's normal), and the three copies of a cube corner differ.
    let bp = floats(&after, &bin, attribute(&after, 1, 0, "POSITION"));
    assert_ne!(
        bp,
        floats(&before, &bin_before, attribute(&before, 1, 0, "POSITION"))
    );
    let bn = floats(&after, &bin, attribute(&after, 1, 0, "NORMAL"));
    let bi = indices(
        &after,
        &bin,
        after["meshes"][1]["primitives"][0]["indices"]
            .as_u64()
            .unwrap() as usize,
    );
    let at = |v: usize| [bp[3 * v], bp[3 * v + 1], bp[3 * v + 2]];
    for side in bi.chunks(6) {
        let (first, second) = (&side[..3], &side[3..]);
        for (tri, other) in [(first, second), (second, first)] {
            let only = *tri.iter().find(|v| !other.contains(v)).unwrap();
            let [a, b, c] = [at(tri[0]), at(tri[1]), at(tri[2])];
            let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let cross = [
                e1[1] * e2[2] - e1[2] * e2[1],
                e1[2] * e2[0] - e1[0] * e2[2],
                e1[0] * e2[1] - e1[1] * e2[0],
            ];
            let len = norm(&cross);
            for k in 0..3 {
                assert!(
                    (bn[3 * only + k] - cross[k] / len).abs() < 1e-5,
                    "box corner {only}"
                );
            }
        }
    }
    let corner_copies: Vec<usize> = (0..24)
        .filter(|&v| at(v).iter().all(|&x| x > 0.0))
        .collect();
    assert_eq!(corner_copies.len(), 3);
    for (i, &u) in corner_copies.iter().enumerate() {
        for &v in &corner_copies[i + 1..] {
            let dot: f64 = (0..3).map(|k| bn[3 * u + k] * bn[3 * v + k]).sum();
            assert!(dot < 0.9, "box corner copies {u} and {v} share a normal");
        }
    }
    // The morph-targeted quad and the skinned tetrahedron are untouched.
    for mesh in [2, 3] {
        let q = attribute(&after, mesh, 0, "POSITION");
        assert_eq!(floats(&after, &bin, q), floats(&before, &bin_before, q));
        assert_eq!(after["accessors"][q], before["accessors"][q]);
    }
}

/// `--fill-holes` on the sphere: the hole's new faces go into its primitive (the majority
/// of the loop), as a TRIANGLES list; the new vertices' UVs are interpolated inside the
/// loop's range; the other primitive keeps its triangles; the result is closed.
#[test]
fn glb_hole_filling_goes_into_the_loop_primitive() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("holed.glb"), scene(Some(5)).glb()).unwrap();
    assert_valid(&d.join("holed.glb"));
    fair(d, &["holed.glb", "-o", "filled.glb", "--fill-holes"]);
    assert_valid(&d.join("filled.glb"));
    let (before, bin_before) = read_glb(&d.join("holed.glb"));
    let (after, bin) = read_glb(&d.join("filled.glb"));
    let count = |json: &Value, p: usize| {
        let a = json["meshes"][0]["primitives"][p]["indices"]
            .as_u64()
            .unwrap() as usize;
        json["accessors"][a]["count"].as_u64().unwrap() as usize
    };
    assert!(
        count(&after, 0) > count(&before, 0),
        "no faces added to primitive 0"
    );
    assert_eq!(count(&after, 1), count(&before, 1));
    assert_eq!(after["meshes"][0]["primitives"][0]["mode"], 4);
    let second = |json: &Value, bin: &[u8]| {
        let a = json["meshes"][0]["primitives"][1]["indices"]
            .as_u64()
            .unwrap() as usize;
        indices(json, bin, a)
    };
    assert_eq!(second(&after, &bin), second(&before, &bin_before));
    let pos = attribute(&after, 0, 0, "POSITION");
    assert_bounds(&after, &bin, pos);
    let n_before = before["accessors"][pos]["count"].as_u64().unwrap() as usize;
    let n_after = after["accessors"][pos]["count"].as_u64().unwrap() as usize;
    assert!(n_after > n_before, "no vertices added");
    for semantic in ["NORMAL", "TANGENT", "TEXCOORD_0"] {
        let a = attribute(&after, 0, 0, semantic);
        assert_eq!(
            after["accessors"][a]["count"].as_u64().unwrap() as usize,
            n_after
        );
    }
    // The loop around ring 6, segment 5 spans u in [4/24, 6/24], v in [5/12, 7/12].
    let uv = floats(&after, &bin, attribute(&after, 0, 0, "TEXCOORD_0"));
    for k in n_before..n_after {
        let (u, v) = (uv[2 * k], uv[2 * k + 1]);
        assert!(
            (4.0 / 24.0 - 1e-6..=6.0 / 24.0 + 1e-6).contains(&u)
                && (5.0 / 12.0 - 1e-6..=7.0 / 12.0 + 1e-6).contains(&v),
            "new vertex {k} has UV ({u}, {v}) outside the loop's range"
        );
    }
    let n = floats(&after, &bin, attribute(&after, 0, 0, "NORMAL"));
    for k in n_before..n_after {
        assert!((norm(&n[3 * k..3 * k + 3]) - 1.0).abs() < 1e-6);
    }
    let info = fair(d, &["info", "filled.glb", "--json"]);
    let info: Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["boundary_loops"], 0, "{info}");
}

/// A `.gltf` with its buffer and image in files beside it is written as one GLB with both
/// embedded (no URI left), the image's bytes unchanged.
#[test]
fn gltf_with_external_files_is_written_embedded() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut b = scene(None);
    std::fs::write(d.join("skin.png"), png()).unwrap();
    b.json["images"][0] = json!({"uri": "skin.png", "name": "skin"});
    let mut json = b.json.clone();
    json["buffers"] = json!([{"byteLength": b.bin.len(), "uri": "scene.bin"}]);
    std::fs::write(d.join("scene.bin"), &b.bin).unwrap();
    std::fs::write(
        d.join("scene.gltf"),
        serde_json::to_vec_pretty(&json).unwrap(),
    )
    .unwrap();
    fair(d, &["convert", "scene.gltf", "-o", "out.glb"]);
    assert_valid(&d.join("out.glb"));
    let (after, bin) = read_glb(&d.join("out.glb"));
    let text = serde_json::to_string(&after).unwrap();
    assert!(!text.contains("\"uri\""), "a URI is left: {text}");
    let view = &after["bufferViews"][after["images"][0]["bufferView"].as_u64().unwrap() as usize];
    let o = view["byteOffset"].as_u64().unwrap() as usize;
    assert_eq!(
        bin[o..o + view["byteLength"].as_u64().unwrap() as usize],
        png()
    );
    assert_eq!(after["images"][0]["mimeType"], "image/png");
    // Convert does not move anything: the positions are the file's.
    let pos = attribute(&after, 0, 0, "POSITION");
    assert_eq!(floats(&after, &bin, pos), floats(&json, &b.bin, pos));
    for key in ["nodes", "meshes", "materials", "cameras", "extras"] {
        assert_eq!(after[key], json[key], "{key} changed");
    }
}

/// Converting the scene to OBJ writes every instance with its node transform (as the
/// flattened reader reads it) and names what OBJ cannot keep.
#[test]
fn gltf_to_obj_flattens_and_warns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("scene.glb"), scene(None).glb()).unwrap();
    let out = fair(d, &["scene.glb", "-o", "flat.obj"]);
    let e = String::from_utf8_lossy(&out.stderr);
    for what in [
        "material(s)",
        "camera(s)",
        "node(s)",
        "NORMAL",
        "TEXCOORD_0",
        "skin(s)",
    ] {
        assert!(e.contains(what), "{what} missing in: {e}");
    }
    let text = std::fs::read_to_string(d.join("flat.obj")).unwrap();
    let xs: Vec<f64> = text
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap())
        .collect();
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Sphere A: translated by 3 and scaled by 2 (radius about 1 after fairing).
    assert!(hi > 4.0 && hi < 5.2, "max x {hi}");
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    let (_, _, sphere_faces) = sphere(None);
    // Two sphere instances and the box; the morph-targeted and skinned meshes are kept
    // unfaired at their own positions.
    assert_eq!(faces, 2 * sphere_faces.len() + 12 + 2 + 4);
}

/// A hole whose loop crosses the UV seam: filled and closed, the validator still reports
/// no error, and the command warns that the new vertices copy the loop's UVs.
#[test]
fn glb_hole_across_the_seam_warns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("seam.glb"), scene(Some(0)).glb()).unwrap();
    let out = fair(d, &["seam.glb", "-o", "filled.glb", "--fill-holes"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("crosses a seam of TEXCOORD_0"), "{e}");
    assert!(!e.contains("seam of NORMAL"), "{e}");
    assert_valid(&d.join("filled.glb"));
    let info = fair(d, &["info", "filled.glb", "--json"]);
    let info: Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["boundary_loops"], 0, "{info}");
}

/// A box whose six sides are six primitives, each with its own `POSITION` accessor and no
/// other attribute: their exact copies weld (the primitive seams are no boundary), into a
/// closed mesh of 8 vertices; the written GLB is valid.
#[test]
fn primitives_of_one_mesh_weld_across_accessors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut b = Builder {
        json: json!({"asset": {"version": "2.0"}, "scene": 0,
                     "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}]}),
        bin: Vec::new(),
    };
    let mut primitives = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut side = Vec::new();
            for (a, c) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0; 3];
                p[axis] = sign * 0.5;
                p[u] = a * 0.5;
                p[v] = c * 0.5;
                side.extend(p);
            }
            let pos = b.floats(&side, 3, true);
            let quad = if sign > 0.0 {
                [[0, 1, 2], [0, 2, 3]]
            } else {
                [[0, 2, 1], [0, 3, 2]]
            };
            let indices = b.indices(&quad);
            primitives.push(json!({"attributes": {"POSITION": pos}, "indices": indices}));
        }
    }
    b.json["meshes"] = json!([{"primitives": primitives}]);
    std::fs::write(d.join("sides.glb"), b.glb()).unwrap();
    let info = fair(d, &["info", "sides.glb", "--json"]);
    let info: Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["vertices"], 8, "{info}");
    assert_eq!(info["closed"], true, "{info}");
    fair(d, &["sides.glb", "-o", "out.glb", "--method", "implicit"]);
    assert_valid(&d.join("out.glb"));
    let (after, bin) = read_glb(&d.join("out.glb"));
    // Every copy of a cube corner was written with the same new position.
    let mut corners: Vec<Vec<f64>> = Vec::new();
    for p in 0..6 {
        corners.extend(
            floats(&after, &bin, attribute(&after, 0, p, "POSITION"))
                .chunks(3)
                .map(<[f64]>::to_vec),
        );
    }
    corners.sort_by(|a, b| a.partial_cmp(b).unwrap());
    corners.dedup();
    assert_eq!(corners.len(), 8, "{corners:?}");
    assert!(
        corners.iter().all(|c| c.iter().all(|x| x.abs() != 0.5)),
        "{corners:?}"
    );
}

/// An attribute with fewer elements than `POSITION` is a clear error (exit code 2), not a
/// panic while writing.
#[test]
fn attribute_count_mismatch_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut b = scene(None);
    let normal = b.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"]
        .as_u64()
        .unwrap() as usize;
    b.json["accessors"][normal]["count"] = json!(10);
    std::fs::write(d.join("bad.glb"), b.glb()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fair"))
        .current_dir(d)
        .args(["bad.glb", "-o", "out.glb"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{e}");
    assert!(
        e.contains("mesh 0 primitive 0: attribute NORMAL has 10 elements"),
        "{e}"
    );
    assert!(!d.join("out.glb").exists());
}

/// The sphere (with a hole at ring 6, segment 5 when `hole`) with `POSITION`,
/// `TEXCOORD_0` and two application-specific attributes, which glTF 2.0 allows when
/// their names start with `_`: `_TEMPERATURE` (f32, a smooth function of the position)
/// and `_ID` (u16, not normalised: the vertex's number).
fn custom_attribute_sphere(hole: bool) -> Builder {
    let mut b = Builder {
        json: json!({"asset": {"version": "2.0"}, "scene": 0,
                     "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}]}),
        bin: Vec::new(),
    };
    let (positions, uvs, faces) = sphere(hole.then_some(5));
    let flat: Vec<f64> = positions.iter().flatten().copied().collect();
    let uv: Vec<f64> = uvs.iter().flatten().copied().collect();
    let temperature: Vec<f64> = positions.iter().map(|p| temperature(*p)).collect();
    let ids: Vec<u16> = (0..positions.len() as u16).collect();
    let pos = b.floats(&flat, 3, true);
    let tex = b.floats(&uv, 2, false);
    let temp = b.floats(&temperature, 1, false);
    let id = b.ushorts(&ids);
    let indices = b.indices(&faces);
    b.json["meshes"] = json!([{"primitives": [{
        "attributes": {"POSITION": pos, "TEXCOORD_0": tex, "_TEMPERATURE": temp, "_ID": id},
        "indices": indices}]}]);
    b
}

fn temperature(p: [f64; 3]) -> f64 {
    20.0 + 10.0 * p[2] + 5.0 * p[0]
}

/// The u16 values of accessor `a` (tightly packed).
fn ushorts(json: &Value, bin: &[u8], a: usize) -> Vec<u16> {
    let acc = &json["accessors"][a];
    assert_eq!(acc["componentType"], 5123, "accessor {a} is not u16: {acc}");
    let view = &json["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
        + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
    let stride = view["byteStride"].as_u64().unwrap_or(2) as usize;
    (0..acc["count"].as_u64().unwrap() as usize)
        .map(|e| u16::from_le_bytes(bin[start + e * stride..][..2].try_into().unwrap()))
        .collect()
}

/// Application-specific attributes (`_TEMPERATURE`, `_ID`) are read, not refused as
/// invalid semantics. Hole filling keeps their values for the input's vertices, gives the
/// new vertices `_TEMPERATURE` interpolated inside the loop's range and `_ID` copied from a
/// loop vertex (an integer attribute that is not normalised); `fair convert` to GLB and
/// plain fairing keep both attributes' values.
#[test]
fn custom_attributes_survive_filling_fairing_and_conversion() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("holed.glb"), custom_attribute_sphere(true).glb()).unwrap();
    std::fs::write(d.join("noisy.glb"), custom_attribute_sphere(false).glb()).unwrap();
    assert_valid(&d.join("holed.glb"));
    let info = fair(d, &["info", "holed.glb", "--json"]);
    let info: Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["boundary_loops"], 1, "{info}");

    let out = fair(d, &["holed.glb", "-o", "filled.glb", "--fill-holes"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!e.contains("seam"), "{e}");
    assert_valid(&d.join("filled.glb"));
    let (before, bin_before) = read_glb(&d.join("holed.glb"));
    let (after, bin) = read_glb(&d.join("filled.glb"));
    let t_before = floats(
        &before,
        &bin_before,
        attribute(&before, 0, 0, "_TEMPERATURE"),
    );
    let t_after = floats(&after, &bin, attribute(&after, 0, 0, "_TEMPERATURE"));
    let id_before = ushorts(&before, &bin_before, attribute(&before, 0, 0, "_ID"));
    let id_after = ushorts(&after, &bin, attribute(&after, 0, 0, "_ID"));
    let n = t_before.len();
    let n_after = floats(&after, &bin, attribute(&after, 0, 0, "POSITION")).len() / 3;
    assert!(n_after > n, "no vertices added");
    assert_eq!(t_after.len(), n_after);
    assert_eq!(id_after.len(), n_after);
    assert_eq!(t_after[..n], t_before[..], "existing _TEMPERATURE changed");
    assert_eq!(id_after[..n], id_before[..], "existing _ID changed");
    // The loop: the vertices of the removed star's edges used once, by position (the UV
    // seam's copies are not a boundary).
    let (positions, _, faces) = sphere(Some(5));
    let key = |v: usize| positions[v].map(f64::to_bits);
    let mut uses = std::collections::HashMap::new();
    for f in &faces {
        for k in 0..3 {
            let (a, b) = (key(f[k]), key(f[(k + 1) % 3]));
            *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    let on_loop: Vec<usize> = (0..positions.len())
        .filter(|&v| {
            uses.iter()
                .any(|(&(a, b), &k)| k == 1 && (a == key(v) || b == key(v)))
        })
        .collect();
    assert_eq!(
        on_loop.len(),
        6,
        "the hole's loop is the star of one vertex"
    );
    let loop_t: Vec<f64> = on_loop.iter().map(|&v| t_before[v]).collect();
    let lo = loop_t.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = loop_t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for (k, t) in t_after.iter().enumerate().skip(n) {
        assert!(
            (lo - 1e-4..=hi + 1e-4).contains(t),
            "new vertex {k}: _TEMPERATURE {t} outside the loop's [{lo}, {hi}]"
        );
        assert!(
            on_loop.contains(&(id_after[k] as usize)),
            "new vertex {k}: _ID {} is not a loop vertex's",
            id_after[k]
        );
    }
    assert!(
        t_after[n..].iter().any(|t| !loop_t.contains(t)),
        "every new _TEMPERATURE is a copy of a loop vertex's: not interpolated"
    );

    fair(d, &["convert", "holed.glb", "-o", "converted.glb"]);
    assert_valid(&d.join("converted.glb"));
    let (conv, bin_conv) = read_glb(&d.join("converted.glb"));
    assert_eq!(
        floats(&conv, &bin_conv, attribute(&conv, 0, 0, "_TEMPERATURE")),
        t_before
    );
    assert_eq!(
        ushorts(&conv, &bin_conv, attribute(&conv, 0, 0, "_ID")),
        id_before
    );

    fair(
        d,
        &["noisy.glb", "-o", "faired.glb", "--method", "implicit"],
    );
    assert_valid(&d.join("faired.glb"));
    let (noisy, bin_noisy) = read_glb(&d.join("noisy.glb"));
    let (faired, bin_faired) = read_glb(&d.join("faired.glb"));
    let pos = |json: &Value, bin: &[u8]| floats(json, bin, attribute(json, 0, 0, "POSITION"));
    assert_ne!(
        pos(&faired, &bin_faired),
        pos(&noisy, &bin_noisy),
        "nothing moved"
    );
    for semantic in ["_TEMPERATURE", "TEXCOORD_0"] {
        assert_eq!(
            floats(&faired, &bin_faired, attribute(&faired, 0, 0, semantic)),
            floats(&noisy, &bin_noisy, attribute(&noisy, 0, 0, semantic)),
            "{semantic} changed by fairing"
        );
    }
    assert_eq!(
        ushorts(&faired, &bin_faired, attribute(&faired, 0, 0, "_ID")),
        ushorts(&noisy, &bin_noisy, attribute(&noisy, 0, 0, "_ID"))
    );
}
