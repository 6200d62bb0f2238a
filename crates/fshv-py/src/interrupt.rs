//! Long runs without the GIL that still answer Ctrl-C (signal polling): a run on the
//! calling thread, a batch on a helper thread while the calling thread polls.
use crate::error::*;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How often the helper thread of a batch takes the GIL to run Python's signal handlers.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// How often a run on the calling thread does: waiting for the GIL stalls the run itself
/// (up to the interpreter's 5 ms switch interval when another thread is busy in Python),
/// so at most a tenth of it, for a Ctrl-C answered within 50 ms.
const RUN_SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Runs `work` without the GIL on this thread. `work` asks its `cancel` now and then
/// (a run: every `CANCEL_EVERY` ticks); on the main thread, where Python runs its signal
/// handlers, that takes the GIL at most every 50 ms to run them, and if one raises
/// (Ctrl-C: KeyboardInterrupt) `cancel` answers true and the exception is raised once
/// `work` has returned. Another thread cannot receive signals and never takes the GIL.
/// For one run, where a helper thread ([`detach_interruptible`]) cost 0.2-0.3 ms of a
/// 7 ms run; a 60 s run never takes the GIL.
pub(crate) fn detach_polling<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&mut dyn FnMut() -> bool) -> fshv_core::error::Result<T> + Send,
) -> PyResult<T> {
    let threading = py.import("threading")?;
    let on_main = threading
        .call_method0("current_thread")?
        .is(&threading.call_method0("main_thread")?);
    let mut pending: Option<PyErr> = None;
    let out = py.detach(|| {
        let mut polled = Instant::now();
        work(&mut || {
            if on_main && pending.is_none() && polled.elapsed() >= RUN_SIGNAL_POLL {
                polled = Instant::now();
                pending = Python::attach(signals).err();
            }
            pending.is_some()
        })
    });
    outcome(out, pending)
}

/// Runs `work` without the GIL on a helper thread while this thread waits, taking the
/// GIL every 20 ms to run Python's signal handlers. If one raises (Ctrl-C:
/// KeyboardInterrupt), `cancel` is set, `work` winds down (its runs poll the flag every
/// few thousand ticks), and the exception is raised here once `work` has returned, so no
/// thread of it is left running.
pub(crate) fn detach_interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> fshv_core::error::Result<T> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let mut pending: Option<PyErr> = None;
    let out = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::channel();
            let cancel = &cancel;
            scope.spawn(move || {
                let _ = tx.send(work(cancel));
            });
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(out) => return out,
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if pending.is_none() {
                            if let Err(e) = Python::attach(signals) {
                                pending = Some(e);
                                cancel.store(true, Ordering::Relaxed);
                            }
                        }
                    }
                    // the worker panicked: scope re-raises the panic on exit
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        return Err(fshv_core::Error::Cancelled)
                    }
                }
            }
        })
    });
    outcome(out, pending)
}

/// A pending Python exception (Ctrl-C) first, then `work`'s own result.
fn outcome<T>(out: fshv_core::error::Result<T>, pending: Option<PyErr>) -> PyResult<T> {
    match (out, pending) {
        (_, Some(e)) => Err(e),
        (Ok(v), None) => Ok(v),
        (Err(e), None) => Err(value_error(e)),
    }
}

/// Python's signal handlers, then the package's Ctrl-C latch (`fshv._interrupt`): an
/// interrupt that a finalizer swallowed before this call began is not pending as a
/// signal any more, but the latch recorded it, and a long chunk must not run on.
fn signals(py: Python<'_>) -> PyResult<()> {
    py.check_signals()?;
    let hit = py
        .import("fshv._util.interrupt")
        .and_then(|m| m.getattr("_hits"))
        .and_then(|h| h.len())
        .is_ok_and(|n| n > 0);
    if hit {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(()));
    }
    Ok(())
}
