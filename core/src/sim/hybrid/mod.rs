//! The exact hybrid integrator of the closed loop.
//!
//! The vector field is smooth between *events*; the integrator never steps
//! across one:
//! - switching instants kT and kT + Δ_k are step boundaries whenever the
//!   schedule matters (outside the set, or sliding on its boundary);
//! - crossings of the switching set's boundary are found by root-finding on
//!   the dense output and the step is recomputed to end exactly there;
//! - on a face of the box, or on the disc's circle, where the inside law
//!   points out and the outside law points in, the state slides: the input is
//!   the convex combination α u_in + (1 − α) u_out whose error rate has no
//!   normal component (Filippov), and the state is projected back onto the
//!   face after every step. On the circle this needs a disturbance or a
//!   limit: the ideal robot's (3.1) keeps the disc invariant.
//! - with actuator limits, the instants where a limit starts or stops biting
//!   (between them a fixed saturation pattern gives a smooth field) are
//!   located like the boundary crossings.
//!
//! Between events, Dormand–Prince 5(4) steps with adaptive step size.

pub(crate) mod accumulate;
pub(crate) mod events;
mod integrate;
mod regime;

pub(crate) use integrate::FINAL_WINDOW;

use glam::DVec2;

use super::model::{Input, Mode, Problem};
use super::short::Short;
use super::theorem::TheoremCheck;
use integrate::Integration;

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

/// One output row. Where the state jumps (the impulsive schedule's impulses
/// at kT), a sample at that instant shows the right limit: the pose after
/// the jump, as `input` is the input from t on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s), exactly i·dt.
    pub t: f64,
    /// Axle centre M.
    pub m: DVec2,
    /// Heading θ, unwrapped.
    pub theta: f64,
    /// Tracked point N.
    pub n: DVec2,
    /// Reference point P.
    pub p: DVec2,
    /// Body-frame error (ẽx, ẽy).
    pub e: DVec2,
    /// The input (v, ω) the robot executes at t (right limit).
    pub input: Input,
    /// What the law commanded at t, before saturation and actuator gains
    /// (equal to `input` on an ideal robot).
    pub commanded: Input,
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
    pub e: DVec2,
}

impl Transition {
    /// Whether the error crosses the boundary of Ωρ here: from inside to
    /// the intermittent law outside, or back (not an on/off switch, and not
    /// into or out of sliding on the boundary). Under
    /// `controller.inside = "intermittent"`, where `off` labels the rests
    /// inside the set too, an `off` → `inside` at kT within the set reads as
    /// one as well.
    ///
    /// ```
    /// use glam::DVec2;
    /// use intertrack_core::sim::{Mode, Transition};
    ///
    /// let at = |from, to| Transition { t: 1.0, from, to, e: DVec2::ZERO };
    /// assert!(at(Mode::Off, Mode::Inside).crosses_boundary());
    /// assert!(!at(Mode::On, Mode::Off).crosses_boundary());
    /// assert!(!at(Mode::Inside, Mode::Sliding).crosses_boundary());
    /// ```
    pub fn crosses_boundary(&self) -> bool {
        matches!(
            (self.from, self.to),
            (Mode::Inside, Mode::On | Mode::Off) | (Mode::On | Mode::Off, Mode::Inside)
        )
    }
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
    /// max |v|. In continuous time, over the points where each step is
    /// probed for events (four a step): the continuous maximum can lie
    /// between them, a few 1e-6 of it higher. Under a digital controller,
    /// over the commands it executed.
    pub peak_v: f64,
    /// max |ω|, over the same points as `peak_v`.
    pub peak_omega: f64,
    /// Number of mode changes.
    pub switches: usize,
    /// Time spent in each mode, indexed by [`Mode::index`].
    pub time_in_mode: [f64; 4],
    /// Time during which an actuator limit bites (s).
    pub time_saturated: f64,
    /// `time_saturated` as a fraction of the run.
    pub saturated_fraction: f64,
    /// max |v| the law commanded (before saturation and gains); `peak_v`
    /// is what the robot executed.
    pub peak_v_commanded: f64,
    /// max |ω| the law commanded.
    pub peak_omega_commanded: f64,
    /// Commands sent to the actuators: under a digital controller the
    /// samples that send one (every sample for periodic sampling; for the
    /// intermittent laws only those inside Ωρ or in an on-window; for
    /// event-triggered control the triggers and window boundaries), for the
    /// impulsive law the impulses; `None` for a continuous-time law.
    pub updates: Option<u64>,
    /// IAE = ∫ |ẽ| dt over [0, t_end], integrated with the solution: in
    /// continuous time by Boole's rule on each accepted step (exact to
    /// degree 5, like the step) over the points where the step is probed
    /// for events, on its dense output; under a digital controller by
    /// adaptive Lobatto–Kronrod quadrature of the exact arcs.
    pub iae: f64,
    /// ISE = ∫ |ẽ|² dt over [0, t_end], integrated like `iae`.
    pub ise: f64,
    /// max |ẽ| over the last 10 % of the horizon, [0.9 t_end, t_end]: the
    /// ultimate bound of a law that does not converge to zero. In
    /// continuous time, over the points where `peak_v` is taken (step
    /// ends and the probes between) that lie in the window, its start and
    /// the end point; under a digital controller, over the ends of the arcs
    /// between input changes, the window's start and the nodes of the IAE
    /// quadrature in the window. Like `peak_v`, the continuous maximum can
    /// lie between these points, a little higher.
    pub final_error: f64,
}

