//! IAE = ∫|ẽ| dt, ISE = ∫|ẽ|² dt and the final error (max |ẽ| over the last
//! 10 % of the horizon) against cases where |ẽ(t)| is known in closed form,
//! in continuous time and in the digital loop; and `updates`.

use intertrack_core::output::summary_json;
use intertrack_core::scenario::{Scenario, PAPER_TOML};
use intertrack_core::sim::{simulate, Mode, Run};

fn paper_with(sets: &[String]) -> Scenario {
    Scenario::from_toml_str(PAPER_TOML, "paper", sets).expect("valid scenario")
}

fn strings(sets: &[&str]) -> Vec<String> {
    sets.iter().map(|s| s.to_string()).collect()
}

/// `got` within `rel` of `want`, relatively.
fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: {got} vs {want} (relative error {:e})",
        (got - want).abs() / want.abs()
    );
}

/// A robot standing with N 5 cm behind a fixed P on its heading, ẽ =
/// (0.05, 0), pushed back by a constant drift of −k1·0.05 m/s along its
/// heading: (3.1) asks v = k1·ẽx, which the drift cancels, so the error stays
/// constant (inside Ωρ: ρ|ẽx| = 0.49). IAE = |ẽ|·t_end, ISE = |ẽ|²·t_end,
/// final error |ẽ|: continuous time, and a digital controller (which
/// commands the same v at every sample).
#[test]
fn a_constant_error_gives_iae_of_the_error_times_the_horizon() {
    let base = [
        "reference=line",
        "reference.start=[0.0,0.0]",
        "reference.velocity=[0.0,0.0]",
        "x0=-0.25",
        "y0=0",
        "theta0=0",
        "disturbance.vx=-0.01",
        "t_end=8",
    ];
    let digital = ["digital.sample_period=0.05", "digital.delay=0"];
    for extra in [&[][..], &digital[..]] {
        let mut sets = strings(&base);
        sets.extend(strings(extra));
        let s = paper_with(&sets);
        let e0 = s.problem.initial_error();
        assert!((e0.x - 0.05).abs() < 1e-15 && e0.y == 0.0, "{e0:?}");
        let run = simulate(&s.problem, &s.options).unwrap();
        let m = &run.metrics;
        assert!(run.samples.iter().all(|x| x.mode == Mode::Inside));
        let (e, t_end) = (e0.length(), s.options.t_end);
        close(m.iae, e * t_end, 1e-12, &format!("{extra:?}: iae"));
        close(m.ise, e * e * t_end, 1e-12, &format!("{extra:?}: ise"));
        close(m.final_error, e, 1e-12, &format!("{extra:?}: final_error"));
    }
}

/// With k1 = |d|k2 = k, a start inside the (invariant) disc gives |ẽ(t)| =
/// |ẽ(0)| e^{−kt} exactly (see closed_form.rs), on the paper's circle: IAE =
/// e0 (1 − e^{−kT})/k, ISE = e0² (1 − e^{−2kT})/(2k), final error e0
/// e^{−0.9kT} (at the window's start: |ẽ| decreases).
#[test]
fn an_exponential_decay_gives_its_integrals_in_continuous_time() {
    for controller in ["intermittent", "continuous"] {
        let mut sets = strings(&[
            "k1=0.3",
            "k2=1.5",
            "d=0.2",
            "rho=5",
            "set=disc",
            "theta0=0.1",
            "t_end=15",
            // At the default tolerances |ẽ| itself is only within 1e-9 m of
            // the closed form (a few 1e-8 of it): tighter ones make the
            // solution, and so what is integrated along it, ~100× closer.
            "simulation.rtol=1e-12",
            "simulation.atol=1e-14",
        ]);
        sets.push(format!("controller={controller}"));
        // N 3.6 cm from P(0) = (0, 0).
        sets.push(format!("x0={}", -0.2 * 0.1f64.cos() - 0.03));
        sets.push(format!("y0={}", -0.2 * 0.1f64.sin() + 0.02));
        let s = paper_with(&sets);
        let e0 = s.problem.initial_error().length();
        let (k, t_end) = (0.3, s.options.t_end);
        let run = simulate(&s.problem, &s.options).unwrap();
        let m = &run.metrics;
        let iae = e0 * (1.0 - (-k * t_end).exp()) / k;
        let ise = e0 * e0 * (1.0 - (-2.0 * k * t_end).exp()) / (2.0 * k);
        close(m.iae, iae, 1e-9, &format!("{controller}: iae"));
        close(m.ise, ise, 1e-9, &format!("{controller}: ise"));
        let last = e0 * (-0.9 * k * t_end).exp();
        close(m.final_error, last, 1e-9, &format!("{controller}: final"));
        assert_eq!(m.updates, None, "continuous time sends no discrete updates");
        assert_eq!(m.update_rate(t_end), None);
    }
}

