//! The sampled-data (digital) closed loop: exact, with no ODE solver.
//!
//! At t_j = j·Ts the controller reads the pose plus Gaussian noise, computes
//! the body-frame error from it and P(t_j), Ṗ(t_j), and picks its law from
//! that *measured* error: (3.1) in the closed switching set, else the
//! schedule at t_j (gains k/Δ_k while φ < Δ_k − 1e-9·T, v = ω = 0 after).
//! The command is saturated and scaled by the actuator gains, and acts on
//! [t_j + τ, t_{j+1} + τ); before τ the input is zero.
//!
//! Between input changes the input and the disturbance's turn rate are
//! constant, so the unicycle moves on an exact arc: θ(s) = θ0 + Ωs and
//! M(s) = M0 + v·s·sinc(Ωs/2)·(cos, sin)(θ0 + Ωs/2) plus the drift's
//! closed-form displacement. Samples, first entry and settling are read
//! off these arcs (crossings by root finding on the closed form).
//!
//! With `trigger = "event"` a command is sent only where the
//! relative-threshold rule fires (`digital/trigger.rs`).

mod trigger;

use std::cell::Cell;
use std::collections::VecDeque;

use glam::DVec2;

use super::hybrid::accumulate::{Output, Settle};
use super::hybrid::events::illinois;
use super::hybrid::FINAL_WINDOW;
use super::hybrid::{
    Finite, Metrics, Run, Sample, SampleSink, SimError, SimOptions, SolverStats, Transition,
};
use super::model::{ControllerKind, Input, Kinematics, Mode, Pose, Problem, SwitchingSet};
use super::robot::{Digital, Disturbance, Trigger};
use super::schedule::Schedule;
use super::theorem::TheoremCheck;

/// `a` rotated by the angle whose (cos, sin) is `r`.
fn rotate(a: DVec2, r: DVec2) -> DVec2 {
    DVec2::new(a.x * r.x - a.y * r.y, a.x * r.y + a.y * r.x)
}

/// sin(x)/x, given s = sin(x): its Taylor series where |x| < 1e-4 (exact to
/// rounding there: the next term is below 1e-27), the quotient elsewhere.
fn sinc(x: f64, s: f64) -> f64 {
    if x.abs() < 1e-4 {
        let x2 = x * x;
        1.0 - x2 / 6.0 + x2 * x2 / 120.0
    } else {
        s / x
    }
}

/// The pose and unit heading after moving for `h` seconds from `pose`
/// (heading `heading` = (cos θ, sin θ)) at time `t0`, with the executed
/// input `u` and the disturbance `w`: θ turns by Ωh (Ω = ω + w.omega) and M
/// moves along the chord v·h·sinc(Ωh/2) in the mid heading, plus the drift.
/// One `sin_cos` of Ωh/2 gives the mid and the end heading; sin(x)/x uses
/// its series where x is small.
fn arc_with_heading(
    pose: Pose,
    heading: DVec2,
    u: Input,
    w: Option<&Disturbance>,
    t0: f64,
    h: f64,
) -> (Pose, DVec2) {
    let turn = u.omega + w.map_or(0.0, |w| w.omega);
    let half = 0.5 * turn * h;
    let (s, c) = half.sin_cos();
    let sinc = sinc(half, s);
    let half_turn = DVec2::new(c, s);
    let mid = rotate(heading, half_turn);
    let mut m = pose.m + mid * (u.v * h * sinc);
    if let Some(w) = w {
        m += w.displacement_in_world(t0, t0 + h);
    }
    let pose = Pose {
        m,
        theta: pose.theta + turn * h,
    };
    (pose, rotate(mid, half_turn))
}

/// The pose after moving for `h` seconds from `pose` at time `t0` with the
/// executed input `u` (held) and the disturbance `w`: the exact arc the
/// digital loop moves on between input changes.
pub fn arc(pose: Pose, u: Input, w: Option<&Disturbance>, t0: f64, h: f64) -> Pose {
    let (sin, cos) = pose.theta.sin_cos();
    arc_with_heading(pose, DVec2::new(cos, sin), u, w, t0, h).0
}

/// One command of the controller.
#[derive(Clone, Copy, Debug)]
struct Command {
    /// What the law asked for.
    commanded: Input,
    /// What the robot executes (saturated, with actuator gains).
    executed: Input,
    mode: Mode,
    saturated: bool,
    /// The impulsive law's jump, applied when the command starts acting.
    impulse: Option<Impulse>,
}

/// A jump of the impulsive limit as the digital controller plans it.
#[derive(Clone, Copy, Debug)]
struct Impulse {
    /// The displacement of M in the body frame of the pose it was planned
    /// from (the robot executes the planned motion in its own frame).
    dm_body: DVec2,
    /// The turn.
    dtheta: f64,
    /// ∫(|v| + |ω|) dt of the jump.
    effort_l1: f64,
}

/// The impulsive law's command at sample j (`None` where another law
/// applies: the continuous baseline, another schedule, a measured error in
/// the closed set). At a period start kT (j a multiple of T/Ts, which the
/// scenario checks is an integer) the controller computes the jump of the
/// fast system from the measured pose and P(t_j); the robot executes that
/// motion from its true pose, so the true pose moves by the same
/// displacement in its own body frame and turns by the same angle. Where the
/// planned jump reaches ∂Ωρ, the law hands over to (3.1) there, as in
/// continuous time: the command held until the next sample is (3.1) at the
/// planned pose after the jump (mode inside; one update, not two). Between
/// period starts, and after a jump that does not reach ∂Ωρ, the input is
/// zero (mode off).
fn impulsive_command(
    problem: &Problem,
    digital: &Digital,
    j: u64,
    true_pose: Pose,
) -> Result<Option<Command>, SimError> {
    let c = &problem.controller;
    let Schedule::Impulsive { period } = problem.schedule else {
        return Ok(None);
    };
    if c.kind != ControllerKind::Intermittent {
        return Ok(None);
    }
    let t = digital.sample_time(j);
    let (dx, dy, dtheta) = digital.noise(j);
    let measured = Pose {
        m: true_pose.m + DVec2::new(dx, dy),
        theta: true_pose.theta + dtheta,
    };
    let d = problem.robot.d;
    let kin = Kinematics::new(&problem.reference, d, t, measured.m, measured.theta);
    if c.set.g(c.rho, kin.e) <= 0.0 {
        return Ok(None);
    }
    let every = ((period / digital.sample_period).round() as u64).max(1);
    let mut cmd = Command {
        commanded: Input::ZERO,
        executed: Input::ZERO,
        mode: Mode::Off,
        saturated: false,
        impulse: None,
    };
    if j % every == 0 {
        let jump = super::impulse::jump(problem, t, measured.m, measured.theta)?;
        let to_body = DVec2::new(kin.heading.x, -kin.heading.y);
        cmd.impulse = Some(Impulse {
            dm_body: rotate(jump.m - measured.m, to_body),
            dtheta: jump.theta - measured.theta,
            effort_l1: jump.effort_l1,
        });
        if jump.reached {
            let after = Kinematics::new(&problem.reference, d, t, jump.m, jump.theta);
            cmd.commanded = Input::gain_law(c.k1, c.k2, d, &after);
            // The scenario admits no limits and no gains here.
            cmd.executed = cmd.commanded;
            cmd.mode = Mode::Inside;
        }
    }
    Ok(Some(cmd))
}

