//! Helpers shared by the subcommands: loading with warnings, output-path checks, JSON.

use fair::energy::willmore::MeanCurvature;
use fair::io::document::{read_document, Document, ReadOptions};
use fair::mesh::measures::MeshSize;
use fair::mesh::validate::ValidationReport;
use fair::mesh::validate::{repair, RepairOptions};
use fair::operators::radius::RadiusRule;
use fair::{Error, Result, TriMesh};
use std::path::Path;
use std::sync::OnceLock;

/// `--weld-tolerance`, set once from the command line.
static WELD_TOLERANCE: OnceLock<Option<f64>> = OnceLock::new();

/// Record `--weld-tolerance` for every read of the run.
pub fn set_weld_tolerance(tolerance: Option<f64>) {
    let _ = WELD_TOLERANCE.set(tolerance);
}

/// How files are read in this run.
pub fn read_options() -> ReadOptions {
    ReadOptions {
        weld_tolerance: WELD_TOLERANCE.get().copied().flatten(),
    }
}

/// Read a file as a document (its welded mesh validated), with a note on stderr (unless
/// `quiet`) when vertex copies were welded.
pub fn read_welded(path: &Path, quiet: bool) -> Result<(Document, ValidationReport)> {
    let (document, report) = read_document(path, &read_options())?;
    let merged = document.weld.num_merged();
    if merged > 0 && !quiet {
        eprintln!(
            "fair: note: {}: welded {merged} vertex copies (split for their attributes{}) into \
             {} vertices; every copy is written back",
            path.display(),
            if read_options().weld_tolerance.is_some() {
                " or within --weld-tolerance"
            } else {
                ""
            },
            document.weld.num_welded()
        );
    }
    Ok((document, report))
}

/// Read a document and print its validation warnings on stderr (unless `quiet`).
pub fn load_document(path: &Path, quiet: bool) -> Result<Document> {
    let (document, report) = read_welded(path, quiet)?;
    if !quiet {
        for w in report.warnings() {
            eprintln!(
                "fair: warning: {}: {w} (--repair removes them)",
                path.display()
            );
        }
    }
    Ok(document)
}

/// Write `result` (the document's mesh after fairing or filling) to `output` through the
/// document, printing what the output format cannot keep (unless `quiet`).
pub fn save(document: &Document, output: &Path, result: &TriMesh, quiet: bool) -> Result<()> {
    let warnings = document.write(output, result)?;
    if !quiet {
        for w in warnings {
            eprintln!("fair: warning: {w}");
        }
    }
    Ok(())
}

/// Read a mesh, print its validation warnings on stderr (unless `quiet`), and repair what
/// was asked for.
pub fn load(path: &Path, repair_mesh: bool, quiet: bool) -> Result<TriMesh> {
    let (document, report) = read_welded(path, quiet)?;
    let mut mesh = document.scene_mesh();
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

/// Above this many mean edge lengths the mesh size h comes from a sliver (circumradius) or
/// an outsized face, not from the sampling (a regular mesh has h ≈ 0.6 ē), and the radius rule gives
/// hats far wider than the mesh needs: a warning.
pub const SLIVER_MESH_SIZE: f64 = 5.0;

/// Warn on stderr when the radius rule took its hat radius from a mesh size inflated by a
/// sliver or an outsized face
/// (call only when the radius came from the rule, not from `--radius`).
pub fn warn_sliver_radius(path: &Path, c: &MeanCurvature, rule: &RadiusRule, mean_edge: f64) {
    let Some(r) = c.radius else { return };
    if c.laplacian.uses_hats() && c.mesh_size_h > SLIVER_MESH_SIZE * mean_edge {
        let (what, fix) = match rule.mesh_size_kind() {
            MeshSize::Circumradius => (
                "largest circumradius",
                "pass --mesh-size enclosing-radius, --radius or a smaller --radius-scale",
            ),
            MeshSize::EnclosingRadius => (
                "largest enclosing radius",
                "pass --radius or a smaller --radius-scale",
            ),
        };
        eprintln!(
            "fair: warning: {}: the mesh size h = {:.3e} ({what}) is {:.0} mean \
             edge lengths, set by a flat sliver or an outsized face, so the rule's hat radius r = {r:.3e} spans \
             much of the mesh and W_h is biased low; {fix}",
            path.display(),
            c.mesh_size_h,
            c.mesh_size_h / mean_edge
        );
    }
}
