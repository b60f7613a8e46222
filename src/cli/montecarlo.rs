//! `intertrack montecarlo`: many runs of a digital controller over its
//! measurement noise, reduced to percentile bands of the true |ẽ|.

use std::time::Instant;

use clap::Args;

use super::{check_outputs, load, with_progress_bar, Failure, ScenarioArgs};
use crate::montecarlo::table::{bands_csv, summary_json};
use crate::montecarlo::{self, Config, MonteCarlo, MonteCarloError, Percentiles, Progress};
use crate::output::{self, Destination};

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    intertrack montecarlo --scenario assets/scenarios/gritsbot.toml --set digital.noise_position=0.005 --runs 1000 --out bands.csv\n  \
    intertrack montecarlo --scenario assets/scenarios/gritsbot.toml --set digital.noise_heading=0.02 --runs 200 --json summary.json --out -\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 the study could not finish.")]
pub(super) struct MonteCarloArgs {
    #[command(flatten)]
    pub(super) scenario: ScenarioArgs,
    /// Number of runs N ≥ 1; run i uses the noise seed S + i. The exact
    /// percentiles keep |ẽ| of every run at every sample, N × (8 × samples
    /// plus 24) bytes, up to 512 MiB (33 487 runs of 2 001 samples); a
    /// larger study streams (memory independent of N, the runs run twice).
    /// More than 10¹¹ steps (N × (samples + control periods + t_end/h_max))
    /// is refused before any run.
    #[arg(long, value_name = "N")]
    pub(super) runs: usize,
    /// Base noise seed S, an integer in 0..=9223372036854775807 with
    /// S + N − 1 in that range too (default: the scenario's digital.seed).
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = parse_seed)]
    pub(super) seed: Option<u64>,
    /// Output sample step in seconds (same as --set sample_dt=SECONDS).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub(super) sample_dt: Option<String>,
    /// Where to write the bands' CSV: a file (written atomically) or - for stdout.
    #[arg(long, value_name = "FILE.csv|-", default_value = "-")]
    pub(super) out: Destination,
    /// Write the summary as JSON to FILE (or - for stdout) instead of text to stderr.
    #[arg(long, value_name = "FILE|-")]
    pub(super) json: Option<Destination>,
    /// Worker threads (default: one per core), capped at the number of runs
    /// and of cores: more would not help. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub(super) threads: Option<usize>,
    /// No progress bar, no note and no summary.
    #[arg(long, short)]
    pub(super) quiet: bool,
}

/// `--seed S`: a seed in the range of `digital.seed` (see
/// [`MAX_SEED`](crate::scenario::MAX_SEED)).
fn parse_seed(text: &str) -> Result<u64, String> {
    text.trim()
        .parse::<u64>()
        .ok()
        .filter(|&s| s <= crate::scenario::MAX_SEED)
        .ok_or_else(|| {
            format!(
                "must be a non-negative integer, at most {} (the range of digital.seed)",
                crate::scenario::MAX_SEED
            )
        })
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

pub(super) fn run_montecarlo(args: &MonteCarloArgs) -> Result<(), Failure> {
    // Every argument is checked before any run.
    if args.runs == 0 {
        return Err(input(MonteCarloError::NoRuns));
    }
    if args.threads == Some(0) {
        return Err(input(anyhow::anyhow!(
            "--threads 0: must be ≥ 1 (leave it out for one per core)"
        )));
    }
    let scenario = load(&args.scenario, &[("sample_dt", &args.sample_dt)])?;
    let problem = &scenario.problem;
    let Some(digital) = problem.digital else {
        return Err(input(MonteCarloError::NotDigital));
    };
    let config = Config {
        runs: args.runs,
        base_seed: args.seed.unwrap_or(digital.seed),
        threads: args.threads.unwrap_or(0),
    };
    montecarlo::check(problem, &scenario.options, &config).map_err(input)?;
    let outputs = [("--out", Some(&args.out)), ("--json", args.json.as_ref())];
    output::one_stdout(&outputs)?;
    check_outputs(&outputs, &args.scenario)?;
    if !montecarlo::has_noise(problem) && !args.quiet {
        eprintln!(
            "note: digital.noise_position = digital.noise_heading = 0: every run is the same run (the bands collapse onto it)"
        );
    }

    let started = Instant::now();
    let progress = Progress::new();
    let budget = montecarlo::MEMORY_BUDGET;
    let result = with_progress_bar(
        &progress,
        montecarlo::simulations(&scenario.options, &config, budget),
        args.quiet,
        ("Monte Carlo", "runs"),
        || montecarlo::run_with_budget(problem, &scenario.options, &config, &progress, budget),
    )?;
    let mc = match result {
        Ok(Some(mc)) => mc,
        Ok(None) => return Err(Failure::Run(anyhow::anyhow!("the study was cancelled"))),
        Err(e) => return Err(Failure::Run(e.into())),
    };
    let elapsed = started.elapsed().as_secs_f64();

    // Both outputs complete before either is renamed into place.
    let mut outputs = output::Outputs::default();
    outputs.write(&args.out, &bands_csv(&mc.bands))?;
    if let Some(json) = &args.json {
        let text =
            serde_json::to_string_pretty(&summary_json(&mc)).map_err(|e| Failure::Run(e.into()))?;
        outputs.write(json, text.as_bytes())?;
    }
    outputs.commit()?;
    for f in mc.summary.failures.iter().take(5) {
        eprintln!(
            "warning: run {} (seed {}) failed: {}",
            f.run, f.seed, f.reason
        );
    }
    if args.json.is_none() && !args.quiet {
        eprint!("{}", summary_text(&mc, elapsed));
    }
    Ok(())
}

fn summary_text(mc: &MonteCarlo, elapsed: f64) -> String {
    let s = &mc.summary;
    let p = |p: Option<Percentiles>, unit: &str| {
        p.map_or_else(
            || "none".to_string(),
            |p| format!("{:.4} / {:.4} / {:.4}{unit}", p.p5, p.p50, p.p95),
        )
    };
    format!(
        "{} runs (seeds {}..={}) in {:.3} s: {} finished, {} entered the set, {} settled, {} failed\n  \
         first entry p5/p50/p95: {}\n  settling time p5/p50/p95: {}\n  saturated fraction p5/p50/p95: {}\n",
        s.runs,
        s.base_seed,
        s.base_seed + (s.runs as u64 - 1),
        elapsed,
        s.finished,
        s.entered,
        s.settled,
        s.failed,
        p(s.first_entry, " s"),
        p(s.settling_time, " s"),
        p(s.saturated_fraction, ""),
    ) + &mc.streamed.map_or_else(String::new, |st| {
        format!(
            "  bands by {} passes over the runs (runs × samples too large to hold: {}; kept at most {})\n",
            st.passes,
            montecarlo::human_bytes(st.in_memory_bytes),
            montecarlo::human_bytes(st.retained_bytes),
        )
    })
}
