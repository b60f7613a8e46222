//! Text and 2-D decorations drawn with egui (via egui-wgpu) on top of the scene:
//! tick labels, scale bar, legend, time and mode.

use egui::{Align2, Color32, FontId, Pos2, Rect, Stroke, Vec2};
use glam::DVec2;

use super::camera::Camera2d;
use super::frame::{FrameState, ViewKind, ViewRect};
use super::grid::{grid_steps, multiples, nice_floor, tick_label};
use super::scene::{Mode, SceneInput, SwitchSet, ViewLayout};
use super::theme::{Rgba, Theme};

/// egui context + egui-wgpu renderer used for the overlay.
pub(crate) struct Overlay {
    ctx: egui::Context,
    renderer: egui_wgpu::Renderer,
    jobs: Vec<egui::ClippedPrimitive>,
    to_free: Vec<egui::TextureId>,
    screen: egui_wgpu::ScreenDescriptor,
    frames: u64,
}

fn c32(c: Rgba) -> Color32 {
    let [r, g, b, a] = c.to_rgba8();
    Color32::from_rgba_unmultiplied(r, g, b, a)
}

impl Overlay {
    pub(crate) fn new(device: &wgpu::Device, format: wgpu::TextureFormat, samples: u32) -> Self {
        let options = egui_wgpu::RendererOptions {
            msaa_samples: samples,
            ..egui_wgpu::RendererOptions::PREDICTABLE
        };
        Overlay {
            ctx: egui::Context::default(),
            renderer: egui_wgpu::Renderer::new(device, format, options),
            jobs: Vec::new(),
            to_free: Vec::new(),
            screen: egui_wgpu::ScreenDescriptor {
                size_in_pixels: [1, 1],
                pixels_per_point: 1.0,
            },
            frames: 0,
        }
    }

    pub(crate) fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &FrameState,
        rects: &[ViewRect],
        scene: Option<&SceneInput>,
    ) {
        self.paint(device, queue, frame.size_px, frame.scale, |painter, ppp| {
            if let Some(scene) = scene {
                let painter = Painter {
                    p: painter,
                    ppp,
                    theme: &frame.theme,
                };
                for rect in rects {
                    painter.view(rect, scene, frame);
                }
            }
        });
    }

    /// Runs one egui pass over a `size` px target at `scale` px per point
    /// (at least 0.1), in which `paint` draws with a background layer painter
    /// (it gets the pixels per point used), and tessellates the result for
    /// [`Overlay::update_buffers`] and [`Overlay::render`].
    pub(crate) fn paint(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        size: [u32; 2],
        scale: f32,
        mut paint: impl FnMut(&egui::Painter, f32),
    ) {
        let ppp = scale.max(0.1);
        let mut input = egui::RawInput {
            screen_rect: Some(Rect::from_min_size(
                Pos2::ZERO,
                Vec2::new(size[0] as f32 / ppp, size[1] as f32 / ppp),
            )),
            // Deterministic clock: a fixed step per prepared frame.
            time: Some(self.frames as f64 / 60.0),
            ..Default::default()
        };
        if let Some(vp) = input.viewports.get_mut(&egui::ViewportId::ROOT) {
            vp.native_pixels_per_point = Some(ppp);
        }
        self.frames += 1;
        let output = self.ctx.run_pass(input, |ctx| {
            let painter = ctx.layer_painter(egui::LayerId::background());
            paint(&painter, ppp);
        });
        let mut output = output;
        // Every delta must be applied or freed (egui panics on dropped deltas).
        for (id, deltas) in std::mem::take(&mut output.textures_delta.set) {
            for delta in &deltas {
                self.renderer.update_texture(device, queue, id, delta);
            }
        }
        self.to_free
            .extend(std::mem::take(&mut output.textures_delta.free));
        self.jobs = self.ctx.tessellate(output.shapes, output.pixels_per_point);
        self.screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: output.pixels_per_point,
        };
    }

    pub(crate) fn update_buffers(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
    ) -> Vec<wgpu::CommandBuffer> {
        self.renderer
            .update_buffers(device, queue, encoder, &self.jobs, &self.screen)
    }

    pub(crate) fn render(&self, pass: &mut wgpu::RenderPass<'static>) {
        self.renderer.render(pass, &self.jobs, &self.screen);
    }

    pub(crate) fn free_textures(&mut self) {
        for id in self.to_free.drain(..) {
            self.renderer.free_texture(&id);
        }
    }
}

