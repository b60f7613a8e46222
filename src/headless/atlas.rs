//! Atlas → heatmap glue: turns a sweep's cells, a metric and Theorem 1's
//! boundary into the renderer's plain [`HeatmapInput`], and draws it
//! offscreen (the same heatmap renderer the app's Atlas panel uses).

use crate::atlas::{self, Cell, Metric, Status, Sweep};
use crate::render::heatmap::{
    render_heatmap, ColorScale, HeatAxis, HeatCurve, HeatValue, HeatmapInput, StatusStyle,
};
use crate::render::{Rgba, RgbaImage};

use super::HeadlessError;

/// Grid points per axis on which the (3.3) boundary is traced.
pub use crate::atlas::BOUNDARY_RESOLUTION;

/// The label of a swept key, with its unit.
pub fn key_label(key: &str) -> String {
    let dotted = crate::scenario::resolve_key(key).unwrap_or(key);
    let named = match dotted {
        "duty" => "duty cycle Δ/T",
        "schedule.period" => "period T [s]",
        "schedule.width" => "width Δ [s]",
        "controller.k1" => "k1 [1/s]",
        "controller.k2" => "k2 [1/(m·s)]",
        "controller.rho" => "ρ [1/m]",
        "robot.d" => "d [m]",
        "robot.x0" => "x0 [m]",
        "robot.y0" => "y0 [m]",
        "robot.theta0" => "θ0 [rad]",
        "simulation.t_end" => "t_end [s]",
        "digital.sample_period" => "controller period Ts [s]",
        "digital.delay" => "delay τ [s]",
        "actuators.v_limit" => "v limit [m/s]",
        "actuators.omega_limit" => "ω limit [rad/s]",
        "actuators.wheel_limit" => "wheel limit [rad/s]",
        _ => return key.to_string(),
    };
    named.to_string()
}

/// The legend entries for cells without a value: (0) no value, (1) outside,
/// (2) failed, (3) invalid.
fn styles(metric: Metric) -> Vec<StatusStyle> {
    let undefined = match metric {
        Metric::SettlingTime => "entered Ωρ, not settled by t_end",
        Metric::WorstRatio => "no whole period outside Ωρ",
        _ => "no value",
    };
    vec![
        StatusStyle {
            name: undefined.to_string(),
            color: Rgba::rgb8(0xf2, 0xc1, 0x8f),
        },
        StatusStyle {
            name: "outside: never entered Ωρ".to_string(),
            color: Rgba::rgb8(0xb0, 0xb0, 0xb0),
        },
        StatusStyle {
            name: "failed: the simulation stopped".to_string(),
            color: Rgba::rgb8(0xc0, 0x20, 0x60),
        },
        StatusStyle {
            name: "invalid: breaks a scenario rule".to_string(),
            color: Rgba::rgb8(0x50, 0x50, 0x50),
        },
    ]
}

/// The heatmap of `metric` over a sweep's cells (all of them, in order).
pub fn heatmap_input(sweep: &Sweep, cells: &[Cell], metric: Metric) -> HeatmapInput {
    let b = atlas::boundary(sweep, BOUNDARY_RESOLUTION);
    heatmap_input_with(sweep, cells, metric, &b)
}

