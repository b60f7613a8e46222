//! `intertrack compare` as a user meets it: each row equals `simulate
//! --json` for the same keys, no byte depends on the thread count, bad input
//! exits 2 and writes nothing, the CSV needs no GPU, and the Pareto plot's
//! golden image (tests/snapshots/pareto_*.png).

use std::path::PathBuf;
use std::process::Command;

use intertrack::render::pareto::{render_pareto, MarkerShape, ParetoInput, ParetoSeries, PlotAxis};
use intertrack::render::snapshot::{assert_snapshot, Tolerance};
use intertrack::render::theme::okabe_ito;
use intertrack::render::{RenderError, Rgba};

use crate::common::cli::{intertrack, stderr};

/// θ0 = 2 starts outside Ωρ, so the laws differ; 4 s keeps it quick.
const BASE: &[&str] = &["--set", "theta0=2", "--t-end", "4"];
/// Metrics that exist before the issue-21 merge (the defaults, update_rate
/// and iae, come with it).
const METRICS: &[&str] = &["--x-metric", "active_fraction", "--y-metric", "effort_l2"];

fn compare_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["compare", "-q"];
    a.extend_from_slice(BASE);
    for pair in METRICS.chunks(2) {
        if !extra.contains(&pair[0]) {
            a.extend_from_slice(pair);
        }
    }
    a.extend_from_slice(extra);
    a
}

/// The `simulate --json` summary of the base with `sets` (in order): the
/// parsed value and its text (serde_json's default parser may round the
/// last bit of a float; numbers are read from the text with Rust's exact
/// parser instead).
fn simulate_json(sets: &[String]) -> (serde_json::Value, String) {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("s.json");
    let mut args: Vec<String> = ["simulate", "--out", "/dev/null", "--json"]
        .map(String::from)
        .to_vec();
    args.push(json.to_str().unwrap().to_string());
    args.extend(BASE.iter().map(|s| s.to_string()));
    for s in sets {
        args.push("--set".into());
        args.push(s.clone());
    }
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = intertrack(&argv);
    assert!(o.status.success(), "{argv:?}: {}", stderr(&o));
    let text = std::fs::read_to_string(&json).unwrap();
    (serde_json::from_str(&text).unwrap(), text)
}

/// The text of the number `"key": …` in the object `"section": {…}` of a
/// pretty-printed JSON text.
fn raw_number<'a>(text: &'a str, section: &str, key: &str) -> &'a str {
    let at = text.find(&format!("\"{section}\": {{")).unwrap();
    let body = &text[at..];
    let body = &body[..body.find('}').unwrap()];
    let from = body
        .find(&format!("\"{key}\": "))
        .unwrap_or_else(|| panic!("{key} is not in {section}"));
    let value = &body[from + key.len() + 4..];
    value[..value.find([',', '\n']).unwrap_or(value.len())].trim()
}

/// Checks every metric column of one CSV row against `simulate --json`:
/// each column is a metric of its `metrics` (or the contraction's worst
/// ratio, or a verdict of the theorem), bit for bit.
fn assert_row_is_simulate(header: &[&str], row: &[&str], (v, text): &(serde_json::Value, String)) {
    let num = |s: &str| -> Option<f64> { (!s.is_empty()).then(|| s.parse().unwrap()) };
    let status = header.iter().position(|c| *c == "status").unwrap();
    for (col, field) in header.iter().zip(row).skip(status + 1) {
        let (section, json) = match *col {
            "worst_ratio" => ("contraction", &v["contraction"]["worst_ratio"]),
            "holds_printed" => ("", &v["theorem"]["printed"]["holds"]),
            "holds_proof" => ("", &v["theorem"]["proof"]["holds"]),
            _ => (
                "metrics",
                v["metrics"]
                    .get(col)
                    .unwrap_or_else(|| panic!("column {col} is not in simulate --json's metrics")),
            ),
        };
        match json {
            serde_json::Value::Bool(b) => assert_eq!(*field, b.to_string(), "{col}: {row:?}"),
            serde_json::Value::Null => assert_eq!(*field, "", "{col}: {row:?}"),
            _ => {
                let want = raw_number(text, section, col);
                assert_eq!(
                    num(field).map(f64::to_bits),
                    num(want).map(f64::to_bits),
                    "{col}: `{field}` vs {want} ({row:?})"
                );
            }
        }
    }
    let settled = &v["metrics"]["settling_time"];
    let entered = &v["metrics"]["first_entry_time"];
    let want = if !settled.is_null() {
        "settled"
    } else if !entered.is_null() {
        "entered"
    } else {
        "outside"
    };
    assert_eq!(row[status], want, "{row:?}");
}

