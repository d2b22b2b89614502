//! Stopping a flow from outside it: a flag that another thread (a Ctrl-C handler, a
//! watchdog, a GUI's cancel button) sets, and that the flow checks where it checks its
//! wall-clock limit — between the phases of a step (assembly, factorisation and solve,
//! each line-search trial). The flow then returns the positions of its last accepted step
//! with [`StopReason::Interrupted`].

use super::report::StopReason;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Why a run started at `start` must stop now, if it must: `interrupt` was requested
/// ([`StopReason::Interrupted`], checked first), or the wall-clock `limit` has passed
/// ([`StopReason::TimeLimit`]). The check the flows make between their phases.
pub fn halt_reason(
    interrupt: Option<&Interrupt>,
    limit: Option<Duration>,
    start: &Instant,
) -> Option<StopReason> {
    if interrupt.is_some_and(|i| i.is_requested()) {
        Some(StopReason::Interrupted)
    } else if limit.is_some_and(|l| start.elapsed() >= l) {
        Some(StopReason::TimeLimit)
    } else {
        None
    }
}

/// A shared stop request. Clones share one flag: keep one, give one to the flow.
#[derive(Clone, Debug, Default)]
pub struct Interrupt {
    flag: Arc<AtomicBool>,
}

impl Interrupt {
    /// A flag not yet set.
    pub fn new() -> Self {
        Interrupt::default()
    }

    /// Ask every flow holding a clone of this flag to stop at its next check.
    pub fn request(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was requested.
    pub fn is_requested(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }
}

/// Two handles are equal when they share one flag.
impl PartialEq for Interrupt {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.flag, &other.flag)
    }
}

#[cfg(test)]
mod tests {
    use super::Interrupt;

    #[test]
    fn clones_share_the_flag() {
        let a = Interrupt::new();
        let b = a.clone();
        let c = Interrupt::new();
        assert!(!b.is_requested());
        a.request();
        assert!(b.is_requested());
        assert!(!c.is_requested());
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
