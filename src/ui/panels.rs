//! The view: egui panels that show and edit a [`Model`]. No winit, no wgpu:
//! the scene arrives as a texture id, and requests for the app glue (capture,
//! record, quit) go out as [`Action`]s, so the whole UI runs under
//! `egui_kittest` too.

use std::path::PathBuf;

use egui::{Color32, Key, Pos2, Rect, RichText, Sense, Stroke, Ui, Vec2};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use glam::DVec2;

use super::model::{
    decay_envelope, skip_zero, theorem_text, Model, SceneDrag, Tone, D_MIN_ABS, POSITIVE_MIN,
    SHIPPED, SPEED_RANGE, WIDTH_MIN_FRACTION,
};
use crate::render::{view_rects, Theme, ViewKind, ViewLayout};
use crate::sim::{ControllerKind, Mode, Reference, Run, Schedule, SwitchingSet};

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

/// Draws the whole UI into `ui` and applies the user's edits to `model`.
pub fn show(ui: &mut Ui, model: &mut Model, scene: SceneImage) -> UiOutput {
    let mut out = UiOutput::default();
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

fn top_bar(ui: &mut Ui, model: &mut Model, out: &mut UiOutput) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("Scenario", |ui| {
            for (name, _) in SHIPPED {
                if ui.button(name).clicked() {
                    if let Err(e) = model.load_shipped(name) {
                        model.status = format!("error: {e}");
                    }
                    ui.close();
                }
            }
        });
        ui.menu_button("View", |ui| {
            ui.radio_value(
                &mut model.view.layout,
                ViewLayout::Both,
                "World + phase plane",
            );
            ui.radio_value(&mut model.view.layout, ViewLayout::World, "World only");
            ui.radio_value(
                &mut model.view.layout,
                ViewLayout::Phase,
                "Phase plane only",
            );
            ui.separator();
            ui.checkbox(&mut model.view.dark, "Dark theme");
            ui.checkbox(&mut model.view.show_grid, "Grid");
            ui.checkbox(&mut model.view.show_legend, "Legend");
            ui.checkbox(&mut model.view.follow, "Follow robot");
            let mut ghost = model.view.ghost;
            if ui
                .checkbox(&mut ghost, "Ghost: continuous baseline")
                .changed()
            {
                model.set_ghost(ghost);
            }
            ui.separator();
            if ui.button("Presentation mode (P)").clicked() {
                model.view.presentation = true;
                ui.close();
            }
            if ui.button("Reset settings to defaults").clicked() {
                out.actions.push(Action::ResetSettings);
                ui.close();
            }
        });
        ui.menu_button("Capture", |ui| {
            if ui.button("Screenshot of the scene").clicked() {
                out.actions.push(Action::ScreenshotScene(PathBuf::from(
                    "intertrack-scene.png",
                )));
                ui.close();
            }
            if ui.button("Screenshot of the window (S)").clicked() {
                out.actions.push(Action::ScreenshotWindow(PathBuf::from(
                    "intertrack-window.png",
                )));
                ui.close();
            }
            ui.separator();
            ui.horizontal(|ui| {
                ui.label("Record to");
                ui.text_edit_singleline(&mut model.record_path);
            });
            ui.add(egui::Slider::new(&mut model.record_fps, 5..=60).text("frames/s"));
            let enabled = model.recording.is_none();
            if ui
                .add_enabled(enabled, egui::Button::new("Record the whole run"))
                .clicked()
            {
                out.actions.push(Action::Record {
                    path: PathBuf::from(model.record_path.trim()),
                    fps: model.record_fps,
                });
                ui.close();
            }
        });
        if ui.button("?").on_hover_text("Keyboard shortcuts").clicked() {
            model.view.help = !model.view.help;
        }
        ui.separator();
        ui.label("File:");
        ui.add(
            egui::TextEdit::singleline(&mut model.path_text)
                .hint_text("path/to/scenario.toml")
                .desired_width(220.0),
        );
        if ui.button("Open").clicked() {
            let path = PathBuf::from(model.path_text.trim());
            if let Err(e) = model.open(&path) {
                model.status = format!("error: {e}");
            }
        }
        if ui.button("Save").clicked() {
            let path = PathBuf::from(model.path_text.trim());
            if let Err(e) = model.save(&path) {
                model.status = format!("error: {e}");
            }
        }
        ui.separator();
        ui.label(RichText::new(&model.scenario.name).strong());
        if let Some(r) = &model.recording {
            ui.label(format!("recording {}/{}", r.done, r.total));
        }
        if !model.status.is_empty() {
            let color = if model.status.starts_with("error") {
                Color32::from_rgb(200, 40, 40)
            } else {
                ui.visuals().weak_text_color()
            };
            ui.label(RichText::new(&model.status).color(color));
        }
    });
}

