//! Simulation speed: one whole run of a scenario, and the CSV pipeline.
//!
//! `cargo bench --bench simulate`; criterion reports medians.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use intertrack::output::{self, CsvWriter};
use intertrack::scenario::Scenario;
use intertrack::sim::{simulate, simulate_into, SampleSink};

/// A shipped scenario (`assets/scenarios/NAME.toml`) with `--set` overrides.
fn load(name: &str, sets: &[&str]) -> Scenario {
    Scenario::shipped(name, sets).unwrap_or_else(|e| panic!("{e}"))
}

fn runs(c: &mut Criterion) {
    let mut group = c.benchmark_group("simulate_20s");
    for (label, file, sets) in [
        ("paper_as_stated", "paper", &[][..]),
        ("paper_theta0_2_sliding", "sliding", &[][..]),
        ("intermittent_far_start", "intermittent", &["t_end=20"][..]),
        ("aperiodic_random", "aperiodic", &["t_end=20"][..]),
        (
            "stiff_width_1e-4",
            "intermittent",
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
    // plus CSV formatting of 20 001 rows streamed to a writer (the process
    // start and the file are left to hyperfine, see the README).
    let s = load("sliding", &["t_end=200", "sample_dt=0.01"]);
    c.bench_function("pipeline_200s_dt0.01_csv", |b| {
        b.iter(|| {
            let mut csv = CsvWriter::new(std::io::sink());
            simulate_into(&s.problem, &s.options, &mut csv).expect("runs");
            black_box(csv.finish().expect("writes"))
        })
    });
    // The same on the formatter threads of `output::stream_csv`, as
    // `intertrack simulate` runs it (one core simulates, the others format).
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let formatters = cores.saturating_sub(1).max(1);
    c.bench_function("pipeline_200s_dt0.01_csv_threads", |b| {
        b.iter(|| {
            let mut out = std::io::sink();
            let (run, written) = output::stream_csv(&mut out, formatters, |sink| {
                simulate_into(&s.problem, &s.options, sink)
            });
            written.expect("writes");
            black_box(run.expect("runs"))
        })
    });
    // The simulation alone, no samples taken.
    c.bench_function("simulate_200s_no_samples", |b| {
        b.iter(|| simulate_into(&s.problem, &s.options, &mut intertrack::sim::NoSamples))
    });
    // The rows alone: 20 001 samples formatted (divide by 20 001 for a row).
    let run = simulate(&s.problem, &s.options).expect("runs");
    c.bench_function("csv_rows_20001", |b| {
        b.iter(|| {
            let mut csv = CsvWriter::new(std::io::sink());
            for sample in &run.samples {
                csv.accept(black_box(sample));
            }
            black_box(csv.finish().expect("writes"))
        })
    });
    c.bench_function("csv_rows_20001_threads", |b| {
        b.iter(|| {
            let mut out = std::io::sink();
            let ((), written) = output::stream_csv(&mut out, formatters, |sink| {
                run.samples
                    .iter()
                    .for_each(|sample| sink.accept(black_box(sample)));
            });
            written.expect("writes")
        })
    });
    c.bench_function("csv_in_memory_20001", |b| {
        b.iter(|| black_box(output::csv(black_box(&run))))
    });

    // The floor under the rows: the same 20 001 × 13 numbers through the
    // float formatter alone (shortest round-trip digits, nothing copied, no
    // commas, no rows). Divide by 20 001 for a row; no row can cost less.
    let numbers: Vec<f64> = run.samples.iter().flat_map(output::row_values).collect();
    c.bench_function("csv_floor_zmij_alone_20001", |b| {
        let mut fmt = zmij::Buffer::new();
        b.iter(|| formatted_len(black_box(&numbers), |v| fmt.format(v).len()))
    });
    // Ryū, the formatter before Żmij, for comparison.
    c.bench_function("csv_floor_ryu_alone_20001", |b| {
        let mut fmt = ryu::Buffer::new();
        b.iter(|| formatted_len(black_box(&numbers), |v| fmt.format(v).len()))
    });
}

/// The bytes of `numbers` formatted one by one by `format` (a zero as the
/// one byte `0`, as the CSV writes it).
fn formatted_len(numbers: &[f64], mut format: impl FnMut(f64) -> usize) -> usize {
    numbers
        .iter()
        .map(|&v| if v == 0.0 { 1 } else { format(v) })
        .sum()
}

criterion_group!(benches, runs);
criterion_main!(benches);
