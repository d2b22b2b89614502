//! Round trips through every writable format, and hand-written files in the formats' other
//! encodings (ASCII and big-endian PLY, ASCII STL, OFF variants, glTF with node
//! transforms and a base64 buffer).

use fair::io::{read_mesh, write_mesh, write_mesh_with, VertexAttributes};
use fair::scenes::{icosphere, torus, TorusParams};
use fair::{TriMesh, Vec3};
use std::path::{Path, PathBuf};

fn scenes() -> Vec<(&'static str, TriMesh)> {
    vec![
        ("icosphere3", icosphere(3)),
        (
            "torus",
            torus(&TorusParams {
                nu: 24,
                nv: 12,
                jitter: 0.2,
                seed: 7,
                ..Default::default()
            }),
        ),
    ]
}

fn diagonal(mesh: &TriMesh) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    (hi - lo).norm()
}

fn max_position_error(a: &TriMesh, b: &TriMesh) -> f64 {
    a.positions
        .iter()
        .zip(&b.positions)
        .map(|(p, q)| (p - q).amax())
        .fold(0.0, f64::max)
}

fn read(path: &Path) -> TriMesh {
    match read_mesh(path) {
        Ok(r) => r.mesh,
        Err(e) => panic!("reading {}: {e}", path.display()),
    }
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// Formats that keep the vertex order and the faces: positions within 1e-6 (exact for the
/// f64 text and binary formats), same faces in the same order.
#[test]
fn round_trip_obj_ply_off_glb() {
    let dir = tempfile::tempdir().unwrap();
    for (name, mesh) in scenes() {
        for ext in ["obj", "ply", "off", "glb"] {
            let path = dir.path().join(format!("{name}.{ext}"));
            write_mesh(&path, &mesh).unwrap();
            let back = read(&path);
            assert_eq!(back.num_vertices(), mesh.num_vertices(), "{name}.{ext}");
            assert_eq!(back.num_faces(), mesh.num_faces(), "{name}.{ext}");
            assert_eq!(back.faces, mesh.faces, "{name}.{ext}: faces differ");
            let err = max_position_error(&mesh, &back);
            // GLB stores f32: compare relative to the scale of the mesh.
            let tol = if ext == "glb" {
                1e-6 * diagonal(&mesh)
            } else {
                1e-6
            };
            assert!(err <= tol, "{name}.{ext}: position error {err:e} > {tol:e}");
            if ext != "glb" {
                assert_eq!(err, 0.0, "{name}.{ext}: f64 formats should be exact");
            }
        }
    }
}

/// STL has no shared vertices: it is welded on read, so vertex numbers follow the order of
/// first appearance, but the triangles come back in order with the same corners.
#[test]
fn round_trip_stl() {
    let dir = tempfile::tempdir().unwrap();
    for (name, mesh) in scenes() {
        let path = dir.path().join(format!("{name}.stl"));
        write_mesh(&path, &mesh).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * mesh.num_faces());
        assert!(
            !bytes.starts_with(b"solid"),
            "binary STL must not start with 'solid'"
        );
        let back = read(&path);
        assert_eq!(back.num_vertices(), mesh.num_vertices(), "{name}: welding");
        assert_eq!(back.num_faces(), mesh.num_faces());
        let tol = 1e-6 * diagonal(&mesh);
        // Corners match face by face, and the vertex map is one-to-one.
        let mut original_of = vec![usize::MAX; back.num_vertices()];
        for (f, (a, b)) in mesh.faces.iter().zip(&back.faces).enumerate() {
            for k in 0..3 {
                let d = (mesh.positions[a[k]] - back.positions[b[k]]).amax();
                assert!(d <= tol, "{name}: face {f} corner {k} moved by {d:e}");
                if original_of[b[k]] == usize::MAX {
                    original_of[b[k]] = a[k];
                }
                assert_eq!(original_of[b[k]], a[k], "{name}: inconsistent welding");
            }
        }
        // Order of first appearance.
        let mut next = 0;
        for f in &back.faces {
            for &v in f {
                assert!(v <= next, "{name}: vertex {v} numbered out of order");
                if v == next {
                    next += 1;
                }
            }
        }
    }
}

