//! The Atlas panel's egui view: axis and metric controls, progress and
//! cancel, exports, and the heatmap texture with hover and click.

use std::time::{Duration, Instant};

use egui::{Color32, Pos2, Rect, Sense, Stroke, Ui, Vec2};

use super::AxisEdit;
use crate::atlas::{Cell, Metric, Sweep};
use crate::output::write_atomic;
use crate::render::heatmap::{heatmap_cell_at, render_heatmap};
use crate::ui::Model;

/// The heatmap texture the app drew for this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AtlasImage {
    /// egui's id of the native texture, `None` before the first render (or in tests).
    pub texture: Option<egui::TextureId>,
    /// Its size in pixels.
    pub size_px: [u32; 2],
}

/// Size of an exported PNG.
pub const EXPORT_SIZE: [u32; 2] = [1000, 800];

fn axis_row(ui: &mut Ui, name: &str, axis: &mut AxisEdit, keys: &[String]) {
    ui.horizontal(|ui| {
        let label = ui.label(name).id;
        egui::ComboBox::from_id_salt(("atlas key", name))
            .selected_text(axis.key.as_str())
            .width(150.0)
            .show_ui(ui, |ui| {
                for key in keys {
                    ui.selectable_value(&mut axis.key, key.clone(), key.as_str());
                }
            })
            .response
            .labelled_by(label);
        let speed = |v: f64| (v.abs() * 0.01).max(1e-4);
        let label = ui.label("from").id;
        let lo_speed = speed(axis.lo);
        ui.add(egui::DragValue::new(&mut axis.lo).speed(lo_speed))
            .labelled_by(label);
        let label = ui.label("to").id;
        let hi_speed = speed(axis.hi);
        ui.add(egui::DragValue::new(&mut axis.hi).speed(hi_speed))
            .labelled_by(label);
        let label = ui.label("cells").id;
        ui.add(egui::DragValue::new(&mut axis.n).range(2..=256))
            .labelled_by(label);
        ui.checkbox(&mut axis.log, "log");
    });
}

fn fmt(v: Option<f64>) -> String {
    match v {
        None => "—".to_string(),
        Some(v) if v.fract() == 0.0 && v.abs() < 1e15 => format!("{v:.0}"),
        Some(v) => format!("{v:.4}"),
    }
}

fn cell_tooltip(ui: &mut Ui, sweep: &Sweep, i: usize, cell: Option<&Cell>) {
    let (xv, yv) = sweep.values(i);
    ui.label(format!("{} = {xv:.4}", sweep.x.key));
    if let (Some(y), Some(yv)) = (&sweep.y, yv) {
        ui.label(format!("{} = {yv:.4}", y.key));
    }
    let Some(cell) = cell else {
        ui.label("computing…");
        return;
    };
    ui.label(format!("status: {}", cell.status));
    if let Some(reason) = &cell.reason {
        ui.label(reason);
    }
    if let Some(s) = &cell.summary {
        for m in Metric::ALL {
            ui.label(format!("{}: {}", m.name(), fmt(m.value(s))));
        }
    }
    if let Some([printed, proof]) = cell.holds {
        let word = |b: bool| if b { "holds" } else { "fails" };
        ui.label(format!(
            "(3.3) as printed {}, as the proof needs {}",
            word(printed),
            word(proof)
        ));
    }
    ui.label("click: load these parameters");
}

/// The Atlas window. Returns the heatmap's wanted size in pixels (while open).
pub fn atlas_window(ctx: &egui::Context, model: &mut Model, image: AtlasImage) -> Option<[u32; 2]> {
    let now = Instant::now();
    model.atlas.update(&model.scenario, model.revision, now);
    let mut open = model.atlas.open;
    let mut wanted = None;
    // Opened against the window's right edge, over the theorem panel and
    // the phase plane, so that the world view (the robot) stays in sight.
    let screen = ctx.content_rect();
    let size = [
        760.0f32.min(screen.width() * 0.48),
        680.0f32.min(screen.height() - 80.0),
    ];
    egui::Window::new("Atlas")
        .open(&mut open)
        .pivot(egui::Align2::RIGHT_TOP)
        .default_pos([screen.right() - 8.0, screen.top() + 40.0])
        .default_size(size)
        .min_size([420.0, 360.0])
        .resizable(true)
        .show(ctx, |ui| {
            wanted = atlas_ui(ui, model, image);
        });
    if !open {
        model.atlas.open = false;
        model.atlas.cancel();
    }
    if model.atlas.busy() {
        ctx.request_repaint_after(Duration::from_millis(30));
    }
    wanted
}

