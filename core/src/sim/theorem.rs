//! Theorem 1 of the paper, read critically.
//!
//! Condition (3.3) as printed is `2ρ v_max T < k1 ∨ |d| k2` with ∨ = max.
//! The proof's step (3.4) bounds `−k1' ẽx² − |d| k2' ẽy²` by
//! `−2 (k1 ∨ |d|k2) V / Δ_k`, which holds only with the *minimum*: the
//! decay rate is `−k1 ẽx² − |d| k2 ẽy² ≤ −2 min(k1, |d|k2) V`. With the
//! minimum, the rest of the proof goes through:
//! `V((k+1)T) ≤ e^{−2 min(k1,|d|k2) + 4 ρ v_max (T − Δ_k)} V(kT) ≤ e^{−σ} V(kT)`
//! for every period spent wholly outside the switching set, with
//! `σ = 2 min(k1, |d|k2) − 4 ρ v_max T`.

use super::model::{ControllerKind, InsideLaw, Problem, SwitchingSet};

/// The two readings of condition (3.3) and what follows from them.
///
/// ```
/// use intertrack_core::scenario::Scenario;
/// use intertrack_core::sim::TheoremCheck;
/// let scenario = Scenario::paper();
/// let check = TheoremCheck::evaluate(&scenario.problem);
/// assert!(check.printed_holds && check.proof_holds);
/// assert!((check.sigma_proof - 0.008).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct TheoremCheck {
    /// v_max of the reference (the paper's assumption in §2.1).
    pub v_max: f64,
    /// Left-hand side 2 ρ v_max T.
    pub lhs: f64,
    /// k1 ∨ |d| k2 (max), the right-hand side as printed.
    pub rhs_printed: f64,
    /// min(k1, |d| k2), the right-hand side the proof needs.
    pub rhs_proof: f64,
    /// (3.3) as printed holds.
    pub printed_holds: bool,
    /// The corrected condition 2 ρ v_max T < min(k1, |d| k2) holds.
    pub proof_holds: bool,
    /// rhs_printed − lhs.
    pub margin_printed: f64,
    /// rhs_proof − lhs.
    pub margin_proof: f64,
    /// σ from the printed reading: 2 (k1 ∨ |d|k2) − 4 ρ v_max T.
    pub sigma_printed: f64,
    /// σ the proof actually delivers: 2 min(k1, |d|k2) − 4 ρ v_max T.
    pub sigma_proof: f64,
    /// Plain-language warnings (the readings disagree, the box is not
    /// invariant under (3.1), …).
    pub warnings: Vec<String>,
}

impl TheoremCheck {
    /// Evaluates both readings for a problem.
    pub fn evaluate(problem: &Problem) -> Self {
        let c = &problem.controller;
        let d = problem.robot.d.abs();
        let v_max = problem.reference.v_max();
        let period = problem.schedule.period();
        let lhs = 2.0 * c.rho * v_max * period;
        let a = c.k1;
        let b = d * c.k2;
        let rhs_printed = a.max(b);
        let rhs_proof = a.min(b);
        let printed_holds = lhs < rhs_printed;
        let proof_holds = lhs < rhs_proof;
        let mut warnings = Vec::new();
        if printed_holds && !proof_holds {
            warnings.push(format!(
                "(3.3) as printed holds (2ρv_maxT = {lhs:.6} < max(k1, |d|k2) = {rhs_printed:.6}) \
                 but the proof needs min(k1, |d|k2) = {rhs_proof:.6}: convergence is not guaranteed"
            ));
        }
        if !printed_holds {
            warnings.push(format!(
                "(3.3) fails: 2ρv_maxT = {lhs:.6} ≥ max(k1, |d|k2) = {rhs_printed:.6}; \
                 Theorem 1 says nothing about this setting"
            ));
        }
        if c.kind == ControllerKind::Intermittent && c.inside == InsideLaw::Intermittent {
            warnings.push(
                "Theorem 1 does not cover controller.inside = \"intermittent\": inside Ωρ \
                 (3.2)'s windows act too, so the error converges to a bound, not to 0"
                    .to_string(),
            );
        }
        if c.set == SwitchingSet::Box {
            warnings.push(
                "the box Ωρ is not invariant under (3.1): the error can leave it again \
                 (the proof's last step assumes it stays); the disc |ẽ| ≤ 1/ρ is invariant"
                    .to_string(),
            );
        }
        // Theorem 1 and the disc's invariance are about the ideal robot.
        let actuators = problem.actuators.as_ref();
        let mut beyond = Vec::new();
        if actuators.is_some_and(|a| a.has_limits()) {
            beyond.push("actuator limits");
        }
        if actuators.is_some_and(|a| a.v_gain != 1.0 || a.omega_gain != 1.0) {
            beyond.push("actuator gains");
        }
        if problem.disturbance.is_some_and(|w| !w.is_zero()) {
            beyond.push("a disturbance");
        }
        if problem.digital.is_some() {
            beyond.push("a digital controller");
        }
        if !beyond.is_empty() {
            let disc = match c.set {
                SwitchingSet::Disc => {
                    "; nor is the disc invariant under (3.1) then: the error can be pushed \
                     out through its circle (in continuous time it then slides there while \
                     (3.2) pushes it back)"
                }
                // The box's own note says the disc is invariant: not here.
                SwitchingSet::Box => "; nor, with them, is the disc |ẽ| ≤ 1/ρ invariant",
            };
            warnings.push(format!(
                "Theorem 1 is about the ideal continuous-time robot, and this scenario adds {}: \
                 (3.3) does not cover them{disc}",
                beyond.join(", ")
            ));
        }
        TheoremCheck {
            v_max,
            lhs,
            rhs_printed,
            rhs_proof,
            printed_holds,
            proof_holds,
            margin_printed: rhs_printed - lhs,
            margin_proof: rhs_proof - lhs,
            sigma_printed: 2.0 * rhs_printed - 2.0 * lhs,
            sigma_proof: 2.0 * rhs_proof - 2.0 * lhs,
            warnings,
        }
    }

