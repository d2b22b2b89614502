//! Ctrl-C and termination signals (SIGINT, SIGTERM, SIGHUP) for the command line, and the
//! clock the wall-clock limit runs on.
//!
//! By default a signal ends the process with exit code 130 as soon as any atomic write in
//! progress has finished (so neither a temporary file nor a cut-short output is left). While
//! a [`Graceful`] guard lives (a flow running with `--save-on-interrupt`), the first signal
//! instead asks the flow to stop through the shared [`Interrupt`], so the command can write
//! the last accepted state; a second signal ends the process at once.

use fair::flow::Interrupt;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

static STARTED: OnceLock<Instant> = OnceLock::new();
static INTERRUPT: OnceLock<Interrupt> = OnceLock::new();
static GRACEFUL: AtomicBool = AtomicBool::new(false);
static SIGNALS: AtomicUsize = AtomicUsize::new(0);

/// Start the clock and install the handler (once, at the start of `main`). If the handler
/// cannot be installed, signals keep their default action (the process ends; an atomic
/// write in progress then leaves its hidden temporary file, never a partial output).
pub fn install() {
    STARTED.get_or_init(Instant::now);
    // A closed stdout (`fair info M | head -1`) ends the process like any Unix filter
    // (killed by SIGPIPE) instead of a panic in println!. Outputs are files written before
    // anything is printed, so none is cut short.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition at the start of main, before any
    // other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let interrupt = INTERRUPT.get_or_init(Interrupt::new).clone();
    let _ = ctrlc::set_handler(move || on_signal(&interrupt));
}

fn on_signal(interrupt: &Interrupt) {
    let count = SIGNALS.fetch_add(1, Ordering::SeqCst) + 1;
    interrupt.request();
    if count == 1 && GRACEFUL.load(Ordering::SeqCst) {
        eprintln!(
            "\nfair: interrupted: stopping after the current phase to save the last accepted \
             state (interrupt again to quit without saving)"
        );
        return;
    }
    let _no_writes = fair::io::block_atomic_writes();
    eprintln!("\nfair: interrupted");
    std::process::exit(130);
}

/// When the command started (the origin of `--time-limit`).
pub fn started() -> Instant {
    *STARTED.get_or_init(Instant::now)
}

/// The stop request the signal handler sets.
pub fn interrupt() -> Interrupt {
    INTERRUPT.get_or_init(Interrupt::new).clone()
}

/// While this lives, the first signal requests a stop instead of ending the process.
#[derive(Debug)]
pub struct Graceful(());

/// Make the first signal a stop request until the guard is dropped.
pub fn graceful() -> Graceful {
    GRACEFUL.store(true, Ordering::SeqCst);
    Graceful(())
}

impl Drop for Graceful {
    fn drop(&mut self) {
        GRACEFUL.store(false, Ordering::SeqCst);
    }
}
