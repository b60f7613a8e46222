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
        eprintln!("{set}: the entering jump at {last} stops at g = {g:e}");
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

/// The paper's example with the impulsive schedule under a digital
/// controller at Ts = `ts`, and `sets` on top.
fn digital(ts: &str, sets: &[&str]) -> Scenario {
    let ts_set = format!("digital.sample_period={ts}");
    let dt_set = format!("sample_dt={ts}");
    let mut all = vec![ts_set.as_str(), dt_set.as_str()];
    all.extend_from_slice(sets);
    impulsive(&all)
}

/// Under a noise-free digital controller the impulses fall on the samples
/// that start a period, with the measured (here: true) error outside; (3.1)
/// is held from the samples inside. Against the independent loop: poses at
/// every sample to 1e-9 (m, rad), the same impulse instants, and the same
/// count of updates (impulses + commands of (3.1)).
#[test]
fn under_a_digital_controller_it_matches_an_independent_loop() {
    for (ts, sets) in [
        ("0.01", &["theta0=2", "set=disc", "t_end=3"][..]),
        ("0.02", &["x0=-1.0", "y0=0.6", "theta0=2.5", "t_end=3"][..]),
        ("0.05", &["theta0=2", "period=0.2", "t_end=3"][..]),
    ] {
        let s = digital(ts, sets);
        let run = run_of(&s);
        let period = s.problem.schedule.period();
        let every = (period / s.options.sample_dt).round() as u64;
        let (r, sent) = reference_of(&s).run_digital(s.options.sample_dt, every);
        assert!(r.impulses.len() >= 2, "{sets:?}: {:?}", r.impulses);
        assert!(sent > r.impulses.len() as u64, "{sets:?}: enters Ωρ");
        assert_eq!(run.update_times, r.impulses, "{sets:?}");
        assert_eq!(run.metrics.updates, Some(sent), "{sets:?}");
        assert_eq!(run.samples.len(), r.poses.len(), "{sets:?}");
        let mut worst = 0.0f64;
        for (x, y) in run.samples.iter().zip(&r.poses) {
            worst = worst
                .max((x.m.x - y[0]).hypot(x.m.y - y[1]))
                .max((x.theta - y[2]).abs());
        }
        eprintln!(
            "digital Ts = {ts} {sets:?}: {} impulses, {sent} updates, max pose error {worst:.2e}",
            r.impulses.len()
        );
        assert!(worst <= 1e-9, "{sets:?}: {worst:e}");
    }
}

/// With measurement noise the controller plans each jump from the measured
/// pose, and the robot executes that motion from its true pose: the true
/// pose moves by the planned displacement turned from the measured heading
/// to the true one, and turns by the planned angle (to 1e-9).
#[test]
fn under_noise_the_planned_jump_is_executed_in_the_true_body_frame() {
    let s = digital(
        "0.01",
        &[
            "x0=-1.0",
            "y0=0.6",
            "theta0=2.5",
            "t_end=1.5",
            "digital.noise_position=0.01",
            "digital.noise_heading=0.05",
        ],
    );
    let run = run_of(&s);
    let g = match &s.problem.digital {
        Some(g) => *g,
        None => panic!("digital"),
    };
    let r = reference_of(&s);
    assert!(run.update_times.len() >= 5);
    let mut checked = 0;
    for &tau in &run.update_times {
        let j = (tau / 0.01).round() as usize;
        if j == 0 {
            continue;
        }
        let (before, after) = (&run.samples[j - 1], &run.samples[j]);
        // Zero input over the sample period before: `before` is the pose at
        // the impulse's instant, before it.
        assert_eq!(before.mode, Mode::Off);
        assert_eq!(after.t, tau);
        let (dx, dy, dth) = g.noise(j as u64);
        let measured = [before.m.x + dx, before.m.y + dy, before.theta + dth];
        let (planned, _) = r.jump(tau, measured);
        let d_world = (planned[0] - measured[0], planned[1] - measured[1]);
        // Into the measured body frame, out of the true one.
        let turn = before.theta - measured[2];
        let (c, sn) = (turn.cos(), turn.sin());
        let expect = (
            c * d_world.0 - sn * d_world.1,
            sn * d_world.0 + c * d_world.1,
        );
        let got = (after.m.x - before.m.x, after.m.y - before.m.y);
        let dm = (got.0 - expect.0).hypot(got.1 - expect.1);
        let dth_err = ((after.theta - before.theta) - (planned[2] - measured[2])).abs();
        assert!(
            dm <= 1e-9 && dth_err <= 1e-9,
            "t = {tau}: {dm:e}, {dth_err:e}"
        );
        checked += 1;
    }
    assert!(checked >= 4, "{checked}");
}

/// On the figure-eight the error slides on a face of the box between (3.1),
/// which points out, and the zero input of the impulsive law, which points
/// in (Filippov, as for the periodic law's rest intervals): on the face
/// while sliding, moving by the blend, and no impulse while the error is in
/// the closed set:
/// each impulse comes from the mode `off`.
#[test]
fn it_slides_between_the_zero_input_and_3_1_and_never_jumps_from_the_set() {
    let s = match Scenario::shipped("figure-eight", &["schedule.kind=impulsive"]) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    let run = run_of(&s);
    assert!(run.metrics.sliding_time() > 0.1, "{:?}", run.metrics);
    let c = &s.problem.controller;
    let sliding: Vec<_> = run
        .samples
        .iter()
        .filter(|x| x.mode == Mode::Sliding)
        .collect();
    assert!(sliding.len() > 10);
    for x in sliding {
        let g = c.set.g(c.rho, x.e);
        // On the face to the projection's accuracy between steps, as for
        // the periodic law (disturbance_rate.rs).
        assert!(g.abs() < 1e-9, "t = {}: g = {g:e}", x.t);
        assert!(x.input.v != 0.0, "t = {}: (3.1) blended in", x.t);
    }
    assert!(run.update_times.len() >= 2);
    for &tau in &run.update_times {
        let before = run
            .transitions
            .iter()
            .rev()
            .find(|tr| tr.t < tau)
            .map_or(Mode::Off, |tr| tr.to);
        assert_eq!(before, Mode::Off, "impulse at {tau}: {:?}", run.transitions);
    }
}

/// With a delay τ the planned jump acts with its command, at t_j + τ: the
/// impulse instants are period starts plus τ.
#[test]
fn under_a_delay_the_impulses_act_at_the_sample_plus_the_delay() {
    let s = digital("0.01", &["theta0=2", "t_end=1", "digital.delay=0.004"]);
    let run = run_of(&s);
    assert!(run.update_times.len() >= 2, "{:?}", run.update_times);
    for (k, &tau) in run.update_times.iter().enumerate() {
        let j = 10 * k as u64;
        assert_eq!(tau, j as f64 * 0.01 + 0.004, "impulse {k}");
    }
}