struct Painter<'a> {
    p: &'a egui::Painter,
    ppp: f32,
    theme: &'a Theme,
}

const FONT: f32 = 12.0;

impl Painter<'_> {
    /// View rectangle in points.
    fn rect_pt(&self, r: &ViewRect) -> Rect {
        Rect::from_min_size(
            Pos2::new(r.x as f32 / self.ppp, r.y as f32 / self.ppp),
            Vec2::new(r.w as f32 / self.ppp, r.h as f32 / self.ppp),
        )
    }

    fn pt_from_world(&self, cam: &Camera2d, r: &ViewRect, q: DVec2) -> Pos2 {
        let px = cam.px_from_world(q, r.size());
        Pos2::new(
            (px.x as f32 + r.x as f32) / self.ppp,
            (px.y as f32 + r.y as f32) / self.ppp,
        )
    }

    fn text(&self, at: Pos2, anchor: Align2, s: &str, size: f32, color: Rgba) -> Rect {
        self.p
            .text(at, anchor, s, FontId::proportional(size), c32(color))
    }

    /// Text on a translucent panel.
    fn label(&self, at: Pos2, anchor: Align2, s: &str, size: f32) -> Rect {
        let galley = self.p.layout_no_wrap(
            s.to_string(),
            FontId::proportional(size),
            c32(self.theme.text),
        );
        let r = anchor.anchor_size(at, galley.size());
        self.p
            .rect_filled(r.expand(3.0), 3.0, c32(self.theme.panel));
        self.p.galley(r.min, galley, c32(self.theme.text));
        r
    }

    fn view(&self, r: &ViewRect, scene: &SceneInput, frame: &FrameState) {
        let (cam, x_name, y_name) = match r.kind {
            ViewKind::World => (&frame.world_camera, "x [m]", "y [m]"),
            ViewKind::Phase => (&frame.phase_camera, "e_x [m]", "e_y [m]"),
        };
        let area = self.rect_pt(r);
        let mut taken = Vec::new();
        if frame.show_grid {
            self.ticks(cam, r, area, x_name, y_name);
            taken.push(self.scale_bar(cam, area).expand(4.0));
        }
        if r.x > 0 {
            // separator between side-by-side views
            self.p.line_segment(
                [area.left_top(), area.left_bottom()],
                Stroke::new(1.0, c32(self.theme.axis)),
            );
        }
        let last = scene.samples.len().checked_sub(1);
        let sample = last.map(|l| scene.samples[frame.sample.min(l)]);
        // Smaller text in small views.
        let k = if area.height() < 420.0 { 0.85 } else { 1.0 };
        // Titles and side labels only where they fit.
        let roomy = area.width() >= 520.0;
        match r.kind {
            ViewKind::World => {
                if let Some(title) = scene.title.as_ref().filter(|_| roomy) {
                    self.text(
                        area.center_top() + Vec2::new(0.0, 8.0),
                        Align2::CENTER_TOP,
                        title,
                        k * (FONT + 2.0),
                        self.theme.text,
                    );
                }
                // Time and mode, top-right; the legend keeps clear of them.
                let mut hud = None;
                if let Some(s) = sample {
                    let txt = format!("t = {:.2} s\n|NP| = {:.3} m", s.t, s.e[0].hypot(s.e[1]));
                    let tr = self.label(
                        area.right_top() + Vec2::new(-10.0, 10.0),
                        Align2::RIGHT_TOP,
                        &txt,
                        k * (FONT + 1.0),
                    );
                    let chip =
                        self.mode_chip(tr.right_bottom() + Vec2::new(0.0, 8.0), s.mode, k * FONT);
                    hud = Some(tr.union(chip).expand(4.0));
                }
                if frame.show_legend && area.width() >= 300.0 && area.height() >= 200.0 {
                    let robot =
                        sample.map(|s| self.pt_from_world(cam, r, DVec2::new(s.m[0], s.m[1])));
                    let paths = self.path_points(cam, r, scene, frame);
                    taken.extend(hud);
                    self.legend(area, scene, robot, &paths, &taken, frame.show_predicted);
                }
            }
            ViewKind::Phase if roomy => {
                self.text(
                    area.center_top() + Vec2::new(0.0, 8.0),
                    Align2::CENTER_TOP,
                    "error phase plane (e_x, e_y): r_NP in the body frame",
                    k * (FONT + 1.0),
                    self.theme.text,
                );
                if let Some(s) = sample {
                    let txt = format!("e = ({:+.3}, {:+.3}) m", s.e[0], s.e[1]);
                    self.label(
                        area.right_top() + Vec2::new(-10.0, 30.0),
                        Align2::RIGHT_TOP,
                        &txt,
                        FONT,
                    );
                    if frame.layout == ViewLayout::Phase {
                        self.mode_chip(area.right_top() + Vec2::new(-10.0, 56.0), s.mode, k * FONT);
                    }
                }
                let set = match scene.set {
                    SwitchSet::Box => "Ωρ: |e_x|, |e_y| ≤ 1/ρ",
                    SwitchSet::Disc => "Ωρ: |e| ≤ 1/ρ",
                };
                self.label(
                    area.left_top() + Vec2::new(10.0, 30.0),
                    Align2::LEFT_TOP,
                    &format!("{set},  1/ρ = {:.3} m", 1.0 / scene.rho),
                    FONT,
                );
            }
            ViewKind::Phase => {}
        }
    }

    /// A chip in the mode's colour, right-aligned at `top_right`; its rectangle.
    fn mode_chip(&self, top_right: Pos2, mode: Mode, size: f32) -> Rect {
        let galley = self.p.layout_no_wrap(
            mode.label().to_string(),
            FontId::proportional(size),
            Color32::WHITE,
        );
        let r = Align2::RIGHT_TOP.anchor_size(top_right, galley.size());
        let chip = r.expand2(Vec2::new(6.0, 3.0));
        self.p.rect_filled(chip, 3.0, c32(self.theme.mode(mode)));
        self.p.galley(r.min, galley, Color32::WHITE);
        chip
    }

    fn ticks(&self, cam: &Camera2d, r: &ViewRect, area: Rect, x_name: &str, y_name: &str) {
        let (min, max) = cam.visible(r.size());
        let (major, _) = grid_steps(cam.metres_per_px, 90.0 * f64::from(self.ppp));
        let color = self.theme.text.mix(self.theme.background, 0.25);
        // The axis names first: a tick label that would overlap one is left out
        // (the highest y tick sat under `y [m]`).
        let names = [
            self.text(
                Pos2::new(area.right() - 6.0, area.bottom() - 4.0),
                Align2::RIGHT_BOTTOM,
                x_name,
                FONT - 1.0,
                color,
            ),
            self.text(
                Pos2::new(area.left() + 4.0, area.top() + 6.0),
                Align2::LEFT_TOP,
                y_name,
                FONT - 1.0,
                color,
            ),
        ];
        let tick = |at: Pos2, anchor: Align2, label: &str| {
            let size = self
                .p
                .layout_no_wrap(
                    label.to_string(),
                    FontId::proportional(FONT - 1.0),
                    c32(color),
                )
                .size();
            if clear_of(anchor.anchor_size(at, size), &names) {
                self.text(at, anchor, label, FONT - 1.0, color);
            }
        };
        for k in multiples(min.x, max.x, major) {
            let x = k as f64 * major;
            let at = self.pt_from_world(cam, r, DVec2::new(x, min.y));
            if at.x < area.left() + 40.0 || at.x > area.right() - 50.0 {
                continue;
            }
            let at = Pos2::new(at.x, area.bottom() - 4.0);
            tick(at, Align2::CENTER_BOTTOM, &tick_label(k, major));
        }
        for k in multiples(min.y, max.y, major) {
            let y = k as f64 * major;
            let at = self.pt_from_world(cam, r, DVec2::new(min.x, y));
            if at.y > area.bottom() - 24.0 || at.y < area.top() + 24.0 {
                continue;
            }
            let at = Pos2::new(area.left() + 4.0, at.y - 2.0);
            tick(at, Align2::LEFT_BOTTOM, &tick_label(k, major));
        }
    }

    /// The scale bar, bottom-right; its panel's rectangle.
    fn scale_bar(&self, cam: &Camera2d, area: Rect) -> Rect {
        let pt_per_m = 1.0 / (cam.metres_per_px * f64::from(self.ppp));
        // At most 140 pt, and at most a fifth of the view width.
        let max_pt = f64::from(area.width() * 0.2).min(140.0);
        let len_m = nice_floor(max_pt / pt_per_m);
        let len_pt = (len_m * pt_per_m) as f32;
        let right = Pos2::new(area.right() - 16.0, area.bottom() - 26.0);
        let left = right - Vec2::new(len_pt, 0.0);
        let ink = c32(self.theme.text);
        let stroke = Stroke::new(2.0, ink);
        let panel = Rect::from_two_pos(left - Vec2::new(6.0, 18.0), right + Vec2::new(6.0, 6.0));
        self.p.rect_filled(panel, 3.0, c32(self.theme.panel));
        self.p.line_segment([left, right], stroke);
        self.p.line_segment(
            [left - Vec2::new(0.0, 4.0), left + Vec2::new(0.0, 4.0)],
            stroke,
        );
        self.p.line_segment(
            [right - Vec2::new(0.0, 4.0), right + Vec2::new(0.0, 4.0)],
            stroke,
        );
        let label = if len_m >= 1.0 {
            format!("{len_m} m")
        } else if len_m >= 0.01 {
            format!("{} cm", (len_m * 100.0).round())
        } else {
            format!("{} mm", (len_m * 1000.0).round())
        };
        self.text(
            Pos2::new(0.5 * (left.x + right.x), left.y - 3.0),
            Align2::CENTER_BOTTOM,
            &label,
            FONT - 1.0,
            self.theme.text,
        );
        panel
    }

    /// Points (in points) of what the legend should not cover: the reference
    /// path, the predicted path when shown, and the trails of M, N and P up to
    /// the current sample, each thinned to at most 1500 points.
    fn path_points(
        &self,
        cam: &Camera2d,
        r: &ViewRect,
        scene: &SceneInput,
        frame: &FrameState,
    ) -> Vec<Pos2> {
        let mut out = Vec::new();
        let mut add = |pts: &mut dyn ExactSizeIterator<Item = [f64; 2]>| {
            let stride = pts.len().div_ceil(1500).max(1);
            for q in pts.step_by(stride) {
                out.push(self.pt_from_world(cam, r, DVec2::new(q[0], q[1])));
            }
        };
        add(&mut scene.reference_path.iter().copied());
        if frame.show_predicted {
            if let Some(mut p) = scene.predicted_points() {
                add(&mut p);
            }
        }
        let upto = frame.sample.saturating_add(1).min(scene.samples.len());
        let samples = &scene.samples[..upto];
        add(&mut samples.iter().map(|s| s.n));
        add(&mut samples.iter().map(|s| s.m));
        add(&mut samples.iter().map(|s| s.p));
        out
    }

    /// The legend. Views under 420 pt tall show only the colour key, top-left
    /// (bottom-left when the robot at `robot` would be hidden under it); views
    /// under 700 × 560 pt (the app's at 1280×800, presentation mode included)
    /// a compact strip of the key in the corner that covers the fewest path
    /// points (`paths`, see [`legend_corner`]); larger views the whole legend,
    /// placed as the small one.
    fn legend(
        &self,
        area: Rect,
        scene: &SceneInput,
        robot: Option<Pos2>,
        paths: &[Pos2],
        taken: &[Rect],
        predicted: bool,
    ) {
        let t = self.theme;
        let small = area.height() < 420.0;
        if !small && (area.width() < 700.0 || area.height() < 560.0) {
            return self.legend_strip(area, scene, robot, paths, taken, predicted);
        }
        // Compact legend in small views.
        let (font, row) = if small {
            (FONT - 2.5, 12.5)
        } else {
            (FONT, 17.0)
        };
        let set_name = match scene.set {
            SwitchSet::Box => "Ωρ box around P (body axes)",
            SwitchSet::Disc => "Ωρ disc around P",
        };
        let compact = small;
        let mut rows: Vec<(Swatch, String)> = if compact {
            // Small views: only the colour key.
            Vec::new()
        } else {
            vec![
                (Swatch::Line(t.reference, 4.0), "reference path".into()),
                (Swatch::Ring(t.p_marker), "reference point P".into()),
                (Swatch::Line(t.p_trail, 1.5), "P so far".into()),
                (Swatch::Line(t.m_trail, 1.5), "axle midpoint M".into()),
            ]
        };
        for m in Mode::ALL {
            let label = if m == Mode::Off {
                format!("N: {} (• at rest)", m.label())
            } else {
                format!("N: {}", m.label())
            };
            rows.push((Swatch::Line(t.mode(m), 3.0), label));
        }
        rows.push((Swatch::Box(t.set_inside), set_name.into()));
        if scene.predicted.is_some() && predicted && !compact {
            let label = scene.predicted_label.as_deref().unwrap_or("predicted path");
            rows.push((Swatch::Dashed(t.predicted, 1.5), label.into()));
        }
        if !scene.extra_paths.is_empty() && !compact {
            let label = format!("N in {} noisy runs (faint)", scene.extra_paths.len());
            rows.push((Swatch::Line(t.predicted.with_alpha(0.55), 1.5), label));
        }
        let width = rows
            .iter()
            .map(|(_, s)| self.text_width(s, font))
            .fold(0.0, f32::max)
            + row * 2.0;
        let size = Vec2::new(width + 8.0, row * rows.len() as f32 + 8.0);
        let top = Rect::from_min_size(area.left_top() + Vec2::new(40.0, 34.0), size);
        let bottom =
            Rect::from_min_size(area.left_bottom() + Vec2::new(40.0, -26.0 - size.y), size);
        let hides_robot = |r: Rect| robot.is_some_and(|p| r.expand(24.0).contains(p));
        let panel = if hides_robot(top) && !hides_robot(bottom) && bottom.top() > top.bottom() {
            bottom
        } else {
            top
        };
        let origin = panel.min;
        self.p.rect(
            panel,
            4.0,
            c32(t.panel),
            Stroke::new(1.0, c32(t.grid_major)),
            egui::StrokeKind::Inside,
        );
        for (j, (swatch, name)) in rows.iter().enumerate() {
            let y = origin.y + 4.0 + row * (j as f32 + 0.5);
            let x0 = origin.x + 8.0;
            self.swatch(swatch, Pos2::new(x0, y), row);
            self.text(
                Pos2::new(x0 + row * 1.65, y),
                Align2::LEFT_CENTER,
                name,
                font,
                t.text,
            );
        }
    }

    fn text_width(&self, s: &str, font: f32) -> f32 {
        self.p
            .layout_no_wrap(s.to_string(), FontId::proportional(font), Color32::WHITE)
            .size()
            .x
    }

    /// The colour key as a strip: `N:` and the four modes, then Ωρ and the
    /// predicted path, wrapped to at most 300 pt.
    fn legend_strip(
        &self,
        area: Rect,
        scene: &SceneInput,
        robot: Option<Pos2>,
        paths: &[Pos2],
        taken: &[Rect],
        predicted: bool,
    ) {
        let t = self.theme;
        let (font, row) = (FONT - 1.5, 14.0);
        let mut items: Vec<(Option<Swatch>, String)> = vec![(None, "N:".into())];
        for m in Mode::ALL {
            let label = match m {
                Mode::Inside => "inside Ωρ",
                Mode::On => "on",
                Mode::Off => "off (• rest)",
                Mode::Sliding => "sliding",
            };
            items.push((Some(Swatch::Line(t.mode(m), 3.0)), label.into()));
        }
        items.push((Some(Swatch::Box(t.set_inside)), "Ωρ".into()));
        if scene.predicted.is_some() && predicted {
            let label = scene.predicted_label.as_deref().unwrap_or("predicted path");
            items.push((Some(Swatch::Dashed(t.predicted, 1.5)), label.into()));
        }
        if !scene.extra_paths.is_empty() {
            let label = format!("{} noisy runs", scene.extra_paths.len());
            items.push((Some(Swatch::Line(t.predicted.with_alpha(0.55), 1.5)), label));
        }
        // Flow the items into lines (offsets within the panel).
        let max_w = (area.width() - 90.0).clamp(120.0, 300.0);
        let (gap, swatch_w) = (8.0, row * 1.5);
        let mut placed = Vec::with_capacity(items.len());
        let (mut x, mut line, mut width) = (0.0f32, 0usize, 0.0f32);
        for (swatch, label) in &items {
            let w = swatch.as_ref().map_or(0.0, |_| swatch_w) + self.text_width(label, font);
            if x > 0.0 && x + w > max_w {
                (x, line) = (0.0, line + 1);
            }
            placed.push((x, line));
            x += w + gap;
            width = width.max(x - gap);
        }
        let size = Vec2::new(width + 12.0, row * (line + 1) as f32 + 6.0);
        let panel = legend_corner(area, size, robot, paths, taken);
        self.p.rect(
            panel,
            4.0,
            c32(t.panel),
            Stroke::new(1.0, c32(t.grid_major)),
            egui::StrokeKind::Inside,
        );
        for ((swatch, label), (x, line)) in items.iter().zip(placed) {
            let at = panel.min + Vec2::new(6.0 + x, 3.0 + row * (line as f32 + 0.5));
            let text_x = match swatch {
                Some(s) => {
                    self.swatch(s, at, row);
                    at.x + swatch_w
                }
                None => at.x,
            };
            self.text(
                Pos2::new(text_x, at.y),
                Align2::LEFT_CENTER,
                label,
                font,
                t.text,
            );
        }
    }

    /// A legend swatch starting at `at` (left, vertical centre), `row` pt tall.
    fn swatch(&self, swatch: &Swatch, at: Pos2, row: f32) {
        let t = self.theme;
        let (x0, y) = (at.x, at.y);
        match swatch {
            Swatch::Line(c, w) => {
                self.p.line_segment(
                    [Pos2::new(x0, y), Pos2::new(x0 + row * 1.2, y)],
                    Stroke::new(*w, c32(*c)),
                );
            }
            Swatch::Dashed(c, w) => {
                for k in 0..3 {
                    let x = x0 + k as f32 * row * 0.45;
                    self.p.line_segment(
                        [Pos2::new(x, y), Pos2::new(x + row * 0.27, y)],
                        Stroke::new(*w, c32(*c)),
                    );
                }
            }
            Swatch::Ring(c) => {
                self.p.circle(
                    Pos2::new(x0 + row * 0.6, y),
                    0.25 * row,
                    c32(t.background),
                    Stroke::new(2.0, c32(*c)),
                );
            }
            Swatch::Box(c) => {
                let r =
                    Rect::from_center_size(Pos2::new(x0 + row * 0.6, y), Vec2::splat(0.65 * row));
                self.p.rect(
                    r,
                    0.0,
                    c32(c.with_alpha(0.12)),
                    Stroke::new(1.5, c32(*c)),
                    egui::StrokeKind::Middle,
                );
            }
        }
    }
}

