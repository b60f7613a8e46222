#![warn(missing_docs)]
//! Renderer for intertrack scenes: world view (reference, robot, trails, Ωρ) and
//! error phase plane, drawn with our own wgpu pipelines plus an egui text overlay.
//!
//! The module knows nothing of the simulation: callers fill a [`SceneInput`].
//! One entry point serves windows and headless use:
//!
//! ```no_run
//! use intertrack::render::{FrameState, OffscreenRenderer, SceneInput, ViewLayout};
//! # fn main() -> Result<(), intertrack::render::RenderError> {
//! let scene = SceneInput::default(); // fill from the simulation
//! let mut off = OffscreenRenderer::new(&scene, 1280, 720)?;
//! let frame = FrameState::fit(&scene, [1280, 720], ViewLayout::Both, scene.samples.len());
//! let image = off.render(&frame)?;
//! intertrack::render::encode::write_png("frame.png", &image)?;
//! # Ok(()) }
//! ```
//!
//! With a window (see `examples/render_window.rs`):
//! `Renderer::new(&device, &queue, surface_format, 4)` and `set_scene` once, then per
//! frame `renderer.prepare(&device, &queue, &frame)` and
//! `renderer.render(&device, &queue, &surface_view)`; feed window events to
//! [`interact::ViewController`]. For the CLI, [`export::export_still`] and
//! [`export::export_animation`] do everything in one call.
//!
//! # How it draws
//! - `shaders/line.wgsl`: six vertices per segment `j`, which joins points `j` and
//!   `j+1` of a polyline. Where the adapter allows, one plain draw reads the points
//!   from a storage buffer (`line_pulled.wgsl`); otherwise one instance per segment
//!   gets them as vertex attributes (`line_instanced.wgsl`; see [`LinePath`]). The quad
//!   is expanded in pixels, so widths are constant at any zoom; the fragment shader
//!   computes capsule coverage (analytic anti-aliasing, round joins; a zero-length
//!   segment is a disc marker). Optional dashes use the arc length stored per point.
//!   `shaders/fill.wgsl` fills triangles (robot, Ωρ). MSAA (4x where supported)
//!   smooths fills and the overlay.
//! - Trails (M, N, P, error) are uploaded once and only appended to; a frame draws
//!   the prefix up to the current sample with instance ranges. Long histories use
//!   [`lod::LodTrail`]: Douglas–Peucker levels per 1024-sample chunk (mode changes
//!   kept), the coarsest level within 0.25 px is drawn, and coarse levels drop
//!   segments that retrace earlier ones, so a periodic steady state stops adding
//!   segments: the instance count is flat from 20 s to 2000 s.
//! - World positions are uploaded relative to a scene origin (f32 precision); the
//!   camera is `f64` ([`Camera2d`]), `clip_from_world` is built with
//!   `glam::camera::rh::proj::directx::orthographic`.
//! - Text (ticks, legend, time, mode) is egui, painted with a layer painter and
//!   rendered by egui-wgpu in the same pass; its clock is a fixed step per frame,
//!   so output is deterministic.

pub mod camera;
pub mod demo;
pub mod encode;
pub mod export;
pub mod frame;
pub mod grid;
pub mod heatmap;
pub mod interact;
pub mod lod;
pub mod offscreen;
pub mod pareto;
pub mod scene;
pub mod snapshot;
pub mod theme;

mod gpu;
pub use gpu::{begin_pass, texture_2d};
mod overlay;
mod renderer;

pub use camera::Camera2d;
pub use frame::{view_rects, FrameState, ViewKind, ViewRect};
pub use heatmap::{
    heatmap_cell_at, heatmap_point_at, render_heatmap, ColorScale, HeatAxis, HeatCurve, HeatValue,
    HeatmapInput, HeatmapRenderer, StatusStyle,
};
pub use offscreen::{Headless, OffscreenRenderer, OffscreenTarget, RgbaImage};
pub use renderer::{LinePath, Renderer};
pub use scene::{
    Mode, PredictedPath, PredictedPoints, SceneInput, SwitchSet, TrailSample, UpdateMarker,
    ViewLayout,
};
pub use theme::{Rgba, Theme};

/// Errors of the renderer and its headless / encoding helpers.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter (not even a software one).
    #[error(
        "no GPU adapter found; on Debian install a software one: apt-get install mesa-vulkan-drivers ({0})"
    )]
    NoAdapter(String),
    /// The adapter refused to create a device.
    #[error("could not create a GPU device: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    /// Waiting for the GPU failed.
    #[error("waiting for the GPU failed: {0}")]
    Poll(#[from] wgpu::PollError),
    /// The GPU reported an error (e.g. validation) while rendering.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// Mapping the readback buffer failed.
    #[error("reading the frame back failed: {0}")]
    Readback(String),
    /// Target size is zero or above the device limit.
    #[error("bad target size {width}x{height} (must be 1..={max})")]
    BadSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
        /// Device limit.
        max: u32,
    },
    /// File I/O.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    /// PNG encoding or decoding.
    #[error("PNG error: {0}")]
    Png(String),
    /// GIF encoding.
    #[error("GIF error: {0}")]
    Gif(String),
    /// A heatmap's input is malformed (the message says how).
    #[error("{0}")]
    BadInput(String),
    /// A background encoder thread died.
    #[error("encoder thread failed: {0}")]
    Thread(String),
}
