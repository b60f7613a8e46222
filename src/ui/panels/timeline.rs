//! The bottom panel: timeline, mode strip and plots.

use super::*;

pub(super) fn bottom_panel(ui: &mut Ui, model: &mut Model) {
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

pub(super) fn mode_strip(ui: &mut Ui, model: &mut Model) {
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
    // Discrete updates (event triggers, impulses): ticks on the strip's top half.
    let ink = ui.visuals().text_color();
    for &t in &run.update_times {
        let x = x_of(t);
        painter.line_segment(
            [Pos2::new(x, rect.top()), Pos2::new(x, rect.center().y)],
            Stroke::new(1.0, ink),
        );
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
        if !run.update_times.is_empty() {
            let (r, _) = ui.allocate_exact_size(Vec2::new(4.0, 10.0), Sense::hover());
            ui.painter()
                .line_segment([r.center_top(), r.center_bottom()], Stroke::new(1.0, ink));
            ui.label(RichText::new(update_label(run.update_times.len())).small());
        }
    });
}

/// The legend of the update ticks (and of the dots on N's trail).
fn update_label(count: usize) -> String {
    format!("update instants ({count}, • on N's trail)")
}

pub(super) fn plots(ui: &mut Ui, model: &mut Model) {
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
                // Small text: six entries (v/ω with the robot's limits)
                // at the body size covered a quarter of the plot.
                Legend::default()
                    .position(egui_plot::Corner::RightTop)
                    .text_style(egui::TextStyle::Small)
                    .background_alpha(0.6),
            )
    };
    ui.horizontal(|ui| {
        let r = base(Plot::new("errors"))
            .x_axis_label("t (s)")
            .show(ui, |pui| {
                pui.line(Line::new("e_x (m)", series(&|s| s.e.x)));
                pui.line(Line::new("e_y (m)", series(&|s| s.e.y)));
                super::robot::error_band(pui, model);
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
                super::robot::input_overlays(pui, model, run);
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
