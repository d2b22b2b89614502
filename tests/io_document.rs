//! Documents (issue 11): what a file holds besides positions and triangles survives
//! fairing, hole filling and same-format conversion, UV seams are not boundaries, and what
//! another format cannot keep is named in a warning. Independent reads go through Python's
//! trimesh (skipped with a note when `python3 -c "import trimesh"` fails).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[path = "support/run_in.rs"]
mod run_in;
use run_in::fair;

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Run a Python script (with trimesh); `None` (and a note) when Python or trimesh is missing.
fn python(dir: &Path, script: &str) -> Option<String> {
    let ok = Command::new("python3")
        .args(["-c", "import trimesh"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("note: python3 with trimesh not available; independent read skipped");
        return None;
    }
    let out = Command::new("python3")
        .current_dir(dir)
        .args(["-c", script])
        .output()
        .expect("run python3");
    let err = String::from_utf8_lossy(&out.stderr);
    let tail = &err[err.len().saturating_sub(1500)..];
    assert!(out.status.success(), "python failed: {tail}");
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

const SEGMENTS: usize = 24;
const RINGS: usize = 12;

/// A noisy UV sphere. `split`: the seam column is a second copy of column 0 (same
/// position, u = 1 instead of 0), written after all other vertices, as exporters do; the
/// unsplit mesh has the same vertices in the same order without the copies.
struct Sphere {
    positions: Vec<[f64; 3]>,
    uvs: Vec<[f64; 2]>,
    faces: Vec<[usize; 3]>,
    unique: usize,
}

fn sphere(split: bool) -> Sphere {
    let (s_n, r_n) = (SEGMENTS, RINGS);
    let unique = 2 + (r_n - 1) * s_n;
    let ring_vertex = |r: usize, s: usize| 1 + (r - 1) * s_n + s;
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    let radius = |k: usize| 1.0 + 0.04 * (((k * 7919) % 101) as f64 / 100.0 - 0.5);
    let point = |r: usize, s: usize, k: usize| {
        let (th, ph) = (
            std::f64::consts::PI * r as f64 / r_n as f64,
            2.0 * std::f64::consts::PI * s as f64 / s_n as f64,
        );
        let rho = radius(k);
        [
            rho * th.sin() * ph.cos(),
            rho * th.sin() * ph.sin(),
            rho * th.cos(),
        ]
    };
    positions.push(point(0, 0, 0));
    uvs.push([0.5, 1.0]);
    for r in 1..r_n {
        for s in 0..s_n {
            positions.push(point(r, s, ring_vertex(r, s)));
            uvs.push([s as f64 / s_n as f64, 1.0 - r as f64 / r_n as f64]);
        }
    }
    positions.push(point(r_n, 0, unique - 1));
    uvs.push([0.5, 0.0]);
    let mut copy_of_ring = vec![0; r_n];
    if split {
        for (r, slot) in copy_of_ring.iter_mut().enumerate().take(r_n).skip(1) {
            *slot = positions.len();
            positions.push(positions[ring_vertex(r, 0)]);
            uvs.push([1.0, 1.0 - r as f64 / r_n as f64]);
        }
    }
    let id = |r: usize, s: usize| -> usize {
        if r == 0 {
            0
        } else if r == r_n {
            unique - 1
        } else if s == s_n && split {
            copy_of_ring[r]
        } else {
            ring_vertex(r, s % s_n)
        }
    };
    let mut faces = Vec::new();
    for r in 0..r_n {
        for s in 0..s_n {
            let (a, b, c, d) = (id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s + 1));
            if r != 0 {
                faces.push([a, b, d]);
            }
            if r != r_n - 1 {
                faces.push([b, c, d]);
            }
        }
    }
    Sphere {
        positions,
        uvs,
        faces,
        unique,
    }
}

fn fmt3(p: [f64; 3]) -> String {
    format!("{:?} {:?} {:?}", p[0], p[1], p[2])
}

/// The textured sphere as OBJ + MTL + PNG, every statement kind present.
fn write_textured(dir: &Path, name: &str, mesh: &Sphere, faces: &[[usize; 3]]) -> PathBuf {
    let mut text = format!("# textured sphere\nmtllib {name}.mtl\no Sphere\n");
    for p in &mesh.positions {
        text += &format!("v {}\n", fmt3(*p));
    }
    for t in &mesh.uvs {
        text += &format!("vt {:?} {:?}\n", t[0], t[1]);
    }
    for p in &mesh.positions {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        text += &format!("vn {}\n", fmt3([p[0] / n, p[1] / n, p[2] / n]));
    }
    text += "g body\nusemtl skin\ns 1\n";
    for (i, f) in faces.iter().enumerate() {
        if i == faces.len() / 2 {
            text += "g cap\nusemtl skin\ns off\n";
        }
        let c: Vec<String> = f.iter().map(|v| format!("{0}/{0}/{0}", v + 1)).collect();
        text += &format!("f {}\n", c.join(" "));
    }
    text += "l 1 2\np 3\ncstype bezier\n";
    std::fs::write(dir.join(format!("{name}.obj")), text).unwrap();
    std::fs::write(
        dir.join(format!("{name}.mtl")),
        "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n",
    )
    .unwrap();
    std::fs::write(dir.join("skin.png"), png_2x2()).unwrap();
    dir.join(format!("{name}.obj"))
}

/// A 2×2 RGB PNG (stored zlib block, CRCs computed).
fn png_2x2() -> Vec<u8> {
    fn crc(data: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc(&body).to_be_bytes());
    }
    let raw: Vec<u8> = [0u8, 255, 0, 0, 0, 255, 0, 0, 0, 0, 255, 255, 255, 255].to_vec();
    let (mut a, mut b) = (1u32, 0u32);
    for &x in &raw {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    let mut z = vec![
        0x78,
        0x01,
        0x01,
        raw.len() as u8,
        0,
        !(raw.len() as u8),
        0xff,
    ];
    z.extend_from_slice(&raw);
    z.extend_from_slice(&((b << 16) | a).to_be_bytes());
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&2u32.to_be_bytes());
    ihdr.extend_from_slice(&2u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    out
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

fn vectors(lines: &[String], keyword: &str) -> Vec<[f64; 3]> {
    lines
        .iter()
        .filter(|l| l.split_whitespace().next() == Some(keyword))
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .take(3)
                .map(|t| t.parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn info(dir: &Path, file: &str) -> serde_json::Value {
    let out = fair(dir, &["info", file, "--json"]);
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The seam-split sphere reads closed; fairing moves it exactly as it moves the same
/// sphere without the split; every copy keeps its original's position and normal; every
/// other line is kept; the output in another folder still finds its material and texture.
#[test]
fn seam_split_sphere_is_closed_and_faired_like_any_vertex() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let split = sphere(true);
    write_textured(d, "split", &split, &split.faces);
    let plain = sphere(false);
    let mut text = String::new();
    for p in &plain.positions {
        text += &format!("v {}\n", fmt3(*p));
    }
    for f in &plain.faces {
        text += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    std::fs::write(d.join("plain.obj"), text).unwrap();

    let i = info(d, "split.obj");
    assert_eq!(i["boundary_loops"], 0, "{i}");
    assert_eq!(i["closed"], true);
    assert_eq!(i["genus"], 0);
    assert_eq!(i["vertices"], split.unique);
    assert_eq!(i["welded_vertices"], RINGS - 1);

    std::fs::create_dir(d.join("out")).unwrap();
    fair(d, &["split.obj", "-o", "out/split.obj"]);
    fair(d, &["plain.obj", "-o", "plain_faired.obj"]);
    let got = lines(&d.join("out/split.obj"));
    let plain_out = vectors(&lines(&d.join("plain_faired.obj")), "v");
    let v = vectors(&got, "v");
    assert_eq!(v.len(), split.positions.len());
    // Fairing is the welded mesh's: bitwise the plain sphere's result.
    assert_eq!(&v[..split.unique], &plain_out[..]);
    let moved = (0..split.unique)
        .map(|k| {
            (0..3)
                .map(|c| (v[k][c] - split.positions[k][c]).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "fairing moved the vertices by {moved}");
    // Seam copies: the position and normal of their original.
    let vn = vectors(&got, "vn");
    let ring_vertex = |r: usize| 1 + (r - 1) * SEGMENTS;
    for r in 1..RINGS {
        let copy = split.unique + r - 1;
        assert_eq!(v[copy], v[ring_vertex(r)]);
        assert_eq!(vn[copy], vn[ring_vertex(r)]);
    }
    for n in &vn {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-12);
    }
    // Every other line as written, the material library found from out/.
    let input = lines(&d.join("split.obj"));
    let keep = |l: &&String| !l.starts_with("v ") && !l.starts_with("vn ");
    let (a, b): (Vec<&String>, Vec<&String>) = (
        input.iter().filter(keep).collect(),
        got.iter().filter(keep).collect(),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        if x.starts_with("mtllib") {
            assert_eq!(y.as_str(), "mtllib ../split.mtl");
        } else {
            assert_eq!(x, y);
        }
    }
    let script = "import trimesh, json\n\
        s = trimesh.load('out/split.obj', process=False, maintain_order=True)\n\
        g = list(s.geometry.values()) if hasattr(s, 'geometry') else [s]\n\
        print(json.dumps([[len(m.vertices), None if m.visual.uv is None else len(m.visual.uv), \
        m.visual.material.image is not None] for m in g]))";
    if let Some(out) = python(d, script) {
        let parts: Vec<(usize, Option<usize>, bool)> = serde_json::from_str(out.trim()).unwrap();
        assert!(!parts.is_empty(), "{out}");
        for (vertices, uvs, image) in parts {
            assert!(vertices > 0);
            assert_eq!(uvs, Some(vertices), "every vertex has a UV: {out}");
            assert!(
                image,
                "the texture image is found through the rewritten mtllib: {out}"
            );
        }
    }
}

/// Hole filling a textured OBJ: the file's lines are kept; the patch is appended after the
/// majority material/group/smoothing statements of its loop, with harmonic UVs inside the
/// loop's UV range, normals, and `v/vt/vn` corners; trimesh reads it textured.
#[test]
fn hole_filled_textured_obj_keeps_its_lines() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let split = sphere(true);
    // A hole away from the seam, in the first group: ring 3, segments 5–7.
    let hole = [5, 6, 7].map(|s| 1 + 2 * SEGMENTS + s);
    let faces: Vec<[usize; 3]> = split
        .faces
        .iter()
        .copied()
        .filter(|f| !f.iter().any(|v| hole.contains(v)))
        .collect();
    // Without the removed vertices (an unreferenced vertex has no UV for trimesh).
    let keep: Vec<usize> = (0..split.positions.len())
        .filter(|v| !hole.contains(v))
        .collect();
    let mut new_index = vec![usize::MAX; split.positions.len()];
    for (k, &v) in keep.iter().enumerate() {
        new_index[v] = k;
    }
    let split = Sphere {
        positions: keep.iter().map(|&v| split.positions[v]).collect(),
        uvs: keep.iter().map(|&v| split.uvs[v]).collect(),
        faces: Vec::new(),
        unique: split.unique - hole.len(),
    };
    let faces: Vec<[usize; 3]> = faces.iter().map(|f| f.map(|v| new_index[v])).collect();
    write_textured(d, "holed", &split, &faces);
    let i = info(d, "holed.obj");
    assert_eq!(i["boundary_loops"], 1, "only the hole is a boundary: {i}");
    fair(d, &["holed.obj", "-o", "filled.obj", "--fill-holes"]);
    let i = info(d, "filled.obj");
    assert_eq!(i["boundary_loops"], 0, "{i}");
    assert_eq!(i["closed"], true);
    let input = lines(&d.join("holed.obj"));
    let got = lines(&d.join("filled.obj"));
    // Positions are held; the loop vertices' normals are recomputed (new faces around them).
    let mut recomputed = 0;
    for (a, b) in input.iter().zip(&got) {
        if a.starts_with("vn ") {
            recomputed += (a != b) as usize;
        } else {
            assert_eq!(a, b);
        }
    }
    assert!(
        (1..=16).contains(&recomputed),
        "{recomputed} loop normals recomputed"
    );
    let added = &got[input.len()..];
    let count = |k: &str| {
        added
            .iter()
            .filter(|l| l.split(' ').next() == Some(k))
            .count()
    };
    let new_vertices = count("v");
    assert!(new_vertices >= 1);
    assert_eq!(count("vt"), new_vertices);
    assert_eq!(count("vn"), new_vertices);
    let first_face = added.iter().position(|l| l.starts_with("f ")).unwrap();
    assert_eq!(
        &added[first_face - 3..first_face],
        ["g body", "usemtl skin", "s 1"]
    );
    assert!(added[first_face..].iter().all(|l| l.starts_with("f ")
        && l.split(' ')
            .skip(1)
            .all(|c| c.split('/').filter(|x| !x.is_empty()).count() == 3)));
    // The loop's UVs span u in [4/24, 8/24], v in [1 − 4/12, 1 − 2/12]: the harmonic UVs of
    // the new vertices lie inside (maximum principle), near the removed vertices' own UVs.
    for l in added.iter().filter(|l| l.starts_with("vt ")) {
        let uv: Vec<f64> = l.split(' ').skip(1).map(|t| t.parse().unwrap()).collect();
        assert!(
            (4.0 / 24.0 - 1e-12..=8.0 / 24.0 + 1e-12).contains(&uv[0]),
            "{l}"
        );
        assert!(
            (1.0 - 4.0 / 12.0 - 1e-12..=1.0 - 2.0 / 12.0 + 1e-12).contains(&uv[1]),
            "{l}"
        );
    }
    let script = "import trimesh, json\n\
        s = trimesh.load('filled.obj', process=False, maintain_order=True)\n\
        g = list(s.geometry.values()) if hasattr(s, 'geometry') else [s]\n\
        print(json.dumps([[len(m.vertices), None if m.visual.uv is None else len(m.visual.uv)] for m in g]))";
    if let Some(out) = python(d, script) {
        let parts: Vec<(usize, Option<usize>)> = serde_json::from_str(out.trim()).unwrap();
        assert!(parts.iter().all(|&(v, uv)| uv == Some(v)), "{out}");
    }
}

/// A hole across the UV seam: filled, with the documented copy rule and a warning.
#[test]
fn hole_across_a_seam_warns() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let split = sphere(true);
    let seam = 1 + 5 * SEGMENTS;
    let copy = split.unique + 5;
    let faces: Vec<[usize; 3]> = split
        .faces
        .iter()
        .copied()
        .filter(|f| !f.contains(&seam) && !f.contains(&copy))
        .collect();
    write_textured(d, "seam", &split, &faces);
    let out = fair(d, &["seam.obj", "-o", "filled.obj", "--fill-holes"]);
    assert!(
        stderr(&out).contains("crosses a UV seam"),
        "{}",
        stderr(&out)
    );
    assert_eq!(info(d, "filled.obj")["closed"], true);
}

fn ply_header(format: &str, vertices: usize, faces: usize) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment made by a scanner\nobj_info serial 42\n\
         element vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n\
         property float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n\
         property uchar green\nproperty uchar blue\nproperty double quality\n\
         element face {faces}\nproperty list uchar int vertex_indices\nproperty short flags\n\
         element camera 2\nproperty list uchar float view\nproperty ushort id\nend_header\n"
    )
}

/// The plain sphere as PLY in `format` with normals, colours, a quality, face flags and a
/// `camera` element.
fn write_ply(path: &Path, format: &str) {
    let m = sphere(false);
    let mut out = ply_header(format, m.positions.len(), m.faces.len()).into_bytes();
    let le = format == "binary_little_endian";
    let put = |bytes: &[u8], text: String, out: &mut Vec<u8>| {
        if format == "ascii" {
            out.extend_from_slice(text.as_bytes());
            out.push(b' ');
        } else if le {
            out.extend_from_slice(bytes);
        } else {
            out.extend(bytes.iter().rev());
        }
    };
    for (k, p) in m.positions.iter().enumerate() {
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        for c in [p[0], p[1], p[2], p[0] / n, p[1] / n, p[2] / n] {
            put(
                &(c as f32).to_le_bytes(),
                format!("{:?}", c as f32),
                &mut out,
            );
        }
        for c in [k as u8, (k * 3) as u8, 200u8] {
            put(&[c], c.to_string(), &mut out);
        }
        let q = k as f64 * 0.25;
        put(&q.to_le_bytes(), format!("{q:?}"), &mut out);
        if format == "ascii" {
            out.push(b'\n');
        }
    }
    for (k, f) in m.faces.iter().enumerate() {
        put(&[3], "3".into(), &mut out);
        for &v in f {
            put(&(v as i32).to_le_bytes(), v.to_string(), &mut out);
        }
        put(&(k as i16).to_le_bytes(), k.to_string(), &mut out);
        if format == "ascii" {
            out.push(b'\n');
        }
    }
    for id in [7u16, 9] {
        put(&[2], "2".into(), &mut out);
        for c in [0.5f32, id as f32] {
            put(&c.to_le_bytes(), format!("{c:?}"), &mut out);
        }
        put(&id.to_le_bytes(), id.to_string(), &mut out);
        if format == "ascii" {
            out.push(b'\n');
        }
    }
    std::fs::write(path, out).unwrap();
}

/// PLY in each encoding: convert writes the same bytes; fairing keeps the header, the
/// encoding and every property but x y z and nx ny nz, read back by trimesh.
#[test]
fn ply_keeps_every_element_and_property() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for format in ["ascii", "binary_little_endian", "binary_big_endian"] {
        write_ply(&d.join("in.ply"), format);
        fair(d, &["convert", "in.ply", "-o", "same.ply"]);
        let input = std::fs::read(d.join("in.ply")).unwrap();
        if format == "ascii" {
            let words = |b: &[u8]| -> Vec<String> {
                String::from_utf8_lossy(b)
                    .split_whitespace()
                    .map(str::to_string)
                    .collect()
            };
            let got = std::fs::read(d.join("same.ply")).unwrap();
            assert_eq!(words(&input), words(&got), "{format}");
        } else {
            assert_eq!(
                input,
                std::fs::read(d.join("same.ply")).unwrap(),
                "{format}"
            );
        }
        fair(d, &["in.ply", "-o", "faired.ply"]);
        let got = std::fs::read(d.join("faired.ply")).unwrap();
        let header = |b: &[u8]| {
            let end = b.windows(11).position(|w| w == b"end_header\n").unwrap();
            b[..end].to_vec()
        };
        assert_eq!(header(&input), header(&got), "{format}: header kept");
        let script = "import trimesh, json, numpy as np\n\
            raw = [trimesh.load(f, process=False).metadata['_ply_raw'] for f in ('in.ply', 'faired.ply')]\n\
            out = {}\n\
            for e in raw[0]:\n\
            \x20   a, b = raw[0][e]['data'], raw[1][e]['data']\n\
            \x20   for p in (a.dtype.names if hasattr(a, 'dtype') else list(a)):\n\
            \x20       x, y = np.asarray(a[p]), np.asarray(b[p])\n\
            \x20       same = str(x.dtype) == str(y.dtype)\n\
            \x20       if x.dtype.names: x, y = x[x.dtype.names[-1]], y[y.dtype.names[-1]]\n\
            \x20       if x.dtype == object: x, y = np.concatenate(list(x)), np.concatenate(list(y))\n\
            \x20       out[e + '.' + p] = [same, bool(np.array_equal(x, y)), float(np.abs(x.astype(float) - y.astype(float)).max())]\n\
            print(json.dumps(out))";
        if let Some(out) = python(d, script) {
            let props: serde_json::Map<String, serde_json::Value> =
                serde_json::from_str(out.trim()).unwrap();
            assert_eq!(props.len(), 14, "{out}");
            for (name, v) in &props {
                assert_eq!(v[0], true, "{format}: {name} keeps its type");
                let changes = matches!(
                    name.as_str(),
                    "vertex.x" | "vertex.y" | "vertex.z" | "vertex.nx" | "vertex.ny" | "vertex.nz"
                );
                if changes {
                    assert!(
                        v[2].as_f64().unwrap() > 1e-4,
                        "{format}: {name} moved: {out}"
                    );
                } else {
                    assert_eq!(v[1], true, "{format}: {name} kept: {out}");
                }
            }
        }
    }
}

/// `tristrips` faces (-1 restarts, odd triangles reversed, stitches skipped) read as
/// triangles and are written back as strips.
#[test]
fn ply_tristrips_are_read_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut bytes = b"ply\nformat binary_little_endian 1.0\nelement vertex 7\nproperty float x\n\
        property float y\nproperty float z\nelement tristrips 1\n\
        property list int int vertex_indices\nend_header\n"
        .to_vec();
    let points = [
        [0., 0., 0.],
        [1., 0., 0.],
        [0., 1., 0.],
        [1., 1., 0.],
        [3., 0., 0.],
        [4., 0., 0.],
        [3., 1., 0.],
    ];
    for p in points {
        for c in p {
            bytes.extend_from_slice(&(c as f32).to_le_bytes());
        }
    }
    let strip: [i32; 9] = [0, 1, 2, 3, 3, -1, 4, 5, 6];
    bytes.extend_from_slice(&(strip.len() as i32).to_le_bytes());
    for i in strip {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    std::fs::write(d.join("strips.ply"), &bytes).unwrap();
    fair(d, &["convert", "strips.ply", "-o", "strips.obj"]);
    let faces: Vec<String> = lines(&d.join("strips.obj"))
        .into_iter()
        .filter(|l| l.starts_with("f "))
        .collect();
    assert_eq!(faces, ["f 1 2 3", "f 3 2 4", "f 5 6 7"]);
    fair(d, &["convert", "strips.ply", "-o", "same.ply"]);
    assert_eq!(std::fs::read(d.join("same.ply")).unwrap(), bytes);
}

/// Binary STL keeps its 80-byte header and attribute bytes; ASCII STL its solid's name.
#[test]
fn stl_keeps_header_attributes_and_name() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = sphere(false);
    let mut bytes = vec![b' '; 80];
    bytes[..19].copy_from_slice(b"COLOR=\x10\x20\x30\xff scan 7  ");
    bytes.extend_from_slice(&(m.faces.len() as u32).to_le_bytes());
    for (k, f) in m.faces.iter().enumerate() {
        bytes.extend_from_slice(&[0u8; 12]);
        for &v in f {
            for c in m.positions[v] {
                bytes.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        bytes.extend_from_slice(&(0x8000u16 | k as u16).to_le_bytes());
    }
    std::fs::write(d.join("in.stl"), &bytes).unwrap();
    fair(d, &["in.stl", "-o", "out.stl"]);
    let got = std::fs::read(d.join("out.stl")).unwrap();
    assert_eq!(got.len(), bytes.len());
    assert_eq!(got[..84], bytes[..84]);
    let mut moved = false;
    for k in 0..m.faces.len() {
        let at = 84 + 50 * k;
        assert_eq!(
            got[at + 48..at + 50],
            bytes[at + 48..at + 50],
            "attribute of triangle {k}"
        );
        moved |= got[at + 12..at + 48] != bytes[at + 12..at + 48];
    }
    assert!(moved);
    let mut text = String::from("solid my_part\n");
    for f in &m.faces {
        text += "facet normal 0 0 0\nouter loop\n";
        for &v in f {
            text += &format!("vertex {}\n", fmt3(m.positions[v]));
        }
        text += "endloop\nendfacet\n";
    }
    text += "endsolid my_part\n";
    std::fs::write(d.join("ascii.stl"), text).unwrap();
    fair(d, &["ascii.stl", "-o", "ascii_out.stl"]);
    let got = lines(&d.join("ascii_out.stl"));
    assert_eq!(got[0], "solid my_part");
    assert_eq!(got.last().unwrap(), "endsolid my_part");
}

/// COFF keeps each vertex's colour (and the face colours) when its vertices move.
#[test]
fn off_keeps_colours() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = sphere(false);
    let mut text = format!(
        "COFF\n# coloured\n{} {} 0\n",
        m.positions.len(),
        m.faces.len()
    );
    for (k, p) in m.positions.iter().enumerate() {
        text += &format!("{} {} {} 200 255\n", fmt3(*p), k % 256, (k * 5) % 256);
    }
    for (k, f) in m.faces.iter().enumerate() {
        text += &format!("3 {} {} {} {} 0 0\n", f[0], f[1], f[2], k % 256);
    }
    std::fs::write(d.join("in.off"), &text).unwrap();
    fair(d, &["in.off", "-o", "out.off"]);
    let input: Vec<&str> = text.lines().collect();
    let got = lines(&d.join("out.off"));
    assert_eq!(got.len(), input.len());
    let mut moved = 0;
    for (a, b) in input.iter().zip(&got) {
        let (a, b): (Vec<&str>, Vec<&str>) = (a.split(' ').collect(), b.split(' ').collect());
        if a.len() == 7 && a[0] != "3" {
            assert_eq!(a[3..], b[3..], "colour kept");
            moved += (a[..3] != b[..3]) as usize;
        } else {
            assert_eq!(a, b);
        }
    }
    assert!(moved > 100, "{moved} vertices moved");
}

/// Converting to a format that cannot hold something names it; `--repair` says it writes
/// geometry only; glTF says what its flattened read leaves out.
#[test]
fn warnings_name_what_is_not_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let split = sphere(true);
    write_textured(d, "split", &split, &split.faces);
    let out = fair(d, &["convert", "split.obj", "-o", "split.ply"]);
    let e = stderr(&out);
    for what in [
        "texture coordinates (vt)",
        "normals (vn)",
        "material libraries (mtllib)",
        "material assignments (usemtl)",
        "object/group names (o, g)",
        "smoothing groups (s)",
        "line/point elements (l, p)",
        "other statements (cstype)",
        &format!("{} attribute-split vertex copies", RINGS - 1),
    ] {
        assert!(
            e.contains(&format!("not kept in PLY: {}", what)) || e.contains(what),
            "{what} missing in: {e}"
        );
    }
    let out = fair(
        d,
        &["convert", "split.obj", "-o", "repaired.obj", "--repair"],
    );
    assert!(
        stderr(&out).contains("only its geometry is written"),
        "{}",
        stderr(&out)
    );
    write_ply(&d.join("in.ply"), "ascii");
    let e = stderr(&fair(d, &["in.ply", "-o", "out.off"]));
    for what in [
        "vertex properties nx, ny, nz, red, green, blue, quality",
        "face properties flags",
        "element 'camera' (2 entries)",
        "2 header comment/obj_info line(s)",
    ] {
        assert!(
            e.contains(&format!("not kept in OFF: {what}")),
            "{what} missing in: {e}"
        );
    }
}