/// The CSV of a compare run: header and rows, split at commas (no label
/// here holds one).
fn csv_of(extra: &[&str]) -> (Vec<String>, Vec<Vec<String>>) {
    let o = intertrack(&compare_args(extra));
    assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// Each row against `simulate` with the overrides the documented variant
/// stands for, written here by hand (docs/cli.md): the comparison's
/// `digital.sample_period=0.001` (the paper has no [digital]), the
/// variant's own keys, the user's `:K=V`, then the swept key.
fn assert_rows_equal_simulate(extra: &[&str], sets_of: impl Fn(&[String]) -> Vec<String>) {
    let (header, rows) = csv_of(extra);
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    assert_eq!(&header[..4], ["variant", "key", "value", "status"]);
    assert!(!rows.is_empty());
    for row in &rows {
        let row: Vec<&str> = row.iter().map(String::as_str).collect();
        assert_eq!(row.len(), header.len(), "{row:?}");
        let sets = sets_of(&row.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        assert_row_is_simulate(&header, &row, &simulate_json(&sets));
    }
}

#[test]
fn rows_equal_simulate_json_for_the_same_keys() {
    let ts = "digital.sample_period=0.001".to_string();
    assert_rows_equal_simulate(
        &[
            "--variant",
            "paper",
            "--variant",
            "continuous",
            "--variant",
            "sampled",
            "--variant",
            "sampled:digital.sample_period=0.033",
            "--variant",
            "paper:rho=12",
            "--sweep-variant",
            "paper:duty=0.3:0.9:2",
            "--sweep-variant",
            "sampled:digital.sample_period=0.002:0.05:2",
            "--out",
            "-",
        ],
        |row| {
            let mut sets = vec![ts.clone()];
            match (row[0].as_str(), row[1].as_str()) {
                ("paper", "") => {}
                ("continuous", "") => sets.push("controller.kind=continuous".into()),
                ("sampled", "") => sets.push("digital.sample_period=0.01".into()),
                ("sampled:digital.sample_period=0.033", "") => {
                    sets.push("digital.sample_period=0.01".into());
                    sets.push("digital.sample_period=0.033".into());
                }
                ("paper:rho=12", "") => sets.push("rho=12".into()),
                ("paper", "duty") => {
                    let duty: f64 = row[2].parse().unwrap();
                    sets.push(format!("schedule.width={:?}", duty * 0.1));
                }
                ("sampled", "digital.sample_period") => {
                    sets.push("digital.sample_period=0.01".into());
                    sets.push(format!("digital.sample_period={}", row[2]));
                }
                other => panic!("unexpected row {other:?}"),
            }
            sets
        },
    );
}

#[test]
fn the_continuous_time_rows_are_the_ideal_laws() {
    assert_rows_equal_simulate(
        &[
            "--continuous-time",
            "--variant",
            "paper",
            "--variant",
            "continuous",
            "--variant",
            "sampled",
            "--out",
            "-",
        ],
        |row| match row[0].as_str() {
            "paper" => vec![],
            "continuous" => vec!["controller.kind=continuous".into()],
            "sampled" => vec!["digital.sample_period=0.01".into()],
            other => panic!("unexpected row {other}"),
        },
    );
}

#[test]
fn the_other_variants_equal_simulate_json_too() {
    let ts = "digital.sample_period=0.001".to_string();
    assert_rows_equal_simulate(
        &[
            "--variant",
            "intermittent-everywhere",
            "--variant",
            "event",
            "--variant",
            "event:digital.trigger_sigma=0.2",
            "--variant",
            "impulsive",
            "--sweep-variant",
            "intermittent-everywhere:duty=0.2:0.8:2",
            "--sweep-variant",
            "event:digital.trigger_sigma=0.05:0.5:2",
            "--out",
            "-",
        ],
        |row| {
            let mut sets = vec![ts.clone()];
            let everywhere = [
                "controller.kind=intermittent",
                "controller.inside=intermittent",
            ];
            let event = [
                "digital.trigger=event",
                "digital.trigger_sigma=0.1",
                "digital.trigger_epsilon=0.001",
                "digital.min_interval=0.0",
            ];
            match (row[0].as_str(), row[1].as_str()) {
                ("intermittent-everywhere", "") => sets.extend(everywhere.map(String::from)),
                ("event", "") => sets.extend(event.map(String::from)),
                ("event:digital.trigger_sigma=0.2", "") => {
                    sets.extend(event.map(String::from));
                    sets.push("digital.trigger_sigma=0.2".into());
                }
                ("impulsive", "") => {
                    sets.push("schedule.kind=impulsive".into());
                    sets.push("schedule.period=0.1".into());
                }
                ("intermittent-everywhere", "duty") => {
                    sets.extend(everywhere.map(String::from));
                    let duty: f64 = row[2].parse().unwrap();
                    sets.push(format!("schedule.width={:?}", duty * 0.1));
                }
                ("event", "digital.trigger_sigma") => {
                    sets.extend(event.map(String::from));
                    sets.push(format!("digital.trigger_sigma={}", row[2]));
                }
                other => panic!("unexpected row {other:?}"),
            }
            sets
        },
    );
}

#[test]
fn by_default_all_six_run_on_update_rate_and_iae() {
    let o = intertrack(&[
        "compare", "-q", "--set", "theta0=2", "--t-end", "4", "--out", "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let rate = header.iter().position(|c| *c == "update_rate").unwrap();
    let names: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "paper",
            "continuous",
            "intermittent-everywhere",
            "event",
            "sampled",
            "impulsive"
        ]
    );
    // Every variant is digital here: its updates are counted.
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert!(!f[rate].is_empty(), "{line}");
    }
    // The summary names the comparison's Ts and the plotted metrics.
    let o = intertrack(&["compare", "--set", "theta0=2", "--t-end", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = String::from_utf8(o.stdout).unwrap();
    assert!(summary.contains("Ts = 0.001 s"), "{summary}");
    assert!(
        summary.contains("update_rate") && summary.contains("iae"),
        "{summary}"
    );
}

#[test]
fn continuous_time_leaves_the_update_rate_of_the_ideal_laws_empty() {
    let o = intertrack(&[
        "compare",
        "-q",
        "--set",
        "theta0=2",
        "--t-end",
        "4",
        "--continuous-time",
        "--variant",
        "paper",
        "--variant",
        "sampled",
        "--out",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let rate = header.iter().position(|c| *c == "update_rate").unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(rows[0][rate].is_empty(), "paper: {:?}", rows[0]);
    assert!(!rows[1][rate].is_empty(), "sampled: {:?}", rows[1]);
}

/// The summary says which Ts the comparison ran at and where it came from,
/// then one line per run with the two plotted metrics; on stderr when the
/// CSV holds stdout.
#[test]
fn the_summary_names_the_sample_period_and_each_run() {
    let run = |extra: &[&str]| {
        let mut args = vec!["compare"];
        args.extend_from_slice(BASE);
        args.extend_from_slice(METRICS);
        args.extend_from_slice(&["--variant", "paper", "--variant", "sampled"]);
        args.extend_from_slice(extra);
        let o = intertrack(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        o
    };
    let o = run(&[]);
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "digital comparison: every variant on a digital controller at Ts = 0.001 s (the scenario has no [digital]; sampled: 0.01 s)"
    );
    assert_eq!(lines[1], "variants: paper, sampled");
    assert!(
        lines[2].starts_with("variant")
            && lines[2].contains("active_fraction")
            && lines[2].ends_with("effort_l2"),
        "{}",
        lines[2]
    );
    assert!(
        lines[3].starts_with("paper ") && lines[4].starts_with("sampled "),
        "{text}"
    );
    assert!(lines[5].starts_with("2 runs in "), "{text}");
    let o = run(&["--set", "sample_period=0.004"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with("digital comparison: every variant on a digital controller at the scenario's Ts = 0.004 s (sampled: 0.04 s)\n"), "{text}");
    let o = run(&[
        "--scenario",
        "assets/scenarios/gritsbot.toml",
        "--continuous-time",
    ]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with("continuous-time comparison: the ideal laws (the scenario's [digital] is left out); event and sampled on their own digital controller at 0.033 s and 0.33 s\n"), "{text}");
    // With the CSV on stdout the summary moves to stderr.
    let o = run(&["--out", "-"]);
    let csv = String::from_utf8(o.stdout.clone()).unwrap();
    assert!(csv.starts_with("variant,key,value,status,"), "{csv}");
    assert_eq!(csv.lines().count(), 3);
    assert!(
        stderr(&o).starts_with("digital comparison: "),
        "{}",
        stderr(&o)
    );
    // -q: no summary.
    let o = run(&["-q"]);
    assert!(o.stdout.is_empty() && o.stderr.is_empty());
}

#[test]
fn no_byte_depends_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}.csv"));
        let png = dir.path().join(format!("t{threads}.png"));
        let o = intertrack(&compare_args(&[
            "--variant",
            "paper",
            "--variant",
            "continuous",
            "--sweep-variant",
            "paper:duty=0.1:0.9:9",
            "--sweep-variant",
            "sampled:digital.sample_period=0.002:0.05:5",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
            "--png",
            png.to_str().unwrap(),
        ]));
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push((std::fs::read(&out).unwrap(), std::fs::read(&png).unwrap()));
    }
    assert_eq!(outputs[0].0, outputs[1].0, "the CSV");
    assert_eq!(outputs[0].1, outputs[1].1, "the PNG");
    let rows = String::from_utf8(outputs[0].0.clone())
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 1 + 2 + 9 + 5);
}

#[test]
fn bad_input_is_one_line_exit_2_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let png = dir.path().join("o.png");
    let (out, png) = (out.to_str().unwrap(), png.to_str().unwrap());
    let files = ["--out", out, "--png", png];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--variant", "pid"], "--variant pid: unknown variant `pid`; use one of paper continuous intermittent-everywhere event sampled impulsive"),
        (vec!["--variant", "paper:rho"], "--variant paper:rho: `rho`: expected KEY=VALUE"),
        (vec!["--variant", "paper:"], "expected KEY=VALUE"),
        (vec!["--variant", "paper:rho=-1"], "variant `paper:rho=-1`: "),
        (vec!["--variant", "paper:nokey=1"], "variant `paper:nokey=1`: --set nokey=1: unknown key `nokey`"),
        (vec!["--variant", "paper", "--variant", "paper"], "--variant paper: given twice"),
        (vec!["--sweep-variant", "paper"], "--sweep-variant paper: expected NAME:KEY=LO:HI:N"),
        (vec!["--sweep-variant", "pid:duty=0.1:0.9:3"], "unknown variant `pid`"),
        (vec!["--sweep-variant", "paper:duty=0.1:0.9:0"], "--sweep-variant paper:duty=0.1:0.9:0: N = 0: must be in 2..=4096"),
        (vec!["--sweep-variant", "paper:duty=0.1:0.9:1000000"], "N = 1000000: must be in 2..=4096"),
        (vec!["--sweep-variant", "paper:duty=0.9:0.1:3"], "must be < HI"),
        (vec!["--sweep-variant", "paper:nokey=0:1:3"], "--sweep-variant paper:nokey=0:1:3: unknown key `nokey`"),
        (vec!["--sweep-variant", "paper:controller.set=0:1:3"], "is not a numeric key"),
        (vec!["--sweep-variant", "paper:duty=1.5:2:3"], "--sweep-variant paper:duty=1.5:2:3: every one of the 3 points is invalid"),
        (vec!["--x-metric", "nope"], "--x-metric nope: unknown metric"),
        (vec!["--y-metric", "status"], "--y-metric status: `status` is not a number"),
        (vec!["--threads", "0"], "--threads 0: must be ≥ 1"),
        (vec!["--continuous-time", "--set", "sample_period=0.01"], "--set sample_period=0.01: --continuous-time compares the laws without a digital controller"),
        (vec!["--set", "rho=-1"], "invalid controller.rho"),
    ];
    for (mut extra, want) in cases {
        // One variant that exists on every branch, unless the case names its own.
        if !extra.contains(&"--variant") {
            extra.extend(["--variant", "paper"]);
        }
        let mut args = compare_args(&extra);
        args.extend_from_slice(&files);
        let o = intertrack(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: `{err}` lacks `{want}`");
        assert!(o.stdout.is_empty(), "{extra:?}");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{extra:?} wrote"
        );
    }
    // Two outputs naming one file, or both on stdout.
    for (extra, want) in [
        (
            vec!["--variant", "paper", "--out", out, "--png", out],
            "--png",
        ),
        (
            vec!["--variant", "paper", "--out", "-", "--png", "-"],
            "standard output",
        ),
    ] {
        let o = intertrack(&compare_args(&extra));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(o.stdout.is_empty());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }
}

