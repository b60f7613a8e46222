//! Limits a valid-looking scenario must also respect before it is run:
//! magnitudes whose products would overflow, and settings so stiff, or
//! steps so short, that the step budget cannot cover the horizon.
//!
//! Magnitudes: every factor of the velocity ẋ and every part of the state
//! is at most [`MAX_MAGNITUDE`] in absolute value, so that no product the
//! simulation forms can overflow: the robot (`robot.d`, `x0`, `y0`,
//! `theta0`, and the drawn `width`), the reference (`center`, `start`,
//! `radius`, `half_width`, `height`, `rate`, `velocity`, `phase`), the
//! actuators (`v_limit`,
//! `omega_limit`, `wheel_radius`, `track`, `wheel_limit`, `v_gain`,
//! `omega_gain`), the disturbance (`vx`, `vy`, `omega`, `vx_amp`, `vy_amp`,
//! `frequency`), the noise (`digital.noise_position`, `noise_heading`) and
//! the controller (`k1`, `k2`, `rho`; the gains are checked after the step
//! estimate, which refuses a stiff gain with the reason it costs).
//!
//! Forced steps ([`forced_steps`]): whatever the dynamics, the integrator
//! takes steps of at most `simulation.h_max`, and the digital loop ends an
//! arc at every sample instant, so t_end / h_max or t_end / Ts steps at
//! least; a sinusoidal drift costs the integrator a step a cycle at least
//! ([`drift_cycles`]), and a disturbance turn rate a step a revolution
//! ([`turn_revolutions`]).
//!
//! The stiffness estimate is cheap (no simulation) and deliberately a *low*
//! estimate, so that only runs that would fail anyway after a long grind are
//! refused. It follows the closed loop's time scales:
//! - inside Ωρ the error modes decay at k1 and |d|·k2 (V̇ = −k1ẽx² − |d|k2ẽy²);
//! - the heading's zero dynamics relax at up to |h_y/d| ≤ v_max/|d|;
//! - outside, the on phases apply k/Δ for Δ seconds: the decay per on phase
//!   is k, whatever Δ, and the slower mode sets how many periods it takes;
//!   each period adds its two switching instants;
//! - a far start turns the heading by about |ẽ(0)|/|d| rad while it closes.
//!
//! An explicit Runge–Kutta step is stable only for λh of order one (about
//! 3.3 for Dormand–Prince on the negative real axis; with the step-size
//! control the accepted steps measured here sit at λh ≈ 1.6–2.4), so a rate
//! λ held over a time τ costs about λτ/[`STEPS_PER_RATE_TIME`] steps or more.

use crate::sim::{Approx, ControllerKind, Problem, Reference, SimOptions};

/// λh per accepted step used by the estimate: a decay rate λ held for τ
/// seconds costs λτ / this many steps. Measured on the paper scenario over
/// t_end = 2 s: k1 = 1e4 took 12 299 steps for λτ = 2e4 (λh = 1.63),
/// k2 = 1e5 took 16 707 for |d|k2·τ = 4e4 (2.4); 3 keeps the estimate below
/// both, near the stability limit 3.3.
pub const STEPS_PER_RATE_TIME: f64 = 3.0;

/// Largest magnitude accepted for lengths (m), speeds (m/s) and rates
/// (rad/s): beyond it the squares and gain products the simulation forms
/// (V = ½|ẽ|², k/Δ·ẽ) approach overflow, and no such run could finish
/// within any step budget anyway.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// A limit a scenario breaks: the key, its value and the rule.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitError {
    /// Dotted key, e.g. `controller.k1`.
    pub key: String,
    /// The value as a string.
    pub value: String,
    /// The rule, in one line.
    pub rule: String,
}

/// What dominates the step estimate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StiffCause {
    /// k1: the ẽx mode.
    K1,
    /// |d|·k2: the ẽy mode.
    DK2,
    /// v_max/|d|: the heading's zero dynamics.
    Heading,
    /// |ẽ(0)|/|d|: the heading's turning while a far start closes.
    FarStart,
    /// The switching instants of the periods spent outside.
    Switching,
}

/// The estimated cost of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEstimate {
    /// Estimated accepted steps (a low estimate).
    pub steps: f64,
    /// The fastest rate that matters (1/s).
    pub rate: f64,
    /// The term that dominates.
    pub cause: StiffCause,
}

