//! # intertrack
//!
//! Trajectory tracking of a wheeled mobile robot by intermittent control
//! (He, Han, Wei & Li, *MBE* 21(3), 2024), as an exact hybrid simulator.
//!
//! Layers, each depending only on those above it in this list:
//! - [`sim`]: the simulation core (no I/O, no graphics);
//! - [`scenario`]: TOML scenario files and `--set` overrides → a problem;
//! - [`output`]: CSV and JSON writers, written atomically;
//! - [`cli`]: the command-line front end.

pub mod cli;
pub mod output;
pub mod scenario;
pub mod sim;
