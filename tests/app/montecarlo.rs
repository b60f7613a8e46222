//! `intertrack montecarlo` as a user meets it: the exact CSV header, bands
//! that are the percentiles of the single runs (recomputed here from
//! `simulate`), the same bytes on any thread count, and bad input.

use std::path::Path;
use std::process::Output;

use intertrack::scenario::Scenario;
use intertrack::sim::simulate;

use crate::common::cli::{intertrack, stderr};

const GRITS: &str = "assets/scenarios/gritsbot.toml";
const NOISE: [&str; 4] = [
    "--set",
    "digital.noise_position=0.005",
    "--set",
    "digital.noise_heading=0.02",
];

/// `montecarlo` of the GRITSbot preset with noise, `extra` appended.
fn montecarlo(extra: &[&str]) -> Output {
    let mut args = vec!["montecarlo", "--scenario", GRITS];
    args.extend_from_slice(&NOISE);
    args.extend_from_slice(extra);
    intertrack(&args)
}

fn rows(csv: &[u8]) -> (String, Vec<Vec<f64>>) {
    let text = String::from_utf8(csv.to_vec()).expect("utf-8");
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect())
        .collect();
    (header, rows)
}

/// The q-quantile by "linear interpolation between order statistics",
/// written from its definition: position q·(n − 1) in the sorted values.
fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.partial_cmp(b).expect("finite"));
    let pos = q * (v.len() - 1) as f64;
    let i = pos.floor() as usize;
    let j = (i + 1).min(v.len() - 1);
    v[i] * (1.0 - (pos - i as f64)) + v[j] * (pos - i as f64)
}

#[test]
fn the_header_is_exact_and_there_is_a_row_per_sample() {
    let o = montecarlo(&["--runs", "3", "--t-end", "1", "--out", "-", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = rows(&o.stdout);
    assert_eq!(header, "t,err_p5,err_p50,err_p95,err_max,inside_fraction");
    assert_eq!(rows.len(), 101);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 6);
        assert_eq!(r[0], i as f64 * 0.01, "row {i}: exact sample times");
        assert!(
            r[1] <= r[2] && r[2] <= r[3] && r[3] <= r[4],
            "row {i}: {r:?}"
        );
        assert!((0.0..=1.0).contains(&r[5]));
    }
}