/// Estimates the steps the integrator needs for `problem` over the horizon
/// of `options`, without simulating.
pub fn estimate_steps(problem: &Problem, options: &SimOptions) -> StepEstimate {
    let c = &problem.controller;
    let d = problem.robot.d.abs();
    let t_end = options.t_end;
    let v_max = problem.reference.v_max();
    let e0 = problem.initial_error();

    // Each term: (steps, rate, cause).
    let k1 = (c.k1, StiffCause::K1);
    let dk2 = (d * c.k2, StiffCause::DK2);
    let gain = if k1.0 >= dk2.0 { k1 } else { dk2 };
    let heading = (v_max / d, StiffCause::Heading);

    // Periods spent outside: V̇ = −(k1/Δ)ẽx² − (|d|k2/Δ)ẽy² during on
    // phases, so a period closes ln|ẽ| by about the slower mode's gain,
    // min(k1, |d|k2) (by at most the faster one's; the slower one is the
    // estimate: the soak found a run with k1 = 0.003, |d|k2 = 3e4 that never
    // entered in 2680 periods).
    let outside = c.set.g(c.rho, e0) > 0.0;
    let periods_outside = match c.kind {
        ControllerKind::Intermittent if outside => {
            let period = problem.schedule.period();
            let slow = k1.0.min(dk2.0);
            // The box is entered no earlier than |ẽ| ≤ √2/ρ.
            let closing = (c.rho * e0.length() / std::f64::consts::SQRT_2).ln();
            (closing.max(0.0) / slow).max(1.0).min(t_end / period + 1.0)
        }
        _ => 0.0,
    };
    let t_outside = periods_outside * problem.schedule.period();
    let t_inside = (t_end - t_outside).max(0.0);

    let mut terms = vec![
        (gain.0 * t_inside / STEPS_PER_RATE_TIME, gain.0, gain.1),
        (
            heading.0 * t_end / STEPS_PER_RATE_TIME,
            heading.0,
            heading.1,
        ),
        // At least one step per revolution of the heading.
        (
            e0.length() / d / std::f64::consts::TAU,
            e0.length() / d,
            StiffCause::FarStart,
        ),
    ];
    if periods_outside > 0.0 {
        // One on phase costs k/Δ·Δ/(λh) = k/(λh) steps, plus its two instants.
        let on_phase = gain.0 / STEPS_PER_RATE_TIME;
        let switching = 2.0 * periods_outside;
        let (cause, rate) = if on_phase >= 2.0 {
            let width = problem.schedule.width_range().0;
            (gain.1, gain.0 / width)
        } else {
            (StiffCause::Switching, 1.0 / problem.schedule.period())
        };
        terms.push((on_phase * periods_outside + switching, rate, cause));
    }
    let total: f64 = terms.iter().map(|t| t.0).sum();
    let worst = terms
        .iter()
        .copied()
        .fold((f64::NEG_INFINITY, 0.0, StiffCause::K1), |a, b| {
            if b.0 > a.0 {
                b
            } else {
                a
            }
        });
    StepEstimate {
        steps: total,
        rate: worst.1,
        cause: worst.2,
    }
}

/// Four significant digits (see [`Approx`]).
fn fmt_g(v: f64) -> String {
    Approx(v).to_string()
}

/// The least steps the run's step structure forces, whatever the dynamics:
/// the continuous-time integrator takes steps of at most
/// `simulation.h_max`, so at least t_end / h_max of them; the digital loop
/// ends an arc at every sample instant j·Ts and at every actuation instant
/// j·Ts + τ, so at least t_end / Ts arcs, and twice that where τ is not a
/// whole number of periods; continuous event triggering forces none (its
/// updates depend on the error). Returns (steps, key, value) with
/// the key that sets the step.
pub fn forced_steps(problem: &Problem, options: &SimOptions) -> (f64, &'static str, f64) {
    match &problem.digital {
        // Continuous event triggering: no instant is forced.
        Some(g) if !g.is_sampled() => (0.0, "digital.trigger", 0.0),
        Some(g) => {
            let ts = g.sample_period;
            let samples = (options.t_end / ts).floor();
            // Actuation instants between the samples, unless τ is a whole
            // number of periods.
            let periods = g.delay / ts;
            let acts = if (periods - periods.round()).abs() > 1e-9 {
                ((options.t_end - g.delay) / ts).floor().max(0.0)
            } else {
                0.0
            };
            (samples + acts, "digital.sample_period", ts)
        }
        None => (
            (options.t_end / options.h_max).ceil(),
            "simulation.h_max",
            options.h_max,
        ),
    }
}

