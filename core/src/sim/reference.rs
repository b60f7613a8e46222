//! Reference trajectories P(t) with exact first derivatives.
//!
//! Every trajectory knows its position and velocity in closed form, and the
//! bound `v_max` of the paper's assumption (§2.1): `|ẋ_P| ≤ v_max` and
//! `|ẏ_P| ≤ v_max` for all t, computed exactly from the parameters.

use glam::DVec2;

/// A reference trajectory for the tracked point P.
///
/// ```
/// use intertrack_core::sim::Reference;
/// let p = Reference::PaperCircle;
/// assert_eq!(p.position(0.0).x, 0.0);
/// assert!((p.v_max() - 0.1).abs() < 1e-15);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// The paper's example, P(t) = (0.1 − 0.1 cos t, 0.1 sin t), evaluated by
    /// exactly that formula.
    PaperCircle,
    /// A circle: P(t) = c + r (cos(ωt + φ), sin(ωt + φ)).
    Circle {
        /// Centre c (m).
        center: DVec2,
        /// Radius r (m), > 0.
        radius: f64,
        /// Angular rate ω (rad/s); its sign sets the direction.
        rate: f64,
        /// Phase φ (rad) at t = 0.
        phase: f64,
    },
    /// A straight line at constant velocity: P(t) = p0 + v t.
    Line {
        /// Position at t = 0 (m).
        start: DVec2,
        /// Constant velocity (m/s); zero gives a fixed target.
        velocity: DVec2,
    },
    /// A figure-eight (lemniscate of Gerono), s = ωt + φ:
    /// P(t) = c + (a sin s, (b/2) sin 2s).
    FigureEight {
        /// Centre c (m).
        center: DVec2,
        /// Half-width a (m), > 0.
        half_width: f64,
        /// Height scale b (m), > 0: the lobes reach y = c.y ± b/2.
        height: f64,
        /// Rate ω (rad/s).
        rate: f64,
        /// Phase φ (rad).
        phase: f64,
    },
}

impl Reference {
    /// Position of P at time `t`.
    pub fn position(&self, t: f64) -> DVec2 {
        match *self {
            Reference::PaperCircle => DVec2::new(0.1 - 0.1 * t.cos(), 0.1 * t.sin()),
            Reference::Circle {
                center,
                radius,
                rate,
                phase,
            } => {
                let (s, c) = (rate * t + phase).sin_cos();
                center + DVec2::new(c, s) * radius
            }
            Reference::Line { start, velocity } => start + velocity * t,
            Reference::FigureEight {
                center,
                half_width,
                height,
                rate,
                phase,
            } => {
                let s = rate * t + phase;
                center + DVec2::new(half_width * s.sin(), 0.5 * height * (2.0 * s).sin())
            }
        }
    }

    /// [`Self::position`] and [`Self::velocity`] at `t` together. Both are
    /// inlined here, so the compiler shares their sines and cosines (a 16×16
    /// atlas under callgrind: 0.3 % more instructions than a hand-shared
    /// copy of the formulas), and the values are theirs, bit for bit.
    #[inline]
    pub fn position_velocity(&self, t: f64) -> (DVec2, DVec2) {
        (self.position(t), self.velocity(t))
    }

    /// Velocity (ẋ_P, ẏ_P) at time `t`, the exact derivative of [`Self::position`].
    pub fn velocity(&self, t: f64) -> DVec2 {
        match *self {
            Reference::PaperCircle => DVec2::new(0.1 * t.sin(), 0.1 * t.cos()),
            Reference::Circle {
                radius,
                rate,
                phase,
                ..
            } => {
                let (s, c) = (rate * t + phase).sin_cos();
                DVec2::new(-s, c) * (radius * rate)
            }
            Reference::Line { velocity, .. } => velocity,
            Reference::FigureEight {
                half_width,
                height,
                rate,
                phase,
                ..
            } => {
                let s = rate * t + phase;
                DVec2::new(half_width * rate * s.cos(), height * rate * (2.0 * s).cos())
            }
        }
    }

    /// The bound v_max = sup_t max(|ẋ_P(t)|, |ẏ_P(t)|) of the paper's assumption.
    ///
    /// Exact for every kind: the suprema are attained (or approached) by the
    /// sine and cosine factors reaching ±1.
    pub fn v_max(&self) -> f64 {
        match *self {
            Reference::PaperCircle => 0.1,
            Reference::Circle { radius, rate, .. } => (radius * rate).abs(),
            Reference::Line { velocity, .. } => velocity.x.abs().max(velocity.y.abs()),
            Reference::FigureEight {
                half_width,
                height,
                rate,
                ..
            } => half_width.max(height).abs() * rate.abs(),
        }
    }

