//! The digital loop's summary (its metrics and transitions) against its own
//! samples. With the controller's sample period, the delay and the sample
//! spacing all binary fractions (multiples of 1/64 s), every input change
//! falls on a sample, so each sample's input and mode hold until the next
//! one: the integrals are sums over the samples, exact up to rounding.

use intertrack_core::scenario::Scenario;
use intertrack_core::sim::{simulate, Mode};

fn gritsbot(sets: &[&str]) -> Scenario {
    let mut all = vec!["sample_dt=0.015625", "sample_period=0.0625"];
    all.extend(sets);
    Scenario::shipped("gritsbot", &all).unwrap()
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-9 * b.abs().max(1e-9),
        "{what}: {a} vs {b} from the samples"
    );
}

#[test]
fn digital_metrics_are_the_sums_over_the_samples() {
    for sets in [&["delay=0.015625"][..], &["delay=0"], &["t_end=7.3"]] {
        let s = gritsbot(sets);
        let run = simulate(&s.problem, &s.options).unwrap();
        let m = &run.metrics;
        let dt = s.options.sample_dt;
        let t_end = s.options.t_end;
        // The samples are i·dt up to t_end; the last one's input holds to
        // t_end (no command falls in that last part of a step).
        let last = run.samples.last().unwrap();
        assert!(
            last.t <= t_end && t_end < last.t + dt,
            "{sets:?}: ends at {}",
            last.t
        );
        let mut spans: Vec<f64> = run.samples.windows(2).map(|w| w[1].t - w[0].t).collect();
        spans.push(t_end - last.t);
        let held = || run.samples.iter().zip(&spans);

        let mut in_mode = [0.0; 4];
        let (mut l2, mut l1, mut saturated) = (0.0, 0.0, 0.0);
        for (x, h) in held() {
            in_mode[x.mode.index()] += h;
            l2 += (x.input.v.powi(2) + x.input.omega.powi(2)) * h;
            l1 += (x.input.v.abs() + x.input.omega.abs()) * h;
            if x.input != x.commanded {
                saturated += h;
            }
        }
        for (k, (metric, sum)) in m.time_in_mode.iter().zip(in_mode).enumerate() {
            close(*metric, sum, &format!("{sets:?}: time in mode {k}"));
        }
        let total: f64 = m.time_in_mode.iter().sum();
        close(total, t_end, &format!("{sets:?}: time in all modes"));
        close(m.effort_l2, l2, &format!("{sets:?}: effort_l2"));
        close(m.effort_l1, l1, &format!("{sets:?}: effort_l1"));
        assert!(saturated > 10.0 * dt, "{sets:?}: the preset saturates");
        close(
            m.time_saturated,
            saturated,
            &format!("{sets:?}: time saturated"),
        );
        close(
            m.saturated_fraction,
            saturated / t_end,
            &format!("{sets:?}: saturated fraction"),
        );
        let off = in_mode[Mode::Off.index()];
        close(
            m.active_fraction,
            1.0 - off / t_end,
            &format!("{sets:?}: active fraction"),
        );
        // Peaks over the executed and the commanded inputs.
        let peak = |f: &dyn Fn(&intertrack_core::sim::Sample) -> f64| {
            run.samples.iter().map(f).fold(0.0, f64::max)
        };
        assert_eq!(m.peak_v, peak(&|x| x.input.v.abs()), "{sets:?}");
        assert_eq!(m.peak_omega, peak(&|x| x.input.omega.abs()), "{sets:?}");
        assert_eq!(
            m.peak_v_commanded,
            peak(&|x| x.commanded.v.abs()),
            "{sets:?}"
        );
        assert_eq!(
            m.peak_omega_commanded,
            peak(&|x| x.commanded.omega.abs()),
            "{sets:?}"
        );
        // A transition wherever the mode changes from one sample to the
        // next, after t = 0 (the first command sets the mode, not a switch).
        let changes: Vec<(f64, Mode, Mode)> = run
            .samples
            .windows(2)
            .filter(|w| w[0].mode != w[1].mode)
            .map(|w| (w[1].t, w[0].mode, w[1].mode))
            .collect();
        assert!(changes.len() >= 3, "{sets:?}: {} changes", changes.len());
        let transitions: Vec<(f64, Mode, Mode)> = run
            .transitions
            .iter()
            .map(|x| (x.t, x.from, x.to))
            .collect();
        assert_eq!(transitions, changes, "{sets:?}");
        assert_eq!(m.switches, changes.len(), "{sets:?}");
    }
}

