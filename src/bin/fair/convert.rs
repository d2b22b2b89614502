//! `fair convert IN -o OUT`.

use super::common::{check_output, load, load_document, print_json, save};
use clap::Args;
use fair::mesh::validate::orient_consistently;
use fair::Result;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `fair convert`.
#[derive(Args, Debug)]
pub struct ConvertArgs {
    /// Input mesh (.obj .ply .off .stl .gltf .glb).
    pub input: PathBuf,
    /// Output mesh; the format follows the extension (.obj .ply .off .stl .glb).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Remove zero-area faces, duplicate faces and unreferenced vertices, weld duplicate
    /// vertices, and reorient faces to agree with their neighbours.
    #[arg(long)]
    pub repair: bool,
    /// Allow the output to replace the input file.
    #[arg(long)]
    pub overwrite: bool,
    /// No warnings on stderr.
    #[arg(short, long)]
    pub quiet: bool,
    /// Print one JSON object on stdout: input, output, counts written, faces reoriented.
    #[arg(long)]
    pub json: bool,
}

/// Run `fair convert`.
pub fn run(args: &ConvertArgs) -> Result<()> {
    check_output(&args.input, &args.output, args.overwrite)?;
    let (vertices, faces, flipped) = if args.repair {
        repair_and_write(args)?
    } else {
        // The file's own vertices, corners and data are written back (docs/formats.md).
        let document = load_document(&args.input, args.quiet)?;
        save(&document, &args.output, &document.mesh, args.quiet)?;
        (document.mesh.num_vertices(), document.mesh.num_faces(), 0)
    };
    if args.json {
        print_json(&json!({
            "input": args.input.display().to_string(),
            "output": args.output.display().to_string(),
            "vertices": vertices,
            "faces": faces,
            "reoriented_faces": flipped,
        }));
    }
    Ok(())
}

/// `--repair`: geometry only (the mesh is renumbered), faces reoriented; returns the counts
/// written and the number of faces reoriented.
fn repair_and_write(args: &ConvertArgs) -> Result<(usize, usize, usize)> {
    let mut mesh = load(&args.input, true, args.quiet)?;
    if !args.quiet {
        eprintln!(
            "fair: warning: {}: --repair renumbers the mesh, so only its geometry is written \
             (texture coordinates, normals, colours, materials, groups and other file data \
             are not kept); convert without --repair to keep them",
            args.output.display()
        );
    }
    let flipped = orient_consistently(&mut mesh);
    if flipped > 0 && !args.quiet {
        eprintln!(
            "fair: repaired {}: reoriented {flipped} face(s) to agree with their neighbours \
             (closed pieces outward)",
            args.input.display()
        );
    }
    fair::io::write_mesh(&args.output, &mesh)?;
    Ok((mesh.num_vertices(), mesh.num_faces(), flipped))
}