    /// A bound on the acceleration, sup_t |P̈(t)|: exact for the circles and
    /// the line, ω²·√(a² + 4b²) for the figure-eight (whose ẍ and ÿ do not
    /// peak together).
    pub fn a_max(&self) -> f64 {
        match *self {
            Reference::PaperCircle => 0.1,
            Reference::Circle { radius, rate, .. } => (radius * rate * rate).abs(),
            Reference::Line { .. } => 0.0,
            Reference::FigureEight {
                half_width,
                height,
                rate,
                ..
            } => rate * rate * half_width.hypot(2.0 * height),
        }
    }

    /// Each coordinate of P is a harmonic oscillator, P̈ = −w∘(P − c)
    /// componentwise: the centre c and the squared rates w = (ωx², ωy²)
    /// ((0, 0) for the line, whose centre is then immaterial). Every
    /// derivative of P follows from P and Ṗ: P⁽²ʲ⁾ = (−w)ʲ∘(P − c),
    /// P⁽²ʲ⁺¹⁾ = (−w)ʲ∘Ṗ.
    pub fn oscillator(&self) -> (DVec2, DVec2) {
        match *self {
            Reference::PaperCircle => (DVec2::new(0.1, 0.0), DVec2::ONE),
            Reference::Circle { center, rate, .. } => (center, DVec2::splat(rate * rate)),
            Reference::Line { start, .. } => (start, DVec2::ZERO),
            Reference::FigureEight { center, rate, .. } => {
                (center, DVec2::new(rate * rate, 4.0 * rate * rate))
            }
        }
    }

    /// The period of the motion in seconds, if it is periodic (`None` for a line).
    pub fn period(&self) -> Option<f64> {
        match *self {
            Reference::PaperCircle => Some(std::f64::consts::TAU),
            Reference::Circle { rate, .. } | Reference::FigureEight { rate, .. } => {
                (rate != 0.0).then(|| std::f64::consts::TAU / rate.abs())
            }
            Reference::Line { .. } => None,
        }
    }

    /// Samples the curve for drawing: `n` points over `[t0, t1]`, or over one
    /// full period when the motion is periodic and shorter than the span.
    pub fn path(&self, t0: f64, t1: f64, n: usize) -> Vec<DVec2> {
        let span = match self.period() {
            Some(p) => (t1 - t0).min(p),
            None => t1 - t0,
        };
        let n = n.max(2);
        (0..n)
            .map(|i| self.position(t0 + span * i as f64 / (n - 1) as f64))
            .collect()
    }

    /// A short, human-readable name of the kind.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Reference::PaperCircle => "paper",
            Reference::Circle { .. } => "circle",
            Reference::Line { .. } => "line",
            Reference::FigureEight { .. } => "figure-eight",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> Vec<Reference> {
        vec![
            Reference::PaperCircle,
            Reference::Circle {
                center: DVec2::new(0.3, -0.2),
                radius: 0.5,
                rate: -0.7,
                phase: 0.4,
            },
            Reference::Line {
                start: DVec2::new(1.0, 2.0),
                velocity: DVec2::new(0.05, -0.08),
            },
            Reference::FigureEight {
                center: DVec2::new(0.0, 0.1),
                half_width: 0.6,
                height: 0.8,
                rate: 0.5,
                phase: 0.3,
            },
        ]
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        for r in all() {
            for i in 0..50 {
                let t = 0.37 * i as f64;
                let h = 1e-5;
                let fd = (r.position(t + h) - r.position(t - h)) * (0.5 / h);
                let v = r.velocity(t);
                assert!((fd - v).length() < 1e-9, "{r:?} at t={t}: {fd:?} vs {v:?}");
            }
        }
    }

    /// P̈ = −w∘(P − c) (by central differences of the velocity).
    #[test]
    fn the_oscillator_gives_the_acceleration() {
        for r in all() {
            let (c, w) = r.oscillator();
            for i in 0..50 {
                let t = 0.37 * i as f64;
                let h = 1e-5;
                let fd = (r.velocity(t + h) - r.velocity(t - h)) * (0.5 / h);
                let a = -w * (r.position(t) - c);
                assert!((fd - a).length() < 1e-9, "{r:?} at t={t}: {fd:?} vs {a:?}");
            }
        }
    }

