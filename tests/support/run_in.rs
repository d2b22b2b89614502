//! Run the `fair` binary in a folder and require success (shared by the document tests).

use std::path::Path;
use std::process::{Command, Output};

/// Run `fair args…` in `dir`; panics with its stderr unless it succeeds.
pub fn fair(dir: &Path, args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_fair"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run fair");
    assert!(
        out.status.success(),
        "fair {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