impl Metrics {
    /// Time spent sliding on the boundary.
    pub fn sliding_time(&self) -> f64 {
        self.time_in_mode[Mode::Sliding.index()]
    }

    /// `updates` / t_end (1/s); `None` where `updates` is.
    pub fn update_rate(&self, t_end: f64) -> Option<f64> {
        self.updates.map(|n| n as f64 / t_end)
    }
}

/// Work done by the integrator.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SolverStats {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations (in the digital loop, which needs none:
    /// evaluations of the closed-form error by its crossing search).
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
    /// The instants at which a command was sent where they are discrete:
    /// an event-triggered controller's updates (window boundaries
    /// included), the impulsive law's impulses. Empty for periodic
    /// sampling (every sample sends) and for continuous-time laws.
    pub update_times: Vec<f64>,
}

/// Why a simulation could not finish.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// The step budget ran out.
    #[error("simulation needed more than {max} steps (stopped at t = {} s); raise simulation.max_steps or loosen the tolerances", Short(*t))]
    TooManySteps {
        /// The budget.
        max: u64,
        /// Where it stopped.
        t: f64,
    },
    /// The step size collapsed.
    #[error("step size underflow at t = {} s: the dynamics are too stiff or singular there", Short(*t))]
    StepSizeUnderflow {
        /// Where.
        t: f64,
    },
    /// Too many events at one instant.
    #[error("Zeno behaviour at t = {} s: {count} mode changes within {window:e} s", Short(*t))]
    Zeno {
        /// Where.
        t: f64,
        /// How many changes in the burst.
        count: usize,
        /// The span they came in (1e-9 s, or less for a fast schedule).
        window: f64,
    },
    /// Steps kept being taken, but time stopped advancing.
    #[error("the integrator stalled at t = {} s: {steps} steps advanced time by only {span:.3e} s (less than {window:.3e} s), so its event logic is stuck at this instant; change the settings to get past it (and please report the scenario)", Short(*t))]
    Stalled {
        /// Where.
        t: f64,
        /// The steps counted.
        steps: u64,
        /// How far they advanced time.
        span: f64,
        /// The least advance expected of them (1e-13 s a step, scaled with
        /// the Zeno guard's window).
        window: f64,
    },
    /// The state, or a quantity derived from it (the error, V, an input,
    /// an effort integral), stopped being finite: the run has no result.
    #[error("the state became non-finite at t = {} s: {what}", Short(*t))]
    NonFinite {
        /// Where.
        t: f64,
        /// The first non-finite quantity and the pose, e.g.
        /// `lyapunov = inf (x_m = 1.2e305, y_m = 0, theta = 0.5)`.
        what: String,
    },
}

/// The quantities of one instant that must stay finite for a run to have a
/// result (a CSV row, a metric): checked by both drivers after every step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Finite {
    /// M and θ.
    pub(crate) pose: [f64; 3],
    /// ẽ.
    pub(crate) e: DVec2,
    /// The executed input.
    pub(crate) input: Input,
    /// The commanded input.
    pub(crate) commanded: Input,
    /// ∫(v² + ω²) dt and ∫(|v| + |ω|) dt so far.
    pub(crate) efforts: [f64; 2],
}

impl Finite {
    /// `Err(NonFinite)` at `t`, naming the first non-finite quantity (by its
    /// CSV or summary name) and the pose, unless every one is finite.
    pub(crate) fn check(&self, t: f64) -> Result<(), SimError> {
        let [x, y, theta] = self.pose;
        let named = [
            ("x_m", x),
            ("y_m", y),
            ("theta", theta),
            ("e_x", self.e.x),
            ("e_y", self.e.y),
            ("lyapunov", 0.5 * self.e.length_squared()),
            ("v", self.input.v),
            ("omega", self.input.omega),
            ("v_commanded", self.commanded.v),
            ("omega_commanded", self.commanded.omega),
            ("effort_l2", self.efforts[0]),
            ("effort_l1", self.efforts[1]),
        ];
        match named.iter().find(|(_, v)| !v.is_finite()) {
            None => Ok(()),
            Some((name, value)) => Err(SimError::NonFinite {
                t,
                what: format!(
                    "{name} = {} (x_m = {}, y_m = {}, theta = {})",
                    Short(*value),
                    Short(x),
                    Short(y),
                    Short(theta)
                ),
            }),
        }
    }
}

