//! The impulsive schedule on the command line: bad combinations are refused
//! with exit 2, one line naming the key, the value and the rule, and nothing
//! written; a good one runs.

use crate::common::cli::{intertrack, stderr};

/// `simulate` with `sets` writing its CSV to a fresh file in a temporary
/// folder: (exit code, stderr, whether the file exists).
fn simulate(sets: &[&str]) -> (Option<i32>, String, bool) {
    let dir = match tempfile::tempdir() {
        Ok(d) => d,
        Err(e) => panic!("{e}"),
    };
    let out = dir.path().join("run.csv");
    let out_arg = out.to_string_lossy().into_owned();
    let mut args = vec!["simulate", "--out", out_arg.as_str(), "-q"];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = intertrack(&args);
    (o.status.code(), stderr(&o), out.exists())
}

#[test]
fn bad_impulsive_input_exits_2_naming_the_key_and_writes_nothing() {
    for (sets, needles) in [
        (
            &["schedule.kind=impulsive", "schedule.width=0.05"][..],
            &[
                "schedule.width",
                "(given)",
                "does not apply to schedule kind `impulsive`",
            ][..],
        ),
        (
            &["schedule.kind=impulsive", "digital.sample_period=0.03"],
            &[
                "schedule.period = 0.1",
                "integer multiple of digital.sample_period (= 0.03)",
            ],
        ),
        (
            &["schedule.kind=impulsive", "v_limit=0.5"],
            &["schedule.kind", "actuator limits"],
        ),
    ] {
        let (code, err, written) = simulate(sets);
        assert_eq!(code, Some(2), "{sets:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{sets:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{sets:?}: {err:?} lacks {n:?}");
        }
        assert!(!written, "{sets:?}: a CSV was written");
    }
}

#[test]
fn an_impulsive_run_writes_its_csv() {
    for sets in [
        &["schedule.kind=impulsive", "theta0=2", "t_end=2"][..],
        &[
            "schedule.kind=impulsive",
            "theta0=2",
            "t_end=2",
            "digital.sample_period=0.02",
        ],
    ] {
        let (code, err, written) = simulate(sets);
        assert_eq!(code, Some(0), "{sets:?}: {err}");
        assert!(written, "{sets:?}");
    }
}

/// The shipped impulsive scenario checks, and the report names the kind
/// instead of a width of 0.
#[test]
fn the_report_names_the_impulsive_limit() {
    let o = intertrack(&["check", "--scenario", "assets/scenarios/impulsive.toml"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("T = 0.1, widths Δ → 0 (impulsive), set = box"),
        "{out}"
    );
}
