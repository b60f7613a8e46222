//! How fuzz inputs become scenario inputs, and what must hold for each.
//!
//! Shared, through `#[path]`, by the fuzz targets (`fuzz/fuzz_targets/`) and
//! the corpus replay test (`core/tests/integration/fuzz_corpus.rs`): the
//! parent module must have the crate's `scenario` module in scope.

use super::scenario::{Scenario, ScenarioError, PAPER_TOML};

/// At most this many `--set` arguments per input.
pub const MAX_SETS: usize = 16;

/// A scenario file's text: the input as UTF-8 (None when it is not).
pub fn toml_case(data: &[u8]) -> Option<Result<Scenario, ScenarioError>> {
    let text = std::str::from_utf8(data).ok()?;
    Some(Scenario::from_toml_str(text, "fuzz", &[]))
}

/// `--set` arguments, one a line (lossy UTF-8), applied to the paper's example.
pub fn set_case(data: &[u8]) -> Result<Scenario, ScenarioError> {
    let text = String::from_utf8_lossy(data);
    let sets: Vec<String> = text
        .split('\n')
        .take(MAX_SETS)
        .map(str::to_string)
        .collect();
    Scenario::from_toml_str(PAPER_TOML, "fuzz", &sets)
}

/// What an accepted scenario must satisfy: it writes itself back as TOML
/// that loads to the same scenario.
pub fn check_accepted(scenario: &Scenario) {
    let text = scenario.to_toml();
    match Scenario::from_toml_str(&text, "round-trip", &[]) {
        Ok(back) => assert_eq!(&back, scenario, "round trip changed it:\n{text}"),
        Err(e) => panic!("an accepted scenario does not load back: {e}\n{text}"),
    }
}

/// One input of the TOML target: no panic; accepted ones round-trip.
pub fn run_toml(data: &[u8]) {
    if let Some(Ok(s)) = toml_case(data) {
        check_accepted(&s);
    }
}

/// One input of the `--set` target: no panic; accepted ones round-trip.
pub fn run_sets(data: &[u8]) {
    if let Ok(s) = set_case(data) {
        check_accepted(&s);
    }
}
