//! The Robot section: actuator limits (with the presets), the digital
//! controller (Ts, τ, noise σ and seed), actuator gains, the Monte Carlo
//! runs; and what the plots and the metrics show of them.

use egui_plot::{FilledArea, HLine, LineStyle, PlotUi};

use super::theorem::fmt_opt;
use super::*;
use crate::sim::{Actuators, Digital, Saturation};
use crate::ui::robot::{
    apply_preset, effective_limits, presets, DEFAULT_RUNS, DEFAULT_WHEELS, LIMIT_MIN, MAX_RUNS,
};
// The digital controller switched on from the editor: the GRITSbot's rate.
use crate::ui::variant::DEFAULT_DIGITAL;

/// A labelled slider like the other parameters', with six decimals: robot
/// constants such as 0.4/0.11 rad/s are not multiples of 10⁻⁴, and egui's
/// value box would round them (an edit nobody made) at four. Changes below
/// the rounding of six decimals are ignored for the same reason.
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
                .max_decimals(6),
        )
        .on_hover_text(hint);
    ui.end_row();
    (response.changed() && (v - value).abs() > 1e-6).then_some(v)
}

/// The Robot section of the parameters panel.
pub(super) fn robot_panel(ui: &mut Ui, model: &mut Model) {
    egui::CollapsingHeader::new("Real robot: limits, Ts, τ, noise")
        .default_open(true)
        .show(ui, |ui| {
            presets_row(ui, model);
            limits_editor(ui, model);
            digital_editor(ui, model);
            runs_editor(ui, model);
        });
}

fn presets_row(ui: &mut Ui, model: &mut Model) {
    ui.horizontal_wrapped(|ui| {
        ui.label("preset");
        let p = model.problem().clone();
        for preset in presets() {
            let current = p.actuators == preset.actuators && p.digital == preset.digital;
            if ui
                .selectable_label(current, preset.name)
                .on_hover_text("limits, controller rate and size of this robot; gains, reference and start stay")
                .clicked()
                && !current
            {
                model.edit(|q| apply_preset(q, &preset));
            }
        }
    });
}

fn limits_editor(ui: &mut Ui, model: &mut Model) {
    let p = model.problem().clone();
    let mut on = p.actuators.is_some();
    if ui.checkbox(&mut on, "actuator limits and gains").changed() {
        model.edit(|q| {
            q.actuators = on.then(|| Actuators {
                v_limit: Some(0.2),
                omega_limit: Some(3.6363636363636362),
                wheels: Some(DEFAULT_WHEELS),
                ..Actuators::default()
            });
        });
    }
    let Some(a) = p.actuators else { return };
    ui.horizontal(|ui| {
        ui.label("saturation");
        let mut sat = a.saturation;
        ui.selectable_value(&mut sat, Saturation::Clip, "clip")
            .on_hover_text("v, then ω, then each wheel to its limit");
        ui.selectable_value(&mut sat, Saturation::Scale, "scale")
            .on_hover_text("one factor on (v, ω): keeps the curvature");
        if sat != a.saturation {
            model.edit(|q| {
                if let Some(a) = &mut q.actuators {
                    a.saturation = sat;
                }
            });
        }
    });
    egui::Grid::new("limits").num_columns(2).show(ui, |ui| {
        let edit = |model: &mut Model, f: &dyn Fn(&mut Actuators)| {
            model.edit(|q| {
                if let Some(a) = &mut q.actuators {
                    f(a);
                }
            });
        };
        optional_slider(
            ui,
            model,
            "v limit",
            "|v| ≤ v limit",
            a.v_limit,
            0.2,
            LIMIT_MIN..=2.0,
            " m/s",
            &|a, v| a.v_limit = v,
        );
        optional_slider(
            ui,
            model,
            "ω limit",
            "|ω| ≤ ω limit",
            a.omega_limit,
            3.64,
            LIMIT_MIN..=20.0,
            " rad/s",
            &|a, v| a.omega_limit = v,
        );
        let mut wheels = a.wheels.is_some();
        if ui
            .checkbox(&mut wheels, "wheels")
            .on_hover_text("a differential drive: (v ± ω·track/2)/radius, each limited")
            .changed()
        {
            edit(model, &|a| a.wheels = wheels.then_some(DEFAULT_WHEELS));
        }
        ui.end_row();
        if let Some(w) = a.wheels {
            if let Some(v) = slider(
                ui,
                "wheel limit",
                "|wheel speed| ≤ limit",
                w.limit,
                LIMIT_MIN..=100.0,
                " rad/s",
                true,
            ) {
                edit(model, &|a| {
                    if let Some(w) = &mut a.wheels {
                        w.limit = v;
                    }
                });
            }
            if let Some(v) = slider(ui, "wheel radius", "", w.radius, 0.005..=0.2, " m", true) {
                edit(model, &|a| {
                    if let Some(w) = &mut a.wheels {
                        w.radius = v;
                    }
                });
            }
            if let Some(v) = slider(
                ui,
                "track",
                "distance between the wheels",
                w.track,
                0.02..=1.0,
                " m",
                true,
            ) {
                edit(model, &|a| {
                    if let Some(w) = &mut a.wheels {
                        w.track = v;
                    }
                });
            }
        }
        if let Some(v) = slider(
            ui,
            "v gain",
            "the robot executes v gain·v (e.g. a wheel radius 5 % off: 0.95)",
            a.v_gain,
            0.5..=1.5,
            "",
            false,
        ) {
            edit(model, &|a| a.v_gain = v);
        }
        if let Some(v) = slider(
            ui,
            "ω gain",
            "the robot executes ω gain·ω",
            a.omega_gain,
            0.5..=1.5,
            "",
            false,
        ) {
            edit(model, &|a| a.omega_gain = v);
        }
    });
}