/// Where the legend of `size` goes in `area`: the first of top-left,
/// bottom-left, top-right (below the time and mode) and bottom-right (above
/// the scale bar) that covers the fewest of `paths` (within 6 pt) and keeps
/// 24 pt clear of the robot; corners that do not fit or overlap a rectangle
/// of `taken` (the time and mode) are skipped.
fn legend_corner(
    area: Rect,
    size: Vec2,
    robot: Option<Pos2>,
    paths: &[Pos2],
    taken: &[Rect],
) -> Rect {
    let left = area.left() + 40.0;
    let right = area.right() - 10.0 - size.x;
    let top = area.top() + 34.0;
    let corners = [
        Pos2::new(left, top),
        Pos2::new(left, area.bottom() - 26.0 - size.y),
        Pos2::new(right, area.top() + 82.0),
        Pos2::new(right, area.bottom() - 58.0 - size.y),
    ];
    let first = Rect::from_min_size(corners[0], size);
    let cost = |r: &Rect| {
        let hides_robot = robot.is_some_and(|p| r.expand(24.0).contains(p));
        let covered = paths.iter().filter(|&&p| r.expand(6.0).contains(p)).count();
        usize::from(hides_robot) * 1_000_000 + covered
    };
    corners
        .iter()
        .map(|&c| Rect::from_min_size(c, size))
        .filter(|r| r.top() >= top && r.left() >= left - 1e-3 && area.contains_rect(*r))
        .filter(|r| taken.iter().all(|t| !t.intersects(*r)))
        .min_by_key(cost)
        .unwrap_or(first)
}

