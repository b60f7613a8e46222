//! The control-law variants of the resource comparison as the Controller
//! section offers them, as plain Rust: which variant a [`Problem`] is (derived
//! from its fields, never stored beside them), what choosing one writes into
//! the problem, and the repair of the event trigger's parameters. The laws
//! are those of `intertrack compare` ([`crate::compare::Builtin`]):
//!
//! | variant | controller | digital |
//! |---|---|---|
//! | paper | intermittent, (3.1) inside Ωρ | none |
//! | continuous | continuous (3.1) | none, or periodic |
//! | intermittent everywhere | intermittent, (3.2)'s windows inside Ωρ too | none, or periodic |
//! | event-triggered | the paper's law | trigger `event` (σ, ε, min interval) |
//! | sampled | the paper's law | trigger `periodic` |
//! | impulsive | the paper's law, schedule `impulsive` (Δ → 0, Remark 1) | none, or periodic |
//!
//! The comparison runs every variant on a digital controller; the paper's
//! law on one is what the selector calls *sampled*.

use super::model::positive as finite_at_least;
use crate::compare::Builtin;
use crate::sim::{ControllerKind, Digital, InsideLaw, Problem, Schedule, Trigger};

/// σ of the event trigger when it is switched on.
pub const DEFAULT_SIGMA: f64 = 0.1;
/// ε of the event trigger when it is switched on (m).
pub const DEFAULT_EPSILON: f64 = 0.001;
/// Least time between two events when the trigger is switched on (s).
pub const DEFAULT_MIN_INTERVAL: f64 = 0.0;
/// Largest σ the editor allows (σ < 1).
pub const SIGMA_MAX: f64 = 0.99;
/// Smallest ε (m) allowed while the min interval is 0: with ε = 0 and no
/// least interval the threshold σ|ẽ| shrinks to 0 with the error, and
/// nothing bounds how often the trigger fires (Zeno behaviour).
pub const EPSILON_MIN: f64 = 1e-4;
/// Why ε cannot go below [`EPSILON_MIN`] (shown beside the ε slider).
pub const ZENO_NOTE: &str =
    "ε ≥ 1e-4 m while the min interval is 0: with neither, nothing bounds how often events fire (Zeno)";
/// Δ/T of the periodic schedule a variant restores when it leaves the
/// impulsive one: the paper's 0.07/0.1.
pub const RESTORED_DUTY: f64 = 0.7;

/// The digital controller a variant switches on when the problem has none:
/// the GRITSbot's rate, no delay, no noise.
pub const DEFAULT_DIGITAL: Digital = Digital {
    sample_period: 0.033,
    delay: 0.0,
    noise_position: 0.0,
    noise_heading: 0.0,
    seed: 1,
    trigger: Trigger::Periodic,
};

/// The event trigger with the default σ, ε and min interval.
pub const DEFAULT_EVENT: Trigger = Trigger::Event {
    sigma: DEFAULT_SIGMA,
    epsilon: DEFAULT_EPSILON,
    min_interval: DEFAULT_MIN_INTERVAL,
};

/// A control-law variant of the resource comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variant {
    /// The paper's law: (3.2) outside Ωρ, (3.1) inside, in continuous time.
    Paper,
    /// The continuous baseline (3.1).
    Continuous,
    /// (3.2)'s windows inside Ωρ as well.
    IntermittentEverywhere,
    /// The paper's law on a digital controller that sends a command on events.
    EventTriggered,
    /// The paper's law on a digital controller that sends a command every Ts.
    Sampled,
    /// The impulsive limit Δ → 0 of the paper's Remark 1: a jump of the pose
    /// at each kT outside Ωρ.
    Impulsive,
}

impl Variant {
    /// Every variant, in the order the selector shows them.
    pub const ALL: [Variant; 6] = [
        Variant::Paper,
        Variant::Continuous,
        Variant::IntermittentEverywhere,
        Variant::EventTriggered,
        Variant::Sampled,
        Variant::Impulsive,
    ];

    /// The law of `intertrack compare` this variant is.
    pub fn builtin(self) -> Builtin {
        match self {
            Variant::Paper => Builtin::Paper,
            Variant::Continuous => Builtin::Continuous,
            Variant::IntermittentEverywhere => Builtin::IntermittentEverywhere,
            Variant::EventTriggered => Builtin::Event,
            Variant::Sampled => Builtin::Sampled,
            Variant::Impulsive => Builtin::Impulsive,
        }
    }

