//! The exact hybrid integrator of the closed loop.
//!
//! The vector field is smooth between *events*; the integrator never steps
//! across one:
//! - switching instants kT and kT + Δ_k are step boundaries whenever the
//!   schedule matters (outside the set, or sliding on its boundary);
//! - crossings of the switching set's boundary are found by root-finding on
//!   the dense output and the step is recomputed to end exactly there;
//! - on a face of the box where the inside law points out and the outside law
//!   points in, the state slides: the input is the convex combination
//!   α u_in + (1 − α) u_out that keeps the face coordinate constant (Filippov),
//!   and the state is projected back onto the face after every step.
//!
//! Between events, Dormand–Prince 5(4) steps with adaptive step size.

use glam::DVec2 as Vec2;

use super::model::{error_rate, ControllerKind, Input, Kinematics, Mode, Problem, SwitchingSet};
use super::solver::{dopri5_step, initial_step, next_step_size, State, Step};
use super::theorem::TheoremCheck;

/// Numerical and output settings of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// Horizon (s), > 0.
    pub t_end: f64,
    /// Output sample step (s), > 0: samples at t = 0, dt, 2dt, … ≤ t_end.
    pub sample_dt: f64,
    /// Relative tolerance of the step-size control.
    pub rtol: f64,
    /// Absolute tolerance of the step-size control (m, rad).
    pub atol: f64,
    /// |ẽ| below which the error counts as settled (m).
    pub settle_tol: f64,
    /// Largest allowed step (s).
    pub h_max: f64,
    /// Upper bound on accepted + rejected steps; exceeding it is an error.
    pub max_steps: u64,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            t_end: 20.0,
            sample_dt: 0.01,
            rtol: 1e-10,
            atol: 1e-12,
            settle_tol: 1e-3,
            h_max: 0.05,
            max_steps: 10_000_000,
        }
    }
}

impl SimOptions {
    /// Number of output samples: ⌊t_end/dt⌋ + 1 (with a 1e-9 allowance so
    /// that t_end = n·dt in decimal gives n + 1 samples).
    pub fn sample_count(&self) -> u64 {
        (self.t_end / self.sample_dt + 1e-9).floor() as u64 + 1
    }
}

/// One output row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s), exactly i·dt.
    pub t: f64,
    /// Axle centre M.
    pub m: Vec2,
    /// Heading θ, unwrapped.
    pub theta: f64,
    /// Tracked point N.
    pub n: Vec2,
    /// Reference point P.
    pub p: Vec2,
    /// Body-frame error (ẽx, ẽy).
    pub e: Vec2,
    /// The input (v, ω) applied at t (right limit).
    pub input: Input,
    /// V = ½|ẽ|².
    pub lyapunov: f64,
    /// The mode on [t, t + ε).
    pub mode: Mode,
}

/// A change of mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// When.
    pub t: f64,
    /// Mode before.
    pub from: Mode,
    /// Mode after.
    pub to: Mode,
    /// The body-frame error at the instant.
    pub e: Vec2,
}

/// V((k+1)T)/V(kT) for a period k spent wholly outside the switching set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodContraction {
    /// Period index.
    pub k: u64,
    /// V((k+1)T) / V(kT).
    pub ratio: f64,
    /// e^{−σ} with σ from the proof's reading (min): never broken.
    pub bound_proof: f64,
    /// e^{−σ} with σ from the printed reading (max).
    pub bound_printed: f64,
}

impl PeriodContraction {
    /// The period breaks the bound the (corrected) proof guarantees.
    pub fn breaks_proof(&self) -> bool {
        self.ratio > self.bound_proof * (1.0 + 1e-9)
    }
    /// The period breaks the bound the printed reading would promise.
    pub fn breaks_printed(&self) -> bool {
        self.ratio > self.bound_printed * (1.0 + 1e-9)
    }
}

