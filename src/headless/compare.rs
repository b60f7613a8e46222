//! Comparison → Pareto plot glue: turns a plan's rows and the two metrics
//! into the renderer's plain [`ParetoInput`], and draws it offscreen.

use crate::atlas::Metric;
use crate::compare::{Builtin, Plan, Row, Time};
use crate::render::pareto::{render_pareto, MarkerShape, ParetoInput, ParetoSeries, PlotAxis};
use crate::render::theme::okabe_ito;
use crate::render::{Rgba, RgbaImage};
use crate::sim::Short;

use super::HeadlessError;

/// An axis spanning more than this ratio (two decades) is drawn log.
pub const LOG_RATIO: f64 = 100.0;

/// The colour and marker of a built-in variant, the same in every plot.
pub fn style(b: Builtin) -> (Rgba, MarkerShape) {
    match b {
        Builtin::Paper => (okabe_ito::BLUE, MarkerShape::Circle),
        Builtin::Continuous => (Rgba::rgb8(0x30, 0x30, 0x30), MarkerShape::Square),
        Builtin::IntermittentEverywhere => (okabe_ito::VERMILLION, MarkerShape::Diamond),
        Builtin::Event => (okabe_ito::BLUISH_GREEN, MarkerShape::TriangleUp),
        Builtin::Sampled => (okabe_ito::ORANGE, MarkerShape::TriangleDown),
        Builtin::Impulsive => (okabe_ito::REDDISH_PURPLE, MarkerShape::Circle),
    }
}

/// The drawn range of values `lo..=hi` (5 % margins, in log space on a log
/// axis) and whether it is log: where every value is > 0 and they span
/// more than [`LOG_RATIO`].
fn range(lo: f64, hi: f64) -> (f64, f64, bool) {
    if lo > 0.0 && hi / lo > LOG_RATIO {
        let m = (hi / lo).powf(0.05);
        return (lo / m, hi * m, true);
    }
    if hi > lo {
        let m = 0.05 * (hi - lo);
        return (lo - m, hi + m, false);
    }
    let m = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
    (lo - m, hi + m, false)
}

/// The Pareto plot of `x` (resource) against `y` (tracking) over a
/// comparison's rows: a series per entry of the plan, in order. A run
/// without a value of either metric (failed, invalid, undefined) is left
/// out, and a note says how many; an error where no run has both.
pub fn pareto_input(
    plan: &Plan,
    rows: &[Row],
    x: Metric,
    y: Metric,
) -> Result<ParetoInput, HeadlessError> {
    let value = |r: &Row| -> Option<[f64; 2]> {
        let s = r.cell.summary.as_ref()?;
        let (vx, vy) = (x.value(s)?, y.value(s)?);
        (vx.is_finite() && vy.is_finite()).then_some([vx, vy])
    };
    let points: Vec<[f64; 2]> = rows.iter().filter_map(value).collect();
    if points.is_empty() {
        return Err(HeadlessError::BadRequest(format!(
            "--png: none of the {} runs has a value of both {} and {}; nothing to plot (choose --x-metric and --y-metric)",
            rows.len(),
            x.name(),
            y.name()
        )));
    }
    let bounds = |k: usize| {
        points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[k]), b.max(p[k]))
            })
    };
    let ((xl, xh), (yl, yh)) = (bounds(0), bounds(1));
    let (x_lo, x_hi, x_log) = range(xl, xh);
    let (y_lo, y_hi, y_log) = range(yl, yh);
    let mut notes = Vec::new();
    for (log, m, lo, hi) in [(x_log, x, xl, xh), (y_log, y, yl, yh)] {
        if log {
            notes.push(format!(
                "log scale: {} spans {:.1} decades ({} to {})",
                m.name(),
                (hi / lo).log10(),
                Short(lo),
                Short(hi)
            ));
        }
    }
    let missing = rows.len() - points.len();
    if missing > 0 {
        notes.push(format!(
            "{missing} of {} runs have no value of {} or {} (failed, invalid or undefined) and are not drawn",
            rows.len(),
            x.name(),
            y.name()
        ));
    }
    let series = plan
        .entries
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let (color, shape) = style(e.variant.builtin);
            let pts = rows
                .iter()
                .filter(|r| r.entry == k)
                .map(|r| value(r).unwrap_or([f64::NAN; 2]))
                .collect();
            let label = match &e.sweep {
                Some(s) => format!(
                    "{} along {} = {}…{}",
                    e.variant.label,
                    s.x.key,
                    Short(s.x.lo),
                    Short(s.x.hi)
                ),
                None => e.variant.label.clone(),
            };
            ParetoSeries {
                label,
                points: pts,
                line: e.sweep.is_some(),
                color,
                shape,
            }
        })
        .collect();
    let base = plan
        .entries
        .first()
        .map(|e| e.template.base())
        .map_or(String::new(), |s| {
            format!("{}, t_end = {} s", s.name, Short(s.options.t_end))
        });
    let time = match plan.time() {
        Time::Digital => format!("digital at Ts = {} s", Short(plan.sample_period())),
        Time::Continuous => "continuous time".to_string(),
    };
    Ok(ParetoInput {
        title: format!("{} against {} — {base}; {time}", y.name(), x.name()),
        x: PlotAxis {
            label: x.label().to_string(),
            lo: x_lo,
            hi: x_hi,
            log: x_log,
        },
        y: PlotAxis {
            label: y.label().to_string(),
            lo: y_lo,
            hi: y_hi,
            log: y_log,
        },
        series,
        notes,
    })
}

/// Draws the Pareto plot offscreen (light theme).
pub fn pareto_image(
    plan: &Plan,
    rows: &[Row],
    x: Metric,
    y: Metric,
    size: [u32; 2],
) -> Result<RgbaImage, HeadlessError> {
    let input = pareto_input(plan, rows, x, y)?;
    Ok(render_pareto(&input, size, false)?)
}
