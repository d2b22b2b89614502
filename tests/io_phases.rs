//! Pins the behaviour of the phases the glTF accessor reader and the ASCII STL parser are
//! split into: sparse substitution and its bounds checks, stride checks, and the ASCII STL
//! errors with their line numbers (facet, loop and vertex parsing), through the library.

use fair::io::read_mesh;
use fair::Vec3;
use serde_json::{json, Value};
use std::path::PathBuf;

/// A fresh scratch folder for this test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fair_io_phases_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Little-endian f32 bytes of `values`.
fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// A one-square glTF with an embedded buffer: positions (view 0), u16 indices (view 1),
/// and one spare VEC3 (2, 3, 4) (view 2) for sparse values.
fn square() -> Value {
    use base64::Engine as _;
    let mut buf = f32_bytes(&[0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.]);
    for i in [0u16, 1, 2, 0, 2, 3, 0] {
        buf.extend_from_slice(&i.to_le_bytes());
    }
    buf.extend(f32_bytes(&[2., 3., 4.]));
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&buf)
    );
    json!({
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "buffers": [{"byteLength": buf.len(), "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 48},
            {"buffer": 0, "byteOffset": 48, "byteLength": 12},
            {"buffer": 0, "byteOffset": 62, "byteLength": 12}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 1]},
            {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}
        ]
    })
}

/// Write `bytes` as `name.ext` in a scratch folder and read it.
fn read_file(name: &str, ext: &str, bytes: &[u8]) -> fair::Result<fair::io::ReadMesh> {
    let path = scratch(name).join(format!("{name}.{ext}"));
    std::fs::write(&path, bytes).unwrap();
    read_mesh(&path)
}

/// The error message of reading `bytes` as `name.ext`, which must be an error.
fn read_error(name: &str, ext: &str, bytes: &[u8]) -> String {
    match read_file(name, ext, bytes) {
        Ok(_) => panic!("{name}.{ext}: read without error"),
        Err(e) => e.to_string(),
    }
}

/// Write `doc` as `name.gltf` and read it.
fn read_gltf(name: &str, doc: &Value) -> fair::Result<fair::io::ReadMesh> {
    read_file(name, "gltf", &serde_json::to_vec(doc).unwrap())
}

/// The error message of reading `doc` as `name.gltf`.
fn gltf_error(name: &str, doc: &Value) -> String {
    read_error(name, "gltf", &serde_json::to_vec(doc).unwrap())
}

#[test]
fn sparse_values_replace_the_indexed_elements() {
    let mut doc = square();
    // Replace element 0 (the first u16 index of view 1 is 0) by (2, 3, 4).
    doc["accessors"][0]["sparse"] = json!({
        "count": 1,
        "indices": {"bufferView": 1, "componentType": 5123},
        "values": {"bufferView": 2}
    });
    let read = read_gltf("sparse_ok", &doc).unwrap();
    let p = &read.mesh.positions;
    assert_eq!(p.len(), 4);
    assert!(p.contains(&Vec3::new(2.0, 3.0, 4.0)), "{p:?}");
    assert!(!p.contains(&Vec3::new(0.0, 0.0, 0.0)), "{p:?}");
    assert!(p.contains(&Vec3::new(1.0, 0.0, 0.0)), "{p:?}");
}

#[test]
fn sparse_counts_and_extents_are_checked() {
    let mut doc = square();
    doc["accessors"][0]["sparse"] = json!({
        "count": 5,
        "indices": {"bufferView": 1, "componentType": 5123},
        "values": {"bufferView": 2}
    });
    let e = gltf_error("sparse_count", &doc);
    assert!(
        e.ends_with("accessor 0: sparse count 5 exceeds the accessor's count 4"),
        "{e}"
    );
    doc["accessors"][0]["sparse"]["count"] = json!(2);
    let e = gltf_error("sparse_extent", &doc);
    assert!(
        e.ends_with("accessor 0: sparse data for 2 elements exceeds its buffer views"),
        "{e}"
    );
    // From byte 10 of view 1 the sparse index is its sixth u16, 3: in range for 4
    // elements, out of range once the accessor has 3.
    doc["accessors"][0]["sparse"] = json!({
        "count": 1,
        "indices": {"bufferView": 1, "byteOffset": 10, "componentType": 5123},
        "values": {"bufferView": 2}
    });
    let read = read_gltf("sparse_last", &doc).unwrap();
    assert!(read.mesh.positions.contains(&Vec3::new(2.0, 3.0, 4.0)));
    doc["accessors"][1]["count"] = json!(3);
    doc["accessors"][0]["count"] = json!(3);
    doc["accessors"][0]["max"] = json!([1, 1, 0]);
    let e = gltf_error("sparse_range", &doc);
    assert!(
        e.ends_with("accessor 0: sparse index 3 out of range (3 elements)"),
        "{e}"
    );
}

