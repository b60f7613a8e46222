//! The step budget through the library: settings too stiff for
//! `simulation.max_steps` are refused at validation, naming the key, the
//! value, the rate and its time scale (`tests/cli.rs` checks a refusal at
//! the binary's edge: exit 2, nothing written), and the estimate behind it.

use intertrack::scenario::limits::estimate_steps;
use intertrack::scenario::Scenario;
use intertrack::sim::{simulate, Mode};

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
