//! The parameter atlas as a user meets it: cells equal single runs bit for
//! bit, no byte depends on the thread count or on sharding, bad input exits
//! 2 and writes nothing.

use std::path::Path;

use intertrack::atlas::{self, Axis, CellSummary, Progress, Status, Sweep};
use intertrack::scenario::{Scenario, Template, PAPER_TOML};
use intertrack::sim::simulate;

use crate::common::cli::{intertrack, stderr};

const BASE: &[&str] = &["--set", "theta0=2", "--t-end", "6", "-q"];

fn sweep_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["sweep"];
    a.extend_from_slice(BASE);
    a.extend_from_slice(extra);
    a
}

#[test]
fn every_cell_equals_its_single_run_bit_for_bit() {
    let base =
        Template::parse(PAPER_TOML, "paper", &["theta0=2".into(), "t_end=6".into()]).unwrap();
    let x = Axis::parse("--x", "period=0.05:0.6:4", false).unwrap();
    let y = Axis::parse("--y", "duty=0.3:0.9:3", false).unwrap();
    let sweep = Sweep::new(base, x, Some(y)).unwrap();
    let all: Vec<usize> = (0..sweep.cell_count()).collect();
    let cells = atlas::run_cells(&sweep, &all, 2, &Progress::new())
        .unwrap()
        .unwrap();
    for (i, cell) in cells.iter().enumerate() {
        // The single run, built the way a user would type it.
        let (t, duty) = (sweep.values(i).0, sweep.values(i).1.unwrap());
        let sets = vec![
            "theta0=2".to_string(),
            "t_end=6".to_string(),
            format!("period={t:?}"),
            format!("width={:?}", duty * t),
        ];
        let s = Scenario::from_toml_str(PAPER_TOML, "paper", &sets).unwrap();
        let run = simulate(&s.problem, &s.options).unwrap();
        let want = CellSummary::of(&run, s.options.t_end);
        let got = cell.summary.clone().unwrap();
        assert_eq!(got, want, "cell {i}");
        // PartialEq on f64 is not bitwise: check the bits of every float too.
        let bits = |c: &CellSummary| {
            [
                c.first_entry_time.unwrap_or(-1.0),
                c.settling_time.unwrap_or(-1.0),
                c.active_fraction,
                c.effort_l2,
                c.effort_l1,
                c.peak_v,
                c.peak_omega,
                c.time_sliding,
                c.worst_ratio.unwrap_or(-1.0),
                c.update_rate.unwrap_or(-1.0),
                c.iae,
                c.ise,
                c.final_error,
            ]
            .map(f64::to_bits)
        };
        assert_eq!(bits(&got), bits(&want), "cell {i}");
    }
}

