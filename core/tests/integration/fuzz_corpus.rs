//! Replays the fuzzer's corpus (`fuzz/corpus/`, found by `cargo +nightly
//! fuzz run`; see fuzz/README.md) through the same functions the fuzz
//! targets call: no input panics; each is accepted (and then round-trips
//! through `to_toml`) or rejected with a `ScenarioError`.

use intertrack_core::scenario;

#[path = "../../../fuzz/src/inputs.rs"]
mod inputs;

fn replay(target: &str, run: fn(&[u8])) {
    let dir = crate::repo().join("fuzz/corpus").join(target);
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).expect("the corpus is committed") {
        let path = entry.expect("a directory entry").path();
        if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        {
            continue;
        }
        let data = std::fs::read(&path).expect("a corpus file");
        let outcome = std::panic::catch_unwind(|| run(&data));
        assert!(
            outcome.is_ok(),
            "{} panicked on {:?}",
            path.display(),
            String::from_utf8_lossy(&data)
        );
        count += 1;
    }
    assert!(count >= 5, "{}: only {count} inputs", dir.display());
}

#[test]
fn scenario_toml_corpus() {
    replay("scenario_toml", inputs::run_toml);
}

#[test]
fn set_args_corpus() {
    replay("set_args", inputs::run_sets);
}

/// The replay can fail: an accepted scenario is checked, a rejected one is a
/// `ScenarioError` naming what is wrong.
#[test]
fn the_checks_bite() {
    let paper = inputs::toml_case(scenario::PAPER_TOML.as_bytes());
    assert!(matches!(paper, Some(Ok(_))));
    let bad = inputs::set_case(b"k1=1e9");
    let message = bad.expect_err("too stiff").to_string();
    assert!(message.contains("controller.k1"), "{message}");
    assert!(inputs::toml_case(&[0xff, 0xfe]).is_none(), "not UTF-8");
}