/// The command computed at t from the pose measured with the noise
/// (δx, δy, δθ).
fn command(
    problem: &Problem,
    t: f64,
    (dx, dy, dtheta): (f64, f64, f64),
    true_pose: Pose,
) -> Command {
    let measured = Pose {
        m: true_pose.m + DVec2::new(dx, dy),
        theta: true_pose.theta + dtheta,
    };
    let d = problem.robot.d;
    let c = &problem.controller;
    let kin = Kinematics::new(&problem.reference, d, t, measured.m, measured.theta);
    let inside = c.set.g(c.rho, kin.e) <= 0.0;
    // Under `controller.inside = "intermittent"` the schedule acts in the
    // set too: its on-windows are labelled `inside` there.
    let scheduled_inside = inside && c.inside == super::model::InsideLaw::Intermittent;
    let (commanded, mode) = if inside && !scheduled_inside {
        (Input::gain_law(c.k1, c.k2, d, &kin), Mode::Inside)
    } else if c.kind == ControllerKind::Continuous {
        (Input::gain_law(c.k1, c.k2, d, &kin), Mode::On)
    } else {
        let s = &problem.schedule;
        let period = s.period();
        let k = (t / period + 1e-9).floor().max(0.0) as u64;
        let phase = t - k as f64 * period;
        let width = s.width(k);
        if phase < width - 1e-9 * period {
            let g = 1.0 / width;
            let mode = if inside { Mode::Inside } else { Mode::On };
            (Input::gain_law(c.k1 * g, c.k2 * g, d, &kin), mode)
        } else {
            (Input::ZERO, Mode::Off)
        }
    };
    let (executed, saturated) = match &problem.actuators {
        Some(a) => (a.execute(commanded), a.pattern_of(commanded).biting()),
        None => (commanded, false),
    };
    Command {
        commanded,
        executed,
        mode,
        saturated,
        impulse: None,
    }
}

/// How closely, relatively, the Lobatto and the Kronrod values of a piece
/// must agree. Their difference is about the error of the Lobatto rule
/// (degree 5); the Kronrod value kept (degree 9) is far closer: by
/// QUADPACK's rule of thumb, (200·1e-10)^1.5 ≈ 3e-12 relative, and on the
/// shipped digital presets a 1e-13 agreement changes no result by more
/// than an ulp (at 2.5 times the evaluations).
const QUADRATURE_RTOL: f64 = 1e-10;

/// The most evaluations of |ẽ| the error quadratures spend on one arc (a
/// kink of |ẽ| at ẽ = 0 is where they would go deep): past it, each piece
/// takes its Kronrod value.
const QUADRATURE_NODES: u32 = 5 * 256;

/// ∫|ẽ| dt, ∫|ẽ|² dt and the max of |ẽ| at the nodes in the final window.
#[derive(Clone, Copy, Default)]
struct ErrorIntegrals {
    iae: f64,
    ise: f64,
    peak: f64,
}

/// The error integrals over [a, b] with `error(t)` = |ẽ(t)| and its values
/// `ea`, `eb` at the ends, by Gander and Gautschi's adaptive Lobatto rule:
/// the 4-point Gauss–Lobatto rule (nodes ±1, ±1/√5) and its 7-point
/// Kronrod extension (±√(2/3), 0 added; exact to degree 9) share the ends,
/// so a piece costs 5 evaluations and its halves reuse its ends and middle.
/// A piece is bisected where the two differ by more than `QUADRATURE_RTOL`
/// of the integral plus the rounding of |ẽ| (64 ulp of `scale`, the size of
/// the positions ẽ is the difference of, over the piece), while `budget`
/// evaluations last. `peak`: the max of |ẽ| at the interior nodes in
/// [window, ∞) (0 if none).
fn error_quadrature(
    error: &dyn Fn(f64) -> f64,
    (a, ea): (f64, f64),
    (b, eb): (f64, f64),
    window: f64,
    scale: f64,
    budget: &mut u32,
) -> ErrorIntegrals {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let alpha = (2.0f64 / 3.0).sqrt();
    let beta = 1.0 / 5.0f64.sqrt();
    let ts = [
        mid - alpha * half,
        mid - beta * half,
        mid,
        mid + beta * half,
        mid + alpha * half,
    ];
    let es = ts.map(error);
    *budget = budget.saturating_sub(5);
    let peak = ts
        .iter()
        .zip(es)
        .filter(|(t, _)| **t >= window)
        .fold(0.0f64, |m, (_, e)| m.max(e));
    let largest = es.iter().fold(ea.max(eb), |m, &e| m.max(e));
    // Lobatto (ends 1/6, ±1/√5 5/6) and Kronrod (ends 77, ±√(2/3) 432,
    // ±1/√5 625, 0 672, over 1470), both for [−1, 1].
    let rules = |f: &dyn Fn(f64) -> f64| {
        let lobatto = (f(ea) + f(eb) + 5.0 * (f(es[1]) + f(es[3]))) / 6.0;
        let kronrod = (77.0 * (f(ea) + f(eb))
            + 432.0 * (f(es[0]) + f(es[4]))
            + 625.0 * (f(es[1]) + f(es[3]))
            + 672.0 * f(es[2]))
            / 1470.0;
        (half * lobatto, half * kronrod)
    };
    let (l1, k1) = rules(&|e| e);
    let (l2, k2) = rules(&|e| e * e);
    let rounding = 64.0 * f64::EPSILON * scale * (b - a);
    let close = |l: f64, k: f64, floor: f64| (k - l).abs() <= QUADRATURE_RTOL * k.abs() + floor;
    let settled = close(l1, k1, rounding) && close(l2, k2, rounding * 2.0 * largest);
    if *budget < 10 || settled || mid <= a || mid >= b {
        return ErrorIntegrals {
            iae: k1,
            ise: k2,
            peak,
        };
    }
    let left = error_quadrature(error, (a, ea), (mid, es[2]), window, scale, budget);
    let right = error_quadrature(error, (mid, es[2]), (b, eb), window, scale, budget);
    ErrorIntegrals {
        iae: left.iae + right.iae,
        ise: left.ise + right.ise,
        peak: peak.max(left.peak).max(right.peak),
    }
}

