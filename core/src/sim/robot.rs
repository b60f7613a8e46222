//! The real-robot layer: actuator limits and gains, an unknown disturbance,
//! and the settings of a sampled-data (digital) controller.
//!
//! All of it is optional on a [`Problem`](super::Problem): without it the
//! closed loop is the paper's ideal one.
//!
//! Saturation is written twice on purpose: [`Actuators::saturate`] applies the
//! limits to a command, and [`Actuators::pattern_of`] /
//! [`Actuators::saturate_with`] split that into *which* limits bite (a
//! [`SatPattern`], constant between located events in continuous time) and
//! the smooth map that a fixed pattern gives, so that the integrator never
//! steps across a kink of the field. `saturate_with(pattern_of(u), u)` is
//! `saturate(u)` exactly.

use glam::DVec2;

use super::model::Input;
use super::splitmix::splitmix64;

/// How a command beyond the limits is brought inside them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Saturation {
    /// v to ±v_limit, then ω to ±omega_limit, then each wheel speed to
    /// ±wheel_limit (converted back to v, ω).
    Clip,
    /// One factor s ≤ 1 on (v, ω) that satisfies every limit: keeps the
    /// command's curvature.
    Scale,
}

impl Saturation {
    /// The name used in scenario files: `clip` or `scale`.
    pub fn as_str(self) -> &'static str {
        match self {
            Saturation::Clip => "clip",
            Saturation::Scale => "scale",
        }
    }
}

/// A differential drive: wheel speeds (v ± ω·track/2)/radius, each limited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wheels {
    /// Wheel radius (m), > 0.
    pub radius: f64,
    /// Distance between the wheels (m), > 0.
    pub track: f64,
    /// |wheel speed| ≤ limit (rad/s), > 0.
    pub limit: f64,
}

impl Wheels {
    /// (left, right) wheel speeds (rad/s) of the input `u`.
    pub fn speeds(&self, u: Input) -> (f64, f64) {
        let half = 0.5 * u.omega * self.track;
        ((u.v - half) / self.radius, (u.v + half) / self.radius)
    }

    /// The input of wheel speeds (left, right).
    pub fn input(&self, left: f64, right: f64) -> Input {
        Input {
            v: 0.5 * self.radius * (left + right),
            omega: self.radius * (right - left) / self.track,
        }
    }
}

/// Actuator limits and gains. A limit that is `None` does not apply.
#[derive(Clone, Debug, PartialEq)]
pub struct Actuators {
    /// |v| ≤ v_limit (m/s).
    pub v_limit: Option<f64>,
    /// |ω| ≤ omega_limit (rad/s).
    pub omega_limit: Option<f64>,
    /// Wheel-speed limits of a differential drive.
    pub wheels: Option<Wheels>,
    /// Clip or scale.
    pub saturation: Saturation,
    /// The robot executes v_gain·v (model mismatch, e.g. a wheel radius off).
    pub v_gain: f64,
    /// The robot executes omega_gain·ω.
    pub omega_gain: f64,
}

impl Default for Actuators {
    /// No limits, unit gains: the ideal robot.
    fn default() -> Self {
        Actuators {
            v_limit: None,
            omega_limit: None,
            wheels: None,
            saturation: Saturation::Clip,
            v_gain: 1.0,
            omega_gain: 1.0,
        }
    }
}

/// Which limits bite, for one command. Each entry is −1 (held at the lower
/// bound), 0 (free) or +1 (held at the upper bound); for `Scale` the entry
/// of the one binding factor is its sign and all others are 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct SatPattern {
    /// [v, ω, left wheel, right wheel].
    pub held: [i8; 4],
}

impl SatPattern {
    /// No limit bites.
    pub const FREE: SatPattern = SatPattern { held: [0; 4] };

    /// Whether any limit bites.
    pub fn biting(self) -> bool {
        self.held != [0; 4]
    }
}

/// Number of saturation event functions of one command.
pub const SAT_EVENT_FNS: usize = 4;

impl Actuators {
    /// Whether any limit is set (else [`Actuators::saturate`] is the identity).
    pub fn has_limits(&self) -> bool {
        self.v_limit.is_some() || self.omega_limit.is_some() || self.wheels.is_some()
    }