/// Summary metrics of a run.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Metrics {
    /// First time the error is in the switching set (0 if it starts there).
    pub first_entry: Option<f64>,
    /// Time after which |ẽ| < settle_tol for good (None: not settled by t_end).
    pub settling_time: Option<f64>,
    /// Fraction of [0, t_end] with the control active (every mode but `off`).
    pub active_fraction: f64,
    /// ∫ (v² + ω²) dt.
    pub effort_l2: f64,
    /// ∫ (|v| + |ω|) dt.
    pub effort_l1: f64,
    /// max |v|.
    pub peak_v: f64,
    /// max |ω|.
    pub peak_omega: f64,
    /// Number of mode changes.
    pub switches: usize,
    /// Time spent in each mode, indexed by [`Mode::index`].
    pub time_in_mode: [f64; 4],
}

impl Metrics {
    /// Time spent sliding on the boundary.
    pub fn sliding_time(&self) -> f64 {
        self.time_in_mode[Mode::Sliding.index()]
    }
}

/// Work done by the integrator.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SolverStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Located events (boundary crossings and sliding exits).
    pub events: u64,
}

/// The result of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Output samples at t = i·dt.
    pub samples: Vec<Sample>,
    /// Every mode change, in time order.
    pub transitions: Vec<Transition>,
    /// Per-period contraction for periods spent wholly outside the set.
    pub contractions: Vec<PeriodContraction>,
    /// Summary metrics.
    pub metrics: Metrics,
    /// The theorem check for this problem.
    pub theorem: TheoremCheck,
    /// Integrator statistics.
    pub stats: SolverStats,
}

/// Why a simulation could not finish.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// The step budget ran out.
    #[error("simulation needed more than {max} steps (stopped at t = {t} s); raise simulation.max_steps or loosen the tolerances")]
    TooManySteps {
        /// The budget.
        max: u64,
        /// Where it stopped.
        t: f64,
    },
    /// The step size collapsed.
    #[error("step size underflow at t = {t} s: the dynamics are too stiff or singular there")]
    StepSizeUnderflow {
        /// Where.
        t: f64,
    },
    /// Too many events at one instant.
    #[error("Zeno behaviour at t = {t} s: {count} mode changes without time advancing")]
    Zeno {
        /// Where.
        t: f64,
        /// How many changes in the burst.
        count: usize,
    },
    /// The state stopped being finite.
    #[error("the state became non-finite at t = {t} s")]
    NonFinite {
        /// Where.
        t: f64,
    },
}

/// A face of the box: ẽx = ±1/ρ or ẽy = ±1/ρ.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Face {
    /// The face is ẽy = sign/ρ (else ẽx = sign/ρ).
    y_axis: bool,
    /// ±1.
    sign: f64,
}

impl Face {
    fn normal_rate(self, e_dot: Vec2) -> f64 {
        self.sign * if self.y_axis { e_dot.y } else { e_dot.x }
    }
    fn other_coordinate(self, e: Vec2) -> f64 {
        if self.y_axis {
            e.x
        } else {
            e.y
        }
    }
}

/// Which smooth vector field is active.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Regime {
    /// In the set: (3.1).
    Inside,
    /// Outside the set, period k, on or off; `inv_width` = 1/Δ_k.
    Outside { k: u64, on: bool, inv_width: f64 },
    /// Sliding on a face of the box, with the outside law of period k.
    Sliding {
        face: Face,
        k: u64,
        on: bool,
        inv_width: f64,
    },
    /// Continuous baseline; `inside` only labels the mode.
    Continuous { inside: bool },
}

impl Regime {
    /// The error is in the (closed) switching set.
    fn in_set(self) -> bool {
        matches!(
            self,
            Regime::Inside | Regime::Sliding { .. } | Regime::Continuous { inside: true }
        )
    }

    fn mode(self) -> Mode {
        match self {
            Regime::Inside | Regime::Continuous { inside: true } => Mode::Inside,
            Regime::Continuous { inside: false } => Mode::On,
            Regime::Outside { on: true, .. } => Mode::On,
            Regime::Outside { on: false, .. } => Mode::Off,
            Regime::Sliding { .. } => Mode::Sliding,
        }
    }
}

/// A point evaluated in a regime.
struct Point {
    kin: Kinematics,
    u: Input,
}

/// Event functions: the event fires when `value > threshold`; the root is
/// sought at `value = 0` (or at the threshold if the step starts above 0).
const MAX_EVENT_FNS: usize = 3;
/// Hysteresis on the membership function g (dimensionless).
const G_EPS: f64 = 1e-13;
/// Sub-intervals of a step probed for sign changes.
const PROBES: usize = 4;

