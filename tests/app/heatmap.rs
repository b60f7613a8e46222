//! The atlas heatmap: golden images (tests/snapshots/heatmap_*.png) under the
//! snapshot discipline, and hit tests that agree with the drawn pixels.

use std::path::PathBuf;

use intertrack::render::heatmap::colormap::viridis;
use intertrack::render::snapshot::{assert_snapshot, Tolerance};
use intertrack::render::theme::okabe_ito;
use intertrack::render::{
    heatmap_cell_at, render_heatmap, ColorScale, HeatAxis, HeatCurve, HeatValue, HeatmapInput,
    RenderError, Rgba, RgbaImage, StatusStyle,
};

fn snapshots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

fn render(input: &HeatmapInput, size: [u32; 2], dark: bool) -> RgbaImage {
    match render_heatmap(input, size, dark) {
        Ok(image) => image,
        Err(e @ RenderError::NoAdapter(_)) => {
            panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}")
        }
        Err(e) => panic!("{e}"),
    }
}

fn centre(a: &HeatAxis, i: usize) -> f64 {
    let f = i as f64 / (a.n - 1) as f64;
    if a.log {
        a.lo * (a.hi / a.lo).powf(f)
    } else {
        a.lo + (a.hi - a.lo) * f
    }
}

/// A T × duty map like the atlas's: a value spanning decades (log colour
/// scale), four statuses, undefined cells, the base point and two
/// boundaries (solid, and dashed in two pieces).
fn period_duty() -> HeatmapInput {
    let x = HeatAxis {
        label: "period T [s]".into(),
        lo: 0.2,
        hi: 3.0,
        n: 40,
        log: false,
    };
    let y = HeatAxis {
        label: "duty Δ/T".into(),
        lo: 0.05,
        hi: 0.95,
        n: 30,
        log: false,
    };
    let mut values = Vec::new();
    for iy in 0..y.n {
        for ix in 0..x.n {
            let (t, d) = (centre(&x, ix), centre(&y, iy));
            let v = if t * (1.0 - d) > 2.3 {
                HeatValue::Status(0)
            } else if ix == 5 && iy % 7 == 3 {
                HeatValue::Status(1)
            } else if t < 0.35 && d > 0.8 {
                HeatValue::Status(2)
            } else if t * (1.0 - d) > 2.0 {
                HeatValue::Undefined
            } else {
                HeatValue::Value(0.4 * (2.6 * t * (1.0 - d)).exp() / d.sqrt())
            };
            values.push(v);
        }
    }
    let solid: Vec<[f64; 2]> = (0..=50)
        .map(|i| {
            let t = 0.2 + 2.8 * i as f64 / 50.0;
            [t, 1.0 - 1.6 / t]
        })
        .collect();
    let mut dashed: Vec<[f64; 2]> = (0..=25)
        .map(|i| {
            let t = 0.2 + 1.2 * i as f64 / 25.0;
            [t, 1.0 - 0.9 / t]
        })
        .collect();
    dashed.push([f64::NAN, f64::NAN]);
    dashed.extend((0..=10).map(|i| [2.0 + 0.1 * i as f64, 0.2 + 0.05 * i as f64]));
    HeatmapInput {
        title: "settling time — synthetic, θ0 = 2".into(),
        x,
        y: Some(y),
        values,
        scale: ColorScale {
            label: "settling time [s]".into(),
            lo: 0.3,
            hi: 40.0,
            log: true,
        },
        statuses: vec![
            StatusStyle {
                name: "outside".into(),
                color: Rgba::rgb8(0x90, 0x90, 0x90),
            },
            StatusStyle {
                name: "failed".into(),
                color: okabe_ito::VERMILLION,
            },
            StatusStyle {
                name: "invalid".into(),
                color: Rgba::rgb8(0x30, 0x30, 0x30),
            },
        ],
        marker: Some([1.0, 0.5]),
        curves: vec![
            HeatCurve {
                points: solid,
                dashed: false,
                label: "(3.3) as the proof needs (min)".into(),
            },
            HeatCurve {
                points: dashed,
                dashed: true,
                label: "(3.3) as printed (max)".into(),
            },
        ],
    }
}