    /// The limits applied to a command (no gains).
    pub fn saturate(&self, u: Input) -> Input {
        self.saturate_with(self.pattern_of(u), u)
    }

    /// The input the robot executes for command `u`: gains·sat(u).
    pub fn execute(&self, u: Input) -> Input {
        self.apply_gains(self.saturate(u))
    }

    /// (v_gain·v, omega_gain·ω).
    pub fn apply_gains(&self, u: Input) -> Input {
        Input {
            v: self.v_gain * u.v,
            omega: self.omega_gain * u.omega,
        }
    }

    /// The limits that bite for command `u`.
    pub fn pattern_of(&self, u: Input) -> SatPattern {
        let mut held = [0i8; 4];
        let side = |x: f64, lim: f64| -> i8 {
            if x > lim {
                1
            } else if x < -lim {
                -1
            } else {
                0
            }
        };
        match self.saturation {
            Saturation::Clip => {
                let mut c = u;
                if let Some(l) = self.v_limit {
                    held[0] = side(u.v, l);
                    c.v = clamp_held(u.v, l, held[0]);
                }
                if let Some(l) = self.omega_limit {
                    held[1] = side(u.omega, l);
                    c.omega = clamp_held(u.omega, l, held[1]);
                }
                if let Some(w) = self.wheels {
                    let (left, right) = w.speeds(c);
                    held[2] = side(left, w.limit);
                    held[3] = side(right, w.limit);
                }
            }
            Saturation::Scale => {
                // The largest ratio |x|/limit above 1 binds.
                let mut best = (1.0, None);
                for (i, x, lim) in self.scale_terms(u) {
                    let q = x.abs() / lim;
                    if q > best.0 {
                        best = (q, Some((i, x)));
                    }
                }
                if let Some((i, x)) = best.1 {
                    held[i] = if x > 0.0 { 1 } else { -1 };
                }
            }
        }
        SatPattern { held }
    }

    /// The quantities a scale factor is taken over: (index, value, limit).
    fn scale_terms(&self, u: Input) -> impl Iterator<Item = (usize, f64, f64)> {
        let (left, right) = self.wheels.map_or((0.0, 0.0), |w| w.speeds(u));
        let wl = self.wheels.map(|w| w.limit);
        [
            (0, u.v, self.v_limit),
            (1, u.omega, self.omega_limit),
            (2, left, wl),
            (3, right, wl),
        ]
        .into_iter()
        .filter_map(|(i, x, l)| l.map(|l| (i, x, l)))
    }

    /// The smooth map of a fixed pattern: the bounds in `pattern` are held
    /// whatever `u` is (the field of one saturation regime).
    pub fn saturate_with(&self, pattern: SatPattern, u: Input) -> Input {
        if !pattern.biting() {
            return u;
        }
        let h = pattern.held;
        match self.saturation {
            Saturation::Clip => {
                let mut c = u;
                if let Some(l) = self.v_limit {
                    c.v = clamp_held(u.v, l, h[0]);
                }
                if let Some(l) = self.omega_limit {
                    c.omega = clamp_held(u.omega, l, h[1]);
                }
                if let Some(w) = self.wheels {
                    if h[2] != 0 || h[3] != 0 {
                        let (left, right) = w.speeds(c);
                        c = w.input(
                            clamp_held(left, w.limit, h[2]),
                            clamp_held(right, w.limit, h[3]),
                        );
                    }
                }
                c
            }
            Saturation::Scale => {
                let Some(i) = h.iter().position(|&s| s != 0) else {
                    return u;
                };
                let (x, lim) = self.term(i, u);
                // s = limit/|x| with the sign of x held.
                let s = lim / (f64::from(h[i]) * x);
                Input {
                    v: s * u.v,
                    omega: s * u.omega,
                }
            }
        }
    }