/// How closely, relatively, the Hermite rules with three and with four
/// derivatives at each end must agree for the latter's value to be kept.
/// Their difference is about the error of the former (degree 7, error ∝
/// h⁹ f⁽⁸⁾); the latter's (degree 9, ∝ h¹¹ f⁽¹⁰⁾) is then some 100 times
/// smaller on the presets' arcs (see the test
/// `the_error_integrals_match_a_fine_reference_quadrature`).
const HERMITE_RTOL: f64 = 1e-11;

/// The Taylor coefficients at one end of an arc of |ẽ| (`s`) and of |ẽ|²
/// (`q`), to the fourth order.
#[derive(Clone, Copy)]
struct ErrorTaylor {
    s: [f64; 5],
    q: [f64; 5],
}

impl ErrorTaylor {
    /// From the Taylor coefficients `a` of ẽ = P − N; `s[0]` is 0 where ẽ = 0
    /// (|ẽ| has no Taylor series there: the caller falls back).
    #[inline]
    fn new(a: [DVec2; 5]) -> ErrorTaylor {
        let q = [
            a[0].dot(a[0]),
            2.0 * a[0].dot(a[1]),
            2.0 * a[0].dot(a[2]) + a[1].dot(a[1]),
            2.0 * (a[0].dot(a[3]) + a[1].dot(a[2])),
            2.0 * (a[0].dot(a[4]) + a[1].dot(a[3])) + a[2].dot(a[2]),
        ];
        let s0 = q[0].sqrt();
        // s = √q as power series: 2 s0 s_k = q_k − Σ_{0<i<k} s_i s_{k−i}.
        let half = 0.5 / s0;
        let s1 = q[1] * half;
        let s2 = (q[2] - s1 * s1) * half;
        let s3 = (q[3] - 2.0 * s1 * s2) * half;
        let s4 = (q[4] - 2.0 * s1 * s3 - s2 * s2) * half;
        ErrorTaylor {
            s: [s0, s1, s2, s3, s4],
            q,
        }
    }
}

/// ∫_0^h f by the two-point Hermite rules from the Taylor coefficients `a`
/// of f at 0 and `b` at h: ∫ = h·Σ_k w_k·h^k·(a_k + (−1)^k b_k), with
/// derivatives to the fourth order (weights 1/2, 1/9, 1/36, 1/168, 1/1260;
/// exact to degree 9) and to the third (1/2, 3/28, 1/42, 1/280; degree 7).
#[inline]
fn hermite(a: &[f64; 5], b: &[f64; 5], h: f64) -> (f64, f64) {
    let t = [
        a[0] + b[0],
        h * (a[1] - b[1]),
        h * h * (a[2] + b[2]),
        h * h * h * (a[3] - b[3]),
        h * h * h * h * (a[4] + b[4]),
    ];
    let degree_9 = 0.5 * t[0]
        + t[1] * (1.0 / 9.0)
        + t[2] * (1.0 / 36.0)
        + t[3] * (1.0 / 168.0)
        + t[4] * (1.0 / 1260.0);
    let degree_7 = 0.5 * t[0] + t[1] * (3.0 / 28.0) + t[2] * (1.0 / 42.0) + t[3] * (1.0 / 280.0);
    (h * degree_9, h * degree_7)
}

/// IAE and ISE over an arc of length `h` from the Taylor coefficients at
/// its ends by the Hermite rule of degree 9 ([`hermite`]), or `None` where
/// |ẽ| = 0 at an end, or the rule of degree 7 differs from it by more than
/// `HERMITE_RTOL` of the value plus the rounding of |ẽ| (`rounding` for
/// ∫|ẽ|, 2·max|ẽ| times it for ∫|ẽ|²), or a value is not finite.
#[inline]
fn hermite_integrals(
    a: &ErrorTaylor,
    b: &ErrorTaylor,
    h: f64,
    rounding: f64,
) -> Option<(f64, f64)> {
    let (iae, iae_7) = hermite(&a.s, &b.s, h);
    let (ise, ise_7) = hermite(&a.q, &b.q, h);
    let largest = a.s[0].max(b.s[0]);
    let close = |x: f64, y: f64, floor: f64| (x - y).abs() <= HERMITE_RTOL * x.abs() + floor;
    let ok = a.s[0] > 0.0
        && b.s[0] > 0.0
        && close(iae, iae_7, rounding)
        && close(ise, ise_7, rounding * 2.0 * largest);
    // A NaN fails `close`.
    ok.then_some((iae, ise))
}

/// Where in an arc of length `h` |ẽ| peaks, given d|ẽ|/dt > 0 at its start
/// `a` and < 0 at its end `b`: a zero of the derivative of the Taylor
/// polynomial of |ẽ| from the nearer end, by Newton from the zero of the
/// chord of d|ẽ|/dt, kept in [0, h].
fn interior_maximum(a: &ErrorTaylor, b: &ErrorTaylor, h: f64) -> f64 {
    let chord = h * a.s[1] / (a.s[1] - b.s[1]);
    let (from_end, s, mut x) = if chord <= 0.5 * h {
        (false, &a.s, chord)
    } else {
        (true, &b.s, chord - h)
    };
    for _ in 0..4 {
        let slope = s[1] + x * (2.0 * s[2] + x * (3.0 * s[3] + x * 4.0 * s[4]));
        let curve = 2.0 * s[2] + x * (6.0 * s[3] + x * 12.0 * s[4]);
        if curve.is_nan() || curve >= 0.0 {
            break;
        }
        x -= slope / curve;
    }
    let at = if from_end { h + x } else { x };
    if at.is_finite() {
        at.clamp(0.0, h)
    } else {
        chord
    }
}

/// Sub-intervals a segment that may hold a crossing is first cut into.
const PROBES: usize = 4;

/// The most points one segment's scan looks at.
const MAX_SCAN_POINTS: usize = 4096;

/// Sub-intervals shorter than this fraction of their segment are not halved.
const MIN_SCAN_WIDTH: f64 = 1e-9;