/// A labelled slider with typed entry; returns the new value when it changed.
fn slider(
    ui: &mut Ui,
    label: &str,
    hint: &str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    unit: &str,
    log: bool,
) -> Option<f64> {
    let mut v = value;
    let response = ui
        .add(
            egui::Slider::new(&mut v, range)
                .text(label)
                .suffix(unit)
                .logarithmic(log)
                .max_decimals(4),
        )
        .on_hover_text(hint);
    ui.end_row();
    // The slider rounds to its decimals even untouched: ignore changes at
    // the level of floating-point noise so that idle frames re-simulate nothing.
    let moved = (v - value).abs() > 1e-12 * value.abs().max(1e-3);
    (response.changed() && moved).then_some(v)
}

fn parameters_panel(ui: &mut Ui, model: &mut Model) {
    ui.heading("Parameters");
    let p = model.problem().clone();
    egui::CollapsingHeader::new("Controller")
        .default_open(true)
        .show(ui, |ui| {
            ui.horizontal(|ui| {
                let mut kind = p.controller.kind;
                ui.selectable_value(&mut kind, ControllerKind::Intermittent, "intermittent");
                ui.selectable_value(&mut kind, ControllerKind::Continuous, "continuous");
                if kind != p.controller.kind {
                    model.edit(|q| q.controller.kind = kind);
                }
            });
            ui.horizontal(|ui| {
                ui.label("switching set");
                let mut set = p.controller.set;
                ui.selectable_value(&mut set, SwitchingSet::Box, "box Ωρ");
                ui.selectable_value(&mut set, SwitchingSet::Disc, "disc |e| ≤ 1/ρ");
                if set != p.controller.set {
                    model.edit(|q| q.controller.set = set);
                }
            });
            egui::Grid::new("gains").num_columns(2).show(ui, |ui| {
                let c = &p.controller;
                if let Some(v) = slider(
                    ui,
                    "k1",
                    "gain on the body-frame error e_x",
                    c.k1,
                    POSITIVE_MIN..=5.0,
                    " 1/s",
                    true,
                ) {
                    model.edit(|q| q.controller.k1 = v);
                }
                if let Some(v) = slider(
                    ui,
                    "k2",
                    "gain on the body-frame error e_y",
                    c.k2,
                    POSITIVE_MIN..=10.0,
                    " 1/(m·s)",
                    true,
                ) {
                    model.edit(|q| q.controller.k2 = v);
                }
                if let Some(v) = slider(
                    ui,
                    "ρ",
                    "Ωρ has half-side 1/ρ",
                    c.rho,
                    0.1..=50.0,
                    " 1/m",
                    true,
                ) {
                    model.edit(|q| q.controller.rho = v);
                }
            });
        });
    egui::CollapsingHeader::new("Schedule")
        .default_open(true)
        .show(ui, |ui| schedule_editor(ui, model));
    egui::CollapsingHeader::new("Robot")
        .default_open(true)
        .show(ui, |ui| {
            egui::Grid::new("robot").num_columns(2).show(ui, |ui| {
                let r = &p.robot;
                if let Some(v) = slider(
                    ui,
                    "d",
                    "offset of N ahead of M (≠ 0)",
                    r.d,
                    -1.0..=1.0,
                    " m",
                    false,
                ) {
                    let d = skip_zero(r.d, v, D_MIN_ABS);
                    model.edit(|q| q.robot.d = d);
                }
                if let Some(v) = slider(ui, "x0", "M(0), x", r.initial.m.x, -3.0..=3.0, " m", false)
                {
                    model.edit(|q| q.robot.initial.m.x = v);
                }
                if let Some(v) = slider(ui, "y0", "M(0), y", r.initial.m.y, -3.0..=3.0, " m", false)
                {
                    model.edit(|q| q.robot.initial.m.y = v);
                }
                let pi = std::f64::consts::PI;
                if let Some(v) = slider(
                    ui,
                    "θ0",
                    "heading at t = 0",
                    r.initial.theta,
                    -2.0 * pi..=2.0 * pi,
                    " rad",
                    false,
                ) {
                    model.edit(|q| q.robot.initial.theta = v);
                }
            });
        });
    egui::CollapsingHeader::new("Reference")
        .default_open(true)
        .show(ui, |ui| reference_editor(ui, model));
    egui::CollapsingHeader::new("Simulation")
        .default_open(false)
        .show(ui, |ui| {
            egui::Grid::new("sim").num_columns(2).show(ui, |ui| {
                let t_end = model.scenario.options.t_end;
                if let Some(v) = slider(ui, "t_end", "horizon", t_end, 1.0..=120.0, " s", false) {
                    model.scenario.options.t_end = v;
                    model.resimulate();
                }
            });
        });
    ui.separator();
    let t = model.timing;
    ui.label(
        RichText::new(format!(
            "re-simulation: {:.2} ms (+ baseline {:.2} ms)",
            t.simulate_ms, t.baseline_ms
        ))
        .small()
        .weak(),
    );
}

