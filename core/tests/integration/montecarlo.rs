//! The streamed Monte Carlo study (over the memory budget) on real runs:
//! the same bits as the in-memory one, on one thread and two.

use intertrack_core::montecarlo::{self, table, Config, Progress};
use intertrack_core::scenario::Scenario;

#[test]
fn the_streamed_bands_of_real_runs_are_the_in_memory_bands_to_the_byte() {
    let sets = [
        "digital.noise_position=0.005".to_string(),
        "digital.noise_heading=0.02".to_string(),
        "t_end=2".to_string(),
    ];
    let path = crate::repo().join("assets/scenarios/gritsbot.toml");
    let s = Scenario::load(&path, &sets).expect("scenario");
    let mut outputs = Vec::new();
    for (threads, budget) in [(1, u64::MAX), (1, 0), (2, 0)] {
        let config = Config {
            runs: 300,
            base_seed: 11,
            threads,
        };
        let mc =
            montecarlo::run_with_budget(&s.problem, &s.options, &config, &Progress::new(), budget)
                .expect("study")
                .expect("not cancelled");
        assert_eq!(mc.streamed.is_some(), budget == 0, "budget {budget}");
        if let Some(st) = mc.streamed {
            assert_eq!(st.passes, 2, "the default bins take two passes");
        }
        outputs.push((
            table::bands_csv(&mc.bands),
            table::summary_json(&mc).to_string(),
        ));
    }
    assert!(outputs[0].0 == outputs[1].0, "the streamed CSV differs");
    assert!(outputs[0].0 == outputs[2].0, "the CSV differs on 2 threads");
    assert_eq!(outputs[0].1, outputs[1].1);
    assert_eq!(outputs[0].1, outputs[2].1);
}
