//! Running the `fair` binary from the CLI tests: a call, a success check, path text and
//! generated scenes.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `fair ARGS`.
pub fn fair(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fair"))
        .args(args)
        .output()
        .expect("run fair")
}

/// Assert that the run succeeded, showing its stderr otherwise.
pub fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A path as an argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `fair scene NAME PARAMS -o DIR/FILE`, checked; returns the file's path.
pub fn scene(dir: &Path, file: &str, name: &str, params: &[&str]) -> PathBuf {
    let path = dir.join(file);
    let mut args = vec!["scene", name];
    args.extend_from_slice(params);
    args.extend_from_slice(&["-o", s(&path)]);
    ok(&fair(&args));
    path
}
