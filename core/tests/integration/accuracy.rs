//! The accuracy bar: over 20 s, positions and heading from `intertrack`
//! agree with an independent high-accuracy integration of the same hybrid
//! system (core/tests/integration/reference.rs: RK4 at h = 1e-4 in error coordinates,
//! bisection for crossings, Filippov sliding) to within 1e-7 at every sample.

use crate::reference::{self as r, RefController, RefParams, RefSet, RefTrajectory};
use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{
    simulate, ControllerKind, Mode, Problem, Reference, Run, SimOptions, SwitchingSet,
};

const BAR: f64 = 1e-7;

fn to_ref(p: &Problem, t_end: f64) -> RefParams {
    let n_periods = (t_end / p.schedule.period()).ceil() as u64 + 2;
    let traj = match p.reference {
        Reference::PaperCircle => RefTrajectory::Paper,
        Reference::Circle {
            center,
            radius,
            rate,
            phase,
        } => RefTrajectory::Circle {
            cx: center.x,
            cy: center.y,
            r: radius,
            w: rate,
            phase,
        },
        Reference::Line { start, velocity } => RefTrajectory::Line {
            x0: start.x,
            y0: start.y,
            vx: velocity.x,
            vy: velocity.y,
        },
        Reference::FigureEight {
            center,
            half_width,
            height,
            rate,
            phase,
        } => RefTrajectory::Eight {
            cx: center.x,
            cy: center.y,
            a: half_width,
            b: height,
            w: rate,
            phase,
        },
    };
    RefParams {
        d: p.robot.d,
        x0: p.robot.initial.m.x,
        y0: p.robot.initial.m.y,
        theta0: p.robot.initial.theta,
        k1: p.controller.k1,
        k2: p.controller.k2,
        rho: p.controller.rho,
        period: p.schedule.period(),
        widths: (0..n_periods).map(|k| p.schedule.width(k)).collect(),
        set: match p.controller.set {
            SwitchingSet::Box => RefSet::Box,
            SwitchingSet::Disc => RefSet::Disc,
        },
        controller: match p.controller.kind {
            ControllerKind::Intermittent => RefController::Intermittent,
            ControllerKind::Continuous => RefController::Continuous,
        },
        traj,
    }
}

/// Runs both integrators and returns (production run, max pose deviation).
fn compare(name: &str, scenario: &Scenario, h_ref: f64) -> (Run, f64) {
    let opts = &scenario.options;
    let run = simulate(&scenario.problem, opts).expect("simulation finishes");
    let params = to_ref(&scenario.problem, opts.t_end);
    let reference = r::reference_run_full(&params, opts.t_end, opts.sample_dt, h_ref);
    assert_eq!(
        run.samples.len(),
        reference.samples.len(),
        "{name}: sample count"
    );
    let mut worst: f64 = 0.0;
    let mut mode_mismatch = 0;
    for (a, b) in run.samples.iter().zip(&reference.samples) {
        assert_eq!(a.t, b.t, "{name}: sample times must be exactly i·dt");
        let dev = (a.m.x - b.x_m)
            .abs()
            .max((a.m.y - b.y_m).abs())
            .max((a.theta - b.theta).abs())
            .max((a.n.x - b.x_n).abs())
            .max((a.n.y - b.y_n).abs());
        assert!(
            dev < BAR,
            "{name}: at t = {} the pose deviates by {dev:e} (> {BAR:e}); ours {:?} {:?} {}, reference ({}, {}) {}",
            a.t, a.m, a.n, a.theta, b.x_m, b.y_m, b.theta
        );
        worst = worst.max(dev);
        if a.mode.as_str() != b.mode {
            mode_mismatch += 1;
            // Only allowed where a sample falls on a switching instant up to
            // rounding of k·T + Δ_k.
            let s = &scenario.problem.schedule;
            let (k, _) = s.phase_at(a.t);
            let near = [s.period_start(k), s.on_end(k), s.period_start(k + 1)]
                .iter()
                .any(|&ti| (ti - a.t).abs() < 1e-9);
            assert!(
                near,
                "{name}: mode {} vs reference {} at t = {}",
                a.mode, b.mode, a.t
            );
        }
    }
    assert!(
        mode_mismatch <= 3,
        "{name}: {mode_mismatch} mode mismatches"
    );
    // The located boundary events agree too.
    let ours: Vec<(f64, Mode, Mode)> = run
        .transitions
        .iter()
        .filter(|t| {
            !(matches!(t.from, Mode::On | Mode::Off) && matches!(t.to, Mode::On | Mode::Off))
        })
        .map(|t| (t.t, t.from, t.to))
        .collect();
    let theirs: Vec<_> = reference.events.iter().collect();
    assert_eq!(
        ours.len(),
        theirs.len(),
        "{name}: events {ours:?} vs {theirs:?}"
    );
    for ((t, from, to), e) in ours.iter().zip(&theirs) {
        assert!((t - e.t).abs() < 1e-8, "{name}: event at {t} vs {}", e.t);
        assert_eq!(from.as_str(), e.from, "{name}: event at {t}");
        assert_eq!(to.as_str(), e.to, "{name}: event at {t}");
    }
    // The time spent per mode agrees.
    for mode in Mode::ALL {
        let a = run.metrics.time_in_mode[mode.index()];
        let b = reference.time_in(mode.as_str());
        assert!((a - b).abs() < 1e-7, "{name}: time {mode} {a} vs {b}");
    }
    eprintln!(
        "{name}: worst deviation {worst:.3e} over {} samples, {} events, {} steps; sliding {:.4} s",
        run.samples.len(),
        ours.len(),
        run.stats.accepted,
        run.metrics.sliding_time()
    );
    (run, worst)
}

