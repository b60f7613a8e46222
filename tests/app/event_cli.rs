//! `simulate` with event-triggered control (issue 21 §2): Zeno settings are
//! refused with exit 2 and one line naming the key, nothing written; a valid
//! event-triggered run succeeds.

use crate::common::cli::{intertrack, stderr};

#[test]
fn zeno_event_settings_are_refused_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let csv = csv.to_str().unwrap();
    let zeno = [
        "simulate",
        "--set",
        "digital.trigger=event",
        "--set",
        "digital.trigger_sigma=0",
        "--set",
        "digital.trigger_epsilon=0",
        "--out",
        csv,
        "-q",
    ];
    let o = intertrack(&zeno);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    for needle in ["digital.trigger_epsilon", "Zeno", "min_interval"] {
        assert!(err.contains(needle), "{err:?} should mention {needle:?}");
    }
    assert!(o.stdout.is_empty());
    assert!(!dir.path().join("run.csv").exists(), "a CSV was written");
    // With a least interval between updates the same rule runs.
    let mut gapped = zeno.to_vec();
    gapped.splice(7..7, ["--set", "digital.min_interval=0.01"]);
    let o = intertrack(&gapped);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(dir.path().join("run.csv").exists());
}