    /// The readings disagree (one holds, the other does not).
    pub fn disagree(&self) -> bool {
        self.printed_holds != self.proof_holds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::robot::{Actuators, Digital, Disturbance};
    use crate::sim::{Controller, ControllerKind, Pose, Reference, Robot, Schedule};
    use glam::DVec2;

    /// A straight-line reference with |ẋP| = 0.5 m/s, ρ = 1, T = 0.2:
    /// 2ρ·v_max·T = 0.2 exactly in floating point.
    fn line_with(k1: f64, k2: f64, d: f64) -> TheoremCheck {
        TheoremCheck::evaluate(&line_problem(k1, k2, d, SwitchingSet::Box))
    }

    fn line_problem(k1: f64, k2: f64, d: f64, set: SwitchingSet) -> Problem {
        Problem {
            robot: Robot {
                d,
                initial: Pose {
                    m: DVec2::ZERO,
                    theta: 0.0,
                },
                width: None,
            },
            reference: Reference::Line {
                start: DVec2::ZERO,
                velocity: DVec2::new(0.5, 0.0),
            },
            controller: Controller {
                kind: ControllerKind::Intermittent,
                k1,
                k2,
                rho: 1.0,
                set,
                inside: crate::sim::InsideLaw::Continuous,
            },
            schedule: Schedule::Periodic {
                period: 0.2,
                width: 0.1,
            },
            actuators: None,
            disturbance: None,
            digital: None,
        }
    }

    #[test]
    fn equality_does_not_satisfy_the_strict_condition() {
        // min = max = 0.2 = 2ρ v_max T: neither reading holds (strict <).
        let eq = line_with(0.2, 0.2, 1.0);
        assert_eq!(eq.lhs, 0.2);
        assert_eq!((eq.rhs_printed, eq.rhs_proof), (0.2, 0.2));
        assert!(!eq.printed_holds && !eq.proof_holds);
        assert_eq!((eq.margin_printed, eq.margin_proof), (0.0, 0.0));
        // Equal to the min only: the printed reading holds, the proof's does not.
        let min_eq = line_with(0.2, 0.4, 1.0);
        assert!(min_eq.printed_holds && !min_eq.proof_holds);
        // Just above on both sides: both hold.
        let above = line_with(0.2000001, 0.2000001, 1.0);
        assert!(above.printed_holds && above.proof_holds);
    }

    #[test]
    fn disagreement_is_exactly_one_reading_holding() {
        let both = line_with(0.3, 0.3, 1.0);
        assert!(both.printed_holds && both.proof_holds && !both.disagree());
        let neither = line_with(0.1, 0.1, 1.0);
        assert!(!neither.printed_holds && !neither.proof_holds && !neither.disagree());
        let printed_only = line_with(1.0, 0.1, 1.0);
        assert!(printed_only.printed_holds && !printed_only.proof_holds);
        assert!(printed_only.disagree());
        assert!(printed_only
            .warnings
            .iter()
            .any(|w| w.contains("the proof needs")));
        // σ = 2·rhs − 4ρ v_max T.
        assert!((printed_only.sigma_printed - (2.0 * 1.0 - 0.4)).abs() < 1e-15);
        assert!((printed_only.sigma_proof - (2.0 * 0.1 - 0.4)).abs() < 1e-15);
        // And where the gains are not 1 (so that 2·rhs and 2/rhs differ).
        assert!((both.sigma_printed - (2.0 * 0.3 - 0.4)).abs() < 1e-15);
        assert!((both.sigma_proof - (2.0 * 0.3 - 0.4)).abs() < 1e-15);
    }

    #[test]
    fn each_warning_appears_exactly_when_its_condition_holds() {
        let check = |k1, k2, set| TheoremCheck::evaluate(&line_problem(k1, k2, 1.0, set));
        let only = |c: &TheoremCheck, text: &str| {
            assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
            assert!(c.warnings[0].contains(text), "{:?}", c.warnings);
        };
        // Both readings hold on the disc: nothing to warn about.
        let quiet = check(0.3, 0.3, SwitchingSet::Disc);
        assert!(quiet.warnings.is_empty(), "{:?}", quiet.warnings);
        // The same on the box: only that the box is not invariant.
        only(&check(0.3, 0.3, SwitchingSet::Box), "not invariant");
        // Neither holds: only that (3.3) fails.
        only(&check(0.1, 0.1, SwitchingSet::Disc), "(3.3) fails");
        // The printed reading alone: only that the proof needs the minimum.
        only(&check(1.0, 0.1, SwitchingSet::Disc), "the proof needs");
    }

    /// The real-robot layer is named where it is present, and on the disc
    /// its invariance is taken back; an ideal `[actuators]` (no limits, unit
    /// gains) and a zero disturbance add nothing.
    #[test]
    fn the_real_robot_layer_is_beyond_the_theorem() {
        let quiet = |mut p: Problem| {
            p.actuators = Some(Actuators::default());
            p.disturbance = Some(Disturbance::default());
            assert!(TheoremCheck::evaluate(&p).warnings.is_empty());
        };
        quiet(line_problem(0.3, 0.3, 1.0, SwitchingSet::Disc));
        let warned = |p: &Problem| {
            let check = TheoremCheck::evaluate(p);
            assert_eq!(check.warnings.len(), 1, "{:?}", check.warnings);
            check.warnings[0].clone()
        };
        let mut p = line_problem(0.3, 0.3, 1.0, SwitchingSet::Disc);
        p.disturbance = Some(Disturbance {
            omega: 0.3,
            ..Disturbance::default()
        });
        let w = warned(&p);
        assert!(w.contains("adds a disturbance:"), "{w}");
        assert!(w.contains("nor is the disc invariant"), "{w}");
        let mut p = line_problem(0.3, 0.3, 1.0, SwitchingSet::Disc);
        p.actuators = Some(Actuators {
            v_limit: Some(1.0),
            omega_gain: 0.9,
            ..Actuators::default()
        });
        p.digital = Some(Digital {
            sample_period: 0.01,
            delay: 0.0,
            noise_position: 0.0,
            noise_heading: 0.0,
            seed: 1,
            trigger: crate::sim::Trigger::Periodic,
        });
        let w = warned(&p);
        assert!(
            w.contains("adds actuator limits, actuator gains, a digital controller:"),
            "{w}"
        );
        assert!(w.contains("nor is the disc invariant"), "{w}");
        // On the box the real-robot note takes back the box note's "the disc
        // is invariant".
        let mut p = line_problem(0.3, 0.3, 1.0, SwitchingSet::Box);
        p.disturbance = Some(Disturbance {
            vx: 0.1,
            ..Disturbance::default()
        });
        let check = TheoremCheck::evaluate(&p);
        assert_eq!(check.warnings.len(), 2, "{:?}", check.warnings);
        assert!(check.warnings[0].contains("not invariant"));
        assert!(check.warnings[1].contains("adds a disturbance:"));
        assert!(
            check.warnings[1].contains("nor, with them, is the disc"),
            "{:?}",
            check.warnings
        );
    }

    /// `controller.inside = "intermittent"` is beyond Theorem 1, and said
    /// to be; the default is not.
    #[test]
    fn the_intermittent_inside_law_is_beyond_the_theorem() {
        let covers = |p: &Problem| {
            !TheoremCheck::evaluate(p)
                .warnings
                .iter()
                .any(|w| w.contains("Theorem 1 does not cover controller.inside"))
        };
        let mut p = line_problem(0.5, 2.0, 0.5, SwitchingSet::Disc);
        assert!(covers(&p));
        p.controller.inside = crate::sim::InsideLaw::Intermittent;
        assert!(!covers(&p));
        let w = TheoremCheck::evaluate(&p).warnings;
        assert!(w[0].contains("converges to a bound, not to 0"), "{w:?}");
    }
}
