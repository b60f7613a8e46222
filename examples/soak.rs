//! Soak test: many random parameter sets through validation and the
//! simulator; none may panic, produce a non-finite sample or (in continuous
//! time) hand on a crossing of Ωρ's boundary off it, and each is timed.
//! Not part of `cargo test`; run it in release:
//!
//! ```text
//! cargo run --release --example soak -- [CASES] [SEED]
//! cargo run --release --example soak -- CASES SEED --case N
//! ```
//!
//! With `--case N` it prints case N's `--set` arguments (one per line, as
//! `simulate --set` and a test's list take them) and stops: the runs do not
//! draw from the generator, so case N is the same set in both modes.
//!
//! With `SOAK_DIGEST=FILE` in the environment it also writes one line a
//! case to FILE (its outcome, or its steps, events and samples), so that two
//! builds can be compared case by case with `cmp`.
//!
//! Values are drawn log-uniformly over wide ranges inside what validation
//! accepts (gains 1e-3..1e3, |d| 1e-3..1e2, ρ 0.1..100, T 1e-3..10, …, and
//! in a third of the cases each: actuator limits, a disturbance, the
//! digital loop with Ts 1e-3..1 s, a delay up to 3·Ts and noise), so
//! some sets are refused by the limits (too stiff for the step budget) and
//! some fail in the integrator; both are counted, and the slowest cases are
//! listed with the `--set` arguments that reproduce them.

use std::time::{Duration, Instant};

use intertrack::scenario::{Scenario, PAPER_TOML};
use intertrack::sim::{simulate_into, Sample, SampleSink, Transition};

