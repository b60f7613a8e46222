//! Closed-form checks of the production simulator, independent of any
//! second integrator.

use intertrack_core::scenario::{Scenario, PAPER_TOML};
use intertrack_core::sim::{simulate, Mode, SwitchingSet};

fn paper_with(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(PAPER_TOML, "paper", &sets).expect("valid scenario")
}

const REFERENCES: [&[&str]; 4] = [
    &["reference=paper"],
    &[
        "reference=circle",
        "reference.radius=0.3",
        "reference.rate=0.8",
        "reference.center=[0.1,0.2]",
        "reference.phase=0.3",
    ],
    &[
        "reference=line",
        "reference.velocity=[0.07,-0.04]",
        "reference.start=[0.1,0.0]",
    ],
    &[
        "reference=figure-eight",
        "reference.half_width=0.4",
        "reference.height=0.3",
        "reference.rate=0.5",
    ],
];

/// With k1 = |d|k2 = k, V̇ = −2kV exactly wherever the gains act, so a
/// start inside the (invariant) disc gives |ẽ(t)| = |ẽ(0)| e^{−k t}.
#[test]
fn equal_gains_give_exact_exponential_decay_for_every_reference() {
    for reference in REFERENCES {
        for (d, k2) in [("0.2", "1.5"), ("-0.2", "1.5"), ("0.5", "0.6")] {
            for controller in ["intermittent", "continuous"] {
                // theta0 = 0.1 starts inside the disc of radius 1/ρ for ρ = 5.
                let mut sets = vec!["k1=0.3", "rho=5", "set=disc", "theta0=0.1", "t_end=15"];
                let d_set = format!("d={d}");
                let k2_set = format!("k2={k2}");
                let c_set = format!("controller={controller}");
                sets.extend_from_slice(reference);
                sets.push(&d_set);
                sets.push(&k2_set);
                sets.push(&c_set);
                // Put N a few centimetres from P(0), well inside the disc.
                let p0 = paper_with(&sets).problem.reference.position(0.0);
                let d_val: f64 = d.parse().unwrap();
                let x0 = format!("x0={}", p0.x - d_val * 0.1f64.cos() - 0.03);
                let y0 = format!("y0={}", p0.y - d_val * 0.1f64.sin() + 0.02);
                sets.push(&x0);
                sets.push(&y0);
                let s = paper_with(&sets);
                let k = s.problem.controller.k1;
                assert!((k - s.problem.robot.d.abs() * s.problem.controller.k2).abs() < 1e-15);
                let e0 = s.problem.initial_error().length();
                assert!(e0 * 5.0 < 1.0, "must start inside the disc: {e0}");
                let run = simulate(&s.problem, &s.options).unwrap();
                for smp in &run.samples {
                    let exact = e0 * (-k * smp.t).exp();
                    // |ẽ| is a difference of positions, accurate in absolute
                    // terms: 100× tighter than the 1e-7 accuracy bar.
                    let err = (smp.e.length() - exact).abs();
                    assert!(
                        err < 1e-9,
                        "{sets:?}: t = {}: |e| = {} vs {exact} (error {err:e})",
                        smp.t,
                        smp.e.length()
                    );
                    assert_eq!(smp.mode, Mode::Inside);
                }
            }
        }
    }
}