fn paper(sets: &[String]) -> Scenario {
    Scenario::from_toml_str(intertrack_core::scenario::PAPER_TOML, "paper", sets).unwrap()
}

/// The first t in [lo, hi] where `inside` holds, for a set entered once.
fn bisect(inside: impl Fn(f64) -> bool, mut lo: f64, mut hi: f64) -> f64 {
    assert!(!inside(lo) && inside(hi));
    while hi - lo > 1e-14 {
        let mid = 0.5 * (lo + hi);
        if inside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Before the first command acts (delay 1 s) the robot holds still (or only
/// drifts), and the error passes through the disc |ẽ| ≤ 1/ρ and out again
/// within that one arc: neither end of the arc is inside, yet the first
/// entry is found, to the closed form's time.
#[test]
fn a_first_entry_inside_one_held_arc_is_found() {
    let rho = 50.0;
    let common = |x0: f64, extra: &[&str]| -> Vec<String> {
        let mut sets: Vec<String> = [
            "set=disc",
            "rho=50",
            "d=0.2",
            "theta0=0",
            "sample_period=1",
            "delay=1",
            "t_end=2",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        sets.push(format!("x0={x0}"));
        sets.extend(extra.iter().map(|s| s.to_string()));
        sets
    };
    // 1. The paper's circle sweeps past a still N placed on it at tc:
    //    |P(t) − P(tc)| = 2·0.1·sin(|t − tc|/2).
    let tc: f64 = 0.22;
    let p = |t: f64| glam::DVec2::new(0.1 - 0.1 * t.cos(), 0.1 * t.sin());
    let n0 = p(tc);
    let s = paper(&common(n0.x - 0.2, &[&format!("y0={}", n0.y)]));
    let entry = tc - 2.0 * (1.0 / rho / 0.2_f64).asin();
    // 2. A still reference and N drifting through it, with a sinusoidal
    //    part: x_N(t) = −0.08 + 0.1t + 0.09(1 − cos πt)/π.
    let drift = [
        "y0=0",
        "reference=line",
        "reference.start=[0, 0]",
        "reference.velocity=[0, 0]",
        "disturbance.vx=0.1",
        "disturbance.vx_amp=0.09",
        "disturbance.frequency=0.5",
    ];
    let s2 = paper(&common(-0.08 - 0.2, &drift));
    let xn = |t: f64| {
        -0.08 + 0.1 * t + 0.09 * (1.0 - (std::f64::consts::PI * t).cos()) / std::f64::consts::PI
    };
    let entry2 = bisect(|t| rho * xn(t).abs() <= 1.0, 0.0, 0.6);
    assert!(
        rho * xn(1.0).abs() > 1.0,
        "leaves again before the first command"
    );
    for (s, want) in [(s, entry), (s2, entry2)] {
        let c = &s.problem.controller;
        let run = simulate(&s.problem, &s.options).unwrap();
        assert!(c.set.g(c.rho, run.samples[0].e) > 0.0, "starts outside");
        let got = run.metrics.first_entry.expect("enters");
        assert!((got - want).abs() < 1e-9, "first entry {got} vs {want}");
    }
}

/// The robot holds still for the whole run (the first command would act
/// after t_end) with N at the paper circle's point P(tN), so
/// |ẽ| = 0.2·|sin((t − tN)/2)|. In each case |ẽ| starts and ends below
/// settle_tol and rises above it in between, all in one arc, and the settling
/// time is the last downward crossing, to the closed form's time:
/// 1. tN = 0, tol = 0.1, t_end = 7 (a whole turn): 5π/3;
/// 2. tN = 0.5 − π, tol = 0.195, t_end = 1 (|ẽ| peaks at 0.2 at t = 0.5
///    and ends at 0.1938): 0.5 + π − 2·asin(0.975).
#[test]
fn a_settling_inside_one_held_arc_is_found() {
    let pi = std::f64::consts::PI;
    for (t_n, tol, t_end, want) in [
        (0.0, 0.1, 7.0, 5.0 * pi / 3.0),
        (0.5 - pi, 0.195, 1.0, 0.5 + pi - 2.0 * 0.975_f64.asin()),
    ] {
        let n = glam::DVec2::new(0.1 - 0.1 * f64::cos(t_n), 0.1 * f64::sin(t_n));
        let sets: Vec<String> = vec![
            format!("x0={}", n.x - 0.2),
            format!("y0={}", n.y),
            "theta0=0".into(),
            "d=0.2".into(),
            // Inside Ωρ from the start: no first entry to look for.
            "rho=1".into(),
            "sample_period=10".into(),
            "delay=10".into(),
            format!("t_end={t_end}"),
            format!("simulation.settle_tol={tol}"),
        ];
        let s = paper(&sets);
        let run = simulate(&s.problem, &s.options).unwrap();
        let (first, last) = (
            run.samples[0].e.length(),
            run.samples.last().unwrap().e.length(),
        );
        assert!(first < tol && last < tol, "{first} {last}");
        assert_eq!(run.metrics.first_entry, Some(0.0));
        let got = run.metrics.settling_time.expect("settles");
        assert!((got - want).abs() < 1e-9, "settles at {got}, not {want}");
    }
}

/// The digital loop's counters: one command a controller sample that acts
/// before t_end (samples at t = j·Ts, each acting a delay later; the loop
/// ends at t_end, where nothing is left to act on), and at least one held
/// segment for each command (more where an output sample or a limit event
/// splits one). `events` counts commands, `accepted` segments.
#[test]
fn the_digital_counters_count_commands_and_segments() {
    for (sets, acted) in [
        // Ts = 1/16 s, no delay, t_end = 20 s: j/16 < 20 for j = 0..=319.
        (&["delay=0"][..], 320),
        // Delayed by 1/8 s: j/16 + 1/8 < 20 for j = 0..=317.
        (&["delay=0.125"], 318),
    ] {
        let s = gritsbot(sets);
        assert_eq!(s.options.t_end, 20.0);
        let run = simulate(&s.problem, &s.options).unwrap();
        assert_eq!(run.stats.events, acted, "{sets:?}: {:?}", run.stats);
        assert!(run.stats.accepted >= acted, "{sets:?}: {:?}", run.stats);
        assert_eq!(run.stats.rejected, 0);
    }
}

/// A robot that turns in place for one held command, M = 0 and v = 0: N =
/// d·(cos θ, sin θ) swings on its circle while P(t) = P(0) + V·t moves on a
/// line, and the gains are chosen so that the law commands exactly v = 0 and
/// the turn rate wanted (k1 from v = (k1/Δ)ẽx + h1 = 0 where ẽx ≠ 0, k2 from
/// ω = (k2/Δ)ẽy·sgn d + h2/d). N passes through the disc |P − N| ≤ 1/ρ and
/// out again inside the one arc [0, 1] (0.05 s in case 8; the next command
/// would act at t_end): neither end is inside, and the first entry is found,
/// to the closed form's time. Each case sits where a bound on |Ṗ − Ṅ| that
/// misjudged one of its terms would rule the arc out:
/// 1–4. a still P: the turn's |Ω||d| (2: half of it a disturbance's turn),
///    with slack under a factor of two only where d or ρ is large;
/// 5. θ(0) = π/2 and P moving against N's initial velocity: Ṅ(0) with the
///    heading's normal flipped would match Ṗ;
/// 6–8. P moving with N's initial velocity, so |Ṗ − Ṅ| starts near 0 and
///    grows with N's centripetal acceleration dΩ² (a gap that closes as
///    ẽx(0) + dΩ²t²/2); in 8 (d = 10 m, Ω = 10 rad/s, one 50-ms arc) dΩ²
///    is five times |Ω|(|d| + |Ω|).
#[test]
fn a_first_entry_while_turning_in_place_is_found() {
    let width = 0.07;
    let half_pi = std::f64::consts::FRAC_PI_2;
    // (θ0, d, ẽ(0), V, Ω, of which the disturbance's, ρ)
    let v_ff = |d: f64, omega: f64, ey: f64| (0.001, d * omega - 0.001 * d * ey.signum());
    for (theta0, d, e0, v, turn, drift, rho) in [
        (0.0, 0.2, (0.0, 0.05), (0.0, 0.0), 0.6, 0.0, 50.0),
        (0.0, 0.2, (0.0, 0.05), (0.0, 0.0), 0.6, 0.3, 50.0),
        (0.0, 5.0, (0.0, 0.02), (0.0, 0.0), 0.01, 0.0, 200.0),
        (0.0, 0.05, (0.0, 0.01), (0.0, 0.0), 0.5, 0.0, 200.0),
        (half_pi, 0.2, (0.0, 0.05), (0.12, 0.0), 0.6, 0.0, 50.0),
        (
            0.0,
            0.5,
            (-0.1, -0.024),
            v_ff(0.5, 2.0, -0.024),
            2.0,
            0.0,
            200.0,
        ),
        (
            0.0,
            3.0,
            (-0.3, -0.048),
            v_ff(3.0, 3.0, -0.048),
            3.0,
            0.0,
            200.0,
        ),
        (
            0.0,
            10.0,
            (-0.3, -0.027),
            v_ff(10.0, 10.0, -0.027),
            10.0,
            0.0,
            200.0,
        ),
    ] {
        // The arc: the next command acts at `arc` = t_end.
        let arc = if d == 10.0 { 0.05 } else { 1.0 };
        let heading = glam::DVec2::new(f64::cos(theta0), f64::sin(theta0));
        let normal = heading.perp();
        let v = glam::DVec2::new(v.0, v.1);
        let e0 = glam::DVec2::new(e0.0, e0.1);
        let h = glam::DVec2::new(v.dot(heading), v.dot(normal));
        let k1 = if e0.x != 0.0 {
            -h.x * width / e0.x
        } else {
            0.2
        };
        let k2 = (turn - drift - h.y / d) * width / (e0.y * d.signum());
        assert!(k1 > 0.0 && k2 > 0.0, "k1 {k1}, k2 {k2}");
        let n0 = heading * d;
        let p0 = n0 + heading * e0.x + normal * e0.y;
        let sets: Vec<String> = vec![
            "x0=0".into(),
            "y0=0".into(),
            format!("theta0={theta0}"),
            format!("d={d}"),
            "set=disc".into(),
            format!("rho={rho}"),
            format!("k1={k1}"),
            format!("k2={k2}"),
            "reference=line".into(),
            format!("reference.start=[{}, {}]", p0.x, p0.y),
            format!("reference.velocity=[{}, {}]", v.x, v.y),
            format!("disturbance.omega={drift}"),
            format!("sample_period={arc}"),
            "delay=0".into(),
            format!("t_end={arc}"),
        ];
        let s = paper(&sets);
        let what = format!("{sets:?}");
        let r = 1.0 / rho;
        let dist = |t: f64| {
            let angle = theta0 + turn * t;
            let n = glam::DVec2::new(angle.cos(), angle.sin()) * d;
            (p0 + v * t - n).length()
        };
        assert!(dist(0.0) > r && dist(arc) > r, "{what}: both ends outside");
        let steps = 100_000;
        let first_in = (1..=steps)
            .map(|i| i as f64 * arc / steps as f64)
            .find(|&t| dist(t) <= 0.9 * r)
            .unwrap_or_else(|| panic!("{what}: passes through"));
        let want = bisect(|t| dist(t) <= r, 0.0, first_in);
        let run = simulate(&s.problem, &s.options).unwrap();
        let u = run.samples[0].input;
        assert!(u.v.abs() < 1e-12, "{what}: {u:?}");
        assert!((u.omega - (turn - drift)).abs() < 1e-12, "{what}: {u:?}");
        let got = run.metrics.first_entry.expect("enters");
        assert!(
            (got - want).abs() < 1e-9,
            "{what}: first entry {got} vs {want}"
        );
    }
}

/// A reference faster than the robot's bound on |ė| would allow if its speed
/// were misjudged: P = (x_s + 2t, b) sweeps at 2 m/s past a still N at the
/// origin (the first command acts at t_end), into and out of the disc
/// |P − N| ≤ 1/ρ. 1. One arc [0, 1], ρ = 50, b = 2.5 mm. 2. Five arcs of 2 s;
/// the entry lies in the last quarter of the last one, [8, 10], so its root
/// is looked for in [9.5, 10]. 3. ρ = 1000, b = 0.5 mm, P passing N at
/// t = 0.375, between two quarter points: there g(ta) + g(tb) = 498 and P
/// moves 0.5 m, so a bound on |Ṗ| 1 % below the true 2 m/s would rule the
/// quarter out (ρ·1.98·0.25 < 498) and skip the entry. 4. As 1, with P at
/// 1 m/s and M drifting at −1 m/s: Ṅ is the drift, and with its sign
/// flipped it would match Ṗ.
#[test]
fn a_fast_reference_is_caught_passing_a_still_robot() {
    for (x_s, period, t_end, rho, b, w) in [
        (-1.0, 1.0, 1.0, 50.0, 0.0025, 0.0),
        (-19.5, 2.0, 10.0, 50.0, 0.0025, 0.0),
        (-0.75, 1.0, 1.0, 1000.0, 0.0005, 0.0),
        (-1.0, 1.0, 1.0, 50.0, 0.0025, 1.0),
    ] {
        let r = 1.0 / rho;
        let sets: Vec<String> = vec![
            "x0=-0.2".into(),
            "y0=0".into(),
            "theta0=0".into(),
            "d=0.2".into(),
            "set=disc".into(),
            format!("rho={rho}"),
            "reference=line".into(),
            format!("reference.start=[{x_s}, {b}]"),
            format!("reference.velocity=[{}, 0]", 2.0 - w),
            format!("disturbance.vx={}", -w),
            format!("sample_period={period}"),
            format!("delay={t_end}"),
            format!("t_end={t_end}"),
        ];
        let s = paper(&sets);
        let what = format!("{sets:?}");
        let x = |t: f64| x_s + 2.0 * t;
        assert!(x(t_end) > r, "{what}: out again");
        let want = (-(r * r - b * b).sqrt() - x_s) / 2.0;
        if period == 2.0 {
            assert!(want > t_end - period / 4.0, "{what}: {want}");
        }
        let run = simulate(&s.problem, &s.options).unwrap();
        assert!(run
            .samples
            .iter()
            .all(|x| x.input.v == 0.0 && x.input.omega == 0.0));
        let got = run.metrics.first_entry.expect("enters");
        assert!(
            (got - want).abs() < 1e-9,
            "{what}: first entry {got} vs {want}"
        );
    }
}

/// The controller samples the schedule at its own instants: on [kT, kT + Δ),
/// off on [kT + Δ, (k + 1)T). With Ts = 0.01 s, T = 0.1 s and Δ = 0.07 s a
/// command falls on each kT + Δ, in rounding: it is off there, so the law
/// switches off at kT + Δ and on at kT, never a sample late.
#[test]
fn the_digital_schedule_is_off_from_kt_plus_delta() {
    let s = paper(&[
        "theta0=2".into(),
        "sample_period=0.01".into(),
        "delay=0".into(),
        "t_end=2".into(),
    ]);
    let (period, width) = (0.1, 0.07);
    let run = simulate(&s.problem, &s.options).unwrap();
    let phase = |t: f64| t - (t / period).round() * period;
    let mut offs = 0;
    for x in &run.transitions {
        match (x.from, x.to) {
            (Mode::On, Mode::Off) => {
                offs += 1;
                assert!((phase(x.t - width)).abs() < 1e-9, "off at {}", x.t);
            }
            (Mode::Off, Mode::On) => assert!(phase(x.t).abs() < 1e-9, "on at {}", x.t),
            _ => {}
        }
    }
    assert!(offs >= 3, "{offs} off switches: {:?}", run.transitions);
}

/// The crossing search is cheap where nothing can cross: `evaluations`
/// counts its evaluations of the error inside held arcs. The GRITSbot preset
/// (never settles to 1 mm) scans only until its first entry; the TurtleBot3
/// preset settles at 11.7 s and then every segment that ends below tol is
/// scanned, and almost all are ruled out from their two ends: fewer
/// evaluations than a tenth of the segments (34 of 900, 19 of 607 here).
#[test]
fn the_crossing_search_costs_few_evaluations() {
    for name in ["turtlebot3", "gritsbot"] {
        let s = Scenario::shipped(name, &[]).unwrap();
        let run = simulate(&s.problem, &s.options).unwrap();
        assert!(run.metrics.first_entry.is_some(), "{name}");
        assert_eq!(run.metrics.settling_time.is_some(), name == "turtlebot3");
        assert!(run.stats.evaluations > 0, "{name}: {:?}", run.stats);
        assert!(
            run.stats.evaluations * 10 <= run.stats.accepted,
            "{name}: {:?}",
            run.stats
        );
    }
}

/// Two arcs where the error reaches the set in a way only one term of the
/// bound on g's rate covers. 1. Box set, the robot turning in place at
/// Ω = 1.2 rad/s (k1 = 1e-12, so v ≈ 0) while P rides a circle of radius d
/// about M + (0.025, 0), so P − N is constant in the world frame and |ẽ|
/// never changes: ẽ(t) = 0.025·(cos Ωt, −sin Ωt) turns into the box
/// ‖ẽ‖∞ ≤ 0.02 at cos Ωt = 0.8 and out again at sin Ωt = 0.8, both within
/// the arc; only the frame's turn |Ω||ẽ| moves g. 2. A still robot on a
/// still disc set whose M sways with the drift vy = a·sin(2πft): N rises to
/// 2a/(2πf) and back within the arc and dips into |P − N| ≤ 0.01 around P;
/// |Ṗ − Ṅ| starts at 0 and grows at the drift's 2πf·a. At f = 50 Hz,
/// a = 5 m/s, N passes P = (9.5 mm, 10 mm) in about a millisecond, inside
/// the arc's first quarter.
#[test]
fn the_error_turning_or_swaying_into_the_set_is_found() {
    let omega = 1.2;
    let circle = [
        "x0=0",
        "y0=0",
        "theta0=0",
        "d=0.001",
        "rho=50",
        "k1=1e-12",
        "k2=0.2",
        "reference=circle",
        "reference.center=[0.025, 0]",
        "reference.radius=0.001",
        "reference.rate=1.2",
        "reference.phase=0",
        "sample_period=1",
        "delay=0",
        "t_end=1",
    ];
    let s = paper(&circle.map(String::from));
    let run = simulate(&s.problem, &s.options).unwrap();
    let u = run.samples[0].input;
    assert!(
        u.v.abs() < 1e-12 && (u.omega - omega).abs() < 1e-12,
        "{u:?}"
    );
    let c = &s.problem.controller;
    assert!(c.set.g(c.rho, run.samples[0].e) > 0.0);
    assert!(c.set.g(c.rho, run.samples.last().unwrap().e) > 0.0);
    let want = 0.8_f64.acos() / omega;
    let got = run.metrics.first_entry.expect("enters");
    assert!((got - want).abs() < 1e-9, "turning: {got} vs {want}");

    let r = 0.01;
    let tau = std::f64::consts::TAU;
    // (f, amplitude, P, arc)
    for (f, amp, p, arc) in [
        (10.0, 1.0, (0.005, 0.025), 0.2),
        (50.0, 5.0, (0.0095, 0.01), 0.02),
    ] {
        let sway: Vec<String> = vec![
            "x0=-0.2".into(),
            "y0=0".into(),
            "theta0=0".into(),
            "d=0.2".into(),
            "set=disc".into(),
            "rho=100".into(),
            "reference=line".into(),
            format!("reference.start=[{}, {}]", p.0, p.1),
            "reference.velocity=[0, 0]".into(),
            format!("disturbance.vy_amp={amp}"),
            format!("disturbance.frequency={f}"),
            format!("sample_period={arc}"),
            format!("delay={arc}"),
            format!("t_end={arc}"),
        ];
        let s = paper(&sway);
        let run = simulate(&s.problem, &s.options).unwrap();
        let n_y = |t: f64| amp * (1.0 - (tau * f * t).cos()) / (tau * f);
        let dist = |t: f64| glam::DVec2::new(p.0, p.1 - n_y(t)).length();
        assert!(dist(0.0) > r && dist(arc) > r, "{sway:?}");
        let first_in = (1..=100_000)
            .map(|i| i as f64 * arc * 1e-5)
            .find(|&t| dist(t) <= 0.99 * r)
            .expect("dips in");
        let want = bisect(|t| dist(t) <= r, 0.0, first_in);
        let got = run.metrics.first_entry.expect("enters");
        assert!(
            (got - want).abs() < 1e-9,
            "swaying {sway:?}: {got} vs {want}"
        );
    }
}

/// The slowest case of the soak (`examples/soak.rs -- 10000 1`): an unstable loop,
/// k1 = 411 with Ts = 1.2 ms, d = 1.3 mm (so the heading spins), a big box
/// (ρ = 0.83) it never enters. Where the frame turns that fast, the bound on
/// g's rate alone rules nothing out, and the search took 176 million
/// evaluations (3 144 a segment, 13 s in release); |ẽ| must still come
/// within the box's outer radius √2/ρ, which no spin changes, and that rules
/// the arcs out: ≈ 9 a segment.
#[test]
fn a_spinning_unstable_loop_is_scanned_cheaply() {
    let sets = [
        "k1=411.13617867796813",
        "k2=24.706582290176456",
        "rho=0.8343076076535627",
        "d=0.0012553310975649877",
        "x0=-9.323896234067998",
        "y0=5.1755512863106095",
        "theta0=-2.2207021894526253",
        "t_end=33.726172839343704",
        "sample_dt=0.006641969883562616",
        "set=box",
        "controller=intermittent",
        "period=0.011577738955913087",
        "schedule=list",
        "schedule.widths=[0.009692530720341692,0.006348881855889856,0.010277937725166537,0.009393642685799173]",
        "disturbance.vx=0.3837721526420814",
        "disturbance.vy=-0.235652350064379",
        "disturbance.omega=0.6788293198752247",
        "disturbance.vx_amp=0.15790993232196182",
        "disturbance.vy_amp=0.16426370392964273",
        "disturbance.frequency=0.015822925059588436",
        "digital.sample_period=0.001201831957201245",
        "digital.delay=0.0019771754976255105",
        "digital.noise_position=0.08695034142225981",
        "digital.noise_heading=0.000016695939578608",
        "digital.seed=876",
    ];
    let s = paper(&sets.map(String::from));
    let run = simulate(&s.problem, &s.options).unwrap();
    assert_eq!(run.metrics.first_entry, None);
    assert!(run.stats.accepted > 50_000, "{:?}", run.stats);
    assert!(
        run.stats.evaluations <= 20 * run.stats.accepted,
        "{:?}",
        run.stats
    );
}