#[test]
fn a_csv_row_carries_exactly_what_simulate_json_reports() {
    let o = intertrack(&sweep_args(&["--x", "rho=4:16:3", "--out", "-"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("rho,status,first_entry_time,settling_time,active_fraction,effort_l2,effort_l1,peak_v,peak_omega,switches,time_sliding,worst_ratio,holds_printed,holds_proof,updates,update_rate,iae,ise,final_error")
    );
    let dir = tempfile::tempdir().unwrap();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let json_path = dir.path().join("s.json");
        let json = json_path.to_str().unwrap();
        let rho = format!("rho={}", f[0]);
        let o = intertrack(&[
            "simulate",
            "--set",
            "theta0=2",
            "--t-end",
            "6",
            "--set",
            &rho,
            "--out",
            "/dev/null",
            "--json",
            json,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(&json_path).unwrap()).unwrap();
        let m = &v["metrics"];
        let num = |s: &str| -> Option<f64> { (!s.is_empty()).then(|| s.parse().unwrap()) };
        let pairs = [
            (f[2], &m["first_entry_time"]),
            (f[3], &m["settling_time"]),
            (f[4], &m["active_fraction"]),
            (f[5], &m["effort_l2"]),
            (f[6], &m["effort_l1"]),
            (f[7], &m["peak_v"]),
            (f[8], &m["peak_omega"]),
            (f[9], &m["switches"]),
            (f[10], &m["time_sliding"]),
            (f[11], &v["contraction"]["worst_ratio"]),
        ];
        for (csv, json) in pairs {
            assert_eq!(
                num(csv).map(f64::to_bits),
                json.as_f64().map(f64::to_bits),
                "{line}: {csv} vs {json}"
            );
        }
        // serde_json (without `float_roundtrip`) may parse a number 1 ulp
        // off: the keys added after `holds_proof` are read from the text,
        // each once in the summary, by Rust's correctly rounded parse.
        let text = std::fs::read_to_string(&json_path).unwrap();
        let raw = |key: &str| -> Option<f64> {
            let pattern = format!("\"{key}\": ");
            let [_, rest] = text.split(&pattern).collect::<Vec<_>>()[..] else {
                panic!("{key} is not once in {text}");
            };
            let token = rest.split([',', '\n']).next().unwrap().trim();
            (token != "null").then(|| token.parse().unwrap())
        };
        let appended = ["updates", "update_rate", "iae", "ise", "final_error"];
        for (k, key) in appended.iter().enumerate() {
            assert_eq!(
                num(f[14 + k]).map(f64::to_bits),
                raw(key).map(f64::to_bits),
                "{line}: {key}"
            );
        }
        assert_eq!(f[12], v["theorem"]["printed"]["holds"].to_string());
        assert_eq!(f[13], v["theorem"]["proof"]["holds"].to_string());
        let status = if !f[3].is_empty() {
            "settled"
        } else if !f[2].is_empty() {
            "entered"
        } else {
            "outside"
        };
        assert_eq!(f[1], status);
    }
}

#[test]
fn thread_count_and_sharding_change_no_byte() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let axes = ["--x", "period=0.05:0.5:7", "--y", "duty=0.2:0.9:5"];
    let run = |extra: &[&str]| {
        let mut a: Vec<&str> = axes.to_vec();
        a.extend_from_slice(extra);
        let o = intertrack(&sweep_args(&a));
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let (one, two) = (p("one.csv"), p("two.csv"));
    run(&["--threads", "1", "--out", &one]);
    run(&["--threads", "2", "--out", &two]);
    let whole = std::fs::read(&one).unwrap();
    assert_eq!(whole, std::fs::read(&two).unwrap());
    assert_eq!(String::from_utf8_lossy(&whole).lines().count(), 1 + 35);

    let parts: Vec<String> = (1..=3).map(|i| p(&format!("part{i}.csv"))).collect();
    for (i, part) in parts.iter().enumerate() {
        let shard = format!("{}/3", i + 1);
        run(&["--shard", &shard, "--threads", "1", "--out", part]);
    }
    let merged = p("merged.csv");
    // Any order.
    let o = intertrack(&[
        "sweep", "merge", &parts[2], &parts[0], &parts[1], "--out", &merged,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&merged).unwrap(),
        whole,
        "merge = unsharded bytes"
    );

    // Missing, repeated and mismatched parts: exit 2, nothing written.
    let bad = p("bad.csv");
    for args in [
        vec![parts[0].as_str(), parts[1].as_str()],
        vec![
            parts[0].as_str(),
            parts[1].as_str(),
            parts[1].as_str(),
            parts[2].as_str(),
        ],
    ] {
        let mut a = vec!["sweep", "merge"];
        a.extend(args);
        a.extend(["--out", bad.as_str()]);
        let o = intertrack(&a);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(!Path::new(&bad).exists());
    }
    // A part of another sweep (other t_end).
    let other = p("other.csv");
    let o = intertrack(&[
        "sweep",
        "--set",
        "theta0=2",
        "--t-end",
        "5",
        "-q",
        "--x",
        "period=0.05:0.5:7",
        "--y",
        "duty=0.2:0.9:5",
        "--shard",
        "2/3",
        "--out",
        &other,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = intertrack(&[
        "sweep", "merge", &parts[0], &other, &parts[2], "--out", &bad,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another sweep"), "{}", stderr(&o));
    assert!(!Path::new(&bad).exists());
    // A truncated part.
    let text = std::fs::read_to_string(&parts[1]).unwrap();
    let cut = p("cut.csv");
    let keep: Vec<&str> = text.lines().take(4).collect();
    std::fs::write(&cut, keep.join("\n") + "\n").unwrap();
    let o = intertrack(&["sweep", "merge", &parts[0], &cut, &parts[2], "--out", &bad]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!Path::new(&bad).exists());
}

#[test]
fn bad_input_exits_2_names_the_rule_and_clobbers_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.csv");
    std::fs::write(&out, "precious\n").unwrap();
    let out_s = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--x", "nope=0:1:3"], "unknown key `nope`"),
        (&["--x", "period=a:1:3"], "LO `a` is not a finite number"),
        (&["--x", "period=0.2:0.1:3"], "must be < HI"),
        (&["--x", "period=0.1:0.2:1"], "2..=4096"),
        (&["--x", "period=0.1:0.2:5000"], "2..=4096"),
        (
            &["--x", "period=0.1:0.2:2000", "--y", "rho=1:10:1000"],
            "at most 1000000",
        ),
        (&["--x", "period=0:0.2:3", "--log-x"], "LO > 0"),
        (&["--x", "period=0.1:0.2:3", "--shard", "0/2"], "1 ≤ I ≤ N"),
        (&["--x", "period=0.1:0.2:3", "--shard", "2"], "expected I/N"),
        (
            &["--x", "period=0.1:0.2:3", "--metric", "speed"],
            "unknown metric",
        ),
        (&["--x", "name=0:1:3"], "not a numeric key"),
        (
            &["--x", "period=0.1:0.2:3", "--y", "schedule.period=1:2:3"],
            "same key",
        ),
        (&["--y", "period=0.1:0.2:3"], "--x KEY=LO:HI:N is required"),
    ];
    for (args, rule) in cases {
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--out", out_s]);
        let o = intertrack(&sweep_args(&a));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(rule), "{args:?}: {}", stderr(&o));
        assert_eq!(
            stderr(&o).lines().count(),
            1,
            "{args:?}: one line: {}",
            stderr(&o)
        );
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "precious\n",
            "{args:?}"
        );
    }
}

#[test]
fn invalid_and_failed_cells_keep_their_rows() {
    // duty = 1 makes Δ = T: invalid; the row is kept with empty metrics.
    let o = intertrack(&sweep_args(&["--x", "duty=0.5:1:3", "--out", "-"]));
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 3);
    assert!(
        rows[2].starts_with("1.0,invalid,,,,,,,,,,,,"),
        "{}",
        rows[2]
    );
    assert!(!rows[0].contains("invalid"));
    // The rule is reported once on stderr (without -q too).
    let mut a: Vec<&str> = vec!["sweep", "--set", "theta0=2", "--t-end", "6"];
    a.extend(["--x", "duty=0.5:1:3", "--out", "/dev/null"]);
    let o = intertrack(&a);
    let err = stderr(&o);
    assert!(err.contains("1 cell(s) invalid"), "{err}");
    assert!(err.contains("0 < width < period"), "{err}");
}

/// A cell too stiff for the step budget is refused at once, as `--set`
/// refuses it, with the key and the time scale: it does not grind through
/// its whole step budget to fail (10⁷ steps, ≈ 11 s a cell in release
/// before). The cells beside it run.
#[test]
fn stiff_cells_are_refused_at_once_naming_the_key_and_the_time_scale() {
    // A budget of 10⁶ steps, so that a regression fails in seconds.
    let sets = ["t_end=6".to_string(), "simulation.max_steps=1000000".into()];
    let base = Template::parse(PAPER_TOML, "paper", &sets).unwrap();
    let x = Axis::parse("--x", "k1=0.2:1e9:2", false).unwrap();
    let sweep = Sweep::new(base, x, None).unwrap();
    let cells = atlas::run_cells(&sweep, &[0, 1], 1, &Progress::new())
        .unwrap()
        .unwrap();
    assert_ne!(cells[0].status, Status::Invalid, "{:?}", cells[0].reason);
    assert_eq!(cells[1].status, Status::Invalid);
    let reason = cells[1].reason.as_deref().unwrap_or_default();
    for needle in [
        "controller.k1",
        "too stiff",
        "time scale 1e-9 s",
        "max_steps",
    ] {
        assert!(reason.contains(needle), "{needle}: {reason}");
    }
    // The same refusal as a single run's.
    let single = Scenario::from_toml_str(
        PAPER_TOML,
        "paper",
        &[&sets[..], &["k1=1e9".into()]].concat(),
    );
    match single {
        Ok(_) => panic!("k1 = 1e9 was accepted"),
        Err(e) => assert_eq!(e.to_string(), reason),
    }
}

#[test]
fn statuses_cover_outside_and_settled() {
    // A tiny horizon never reaches the set from θ0 = 2 at T = 2 s;
    // a long one settles.
    let base = Template::parse(
        PAPER_TOML,
        "paper",
        &["theta0=2".into(), "t_end=0.05".into()],
    )
    .unwrap();
    let x = Axis::parse("--x", "period=0.1:2:2", false).unwrap();
    let sweep = Sweep::new(base, x, None).unwrap();
    let cells = atlas::run_cells(&sweep, &[0, 1], 1, &Progress::new())
        .unwrap()
        .unwrap();
    assert!(
        cells.iter().all(|c| c.status == Status::Outside),
        "{cells:?}"
    );
    let base =
        Template::parse(PAPER_TOML, "paper", &["theta0=2".into(), "t_end=60".into()]).unwrap();
    let x = Axis::parse("--x", "period=0.08:0.1:2", false).unwrap();
    let sweep = Sweep::new(base, x, None).unwrap();
    let cells = atlas::run_cells(&sweep, &[0, 1], 1, &Progress::new())
        .unwrap()
        .unwrap();
    assert!(
        cells.iter().all(|c| c.status == Status::Settled),
        "{cells:?}"
    );
}

#[test]
fn the_boundary_of_3_3_sits_where_the_condition_changes() {
    // T × ρ: 2ρ v_max T = min(k1, |d|k2) = 0.2 with v_max = 0.1 → ρT = 1.
    let base = Template::parse(PAPER_TOML, "paper", &[]).unwrap();
    let x = Axis::parse("--x", "period=0.02:0.5:8", false).unwrap();
    let y = Axis::parse("--y", "rho=2:40:8", true).unwrap();
    let sweep = Sweep::new(base, x, Some(y)).unwrap();
    let b = atlas::boundary(&sweep, 65);
    assert!(b.proof.holds_somewhere && b.proof.fails_somewhere);
    assert!(!b.proof.lines.is_empty());
    for line in &b.proof.lines {
        for p in line {
            // Linear interpolation on a 65² grid of a hyperbola: within 1 %.
            assert!((p[0] * p[1] - 1.0).abs() < 0.01, "{p:?}");
        }
    }
    // k1 = |d|k2: both readings coincide.
    assert_eq!(b.printed.lines.len(), b.proof.lines.len());
    // T × duty: the duty does not enter (3.3), the boundary is T = 1/ρ.
    let base = Template::parse(PAPER_TOML, "paper", &[]).unwrap();
    let x = Axis::parse("--x", "period=0.05:0.15:5", false).unwrap();
    let y = Axis::parse("--y", "duty=0.2:0.9:4", false).unwrap();
    let b = atlas::boundary(&Sweep::new(base, x, Some(y)).unwrap(), 41);
    let t_star = 1.0 / 9.8;
    assert!(b
        .proof
        .lines
        .iter()
        .flatten()
        .all(|p| (p[0] - t_star).abs() < 1e-9));
}

#[test]
fn the_heatmap_of_a_real_atlas_looks_as_it_did() {
    use intertrack::render::snapshot::{assert_snapshot, Tolerance};
    // T × ρ (log) of the paper's example from θ0 = 2: the first entry into
    // Ωρ, with both readings of (3.3) (they coincide: k1 = |d|k2), the base
    // point, and invalid cells where T ≤ Δ.
    let base =
        Template::parse(PAPER_TOML, "paper", &["theta0=2".into(), "t_end=10".into()]).unwrap();
    let x = Axis::parse("--x", "period=0.04:0.6:14", false).unwrap();
    let y = Axis::parse("--y", "rho=2:40:10", true).unwrap();
    let sweep = Sweep::new(base, x, Some(y)).unwrap();
    let all: Vec<usize> = (0..sweep.cell_count()).collect();
    let cells = atlas::run_cells(&sweep, &all, 0, &Progress::new())
        .unwrap()
        .unwrap();
    assert!(cells.iter().any(|c| c.status == Status::Invalid));
    let input =
        intertrack::headless::atlas::heatmap_input(&sweep, &cells, atlas::Metric::FirstEntryTime);
    assert_eq!(input.curves.len(), 2, "proof (solid) and printed (dashed)");
    assert!(!input.curves[0].dashed && input.curves[1].dashed);
    let image = match intertrack::render::render_heatmap(&input, [800, 600], false) {
        Ok(image) => image,
        Err(e) => panic!("needs a GPU adapter (CI installs lavapipe): {e}"),
    };
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    assert_snapshot(
        dir,
        "atlas_paper_period_rho_800x600",
        &image,
        Tolerance::default(),
    );
}

/// A log axis whose HI/LO overflows (1e10/1e-300, or 1/subnormal) is
/// spaced in log space: every value finite and in order (before, the middle
/// cell was `inf` and invalid).
#[test]
fn log_axes_whose_ratio_overflows_give_finite_cells_in_order() {
    for spec in ["k1=1e-300:1e10:3", "k1=4.9e-324:1:3"] {
        let o = intertrack(&sweep_args(&["--x", spec, "--log-x", "--out", "-"]));
        assert!(o.status.success(), "{spec}: {}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        let xs: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(xs.len(), 3, "{spec}");
        assert!(
            xs.iter().all(|x| x.is_finite() && *x > 0.0),
            "{spec}: {xs:?}"
        );
        assert!(xs[0] < xs[1] && xs[1] < xs[2], "{spec}: {xs:?}");
        // The middle is the geometric mean of the ends.
        let mean = ((xs[0].ln() + xs[2].ln()) / 2.0).exp();
        assert!((xs[1] / mean - 1.0).abs() < 1e-12, "{spec}: {xs:?}");
        let middle = text.lines().nth(2).unwrap();
        assert!(!middle.contains("invalid"), "{spec}: {middle}");
    }
}

/// A sweep with no valid cell has nothing to map: exit 2 naming the first
/// cell and its reason, nothing written. A shard whose cells are all
/// invalid is fine while another cell of its sweep is valid.
#[test]
fn a_sweep_whose_every_cell_is_invalid_exits_2_naming_the_first_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.csv");
    std::fs::write(&out, "precious\n").unwrap();
    let out_s = out.to_str().unwrap();
    let cases: &[(&[&str], &str, &str)] = &[
        (
            &["--x", "k1=-5:-1:3"],
            "k1=-5",
            "controller.k1 = -5: must be > 0",
        ),
        (
            &[
                "--scenario",
                "assets/scenarios/aperiodic.toml",
                "--x",
                "width=0.01:0.02:3",
            ],
            "width=0.01",
            "schedule.width",
        ),
        (
            &["--x", "k1=-5:-1:3", "--shard", "2/3"],
            "k1=-5",
            "controller.k1 = -5: must be > 0",
        ),
    ];
    for (args, first, reason) in cases {
        let mut a: Vec<&str> = args.to_vec();
        a.extend(["--out", out_s]);
        let o = intertrack(&sweep_args(&a));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("every one of the 3 cells is invalid"),
            "{args:?}: {err}"
        );
        assert!(
            err.contains(&format!("the first, {first}:")),
            "{args:?}: {err}"
        );
        assert!(err.contains(reason), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "precious\n",
            "{args:?}"
        );
    }
    // duty = 1 is invalid, 0.5 and 0.75 are not: the third shard (cell 2
    // only) is all invalid, but its sweep is not.
    let part = dir.path().join("part3.csv");
    let o = intertrack(&sweep_args(&[
        "--x",
        "duty=0.5:1:3",
        "--shard",
        "3/3",
        "--out",
        part.to_str().unwrap(),
    ]));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&part).unwrap().contains("invalid"));
}