/// Like [`heatmap_input`] with the (3.3) boundary already traced: the app's
/// Atlas panel traces it once per sweep and rebuilds the picture as cells
/// arrive.
pub fn heatmap_input_with(
    sweep: &Sweep,
    cells: &[Cell],
    metric: Metric,
    b: &atlas::Boundary,
) -> HeatmapInput {
    let all_values: Vec<HeatValue> = cells
        .iter()
        .map(|c| match c.status {
            Status::Outside => HeatValue::Status(1),
            Status::Failed => HeatValue::Status(2),
            Status::Invalid => HeatValue::Status(3),
            Status::Settled | Status::Entered => {
                match c.summary.as_ref().and_then(|s| metric.value(s)) {
                    Some(v) if v.is_finite() => HeatValue::Value(v),
                    _ => HeatValue::Status(0),
                }
            }
        })
        .collect();
    // The legend names only the kinds of cell that occur.
    let all_styles = styles(metric);
    let used: Vec<usize> = (0..all_styles.len())
        .filter(|k| {
            all_values
                .iter()
                .any(|v| matches!(v, HeatValue::Status(s) if s == k))
        })
        .collect();
    let statuses: Vec<StatusStyle> = used.iter().map(|&k| all_styles[k].clone()).collect();
    let values: Vec<HeatValue> = all_values
        .into_iter()
        .map(|v| match v {
            HeatValue::Status(k) => {
                HeatValue::Status(used.iter().position(|&u| u == k).unwrap_or(0))
            }
            v => v,
        })
        .collect();
    let defined: Vec<f64> = values
        .iter()
        .filter_map(|v| match v {
            HeatValue::Value(v) => Some(*v),
            _ => None,
        })
        .collect();
    let (mut lo, mut hi) = defined
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        (lo, hi) = (0.0, 1.0);
    }
    let log = metric.log_when_wide() && lo > 0.0 && hi / lo >= 30.0;
    if hi <= lo {
        let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        (lo, hi) = (lo - pad, hi + pad);
    }
    let axis = |a: &atlas::Axis| HeatAxis {
        label: key_label(&a.key),
        lo: a.lo,
        hi: a.hi,
        n: a.n,
        log: a.log,
    };
    let (bx, by) = sweep.base_point();
    let marker = match (&sweep.y, bx, by) {
        (Some(_), Some(x), Some(y)) => Some([x, y]),
        (None, Some(x), _) => Some([x, 0.5]),
        _ => None,
    };
    let mut curves = Vec::new();
    let printed_label = if b.printed.lines == b.proof.lines {
        "(3.3) as printed (max): the same curve here, k1 = |d|k2"
    } else {
        "(3.3) as printed: 2ρ·v_max·T = max(k1, |d|k2)"
    };
    for (reading, dashed, label) in [
        (
            &b.proof,
            false,
            "(3.3) as the proof needs: 2ρ·v_max·T = min(k1, |d|k2)",
        ),
        (&b.printed, true, printed_label),
    ] {
        if reading.lines.is_empty() {
            continue;
        }
        let mut points = Vec::new();
        for line in &reading.lines {
            if !points.is_empty() {
                points.push([f64::NAN, f64::NAN]);
            }
            points.extend_from_slice(line);
        }
        curves.push(HeatCurve {
            points,
            dashed,
            label: label.to_string(),
        });
    }
    let base = sweep.base();
    let mut title = format!(
        "{} — {}, t_end = {} s",
        metric.name(),
        base.name,
        base.options.t_end
    );
    let everywhere = |c: &atlas::Curves| match (c.holds_somewhere, c.fails_somewhere) {
        (true, false) => Some("holds everywhere"),
        (false, true) => Some("fails everywhere"),
        _ => None,
    };
    if let Some(w) = everywhere(&b.proof).filter(|_| b.proof.lines.is_empty()) {
        title.push_str(&format!("; (3.3) as the proof needs {w} here"));
    }
    HeatmapInput {
        title,
        x: axis(&sweep.x),
        y: sweep.y.as_ref().map(axis),
        values,
        scale: ColorScale {
            label: metric.label().to_string(),
            lo,
            hi,
            log,
        },
        statuses,
        marker,
        curves,
    }
}

/// Draws the heatmap offscreen (light theme).
pub fn heatmap_image(
    sweep: &Sweep,
    cells: &[Cell],
    metric: Metric,
    size: [u32; 2],
) -> Result<RgbaImage, HeadlessError> {
    let input = heatmap_input(sweep, cells, metric);
    Ok(render_heatmap(&input, size, false)?)
}
