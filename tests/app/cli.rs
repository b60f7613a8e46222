//! The command line as a user meets it: output format, bad input, exit codes.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::cli::{intertrack, stderr};

#[test]
fn simulate_writes_the_exact_csv_format() {
    let o = intertrack(&[
        "simulate",
        "--t-end",
        "2",
        "--sample-dt",
        "0.01",
        "--out",
        "-",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,x_m,y_m,theta,x_n,y_n,x_p,y_p,e_x,e_y,v,omega,lyapunov,mode")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 201);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 14);
        let t: f64 = row[0].parse().unwrap();
        assert_eq!(t, i as f64 * 0.01, "row {i}: exact sample times");
        for v in &row[1..13] {
            assert!(v.parse::<f64>().unwrap().is_finite());
        }
        assert!(["inside", "on", "off", "sliding"].contains(&row[13]));
    }
    // x_p, y_p are the paper's P(t).
    let last = &rows[200];
    let t = 2.0f64;
    assert!((last[6].parse::<f64>().unwrap() - (0.1 - 0.1 * t.cos())).abs() < 1e-15);
}

#[test]
fn sliding_scenario_reports_all_modes_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let json = dir.path().join("run.json");
    let o = intertrack(&[
        "simulate",
        "--scenario",
        "assets/scenarios/sliding.toml",
        "--out",
        out.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(&out).unwrap();
    for mode in ["inside", "on", "off", "sliding"] {
        assert!(csv.contains(&format!(",{mode}\n")), "mode {mode} appears");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(summary["metrics"]["time_sliding"].as_f64().unwrap() > 0.05);
    assert_eq!(summary["theorem"]["proof"]["holds"], true);
    // No temporary files are left behind.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn check_prints_the_theorem_and_metrics() {
    let o = intertrack(&["check", "--scenario", "assets/scenarios/printed-only.toml"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("as printed") && text.contains("holds"));
    assert!(text.contains("proof needs") && text.contains("FAILS"));
    assert!(text.contains("breaks the printed bound"));
    assert!(text.contains("first entry into the set"));
}

#[test]
fn every_shipped_scenario_runs() {
    for entry in std::fs::read_dir("assets/scenarios").unwrap() {
        let path = entry.unwrap().path();
        let o = intertrack(&["check", "--scenario", path.to_str().unwrap()]);
        assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
    }
}

/// Each bad input: exit code 2, one line naming the key, value and rule, and
/// the output file untouched.
#[test]
fn bad_input_is_rejected_clearly_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "name = \"x\"\n[robot]\nd = 0.2\nx0 = [\n").unwrap();
    let unknown = dir.path().join("unknown.toml");
    let paper = std::fs::read_to_string("assets/scenarios/paper.toml").unwrap();
    std::fs::write(&unknown, paper.replace("rho = 9.8", "rho = 9.8\ngain = 3")).unwrap();
    let out = dir.path().join("keep.csv");
    let cases: Vec<(Vec<String>, &[&str])> = vec![
        (
            vec!["--scenario".into(), "no/such/file.toml".into()],
            &["no/such/file.toml"],
        ),
        (
            vec!["--scenario".into(), bad_toml.display().to_string()],
            &["bad.toml:4:"],
        ),
        (
            vec!["--scenario".into(), unknown.display().to_string()],
            &["unknown.toml:", "gain"],
        ),
        (
            vec!["--set".into(), "gain=3".into()],
            &["gain", "unknown key"],
        ),
        (vec!["--set".into(), "rho".into()], &["KEY=VALUE"]),
        (
            vec!["--set".into(), "d=0".into()],
            &["robot.d", "= 0", "non-zero"],
        ),
        (
            vec!["--set".into(), "period=0".into()],
            &["schedule.period", "> 0"],
        ),
        (
            vec!["--set".into(), "period=-0.1".into()],
            &["schedule.period", "-0.1"],
        ),
        (
            vec!["--set".into(), "width=0".into()],
            &["schedule.width", "0 < width < period"],
        ),
        (
            vec!["--set".into(), "width=0.1".into()],
            &["schedule.width", "0.1", "0 < width < period"],
        ),
        (
            vec!["--set".into(), "width=0.2".into()],
            &["schedule.width", "0.2"],
        ),
        (
            vec!["--set".into(), "rho=0".into()],
            &["controller.rho", "> 0"],
        ),
        (
            vec!["--set".into(), "k1=-1".into()],
            &["controller.k1", "-1", "> 0"],
        ),
        (vec!["--set".into(), "k2=-0.5".into()], &["controller.k2"]),
        (
            vec!["--set".into(), "k1=nan".into()],
            &["controller.k1", "NaN", "finite"],
        ),
        (
            vec!["--set".into(), "x0=inf".into()],
            &["robot.x0", "inf", "finite"],
        ),
        (
            vec!["--set".into(), "theta0=-inf".into()],
            &["robot.theta0", "finite"],
        ),
        (vec!["--set".into(), "k1=abc".into()], &["k1"]),
        (
            vec!["--t-end".into(), "0".into()],
            &["simulation.t_end", "> 0"],
        ),
        (
            vec!["--t-end".into(), "-5".into()],
            &["simulation.t_end", "-5"],
        ),
        (
            vec!["--sample-dt".into(), "0".into()],
            &["simulation.sample_dt", "> 0"],
        ),
        (
            vec!["--sample-dt".into(), "-0.01".into()],
            &["simulation.sample_dt"],
        ),
        (
            vec!["--sample-dt".into(), "1e-9".into()],
            &["simulation.sample_dt", "samples"],
        ),
        (
            vec!["--set".into(), "set=square".into()],
            &["controller.set", "square"],
        ),
        (
            vec!["--set".into(), "schedule=random".into()],
            &["schedule.width_min", "required"],
        ),
        (
            vec!["--set".into(), "schedule.widths=[0.05]".into()],
            &["schedule.widths", "periodic"],
        ),
        // Magnitudes whose products overflow, and a setting too stiff for the
        // step budget: refused at once, naming the key and the time scale
        // (tests/limits.rs has the other stiff settings).
        (
            vec!["--set".into(), "x0=1e300".into()],
            &["robot.x0", "1e300", "magnitude"],
        ),
        (
            vec!["--set".into(), "k1=1e9".into()],
            &[
                "controller.k1",
                "1e9",
                "too stiff",
                "time scale 1e-9 s",
                "max_steps",
            ],
        ),
    ];
    for (args, needles) in cases {
        std::fs::write(&out, "precious").unwrap();
        let mut full = vec!["simulate".to_string()];
        full.extend(args.clone());
        full.extend(["--out".to_string(), out.display().to_string()]);
        let refs: Vec<&str> = full.iter().map(String::as_str).collect();
        let o = intertrack(&refs);
        let err = stderr(&o);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: exit code; stderr: {err}"
        );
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
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "precious",
            "{args:?}: output untouched"
        );
        assert!(o.stdout.is_empty());
    }
    // A missing output directory is caught before simulating.
    let o = intertrack(&["simulate", "--out", "no/such/dir/out.csv"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("does not exist"));
    assert!(!Path::new("no/such/dir").exists());
}

#[test]
fn fresh_output_file_is_not_created_on_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new.csv");
    let o = intertrack(&[
        "simulate",
        "--set",
        "rho=-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!out.exists());
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn help_teaches_the_commands() {
    let o = intertrack(&["simulate", "--help"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for needle in [
        "--scenario",
        "--set",
        "--t-end",
        "--sample-dt",
        "--out",
        "--json",
        "t,x_m,y_m,theta",
    ] {
        assert!(text.contains(needle), "help mentions {needle}");
    }
}

#[test]
fn scenarios_round_trip_through_toml() {
    use intertrack::scenario::Scenario;
    for entry in
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenarios")).unwrap()
    {
        let path = entry.unwrap().path();
        let s = Scenario::load(&path, &[]).unwrap();
        let text = s.to_toml();
        let back = Scenario::from_toml_str(&text, "round-trip", &[]).unwrap();
        assert_eq!(s, back, "{}:\n{text}", path.display());
    }
}

fn intertrack_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// `-` is standard output for --json as for --out; no file named `-` appears.
#[test]
fn dash_means_stdout_for_json_too() {
    let dir = tempfile::tempdir().unwrap();
    let o = intertrack_in(
        dir.path(),
        &[
            "simulate", "--t-end", "1", "--out", "run.csv", "--json", "-",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert!(summary["metrics"]["active_fraction"].is_number());
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    assert_eq!(names_in(dir.path()), ["run.csv"]);
}

/// Both outputs on stdout would interleave: refused before any work.
#[test]
fn both_outputs_on_stdout_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let o = intertrack_in(dir.path(), &["simulate", "--out", "-", "--json", "-"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("--out -") && err.contains("--json -"), "{err}");
    assert!(err.contains("standard output"), "{err}");
    assert!(o.stdout.is_empty());
    assert!(names_in(dir.path()).is_empty());
    // --out defaults to stdout, so --json - alone collides with it too.
    let o = intertrack_in(dir.path(), &["simulate", "--json", "-"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(o.stdout.is_empty());
}

/// The streamed CSV file is byte for byte what the in-memory writer makes.
#[test]
fn streamed_csv_equals_the_in_memory_writer() {
    use intertrack::scenario::Scenario;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.csv");
    let sets = ["t_end=30", "sample_dt=0.003"];
    let o = intertrack(&[
        "simulate",
        "--scenario",
        "assets/scenarios/sliding.toml",
        "--set",
        sets[0],
        "--set",
        sets[1],
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = Scenario::load(Path::new("assets/scenarios/sliding.toml"), &sets).unwrap();
    let run = intertrack::sim::simulate(&s.problem, &s.options).unwrap();
    let expected = intertrack::output::csv(&run);
    assert!(expected.len() > 3 * 64 * 1024, "several chunks");
    let got = std::fs::read(&out).unwrap();
    assert_eq!(got.len(), expected.len());
    assert!(got == expected, "same bytes");
    // And the same bytes on stdout.
    let o = intertrack(&[
        "simulate",
        "--scenario",
        "assets/scenarios/sliding.toml",
        "--set",
        "t_end=30",
        "--set",
        "sample_dt=0.003",
        "-q",
    ]);
    assert!(o.stdout == expected);
}

/// A run that fails midway (exit 1) leaves neither the file nor a temporary.
/// (400 steps: what steps of h_max = 0.05 s need over 20 s, so the budget
/// passes the up-front estimate; the run takes 458 and stops at t ≈ 17 s.)
#[test]
fn failed_run_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("new.csv");
    let o = intertrack(&[
        "simulate",
        "--scenario",
        "assets/scenarios/sliding.toml",
        "--set",
        "simulation.max_steps=400",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("max_steps"), "{}", stderr(&o));
    assert!(
        names_in(dir.path()).is_empty(),
        "{:?}",
        names_in(dir.path())
    );
}

/// An existing FIFO (like /dev/null) is written in place, not replaced by a
/// renamed regular file.
#[cfg(unix)]
#[test]
fn special_files_are_written_in_place() {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            std::fs::File::open(&fifo)
                .unwrap()
                .read_to_string(&mut text)
                .unwrap();
            text
        })
    };
    let o = intertrack(&[
        "simulate",
        "--t-end",
        "1",
        "-q",
        "--out",
        fifo.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // (Checked before joining: a replaced FIFO would leave the reader blocked.)
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(names_in(dir.path()), ["pipe"]);
    let text = reader.join().unwrap();
    assert_eq!(text.lines().count(), 102);
}

/// A reader that stops early (`| head`) is not an error.
#[cfg(unix)]
#[test]
fn closed_stdout_is_not_an_error() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args(["simulate", "--t-end", "200", "-q"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
}

#[test]
fn gui_screenshot_to_stdout_is_refused() {
    let o = intertrack(&["gui", "--screenshot", "-", "--exit-after", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--screenshot -"), "{}", stderr(&o));
}

/// A run that takes longer than a second says on stderr how far it has got
/// (here after 0 s, through `INTERTRACK_PROGRESS_AFTER`), and still writes
/// the whole CSV; `--quiet` says nothing.
#[test]
fn a_slow_run_reports_its_progress() {
    let dir = tempfile::tempdir().unwrap();
    let run = |quiet: bool| {
        let mut args = vec!["simulate", "--t-end", "5", "--out", "run.csv"];
        if quiet {
            args.push("--quiet");
        }
        Command::new(env!("CARGO_BIN_EXE_intertrack"))
            .args(&args)
            .current_dir(dir.path())
            .env("INTERTRACK_PROGRESS_AFTER", "0")
            .output()
            .expect("the binary runs")
    };
    let o = run(false);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let line = err
        .lines()
        .find(|l| l.starts_with("intertrack: simulating: t = "))
        .unwrap_or_else(|| panic!("no progress line in {err}"));
    assert!(line.contains(" s of 5.000 s after "), "{line}");
    assert!(line.ends_with("(Ctrl-C stops it)"), "{line}");
    // The summary follows, and the rows are all there.
    assert!(err.contains("metrics over 5 s:"), "{err}");
    let csv = std::fs::read_to_string(dir.path().join("run.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 501);
    let o = run(true);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
}

/// On a terminal the progress is a bar over simulated time, not lines, and
/// it is cleared before the summary. The terminal is `script`'s pty
/// (util-linux, on every Debian).
#[test]
fn a_slow_run_on_a_terminal_shows_a_bar() {
    let dir = tempfile::tempdir().unwrap();
    let command = format!(
        "{} simulate --t-end 2000 --out run.csv",
        env!("CARGO_BIN_EXE_intertrack")
    );
    let o = Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .current_dir(dir.path())
        .env("INTERTRACK_PROGRESS_AFTER", "0")
        .output()
        .expect("script (util-linux) runs");
    assert!(o.status.success(), "{}", stderr(&o));
    // The pty carries stdout and stderr together.
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains(" simulating ["), "{text}");
    assert!(text.contains(" s of 2000.000 s"), "{text}");
    assert!(!text.contains("intertrack: simulating: t = "), "{text}");
    // Cleared (the line erased) before the summary follows.
    let summary = text.find("metrics over 2000 s:").expect("the summary");
    let last_bar = text.rfind(" simulating [").expect("a bar");
    assert!(last_bar < summary, "{text}");
    assert!(text[last_bar..summary].contains("\u{1b}[2K"), "{text}");
    let csv = std::fs::read_to_string(dir.path().join("run.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 200_001);
}