fn schedule_editor(ui: &mut Ui, model: &mut Model) {
    let schedule = model.problem().schedule.clone();
    let period = schedule.period();
    ui.horizontal(|ui| {
        let kinds = ["periodic", "list", "random"];
        let current = schedule.kind_name();
        for k in kinds {
            if ui.selectable_label(current == k, k).clicked() && current != k {
                let (lo, hi) = schedule.width_range();
                let w = 0.5 * (lo + hi);
                let new = match k {
                    "periodic" => Schedule::Periodic { period, width: w },
                    "list" => Schedule::List {
                        period,
                        widths: vec![hi, lo.min(0.5 * period)],
                    },
                    _ => Schedule::Random {
                        period,
                        min: 0.5 * w,
                        max: w,
                        seed: 1,
                    },
                };
                model.edit(|q| q.schedule = new);
            }
        }
    });
    let wmin = WIDTH_MIN_FRACTION * period;
    let wmax = (1.0 - WIDTH_MIN_FRACTION) * period;
    egui::Grid::new("schedule").num_columns(2).show(ui, |ui| {
        if let Some(v) = slider(ui, "T", "period", period, 0.005..=2.0, " s", true) {
            model.edit(|q| set_period(&mut q.schedule, v));
        }
        match schedule {
            Schedule::Periodic { width, .. } => {
                if let Some(v) = slider(
                    ui,
                    "Δ",
                    "control width per period (< T)",
                    width,
                    wmin..=wmax,
                    " s",
                    false,
                ) {
                    model.edit(|q| {
                        if let Schedule::Periodic { width, .. } = &mut q.schedule {
                            *width = v;
                        }
                    });
                }
                let duty = width / period;
                if let Some(v) = slider(
                    ui,
                    "Δ/T",
                    "duty cycle",
                    duty,
                    WIDTH_MIN_FRACTION..=1.0 - WIDTH_MIN_FRACTION,
                    "",
                    false,
                ) {
                    model.edit(|q| {
                        if let Schedule::Periodic { width, period } = &mut q.schedule {
                            *width = v * *period;
                        }
                    });
                }
            }
            Schedule::List { widths, .. } => {
                for (i, w) in widths.iter().enumerate() {
                    let name = format!("Δ{i}");
                    if let Some(v) = slider(
                        ui,
                        &name,
                        "width of period k ≡ i (mod n)",
                        *w,
                        wmin..=wmax,
                        " s",
                        false,
                    ) {
                        model.edit(|q| {
                            if let Schedule::List { widths, .. } = &mut q.schedule {
                                if let Some(x) = widths.get_mut(i) {
                                    *x = v;
                                }
                            }
                        });
                    }
                }
                ui.horizontal(|ui| {
                    if ui.small_button("+ width").clicked() {
                        model.edit(|q| {
                            if let Schedule::List { widths, period } = &mut q.schedule {
                                widths.push(0.5 * *period);
                            }
                        });
                    }
                    if ui.small_button("− width").clicked() {
                        model.edit(|q| {
                            if let Schedule::List { widths, .. } = &mut q.schedule {
                                if widths.len() > 1 {
                                    widths.pop();
                                }
                            }
                        });
                    }
                });
                ui.end_row();
            }
            Schedule::Random { min, max, seed, .. } => {
                if let Some(v) =
                    slider(ui, "Δ min", "smallest width", min, wmin..=wmax, " s", false)
                {
                    model.edit(|q| {
                        if let Schedule::Random { min, max, .. } = &mut q.schedule {
                            *min = v;
                            *max = max.max(v);
                        }
                    });
                }
                if let Some(v) = slider(ui, "Δ max", "largest width", max, wmin..=wmax, " s", false)
                {
                    model.edit(|q| {
                        if let Schedule::Random { min, max, .. } = &mut q.schedule {
                            *max = v;
                            *min = min.min(v);
                        }
                    });
                }
                ui.label("seed");
                let mut s = seed;
                if ui.add(egui::DragValue::new(&mut s)).changed() {
                    model.edit(|q| {
                        if let Schedule::Random { seed, .. } = &mut q.schedule {
                            *seed = s;
                        }
                    });
                }
                ui.end_row();
            }
        }
    });
}

