//! Helpers shared by the subcommands: loading with warnings, output-path checks, JSON.

use fair::io::{read_mesh, ReadMesh};
use fair::mesh::validate::{repair, RepairOptions};
use fair::{Error, Result, TriMesh};
use std::path::Path;

/// Read a mesh, print its validation warnings on stderr (unless `quiet`), and repair what
/// was asked for.
pub fn load(path: &Path, repair_mesh: bool, quiet: bool) -> Result<TriMesh> {
    let ReadMesh { mut mesh, report } = read_mesh(path)?;
    if repair_mesh {
        let removed = repair(&mut mesh, RepairOptions::all());
        if !quiet {
            for w in removed.warnings() {
                eprintln!("fair: repaired {}: removed {w}", path.display());
            }
        }
    } else if !quiet {
        for w in report.warnings() {
            eprintln!(
                "fair: warning: {}: {w} (--repair removes them)",
                path.display()
            );
        }
    }
    Ok(mesh)
}

/// Refuse to write over the input unless `overwrite` is set, and check that the output's
/// format is known before any work is done.
pub fn check_output(input: &Path, output: &Path, overwrite: bool) -> Result<()> {
    fair::io::Format::writable_from_path(output)?;
    if !overwrite && same_file(input, output) {
        return Err(Error::BadInput(format!(
            "{}: output is the input file; pass --overwrite to replace it",
            output.display()
        )));
    }
    Ok(())
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Print one JSON object on stdout.
pub fn print_json(value: &serde_json::Value) {
    println!(
        "{}",
        serde_json::to_string_pretty(value).expect("JSON values always serialise")
    );
}