/// Optional normals and colours are written where the format holds them, and the file
/// still reads back as the same mesh.
#[test]
fn attributes_in_ply_and_glb() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = icosphere(2);
    let normals = mesh.vertex_normals();
    let colors: Vec<[u8; 3]> = (0..mesh.num_vertices())
        .map(|v| [(v % 256) as u8, 128, 255])
        .collect();
    let attrs = VertexAttributes {
        normals: Some(&normals),
        colors: Some(&colors),
    };
    let ply = dir.path().join("attrs.ply");
    write_mesh_with(&ply, &mesh, &attrs).unwrap();
    let bytes = std::fs::read(&ply).unwrap();
    let header_end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap();
    let header = std::str::from_utf8(&bytes[..header_end]).unwrap();
    for line in [
        "format binary_little_endian 1.0",
        "property double x",
        "property uchar red",
        "property float nx",
        "property list uchar int vertex_indices",
    ] {
        assert!(
            header.contains(line),
            "PLY header lacks '{line}':\n{header}"
        );
    }
    // x y z doubles + 3 uchar + 3 float per vertex, 13 bytes per face.
    let body = bytes.len() - header_end - 11;
    assert_eq!(
        body,
        mesh.num_vertices() * (24 + 3 + 12) + mesh.num_faces() * 13
    );
    let back = read(&ply);
    assert_eq!(back, mesh);

    let glb = dir.path().join("attrs.glb");
    write_mesh_with(&glb, &mesh, &attrs).unwrap();
    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(bytes.len() % 4, 0, "GLB chunks are padded to 4 bytes");
    let gltf = gltf::Gltf::from_slice(&bytes).expect("valid GLB");
    let primitive = gltf.meshes().next().unwrap().primitives().next().unwrap();
    assert!(primitive.get(&gltf::Semantic::Normals).is_some());
    assert!(primitive.get(&gltf::Semantic::Colors(0)).is_some());
    let positions = primitive.get(&gltf::Semantic::Positions).unwrap();
    assert!(positions.min().is_some() && positions.max().is_some());
    assert_eq!(
        primitive.indices().unwrap().data_type(),
        gltf::accessor::DataType::U32
    );
    let back = read(&glb);
    assert_eq!(back.faces, mesh.faces);
    assert!(max_position_error(&mesh, &back) < 1e-6);
}

#[test]
fn ascii_ply_with_extra_properties_and_elements() {
    let dir = tempfile::tempdir().unwrap();
    let text = "ply\r\nformat ascii 1.0\r\ncomment a quad and a triangle\r\n\
        element vertex 5\r\nproperty float32 x\r\nproperty float32 y\r\nproperty float32 z\r\n\
        property uchar red\r\nproperty list uchar int extra\r\n\
        element face 2\r\nproperty list uint8 int32 vertex_index\r\nproperty int flags\r\n\
        element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n\
        end_header\r\n\
        0 0 0 255 0\r\n1 0 0 255 2 7 8\r\n1 1 0 0 1 9\r\n0 1 0 0 0\r\n0.5 0.5 1.5e0 0 0\r\n\
        4 0 1 2 3 17\r\n3 2 4 3 0\r\n0 1\r\n";
    let path = write_file(dir.path(), "ascii.ply", text.as_bytes());
    let mesh = read(&path);
    assert_eq!(mesh.num_vertices(), 5);
    assert_eq!(mesh.faces, vec![[0, 1, 2], [0, 2, 3], [2, 4, 3]]);
    assert_eq!(mesh.positions[4], Vec3::new(0.5, 0.5, 1.5));
}

