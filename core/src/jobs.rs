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

/// How many workers a batch of `items` gets when `requested` were asked
/// for (0: one per core): never more than the items, nor than the cores —
/// more would only cost a thread (and its stack) each, since the results
/// do not depend on the count. At least 1.
///
/// ```
/// use intertrack_core::jobs::workers;
/// let cores = std::thread::available_parallelism().map_or(1, usize::from);
/// assert_eq!(workers(100_000, 3), 3.min(cores));
/// assert_eq!(workers(0, 1_000_000), cores);
/// assert_eq!(workers(1, 0), 1);
/// ```
pub fn workers(requested: usize, items: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let wanted = if requested == 0 { cores } else { requested };
    wanted.min(cores).min(items).max(1)
}

/// A pool of `threads` workers (0: one per core); the error says why the
/// threads could not be started. Batches size it with [`workers`].
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())
}
