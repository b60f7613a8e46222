//! The driver: [`Integration`] advances the state piece by piece, handles
//! events and switching instants, and accounts each step.

use glam::DVec2;

use super::accumulate::{Output, Settle};
use super::events::{find_event, illinois, probe, refine_event, Probes, EVERY_FN};
use super::regime::{Decision, Point, Regime, Simulator, MAX_EVENT_FNS, PROBES, SAT_BASE};
use super::{
    Metrics, PeriodContraction, Run, Sample, SampleSink, SimError, SimOptions, SolverStats,
    Transition,
};
use crate::sim::impulse;
use crate::sim::model::{ControllerKind, Mode, Problem};
use crate::sim::schedule::Schedule;
use crate::sim::solver::{
    dopri5_step, initial_step, next_step_size, State, Step, EFFORT_L1, EFFORT_L2, THETA, X_M, Y_M,
};
use crate::sim::theorem::TheoremCheck;

/// The mutable state of one simulation, advanced piece by piece.
pub(super) struct Integration<'a> {
    sim: Simulator<'a>,
    opts: &'a SimOptions,
    theorem: TheoremCheck,
    /// Current time, state and regime.
    t: f64,
    y: State,
    regime: Regime,
    /// f(t, y) in the current regime (FSAL).
    f0: State,
    /// Proposed next step size.
    h: f64,
    /// The next step is the first of a piece (its start is a new point).
    fresh_piece: bool,
    /// In the next step, the event functions of these bits (bit i for
    /// function i) that start past their thresholds fire only above their
    /// start values, so that an event does not fire again at that instant:
    /// all of them after an event at the step's start that changed nothing;
    /// only the flipped one after a limit's event there, unless more limits
    /// than there are event functions flipped at that instant (then all).
    floors_from_start: u32,
    /// The error entered the box, but a face within
    /// [`FACE_TOL`](super::regime::FACE_TOL) (at a corner, the other face)
    /// has the verdict "outside" (see
    /// [`Decision::held_outside`](super::regime::Decision::held_outside)),
    /// so the regime stayed outside: until
    /// the regime changes or a probe sees the error outside the box again,
    /// it re-enters only `FACE_TOL` deep (see [`find_event`]).
    hold_outside: bool,
    /// Limit flips at a step's start, at one instant: the instant and how
    /// many (see [`handle_event`](Self::handle_event)).
    flips_at_start: (f64, usize),
    out: Output<'a>,
    metrics: Metrics,
    transitions: Vec<Transition>,
    contractions: Vec<PeriodContraction>,
    stats: SolverStats,
    settle: Settle,
    /// (k, V(kT)) while period k is being spent wholly outside the set.
    watch: Option<(u64, f64)>,
    /// Mode changes in a burst (Zeno guard).
    zeno: ZenoGuard,
    /// The impulsive limit's impulses so far, and their instants.
    impulses: u64,
    update_times: Vec<f64>,
}

impl<'a> Integration<'a> {
    pub(super) fn new(
        problem: &'a Problem,
        opts: &'a SimOptions,
        sink: &'a mut dyn SampleSink,
    ) -> Self {
        let mut sim = Simulator::new(problem);
        let init = problem.robot.initial;
        let y: State = [init.m.x, init.m.y, init.theta, 0.0, 0.0];
        let regime = sim.initial_regime(&y);
        sim.refresh_sat(0.0, &y, regime);
        let kin0 = sim.kinematics(0.0, &y);
        let mut metrics = Metrics::default();
        if regime.in_set() {
            metrics.first_entry = Some(0.0);
        }
        let watch = match regime {
            Regime::Outside { k: 0, on: true, .. }
            | Regime::Windows {
                k: 0,
                on: true,
                inside: false,
                ..
            } => Some((0, kin0.lyapunov())),
            // The impulsive limit: period 0 starts with the impulse at t = 0
            // (V is taken before it, as at every kT).
            Regime::Outside { k: 0, .. } if problem.schedule.is_impulsive() => {
                Some((0, kin0.lyapunov()))
            }
            _ => None,
        };
        let f0 = sim.field(0.0, &y, regime);
        let h = initial_step(
            &mut |tt, yy| sim.field(tt, yy, regime),
            0.0,
            &y,
            &f0,
            opts.rtol,
            opts.atol,
            opts.h_max,
        );
        Integration {
            theorem: TheoremCheck::evaluate(problem),
            opts,
            t: 0.0,
            y,
            regime,
            f0,
            h,
            fresh_piece: true,
            floors_from_start: 0,
            hold_outside: false,
            flips_at_start: (f64::NAN, 0),
            out: Output::new(sink, opts.sample_count() as usize, opts.sample_dt),
            metrics,
            transitions: Vec::new(),
            contractions: Vec::new(),
            stats: SolverStats::default(),
            settle: Settle::new(kin0.e.length(), opts.settle_tol),
            watch,
            zeno: ZenoGuard::new(&problem.schedule),
            sim,
            impulses: 0,
            update_times: Vec::new(),
        }
    }