/// `--weld-tolerance` welds near-coincident copies; a copy keeps its offset after fairing.
#[test]
fn weld_tolerance_welds_near_copies() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut m = sphere(true);
    // Plain seam copies (no attributes) 1e-7 off: apart without the option.
    let first = m.unique;
    for p in &mut m.positions[first..] {
        p[0] += 1e-7;
    }
    let mut text = String::new();
    for p in &m.positions {
        text += &format!("v {}\n", fmt3(*p));
    }
    for f in &m.faces {
        text += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    std::fs::write(d.join("near.obj"), text).unwrap();
    assert_eq!(info(d, "near.obj")["boundary_loops"], 1);
    let out = fair(
        d,
        &["info", "near.obj", "--json", "--weld-tolerance", "1e-6"],
    );
    let i: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(i["boundary_loops"], 0);
    assert_eq!(i["welded_vertices"], RINGS - 1);
    fair(
        d,
        &["near.obj", "-o", "out.obj", "--weld-tolerance", "1e-6"],
    );
    let v = vectors(&lines(&d.join("out.obj")), "v");
    for r in 1..RINGS {
        let (copy, original) = (first + r - 1, 1 + (r - 1) * SEGMENTS);
        let offset = v[copy][0] - v[original][0];
        assert!((offset - 1e-7).abs() < 1e-12, "offset {offset}");
        assert!((v[copy][1] - v[original][1]).abs() < 1e-14);
    }
}

