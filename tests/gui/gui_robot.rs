//! The app's Robot section under egui_kittest: the real sliders edit the
//! model's problem, the metrics follow, and the Monte Carlo band arrives
//! from the background without blocking an edit.

use crate::common::kittest::drag;
use std::time::{Duration, Instant};

use egui::accesskit::Role;
use egui::Vec2;
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use intertrack::montecarlo::{self, Config, Progress};
use intertrack::ui::model::Model;

fn gritsbot() -> Model {
    let mut model = Model::new(intertrack::scenario::Scenario::paper());
    model.load_shipped("gritsbot").expect("shipped preset");
    model
}

/// A tall window, so that the whole parameters panel is on screen.
fn harness(model: Model) -> Harness<'static, Model> {
    crate::common::kittest::panels_harness(model, 1280.0, 1600.0)
}

fn time_saturated(model: &Model) -> f64 {
    model.run.as_ref().expect("a run").metrics.time_saturated
}

#[test]
fn lowering_the_v_limit_edits_the_problem_and_saturates_longer() {
    let model = gritsbot();
    let before = time_saturated(&model);
    let v_before = model.problem().actuators.as_ref().and_then(|a| a.v_limit);
    assert_eq!(v_before, Some(0.2));
    let mut h = harness(model);
    h.run_steps(2);
    assert!(
        h.query_by_label("time saturated").is_some(),
        "a metrics row"
    );
    assert!(h
        .query_by_label_contains("ideal robot vs this robot")
        .is_some());
    let rect = h.get_by_role_and_label(Role::Slider, "v limit").rect();
    drag(
        &mut h,
        rect.center(),
        rect.center() - Vec2::new(0.3 * rect.width(), 0.0),
    );
    let model = h.state();
    let v_after = model
        .problem()
        .actuators
        .as_ref()
        .and_then(|a| a.v_limit)
        .expect("a v limit");
    assert!(v_after < 0.15, "the v limit should have dropped: {v_after}");
    let after = time_saturated(model);
    assert!(
        after > before + 0.5,
        "time saturated {before} s → {after} s: a lower limit bites longer"
    );
    let peak = model.run.as_ref().unwrap().metrics.peak_v;
    assert!(peak <= v_after + 1e-12, "executed peak |v| {peak} > limit");
}

#[test]
fn noise_on_draws_a_band_computed_in_the_background() {
    let mut model = gritsbot();
    model.robot.runs = 12;
    model.edit(|q| {
        if let Some(d) = &mut q.digital {
            d.noise_position = 0.005;
            d.noise_heading = 0.02;
        }
    });
    // The edit returned before the band: it is being computed elsewhere.
    assert!(
        model.robot.in_progress().is_some(),
        "the band is not background work"
    );
    let mut h = harness(model);
    let start = Instant::now();
    while h.state().robot.band.is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no band after 2 min"
        );
        std::thread::sleep(Duration::from_millis(20));
        h.step();
    }
    h.run_steps(2);
    assert!(h.query_by_label_contains("band of 12 runs").is_some());
    let model = h.state();
    assert!(model.robot.band_is_current(&model.scenario));
    // The band is the library's, for the same problem and seeds.
    let config = Config {
        runs: 12,
        base_seed: model.problem().digital.unwrap().seed,
        threads: 1,
    };
    let direct = montecarlo::run(
        model.problem(),
        &model.scenario.options,
        &config,
        &Progress::new(),
    )
    .unwrap()
    .unwrap();
    let band = model.robot.band.as_ref().unwrap();
    assert_eq!(band.bands, direct.bands);
    // A spread, not one run.
    let spread = band
        .bands
        .p95
        .iter()
        .zip(&band.bands.p5)
        .map(|(a, b)| a - b)
        .fold(0.0, f64::max);
    assert!(spread > 1e-4, "spread {spread}");
    // The faint trails of the world view: N in the first runs, each exactly
    // `simulate` with seed S + i, and not all the same run.
    assert_eq!(band.trails.len(), intertrack::ui::robot::TRAIL_RUNS);
    for (i, trail) in band.trails.iter().enumerate() {
        let p = model.problem().with_noise_seed(config.base_seed + i as u64);
        let run = intertrack::sim::simulate(&p, &model.scenario.options).unwrap();
        let n: Vec<[f64; 2]> = run.samples.iter().map(|s| s.n.to_array()).collect();
        assert_eq!(trail, &n, "trail {i}");
    }
    assert_ne!(band.trails[0], band.trails[1], "the noise differs per run");
}

#[test]
fn a_second_edit_replaces_the_band_of_the_first_and_zero_runs_turn_it_off() {
    let mut model = gritsbot();
    model.robot.runs = 6;
    for sigma in [0.004, 0.008] {
        model.edit(|q| {
            if let Some(d) = &mut q.digital {
                d.noise_position = sigma;
            }
        });
    }
    assert!(model.robot.wait(Duration::from_secs(120)), "no band");
    assert!(model.robot.band_is_current(&model.scenario));
    let config = Config {
        runs: 6,
        base_seed: 1,
        threads: 2,
    };
    let direct = montecarlo::run(
        model.problem(),
        &model.scenario.options,
        &config,
        &Progress::new(),
    )
    .unwrap()
    .unwrap();
    assert_eq!(model.robot.band.as_ref().unwrap().bands, direct.bands);
    model.robot.runs = 0;
    model.robot.update(&model.scenario);
    assert!(model.robot.band.is_none() && model.robot.in_progress().is_none());
}