    pub(super) fn run(mut self) -> Result<Run, SimError> {
        if let Regime::Outside {
            k: 0, on: false, ..
        } = self.regime
        {
            if self.sim.problem.schedule.is_impulsive() {
                self.impulse(0)?;
            }
        }
        let n = self.opts.sample_count();
        self.advance_to(self.opts.t_end.max((n - 1) as f64 * self.opts.sample_dt))?;
        Ok(self.finish())
    }

    /// Integrates to `t_stop`, piece by piece, taking the switching instants
    /// on the way.
    fn advance_to(&mut self, t_stop: f64) -> Result<(), SimError> {
        while self.t < t_stop {
            let breakpoint = self.sim.breakpoint(self.regime);
            let piece_end = breakpoint.min(t_stop);
            // A switching instant at t_stop itself is taken too: modes are
            // right-continuous, so the last sample at t = kT is on.
            if self.integrate_piece(piece_end)? && (self.t < t_stop || self.t == breakpoint) {
                self.switching_instant()?;
            }
        }
        Ok(())
    }

    /// Integrates towards `piece_end`. Returns true when it got there, false
    /// when an event ended the piece early (the regime has changed).
    pub(super) fn integrate_piece(&mut self, piece_end: f64) -> Result<bool, SimError> {
        let opts = self.opts;
        while self.t < piece_end {
            let used = self.stats.accepted + self.stats.rejected;
            if used >= opts.max_steps {
                return Err(SimError::TooManySteps {
                    max: opts.max_steps,
                    t: self.t,
                });
            }
            self.zeno
                .observe_steps(used, self.t, (opts.max_steps / 10).max(10_000))?;
            let (t, regime) = (self.t, self.regime);
            let remaining = piece_end - t;
            let mut h_try = self.h.min(opts.h_max);
            let last = h_try >= remaining || remaining - h_try < 0.01 * h_try;
            if last {
                h_try = remaining;
            }
            let sim = &mut self.sim;
            let step = dopri5_step(
                &mut |tt, yy| sim.field(tt, yy, regime),
                t,
                &self.y,
                &self.f0,
                h_try,
                opts.rtol,
                opts.atol,
            );
            if !step.err.is_finite() || step.err > 1.0 {
                self.stats.rejected += 1;
                self.h = if step.err.is_finite() {
                    next_step_size(h_try, step.err).min(0.9 * h_try)
                } else {
                    0.1 * h_try
                };
                if self.h < 1e-15 * t.abs().max(1.0) {
                    return Err(SimError::StepSizeUnderflow { t });
                }
                continue;
            }
            self.stats.accepted += 1;
            let t1 = if last { piece_end } else { t + h_try };
            let start = self.fresh_piece.then_some(&self.y);
            let probes = probe(&self.sim, &step, t1, regime, start);
            probes.check_finite()?;
            let event = find_event(
                &self.sim,
                &step,
                t1,
                regime,
                &probes,
                self.floors_from_start,
                self.hold_outside,
            );
            self.floors_from_start = 0;
            if let Some((t_ev, index, level)) = event {
                self.handle_event(&step, t_ev, index, level)?;
                return Ok(false);
            }
            if self.hold_outside {
                let sim = &self.sim;
                self.hold_outside = probes.points.iter().all(|p| sim.g(p.kin.e) <= 0.0);
            }

            self.account(&step, t1, &probes);
            let h_next = next_step_size(h_try, step.err);
            self.h = if last { self.h.max(h_next) } else { h_next };
            self.t = t1;
            self.y = step.y1;
            self.f0 = step.f1;
            self.fresh_piece = false;
            if let Regime::Sliding { face, .. } = regime {
                self.sim.project_onto_face(self.t, &mut self.y, face);
                self.f0 = self.sim.field(self.t, &self.y, regime);
            }
        }
        Ok(true)
    }

