//! Event-triggered control in the digital loop (issue 21 §2): the rule
//! |ẽ − ẽ_k| ≥ σ|ẽ| + ε fires exactly on the held arc, min_interval is
//! honoured, Zeno settings are refused, periodic event-triggered control
//! updates only at sample instants, the window boundaries of the paper's law
//! send, and `updates` counts the commands sent.
//!
//! The errors are recomputed here from the run's poses and the reference
//! (ẽ = R(−θ)(P − M − d·(cos θ, sin θ))); a pose between two samples is
//! carried from the last sample along the held input by the circular-arc
//! formula M + (v/ω)(sin θ1 − sin θ0, cos θ0 − cos θ1), not the loop's own.

use glam::DVec2;
use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode, Problem, Run, Sample, Trigger};

/// The paper's far start, `sets` on top, noise-free, no delay.
fn scenario(sets: &[&str]) -> Scenario {
    let mut all = vec!["digital.trigger=event", "t_end=8", "sample_dt=0.001"];
    all.extend(sets);
    Scenario::shipped("intermittent", &all).unwrap()
}

/// The body-frame error of pose (m, θ) at t, from the reference.
fn error(problem: &Problem, t: f64, m: DVec2, theta: f64) -> DVec2 {
    let d = problem.robot.d;
    let (p, _) = problem.reference.position_velocity(t);
    let w = p - m - d * DVec2::new(theta.cos(), theta.sin());
    DVec2::new(
        theta.cos() * w.x + theta.sin() * w.y,
        -theta.sin() * w.x + theta.cos() * w.y,
    )
}

/// The pose h seconds after sample `s`, on its held input (no disturbance).
fn carry(s: &Sample, h: f64) -> (DVec2, f64) {
    let (v, w) = (s.input.v, s.input.omega);
    let theta1 = s.theta + w * h;
    let m = if (w * h).abs() < 1e-7 {
        // The straight line plus the first bending term (the next is below
        // 1e-22 m for |ωh| < 1e-7 and h < 10 s).
        let mid = s.theta + 0.5 * w * h;
        s.m + v * h * DVec2::new(mid.cos(), mid.sin())
    } else {
        s.m + (v / w) * DVec2::new(theta1.sin() - s.theta.sin(), s.theta.cos() - theta1.cos())
    };
    (m, theta1)
}

/// The error at t, from the last sample at or before t (which must lie
/// after `after`, so that its input holds up to t).
fn error_at(problem: &Problem, run: &Run, t: f64, after: f64) -> Option<DVec2> {
    let s = run.samples.iter().rev().find(|s| s.t <= t)?;
    if s.t < after {
        return None;
    }
    let (m, theta) = carry(s, t - s.t);
    Some(error(problem, t, m, theta))
}

fn rule(problem: &Problem) -> (f64, f64, f64) {
    match problem.digital.map(|d| d.trigger) {
        Some(Trigger::Event {
            sigma,
            epsilon,
            min_interval,
        }) => (sigma, epsilon, min_interval),
        other => panic!("not event-triggered: {other:?}"),
    }
}

/// At each update after the first, |ẽ − ẽ_k| − σ|ẽ| − ε is 0 to 1e-12, and
/// below 0 at every sample in between: the rule fires at its first instant.
#[test]
fn the_rule_fires_exactly_where_the_threshold_is_met() {
    for sets in [
        &["controller.kind=continuous"][..],
        &["controller.kind=continuous", "digital.trigger_sigma=0.3"],
        &[
            "controller.kind=continuous",
            "digital.trigger_sigma=0",
            "digital.trigger_epsilon=0.004",
        ],
        &[
            "controller.kind=continuous",
            "v_limit=0.3",
            "robot.theta0=2.5",
        ],
    ] {
        let s = scenario(sets);
        let p = &s.problem;
        let (sigma, epsilon, _) = rule(p);
        let run = simulate(p, &s.options).unwrap();
        let times = &run.update_times;
        assert!(times.len() > 10, "{sets:?}: {} updates", times.len());
        assert_eq!(times[0], 0.0);
        assert_eq!(run.metrics.updates, Some(times.len() as u64), "{sets:?}");
        let margin = |e: DVec2, e_k: DVec2| (e - e_k).length() - sigma * e.length() - epsilon;
        let mut e_k = error(p, 0.0, p.robot.initial.m, p.robot.initial.theta);
        let mut checked = 0;
        for k in 1..times.len() {
            let (t0, t1) = (times[k - 1], times[k]);
            assert!(t1 > t0, "{sets:?}: updates {t0} then {t1}");
            // Sample at or after t0 and before t1 carry the held command.
            let Some(e) = error_at(p, &run, t1, t0) else {
                // No sample between the two updates: the next reference is
                // not known here either.
                let s = run.samples.iter().rev().find(|s| s.t <= t1).unwrap();
                panic!("{sets:?}: no sample in [{t0}, {t1}) (last at {})", s.t);
            };
            let f = margin(e, e_k);
            assert!(f.abs() <= 1e-12, "{sets:?}: at t = {t1}: residual {f:e}");
            for s in run.samples.iter().filter(|s| s.t > t0 && s.t < t1) {
                let f = margin(error(p, s.t, s.m, s.theta), e_k);
                assert!(f < 0.0, "{sets:?}: fires at {} before {t1}: {f:e}", s.t);
            }
            e_k = e;
            checked += 1;
        }
        assert_eq!(checked, times.len() - 1);
    }
}

