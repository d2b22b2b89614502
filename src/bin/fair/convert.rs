//! `fair convert IN -o OUT`.

use super::common::{check_output, load, print_json};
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
    let mut mesh = load(&args.input, args.repair, args.quiet)?;
    let mut flipped = 0;
    if args.repair {
        flipped = orient_consistently(&mut mesh);
        if flipped > 0 && !args.quiet {
            eprintln!(
                "fair: repaired {}: reoriented {flipped} face(s) to agree with their neighbours \
                 (closed pieces outward)",
                args.input.display()
            );
        }
    }
    fair::io::write_mesh(&args.output, &mesh)?;
    if args.json {
        print_json(&json!({
            "input": args.input.display().to_string(),
            "output": args.output.display().to_string(),
            "vertices": mesh.num_vertices(),
            "faces": mesh.num_faces(),
            "reoriented_faces": flipped,
        }));
    }
    Ok(())
}