/// A GLB whose every corner is its own vertex (with a NORMAL, as exporters write flat
/// meshes) welds into a closed sphere; GLB → GLB keeps the document (its NORMAL attribute,
/// its node) with no warning, and every corner of one vertex gets the same position.
#[test]
fn gltf_copies_weld_and_the_document_is_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let script = "import trimesh, numpy as np\n\
        m = trimesh.creation.icosphere(2)\n\
        m.vertices += 0.02 * np.sin(np.arange(len(m.vertices)))[:, None]\n\
        f = m.faces.reshape(-1)\n\
        s = trimesh.Trimesh(m.vertices[f], np.arange(len(f)).reshape(-1, 3), vertex_normals=m.vertex_normals[f], process=False)\n\
        s.export('soup.glb')\n\
        print(len(f))";
    let Some(out) = python(d, script) else { return };
    let corners: usize = out.trim().parse().unwrap();
    let i = info(d, "soup.glb");
    assert_eq!(i["boundary_loops"], 0, "{i}");
    assert_eq!(i["closed"], true);
    assert_eq!(i["vertices"], 162);
    assert_eq!(i["welded_vertices"], corners - 162);
    let e = stderr(&fair(
        d,
        &["soup.glb", "-o", "out.glb", "--method", "implicit"],
    ));
    assert!(!e.contains("not kept"), "{e}");
    let check = "import trimesh, numpy as np\n\
        a = trimesh.load('soup.glb', force='mesh', process=False)\n\
        b = trimesh.load('out.glb', force='mesh', process=False)\n\
        assert len(b.vertices) == len(a.vertices)\n\
        moved = np.abs(b.vertices - a.vertices).max()\n\
        _, inverse = np.unique(a.vertices, axis=0, return_inverse=True)\n\
        inverse = inverse.reshape(-1)\n\
        spread = max(np.ptp(b.vertices[inverse == k], axis=0).max() for k in range(inverse.max() + 1))\n\
        print(moved, spread)";
    let Some(out) = python(d, check) else { return };
    let v: Vec<f64> = out
        .split_whitespace()
        .take(2)
        .map(|t| t.parse().unwrap())
        .collect();
    assert!(v[0] > 1e-4, "nothing moved: {out}");
    assert_eq!(v[1], 0.0, "copies of one vertex were written apart: {out}");
}