/// Big-endian binary PLY with assorted types, list properties in the vertex and in a
/// skipped element, and the face element before an unused trailing element.
#[test]
fn big_endian_binary_ply() {
    let dir = tempfile::tempdir().unwrap();
    let header = "ply\nformat binary_big_endian 1.0\n\
        element vertex 4\nproperty short id\nproperty float x\nproperty double y\n\
        property list uchar ushort junk\nproperty float z\n\
        element material 2\nproperty list ushort float coeffs\nproperty char tag\n\
        element face 2\nproperty uchar flags\nproperty list ushort uint vertex_indices\n\
        element camera 1\nproperty double fov\n\
        end_header\n";
    let mut bytes = header.as_bytes().to_vec();
    let verts: [[f64; 3]; 4] = [
        [0.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 3.0, 0.0],
        [0.0, 0.0, 4.5],
    ];
    for (i, v) in verts.iter().enumerate() {
        bytes.extend((i as i16).to_be_bytes());
        bytes.extend((v[0] as f32).to_be_bytes());
        bytes.extend(v[1].to_be_bytes());
        bytes.push(i as u8); // list of i ushorts
        for k in 0..i {
            bytes.extend((k as u16).to_be_bytes());
        }
        bytes.extend((v[2] as f32).to_be_bytes());
    }
    for n in [3u16, 0] {
        bytes.extend(n.to_be_bytes());
        for k in 0..n {
            bytes.extend((k as f32).to_be_bytes());
        }
        bytes.push(b'm');
    }
    for face in [[0u32, 2, 1], [0, 1, 3]] {
        bytes.push(1);
        bytes.extend(3u16.to_be_bytes());
        for v in face {
            bytes.extend(v.to_be_bytes());
        }
    }
    bytes.extend(60.0f64.to_be_bytes());
    let path = write_file(dir.path(), "big.ply", &bytes);
    let mesh = read(&path);
    assert_eq!(mesh.faces, vec![[0, 2, 1], [0, 1, 3]]);
    let expected: Vec<Vec3> = verts.iter().map(|v| Vec3::new(v[0], v[1], v[2])).collect();
    assert_eq!(mesh.positions, expected);

    // The same mesh, little endian, must give the same result.
    let le = header.replace("binary_big_endian", "binary_little_endian");
    let mut le_bytes = le.into_bytes();
    let body = &bytes[header.len()..];
    // Re-encode field by field: swap every multi-byte value by walking the same layout.
    let mut k = 0;
    let mut take = |n: usize, out: &mut Vec<u8>| {
        let mut v = body[k..k + n].to_vec();
        v.reverse();
        out.extend(v);
        k += n;
    };
    for i in 0..4 {
        take(2, &mut le_bytes);
        take(4, &mut le_bytes);
        take(8, &mut le_bytes);
        take(1, &mut le_bytes);
        for _ in 0..i {
            take(2, &mut le_bytes);
        }
        take(4, &mut le_bytes);
    }
    for n in [3, 0] {
        take(2, &mut le_bytes);
        for _ in 0..n {
            take(4, &mut le_bytes);
        }
        take(1, &mut le_bytes);
    }
    for _ in 0..2 {
        take(1, &mut le_bytes);
        take(2, &mut le_bytes);
        for _ in 0..3 {
            take(4, &mut le_bytes);
        }
    }
    take(8, &mut le_bytes);
    let path = write_file(dir.path(), "little.ply", &le_bytes);
    assert_eq!(read(&path), mesh);
}

#[test]
fn ascii_stl_is_welded() {
    let dir = tempfile::tempdir().unwrap();
    // A tetrahedron, outward, with mixed-case keywords and a -0 that welds with 0.
    let text = "solid tet\n\
        facet normal 0 0 -1\n outer loop\n  vertex 0 0 0\n  vertex 0 1 0\n  vertex 1 0 0\n endloop\nendfacet\n\
        facet normal 0 -1 0\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 0 0 1\n endloop\nendfacet\n\
        FACET NORMAL -1 0 0\n OUTER LOOP\n  VERTEX -0 0 0\n  VERTEX 0 0 1\n  VERTEX 0 1 0\n ENDLOOP\nENDFACET\n\
        facet normal 1 1 1\n outer loop\n  vertex 1 0 0\n  vertex 0 1 0\n  vertex 0 0 1e0\n endloop\nendfacet\n\
        endsolid tet\n";
    let path = write_file(dir.path(), "tet.stl", text.as_bytes());
    let mesh = read(&path);
    assert_eq!(mesh.num_vertices(), 4);
    assert_eq!(mesh.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [2, 1, 3]]);
    assert!(mesh.signed_volume() > 0.0);
}

/// A binary STL whose 80-byte header starts with "solid" is still binary (size decides).
#[test]
fn binary_stl_starting_with_solid() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = icosphere(1);
    let path = dir.path().join("a.stl");
    write_mesh(&path, &mesh).unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    bytes[..5].copy_from_slice(b"solid");
    let path = write_file(dir.path(), "solid_header.stl", &bytes);
    let back = read(&path);
    assert_eq!(back.num_faces(), mesh.num_faces());
    assert_eq!(back.num_vertices(), mesh.num_vertices());
}