    /// An event fired inside `step` at `t_ev` (event function `index`,
    /// root at `level`): end the step there and change regime.
    pub(super) fn handle_event(
        &mut self,
        step: &Step,
        t_ev: f64,
        index: usize,
        level: f64,
    ) -> Result<(), SimError> {
        self.stats.events += 1;
        let regime = self.regime;
        let t0 = self.t;
        // Recompute the step so that it ends exactly at the event, refining
        // the root on the recomputed state itself.
        let t_ev = if t_ev > t0 {
            let (t_ev, s) = refine_event(
                &mut self.sim,
                step,
                &self.y,
                &self.f0,
                t_ev,
                regime,
                (index, level),
                self.opts,
            );
            let start = self.fresh_piece.then_some(&self.y);
            let probes = probe(&self.sim, &s, t_ev, regime, start);
            probes.check_finite()?;
            self.account(&s, t_ev, &probes);
            self.y = s.y1;
            t_ev
        } else {
            t0
        };
        self.t = t_ev;
        if index >= SAT_BASE {
            // A limit started or stopped biting: same regime, new pattern.
            self.sim.flip_sat(t_ev, &self.y, regime, index);
            if t_ev == t0 {
                // At a step's start, the flipped function alone waits until
                // it rises past its start value: where its margin changes
                // sign within an ulp of t, it would flip back and forth at
                // this instant for ever. The other functions are probed as
                // usual, so another limit still past its threshold at the
                // first probe flips here too: when every floor was raised,
                // one whose margin shrank was not flipped for at least that
                // whole step, and its input went unclipped meanwhile.
                let (at, count) = self.flips_at_start;
                let count = if at == t0 { count + 1 } else { 1 };
                self.flips_at_start = (t0, count);
                // Settling takes about one flip a function. Many more means
                // two patterns hand the instant to each other (the state is
                // where the binding limit changes, and each pattern's flow
                // crosses over to the other's side within an ulp): then
                // every function past here waits, as after a no-op, and time
                // moves on.
                self.floors_from_start = if count > MAX_EVENT_FNS {
                    EVERY_FN
                } else {
                    1 << index
                };
            }
            return self.change_regime(regime, false);
        }
        let Decision {
            regime: next,
            held_outside,
        } = match regime {
            Regime::Inside => self.sim.decide_on_boundary(t_ev, &self.y, true),
            Regime::Outside { .. } => self.sim.decide_on_boundary(t_ev, &self.y, false),
            Regime::Continuous { inside } => Regime::Continuous { inside: !inside }.into(),
            // The same law on both sides: only the label changes.
            Regime::Windows {
                k,
                on,
                inv_width,
                inside,
            } => Regime::Windows {
                k,
                on,
                inv_width,
                inside: !inside,
            }
            .into(),
            // Decide by the event that fired, not by re-reading signs that
            // are zero up to rounding at the root.
            Regime::Sliding {
                k, on, inv_width, ..
            } => {
                if index == 0 {
                    // a_in reached 0: the inside law points inwards.
                    Regime::Inside
                } else {
                    // a_out reached 0 (the outside law points outwards), or
                    // the state passed a corner of the box.
                    Regime::Outside { k, on, inv_width }
                }
                .into()
            }
        };
        if next == regime && held_outside {
            // Entered at a corner whose other face has the verdict
            // "outside": −g would fire again at its every rise, a few 1e-15 s
            // apart, for as long as it rises.
            self.hold_outside = true;
        }
        if next == regime && t_ev == t0 {
            // Nothing changes and time did not advance: in the next step the
            // functions already past their thresholds fire only above their
            // start values, so that the loop progresses and a crossing
            // later in that step is still found.
            self.floors_from_start = EVERY_FN;
        }
        self.change_regime(next, true)
    }

    /// At a switching instant kT or kT + Δ_k (only reached while the
    /// schedule matters: outside, or sliding).
    pub(super) fn switching_instant(&mut self) -> Result<(), SimError> {
        let s = &self.sim.problem.schedule;
        let (t, y) = (self.t, self.y);
        let next = match self.regime {
            Regime::Outside {
                k,
                on: true,
                inv_width,
            } => Regime::Outside {
                k,
                on: false,
                inv_width,
            },
            Regime::Outside { k, on: false, .. } => {
                let v_now = self.sim.kinematics(t, &y).lyapunov();
                if let Some((kw, v0)) = self.watch {
                    if kw == k && v0 > 0.0 {
                        self.contractions.push(PeriodContraction {
                            k,
                            ratio: v_now / v0,
                            bound_proof: (-self.theorem.sigma_proof).exp(),
                            bound_printed: (-self.theorem.sigma_printed).exp(),
                        });
                    }
                }
                self.watch = Some((k + 1, v_now));
                if s.is_impulsive() {
                    return self.impulse(k + 1);
                }
                Regime::Outside {
                    k: k + 1,
                    on: true,
                    inv_width: 1.0 / s.width(k + 1),
                }
            }
            Regime::Sliding { face, k, on, .. } => {
                // The outside law jumps: is the face still attractive? (The
                // impulsive limit's on-windows are empty: no impulse on the
                // boundary, which is in the closed set, and its law stays 0.)
                let (k, on) = if on {
                    (k, false)
                } else {
                    (k + 1, !s.is_impulsive())
                };
                let inv_width = self.sim.inv_width(k);
                let kin = self.sim.kinematics(t, &y);
                self.sim.sat = self.sim.fresh_sat(&kin, on, inv_width);
                let (a_in, a_out) = self.sim.face_rates(t, &kin, face, on, inv_width);
                if a_in <= 0.0 {
                    Regime::Inside
                } else if a_out >= 0.0 {
                    Regime::Outside { k, on, inv_width }
                } else {
                    Regime::Sliding {
                        face,
                        k,
                        on,
                        inv_width,
                    }
                }
            }
            Regime::Windows {
                k,
                on: true,
                inv_width,
                inside,
            } => Regime::Windows {
                k,
                on: false,
                inv_width,
                inside,
            },
            Regime::Windows {
                k,
                on: false,
                inside,
                ..
            } => {
                // As outside: a period begun outside the set is watched.
                let v_now = self.sim.kinematics(t, &y).lyapunov();
                if let Some((kw, v0)) = self.watch {
                    if kw == k && v0 > 0.0 {
                        self.contractions.push(PeriodContraction {
                            k,
                            ratio: v_now / v0,
                            bound_proof: (-self.theorem.sigma_proof).exp(),
                            bound_printed: (-self.theorem.sigma_printed).exp(),
                        });
                    }
                }
                self.watch = (!inside).then_some((k + 1, v_now));
                Regime::Windows {
                    k: k + 1,
                    on: true,
                    inv_width: 1.0 / s.width(k + 1),
                    inside,
                }
            }
            regime @ (Regime::Inside | Regime::Continuous { .. }) => regime,
        };
        self.change_regime(next, true)
    }

