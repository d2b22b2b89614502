//! The bad-input corpus under tests/data/bad/ (regenerate with
//! `python3 tests/data/bad/generate.py`): every file gives `Error::BadInput` with its
//! specific message through the library, and exit code 2 with a one-line error naming the
//! file and no output file through `fair info` and `fair convert`. Also: the output may
//! not replace the input without `--overwrite`, and mutated files never panic a reader.

use fair::io::read_mesh;
use fair::util::SplitMix64;
use fair::Error;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Each corpus file and a substring its error message must contain.
const CASES: &[(&str, &str)] = &[
    // Missing file, unknown or no extension.
    ("missing.obj", "cannot read"),
    ("unknown_extension.xyz", "unknown extension '.xyz'"),
    ("no_extension", "no file extension"),
    // Empty files.
    ("empty.obj", "empty file"),
    ("empty.ply", "empty file"),
    ("empty.off", "empty file"),
    ("empty.stl", "empty file"),
    ("empty.glb", "empty file"),
    // Vertices but no faces.
    ("no_faces.obj", "4 vertices but no faces"),
    ("no_faces.ply", "3 vertices but no faces"),
    ("no_faces.off", "4 vertices but no faces"),
    ("no_faces.stl", "no triangles"),
    ("no_faces.gltf", "no triangle primitives"),
    // NaN or infinite coordinates, with the line or element.
    ("nan_coordinate.obj", ":3: non-finite coordinate 'nan'"),
    (
        "infinite_coordinate.obj",
        ":3: non-finite coordinate '1e999'",
    ),
    ("nan_coordinate.ply", "vertex 2 of 3: non-finite coordinate"),
    (
        "infinite_coordinate.ply",
        ":13: vertex 3 of 4: non-finite coordinate",
    ),
    (
        "nan_coordinate.off",
        ":5: vertex 2 has a non-finite coordinate",
    ),
    (
        "infinite_coordinate.off",
        ":6: vertex 3 has a non-finite coordinate",
    ),
    (
        "nan_coordinate.stl",
        "triangle 1: corner 1 has a non-finite coordinate",
    ),
    ("nan_coordinate.glb", "vertex 2 has a non-finite coordinate"),
    // Face index out of range.
    ("index_out_of_range.obj", ":6: face index 9 out of range"),
    (
        "index_out_of_range.ply",
        ":15: face 1 of 2: vertex index 7 out of range",
    ),
    (
        "index_out_of_range.off",
        ":8: face 1: vertex index 4 out of range",
    ),
    (
        "index_out_of_range.gltf",
        "index 11 refers to vertex 9, out of range",
    ),
    // Face with a repeated vertex.
    ("repeated_vertex.obj", ":5: face repeats vertex 2"),
    ("repeated_vertex.ply", "face 1 of 2: repeats vertex 1"),
    ("repeated_vertex.off", ":8: face 1 repeats vertex 3"),
    (
        "repeated_vertex.stl",
        ":9: facet: two corners have identical coordinates",
    ),
    ("repeated_vertex.gltf", "triangle 3 repeats a vertex"),
    // Truncated files.
    (
        "truncated_binary.ply",
        "face 2 of 4: truncated binary little-endian PLY",
    ),
    (
        "truncated_binary_vertices.ply",
        "truncated file or absurd count",
    ),
    ("truncated_header.ply", "no 'end_header' line"),
    ("truncated_binary.stl", "truncated binary STL"),
    ("truncated_ascii.stl", "truncated ASCII STL"),
    (
        "truncated.off",
        "truncated OFF: the file ends after 2 of 4 faces",
    ),
    ("truncated.glb", "truncated GLB"),
    // Binary garbage.
    ("garbage.obj", ":1: binary data in a text OBJ file"),
    ("garbage.ply", "not a PLY file"),
    ("garbage.off", "binary data in an OFF file"),
    ("garbage.stl", "not an STL file"),
    ("garbage.glb", "not a glTF file"),
    // Absurd counts in headers (must not be allocated).
    ("absurd_count.ply", "claims 1000000000000 'vertex' entries"),
    (
        "absurd_face_count.ply",
        "claims 1000000000000 'face' entries",
    ),
    ("absurd_count.off", "claims 1000000000000 vertices"),
    ("absurd_count.stl", "claims 4000000000 triangles"),
    ("absurd_count.gltf", "claims 1000000000000 elements"),
    ("absurd_index_count.glb", "claims 300000000000 elements"),
    // glTF structure.
    ("invalid_json.gltf", "invalid glTF"),
    ("missing_buffer.gltf", "cannot read"),
    ("bad_reference.gltf", "refers to accessor 99"),
    ("node_cycle.gltf", "reached twice"),
];

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad")
}

#[test]
fn every_corpus_file_has_a_case() {
    let mut files: Vec<String> = std::fs::read_dir(corpus())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name != "generate.py")
        .collect();
    files.sort();
    let mut cases: Vec<String> = CASES
        .iter()
        .filter(|(name, _)| *name != "missing.obj")
        .map(|(name, _)| name.to_string())
        .collect();
    cases.sort();
    assert_eq!(files, cases, "corpus files and CASES differ");
    assert!(!corpus().join("missing.obj").exists());
}