struct Simulator<'a> {
    problem: &'a Problem,
    d: f64,
    rho: f64,
    set: SwitchingSet,
    evaluations: u64,
}

impl<'a> Simulator<'a> {
    fn kinematics(&self, t: f64, y: &State) -> Kinematics {
        Kinematics::new(
            &self.problem.reference,
            self.d,
            t,
            Vec2::new(y[0], y[1]),
            y[2],
        )
    }

    fn inside_law(&self, kin: &Kinematics) -> Input {
        let c = &self.problem.controller;
        Input::gain_law(c.k1, c.k2, self.d, kin)
    }

    fn outside_law(&self, kin: &Kinematics, on: bool, inv_width: f64) -> Input {
        if on {
            let c = &self.problem.controller;
            Input::gain_law(c.k1 * inv_width, c.k2 * inv_width, self.d, kin)
        } else {
            Input::ZERO
        }
    }

    /// Normal rates (a_in, a_out) of the two laws on a face.
    fn face_rates(&self, kin: &Kinematics, face: Face, on: bool, inv_width: f64) -> (f64, f64) {
        let u_in = self.inside_law(kin);
        let u_out = self.outside_law(kin, on, inv_width);
        (
            face.normal_rate(error_rate(self.d, kin, u_in)),
            face.normal_rate(error_rate(self.d, kin, u_out)),
        )
    }

    fn input(&self, kin: &Kinematics, regime: Regime) -> Input {
        match regime {
            Regime::Inside | Regime::Continuous { .. } => self.inside_law(kin),
            Regime::Outside { on, inv_width, .. } => self.outside_law(kin, on, inv_width),
            Regime::Sliding {
                face,
                on,
                inv_width,
                ..
            } => {
                let u_in = self.inside_law(kin);
                let u_out = self.outside_law(kin, on, inv_width);
                let a_in = face.normal_rate(error_rate(self.d, kin, u_in));
                let a_out = face.normal_rate(error_rate(self.d, kin, u_out));
                let denom = a_out - a_in;
                let alpha = if denom < 0.0 {
                    (a_out / denom).clamp(0.0, 1.0)
                } else {
                    // Not attractive any more: the exit event is about to fire.
                    if a_in <= 0.0 {
                        1.0
                    } else {
                        0.0
                    }
                };
                u_in.blend(u_out, alpha)
            }
        }
    }

    fn point(&self, t: f64, y: &State, regime: Regime) -> Point {
        let kin = self.kinematics(t, y);
        let u = self.input(&kin, regime);
        Point { kin, u }
    }

    fn field(&mut self, t: f64, y: &State, regime: Regime) -> State {
        self.evaluations += 1;
        let Point { kin, u } = self.point(t, y, regime);
        [
            u.v * kin.heading.x,
            u.v * kin.heading.y,
            u.omega,
            u.v * u.v + u.omega * u.omega,
            u.v.abs() + u.omega.abs(),
        ]
    }

    fn g(&self, e: Vec2) -> f64 {
        self.set.g(self.rho, e)
    }

    /// Event function values and thresholds at a point.
    fn event_values(
        &self,
        p: &Point,
        regime: Regime,
    ) -> ([f64; MAX_EVENT_FNS], [f64; MAX_EVENT_FNS], usize) {
        let mut v = [0.0; MAX_EVENT_FNS];
        let mut thr = [0.0; MAX_EVENT_FNS];
        match regime {
            Regime::Inside | Regime::Continuous { inside: true } => {
                v[0] = self.g(p.kin.e);
                thr[0] = G_EPS;
                (v, thr, 1)
            }
            Regime::Outside { .. } | Regime::Continuous { inside: false } => {
                v[0] = -self.g(p.kin.e);
                thr[0] = G_EPS;
                (v, thr, 1)
            }
            Regime::Sliding {
                face,
                on,
                inv_width,
                ..
            } => {
                let (a_in, a_out) = self.face_rates(&p.kin, face, on, inv_width);
                v[0] = -a_in;
                v[1] = a_out;
                v[2] = self.rho * face.other_coordinate(p.kin.e).abs() - 1.0;
                thr[2] = G_EPS;
                (v, thr, 3)
            }
        }
    }