#[test]
fn an_existing_file_is_kept_when_the_command_fails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    std::fs::write(&out, b"keep me").unwrap();
    let o = intertrack(&compare_args(&[
        "--variant",
        "paper:rho=-1",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(&out).unwrap(), b"keep me");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// The CSV is written without touching the GPU: with no adapter at all, an
/// `--out`-only run succeeds and a `--png` run is exit 2 naming the missing
/// adapter, with nothing written.
#[test]
fn the_csv_needs_no_gpu() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let png = dir.path().join("o.png");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_intertrack"))
            .args(compare_args(&[&["--variant", "paper"], extra].concat()))
            .env("WGPU_BACKEND", "metal")
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    let o = run(&["--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .starts_with("variant,key,value,status,"));
    std::fs::remove_file(&out).unwrap();
    let o = run(&[
        "--out",
        out.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    if cfg!(target_vendor = "apple") {
        return;
    }
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no GPU adapter found"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

fn snapshots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

/// A comparison's plot with made-up numbers: a resource spanning three
/// decades (log x), six markers (two nearly on one spot, so their labels
/// must move), a swept curve and a curve with a gap.
fn pareto() -> ParetoInput {
    let series =
        |label: &str, points: Vec<[f64; 2]>, line: bool, color: Rgba, shape| ParetoSeries {
            label: label.into(),
            points,
            line,
            color,
            shape,
        };
    let duty: Vec<[f64; 2]> = (0..12)
        .map(|i| {
            let d = 0.05 + 0.9 * i as f64 / 11.0;
            [1000.0 * d, 0.02 + 0.05 * (1.0 - d).powi(2)]
        })
        .collect();
    let mut ts: Vec<[f64; 2]> = (0..8)
        .map(|i| {
            let t = 0.002 * 1.6f64.powi(i);
            [1.0 / t, 0.025 + 0.4 * t]
        })
        .collect();
    ts[3] = [f64::NAN, f64::NAN];
    ParetoInput {
        title: "iae against update_rate — paper, t_end = 20 s; digital at Ts = 0.001 s".into(),
        x: PlotAxis {
            label: "updates per second [1/s]".into(),
            lo: 2.0,
            hi: 2000.0,
            log: true,
        },
        y: PlotAxis {
            label: "IAE ∫|e|dt [m·s]".into(),
            lo: 0.0,
            hi: 0.1,
            log: false,
        },
        series: vec![
            series(
                "paper",
                vec![[700.0, 0.0231]],
                false,
                okabe_ito::BLUE,
                MarkerShape::Circle,
            ),
            series(
                "continuous",
                vec![[1000.0, 0.0201]],
                false,
                Rgba::rgb8(0x30, 0x30, 0x30),
                MarkerShape::Square,
            ),
            series(
                "intermittent-everywhere",
                vec![[690.0, 0.0236]],
                false,
                okabe_ito::VERMILLION,
                MarkerShape::Diamond,
            ),
            series(
                "event",
                vec![[40.0, 0.031]],
                false,
                okabe_ito::BLUISH_GREEN,
                MarkerShape::TriangleUp,
            ),
            series(
                "sampled",
                vec![[100.0, 0.029]],
                false,
                okabe_ito::ORANGE,
                MarkerShape::TriangleDown,
            ),
            series(
                "impulsive",
                vec![[10.0, 0.08]],
                false,
                okabe_ito::REDDISH_PURPLE,
                MarkerShape::Circle,
            ),
            series(
                "paper along duty = 0.05…0.95",
                duty,
                true,
                okabe_ito::BLUE,
                MarkerShape::Circle,
            ),
            series(
                "sampled along digital.sample_period = 0.002…0.054",
                ts,
                true,
                okabe_ito::ORANGE,
                MarkerShape::TriangleDown,
            ),
        ],
        notes: vec!["log scale: update_rate spans 3.0 decades (2 to 2000)".into()],
    }
}

#[test]
fn golden_pareto_plot() {
    let image = match render_pareto(&pareto(), [900, 700], false) {
        Ok(image) => image,
        Err(e @ RenderError::NoAdapter(_)) => {
            panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}")
        }
        Err(e) => panic!("{e}"),
    };
    assert_snapshot(snapshots(), "pareto_900x700", &image, Tolerance::default());
}

/// The default six leave out, with a warning, a law the scenario rules out
/// (the impulsive one under the GRITSbot's wheel limits); named, it is bad
/// input.
#[test]
fn the_default_variants_leave_out_a_law_the_scenario_rules_out() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("g.csv");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/gritsbot.toml"
    );
    let csv_arg = csv.to_str().unwrap();
    let o = intertrack(&[
        "compare",
        "-q",
        "--scenario",
        scenario,
        "--t-end",
        "4",
        "--out",
        csv_arg,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: variant `impulsive` left out") && err.contains("actuator limits"),
        "{err}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let labels: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(
        labels,
        [
            "paper",
            "continuous",
            "intermittent-everywhere",
            "event",
            "sampled"
        ]
    );
    std::fs::remove_file(&csv).unwrap();
    let o = intertrack(&[
        "compare",
        "-q",
        "--scenario",
        scenario,
        "--variant",
        "impulsive",
        "--out",
        csv_arg,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("variant `impulsive`"), "{}", stderr(&o));
    assert!(!csv.exists(), "nothing written");
}
