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
//! - [`montecarlo`]: runs over the measurement noise, percentile bands of |ẽ| (sim).

pub mod atlas;
pub mod jobs;
pub mod montecarlo;
pub mod output;
pub mod scenario;
pub mod sim;