    /// Decides the regime at a point on (or numerically at) the boundary.
    fn decide_on_boundary(&self, t: f64, y: &State, from_inside: bool) -> Regime {
        let (k, on) = self.problem.schedule.phase_at(t);
        let inv_width = 1.0 / self.problem.schedule.width(k);
        let outside = Regime::Outside { k, on, inv_width };
        let kin = self.kinematics(t, y);
        let u_in = self.inside_law(&kin);
        let u_out = self.outside_law(&kin, on, inv_width);
        let rate_in = error_rate(self.d, &kin, u_in);
        let rate_out = error_rate(self.d, &kin, u_out);
        let verdict = |a_in: f64, a_out: f64| -> Option<bool> {
            // Some(true): inside, Some(false): outside, None: sliding.
            match (a_in > 0.0, a_out < 0.0) {
                (true, true) => None,
                (false, true) => Some(true),
                (true, false) => Some(false),
                (false, false) => {
                    if a_out == 0.0 {
                        Some(true)
                    } else {
                        Some(from_inside) // both laws point away: stay on our side
                    }
                }
            }
        };
        match self.set {
            SwitchingSet::Disc => {
                let a_in = kin.e.dot(rate_in);
                let a_out = kin.e.dot(rate_out);
                match verdict(a_in, a_out) {
                    Some(true) => Regime::Inside,
                    // The inside law always points into the disc, so a
                    // sliding verdict cannot occur; treat it as outside.
                    Some(false) | None => outside,
                }
            }
            SwitchingSet::Box => {
                let r = self.rho;
                let faces: Vec<Face> = [(false, kin.e.x), (true, kin.e.y)]
                    .into_iter()
                    .filter(|&(_, c)| (r * c.abs() - 1.0).abs() <= 1e-9)
                    .map(|(y_axis, c)| Face {
                        y_axis,
                        sign: c.signum(),
                    })
                    .collect();
                if faces.is_empty() {
                    return if self.g(kin.e) <= 0.0 {
                        Regime::Inside
                    } else {
                        outside
                    };
                }
                let verdicts: Vec<Option<bool>> = faces
                    .iter()
                    .map(|f| verdict(f.normal_rate(rate_in), f.normal_rate(rate_out)))
                    .collect();
                if verdicts.contains(&Some(false)) {
                    return outside;
                }
                for (face, v) in faces.iter().zip(&verdicts) {
                    if v.is_none() {
                        let sliding = Regime::Sliding {
                            face: *face,
                            k,
                            on,
                            inv_width,
                        };
                        // At a corner, slide only if the other face is not crossed.
                        let other_ok = faces.iter().all(|f| {
                            f == face || {
                                let u = self.input(&kin, sliding);
                                f.normal_rate(error_rate(self.d, &kin, u)) <= 0.0
                            }
                        });
                        if other_ok {
                            return sliding;
                        }
                    }
                }
                if verdicts.iter().all(|v| *v == Some(true)) {
                    Regime::Inside
                } else {
                    outside
                }
            }
        }
    }

    fn initial_regime(&self, y: &State) -> Regime {
        let kin = self.kinematics(0.0, y);
        let g = self.g(kin.e);
        if self.problem.controller.kind == ControllerKind::Continuous {
            return Regime::Continuous { inside: g <= 0.0 };
        }
        if g < -G_EPS {
            Regime::Inside
        } else if g > G_EPS {
            let inv_width = 1.0 / self.problem.schedule.width(0);
            Regime::Outside {
                k: 0,
                on: true,
                inv_width,
            }
        } else {
            self.decide_on_boundary(0.0, y, true)
        }
    }

    /// The next instant where the vector field changes by the schedule.
    fn breakpoint(&self, regime: Regime) -> f64 {
        let s = &self.problem.schedule;
        match regime {
            Regime::Outside { k, on, .. } | Regime::Sliding { k, on, .. } => {
                if on {
                    s.on_end(k)
                } else {
                    s.period_start(k + 1)
                }
            }
            Regime::Inside | Regime::Continuous { .. } => f64::INFINITY,
        }
    }