/// Sets T and scales nothing: widths are clamped into (0, T) by `sanitize`.
fn set_period(schedule: &mut Schedule, v: f64) {
    match schedule {
        Schedule::Periodic { period, .. }
        | Schedule::List { period, .. }
        | Schedule::Random { period, .. } => *period = v,
    }
}

fn reference_editor(ui: &mut Ui, model: &mut Model) {
    let reference = model.problem().reference.clone();
    let current = reference.kind_name();
    ui.horizontal_wrapped(|ui| {
        for k in ["paper", "circle", "line", "figure-eight"] {
            if ui.selectable_label(current == k, k).clicked() && current != k {
                let new = match k {
                    "paper" => Reference::PaperCircle,
                    "circle" => Reference::Circle {
                        center: DVec2::ZERO,
                        radius: 0.5,
                        rate: 0.5,
                        phase: 0.0,
                    },
                    "line" => Reference::Line {
                        start: DVec2::ZERO,
                        velocity: DVec2::new(0.05, 0.02),
                    },
                    _ => Reference::FigureEight {
                        center: DVec2::ZERO,
                        half_width: 0.6,
                        height: 0.6,
                        rate: 0.3,
                        phase: 0.0,
                    },
                };
                model.edit(|q| q.reference = new);
            }
        }
    });
    egui::Grid::new("reference").num_columns(2).show(ui, |ui| {
        let mut new = reference.clone();
        let mut changed = false;
        let mut f = |ui: &mut Ui, label: &str, v: &mut f64, range, unit, log| {
            if let Some(x) = slider(ui, label, label, *v, range, unit, log) {
                *v = x;
                changed = true;
            }
        };
        match &mut new {
            Reference::PaperCircle => {
                ui.label("P(t) = (0.1 − 0.1 cos t, 0.1 sin t)");
                ui.end_row();
            }
            Reference::Circle {
                center,
                radius,
                rate,
                phase,
            } => {
                f(ui, "cx", &mut center.x, -3.0..=3.0, " m", false);
                f(ui, "cy", &mut center.y, -3.0..=3.0, " m", false);
                f(ui, "radius", radius, 0.01..=3.0, " m", false);
                f(ui, "rate", rate, -3.0..=3.0, " rad/s", false);
                f(ui, "phase", phase, -3.2..=3.2, " rad", false);
            }
            Reference::Line { start, velocity } => {
                f(ui, "x(0)", &mut start.x, -3.0..=3.0, " m", false);
                f(ui, "y(0)", &mut start.y, -3.0..=3.0, " m", false);
                f(ui, "vx", &mut velocity.x, -1.0..=1.0, " m/s", false);
                f(ui, "vy", &mut velocity.y, -1.0..=1.0, " m/s", false);
            }
            Reference::FigureEight {
                center,
                half_width,
                height,
                rate,
                phase,
            } => {
                f(ui, "cx", &mut center.x, -3.0..=3.0, " m", false);
                f(ui, "cy", &mut center.y, -3.0..=3.0, " m", false);
                f(ui, "half width", half_width, 0.01..=3.0, " m", false);
                f(ui, "height", height, 0.01..=3.0, " m", false);
                f(ui, "rate", rate, -3.0..=3.0, " rad/s", false);
                f(ui, "phase", phase, -3.2..=3.2, " rad", false);
            }
        }
        if changed {
            model.edit(|q| q.reference = new);
        }
    });
    ui.label(
        RichText::new(format!("v_max = {:.4} m/s", reference.v_max()))
            .small()
            .weak(),
    );
}

fn tone_color(ui: &Ui, tone: Tone) -> Color32 {
    let dark = ui.visuals().dark_mode;
    match (tone, dark) {
        (Tone::Good, false) => Color32::from_rgb(27, 122, 46),
        (Tone::Good, true) => Color32::from_rgb(110, 210, 120),
        (Tone::Bad, false) => Color32::from_rgb(190, 30, 30),
        (Tone::Bad, true) => Color32::from_rgb(255, 110, 100),
        (Tone::Warning, false) => Color32::from_rgb(150, 95, 0),
        (Tone::Warning, true) => Color32::from_rgb(240, 180, 70),
        (Tone::Info, _) => ui.visuals().text_color(),
    }
}