struct Loop<'a> {
    problem: &'a Problem,
    opts: &'a SimOptions,
    disturbance: Option<Disturbance>,
    t: f64,
    pose: Pose,
    /// (cos θ, sin θ) of `pose`.
    heading: DVec2,
    /// The true error at (t, pose).
    e: DVec2,
    /// P(t) and Ṗ(t) in the world frame (the error quadrature's data at
    /// the arc's start).
    p: DVec2,
    p_dot: DVec2,
    /// The reference's [`oscillator`](super::reference::Reference::oscillator).
    oscillator: (DVec2, DVec2),
    /// The disturbance's drift where it is constant (zero without one),
    /// `None` where it has a sinusoidal part (the Hermite rule is not used).
    steady_drift: Option<DVec2>,
    /// sup|Ṗ| + sup|drift|: bounds the error's rate with the input.
    rate_bound: f64,
    /// sup|P̈| + sup|ẇ| (the drift's rate of change).
    accel_bound: f64,
    /// The command in effect (`None` before the first acts).
    current: Option<Command>,
    mode: Mode,
    metrics: Metrics,
    transitions: Vec<Transition>,
    settle: Settle,
    segments: u64,
    commands: u64,
    /// `scan`'s points still to look at (kept to reuse its allocation).
    upcoming: Vec<(f64, DVec2)>,
    /// Evaluations of the error along an arc by the crossing search.
    evaluations: Cell<u64>,
    /// The instants of the event-triggered updates, or the impulsive law's
    /// impulses.
    update_times: Vec<f64>,
    /// The impulsive law's commands of (3.1) that acted.
    inside_commands: u64,
}