/// splitmix64: a small deterministic generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    fn log(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.next()).exp()
    }
    fn sign(&mut self) -> f64 {
        if self.next() < 0.5 {
            -1.0
        } else {
            1.0
        }
    }
    fn pick(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

fn random_sets(rng: &mut Rng) -> Vec<String> {
    let period = rng.log(1e-3, 10.0);
    let mut sets = vec![
        format!("k1={}", rng.log(1e-3, 1e3)),
        format!("k2={}", rng.log(1e-3, 1e3)),
        format!("rho={}", rng.log(0.1, 100.0)),
        format!("d={}", rng.sign() * rng.log(1e-3, 1e2)),
        format!("x0={}", rng.range(-10.0, 10.0)),
        format!("y0={}", rng.range(-10.0, 10.0)),
        format!("theta0={}", rng.range(-10.0, 10.0)),
        format!("t_end={}", rng.log(0.1, 50.0)),
        format!("sample_dt={}", rng.log(1e-3, 1.0)),
        format!("set={}", ["box", "disc"][rng.pick(2)]),
        format!(
            "controller={}",
            ["intermittent", "intermittent", "continuous"][rng.pick(3)]
        ),
        format!("period={period}"),
    ];
    match rng.pick(3) {
        0 => sets.push(format!("width={}", period * rng.range(1e-4, 0.9999))),
        1 => {
            let widths: Vec<String> = (0..1 + rng.pick(5))
                .map(|_| format!("{}", period * rng.range(1e-4, 0.9999)))
                .collect();
            sets.push("schedule=list".into());
            sets.push(format!("schedule.widths=[{}]", widths.join(",")));
        }
        _ => {
            let a = period * rng.range(1e-4, 0.9999);
            let b = period * rng.range(1e-4, 0.9999);
            sets.push("schedule=random".into());
            sets.push(format!("schedule.width_min={}", a.min(b)));
            sets.push(format!("schedule.width_max={}", a.max(b)));
            sets.push(format!("seed={}", rng.pick(1000)));
        }
    }
    match rng.pick(4) {
        0 => {}
        1 => sets.extend([
            "reference=circle".to_string(),
            format!("reference.radius={}", rng.log(1e-2, 10.0)),
            format!("reference.rate={}", rng.sign() * rng.log(1e-3, 10.0)),
            format!(
                "reference.center=[{},{}]",
                rng.range(-5.0, 5.0),
                rng.range(-5.0, 5.0)
            ),
        ]),
        2 => sets.extend([
            "reference=line".to_string(),
            format!(
                "reference.velocity=[{},{}]",
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0)
            ),
        ]),
        _ => sets.extend([
            "reference=figure-eight".to_string(),
            format!("reference.half_width={}", rng.log(1e-2, 10.0)),
            format!("reference.height={}", rng.log(1e-2, 10.0)),
            format!("reference.rate={}", rng.sign() * rng.log(1e-3, 10.0)),
        ]),
    }
    // The real-robot layer, each part in a third of the cases: actuator
    // limits (either saturation rule, wheel limits, gains), a drift and a
    // turn disturbance, and the digital loop (sample period, delay, noise).
    if rng.pick(3) == 0 {
        sets.extend([
            format!("actuators.v_limit={}", rng.log(1e-2, 10.0)),
            format!("actuators.omega_limit={}", rng.log(1e-2, 100.0)),
            format!("actuators.saturation={}", ["clip", "scale"][rng.pick(2)]),
            format!("actuators.v_gain={}", rng.range(0.5, 1.5)),
            format!("actuators.omega_gain={}", rng.range(0.5, 1.5)),
        ]);
        if rng.pick(2) == 0 {
            sets.extend([
                format!("actuators.wheel_radius={}", rng.log(1e-2, 0.5)),
                format!("actuators.track={}", rng.log(5e-2, 1.0)),
                format!("actuators.wheel_limit={}", rng.log(1.0, 100.0)),
            ]);
        }
    }
    if rng.pick(3) == 0 {
        sets.extend([
            format!("disturbance.vx={}", rng.range(-0.5, 0.5)),
            format!("disturbance.vy={}", rng.range(-0.5, 0.5)),
            format!("disturbance.omega={}", rng.range(-1.0, 1.0)),
            format!("disturbance.vx_amp={}", rng.range(0.0, 0.5)),
            format!("disturbance.vy_amp={}", rng.range(0.0, 0.5)),
            format!("disturbance.frequency={}", rng.log(1e-2, 10.0)),
        ]);
    }
    if rng.pick(3) == 0 {
        let ts = rng.log(1e-3, 1.0);
        sets.extend([
            format!("digital.sample_period={ts}"),
            format!("digital.delay={}", ts * rng.range(0.0, 3.0)),
            format!("digital.noise_position={}", rng.log(1e-5, 0.1)),
            format!("digital.noise_heading={}", rng.log(1e-5, 0.3)),
            format!("digital.seed={}", rng.pick(1000)),
        ]);
    }
    sets
}

/// How far from the boundary (|g|) a crossing may lie: a located crossing
/// lies within rounding of it, about 1e-13 at these rates (more where the
/// error moves fast and t is large); a missed one is caught a step late, far
/// off it.
const OFF_BOUNDARY: f64 = 1e-9;

/// The largest |g(ẽ)| at a crossing between inside and outside, in a
/// continuous-time run (a digital run's modes change at its commands).
fn worst_crossing(scenario: &Scenario, transitions: &[Transition]) -> f64 {
    if scenario.problem.digital.is_some() {
        return 0.0;
    }
    let (rho, set) = (
        scenario.problem.controller.rho,
        scenario.problem.controller.set,
    );
    transitions
        .iter()
        .filter(|tr| tr.crosses_boundary())
        .map(|tr| set.g(rho, tr.e).abs())
        .fold(0.0, f64::max)
}

/// Counts samples and the first non-finite one.
#[derive(Default)]
struct Finite {
    samples: u64,
    bad: Option<f64>,
}