/// A limit that may be absent: a checkbox and, when on, its slider.
#[allow(clippy::too_many_arguments)]
fn optional_slider(
    ui: &mut Ui,
    model: &mut Model,
    label: &str,
    hint: &str,
    value: Option<f64>,
    default: f64,
    range: std::ops::RangeInclusive<f64>,
    unit: &str,
    set: &dyn Fn(&mut Actuators, Option<f64>),
) {
    let mut on = value.is_some();
    let mut toggled = false;
    let mut moved = None;
    ui.horizontal(|ui| {
        toggled = ui
            .checkbox(&mut on, "")
            .on_hover_text(format!("{label}: on/off"))
            .changed();
        match value {
            Some(x) if !toggled => moved = slider(ui, label, hint, x, range, unit, true),
            _ => {
                ui.label(RichText::new(format!("no {label}")).weak());
            }
        }
    });
    ui.end_row();
    let new = if toggled {
        Some(on.then_some(default))
    } else {
        moved.map(Some)
    };
    if let Some(v) = new {
        model.edit(|q| {
            if let Some(a) = &mut q.actuators {
                set(a, v);
            }
        });
    }
}

fn digital_editor(ui: &mut Ui, model: &mut Model) {
    let p = model.problem().clone();
    let mut on = p.digital.is_some();
    if ui
        .checkbox(&mut on, "digital controller (sampled, delayed, noisy)")
        .changed()
    {
        model.edit(|q| q.digital = on.then_some(DEFAULT_DIGITAL));
    }
    let Some(d) = p.digital else { return };
    let edit = |model: &mut Model, f: &dyn Fn(&mut Digital)| {
        model.edit(|q| {
            if let Some(d) = &mut q.digital {
                f(d);
            }
        });
    };
    egui::Grid::new("digital").num_columns(2).show(ui, |ui| {
        // Continuous event triggering has no sample period: no slider to
        // clamp one in.
        if !d.is_sampled() {
            ui.label("Ts: none (event-triggered, watched continuously)");
            ui.end_row();
        } else if let Some(v) = slider(
            ui,
            "Ts",
            "controller sample period",
            d.sample_period,
            LIMIT_MIN..=0.5,
            " s",
            true,
        ) {
            edit(model, &|d| d.sample_period = v);
        }
        let tau_max = if d.is_sampled() {
            (crate::scenario::MAX_DELAY_PERIODS * d.sample_period).min(1.0)
        } else {
            d.delay.max(1.0)
        };
        if let Some(v) = slider(
            ui,
            "τ",
            "delay from measurement to actuation (≤ 100·Ts)",
            d.delay,
            0.0..=tau_max,
            " s",
            false,
        ) {
            edit(model, &|d| d.delay = v);
        }
        if let Some(v) = slider(
            ui,
            "σ position",
            "σ of the measured x and y of M",
            d.noise_position,
            0.0..=0.05,
            " m",
            false,
        ) {
            edit(model, &|d| d.noise_position = v);
        }
        if let Some(v) = slider(
            ui,
            "σ heading",
            "σ of the measured θ",
            d.noise_heading,
            0.0..=0.3,
            " rad",
            false,
        ) {
            edit(model, &|d| d.noise_heading = v);
        }
        let label = ui.label("noise seed");
        let mut s = d.seed;
        if ui
            .add(egui::DragValue::new(&mut s))
            .labelled_by(label.id)
            .changed()
        {
            edit(model, &|d| d.seed = s);
        }
        ui.end_row();
    });
}

