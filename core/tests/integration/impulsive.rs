//! The impulsive limit (schedule.kind = "impulsive", the paper's Remark 1)
//! in continuous time: against an independent integration
//! (reference_impulsive.rs) to 1e-9 m, as the limit of the periodic law with
//! Δ → 0 (first order in Δ), the jump stopping on ∂Ωρ, the robot standing
//! between impulses, and its metrics.

use crate::reference_impulsive::ImpParams;
use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode, Run, SwitchingSet};

/// The paper's example with the impulsive schedule and `sets` on top.
fn impulsive(sets: &[&str]) -> Scenario {
    let mut all = vec!["schedule.kind=impulsive"];
    all.extend_from_slice(sets);
    match Scenario::shipped("paper", &all) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn run_of(s: &Scenario) -> Run {
    match simulate(&s.problem, &s.options) {
        Ok(r) => r,
        Err(e) => panic!("{e}"),
    }
}

fn reference_of(s: &Scenario) -> ImpParams {
    let p = &s.problem;
    ImpParams {
        d: p.robot.d,
        k1: p.controller.k1,
        k2: p.controller.k2,
        rho: p.controller.rho,
        disc: p.controller.set == SwitchingSet::Disc,
        period: p.schedule.period(),
        pose: [
            p.robot.initial.m.x,
            p.robot.initial.m.y,
            p.robot.initial.theta,
        ],
        t_end: s.options.t_end,
        dt: s.options.sample_dt,
    }
}

/// Over 5 s, from starts that take 1 to 15 impulses to reach Ωρ (by the
/// jump itself, or by the drift of P between impulses), the positions and
/// heading at every sample agree with the independent integration to
/// 1e-9 (m, rad), the impulse instants are the same kT, and the entry time
/// agrees to 1e-9 s.
#[test]
fn matches_an_independent_integration_to_1e_9() {
    let cases: [&[&str]; 4] = [
        &["theta0=2", "set=disc"],
        &["theta0=2", "set=box"],
        &["x0=-1.0", "y0=0.6", "theta0=2.5", "set=disc"],
        &["x0=0.8", "y0=-0.9", "theta0=-1", "set=disc", "period=0.3"],
    ];
    for sets in cases {
        let mut all = sets.to_vec();
        all.push("t_end=5");
        let s = impulsive(&all);
        let run = run_of(&s);
        assert!(
            run.samples.iter().all(|x| x.mode != Mode::Sliding),
            "{sets:?}: the reference does not slide"
        );
        let r = reference_of(&s).run();
        assert!(!r.impulses.is_empty(), "{sets:?}: starts outside");
        assert_eq!(run.update_times, r.impulses, "{sets:?}");
        let entry = run.metrics.first_entry;
        match (entry, r.entry) {
            (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-9, "{sets:?}: entry {a} vs {b}"),
            other => panic!("{sets:?}: entries {other:?}"),
        }
        let mut worst = (0.0f64, 0.0f64);
        for (x, y) in run.samples.iter().zip(&r.poses) {
            let dm = (x.m.x - y[0]).hypot(x.m.y - y[1]);
            let dth = (x.theta - y[2]).abs();
            worst = (worst.0.max(dm), worst.1.max(dth));
        }
        assert_eq!(run.samples.len(), r.poses.len());
        eprintln!(
            "{sets:?}: {} impulses, entry {:?}, max |ΔM| = {:.2e} m, max |Δθ| = {:.2e}",
            r.impulses.len(),
            entry,
            worst.0,
            worst.1
        );
        assert!(worst.0 <= 1e-9 && worst.1 <= 1e-9, "{sets:?}: {worst:?}");
    }
}

/// The periodic law with Δ = T/10, T/20, …, T/320 (same T) converges to the
/// impulsive run: the largest pose error at the mid-period instants
/// kT + T/2 (past every on-window) over 4 s shrinks like Δ: the fitted
/// order is in [0.8, 1.2] (measured: see the printed line).
#[test]
fn the_periodic_law_converges_to_it_at_first_order() {
    let base = [
        "x0=-1.0",
        "y0=0.6",
        "theta0=2.5",
        "t_end=4",
        "sample_dt=0.05",
    ];
    let limit = run_of(&impulsive(&base));
    assert!(limit.update_times.len() > 5);
    let mut points = Vec::new();
    for n in [10u32, 20, 40, 80, 160, 320] {
        let width = format!("width={}", 0.1 / n as f64);
        let mut sets = base.to_vec();
        sets.push(&width);
        let s = match Scenario::shipped("paper", &sets) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        let run = run_of(&s);
        let mut err = 0.0f64;
        for (i, (a, b)) in run.samples.iter().zip(&limit.samples).enumerate() {
            if i % 2 == 1 {
                err = err.max((a.m - b.m).length()).max((a.theta - b.theta).abs());
            }
        }
        points.push((0.1 / n as f64, err));
    }
    // Least-squares slope of log(err) against log(Δ).
    let logs: Vec<(f64, f64)> = points.iter().map(|&(d, e)| (d.ln(), e.ln())).collect();
    let n = logs.len() as f64;
    let (mx, my) = (
        logs.iter().map(|p| p.0).sum::<f64>() / n,
        logs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let order = logs.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / logs.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    eprintln!("Δ → error: {points:?}; fitted order {order:.3}");
    assert!((0.8..=1.2).contains(&order), "order {order}: {points:?}");
    assert!(
        points[points.len() - 1].1 < 0.05 * points[0].1,
        "{points:?}"
    );
}

/// Where a jump reaches ∂Ωρ it stops there: at the impulse that enters, the
/// error is on the boundary (|g| ≤ 1e-12) and (3.1) takes over at that
/// instant (a transition Off → Inside at kT).
#[test]
fn the_jump_stops_on_the_boundary() {
    for set in ["set=disc", "set=box"] {
        let s = impulsive(&["theta0=2", set, "t_end=3"]);
        let run = run_of(&s);
        let c = &s.problem.controller;
        let last = *run.update_times.last().unwrap_or(&f64::NAN);
        let entry = run
            .transitions
            .iter()
            .find(|tr| tr.to == Mode::Inside)
            .copied();
        let Some(entry) = entry else {
            panic!("{set}: never enters")
        };
        assert_eq!(entry.t, last, "{set}: enters at its last impulse");
        assert_eq!(entry.from, Mode::Off, "{set}");
        let g = c.set.g(c.rho, entry.e);
        assert!(g.abs() <= 1e-12, "{set}: g = {g:e}");
        assert_eq!(run.metrics.first_entry, Some(last), "{set}");
    }
}

/// Between impulses outside the robot stands (v = ω = 0, the pose does not
/// change, mode off); the sample at an impulse instant kT is the right
/// limit: the pose after the jump, the mode after it.
#[test]
fn the_robot_stands_between_impulses_and_samples_at_kt_are_right_limits() {
    let s = impulsive(&["x0=-1.0", "y0=0.6", "theta0=2.5", "t_end=1"]);
    let run = run_of(&s);
    assert!(run.update_times.len() >= 10, "{:?}", run.update_times);
    let r = reference_of(&s);
    let mut jumps = 0;
    for (i, x) in run.samples.iter().enumerate() {
        assert_eq!(x.mode, Mode::Off, "t = {}", x.t);
        assert_eq!((x.input.v, x.input.omega), (0.0, 0.0));
        if i == 0 {
            continue;
        }
        let prev = &run.samples[i - 1];
        // An impulse in (t_{i−1}, t_i]: kT and i·dt are compared as the
        // floats they are (3·0.1 > 30·0.01), as the integrator does.
        let impulse = run
            .update_times
            .iter()
            .find(|&&tau| prev.t < tau && tau <= x.t);
        match impulse {
            None => assert_eq!((x.m, x.theta), (prev.m, prev.theta), "t = {}", x.t),
            Some(&tau) => {
                jumps += 1;
                let (after, _) = r.jump(tau, [prev.m.x, prev.m.y, prev.theta]);
                let dm = (x.m.x - after[0]).hypot(x.m.y - after[1]);
                assert!(dm < 1e-9, "t = {}: {dm:e}", x.t);
                assert!((x.m - prev.m).length() > 1e-3, "t = {}: jumps", x.t);
            }
        }
    }
    // The sample at t = 0 is the right limit of the impulse at 0.
    assert_eq!(run.update_times[0], 0.0);
    let m0 = s.problem.robot.initial.m;
    assert!((run.samples[0].m - m0).length() > 1e-3);
    assert_eq!(jumps, run.update_times.len() - 1);
    // Impulses take no time: the run spends none of it active, and sends
    // one update per impulse (no (3.1) in this run).
    assert_eq!(run.metrics.active_fraction, 0.0);
    assert_eq!(run.metrics.updates, Some(run.update_times.len() as u64));
    assert_eq!(run.metrics.switches, 0);
    assert!(run.metrics.effort_l1 > 0.0);
    // A run that enters Ωρ uses (3.1), a continuous-time law: no finite count.
    let entering = run_of(&impulsive(&["theta0=2", "t_end=3"]));
    assert!(entering.metrics.first_entry.is_some());
    assert_eq!(entering.metrics.updates, None);
    // Nothing of this for the periodic law.
    let periodic = run_of(&Scenario::shipped("paper", &["theta0=2", "t_end=3"]).unwrap());
    assert!(periodic.update_times.is_empty());
    assert_eq!(periodic.metrics.updates, None);
}
