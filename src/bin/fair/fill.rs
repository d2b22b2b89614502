//! `fair IN -o OUT --fill-holes`: fill the holes of a mesh (boundary loops → Liepa
//! triangulation → refinement → fairing of the patch, triharmonic by default), keeping
//! every input vertex bitwise and in order and appending the new ones.
//!
//! [`FillArgs`] is flattened into the default command's arguments (`FairArgs::fill`); when
//! `--fill-holes` is given the command fills holes instead of fairing the whole mesh
//! ([`run_fill`]).

use super::common::{check_output, load_document, print_json, save};
use super::signals;
use clap::{Args, ValueEnum};
use fair::flow::StopReason;
use fair::holes::{fill_holes, FillOptions, FillReport, HoleFairing, PinchedPolicy};
use fair::{Error, Result, TriMesh};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How the patch is faired, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HoleFairingArg {
    /// Cotan Willmore energy minimised by the implicit flow to convergence (falls back to
    /// normal motion only if the flow degenerates triangles).
    Willmore,
    /// Cotan Willmore energy, vertices moving along their normals only.
    WillmoreNormal,
    /// Linear bi-Laplacian (S M⁻¹ S) x = 0 (what CGAL, PMP and libigl do).
    Biharmonic,
    /// Linear tri-Laplacian (S M⁻¹ S M⁻¹ S) x = 0 (G², CGAL's fairing_continuity(2)).
    Triharmonic,
    /// No fairing: the refined flat triangulation.
    None,
}

/// Pinched boundary vertices, on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PinchedArg {
    /// Split them into one vertex per face fan (copies appended).
    Split,
    /// Refuse the mesh (exit code 2), naming them.
    Refuse,
}

/// Hole-filling options of `fair IN -o OUT` (flattened into its arguments).
#[derive(Args, Debug, Clone)]
pub struct FillArgs {
    /// Fill the mesh's holes instead of fairing it: existing vertices stay bitwise
    /// unchanged, new vertices and faces are appended.
    #[arg(long)]
    pub fill_holes: bool,
    /// Fill only holes with at most N boundary edges.
    #[arg(long, value_name = "N", requires = "fill_holes")]
    pub max_hole_edges: Option<usize>,
    /// Leave the largest boundary loop of each connected component open (the outer border
    /// of a scanned disc).
    #[arg(long, requires = "fill_holes")]
    pub keep_largest_boundary: bool,
    /// How the patch is faired.
    #[arg(
        long,
        value_enum,
        default_value_t = HoleFairingArg::Triharmonic,
        requires = "fill_holes"
    )]
    pub hole_fairing: HoleFairingArg,
    /// Keep the linear triharmonic fill: do not project its new vertices onto the implicit
    /// continuation of the surrounding surface (a cubic radial basis function with a
    /// quadratic part, fitted to up to three rings around the loop).
    #[arg(long, requires = "fill_holes")]
    pub no_hole_continuation: bool,
    /// Pinched (bow-tie) boundary vertices where holes touch: `split` fills each hole on
    /// its own and gives each further sheet of surface meeting at the vertex a copy of it;
    /// `refuse` stops with an error.
    #[arg(long, value_enum, default_value_t = PinchedArg::Split, requires = "fill_holes")]
    pub pinched: PinchedArg,
}

impl FillArgs {
    /// The library options these arguments ask for.
    pub fn options(&self) -> FillOptions {
        FillOptions {
            max_hole_edges: self.max_hole_edges,
            keep_largest_boundary: self.keep_largest_boundary,
            fairing: match self.hole_fairing {
                HoleFairingArg::Willmore => HoleFairing::Willmore,
                HoleFairingArg::WillmoreNormal => HoleFairing::WillmoreNormal,
                HoleFairingArg::Biharmonic => HoleFairing::Biharmonic,
                HoleFairingArg::Triharmonic => HoleFairing::Triharmonic,
                HoleFairingArg::None => HoleFairing::None,
            },
            implicit_continuation: !self.no_hole_continuation,
            pinched: match self.pinched {
                PinchedArg::Split => PinchedPolicy::Split,
                PinchedArg::Refuse => PinchedPolicy::Refuse,
            },
            ..FillOptions::default()
        }
    }
}

