//! Running the work without the GIL, stoppable by Ctrl-C: the work runs on its own thread
//! while the calling thread waits with the GIL released and, every few milliseconds, takes
//! it back to let Python run its signal handlers (`Python::check_signals`). A
//! `KeyboardInterrupt` there sets the run's [`Interrupt`]; the flow stops at its next
//! check (between the phases of a step) and the exception is raised once it has returned.

use fair::flow::Interrupt;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::{Condvar, Mutex};
use std::time::Duration;

/// How often the waiting thread looks at Python's signals.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// The result slot the work fills and the waiting thread watches.
struct Slot<T> {
    value: Mutex<Option<std::thread::Result<T>>>,
    ready: Condvar,
}

impl<T> Slot<T> {
    /// Wait up to `timeout` for the value; true once it is there.
    fn wait(&self, timeout: Duration) -> bool {
        let guard = self.value.lock().unwrap_or_else(|e| e.into_inner());
        let (guard, _) = self
            .ready
            .wait_timeout_while(guard, timeout, |v| v.is_none())
            .unwrap_or_else(|e| e.into_inner());
        guard.is_some()
    }

    fn take(&self) -> Option<std::thread::Result<T>> {
        self.value.lock().unwrap_or_else(|e| e.into_inner()).take()
    }
}

/// Run `work` with the GIL released; a signal handler's exception (KeyboardInterrupt)
/// requests `interrupt`, waits for the work to stop and is raised.
pub fn run<T: Send>(
    py: Python<'_>,
    interrupt: &Interrupt,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let slot = Slot {
        value: Mutex::new(None),
        ready: Condvar::new(),
    };
    std::thread::scope(|scope| {
        let slot = &slot;
        std::thread::Builder::new()
            .name("meshfair-work".into())
            .spawn_scoped(scope, move || {
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
                *slot.value.lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
                slot.ready.notify_all();
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the work thread: {e}")))?;
        let mut raised: Option<PyErr> = None;
        while !py.detach(|| slot.wait(SIGNAL_POLL)) {
            if let Err(e) = py.check_signals() {
                interrupt.request();
                raised = Some(e);
                // The work stops at its next check; wait for it without the GIL.
                py.detach(|| while !slot.wait(SIGNAL_POLL) {});
                break;
            }
        }
        let result = slot.take();
        if let Some(e) = raised {
            return Err(e);
        }
        match result {
            Some(Ok(value)) => Ok(value),
            _ => Err(PyRuntimeError::new_err("internal error: the work panicked")),
        }
    })
}
