//! Every input the reader fuzzers (fuzz/, see fuzz/README.md) found to crash, hang or
//! blow up memory, kept under tests/data/fuzz/<reader>/ and run here: each must come back
//! from its reader, and from `read_mesh` (reader plus validation), as Ok or Err without a
//! panic and in bounded time. CI runs these files, not the fuzzer.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Far above any of these inputs' run time now (at most a second or two in a debug build),
/// far below what the quadratic ones took before their fix (minutes).
const TIME_LIMIT: Duration = Duration::from_secs(20);

/// The reader folders, their extension and their reader.
type Reader = fn(&[u8], &str, &Path) -> fair::Result<fair::TriMesh>;
const READERS: [(&str, &str, Reader); 6] = [
    ("obj", "obj", |b, s, _| fair::io::obj::read(b, s)),
    ("ply", "ply", |b, s, _| fair::io::ply::read(b, s)),
    ("off", "off", |b, s, _| fair::io::off::read(b, s)),
    ("stl", "stl", |b, s, _| fair::io::stl::read(b, s)),
    ("glb", "glb", fair::io::gltf::read),
    ("gltf", "gltf", fair::io::gltf::read),
];

fn folder(reader: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(reader)
}

fn files(reader: &str) -> Vec<PathBuf> {
    let dir = folder(reader);
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.expect("read the regression folder").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

/// Run `f`, turning a panic into a message naming `what`, and check its run time.
fn returns<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let result = catch_unwind(AssertUnwindSafe(f))
        .unwrap_or_else(|_| panic!("{what}: the reader panicked (see the message above)"));
    let elapsed = start.elapsed();
    assert!(
        elapsed < TIME_LIMIT,
        "{what}: took {elapsed:?} (a hang: limit {TIME_LIMIT:?})"
    );
    result
}

#[test]
fn every_fuzz_regression_returns() {
    let scratch = tempfile::tempdir().expect("temporary folder");
    let mut count = 0;
    for (reader, ext, read) in READERS {
        for path in files(reader) {
            count += 1;
            let bytes = std::fs::read(&path).expect("read the regression file");
            let what = path.display().to_string();
            // The reader itself, with external glTF buffers relative to the file's folder.
            let base = path.parent().expect("a folder");
            let direct = returns(&what, || read(&bytes, &what, base));
            // read_mesh on a copy with the reader's extension: dispatch and validation.
            let copy = scratch.path().join(format!("input.{ext}"));
            std::fs::write(&copy, &bytes).expect("write the copy");
            let full = returns(&what, || fair::io::read_mesh(&copy));
            // read_mesh fails whenever the reader does (it then validates).
            if direct.is_err() {
                assert!(
                    full.is_err(),
                    "{what}: the reader failed but read_mesh did not"
                );
            }
            if let Ok(read) = full {
                let n = read.mesh.num_vertices();
                assert!(
                    read.mesh.faces.iter().flatten().all(|&v| v < n),
                    "{what}: an accepted mesh has an index out of range"
                );
                assert!(
                    read.mesh
                        .positions
                        .iter()
                        .all(|p| p.x.is_finite() && p.y.is_finite() && p.z.is_finite()),
                    "{what}: an accepted mesh has a non-finite position"
                );
            }
        }
    }
    println!("{count} fuzz regression files returned");
}

/// What the fix of each hand-made regression changed, checked directly (run time alone
/// would not show a regression of every one of them reliably).
#[test]
fn hand_made_regressions_keep_their_fixed_behaviour() {
    enum Expect {
        /// An error whose message contains this.
        Err(&'static str),
        /// A mesh of this many vertices.
        Vertices(usize),
    }
    let cases = [
        ("ply", "many_elements_quadratic.ply", Expect::Vertices(3)),
        // Refused before opening: these read forever (or waited for input forever).
        (
            "gltf",
            "buffer_uri_dev_zero.gltf",
            Expect::Err("not a regular file"),
        ),
        (
            "gltf",
            "buffer_uri_relative_dev_zero.gltf",
            Expect::Err("not a regular file"),
        ),
        (
            "gltf",
            "buffer_uri_folder.gltf",
            Expect::Err("not a regular file"),
        ),
        // A root reached by an earlier scene is one instance, not one per scene.
        ("gltf", "scenes_times_nodes.gltf", Expect::Vertices(4)),
        (
            "gltf",
            "instances_times_primitives.gltf",
            Expect::Err("mesh primitives"),
        ),
        // 4.4 M vertices and triangles from 35 kB: over the instancing limit's floor.
        (
            "gltf",
            "instancing_chain.gltf",
            Expect::Err("instances its meshes"),
        ),
    ];
    for (reader, name, expect) in cases {
        let path = folder(reader).join(name);
        let what = path.display().to_string();
        let result = returns(&what, || fair::io::read_mesh(&path));
        match (expect, result) {
            (Expect::Err(text), Err(e)) => {
                assert!(
                    e.to_string().contains(text),
                    "{what}: unexpected error: {e}"
                )
            }
            (Expect::Vertices(n), Ok(read)) => {
                assert_eq!(read.mesh.num_vertices(), n, "{what}: vertex count")
            }
            (Expect::Err(text), Ok(_)) => panic!("{what}: read, expected an error ({text})"),
            (Expect::Vertices(_), Err(e)) => panic!("{what}: {e}"),
        }
    }
    // /dev/stdin is refused too when it is not a regular file (a terminal or a pipe); a
    // test run may have it redirected from a file, so only its return is checked.
    let stdin = folder("gltf").join("buffer_uri_dev_stdin.gltf");
    let _ = returns(&stdin.display().to_string(), || fair::io::read_mesh(&stdin));
}

/// Every file under tests/data/fuzz/ sits in a reader's folder (a misplaced file would
/// silently not run).
#[test]
fn every_fuzz_regression_is_in_a_reader_folder() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    for entry in std::fs::read_dir(&root).expect("tests/data/fuzz exists") {
        let path = entry.expect("read tests/data/fuzz").path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_file() {
            assert!(
                name == "README.md" || name == "generate.py",
                "{}: not in a reader folder",
                path.display()
            );
            continue;
        }
        assert!(
            READERS.iter().any(|(reader, _, _)| *reader == name),
            "{}: not a reader folder (expected one of obj ply off stl glb gltf)",
            path.display()
        );
    }
}