fn atlas_ui(ui: &mut Ui, model: &mut Model, image: AtlasImage) -> Option<[u32; 2]> {
    let keys = model.atlas.sweepable_keys().to_vec();
    axis_row(ui, "x", &mut model.atlas.x, &keys);
    axis_row(ui, "y", &mut model.atlas.y, &keys);
    ui.horizontal(|ui| {
        let label = ui.label("metric").id;
        let before = model.atlas.metric;
        egui::ComboBox::from_id_salt("atlas metric")
            .selected_text(model.atlas.metric.name())
            .show_ui(ui, |ui| {
                for m in Metric::ALL {
                    ui.selectable_value(&mut model.atlas.metric, m, m.name());
                }
            })
            .response
            .labelled_by(label);
        if model.atlas.metric != before {
            model.atlas.rebuild();
        }
        let label = ui.label("threads").id;
        ui.add(egui::DragValue::new(&mut model.atlas.threads).range(0..=64))
            .labelled_by(label)
            .on_hover_text("0: one per core but one (left to the window)");
        if ui.button("Around current").clicked() {
            let scenario = model.scenario.clone();
            model.atlas.around(&scenario);
        }
        if ui.button("Restart").clicked() {
            model.atlas.restart_now();
        }
        if ui
            .add_enabled(model.atlas.busy(), egui::Button::new("Cancel"))
            .clicked()
        {
            model.atlas.cancel();
        }
        let text = match model.atlas.progress() {
            Some((done, total, Some(took))) => {
                format!("{done}/{total} cells in {:.2} s", took.as_secs_f64())
            }
            Some((done, total, None)) => format!("{done}/{total} cells"),
            None => "starting…".into(),
        };
        ui.label(text);
    });
    ui.horizontal(|ui| {
        let label = ui.label("export to").id;
        ui.add(egui::TextEdit::singleline(&mut model.atlas.export_stem).desired_width(220.0))
            .labelled_by(label);
        if ui.button("CSV").clicked() {
            let path = format!("{}.csv", model.atlas.export_stem);
            model.atlas.message = Some(match model.atlas.csv() {
                Ok(bytes) => match write_atomic(std::path::Path::new(&path), &bytes) {
                    Ok(()) => format!("saved {path}"),
                    Err(e) => format!("error: {e}"),
                },
                Err(e) => format!("error: {e}"),
            });
        }
        if ui.button("PNG").clicked() {
            let path = format!("{}.png", model.atlas.export_stem);
            model.atlas.message = Some(export_png(model.atlas.input(), &path));
        }
    });
    if let Some(m) = &model.atlas.message {
        let color = if m.starts_with("error") {
            ui.visuals().error_fg_color
        } else {
            ui.visuals().text_color()
        };
        ui.colored_label(color, m);
    }
    // The heatmap: whole points, so that hit tests and the texture agree.
    let avail = ui.available_size();
    let size = Vec2::new(avail.x.max(320.0).floor(), avail.y.max(240.0).floor());
    let (rect, response) = ui.allocate_exact_size(size, Sense::click());
    response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "atlas heatmap"));
    let painter = ui.painter_at(rect);
    match image.texture {
        Some(id) => {
            painter.image(
                id,
                rect,
                Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                Color32::WHITE,
            );
        }
        None => {
            painter.rect_stroke(
                rect,
                0.0,
                Stroke::new(1.0, ui.visuals().weak_text_color()),
                egui::StrokeKind::Inside,
            );
        }
    }
    let size_pt = [size.x as u32, size.y as u32];
    let hit = |pos: Pos2| {
        let input = model.atlas.input()?;
        let local = pos - rect.min;
        heatmap_cell_at(input, size_pt, [local.x, local.y])
    };
    let hovered = response.hover_pos().and_then(hit);
    let clicked = response
        .clicked()
        .then(|| response.interact_pointer_pos())
        .flatten()
        .and_then(hit);
    if let Some((ix, iy)) = hovered {
        if let Some((sweep, i, cell)) = model.atlas.cell(ix, iy) {
            let _ = response
                .clone()
                .on_hover_ui_at_pointer(|ui| cell_tooltip(ui, sweep, i, cell));
        }
    }
    if let Some((ix, iy)) = clicked {
        load_cell(model, ix, iy);
    }
    let ppp = ui.ctx().pixels_per_point();
    Some([
        (size.x * ppp).round().max(1.0) as u32,
        (size.y * ppp).round().max(1.0) as u32,
    ])
}

/// Loads cell `(ix, iy)`'s parameters into the model (a full re-simulation).
pub fn load_cell(model: &mut Model, ix: usize, iy: usize) {
    match model.atlas.cell_scenario(&model.scenario, ix, iy) {
        Ok(s) => {
            let (sweep, i, _) = model.atlas.cell(ix, iy).expect("cell_scenario found it");
            let (xv, yv) = sweep.values(i);
            let what = match (&sweep.y, yv) {
                (Some(y), Some(yv)) => format!("{} = {xv:.4}, {} = {yv:.4}", sweep.x.key, y.key),
                _ => format!("{} = {xv:.4}", sweep.x.key),
            };
            model.scenario.options = s.options.clone();
            model.edit(|p| *p = s.problem.clone());
            model.status = format!("loaded atlas cell {what}");
        }
        Err(e) => model.atlas.message = Some(format!("error: cell ({ix}, {iy}): {e}")),
    }
}

fn export_png(input: Option<&crate::render::HeatmapInput>, path: &str) -> String {
    let Some(input) = input else {
        return "error: no atlas yet".into();
    };
    let image = match render_heatmap(input, EXPORT_SIZE, false) {
        Ok(i) => i,
        Err(e) => return format!("error: {e}"),
    };
    let mut bytes = Vec::new();
    if let Err(e) = crate::render::encode::encode_png(&mut bytes, &image) {
        return format!("error: {e}");
    }
    match write_atomic(std::path::Path::new(path), &bytes) {
        Ok(()) => format!("saved {path}"),
        Err(e) => format!("error: {e}"),
    }
}
