//! # intertrack
//!
//! Trajectory tracking of a wheeled mobile robot by intermittent control
//! (He, Han, Wei & Li, *MBE* 21(3), 2024), as an exact hybrid simulator with
//! a GPU renderer.
//!
//! The simulation core is the crate `intertrack-core` (no GPU, window or
//! terminal code), re-exported here so that `intertrack::sim::…` reads the
//! same; this crate adds the renderer, the app and the command line.
//!
//! Layers; each depends only on the ones it names:
//! - [`sim`], [`scenario`], [`output`], [`jobs`], [`atlas`], [`montecarlo`]:
//!   the core (`intertrack-core`);
//! - [`progress`]: progress bars on the terminal;
//! - [`render`]: the wgpu renderer; knows nothing of the simulation;
//! - [`headless`]: offscreen frames, sequences and animations (sim, render);
//! - [`ui`]: the interactive tuning app (sim, scenario, render, headless);
//! - [`cli`]: the command-line front end (all of the above).

pub use intertrack_core::{atlas, jobs, montecarlo, output, scenario, sim};

pub mod cli;
pub mod headless;
pub mod progress;
pub mod render;
pub mod ui;

#[cfg(test)]
mod docs {
    /// The top-level documents are read by newcomers first: no merge debris.
    #[test]
    fn readme_and_architecture_have_no_conflict_markers() {
        for (name, text) in [
            ("README.md", include_str!("../README.md")),
            ("ARCHITECTURE.md", include_str!("../ARCHITECTURE.md")),
        ] {
            for (n, line) in text.lines().enumerate() {
                // (A bare `=======` line, not a Markdown heading underline.)
                let marker = line.starts_with("<<<<<<< ")
                    || line.starts_with(">>>>>>> ")
                    || line == "=======";
                assert!(!marker, "{name}:{}: merge conflict marker: {line}", n + 1);
            }
        }
    }
}
