//! # intertrack-core
//!
//! The exact hybrid simulator behind intertrack: trajectory tracking of a
//! wheeled mobile robot by intermittent control (He, Han, Wei & Li, *MBE*
//! 21(3), 2024). It links no GPU, window or terminal code, so the command
//! line, the app and the Python extension all build on it alike.
//!
//! Layers; each depends only on the ones it names:
//! - [`sim`]: the simulation core (no I/O, no graphics);
//! - [`scenario`]: TOML scenario files and `--set` overrides → a problem (sim);
//! - [`output`]: CSV and JSON writers, written atomically (sim);
//! - [`jobs`]: progress, cancellation and the worker pool of batch work;
//! - [`atlas`]: parameter sweeps on every core, Theorem 1's boundary (sim, scenario, output);
//! - [`montecarlo`]: runs over the measurement noise, percentile bands of |ẽ| (sim);
//! - [`compare`]: the resource comparison, the laws as variants of one scenario (scenario, atlas, jobs).

// The core's lints on top of the workspace's (Cargo.toml): cargo lets a crate
// take the workspace's table or write its own, not extend it.
// A library that a user's input or the OS can make fail returns an error: no
// unwrap/expect outside tests (clippy.toml allows them in tests).
#![warn(clippy::unwrap_used, clippy::expect_used)]
// The core writes no terminal: its callers (CLI, app, Python) decide what the
// user sees, and stdout may be the CSV being written.
#![warn(clippy::print_stdout, clippy::print_stderr)]
// An exception to a lint says why the lint is wrong there.
#![warn(clippy::allow_attributes_without_reason)]

pub mod atlas;
pub mod compare;
pub mod jobs;
pub mod montecarlo;
pub mod output;
pub mod scenario;
pub mod sim;