/// A digital controller at a fixed P with ẽ(0) = (e0, 0) on the robot's
/// heading and no noise: ω = 0 and v = k1·ẽx(t_j) held, so ẽx falls
/// linearly over each sample period, ẽx(t_j + s) = ẽx(t_j)(1 − k1 s), and
/// ẽx(t_j) = e0 rʲ with r = 1 − k1 Ts: IAE = Σ ẽx(t_j)·Ts(1 − k1 Ts/2),
/// ISE = Σ ẽx(t_j)²·(Ts − k1 Ts² + k1² Ts³/3), final error ẽx(0.9 t_end).
#[test]
fn a_digital_decay_gives_its_integrals_over_the_held_periods() {
    let s = paper_with(&strings(&[
        "reference=line",
        "reference.start=[0.0,0.0]",
        "reference.velocity=[0.0,0.0]",
        "x0=-0.25",
        "y0=0",
        "theta0=0",
        "digital.sample_period=0.0625",
        "digital.delay=0",
        "t_end=5",
    ]));
    let e0 = s.problem.initial_error();
    assert!(e0.y == 0.0, "{e0:?}");
    let (k1, ts): (f64, f64) = (0.2, 0.0625);
    let r = 1.0 - k1 * ts;
    let n = 80; // t_end / Ts
    let (mut iae, mut ise) = (0.0, 0.0);
    for j in 0..n {
        let ej = e0.x * r.powi(j);
        iae += ej * ts * (1.0 - 0.5 * k1 * ts);
        ise += ej * ej * (ts - k1 * ts * ts + k1 * k1 * ts * ts * ts / 3.0);
    }
    let run = simulate(&s.problem, &s.options).unwrap();
    let m = &run.metrics;
    close(m.iae, iae, 1e-12, "iae");
    close(m.ise, ise, 1e-12, "ise");
    // 0.9 t_end = 4.5 s = 72 Ts: the error there is e0 r⁷².
    close(m.final_error, e0.x * r.powi(72), 1e-12, "final_error");
}

/// `simulate --json`'s metrics carry the new keys: `updates` and
/// `update_rate` null in continuous time, the integrals as numbers equal
/// to the run's.
#[test]
fn the_json_summary_has_the_new_metrics() {
    let s = paper_with(&strings(&["theta0=2", "t_end=5"]));
    let run: Run = simulate(&s.problem, &s.options).unwrap();
    let v = summary_json(&run, s.options.t_end);
    let m = &v["metrics"];
    assert!(m["updates"].is_null(), "{m}");
    assert!(m["update_rate"].is_null(), "{m}");
    assert_eq!(m["iae"].as_f64(), Some(run.metrics.iae));
    assert_eq!(m["ise"].as_f64(), Some(run.metrics.ise));
    assert_eq!(m["final_error"].as_f64(), Some(run.metrics.final_error));
    assert!(run.metrics.iae > 0.0 && run.metrics.ise > 0.0);
    // A count, when there is one, is written as an integer with its rate.
    let mut counted = run.clone();
    counted.metrics.updates = Some(40);
    let v = summary_json(&counted, 5.0);
    assert_eq!(v["metrics"]["updates"].as_u64(), Some(40));
    assert_eq!(v["metrics"]["update_rate"].as_f64(), Some(8.0));
}
