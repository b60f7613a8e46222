//! The continuous-time integrator's step budget, counters and summary
//! fractions.

use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode, SimError};

fn paper(sets: &[&str]) -> Scenario {
    Scenario::shipped("paper", sets).unwrap()
}

/// `max_steps` counts accepted and rejected steps together, and a run that
/// needs more stops with `TooManySteps` partway.
#[test]
fn the_step_budget_stops_a_run_partway() {
    let mut s = paper(&["theta0=2"]);
    let full = simulate(&s.problem, &s.options).unwrap();
    let used = full.stats.accepted + full.stats.rejected;
    assert!(used > 40, "{used} steps");
    s.options.max_steps = used / 2;
    match simulate(&s.problem, &s.options) {
        Err(SimError::TooManySteps { max, t }) => {
            assert_eq!(max, used / 2);
            assert!(t > 0.0 && t < s.options.t_end, "stopped at {t}");
        }
        other => panic!("{other:?}"),
    }
    s.options.max_steps = used;
    assert!(simulate(&s.problem, &s.options).is_ok());
}

/// A stiff start makes the step-size controller reject steps, and they are
/// counted (each costs its evaluations too).
#[test]
fn rejected_steps_are_counted() {
    let s = paper(&["t_end=2", "k1=1e4"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    assert!(run.stats.rejected > 0, "{:?}", run.stats);
    assert!(
        run.stats.evaluations >= 6 * (run.stats.accepted + run.stats.rejected),
        "{:?}",
        run.stats
    );
}

/// With saturating actuators the saturated fraction is the time saturated
/// over the horizon, and the active fraction the time not off.
#[test]
fn the_summary_fractions_are_the_times_over_the_horizon() {
    // The GRITSbot preset's limits, in continuous time (no digital section).
    let mut s = Scenario::shipped("gritsbot", &[]).unwrap();
    s.problem.digital = None;
    let run = simulate(&s.problem, &s.options).unwrap();
    let m = &run.metrics;
    let t_end = s.options.t_end;
    assert!(m.time_saturated > 0.1, "{m:?}");
    assert!(
        (m.saturated_fraction - m.time_saturated / t_end).abs() < 1e-12,
        "{m:?}"
    );
    let off = m.time_in_mode[intertrack_core::sim::Mode::Off.index()];
    assert!(
        (m.active_fraction - (1.0 - off / t_end)).abs() < 1e-12,
        "{m:?}"
    );
}

/// The effort integrals ∫(v² + ω²) and ∫(|v| + |ω|) agree with the
/// trapezoid rule over fine samples (the input jumps at switching instants,
/// which costs the trapezoid about dt·jump each).
#[test]
fn the_effort_integrals_agree_with_the_samples() {
    let s = paper(&["theta0=2", "t_end=5", "sample_dt=0.0005"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    let trapezoid = |f: &dyn Fn(&intertrack_core::sim::Sample) -> f64| -> f64 {
        run.samples
            .windows(2)
            .map(|w| 0.5 * (w[1].t - w[0].t) * (f(&w[0]) + f(&w[1])))
            .sum()
    };
    let l2 = trapezoid(&|x| x.input.v.powi(2) + x.input.omega.powi(2));
    let l1 = trapezoid(&|x| x.input.v.abs() + x.input.omega.abs());
    let m = &run.metrics;
    assert!(
        (m.effort_l2 - l2).abs() < 5e-3 * l2,
        "{} vs {l2}",
        m.effort_l2
    );
    assert!(
        (m.effort_l1 - l1).abs() < 5e-3 * l1,
        "{} vs {l1}",
        m.effort_l1
    );
}

/// A tolerance below rounding (which validation refuses, but the library's
/// `SimOptions` can carry) rejects every step: the step size shrinks until
/// the underflow guard stops the run at its start, long before the step
/// budget would.
#[test]
fn a_tolerance_below_rounding_stops_with_a_step_size_underflow() {
    let mut s = paper(&["theta0=2"]);
    s.options.rtol = 1e-20;
    s.options.atol = 0.0;
    match simulate(&s.problem, &s.options) {
        Err(SimError::StepSizeUnderflow { t }) => assert_eq!(t, 0.0),
        Err(e) => panic!("{e}"),
        Ok(run) => panic!("it ran: {:?}", run.stats),
    }
}

/// `events` counts the mode changes that an event function located (the
/// boundary crossed, sliding begun or ended), not those at the schedule's
/// switching instants kT and kT + Δ: here 5 of the 14 transitions.
#[test]
fn the_event_count_is_the_located_transitions() {
    let s = paper(&["theta0=2"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    let (period, width) = (0.1, 0.07);
    let at_switching_instant = |t: f64| {
        let near = |instant: f64| (t - instant).abs() < 1e-12;
        let k = (t / period).floor();
        near(k * period) || near((k + 1.0) * period) || near(k * period + width)
    };
    let located = run
        .transitions
        .iter()
        .filter(|tr| !at_switching_instant(tr.t))
        .count();
    assert_eq!(run.transitions.len(), 14);
    assert_eq!(located, 5);
    assert_eq!(run.stats.events, located as u64);
}

/// `Metrics::sliding_time` is the time spent in the sliding mode, and on
/// sliding.toml that is the sum of the sliding samples' spans, to a sample.
#[test]
fn the_sliding_time_is_the_time_in_the_sliding_mode() {
    let s = Scenario::shipped("sliding", &[]).unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    let m = &run.metrics;
    assert_eq!(m.sliding_time(), m.time_in_mode[Mode::Sliding.index()]);
    let dt = s.options.sample_dt;
    let sampled = run
        .samples
        .iter()
        .filter(|x| x.mode == Mode::Sliding)
        .count() as f64
        * dt;
    // Each entry into or exit from sliding can fall anywhere within a sample.
    let slack = run.metrics.switches as f64 * dt;
    assert!(m.sliding_time() > 0.05, "{}", m.sliding_time());
    assert!(
        (m.sliding_time() - sampled).abs() <= slack,
        "{} vs {sampled}",
        m.sliding_time()
    );
}

/// A run of the soak (`examples/soak.rs -- 10000 1`, case 1412: d = 40 m, a
/// random schedule, a drift and a turn disturbance) used to stall at
/// t ≈ 10.262 s: 8 million steps took it 8e-8 s further, until the stall
/// guard (or the 10⁷-step budget) stopped it. The cause: the error reached
/// the disc's circle where the turn disturbance (d·ω_w ≈ 23 m/s at N) made
/// (3.1) point out and (3.2) pointed in, a Filippov sliding point that the
/// integrator then took for "stay outside", only to re-enter 1e-14 s later,
/// step after step. It now slides on the circle there, and its first time
/// in the set is 1.555 s, the first such arrival (it was read as never).
#[test]
fn the_former_stall_slides_on_the_circle() {
    let sets = [
        "k1=2.3099759408500216",
        "k2=8.756691113731305",
        "rho=19.141058071605855",
        "d=39.60988594959879",
        "x0=-8.219955857539691",
        "y0=5.424168983050965",
        "theta0=7.6659290991955515",
        "t_end=10.3",
        "sample_dt=0.0274764468438359",
        "set=disc",
        "controller=intermittent",
        "period=0.7720461098557666",
        "schedule=random",
        "schedule.width_min=0.09934880015514466",
        "schedule.width_max=0.35228436186059475",
        "seed=789",
        "disturbance.vx=-0.19922320757452172",
        "disturbance.vy=0.3074282914304154",
        "disturbance.omega=-0.5917103196184887",
        "disturbance.vx_amp=0.1326887495032999",
        "disturbance.vy_amp=0.16700601766736012",
        "disturbance.frequency=0.21340468714679112",
    ];
    let mut s = paper(&sets);
    s.options.max_steps = 100_000;
    let run = simulate(&s.problem, &s.options).expect("slides past the former stall");
    let rho = s.problem.controller.rho;
    let slides: Vec<_> = run
        .transitions
        .iter()
        .filter(|tr| tr.to == Mode::Sliding)
        .collect();
    assert!(
        slides.iter().any(|tr| (tr.t - 10.262141).abs() < 1e-5),
        "{slides:?}"
    );
    for tr in &slides {
        assert!((rho * tr.e.length() - 1.0).abs() < 1e-9, "{tr:?}");
    }
    let first = run.metrics.first_entry.expect("reaches the disc");
    assert!((first - 1.555019).abs() < 1e-5, "{first}");
    assert_eq!(first, slides[0].t);
    assert!(run.stats.accepted + run.stats.rejected < 10_000);
}

/// A piece that is longer than the step by less than 1 % of the step is
/// finished in one stretched step, not with a sliver step after it; past
/// 1 % the sliver is its own step. With h_max = 1 ms (the paper's
/// continuous run wants longer steps, so every step is 1 ms) the grid is
/// k ms: 100 steps reach 0.1 s, and a horizon up to 0.99 % of a step past
/// it still takes 100.
#[test]
fn the_last_step_of_a_piece_is_stretched_over_a_sliver() {
    let steps = |t_end: f64| {
        let t_end = format!("t_end={t_end}");
        let s = paper(&["controller=continuous", "simulation.h_max=0.001", &t_end]);
        let run = simulate(&s.problem, &s.options).unwrap();
        assert_eq!(run.stats.rejected, 0, "{t_end}");
        run.stats.accepted
    };
    for t_end in [0.1, 0.1 + 0.5e-5, 0.1 + 0.99e-5] {
        assert_eq!(steps(t_end), 100, "t_end = {t_end}");
    }
    for t_end in [0.1 + 1.01e-5, 0.1 + 2e-5, 0.1 + 0.5e-3] {
        assert_eq!(steps(t_end), 101, "t_end = {t_end}");
    }
}

/// A run that ends in the middle of an on phase has switched only at the
/// schedule's instants before its end: no switch is taken at t_end itself
/// unless t_end is one (then it is, since modes are right-continuous).
#[test]
fn a_run_ends_without_a_switch_of_its_own() {
    // Far outside for the whole run: every instant kT, kT + Δ switches.
    let instants = |t_end: &str| {
        let s = paper(&["x0=-3", t_end]);
        let run = simulate(&s.problem, &s.options).unwrap();
        assert_eq!(run.metrics.switches, run.transitions.len());
        run.transitions.iter().map(|tr| tr.t).collect::<Vec<_>>()
    };
    let switches_before_the_end = [0.07, 0.1, 0.17, 0.2];
    let mid_phase = instants("t_end=0.25");
    assert_eq!(mid_phase.len(), 4);
    for (got, want) in mid_phase.iter().zip(switches_before_the_end) {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    assert_eq!(instants("t_end=0.2").len(), 4);
    let at_an_instant = instants("t_end=0.27");
    assert_eq!(at_an_instant.len(), 5);
    assert!((at_an_instant[4] - 0.27).abs() < 1e-12);
}

/// A zero horizon (the initial state alone) has one sample and defined
/// fractions: no time has passed, so the control counts as active and
/// nothing as saturated (not 0/0).
#[test]
fn a_zero_horizon_has_one_sample_and_defined_fractions() {
    let mut s = Scenario::shipped("gritsbot", &[]).unwrap();
    s.problem.digital = None;
    s.options.t_end = 0.0;
    let run = simulate(&s.problem, &s.options).unwrap();
    assert_eq!(run.samples.len(), 1);
    assert_eq!(run.samples[0].t, 0.0);
    assert_eq!(run.metrics.active_fraction, 1.0);
    assert_eq!(run.metrics.saturated_fraction, 0.0);
    assert_eq!(run.stats.accepted, 0);
}

/// A run whose steps stop advancing time is stopped as stalled once a tenth
/// of its step budget (at least 10 000 steps) has gone by, not ground
/// through to the budget. Steps of 1e-14 s, forced here by `h_max` (the
/// scenario's validation refuses such a budget), are below the guard's
/// 1e-13 s a step.
#[test]
fn a_run_that_stops_advancing_is_stopped_after_a_tenth_of_its_budget() {
    for (max_steps, every) in [(200_000, 20_000), (50_000, 10_000)] {
        let mut s = paper(&["theta0=2"]);
        s.options.h_max = 1e-14;
        s.options.max_steps = max_steps;
        match simulate(&s.problem, &s.options) {
            Err(SimError::Stalled { t, steps, span, .. }) => {
                assert_eq!(steps, every, "max_steps = {max_steps}");
                // Every step was 1e-14 s long, from t = 0.
                let expected = every as f64 * 1e-14;
                assert!((t - expected).abs() < 1e-3 * expected, "t = {t}");
                assert!((span - expected).abs() < 1e-3 * expected, "{span}");
            }
            other => panic!("max_steps = {max_steps}: {other:?}"),
        }
    }
}
