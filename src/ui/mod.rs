//! The interactive tuning app (`intertrack gui`).
//!
//! - [`model`]: the state as plain Rust — parameters → scenario → run, the
//!   playback clock, the theorem panel's text. Testable without a window.
//! - [`panels`]: the view — egui panels that show and edit the model; the
//!   scene arrives as a texture id, requests leave as [`panels::Action`]s.
//! - [`app`]: the winit glue — window, wgpu surface, egui-winit input,
//!   egui-wgpu, and our [`crate::render::Renderer`] drawing the scene into an
//!   offscreen texture shown in the central panel.
//! - [`atlas`]: the Atlas panel — a parameter sweep filled on background
//!   threads, drawn by [`crate::render::HeatmapRenderer`] into a texture.
//! - [`compare`]: the Compare window — every control-law variant of
//!   `intertrack compare` on the scenario, run on background threads, and
//!   their Pareto plot (egui_plot); a click loads a variant.
//! - [`capture`]: offscreen targets and readback (screenshots, recordings).
//! - [`canvas`]: the window's egui drawn into a texture that keeps its
//!   pixels, copied to the surface; a frame redraws only what changed.
//! - [`damage`]: which parts of the window changed since the last frame
//!   (egui's shapes compared), so that only they are redrawn.
//! - [`present`]: frames presented on a thread of their own, so that the
//!   next frame's UI is built while this one is rasterized and shown.
//! - [`settings`]: what is remembered between runs.
//! - [`robot`]: the real-robot state: repairs, presets, the ideal-robot
//!   comparison and the Monte Carlo band (computed in the background).
//! - [`variant`]: the control-law variants (paper, continuous, intermittent
//!   everywhere, event-triggered, sampled, impulsive) derived from and
//!   written into the problem, and the event trigger's repair.

pub mod app;
pub mod atlas;
pub mod canvas;
pub mod capture;
pub mod compare;
pub mod damage;
pub mod model;
pub mod panels;
pub mod present;
pub mod robot;
pub mod settings;
pub mod variant;

pub use app::{run, GuiOptions};
pub use model::Model;

/// Why the app could not run.
#[derive(Debug, thiserror::Error)]
pub enum UiError {
    /// No display server to open a window on.
    #[error("cannot open a window ({0}); without a display use `intertrack render` to draw frames offscreen")]
    NoDisplay(String),
    /// The GPU could not be set up for the window.
    #[error("{0}")]
    Gpu(String),
    /// The event loop failed.
    #[error("the window's event loop failed: {0}")]
    EventLoop(String),
    /// A screenshot or recording failed.
    #[error("capture failed: {0}")]
    Capture(String),
}