    /// Moves M so that the sliding face coordinate is exactly ±1/ρ.
    fn project_onto_face(&self, t: f64, y: &mut State, face: Face) {
        let kin = self.kinematics(t, y);
        // The largest |ẽ| with ρ|ẽ| ≤ 1 in floating point, so that a sliding
        // state is in the closed set exactly.
        let mut half_side = 1.0 / self.rho;
        while self.rho * half_side > 1.0 {
            half_side = f64::from_bits(half_side.to_bits() - 1);
        }
        let target = face.sign * half_side;
        let (sin, cos) = y[2].sin_cos();
        // Shifting M by δ along i_M lowers ẽx by δ and keeps ẽy; along j_M
        // it lowers ẽy by δ and keeps ẽx.
        let (delta, dir) = if face.y_axis {
            (kin.e.y - target, Vec2::new(-sin, cos))
        } else {
            (kin.e.x - target, Vec2::new(cos, sin))
        };
        y[0] += delta * dir.x;
        y[1] += delta * dir.y;
    }
}

/// Finds s in [lo, hi] with f(s) = 0, given f(lo) ≤ 0 < f(hi) (Illinois).
fn illinois(mut f: impl FnMut(f64) -> f64, mut lo: f64, mut hi: f64, s_tol: f64) -> f64 {
    let mut f_lo = f(lo);
    let mut f_hi = f(hi);
    let mut side = 0i8;
    for _ in 0..200 {
        if hi - lo <= s_tol {
            break;
        }
        let mut s = if f_hi != f_lo {
            (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        } else {
            0.5 * (lo + hi)
        };
        if !(s > lo && s < hi) {
            s = 0.5 * (lo + hi);
        }
        let fs = f(s);
        if fs > 0.0 {
            hi = s;
            f_hi = fs;
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        } else {
            lo = s;
            f_lo = fs;
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        }
        if fs == 0.0 {
            return s;
        }
    }
    // The first point past the crossing: the event is at or just before it.
    hi
}

/// Simulates the closed loop of `problem` over `[0, opts.t_end]`.
///
/// ```
/// use intertrack::scenario::Scenario;
/// use intertrack::sim::{simulate, Mode};
/// let scenario = Scenario::paper();
/// let run = simulate(&scenario.problem, &scenario.options).unwrap();
/// assert_eq!(run.samples.len(), 2001);
/// // θ(0) = 0: the initial error is already inside Ωρ.
/// assert!(run.samples.iter().all(|s| s.mode == Mode::Inside));
/// ```
pub fn simulate(problem: &Problem, opts: &SimOptions) -> Result<Run, SimError> {
    Integration::new(problem, opts).run()
}

/// The mutable state of one simulation, advanced piece by piece.
struct Integration<'a> {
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
    /// Skip event detection for one step (a no-op event at the step start).
    suppress_events: bool,
    out: Output,
    metrics: Metrics,
    transitions: Vec<Transition>,
    contractions: Vec<PeriodContraction>,
    stats: SolverStats,
    settle: Settle,
    /// (k, V(kT)) while period k is being spent wholly outside the set.
    watch: Option<(u64, f64)>,
    /// (start, count) of mode changes without time advancing (Zeno guard).
    burst: (f64, usize),
}

impl<'a> Integration<'a> {
    fn new(problem: &'a Problem, opts: &'a SimOptions) -> Self {
        let mut sim = Simulator {
            problem,
            d: problem.robot.d,
            rho: problem.controller.rho,
            set: problem.controller.set,
            evaluations: 0,
        };
        let init = problem.robot.initial;
        let y: State = [init.m.x, init.m.y, init.theta, 0.0, 0.0];
        let regime = sim.initial_regime(&y);
        let kin0 = sim.kinematics(0.0, &y);
        let mut metrics = Metrics::default();
        if regime.in_set() {
            metrics.first_entry = Some(0.0);
        }
        let watch = match regime {
            Regime::Outside { k: 0, on: true, .. } => Some((0, kin0.lyapunov())),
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
            suppress_events: false,
            out: Output::new(opts.sample_count() as usize, opts.sample_dt),
            metrics,
            transitions: Vec::new(),
            contractions: Vec::new(),
            stats: SolverStats::default(),
            settle: Settle::new(kin0.e.length(), opts.settle_tol),
            watch,
            burst: (0.0, 0),
            sim,
        }
    }

