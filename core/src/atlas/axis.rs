//! Sweep axes: `KEY=LO:HI:N`, linear or logarithmic.

use super::AtlasError;
use crate::sim::Short;

/// Most cells along one axis.
pub const MAX_AXIS_CELLS: usize = 4096;

/// One axis of a sweep: `n` values of `key` from `lo` to `hi`.
///
/// ```
/// use intertrack_core::atlas::Axis;
/// let x = Axis::parse("--x", "period=0.05:0.2:4", false).unwrap();
/// assert_eq!(x.values(), vec![0.05, 0.1, 0.15000000000000002, 0.2]);
/// let y = Axis::parse("--y", "rho=1:100:3", true).unwrap();
/// assert_eq!(y.values(), vec![1.0, 10.0, 100.0]);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The key as the user typed it (`period`, `schedule.width`, `duty`, …).
    pub key: String,
    /// First value.
    pub lo: f64,
    /// Last value, > lo.
    pub hi: f64,
    /// Number of values, 2 ≤ n ≤ [`MAX_AXIS_CELLS`].
    pub n: usize,
    /// Logarithmic spacing: value_i = lo·(hi/lo)^(i/(n−1)).
    pub log: bool,
}

impl Axis {
    /// Parses `KEY=LO:HI:N`; `flag` names the argument in messages (`--x`).
    /// The key itself is checked against the scenario by the sweep.
    pub fn parse(flag: &str, spec: &str, log: bool) -> Result<Axis, AtlasError> {
        let bad = |rule: String| AtlasError::BadArgument {
            arg: format!("{flag} {spec}"),
            rule,
        };
        let Some((key, range)) = spec.split_once('=') else {
            return Err(bad(
                "expected KEY=LO:HI:N, e.g. period=0.02:0.5:64".to_string()
            ));
        };
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("the key is empty; expected KEY=LO:HI:N".to_string()));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let [lo, hi, n] = parts[..] else {
            return Err(bad(format!(
                "`{range}`: expected LO:HI:N (three fields separated by ':')"
            )));
        };
        let number = |what: &str, text: &str| -> Result<f64, AtlasError> {
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(bad(format!("{what} `{text}` is not a finite number"))),
            }
        };
        let lo = number("LO", lo)?;
        let hi = number("HI", hi)?;
        let n: usize = n
            .parse()
            .map_err(|_| bad(format!("N `{n}` is not a whole number")))?;
        if !(2..=MAX_AXIS_CELLS).contains(&n) {
            return Err(bad(format!("N = {n}: must be in 2..={MAX_AXIS_CELLS}")));
        }
        if lo >= hi {
            return Err(bad(format!(
                "LO = {} must be < HI = {}",
                Short(lo),
                Short(hi)
            )));
        }
        if log && lo <= 0.0 {
            return Err(bad(format!(
                "a logarithmic axis needs LO > 0 (LO = {})",
                Short(lo)
            )));
        }
        Ok(Axis {
            key: key.to_string(),
            lo,
            hi,
            n,
            log,
        })
    }

    /// The i-th value (i < n); the last is exactly `hi`, the first `lo`.
    pub fn value(&self, i: usize) -> f64 {
        if i == 0 {
            return self.lo;
        }
        if i + 1 == self.n {
            return self.hi;
        }
        self.at_fraction(i as f64 / (self.n - 1) as f64)
    }

    /// All values in order.
    pub fn values(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.value(i)).collect()
    }

    /// The value at a fractional position `s` ∈ [0, 1] along the axis (in
    /// its own scale); used for fine grids (the theorem boundary).
    ///
    /// Where the span itself is not a finite number — HI/LO overflows on a
    /// log axis (`1e-300:1e10`, or a subnormal LO such as `4.9e-324:1`), or
    /// HI − LO on a linear one (`-1e308:1e308`) — the value is computed in
    /// log space, exp(ln LO + s·(ln HI − ln LO)), or as LO·(1 − s) + HI·s,
    /// so every value is finite and between LO and HI. Elsewhere the
    /// formula is LO·(HI/LO)^s or LO + (HI − LO)·s, as it always was (the
    /// same values to the bit).
    pub fn at_fraction(&self, s: f64) -> f64 {
        if self.log {
            let ratio = self.hi / self.lo;
            if ratio.is_finite() && self.lo.is_normal() {
                self.lo * ratio.powf(s)
            } else {
                let (a, b) = (self.lo.ln(), self.hi.ln());
                (a + (b - a) * s).exp()
            }
        } else {
            let span = self.hi - self.lo;
            if span.is_finite() {
                self.lo + span * s
            } else {
                self.lo * (1.0 - s) + self.hi * s
            }
        }
    }

    /// The argument as typed: `KEY=LO:HI:N`.
    pub fn spec(&self) -> String {
        format!(
            "{}={}:{}:{}",
            self.key,
            Short(self.lo),
            Short(self.hi),
            self.n
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_specs_name_the_rule() {
        let rule = |spec: &str, log: bool| match Axis::parse("--x", spec, log) {
            Err(AtlasError::BadArgument { rule, .. }) => rule,
            other => panic!("{spec}: expected an error, got {other:?}"),
        };
        assert!(rule("period", false).contains("KEY=LO:HI:N"));
        assert!(rule("period=a:1:3", false).contains("LO `a`"));
        assert!(rule("period=0:nan:3", false).contains("HI `nan`"));
        assert!(rule("period=1:1:3", false).contains("must be <"));
        assert!(rule("period=2:1:3", false).contains("must be <"));
        assert!(rule("period=0:1:1", false).contains("2..=4096"));
        assert!(rule("period=0:1:4097", false).contains("2..=4096"));
        assert!(rule("period=0:1:2.5", false).contains("whole number"));
        assert!(rule("period=0:1:3", true).contains("LO > 0"));
        assert!(rule("period=0:1", false).contains("three fields"));
    }

    #[test]
    fn spans_that_overflow_give_finite_values_in_order() {
        for (spec, log, middle) in [
            // HI/LO = 1e310 overflows: the middle is the geometric mean.
            ("k1=1e-300:1e10:3", true, 1e-145),
            // A subnormal LO: 1/LO overflows too.
            (
                "k1=4.9e-324:1:3",
                true,
                (f64::from_bits(1).ln() / 2.0).exp(),
            ),
            // HI − LO overflows on a linear axis.
            ("x0=-1e308:1e308:3", false, 0.0),
        ] {
            let a = Axis::parse("--x", spec, log).unwrap();
            let v = a.values();
            assert!(v.iter().all(|x| x.is_finite()), "{spec}: {v:?}");
            assert!(v.windows(2).all(|w| w[0] < w[1]), "{spec}: {v:?}");
            assert_eq!((v[0], v[2]), (a.lo, a.hi), "{spec}");
            let tol = 1e-13 * middle.abs();
            assert!(
                (v[1] - middle).abs() <= tol,
                "{spec}: {} not {middle}",
                v[1]
            );
            let f = a.at_fraction(0.25);
            assert!(f.is_finite() && v[0] < f && f < v[1], "{spec}: {f}");
        }
    }

    #[test]
    fn values_are_linear_or_geometric_and_hit_the_ends() {
        let a = Axis::parse("--x", "k1=0.1:0.5:5", false).unwrap();
        assert_eq!(a.value(0), 0.1);
        assert_eq!(a.value(4), 0.5);
        assert!((a.value(2) - 0.3).abs() < 1e-15);
        let g = Axis::parse("--x", "rho=0.5:8:5", true).unwrap();
        for (i, want) in [0.5, 1.0, 2.0, 4.0, 8.0].into_iter().enumerate() {
            assert!((g.value(i) - want).abs() < 1e-14, "{i}");
        }
    }
}
