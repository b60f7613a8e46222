//! The app's integration tests that need the binary, the renderer or the
//! headless exports, one test binary (`cargo test --test app`): a change to
//! the crate relinks one binary instead of thirteen. The app's panels are
//! in tests/gui, the window in tests/gui_smoke.rs, tests that use only the
//! core in core/tests/integration.

#[path = "../common/mod.rs"]
mod common;

mod atlas;
mod cli;
mod cli_input;
mod compare;
mod event_cli;
mod golden;
mod heatmap;
mod impulsive;
mod keys;
mod montecarlo;
mod nothing_lost;
mod render_cli;
mod render_sequence;
mod render_smoke;
mod render_snapshot;
mod robot;
mod scenario_bounds;