impl Loop<'_> {
    fn input(&self) -> (Input, Input) {
        self.current
            .map_or((Input::ZERO, Input::ZERO), |c| (c.executed, c.commanded))
    }

    /// The pose and heading at t on the current arc.
    fn state_at(&self, t: f64) -> (Pose, DVec2) {
        let (u, _) = self.input();
        arc_with_heading(
            self.pose,
            self.heading,
            u,
            self.disturbance.as_ref(),
            self.t,
            t - self.t,
        )
    }

    fn kinematics(&self, t: f64, (pose, heading): (Pose, DVec2)) -> Kinematics {
        Kinematics::with_heading(
            &self.problem.reference,
            self.problem.robot.d,
            t,
            pose.m,
            heading,
        )
    }

    /// The true error at t on the current arc.
    fn error_at(&self, t: f64) -> DVec2 {
        self.evaluations.set(self.evaluations.get() + 1);
        self.kinematics(t, self.state_at(t)).e
    }

    fn g(&self, e: DVec2) -> f64 {
        let c = &self.problem.controller;
        c.set.g(c.rho, e)
    }

    fn sample(&self, t: f64) -> Sample {
        let state = self.state_at(t);
        let (pose, _) = state;
        let kin = self.kinematics(t, state);
        let (input, commanded) = self.input();
        Sample {
            t,
            m: pose.m,
            theta: pose.theta,
            n: kin.n,
            p: kin.p,
            e: kin.e,
            input,
            commanded,
            lyapunov: kin.lyapunov(),
            mode: self.mode,
        }
    }

    /// Moves along the current arc to `t1`: samples, metrics, crossings.
    fn advance(&mut self, t1: f64, out: &mut Output<'_>) -> Result<(), SimError> {
        let (t0, h) = (self.t, t1 - self.t);
        if h <= 0.0 {
            return Ok(());
        }
        let (u, _) = self.input();
        let m = &mut self.metrics;
        m.time_in_mode[self.mode.index()] += h;
        m.effort_l2 += (u.v * u.v + u.omega * u.omega) * h;
        m.effort_l1 += (u.v.abs() + u.omega.abs()) * h;
        if self.current.is_some_and(|c| c.saturated) {
            m.time_saturated += h;
        }
        // Where on the arc the first entry into the set and the last downward
        // crossing of settle_tol are looked for: see `scan`.
        let end_state = self.state_at(t1);
        let kin_end = self.kinematics(t1, end_state);
        let e_end = kin_end.e;
        // Nothing of a non-finite arc is used: no crossing, no sample.
        let (end, _) = end_state;
        let (_, commanded) = self.input();
        Finite {
            pose: [end.m.x, end.m.y, end.theta],
            e: e_end,
            input: u,
            commanded,
            efforts: [self.metrics.effort_l2, self.metrics.effort_l1],
        }
        .check(t1)?;
        // Ṗ(t1) in the world frame, from its body-frame value.
        let p_dot_end = rotate(kin_end.h, end_state.1);
        self.accumulate_error(
            u,
            t0,
            t1,
            e_end,
            (kin_end.p, p_dot_end, end_state.0.m, end_state.1),
        );
        self.scan(u, (t0, self.e), (t1, e_end));
        // Samples in [t0, t1), from the closed form.
        out.emit_until(t1, false, |ts| self.sample(ts));
        let (end, heading) = end_state;
        self.pose = end;
        self.heading = heading;
        self.e = e_end;
        self.p = kin_end.p;
        self.p_dot = p_dot_end;
        self.t = t1;
        self.segments += 1;
        Ok(())
    }

    /// Adds the current arc from `t0` (its start) to `t1` (error `e_end`
    /// there; `(P, Ṗ, M, heading)` at its end in the world frame) to IAE =
    /// ∫|ẽ| dt, ISE = ∫|ẽ|² dt and `final_error`.
    ///
    /// First by the two-point Hermite rule ([`hermite_integrals`]) from the
    /// Taylor coefficients of |ẽ| and |ẽ|² at the two ends, which cost no
    /// trigonometry: every derivative of P follows from P and Ṗ
    /// ([`Reference::oscillator`](super::reference::Reference::oscillator))
    /// and every derivative of N on the arc from the heading. Where that
    /// rule's own error estimate is not small enough (or a sinusoidal drift,
    /// or ẽ = 0 at an end, leaves it without its data), by the adaptive
    /// Lobatto–Kronrod quadrature of the closed-form error |ẽ| = |P − N|
    /// ([`error_quadrature`]).
    ///
    /// `final_error` is the max of |ẽ| over the arc's points in
    /// [0.9 t_end, t_end] that are looked at: its end, the window's start
    /// where it falls on the arc, and, by the Hermite rule, the maximum of
    /// |ẽ| inside the arc where d|ẽ|/dt goes from > 0 to < 0 (located on
    /// the Taylor polynomial, evaluated in closed form), or the nodes of the
    /// adaptive quadrature.
    fn accumulate_error(
        &mut self,
        u: Input,
        t0: f64,
        t1: f64,
        e_end: DVec2,
        (p1, p1_dot, m1, heading1): (DVec2, DVec2, DVec2, DVec2),
    ) {
        let window = FINAL_WINDOW * self.opts.t_end;
        let reference = &self.problem.reference;
        let d = self.problem.robot.d;
        let error = |t: f64| {
            let (pose, heading) = self.state_at(t);
            (reference.position(t) - (pose.m + heading * d)).length()
        };
        let mut peak = if t1 >= window { e_end.length() } else { 0.0 };
        if t0 < window && window < t1 {
            peak = peak.max(error(window));
        }
        // ẽ is a difference of positions of this size: its rounding.
        let scale = self.p.length() + self.pose.m.length() + d.abs();
        let h = t1 - t0;
        let rounding = 64.0 * f64::EPSILON * scale * h;
        let turn = u.omega + self.disturbance.map_or(0.0, |w| w.omega);
        let (center, w2) = self.oscillator;
        let end = |p: DVec2, p_dot: DVec2, m: DVec2, heading: DVec2, drift: DVec2| {
            // N' = v·i + dΩ·i⊥ + drift, N⁽ᵏ⁺¹⁾ = Ω·(N⁽ᵏ⁾)⊥ past the drift.
            let g = heading * u.v + heading.perp() * (d * turn);
            let n = [
                m + heading * d,
                g + drift,
                g.perp() * turn,
                -g * (turn * turn),
            ];
            let n4 = -g.perp() * (turn * turn * turn);
            let r = p - center;
            ErrorTaylor::new([
                p - n[0],
                p_dot - n[1],
                (-w2 * r - n[2]) * 0.5,
                (-w2 * p_dot - n[3]) * (1.0 / 6.0),
                (w2 * w2 * r - n4) * (1.0 / 24.0),
            ])
        };
        // The adaptive quadrature's values too, for the test to compare.
        #[cfg(test)]
        let audit = |fast: Option<(f64, f64)>| {
            let mut budget = QUADRATURE_NODES;
            let ends = ((t0, self.e.length()), (t1, e_end.length()));
            let q = error_quadrature(&error, ends.0, ends.1, window, scale, &mut budget);
            audit::record(&error, (t0, t1), rounding, fast, (q.iae, q.ise));
        };
        if let Some(drift) = self.steady_drift {
            let a = end(self.p, self.p_dot, self.pose.m, self.heading, drift);
            let b = end(p1, p1_dot, m1, heading1, drift);
            let fast = hermite_integrals(&a, &b, h, rounding);
            #[cfg(test)]
            audit(fast);
            if let Some((iae, ise)) = fast {
                if t1 > window && a.s[1] > 0.0 && b.s[1] < 0.0 {
                    // A maximum inside: where the Taylor polynomial of |ẽ|
                    // from the nearer end has a zero derivative (Newton
                    // from the zero of d|ẽ|/dt's chord), then |ẽ| there in
                    // closed form.
                    let at = interior_maximum(&a, &b, h);
                    let t = (t0 + at).clamp(t0.max(window), t1);
                    peak = peak.max(error(t));
                }
                let m = &mut self.metrics;
                m.iae += iae;
                m.ise += ise;
                m.final_error = m.final_error.max(peak);
                return;
            }
        } else {
            #[cfg(test)]
            audit(None);
        }
        let mut budget = QUADRATURE_NODES;
        let ends = ((t0, self.e.length()), (t1, e_end.length()));
        let q = error_quadrature(&error, ends.0, ends.1, window, scale, &mut budget);
        let m = &mut self.metrics;
        m.iae += q.iae;
        m.ise += q.ise;
        m.final_error = m.final_error.max(peak).max(q.peak);
    }

    /// Looks along the current arc from `a` to `b` (times with their true
    /// errors) for the first entry into the set, while none was seen, and for
    /// the last downward crossing of settle_tol, and feeds the settling
    /// tracker every point it looks at, in time order.
    ///
    /// Along a held arc |d|ẽ|/dt| ≤ |Ṗ − Ṅ| ≤ a, the smaller of |v| + |Ω||d| +
    /// max|Ṗ| + max|drift| and |Ṗ − Ṅ|(t0) + (sup|P̈| + sup|N̈|)·(t − t0), and
    /// the body-frame error turns as well: |ė| ≤ a + |Ω||ẽ|
    /// with |ẽ| ≤ |ẽ(t0)| + a·h, so g = ρ‖ẽ‖ − 1 changes at most at
    /// ρ(a + |Ω|(|ẽ(t0)| + a·h)) (both with 1 % on top for rounding). Between
    /// two points outside the set where g(ta) + g(tb) exceeds that rate times
    /// tb − ta, g cannot reach 0, nor can |ẽ| come within the radius R of the
    /// set's outer disc (1/ρ for the disc, √2/ρ for the box) where
    /// (|ẽ(ta)| − R) + (|ẽ(tb)| − R) exceeds a·(tb − ta), however fast the
    /// frame turns; between two points below settle_tol where
    /// (tol − |ẽ(ta)|) + (tol − |ẽ(tb)|) exceeds a·(tb − ta), |ẽ| cannot reach
    /// tol. A segment where neither rule settles it is cut into quarters, and
    /// any sub-interval where a rule does not settle it is halved, left first,
    /// until one does, it is shorter than `MIN_SCAN_WIDTH` of the segment, or
    /// `MAX_SCAN_POINTS` have been looked at. The crossings themselves are
    /// located by Illinois between the two points around them.
    fn scan(&mut self, u: Input, a: (f64, DVec2), b: (f64, DVec2)) {
        let tol = self.settle.tol;
        // A segment that ends above tol resets the settling candidate anyway.
        let settle_matters = b.1.length() < tol;
        if self.metrics.first_entry.is_some() && !settle_matters {
            self.settle.observe(b.1.length());
            return;
        }
        let h = b.0 - a.0;
        let d = self.problem.robot.d;
        let turn = u.omega + self.disturbance.map_or(0.0, |w| w.omega);
        // |Ṗ − Ṅ| on the arc: at most `rate` anywhere, and at most
        // r0 + accel·(t − t0) from its value r0 at t0, since |P̈| ≤ a_max and
        // N̈ = vΩ·i⊥ − dΩ²·i + ẇ.
        let rate = u.v.abs() + turn.abs() * d.abs() + self.rate_bound;
        let accel = self.accel_bound + turn.abs() * (u.v.abs() + d.abs() * turn.abs());
        let drift0 = self
            .disturbance
            .map_or(DVec2::ZERO, |w| w.drift_in_world(a.0));
        let heading_perp = self.heading.perp();
        let n_dot = self.heading * u.v + heading_perp * (d * turn) + drift0;
        let r0 = (self.problem.reference.velocity(a.0) - n_dot).length();
        let rho = self.problem.controller.rho;
        // The radius of the smallest disc about 0 holding the set.
        let outer = match self.problem.controller.set {
            SwitchingSet::Box => std::f64::consts::SQRT_2 / rho,
            SwitchingSet::Disc => 1.0 / rho,
        };
        let e0 = a.1.length();
        // The rates of |ẽ| and of g on [t0, tb] (1 % on top for rounding).
        let lips = move |tb: f64| {
            let since = tb - a.0;
            let lip_e = 1.01 * rate.min(r0 + accel * since);
            (
                lip_e,
                rho * (lip_e + 1.01 * turn.abs() * (e0 + lip_e * since)),
            )
        };
        let may_hide = |lp: &Self, a: (f64, DVec2), b: (f64, DVec2)| -> bool {
            let w = b.0 - a.0;
            let (lip_e, lip_g) = lips(b.0);
            let (ga, gb) = (lp.g(a.1), lp.g(b.1));
            let (ea, eb) = (a.1.length(), b.1.length());
            // |ẽ| must come within the set's outer radius, whatever the
            // frame does; g must reach 0.
            let enter = lp.metrics.first_entry.is_none()
                && ga > 0.0
                && gb > 0.0
                && (ea - outer) + (eb - outer) <= lip_e * w
                && ga + gb <= lip_g * w;
            let rise =
                settle_matters && ea < tol && eb < tol && (tol - ea) + (tol - eb) <= lip_e * w;
            enter || rise
        };
        let crosses = self.metrics.first_entry.is_none() && self.g(b.1) <= 0.0
            || self.settle.above && settle_matters;
        // Upcoming points, the next one last.
        let mut upcoming = std::mem::take(&mut self.upcoming);
        upcoming.clear();
        upcoming.push(b);
        if crosses || may_hide(self, a, b) {
            for k in (1..PROBES).rev() {
                let t = a.0 + h * k as f64 / PROBES as f64;
                upcoming.push((t, self.error_at(t)));
            }
        }
        let mut looked = upcoming.len();
        let mut prev = a;
        while let Some(&next) = upcoming.last() {
            if looked < MAX_SCAN_POINTS
                && next.0 - prev.0 > MIN_SCAN_WIDTH * h
                && may_hide(self, prev, next)
            {
                let t = 0.5 * (prev.0 + next.0);
                upcoming.push((t, self.error_at(t)));
                looked += 1;
                continue;
            }
            upcoming.pop();
            self.look_at(prev, next);
            prev = next;
        }
        self.upcoming = upcoming;
    }

    /// The sub-interval from `a` to `b` of the current arc, in time order:
    /// the first entry if `b` is the first point inside the set, the
    /// settling candidate if |ẽ| comes down through tol in it.
    fn look_at(&mut self, (ta, ea): (f64, DVec2), (tb, eb): (f64, DVec2)) {
        if self.metrics.first_entry.is_none() && self.g(eb) <= 0.0 {
            // −g goes from < 0 to ≥ 0: the first instant in the set.
            let root = illinois(|t| -self.g(self.error_at(t)), ta, tb, 1e-13);
            self.metrics.first_entry = Some(root);
        }
        let tol = self.settle.tol;
        if self.settle.above && eb.length() < tol && ea.length() >= tol {
            let root = illinois(|t| tol - self.error_at(t).length(), ta, tb, 1e-12);
            self.settle.candidate = Some(root);
        }
        self.settle.observe(eb.length());
    }

    /// The impulsive law's jump, now: the true pose moves by the planned
    /// displacement in its own body frame and turns by the planned angle.
    fn apply_impulse(&mut self, imp: Impulse) {
        let t = self.t;
        self.pose.m += rotate(imp.dm_body, self.heading);
        self.pose.theta += imp.dtheta;
        let (sin, cos) = self.pose.theta.sin_cos();
        self.heading = DVec2::new(cos, sin);
        self.e = self.kinematics(t, (self.pose, self.heading)).e;
        self.metrics.effort_l1 += imp.effort_l1;
        self.update_times.push(t);
        if self.metrics.first_entry.is_none() && self.g(self.e) <= 0.0 {
            self.metrics.first_entry = Some(t);
        }
        self.settle.observe_point(t, self.e.length());
    }

    /// Command `c` starts acting now.
    fn act(&mut self, c: Command) {
        let t = self.t;
        self.commands += 1;
        if let Some(imp) = c.impulse {
            self.apply_impulse(imp);
        }
        if c.mode == Mode::Inside && c.impulse.is_none() {
            self.inside_commands += 1;
        }
        let m = &mut self.metrics;
        m.peak_v = m.peak_v.max(c.executed.v.abs());
        m.peak_omega = m.peak_omega.max(c.executed.omega.abs());
        m.peak_v_commanded = m.peak_v_commanded.max(c.commanded.v.abs());
        m.peak_omega_commanded = m.peak_omega_commanded.max(c.commanded.omega.abs());
        if c.mode != self.mode {
            if t > 0.0 {
                let e = self.e;
                self.transitions.push(Transition {
                    t,
                    from: self.mode,
                    to: c.mode,
                    e,
                });
                self.metrics.switches += 1;
            }
            self.mode = c.mode;
        }
        self.current = Some(c);
    }
}