    /// Term i of the scale factor: (value, limit).
    fn term(&self, i: usize, u: Input) -> (f64, f64) {
        let inf = f64::INFINITY;
        match i {
            0 => (u.v, self.v_limit.unwrap_or(inf)),
            1 => (u.omega, self.omega_limit.unwrap_or(inf)),
            _ => match self.wheels {
                Some(w) => {
                    let (left, right) = w.speeds(u);
                    (if i == 2 { left } else { right }, w.limit)
                }
                None => (0.0, inf),
            },
        }
    }

    /// Event functions of a pattern for command `u`: entry i becomes > 0
    /// where the pattern stops describing the saturation of `u` (a limit
    /// starts or stops biting, or another factor takes over). Entries that
    /// do not apply are −1.
    pub fn pattern_events(&self, pattern: SatPattern, u: Input) -> [f64; SAT_EVENT_FNS] {
        let mut out = [-1.0; SAT_EVENT_FNS];
        let h = pattern.held;
        // Held: fires when the value comes back inside; free: when it leaves.
        let margin = |x: f64, lim: f64, held: i8| -> f64 {
            match held {
                0 => x.abs() - lim,
                s => lim - f64::from(s) * x,
            }
        };
        match self.saturation {
            Saturation::Clip => {
                let mut c = u;
                if let Some(l) = self.v_limit {
                    out[0] = margin(u.v, l, h[0]) / l;
                    c.v = clamp_held(u.v, l, h[0]);
                }
                if let Some(l) = self.omega_limit {
                    out[1] = margin(u.omega, l, h[1]) / l;
                    c.omega = clamp_held(u.omega, l, h[1]);
                }
                if let Some(w) = self.wheels {
                    let (left, right) = w.speeds(c);
                    out[2] = margin(left, w.limit, h[2]) / w.limit;
                    out[3] = margin(right, w.limit, h[3]) / w.limit;
                }
            }
            Saturation::Scale => {
                // q of the binding factor (1 when none binds), held sign.
                let q_bind = match h.iter().position(|&s| s != 0) {
                    Some(i) => {
                        let (x, lim) = self.term(i, u);
                        f64::from(h[i]) * x / lim
                    }
                    None => 1.0,
                };
                let binding = h.iter().position(|&s| s != 0);
                for (i, x, lim) in self.scale_terms(u) {
                    out[i] = if Some(i) == binding {
                        // Fires when the binding factor drops below 1.
                        1.0 - q_bind
                    } else {
                        x.abs() / lim - q_bind
                    };
                }
            }
        }
        out
    }

    /// The pattern after event function `index` fired for command `u`.
    pub fn flip(&self, pattern: SatPattern, index: usize, u: Input) -> SatPattern {
        let mut held = pattern.held;
        match self.saturation {
            Saturation::Clip => {
                if held[index] != 0 {
                    held[index] = 0;
                } else {
                    let x = match index {
                        0 => u.v,
                        1 => u.omega,
                        _ => {
                            let mut c = u;
                            if let Some(l) = self.v_limit {
                                c.v = clamp_held(u.v, l, held[0]);
                            }
                            if let Some(l) = self.omega_limit {
                                c.omega = clamp_held(u.omega, l, held[1]);
                            }
                            let (left, right) = self.wheels.map_or((0.0, 0.0), |w| w.speeds(c));
                            if index == 2 {
                                left
                            } else {
                                right
                            }
                        }
                    };
                    held[index] = if x >= 0.0 { 1 } else { -1 };
                }
            }
            Saturation::Scale => {
                let binding = held.iter().position(|&s| s != 0);
                held = [0; 4];
                if binding != Some(index) {
                    let (x, _) = self.term(index, u);
                    held[index] = if x >= 0.0 { 1 } else { -1 };
                }
            }
        }
        SatPattern { held }
    }
}

/// x held at +lim (held = 1), −lim (held = −1), or left free (0).
fn clamp_held(x: f64, lim: f64, held: i8) -> f64 {
    match held {
        0 => x,
        s => f64::from(s) * lim,
    }
}

