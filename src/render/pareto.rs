//! The Pareto plot of a comparison (`intertrack compare --png`): resource
//! (x) against tracking (y), one marker per run of a variant, one polyline
//! per swept variant, each labelled, with a legend.
//!
//! Like the heatmap it knows nothing of the simulation: callers fill a
//! [`ParetoInput`] (axes in data units, series of points). It is drawn the
//! heatmap's way, one egui pass rendered by egui-wgpu (the scene overlay's
//! machinery): feathered strokes for grid, frame and curves, convex shapes
//! for the markers, egui's text; ticks from [`super::heatmap::ticks`].

use egui::epaint::TextShape;
use egui::{Align2, Color32, FontId, Pos2, Rect, Shape, Stroke, Vec2};

use super::heatmap::ticks::{self, Tick};
use super::offscreen::{Headless, OffscreenTarget, RgbaImage, OFFSCREEN_FORMAT};
use super::overlay::Overlay;
use super::theme::{Rgba, Theme};
use super::RenderError;

/// Everything a Pareto plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct ParetoInput {
    /// Title above the plot.
    pub title: String,
    /// The horizontal axis (the resource).
    pub x: PlotAxis,
    /// The vertical axis (the tracking).
    pub y: PlotAxis,
    /// The series, drawn in order (later on top).
    pub series: Vec<ParetoSeries>,
    /// Lines of small print under the plot (e.g. "log x: …").
    pub notes: Vec<String>,
}

/// An axis: its label and the range drawn (edge to edge).
#[derive(Clone, Debug, PartialEq)]
pub struct PlotAxis {
    /// Name and unit.
    pub label: String,
    /// Value at the left (bottom) edge.
    pub lo: f64,
    /// Value at the right (top) edge, > lo.
    pub hi: f64,
    /// Logarithmic (lo > 0).
    pub log: bool,
}

/// The marker of a series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkerShape {
    /// A disc.
    Circle,
    /// A square.
    Square,
    /// A square on its corner.
    Diamond,
    /// A triangle, point up.
    TriangleUp,
    /// A triangle, point down.
    TriangleDown,
}

/// One variant: a single point (a marker), or a swept variant's points
/// joined in order (a polyline with a small marker at each point).
#[derive(Clone, Debug, PartialEq)]
pub struct ParetoSeries {
    /// The variant's name, written next to its marker (a curve: next to its
    /// last point) and in the legend.
    pub label: String,
    /// Points in data units; a point that is not finite (or not > 0 on a
    /// log axis) is left out and breaks the polyline.
    pub points: Vec<[f64; 2]>,
    /// Joined by a line (a swept variant).
    pub line: bool,
    /// Colour.
    pub color: Rgba,
    /// Marker shape.
    pub shape: MarkerShape,
}

impl ParetoInput {
    /// Checks the axes: finite bounds, lo < hi, lo > 0 on log axes.
    pub fn validate(&self) -> Result<(), RenderError> {
        for (name, a) in [("x", &self.x), ("y", &self.y)] {
            if !(a.lo.is_finite() && a.hi.is_finite() && a.lo < a.hi) {
                return Err(RenderError::BadInput(format!(
                    "Pareto plot {name} axis needs finite lo < hi ({} .. {})",
                    a.lo, a.hi
                )));
            }
            if a.log && a.lo <= 0.0 {
                return Err(RenderError::BadInput(format!(
                    "Pareto plot {name} axis is logarithmic and needs lo > 0"
                )));
            }
        }
        Ok(())
    }
}

/// Outer padding, in points.
const PAD: f32 = 12.0;
/// Tick length, in points.
const TICK_LEN: f32 = 5.0;
/// Marker radius, in points.
const MARKER: f32 = 6.5;
/// Marker radius on a curve's points.
const CURVE_MARKER: f32 = 3.0;

fn c32(c: Rgba) -> Color32 {
    let [r, g, b, a] = c.to_rgba8();
    Color32::from_rgba_unmultiplied(r, g, b, a)
}

