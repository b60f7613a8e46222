//! Interleaved timing of the real-robot runs against the ideal robot, robust
//! to a busy machine: each round runs every case once, and the minimum and
//! median over the rounds are reported.
//!
//! `cargo run --release --example robot_timing [ROUNDS]`

use std::time::Instant;

use intertrack::scenario::Scenario;
use intertrack::sim::{simulate, simulate_into, NoSamples};

/// A shipped scenario (`assets/scenarios/NAME.toml`) with `--set` overrides.
fn load(name: &str, sets: &[&str]) -> Scenario {
    Scenario::shipped(name, sets).unwrap_or_else(|e| panic!("{e}"))
}

fn main() {
    let rounds: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2000);
    let limits = [
        "v_limit=0.2",
        "omega_limit=3.6363636363636362",
        "wheel_limit=12.5",
        "actuators.wheel_radius=0.016",
        "actuators.track=0.105",
    ];
    let cases: Vec<(&str, Scenario, bool)> = vec![
        (
            "continuous, ideal (sliding.toml)",
            load("sliding", &[]),
            true,
        ),
        (
            "continuous, GRITSbot limits",
            load("sliding", &limits),
            true,
        ),
        ("gritsbot.toml, samples", load("gritsbot", &[]), true),
        ("gritsbot.toml, no samples", load("gritsbot", &[]), false),
        (
            "gritsbot.toml + delay + noise, samples",
            load(
                "gritsbot",
                &[
                    "delay=0.01",
                    "digital.noise_position=0.002",
                    "digital.noise_heading=0.01",
                ],
            ),
            true,
        ),
    ];
    let mut times = vec![Vec::with_capacity(rounds); cases.len()];
    for _ in 0..rounds {
        for (i, (_, s, samples)) in cases.iter().enumerate() {
            let start = Instant::now();
            let ok = if *samples {
                simulate(&s.problem, &s.options).is_ok()
            } else {
                simulate_into(&s.problem, &s.options, &mut NoSamples).is_ok()
            };
            times[i].push(start.elapsed().as_secs_f64());
            assert!(ok);
        }
    }
    for ((label, _, _), t) in cases.iter().zip(&mut times) {
        t.sort_by(f64::total_cmp);
        println!(
            "{label:42} min {:8.1} µs   median {:8.1} µs",
            t[0] * 1e6,
            t[t.len() / 2] * 1e6
        );
    }
}