#[test]
fn off_variants() {
    let dir = tempfile::tempdir().unwrap();
    let expected_faces = vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]];
    let cases = [
        // Counts on the header line, comments, CRLF.
        (
            "counts.off",
            "OFF 4 4 6 # counts here\r\n# comment\r\n0 0 0\r\n1 0 0\r\n0 1 0\r\n\r\n0 0 1\r\n\
             3 0 1 2\r\n3 0 2 3\r\n3 0 3 1\r\n3 1 3 2\r\n",
        ),
        // COFF: RGBA per vertex, and face colours after the indices.
        (
            "colors.off",
            "COFF\n4 4 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n\
             0 0 1 9 9 9 255\n3 0 1 2 1 0 0\n3 0 2 3\n3 0 3 1 0.5 0.5 0.5\n3 1 3 2\n",
        ),
        // NOFF: normals per vertex.
        (
            "normals.off",
            "NOFF\n4 4 0\n0 0 0 -1 -1 -1\n1 0 0 1 0 0\n0 1 0 0 1 0\n0 0 1 0 0 1\n\
             3 0 1 2\n3 0 2 3\n3 0 3 1\n3 1 3 2\n",
        ),
        // 4OFF: homogeneous coordinates.
        (
            "homogeneous.off",
            "4OFF\n4 4 0\n0 0 0 1\n2 0 0 2\n0 3 0 3\n0 0 0.5 0.5\n\
             3 0 1 2\n3 0 2 3\n3 0 3 1\n3 1 3 2\n",
        ),
        // nOFF with dimension 3, and no header keyword at all.
        (
            "ndim.off",
            "nOFF\n3\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n3 0 3 1\n3 1 3 2\n",
        ),
        (
            "nokeyword.off",
            "4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 2 3\n3 0 3 1\n3 1 3 2\n",
        ),
    ];
    for (name, text) in cases {
        let path = write_file(dir.path(), name, text.as_bytes());
        let mesh = read(&path);
        assert_eq!(mesh.faces, expected_faces, "{name}");
        assert_eq!(mesh.positions[3], Vec3::new(0.0, 0.0, 1.0), "{name}");
        assert_eq!(mesh.positions[1], Vec3::new(1.0, 0.0, 0.0), "{name}");
    }
    // A pentagon is fan-triangulated.
    let path = write_file(
        dir.path(),
        "pentagon.off",
        b"OFF\n5 1 0\n0 0 0\n1 0 0\n1.5 1 0\n0.5 2 0\n-0.5 1 0\n5 0 1 2 3 4\n",
    );
    assert_eq!(read(&path).faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
}