fn theorem_panel(ui: &mut Ui, model: &mut Model) {
    ui.heading("Theorem 1, condition (3.3)");
    let text = theorem_text(model.problem(), model.run.as_ref());
    ui.horizontal(|ui| {
        badge(ui, "as printed", text.printed_holds);
        badge(ui, "as the proof needs", text.proof_holds);
    });
    for (tone, line) in &text.lines {
        ui.label(RichText::new(line).color(tone_color(ui, *tone)));
    }
    if let Some(run) = &model.run {
        if !run.contractions.is_empty() {
            egui::CollapsingHeader::new(format!(
                "Per-period contraction ({} periods)",
                run.contractions.len()
            ))
            .default_open(false)
            .show(ui, |ui| {
                egui::Grid::new("contractions")
                    .striped(true)
                    .num_columns(4)
                    .show(ui, |ui| {
                        ui.strong("k");
                        ui.strong("V((k+1)T)/V(kT)");
                        ui.strong("proof");
                        ui.strong("printed");
                        ui.end_row();
                        for c in run.contractions.iter().take(200) {
                            ui.label(c.k.to_string());
                            ui.label(format!("{:.5}", c.ratio));
                            let mark = |b: bool| if b { "broken" } else { "ok" };
                            ui.label(mark(c.breaks_proof()));
                            ui.label(mark(c.breaks_printed()));
                            ui.end_row();
                        }
                    });
            });
        }
    }
    if let Some(e) = &model.sim_error {
        ui.label(RichText::new(format!("Simulation failed: {e}")).color(tone_color(ui, Tone::Bad)));
    }
}

fn badge(ui: &mut Ui, what: &str, holds: bool) {
    let (text, fill) = if holds {
        ("held", Color32::from_rgb(46, 125, 50))
    } else {
        ("broken", Color32::from_rgb(198, 40, 40))
    };
    egui::Frame::new()
        .fill(fill)
        .corner_radius(4.0)
        .inner_margin(egui::Margin::symmetric(6, 2))
        .show(ui, |ui| {
            ui.label(RichText::new(format!("{what}: {text}")).color(Color32::WHITE));
        });
}

fn fmt_opt(t: Option<f64>) -> String {
    t.map_or_else(|| "never".into(), |t| format!("{t:.2} s"))
}

fn metrics_panel(ui: &mut Ui, model: &Model) {
    ui.heading("Metrics");
    let Some(run) = &model.run else {
        ui.label("no run");
        return;
    };
    let base = model.baseline.as_ref();
    egui::Grid::new("metrics")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            ui.strong("");
            ui.strong("this run");
            ui.strong(if base.is_some() { "continuous" } else { "" });
            ui.end_row();
            let mut row = |name: &str, f: &dyn Fn(&Run) -> String| {
                ui.label(name);
                ui.label(f(run));
                ui.label(base.map(f).unwrap_or_default());
                ui.end_row();
            };
            row("first entry into Ωρ", &|r| fmt_opt(r.metrics.first_entry));
            row("settling time", &|r| fmt_opt(r.metrics.settling_time));
            row("control active", &|r| {
                format!("{:.1} %", 100.0 * r.metrics.active_fraction)
            });
            row("∫ v² + ω² dt", &|r| {
                format!("{:.4}", r.metrics.effort_l2)
            });
            row("∫ |v| + |ω| dt", &|r| {
                format!("{:.4}", r.metrics.effort_l1)
            });
            row("peak |v|", &|r| format!("{:.3} m/s", r.metrics.peak_v));
            row("peak |ω|", &|r| {
                format!("{:.3} rad/s", r.metrics.peak_omega)
            });
            row("mode switches", &|r| r.metrics.switches.to_string());
            row("time sliding", &|r| {
                format!("{:.2} s", r.metrics.sliding_time())
            });
        });
}

fn bottom_panel(ui: &mut Ui, model: &mut Model) {
    ui.add_space(4.0);
    ui.horizontal(|ui| {
        let play = if model.clock.playing { "Pause" } else { "Play" };
        if ui.button(play).on_hover_text("Space").clicked() {
            model.toggle_play();
        }
        if ui
            .button("Step T")
            .on_hover_text("one period (Right arrow)")
            .clicked()
        {
            model.step_period();
        }
        if ui.button("Reset").on_hover_text("R").clicked() {
            model.clock.reset();
        }
        let mut speed = model.clock.speed;
        if ui
            .add(
                egui::Slider::new(&mut speed, SPEED_RANGE.0..=SPEED_RANGE.1)
                    .logarithmic(true)
                    .text("speed")
                    .suffix("×")
                    .max_decimals(2),
            )
            .changed()
        {
            model.clock.set_speed(speed);
        }
        if ui.button("Fit").on_hover_text("F").clicked() {
            model.cameras.fit_requested = true;
        }
        ui.checkbox(&mut model.view.follow, "follow");
    });
    let t_end = model.clock.t_end;
    ui.horizontal(|ui| {
        let mut t = model.clock.t;
        ui.spacing_mut().slider_width = (ui.available_width() - 160.0).max(100.0);
        if ui
            .add(
                egui::Slider::new(&mut t, 0.0..=t_end)
                    .text("time")
                    .suffix(" s")
                    .max_decimals(2),
            )
            .changed()
        {
            model.clock.seek(t);
        }
    });
    mode_strip(ui, model);
    plots(ui, model);
}