/// The same exact decay gives the settling time in closed form:
/// |ẽ(0)| e^{−k t} = settle_tol at t = ln(|ẽ(0)|/settle_tol)/k.
#[test]
fn settling_time_is_exact_under_exponential_decay() {
    for reference in [REFERENCES[0], REFERENCES[2]] {
        for controller in ["intermittent", "continuous"] {
            let c_set = format!("controller={controller}");
            let mut sets = vec![
                "k1=0.3",
                "k2=1.5",
                "d=0.2",
                "rho=5",
                "set=disc",
                "theta0=0.1",
                "t_end=15",
                "simulation.settle_tol=0.005",
                c_set.as_str(),
            ];
            sets.extend_from_slice(reference);
            let p0 = paper_with(&sets).problem.reference.position(0.0);
            let x0 = format!("x0={}", p0.x - 0.2 * 0.1f64.cos() - 0.03);
            let y0 = format!("y0={}", p0.y - 0.2 * 0.1f64.sin() + 0.02);
            sets.push(&x0);
            sets.push(&y0);
            let s = paper_with(&sets);
            let e0 = s.problem.initial_error().length();
            let want = (e0 / 0.005).ln() / 0.3;
            let run = simulate(&s.problem, &s.options).unwrap();
            let got = run.metrics.settling_time.expect("settles");
            assert!((got - want).abs() < 1e-8, "{sets:?}: {got} vs {want}");
        }
    }
}

/// A fixed target (zero velocity) and k1 = |d|k2 = k: during the off
/// intervals ẽ is constant, during the on intervals |ẽ| decays at k/Δ_k, so
/// the first entry into the disc is at a closed-form time.
#[test]
fn fixed_target_entry_time_is_exact() {
    for (d, widths) in [("0.2", "[0.07]"), ("-0.3", "[0.07,0.02,0.05]")] {
        let d_set = format!("d={d}");
        let k2 = format!("k2={}", 0.4 / d.parse::<f64>().unwrap().abs());
        let w_set = format!("schedule.widths={widths}");
        let s = paper_with(&[
            "reference=line",
            "reference.velocity=[0.0,0.0]",
            "reference.start=[0.5,0.3]",
            "k1=0.4",
            &k2,
            "rho=8",
            "set=disc",
            "schedule=list",
            "period=0.1",
            &w_set,
            &d_set,
            "t_end=6",
        ]);
        let p = &s.problem;
        let (k, rho) = (p.controller.k1, p.controller.rho);
        let e0 = p.initial_error().length();
        // |e| after on-time τ_k in period k: e0·exp(−k Σ τ_j/Δ_j).
        let target = (rho * e0).ln() / k; // Σ τ_j/Δ_j needed
        let mut acc = 0.0;
        let mut entry = None;
        for j in 0..10_000u64 {
            let w = p.schedule.width(j);
            if acc + 1.0 >= target {
                entry = Some(p.schedule.period_start(j) + (target - acc) * w);
                break;
            }
            acc += 1.0;
        }
        let entry = entry.unwrap();
        let run = simulate(&s.problem, &s.options).unwrap();
        let got = run.metrics.first_entry.unwrap();
        assert!(
            (got - entry).abs() < 1e-10,
            "d = {d}: entry {got} vs closed form {entry}"
        );
        // ẽ is frozen while off, and |ẽ| follows the closed form at every sample.
        for smp in &run.samples {
            if smp.t >= entry {
                break;
            }
            let (kk, on) = p.schedule.phase_at(smp.t);
            let tau = if on {
                smp.t - p.schedule.period_start(kk)
            } else {
                p.schedule.width(kk)
            };
            let expo = kk as f64 + tau / p.schedule.width(kk);
            let exact = e0 * (-k * expo).exp();
            assert!(
                (smp.e.length() - exact).abs() < 1e-10 * exact.max(1e-3),
                "t = {}",
                smp.t
            );
        }
        let g = SwitchingSet::Disc.g(
            rho,
            run.transitions
                .iter()
                .find(|t| t.to == Mode::Inside)
                .unwrap()
                .e,
        );
        assert!(g.abs() < 1e-13, "entry state is on the circle: g = {g:e}");
    }
}