/// An unknown disturbance (the paper's future work): the world-frame drift
/// ẋM += vx + vx_amp·sin(2πft), ẏM += vy + vy_amp·sin(2πft), θ̇ += omega.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Disturbance {
    /// Constant x drift (m/s).
    pub vx: f64,
    /// Constant y drift (m/s).
    pub vy: f64,
    /// Constant extra turn rate (rad/s).
    pub omega: f64,
    /// Amplitude of the sinusoidal x drift (m/s).
    pub vx_amp: f64,
    /// Amplitude of the sinusoidal y drift (m/s).
    pub vy_amp: f64,
    /// Frequency of the sinusoidal drift (Hz).
    pub frequency: f64,
}

impl Disturbance {
    /// Whether it changes nothing.
    pub fn is_zero(&self) -> bool {
        self.vx == 0.0
            && self.vy == 0.0
            && self.omega == 0.0
            && self.vx_amp == 0.0
            && self.vy_amp == 0.0
    }

    /// The world-frame drift velocity of M at t (m/s).
    pub fn drift_in_world(&self, t: f64) -> DVec2 {
        let s = if self.frequency == 0.0 {
            0.0
        } else {
            (std::f64::consts::TAU * self.frequency * t).sin()
        };
        DVec2::new(self.vx + self.vx_amp * s, self.vy + self.vy_amp * s)
    }

    /// ∫_{t0}^{t1} of the drift velocity: the displacement of M it causes.
    pub fn displacement_in_world(&self, t0: f64, t1: f64) -> DVec2 {
        let h = t1 - t0;
        let s = if self.frequency == 0.0 {
            0.0
        } else {
            // ∫ sin(ct) = (cos ct0 − cos ct1)/c = 2 sin(c(t0+t1)/2) sin(ch/2)/c.
            let c = std::f64::consts::TAU * self.frequency;
            2.0 * (0.5 * c * (t0 + t1)).sin() * (0.5 * c * h).sin() / c
        };
        DVec2::new(self.vx * h + self.vx_amp * s, self.vy * h + self.vy_amp * s)
    }
}

/// When a digital controller sends a new command to the actuators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trigger {
    /// At every sample instant (scenario value `periodic`, the default).
    Periodic,
    /// Relative-threshold event triggering (`event`): the command computed
    /// at the last update t_k is held, and a new one is sent at the first
    /// t ≥ t_k + `min_interval` where |ẽ(t) − ẽ(t_k)| ≥ σ|ẽ(t)| + ε.
    Event {
        /// σ ∈ [0, 1).
        sigma: f64,
        /// ε ≥ 0 (m).
        epsilon: f64,
        /// The least time between two updates (s), ≥ 0.
        min_interval: f64,
    },
}

/// A sampled-data controller: samples t_j = j·Ts, a delay τ between a
/// sample and its actuation, and Gaussian noise on the measured pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Digital {
    /// Ts > 0 (s); 0 only with [`Trigger::Event`], for a controller that
    /// samples nothing and watches the trigger condition continuously (see
    /// [`Digital::is_sampled`]).
    pub sample_period: f64,
    /// τ ≥ 0 (s), at most 100·Ts: command j acts on [t_j + τ, t_{j+1} + τ).
    pub delay: f64,
    /// σ of the measured x and y of M (m).
    pub noise_position: f64,
    /// σ of the measured θ (rad).
    pub noise_heading: f64,
    /// Seed of the noise: the same seed gives the same noise everywhere.
    pub seed: u64,
    /// When a command is sent: every sample, or on events.
    pub trigger: Trigger,
}

impl Digital {
    /// The sample instant t_j = j·Ts (a product, never accumulated).
    pub fn sample_time(&self, j: u64) -> f64 {
        j as f64 * self.sample_period
    }

    /// Whether the controller looks only at the sample instants j·Ts: always
    /// for periodic sampling and periodic event-triggered control, never for
    /// continuous event triggering (`sample_period` 0), where the trigger
    /// instants are found on the exact arc.
    pub fn is_sampled(&self) -> bool {
        self.sample_period > 0.0
    }