/// Where a run's output samples go, one at a time, in time order.
///
/// [`simulate`] collects them into [`Run::samples`]; [`simulate_into`] hands
/// them to any sink: a writer that streams CSV rows, or [`NoSamples`] when
/// only the summary is wanted (the atlas), which skips computing them. The
/// integration itself does not depend on the sink: metrics, transitions and
/// events are the same bit for bit.
pub trait SampleSink {
    /// Receives the next sample (t = i·dt, i = 0, 1, …).
    fn accept(&mut self, sample: &Sample);
    /// Whether samples should be computed at all (default: yes).
    fn wants_samples(&self) -> bool {
        true
    }
    /// A hint: this many samples will follow.
    fn reserve(&mut self, _count: usize) {}
}

impl SampleSink for Vec<Sample> {
    fn accept(&mut self, sample: &Sample) {
        self.push(*sample);
    }
    fn reserve(&mut self, count: usize) {
        Vec::reserve(self, count);
    }
}

/// A sink that keeps no samples (and has none computed).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSamples;

impl SampleSink for NoSamples {
    fn accept(&mut self, _sample: &Sample) {}
    fn wants_samples(&self) -> bool {
        false
    }
}

/// Simulates the closed loop of `problem` over `[0, opts.t_end]`: the
/// event-exact hybrid integrator in continuous time, or the exact
/// sampled-data loop ([`super::digital`]) when `problem.digital` is set.
///
/// ```
/// use intertrack_core::scenario::Scenario;
/// use intertrack_core::sim::{simulate, Mode};
/// let scenario = Scenario::paper();
/// let run = simulate(&scenario.problem, &scenario.options).unwrap();
/// assert_eq!(run.samples.len(), 2001);
/// // θ(0) = 0: the initial error is already inside Ωρ.
/// assert!(run.samples.iter().all(|s| s.mode == Mode::Inside));
/// ```
pub fn simulate(problem: &Problem, opts: &SimOptions) -> Result<Run, SimError> {
    let mut samples = Vec::new();
    let mut run = simulate_into(problem, opts, &mut samples)?;
    run.samples = samples;
    Ok(run)
}

/// Simulates like [`simulate`] but hands the samples to `sink` instead of
/// keeping them: the returned [`Run`] has empty `samples`.
///
/// ```
/// use intertrack_core::scenario::Scenario;
/// use intertrack_core::sim::{simulate, simulate_into, NoSamples};
/// let s = Scenario::paper();
/// let summary = simulate_into(&s.problem, &s.options, &mut NoSamples).unwrap();
/// assert!(summary.samples.is_empty());
/// assert_eq!(summary.metrics, simulate(&s.problem, &s.options).unwrap().metrics);
/// ```
pub fn simulate_into(
    problem: &Problem,
    opts: &SimOptions,
    sink: &mut dyn SampleSink,
) -> Result<Run, SimError> {
    if let Some(digital) = &problem.digital {
        return super::digital::simulate_digital(problem, digital, opts, sink);
    }
    Integration::new(problem, opts, sink).run()
}

/// Problems shared by the unit tests of the event loop.
#[cfg(test)]
mod fixtures {
    use glam::DVec2;

    use crate::sim::model::{Controller, ControllerKind, Pose, Problem, Robot, SwitchingSet};
    use crate::sim::{Reference, Schedule};

    /// The paper's d (m).
    pub(super) const D: f64 = 0.2;
    /// The paper's ρ.
    pub(super) const RHO: f64 = 9.8;

    /// The paper's d, ρ, gains and schedule on the box, tracking
    /// `reference` from the pose (m, θ).
    pub(super) fn paper_box(reference: Reference, m: DVec2, theta: f64) -> Problem {
        Problem {
            robot: Robot {
                d: D,
                initial: Pose { m, theta },
                width: None,
            },
            reference,
            controller: Controller {
                kind: ControllerKind::Intermittent,
                k1: 0.2,
                k2: 1.0,
                rho: RHO,
                set: SwitchingSet::Box,
                inside: crate::sim::InsideLaw::Continuous,
            },
            schedule: Schedule::Periodic {
                period: 0.1,
                width: 0.07,
            },
            actuators: None,
            disturbance: None,
            digital: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A period breaks a bound only when its ratio is more than 1e-9
    /// (relative) over it: rounding at the bound is not a break, nor is a
    /// ratio at exactly bound·(1 + 1e-9).
    #[test]
    fn a_period_breaks_a_bound_only_beyond_rounding() {
        let at = |ratio: f64| PeriodContraction {
            k: 3,
            ratio,
            bound_proof: 0.5,
            bound_printed: 0.25,
        };
        for (bound, proof) in [(0.5, true), (0.25, false)] {
            let breaks = |c: PeriodContraction| {
                if proof {
                    c.breaks_proof()
                } else {
                    c.breaks_printed()
                }
            };
            assert!(!breaks(at(0.5 * bound)), "{bound}");
            assert!(!breaks(at(bound)), "{bound}");
            assert!(!breaks(at(bound * (1.0 + 5e-10))), "{bound}");
            // The edge itself is not a break.
            assert!(!breaks(at(bound * (1.0 + 1e-9))), "{bound}");
            assert!(breaks(at(bound * (1.0 + 2e-9))), "{bound}");
        }
    }
}
