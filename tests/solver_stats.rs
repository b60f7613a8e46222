//! The continuous-time integrator's step budget and counters.

use intertrack::scenario::{Scenario, PAPER_TOML};
use intertrack::sim::{simulate, SimError};

fn paper(sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scenario::from_toml_str(PAPER_TOML, "paper", &sets).unwrap()
}

/// `max_steps` counts accepted and rejected steps together, and a run that
/// needs more stops with `TooManySteps` partway.
#[test]
fn the_step_budget_stops_a_run_partway() {
    let mut s = paper(&["theta0=2"]);
    let full = simulate(&s.problem, &s.options).unwrap();
    let used = full.stats.accepted + full.stats.rejected;
    assert!(used > 40, "{used} steps");
    s.options.max_steps = used / 2;
    match simulate(&s.problem, &s.options) {
        Err(SimError::TooManySteps { max, t }) => {
            assert_eq!(max, used / 2);
            assert!(t > 0.0 && t < s.options.t_end, "stopped at {t}");
        }
        other => panic!("{other:?}"),
    }
    s.options.max_steps = used;
    assert!(simulate(&s.problem, &s.options).is_ok());
}

/// A stiff start makes the step-size controller reject steps, and they are
/// counted (each costs its evaluations too).
#[test]
fn rejected_steps_are_counted() {
    let s = paper(&["t_end=2", "k1=1e4"]);
    let run = simulate(&s.problem, &s.options).unwrap();
    assert!(run.stats.rejected > 0, "{:?}", run.stats);
    assert!(
        run.stats.evaluations >= 6 * (run.stats.accepted + run.stats.rejected),
        "{:?}",
        run.stats
    );
}
