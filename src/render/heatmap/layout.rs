//! Where everything of a heatmap goes, in points (y down): pure math, shared
//! by the painter and by hit testing ([`heatmap_cell_at`], [`heatmap_point_at`]).

use egui::{Pos2, Rect};

use super::ticks::{self, Tick};
use super::{HeatAxis, HeatValue, HeatmapInput};

/// Estimated advance of one character, in font sizes (egui's default
/// proportional font: digits are about 0.55 em).
const CHAR_EM: f32 = 0.58;
/// Smallest gap between tick labels, in points.
const MIN_TICK_GAP: f64 = 64.0;
/// Smallest gap between colour bar ticks, in points.
const MIN_BAR_TICK_GAP: f64 = 36.0;
/// Outer padding, in points.
const PAD: f32 = 10.0;
/// Width of the colour bar, in points.
pub(crate) const BAR_WIDTH: f32 = 14.0;
/// Length of tick marks, in points.
pub(crate) const TICK_LEN: f32 = 5.0;

/// An axis in its drawing scale `u` (the value, or its logarithm): cell
/// centres are `h` apart from `c0`, and the plot spans half a cell beyond
/// the first and last centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AxisMap {
    log: bool,
    n: usize,
    /// `u` of the first cell centre.
    c0: f64,
    /// Cell width in `u`.
    h: f64,
}

impl AxisMap {
    pub(crate) fn new(axis: &HeatAxis) -> Self {
        let u = |v: f64| if axis.log { v.ln() } else { v };
        let (u_lo, u_hi) = (u(axis.lo), u(axis.hi));
        let h = if axis.n >= 2 && u_hi > u_lo {
            (u_hi - u_lo) / (axis.n - 1) as f64
        } else if axis.n >= 1 && u_hi > u_lo {
            u_hi - u_lo
        } else {
            1.0
        };
        AxisMap {
            log: axis.log,
            n: axis.n.max(1),
            c0: u_lo,
            h,
        }
    }

    /// The unit axis of a one-axis sweep's strip: one cell over `[0, 1]`.
    pub(crate) fn unit() -> Self {
        AxisMap {
            log: false,
            n: 1,
            c0: 0.5,
            h: 1.0,
        }
    }

    fn u(&self, v: f64) -> f64 {
        if self.log {
            if v > 0.0 {
                v.ln()
            } else {
                f64::NAN
            }
        } else {
            v
        }
    }

    fn v(&self, u: f64) -> f64 {
        if self.log {
            u.exp()
        } else {
            u
        }
    }

    /// Fraction `0..=1` of the plot at value `v` (outside for values beyond
    /// the edges; NaN for `v ≤ 0` on a log axis).
    pub(crate) fn frac(&self, v: f64) -> f64 {
        (self.u(v) - (self.c0 - 0.5 * self.h)) / (self.n as f64 * self.h)
    }

    /// Value at plot fraction `f`.
    pub(crate) fn value(&self, f: f64) -> f64 {
        self.v(self.c0 - 0.5 * self.h + f * self.n as f64 * self.h)
    }

    /// Plot fractions of the edges of cell `i`.
    pub(crate) fn cell_edges(&self, i: usize) -> (f64, f64) {
        let n = self.n as f64;
        (i as f64 / n, (i + 1) as f64 / n)
    }

    /// The cell at plot fraction `f` (`None` outside `[0, 1]`).
    pub(crate) fn cell_at(&self, f: f64) -> Option<usize> {
        if !(0.0..=1.0).contains(&f) {
            return None;
        }
        Some(((f * self.n as f64).floor() as usize).min(self.n - 1))
    }

    /// Value range covered by the plot (edge to edge).
    pub(crate) fn extent(&self) -> (f64, f64) {
        (self.value(0.0), self.value(1.0))
    }
}

