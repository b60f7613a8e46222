//! Tick values and labels for heatmap axes and the colour bar: nice numbers
//! (1, 2, 5 × 10^k) on linear scales; decades, and 2 and 5 between them where
//! they fit, on logarithmic ones.

use super::super::grid::{multiples, nice_ceil, tick_label};

/// One tick: its value (axis units) and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// Value in axis units.
    pub value: f64,
    /// Printed label.
    pub label: String,
}

/// Ticks of a linear scale over `[lo, hi]` drawn `length` points long, at
/// least `min_gap` points apart.
pub fn linear(lo: f64, hi: f64, length: f64, min_gap: f64) -> Vec<Tick> {
    let usable = hi > lo && length > 0.0;
    if !usable {
        return vec![Tick {
            value: lo,
            label: format_value(lo),
        }];
    }
    let step = nice_ceil((hi - lo) / length * min_gap);
    multiples(lo, hi, step)
        .map(|k| Tick {
            value: k as f64 * step,
            label: tick_label(k, step),
        })
        .collect()
}

/// Ticks of a logarithmic scale over `[lo, hi]` (`0 < lo < hi`) drawn `length`
/// points long, at least `min_gap` points apart: 1-2-5 in every decade where
/// they fit, else decades (every k-th where even those crowd); a range too
/// short to hold two of them gets linear ticks instead.
pub fn log(lo: f64, hi: f64, length: f64, min_gap: f64) -> Vec<Tick> {
    if !(lo > 0.0 && hi > lo && length > 0.0) {
        return linear(lo, hi, length, min_gap);
    }
    // Decades spanned; where hi/lo overflows (an axis like 1e-300..1e10)
    // the difference of the logarithms, which does not.
    let ratio = hi / lo;
    let decades = if ratio.is_finite() {
        ratio.log10()
    } else {
        hi.log10() - lo.log10()
    };
    let per_decade = length / decades;
    let k0 = lo.log10().floor() as i32;
    let k1 = hi.log10().ceil() as i32;
    let in_range = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    // 2 → 5 is the tightest pair gap but one: log10(5/2) = 0.398; 1 → 2 and
    // 5 → 10 are 0.301.
    let mantissas: &[f64] = if per_decade * 2f64.log10() >= min_gap {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let every = if per_decade >= min_gap {
        1
    } else {
        (min_gap / per_decade).ceil() as i32
    };
    let mut ticks = Vec::new();
    for k in k0..=k1 {
        if mantissas.len() == 1 && k.rem_euclid(every) != 0 {
            continue;
        }
        for &m in mantissas {
            let v = clean(m * 10f64.powi(k));
            if in_range(v) {
                ticks.push(Tick {
                    value: v,
                    label: format_value(v),
                });
            }
        }
    }
    if ticks.len() < 2 {
        return linear(lo, hi, length, min_gap);
    }
    ticks
}

/// `v` rounded to 12 significant digits (drops the noise of `m · 10^k`).
fn clean(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// A short label for `v`: plain decimals from 0.001 to 99999, else `2e-4`.
pub fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let v = clean(v);
    let a = v.abs();
    let s = if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        format!("{v}")
    } else {
        let e = a.log10().floor() as i32;
        let m = clean(v / 10f64.powi(e));
        if m == 1.0 {
            format!("1e{e}")
        } else if m == -1.0 {
            format!("-1e{e}")
        } else {
            format!("{m}e{e}")
        }
    };
    s.replace('-', "−")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(t: &[Tick]) -> Vec<f64> {
        t.iter().map(|t| t.value).collect()
    }
    fn labels(t: &[Tick]) -> Vec<&str> {
        t.iter().map(|t| t.label.as_str()).collect()
    }

    #[test]
    fn linear_ticks_are_nice_and_inside() {
        let t = linear(0.3, 2.7, 600.0, 60.0);
        assert_eq!(values(&t), vec![0.5, 1.0, 1.5, 2.0, 2.5]);
        assert_eq!(labels(&t), vec!["0.5", "1.0", "1.5", "2.0", "2.5"]);
        let t = linear(0.05, 0.95, 100.0, 40.0);
        assert_eq!(labels(&t), vec!["0.5"]);
    }

    /// An axis whose HI/LO overflows (1e-300..1e10, as `sweep --log-x`
    /// allows) gets decades spaced by the room they have, not one tick per
    /// decade crammed together (HI/LO = inf made every decade 0 points wide).
    #[test]
    fn log_ticks_of_a_range_whose_ratio_overflows_are_spaced() {
        let (lo, hi, length, gap): (f64, f64, f64, f64) = (1e-300, 1e10, 600.0, 40.0);
        assert!((hi / lo).is_infinite());
        let t = log(lo, hi, length, gap);
        assert!(t.len() >= 2 && t.len() <= 16, "{} ticks", t.len());
        let per_decade = length / 310.0;
        for w in t.windows(2) {
            let apart = (w[1].value.log10() - w[0].value.log10()) * per_decade;
            assert!(
                apart >= gap - 1e-9,
                "{} and {} are {apart} points apart",
                w[0].label,
                w[1].label
            );
        }
    }

    #[test]
    fn log_ticks_use_125_when_there_is_room_and_decades_otherwise() {
        let t = log(0.1, 100.0, 600.0, 40.0);
        assert_eq!(
            labels(&t),
            vec!["0.1", "0.2", "0.5", "1", "2", "5", "10", "20", "50", "100"]
        );
        let t = log(0.1, 100.0, 150.0, 40.0);
        assert_eq!(labels(&t), vec!["0.1", "1", "10", "100"]);
        let t = log(1e-6, 1e6, 200.0, 40.0);
        assert_eq!(labels(&t), vec!["1e−6", "0.001", "1", "1000", "1e6"]);
        // Within one decade without two of 1, 2, 5: linear ticks.
        let t = log(2.5, 4.5, 300.0, 40.0);
        assert!(t.len() >= 2, "{t:?}");
        assert!(t.iter().all(|t| (2.5..=4.5).contains(&t.value)));
    }

    #[test]
    fn labels_are_short() {
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(0.30000000000000004), "0.3");
        assert_eq!(format_value(2e-4), "2e−4");
        assert_eq!(format_value(-1e-5), "−1e−5");
        assert_eq!(format_value(123456.0), "1.23456e5");
        assert_eq!(format_value(12.5), "12.5");
    }
}