/// Simulates the digital loop of `problem` (which must have `digital`).
pub(crate) fn simulate_digital(
    problem: &Problem,
    digital: &Digital,
    opts: &SimOptions,
    sink: &mut dyn SampleSink,
) -> Result<Run, SimError> {
    let n = opts.sample_count();
    let t_stop = opts.t_end.max((n - 1) as f64 * opts.sample_dt);
    let pose0 = problem.robot.initial;
    let kin0 = Kinematics::new(
        &problem.reference,
        problem.robot.d,
        0.0,
        pose0.m,
        pose0.theta,
    );
    let c = &problem.controller;
    let mut metrics = Metrics {
        updates: Some(0),
        ..Metrics::default()
    };
    if c.set.g(c.rho, kin0.e) <= 0.0 {
        metrics.first_entry = Some(0.0);
    }
    let disturbance = problem.disturbance.filter(|w| !w.is_zero());
    let drift_bound = disturbance.map_or(0.0, |w| {
        DVec2::new(w.vx, w.vy).length() + DVec2::new(w.vx_amp, w.vy_amp).length()
    });
    let drift_accel = disturbance.map_or(0.0, |w| {
        std::f64::consts::TAU * w.frequency.abs() * DVec2::new(w.vx_amp, w.vy_amp).length()
    });
    let mut lp = Loop {
        problem,
        opts,
        disturbance,
        t: 0.0,
        pose: pose0,
        heading: kin0.heading,
        e: kin0.e,
        p: kin0.p,
        p_dot: problem.reference.velocity(0.0),
        oscillator: problem.reference.oscillator(),
        steady_drift: match disturbance {
            None => Some(DVec2::ZERO),
            Some(w) if w.vx_amp == 0.0 && w.vy_amp == 0.0 => Some(DVec2::new(w.vx, w.vy)),
            Some(_) => None,
        },
        // v_max bounds each component of Ṗ: |Ṗ| ≤ √2·v_max.
        rate_bound: std::f64::consts::SQRT_2 * problem.reference.v_max() + drift_bound,
        accel_bound: problem.reference.a_max() + drift_accel,
        current: None,
        mode: Mode::Off,
        metrics,
        transitions: Vec::new(),
        settle: Settle::new(kin0.e.length(), opts.settle_tol),
        segments: 0,
        commands: 0,
        upcoming: Vec::new(),
        evaluations: Cell::new(0),
        update_times: Vec::new(),
        inside_commands: 0,
    };
    let mut out = Output::new(sink, n as usize, opts.sample_dt);
    if let Trigger::Event {
        sigma,
        epsilon,
        min_interval,
    } = digital.trigger
    {
        let rule = trigger::Rule {
            sigma,
            epsilon,
            min_interval,
        };
        trigger::run(&mut lp, digital, rule, t_stop, &mut out)?;
    }
    let mut pending: VecDeque<Command> = VecDeque::new();
    let (mut j_measure, mut j_act) = (0u64, 0u64);
    let tau = digital.delay;
    // Periodic sampling (an event-triggered run has reached t_stop).
    while lp.t < t_stop {
        let t_measure = digital.sample_time(j_measure);
        let t_act = digital.sample_time(j_act) + tau;
        let t_next = t_measure.min(t_act);
        if t_next >= t_stop {
            lp.advance(t_stop, &mut out)?;
            break;
        }
        if lp.segments >= lp.opts.max_steps {
            return Err(SimError::TooManySteps {
                max: lp.opts.max_steps,
                t: lp.t,
            });
        }
        lp.advance(t_next, &mut out)?;
        if t_measure == t_next {
            let cmd = match impulsive_command(problem, digital, j_measure, lp.pose)? {
                Some(cmd) => cmd,
                None => command(problem, t_measure, digital.noise(j_measure), lp.pose),
            };
            // The rest command is no command: the actuators hold zero (the
            // impulsive law's count is set at the end).
            if cmd.mode != Mode::Off {
                lp.metrics.updates = lp.metrics.updates.map(|n| n + 1);
            }
            pending.push_back(cmd);
            j_measure += 1;
        }
        if t_act == t_next {
            if let Some(cmd) = pending.pop_front() {
                lp.act(cmd);
            }
            j_act += 1;
        }
    }
    // The last samples (t ≤ t_stop) and the end point.
    out.emit_until(t_stop, true, |ts| lp.sample(ts));
    lp.settle.observe_point(lp.t, lp.e.length());

    let mut metrics = lp.metrics;
    metrics.settling_time = lp.settle.result();
    let total: f64 = metrics.time_in_mode.iter().sum();
    if total > 0.0 {
        metrics.active_fraction = 1.0 - metrics.time_in_mode[Mode::Off.index()] / total;
        metrics.saturated_fraction = metrics.time_saturated / total;
    } else {
        metrics.active_fraction = 1.0;
    }
    if problem.schedule.is_impulsive() && c.kind == ControllerKind::Intermittent {
        // Impulses and the commands of (3.1): the zero input in between
        // sends nothing.
        metrics.updates = Some(lp.update_times.len() as u64 + lp.inside_commands);
    }
    Ok(Run {
        samples: Vec::new(),
        transitions: lp.transitions,
        contractions: Vec::new(),
        metrics,
        theorem: TheoremCheck::evaluate(problem),
        stats: SolverStats {
            accepted: lp.segments,
            rejected: 0,
            evaluations: lp.evaluations.get(),
            events: lp.commands,
        },
        update_times: lp.update_times,
    })
}