/// No two updates are closer than min_interval, and where the rule already
/// holds when min_interval has passed the update comes exactly then.
#[test]
fn min_interval_is_honoured() {
    let tight = [
        "controller.kind=continuous",
        "digital.trigger_sigma=0.01",
        "digital.trigger_epsilon=0.0001",
    ];
    let free = simulate(&scenario(&tight).problem, &scenario(&tight).options).unwrap();
    let gap = 0.02;
    let closest = free
        .update_times
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest < gap,
        "the free rule's closest updates are {closest} apart"
    );
    let mut sets = tight.to_vec();
    sets.push("digital.min_interval=0.02");
    let s = scenario(&sets);
    let run = simulate(&s.problem, &s.options).unwrap();
    let mut at_the_bound = 0;
    for w in run.update_times.windows(2) {
        assert!(w[1] - w[0] >= gap, "updates at {} and {}", w[0], w[1]);
        if w[1] - w[0] < gap + 1e-12 {
            at_the_bound += 1;
        }
    }
    assert!(at_the_bound > 10, "{at_the_bound} updates held back");
    assert!(run.update_times.len() < free.update_times.len());
}

/// σ = ε = 0 with min_interval = 0 would fire at every instant: refused,
/// naming the key; so are values out of range and the rule's keys without
/// the event trigger.
#[test]
fn zeno_and_bad_trigger_settings_are_refused() {
    let refused = |sets: &[&str], needles: &[&str]| {
        let mut all = vec!["digital.sample_period=0.01"];
        all.extend(sets);
        let err = Scenario::shipped("intermittent", &all)
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(err.contains(n), "{sets:?}: {err:?} should mention {n:?}");
        }
    };
    let zeno = [
        "digital.trigger=event",
        "digital.trigger_sigma=0",
        "digital.trigger_epsilon=0",
    ];
    refused(&zeno, &["digital.trigger_epsilon", "Zeno"]);
    let mut gapped = zeno.to_vec();
    gapped.push("digital.min_interval=0.01");
    assert!(Scenario::shipped("intermittent", &gapped).is_ok());
    refused(
        &["digital.trigger=event", "digital.trigger_sigma=1"],
        &["digital.trigger_sigma", "[0, 1)"],
    );
    refused(
        &["digital.trigger=event", "digital.trigger_sigma=-0.1"],
        &["digital.trigger_sigma"],
    );
    refused(
        &["digital.trigger=event", "digital.trigger_epsilon=-1"],
        &["digital.trigger_epsilon", "≥ 0"],
    );
    refused(
        &["digital.trigger=event", "digital.min_interval=-1"],
        &["digital.min_interval", "≥ 0"],
    );
    refused(
        &["digital.trigger=sometimes"],
        &["digital.trigger", "\"sometimes\"", "\"event\""],
    );
    refused(
        &["digital.trigger_sigma=0.2"],
        &["digital.trigger_sigma", "digital.trigger = \"event\""],
    );
    refused(
        &["digital.min_interval=0.2"],
        &["digital.min_interval", "digital.trigger = \"event\""],
    );
    // Periodic sampling still needs its period; the event trigger does not.
    let err = Scenario::shipped("intermittent", &["digital.delay=0"]).unwrap_err();
    assert!(err.to_string().contains("digital.sample_period"), "{err}");
    assert!(Scenario::shipped("intermittent", &["digital.trigger=event"]).is_ok());
}