/// Checks magnitudes and the step estimate; the error names the key to change.
pub fn check(problem: &Problem, options: &SimOptions) -> Result<(), LimitError> {
    check_magnitudes(problem)?;
    check_stiffness(problem, options)?;
    check_forced_steps(problem, options)?;
    check_gain_magnitudes(problem)
}

/// Cycles of a sinusoidal drift over the horizon that the continuous-time
/// integrator must follow (at least a step each): t_end · frequency where
/// the drift moves the robot by more than 1e-6 m a cycle (its displacement
/// amplitude |amp|/(2πf), far above any tolerance); 0 for a digital loop,
/// which moves on the drift's closed form.
pub fn drift_cycles(problem: &Problem, options: &SimOptions) -> f64 {
    match (&problem.disturbance, &problem.digital) {
        (Some(w), None) if w.frequency > 0.0 => {
            let amp = w.vx_amp.hypot(w.vy_amp);
            let displacement = amp / (std::f64::consts::TAU * w.frequency);
            if displacement > 1e-6 {
                (options.t_end * w.frequency).floor()
            } else {
                0.0
            }
        }
        _ => 0.0,
    }
}

/// Revolutions of the heading that a constant disturbance turn rate
/// `disturbance.omega` forces on the continuous-time integrator while the
/// control is surely active (a step each at least; measured: 10 to 26):
/// |ω|/2π over t_end, or over the on phases' share Δ_min/T of it for the
/// intermittent law (off phases with v = 0 can be crossed in long steps);
/// 0 for a digital loop, which moves on exact arcs.
pub fn turn_revolutions(problem: &Problem, options: &SimOptions) -> f64 {
    match (&problem.disturbance, &problem.digital) {
        (Some(w), None) if w.omega != 0.0 => {
            let active = match problem.controller.kind {
                ControllerKind::Intermittent => {
                    problem.schedule.width_range().0 / problem.schedule.period()
                }
                ControllerKind::Continuous => 1.0,
            };
            (options.t_end * active * w.omega.abs() / std::f64::consts::TAU).floor()
        }
        _ => 0.0,
    }
}

/// Refuses a run whose step structure alone ([`forced_steps`],
/// [`drift_cycles`], [`turn_revolutions`]) needs more than
/// `simulation.max_steps`: named by
/// `simulation.t_end` when the horizon is longer than its default, else by
/// the key that sets the step.
fn check_forced_steps(problem: &Problem, options: &SimOptions) -> Result<(), LimitError> {
    let cycles = drift_cycles(problem, options);
    if cycles > options.max_steps as f64 {
        let f = problem.disturbance.map_or(0.0, |w| w.frequency);
        return Err(LimitError {
            key: "disturbance.frequency".to_string(),
            value: fmt_g(f),
            rule: format!(
                "too fast: the integrator follows each cycle of the drift, t_end · frequency = {} · {} = {} cycles, more than simulation.max_steps = {} (lower the frequency, shorten t_end or raise simulation.max_steps)",
                fmt_g(options.t_end),
                fmt_g(f),
                fmt_g(cycles),
                options.max_steps
            ),
        });
    }
    let revolutions = turn_revolutions(problem, options);
    if revolutions > options.max_steps as f64 {
        let omega = problem.disturbance.map_or(0.0, |w| w.omega);
        return Err(LimitError {
            key: "disturbance.omega".to_string(),
            value: fmt_g(omega),
            rule: format!(
                "too fast: the heading turns at |disturbance.omega| = {} rad/s, {} revolutions while the control is on over t_end = {} s, and the integrator takes a step a revolution at least: more than simulation.max_steps = {} (lower the turn rate, shorten t_end or raise simulation.max_steps)",
                fmt_g(omega.abs()),
                fmt_g(revolutions),
                fmt_g(options.t_end),
                options.max_steps
            ),
        });
    }
    let (steps, step_key, step) = forced_steps(problem, options);
    if steps <= options.max_steps as f64 {
        return Ok(());
    }
    let what = if problem.digital.is_some() {
        "the digital loop moves one arc per sample period"
    } else {
        "the integrator's steps are at most simulation.h_max long"
    };
    let (key, value) = if options.t_end > SimOptions::default().t_end {
        ("simulation.t_end", options.t_end)
    } else {
        (step_key, step)
    };
    Err(LimitError {
        key: key.to_string(),
        value: fmt_g(value),
        rule: format!(
            "too many steps: {what}, so t_end / {step_key} = {} / {} needs at least {} steps, more than simulation.max_steps = {} (shorten t_end, raise {step_key} or raise simulation.max_steps)",
            fmt_g(options.t_end),
            fmt_g(step),
            fmt_g(steps),
            options.max_steps
        ),
    })
}