    fn run(mut self) -> Result<Run, SimError> {
        let n = self.opts.sample_count();
        let t_stop = self.opts.t_end.max((n - 1) as f64 * self.opts.sample_dt);
        while self.t < t_stop {
            let piece_end = self.sim.breakpoint(self.regime).min(t_stop);
            if self.integrate_piece(piece_end)? && self.t < t_stop {
                self.switching_instant()?;
            }
        }
        Ok(self.finish())
    }

    /// Integrates towards `piece_end`. Returns true when it got there, false
    /// when an event ended the piece early (the regime has changed).
    fn integrate_piece(&mut self, piece_end: f64) -> Result<bool, SimError> {
        let opts = self.opts;
        while self.t < piece_end {
            if self.stats.accepted + self.stats.rejected >= opts.max_steps {
                return Err(SimError::TooManySteps {
                    max: opts.max_steps,
                    t: self.t,
                });
            }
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
            if !step.y1.iter().all(|v| v.is_finite()) {
                return Err(SimError::NonFinite { t: t1 });
            }

            let start = self.fresh_piece.then_some(&self.y);
            let probes = probe(&self.sim, &step, t1, regime, start);
            let event = if self.suppress_events {
                None
            } else {
                find_event(&self.sim, &step, t1, regime, &probes)
            };
            self.suppress_events = false;
            if let Some((t_ev, index, level)) = event {
                self.handle_event(&step, t_ev, index, level)?;
                return Ok(false);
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
    fn handle_event(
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
            self.account(&s, t_ev, &probes);
            self.y = s.y1;
            t_ev
        } else {
            t0
        };
        self.t = t_ev;
        let next = match regime {
            Regime::Inside => self.sim.decide_on_boundary(t_ev, &self.y, true),
            Regime::Outside { .. } => self.sim.decide_on_boundary(t_ev, &self.y, false),
            Regime::Continuous { inside } => Regime::Continuous { inside: !inside },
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
            }
        };
        if next == regime && t_ev == t0 {
            // Nothing changes and time did not advance: take the next step
            // without probing, so that the loop progresses.
            self.suppress_events = true;
        }
        self.change_regime(next)
    }

    /// At a switching instant kT or kT + Δ_k (only reached while the
    /// schedule matters: outside, or sliding).
    fn switching_instant(&mut self) -> Result<(), SimError> {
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
                Regime::Outside {
                    k: k + 1,
                    on: true,
                    inv_width: 1.0 / s.width(k + 1),
                }
            }
            Regime::Sliding { face, k, on, .. } => {
                // The outside law jumps: is the face still attractive?
                let (k, on) = if on { (k, false) } else { (k + 1, true) };
                let inv_width = 1.0 / s.width(k);
                let kin = self.sim.kinematics(t, &y);
                let (a_in, a_out) = self.sim.face_rates(&kin, face, on, inv_width);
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
            regime @ (Regime::Inside | Regime::Continuous { .. }) => regime,
        };
        self.change_regime(next)
    }

    fn change_regime(&mut self, next: Regime) -> Result<(), SimError> {
        let t = self.t;
        let (from, to) = (self.regime.mode(), next.mode());
        if let Regime::Sliding { face, .. } = next {
            self.sim.project_onto_face(t, &mut self.y, face);
        }
        if !matches!(next, Regime::Outside { .. }) {
            self.watch = None;
        }
        if self.metrics.first_entry.is_none() && next.in_set() {
            self.metrics.first_entry = Some(t);
        }
        if from != to {
            let e = self.sim.kinematics(t, &self.y).e;
            self.transitions.push(Transition { t, from, to, e });
            self.metrics.switches += 1;
            if t - self.burst.0 <= 1e-9 {
                self.burst.1 += 1;
                if self.burst.1 > 64 {
                    return Err(SimError::Zeno {
                        t,
                        count: self.burst.1,
                    });
                }
            } else {
                self.burst = (t, 1);
            }
        }
        self.regime = next;
        self.f0 = self.sim.field(t, &self.y, next);
        self.fresh_piece = true;
        Ok(())
    }