fn mode_strip(ui: &mut Ui, model: &mut Model) {
    let Some(run) = &model.run else { return };
    let colors = mode_colors(model.view.dark);
    let (rect, response) = ui.allocate_exact_size(
        Vec2::new(ui.available_width(), 14.0),
        Sense::click_and_drag(),
    );
    let painter = ui.painter_at(rect);
    let t_end = model.clock.t_end.max(1e-9);
    let x_of = |t: f64| rect.left() + (t / t_end) as f32 * rect.width();
    let mut start = 0usize;
    let samples = &run.samples;
    for i in 1..=samples.len() {
        if i == samples.len() || samples[i].mode != samples[start].mode {
            let t1 = samples.get(i).map_or(t_end, |s| s.t);
            let r = Rect::from_x_y_ranges(x_of(samples[start].t)..=x_of(t1), rect.y_range());
            painter.rect_filled(r, 0.0, colors[samples[start].mode.index()]);
            start = i;
        }
    }
    let cx = x_of(model.clock.t);
    painter.line_segment(
        [Pos2::new(cx, rect.top()), Pos2::new(cx, rect.bottom())],
        Stroke::new(2.0, ui.visuals().text_color()),
    );
    if let Some(pos) = response.interact_pointer_pos() {
        model
            .clock
            .seek(f64::from((pos.x - rect.left()) / rect.width()) * t_end);
    }
    ui.horizontal(|ui| {
        for mode in Mode::ALL {
            let (r, _) = ui.allocate_exact_size(Vec2::splat(10.0), Sense::hover());
            ui.painter().rect_filled(r, 2.0, colors[mode.index()]);
            ui.label(RichText::new(mode.as_str()).small());
        }
    });
}

fn plots(ui: &mut Ui, model: &mut Model) {
    let Some(run) = &model.run else { return };
    let t_now = model.clock.t;
    let height = (ui.available_height() - 6.0).max(80.0);
    let width = (ui.available_width() / 3.0 - 8.0).max(120.0);
    let link = egui::Id::unique("plots-x");
    let mut seek: Option<f64> = None;
    let cursor = || {
        VLine::new("", t_now)
            .color(Color32::from_gray(120))
            .width(1.0)
    };
    let series = |f: &dyn Fn(&crate::sim::Sample) -> f64| -> PlotPoints<'static> {
        run.samples.iter().map(|s| [s.t, f(s)]).collect()
    };
    let base = |plot: Plot<'static>| {
        plot.width(width)
            .height(height)
            .allow_drag(false)
            .allow_zoom(false)
            .allow_scroll(false)
            .allow_boxed_zoom(false)
            .allow_double_click_reset(false)
            .y_axis_min_width(40.0)
            .link_cursor(link, [true, false])
            .legend(
                Legend::default()
                    .position(egui_plot::Corner::RightTop)
                    .background_alpha(0.6),
            )
    };
    ui.horizontal(|ui| {
        let r = base(Plot::new("errors"))
            .x_axis_label("t (s)")
            .show(ui, |pui| {
                pui.line(Line::new("e_x (m)", series(&|s| s.e.x)));
                pui.line(Line::new("e_y (m)", series(&|s| s.e.y)));
                pui.vline(cursor());
                pui.pointer_coordinate()
            });
        if r.response.is_pointer_button_down_on() {
            seek = r.inner.map(|p| p.x);
        }
        let v0 = run.samples.first().map_or(1.0, |s| s.lyapunov).max(1e-300);
        let times: Vec<f64> = run.samples.iter().step_by(10).map(|s| s.t).collect();
        let envelope = decay_envelope(model.problem(), v0, &times);
        let floor = 1e-16f64;
        let r = base(Plot::new("lyapunov"))
            .x_axis_label("t (s)")
            .y_axis_formatter(|mark, _| format!("1e{:.0}", mark.value))
            .show(ui, |pui| {
                pui.line(Line::new(
                    "V = |e|²/2",
                    series(&|s| s.lyapunov.max(floor).log10()),
                ));
                // A growing envelope (σ ≤ 0) is cut at 10·V(0) so that it does
                // not flatten V itself.
                let env: PlotPoints<'static> = envelope
                    .iter()
                    .take_while(|&&[_, v]| v <= 10.0 * v0)
                    .map(|&[t, v]| [t, v.max(floor).log10()])
                    .collect();
                pui.line(
                    Line::new("V(0)·e^(−σt/T)", env)
                        .style(egui_plot::LineStyle::dashed_loose())
                        .color(Color32::from_rgb(120, 120, 120)),
                );
                pui.vline(cursor());
                pui.pointer_coordinate()
            });
        if r.response.is_pointer_button_down_on() {
            seek = r.inner.map(|p| p.x);
        }
        let r = base(Plot::new("inputs"))
            .x_axis_label("t (s)")
            .show(ui, |pui| {
                pui.line(Line::new("v (m/s)", series(&|s| s.input.v)));
                pui.line(Line::new("ω (rad/s)", series(&|s| s.input.omega)));
                pui.vline(cursor());
                pui.pointer_coordinate()
            });
        if r.response.is_pointer_button_down_on() {
            seek = r.inner.map(|p| p.x);
        }
    });
    if let Some(t) = seek {
        model.clock.seek(t);
    }
}