/// The corrected contraction bound of Theorem 1 holds over every whole period
/// spent outside, for a sweep of starts; the printed one does not in general.
#[test]
fn proof_bound_is_never_broken_printed_bound_is() {
    let mut periods = 0;
    for theta0 in [-3.0, -1.5, 0.5, 1.0, 2.0, 3.0] {
        for (x0, y0) in [(-0.6, -0.4), (0.5, 0.5), (-0.3, 0.6)] {
            let th = format!("theta0={theta0}");
            let xs = format!("x0={x0}");
            let ys = format!("y0={y0}");
            for extra in [
                &[][..],
                &["k1=1", "k2=0.5"][..],
                &["period=0.3", "width=0.1"][..],
            ] {
                let mut sets = vec![th.as_str(), xs.as_str(), ys.as_str(), "t_end=6"];
                sets.extend_from_slice(extra);
                let s = paper_with(&sets);
                let run = simulate(&s.problem, &s.options).unwrap();
                for c in &run.contractions {
                    assert!(
                        !c.breaks_proof(),
                        "{sets:?}: period {} ratio {} > {}",
                        c.k,
                        c.ratio,
                        c.bound_proof
                    );
                    periods += 1;
                }
            }
        }
    }
    assert!(
        periods > 100,
        "the sweep must check many periods: {periods}"
    );
    let s = Scenario::load(
        &crate::repo().join("assets/scenarios/printed-only.toml"),
        &[],
    )
    .unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    assert!(run.theorem.printed_holds && !run.theorem.proof_holds);
    assert!(run.contractions.iter().any(|c| c.breaks_printed()));
}

#[test]
fn theta_is_unwrapped() {
    // A wide counter-clockwise circle: once tracking, θ turns with it at
    // 0.5 rad/s, about 15 rad in 30 s.
    let run = {
        let s = paper_with(&[
            "t_end=30",
            "reference=circle",
            "reference.radius=1.0",
            "reference.rate=0.5",
            "reference.center=[-0.1,-1.0]",
            "reference.phase=1.5707963267948966",
        ]);
        simulate(&s.problem, &s.options).unwrap()
    };
    let last = run.samples.last().unwrap().theta;
    assert!(
        last > 3.0 * std::f64::consts::PI,
        "θ(30) = {last}: must not be folded into (−π, π]"
    );
    for w in run.samples.windows(2) {
        assert!((w[1].theta - w[0].theta).abs() < 0.1);
    }
}

