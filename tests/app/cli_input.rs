//! Input the command line used to misread or pass off (issue 20, items 9–11,
//! 13, 14, 18): refused with exit 2 and one line naming the key, or, where a
//! run itself goes non-finite, a failure (exit 1) that names the time and the
//! quantity, never a row or a band of inf/NaN.

use std::process::Output;

use crate::common::cli::{intertrack, stderr};

/// Exit 2, one line starting `error: `, each needle in it, nothing on stdout.
fn refused(args: &[&str], needles: &[&str]) -> String {
    let o = intertrack(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: one line: {err}"
    );
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    for needle in needles {
        assert!(
            err.contains(needle),
            "{args:?}: {err:?} should mention {needle:?}"
        );
    }
    assert!(o.stdout.is_empty(), "{args:?}: stdout written");
    err
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Item 9/10: the GRITSbot with an overflowing gain, drift or noise ran to
/// exit 0 with V = inf rows (or exit 1 "non-finite", "step size
/// underflow"); now each is refused at load, naming the key.
#[test]
fn overflowing_gains_drifts_and_noise_are_refused_naming_the_key() {
    let grits = "assets/scenarios/gritsbot.toml";
    for (sets, key) in [
        (&["actuators.v_gain=1e308"][..], "actuators.v_gain"),
        (&["actuators.v_gain=1e200"], "actuators.v_gain"),
        (&["actuators.omega_gain=1e308"], "actuators.omega_gain"),
        (&["disturbance.vx=1e200"], "disturbance.vx"),
        (&["disturbance.vx=1e308"], "disturbance.vx"),
        (
            &["disturbance.vx_amp=1e308", "disturbance.frequency=1"],
            "disturbance.vx_amp",
        ),
        (&["digital.noise_position=1e308"], "digital.noise_position"),
    ] {
        let mut args = vec!["simulate", "--scenario", grits, "--out", "-", "-q"];
        for s in sets {
            args.extend(["--set", s]);
        }
        refused(
            &args,
            &[&format!("invalid {key} = "), "magnitude must be ≤ 1e9"],
        );
        // montecarlo and sweep load the same way.
        let mut mc = vec!["montecarlo", "--scenario", grits, "--runs", "2", "-q"];
        for s in sets {
            mc.extend(["--set", s]);
        }
        refused(&mc, &[key]);
    }
    // A sweep cell with such a value is invalid, with the rule, and no cell
    // has an inf in its row.
    let o = intertrack(&[
        "sweep",
        "--scenario",
        grits,
        "--x",
        "actuators.v_gain=1:1e200:3",
        "--log-x",
        "--out",
        "-",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = stdout(&o);
    assert!(!csv.contains("inf") && !csv.contains("NaN"), "{csv}");
    assert!(csv.contains(",invalid,"), "{csv}");
    assert!(stderr(&o).contains("magnitude"), "{}", stderr(&o));
}

/// The smallest absolute tolerance the solver can honour is 1e-15: 4.9e-324
/// used to stall ("please report", exit 1); it is refused, naming the key.
#[test]
fn an_absolute_tolerance_below_rounding_is_refused() {
    for value in ["4.9e-324", "1e-300", "9e-16"] {
        let set = format!("simulation.atol={value}");
        refused(
            &["simulate", "--set", &set, "--out", "-", "-q"],
            &["invalid simulation.atol = ", "must be ≥ 1e-15"],
        );
    }
    let o = intertrack(&[
        "check",
        "--set",
        "theta0=2",
        "--set",
        "simulation.atol=1e-15",
        "--set",
        "simulation.rtol=1e-14",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Item 11: steps forced by the horizon over h_max, or by a digital
/// controller's sample period, are refused at once with the estimate (they
/// ground for 12 s, 11 s and 2.9 s, then exit 1).
#[test]
fn runs_that_need_too_many_steps_are_refused_at_once() {
    let started = std::time::Instant::now();
    refused(
        &[
            "simulate",
            "--t-end",
            "1e6",
            "--sample-dt",
            "1",
            "--out",
            "-",
            "-q",
        ],
        &["simulation.t_end = 1e6", "at least 2e7 steps", "max_steps"],
    );
    refused(
        &[
            "simulate",
            "--set",
            "simulation.h_max=1e-6",
            "--out",
            "-",
            "-q",
        ],
        &["simulation.h_max = 1e-6", "at least 2e7 steps"],
    );
    refused(
        &[
            "simulate",
            "--scenario",
            "assets/scenarios/gritsbot.toml",
            "--set",
            "digital.sample_period=1e-9",
            "--out",
            "-",
            "-q",
        ],
        &["digital.sample_period = 1e-9", "at least 2e10 steps"],
    );
    assert!(
        started.elapsed().as_secs_f64() < 5.0,
        "{:?}",
        started.elapsed()
    );
}

/// Item 13: a --set value with a line break used to set k1 and silently drop
/// the rest; it is refused, the message on one line.
#[test]
fn a_set_with_a_line_break_is_refused() {
    for (arg, shown) in [
        ("k1=1\nk2=3", "--set k1=1\\nk2=3"),
        ("k1=0.3\nfoo=1", "--set k1=0.3\\nfoo=1"),
        ("k1=1\r\n", "--set k1=1\\r\\n"),
        ("rho=9\u{1b}[2J", "--set rho=9\\u{1b}[2J"),
    ] {
        refused(
            &["simulate", "--set", arg, "--out", "-", "-q"],
            &[shown, "give one KEY=VALUE per --set"],
        );
    }
    refused(
        &["check", "--set", "k1=1\nk2=3"],
        &["--set k1=1\\nk2=3", "a line break"],
    );
    // TOML that reads as more than one value.
    refused(&["check", "--set", "k1=1 [robot]"], &["k1"]);
}

/// Item 14: one seed range, 0..=2⁶³ − 1, for --set, the file and
/// montecarlo's --seed and its runs; each refusal names the key.
#[test]
fn seeds_have_one_range_everywhere() {
    let grits = "assets/scenarios/gritsbot.toml";
    refused(
        &[
            "check",
            "--scenario",
            grits,
            "--set",
            "digital.seed=9223372036854775808",
        ],
        &["digital.seed", "0..=9223372036854775807"],
    );
    refused(
        &["check", "--scenario", grits, "--set", "digital.seed=-1"],
        &["invalid digital.seed = -1", "0..=9223372036854775807"],
    );
    assert!(intertrack(&[
        "check",
        "--scenario",
        grits,
        "--set",
        "digital.seed=9223372036854775807"
    ])
    .status
    .success());
    // In a file: the line and the key.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("seed.toml");
    let text = std::fs::read_to_string(grits).unwrap();
    std::fs::write(
        &file,
        text.replace("seed = 1", "seed = 18446744073709551615"),
    )
    .unwrap();
    let line = text.lines().position(|l| l == "seed = 1").unwrap() + 1;
    refused(
        &["check", "--scenario", file.to_str().unwrap()],
        &[&format!("seed.toml:{line}:"), "digital.seed"],
    );
    // montecarlo: S and S + N − 1 in the same range (so every run can be
    // repeated with simulate), and a negative seed said so.
    refused(
        &[
            "montecarlo",
            "--scenario",
            grits,
            "--runs",
            "1",
            "--seed",
            "18446744073709551615",
        ],
        &[
            "--seed",
            "non-negative integer, at most 9223372036854775807",
        ],
    );
    refused(
        &[
            "montecarlo",
            "--scenario",
            grits,
            "--runs",
            "2",
            "--seed",
            "9223372036854775807",
        ],
        &[
            "--seed 9223372036854775807",
            "runs = 2",
            "must be ≤ 9223372036854775807",
        ],
    );
    refused(
        &[
            "montecarlo",
            "--scenario",
            grits,
            "--runs",
            "1",
            "--seed",
            "-1",
        ],
        &["--seed", "non-negative integer"],
    );
}

/// Item 18: numbers in messages in their shortest form.
#[test]
fn numbers_in_messages_are_short() {
    let err = refused(
        &["check", "--set", "t_end=1e308"],
        &["simulation.t_end = 1e308"],
    );
    assert!(err.len() < 150, "{} characters: {err}", err.len());
    let err = refused(
        &["check", "--set", "sample_dt=1e-300"],
        &["simulation.sample_dt = 1e-300", "2e301 samples"],
    );
    assert!(err.len() < 200, "{} characters: {err}", err.len());
}

/// The text report echoes the scenario's values in the same short form
/// (settle_tol = 1e-300 printed 302 digits), unchanged for usual values.
#[test]
fn the_report_prints_values_short() {
    let o = intertrack(&[
        "check",
        "--set",
        "simulation.settle_tol=1e-300",
        "--set",
        "k1=2e-7",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("settling time (|ẽ| < 1e-300 m for good)"),
        "{text}"
    );
    assert!(text.contains("k1 = 2e-7,"), "{text}");
    let o = intertrack(&["check"]);
    assert!(stdout(&o).contains("d = 0.2, k1 = 0.2, k2 = 1, rho = 9.8, T = 0.1, widths Δ = 0.07"));
}

/// Item 18: the short key `seed` is the scenario's one random source.
#[test]
fn the_short_key_seed_is_the_scenarios_random_source() {
    let grits = intertrack(&[
        "simulate",
        "--scenario",
        "assets/scenarios/gritsbot.toml",
        "--set",
        "seed=5",
        "--set",
        "t_end=1",
        "--out",
        "-",
        "--json",
        "/dev/null",
        "-q",
    ]);
    assert!(grits.status.success(), "{}", stderr(&grits));
    let aperiodic = intertrack(&[
        "check",
        "--scenario",
        "assets/scenarios/aperiodic.toml",
        "--set",
        "seed=5",
    ]);
    assert!(aperiodic.status.success(), "{}", stderr(&aperiodic));
    refused(
        &["check", "--set", "seed=5"],
        &["schedule.seed", "digital.seed", "neither"],
    );
    refused(
        &[
            "check",
            "--scenario",
            "assets/scenarios/aperiodic.toml",
            "--set",
            "digital.sample_period=0.01",
            "--set",
            "seed=5",
        ],
        &["ambiguous", "schedule.seed", "digital.seed"],
    );
}

/// Item 18: help texts generated from the code's own tables.
#[test]
fn help_texts_list_what_the_code_accepts() {
    let help = |args: &[&str]| {
        let o = intertrack(args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        stdout(&o)
    };
    // Every short key of --set.
    let simulate = help(&["simulate", "--help"]);
    let flat = simulate.split_whitespace().collect::<Vec<_>>().join(" ");
    for (alias, _) in intertrack::scenario::ALIASES {
        assert!(
            flat.contains(&format!(" {alias} ")) || flat.contains(&format!(" {alias};")),
            "--set help lacks {alias}: {flat}"
        );
    }
    assert!(flat.contains(&intertrack::scenario::short_keys()), "{flat}");
    // The sweep's columns, pasteable as they are written.
    let sweep = help(&["sweep", "--help"]);
    assert!(
        sweep
            .lines()
            .any(|l| l.trim() == intertrack::atlas::table::METRIC_COLUMNS),
        "{sweep}"
    );
    // --metric: exactly the accepted names; holds_* accepted, status said to be no number.
    let names = intertrack::atlas::Metric::names();
    let flat = sweep.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(&names), "{flat}");
    for name in names.split(' ') {
        assert!(intertrack::atlas::Metric::parse(name).is_ok(), "{name}");
    }
    assert!(names.contains("holds_printed") && names.contains("holds_proof"));
    refused(
        &["sweep", "--x", "rho=5:10:2", "--metric", "status"],
        &["`status` is not a number", "holds_proof"],
    );
    // render has examples and exit codes like the others.
    let render = help(&["render", "--help"]);
    assert!(
        render.contains("Examples:") && render.contains("Exit codes:"),
        "{render}"
    );
    let check = help(&["check", "--help"]);
    assert!(
        check.contains("--json") && check.contains("Exit codes:"),
        "{check}"
    );
}

/// Item 18: clap's errors in one or two lines; a negative seed says what a
/// seed must be.
#[test]
fn argument_errors_are_short() {
    for args in [
        &["simulate", "--nope"][..],
        &["montecarlo"],
        &["montecarlo", "--runs", "x"],
        &["sweep", "--size", "0x0", "--x", "rho=1:2:2"],
        &["frobnicate"],
    ] {
        let o = intertrack(args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        let lines = err.trim_end().lines().count();
        assert!((1..=2).contains(&lines), "{args:?}: {lines} lines: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
    }
    // The missing argument is named on the line.
    let err = stderr(&intertrack(&["montecarlo"]));
    assert!(err.contains("--runs"), "{err}");
}

/// Item 18: `check --json` writes the same summary as `simulate --json`.
#[test]
fn check_writes_the_summary_json_of_simulate() {
    let dir = tempfile::tempdir().unwrap();
    let from_check = dir.path().join("check.json");
    let from_simulate = dir.path().join("simulate.json");
    let o = intertrack(&[
        "check",
        "--set",
        "theta0=2",
        "--json",
        from_check.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.is_empty(), "the JSON replaces the text report");
    let o = intertrack(&[
        "simulate",
        "--set",
        "theta0=2",
        "--out",
        dir.path().join("run.csv").to_str().unwrap(),
        "--json",
        from_simulate.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let a = std::fs::read(&from_check).unwrap();
    assert_eq!(a, std::fs::read(&from_simulate).unwrap());
    let o = intertrack(&["check", "--set", "theta0=2", "--json", "-"]);
    assert_eq!(o.stdout, a);
    // A bad destination is refused before the run.
    let o = intertrack(&["check", "--json", "no/such/dir/x.json"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// The report's first line, the scenario's description, says which `--set`s
/// changed it ("θ(0) taken as 0" is not what `--set theta0=2` runs); without
/// any it is the description alone.
#[test]
fn the_report_says_which_sets_changed_the_scenario() {
    let o = intertrack(&["check", "--set", "theta0=2", "--t-end", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let first = out.lines().next().unwrap_or("");
    assert!(first.starts_with("scenario: paper — "), "{first}");
    assert!(first.ends_with(" (changed by --set theta0=2)"), "{first}");
    let o = intertrack(&["check", "--t-end", "1"]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        !out.lines().next().unwrap_or("").contains("changed by"),
        "{out}"
    );
}