/// Something named in the legend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum LegendItem {
    /// `statuses[i]`.
    Status(usize),
    /// Cells with an undefined value.
    Undefined,
    /// `curves[i]`.
    Curve(usize),
    /// The base scenario's point.
    Marker,
}

/// Label of the marker in the legend.
pub(crate) const MARKER_LABEL: &str = "base scenario";
/// Label of undefined cells in the legend.
pub(crate) const UNDEFINED_LABEL: &str = "undefined";
/// Width of a legend swatch, in points.
pub(crate) const SWATCH: f32 = 22.0;

/// The placed parts of a heatmap, in points.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// Font size of tick labels and legend; titles are 2 pt larger.
    pub font: f32,
    /// Centre top of the title.
    pub title_at: Pos2,
    /// The cells.
    pub plot: Rect,
    /// The colour bar.
    pub bar: Rect,
    /// x axis (and y axis, `unit()` for a strip).
    pub x: AxisMap,
    pub y: AxisMap,
    pub x_ticks: Vec<Tick>,
    pub y_ticks: Vec<Tick>,
    pub bar_ticks: Vec<Tick>,
    /// Centre top of the x axis label; centre of the (rotated) y label and
    /// colour bar label.
    pub x_label_at: Pos2,
    pub y_label_at: Pos2,
    pub bar_label_at: Pos2,
    /// Legend items with the left centre of their swatch.
    pub legend: Vec<(LegendItem, Pos2)>,
}

fn text_width(s: &str, font: f32) -> f32 {
    s.chars().count() as f32 * CHAR_EM * font
}

/// The legend's items and their labels, in drawing order.
pub(crate) fn legend_items(input: &HeatmapInput) -> Vec<(LegendItem, &str)> {
    let mut items: Vec<(LegendItem, &str)> = input
        .statuses
        .iter()
        .enumerate()
        .map(|(i, s)| (LegendItem::Status(i), s.name.as_str()))
        .collect();
    if input
        .values
        .iter()
        .any(|v| matches!(v, HeatValue::Undefined))
    {
        items.push((LegendItem::Undefined, UNDEFINED_LABEL));
    }
    items.extend(
        input
            .curves
            .iter()
            .enumerate()
            .map(|(i, c)| (LegendItem::Curve(i), c.label.as_str())),
    );
    if input.marker.is_some() {
        items.push((LegendItem::Marker, MARKER_LABEL));
    }
    items
}

