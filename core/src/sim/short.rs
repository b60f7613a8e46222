//! Numbers in messages, in their shortest form.
//!
//! Rust's `{}` for an `f64` never switches to an exponent: 1e308 prints as
//! 309 digits and 1e-300 as 302. Every message that echoes a number uses
//! [`Short`] instead: the shortest digits that read back to the same value,
//! in plain notation for 1e-5 ≤ |x| < 1e16 and with an exponent outside.

use std::fmt;

/// An `f64` displayed in its shortest form: `0.05`, `20`, `1e308`,
/// `4.9e-324`, `inf`.
///
/// ```
/// use intertrack_core::sim::Short;
/// assert_eq!(Short(1e308).to_string(), "1e308");
/// assert_eq!(Short(-2.5e-300).to_string(), "-2.5e-300");
/// assert_eq!(Short(0.05).to_string(), "0.05");
/// assert_eq!(Short(20.0).to_string(), "20");
/// assert_eq!(Short(f64::INFINITY).to_string(), "inf");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if !x.is_finite() || a == 0.0 || (1e-5..1e16).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// A computed `f64` (an estimate, a count) to four significant digits,
/// trailing zeros dropped, with an exponent at 1e5 and up and below 1e-3:
/// `1e9`, `1.016e9`, `0.07`, `2e301`. A value the user gave is echoed with
/// [`Short`] instead, which keeps every digit that matters.
///
/// ```
/// use intertrack_core::sim::Approx;
/// assert_eq!(Approx(1.9999999999999999e301).to_string(), "2e301");
/// assert_eq!(Approx(1.0163e9).to_string(), "1.016e9");
/// assert_eq!(Approx(0.07).to_string(), "0.07");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Approx(pub f64);

impl fmt::Display for Approx {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v != 0.0 && v.is_finite() && (v.abs() >= 1e5 || v.abs() < 1e-3) {
            let s = format!("{v:.3e}");
            match s.split_once('e') {
                Some((mantissa, exp)) if mantissa.contains('.') => write!(
                    f,
                    "{}e{exp}",
                    mantissa.trim_end_matches('0').trim_end_matches('.')
                ),
                _ => f.write_str(&s),
            }
        } else if v.is_finite() {
            write!(f, "{}", (v * 1e4).round() / 1e4)
        } else {
            write!(f, "{v}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Approx, Short};

    #[test]
    fn estimates_print_four_digits() {
        assert_eq!(Approx(1e9).to_string(), "1e9");
        assert_eq!(Approx(1.0163e9).to_string(), "1.016e9");
        assert_eq!(Approx(-2e-9).to_string(), "-2e-9");
        assert_eq!(Approx(0.07).to_string(), "0.07");
        assert_eq!(Approx(20.0).to_string(), "20");
        // The switch to exponents: at 1e5 and up, and below 1e-3.
        assert_eq!(Approx(1e5).to_string(), "1e5");
        assert_eq!(Approx(99999.0).to_string(), "99999");
        assert_eq!(Approx(1e-3).to_string(), "0.001");
        assert_eq!(Approx(9.99e-4).to_string(), "9.99e-4");
        assert_eq!(Approx(0.0).to_string(), "0");
        assert_eq!(Approx(f64::INFINITY).to_string(), "inf");
    }

    /// Plain notation inside [1e-5, 1e16), an exponent outside; both the
    /// shortest digits that read back to the same value.
    #[test]
    fn plain_inside_the_range_and_exponents_outside() {
        for (x, text) in [
            (0.0, "0"),
            (-0.0, "-0"),
            (1e-5, "0.00001"),
            (9.99e-6, "9.99e-6"),
            (1e15, "1000000000000000"),
            (1e16, "1e16"),
            (123.456, "123.456"),
            (f64::MIN_POSITIVE / 4.0, "5.562684646268003e-309"),
            (5e-324, "5e-324"),
            (f64::MAX, "1.7976931348623157e308"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(Short(x).to_string(), text, "{x:e}");
            if x.is_finite() {
                assert_eq!(text.parse::<f64>().unwrap(), x, "{text} reads back");
            }
        }
    }
}
