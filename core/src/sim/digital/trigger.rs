//! Event-triggered control in the digital loop (`digital.trigger =
//! "event"`): the relative-threshold rule.
//!
//! The command computed from the error ẽ_k measured at the last update t_k
//! is held, and a new one is sent at the first t ≥ t_k + min_interval where
//! f(t) = |ẽ(t) − ẽ_k| − σ|ẽ(t)| − ε ≥ 0. Without a sample period the rule
//! is watched continuously: f is evaluated on the exact arc and its first
//! zero located by root finding (Illinois) inside a bracket that a
//! Lipschitz bound on f proves holds no earlier zero. With a sample period
//! it is checked at the sample instants j·Ts only (periodic event-triggered
//! control, PETC).
//!
//! With the paper's law, while the last update's command is not the
//! rest command, an update is also sent at each window boundary kT and
//! kT + Δ_k (the law switches there; with PETC at the first sample at or after
//! one), and none during a rest interval: the rule is armed only while the
//! law is on. Each update measures the error afresh (noise index: the
//! sample index j with PETC, the update count without a sample period) and
//! restarts ẽ_k; between updates the rule compares the pose measured with
//! the last update's noise, so ẽ(t_k) = ẽ_k exactly. A command computed at
//! t_k acts from t_k + τ.

use std::collections::VecDeque;

use glam::DVec2;

use super::{command, Command, Loop, MAX_SCAN_POINTS, MIN_SCAN_WIDTH, PROBES};
use crate::sim::hybrid::accumulate::Output;
use crate::sim::hybrid::events::illinois;
use crate::sim::hybrid::SimError;
use crate::sim::model::{ControllerKind, InsideLaw, Kinematics, Mode, Pose, Problem};
use crate::sim::robot::Digital;

/// A bracket [a, b] with f(a) < 0 ≤ f(b) is halved until it is at most this
/// long (s) before its zero is located: a zero of f earlier in it would need
/// f to rise through 0 and fall back within it.
const BRACKET: f64 = 1e-6;

/// The relative-threshold rule's parameters.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rule {
    /// σ ∈ [0, 1).
    pub sigma: f64,
    /// ε ≥ 0 (m).
    pub epsilon: f64,
    /// The least time between two updates (s).
    pub min_interval: f64,
}

impl Rule {
    /// f = |ẽ − ẽ_k| − σ|ẽ| − ε: the rule fires where f ≥ 0.
    fn margin(&self, e: DVec2, e_k: DVec2) -> f64 {
        (e - e_k).length() - self.sigma * e.length() - self.epsilon
    }
}

/// A point of the search: (t, f, |ẽ|, |dẽ/dt|).
type Point = (f64, f64, f64, f64);

/// The last update.
#[derive(Clone, Copy, Debug)]
struct Last {
    t: f64,
    /// The error it measured: the rule's ẽ_k.
    e: DVec2,
    /// Its measurement noise, kept by the continuous rule's measurements.
    noise: (f64, f64, f64),
    /// The mode of the command it sent.
    mode: Mode,
    /// Whether t lies in a control interval of the schedule.
    on: bool,
}

/// The error computed from `pose` measured with `noise` at t, as
/// [`command`] computes it.
fn measured_error(
    problem: &Problem,
    t: f64,
    pose: Pose,
    (dx, dy, dtheta): (f64, f64, f64),
) -> DVec2 {
    Kinematics::new(
        &problem.reference,
        problem.robot.d,
        t,
        pose.m + DVec2::new(dx, dy),
        pose.theta + dtheta,
    )
    .e
}

/// The schedule's window at t: (k, whether t is in [kT, kT + Δ_k)), by the
/// rule [`command`] applies (1e-9·T on the side of the rest interval).
fn window(problem: &Problem, t: f64) -> (u64, bool) {
    let s = &problem.schedule;
    let period = s.period();
    let k = (t / period + 1e-9).floor().max(0.0) as u64;
    let phase = t - s.period_start(k);
    (k, phase < s.width(k) - 1e-9 * period)
}

/// The first window boundary after t: kT + Δ_k in a control interval,
/// (k + 1)T in a rest interval.
fn next_boundary(problem: &Problem, t: f64) -> f64 {
    let (k, on) = window(problem, t);
    if on {
        problem.schedule.on_end(k)
    } else {
        problem.schedule.period_start(k + 1)
    }
}

/// Whether the windows send updates after a command of `mode`: with the
/// paper's law outside the set (and inside it too where the inside law has
/// windows), never for the continuous baseline.
fn boundaries_send(problem: &Problem, mode: Mode) -> bool {
    let c = &problem.controller;
    c.kind == ControllerKind::Intermittent
        && (mode != Mode::Inside || c.inside == InsideLaw::Intermittent)
}

/// Whether the rule is armed after `last`: not in a rest interval.
fn armed(problem: &Problem, last: &Last) -> bool {
    let c = &problem.controller;
    match last.mode {
        Mode::Off => false,
        Mode::Inside => {
            c.kind == ControllerKind::Continuous || c.inside == InsideLaw::Continuous || last.on
        }
        Mode::On | Mode::Sliding => true,
    }
}

