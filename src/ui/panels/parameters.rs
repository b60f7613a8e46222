//! The parameter editors: controller, robot, schedule, reference.

use super::*;
use crate::sim::Trigger;
use crate::ui::variant::{Variant, EPSILON_MIN, SIGMA_MAX, ZENO_NOTE};

/// A labelled slider with typed entry; returns the new value when it changed.
pub(super) fn slider(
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

pub(super) fn parameters_panel(ui: &mut Ui, model: &mut Model) {
    ui.heading("Parameters");
    let p = model.problem().clone();
    egui::CollapsingHeader::new("Controller")
        .default_open(true)
        .show(ui, |ui| {
            variant_editor(ui, model);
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
    super::robot::robot_panel(ui, model);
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

/// The law: one choice among the [`Variant`]s (derived from the problem
/// each frame), and the event trigger's σ, ε and min interval when chosen.
fn variant_editor(ui: &mut Ui, model: &mut Model) {
    let current = Variant::of(model.problem());
    ui.horizontal_wrapped(|ui| {
        ui.label("law");
        for v in Variant::ALL {
            let hover = format!("{} (key `{}`)", v.hint(), v.key());
            let label = ui
                .add(egui::Button::selectable(current == v, v.label()))
                .on_hover_text(&hover);
            if label.clicked() && current != v {
                model.edit(|q| {
                    v.apply(q);
                });
            }
        }
    });
    let Some(Trigger::Event {
        sigma,
        epsilon,
        min_interval,
    }) = model.problem().digital.map(|d| d.trigger)
    else {
        return;
    };
    let set = |model: &mut Model, f: &dyn Fn(&mut f64, &mut f64, &mut f64)| {
        model.edit(|q| {
            if let Some(Trigger::Event {
                sigma,
                epsilon,
                min_interval,
            }) = q.digital.as_mut().map(|d| &mut d.trigger)
            {
                f(sigma, epsilon, min_interval);
            }
        });
    };
    egui::Grid::new("event trigger")
        .num_columns(2)
        .show(ui, |ui| {
            let hint = "relative threshold: an event when |e − e(t_k)| ≥ σ|e| + ε";
            if let Some(v) = slider(ui, "σ", hint, sigma, 0.0..=SIGMA_MAX, "", false) {
                set(model, &|s, _, _| *s = v);
            }
            let hint = "absolute threshold of the event trigger";
            if let Some(v) = slider(ui, "ε", hint, epsilon, 0.0..=0.1, " m", true) {
                set(model, &|_, e, _| *e = v);
            }
            let hint = "least time between two events";
            if let Some(v) = slider(
                ui,
                "min interval",
                hint,
                min_interval,
                0.0..=1.0,
                " s",
                false,
            ) {
                set(model, &|_, _, m| *m = v);
            }
        });
    if min_interval == 0.0 && epsilon <= EPSILON_MIN {
        ui.label(RichText::new(ZENO_NOTE).small().weak());
    }
}

/// The start of the θ0 = 2 hint: the paper's example as its authors ran it.
pub(super) const HINT_THETA0: f64 = 2.0;

/// Beside the schedule controls when the run never leaves Ωρ: says why
/// dragging T or Δ changes nothing, with one-click starts where it does.
fn schedule_idle_hint(ui: &mut Ui, model: &mut Model) {
    if !model.schedule_never_acts() {
        return;
    }
    let warn = if ui.visuals().dark_mode {
        Color32::from_rgb(0xE6, 0x9F, 0x00)
    } else {
        Color32::from_rgb(0xA0, 0x50, 0x00)
    };
    ui.add(
        egui::Label::new(
            RichText::new(
                "the error stays in Ωρ: the schedule never acts — try θ0 = 2 or a far start",
            )
            .color(warn),
        )
        .wrap(),
    );
    ui.horizontal(|ui| {
        if ui
            .button("start at θ0 = 2")
            .on_hover_text("heading 2 rad at t = 0 (the paper's run)")
            .clicked()
        {
            model.edit(|q| q.robot.initial.theta = HINT_THETA0);
        }
        if ui
            .button("far start")
            .on_hover_text("M(0) 1 m left of and 0.5 m below where it was")
            .clicked()
        {
            model.edit(|q| {
                q.robot.initial.m.x -= 1.0;
                q.robot.initial.m.y -= 0.5;
            });
        }
    });
}

pub(super) fn schedule_editor(ui: &mut Ui, model: &mut Model) {
    schedule_idle_hint(ui, model);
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
            Schedule::Impulsive { .. } => {
                ui.label("Δ");
                ui.label("0 (the limit): impulses at kT, docs/model.md");
                ui.end_row();
            }
        }
    });
}

/// Sets T and scales nothing: widths are clamped into (0, T) by `sanitize`.
pub(super) fn set_period(schedule: &mut Schedule, v: f64) {
    match schedule {
        Schedule::Periodic { period, .. }
        | Schedule::List { period, .. }
        | Schedule::Random { period, .. }
        | Schedule::Impulsive { period } => *period = v,
    }
}

pub(super) fn reference_editor(ui: &mut Ui, model: &mut Model) {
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
