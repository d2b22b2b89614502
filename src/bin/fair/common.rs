//! Helpers shared by the subcommands: loading with warnings, output-path checks, JSON.

use fair::energy::willmore::MeanCurvature;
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
    outln!(
        "{}",
        serde_json::to_string_pretty(value).expect("JSON values always serialise")
    );
}

/// Above this many mean edge lengths the mesh size h (largest circumradius) comes from a
/// sliver, not from the sampling (a regular mesh has h ≈ 0.6 ē), and the radius rule gives
/// hats far wider than the mesh needs: a warning.
pub const SLIVER_MESH_SIZE: f64 = 5.0;

/// Warn on stderr when the radius rule took its hat radius from a mesh size inflated by a
/// sliver or an outsized face
/// (call only when the radius came from the rule, not from `--radius`).
pub fn warn_sliver_radius(path: &Path, c: &MeanCurvature, mean_edge: f64) {
    let Some(r) = c.radius else { return };
    if c.laplacian.uses_hats() && c.mesh_size_h > SLIVER_MESH_SIZE * mean_edge {
        eprintln!(
            "fair: warning: {}: the mesh size h = {:.3e} (largest circumradius) is {:.0} mean \
             edge lengths, set by a flat sliver or an outsized face, so the rule's hat radius r = {r:.3e} spans \
             much of the mesh and W_h is biased low; pass --radius or a smaller \
             --radius-scale",
            path.display(),
            c.mesh_size_h,
            c.mesh_size_h / mean_edge
        );
    }
}
