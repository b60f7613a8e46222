//! Intermittent schedules: the period T and the control widths Δ_k.
//!
//! The paper's law (3.2) applies the gains on `[kT, kT + Δ_k)` and no input on
//! `[kT + Δ_k, (k+1)T)`. The period T is fixed; the widths may vary from
//! period to period ("aperiodic" intermittent control). The impulsive kind
//! is the limit Δ → 0 of Remark 1: no on-window, a jump at each kT.

use super::splitmix::splitmix64;

/// How the control widths Δ_k are chosen.
///
/// ```
/// use intertrack_core::sim::Schedule;
/// let s = Schedule::Periodic { period: 0.1, width: 0.07 };
/// assert_eq!(s.width(5), 0.07);
/// assert_eq!(s.on_end(2), 2.0 * 0.1 + 0.07);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum Schedule {
    /// Δ_k = Δ for every k.
    Periodic {
        /// T (s).
        period: f64,
        /// Δ (s), in (0, T).
        width: f64,
    },
    /// Δ_k = widths[k mod len]: an explicit, repeating list.
    List {
        /// T (s).
        period: f64,
        /// The widths (s), each in (0, T); not empty.
        widths: Vec<f64>,
    },
    /// Δ_k drawn uniformly in [min, max] from a seeded counter-based
    /// generator: the same seed gives the same widths, and Δ_k can be
    /// evaluated for any k without drawing the ones before it.
    Random {
        /// T (s).
        period: f64,
        /// Smallest width (s), > 0.
        min: f64,
        /// Largest width (s), < T.
        max: f64,
        /// Seed of the generator.
        seed: u64,
    },
    /// The impulsive limit Δ → 0 (the paper's Remark 1): at each kT, with
    /// the error outside Ωρ, the pose jumps by the limit of the on-window's
    /// flow, and no input acts in between. Every width is 0, so every
    /// on-window is empty: [`Schedule::on_end`]`(k)` = kT and
    /// [`Schedule::phase_at`] is never on. The jump itself is computed by the
    /// integrators (docs/model.md, "The impulsive limit").
    Impulsive {
        /// T (s).
        period: f64,
    },
}

impl Schedule {
    /// The period T.
    pub fn period(&self) -> f64 {
        match *self {
            Schedule::Periodic { period, .. }
            | Schedule::List { period, .. }
            | Schedule::Random { period, .. }
            | Schedule::Impulsive { period } => period,
        }
    }

    /// Whether this is the impulsive limit (every width 0, a jump at kT).
    pub fn is_impulsive(&self) -> bool {
        matches!(self, Schedule::Impulsive { .. })
    }

    /// The width Δ_k of the k-th control interval (0 for the impulsive
    /// limit: its on-windows are empty).
    pub fn width(&self, k: u64) -> f64 {
        match self {
            Schedule::Periodic { width, .. } => *width,
            Schedule::List { widths, .. } => widths[(k % widths.len() as u64) as usize],
            Schedule::Random { min, max, seed, .. } => {
                let bits = splitmix64(seed ^ splitmix64(k));
                // 53 random bits → uniform in [0, 1].
                let u = (bits >> 11) as f64 / ((1u64 << 53) - 1) as f64;
                min + (max - min) * u
            }
            Schedule::Impulsive { .. } => 0.0,
        }
    }

    /// The start kT of period k, computed without accumulation.
    pub fn period_start(&self, k: u64) -> f64 {
        k as f64 * self.period()
    }

    /// The end kT + Δ_k of the k-th control interval.
    pub fn on_end(&self, k: u64) -> f64 {
        self.period_start(k) + self.width(k)
    }

    /// The period index k and whether the control is on, at time `t ≥ 0`
    /// (right-continuous: at t = kT the control is on, at t = kT + Δ_k off;
    /// never on for the impulsive limit, whose on-windows are empty).
    pub fn phase_at(&self, t: f64) -> (u64, bool) {
        let period = self.period();
        let mut k = (t / period).floor().max(0.0) as u64;
        // Correct for rounding in the division so that kT ≤ t < (k+1)T holds
        // with the same products used everywhere else.
        while k > 0 && self.period_start(k) > t {
            k -= 1;
        }
        while self.period_start(k + 1) <= t {
            k += 1;
        }
        (k, t < self.on_end(k))
    }