/// Keenan Crane's Spot (`$FAIR_TEST_MESHES/spot.obj`, shared `v` with per-corner `vt`)
/// re-exported the way glTF exporters write it, one vertex per (position, UV) pair: it
/// reads closed with genus 0 and fairs bitwise like the original, and the original keeps
/// every `vt` and `f` line through fairing.
#[test]
fn spot_split_per_uv_fairs_like_the_original() {
    let Ok(meshes) = std::env::var("FAIR_TEST_MESHES") else {
        eprintln!("note: FAIR_TEST_MESHES unset; spot test skipped");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let source = Path::new(&meshes).join("spot.obj");
    let input = lines(&source);
    let positions: Vec<&String> = input.iter().filter(|l| l.starts_with("v ")).collect();
    let n = positions.len();
    // One vertex per (v, vt) pair: the first pair of each v keeps its index, others appended.
    let mut first: Vec<Option<String>> = vec![None; n];
    let mut extra: Vec<(usize, String)> = Vec::new();
    let mut index: std::collections::HashMap<(usize, String), usize> = Default::default();
    let mut faces = Vec::new();
    for l in input.iter().filter(|l| l.starts_with("f ")) {
        let corners: Vec<String> = l
            .split_whitespace()
            .skip(1)
            .map(|c| {
                let (v, vt) = c.split_once('/').unwrap();
                let v: usize = v.parse::<usize>().unwrap() - 1;
                let k = *index.entry((v, vt.to_string())).or_insert_with(|| {
                    if first[v].is_none() {
                        first[v] = Some(vt.to_string());
                        v
                    } else {
                        extra.push((v, vt.to_string()));
                        n + extra.len() - 1
                    }
                });
                format!("{}/{vt}", k + 1)
            })
            .collect();
        faces.push(format!("f {}", corners.join(" ")));
    }
    let mut text: Vec<String> = positions.iter().map(|s| s.to_string()).collect();
    text.extend(extra.iter().map(|(v, _)| positions[*v].clone()));
    text.extend(input.iter().filter(|l| l.starts_with("vt ")).cloned());
    text.extend(faces);
    std::fs::write(d.join("split.obj"), text.join("\n") + "\n").unwrap();
    std::fs::copy(&source, d.join("spot.obj")).unwrap();
    let i = info(d, "split.obj");
    assert!(!extra.is_empty());
    assert_eq!(i["welded_vertices"], extra.len());
    assert_eq!(i["boundary_loops"], 0, "{i}");
    assert_eq!(i["genus"], 0);
    fair(d, &["split.obj", "-o", "split_out.obj"]);
    fair(d, &["spot.obj", "-o", "spot_out.obj"]);
    let (a, b) = (
        vectors(&lines(&d.join("split_out.obj")), "v"),
        vectors(&lines(&d.join("spot_out.obj")), "v"),
    );
    assert_eq!(&a[..n], &b[..], "the seams fair like any vertex");
    for (k, (v, _)) in extra.iter().enumerate() {
        assert_eq!(a[n + k], a[*v], "copy of vertex {v} keeps its position");
    }
    let kept = |l: &&String| !l.starts_with("v ");
    let got = lines(&d.join("spot_out.obj"));
    assert_eq!(
        input.iter().filter(kept).collect::<Vec<_>>(),
        got.iter().filter(kept).collect::<Vec<_>>()
    );
}

/// The plain sphere with the faces around ring 6, segment 5 removed: the vertex left
/// unreferenced is dropped, so the loop is the hexagon around it.
fn holed_sphere() -> (Vec<[f64; 3]>, Vec<[usize; 3]>, Vec<usize>) {
    let m = sphere(false);
    let centre = 1 + 5 * SEGMENTS + 5;
    let positions: Vec<[f64; 3]> = (0..m.positions.len())
        .filter(|&v| v != centre)
        .map(|v| m.positions[v])
        .collect();
    let renumber = |v: usize| if v > centre { v - 1 } else { v };
    let faces: Vec<[usize; 3]> = m
        .faces
        .iter()
        .filter(|f| !f.contains(&centre))
        .map(|f| f.map(renumber))
        .collect();
    let mut ring: Vec<usize> = m
        .faces
        .iter()
        .filter(|f| f.contains(&centre))
        .flatten()
        .filter(|&&v| v != centre)
        .map(|&v| renumber(v))
        .collect();
    ring.sort_unstable();
    ring.dedup();
    (positions, faces, ring)
}

/// The values of vertex lines after the header (`skip` lines), as numbers.
fn rows(lines: &[String], skip: usize, count: usize) -> Vec<Vec<f64>> {
    lines[skip..skip + count]
        .iter()
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect()
}

/// Hole filling in PLY and OFF: the new vertices' colours and float properties are the
/// harmonic extension of the loop's (inside the loop's range, and not a copy of a loop
/// vertex), integers stay integers, and the new faces take the loop's majority face
/// properties (PLY flags, OFF face colours).
#[test]
fn ply_and_off_hole_fill_interpolates_from_the_loop() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (positions, faces, ring) = holed_sphere();
    assert_eq!(ring.len(), 6);
    let red = |p: &[f64; 3]| (127.5 * (p[2] + 1.0)).round();
    let quality = |p: &[f64; 3]| 10.0 * p[0] + p[1];
    // Faces of the first half get flags 7 (the hole is there), the rest 9.
    let flag = |k: usize| if k < faces.len() / 2 { 7 } else { 9 };
    let mut ply = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty uchar red\nproperty double quality\nelement face {}\n\
         property list uchar int vertex_indices\nproperty uchar flags\nend_header\n",
        positions.len(),
        faces.len()
    );
    let mut off = format!("COFF\n{} {} 0\n", positions.len(), faces.len());
    for p in &positions {
        ply += &format!("{} {} {:?}\n", fmt3(*p), red(p), quality(p));
        off += &format!("{} {} 0 0 255\n", fmt3(*p), red(p));
    }
    for (k, f) in faces.iter().enumerate() {
        ply += &format!("3 {} {} {} {}\n", f[0], f[1], f[2], flag(k));
        off += &format!("3 {} {} {} {} 0 0\n", f[0], f[1], f[2], 20 * flag(k));
    }
    std::fs::write(d.join("holed.ply"), ply).unwrap();
    std::fs::write(d.join("holed.off"), off).unwrap();
    let range = |values: Vec<f64>| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let loop_red = range(ring.iter().map(|&v| red(&positions[v])).collect());
    let loop_quality = range(ring.iter().map(|&v| quality(&positions[v])).collect());

    fair(d, &["holed.ply", "-o", "filled.ply", "--fill-holes"]);
    let got = lines(&d.join("filled.ply"));
    let header = got.iter().position(|l| l == "end_header").unwrap() + 1;
    let count = |name: &str| -> usize {
        got.iter()
            .find_map(|l| l.strip_prefix(&format!("element {name} ")))
            .unwrap()
            .parse()
            .unwrap()
    };
    let (nv, nf) = (count("vertex"), count("face"));
    assert!(
        nv > positions.len() && nf > faces.len(),
        "nothing was added"
    );
    let vertices = rows(&got, header, nv);
    let loop_values: Vec<f64> = ring.iter().map(|&v| vertices[v][4]).collect();
    for row in &vertices[positions.len()..] {
        assert_eq!(row[3], row[3].round(), "red is an integer");
        assert!((loop_red.0..=loop_red.1).contains(&row[3]), "red {row:?}");
        assert!(
            (loop_quality.0 - 1e-9..=loop_quality.1 + 1e-9).contains(&row[4]),
            "quality {row:?} outside {loop_quality:?}"
        );
        assert!(
            loop_values.iter().all(|&q| (q - row[4]).abs() > 1e-6),
            "quality {} copies a loop vertex",
            row[4]
        );
    }
    for face in rows(&got, header + nv, nf).iter().skip(faces.len()) {
        assert_eq!(
            face[4], 7.0,
            "new face {face:?} did not take the loop's flags"
        );
    }

    fair(d, &["holed.off", "-o", "filled.off", "--fill-holes"]);
    let got = lines(&d.join("filled.off"));
    let counts: Vec<usize> = got[1]
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let vertices = rows(&got, 2, counts[0]);
    for row in &vertices[positions.len()..] {
        assert_eq!(row.len(), 7, "{row:?}");
        assert!(
            (loop_red.0..=loop_red.1).contains(&row[3]),
            "colour {row:?}"
        );
        assert_eq!(row[3], row[3].round());
        assert_eq!(row[4..], [0.0, 0.0, 255.0]);
    }
    for face in rows(&got, 2 + counts[0], counts[1])
        .iter()
        .skip(faces.len())
    {
        assert_eq!(face[4..], [140.0, 0.0, 0.0], "new face colour {face:?}");
    }
}