/// Sends an update at the loop's time, measured with noise index `index`:
/// the command joins `pending`, to act at t + τ.
fn update(
    lp: &mut Loop<'_>,
    digital: &Digital,
    index: u64,
    pending: &mut VecDeque<(f64, Command)>,
) -> Last {
    let problem = lp.problem;
    let t = lp.t;
    let noise = digital.noise(index);
    let cmd = command(problem, t, noise, lp.pose);
    lp.update_times.push(t);
    lp.metrics.updates = Some(lp.metrics.updates.unwrap_or(0) + 1);
    pending.push_back((t + digital.delay, cmd));
    Last {
        t,
        e: measured_error(problem, t, lp.pose, noise),
        noise,
        mode: cmd.mode,
        on: window(problem, t).1,
    }
}

/// Acts the pending commands whose time has come.
fn act_due(lp: &mut Loop<'_>, pending: &mut VecDeque<(f64, Command)>) {
    while let Some(&(t_act, cmd)) = pending.front() {
        if t_act > lp.t {
            break;
        }
        pending.pop_front();
        lp.act(cmd);
    }
}

/// The earliest time ≥ t_k + min_interval whose difference from t_k is not
/// below min_interval after rounding.
fn earliest(last: &Last, rule: &Rule) -> f64 {
    let mut t = last.t + rule.min_interval;
    while t - last.t < rule.min_interval {
        // The next float up (t ≥ 0): f64::next_up is newer than the MSRV.
        t = f64::from_bits(t.to_bits() + 1);
    }
    t
}

/// The first t in [max(now, t_k + min_interval), horizon] on the current
/// arc where the rule fires (never t_k itself), if any.
///
/// Along the arc |dẽ/dt| ≤ |Ṗ − Ṅ| + |Ω||ẽ| ≤ a + |Ω|(|ẽ(ta)| + a·(t − ta))
/// with a = |v| + |Ω||d| + sup|Ṗ| + sup|drift| (the measured pose moves
/// with the true one), so |df/dt| ≤ (1 + σ) times that (1 % on top for
/// rounding). Between two points where f < 0 and −f(ta) − f(tb) exceeds
/// that rate times tb − ta, f stays below 0; so it does where the
/// second-order bound from ta (the exact |ė(ta)| and a bound on |ë|) keeps
/// it below 0, which clears far more where the error barely moves. Points are looked at left
/// first, halving every sub-interval the bound does not clear (down to
/// `MIN_SCAN_WIDTH` of the span, at most `MAX_SCAN_POINTS`) and every
/// bracket f(ta) < 0 ≤ f(tb) longer than `BRACKET`, in chunks of doubling
/// length; the zero in the first bracket is located by Illinois to 1e-14 s,
/// at its end where f ≥ 0.
fn find_trigger(lp: &Loop<'_>, rule: &Rule, last: &Last, horizon: f64) -> Option<f64> {
    let from = earliest(last, rule).max(lp.t);
    if from > horizon {
        return None;
    }
    let problem = lp.problem;
    let d = problem.robot.d;
    let (u, _) = lp.input();
    let omega = u.omega + lp.disturbance.map_or(0.0, |w| w.omega);
    let turn = omega.abs();
    // (t, f(t), |ẽ(t)|, |dẽ/dt|(t)) on the arc: ė = R(−θm)(Ṗ − Ṅm) − Ω·J·ẽ
    // with Ṅm = v·(cos θ, sin θ) + drift + dΩ·(−sin θm, cos θm).
    let point = |t: f64| -> Point {
        lp.evaluations.set(lp.evaluations.get() + 1);
        let (pose, heading) = lp.state_at(t);
        let (dx, dy, dtheta) = last.noise;
        let kin = Kinematics::new(
            &problem.reference,
            d,
            t,
            pose.m + DVec2::new(dx, dy),
            pose.theta + dtheta,
        );
        let drift = lp.disturbance.map_or(DVec2::ZERO, |w| w.drift_in_world(t));
        let n_dot = heading * u.v + drift + kin.heading.perp() * (d * omega);
        let w = problem.reference.velocity(t) - n_dot;
        let (c, s) = (kin.heading.x, kin.heading.y);
        let body = DVec2::new(c * w.x + s * w.y, -s * w.x + c * w.y);
        let e_dot = body - omega * kin.e.perp();
        (
            t,
            rule.margin(kin.e, last.e),
            kin.e.length(),
            e_dot.length(),
        )
    };
    let start = point(from);
    if start.1 >= 0.0 && from > last.t {
        return Some(from);
    }
    if horizon <= from {
        return None;
    }
    // |d|ẽ|/dt| ≤ |Ṗ − Ṅ| ≤ a, |d(Ṗ − Ṅ)/dt| ≤ accel.
    let a = u.v.abs() + turn * d.abs() + lp.rate_bound;
    let accel = lp.accel_bound + turn * (u.v.abs() + d.abs() * turn);
    let slack = 1.01 * (1.0 + rule.sigma);
    // Whether f < 0 all over [p, q] (both below 0): by the Lipschitz bound
    // from both ends, or by the second-order bound from p:
    // f ≤ f(p) + (1 + σ)(|ė(p)|·h + ½·M2·h²) with |ë| ≤ M2 = accel + |Ω|a +
    // |Ω|(a + |Ω||ẽ|max) (ë = R(−θ)(P̈ − N̈) − ΩJR(−θ)(Ṗ − Ṅ) − ΩJė).
    let cleared = |p: &Point, q: &Point| -> bool {
        let h = q.0 - p.0;
        let e_max = p.2 + a * h;
        let lip = slack * (a + turn * e_max);
        let m2 = accel + turn * a + turn * (a + turn * e_max);
        -p.1 - q.1 > lip * h || p.1 + slack * (p.3 * h + 0.5 * m2 * h * h) < 0.0
    };
    let lip = |ta: f64, e_a: f64, tb: f64| -> f64 { slack * (a + turn * (e_a + a * (tb - ta))) };
    // The arc is scanned in chunks, each twice as long as the one before,
    // the first 4·(−f)/|df/dt| from its start (the rule cannot fire in the
    // first quarter of it), so that the search does not start from probes
    // spread over a long arc.
    let mut width = (4.0 * -start.1 / lip(from, start.2, from)).max(BRACKET);
    let mut prev = start;
    // Points (t, f, |ẽ|), the next one last.
    let mut upcoming: Vec<Point> = Vec::new();
    loop {
        let chunk_start = prev.0;
        let end = (chunk_start + width).min(horizon);
        let span = end - chunk_start;
        upcoming.clear();
        upcoming.push(point(end));
        for k in (1..PROBES).rev() {
            upcoming.push(point(chunk_start + span * k as f64 / PROBES as f64));
        }
        let mut looked = upcoming.len();
        while let Some(&next) = upcoming.last() {
            let w = next.0 - prev.0;
            let halve = if next.1 >= 0.0 {
                w > BRACKET
            } else {
                looked < MAX_SCAN_POINTS && w > MIN_SCAN_WIDTH * span && !cleared(&prev, &next)
            };
            if halve {
                let t = 0.5 * (prev.0 + next.0);
                if t > prev.0 && t < next.0 {
                    upcoming.push(point(t));
                    looked += 1;
                    continue;
                }
            }
            if next.1 >= 0.0 {
                let tol = 1e-14_f64.max(4.0 * f64::EPSILON * next.0.abs());
                return Some(illinois(|t| point(t).1, prev.0, next.0, tol));
            }
            upcoming.pop();
            prev = next;
        }
        if end >= horizon {
            return None;
        }
        width *= 2.0;
    }
}