    /// The impulse at t = kT of the impulsive limit, from outside the set:
    /// the pose jumps by the fast system's flow ([`impulse::jump`]); where
    /// the jump stops on ∂Ωρ the regime is decided there as for an error
    /// arriving from inside (the hand-over happened under the on-window's
    /// law, which points in: (3.1) takes over if it points in too, the error
    /// slides where (3.1) points out and the zero input in, and stays outside
    /// where both point out). An error in the closed set (held outside at a
    /// corner) gets no impulse.
    fn impulse(&mut self, k: u64) -> Result<(), SimError> {
        let t = self.t;
        let outside = Regime::Outside {
            k,
            on: false,
            inv_width: 0.0,
        };
        if self.sim.g(self.sim.kinematics(t, &self.y).e) <= 0.0 {
            return self.change_regime(outside, true);
        }
        let jump = impulse::jump(
            self.sim.problem,
            t,
            DVec2::new(self.y[X_M], self.y[Y_M]),
            self.y[THETA],
        )?;
        self.impulses += 1;
        self.update_times.push(t);
        self.y[X_M] = jump.m.x;
        self.y[Y_M] = jump.m.y;
        self.y[THETA] = jump.theta;
        self.y[EFFORT_L1] += jump.effort_l1;
        let e = self.sim.kinematics(t, &self.y).e;
        self.settle.observe_point(t, e.length());
        if !jump.reached {
            return self.change_regime(outside, true);
        }
        self.stats.events += 1;
        let Decision {
            regime: next,
            held_outside,
        } = self.sim.decide_on_boundary(t, &self.y, true);
        self.change_regime(next, true)?;
        if held_outside && next == outside {
            self.hold_outside = true;
        }
        Ok(())
    }

    /// Enters `next` at the current time; `refresh`: re-read which limits
    /// bite from the state (not after a saturation event, which set them).
    pub(super) fn change_regime(&mut self, next: Regime, refresh: bool) -> Result<(), SimError> {
        let t = self.t;
        let (from, to) = (self.regime.mode(), next.mode());
        if next != self.regime {
            self.hold_outside = false;
        }
        if let Regime::Sliding { face, .. } = next {
            self.sim.project_onto_face(t, &mut self.y, face);
        }
        if refresh {
            self.sim.refresh_sat(t, &self.y, next);
        }
        if !matches!(
            next,
            Regime::Outside { .. } | Regime::Windows { inside: false, .. }
        ) {
            self.watch = None;
        }
        if self.metrics.first_entry.is_none() && next.in_set() {
            self.metrics.first_entry = Some(t);
        }
        if from != to {
            let e = self.sim.kinematics(t, &self.y).e;
            self.transitions.push(Transition { t, from, to, e });
            self.metrics.switches += 1;
            self.zeno.observe(t)?;
        }
        self.regime = next;
        self.f0 = self.sim.field(t, &self.y, next);
        self.fresh_piece = true;
        Ok(())
    }

    /// Accounts a step [t0, t1) in the current regime: samples, metrics,
    /// settling.
    pub(super) fn account(&mut self, step: &Step, t1: f64, probes: &Probes) {
        let (sim, regime, metrics, settle) =
            (&self.sim, self.regime, &mut self.metrics, &mut self.settle);
        metrics.time_in_mode[regime.mode().index()] += t1 - step.t0;
        if sim.saturated(regime) {
            metrics.time_saturated += t1 - step.t0;
        }
        let first = if probes.has_start { 0 } else { 1 };
        // IAE and ISE: Boole's rule (exact to degree 5, like the step) on
        // |ẽ| at the probes, equally spaced over the step on the solution.
        let span = t1 - step.t0;
        let (mut iae, mut ise) = (0.0, 0.0);
        for (p, w) in probes.points.iter().zip(BOOLE) {
            let e2 = p.kin.e.length_squared();
            iae += w * e2.sqrt();
            ise += w * e2;
        }
        metrics.iae += span * iae;
        metrics.ise += span * ise;
        // final_error: the probes in the window, and its start where it
        // falls inside this step (the step's start, a probe point of the
        // step before, is counted there).
        let window = FINAL_WINDOW * self.opts.t_end;
        if t1 >= window {
            if step.t0 < window {
                let e = sim.kinematics(window, &step.dense_at(window)).e.length();
                metrics.final_error = metrics.final_error.max(e);
            }
            for p in &probes.points[first..] {
                if p.t >= window {
                    metrics.final_error = metrics.final_error.max(p.kin.e.length());
                }
            }
        }
        for p in &probes.points[first..] {
            metrics.peak_v = metrics.peak_v.max(p.u.v.abs());
            metrics.peak_omega = metrics.peak_omega.max(p.u.omega.abs());
            metrics.peak_v_commanded = metrics.peak_v_commanded.max(p.cmd.v.abs());
            metrics.peak_omega_commanded = metrics.peak_omega_commanded.max(p.cmd.omega.abs());
        }
        for j in 1..=PROBES {
            let e_prev = probes.points[j - 1].kin.e.length();
            let e_now = probes.points[j].kin.e.length();
            if settle.above && e_now < settle.tol && e_prev >= settle.tol {
                let s = illinois(
                    |s| {
                        settle.tol
                            - sim
                                .kinematics(step.t0 + s * step.h, &step.dense(s))
                                .e
                                .length()
                    },
                    probes.s[j - 1],
                    probes.s[j],
                    (1e-12 / step.h).max(4.0 * f64::EPSILON),
                );
                settle.candidate = Some(step.t0 + s * step.h);
            }
            settle.observe(e_now);
        }
        self.out.emit_until(t1, false, |ts| {
            let ys = if ts == step.t0 {
                probes.y[0]
            } else {
                step.dense_at(ts)
            };
            make_sample(ts, &ys, &sim.point(ts, &ys, regime), regime)
        });
    }