/// With a sample period the rule is checked at the samples j·Ts only: every
/// update is one of them, exactly, and fewer than all of them.
#[test]
fn periodic_event_triggering_updates_only_at_sample_instants() {
    for kind in ["continuous", "intermittent"] {
        let ts = 0.01;
        let kind = format!("controller.kind={kind}");
        let s = scenario(&[&kind, "digital.sample_period=0.01"]);
        let run = simulate(&s.problem, &s.options).unwrap();
        let samples = (s.options.t_end / ts).round() as usize;
        let n = run.update_times.len();
        assert!(
            n > 20 && n < samples / 2,
            "{kind}: {n} updates of {samples} samples"
        );
        assert_eq!(run.metrics.updates, Some(n as u64));
        for &t in &run.update_times {
            let j = (t / ts).round();
            assert_eq!(t, j * ts, "{kind}: update at {t} is no sample instant");
        }
        // And the rule holds at each of them (after the first), but at none
        // of the samples in between (the trigger is armed: continuous law,
        // or the paper's law inside the set).
        let (sigma, epsilon, _) = rule(&s.problem);
        let p = &s.problem;
        let at = |t: f64| {
            let x = run.samples.iter().find(|x| x.t == t).unwrap();
            error(p, t, x.m, x.theta)
        };
        let inside = |e: DVec2| p.controller.rho * e.x.abs().max(e.y.abs()) <= 1.0;
        for w in run.update_times.windows(2) {
            let e_k = at(w[0]);
            let f = |e: DVec2| (e - e_k).length() - sigma * e.length() - epsilon;
            if kind.ends_with("continuous") || inside(e_k) {
                assert!(
                    f(at(w[1])) >= -1e-15,
                    "{kind}: update at {} without the rule",
                    w[1]
                );
                let mut j = (w[0] / ts).round() + 1.0;
                while j * ts < w[1] {
                    assert!(f(at(j * ts)) < 0.0, "{kind}: the rule holds at {}", j * ts);
                    j += 1.0;
                }
            }
        }
    }
}

/// Periodic sampling sends a command at every sample but those of a rest
/// interval outside the set: `updates` counts them, recomputed here from the
/// samples' errors and the schedule (binary fractions: every phase exact).
#[test]
fn periodic_updates_are_the_samples_not_at_rest() {
    let s = Scenario::shipped(
        "intermittent",
        &[
            "t_end=6",
            "schedule.period=0.125",
            "schedule.width=0.09375",
            "digital.sample_period=0.015625",
            "sample_dt=0.015625",
        ],
    )
    .unwrap();
    let p = &s.problem;
    let run = simulate(p, &s.options).unwrap();
    let (ts, period, width) = (0.015625, 0.125, 0.09375);
    let mut expected = 0;
    let mut at_rest = 0;
    let mut j = 0.0;
    while j * ts < s.options.t_end {
        let t = j * ts;
        let x = run.samples.iter().find(|x| x.t == t).unwrap();
        let e = error(p, t, x.m, x.theta);
        let inside = p.controller.rho * e.x.abs().max(e.y.abs()) <= 1.0;
        let phase = t - (t / period).floor() * period;
        if inside || phase < width {
            expected += 1;
        } else {
            at_rest += 1;
        }
        j += 1.0;
    }
    assert!(at_rest > 10, "{at_rest} samples at rest");
    assert_eq!(run.metrics.updates, Some(expected));
    assert!(
        run.update_times.is_empty(),
        "periodic: no update instants kept"
    );
    // The continuous-time integrator counts no updates.
    let mut q = p.clone();
    q.digital = None;
    assert_eq!(simulate(&q, &s.options).unwrap().metrics.updates, None);
}

/// With the paper's law, while the last update measured the error outside
/// Ωρ, each window boundary kT and kT + Δ_k sends (exactly there), and a rest
/// interval sends nothing.
#[test]
fn window_boundaries_send_with_the_paper_law() {
    for sets in [
        &[][..],
        &[
            "digital.trigger_sigma=0.02",
            "digital.trigger_epsilon=0.0002",
        ],
    ] {
        let s = scenario(sets);
        let p = &s.problem;
        let run = simulate(p, &s.options).unwrap();
        let period = p.schedule.period();
        // The first command that is (3.1) inside the set.
        let t_in = run
            .transitions
            .iter()
            .find(|x| x.to == Mode::Inside)
            .map(|x| x.t)
            .unwrap();
        let mut windows = 0;
        let mut k = 0u64;
        loop {
            let start = k as f64 * period;
            let end = start + p.schedule.width(k);
            let next = (k + 1) as f64 * period;
            if next > t_in {
                break;
            }
            assert!(
                run.update_times.contains(&end),
                "{sets:?}: no update at {end}"
            );
            assert!(
                run.update_times.contains(&next),
                "{sets:?}: no update at {next}"
            );
            let resting: Vec<_> = run
                .update_times
                .iter()
                .filter(|&&t| t > end && t < next)
                .collect();
            assert!(resting.is_empty(), "{sets:?}: updates at rest {resting:?}");
            windows += 1;
            k += 1;
        }
        assert!(windows >= 5, "{sets:?}: {windows} windows outside the set");
        // The rest intervals are at rest: zero input, mode off.
        for x in run
            .samples
            .iter()
            .filter(|x| x.t < t_in && x.mode == Mode::Off)
        {
            assert_eq!((x.input.v, x.input.omega), (0.0, 0.0), "at {}", x.t);
        }
    }
}