/// `--threads` above the cells or the cores is capped (the results never
/// depend on it): 100 000 asked for 3 cells gives at most 3, at once, and
/// the same bytes as one thread (before: 100 000 threads started, still
/// running after 60 s).
#[test]
fn threads_are_capped_at_the_cells_and_the_cores() {
    let dir = tempfile::tempdir().unwrap();
    let (one, many) = (dir.path().join("one.csv"), dir.path().join("many.csv"));
    let run = |threads: &str, out: &Path| {
        let o = intertrack(&[
            "sweep",
            "--set",
            "theta0=2",
            "--t-end",
            "2",
            "--x",
            "period=0.05:0.5:3",
            "--threads",
            threads,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        stderr(&o)
    };
    run("1", &one);
    let err = run("100000", &many);
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&many).unwrap());
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let summary = err.lines().find(|l| l.starts_with("swept ")).unwrap_or("");
    let threads: usize = summary
        .split(" thread")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(usize::MAX);
    assert_eq!(threads, 3.min(cores), "{summary}");
}

/// Three parts of a sweep with settled, entered and invalid cells.
fn three_parts(dir: &Path) -> (Vec<String>, Vec<u8>) {
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let axes = ["--x", "period=0.05:0.5:4", "--y", "duty=0.4:1:3"];
    let run = |extra: &[&str]| {
        let mut a = vec!["sweep", "--set", "theta0=2", "--t-end", "12", "-q"];
        a.extend_from_slice(&axes);
        a.extend_from_slice(extra);
        let o = intertrack(&a);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let whole = p("whole.csv");
    run(&["--out", &whole]);
    let parts: Vec<String> = (1..=3).map(|i| p(&format!("part{i}.csv"))).collect();
    for (i, part) in parts.iter().enumerate() {
        run(&["--shard", &format!("{}/3", i + 1), "--out", part]);
    }
    (parts, std::fs::read(&whole).unwrap())
}

/// Replaces field `k` of the first row of `text` (after the description
/// line and the header) whose status is `status`.
fn edit_row(text: &str, status: &str, k: usize, value: &str) -> String {
    let mut done = false;
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(j, l)| {
            let mut f: Vec<&str> = l.split(',').collect();
            if j >= 2 && !done && f.get(2) == Some(&status) {
                done = true;
                f[k] = value;
            }
            f.join(",")
        })
        .collect();
    assert!(done, "no `{status}` row in {text}");
    lines.join("\n") + "\n"
}