    pub(super) fn finish(mut self) -> Run {
        let (t, y, regime) = (self.t, self.y, self.regime);
        let p_end = self.sim.point(t, &y, regime);
        self.out
            .emit_until(t, true, |ts| make_sample(ts, &y, &p_end, regime));
        self.settle.observe_point(t, p_end.kin.e.length());
        let m = &mut self.metrics;
        m.effort_l2 = y[EFFORT_L2];
        m.effort_l1 = y[EFFORT_L1];
        if t >= FINAL_WINDOW * self.opts.t_end {
            m.final_error = m.final_error.max(p_end.kin.e.length());
        }
        // A continuous-time law sends no discrete commands.
        m.updates = None;
        m.settling_time = self.settle.result();
        let total: f64 = m.time_in_mode.iter().sum();
        m.active_fraction = if total > 0.0 {
            1.0 - m.time_in_mode[Mode::Off.index()] / total
        } else {
            1.0
        };
        m.saturated_fraction = if total > 0.0 {
            m.time_saturated / total
        } else {
            0.0
        };
        let problem = self.sim.problem;
        if problem.schedule.is_impulsive()
            && problem.controller.kind == ControllerKind::Intermittent
        {
            // Finite only where (3.1), a continuous-time law, never acted.
            let t_in = m.time_in_mode[Mode::Inside.index()] + m.time_in_mode[Mode::Sliding.index()];
            m.updates = (t_in == 0.0).then_some(self.impulses);
        }
        self.stats.evaluations = self.sim.evaluations;
        Run {
            samples: Vec::new(),
            transitions: self.transitions,
            contractions: self.contractions,
            metrics: self.metrics,
            theorem: self.theorem,
            stats: self.stats,
            update_times: self.update_times,
        }
    }
}

pub(super) fn make_sample(t: f64, y: &State, p: &Point, regime: Regime) -> Sample {
    Sample {
        t,
        m: DVec2::new(y[X_M], y[Y_M]),
        theta: y[THETA],
        n: p.kin.n,
        p: p.kin.p,
        e: p.kin.e,
        input: p.u,
        commanded: p.cmd,
        lyapunov: p.kin.lyapunov(),
        mode: regime.mode(),
    }
}

/// Boole's rule on [0, 1] at s = 0, 1/4, 1/2, 3/4, 1 (exact to degree 5).
const BOOLE: [f64; PROBES + 1] = [
    7.0 / 90.0,
    32.0 / 90.0,
    12.0 / 90.0,
    32.0 / 90.0,
    7.0 / 90.0,
];
const _: () = assert!(PROBES == 4, "Boole's rule needs the 5 probes");

/// `final_error` is the max of |ẽ| over [FINAL_WINDOW·t_end, t_end].
pub(crate) const FINAL_WINDOW: f64 = 0.9;

/// More mode changes than this within the guard's window are Zeno behaviour.
const ZENO_BURST: usize = 64;

/// The least average step (s) over a stall check's steps, for the usual
/// 1e-9-s window (scaled with it).
const STALL_STEP: f64 = 1e-13;

/// The Zeno guard: more than [`ZENO_BURST`] mode changes within `window`
/// seconds of the first of them end the run with [`SimError::Zeno`], and a
/// tenth of the step budget (at least 10 000 steps) that advances time by
/// less than 1e-13 s a step on average ends it with [`SimError::Stalled`].
/// The window is 1e-9 s, or a thousandth of the schedule's shortest on or
/// off interval where that is shorter: a schedule with a 1e-11 s period
/// switches 200 times in 1e-9 s by itself, and that is no Zeno behaviour.
#[derive(Clone, Copy, Debug)]
pub(super) struct ZenoGuard {
    window: f64,
    /// Time of the burst's first change, and the changes in it so far.
    start: f64,
    count: usize,
    /// Time at the last stall check.
    last_check: f64,
}