/// Refuses settings too stiff for the step budget ([`estimate_steps`]).
fn check_stiffness(problem: &Problem, options: &SimOptions) -> Result<(), LimitError> {
    let est = estimate_steps(problem, options);
    let budget = options.max_steps as f64;
    if est.steps <= budget {
        return Ok(());
    }
    let c = &problem.controller;
    let d = problem.robot.d;
    let cost = format!(
        "over t_end = {} s an explicit solver needs about {} steps, more than simulation.max_steps = {} (shorten t_end or raise simulation.max_steps)",
        fmt_g(options.t_end),
        fmt_g(est.steps),
        options.max_steps
    );
    let scale = format!(
        "the fastest rate is {} 1/s (time scale {} s)",
        fmt_g(est.rate),
        fmt_g(1.0 / est.rate)
    );
    let fail = |key: &str, value: f64, what: String| LimitError {
        key: key.to_string(),
        value: fmt_g(value),
        rule: format!("too stiff: {what}; {scale}; {cost}"),
    };
    // For a product of two settings, name the factor further from 1.
    let larger = |a: (&'static str, f64, f64), b: (&'static str, f64, f64)| {
        if a.2.ln().abs() >= b.2.ln().abs() {
            (a.0, a.1)
        } else {
            (b.0, b.1)
        }
    };
    Err(match est.cause {
        StiffCause::K1 => fail(
            "controller.k1",
            c.k1,
            "the ẽx error mode decays at k1 (k1/Δ during on phases)".into(),
        ),
        StiffCause::DK2 => {
            let (key, value) = larger(("robot.d", d, d.abs()), ("controller.k2", c.k2, c.k2));
            fail(
                key,
                value,
                format!(
                    "the ẽy error mode decays at |d|·k2 = {} (|d|·k2/Δ during on phases)",
                    fmt_g(d.abs() * c.k2)
                ),
            )
        }
        StiffCause::Heading => {
            let v_max = problem.reference.v_max();
            let (key, value) = larger(
                ("robot.d", d, 1.0 / d.abs()),
                (speed_key(&problem.reference), v_max, v_max),
            );
            fail(
                key,
                value,
                format!(
                    "the heading turns at up to v_max/|d| = {}/{} rad/s",
                    fmt_g(v_max),
                    fmt_g(d.abs())
                ),
            )
        }
        StiffCause::FarStart => {
            let start = problem.robot.initial.m;
            let e0 = problem.initial_error().length();
            let (key, value) = if start.length() >= 0.5 * e0 {
                if start.x.abs() >= start.y.abs() {
                    ("robot.x0", start.x)
                } else {
                    ("robot.y0", start.y)
                }
            } else {
                (start_key(&problem.reference), e0)
            };
            LimitError {
                key: key.to_string(),
                value: fmt_g(value),
                rule: format!(
                    "too far: the initial error |ẽ(0)| = {} m is {} times |d| = {} m, and the heading turns about |ẽ(0)|/|d| rad while it closes; {cost}",
                    fmt_g(e0),
                    fmt_g(e0 / d.abs()),
                    fmt_g(d.abs())
                ),
            }
        }
        StiffCause::Switching => fail(
            "schedule.period",
            problem.schedule.period(),
            "each period spent outside Ωρ has two switching instants".into(),
        ),
    })
}