/// Whether a label at `label` keeps 2 pt clear of every rectangle in `taken`.
fn clear_of(label: Rect, taken: &[Rect]) -> bool {
    !taken.iter().any(|t| label.expand(2.0).intersects(*t))
}

enum Swatch {
    Line(Rgba, f32),
    Dashed(Rgba, f32),
    Ring(Rgba),
    Box(Rgba),
}

#[cfg(test)]
mod tests {
    use super::clear_of;
    use egui::{Align2, Pos2, Rect, Vec2};

    /// The case seen in presentation mode: `y [m]` at the view's top-left
    /// (11 pt text, 14 pt tall, 6 pt below the top) and a tick label whose
    /// line is 30 pt below the top, anchored above its line: they overlap,
    /// so the tick label is left out; one 60 pt down is kept.
    #[test]
    fn a_tick_label_under_the_axis_name_is_left_out() {
        let top_left = Pos2::new(0.0, 0.0);
        let text = Vec2::new(24.0, 14.0);
        let name = Align2::LEFT_TOP.anchor_size(top_left + Vec2::new(4.0, 6.0), text);
        let tick_at = |y: f32| Align2::LEFT_BOTTOM.anchor_size(Pos2::new(4.0, y - 2.0), text);
        assert!(!clear_of(tick_at(30.0), &[name]));
        assert!(clear_of(tick_at(42.0), &[name]));
        assert!(clear_of(tick_at(60.0), &[name]));
        assert!(clear_of(
            Rect::from_min_size(Pos2::new(100.0, 0.0), text),
            &[name]
        ));
    }
}