/// Maps a position in the scene image (points) to the view under it:
/// `(view kind, pixel inside that view, view size in pixels)`.
fn view_at(
    layout: ViewLayout,
    image_rect: Rect,
    size_px: [u32; 2],
    pos: Pos2,
) -> Option<(ViewKind, [f64; 2], [u32; 2])> {
    let px_per_pt_x = f64::from(size_px[0]) / f64::from(image_rect.width().max(1.0));
    let px_per_pt_y = f64::from(size_px[1]) / f64::from(image_rect.height().max(1.0));
    let image_px = [
        f64::from(pos.x - image_rect.left()) * px_per_pt_x,
        f64::from(pos.y - image_rect.top()) * px_per_pt_y,
    ];
    view_rects(layout, size_px).into_iter().find_map(|r| {
        let local = [image_px[0] - f64::from(r.x), image_px[1] - f64::from(r.y)];
        let inside = local[0] >= 0.0
            && local[1] >= 0.0
            && local[0] < f64::from(r.w)
            && local[1] < f64::from(r.h);
        inside.then_some((r.kind, local, r.size()))
    })
}

/// Screen position (points) of a world point in the world view.
fn world_to_screen(
    model: &Model,
    image_rect: Rect,
    size_px: [u32; 2],
    world: DVec2,
) -> Option<Pos2> {
    let rect = view_rects(model.view.layout, size_px)
        .into_iter()
        .find(|r| r.kind == ViewKind::World)?;
    let px = model.cameras.world.px_from_world(world, rect.size());
    let pt_per_px_x = image_rect.width() / size_px[0].max(1) as f32;
    let pt_per_px_y = image_rect.height() / size_px[1].max(1) as f32;
    Some(Pos2::new(
        image_rect.left() + (px.x as f32 + rect.x as f32) * pt_per_px_x,
        image_rect.top() + (px.y as f32 + rect.y as f32) * pt_per_px_y,
    ))
}

const HEADING_HANDLE_PT: f32 = 42.0;
const HANDLE_HIT_PT: f32 = 10.0;

