//! `fair IN -o OUT --fill-holes` end to end: the JSON contract and exit codes.

mod holes_support;

use holes_support::assert_one_hole_filled_json;
use std::process::Command;

fn fair() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fair"))
}

#[test]
fn fill_holes_json_contract_and_exit_codes() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cap.obj");
    let output = dir.path().join("filled.obj");
    let status = fair()
        .args(["scene", "sphere-cap", "--level", "4", "-o"])
        .arg(&input)
        .status()
        .unwrap();
    assert!(status.success());

    let out = fair()
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .args(["--fill-holes", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_one_hole_filled_json(&v);
    let filled = fair::io::read_mesh(&output).unwrap().mesh;
    let t = fair::mesh::Topology::build(&filled);
    assert!(t.is_closed() && t.is_manifold());

    // Options that need --fill-holes are usage errors without it.
    let out = fair()
        .arg(&input)
        .arg("-o")
        .arg(&output)
        .args(["--max-hole-edges", "10"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));

    // --pinched refuse on a mesh without pinched vertices is fine; a missing input is 2.
    let out = fair()
        .arg(dir.path().join("missing.obj"))
        .arg("-o")
        .arg(&output)
        .arg("--fill-holes")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