#[test]
fn library_gives_specific_bad_input_errors() {
    for &(name, expected) in CASES {
        let path = corpus().join(name);
        match read_mesh(&path) {
            Ok(_) => panic!("{name}: read without error"),
            Err(Error::BadInput(msg)) => {
                assert!(
                    msg.starts_with(&path.display().to_string()),
                    "{name}: message does not start with the file: {msg}"
                );
                assert!(
                    msg.contains(expected),
                    "{name}: message lacks '{expected}': {msg}"
                );
                assert!(!msg.contains('\n'), "{name}: multi-line message: {msg}");
            }
            Err(other) => panic!("{name}: not BadInput: {other:?}"),
        }
    }
}

/// Run `fair ARGS`: exit code and stderr.
fn fair(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fair"))
        .args(args)
        .output()
        .expect("run fair");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run `fair convert INPUT -o OUTPUT EXTRA…`: exit code and stderr.
fn convert(input: &Path, output: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let mut args = vec![
        "convert".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        output.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    fair(&args)
}

/// The names of the files in `dir`.
fn file_names(dir: &Path) -> Vec<std::ffi::OsString> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect()
}

fn assert_one_line_error(name: &str, what: &str, stderr: &str, path: &Path) {
    let text = stderr.strip_suffix('\n').unwrap_or(stderr);
    assert!(
        !text.contains('\n'),
        "{name}: {what}: stderr is not one line:\n{stderr}"
    );
    assert!(
        text.starts_with("fair: error:"),
        "{name}: {what}: stderr does not start with 'fair: error:': {stderr}"
    );
    assert!(
        text.contains(&path.display().to_string()),
        "{name}: {what}: stderr does not name the file: {stderr}"
    );
}

#[test]
fn cli_exits_2_with_one_line_and_no_output() {
    for &(name, expected) in CASES {
        let path = corpus().join(name);
        let (code, stderr) = fair(&["info".as_ref(), path.as_os_str()]);
        assert_eq!(
            code,
            Some(2),
            "{name}: fair info exit code; stderr: {stderr}"
        );
        assert_one_line_error(name, "info", &stderr, &path);
        assert!(stderr.contains(expected), "{name}: info: {stderr}");

        let out_dir = tempfile::tempdir().unwrap();
        let out = out_dir.path().join("out.obj");
        let (code, stderr) = convert(&path, &out, &[]);
        assert_eq!(
            code,
            Some(2),
            "{name}: fair convert exit code; stderr: {stderr}"
        );
        assert_one_line_error(name, "convert", &stderr, &path);
        let left = file_names(out_dir.path());
        assert!(
            left.is_empty(),
            "{name}: convert left files behind: {left:?}"
        );
    }
}

#[test]
fn convert_refuses_to_replace_its_input_without_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mesh.obj");
    fair::io::write_mesh(&path, &fair::scenes::icosphere(1)).unwrap();
    let before = std::fs::read(&path).unwrap();

    let (code, stderr) = convert(&path, &path, &[]);
    assert_eq!(code, Some(2), "stderr: {stderr}");
    assert_one_line_error("same path", "convert", &stderr, &path);
    assert!(stderr.contains("--overwrite"), "{stderr}");
    assert_eq!(std::fs::read(&path).unwrap(), before, "input was modified");

    // The same file through another spelling of its path is refused too.
    let other = dir.path().join(".").join("mesh.obj");
    let (code, _) = convert(&path, &other, &[]);
    assert_eq!(code, Some(2));

    let (code, stderr) = convert(&path, &path, &["--overwrite"]);
    assert_eq!(code, Some(0), "stderr: {stderr}");
    assert_eq!(read_mesh(&path).unwrap().mesh, fair::scenes::icosphere(1));
    assert_eq!(
        file_names(dir.path()),
        vec![std::ffi::OsString::from("mesh.obj")]
    );

    // An output format that does not exist is refused before any work.
    let out = dir.path().join("out.xyz");
    let (code, stderr) = convert(&path, &out, &[]);
    assert_eq!(code, Some(2), "stderr: {stderr}");
    assert!(!out.exists());

    // .gltf is read-only: writing it is a usage error, with no file left behind.
    let out = dir.path().join("out.gltf");
    let (code, stderr) = convert(&path, &out, &[]);
    assert_eq!(code, Some(2), "stderr: {stderr}");
    assert!(stderr.contains(".glb"), "{stderr}");
    assert_eq!(
        file_names(dir.path()),
        vec![std::ffi::OsString::from("mesh.obj")]
    );
}

/// The mutation test's generator: `fair::util::SplitMix64`, drawing indices below `n`.
struct Rng(SplitMix64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        (self.0.next_u64() % n.max(1) as u64) as usize
    }
}