impl ZenoGuard {
    pub(super) fn new(schedule: &Schedule) -> Self {
        let (shortest_on, longest_on) = schedule.width_range();
        let shortest = if schedule.is_impulsive() {
            // No on-windows: the impulses are T apart.
            schedule.period()
        } else {
            shortest_on.min(schedule.period() - longest_on).max(0.0)
        };
        ZenoGuard {
            window: 1e-9f64.min(1e-3 * shortest),
            start: f64::NEG_INFINITY,
            count: 0,
            last_check: f64::NEG_INFINITY,
        }
    }

    /// Every `every` steps (accepted and rejected, `steps` in all so far):
    /// time must have advanced since the last check by at least
    /// `every`·[`STALL_STEP`]·(window / 1e-9 s), an average step of 1e-13 s
    /// for the usual window, or the run has stalled (tiny steps at one
    /// instant that are not mode changes, so the burst count does not see
    /// them).
    pub(super) fn observe_steps(&mut self, steps: u64, t: f64, every: u64) -> Result<(), SimError> {
        if steps % every != 0 {
            return Ok(());
        }
        let span = t - self.last_check;
        self.last_check = t;
        let least = every as f64 * STALL_STEP * (self.window / 1e-9);
        if steps > 0 && span < least {
            return Err(SimError::Stalled {
                t,
                steps: every,
                span,
                window: least,
            });
        }
        Ok(())
    }

