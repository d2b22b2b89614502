//! `fair convert IN -o OUT`.

use super::common::{check_output, load, load_document, save};
use clap::Args;
use fair::mesh::validate::orient_consistently;
use fair::Result;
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
}

/// Run `fair convert`.
pub fn run(args: &ConvertArgs) -> Result<()> {
    check_output(&args.input, &args.output, args.overwrite)?;
    if !args.repair {
        let document = load_document(&args.input, args.quiet)?;
        return save(&document, &args.output, &document.mesh, args.quiet);
    }
    let mut mesh = load(&args.input, args.repair, args.quiet)?;
    if !args.quiet {
        eprintln!(
            "fair: warning: {}: --repair renumbers the mesh, so only its geometry is written \
             (texture coordinates, normals, colours, materials, groups and other file data \
             are not kept); convert without --repair to keep them",
            args.output.display()
        );
    }
    if args.repair {
        let flipped = orient_consistently(&mut mesh);
        if flipped > 0 && !args.quiet {
            eprintln!(
                "fair: repaired {}: reoriented {flipped} face(s) to agree with their neighbours \
                 (closed pieces outward)",
                args.input.display()
            );
        }
    }
    fair::io::write_mesh(&args.output, &mesh)
}