/// A log-x axis (ρ from 0.01 to 1) against a linear one, linear colours.
fn log_x() -> HeatmapInput {
    let x = HeatAxis {
        label: "ρ [m]".into(),
        lo: 0.01,
        hi: 1.0,
        n: 50,
        log: true,
    };
    let y = HeatAxis {
        label: "k1".into(),
        lo: 0.5,
        hi: 5.0,
        n: 20,
        log: false,
    };
    let mut values = Vec::new();
    for iy in 0..y.n {
        for ix in 0..x.n {
            let (r, k) = (centre(&x, ix), centre(&y, iy));
            values.push(HeatValue::Value(r.log10() + 0.3 * k));
        }
    }
    HeatmapInput {
        title: "active fraction — synthetic".into(),
        x,
        y: Some(y),
        values,
        scale: ColorScale {
            label: "active fraction".into(),
            lo: -2.0,
            hi: 1.5,
            log: false,
        },
        statuses: vec![],
        marker: Some([0.1, 2.0]),
        curves: vec![],
    }
}

#[test]
fn golden_period_duty_log_scale() {
    let input = period_duty();
    let image = render(&input, [1000, 800], false);
    assert_snapshot(
        snapshots(),
        "heatmap_period_duty_1000x800",
        &image,
        Tolerance::default(),
    );
    let small = render(&input, [600, 480], true);
    assert_snapshot(
        snapshots(),
        "heatmap_period_duty_dark_600x480",
        &small,
        Tolerance::default(),
    );
}

#[test]
fn golden_log_x_axis() {
    let image = render(&log_x(), [600, 480], false);
    assert_snapshot(
        snapshots(),
        "heatmap_log_x_600x480",
        &image,
        Tolerance::default(),
    );
}

#[test]
fn output_is_deterministic() {
    let input = period_duty();
    assert_eq!(
        render(&input, [300, 240], false),
        render(&input, [300, 240], false)
    );
}

/// Every pixel whose 3 × 3 neighbourhood lies in one cell (by the hit test)
/// shows that cell's colour: drawing and hit testing share one layout.
#[test]
fn cells_are_drawn_where_the_hit_test_finds_them() {
    let mut input = log_x();
    input.marker = None;
    for (size, dark) in [([600u32, 480u32], false), ([433, 411], true)] {
        let image = render(&input, size, dark);
        let (mut checked, mut outside) = (0, 0);
        for y in (2..size[1] - 2).step_by(3) {
            for x in (2..size[0] - 2).step_by(3) {
                let at = |dx: i32, dy: i32| {
                    heatmap_cell_at(
                        &input,
                        size,
                        [(x as i32 + dx) as f32 + 0.5, (y as i32 + dy) as f32 + 0.5],
                    )
                };
                let Some(cell) = at(0, 0) else {
                    outside += 1;
                    continue;
                };
                if !(-1..=1).all(|dy| (-1..=1).all(|dx| at(dx, dy) == Some(cell))) {
                    continue;
                }
                let HeatValue::Value(v) = input.values[cell.1 * input.x.n + cell.0] else {
                    unreachable!("log_x has values only")
                };
                let t = (v - input.scale.lo) / (input.scale.hi - input.scale.lo);
                let want = viridis(t).to_rgba8();
                let got = image.pixel(x, y);
                let d = (0..3).map(|c| want[c].abs_diff(got[c])).max().unwrap_or(0);
                assert!(
                    d <= 2,
                    "pixel ({x}, {y}) of {size:?} in cell {cell:?}: {got:?}, want {want:?}"
                );
                checked += 1;
            }
        }
        assert!(
            checked > 1000 && outside > 1000,
            "{size:?}: {checked} {outside}"
        );
    }
}
