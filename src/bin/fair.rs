//! The `fair` command line: fairing (the default command), hole filling, energies,
//! mesh information, format conversion and scene generation.
//!
//! Exit codes: 0 success, 1 failure while computing or writing, 2 bad input or usage, 130
//! interrupted (Ctrl-C, SIGTERM, SIGHUP).

/// `println!` into the command's stdout buffer, written when the command ends
/// ([`stdout::flush`]): a stdout that cannot be written is then an error, not a panic.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::stdout::line(format!($($arg)*))
    };
}

#[path = "fair/batch.rs"]
mod batch;
#[path = "fair/common.rs"]
mod common;
#[path = "fair/convert.rs"]
mod convert;
#[path = "fair/docs.rs"]
mod docs;
#[path = "fair/energy.rs"]
mod energy;
#[path = "fair/fill.rs"]
mod fill;
#[path = "fair/flow.rs"]
mod flow;
#[path = "fair/info.rs"]
mod info;
#[path = "fair/plot.rs"]
mod plot;
#[path = "fair/radius_args.rs"]
mod radius_args;
#[path = "fair/render.rs"]
mod render;
#[path = "fair/scene.rs"]
mod scene;
#[path = "fair/signals.rs"]
mod signals;
#[path = "fair/stdout.rs"]
mod stdout;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Fair triangle meshes and fill their holes with an implicit Willmore flow driven by the
/// strongly consistent Laplace–Beltrami operator of Hildebrandt & Polthier (2011).
///
/// Exit codes: 0 success, 1 failure while computing or writing, 2 bad input or usage, 130
/// interrupted.
#[derive(Parser, Debug)]
#[command(
    name = "fair",
    version,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_help = EXAMPLES
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    fair: flow::FairArgs,
    /// Also weld vertices at most T apart when reading (exact copies split for their
    /// attributes, such as texture seams, are always welded); every copy is written back.
    #[arg(long, global = true, value_name = "T")]
    weld_tolerance: Option<f64>,
}

/// The examples at the end of `fair --help`.
const EXAMPLES: &str = "\
Examples:
  fair scenes/noisy-sphere-4.obj -o faired.obj --log energy.csv --plot energy.svg
  fair scan.obj -o closed.obj --fill-holes --snapshot holes.png
  fair info mesh.ply --json
  fair energy torus.obj --laplacian hp
  fair render faired.obj -o view.png --compare scenes/noisy-sphere-4.obj --view front
  fair convert mesh.stl -o mesh.obj --repair
  fair batch scans/ -o faired/ --jobs 2 --report report.jsonl -- --fill-holes
  fair scene torus --nu 128 --nv 64 -o torus.obj
  fair completions bash > /etc/bash_completion.d/fair
  fair man --out-dir /usr/local/share/man/man1

Every subcommand takes -q/--quiet; those that print results take --json.
Full reference: docs/cli.md";

#[derive(Subcommand, Debug)]
enum Command {
    /// Print counts, topology and size measures of a mesh.
    Info(info::InfoArgs),
    /// Convert a mesh between formats (chosen by extension).
    Convert(convert::ConvertArgs),
    /// Mean curvature and Willmore energy of a mesh.
    Energy(energy::EnergyArgs),
    /// Generate a test mesh (sphere, torus, noisy or with holes).
    Scene(scene::SceneArgs),
    /// Render a mesh to a PNG picture (headless, deterministic).
    Render(render::RenderArgs),
    /// Fair or fill many meshes (files, folders, globs, a manifest) into a folder: one
    /// JSON line per mesh, --jobs, --resume, --shard I/N for job arrays.
    Batch(batch::BatchArgs),
    /// Print a shell completion script for SHELL on stdout.
    Completions(docs::CompletionsArgs),
    /// Print the man page fair(1) on stdout, or write every page into a folder.
    Man(docs::ManArgs),
}

fn main() -> ExitCode {
    signals::install();
    let cli = Cli::parse();
    common::set_weld_tolerance(cli.weld_tolerance);
    let result = match &cli.command {
        Some(Command::Info(args)) => info::run(args),
        Some(Command::Convert(args)) => convert::run(args),
        Some(Command::Energy(args)) => energy::run(args),
        Some(Command::Scene(args)) => scene::run(args),
        Some(Command::Render(args)) => render::run(args),
        Some(Command::Batch(args)) => batch::run(args),
        Some(Command::Completions(args)) => docs::completions(args),
        Some(Command::Man(args)) => docs::man(args),
        None => flow::run(&cli.fair),
    };
    // What was printed before an error still goes out; the first error is the one reported.
    let flushed = stdout::flush();
    let result = result.and(flushed);
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fair: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