/// Runs the event-triggered loop from t = 0 (an update there) to `t_stop`.
pub(super) fn run(
    lp: &mut Loop<'_>,
    digital: &Digital,
    rule: Rule,
    t_stop: f64,
    out: &mut Output<'_>,
) -> Result<(), SimError> {
    let problem = lp.problem;
    let mut pending: VecDeque<(f64, Command)> = VecDeque::new();
    let mut last = update(lp, digital, 0, &mut pending);
    act_due(lp, &mut pending);
    // The next sample (PETC) or the next update's noise index.
    let mut next_index = 1u64;
    let mut rounds = 0u64;
    loop {
        rounds += 1;
        if rounds > lp.opts.max_steps {
            return Err(SimError::TooManySteps {
                max: lp.opts.max_steps,
                t: lp.t,
            });
        }
        let t_act = pending.front().map_or(f64::INFINITY, |p| p.0);
        let boundaries = boundaries_send(problem, last.mode);
        if digital.is_sampled() {
            let t_sample = digital.sample_time(next_index);
            let t_next = t_sample.min(t_act);
            if t_next >= t_stop {
                return lp.advance(t_stop, out);
            }
            lp.advance(t_next, out)?;
            if t_sample == t_next {
                let j = next_index;
                next_index += 1;
                let boundary = boundaries && window(problem, t_sample) != window(problem, last.t);
                let fires = armed(problem, &last)
                    && t_sample - last.t >= rule.min_interval
                    && rule.margin(
                        measured_error(problem, t_sample, lp.pose, digital.noise(j)),
                        last.e,
                    ) >= 0.0;
                if boundary || fires {
                    last = update(lp, digital, j, &mut pending);
                }
            }
        } else {
            let t_bound = if boundaries {
                next_boundary(problem, last.t)
            } else {
                f64::INFINITY
            };
            let horizon = t_act.min(t_bound).min(t_stop);
            let fired = if armed(problem, &last) {
                find_trigger(lp, &rule, &last, horizon)
            } else {
                None
            };
            let t_next = fired.unwrap_or(horizon);
            if t_next >= t_stop {
                return lp.advance(t_stop, out);
            }
            lp.advance(t_next, out)?;
            if fired.is_some() || t_next == t_bound {
                last = update(lp, digital, next_index, &mut pending);
                next_index += 1;
            }
        }
        act_due(lp, &mut pending);
    }
}
