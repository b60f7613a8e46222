//! Scenario input with bounds: a list schedule of millions of widths and a
//! file of any size are refused with one line naming the key or the file,
//! the length and the bound, before they are parsed whole (before: 8
//! million widths took 1.67 GB and 8 s, then ran).

use std::fmt::Write;

use crate::common::cli::{intertrack, stderr};

fn list_scenario(widths: usize) -> String {
    let mut list = String::with_capacity(widths * 6);
    for k in 0..widths {
        if k > 0 {
            list.push(',');
        }
        list.push_str("0.05");
    }
    let mut text = String::new();
    let _ = write!(
        text,
        "[robot]\nd = 0.2\nx0 = 0.0\ny0 = 0.0\ntheta0 = 2.0\n\n[reference]\nkind = \"paper\"\n\n\
         [controller]\nkind = \"intermittent\"\nk1 = 0.2\nk2 = 1.0\nrho = 9.8\nset = \"box\"\n\n\
         [schedule]\nkind = \"list\"\nperiod = 0.1\nwidths = [{list}]\n\n[simulation]\nt_end = 1.0\nsample_dt = 0.01\n"
    );
    text
}

#[test]
fn a_list_of_more_widths_than_the_bound_is_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("list.toml");
    let out = dir.path().join("out.csv");
    // At the bound: runs.
    std::fs::write(&path, list_scenario(10_000)).unwrap();
    let p = path.to_str().unwrap();
    let o = intertrack(&["simulate", "--scenario", p, "--out", "/dev/null"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // One past it: refused.
    std::fs::write(&path, list_scenario(10_001)).unwrap();
    for cmd in ["simulate", "check"] {
        let mut a = vec![cmd, "--scenario", p];
        if cmd == "simulate" {
            a.extend(["--out", out.to_str().unwrap()]);
        }
        let o = intertrack(&a);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
        for says in [
            "schedule.widths",
            "a list of 10001 widths",
            "at most 10000 widths",
        ] {
            assert!(err.contains(says), "{cmd}: `{err}` does not say `{says}`");
        }
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn a_scenario_file_over_1_mib_is_refused_before_it_is_parsed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    // 8 million widths: 40 MB.
    std::fs::write(&path, list_scenario(8_000_000)).unwrap();
    let p = path.to_str().unwrap();
    for (cmd, file) in [("simulate", p), ("sweep", p), ("simulate", "/dev/zero")] {
        let mut a = vec![cmd, "--scenario", file, "--out", "-"];
        if cmd == "sweep" {
            a.extend(["--x", "k1=0.1:0.2:2"]);
        }
        let started = std::time::Instant::now();
        let o = intertrack(&a);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {err}");
        assert!(err.contains(file), "{err}");
        assert!(err.contains("more than 1048576 bytes (1 MiB)"), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(o.stdout.is_empty());
        assert!(started.elapsed().as_secs() < 20, "{a:?}: read whole");
    }
}
