//! `fair scene` and `fair info --json` through the binary.

use std::path::Path;
use std::process::Command;

fn fair(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fair"))
        .args(args)
        .output()
        .expect("run fair")
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = fair(&["info", path.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn info_json_has_the_contracted_fields() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("torus.obj");
    let out = fair(&[
        "scene",
        "torus",
        "--nu",
        "24",
        "--nv",
        "12",
        "-o",
        path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = info_json(&path);
    for key in [
        "vertices",
        "faces",
        "edges",
        "boundary_edges",
        "boundary_loops",
        "boundary_loop_lengths",
        "components",
        "euler_characteristic",
        "genus",
        "manifold",
        "mesh_size_h",
        "mean_edge_length",
        "min_angle_deg",
        "bbox",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["vertices"], 288);
    assert_eq!(v["faces"], 576);
    assert_eq!(v["edges"], 864);
    assert_eq!(v["euler_characteristic"], 0);
    assert_eq!(v["genus"], 1);
    assert_eq!(v["manifold"], true);
    assert_eq!(v["boundary_loops"], 0);
    assert!((v["bbox"]["max"][0].as_f64().unwrap() - 3.0).abs() < 1e-12);
}

#[test]
fn info_on_a_sphere_with_a_cap_removed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cap.obj");
    let out = fair(&[
        "scene",
        "sphere-cap",
        "--level",
        "3",
        "--cap",
        "0.5",
        "-o",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    check_cap(&info_json(&path));
}

fn check_cap(v: &serde_json::Value) {
    assert_eq!(v["boundary_loops"], 1);
    assert_eq!(v["euler_characteristic"], 1);
    assert_eq!(v["genus"], serde_json::Value::Null);
    assert_eq!(
        v["boundary_loop_lengths"][0], v["boundary_edges"],
        "one loop holds every boundary edge"
    );
}

#[test]
fn usage_errors_exit_with_code_two() {
    let out = fair(&["info"]);
    assert_eq!(out.status.code(), Some(2));
    let out = fair(&["scene", "no-such-scene", "-o", "x.obj"]);
    assert_eq!(out.status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("x.xyz");
    let out = fair(&["scene", "icosphere", "-o", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown extension"));
    assert!(!bad.exists());
}

/// A reader that closes its end of the pipe early (`fair info M | head -1`) ends the
/// command quietly (SIGPIPE, as for any Unix filter), never with a panic.
#[cfg(unix)]
#[test]
fn a_closed_stdout_is_no_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("sphere.obj");
    fair::io::write_mesh(&mesh, &fair::scenes::icosphere(6)).unwrap();
    for args in [&["info"][..], &["info", "--json"], &["energy", "--json"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fair"))
            .args(args)
            .arg(&mesh)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        let quiet_end = out.status.success() || out.status.signal() == Some(libc_sigpipe());
        assert!(quiet_end, "{args:?}: {:?} {stderr}", out.status);
    }
}

#[cfg(unix)]
fn libc_sigpipe() -> i32 {
    13 // SIGPIPE on every Unix this runs on (POSIX fixes the value on Linux and BSDs)
}

/// A stdout that cannot be written (`> /dev/full`) is an error with exit code 1 and a
/// message, not a panic.
#[cfg(target_os = "linux")]
#[test]
fn an_unwritable_stdout_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("sphere.obj");
    fair::io::write_mesh(&mesh, &fair::scenes::icosphere(2)).unwrap();
    let out_mesh = dir.path().join("out.obj");
    let runs: [Vec<&std::ffi::OsStr>; 3] = [
        vec!["info".as_ref(), mesh.as_os_str()],
        vec!["energy".as_ref(), mesh.as_os_str(), "--json".as_ref()],
        vec![
            mesh.as_os_str(),
            "-o".as_ref(),
            out_mesh.as_os_str(),
            "--json".as_ref(),
        ],
    ];
    for args in runs {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_fair"))
            .args(&args)
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains("cannot write to stdout"), "{stderr}");
    }
}
