//! The top bar (file, view and help menus) and the help window.

use super::*;

pub(super) fn top_bar(ui: &mut Ui, model: &mut Model, out: &mut UiOutput) {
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
        let mut atlas = model.atlas.open;
        if ui
            .toggle_value(&mut atlas, "Atlas")
            .on_hover_text(
                "map a metric over two parameters (period × duty around the current values)",
            )
            .clicked()
        {
            if atlas {
                let scenario = model.scenario.clone();
                model.atlas.open_around(&scenario);
            } else {
                model.atlas.open = false;
                model.atlas.cancel();
            }
        }
        let mut compare = model.compare.open;
        if ui
            .toggle_value(&mut compare, "Compare")
            .on_hover_text(
                "every control-law variant on this scenario: the Pareto plot of resource against error",
            )
            .clicked()
        {
            if compare {
                let (scenario, revision) = (model.scenario.clone(), model.revision);
                model.compare.open_for(&scenario, revision);
            } else {
                model.compare.open = false;
                model.compare.cancel();
            }
        }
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
            ui.horizontal(|ui| {
                ui.label("As");
                let mut formats = vec!["gif", "apng"];
                if ffmpeg_on_path() {
                    formats.push("mp4"); // as `intertrack render` offers it
                }
                for ext in formats {
                    let path = std::path::Path::new(model.record_path.trim());
                    let current = path
                        .extension()
                        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
                    if ui.selectable_label(current, ext.to_uppercase()).clicked() {
                        model.record_path = path.with_extension(ext).to_string_lossy().into_owned();
                    }
                }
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

pub(super) fn help_window(ui: &mut Ui, model: &mut Model) {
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

/// Whether ffmpeg runs from the PATH, asked once per process (the menu is
/// drawn every frame).
fn ffmpeg_on_path() -> bool {
    static FOUND: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FOUND.get_or_init(crate::headless::ffmpeg_available)
}
