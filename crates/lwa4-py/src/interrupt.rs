//! Ctrl-C during a long call: `KeyboardInterrupt` within ~50 ms, not after the call.
//!
//! Python runs its signal handlers only on the main thread and only when the interpreter
//! gets control, so a call that computes for seconds with the GIL released would ignore
//! Ctrl-C until it returns. [`interruptible`] runs the work on a helper thread (the GIL
//! released, the work's own borrows kept: a scoped thread) and meanwhile has the calling
//! thread wake every [`POLL`] to run `Python::check_signals`; when that raises (a
//! `KeyboardInterrupt`, or whatever a Python signal handler raised) it sets the work's
//! `stop` flag, waits for the work to notice (a run checks before every step, a batch
//! before every row), and raises the exception. The work sees only an `&AtomicBool`.
//!
//! Called from another Python thread, `check_signals` does nothing (signals go to the
//! main thread), so there the call simply runs to its end, as before.

use std::sync::atomic::AtomicBool;
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often the calling thread checks for signals while the work runs.
pub const POLL: Duration = Duration::from_millis(50);

/// The stack of the helper thread: the 8 MiB of a main thread, so that the work (a URDF
/// parsed inside a run, ...) has the stack it would have had on the caller's thread.
const STACK: usize = 8 << 20;

/// Runs `work(stop)` on a helper thread with the GIL released, raising a pending signal's
/// exception (`KeyboardInterrupt`) within [`POLL`] of it; `stop` is then set and the
/// work's result discarded (module docs).
pub fn interruptible<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(&AtomicBool) -> T + Send,
{
    let stop = AtomicBool::new(false);
    // Set by the work when it ends (also by a panic: the guard's drop), with a condvar to
    // wake the waiting caller at once.
    let done = (Mutex::new(false), Condvar::new());
    std::thread::scope(|scope| {
        let (stop, done) = (&stop, &done);
        let handle = std::thread::Builder::new()
            .name("lwa4-work".into())
            .stack_size(STACK)
            .spawn_scoped(scope, move || {
                let _signal = Finished(done);
                work(stop)
            })
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut raised = None;
        loop {
            let finished = py.detach(|| {
                let guard = done.0.lock().unwrap_or_else(|p| p.into_inner());
                let (guard, _) =
                    done.1.wait_timeout_while(guard, POLL, |finished| !*finished).unwrap_or_else(|p| p.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if raised.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, std::sync::atomic::Ordering::Relaxed);
                raised = Some(e);
            }
        }
        let value = py.detach(|| handle.join()).unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        match raised {
            Some(e) => Err(e),
            None => Ok(value),
        }
    })
}

/// Marks the work finished when dropped (at its end, or while a panic unwinds it).
struct Finished<'a>(&'a (Mutex<bool>, Condvar));

impl Drop for Finished<'_> {
    fn drop(&mut self) {
        *self.0.0.lock().unwrap_or_else(|p| p.into_inner()) = true;
        self.0.1.notify_all();
    }
}
