//! The Compare window's egui view: the axes, *Run* and *Cancel* with the
//! progress, the Pareto plot (egui_plot: a marker and a label per variant,
//! the front dashed) with click-to-load, and the variants left out.

use std::time::Duration;

use egui::{Color32, Ui};
use egui_plot::{Legend, Line, LineStyle, MarkerShape, Plot, PlotPoint, Points, Text};

use super::{pareto_front, ParetoAxis};
use crate::ui::Model;

/// How near (points) a click must be to a marker to load its variant.
pub const HIT_RADIUS: f32 = 12.0;

/// The marker of each variant, in [`crate::ui::variant::Variant::ALL`] order.
const SHAPES: [MarkerShape; 6] = [
    MarkerShape::Circle,
    MarkerShape::Square,
    MarkerShape::Diamond,
    MarkerShape::Up,
    MarkerShape::Down,
    MarkerShape::Asterisk,
];

fn shape(v: crate::ui::variant::Variant) -> MarkerShape {
    let i = crate::ui::variant::Variant::ALL
        .iter()
        .position(|&w| w == v)
        .unwrap_or(0);
    SHAPES[i % SHAPES.len()]
}

/// The Compare window (while [`super::CompareState::open`]).
pub fn compare_window(ctx: &egui::Context, model: &mut Model) {
    model.compare.update();
    let mut open = model.compare.open;
    let screen = ctx.content_rect();
    let size = [
        620.0f32.min(screen.width() * 0.45),
        520.0f32.min(screen.height() - 80.0),
    ];
    egui::Window::new("Compare")
        .open(&mut open)
        .pivot(egui::Align2::RIGHT_TOP)
        .default_pos([screen.right() - 8.0, screen.top() + 40.0])
        .default_size(size)
        .min_size([380.0, 320.0])
        .resizable(true)
        .show(ctx, |ui| compare_ui(ui, model));
    if !open {
        model.compare.open = false;
        model.compare.cancel();
    }
    if model.compare.busy() {
        ctx.request_repaint_after(Duration::from_millis(30));
    }
}

fn axis_choice(ui: &mut Ui, name: &str, axis: &mut ParetoAxis, choices: &[ParetoAxis]) {
    let label = ui.label(name).id;
    egui::ComboBox::from_id_salt(("compare axis", name))
        .selected_text(axis.name())
        .show_ui(ui, |ui| {
            for &a in choices {
                ui.selectable_value(axis, a, a.name());
            }
        })
        .response
        .labelled_by(label);
}

fn compare_ui(ui: &mut Ui, model: &mut Model) {
    ui.horizontal_wrapped(|ui| {
        axis_choice(ui, "x", &mut model.compare.x, &ParetoAxis::X);
        axis_choice(ui, "y", &mut model.compare.y, &ParetoAxis::Y);
        if ui
            .button("Run")
            .on_hover_text("compare every variant on the current scenario")
            .clicked()
        {
            let (scenario, revision) = (model.scenario.clone(), model.revision);
            model.compare.start(&scenario, revision);
        }
        if ui
            .add_enabled(model.compare.busy(), egui::Button::new("Cancel"))
            .clicked()
        {
            model.compare.cancel();
        }
        let text = match model.compare.progress() {
            Some((done, total, Some(took))) => {
                format!("{done}/{total} runs in {:.2} s", took.as_secs_f64())
            }
            Some((done, total, None)) if model.compare.cancelled() => {
                format!("{done}/{total} runs (cancelled)")
            }
            Some((done, total, None)) => format!("{done}/{total} runs"),
            None => "no runs".into(),
        };
        ui.label(text);
    });
    if let Some(ts) = model.compare.sample_period() {
        ui.label(
            egui::RichText::new(format!(
                "every variant on a digital controller at Ts = {ts} s"
            ))
            .small()
            .weak(),
        );
    }
    if model.compare.stale(model.revision) {
        ui.label(egui::RichText::new("the scenario changed since: Run compares it").small());
    }
    if let Some(m) = &model.compare.message {
        let color = if m.starts_with("error") {
            ui.visuals().error_fg_color
        } else {
            ui.visuals().text_color()
        };
        ui.colored_label(color, m);
    }
    left_out(ui, model);
    pareto_plot(ui, model);
}