    /// Counts a mode change at `t` (non-decreasing from call to call).
    pub(super) fn observe(&mut self, t: f64) -> Result<(), SimError> {
        if t - self.start <= self.window {
            self.count += 1;
            if self.count > ZENO_BURST {
                return Err(SimError::Zeno {
                    t,
                    count: self.count,
                    window: self.window,
                });
            }
        } else {
            (self.start, self.count) = (t, 1);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic(period: f64, width: f64) -> Schedule {
        Schedule::Periodic { period, width }
    }

    /// Every `every` steps must have advanced time by 1e-13 s a step on
    /// average since the last check; the steps between checks are not looked
    /// at.
    #[test]
    fn the_stall_guard_needs_time_to_advance_between_checks() {
        let mut guard = ZenoGuard::new(&periodic(0.1, 0.07));
        let every = 10_000;
        guard.observe_steps(0, 0.0, every).unwrap();
        guard.observe_steps(9_999, 0.0, every).unwrap();
        guard.observe_steps(10_000, 2e-9, every).unwrap();
        guard.observe_steps(10_001, 2e-9, every).unwrap();
        match guard.observe_steps(20_000, 2.5e-9, every) {
            Err(SimError::Stalled {
                t,
                steps,
                span,
                window,
            }) => {
                assert_eq!((t, steps), (2.5e-9, 10_000));
                assert!((window - 1e-9).abs() < 1e-24, "{window}");
                assert!((span - 5e-10).abs() < 1e-24, "{span}");
            }
            other => panic!("{other:?}"),
        }
        // Just over 1e-13 s a step is enough; a longer check needs more.
        guard.observe_steps(30_000, 3.6e-9, every).unwrap();
        guard.observe_steps(1_000_000, 1.1e-7, 1_000_000).unwrap();
        assert!(guard.observe_steps(2_000_000, 1.5e-7, 1_000_000).is_err());
        // A 1e-11 s schedule scales it with its window, 1e-3 · 3e-12 s: its
        // own steps of 1e-18 s on average are progress.
        let mut fast = ZenoGuard::new(&periodic(1e-11, 7e-12));
        fast.observe_steps(10_000, 1e-12, every).unwrap();
        fast.observe_steps(20_000, 1e-12 + 1e-14, every).unwrap();
        assert!(fast.observe_steps(30_000, 1e-12 + 1.1e-14, every).is_err());
    }

    /// The 65th change within the window is refused, with the count and the
    /// window; 64 are not, and a change past the window starts a new burst.
    #[test]
    fn the_zeno_guard_counts_a_burst_within_its_window() {
        let mut guard = ZenoGuard::new(&periodic(0.1, 0.07));
        assert_eq!(guard.window, 1e-9);
        for j in 0..64 {
            guard.observe(j as f64 * 1e-11).unwrap();
        }
        match guard.observe(1e-9) {
            Err(SimError::Zeno { t, count, window }) => {
                assert_eq!((t, count, window), (1e-9, 65, 1e-9));
            }
            other => panic!("{other:?}"),
        }
        // Past the window: a new burst of one, then 63 more at one instant.
        let mut guard = ZenoGuard::new(&periodic(0.1, 0.07));
        for j in 0..64 {
            guard.observe(j as f64 * 1e-11).unwrap();
        }
        guard.observe(1.5e-9).unwrap();
        for _ in 0..63 {
            guard.observe(1.5e-9).unwrap();
        }
        assert!(guard.observe(1.5e-9).is_err());
    }

    /// A fast schedule narrows the window to a thousandth of its shortest
    /// interval (on or off), so its own switching is not a burst.
    #[test]
    fn a_fast_schedule_narrows_the_zeno_window() {
        let window = |s: &Schedule| ZenoGuard::new(s).window;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        // The off interval (3e-12 s) is the shorter, then the on one (2e-12 s).
        assert!(close(window(&periodic(1e-11, 7e-12)), 3e-15));
        assert!(close(window(&periodic(1e-11, 2e-12)), 2e-15));
        // A list: the shortest of every width and every rest (1e-10 s).
        let list = Schedule::List {
            period: 1e-9,
            widths: vec![5e-10, 9e-10, 3e-10],
        };
        assert!(close(window(&list), 1e-13));
    }
}

/// The corner rule's hold, on a state placed by hand: the first step and
/// the regime of such a state are not reachable from `simulate`'s start.
#[cfg(test)]
mod corner_tests {
    use super::*;
    use crate::sim::{NoSamples, Reference};

    use super::super::fixtures::{D, RHO};

    /// The paper's gains and schedule on the box, tracking `reference`.
    fn box_problem(reference: Reference) -> Problem {
        super::super::fixtures::paper_box(reference, DVec2::new(-0.1, 0.0), 0.0)
    }

    /// A line at 1 mm/s along x.
    fn slow_line() -> Reference {
        Reference::Line {
            start: DVec2::ZERO,
            velocity: DVec2::new(1e-3, 0.0),
        }
    }

    /// An integration started at t0 = 0.08 s, in the off phase of period 0
    /// (the robot stands still, so the error moves with the reference
    /// alone), with the error just outside the face ẽx = −1/ρ (ρ|ẽx| =
    /// 1 + 1e-12) and 5e-10 inside the face ẽy = +1/ρ, within FACE_TOL of
    /// it. The robot is turned `tilt` from P's velocity, so that the error
    /// moves in through the first face at about |Ṗ| and out through the
    /// second at |Ṗ|·sin(tilt): it enters the box at its corner, and −g
    /// keeps rising for about 5e-10/(ρ|Ṗ|) s. The first step is 1e-6 s.
    fn at_corner<'a>(
        problem: &'a Problem,
        opts: &'a SimOptions,
        sink: &'a mut NoSamples,
        tilt: f64,
    ) -> Integration<'a> {
        let mut run = Integration::new(problem, opts, sink);
        let t0 = 0.08;
        let p_dot = problem.reference.velocity(t0);
        let theta = p_dot.y.atan2(p_dot.x) - tilt;
        let e_in_body = DVec2::new(-(1.0 + 1e-12) / RHO, (1.0 - 5e-10) / RHO);
        let (sin, cos) = theta.sin_cos();
        let world_from_body = |v: DVec2| DVec2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y);
        let n = problem.reference.position(t0) - world_from_body(e_in_body);
        let m = n - D * DVec2::new(cos, sin);
        (run.t, run.y, run.h) = (t0, [m.x, m.y, theta, 0.0, 0.0], 1e-6);
        run.regime = Regime::Outside {
            k: 0,
            on: false,
            inv_width: 1.0 / 0.07,
        };
        run.f0 = run.sim.field(t0, &run.y, run.regime);
        run
    }

    /// A budget of 10 000 steps (these runs take about 10): a regression
    /// fails at once, not after 10⁶ steps of re-firing.
    fn few_steps() -> SimOptions {
        SimOptions {
            max_steps: 10_000,
            ..SimOptions::default()
        }
    }

    /// g at the integration's current state.
    fn g_now(run: &Integration<'_>) -> f64 {
        run.sim.g(run.sim.kinematics(run.t, &run.y).e)
    }

    /// Entering at the corner, the error is held outside once: the other
    /// face is crossed outwards. Before the hold, −g fired again at its
    /// every rise, a few 1e-15 s apart: 139 750 events on the paper's
    /// circle, and on the slow line, with the default budget of 10⁷ steps,
    /// the stall guard stopped the run after 10⁶ of them, 2.7e-9 s on.
    #[test]
    fn entering_at_a_corner_the_error_leaves_again_is_decided_once() {
        let opts = few_steps();
        // The paper's circle: the corner is held (1 event), then the error,
        // out through +y, comes back in through it for real at 0.082 s.
        let problem = box_problem(Reference::PaperCircle);
        let mut sink = NoSamples;
        let mut run = at_corner(&problem, &opts, &mut sink, 1e-3);
        run.advance_to(0.0999).unwrap();
        assert_eq!(run.stats.events, 2);
        let [entry] = run.transitions[..] else {
            panic!("{:?}", run.transitions);
        };
        assert_eq!((entry.from, entry.to), (Mode::Off, Mode::Inside));
        assert!((entry.t - 0.081_999_489_665).abs() < 1e-9, "{}", entry.t);
        assert!(run.sim.g(entry.e).abs() <= 1e-12, "{entry:?}");
        assert!((RHO * entry.e.y - 1.0).abs() <= 1e-12, "not through +y");
        assert!(!run.hold_outside);
        // The slow line: one event, the hold; the error leaves through +y
        // 5e-5 s later, and the hold ends where a probe sees it outside.
        let problem = box_problem(slow_line());
        let mut sink = NoSamples;
        let mut run = at_corner(&problem, &opts, &mut sink, 1e-3);
        run.advance_to(0.080_000_1).unwrap();
        assert_eq!(run.stats.events, 1);
        assert!(run.hold_outside);
        let g = g_now(&run);
        assert!(g < -4e-10 && g > -super::super::regime::FACE_TOL, "{g:e}");
        run.advance_to(0.0999).unwrap();
        assert_eq!(run.stats.events, 1);
        assert!(run.transitions.is_empty(), "{:?}", run.transitions);
        assert!(g_now(&run) > 0.0);
        assert!(!run.hold_outside);
    }

    /// The hold ends with the regime: at the switching instant 0.1 s the on
    /// law, which pushes the error in through +y, takes it inside at once,
    /// not 1e-9 deep later. (With a tilt of 1e-7 the error stays held in
    /// the corner through the off phase.)
    #[test]
    fn a_switching_instant_ends_the_hold() {
        let opts = few_steps();
        let problem = box_problem(slow_line());
        let mut sink = NoSamples;
        let mut run = at_corner(&problem, &opts, &mut sink, 1e-7);
        run.advance_to(0.0999).unwrap();
        assert!(run.hold_outside);
        assert!(g_now(&run) < 0.0);
        run.advance_to(0.1001).unwrap();
        let modes: Vec<(f64, Mode, Mode)> = run
            .transitions
            .iter()
            .map(|tr| (tr.t, tr.from, tr.to))
            .collect();
        assert_eq!(
            modes,
            [(0.1, Mode::Off, Mode::On), (0.1, Mode::On, Mode::Inside)]
        );
        assert!(!run.hold_outside);
    }
}