/// The fraction 0..=1 of an axis at value `v` (NaN where not drawable).
fn frac(a: &PlotAxis, v: f64) -> f64 {
    if a.log {
        if v > 0.0 {
            (v.ln() - a.lo.ln()) / (a.hi.ln() - a.lo.ln())
        } else {
            f64::NAN
        }
    } else {
        (v - a.lo) / (a.hi - a.lo)
    }
}

fn axis_ticks(a: &PlotAxis, length: f32, gap: f64) -> Vec<Tick> {
    if a.log {
        ticks::log(a.lo, a.hi, f64::from(length), gap)
    } else {
        ticks::linear(a.lo, a.hi, f64::from(length), gap)
    }
}

fn marker(
    shapes: &mut Vec<Shape>,
    at: Pos2,
    r: f32,
    shape: MarkerShape,
    fill: Color32,
    edge: Stroke,
) {
    let poly = |pts: Vec<Pos2>| Shape::convex_polygon(pts, fill, edge);
    let s = match shape {
        MarkerShape::Circle => Shape::Circle(egui::epaint::CircleShape {
            center: at,
            radius: r,
            fill,
            stroke: edge,
        }),
        MarkerShape::Square => {
            let h = 0.88 * r;
            Shape::rect_filled(Rect::from_center_size(at, Vec2::splat(2.0 * h)), 0.0, fill)
        }
        MarkerShape::Diamond => {
            let h = 1.2 * r;
            poly(vec![
                at + Vec2::new(0.0, -h),
                at + Vec2::new(h, 0.0),
                at + Vec2::new(0.0, h),
                at + Vec2::new(-h, 0.0),
            ])
        }
        MarkerShape::TriangleUp => {
            let h = 1.2 * r;
            poly(vec![
                at + Vec2::new(0.0, -h),
                at + Vec2::new(0.95 * h, 0.6 * h),
                at + Vec2::new(-0.95 * h, 0.6 * h),
            ])
        }
        MarkerShape::TriangleDown => {
            let h = 1.2 * r;
            poly(vec![
                at + Vec2::new(0.0, h),
                at + Vec2::new(-0.95 * h, -0.6 * h),
                at + Vec2::new(0.95 * h, -0.6 * h),
            ])
        }
    };
    shapes.push(s);
    if shape == MarkerShape::Square {
        let h = 0.88 * r;
        shapes.push(Shape::rect_stroke(
            Rect::from_center_size(at, Vec2::splat(2.0 * h)),
            0.0,
            edge,
            egui::StrokeKind::Middle,
        ));
    }
}

