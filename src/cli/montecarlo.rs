//! `intertrack montecarlo`: many runs of a digital controller over its
//! measurement noise, reduced to percentile bands of the true |ẽ|.

use std::time::Instant;

use clap::Args;

use super::{check_outputs, load, with_progress_bar, Failure, ScenarioArgs};
use crate::montecarlo::{self, Bands, Config, MonteCarlo, MonteCarloError, Percentiles, Progress};
use crate::output::{self, Destination};

/// The CSV header, exactly.
pub const MONTECARLO_HEADER: &str = "t,err_p5,err_p50,err_p95,err_max,inside_fraction";

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    intertrack montecarlo --scenario assets/scenarios/gritsbot.toml --set digital.noise_position=0.005 --runs 1000 --out bands.csv\n  \
    intertrack montecarlo --scenario assets/scenarios/gritsbot.toml --set digital.noise_heading=0.02 --runs 200 --json summary.json --out -\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 the study could not finish.")]
pub(super) struct MonteCarloArgs {
    #[command(flatten)]
    pub(super) scenario: ScenarioArgs,
    /// Number of runs N ≥ 1; run i uses the noise seed S + i.
    #[arg(long, value_name = "N")]
    pub(super) runs: usize,
    /// Base noise seed S (default: the scenario's digital.seed).
    #[arg(long, value_name = "S")]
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
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub(super) threads: Option<usize>,
    /// No progress bar, no note and no summary.
    #[arg(long, short)]
    pub(super) quiet: bool,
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
    montecarlo::check(problem, &config).map_err(input)?;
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
    let result = with_progress_bar(
        &progress,
        config.runs,
        args.quiet,
        ("Monte Carlo", "runs"),
        || montecarlo::run(problem, &scenario.options, &config, &progress),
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

/// The bands as CSV: [`MONTECARLO_HEADER`], then one row per sample time.
pub fn bands_csv(b: &Bands) -> Vec<u8> {
    let mut buf = Vec::with_capacity(64 + b.t.len() * 120);
    buf.extend_from_slice(MONTECARLO_HEADER.as_bytes());
    buf.push(b'\n');
    let mut fmt = ryu::Buffer::new();
    for i in 0..b.t.len() {
        let row = [
            b.t[i],
            b.p5[i],
            b.p50[i],
            b.p95[i],
            b.max[i],
            b.inside_fraction[i],
        ];
        for (k, v) in row.into_iter().enumerate() {
            if k > 0 {
                buf.push(b',');
            }
            output::push_f64(&mut buf, v, &mut fmt);
        }
        buf.push(b'\n');
    }
    buf
}

fn percentiles_json(p: Option<Percentiles>) -> serde_json::Value {
    p.map_or(
        serde_json::Value::Null,
        |p| serde_json::json!({ "p5": p.p5, "p50": p.p50, "p95": p.p95 }),
    )
}

/// The summary as JSON.
pub fn summary_json(mc: &MonteCarlo) -> serde_json::Value {
    let s = &mc.summary;
    serde_json::json!({
        "runs": s.runs,
        "base_seed": s.base_seed,
        "finished": s.finished,
        "entered": s.entered,
        "settled": s.settled,
        "first_entry_time": percentiles_json(s.first_entry),
        "settling_time": percentiles_json(s.settling_time),
        "saturated_fraction": percentiles_json(s.saturated_fraction),
        "failures": s.failures.iter().map(|f| serde_json::json!({
            "run": f.run,
            "seed": f.seed,
            "reason": f.reason,
        })).collect::<Vec<_>>(),
    })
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
        s.failures.len(),
        p(s.first_entry, " s"),
        p(s.settling_time, " s"),
        p(s.saturated_fraction, ""),
    )
}