    /// Accounts a step [t0, t1) in the current regime: samples, metrics,
    /// settling.
    fn account(&mut self, step: &Step, t1: f64, probes: &Probes) {
        let (sim, regime, metrics, settle) =
            (&self.sim, self.regime, &mut self.metrics, &mut self.settle);
        metrics.time_in_mode[regime.mode().index()] += t1 - step.t0;
        let first = if probes.has_start { 0 } else { 1 };
        for p in &probes.points[first..] {
            metrics.peak_v = metrics.peak_v.max(p.u.v.abs());
            metrics.peak_omega = metrics.peak_omega.max(p.u.omega.abs());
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

    fn finish(mut self) -> Run {
        let (t, y, regime) = (self.t, self.y, self.regime);
        let p_end = self.sim.point(t, &y, regime);
        self.out
            .emit_until(t, true, |ts| make_sample(ts, &y, &p_end, regime));
        self.settle.observe_point(t, p_end.kin.e.length());
        let m = &mut self.metrics;
        m.effort_l2 = y[3];
        m.effort_l1 = y[4];
        m.settling_time = self.settle.result();
        let total: f64 = m.time_in_mode.iter().sum();
        m.active_fraction = if total > 0.0 {
            1.0 - m.time_in_mode[Mode::Off.index()] / total
        } else {
            1.0
        };
        self.stats.evaluations = self.sim.evaluations;
        Run {
            samples: self.out.samples,
            transitions: self.transitions,
            contractions: self.contractions,
            metrics: self.metrics,
            theorem: self.theorem,
            stats: self.stats,
        }
    }
}

/// States and points evaluated at the probe positions s_j = j/PROBES.
struct Probes {
    s: [f64; PROBES + 1],
    y: [State; PROBES + 1],
    points: Vec<Point>,
    /// Whether index 0 was evaluated (first step of a piece).
    has_start: bool,
}

fn probe(
    sim: &Simulator<'_>,
    step: &Step,
    t1: f64,
    regime: Regime,
    start: Option<&State>,
) -> Probes {
    let mut s = [0.0; PROBES + 1];
    let mut y = [[0.0; 5]; PROBES + 1];
    let mut points = Vec::with_capacity(PROBES + 1);
    for j in 0..=PROBES {
        s[j] = j as f64 / PROBES as f64;
        y[j] = if j == PROBES {
            step.y1
        } else {
            step.dense(s[j])
        };
        let tj = if j == PROBES {
            t1
        } else {
            step.t0 + s[j] * step.h
        };
        if j == 0 && start.is_none() {
            points.push(Point {
                kin: sim.kinematics(tj, &y[j]),
                u: Input::ZERO,
            });
            continue;
        }
        points.push(sim.point(tj, &y[j], regime));
    }
    Probes {
        s,
        y,
        points,
        has_start: start.is_some(),
    }
}

/// The earliest event in the step, if any (located to ~1e-13 s), and the index of the event function that fired.
fn find_event(
    sim: &Simulator<'_>,
    step: &Step,
    t1: f64,
    regime: Regime,
    probes: &Probes,
) -> Option<(f64, usize, f64)> {
    let (v0, _, _) = sim.event_values(&probes.points[0], regime);
    let mut prev = v0;
    for j in 1..=PROBES {
        let (vj, thr, n) = sim.event_values(&probes.points[j], regime);
        let mut best: Option<(f64, usize, f64)> = None;
        let mut keep = |s: f64, i: usize, level: f64| match best {
            Some((b, _, _)) if b <= s => {}
            _ => best = Some((s, i, level)),
        };
        for i in 0..n {
            if vj[i] > thr[i] {
                let level = if prev[i] <= 0.0 { 0.0 } else { thr[i] };
                let (lo, hi) = (probes.s[j - 1], probes.s[j]);
                if prev[i] > level {
                    // Already past the level at the start of the sub-interval
                    // (only possible at s = 0): the event is immediate.
                    keep(lo, i, level);
                    continue;
                }
                let s_tol = (1e-13 / step.h).max(4.0 * f64::EPSILON);
                let root = illinois(
                    |s| {
                        let ys = step.dense(s);
                        let p = sim.point(step.t0 + s * step.h, &ys, regime);
                        sim.event_values(&p, regime).0[i] - level
                    },
                    lo,
                    hi,
                    s_tol,
                );
                keep(root, i, level);
            }
        }
        if let Some((s, i, level)) = best {
            let t_ev = if s >= 1.0 { t1 } else { step.t0 + s * step.h };
            return Some((t_ev.min(t1), i, level));
        }
        prev = vj;
    }
    None
}

/// Newton iterations on the event function evaluated on *recomputed* steps
/// from the step start, so that the state handed to the next regime is the
/// integrator's own state at the crossing (not the interpolant's). Returns
/// the refined time and the step that ends there.
#[allow(clippy::too_many_arguments)]
fn refine_event(
    sim: &mut Simulator<'_>,
    step: &Step,
    y0: &State,
    f0: &State,
    t_dense: f64,
    regime: Regime,
    (index, level): (usize, f64),
    opts: &SimOptions,
) -> (f64, Step) {
    let t0 = step.t0;
    let t1 = step.t1();
    let value = |sim: &Simulator<'_>, t: f64, y: &State| {
        sim.event_values(&sim.point(t, y, regime), regime).0[index] - level
    };
    let restep = |sim: &mut Simulator<'_>, t: f64| {
        dopri5_step(
            &mut |tt, yy| sim.field(tt, yy, regime),
            t0,
            y0,
            f0,
            t - t0,
            opts.rtol,
            opts.atol,
        )
    };
    // Slope of the event function from the dense output near the root.
    let delta = 1e-6 * step.h;
    let (ta, tb) = ((t_dense - delta).max(t0), (t_dense + delta).min(t1));
    let slope =
        (value(sim, tb, &step.dense_at(tb)) - value(sim, ta, &step.dense_at(ta))) / (tb - ta);
    let mut t_ev = t_dense;
    let mut s = restep(sim, t_ev);
    if !(slope.is_finite() && slope != 0.0) {
        return (t_ev, s);
    }
    for _ in 0..4 {
        let phi = value(sim, t_ev, &s.y1);
        let dt = -phi / slope;
        let t_new = (t_ev + dt).clamp(t0 + 0.5 * (t_ev - t0), t1);
        if t_new <= t0 || t_new == t_ev || t_new.is_nan() {
            break;
        }
        t_ev = t_new;
        s = restep(sim, t_ev);
        if dt.abs() < 1e-14 * t_ev.abs().max(1.0) {
            break;
        }
    }
    (t_ev, s)
}