    #[test]
    fn position_velocity_is_both_bit_for_bit() {
        for r in all() {
            for i in 0..50 {
                let t = 0.37 * i as f64 - 3.0;
                assert_eq!(
                    r.position_velocity(t),
                    (r.position(t), r.velocity(t)),
                    "{r:?}"
                );
            }
        }
    }

    #[test]
    fn v_max_bounds_and_is_attained() {
        for r in all() {
            let mut seen: f64 = 0.0;
            for i in 0..200_000 {
                let v = r.velocity(i as f64 * 1e-4 * r.period().unwrap_or(1.0));
                seen = seen.max(v.x.abs()).max(v.y.abs());
            }
            assert!(seen <= r.v_max() * (1.0 + 1e-12), "{r:?}");
            assert!(seen >= r.v_max() * (1.0 - 1e-6), "{r:?}: {seen}");
        }
    }

    /// a_max bounds |P̈| (by central differences of the velocity over a
    /// period) and is attained by the circles and the line; the figure-
    /// eight's bound is within 5 % of its supremum for these sizes.
    #[test]
    fn a_max_bounds_the_acceleration() {
        for r in all() {
            let span = r.period().unwrap_or(1.0);
            let h = 1e-5 * span;
            let mut seen: f64 = 0.0;
            for i in 0..20_000 {
                let t = i as f64 * 5e-5 * span;
                let a = (r.velocity(t + h) - r.velocity(t - h)) * (0.5 / h);
                seen = seen.max(a.length());
            }
            assert!(seen <= r.a_max() * (1.0 + 1e-6) + 1e-12, "{r:?}: {seen}");
            let slack = if matches!(r, Reference::FigureEight { .. }) {
                1.05
            } else {
                1.0 + 1e-6
            };
            assert!(r.a_max() <= seen * slack + 1e-12, "{r:?}: {seen}");
        }
    }

    #[test]
    fn paper_circle_matches_general_circle() {
        let general = Reference::Circle {
            center: DVec2::new(0.1, 0.0),
            radius: 0.1,
            rate: -1.0,
            phase: std::f64::consts::PI,
        };
        for i in 0..100 {
            let t = 0.21 * i as f64;
            let d = Reference::PaperCircle.position(t) - general.position(t);
            assert!(d.length() < 1e-15);
        }
    }

    /// The motion repeats after its period, and not after half of it; a
    /// line and a circle at rate 0 have none.
    #[test]
    fn the_period_is_when_the_motion_repeats() {
        for r in all() {
            match r.period() {
                None => assert!(matches!(r, Reference::Line { .. })),
                Some(p) => {
                    assert!(p > 0.0, "{r:?}");
                    for t in [0.0, 0.8, 2.9] {
                        let back = r.position(t + p) - r.position(t);
                        assert!(back.length() < 1e-12, "{r:?}: {back:?}");
                        // Half a period on is elsewhere on every closed curve here.
                        let half = r.position(t + 0.5 * p) - r.position(t);
                        assert!(half.length() > 1e-3, "{r:?}: {half:?}");
                    }
                }
            }
        }
        assert_eq!(Reference::PaperCircle.period(), Some(std::f64::consts::TAU));
        let still = Reference::Circle {
            center: DVec2::ZERO,
            radius: 1.0,
            rate: 0.0,
            phase: 0.0,
        };
        assert_eq!(still.period(), None);
    }

    /// `path` samples n points evenly from t0, over the span or one period.
    #[test]
    fn path_samples_the_span_or_one_period_evenly() {
        for r in all() {
            let (t0, t1): (f64, f64) = (0.5, 2.5);
            let span = r.period().map_or(t1 - t0, |p| (t1 - t0).min(p));
            let path = r.path(t0, t1, 5);
            assert_eq!(path.len(), 5);
            for (i, q) in path.iter().enumerate() {
                let want = r.position(t0 + span * i as f64 / 4.0);
                assert!((*q - want).length() < 1e-15, "{r:?} point {i}");
            }
            // Over a long span a periodic curve is drawn once round.
            if let Some(p) = r.period() {
                let long = r.path(t0, t0 + 10.0 * p, 3);
                assert!((long[2] - r.position(t0 + p)).length() < 1e-15, "{r:?}");
            }
            assert_eq!(r.path(t0, t1, 0).len(), 2);
        }
    }

    /// The names are the scenario file's `reference.kind` values.
    #[test]
    fn kind_names_are_the_scenario_kinds() {
        let names: Vec<&str> = all().iter().map(Reference::kind_name).collect();
        assert_eq!(names, ["paper", "circle", "line", "figure-eight"]);
    }
}