/// The variants without a point: not made (with why), failed, or without a
/// coordinate on these axes.
fn left_out(ui: &mut Ui, model: &Model) {
    let c = &model.compare;
    let weak = |ui: &mut Ui, text: String| {
        ui.add(egui::Label::new(egui::RichText::new(text).small().weak()).wrap())
    };
    for (name, why) in c.unavailable() {
        weak(ui, format!("{name}: not available — {}", first_clause(why))).on_hover_text(why);
    }
    for p in c.points() {
        let text = match &p.result {
            Some(Err(e)) => format!("{}: failed — {e}", p.label),
            Some(Ok(_)) if p.xy(c.x, c.y).is_none() => {
                format!("{}: no {} reported", p.label, axis_word(c.x, c.y, p))
            }
            _ => continue,
        };
        weak(ui, text);
    }
}

/// The reason up to its first `;` (the scenario errors go on to list every
/// key), at most 100 characters.
fn first_clause(why: &str) -> String {
    let head = why.split(';').next().unwrap_or(why);
    match head.char_indices().nth(100) {
        Some((cut, _)) => format!("{}…", &head[..cut]),
        None => head.to_string(),
    }
}

fn axis_word(x: ParetoAxis, y: ParetoAxis, p: &super::ComparePoint) -> &'static str {
    let t_end = p.scenario.options.t_end;
    match &p.result {
        Some(Ok(m)) if x.value(m, t_end).is_none() => x.name(),
        _ => y.name(),
    }
}

fn pareto_plot(ui: &mut Ui, model: &mut Model) {
    let (x, y) = (model.compare.x, model.compare.y);
    let plotted = model.compare.plotted();
    let front = pareto_front(&plotted);
    let text_color = ui.visuals().text_color();
    let points = model.compare.points();
    let response = Plot::new("pareto")
        .x_axis_label(x.name())
        .y_axis_label(y.name())
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .allow_boxed_zoom(false)
        .allow_double_click_reset(false)
        .include_x(0.0)
        .include_y(0.0)
        .set_margin_fraction(egui::Vec2::splat(0.12))
        .legend(Legend::default().text_style(egui::TextStyle::Small))
        .show(ui, |pui| {
            let line: Vec<[f64; 2]> = front
                .iter()
                .filter_map(|&i| plotted.iter().find(|(j, _)| *j == i).map(|p| p.1))
                .collect();
            if line.len() > 1 {
                pui.line(
                    Line::new("Pareto front", line)
                        .style(LineStyle::dashed_loose())
                        .color(Color32::from_gray(140)),
                );
            }
            for &(i, xy) in &plotted {
                let p = &points[i];
                pui.points(
                    Points::new(p.label.clone(), vec![xy])
                        .shape(shape(p.variant))
                        .radius(6.0)
                        .filled(true),
                );
                pui.text(
                    // No name: the labels stay out of the legend.
                    Text::new("", PlotPoint::new(xy[0], xy[1]), format!("   {}", p.label))
                        .anchor(egui::Align2::LEFT_CENTER)
                        .color(text_color),
                );
            }
        });
    let targets: Vec<(usize, [f32; 2])> = plotted
        .iter()
        .map(|&(i, [px, py])| {
            let at = response
                .transform
                .position_from_point(&PlotPoint::new(px, py));
            (i, [at.x, at.y])
        })
        .collect();
    model.compare.hit_targets = targets;
    let r = &response.response;
    let clicked = r
        .clicked()
        .then(|| r.interact_pointer_pos())
        .flatten()
        .and_then(|pos| model.compare.hit([pos.x, pos.y], HIT_RADIUS));
    if let Some(i) = clicked {
        load_point(model, i);
    }
}

/// Loads variant `i`'s scenario into the model (a full re-simulation).
pub fn load_point(model: &mut Model, i: usize) {
    let Some(p) = model.compare.points().get(i) else {
        return;
    };
    let (label, scenario) = (p.label.clone(), p.scenario.clone());
    model.scenario.options = scenario.options.clone();
    model.edit(|q| *q = scenario.problem.clone());
    model.status = format!("loaded compare variant {label}");
    model.compare.loaded(model.revision);
}

#[cfg(test)]
mod tests {
    #[test]
    fn reasons_are_cut_at_their_first_clause() {
        assert_eq!(
            super::first_clause("unknown key `digital.trigger`; use one of k1 k2 rho"),
            "unknown key `digital.trigger`"
        );
        let long = "x".repeat(150);
        assert_eq!(super::first_clause(&long).chars().count(), 101);
    }
}