/// What the test of the error integrals compares them with: each arc's
/// integrals by a fine composite Gauss–Legendre rule of the closed-form
/// |ẽ|, recorded on this thread while `start` has been called.
#[cfg(test)]
mod audit {
    use std::cell::RefCell;

    /// The sums of the reference integrals, the arcs the Hermite rule took
    /// and the worst difference of its values on them, in units of 1e-12
    /// of the value plus the rounding of |ẽ| over the arc.
    #[derive(Clone, Copy, Debug, Default)]
    pub struct Audit {
        pub iae: f64,
        pub ise: f64,
        /// The sums of the adaptive quadrature's values.
        pub adaptive_iae: f64,
        pub adaptive_ise: f64,
        pub arcs: u64,
        pub hermite_arcs: u64,
        pub worst_iae: f64,
        pub worst_ise: f64,
    }

    thread_local! {
        static AUDIT: RefCell<Option<Audit>> = const { RefCell::new(None) };
    }

    pub fn start() {
        AUDIT.with(|a| *a.borrow_mut() = Some(Audit::default()));
    }

    pub fn take() -> Option<Audit> {
        AUDIT.with(|a| a.borrow_mut().take())
    }

    /// 5-point Gauss–Legendre on each of `PANELS` equal panels.
    const PANELS: usize = 400;

