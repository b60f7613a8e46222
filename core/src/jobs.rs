//! Batch work on every core, shared by the atlas and the Monte Carlo layer:
//! a progress counter with cancellation, and the worker pool.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Shared progress and cancellation of a running batch (an atlas, a Monte
/// Carlo study): workers count what they finish; any thread may cancel.
///
/// ```
/// let p = intertrack_core::jobs::Progress::new();
/// p.finished_one();
/// assert_eq!(p.done(), 1);
/// p.cancel();
/// assert!(p.cancelled());
/// ```
#[derive(Debug, Default)]
pub struct Progress {
    done: AtomicUsize,
    cancel: AtomicBool,
}

impl Progress {
    /// A fresh counter.
    pub fn new() -> Progress {
        Progress::default()
    }
    /// Items finished so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }
    /// Counts one finished item (called by the workers).
    pub fn finished_one(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
    /// Asks the workers to stop; items not started yet are skipped.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
    /// Whether [`Progress::cancel`] was called.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A pool of `threads` workers (0: one per core); the error says why the
/// threads could not be started.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())
}
