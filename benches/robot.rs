//! The real-robot layer's speed: a digital run of the GRITSbot preset, and
//! continuous-time saturation against the ideal robot.
//!
//! `cargo bench --bench robot`; criterion reports medians.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use intertrack::scenario::Scenario;
use intertrack::sim::{simulate, simulate_into, NoSamples};

/// A shipped scenario (`assets/scenarios/NAME.toml`) with `--set` overrides.
fn load(name: &str, sets: &[&str]) -> Scenario {
    Scenario::shipped(name, sets).unwrap_or_else(|e| panic!("{e}"))
}

const GRITS_LIMITS: [&str; 5] = [
    "v_limit=0.2",
    "omega_limit=3.6363636363636362",
    "wheel_limit=12.5",
    "actuators.wheel_radius=0.016",
    "actuators.track=0.105",
];

fn runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("robot_20s");
    // The preset as shipped: 20 s, 607 commands, 2001 samples.
    let grits = load("gritsbot", &[]);
    group.bench_function("gritsbot_digital", |b| {
        b.iter(|| simulate(black_box(&grits.problem), black_box(&grits.options)))
    });
    // What a Monte Carlo run needs: the summary only.
    group.bench_function("gritsbot_digital_no_samples", |b| {
        b.iter(|| {
            simulate_into(
                black_box(&grits.problem),
                black_box(&grits.options),
                &mut NoSamples,
            )
        })
    });
    let noisy = load(
        "gritsbot",
        &[
            "delay=0.01",
            "digital.noise_position=0.002",
            "digital.noise_heading=0.01",
        ],
    );
    group.bench_function("gritsbot_digital_noise_delay", |b| {
        b.iter(|| simulate(black_box(&noisy.problem), black_box(&noisy.options)))
    });
    // Continuous time: the ideal robot and the same with the GRITSbot's
    // limits (saturation events located).
    let ideal = load("sliding", &[]);
    group.bench_function("continuous_ideal", |b| {
        b.iter(|| simulate(black_box(&ideal.problem), black_box(&ideal.options)))
    });
    let limited = load("sliding", &GRITS_LIMITS);
    group.bench_function("continuous_saturated", |b| {
        b.iter(|| simulate(black_box(&limited.problem), black_box(&limited.options)))
    });
    group.finish();
}

criterion_group!(benches, runs);
criterion_main!(benches);