    /// The variant of a law of `intertrack compare`.
    pub fn of_builtin(builtin: Builtin) -> Variant {
        match builtin {
            Builtin::Paper => Variant::Paper,
            Builtin::Continuous => Variant::Continuous,
            Builtin::IntermittentEverywhere => Variant::IntermittentEverywhere,
            Builtin::Event => Variant::EventTriggered,
            Builtin::Sampled => Variant::Sampled,
            Builtin::Impulsive => Variant::Impulsive,
        }
    }

    /// The key: the name `intertrack compare --variant` takes.
    pub fn key(self) -> &'static str {
        self.builtin().name()
    }

    /// The name on the selector.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::Continuous => "continuous",
            Variant::IntermittentEverywhere => "intermittent everywhere",
            Variant::EventTriggered => "event-triggered",
            Variant::Sampled => "sampled",
            Variant::Impulsive => "impulsive",
        }
    }

    /// What the variant is, for the selector's hover text.
    pub fn hint(self) -> &'static str {
        match self {
            Variant::Paper => {
                "the paper's law: (3.2)'s windows outside Ωρ, (3.1) inside, in continuous time"
            }
            Variant::Continuous => "the continuous law (3.1) everywhere",
            Variant::IntermittentEverywhere => {
                "(3.2)'s windows inside Ωρ too: the error converges to a bound, not to 0"
            }
            Variant::EventTriggered => {
                "the paper's law on a digital controller that sends a command when |e − e(t_k)| ≥ σ|e| + ε"
            }
            Variant::Sampled => {
                "the paper's law on a digital controller that sends a command every Ts"
            }
            Variant::Impulsive => {
                "Remark 1's limit of Δ to 0: outside Ωρ the pose jumps at each kT and the robot stands between; (3.1) inside"
            }
        }
    }

    /// The variant `problem` is.
    pub fn of(problem: &Problem) -> Variant {
        let c = &problem.controller;
        if matches!(problem.schedule, Schedule::Impulsive { .. }) {
            return Variant::Impulsive;
        }
        match (c.kind, c.inside, problem.digital.map(|d| d.trigger)) {
            (_, _, Some(Trigger::Event { .. })) => Variant::EventTriggered,
            (ControllerKind::Continuous, _, _) => Variant::Continuous,
            (ControllerKind::Intermittent, InsideLaw::Intermittent, _) => {
                Variant::IntermittentEverywhere
            }
            (ControllerKind::Intermittent, InsideLaw::Continuous, Some(Trigger::Periodic)) => {
                Variant::Sampled
            }
            (ControllerKind::Intermittent, InsideLaw::Continuous, None) => Variant::Paper,
        }
    }

    /// Writes the variant into `problem`: the controller's kind and inside
    /// law and the digital controller's presence and trigger. Gains, ρ, the
    /// schedule, Ts, τ and noise stay (*paper* removes the digital
    /// controller); a digital controller switched on is [`DEFAULT_DIGITAL`],
    /// an event trigger switched on [`DEFAULT_EVENT`] (one already there
    /// keeps its σ, ε and min interval). *Impulsive* sets the schedule to
    /// the impulsive limit at the same period; leaving it restores a
    /// periodic schedule with Δ = [`RESTORED_DUTY`]·T.
    pub fn apply(self, problem: &mut Problem) {
        let (kind, inside) = match self {
            Variant::Continuous => (ControllerKind::Continuous, InsideLaw::Continuous),
            Variant::IntermittentEverywhere => {
                (ControllerKind::Intermittent, InsideLaw::Intermittent)
            }
            Variant::Paper | Variant::EventTriggered | Variant::Sampled | Variant::Impulsive => {
                (ControllerKind::Intermittent, InsideLaw::Continuous)
            }
        };
        let period = problem.schedule.period();
        match (self, &problem.schedule) {
            (Variant::Impulsive, _) => problem.schedule = Schedule::Impulsive { period },
            (_, Schedule::Impulsive { .. }) => {
                problem.schedule = Schedule::Periodic {
                    period,
                    width: RESTORED_DUTY * period,
                }
            }
            _ => {}
        }
        let c = &mut problem.controller;
        c.kind = kind;
        c.inside = inside;
        match self {
            Variant::Paper => problem.digital = None,
            Variant::EventTriggered => {
                let d = problem.digital.get_or_insert(DEFAULT_DIGITAL);
                if d.trigger == Trigger::Periodic {
                    d.trigger = DEFAULT_EVENT;
                }
            }
            Variant::Sampled => {
                problem.digital.get_or_insert(DEFAULT_DIGITAL).trigger = Trigger::Periodic
            }
            _ => {
                if let Some(d) = &mut problem.digital {
                    d.trigger = Trigger::Periodic;
                }
            }
        }
    }
}