fn scene_view(ui: &mut Ui, model: &mut Model, scene: SceneImage, out: &mut UiOutput) {
    // In a window too small for the panels' contents, the central area can
    // be overlapped: never draw outside what is left of it.
    let rect = ui.available_rect_before_wrap().intersect(ui.clip_rect());
    if !(rect.width() >= 16.0 && rect.height() >= 16.0) {
        return;
    }
    let ppp = ui.ctx().pixels_per_point();
    let want = [
        ((rect.width() * ppp).round() as u32).max(1),
        ((rect.height() * ppp).round() as u32).max(1),
    ];
    out.scene_size_px = Some(want);
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "scene view"));
    match scene.texture {
        Some(id) => {
            let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
            ui.painter().image(id, rect, uv, Color32::WHITE);
        }
        None => {
            ui.painter()
                .rect_filled(rect, 0.0, ui.visuals().extreme_bg_color);
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "scene",
                egui::FontId::proportional(14.0),
                ui.visuals().weak_text_color(),
            );
        }
    }
    let size_px = if scene.texture.is_some() {
        scene.size_px
    } else {
        want
    };
    // Start-pose handles: M(0) and the heading θ0.
    let start = model.problem().robot.initial;
    let handles = world_to_screen(model, rect, size_px, start.m).map(|m_pt| {
        let dir = Vec2::new(start.theta.cos() as f32, -(start.theta.sin() as f32));
        (m_pt, m_pt + dir * HEADING_HANDLE_PT)
    });
    if let Some((m_pt, tip)) = handles {
        let painter = ui.painter_at(rect);
        let accent = Color32::from_rgb(255, 143, 0);
        painter.line_segment([m_pt, tip], Stroke::new(2.0, accent));
        painter.circle_stroke(m_pt, 7.0, Stroke::new(2.0, accent));
        painter.circle_filled(tip, 5.0, accent);
        let hovered = response
            .hover_pos()
            .is_some_and(|p| p.distance(m_pt) < HANDLE_HIT_PT || p.distance(tip) < HANDLE_HIT_PT);
        if hovered {
            painter.text(
                m_pt + Vec2::new(10.0, 10.0),
                egui::Align2::LEFT_TOP,
                "drag: start position / heading",
                egui::FontId::proportional(12.0),
                accent,
            );
        }
    }
    if response.drag_started() {
        model.drag = None;
        let origin = ui.input(|i| i.pointer.press_origin());
        if let Some(pos) = origin.or(response.interact_pointer_pos()) {
            if let Some((m_pt, tip)) = handles {
                if pos.distance(tip) < HANDLE_HIT_PT {
                    model.drag = Some(SceneDrag::Heading);
                } else if pos.distance(m_pt) < HANDLE_HIT_PT {
                    model.drag = Some(SceneDrag::Robot);
                }
            }
            if model.drag.is_none() {
                model.drag = match view_at(model.view.layout, rect, size_px, pos) {
                    Some((ViewKind::World, _, _)) => Some(SceneDrag::PanWorld),
                    Some((ViewKind::Phase, _, _)) => Some(SceneDrag::PanPhase),
                    None => None,
                };
            }
        }
    }
    if response.dragged() {
        let delta = response.drag_delta();
        let delta_px = [f64::from(delta.x * ppp), f64::from(delta.y * ppp)];
        let pointer = response.interact_pointer_pos();
        match model.drag {
            Some(SceneDrag::PanWorld) => {
                model.view.follow = false;
                model.cameras.world.pan_px(delta_px);
            }
            Some(SceneDrag::PanPhase) => model.cameras.phase.pan_px(delta_px),
            Some(SceneDrag::Robot) => {
                if let Some((ViewKind::World, px, vp)) =
                    pointer.and_then(|p| view_at(model.view.layout, rect, size_px, p))
                {
                    let world_from_px = model.cameras.world.world_from_px(px, vp);
                    model.edit(|q| q.robot.initial.m = world_from_px);
                }
            }
            Some(SceneDrag::Heading) => {
                if let (Some(p), Some((m_pt, _))) = (pointer, handles) {
                    let v = p - m_pt;
                    if v.length() > 3.0 {
                        let theta = f64::from((-v.y).atan2(v.x));
                        // Keep θ0 continuous with its previous value.
                        let old = start.theta;
                        let tau = std::f64::consts::TAU;
                        let theta = theta + tau * ((old - theta) / tau).round();
                        model.edit(|q| q.robot.initial.theta = theta);
                    }
                }
            }
            None => {}
        }
    }
    if response.drag_stopped() {
        model.drag = None;
    }
    if let Some(pos) = response.hover_pos() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = f64::from(zoom) * (f64::from(scroll) * 0.003).exp();
        if (factor - 1.0).abs() > 1e-6 {
            if let Some((kind, px, vp)) = view_at(model.view.layout, rect, size_px, pos) {
                let camera = match kind {
                    ViewKind::World => &mut model.cameras.world,
                    ViewKind::Phase => &mut model.cameras.phase,
                };
                camera.zoom_at(factor, px, vp);
            }
        }
    }
}

fn help_window(ui: &mut Ui, model: &mut Model) {
    let mut open = model.view.help;
    egui::Window::new("Keyboard and mouse")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, Vec2::ZERO)
        .show(ui.ctx(), |ui| {
            egui::Grid::new("help").num_columns(2).show(ui, |ui| {
                for (k, what) in [
                    ("Space", "play / pause"),
                    ("Right arrow", "step one period T"),
                    ("R", "reset to t = 0"),
                    ("S", "screenshot of the window"),
                    ("F", "fit the views"),
                    ("P", "presentation mode (hide panels)"),
                    ("?", "this help"),
                    ("drag orange ring", "move the start M(0) = (x0, y0)"),
                    ("drag orange dot", "turn the start heading θ0"),
                    ("drag elsewhere", "pan"),
                    ("wheel", "zoom"),
                    ("drop a .toml", "open that scenario"),
                ] {
                    ui.strong(k);
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
    model.view.help = open;
}