/// Paints `input` filling `size` points.
fn paint(p: &egui::Painter, input: &ParetoInput, size: [f32; 2], theme: &Theme) {
    let [w, h] = size;
    let font: f32 = if w >= 800.0 && h >= 640.0 { 14.0 } else { 12.0 };
    let ink = c32(theme.text);
    let frame = c32(theme.axis);
    let grid = c32(theme.grid_major);
    let measure = |s: &str, size: f32| {
        p.layout_no_wrap(s.to_string(), FontId::proportional(size), ink)
            .size()
    };

    // The legend under the plot: entries flowing left to right in rows.
    let row = font + 8.0;
    let swatch = 26.0;
    let mut legend: Vec<Vec2> = Vec::with_capacity(input.series.len());
    let (mut lx, mut ly) = (0.0f32, 0.0f32);
    for s in &input.series {
        let width = swatch + 8.0 + measure(&s.label, font).x + 22.0;
        if lx > 0.0 && lx + width > w - 2.0 * PAD {
            (lx, ly) = (0.0, ly + row);
        }
        legend.push(Vec2::new(lx, ly));
        lx += width;
    }
    let legend_h = if legend.is_empty() {
        0.0
    } else {
        ly + row + 4.0
    };
    let title_h = font + 2.0 + 12.0;
    let notes_h = input.notes.len() as f32 * (font + 2.0);
    let bottom_room = TICK_LEN + 3.0 + font + 8.0 + font + 2.0 + 10.0 + legend_h + notes_h;
    let top = PAD + title_h;
    let bottom = h - PAD - bottom_room;
    // Room for the y tick labels.
    let y_ticks = axis_ticks(&input.y, (bottom - top).max(1.0), 40.0);
    let y_label_w = y_ticks
        .iter()
        .map(|t| measure(&t.label, font).x)
        .fold(0.0f32, f32::max);
    let left = PAD + font + 2.0 + 10.0 + y_label_w + TICK_LEN + 4.0;
    let right = w - PAD - 8.0;
    let plot = Rect::from_min_max(
        Pos2::new(left, top),
        Pos2::new(right.max(left + 1.0), bottom.max(top + 1.0)),
    );
    let x_ticks = axis_ticks(&input.x, plot.width(), 72.0);
    let at = |q: [f64; 2]| -> Option<Pos2> {
        let (fx, fy) = (frac(&input.x, q[0]), frac(&input.y, q[1]));
        (fx.is_finite() && fy.is_finite()).then(|| {
            Pos2::new(
                plot.left() + fx as f32 * plot.width(),
                plot.bottom() - fy as f32 * plot.height(),
            )
        })
    };

    // Grid and ticks.
    let tick = Stroke::new(1.0, frame);
    for t in &x_ticks {
        let x = plot.left() + frac(&input.x, t.value) as f32 * plot.width();
        p.line_segment(
            [Pos2::new(x, plot.top()), Pos2::new(x, plot.bottom())],
            Stroke::new(1.0, grid),
        );
        p.line_segment(
            [
                Pos2::new(x, plot.bottom()),
                Pos2::new(x, plot.bottom() + TICK_LEN),
            ],
            tick,
        );
        p.text(
            Pos2::new(x, plot.bottom() + TICK_LEN + 3.0),
            Align2::CENTER_TOP,
            &t.label,
            FontId::proportional(font),
            ink,
        );
    }
    for t in &y_ticks {
        let y = plot.bottom() - frac(&input.y, t.value) as f32 * plot.height();
        p.line_segment(
            [Pos2::new(plot.left(), y), Pos2::new(plot.right(), y)],
            Stroke::new(1.0, grid),
        );
        p.line_segment(
            [
                Pos2::new(plot.left() - TICK_LEN, y),
                Pos2::new(plot.left(), y),
            ],
            tick,
        );
        p.text(
            Pos2::new(plot.left() - TICK_LEN - 3.0, y),
            Align2::RIGHT_CENTER,
            &t.label,
            FontId::proportional(font),
            ink,
        );
    }
    p.rect_stroke(
        plot,
        0.0,
        Stroke::new(1.0, frame),
        egui::StrokeKind::Outside,
    );
    p.text(
        Pos2::new(plot.center().x, plot.bottom() + TICK_LEN + 3.0 + font + 8.0),
        Align2::CENTER_TOP,
        &input.x.label,
        FontId::proportional(font + 1.0),
        ink,
    );
    let galley = p.layout_no_wrap(input.y.label.clone(), FontId::proportional(font + 1.0), ink);
    let y_label_at = Pos2::new(PAD + 0.5 * (font + 2.0), plot.center().y);
    p.add(
        TextShape::new(y_label_at - 0.5 * galley.size(), galley, ink)
            .with_angle_and_anchor(-std::f32::consts::FRAC_PI_2, Align2::CENTER_CENTER),
    );
    p.text(
        Pos2::new(0.5 * w, PAD),
        Align2::CENTER_TOP,
        &input.title,
        FontId::proportional(font + 2.0),
        ink,
    );
    for (k, note) in input.notes.iter().enumerate() {
        p.text(
            Pos2::new(
                PAD,
                h - PAD - (input.notes.len() - k) as f32 * (font + 2.0) + 2.0,
            ),
            Align2::LEFT_TOP,
            note,
            FontId::proportional(font - 1.0),
            ink,
        );
    }

    // The data, clipped to the plot: curves first, then markers on top.
    let clipped = p.with_clip_rect(plot.expand(MARKER + 2.0));
    let edge = Stroke::new(1.2, c32(theme.text.mix(theme.background, 0.1)));
    let mut shapes = Vec::new();
    let mut anchors: Vec<(Pos2, &str, Color32)> = Vec::new();
    for s in input.series.iter().filter(|s| s.line) {
        let color = c32(s.color);
        let mut piece: Vec<Pos2> = Vec::new();
        for q in s.points.iter().map(|q| at(*q)).chain(std::iter::once(None)) {
            match q {
                Some(q) => piece.push(q),
                None => {
                    if piece.len() >= 2 {
                        shapes.push(Shape::line(
                            std::mem::take(&mut piece),
                            Stroke::new(2.5, color),
                        ));
                    }
                    piece.clear();
                }
            }
        }
        let pts: Vec<Pos2> = s.points.iter().filter_map(|q| at(*q)).collect();
        for q in &pts {
            marker(
                &mut shapes,
                *q,
                CURVE_MARKER,
                s.shape,
                color,
                Stroke::new(0.8, color),
            );
        }
        if let Some(last) = pts.last() {
            anchors.push((*last, &s.label, color));
        }
    }
    for s in input.series.iter().filter(|s| !s.line) {
        let color = c32(s.color);
        for q in s.points.iter().filter_map(|q| at(*q)) {
            marker(&mut shapes, q, MARKER, s.shape, color, edge);
            anchors.push((q, &s.label, color));
        }
    }
    clipped.extend(shapes);

    // Labels next to their points, moved where they would overlap another.
    // Every drawn point is taken: a label never covers a marker.
    let mut placed: Vec<Rect> = input
        .series
        .iter()
        .flat_map(|s| {
            let r = if s.line { CURVE_MARKER } else { MARKER };
            s.points
                .iter()
                .filter_map(|q| at(*q))
                .map(move |q| Rect::from_center_size(q, Vec2::splat(2.0 * r + 2.0)))
        })
        .collect();
    for (q, label, _) in &anchors {
        let size = measure(label, font);
        let d = MARKER + 4.0;
        let candidates = [
            Vec2::new(d, -0.5 * size.y),
            Vec2::new(d, -size.y - 2.0),
            Vec2::new(d, 2.0),
            Vec2::new(-d - size.x, -0.5 * size.y),
            Vec2::new(-0.5 * size.x, -d - size.y),
            Vec2::new(-0.5 * size.x, d),
            Vec2::new(-d - size.x, -size.y - 2.0),
            Vec2::new(-d - size.x, 2.0),
            Vec2::new(d, -1.5 * size.y - 4.0),
            Vec2::new(d, 0.5 * size.y + 4.0),
            Vec2::new(-d - size.x, -1.5 * size.y - 4.0),
            Vec2::new(-d - size.x, 0.5 * size.y + 4.0),
        ];
        let rects: Vec<Rect> = candidates
            .iter()
            .map(|o| Rect::from_min_size(*q + *o, size))
            .collect();
        // The first place inside the plot that overlaps nothing, else the
        // first inside the plot, else the first.
        let rect = rects
            .iter()
            .find(|r| plot.contains_rect(**r) && !placed.iter().any(|o| o.intersects(**r)))
            .or_else(|| rects.iter().find(|r| plot.contains_rect(**r)))
            .copied()
            .unwrap_or(rects[0]);
        placed.push(rect);
        p.with_clip_rect(plot).text(
            rect.min,
            Align2::LEFT_TOP,
            *label,
            FontId::proportional(font),
            ink,
        );
    }

    // Legend.
    let legend_top = plot.bottom() + TICK_LEN + 3.0 + font + 8.0 + font + 2.0 + 10.0;
    for (s, off) in input.series.iter().zip(&legend) {
        let (x, y) = (PAD + off.x, legend_top + off.y + 0.5 * row);
        let color = c32(s.color);
        let mut shapes = Vec::new();
        if s.line {
            shapes.push(Shape::line_segment(
                [Pos2::new(x, y), Pos2::new(x + swatch, y)],
                Stroke::new(2.5, color),
            ));
            marker(
                &mut shapes,
                Pos2::new(x + 0.5 * swatch, y),
                CURVE_MARKER,
                s.shape,
                color,
                Stroke::new(0.8, color),
            );
        } else {
            marker(
                &mut shapes,
                Pos2::new(x + 0.5 * swatch, y),
                MARKER,
                s.shape,
                color,
                edge,
            );
        }
        p.extend(shapes);
        p.text(
            Pos2::new(x + swatch + 8.0, y),
            Align2::LEFT_CENTER,
            &s.label,
            FontId::proportional(font),
            ink,
        );
    }
}