fn base64(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// A .gltf with a base64 buffer, a node hierarchy with TRS and matrix transforms, a mesh
/// used twice, a non-indexed triangle strip and a points primitive that is skipped.
#[test]
fn gltf_node_transforms_are_applied() {
    let dir = tempfile::tempdir().unwrap();
    // Three vertices of a unit right triangle; indices 0 1 2 as u16 (padded).
    let mut buf = Vec::new();
    for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            buf.extend(c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 0] {
        buf.extend(i.to_le_bytes());
    }
    // A strip of 4 vertices: a unit square in the xz plane.
    for v in [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
    ] {
        for c in v {
            buf.extend(c.to_le_bytes());
        }
    }
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 1,
  "scenes": [{{"nodes": [0]}}, {{"nodes": [1, 3]}}],
  "nodes": [
    {{"mesh": 0}},
    {{"translation": [10, 0, 0], "scale": [2, 2, 2], "children": [2]}},
    {{"mesh": 0, "rotation": [0, 0, 0.70710678, 0.70710678]}},
    {{"mesh": 1, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,-5,1]}}
  ],
  "meshes": [
    {{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}},
                     {{"attributes": {{"POSITION": 0}}, "mode": 0}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 2}}, "mode": 5}}]}}
  ],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{b64}"}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 6}},
    {{"buffer": 0, "byteOffset": 44, "byteLength": 48}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 0, 1]}}
  ]
}}"#,
        len = buf.len(),
        b64 = base64(&buf)
    );
    let path = write_file(dir.path(), "scene.gltf", json.as_bytes());
    let mesh = read(&path);
    // Scene 1: node 1 (T(10,0,0)·S(2)) → node 2 (rotation 90° about z) → mesh 0; node 3
    // (translation z −5) → mesh 1 (a strip of two triangles).
    assert_eq!(mesh.num_vertices(), 3 + 4);
    assert_eq!(mesh.faces, vec![[0, 1, 2], [3, 4, 5], [5, 4, 6]]);
    let expected = [
        Vec3::new(10.0, 0.0, 0.0),
        Vec3::new(10.0, 2.0, 0.0), // (1,0,0) rotated to (0,1,0), scaled by 2
        Vec3::new(8.0, 0.0, 0.0),  // (0,1,0) rotated to (−1,0,0)
        Vec3::new(0.0, 0.0, -5.0),
        Vec3::new(1.0, 0.0, -5.0),
        Vec3::new(0.0, 0.0, -4.0),
        Vec3::new(1.0, 0.0, -4.0),
    ];
    for (k, (p, q)) in mesh.positions.iter().zip(&expected).enumerate() {
        assert!((p - q).norm() < 1e-6, "vertex {k}: {p:?} != {q:?}");
    }

    // Without a default scene every scene is read (scene 0 adds an untransformed copy);
    // without scenes every mesh is read untransformed.
    let all_scenes = json.replace("\"scene\": 1,", "");
    let path = write_file(dir.path(), "all.gltf", all_scenes.as_bytes());
    let mesh = read(&path);
    assert_eq!(mesh.num_vertices(), 3 + 3 + 4);
    assert_eq!(mesh.positions[..3], [Vec3::zeros(), Vec3::x(), Vec3::y()]);

    let no_scenes = all_scenes.replace(r#""scenes": [{"nodes": [0]}, {"nodes": [1, 3]}],"#, "");
    assert_ne!(no_scenes, all_scenes);
    let path = write_file(dir.path(), "meshes.gltf", no_scenes.as_bytes());
    let mesh = read(&path);
    assert_eq!(mesh.num_vertices(), 3 + 4);
    assert_eq!(mesh.positions[4], Vec3::new(1.0, 0.0, 0.0));

    // A mirroring transform reverses the triangles (orientation kept outward).
    let mirrored = json.replace("\"scale\": [2, 2, 2]", "\"scale\": [-2, 2, 2]");
    let path = write_file(dir.path(), "mirror.gltf", mirrored.as_bytes());
    let mesh = read(&path);
    assert_eq!(mesh.faces[0], [0, 2, 1]);
}

/// External .bin buffers are found relative to the .gltf file (percent-encoded URI); a
/// non-indexed triangle fan; a second primitive with u8 indices sharing the first one's
/// POSITION accessor shares its vertices.
#[test]
fn gltf_external_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub dir");
    std::fs::create_dir(&sub).unwrap();
    let mut buf = Vec::new();
    // A unit square (4 corners), then the indices 1 3 2 as u8, padded.
    for c in [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0,
    ] {
        buf.extend(c.to_le_bytes());
    }
    buf.extend([1u8, 3, 2, 0]);
    std::fs::write(sub.join("square data.bin"), &buf).unwrap();
    let json = r#"{"asset": {"version": "2.0"},
      "meshes": [{"primitives": [
          {"attributes": {"POSITION": 0}, "mode": 6},
          {"attributes": {"POSITION": 0}, "indices": 1}]}],
      "buffers": [{"byteLength": 52, "uri": "square%20data.bin"}],
      "bufferViews": [{"buffer": 0, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 48, "byteLength": 3}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                     "min": [0, 0, 0], "max": [1, 1, 0]},
                    {"bufferView": 1, "componentType": 5121, "count": 3, "type": "SCALAR"}]}"#;
    let path = write_file(&sub, "square.gltf", json.as_bytes());
    let mesh = read(&path);
    assert_eq!(mesh.num_vertices(), 4);
    assert_eq!(mesh.faces, vec![[0, 1, 2], [0, 2, 3], [1, 3, 2]]);
    assert_eq!(mesh.positions[2], Vec3::new(1.0, 1.0, 0.0));
}