/// A command computed at the update t_k acts from t_k + τ: every change of
/// mode comes τ after an update, and the delay changes the run.
#[test]
fn the_delay_holds_each_event_command_back() {
    let tau = 0.015;
    let s = scenario(&["digital.delay=0.015"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    assert!(
        run.transitions.len() > 10,
        "{} transitions",
        run.transitions.len()
    );
    for x in &run.transitions {
        assert!(
            run.update_times.iter().any(|&t| t + tau == x.t),
            "a mode change at {} is no update + τ",
            x.t
        );
    }
    let prompt = simulate(&scenario(&[]).problem, &s.options).unwrap();
    assert_ne!(prompt.update_times, run.update_times);
}

/// A scenario written back to TOML keeps its trigger (and a sampled one its
/// period; the continuous rule has none), and a periodic one writes no
/// trigger key.
#[test]
fn the_trigger_survives_the_round_trip_through_toml() {
    for sets in [
        &[
            "digital.trigger_sigma=0.25",
            "digital.trigger_epsilon=0.002",
            "digital.min_interval=0.01",
        ][..],
        &["digital.sample_period=0.02", "digital.delay=0.01"],
    ] {
        let s = scenario(sets);
        let text = s.to_toml();
        assert!(text.contains("trigger = \"event\""), "{text}");
        assert_eq!(
            text.contains("sample_period"),
            sets[0].starts_with("digital.sample_period"),
            "{text}"
        );
        let back = Scenario::from_toml_str(&text, "<round trip>", &[]).unwrap();
        assert_eq!(back.problem, s.problem, "{sets:?}");
    }
    let periodic = Scenario::shipped("gritsbot", &[]).unwrap();
    let text = periodic.to_toml();
    assert!(!text.contains("trigger"), "{text}");
    let back = Scenario::from_toml_str(&text, "<round trip>", &[]).unwrap();
    assert_eq!(back.problem, periodic.problem);
}

/// With noise each update measures afresh with its own draw (the update
/// count keys it without a sample period): the same seed gives the same
/// updates, another seed others.
#[test]
fn noisy_updates_are_seeded() {
    let run = |seed: &str| {
        let s = scenario(&["digital.noise_position=0.001", seed]);
        simulate(&s.problem, &s.options).unwrap()
    };
    let (a, b, c) = (
        run("digital.seed=3"),
        run("digital.seed=3"),
        run("digital.seed=4"),
    );
    assert!(
        a.update_times.len() > 20,
        "{} updates",
        a.update_times.len()
    );
    assert_eq!(a.update_times, b.update_times);
    assert_ne!(a.update_times, c.update_times);
    let quiet = simulate(&scenario(&[]).problem, &scenario(&[]).options).unwrap();
    assert_ne!(a.update_times, quiet.update_times);
}

/// A rule that holds only for about 40 µs is found, at its first instant:
/// the robot rests on a still reference (e = 0, so the law commands zero)
/// while a drift vy_amp·sin(2πft) moves it by vy_amp(1 − cos 2πft)/(2πf);
/// with σ = 0 and ε 1e-9 of it below the peak displacement the rule holds
/// only within ±20 µs of t = 1 s, first at acos(1 − 2πfε/vy_amp)/(2πf).
#[test]
fn a_brief_excursion_of_the_rule_is_not_missed() {
    let (amp, freq) = (0.01, 0.5);
    let peak = 2.0 * amp / (std::f64::consts::TAU * freq);
    let epsilon = peak * (1.0 - 1e-9);
    let eps = format!("digital.trigger_epsilon={epsilon:?}");
    let s = Scenario::shipped(
        "intermittent",
        &[
            "digital.trigger=event",
            "digital.trigger_sigma=0",
            &eps,
            "controller.kind=continuous",
            "reference.kind=line",
            "reference.start=[0.0, 0.0]",
            "reference.velocity=[0.0, 0.0]",
            "robot.x0=-0.2",
            "robot.y0=0",
            "robot.theta0=0",
            "disturbance.vy_amp=0.01",
            "disturbance.frequency=0.5",
            "t_end=1.37",
        ],
    )
    .unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    let w = std::f64::consts::TAU * freq;
    let first = (1.0 - w * epsilon / amp).acos() / w;
    assert!((first - 1.0).abs() < 2.1e-5, "{first}");
    assert!(run.update_times.len() >= 2, "{:?}", run.update_times);
    let t1 = run.update_times[1];
    assert!(
        (t1 - first).abs() <= 1e-9,
        "first update at {t1}, the rule first holds at {first}"
    );
}
