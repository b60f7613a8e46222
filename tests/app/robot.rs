//! The real-robot layer (issue 9) seen from the binary and the app: a bad
//! limit on the command line, the presets in the app's model. (The rest of
//! the real-robot tests use only the core: core/tests/integration/robot.rs.)

use std::process::Command;

use intertrack::scenario::Scenario;

#[test]
fn cli_rejects_a_bad_limit_with_exit_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args([
            "simulate",
            "--set",
            "v_limit=-0.2",
            "--out",
            out.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("actuators.v_limit") && err.contains("-0.2"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn the_app_lists_and_runs_the_presets() {
    let mut model = intertrack::ui::Model::new(Scenario::paper());
    for name in ["gritsbot", "turtlebot3"] {
        model.load_shipped(name).unwrap();
        assert_eq!(model.scenario.name, name);
        assert!(model.scenario.problem.digital.is_some());
        let run = model.run.as_ref().expect("the preset runs in the app");
        assert!(run.metrics.time_saturated > 0.0);
    }
}