fn runs_editor(ui: &mut Ui, model: &mut Model) {
    if !crate::montecarlo::has_noise(model.problem()) {
        return;
    }
    ui.horizontal(|ui| {
        let label = ui.label("Monte Carlo runs");
        let mut runs = model.robot.runs;
        if ui
            .add(egui::DragValue::new(&mut runs).range(0..=MAX_RUNS))
            .labelled_by(label.id)
            .on_hover_text(format!(
                "runs over the noise seed (seed + i) for the band on the error plot; 0: off (default {DEFAULT_RUNS})"
            ))
            .changed()
            && runs != model.robot.runs
        {
            model.robot.runs = runs;
            model.robot.update(&model.scenario);
        }
    });
    let status = match (
        model.robot.in_progress(),
        &model.robot.band,
        &model.robot.error,
    ) {
        (Some((done, all)), _, _) => format!("computing the band: {done}/{all} runs…"),
        (None, _, Some(e)) => format!("no band: {e}"),
        (None, Some(b), None) => format!(
            "band of {} runs in {:.0} ms: {} of them settled",
            b.summary.finished, b.elapsed_ms, b.summary.settled
        ),
        (None, None, None) => "no band (runs = 0)".into(),
    };
    ui.label(RichText::new(status).small().weak());
}

/// The Monte Carlo band of |ẽ| (5–95 %, median) on the error plot.
pub(super) fn error_band(pui: &mut PlotUi<'_>, model: &Model) {
    let Some(b) = &model.robot.band else { return };
    if !model.robot.band_is_current(&model.scenario) || b.bands.t.is_empty() {
        return;
    }
    let color = Color32::from_rgb(0, 150, 136);
    pui.add(
        FilledArea::new("|e| 5–95 % (MC)", &b.bands.t, &b.bands.p5, &b.bands.p95)
            .fill_color(color.gamma_multiply(0.25)),
    );
    let median: PlotPoints<'static> = b
        .bands
        .t
        .iter()
        .zip(&b.bands.p50)
        .map(|(&t, &e)| [t, e])
        .collect();
    pui.line(Line::new("|e| median (MC)", median).color(color).width(1.5));
}

/// The limits (thin lines) and, dashed, what the law commanded before
/// saturation, on the v and ω plot.
pub(super) fn input_overlays(pui: &mut PlotUi<'_>, model: &Model, run: &Run) {
    let Some(a) = &model.problem().actuators else {
        return;
    };
    let colors = [
        Color32::from_rgb(229, 57, 53),
        Color32::from_rgb(30, 136, 229),
    ];
    let (v_lim, w_lim) = effective_limits(a);
    for (name, lim, color) in [("v limit", v_lim, colors[0]), ("ω limit", w_lim, colors[1])] {
        if let Some(l) = lim {
            for sign in [1.0, -1.0] {
                pui.hline(
                    HLine::new(name, sign * l)
                        .color(color.gamma_multiply(0.6))
                        .style(LineStyle::dotted_dense())
                        .width(1.0),
                );
            }
        }
    }
    let commanded = |f: &dyn Fn(&crate::sim::Sample) -> f64| -> PlotPoints<'static> {
        run.samples.iter().map(|s| [s.t, f(s)]).collect()
    };
    pui.line(
        Line::new("v commanded", commanded(&|s| s.commanded.v))
            .color(colors[0])
            .style(LineStyle::dashed_loose())
            .width(1.0),
    );
    pui.line(
        Line::new("ω commanded", commanded(&|s| s.commanded.omega))
            .color(colors[1])
            .style(LineStyle::dashed_loose())
            .width(1.0),
    );
}

/// The ideal robot vs this robot, one line under the metrics table.
pub(super) fn comparison_ui(ui: &mut Ui, model: &Model) {
    let (Some(run), Some(ideal)) = (&model.run, &model.robot.ideal) else {
        return;
    };
    let (i, r) = (&ideal.metrics, &run.metrics);
    let line = format!(
        "ideal robot vs this robot: entry {} vs {}, settling {} vs {}, peak |v| {:.3} vs {:.3} m/s, saturated {:.1} %",
        fmt_opt(i.first_entry),
        fmt_opt(r.first_entry),
        fmt_opt(i.settling_time),
        fmt_opt(r.settling_time),
        i.peak_v,
        r.peak_v,
        100.0 * r.saturated_fraction
    );
    ui.label(RichText::new(line).small());
}