/// Draws `input` offscreen at `size` pixels (1 px per point; light theme
/// unless `dark`) and reads it back. The bytes are deterministic for a given
/// adapter.
pub fn render_pareto(
    input: &ParetoInput,
    size: [u32; 2],
    dark: bool,
) -> Result<RgbaImage, RenderError> {
    input.validate()?;
    let theme = if dark { Theme::dark() } else { Theme::light() };
    let gpu = Headless::new()?;
    let (device, queue) = (&gpu.device, &gpu.queue);
    let size = [size[0].max(1), size[1].max(1)];
    let target = OffscreenTarget::new(device, size[0], size[1])?;
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let mut overlay = Overlay::new(device, OFFSCREEN_FORMAT, 1);
    overlay.paint(device, queue, size, 1.0, |painter, ppp| {
        paint(
            painter,
            input,
            [size[0] as f32 / ppp, size[1] as f32 / ppp],
            &theme,
        );
    });
    let bg = if OFFSCREEN_FORMAT.is_srgb() {
        theme.background.to_linear()
    } else {
        theme.background.0
    };
    let clear = wgpu::Color {
        r: f64::from(bg[0]),
        g: f64::from(bg[1]),
        b: f64::from(bg[2]),
        a: 1.0,
    };
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("intertrack pareto"),
    });
    let extra = overlay.update_buffers(device, queue, &mut encoder);
    let mut pass = super::begin_pass(
        &mut encoder,
        "intertrack pareto",
        &target.view,
        None,
        wgpu::LoadOp::Clear(clear),
    );
    overlay.render(&mut pass);
    drop(pass);
    queue.submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
    overlay.free_textures();
    let image = target.read_rgba8(device, queue);
    if let Some(error) = pollster::block_on(scope.pop()) {
        return Err(RenderError::Gpu(error.to_string()));
    }
    image
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_map_values_to_fractions_linear_and_log() {
        let lin = PlotAxis {
            label: String::new(),
            lo: 1.0,
            hi: 3.0,
            log: false,
        };
        assert_eq!(frac(&lin, 2.0), 0.5);
        let log = PlotAxis {
            log: true,
            lo: 1.0,
            hi: 100.0,
            ..lin.clone()
        };
        assert!((frac(&log, 10.0) - 0.5).abs() < 1e-12);
        assert!(frac(&log, 0.0).is_nan());
    }

    #[test]
    fn validation_names_the_axis() {
        let a = PlotAxis {
            label: String::new(),
            lo: 0.0,
            hi: 1.0,
            log: false,
        };
        let mut input = ParetoInput {
            title: String::new(),
            x: a.clone(),
            y: a,
            series: vec![],
            notes: vec![],
        };
        assert!(input.validate().is_ok());
        input.x.log = true;
        assert!(
            matches!(input.validate(), Err(RenderError::BadInput(m)) if m.contains("x axis is logarithmic"))
        );
        input.x.log = false;
        input.y.hi = f64::NAN;
        assert!(matches!(input.validate(), Err(RenderError::BadInput(m)) if m.contains("y axis")));
    }
}
