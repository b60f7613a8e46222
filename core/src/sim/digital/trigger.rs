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
//! kT + Δ_k (the law switches there; with PETC at the first sample after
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
/// that rate times tb − ta, f stays below 0. Points are looked at left
/// first, halving every sub-interval the bound does not clear (down to
/// `MIN_SCAN_WIDTH` of the span, at most `MAX_SCAN_POINTS`) and every
/// bracket f(ta) < 0 ≤ f(tb) longer than `BRACKET`; the zero in the first
/// bracket is located by Illinois to 1e-14 s, at its end where f ≥ 0.
fn find_trigger(lp: &Loop<'_>, rule: &Rule, last: &Last, horizon: f64) -> Option<f64> {
    let from = earliest(last, rule).max(lp.t);
    if from > horizon {
        return None;
    }
    let problem = lp.problem;
    // (t, f(t), |ẽ(t)|) on the arc.
    let point = |t: f64| -> (f64, f64, f64) {
        lp.evaluations.set(lp.evaluations.get() + 1);
        let (pose, _) = lp.state_at(t);
        let e = measured_error(problem, t, pose, last.noise);
        (t, rule.margin(e, last.e), e.length())
    };
    let start = point(from);
    if start.1 >= 0.0 && from > last.t {
        return Some(from);
    }
    let span = horizon - from;
    if span <= 0.0 {
        return None;
    }
    let (u, _) = lp.input();
    let turn = (u.omega + lp.disturbance.map_or(0.0, |w| w.omega)).abs();
    let a = u.v.abs() + turn * problem.robot.d.abs() + lp.rate_bound;
    // |df/dt| on [ta, tb], from |ẽ(ta)|.
    let lip = |ta: f64, e_a: f64, tb: f64| -> f64 {
        1.01 * (1.0 + rule.sigma) * (a + turn * (e_a + a * (tb - ta)))
    };
    // Points (t, f, |ẽ|), the next one last.
    let mut upcoming: Vec<(f64, f64, f64)> = vec![point(horizon)];
    for k in (1..PROBES).rev() {
        upcoming.push(point(from + span * k as f64 / PROBES as f64));
    }
    let mut looked = upcoming.len();
    let mut prev = start;
    while let Some(&next) = upcoming.last() {
        let w = next.0 - prev.0;
        let halve = if next.1 >= 0.0 {
            w > BRACKET
        } else {
            looked < MAX_SCAN_POINTS
                && w > MIN_SCAN_WIDTH * span
                && -prev.1 - next.1 <= lip(prev.0, prev.2, next.0) * w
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
    None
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