impl SampleSink for Finite {
    fn accept(&mut self, s: &Sample) {
        self.samples += 1;
        let values = intertrack::output::row_values(s);
        if self.bad.is_none() && values.iter().any(|v| !v.is_finite()) {
            self.bad = Some(s.t);
        }
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let cases: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let seed: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    let mut rng = Rng(seed);
    if let Some(flag) = args.next() {
        let only = (flag == "--case")
            .then(|| args.next().and_then(|a| a.parse::<usize>().ok()))
            .flatten();
        let Some(only) = only.filter(|&n| n < cases) else {
            eprintln!("soak: expected `--case N` with N < CASES ({cases}), got `{flag}`");
            std::process::exit(2);
        };
        for _ in 0..only {
            random_sets(&mut rng);
        }
        for set in random_sets(&mut rng) {
            println!("{set}");
        }
        return;
    }
    let (mut ran, mut refused, mut failed, mut broken) = (0, 0, 0, 0);
    // SOAK_DIGEST=FILE: one line a case (its outcome, steps and events), to
    // compare two builds case by case with `cmp`.
    let digest_path = std::env::var_os("SOAK_DIGEST");
    let mut digest = String::new();
    let mut slowest: Vec<(Duration, u64, Vec<String>)> = Vec::new();
    let start = Instant::now();
    for case in 0..cases {
        let sets = random_sets(&mut rng);
        let t0 = Instant::now();
        let outcome = std::panic::catch_unwind(|| {
            let scenario = match Scenario::from_toml_str(PAPER_TOML, "soak", &sets) {
                Ok(s) => s,
                Err(e) => return Err(format!("refused: {e}")),
            };
            let mut sink = Finite::default();
            match simulate_into(&scenario.problem, &scenario.options, &mut sink) {
                Ok(run) => {
                    let off = worst_crossing(&scenario, &run.transitions);
                    Ok((run.stats.accepted, run.stats.events, sink, off))
                }
                Err(e) => Err(format!("failed: {e}")),
            }
        });
        let took = t0.elapsed();
        match outcome {
            Err(_) => {
                digest.push_str(&format!("case {case}: panic\n"));
                broken += 1;
                println!("case {case}: PANIC with --set {}", sets.join(" --set "));
            }
            Ok(Err(why)) if why.starts_with("refused") => {
                digest.push_str(&format!("case {case}: refused\n"));
                refused += 1;
            }
            Ok(Err(why)) => {
                digest.push_str(&format!("case {case}: {why}\n"));
                failed += 1;
                println!("case {case}: {why}\n  --set {}", sets.join(" --set "));
            }
            Ok(Ok((steps, events, sink, off))) => {
                digest.push_str(&format!(
                    "case {case}: {steps} steps, {events} events, {} samples\n",
                    sink.samples
                ));
                ran += 1;
                if off > OFF_BOUNDARY {
                    broken += 1;
                    println!(
                        "case {case}: a crossing {off:e} off the boundary (g) with --set {}",
                        sets.join(" --set ")
                    );
                }
                if let Some(t) = sink.bad {
                    broken += 1;
                    println!(
                        "case {case}: NON-FINITE sample at t = {t} with --set {}",
                        sets.join(" --set ")
                    );
                }
                slowest.push((took, steps, sets));
                slowest.sort_by_key(|b| std::cmp::Reverse(b.0));
                slowest.truncate(5);
            }
        }
    }
    println!(
        "{cases} cases (seed {seed}) in {:.1} s: {ran} ran, {refused} refused by validation, {failed} failed in the integrator, {broken} panicked, non-finite or off the boundary",
        start.elapsed().as_secs_f64()
    );
    for (took, steps, sets) in &slowest {
        println!(
            "slow: {:.3} s, {steps} steps: --set {}",
            took.as_secs_f64(),
            sets.join(" --set ")
        );
    }
    if let Some(path) = digest_path {
        if let Err(e) = std::fs::write(&path, digest) {
            eprintln!("soak: cannot write {}: {e}", path.to_string_lossy());
            std::process::exit(2);
        }
    }
    if broken > 0 {
        std::process::exit(1);
    }
}
