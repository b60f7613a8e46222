//! Metric grid spacing: "nice" steps of 1, 2 and 5 times a power of ten.

/// Smallest nice number (1, 2, 5 × 10^k) that is ≥ `x` (`x > 0`).
pub fn nice_ceil(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * p >= x * (1.0 - 1e-12) {
            return m * p;
        }
    }
    10.0 * p
}

/// Largest nice number (1, 2, 5 × 10^k) that is ≤ `x` (`x > 0`).
pub fn nice_floor(x: f64) -> f64 {
    if !(x.is_finite() && x > 0.0) {
        return 1.0;
    }
    let p = 10f64.powf(x.log10().floor());
    for m in [5.0, 2.0, 1.0] {
        if m * p <= x * (1.0 + 1e-12) {
            return m * p;
        }
    }
    p
}

/// Major and minor grid spacing (metres) so that major lines are at least
/// `min_major_px` pixels apart.
pub fn grid_steps(metres_per_px: f64, min_major_px: f64) -> (f64, f64) {
    let major = nice_ceil(metres_per_px * min_major_px);
    let mantissa = major / 10f64.powf(major.log10().floor());
    let minor = if (mantissa - 2.0).abs() < 1e-6 {
        major / 4.0
    } else {
        major / 5.0
    };
    (major, minor)
}

/// Multiples of `step` inside `[lo, hi]`, as integers `k` with `k·step` in range.
pub fn multiples(lo: f64, hi: f64, step: f64) -> std::ops::RangeInclusive<i64> {
    let a = (lo / step).ceil() as i64;
    let b = (hi / step).floor() as i64;
    a..=b.max(a - 1)
}

/// Label for the value `k·step` with just enough decimals for `step`.
pub fn tick_label(k: i64, step: f64) -> String {
    let v = k as f64 * step;
    let mut decimals = 0;
    while decimals < 6 {
        let scaled = step * 10f64.powi(decimals as i32);
        if (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0) {
            break;
        }
        decimals += 1;
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s.replace('-', "−")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert_eq!(nice_ceil(0.7), 1.0);
        assert_eq!(nice_floor(0.7), 0.5);
        assert_eq!(nice_floor(4.0), 2.0);
        assert_eq!(nice_floor(10.0), 10.0);
        assert_eq!(nice_ceil(1.3), 2.0);
        assert_eq!(nice_ceil(3.0), 5.0);
        assert!((nice_ceil(0.031) - 0.05).abs() < 1e-12);
        assert_eq!(grid_steps(0.01, 80.0), (1.0, 0.2));
        assert_eq!(tick_label(-3, 0.5), "−1.5");
        assert_eq!(tick_label(4, 1.0), "4");
        assert_eq!(tick_label(0, 0.25), "0.00");
        assert_eq!(tick_label(3, 0.1), "0.3");
    }
}