    /// The measurement noise (δx, δy, δθ) of sample j: standard Gaussians
    /// (Box–Muller on a counter-based SplitMix64 keyed by (seed, j)) times
    /// the σs. Deterministic and independent of evaluation order.
    pub fn noise(&self, j: u64) -> (f64, f64, f64) {
        if self.noise_position == 0.0 && self.noise_heading == 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let key = splitmix64(self.seed ^ splitmix64(j ^ 0xD1B5_4A32_D192_ED03));
        let u = |i: u64| -> f64 {
            // 53 bits in (0, 1]: never 0, so ln is finite.
            ((splitmix64(key.wrapping_add(i)) >> 11) + 1) as f64 / (1u64 << 53) as f64
        };
        let (u1, u2, u3, u4) = (u(0), u(1), u(2), u(3));
        let r1 = (-2.0 * u1.ln()).sqrt();
        let r2 = (-2.0 * u3.ln()).sqrt();
        let tau = std::f64::consts::TAU;
        let (s1, c1) = (tau * u2).sin_cos();
        let (_, c2) = (tau * u4).sin_cos();
        (
            self.noise_position * r1 * c1,
            self.noise_position * r1 * s1,
            self.noise_heading * r2 * c2,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grits(saturation: Saturation) -> Actuators {
        Actuators {
            v_limit: Some(0.2),
            omega_limit: Some(3.64),
            wheels: Some(Wheels {
                radius: 0.016,
                track: 0.105,
                limit: 12.5,
            }),
            saturation,
            v_gain: 1.0,
            omega_gain: 1.0,
        }
    }

    #[test]
    fn within_limits_is_the_identity() {
        for s in [Saturation::Clip, Saturation::Scale] {
            let u = Input {
                v: 0.05,
                omega: 0.3,
            };
            assert_eq!(grits(s).saturate(u), u);
            assert_eq!(grits(s).pattern_of(u), SatPattern::FREE);
        }
    }

    #[test]
    fn clip_and_scale_respect_every_limit_and_pattern_maps_agree() {
        for s in [Saturation::Clip, Saturation::Scale] {
            let a = grits(s);
            let w = a.wheels.unwrap();
            for (v, omega) in [
                (0.6, 1.9),
                (-0.6, 1.9),
                (0.1, -8.0),
                (0.19, 3.0),
                (0.0, 5.0),
            ] {
                let u = Input { v, omega };
                let c = a.saturate(u);
                let (l, r) = w.speeds(c);
                assert!(c.v.abs() <= 0.2 + 1e-15, "{s:?} {u:?} -> {c:?}");
                assert!(c.omega.abs() <= 3.64 + 1e-15, "{s:?} {u:?} -> {c:?}");
                assert!(l.abs() <= 12.5 + 1e-12 && r.abs() <= 12.5 + 1e-12);
                let p = a.pattern_of(u);
                assert!(p.biting());
                // The pattern's event functions are all ≤ 0 at its own point.
                for e in a.pattern_events(p, u) {
                    assert!(e <= 1e-15, "{s:?} {u:?}: {e}");
                }
                if s == Saturation::Scale {
                    // Same curvature.
                    assert!((c.omega * u.v - c.v * u.omega).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn noise_is_seeded_and_standard() {
        let d = Digital {
            sample_period: 0.033,
            delay: 0.0,
            noise_position: 1.0,
            noise_heading: 1.0,
            seed: 3,
            trigger: crate::sim::Trigger::Periodic,
        };
        let xs: Vec<(f64, f64, f64)> = (0..20000).map(|j| d.noise(j)).collect();
        assert_eq!(xs[17], d.noise(17));
        for pick in [0, 1, 2] {
            let v: Vec<f64> = xs.iter().map(|n| [n.0, n.1, n.2][pick]).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / v.len() as f64;
            assert!(mean.abs() < 0.03, "mean {mean}");
            assert!((var - 1.0).abs() < 0.04, "var {var}");
        }
        let other = Digital { seed: 4, ..d };
        assert_ne!(other.noise(17), d.noise(17));
    }

    #[test]
    fn sinusoidal_displacement_is_the_integral() {
        let d = Disturbance {
            vx: 0.01,
            vy: -0.02,
            omega: 0.0,
            vx_amp: 0.03,
            vy_amp: 0.04,
            frequency: 0.7,
        };
        let (t0, t1) = (0.3, 1.9);
        let n = 20000;
        let h = (t1 - t0) / n as f64;
        let mut acc = DVec2::ZERO;
        for i in 0..n {
            // Midpoint rule.
            acc += d.drift_in_world(t0 + (i as f64 + 0.5) * h) * h;
        }
        assert!((acc - d.displacement_in_world(t0, t1)).length() < 1e-9);
    }

    /// An event on a free limit holds it at the side the value left by; an
    /// event on a held one frees it. Under scale, one factor binds at a time.
    #[test]
    fn flip_holds_a_limit_at_the_side_it_left_by_and_frees_a_held_one() {
        let u = Input {
            v: -0.6,
            omega: -8.0,
        };
        let held = |h: [i8; 4]| SatPattern { held: h };
        let clip = grits(Saturation::Clip);
        assert_eq!(clip.flip(SatPattern::FREE, 0, u), held([-1, 0, 0, 0]));
        assert_eq!(clip.flip(SatPattern::FREE, 1, u), held([0, -1, 0, 0]));
        assert_eq!(clip.flip(held([-1, 0, 0, 0]), 0, u), SatPattern::FREE);
        // With ω held at −3.64 and v = 0.05 free, the wheels turn opposite
        // ways: each wheel's event holds it at its own side.
        let turning = Input {
            v: 0.05,
            omega: -8.0,
        };
        let (left, right) = clip.wheels.unwrap().speeds(Input {
            v: 0.05,
            omega: -3.64,
        });
        assert!(left > 0.0 && right < 0.0, "{left} {right}");
        let omega_held = held([0, -1, 0, 0]);
        assert_eq!(clip.flip(omega_held, 2, turning), held([0, -1, 1, 0]));
        assert_eq!(clip.flip(omega_held, 3, turning), held([0, -1, 0, -1]));
        let scale = grits(Saturation::Scale);
        assert_eq!(scale.flip(SatPattern::FREE, 1, u), held([0, -1, 0, 0]));
        assert_eq!(scale.flip(held([0, -1, 0, 0]), 1, u), SatPattern::FREE);
        assert_eq!(scale.flip(held([0, -1, 0, 0]), 0, u), held([-1, 0, 0, 0]));
        let positive = Input { v: 0.6, omega: 8.0 };
        assert_eq!(
            scale.flip(SatPattern::FREE, 0, positive),
            held([1, 0, 0, 0])
        );
    }

    /// A disturbance is zero only when every drift and turn term is; the
    /// frequency alone changes nothing.
    #[test]
    fn a_disturbance_is_zero_only_when_every_term_is() {
        let zero = Disturbance {
            vx: 0.0,
            vy: 0.0,
            omega: 0.0,
            vx_amp: 0.0,
            vy_amp: 0.0,
            frequency: 2.0,
        };
        assert!(zero.is_zero());
        for i in 0..5 {
            let mut w = zero;
            *[
                &mut w.vx,
                &mut w.vy,
                &mut w.omega,
                &mut w.vx_amp,
                &mut w.vy_amp,
            ][i] = 0.1;
            assert!(!w.is_zero(), "{w:?}");
        }
    }

    /// Either σ alone makes noise, on its own components only.
    #[test]
    fn each_noise_sigma_acts_alone() {
        let digital = |noise_position: f64, noise_heading: f64| Digital {
            sample_period: 0.03,
            delay: 0.0,
            noise_position,
            noise_heading,
            seed: 5,
            trigger: crate::sim::Trigger::Periodic,
        };
        let heading_only = digital(0.0, 0.02);
        let position_only = digital(0.003, 0.0);
        for j in 0..20 {
            let (x, y, th) = heading_only.noise(j);
            assert_eq!((x, y), (0.0, 0.0));
            assert!(th != 0.0, "sample {j}");
            let (x, y, th) = position_only.noise(j);
            assert!(x != 0.0 && y != 0.0, "sample {j}");
            assert_eq!(th, 0.0);
        }
        assert_eq!(digital(0.0, 0.0).noise(3), (0.0, 0.0, 0.0));
    }
}