#[cfg(test)]
mod limit_tests {
    use super::*;
    use crate::sim::robot::{Actuators, SatPattern, Saturation};
    use crate::sim::{NoSamples, Reference};

    use super::super::fixtures::D;

    /// The paper's problem inside Ωρ at t = 0 from M = `m`, θ = `theta`,
    /// with limits of `fraction` (v, ω) of the inside law's commands there;
    /// and those limits.
    fn limited(
        saturation: Saturation,
        m: DVec2,
        theta: f64,
        fraction: (f64, f64),
    ) -> (Problem, Actuators) {
        let mut problem = super::super::fixtures::paper_box(Reference::PaperCircle, m, theta);
        let sim = Simulator::new(&problem);
        let cmd = sim.inside_law(&sim.kinematics(0.0, &[m.x, m.y, theta, 0.0, 0.0]));
        let actuators = Actuators {
            v_limit: Some(fraction.0 * cmd.v.abs()),
            omega_limit: Some(fraction.1 * cmd.omega.abs()),
            saturation,
            ..Actuators::default()
        };
        problem.actuators = Some(actuators.clone());
        (problem, actuators)
    }

    /// Both commands are beyond their limits at the first step's start, but
    /// the pattern is left free: both limit functions are past their
    /// thresholds there, and both must flip at that instant, whichever
    /// fires first. Then, at every 50 µs over 1 ms, the pattern is the one
    /// the commands call for. Before, the first flip raised the other
    /// function's floor to its start value: ω, whose margin shrank, was not
    /// clipped for at least the whole first step (in a probe over 720 such
    /// starts, clip and scale, not kept: 252 had a wrong pattern at one
    /// of these checks).
    #[test]
    fn every_limit_past_at_a_step_start_flips_there() {
        // The error (0.03, −0.04) and (−0.02, 0.06) in the body frame.
        let clip = (Saturation::Clip, DVec2::new(-0.23, 0.04), 0.0);
        let theta: f64 = 4.16;
        let m = DVec2::new(0.02, -0.06) - D * DVec2::new(theta.cos(), theta.sin());
        let scale = (Saturation::Scale, m, theta);
        for (saturation, m, theta) in [clip, scale] {
            let (problem, actuators) = limited(saturation, m, theta, (0.5, 0.3));
            let opts = SimOptions {
                max_steps: 10_000,
                ..SimOptions::default()
            };
            let mut sink = NoSamples;
            let mut run = Integration::new(&problem, &opts, &mut sink);
            assert_eq!(run.regime, Regime::Inside);
            let cmd0 = run.sim.inside_law(&run.sim.kinematics(0.0, &run.y));
            let want0 = actuators.pattern_of(cmd0);
            assert_ne!(want0.held[1], 0, "{saturation:?}: ω is limited at t = 0");
            run.sim.sat.inner = SatPattern::default();
            run.f0 = run.sim.field(0.0, &run.y, run.regime);
            for j in 1..=20 {
                run.advance_to(j as f64 * 5e-5).unwrap();
                assert_eq!(run.regime, Regime::Inside);
                let cmd = run.sim.inside_law(&run.sim.kinematics(run.t, &run.y));
                assert_eq!(
                    run.sim.sat.inner,
                    actuators.pattern_of(cmd),
                    "{saturation:?} at t = {}",
                    run.t
                );
            }
        }
    }
}
