//! The step budget through the library: settings too stiff for
//! `simulation.max_steps` are refused at validation, naming the key, the
//! value, the rate and its time scale (`tests/cli.rs` checks a refusal at
//! the binary's edge: exit 2, nothing written), and the estimate behind it.

use intertrack_core::scenario::limits::estimate_steps;
use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode};

/// The error text of the paper's example with `sets`, which must be refused.
fn refusal(sets: &[&str]) -> String {
    match Scenario::shipped("paper", sets) {
        Ok(_) => panic!("{sets:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn stiff_settings_name_the_key_the_rate_and_the_time_scale() {
    for (set, needles) in [
        (
            "k1=1e9",
            &[
                "controller.k1",
                "1e9",
                "too stiff",
                "decays at k1",
                "time scale 1e-9 s",
                "max_steps",
            ][..],
        ),
        (
            "k2=1e12",
            &["controller.k2", "1e12", "|d|·k2", "time scale 5e-12 s"],
        ),
        (
            "d=1e-9",
            &["robot.d", "1e-9", "v_max/|d|", "time scale 1e-8 s"],
        ),
        // N starts 1e9 m ahead, outside Ωρ: the on phases' |d|·k2/Δ rules,
        // 1e9/0.07 1/s.
        (
            "d=1e9",
            &[
                "robot.d",
                "1e9",
                "|d|·k2",
                "1.429e10 1/s",
                "time scale 7e-11 s",
            ],
        ),
    ] {
        let err = refusal(&[set]);
        for needle in needles {
            assert!(
                err.contains(needle),
                "{set}: {err:?} should mention {needle:?}"
            );
        }
    }
}

/// Ωρ is closed: a start on its boundary (ρ·ẽx = 1 exactly) is inside, so
/// the estimate charges it no periods outside, as for a start just inside;
/// a start just outside is charged at least the two switching instants of
/// a period.
#[test]
fn a_start_on_the_boundary_is_charged_as_inside() {
    // ρ = 8, d = 0.25, M(0) = (x0, 0), θ0 = 0 and a still reference at the
    // origin: ẽ(0) = (−x0 − 0.25, 0), which is (0.125, 0) exactly at
    // x0 = −0.375.
    let at = |x0: f64| {
        let x0 = format!("x0={x0}");
        let sets = [
            "rho=8",
            "d=0.25",
            x0.as_str(),
            "y0=0",
            "theta0=0",
            "reference=line",
            "reference.start=[0, 0]",
            "reference.velocity=[0, 0]",
        ];
        let s = Scenario::shipped("paper", &sets).unwrap();
        let c = &s.problem.controller;
        let g = c.set.g(c.rho, s.problem.initial_error());
        (g, estimate_steps(&s.problem, &s.options).steps)
    };
    let (g_on, on) = at(-0.375);
    let (g_in, inside) = at(-0.374_999_99);
    let (g_out, outside) = at(-0.375_000_01);
    assert_eq!(g_on, 0.0);
    assert!(g_in < 0.0 && g_out > 0.0, "{g_in} {g_out}");
    assert!((on - inside).abs() < 1e-6, "{on} vs {inside}");
    assert!(outside >= inside + 2.0, "{outside} vs {inside}");
}

/// A run that never enters Ωρ switches on at each kT and off at each
/// kT + Δ; each switching instant ends a step, and the estimate charges
/// two for each period the run spans.
#[test]
fn a_run_that_never_enters_is_charged_each_switch() {
    // Far out (N 2 m ahead of M) with gains that close nothing in 20 s.
    let s = Scenario::shipped("paper", &["theta0=2", "d=2", "k1=1e-4", "k2=1e-4"]).unwrap();
    assert_eq!(s.options.t_end, 20.0);
    let run = simulate(&s.problem, &s.options).unwrap();
    assert_eq!(run.metrics.first_entry, None);
    let switches = run
        .transitions
        .iter()
        .filter(|x| {
            matches!(
                (x.from, x.to),
                (Mode::On, Mode::Off) | (Mode::Off, Mode::On)
            )
        })
        .count();
    // Off at kT + Δ for k = 0..199, on at kT for k = 1..=200.
    assert_eq!(switches, 400);
    let est = estimate_steps(&s.problem, &s.options).steps;
    assert!(
        est >= switches as f64,
        "estimate {est} < {switches} switches"
    );
    // And it is a low estimate of the steps taken.
    assert!(est <= run.stats.accepted as f64, "{est} vs {:?}", run.stats);
}

/// A fast schedule with gains that close nothing: every period of the run is
/// spent outside, 2 switching instants each, 1.2e7 in 60 s, over the budget
/// of 1e7 steps: the period is named, with its rate 1/T.
#[test]
fn too_many_switching_instants_name_the_period() {
    let err = refusal(&[
        "theta0=2",
        "k1=1e-7",
        "k2=1e-7",
        "period=1e-5",
        "width=7e-6",
        "t_end=60",
    ]);
    for needle in [
        "schedule.period",
        "1e-5",
        "two switching instants",
        "rate is 100000 1/s",
        "time scale 1e-5 s",
    ] {
        assert!(err.contains(needle), "{err:?} should mention {needle:?}");
    }
}

/// Every key that multiplies into ẋ or the state (the actuators' gains and
/// limits, the disturbance, the noise, ρ, the heading, the reference's
/// phase) is bounded like the lengths and speeds already were: 1e308 (and
/// 1e200) is refused at load, naming the key, where it used to run to
/// positions of 1e305 and V = inf, or stop with "non-finite" or "step size
/// underflow" (exit 1).
#[test]
fn every_factor_of_the_velocity_or_the_state_is_bounded() {
    let keys = [
        "actuators.v_limit",
        "actuators.omega_limit",
        "actuators.wheel_radius",
        "actuators.track",
        "actuators.wheel_limit",
        "actuators.v_gain",
        "actuators.omega_gain",
        "disturbance.vx",
        "disturbance.vy",
        "disturbance.omega",
        "disturbance.vx_amp",
        "disturbance.vy_amp",
        "disturbance.frequency",
        "digital.noise_position",
        "digital.noise_heading",
        "robot.theta0",
        "controller.rho",
    ];
    for key in keys {
        for value in ["1e308", "1e200", "1.5e9"] {
            let set = format!("{key}={value}");
            let err = match Scenario::shipped("gritsbot", &["disturbance.frequency=1", &set]) {
                Ok(_) => panic!("{set} was accepted"),
                Err(e) => e.to_string(),
            };
            assert!(
                err.contains(&format!("invalid {key} = "))
                    && err.contains("magnitude must be ≤ 1e9"),
                "{set}: {err}"
            );
        }
        // At the bound itself it loads (the run may still be refused for
        // its cost, but not for its magnitude).
        let at = format!("{key}=1e9");
        if let Err(e) = Scenario::shipped("gritsbot", &["disturbance.frequency=1", &at]) {
            assert!(!e.to_string().contains("magnitude"), "{at}: {e}");
        }
    }
    // Negative drifts and turn rates too.
    for key in ["disturbance.vx", "disturbance.omega", "robot.theta0"] {
        let set = format!("{key}=-1e308");
        let err = Scenario::shipped("gritsbot", &[&set])
            .unwrap_err()
            .to_string();
        assert!(err.contains(&format!("invalid {key} = -1e308")), "{err}");
    }
    // The drawn width: `render --set robot.width=1e308` ground on past 20 s
    // (1e9 renders in 0.4 s).
    let err = Scenario::shipped("paper", &["robot.width=1e308"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("invalid robot.width = 1e308"), "{err}");
    // The reference's phase, on the kinds that have one.
    let err = Scenario::shipped(
        "paper",
        &[
            "reference=circle",
            "reference.radius=1",
            "reference.phase=1e300",
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("invalid reference.phase = 1e300"), "{err}");
    // A gain the step estimate lets through (over a short horizon) is
    // bounded too; a gain it does not is refused for its cost first.
    let err = Scenario::shipped("paper", &["k1=1e10", "t_end=1e-3"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("invalid controller.k1 = 1e10") && err.contains("magnitude"),
        "{err}"
    );
    let err = Scenario::shipped("paper", &["k1=1e200"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("too stiff"), "{err}");
}

/// The steps a run's structure forces are counted up front: steps of at most
/// h_max over t_end, and one arc per sample period of a digital controller.
/// Each used to grind for seconds before failing with exit 1 (12 s, 11 s,
/// 2.9 s); now it is refused at once, naming the key and the estimate.
#[test]
fn steps_forced_by_h_max_or_the_sample_period_are_refused_at_once() {
    let started = std::time::Instant::now();
    for (scenario, sets, needles) in [
        (
            "paper",
            &["t_end=1e6", "sample_dt=1"][..],
            &[
                "invalid simulation.t_end = 1e6",
                "at least 2e7 steps",
                "simulation.h_max",
            ][..],
        ),
        (
            "paper",
            &["simulation.h_max=1e-6"],
            &[
                "invalid simulation.h_max = 1e-6",
                "at least 2e7 steps",
                "max_steps = 10000000",
            ],
        ),
        (
            "gritsbot",
            &["digital.sample_period=1e-9"],
            &[
                "invalid digital.sample_period = 1e-9",
                "at least 2e10 steps",
                "one arc per sample period",
            ],
        ),
    ] {
        let err = match Scenario::shipped(scenario, sets) {
            Ok(_) => panic!("{sets:?} was accepted"),
            Err(e) => e.to_string(),
        };
        for needle in needles {
            assert!(
                err.contains(needle),
                "{sets:?}: {err:?} should mention {needle:?}"
            );
        }
    }
    // A fast sinusoidal drift: the integrator follows each cycle (this one
    // ground on past 30 s).
    let err = Scenario::shipped(
        "paper",
        &[
            "theta0=2",
            "disturbance.frequency=1e9",
            "disturbance.vx_amp=1e9",
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("invalid disturbance.frequency = 1e9") && err.contains("2e10 cycles"),
        "{err}"
    );
    // A fast disturbance turn rate: a step a revolution at least (this one
    // ground on past 20 s).
    let err = Scenario::shipped("paper", &["theta0=2", "disturbance.omega=1e9"])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("invalid disturbance.omega = 1e9") && err.contains("revolutions"),
        "{err}"
    );
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "{:?}",
        started.elapsed()
    );
    // A larger budget lets the same settings through.
    assert!(Scenario::shipped(
        "paper",
        &["simulation.h_max=1e-6", "simulation.max_steps=30000000"]
    )
    .is_ok());
}

/// The forced steps are a low estimate: the integrator takes at least
/// t_end / h_max steps, the digital loop at least t_end / Ts arcs.
#[test]
fn the_forced_steps_are_below_the_steps_taken() {
    use intertrack_core::scenario::limits::{drift_cycles, forced_steps, turn_revolutions};
    for (scenario, sets) in [
        ("paper", &["t_end=2", "simulation.h_max=1e-3"][..]),
        ("sliding", &["simulation.h_max=0.01"]),
        ("gritsbot", &[]),
        ("gritsbot", &["digital.delay=0.01"]),
        ("gritsbot", &["digital.sample_period=0.001"]),
        (
            "paper",
            &[
                "theta0=2",
                "disturbance.vx_amp=0.05",
                "disturbance.frequency=100",
            ],
        ),
        ("paper", &["t_end=1", "disturbance.omega=1e3"]),
        ("paper", &["t_end=1", "theta0=2", "disturbance.omega=-1e4"]),
        (
            "paper",
            &["t_end=1", "controller=continuous", "disturbance.omega=1e4"],
        ),
    ] {
        let s = Scenario::shipped(scenario, sets).unwrap();
        let (forced, _, _) = forced_steps(&s.problem, &s.options);
        let forced = forced
            .max(drift_cycles(&s.problem, &s.options))
            .max(turn_revolutions(&s.problem, &s.options));
        let run = simulate(&s.problem, &s.options).unwrap();
        assert!(
            forced <= run.stats.accepted as f64,
            "{scenario} {sets:?}: {forced} > {:?}",
            run.stats
        );
        assert!(
            forced >= 0.5 * run.stats.accepted as f64 || s.problem.digital.is_none(),
            "{scenario} {sets:?}: {forced} vs {:?}",
            run.stats
        );
    }
}

/// A run whose state or what is derived from it (ẽ, V, the inputs, the
/// efforts) overflows ends with `NonFinite`, naming the time and the
/// quantity, in both drivers; no sample it handed out is non-finite. The
/// settings are put in by code, past validation: the GRITSbot's digital loop
/// with v_gain = 1e308 (which validation now refuses) used to finish with
/// rows of V = inf and positions near 1e305; the continuous loop started
/// 1e155 m from the reference, where V = ½|ẽ|² overflows at once, used to
/// write V = inf rows from t = 0.
#[test]
fn a_run_that_overflows_is_a_failure_never_a_sample() {
    use intertrack_core::sim::{simulate_into, Sample, SimError};
    let mut digital = Scenario::shipped("gritsbot", &[]).unwrap();
    if let Some(a) = &mut digital.problem.actuators {
        a.v_gain = 1e308;
    }
    let mut continuous = Scenario::shipped("paper", &["theta0=2"]).unwrap();
    continuous.problem.robot.initial.m.x = 1e155;
    for s in [&digital, &continuous] {
        let mut samples: Vec<Sample> = Vec::new();
        match simulate_into(&s.problem, &s.options, &mut samples) {
            Err(e @ SimError::NonFinite { t, .. }) => {
                let text = e.to_string();
                assert!((0.0..s.options.t_end).contains(&t), "{text}");
                assert!(text.contains(" = inf (x_m = "), "{text}");
                if s.problem.digital.is_none() {
                    assert!(text.contains("lyapunov = inf (x_m = 1e155"), "{text}");
                } else {
                    assert!(t > 0.0, "{text}");
                }
            }
            other => panic!("{}: {other:?}", s.name),
        }
        for sample in &samples {
            let values = [
                sample.m.x,
                sample.m.y,
                sample.theta,
                sample.e.x,
                sample.e.y,
                sample.lyapunov,
                sample.input.v,
                sample.input.omega,
            ];
            assert!(
                values.iter().all(|v| v.is_finite()),
                "{}: {sample:?}",
                s.name
            );
        }
    }
    // montecarlo counts such runs as failures: here all of them.
    let config = intertrack_core::montecarlo::Config {
        runs: 3,
        base_seed: 1,
        threads: 1,
    };
    let progress = intertrack_core::montecarlo::Progress::new();
    match intertrack_core::montecarlo::run(&digital.problem, &digital.options, &config, &progress) {
        Err(intertrack_core::montecarlo::MonteCarloError::AllFailed { runs, reason, .. }) => {
            assert_eq!(runs, 3);
            assert!(reason.contains("non-finite"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}