fn paper_with(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(intertrack_core::scenario::PAPER_TOML, "paper", &sets).expect("valid")
}

#[test]
fn paper_example_as_stated_continuous_phase_only() {
    let (run, _) = compare("paper θ0=0", &paper_with(&[]), 1e-4);
    assert!(run.samples.iter().all(|s| s.mode == Mode::Inside));
}

#[test]
fn paper_example_with_sliding_positive_d() {
    let (run, _) = compare("paper θ0=2", &paper_with(&["theta0=2"]), 1e-4);
    assert!(
        run.metrics.sliding_time() > 0.05,
        "the case must exercise sliding"
    );
    assert!(run.metrics.time_in_mode[Mode::Off.index()] > 0.1);
}

#[test]
fn paper_example_with_sliding_negative_d() {
    let (run, _) = compare(
        "paper θ0=2 d=-0.2",
        &paper_with(&["theta0=2", "d=-0.2"]),
        1e-4,
    );
    assert!(
        run.metrics.sliding_time() > 0.05,
        "the case must exercise sliding"
    );
}

#[test]
fn intermittent_phase_far_start_both_signs_of_d() {
    for d in ["0.2", "-0.2"] {
        let s = paper_with(&["x0=-0.6", "y0=-0.4", "theta0=1", &format!("d={d}")]);
        let (run, _) = compare(&format!("far start d={d}"), &s, 1e-4);
        assert!(run.metrics.time_in_mode[Mode::On.index()] > 0.5);
    }
}

#[test]
fn heading_sweep_every_trajectory_and_set() {
    let refs = [
        "reference.kind=\"paper\"",
        "reference.kind=\"circle\"",
        "reference.kind=\"line\"",
        "reference.kind=\"figure-eight\"",
    ];
    let extra: [&[&str]; 4] = [
        &[],
        &[
            "reference.radius=0.15",
            "reference.rate=0.6",
            "reference.center=[0.0,0.1]",
        ],
        &["reference.velocity=[0.05,0.03]"],
        &[
            "reference.half_width=0.2",
            "reference.height=0.15",
            "reference.rate=0.4",
        ],
    ];
    for (kind, more) in refs.iter().zip(extra) {
        for theta0 in ["-2.5", "2.0", "4.0"] {
            for set in ["box", "disc"] {
                let mut sets = vec![*kind, "t_end=8"];
                sets.extend_from_slice(more);
                let th = format!("theta0={theta0}");
                let st = format!("set={set}");
                sets.push(&th);
                sets.push(&st);
                let s = paper_with(&sets);
                compare(&format!("{kind} θ0={theta0} {set}"), &s, 1e-4);
            }
        }
    }
}

#[test]
fn aperiodic_schedules_match() {
    let list = paper_with(&[
        "theta0=2.5",
        "x0=-0.4",
        "schedule.kind=\"list\"",
        "schedule.widths=[0.07,0.02,0.05]",
        "t_end=10",
    ]);
    compare("list schedule", &list, 1e-4);
    let random = paper_with(&[
        "theta0=2.5",
        "x0=-0.4",
        "schedule.kind=\"random\"",
        "schedule.width_min=0.01",
        "schedule.width_max=0.09",
        "schedule.seed=11",
        "t_end=10",
    ]);
    compare("random schedule", &random, 1e-4);
}

#[test]
fn continuous_baseline_matches() {
    let s = paper_with(&["controller=continuous", "theta0=2", "x0=-0.5"]);
    compare("continuous baseline", &s, 1e-4);
}

#[test]
fn stiff_widths_finish_quickly_and_stay_accurate() {
    // Δ = 1e-4: gains k/Δ of 2000 and 10000 during the control intervals.
    let s = paper_with(&["width=1e-4", "x0=-0.5", "theta0=1", "t_end=3"]);
    let (run, _) = compare("stiff Δ=1e-4", &s, 1e-6);
    assert!(run.stats.accepted < 100_000, "{} steps", run.stats.accepted);
}

#[test]
fn boundary_events_sit_on_the_boundary() {
    let s = paper_with(&["theta0=2"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    let rho = s.problem.controller.rho;
    let mut checked = 0;
    for tr in &run.transitions {
        if matches!(tr.from, Mode::On | Mode::Off) && matches!(tr.to, Mode::On | Mode::Off) {
            continue; // a switching instant, not a crossing
        }
        let g = SwitchingSet::Box.g(rho, tr.e);
        assert!(g.abs() < 1e-13, "transition {tr:?}: g = {g:e}");
        checked += 1;
    }
    assert!(checked >= 4);
}

#[test]
fn default_tolerances_are_what_the_bar_needs() {
    // Guard against someone loosening the defaults.
    let o = SimOptions::default();
    assert!(o.rtol <= 1e-10 && o.atol <= 1e-12);
}
