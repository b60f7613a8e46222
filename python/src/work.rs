//! Long calls: the work runs on a thread of its own with the GIL released,
//! while the calling thread polls for Ctrl-C and drives an optional bar.

use std::panic::AssertUnwindSafe;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use intertrack_core::jobs::Progress;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::simulation_error;
use crate::POLL;

/// How long a cancelled call waits for its workers to stop before it
/// raises (they skip every item not started yet).
const WIND_DOWN: Duration = Duration::from_millis(150);

/// What a long call reports progress on: its cancellation token, the
/// number of items, and whether to draw a tqdm bar (and its label).
pub struct Tracked {
    /// Shared with the workers.
    pub progress: Arc<Progress>,
    /// Items in all.
    pub total: usize,
    /// The bar's label, when a bar is wanted.
    pub bar: Option<&'static str>,
}

/// A tqdm bar, when tqdm is installed (else none: the bar is optional).
fn open_bar<'py>(py: Python<'py>, total: usize, desc: &str) -> Option<Bound<'py, PyAny>> {
    let tqdm = py.import("tqdm").ok()?.getattr("tqdm").ok()?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("total", total).ok()?;
    kwargs.set_item("desc", desc).ok()?;
    tqdm.call((), Some(&kwargs)).ok()
}

fn move_bar(bar: &Bound<'_, PyAny>, done: usize) {
    if bar.setattr("n", done).is_ok() {
        let _ = bar.call_method0("refresh");
    }
}

/// Runs `work` on a new thread with the GIL released and returns its
/// result. Every [`POLL`] the calling thread takes the GIL back briefly to
/// run Python's signal handlers: on Ctrl-C (KeyboardInterrupt, or any
/// exception a handler raises) the work is cancelled through `tracked`'s
/// token and the exception is raised; nothing partial is returned. A panic
/// in the work becomes a `SimulationError`.
pub fn run_interruptible<T: Send + 'static>(
    py: Python<'_>,
    tracked: Option<Tracked>,
    work: impl FnOnce() -> T + Send + 'static,
) -> PyResult<T> {
    let (tx, rx) = mpsc::channel();
    // Borrowed by the GIL-free waits (a Receiver is Send, not Sync).
    let rx = Mutex::new(rx);
    let wait = |timeout: Duration| match rx.lock() {
        Ok(rx) => rx.recv_timeout(timeout),
        Err(_) => Err(RecvTimeoutError::Disconnected),
    };
    std::thread::Builder::new()
        .name("intertrack-work".into())
        .spawn(move || {
            let result = std::panic::catch_unwind(AssertUnwindSafe(work));
            let _ = tx.send(result);
        })
        .map_err(|e| simulation_error(py, format!("cannot start a worker thread: {e}")))?;
    let bar = tracked
        .as_ref()
        .and_then(|t| t.bar.and_then(|desc| open_bar(py, t.total, desc)));
    let close = |done: Option<usize>| {
        if let Some(bar) = &bar {
            if let Some(done) = done {
                move_bar(bar, done);
            }
            let _ = bar.call_method0("close");
        }
    };
    loop {
        match py.detach(|| wait(POLL)) {
            Ok(Ok(value)) => {
                close(tracked.as_ref().map(|t| t.progress.done()));
                return Ok(value);
            }
            Ok(Err(panic)) => {
                close(None);
                return Err(simulation_error(
                    py,
                    format!(
                        "internal error: a worker panicked: {}",
                        panic_message(panic.as_ref())
                    ),
                ));
            }
            Err(RecvTimeoutError::Disconnected) => {
                close(None);
                return Err(simulation_error(
                    py,
                    "internal error: the worker ended without a result",
                ));
            }
            Err(RecvTimeoutError::Timeout) => {}
        }
        if let (Some(bar), Some(t)) = (&bar, &tracked) {
            move_bar(bar, t.progress.done());
        }
        if let Err(interrupt) = py.check_signals() {
            if let Some(t) = &tracked {
                t.progress.cancel();
                let _ = py.detach(|| wait(WIND_DOWN));
            }
            close(None);
            return Err(interrupt);
        }
    }
}

/// The message a panic carried.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}