#[test]
fn stride_and_count_are_checked() {
    let mut doc = square();
    doc["bufferViews"][0]["byteStride"] = json!(8);
    let e = gltf_error("stride", &doc);
    assert!(
        e.ends_with("accessor 0: byte stride 8 is smaller than an element (12 bytes)"),
        "{e}"
    );
    let mut doc = square();
    doc["accessors"][0]["type"] = json!("VEC2");
    let e = gltf_error("type", &doc);
    assert!(
        e.ends_with("accessor 0: has type Vec2, expected VEC3"),
        "{e}"
    );
    let mut doc = square();
    doc["accessors"][0]["byteOffset"] = json!(40);
    let e = gltf_error("offset", &doc);
    assert!(
        e.ends_with(
            "accessor 0: claims 4 elements from offset 40 (stride 12), but buffer view 0 \
             has only 48 bytes (truncated file or absurd count)"
        ),
        "{e}"
    );
}

/// Two facets, the second a quad.
const ASCII: &str = "solid t\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  \
vertex 0 1 0\n endloop\nendfacet\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 0 1 \
0\n  vertex 0 0 1\n  vertex 1 1 1\n endloop\nendfacet\nendsolid t\n";

#[test]
fn ascii_stl_facets_are_fanned_and_welded_in_any_case() {
    for (name, text) in [
        ("lower", ASCII.to_string()),
        ("upper", ASCII.to_uppercase()),
    ] {
        let read = read_file(name, "stl", text.as_bytes()).unwrap();
        assert_eq!(read.mesh.num_vertices(), 5, "{name}");
        assert_eq!(
            read.mesh.faces,
            vec![[0, 1, 2], [0, 2, 3], [0, 3, 4]],
            "{name}"
        );
    }
}

#[test]
fn ascii_stl_errors_name_their_line() {
    let cases: [(&str, String, &str); 7] = [
        (
            "two_vertices",
            ASCII.replacen("  vertex 0 1 0\n endloop", " endloop", 1),
            "two_vertices.stl:2: facet has 2 vertices, needs 3",
        ),
        (
            "two_coordinates",
            ASCII.replace("vertex 1 0 0", "vertex 1 0"),
            "two_coordinates.stl:5: vertex has 2 coordinates, needs 3",
        ),
        (
            "nan",
            ASCII.replace("vertex 1 0 0", "vertex 1 nan 0"),
            "nan.stl:5: non-finite coordinate (1 NaN 0)",
        ),
        (
            "bad_number",
            ASCII.replace("vertex 1 0 0", "vertex 1 x 0"),
            "bad_number.stl:5: bad coordinate 'x'",
        ),
        (
            "keyword",
            ASCII.replacen(" outer loop", " vertex 0 0 0", 1),
            "keyword.stl:3: unexpected 'vertex' in ASCII STL",
        ),
        (
            "repeated",
            ASCII.replacen("vertex 1 0 0", "vertex 0 0 0", 1),
            "repeated.stl:2: facet: two corners have identical coordinates",
        ),
        (
            "truncated",
            ASCII[..120].to_string(),
            "truncated.stl: truncated ASCII STL: the file ends inside the facet of line 9",
        ),
    ];
    for (name, text, expected) in cases {
        let e = read_error(name, "stl", text.as_bytes());
        assert!(e.contains(expected), "{name}: {e}");
    }
}