/// Repairs an event trigger into one that cannot fire without bound:
/// σ ∈ [0, [`SIGMA_MAX`]], ε ≥ 0, min interval ≥ 0, all finite, and
/// ε ≥ [`EPSILON_MIN`] while the min interval is 0 (see [`ZENO_NOTE`]).
/// A periodic trigger, and values already valid, are left untouched.
pub fn sanitize_trigger(trigger: &mut Trigger) {
    let Trigger::Event {
        sigma,
        epsilon,
        min_interval,
    } = trigger
    else {
        return;
    };
    if !sigma.is_finite() {
        *sigma = DEFAULT_SIGMA;
    }
    *sigma = sigma.clamp(0.0, SIGMA_MAX);
    finite_at_least(min_interval, 0.0);
    let floor = if *min_interval > 0.0 {
        0.0
    } else {
        EPSILON_MIN
    };
    finite_at_least(epsilon, floor);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn every_variant_is_what_it_writes() {
        for start in Variant::ALL {
            for v in Variant::ALL {
                let mut p = Scenario::paper().problem;
                start.apply(&mut p);
                v.apply(&mut p);
                assert_eq!(Variant::of(&p), v, "{start:?} then {v:?}");
            }
        }
        assert_eq!(Variant::of(&Scenario::paper().problem), Variant::Paper);
        for b in Builtin::ALL {
            assert_eq!(Variant::of_builtin(b).builtin(), b);
        }
    }

    #[test]
    fn the_event_trigger_keeps_its_parameters_and_the_digital_its_rate() {
        let mut p = Scenario::paper().problem;
        Variant::EventTriggered.apply(&mut p);
        assert_eq!(p.digital.map(|d| d.trigger), Some(DEFAULT_EVENT));
        let kept = Trigger::Event {
            sigma: 0.3,
            epsilon: 0.02,
            min_interval: 0.1,
        };
        if let Some(d) = &mut p.digital {
            d.trigger = kept;
            d.sample_period = 0.01;
        }
        Variant::EventTriggered.apply(&mut p);
        assert_eq!(p.digital.map(|d| d.trigger), Some(kept));
        Variant::Sampled.apply(&mut p);
        let d = p.digital.expect("sampled is digital");
        assert_eq!((d.trigger, d.sample_period), (Trigger::Periodic, 0.01));
        Variant::Continuous.apply(&mut p);
        assert_eq!(p.digital.map(|d| d.sample_period), Some(0.01));
        Variant::Paper.apply(&mut p);
        assert_eq!(p.digital, None);
    }

    #[test]
    fn the_trigger_repair_rules_out_zeno_and_keeps_valid_values() {
        let event = |sigma, epsilon, min_interval| Trigger::Event {
            sigma,
            epsilon,
            min_interval,
        };
        let repaired = |mut t: Trigger| {
            sanitize_trigger(&mut t);
            t
        };
        assert_eq!(repaired(event(0.0, 0.0, 0.0)), event(0.0, EPSILON_MIN, 0.0));
        assert_eq!(repaired(event(0.5, 0.0, 0.0)), event(0.5, EPSILON_MIN, 0.0));
        assert_eq!(repaired(event(0.0, 0.0, 0.05)), event(0.0, 0.0, 0.05));
        assert_eq!(
            repaired(event(1.5, -1.0, -2.0)),
            event(SIGMA_MAX, EPSILON_MIN, 0.0)
        );
        assert_eq!(
            repaired(event(f64::NAN, f64::INFINITY, f64::NAN)),
            event(DEFAULT_SIGMA, EPSILON_MIN, 0.0)
        );
        assert_eq!(repaired(DEFAULT_EVENT), DEFAULT_EVENT);
        assert_eq!(repaired(Trigger::Periodic), Trigger::Periodic);
    }
}