    pub fn record(
        error: &dyn Fn(f64) -> f64,
        (t0, t1): (f64, f64),
        rounding: f64,
        hermite: Option<(f64, f64)>,
        adaptive: (f64, f64),
    ) {
        AUDIT.with(|a| {
            let mut a = a.borrow_mut();
            let Some(a) = a.as_mut() else { return };
            let x = [
                0.0,
                (5.0f64 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0,
                (5.0f64 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt() / 3.0,
            ];
            let w = [
                128.0 / 225.0,
                (322.0 + 13.0 * 70.0f64.sqrt()) / 900.0,
                (322.0 - 13.0 * 70.0f64.sqrt()) / 900.0,
            ];
            let (mut iae, mut ise, mut largest) = (0.0, 0.0, 0.0f64);
            let width = (t1 - t0) / PANELS as f64;
            for i in 0..PANELS {
                let mid = t0 + (i as f64 + 0.5) * width;
                let half = 0.5 * width;
                for k in 0..3 {
                    let nodes: &[f64] = if k == 0 { &[0.0] } else { &[-1.0, 1.0] };
                    for sign in nodes {
                        let e = error(mid + sign * x[k] * half);
                        largest = largest.max(e);
                        iae += w[k] * half * e;
                        ise += w[k] * half * e * e;
                    }
                }
            }
            a.iae += iae;
            a.ise += ise;
            a.adaptive_iae += adaptive.0;
            a.adaptive_ise += adaptive.1;
            a.arcs += 1;
            if let Some((hi, hs)) = hermite {
                a.hermite_arcs += 1;
                // In units of 1e-12 of the value plus the rounding of |ẽ|
                // (which limits the reference as much).
                a.worst_iae = a
                    .worst_iae
                    .max((hi - iae).abs() / (1e-12 * iae.abs() + rounding));
                let floor = 2.0 * rounding * largest;
                a.worst_ise = a
                    .worst_ise
                    .max((hs - ise).abs() / (1e-12 * ise.abs() + floor));
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// IAE and ISE of the digital presets (and of GRITSbot with a delay,
    /// noise and a constant drift) within 1e-11 relative of a fine
    /// composite Gauss–Legendre quadrature (400 panels of 5 points per
    /// arc) of the closed-form |ẽ|; on each arc the Hermite rule takes,
    /// within 1e-12 of the value plus the rounding of |ẽ| (64 ulp of the
    /// positions, which limits the reference as much: late in turtlebot3
    /// |ẽ| is 1e-7 m and the two differ by 1e-16 m on it, an ulp of P).
    #[test]
    #[allow(clippy::print_stderr, reason = "the numbers, for `--nocapture`")]
    fn the_error_integrals_match_a_fine_reference_quadrature() {
        use crate::scenario::Scenario;
        let cases: [(&str, &[&str]); 6] = [
            ("gritsbot", &[]),
            ("turtlebot3", &[]),
            (
                "gritsbot",
                &[
                    "delay=0.01",
                    "digital.noise_position=0.002",
                    "digital.noise_heading=0.01",
                ],
            ),
            (
                "turtlebot3",
                &[
                    "delay=0.02",
                    "digital.noise_position=0.003",
                    "disturbance.vx=0.01",
                ],
            ),
            // A sinusoidal drift: the adaptive quadrature.
            (
                "gritsbot",
                &["disturbance.vx_amp=0.01", "disturbance.frequency=0.5"],
            ),
            // Arcs of 0.3 s: the Hermite rule refuses some.
            (
                "gritsbot",
                &["digital.sample_period=0.3", "period=0.6", "width=0.3"],
            ),
        ];
        // Every arc of the presets by the Hermite rule, none with the
        // sinusoidal drift, and all but one of the 0.3 s arcs refused.
        let hermite = [Some(1.0), Some(1.0), Some(1.0), Some(1.0), Some(0.0), None];
        for ((name, sets), share) in cases.into_iter().zip(hermite) {
            let s = Scenario::shipped(name, sets).unwrap_or_else(|e| panic!("{e}"));
            audit::start();
            let run =
                crate::sim::simulate(&s.problem, &s.options).unwrap_or_else(|e| panic!("{e}"));
            let a = audit::take().unwrap_or_default();
            let m = &run.metrics;
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
            eprintln!(
                "{name} {sets:?}: {} arcs, {} by the Hermite rule; iae {:e}, ise {:e} off \
                 (adaptive alone: {:e}, {:e}); worst arc {:e}, {:e}",
                a.arcs,
                a.hermite_arcs,
                rel(m.iae, a.iae),
                rel(m.ise, a.ise),
                rel(a.adaptive_iae, a.iae),
                rel(a.adaptive_ise, a.ise),
                a.worst_iae,
                a.worst_ise
            );
            assert!(a.arcs > 60, "{a:?}");
            let taken = a.hermite_arcs as f64 / a.arcs as f64;
            match share {
                Some(share) => assert_eq!(taken, share, "{name} {sets:?}: {a:?}"),
                None => assert!(taken < 0.1, "{name} {sets:?}: {a:?}"),
            }
            assert!(
                rel(m.iae, a.iae) <= 1e-11,
                "{name} {sets:?}: iae {} vs {}",
                m.iae,
                a.iae
            );
            assert!(
                rel(m.ise, a.ise) <= 1e-11,
                "{name} {sets:?}: ise {} vs {}",
                m.ise,
                a.ise
            );
            assert!(
                a.worst_iae <= 1.0 && a.worst_ise <= 1.0,
                "{name} {sets:?}: {a:?}"
            );
        }
    }

    /// |ẽ(u)| = 1 − k(u − u*)² (ẽ on a fixed line) peaks at u*, found from
    /// the Taylor coefficients at the ends to rounding, from either end;
    /// the Hermite rule integrates it (degree 2) and its square (degree 4)
    /// exactly.
    #[test]
    fn the_interior_maximum_and_the_hermite_rule_on_a_parabola() {
        let (k, h) = (3.0, 0.033);
        for at in [0.004, 0.013, 0.0165, 0.029] {
            let taylor = |u: f64| {
                let x = u - at;
                let zero = DVec2::ZERO;
                ErrorTaylor::new([
                    DVec2::new(1.0 - k * x * x, 0.0),
                    DVec2::new(-2.0 * k * x, 0.0),
                    DVec2::new(-k, 0.0),
                    zero,
                    zero,
                ])
            };
            let (a, b) = (taylor(0.0), taylor(h));
            let found = interior_maximum(&a, &b, h);
            assert!((found - at).abs() < 1e-15, "{at}: {found}");
            let (iae, ise) = hermite_integrals(&a, &b, h, 0.0).unwrap_or_default();
            // ∫_0^h (1 − k x²) du and ∫ (1 − k x²)² du with x = u − at.
            let cube = |x: f64| x * x * x;
            let fifth = |x: f64| x * x * x * x * x;
            let (x0, x1) = (-at, h - at);
            let want_iae = h - k * (cube(x1) - cube(x0)) / 3.0;
            let want_ise =
                h - 2.0 * k * (cube(x1) - cube(x0)) / 3.0 + k * k * (fifth(x1) - fifth(x0)) / 5.0;
            assert!(
                (iae - want_iae).abs() <= 1e-15 * want_iae,
                "{iae} vs {want_iae}"
            );
            assert!(
                (ise - want_ise).abs() <= 1e-15 * want_ise,
                "{ise} vs {want_ise}"
            );
        }
    }

    /// Below 1e-4 the series agrees with sin(x)/x (which rounds twice) to
    /// 2 ulp, at x = 0 it is 1, and above it is the quotient itself.
    #[test]
    fn sinc_is_sin_over_x_to_rounding() {
        assert_eq!(sinc(0.0, 0.0), 1.0);
        for x in [9.999e-5_f64, -9.5e-5, 7e-5, 3e-5, 1e-5, 1e-7] {
            let quotient = x.sin() / x;
            let series = sinc(x, x.sin());
            assert!(
                (series - quotient).abs() <= 2.0 * f64::EPSILON,
                "x = {x:e}: {series} vs {quotient}"
            );
            // Where x²/6 is far above the tolerance, the series is used.
            if x.abs() >= 1e-5 {
                assert!(1.0 - series > 1e-11, "x = {x:e}");
            }
        }
        for x in [1e-4_f64, 0.3, -2.0] {
            assert_eq!(sinc(x, x.sin()), x.sin() / x);
        }
    }
}