fn make_sample(t: f64, y: &State, p: &Point, regime: Regime) -> Sample {
    Sample {
        t,
        m: Vec2::new(y[0], y[1]),
        theta: y[2],
        n: p.kin.n,
        p: p.kin.p,
        e: p.kin.e,
        input: p.u,
        lyapunov: p.kin.lyapunov(),
        mode: regime.mode(),
    }
}

/// Settling-time tracker: the last downward crossing of |ẽ| = tol after
/// which the error stays below.
struct Settle {
    tol: f64,
    above: bool,
    candidate: Option<f64>,
}

impl Settle {
    fn new(e0: f64, tol: f64) -> Self {
        let above = e0 >= tol;
        Settle {
            tol,
            above,
            candidate: (!above).then_some(0.0),
        }
    }
    fn observe(&mut self, e: f64) {
        if e >= self.tol {
            self.above = true;
            self.candidate = None;
        } else {
            self.above = false;
        }
    }
    fn observe_point(&mut self, t: f64, e: f64) {
        if e >= self.tol {
            self.observe(e);
        } else if self.above {
            self.candidate = Some(t);
            self.above = false;
        }
    }
    fn result(&self) -> Option<f64> {
        if self.above {
            None
        } else {
            self.candidate
        }
    }
}

/// Output samples at exact times i·dt.
struct Output {
    samples: Vec<Sample>,
    n: usize,
    dt: f64,
}

impl Output {
    fn new(n: usize, dt: f64) -> Self {
        Output {
            samples: Vec::with_capacity(n),
            n,
            dt,
        }
    }
    /// Emits the samples with t < t1 (or ≤ t1 when `inclusive`).
    fn emit_until(&mut self, t1: f64, inclusive: bool, mut make: impl FnMut(f64) -> Sample) {
        while self.samples.len() < self.n {
            let ts = self.samples.len() as f64 * self.dt;
            if ts < t1 || (inclusive && ts <= t1) {
                self.samples.push(make(ts));
            } else {
                break;
            }
        }
    }
}
