//! Simulation speed: one whole run of a scenario, and the CSV pipeline.
//!
//! `cargo bench --bench simulate`; criterion reports medians.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use intertrack::output;
use intertrack::scenario::Scenario;
use intertrack::sim::simulate;

fn load(name: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios")
        .join(name);
    match Scenario::load(&path, &sets) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_20s");
    for (label, file, sets) in [
        ("paper_as_stated", "paper.toml", &[][..]),
        ("paper_theta0_2_sliding", "sliding.toml", &[][..]),
        (
            "intermittent_far_start",
            "intermittent.toml",
            &["t_end=20"][..],
        ),
        ("aperiodic_random", "aperiodic.toml", &["t_end=20"][..]),
        (
            "stiff_width_1e-4",
            "intermittent.toml",
            &["t_end=20", "width=1e-4"][..],
        ),
    ] {
        let s = load(file, sets);
        group.bench_function(label, |b| {
            b.iter(|| simulate(black_box(&s.problem), black_box(&s.options)))
        });
    }
    group.finish();

    // The `intertrack simulate` pipeline over 200 s at dt = 0.01: simulation
    // plus CSV formatting of 20 001 rows (the process start and the write
    // are left to hyperfine, see the README).
    let s = load("sliding.toml", &["t_end=200", "sample_dt=0.01"]);
    c.bench_function("pipeline_200s_dt0.01_csv", |b| {
        b.iter(|| {
            let run = simulate(&s.problem, &s.options).expect("runs");
            black_box(output::csv(&run))
        })
    });
}

criterion_group!(benches, runs);
criterion_main!(benches);
