//! The view: egui panels that show and edit a [`Model`]. No winit, no wgpu:
//! the scene arrives as a texture id, and requests for the app glue (capture,
//! record, quit) go out as [`Action`]s, so the whole UI runs under
//! `egui_kittest` too.

use std::path::PathBuf;

use egui::{Color32, Key, Pos2, Rect, RichText, Sense, Stroke, Ui, Vec2};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use glam::DVec2;

use super::atlas::view::atlas_window;
pub use super::atlas::view::AtlasImage;
use super::compare::view::compare_window;
use super::model::{
    decay_envelope, skip_zero, theorem_text, Model, SceneDrag, Tone, D_MIN_ABS, POSITIVE_MIN,
    SHIPPED, SPEED_RANGE, WIDTH_MIN_FRACTION,
};
use crate::render::{view_rects, Theme, ViewKind, ViewLayout};
use crate::sim::{Mode, Reference, Run, Schedule, SwitchingSet};

mod menu;
mod parameters;
mod robot;
mod scene_view;
mod theorem;
mod timeline;

use menu::{help_window, top_bar};
use parameters::parameters_panel;
use scene_view::scene_view;
use theorem::{metrics_panel, theorem_panel};
use timeline::bottom_panel;

/// A request from the UI to the app glue.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Save the scene view (offscreen, at its pixel size) to a PNG.
    ScreenshotScene(PathBuf),
    /// Save the whole window's next frame to a PNG.
    ScreenshotWindow(PathBuf),
    /// Record the whole horizon of the view to a GIF or APNG.
    Record {
        /// `.gif` or `.apng`.
        path: PathBuf,
        /// Frames per simulated second.
        fps: u32,
    },
    /// Forget the remembered settings and restore the defaults.
    ResetSettings,
}

/// The scene texture the app rendered for this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneImage {
    /// egui's id of the native texture, `None` before the first render (or in tests).
    pub texture: Option<egui::TextureId>,
    /// Its size in pixels.
    pub size_px: [u32; 2],
}

/// What the UI tells the app after a frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UiOutput {
    /// Requests.
    pub actions: Vec<Action>,
    /// Size in pixels the scene texture should have (the central area).
    pub scene_size_px: Option<[u32; 2]>,
    /// Size in pixels the atlas heatmap texture should have (while open).
    pub atlas_size_px: Option<[u32; 2]>,
}

const MODE_COLORS_FALLBACK: [Color32; 4] = [
    Color32::from_rgb(30, 136, 229),
    Color32::from_rgb(229, 57, 53),
    Color32::from_rgb(158, 158, 158),
    Color32::from_rgb(142, 36, 170),
];

/// Colours of the four modes, taken from the renderer's theme so plots and
/// scene agree.
pub fn mode_colors(dark: bool) -> [Color32; 4] {
    let theme = if dark { Theme::dark() } else { Theme::light() };
    let mut out = MODE_COLORS_FALLBACK;
    for (o, c) in out.iter_mut().zip(theme.modes.iter()) {
        let [r, g, b, _] = c.to_rgba8();
        *o = Color32::from_rgb(r, g, b);
    }
    out
}

/// Draws the whole UI into `ui` and applies the user's edits to `model`
/// (the Atlas window, when open, without its texture).
pub fn show(ui: &mut Ui, model: &mut Model, scene: SceneImage) -> UiOutput {
    show_with_atlas(ui, model, scene, AtlasImage::default())
}

/// Like [`show`], with the atlas heatmap texture the app drew.
pub fn show_with_atlas(
    ui: &mut Ui,
    model: &mut Model,
    scene: SceneImage,
    atlas: AtlasImage,
) -> UiOutput {
    let mut out = UiOutput::default();
    // The Monte Carlo band arrives from a worker thread; look while it runs.
    model.robot.poll();
    if model.robot.in_progress().is_some() {
        ui.ctx()
            .request_repaint_after(std::time::Duration::from_millis(100));
    }
    if model.atlas.open {
        out.atlas_size_px = atlas_window(ui.ctx(), model, atlas);
    }
    if model.compare.open {
        compare_window(ui.ctx(), model);
    }
    handle_keys(ui, model, &mut out);
    handle_dropped_files(ui, model);
    if model.view.presentation {
        egui::CentralPanel::no_frame().show(ui, |ui| {
            scene_view(ui, model, scene, &mut out);
        });
        return out;
    }
    // Panel sizes follow the window so that the scene keeps the most room.
    let screen = ui.available_rect_before_wrap();
    let bottom = (0.36 * screen.height()).clamp(150.0, 320.0);
    let side_max = (0.27 * screen.width()).max(160.0);
    egui::Panel::top("menu").show(ui, |ui| top_bar(ui, model, &mut out));
    egui::Panel::bottom("timeline")
        .resizable(false)
        .exact_size(bottom)
        .show(ui, |ui| bottom_panel(ui, model));
    egui::Panel::left("parameters")
        .resizable(true)
        .default_size(300.0_f32.min(side_max))
        .max_size(side_max)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| parameters_panel(ui, model));
        });
    egui::Panel::right("theorem")
        .resizable(true)
        .default_size(330.0_f32.min(side_max))
        .max_size(side_max)
        .show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                theorem_panel(ui, model);
                ui.separator();
                metrics_panel(ui, model);
            });
        });
    egui::CentralPanel::no_frame().show(ui, |ui| {
        scene_view(ui, model, scene, &mut out);
    });
    if model.view.help {
        help_window(ui, model);
    }
    out
}

fn handle_keys(ui: &mut Ui, model: &mut Model, out: &mut UiOutput) {
    if ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    let pressed = |k| ui.input(|i| i.key_pressed(k));
    if pressed(Key::Space) {
        model.toggle_play();
    }
    if pressed(Key::R) {
        model.clock.reset();
    }
    if pressed(Key::S) {
        out.actions.push(Action::ScreenshotWindow(PathBuf::from(
            "intertrack-window.png",
        )));
    }
    if pressed(Key::F) {
        model.cameras.fit_requested = true;
    }
    if pressed(Key::P) {
        model.view.presentation = !model.view.presentation;
    }
    if pressed(Key::Questionmark) || pressed(Key::F1) {
        model.view.help = !model.view.help;
    }
    if pressed(Key::Escape) {
        model.view.help = false;
        model.view.presentation = false;
    }
    if pressed(Key::ArrowRight) {
        model.step_period();
    }
}

fn handle_dropped_files(ui: &mut Ui, model: &mut Model) {
    let dropped: Vec<PathBuf> = ui.input(|i| {
        i.raw
            .dropped_files
            .iter()
            .map(|f| f.path().to_path_buf())
            .filter(|p| !p.as_os_str().is_empty())
            .collect()
    });
    for path in dropped {
        if path.extension().is_some_and(|e| e == "toml") {
            match model.open(&path) {
                Ok(()) => model.status = format!("opened {}", path.display()),
                Err(e) => model.status = format!("error: {e}"),
            }
        } else {
            model.status = format!("{}: drop a .toml scenario file", path.display());
        }
    }
}
