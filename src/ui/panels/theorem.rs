//! The theorem panel (3.3) and the run's metrics.

use super::*;

pub(super) fn tone_color(ui: &Ui, tone: Tone) -> Color32 {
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

pub(super) fn theorem_panel(ui: &mut Ui, model: &mut Model) {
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

pub(super) fn badge(ui: &mut Ui, what: &str, holds: bool) {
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

pub(super) fn fmt_opt(t: Option<f64>) -> String {
    t.map_or_else(|| "never".into(), |t| format!("{t:.2} s"))
}

pub(super) fn metrics_panel(ui: &mut Ui, model: &Model) {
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
            if crate::ui::robot::is_real(model.problem()) {
                row("time saturated", &|r| {
                    format!(
                        "{:.2} s ({:.1} %)",
                        r.metrics.time_saturated,
                        100.0 * r.metrics.saturated_fraction
                    )
                });
            }
            row("IAE ∫ |e| dt", &|r| format!("{:.4} m·s", r.metrics.iae));
            row("ISE ∫ |e|² dt", &|r| {
                format!("{:.4} m²·s", r.metrics.ise)
            });
            row("final error", &|r| {
                format!("{:.3e} m", r.metrics.final_error)
            });
            row("updates", &|r| {
                r.metrics
                    .updates
                    .map_or_else(|| "—".to_string(), |n| n.to_string())
            });
        });
    super::robot::comparison_ui(ui, model);
}
