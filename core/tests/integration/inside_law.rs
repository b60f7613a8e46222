//! `controller.inside`: "continuous" (the paper's (3.1) inside Ωρ, the
//! default) or "intermittent" ((3.2)'s windows inside Ωρ too): parsing,
//! the default's bytes, and the accuracy of the second against the
//! independent reference integrator (reference.rs, extended with the same
//! law in the set).

use crate::reference::{self as r, RefController, RefParams, RefSet, RefTrajectory};
use intertrack_core::scenario::{Scenario, PAPER_TOML};
use intertrack_core::sim::{simulate, InsideLaw, Mode, Run};

fn paper_with(sets: &[&str]) -> Result<Scenario, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(PAPER_TOML, "paper", &sets).map_err(|e| e.to_string())
}

/// Every sample of two runs, bit for bit.
fn same_bits(a: &Run, b: &Run) -> bool {
    a.samples.len() == b.samples.len()
        && a.samples.iter().zip(&b.samples).all(|(x, y)| {
            [
                x.t,
                x.m.x,
                x.m.y,
                x.theta,
                x.e.x,
                x.e.y,
                x.input.v,
                x.input.omega,
            ]
            .map(f64::to_bits)
                == [
                    y.t,
                    y.m.x,
                    y.m.y,
                    y.theta,
                    y.e.x,
                    y.e.y,
                    y.input.v,
                    y.input.omega,
                ]
                .map(f64::to_bits)
                && x.mode == y.mode
        })
        && a.metrics == b.metrics
        && a.transitions == b.transitions
}

/// `inside = "continuous"` written out is the default: the same problem
/// and the same run bit for bit, in continuous time and in the digital loop;
/// the scenario's TOML leaves it out, and writes `intermittent`.
#[test]
fn inside_continuous_written_explicitly_is_the_default_bit_for_bit() {
    for extra in [&[][..], &["digital.sample_period=0.033"][..]] {
        let mut without = vec!["theta0=2", "t_end=6"];
        without.extend_from_slice(extra);
        let mut with = without.clone();
        with.push("controller.inside=continuous");
        let (a, b) = (paper_with(&without).unwrap(), paper_with(&with).unwrap());
        assert_eq!(a.problem, b.problem);
        assert_eq!(b.problem.controller.inside, InsideLaw::Continuous);
        let (ra, rb) = (
            simulate(&a.problem, &a.options).unwrap(),
            simulate(&b.problem, &b.options).unwrap(),
        );
        assert!(same_bits(&ra, &rb), "{extra:?}");
        assert!(!a.to_toml().contains("inside"), "{}", a.to_toml());
    }
    let s = paper_with(&["controller.inside=intermittent"]).unwrap();
    assert_eq!(s.problem.controller.inside, InsideLaw::Intermittent);
    let text = s.to_toml();
    assert!(text.contains("inside = \"intermittent\""), "{text}");
    let again = Scenario::from_toml_str(&text, "again", &[]).unwrap();
    assert_eq!(again.problem, s.problem);
}

/// A bad value names the key, the value and the two values allowed; with
/// the continuous baseline the key is refused (it has no schedule to use).
#[test]
fn a_bad_inside_law_is_refused_naming_the_key_and_the_rule() {
    let err = paper_with(&["controller.inside=sometimes"]).unwrap_err();
    for part in [
        "controller.inside",
        "sometimes",
        "\"continuous\"",
        "\"intermittent\"",
    ] {
        assert!(err.contains(part), "`{err}` lacks {part}");
    }
    let err = paper_with(&["controller=continuous", "controller.inside=intermittent"]).unwrap_err();
    assert!(
        err.contains("controller.inside") && err.contains("kind `continuous`"),
        "{err}"
    );
    // The default spelled out is fine with the baseline.
    paper_with(&["controller=continuous", "controller.inside=continuous"]).unwrap();
}

/// The paper's parameters as the reference integrator takes them, with the
/// schedule inside Ωρ too.
fn reference_params(theta0: f64, x0: f64) -> RefParams {
    RefParams {
        x0,
        controller: RefController::IntermittentEverywhere,
        ..RefParams::paper(theta0)
    }
}