#[test]
fn the_bands_are_the_percentiles_of_the_single_runs() {
    let (runs, seed) = (9u64, 7u64);
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("mc.json");
    let o = montecarlo(&[
        "--runs",
        "9",
        "--seed",
        "7",
        "--t-end",
        "4",
        "--out",
        "-",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, bands) = rows(&o.stdout);

    // Each run again, as `simulate` with digital.seed = S + i.
    let mut errors: Vec<Vec<f64>> = Vec::new();
    let mut inside: Vec<Vec<bool>> = Vec::new();
    let (mut settled, mut entries) = (0usize, Vec::new());
    for i in 0..runs {
        let sets = vec![
            "digital.noise_position=0.005".to_string(),
            "digital.noise_heading=0.02".to_string(),
            "t_end=4".to_string(),
            format!("digital.seed={}", seed + i),
        ];
        let s = Scenario::load(Path::new(GRITS), &sets).expect("scenario");
        let run = simulate(&s.problem, &s.options).expect("run");
        let rho = s.problem.controller.rho;
        errors.push(run.samples.iter().map(|x| x.e.length()).collect());
        // The preset's set is the box ρ·max(|ẽx|, |ẽy|) ≤ 1.
        inside.push(
            run.samples
                .iter()
                .map(|x| rho * x.e.x.abs().max(x.e.y.abs()) <= 1.0)
                .collect(),
        );
        settled += usize::from(run.metrics.settling_time.is_some());
        entries.extend(run.metrics.first_entry);
    }
    assert_eq!(bands.len(), errors[0].len());
    let mut spread = 0.0f64;
    for (k, row) in bands.iter().enumerate() {
        let column: Vec<f64> = errors.iter().map(|e| e[k]).collect();
        for (q, got) in [(0.05, row[1]), (0.5, row[2]), (0.95, row[3])] {
            let want = quantile(&column, q);
            assert!(
                (got - want).abs() <= 1e-15 * want.abs().max(1e-3),
                "t = {}: p{} = {got}, from the runs {want}",
                row[0],
                q * 100.0
            );
        }
        let max = column.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(row[4], max, "t = {}", row[0]);
        let frac = inside.iter().filter(|f| f[k]).count() as f64 / runs as f64;
        assert_eq!(row[5], frac, "t = {}", row[0]);
        spread = spread.max(row[3] - row[1]);
    }
    // The noise does spread the runs (otherwise this test proves little).
    assert!(spread > 1e-4, "the runs do not differ: spread {spread}");

    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(summary["runs"], 9);
    assert_eq!(summary["base_seed"], 7);
    assert_eq!(summary["settled"], settled as u64);
    assert_eq!(summary["entered"], entries.len() as u64);
    assert_eq!(summary["failures"].as_array().map(Vec::len), Some(0));
    let p50 = summary["first_entry_time"]["p50"].as_f64().unwrap();
    assert!((p50 - quantile(&entries, 0.5)).abs() < 1e-15);
}

#[test]
fn the_same_bytes_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let csv = dir.path().join(format!("mc{threads}.csv"));
        let json = dir.path().join(format!("mc{threads}.json"));
        let o = montecarlo(&[
            "--runs",
            "24",
            "--t-end",
            "3",
            "--threads",
            threads,
            "--out",
            csv.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        outputs.push((std::fs::read(&csv).unwrap(), std::fs::read(&json).unwrap()));
    }
    assert!(
        outputs[0].0 == outputs[1].0,
        "CSV differs with the thread count"
    );
    assert!(
        outputs[0].1 == outputs[1].1,
        "JSON differs with the thread count"
    );
    // And another seed gives other bands.
    let o = montecarlo(&["--runs", "24", "--t-end", "3", "--seed", "100", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout != outputs[0].0, "the seed changed nothing");
}

#[test]
fn bad_input_exits_2_naming_the_argument_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mc.csv");
    let json = dir.path().join("mc.json");
    let (o_s, j_s) = (out.to_str().unwrap(), json.to_str().unwrap());
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            [&NOISE[..], &["--scenario", GRITS, "--runs", "0"]].concat(),
            "--runs 0",
        ),
        (vec!["--runs", "3"], "[digital]"),
        (
            [
                &NOISE[..],
                &["--scenario", GRITS, "--runs", "3", "--threads", "0"],
            ]
            .concat(),
            "--threads 0",
        ),
        (
            [
                &NOISE[..],
                &[
                    "--scenario",
                    GRITS,
                    "--runs",
                    "3",
                    "--seed",
                    "9223372036854775807",
                ],
            ]
            .concat(),
            // S + N − 1 past the largest seed (a TOML integer).
            "--seed 9223372036854775807",
        ),
        (
            vec![
                "--scenario",
                GRITS,
                "--runs",
                "3",
                "--set",
                "digital.noise_heading=-1",
            ],
            "digital.noise_heading",
        ),
    ];
    for (args, names) in cases {
        let mut all = vec!["montecarlo"];
        all.extend(args.iter().copied());
        all.extend(["--out", o_s, "--json", j_s]);
        let o = intertrack(&all);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(
            err.contains(names),
            "{all:?}: `{err}` does not name {names}"
        );
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        assert!(!out.exists() && !json.exists(), "{all:?} wrote a file");
    }
}

#[test]
fn without_noise_every_run_is_the_single_run_and_a_note_says_so() {
    let o = intertrack(&[
        "montecarlo",
        "--scenario",
        GRITS,
        "--runs",
        "3",
        "--t-end",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("note: "), "{}", stderr(&o));
    let (_, bands) = rows(&o.stdout);
    let s = Scenario::load(Path::new(GRITS), &["t_end=2".into()]).unwrap();
    let run = simulate(&s.problem, &s.options).unwrap();
    for (row, sample) in bands.iter().zip(&run.samples) {
        let e = sample.e.length();
        assert_eq!([row[1], row[2], row[3], row[4]], [e, e, e, e]);
    }
}

/// A study that would take unreasonably long is refused before any run,
/// with the time estimate (before: 100 000 000 runs grew to 5 GB in a
/// minute, or aborted with "memory allocation of 11200000000 bytes failed"
/// and a backtrace; then they were refused for their memory, which a
/// streamed study no longer needs).
#[test]
fn a_study_too_long_to_run_is_refused_up_front_with_the_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mc.csv");
    let started = std::time::Instant::now();
    let o = montecarlo(&["--runs", "100000000", "--out", out.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(started.elapsed().as_secs() < 20, "not refused up front");
    // The preset: Ts = 0.033 s (607 periods in 20 s), h_max = 0.05 s.
    for says in [
        "--runs 100000000",
        "100000000 runs × 3008 steps (2001 samples + 607 control periods + 400 integration steps at h_max) = 3.01e11 steps ≈ 10 h of CPU",
        "more than the 1e11 steps allowed",
    ] {
        assert!(err.contains(says), "`{err}` does not say `{says}`");
    }
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!out.exists());
}

/// `--threads` far above the runs is capped (before: one thread each).
#[test]
fn threads_above_the_runs_are_capped_and_change_no_byte() {
    let one = montecarlo(&["--runs", "3", "--t-end", "1", "--threads", "1", "-q"]);
    let many = montecarlo(&["--runs", "3", "--t-end", "1", "--threads", "100000", "-q"]);
    assert!(
        one.status.success() && many.status.success(),
        "{}",
        stderr(&many)
    );
    assert!(
        one.stdout == many.stdout,
        "the thread count changed the bands"
    );
}