/// Lays out `input` on a `size` point canvas.
pub(crate) fn layout(input: &HeatmapInput, size: [f32; 2]) -> Layout {
    let [w, h] = [size[0].max(1.0), size[1].max(1.0)];
    let font: f32 = if w >= 800.0 && h >= 640.0 { 14.0 } else { 12.0 };
    let row = font + 8.0;
    // Legend: rows flowed across the full width, at the bottom.
    let items = legend_items(input);
    let mut placed = Vec::with_capacity(items.len());
    let (mut cx, mut rows) = (PAD, 0usize);
    for (item, label) in &items {
        let width = SWATCH + 6.0 + text_width(label, font) + 18.0;
        if rows == 0 || (cx + width > w - PAD && cx > PAD) {
            rows += 1;
            cx = PAD;
        }
        placed.push((*item, cx, rows - 1));
        cx += width;
    }
    let legend_h = rows as f32 * row;
    let title_h = if input.title.is_empty() {
        0.0
    } else {
        font + 2.0 + 10.0
    };
    let top = PAD + title_h;
    // Below the plot: ticks, their labels, the axis label, the legend.
    let below = TICK_LEN + 3.0 + font + 6.0 + font + 2.0 + 8.0 + legend_h;
    let avail_h = (h - top - below - PAD).max(10.0);
    let plot_h = if input.y.is_some() {
        avail_h
    } else {
        (avail_h * 0.45).clamp(48.0_f32.min(avail_h), avail_h)
    };
    let x = AxisMap::new(&input.x);
    let y = input.y.as_ref().map_or_else(AxisMap::unit, AxisMap::new);
    let scale_map = |axis: &HeatAxis, map: &AxisMap, length: f32, gap: f64| {
        let (lo, hi) = map.extent();
        if axis.log {
            ticks::log(lo, hi, f64::from(length), gap)
        } else {
            ticks::linear(lo, hi, f64::from(length), gap)
        }
    };
    let y_ticks = input
        .y
        .as_ref()
        .map(|a| scale_map(a, &y, plot_h, MIN_BAR_TICK_GAP.max(MIN_TICK_GAP * 0.6)))
        .unwrap_or_default();
    let scale = &input.scale;
    let (s_lo, s_hi) = scale_range(scale.lo, scale.hi, scale.log);
    let bar_ticks = if scale.log {
        ticks::log(s_lo, s_hi, f64::from(plot_h), MIN_BAR_TICK_GAP)
    } else {
        ticks::linear(s_lo, s_hi, f64::from(plot_h), MIN_BAR_TICK_GAP)
    };
    let widest = |t: &[Tick]| {
        t.iter()
            .map(|t| text_width(&t.label, font))
            .fold(0.0, f32::max)
    };
    let label_h = font + 6.0;
    let left =
        PAD + if input.y.is_some() { label_h } else { 0.0 } + widest(&y_ticks) + TICK_LEN + 6.0;
    let right = 16.0 + BAR_WIDTH + TICK_LEN + 4.0 + widest(&bar_ticks) + 6.0 + label_h + PAD;
    let plot_w = (w - left - right).max(10.0);
    let plot = Rect::from_min_size(Pos2::new(left, top), egui::vec2(plot_w, plot_h));
    let x_ticks = scale_map(&input.x, &x, plot_w, MIN_TICK_GAP);
    let bar_label_x = plot.right() + 16.0 + BAR_WIDTH + TICK_LEN + 4.0 + widest(&bar_ticks) + 6.0;
    let bar = Rect::from_min_size(
        Pos2::new(plot.right() + 16.0, plot.top()),
        egui::vec2(BAR_WIDTH, plot_h),
    );
    let x_label_at = Pos2::new(plot.center().x, plot.bottom() + TICK_LEN + 3.0 + font + 6.0);
    let legend_top = x_label_at.y + font + 2.0 + 8.0;
    let legend = placed
        .into_iter()
        .map(|(item, x, r)| (item, Pos2::new(x, legend_top + (r as f32 + 0.5) * row)))
        .collect();
    Layout {
        font,
        title_at: Pos2::new(0.5 * w, PAD),
        plot,
        bar,
        x,
        y,
        x_ticks,
        y_ticks,
        bar_ticks,
        x_label_at,
        y_label_at: Pos2::new(PAD + 0.5 * label_h, plot.center().y),
        bar_label_at: Pos2::new(bar_label_x + 0.5 * label_h, plot.center().y),
        legend,
    }
}

/// The colour scale's range made usable: `lo < hi` (and `lo > 0` when log).
pub(crate) fn scale_range(lo: f64, hi: f64, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (lo, hi);
    if !lo.is_finite() || !hi.is_finite() {
        (lo, hi) = (if log { 1.0 } else { 0.0 }, if log { 10.0 } else { 1.0 });
    }
    let positive = lo > 0.0;
    if log && !positive {
        lo = if hi > 0.0 { hi * 1e-3 } else { 1.0 };
    }
    let ordered = hi > lo;
    if !ordered {
        (lo, hi) = if log {
            (lo / 2.0, lo * 2.0)
        } else {
            (lo - 0.5 * lo.abs().max(1.0), lo + 0.5 * lo.abs().max(1.0))
        };
    }
    (lo, hi)
}