    /// The smallest and largest widths the schedule can produce, in that order.
    pub fn width_range(&self) -> (f64, f64) {
        match self {
            Schedule::Periodic { width, .. } => (*width, *width),
            Schedule::List { widths, .. } => widths
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &w| {
                    (lo.min(w), hi.max(w))
                }),
            Schedule::Random { min, max, .. } => (*min, *max),
            Schedule::Impulsive { .. } => (0.0, 0.0),
        }
    }

    /// A short name of the kind: `periodic`, `list`, `random` or
    /// `impulsive`.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Schedule::Periodic { .. } => "periodic",
            Schedule::List { .. } => "list",
            Schedule::Random { .. } => "random",
            Schedule::Impulsive { .. } => "impulsive",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_widths_are_seeded_in_range_and_vary() {
        let s = Schedule::Random {
            period: 0.1,
            min: 0.02,
            max: 0.09,
            seed: 7,
        };
        let a: Vec<f64> = (0..1000).map(|k| s.width(k)).collect();
        let b: Vec<f64> = (0..1000).map(|k| s.width(k)).collect();
        assert_eq!(a, b);
        assert!(a.iter().all(|&w| (0.02..=0.09).contains(&w)));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        assert!((mean - 0.055).abs() < 0.003, "mean {mean}");
        // Every k draws its own width (the seed and k are mixed, not masked).
        let mut distinct = a.clone();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup();
        assert!(distinct.len() >= 990, "{} distinct widths", distinct.len());
        let other = Schedule::Random {
            period: 0.1,
            min: 0.02,
            max: 0.09,
            seed: 8,
        };
        assert_ne!(a[0], other.width(0));
    }

    /// Just before each period start kT (the float below the product the
    /// schedule uses) the period is k − 1, and at kT it is k, for every k up
    /// to 10⁵ and periods whose quotients round either way.
    #[test]
    fn the_period_index_is_exact_on_both_sides_of_each_start() {
        for period in [0.1, 0.3, 0.07, 1.0 / 3.0, 0.123456789] {
            let s = Schedule::Periodic {
                period,
                width: 0.5 * period,
            };
            for k in 1..100_000u64 {
                let start = s.period_start(k);
                let below = f64::from_bits(start.to_bits() - 1);
                assert_eq!(s.phase_at(start).0, k, "T = {period}, k = {k}");
                assert_eq!(
                    s.phase_at(below).0,
                    k - 1,
                    "T = {period}, k = {k}, t = {below}"
                );
            }
        }
    }

    #[test]
    fn phase_is_right_continuous_at_switching_instants() {
        let s = Schedule::List {
            period: 0.1,
            widths: vec![0.07, 0.03],
        };
        assert_eq!(s.phase_at(0.0), (0, true));
        assert_eq!(s.phase_at(s.on_end(0)), (0, false));
        assert_eq!(s.phase_at(s.period_start(1)), (1, true));
        assert_eq!(s.phase_at(s.on_end(1)), (1, false));
        assert_eq!(s.phase_at(s.period_start(37)), (37, true));
        let just_before = s.period_start(37) - 1e-12;
        assert_eq!(s.phase_at(just_before), (36, false));
    }

    /// Where t/T rounds below k at t = kT (4.3/0.1 = 42.99…), the period
    /// index is still k.
    #[test]
    fn the_period_index_survives_rounding_in_the_division() {
        let s = Schedule::Periodic {
            period: 0.1,
            width: 0.07,
        };
        let t = s.period_start(43);
        assert!(((t / 0.1).floor() as u64) < 43, "the case rounds down");
        assert_eq!(s.phase_at(t), (43, true));
        assert_eq!(s.phase_at(t + 0.08), (43, false));
    }

    #[test]
    fn width_range_and_kind_name_per_kind() {
        let periodic = Schedule::Periodic {
            period: 0.1,
            width: 0.07,
        };
        let list = Schedule::List {
            period: 0.1,
            widths: vec![0.05, 0.02, 0.08],
        };
        let random = Schedule::Random {
            period: 0.1,
            min: 0.03,
            max: 0.06,
            seed: 1,
        };
        assert_eq!(periodic.width_range(), (0.07, 0.07));
        assert_eq!(list.width_range(), (0.02, 0.08));
        assert_eq!(random.width_range(), (0.03, 0.06));
        let names = [&periodic, &list, &random].map(Schedule::kind_name);
        assert_eq!(names, ["periodic", "list", "random"]);
    }

    /// The impulsive limit: widths 0, on-windows empty (never on, not even
    /// at kT), the period index exact as for the other kinds.
    #[test]
    fn the_impulsive_limit_has_empty_on_windows() {
        let s = Schedule::Impulsive { period: 0.1 };
        assert!(s.is_impulsive());
        assert!(!Schedule::Periodic {
            period: 0.1,
            width: 0.05
        }
        .is_impulsive());
        assert_eq!(s.kind_name(), "impulsive");
        assert_eq!(s.width(3), 0.0);
        assert_eq!(s.width_range(), (0.0, 0.0));
        assert_eq!(s.on_end(43), s.period_start(43));
        assert_eq!(s.phase_at(0.0), (0, false));
        assert_eq!(s.phase_at(s.period_start(43)), (43, false));
        assert_eq!(s.phase_at(s.period_start(43) - 1e-12), (42, false));
    }
}
