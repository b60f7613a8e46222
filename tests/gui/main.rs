//! The app's panels in an egui_kittest harness, one test binary (`cargo
//! test --test gui`). The real window under Xvfb is its own binary
//! (tests/gui_smoke.rs): its tests time the window in wall-clock seconds,
//! and beside these CPU-heavy panel tests they would measure the load.

#[path = "../common/mod.rs"]
mod common;

mod gui;
mod gui_compare;
mod gui_event;
mod gui_robot;
mod gui_variants;