/// Position `0..=1` of `v` on the colour scale (clamped; NaN for NaN).
pub(crate) fn scale_t(v: f64, lo: f64, hi: f64, log: bool) -> f64 {
    let t = if log {
        let (a, b) = (v / lo, hi / lo);
        if a.is_finite() && b.is_finite() && a > 0.0 {
            a.ln() / b.ln()
        } else {
            // A scale whose ratio overflows (or underflows): in log space.
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        }
    } else {
        (v - lo) / (hi - lo)
    };
    if t.is_nan() {
        t
    } else {
        t.clamp(0.0, 1.0)
    }
}

impl Layout {
    /// Point of axis coordinates `q` (NaN where a log axis gets `≤ 0`).
    pub(crate) fn pt(&self, q: [f64; 2]) -> Pos2 {
        let fx = self.x.frac(q[0]) as f32;
        let fy = self.y.frac(q[1]) as f32;
        Pos2::new(
            self.plot.left() + fx * self.plot.width(),
            self.plot.bottom() - fy * self.plot.height(),
        )
    }

    /// Rectangle of cell `(ix, iy)`.
    pub(crate) fn cell_rect(&self, ix: usize, iy: usize) -> Rect {
        let (x0, x1) = self.x.cell_edges(ix);
        let (y0, y1) = self.y.cell_edges(iy);
        let p = self.plot;
        Rect::from_min_max(
            Pos2::new(
                p.left() + x0 as f32 * p.width(),
                p.bottom() - y1 as f32 * p.height(),
            ),
            Pos2::new(
                p.left() + x1 as f32 * p.width(),
                p.bottom() - y0 as f32 * p.height(),
            ),
        )
    }

    /// Plot fractions at point `at`, `None` outside the plot.
    fn fracs(&self, at: [f32; 2]) -> Option<(f64, f64)> {
        let p = self.plot;
        let fx = f64::from((at[0] - p.left()) / p.width());
        let fy = f64::from((p.bottom() - at[1]) / p.height());
        ((0.0..=1.0).contains(&fx) && (0.0..=1.0).contains(&fy)).then_some((fx, fy))
    }
}

/// The cell `(ix, iy)` under `pixel` of a heatmap drawn at `size` (the same
/// units for both: pixels at 1 px per point, else points), or `None` outside
/// the cells. A one-axis strip answers `iy = 0`.
pub fn heatmap_cell_at(
    input: &HeatmapInput,
    size: [u32; 2],
    pixel: [f32; 2],
) -> Option<(usize, usize)> {
    let l = layout(input, [size[0] as f32, size[1] as f32]);
    let (fx, fy) = l.fracs(pixel)?;
    Some((l.x.cell_at(fx)?, l.y.cell_at(fy)?))
}

/// Axis coordinates `[x, y]` under `pixel` of a heatmap drawn at `size` (see
/// [`heatmap_cell_at`]), or `None` outside the cells; a one-axis strip's `y`
/// runs from 0 (bottom) to 1 (top).
pub fn heatmap_point_at(input: &HeatmapInput, size: [u32; 2], pixel: [f32; 2]) -> Option<[f64; 2]> {
    let l = layout(input, [size[0] as f32, size[1] as f32]);
    let (fx, fy) = l.fracs(pixel)?;
    Some([l.x.value(fx), l.y.value(fy)])
}

#[cfg(test)]
mod tests {
    use super::scale_t;

    /// A log colour scale whose HI/LO overflows still places values by their
    /// logarithm (it put everything at 0: ln(v/lo)/ln(inf)).
    #[test]
    fn a_log_scale_whose_ratio_overflows_places_values_by_their_logarithm() {
        let (lo, hi) = (1e-300, 1e10);
        assert!((scale_t(1e-145, lo, hi, true) - 0.5).abs() < 1e-12);
        assert_eq!(scale_t(lo, lo, hi, true), 0.0);
        assert_eq!(scale_t(hi, lo, hi, true), 1.0);
        // An ordinary scale as before, bit for bit.
        assert_eq!(scale_t(10.0, 1.0, 100.0, true), 10f64.ln() / 100f64.ln());
    }
}