/// Each part carries a checksum of its rows: a hand-edited row is refused
/// naming the part (and the row, where the row itself breaks a rule);
/// messages say what differs; a trailing blank line is not a row; a part
/// without a checksum (an older intertrack's) is refused with what to do.
#[test]
fn merge_refuses_edited_rows_and_says_what_differs() {
    let dir = tempfile::tempdir().unwrap();
    let (parts, whole) = three_parts(dir.path());
    let merged = dir.path().join("merged.csv");
    let merge = |middle: &str| {
        let o = intertrack(&[
            "sweep",
            "merge",
            &parts[0],
            middle,
            &parts[2],
            "--out",
            merged.to_str().unwrap(),
        ]);
        (o.status.code(), stderr(&o))
    };
    let text = std::fs::read_to_string(&parts[1]).unwrap();
    assert!(text.lines().next().unwrap().contains("\"rows_fnv1a64\":\""));

    // A trailing newline or blank line is not a row.
    let blank = dir.path().join("blank.csv");
    std::fs::write(&blank, format!("{text}\n\n")).unwrap();
    let (code, err) = merge(blank.to_str().unwrap());
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(std::fs::read(&merged).unwrap(), whole);
    std::fs::remove_file(&merged).unwrap();

    // Field 0: x, 1: y, 2: status, 3: first_entry_time, 4: settling_time,
    // 5: active_fraction.
    let status_of = |t: &str| {
        t.lines()
            .skip(2)
            .filter_map(|l| l.split(',').nth(2).map(str::to_string))
            .collect::<Vec<_>>()
    };
    let statuses = status_of(&text);
    let live = if statuses.iter().any(|s| s == "settled") {
        "settled"
    } else {
        "entered"
    };
    let edits: Vec<(String, &str)> = vec![
        // A plausible number: only the checksum can tell.
        (
            edit_row(&text, live, 5, "0.5"),
            "do not match their checksum",
        ),
        (
            edit_row(&text, live, 5, "-7"),
            "active_fraction = -7 must be in [0, 1]",
        ),
        (
            edit_row(&text, live, 5, "1e999"),
            "`1e999` is not a finite number",
        ),
        (
            edit_row(&text, "entered", 2, "outside"),
            "status `outside` does not agree with its metrics",
        ),
        (
            edit_row(&text, live, 5, "0.50"),
            "is not as `sweep` writes it",
        ),
        // Field 17: iae, after the verdicts of (3.3) and updates, update_rate.
        (edit_row(&text, live, 17, "-1"), "iae = -1 must be ≥ 0"),
    ];
    for (k, (edited, says)) in edits.iter().enumerate() {
        let path = dir.path().join(format!("edit{k}.csv"));
        std::fs::write(&path, edited).unwrap();
        let (code, err) = merge(path.to_str().unwrap());
        assert_eq!(code, Some(2), "{says}: {err}");
        assert!(err.contains(&format!("part {}", path.display())), "{err}");
        assert!(err.contains(says), "`{err}` does not say `{says}`");
        assert!(!merged.exists(), "{says}: wrote the merge");
    }

    // An edited description line says what differs.
    let first = text.lines().next().unwrap();
    let total = first
        .split("\"total\":")
        .nth(1)
        .and_then(|s| s.split(',').next())
        .unwrap();
    let edited = text.replacen(&format!("\"total\":{total}"), "\"total\":99", 1);
    let path = dir.path().join("total.csv");
    std::fs::write(&path, edited).unwrap();
    let (code, err) = merge(path.to_str().unwrap());
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "says its sweep has 99 cells, {} says {total}",
            parts[0]
        )),
        "{err}"
    );

    // A part without a checksum: written before there was one.
    let old = first.replacen(
        &format!(
            ",\"rows_fnv1a64\":\"{}\"",
            first
                .split("\"rows_fnv1a64\":\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap()
        ),
        "",
        1,
    );
    assert!(!old.contains("rows_fnv1a64"), "{old}");
    let path = dir.path().join("old.csv");
    std::fs::write(&path, text.replacen(first, &old, 1)).unwrap();
    let (code, err) = merge(path.to_str().unwrap());
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("has no row checksum") && err.contains("--shard 2/3"),
        "{err}"
    );
    assert!(!merged.exists());
}

/// A file that is no part is refused after its first line, not read
/// whole: `/dev/zero` (before: read until memory ran out).
#[test]
fn merge_refuses_a_file_that_is_no_part_without_reading_it_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("merged.csv");
    let started = std::time::Instant::now();
    let o = intertrack(&[
        "sweep",
        "merge",
        "/dev/zero",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("part /dev/zero: does not start with"), "{err}");
    assert!(started.elapsed().as_secs() < 20);
    assert!(!out.exists());
}