#[test]
fn samples_are_exactly_i_dt_and_end_at_t_end() {
    let s = paper_with(&["t_end=0.3", "sample_dt=0.1"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    let t: Vec<f64> = run.samples.iter().map(|s| s.t).collect();
    assert_eq!(t, vec![0.0, 0.1, 2.0 * 0.1, 3.0 * 0.1]);
    let s = paper_with(&["t_end=0.35", "sample_dt=0.1"]);
    assert_eq!(simulate(&s.problem, &s.options).unwrap().samples.len(), 4);
}

#[test]
fn metrics_are_consistent() {
    let s = Scenario::load(&crate::repo().join("assets/scenarios/sliding.toml"), &[]).unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    let m = &run.metrics;
    let total: f64 = m.time_in_mode.iter().sum();
    assert!((total - s.options.t_end).abs() < 1e-9);
    assert!((m.active_fraction - (1.0 - m.time_in_mode[Mode::Off.index()] / total)).abs() < 1e-12);
    assert_eq!(m.switches, run.transitions.len());
    assert!(m.sliding_time() > 0.05);
    // The effort integrals bound what the samples see.
    let peak_v = run
        .samples
        .iter()
        .map(|s| s.input.v.abs())
        .fold(0.0, f64::max);
    assert!(m.peak_v >= peak_v);
    let l2: f64 = run
        .samples
        .windows(2)
        .map(|w| {
            0.5 * (w[0].t - w[1].t).abs()
                * (w[0].input.v.powi(2)
                    + w[0].input.omega.powi(2)
                    + w[1].input.v.powi(2)
                    + w[1].input.omega.powi(2))
        })
        .sum();
    assert!(
        (l2 - m.effort_l2).abs() / m.effort_l2 < 0.02,
        "trapezoid {l2} vs {}",
        m.effort_l2
    );
    // First entry: the first transition into the set.
    let first = run
        .transitions
        .iter()
        .find(|t| matches!(t.to, Mode::Inside | Mode::Sliding))
        .unwrap();
    assert_eq!(m.first_entry, Some(first.t));
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let load = |seed: &str| {
        let s = Scenario::load(
            &crate::repo().join("assets/scenarios/aperiodic.toml"),
            &[format!("seed={seed}")],
        )
        .unwrap();
        simulate(&s.problem, &s.options).unwrap()
    };
    assert_eq!(load("7").samples, load("7").samples);
    assert_ne!(load("7").samples, load("8").samples);
}

/// What the paper leaves open: the heading. Once N sits on P, (3.1) gives
/// ω = h2/d = (V/d)·sin ψ with ψ = φ − θ, φ the direction of Ṗ. On the
/// paper's circle φ̇ = −1 rad/s and V = 0.1 m/s, so ψ̇ = −1 − (V/d)·sin ψ has
/// no rest point when V/|d| = 0.5 < 1: the heading never locks onto the
/// path, but slips a full turn every 2π/√(1 − (V/d)²) = 7.2552 s, and M
/// traces a rosette around the circle for ever. The simulator must show
/// exactly that period.
#[test]
fn on_the_papers_circle_the_heading_slips_a_turn_every_7_2552_s() {
    let scenario = paper_with(&["t_end=200", "sample_dt=0.001"]);
    let run = simulate(&scenario.problem, &scenario.options).expect("simulates");
    let (v, d) = (0.1_f64, 0.2_f64);
    let expected = std::f64::consts::TAU / (1.0 - (v / d).powi(2)).sqrt();
    // ψ(t) = φ(t) − θ(t) with φ = π/2 − t (Ṗ = 0.1·(sin t, cos t)); θ is unwrapped.
    let psi = |s: &intertrack_core::sim::Sample| std::f64::consts::FRAC_PI_2 - s.t - s.theta;
    let mut crossings = Vec::new();
    for w in run.samples.windows(2) {
        if w[0].t < 60.0 {
            continue; // let the tracking error die out (|ẽ| ~ e^(−0.2 t))
        }
        let (a, b) = (psi(&w[0]), psi(&w[1]));
        let k = (a / std::f64::consts::TAU).floor();
        let level = k * std::f64::consts::TAU;
        if b < level && a >= level {
            crossings.push(w[0].t + (w[1].t - w[0].t) * (a - level) / (a - b));
        }
    }
    assert!(
        crossings.len() >= 15,
        "{} turns of ψ in 140 s",
        crossings.len()
    );
    for pair in crossings.windows(2) {
        let period = pair[1] - pair[0];
        assert!(
            (period - expected).abs() < 1e-5,
            "heading slip period {period:.7} s, expected {expected:.7} s"
        );
    }
}

/// The other side of the same threshold: with |d| = 0.05 m < V/|φ̇| = 0.1 m,
/// ψ̇ = −1 − (V/d) sin ψ has a stable rest point, sin ψ* = −d/V = −0.5 with
/// cos ψ* > 0 (ψ* = −π/6 mod 2π), and the heading locks onto it.
#[test]
fn with_a_short_offset_the_heading_locks_at_the_rest_point() {
    let scenario = paper_with(&["d=0.05", "t_end=300", "sample_dt=0.01"]);
    let run = simulate(&scenario.problem, &scenario.options).expect("simulates");
    let psi = |s: &intertrack_core::sim::Sample| std::f64::consts::FRAC_PI_2 - s.t - s.theta;
    for s in run.samples.iter().filter(|s| s.t >= 250.0) {
        let (sin, cos) = psi(s).sin_cos();
        assert!(
            (sin + 0.5).abs() < 1e-4 && cos > 0.0,
            "t = {}: ψ = {} (sin {sin}, cos {cos})",
            s.t,
            psi(s)
        );
    }
}