/// Valid files to mutate: every written format, plus ASCII PLY, ASCII STL and a .gltf with
/// a base64 buffer. Each is (extension, bytes).
fn mutation_seeds(dir: &Path) -> Vec<(&'static str, Vec<u8>)> {
    let mesh = fair::scenes::icosphere(1);
    let mut seeds = Vec::new();
    for ext in ["obj", "ply", "off", "stl", "glb"] {
        let path = dir.join(format!("seed.{ext}"));
        fair::io::write_mesh(&path, &mesh).unwrap();
        seeds.push((ext, std::fs::read(&path).unwrap()));
    }
    seeds.push((
        "ply",
        b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
          property float z\nproperty list uchar int junk\nelement face 4\n\
          property list uchar int vertex_indices\nend_header\n0 0 0 0\n1 0 0 1 5\n\
          0 1 0 0\n0 0 1 2 1 2\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
            .to_vec(),
    ));
    let mut stl = String::from("solid s\n");
    for f in &mesh.faces {
        stl.push_str("facet normal 0 0 0\nouter loop\n");
        for &v in f {
            let p = mesh.positions[v];
            stl.push_str(&format!("vertex {} {} {}\n", p.x, p.y, p.z));
        }
        stl.push_str("endloop\nendfacet\n");
    }
    stl.push_str("endsolid s\n");
    seeds.push(("stl", stl.into_bytes()));
    let mut buf = Vec::new();
    for p in &mesh.positions {
        for c in [p.x, p.y, p.z] {
            buf.extend((c as f32).to_le_bytes());
        }
    }
    let positions_len = buf.len();
    for f in &mesh.faces {
        for &v in f {
            buf.extend((v as u16).to_le_bytes());
        }
    }
    use base64::Engine;
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"children":[1],"scale":[2,2,2]}},{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"mode":4}}]}}],
        "buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}],
        "bufferViews":[{{"buffer":0,"byteLength":{positions_len}}},
          {{"buffer":0,"byteOffset":{positions_len},"byteLength":{}}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3",
          "min":[-1,-1,-1],"max":[1,1,1]}},
          {{"bufferView":1,"componentType":5123,"count":{},"type":"SCALAR"}}]}}"#,
        buf.len(),
        base64::engine::general_purpose::STANDARD.encode(&buf),
        buf.len() - positions_len,
        mesh.num_vertices(),
        3 * mesh.num_faces()
    );
    seeds.push(("gltf", json.into_bytes()));
    seeds
}

/// Read `bytes` with the reader of extension `ext` (a .gltf's buffers relative to `dir`).
fn read_as(ext: &str, bytes: &[u8], source: &str, dir: &Path) -> fair::Result<fair::TriMesh> {
    match ext {
        "obj" => fair::io::obj::read(bytes, source),
        "ply" => fair::io::ply::read(bytes, source),
        "off" => fair::io::off::read(bytes, source),
        "stl" => fair::io::stl::read(bytes, source),
        _ => fair::io::gltf::read(bytes, source, dir),
    }
}

/// Truncated, bit-flipped and byte-overwritten variants of valid files in every format
/// give errors or meshes, never a panic (each reader is called directly, then the result
/// is validated as `read_mesh` would). `FAIR_MUTATION_ROUNDS` sets the rounds per seed.
#[test]
fn mutated_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let rounds: usize = std::env::var("FAIR_MUTATION_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(1500);
    let mut rng = Rng(SplitMix64::new(12345));
    for (seed, (ext, valid)) in mutation_seeds(dir.path()).into_iter().enumerate() {
        let source = format!("seed{seed}.{ext}");
        let mesh = read_as(ext, &valid, &source, dir.path())
            .unwrap_or_else(|e| panic!("{source}: the seed does not read: {e}"));
        fair::mesh::validate::validate(&mesh, &source).unwrap();
        for round in 0..rounds {
            let mut bytes = valid.clone();
            match round % 4 {
                0 => bytes.truncate(rng.below(bytes.len())),
                1 => {
                    for _ in 0..1 + rng.below(4) {
                        let k = rng.below(bytes.len());
                        bytes[k] ^= 1 << rng.below(8);
                    }
                }
                2 => {
                    for _ in 0..1 + rng.below(8) {
                        let k = rng.below(bytes.len());
                        bytes[k] = [0, 0xff, b'\n', b' ', b'-', b'9', b'e', 0x80][rng.below(8)];
                    }
                }
                _ => {
                    // Overwrite a 4-byte word with a large or negative number (counts,
                    // lengths, offsets, indices).
                    let k = rng.below(bytes.len().saturating_sub(4));
                    let v: u32 = [u32::MAX, 0x8000_0000, 0x7fff_ffff, 1 << 20][rng.below(4)];
                    bytes[k..k + 4].copy_from_slice(&v.to_le_bytes());
                }
            }
            let source = format!("mutant{round}-of-seed{seed}.{ext}");
            match read_as(ext, &bytes, &source, dir.path()) {
                Ok(m) => {
                    let _ = fair::mesh::validate::validate(&m, &source);
                }
                Err(Error::BadInput(msg)) => {
                    assert!(msg.starts_with(&source), "{msg}");
                    assert!(!msg.contains('\n'), "{msg}");
                }
                Err(other) => panic!("{source}: not BadInput: {other:?}"),
            }
        }
    }
}