/// The key that places P(0) for a reference kind.
fn start_key(reference: &Reference) -> &'static str {
    match reference {
        Reference::PaperCircle => "reference.kind",
        Reference::Circle { .. } | Reference::FigureEight { .. } => "reference.center",
        Reference::Line { .. } => "reference.start",
    }
}

/// The key that sets the reference's speed.
fn speed_key(reference: &Reference) -> &'static str {
    match reference {
        Reference::PaperCircle => "reference.kind",
        Reference::Circle { .. } | Reference::FigureEight { .. } => "reference.rate",
        Reference::Line { .. } => "reference.velocity",
    }
}

fn check_magnitudes(problem: &Problem) -> Result<(), LimitError> {
    let r = &problem.robot;
    let mut values: Vec<(&str, f64, &str)> = vec![
        ("robot.d", r.d, "m"),
        ("robot.x0", r.initial.m.x, "m"),
        ("robot.y0", r.initial.m.y, "m"),
        ("robot.theta0", r.initial.theta, "rad"),
    ];
    // The drawn chassis: render scales the scene by it.
    if let Some(w) = r.width {
        values.push(("robot.width", w, "m"));
    }
    match &problem.reference {
        Reference::PaperCircle => {}
        Reference::Circle {
            center,
            radius,
            rate,
            phase,
        } => values.extend([
            ("reference.center", center.x, "m"),
            ("reference.center", center.y, "m"),
            ("reference.radius", *radius, "m"),
            ("reference.rate", *rate, "rad/s"),
            ("reference.phase", *phase, "rad"),
        ]),
        Reference::Line { start, velocity } => values.extend([
            ("reference.start", start.x, "m"),
            ("reference.start", start.y, "m"),
            ("reference.velocity", velocity.x, "m/s"),
            ("reference.velocity", velocity.y, "m/s"),
        ]),
        Reference::FigureEight {
            center,
            half_width,
            height,
            rate,
            phase,
        } => values.extend([
            ("reference.center", center.x, "m"),
            ("reference.center", center.y, "m"),
            ("reference.half_width", *half_width, "m"),
            ("reference.height", *height, "m"),
            ("reference.rate", *rate, "rad/s"),
            ("reference.phase", *phase, "rad"),
        ]),
    }
    if let Some(a) = &problem.actuators {
        for (key, value, unit) in [
            ("actuators.v_limit", a.v_limit, "m/s"),
            ("actuators.omega_limit", a.omega_limit, "rad/s"),
            ("actuators.wheel_radius", a.wheels.map(|w| w.radius), "m"),
            ("actuators.track", a.wheels.map(|w| w.track), "m"),
            ("actuators.wheel_limit", a.wheels.map(|w| w.limit), "rad/s"),
            ("actuators.v_gain", Some(a.v_gain), ""),
            ("actuators.omega_gain", Some(a.omega_gain), ""),
        ] {
            if let Some(value) = value {
                values.push((key, value, unit));
            }
        }
    }
    if let Some(w) = &problem.disturbance {
        values.extend([
            ("disturbance.vx", w.vx, "m/s"),
            ("disturbance.vy", w.vy, "m/s"),
            ("disturbance.omega", w.omega, "rad/s"),
            ("disturbance.vx_amp", w.vx_amp, "m/s"),
            ("disturbance.vy_amp", w.vy_amp, "m/s"),
            ("disturbance.frequency", w.frequency, "Hz"),
        ]);
    }
    if let Some(g) = &problem.digital {
        values.extend([
            ("digital.noise_position", g.noise_position, "m"),
            ("digital.noise_heading", g.noise_heading, "rad"),
        ]);
    }
    first_too_large(values)
}

/// The controller's factors on ẽ: k1, k2 (1/s) and ρ (1/m). Checked after
/// the step estimate, which refuses a stiff gain with the reason it costs.
fn check_gain_magnitudes(problem: &Problem) -> Result<(), LimitError> {
    let c = &problem.controller;
    first_too_large(vec![
        ("controller.k1", c.k1, "1/s"),
        ("controller.k2", c.k2, "1/s"),
        ("controller.rho", c.rho, "1/m"),
    ])
}