/// Against the reference integrator (RK4 at h = 1e-4 in error
/// coordinates, switching instants as step ends, crossings by bisection):
/// the pose within 1e-9 m (and rad) at every sample over 10 s, the mode
/// labels equal but at samples on a switching instant, the boundary
/// crossings at the same instants, no sliding; from θ0 = 2 (outside) and
/// from θ0 = 0 (inside from the start).
#[test]
fn inside_intermittent_agrees_with_the_reference_integrator() {
    for (theta0, x0) in [(2.0, -0.1), (0.0, -0.1)] {
        let t0 = format!("theta0={theta0}");
        let x = format!("x0={x0}");
        let s = paper_with(&[&t0, &x, "t_end=10", "controller.inside=intermittent"]).unwrap();
        let run = simulate(&s.problem, &s.options).unwrap();
        let params = reference_params(theta0, x0);
        assert_eq!(params.set, RefSet::Box);
        assert_eq!(params.traj, RefTrajectory::Paper);
        let reference = r::reference_run_full(&params, 10.0, s.options.sample_dt, 1e-4);
        assert_eq!(run.samples.len(), reference.samples.len());
        let mut worst: f64 = 0.0;
        let sch = &s.problem.schedule;
        for (a, b) in run.samples.iter().zip(&reference.samples) {
            assert_eq!(a.t, b.t);
            let dev = (a.m.x - b.x_m)
                .abs()
                .max((a.m.y - b.y_m).abs())
                .max((a.theta - b.theta).abs())
                .max((a.n.x - b.x_n).abs())
                .max((a.n.y - b.y_n).abs());
            worst = worst.max(dev);
            if a.mode.as_str() != b.mode {
                let (k, _) = sch.phase_at(a.t);
                let near = [sch.period_start(k), sch.on_end(k), sch.period_start(k + 1)]
                    .iter()
                    .any(|&ti| (ti - a.t).abs() < 1e-9);
                assert!(
                    near,
                    "θ0 = {theta0}: mode {} vs {} at {}",
                    a.mode, b.mode, a.t
                );
            }
        }
        eprintln!("θ0 = {theta0}: worst deviation {worst:e}");
        assert!(worst <= 1e-9, "θ0 = {theta0}: worst deviation {worst:e}");
        // Crossings of ∂Ωρ: where the label changes, the same instants.
        let ours: Vec<f64> = run
            .transitions
            .iter()
            .filter(|t| t.crosses_boundary() && t.from != Mode::Off && t.to != Mode::Off)
            .map(|t| t.t)
            .collect();
        let theirs: Vec<f64> = reference
            .events
            .iter()
            .filter(|e| e.from != e.to && e.from != "off" && e.to != "off")
            .map(|e| e.t)
            .collect();
        assert_eq!(ours.len(), theirs.len(), "{ours:?} vs {theirs:?}");
        for (a, b) in ours.iter().zip(&theirs) {
            assert!((a - b).abs() < 1e-8, "crossing at {a} vs {b}");
        }
        let m = &run.metrics;
        assert_eq!(m.sliding_time(), 0.0, "the same law on both sides");
        // Every rest is inactive: 30 % of each period.
        assert!(
            (m.active_fraction - 0.7).abs() < 1e-9,
            "{}",
            m.active_fraction
        );
        assert!(run.theorem.warnings[0].contains("does not cover"));
    }
}

/// In the digital loop the schedule acts inside the set too: the rest of
/// each period sends zero input there (mode `off`), the windows (3.2)'s
/// gains (mode `inside`).
#[test]
fn the_digital_loop_uses_the_schedule_inside_the_set() {
    let s = paper_with(&[
        "t_end=2",
        "controller.inside=intermittent",
        "digital.sample_period=0.01",
        "sample_dt=0.01",
    ])
    .unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    let sch = &s.problem.schedule;
    for x in &run.samples {
        let (k, on) = sch.phase_at(x.t);
        // The loop reads the phase with a 1e-9·T allowance: a sample at a
        // switching instant up to rounding may fall on either side.
        let near = [sch.period_start(k), sch.on_end(k), sch.period_start(k + 1)]
            .iter()
            .any(|&ti| (ti - x.t).abs() < 1e-9);
        if near {
            continue;
        }
        if on {
            assert_eq!(x.mode, Mode::Inside, "at {}", x.t);
            assert_ne!(x.input.v, 0.0, "at {}", x.t);
        } else {
            assert_eq!(x.mode, Mode::Off, "at {}", x.t);
            assert_eq!((x.input.v, x.input.omega), (0.0, 0.0), "at {}", x.t);
        }
    }
}