/// Fill the holes of an already loaded mesh (the pipeline step) with `options`; warnings on
/// stderr unless `quiet`.
pub fn fill_step(mesh: &mut TriMesh, options: &FillOptions, quiet: bool) -> Result<FillReport> {
    let report = fill_holes(mesh, options)?;
    if !quiet {
        if !report.split_vertices.is_empty() {
            eprintln!(
                "fair: split {} pinched boundary vertex(es) where separate sheets meet (one copy \
                 per further sheet, appended)",
                report.split_vertices.len()
            );
        }
        let left_open = report
            .holes
            .iter()
            .filter(|h| h.stopped.is_some() && !h.status.is_filled())
            .count();
        if let (Some(stop), true) = (report.stop_reason, left_open > 0) {
            eprintln!(
                "fair: warning: {stop}: {left_open} of {} hole(s) not started, left open",
                report.holes_found
            );
        }
        for (i, h) in report.holes.iter().enumerate() {
            let not_started = h.stopped.is_some() && !h.status.is_filled();
            if let (Some(reason), false) = (h.status.reason(), not_started) {
                eprintln!(
                    "fair: hole {i} ({} edges, starting at vertex {}): {}: {reason}",
                    h.loop_length,
                    h.loop_vertices.first().copied().unwrap_or(0),
                    h.status.name()
                );
            }
            if let Some(note) = &h.fairing_note {
                eprintln!("fair: hole {i}: {note}");
            }
        }
    }
    Ok(report)
}

/// How `fair IN -o OUT --fill-holes` runs, besides the fill options.
pub struct FillRun {
    /// Allow the output to replace the input.
    pub overwrite: bool,
    /// One JSON object on stdout.
    pub json: bool,
    /// No warnings or summary.
    pub quiet: bool,
    /// `--time-limit`, as an instant.
    pub deadline: Option<Instant>,
    /// `--save-on-interrupt`.
    pub save_on_interrupt: bool,
    /// `--snapshot FILE.png`: the input beside the filled mesh, patches highlighted.
    pub snapshot: Option<PathBuf>,
}

/// `fair IN -o OUT --fill-holes [--json] [--quiet] [--overwrite] [--time-limit S]
/// [--save-on-interrupt]`: read, fill, write atomically, report. With `json` one object goes
/// to stdout ([`FillReport::to_json`]: `holes_found`, `holes_filled`, `stop_reason`, `holes`
/// with `loop_length`, `new_vertices`, `new_faces`, `energy_before`, `energy_after`,
/// `seconds` and more per hole); otherwise a summary goes to stderr unless `quiet`.
pub fn run_fill(input: &Path, output: &Path, run: &FillRun, args: &FillArgs) -> Result<()> {
    if !args.fill_holes {
        return Err(Error::BadInput(
            "run_fill called without --fill-holes".into(),
        ));
    }
    check_output(input, output, run.overwrite)?;
    if let Some(path) = &run.snapshot {
        super::render::check_png(path, "--snapshot")?;
    }
    let document = load_document(input, run.quiet)?;
    let mut mesh = document.mesh.clone();
    let mut options = args.options();
    options.time_limit = run
        .deadline
        .map(|d| d.saturating_duration_since(Instant::now()));
    options.interrupt = Some(signals::interrupt());
    let graceful = run.save_on_interrupt.then(signals::graceful);
    let report = fill_step(&mut mesh, &options, run.quiet)?;
    // From here a signal ends the process once the write in progress is complete.
    drop(graceful);
    let interrupted = report.stop_reason == Some(StopReason::Interrupted);
    if interrupted && !run.save_on_interrupt {
        return Err(Error::Interrupted("interrupted; nothing written".into()));
    }
    save(&document, output, &mesh, run.quiet)?;
    if let Some(path) = &run.snapshot {
        super::render::snapshot(path, input, &mesh, true)?;
    }
    if run.json {
        print_json(&report.to_json());
    } else if !run.quiet {
        eprintln!(
            "fair: filled {} of {} hole(s) ({}) in {:.3} s → {}{}",
            report.holes_filled,
            report.holes_found,
            report.fairing.name(),
            report.seconds,
            output.display(),
            report
                .stop_reason
                .map(|r| format!(" (stopped: {r})"))
                .unwrap_or_default()
        );
        for h in report.holes.iter().filter(|h| h.status.is_filled()) {
            eprintln!(
                "fair:   loop {:>6} edges: {:>7} new vertices, {:>7} new faces, energy {:.6e} → \
                 {:.6e}, min angle {:.1}°, {:.3} s",
                h.loop_length,
                h.new_vertices,
                h.new_faces,
                h.energy_before.unwrap_or(f64::NAN),
                h.energy_after.unwrap_or(f64::NAN),
                h.min_angle_deg.unwrap_or(f64::NAN),
                h.seconds
            );
        }
    }
    if interrupted {
        return Err(Error::Interrupted(format!(
            "interrupted after filling {} of {} hole(s); wrote them to {}",
            report.holes_filled,
            report.holes_found,
            output.display()
        )));
    }
    Ok(())
}