/// The first of `values` (key, value, unit) beyond [`MAX_MAGNITUDE`].
fn first_too_large(values: Vec<(&str, f64, &str)>) -> Result<(), LimitError> {
    for (key, value, unit) in values {
        if value.abs() > MAX_MAGNITUDE {
            return Err(LimitError {
                key: key.to_string(),
                value: fmt_g(value),
                rule: format!(
                    "magnitude must be ≤ {MAX_MAGNITUDE:e}{}{unit} (larger values overflow the products the simulation forms, such as V = ½|ẽ|² and the gains times ẽ)",
                    if unit.is_empty() { "" } else { " " }
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::sim::{simulate_into, NoSamples};

    fn paper(sets: &[&str]) -> Result<Scenario, crate::scenario::ScenarioError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scenario::from_toml_str(crate::scenario::PAPER_TOML, "paper", &sets)
    }

    /// Starting outside Ωρ, the estimate is the module's sum of time scales:
    /// the inside decay over what is left of the horizon, the heading, the
    /// far start, and per period outside one stiff on phase (k/λh steps) and
    /// its two switching instants; the stiff on phases name their rate k/Δ.
    #[test]
    fn an_outside_start_costs_its_on_phases_and_switching_instants() {
        use std::f64::consts::{SQRT_2, TAU};
        let s = paper(&["t_end=2", "theta0=2", "k1=1e3", "x0=-5"]).unwrap();
        let (k1, dk2, d, rho) = (1e3, 0.2 * 1.0, 0.2, 9.8);
        let (period, width, v_max, t_end) = (0.1, 0.07, 0.1, 2.0);
        let e0 = s.problem.initial_error().length();
        // The slower mode (|d|k2) closes ln(ρ|ẽ(0)|/√2) in this many periods.
        let periods = (rho * e0 / SQRT_2).ln() / dk2;
        assert!(periods > 2.0 && periods < t_end / period, "{periods}");
        let inside = k1 * (t_end - periods * period) / STEPS_PER_RATE_TIME;
        let heading = v_max / d * t_end / STEPS_PER_RATE_TIME;
        let far = e0 / d / TAU;
        let on_phases = k1 / STEPS_PER_RATE_TIME * periods + 2.0 * periods;
        let want = inside + heading + far + on_phases;
        let est = estimate_steps(&s.problem, &s.options);
        assert!(
            (est.steps - want).abs() <= 1e-12 * want,
            "{} vs {want}",
            est.steps
        );
        assert_eq!(est.cause, StiffCause::K1);
        assert!((est.rate - k1 / width).abs() <= 1e-12 * est.rate, "{est:?}");
    }

    /// The message's time scale is the reciprocal of its rate.
    #[test]
    fn the_time_scale_is_one_over_the_rate() {
        let e = paper(&["k1=1e9"]).unwrap_err().to_string();
        let number_after = |text: &str| -> f64 {
            let rest = &e[e.find(text).unwrap_or_else(|| panic!("{e}")) + text.len()..];
            rest.split(' ').next().unwrap().parse().unwrap()
        };
        let rate = number_after("the fastest rate is ");
        let scale = number_after("(time scale ");
        assert!((rate * scale - 1.0).abs() < 1e-3, "{e}");
    }

    /// Stiffness set by the reference's speed or its distance names the
    /// reference key that sets it.
    #[test]
    fn a_fast_or_far_reference_names_its_key() {
        let fast = paper(&[
            "reference=line",
            "reference.start=[0, 0]",
            "reference.velocity=[1e7, 0]",
        ])
        .unwrap_err()
        .to_string();
        assert!(
            fast.contains("invalid reference.velocity = 1e7") && fast.contains("heading turns"),
            "{fast}"
        );
        // v_max/|d| = 5/0.3: the speed (5) is further from 1 than 1/|d| = 3.3.
        let moderate = paper(&[
            "reference=line",
            "reference.start=[0, 0]",
            "reference.velocity=[5, 0]",
            "d=0.3",
            "t_end=1000",
            "simulation.max_steps=1000",
        ])
        .unwrap_err()
        .to_string();
        assert!(
            moderate.contains("invalid reference.velocity = 5")
                && moderate.contains("heading turns"),
            "{moderate}"
        );
        let far = paper(&[
            "reference=line",
            "reference.start=[1e8, 0]",
            "reference.velocity=[0, 0]",
        ])
        .unwrap_err()
        .to_string();
        assert!(
            far.contains("invalid reference.start = ") && far.contains("too far"),
            "{far}"
        );
    }

    /// The estimate is a low one: below the steps the integrator takes, over
    /// the regimes it models (so it refuses only runs that would fail).
    #[test]
    fn estimate_is_below_the_steps_taken() {
        for sets in [
            &["t_end=2", "k1=1e4"][..],
            &["t_end=2", "k2=1e5"],
            &["t_end=2", "d=1e-4"],
            &["t_end=2", "d=100"],
            &["t_end=2", "x0=1e3"],
            &["t_end=2", "theta0=2", "k1=1e3"],
            &["t_end=2", "theta0=2", "width=1e-6", "k1=100"],
            &["t_end=2", "theta0=2", "period=1e-6", "width=5e-7"],
            &["t_end=2", "controller=continuous", "k1=1e4"],
        ] {
            let s = paper(sets).unwrap();
            let est = estimate_steps(&s.problem, &s.options);
            let run = simulate_into(&s.problem, &s.options, &mut NoSamples).unwrap();
            let steps = run.stats.accepted as f64;
            assert!(
                est.steps <= steps,
                "{sets:?}: estimate {} > {} steps taken",
                est.steps,
                steps
            );
            // And not uselessly low where one rate dominates.
            if sets.contains(&"k1=1e4") || sets.contains(&"k2=1e5") {
                assert!(
                    est.steps > 0.5 * steps,
                    "{sets:?}: {} vs {steps}",
                    est.steps
                );
            }
        }
    }

    #[test]
    fn stiff_settings_name_the_key_and_the_time_scale() {
        for (set, key) in [
            ("k1=1e9", "controller.k1"),
            ("k2=1e12", "controller.k2"),
            ("d=1e-9", "robot.d"),
            ("d=1e9", "robot.d"),
            ("d=-1e9", "robot.d"),
            ("x0=2e8", "robot.x0"),
        ] {
            let e = paper(&[set]).unwrap_err().to_string();
            assert!(e.contains(&format!("invalid {key} = ")), "{set}: {e}");
            assert!(e.contains("simulation.max_steps = 10000000"), "{set}: {e}");
            if !set.starts_with("x0") {
                assert!(
                    e.contains("too stiff") && e.contains("time scale"),
                    "{set}: {e}"
                );
            }
        }
        // Found by the soak (examples/soak.rs, case 7003): a fast ẽy mode and
        // a slow ẽx one keep it outside for thousands of stiff on phases; it
        // ran 10^7 steps and failed.
        let soak = paper(&[
            "k1=0.002892076980899723",
            "k2=443.4499960084898",
            "rho=7.071534920764123",
            "d=75.47793449175732",
            "x0=-8.671377344772516",
            "y0=9.534508624990966",
            "theta0=6.131731706433467",
            "t_end=17.611076142442148",
            "set=disc",
            "period=0.006573784442999391",
            "width=0.0016",
            "reference=figure-eight",
            "reference.half_width=1.8408249861881123",
            "reference.height=8.654096335194101",
            "reference.rate=-0.25793308800835607",
        ]);
        let e = soak.unwrap_err().to_string();
        assert!(
            e.contains("invalid controller.k2 = 443.45") && e.contains("too stiff"),
            "{e}"
        );
        // A bigger budget or a shorter horizon lets the same gain through.
        assert!(paper(&["k1=1e6", "t_end=2"]).is_ok());
        assert!(paper(&["k1=2e6"]).is_err());
        assert!(paper(&["k1=1e6", "simulation.max_steps=100000000"]).is_ok());
    }

    #[test]
    fn magnitudes_that_overflow_are_refused() {
        for (set, key) in [
            ("x0=1e300", "robot.x0"),
            ("y0=-1e10", "robot.y0"),
            ("d=1e300", "robot.d"),
        ] {
            let e = paper(&[set]).unwrap_err().to_string();
            assert!(e.contains(&format!("invalid {key} = ")), "{set}: {e}");
            assert!(e.contains("magnitude must be ≤ 1e9"), "{set}: {e}");
        }
        let e = paper(&["reference=circle", "reference.radius=1e200"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("reference.radius"), "{e}");
        assert!(paper(&["x0=1e9", "t_end=1", "simulation.max_steps=1000000000000"]).is_ok());
    }
}
