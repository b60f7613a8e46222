//! Monte Carlo over the measurement noise of a digital controller.
//!
//! Run i (0 ≤ i < N) is exactly [`simulate`](crate::sim::simulate) of the
//! problem with `digital.seed = S + i`. Each run keeps only what the bands
//! need: the *true* |ẽ| and whether it is in the switching set, at every
//! output sample ([`ErrorTrace`], a [`SampleSink`]); no trajectories. The
//! runs go to every core (rayon) and are folded in as they end; every
//! statistic is of sorted values and the failures are listed in index
//! order, so the bands and the summary do not depend on the thread count
//! or the scheduling.
//!
//! Bands: at each sample time, the 5th, 50th and 95th percentiles of |ẽ|
//! over the runs that finished ([`percentile`]: linear interpolation between
//! order statistics, numpy's default rule), its maximum, and the fraction of
//! runs in the set. No I/O here: [`table`] formats the results (the CLI writes them).
//!
//! Memory: each run's trace is folded in as the run ends, and dropped. The
//! simple way to an exact percentile keeps every value: one f64 per finished
//! run and sample (sample-major, so each band sorts in place) and the three
//! summary times of each finished run ([`Study`]); that is
//! [`estimate_bytes`], taken when it is at most the budget
//! ([`MEMORY_BUDGET`] unless [`run_with_budget`] is given another), with the
//! memory reserved up front (a failed allocation is an error, not an
//! abort). Above the budget the bands and the summary's percentiles are
//! computed by exact selection over repeated passes ([`stream`]: run i is a
//! pure function of its seed, so it can be run again): memory independent
//! of the number of runs, about twice the time, the same bits. Either way
//! the in-set fraction is a count per sample, and the failures list keeps
//! the first [`MAX_LISTED_FAILURES`] (by index) and a count. Work that
//! would take unreasonably long ([`MAX_WORK`]) is refused before any run
//! ([`check`]).

pub mod stream;
pub mod table;

use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;

use crate::scenario::MAX_SEED;
use crate::sim::{simulate_into, Problem, Sample, SampleSink, SimOptions, SwitchingSet};

/// Why a Monte Carlo study could not be run.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MonteCarloError {
    /// N = 0.
    #[error("--runs 0: must be ≥ 1")]
    NoRuns,
    /// The problem has no digital controller, so there is no noise to draw.
    #[error("the scenario has no [digital] section: there is no measurement noise to draw (add [digital] with sample_period and noise_position / noise_heading, or --set digital.sample_period=…)")]
    NotDigital,
    /// S + N − 1 is past the largest seed, [`MAX_SEED`] (so run N − 1 could
    /// not be repeated with `simulate --set digital.seed=…`).
    #[error("--seed {seed}: seed + runs − 1 (runs = {runs}) must be ≤ {MAX_SEED}, the largest seed (a TOML integer), so that every run can be repeated with simulate --set digital.seed=…")]
    SeedOverflow {
        /// The base seed.
        seed: u64,
        /// The number of runs.
        runs: usize,
    },
    /// The study would take unreasonably long: more than [`MAX_WORK`]
    /// steps ([`estimate_work`]).
    #[error("--runs {runs}: {runs} runs × {per_run} steps ({samples} samples + {periods} control periods + {integration} integration steps at h_max) = {work:.2e} steps ≈ {} of CPU at about {STEP_NANOS} ns a step (twice that when the bands must stream), more than the {MAX_WORK:.0e} steps allowed; use fewer runs, a larger --sample-dt or a shorter t_end", human_seconds(*.work * STEP_NANOS as f64 * 1e-9))]
    TooLong {
        /// N.
        runs: usize,
        /// Output samples per run.
        samples: u64,
        /// Control periods per run.
        periods: u64,
        /// t_end / h_max.
        integration: u64,
        /// Steps per run: the sum of the three.
        per_run: u64,
        /// runs × per_run.
        work: f64,
    },
    /// A repeated run did not give what it gave before (the streaming
    /// passes need each run to be a pure function of its seed).
    #[error("a run gave another result when it was repeated: the bands cannot be streamed")]
    NotRepeatable,
    /// The memory for the bands could not be reserved.
    #[error("cannot reserve {} for the bands of {runs} runs × {samples} samples: {reason}", human_bytes(*.bytes))]
    OutOfMemory {
        /// N.
        runs: usize,
        /// Output samples per run.
        samples: u64,
        /// [`estimate_bytes`].
        bytes: u64,
        /// The allocator's message.
        reason: String,
    },
    /// The thread pool could not be built.
    #[error("cannot start the worker threads: {0}")]
    Threads(String),
    /// Every run failed: there is nothing to take percentiles of.
    #[error("all {runs} runs failed; the first (seed {seed}): {reason}")]
    AllFailed {
        /// The number of runs.
        runs: usize,
        /// Seed of the first run.
        seed: u64,
        /// Why it failed.
        reason: String,
    },
}

/// Most bytes the in-memory study may keep ([`estimate_bytes`]) before the
/// bands are streamed instead: 512 MiB, e.g. 33 487 runs of 2 001 samples
/// (20 s at 0.01 s).
pub const MEMORY_BUDGET: u64 = 512 << 20;

/// Most steps ([`estimate_work`]) a study may take: 10¹¹, about 3.5 h of
/// one core's time at [`STEP_NANOS`] (e.g. 33 million runs of the GRITSbot
/// preset, 20 s).
pub const MAX_WORK: f64 = 1e11;

/// About the CPU time of one step (ns), measured on the GRITSbot preset
/// with noise (≈ 0.35 ms a run of 3 008 steps); only for the message.
pub const STEP_NANOS: u64 = 120;

/// Failures listed in the summary (those of lowest index); the rest are
/// only counted ([`Summary::failed`]).
pub const MAX_LISTED_FAILURES: usize = 1000;

/// Adds `failure` to a list that keeps the [`MAX_LISTED_FAILURES`] of
/// lowest run index: it is cut back whenever it doubles, so it holds at most
/// twice that many while runs end in any order; [`listed`] cuts it for good.
pub(crate) fn note_failure(failures: &mut Vec<Failure>, failure: Failure) {
    failures.push(failure);
    if failures.len() >= 2 * MAX_LISTED_FAILURES {
        listed(failures);
    }
}

/// The failures of lowest run index, at most [`MAX_LISTED_FAILURES`], in
/// run order.
pub(crate) fn listed(failures: &mut Vec<Failure>) {
    failures.sort_by_key(|f| f.run);
    failures.truncate(MAX_LISTED_FAILURES);
}

/// The percentiles taken: 5th, 50th and 95th.
pub const QUANTILES: [f64; 3] = [0.05, 0.5, 0.95];

/// Steps of one run: (samples, control periods, t_end / h_max), each
/// rounded up; the study's work is runs × their sum.
pub fn estimate_work(problem: &Problem, opts: &SimOptions) -> (u64, u64, u64) {
    let periods = problem.digital.map_or(0.0, |d| {
        if d.sample_period > 0.0 {
            (opts.t_end / d.sample_period).ceil()
        } else {
            0.0
        }
    });
    let integration = if opts.h_max > 0.0 {
        (opts.t_end / opts.h_max).ceil()
    } else {
        0.0
    };
    (opts.sample_count(), periods as u64, integration as u64)
}

/// `seconds` as `N s`, `N min` or `N h`.
fn human_seconds(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.0} h", seconds / 3600.0)
    }
}

/// Bytes kept per finished run besides its samples: its first-entry time,
/// settling time and saturated fraction (for the summary's percentiles).
pub const PER_RUN_BYTES: u64 = 24;

/// What a study of `runs` runs keeps: runs × (samples × 8 + [`PER_RUN_BYTES`])
/// bytes (saturating), the values every exact percentile needs.
///
/// ```
/// use intertrack_core::montecarlo::estimate_bytes;
/// use intertrack_core::sim::SimOptions;
/// // 20 s at 0.01 s: 2001 samples.
/// assert_eq!(estimate_bytes(&SimOptions::default(), 1000), 1000 * (2001 * 8 + 24));
/// ```
pub fn estimate_bytes(opts: &SimOptions, runs: usize) -> u64 {
    opts.sample_count()
        .saturating_mul(8)
        .saturating_add(PER_RUN_BYTES)
        .saturating_mul(runs as u64)
}

/// `bytes` in the largest binary unit that keeps it ≥ 1 (`1.5 TiB`,
/// `2.0 GiB`).
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = bytes as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{v:.1} {}", UNITS[unit])
    }
}

/// The settings of a study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// N ≥ 1 runs.
    pub runs: usize,
    /// S: run i uses `digital.seed = S + i`.
    pub base_seed: u64,
    /// Worker threads (0: one per core). The results do not depend on it.
    pub threads: usize,
}

/// The true |ẽ| and the in-set flag at every output sample of one run: all
/// a run keeps. As a [`SampleSink`] it takes them straight from the stream.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorTrace {
    set: SwitchingSet,
    rho: f64,
    /// |ẽ| (m) at t = i·dt.
    pub error: Vec<f64>,
    /// Whether ẽ is in the (closed) switching set at t = i·dt.
    pub inside: Vec<bool>,
}

impl ErrorTrace {
    /// An empty trace for `problem`'s switching set.
    pub fn new(problem: &Problem) -> ErrorTrace {
        ErrorTrace {
            set: problem.controller.set,
            rho: problem.controller.rho,
            error: Vec::new(),
            inside: Vec::new(),
        }
    }
}

impl SampleSink for ErrorTrace {
    fn accept(&mut self, sample: &Sample) {
        self.error.push(sample.e.length());
        self.inside.push(self.set.g(self.rho, sample.e) <= 0.0);
    }
    fn reserve(&mut self, count: usize) {
        self.error.reserve(count);
        self.inside.reserve(count);
    }
}

/// What one run left behind.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// Its noise seed, S + i.
    pub seed: u64,
    /// The trace, or why the simulation failed.
    pub outcome: Result<RunTrace, String>,
}

/// A finished run: its trace and the summary times.
#[derive(Clone, Debug, PartialEq)]
pub struct RunTrace {
    /// |ẽ| and the in-set flag per sample.
    pub trace: ErrorTrace,
    /// First entry into the switching set.
    pub first_entry: Option<f64>,
    /// Settling time.
    pub settling_time: Option<f64>,
    /// Fraction of the run with an actuator limit biting.
    pub saturated_fraction: f64,
}

/// The bands, one entry per output sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bands {
    /// t = i·dt.
    pub t: Vec<f64>,
    /// 5th percentile of |ẽ| over the runs (m).
    pub p5: Vec<f64>,
    /// Median of |ẽ| (m).
    pub p50: Vec<f64>,
    /// 95th percentile of |ẽ| (m).
    pub p95: Vec<f64>,
    /// Largest |ẽ| (m).
    pub max: Vec<f64>,
    /// Fraction of runs whose true error is in the switching set.
    pub inside_fraction: Vec<f64>,
}

/// The 5th, 50th and 95th percentiles of a set of values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Percentiles {
    /// 5th.
    pub p5: f64,
    /// 50th.
    pub p50: f64,
    /// 95th.
    pub p95: f64,
}

impl Percentiles {
    /// Of `values` (any order); `None` when empty.
    pub fn of(mut values: Vec<f64>) -> Option<Percentiles> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        Some(Percentiles {
            p5: percentile(&values, 0.05),
            p50: percentile(&values, 0.5),
            p95: percentile(&values, 0.95),
        })
    }
}

/// A run that did not finish.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Run index i.
    pub run: usize,
    /// Its seed S + i.
    pub seed: u64,
    /// The simulator's message.
    pub reason: String,
}

/// The summary over the runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// N.
    pub runs: usize,
    /// S.
    pub base_seed: u64,
    /// Runs that finished (the bands are over these).
    pub finished: usize,
    /// Runs whose error entered the switching set.
    pub entered: usize,
    /// Runs that settled (|ẽ| < settle_tol for good by t_end).
    pub settled: usize,
    /// Percentiles of the first-entry time over the runs that entered.
    pub first_entry: Option<Percentiles>,
    /// Percentiles of the settling time over the runs that settled.
    pub settling_time: Option<Percentiles>,
    /// Percentiles of the saturated fraction over the finished runs.
    pub saturated_fraction: Option<Percentiles>,
    /// How many runs failed.
    pub failed: usize,
    /// The runs that failed, in index order: the first
    /// [`MAX_LISTED_FAILURES`] of them.
    pub failures: Vec<Failure>,
}

/// How a study too large to hold was computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Streamed {
    /// Passes over the runs (besides the pilot's [`stream::PILOT_RUNS`]).
    pub passes: usize,
    /// What the in-memory study would have kept ([`estimate_bytes`]).
    pub in_memory_bytes: u64,
    /// Most bytes the study kept at once (besides the runs in flight).
    pub retained_bytes: u64,
}

/// The result of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// The bands over the finished runs.
    pub bands: Bands,
    /// The summary.
    pub summary: Summary,
    /// `Some` when the study was streamed (over the memory budget).
    pub streamed: Option<Streamed>,
}

pub use crate::jobs::Progress;

/// The `q`-quantile (0 ≤ q ≤ 1) of `sorted` (ascending, not empty) by
/// numpy's default rule (`method="linear"`): the virtual index (n − 1)·q
/// between the order statistics x\[⌊·⌋\] and x\[⌊·⌋ + 1\], interpolated as
/// numpy's `_lerp` does (a + (b − a)·γ, or b − (b − a)·(1 − γ) for γ ≥ ½),
/// so that the results agree with `numpy.percentile(x, 100·q)` to the bit.
///
/// ```
/// use intertrack_core::montecarlo::percentile;
/// // By numpy's rule: (n − 1)q = 0.15, 1.5, 2.85 → 1.15, 2.5, 3.85.
/// let x = [1.0, 2.0, 3.0, 4.0];
/// assert!((percentile(&x, 0.05) - 1.15).abs() < 1e-15);
/// assert_eq!(percentile(&x, 0.5), 2.5);
/// assert!((percentile(&x, 0.95) - 3.85).abs() < 1e-15);
/// ```
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    debug_assert!(n > 0);
    let (lo, hi, gamma) = linear_rank(n, q);
    interpolate(sorted[lo], sorted[hi], gamma)
}

/// The two order statistics (0-based ranks among `n` ≥ 1 values) that the
/// `q`-quantile lies between by numpy's linear rule, and the weight γ of
/// the upper one ([`percentile`]).
pub fn linear_rank(n: usize, q: f64) -> (usize, usize, f64) {
    let virtual_index = (n.max(1) - 1) as f64 * q;
    let lo = virtual_index.floor();
    let gamma = virtual_index - lo;
    let lo = (lo as usize).min(n.max(1) - 1);
    let hi = (lo + 1).min(n.max(1) - 1);
    (lo, hi, gamma)
}

/// numpy's `_lerp` of the order statistics `a` ≤ `b` at weight `gamma`.
pub fn interpolate(a: f64, b: f64, gamma: f64) -> f64 {
    let diff = b - a;
    if gamma >= 0.5 {
        b - diff * (1.0 - gamma)
    } else {
        a + diff * gamma
    }
}

/// Checks the study's input before any run: N ≥ 1, a digital controller,
/// S + N − 1 representable, at most [`MAX_WORK`] steps.
pub fn check(problem: &Problem, opts: &SimOptions, config: &Config) -> Result<(), MonteCarloError> {
    if config.runs == 0 {
        return Err(MonteCarloError::NoRuns);
    }
    if problem.digital.is_none() {
        return Err(MonteCarloError::NotDigital);
    }
    if config
        .base_seed
        .checked_add(config.runs as u64 - 1)
        .is_none_or(|last| last > MAX_SEED)
    {
        return Err(MonteCarloError::SeedOverflow {
            seed: config.base_seed,
            runs: config.runs,
        });
    }
    let (samples, periods, integration) = estimate_work(problem, opts);
    let per_run = samples.saturating_add(periods).saturating_add(integration);
    let work = per_run as f64 * config.runs as f64;
    if work > MAX_WORK {
        return Err(MonteCarloError::TooLong {
            runs: config.runs,
            samples,
            periods,
            integration,
            per_run,
            work,
        });
    }
    Ok(())
}

/// Whether the problem's digital controller draws any noise (without it all
/// runs are the same run).
pub fn has_noise(problem: &Problem) -> bool {
    problem
        .digital
        .is_some_and(|d| d.noise_position > 0.0 || d.noise_heading > 0.0)
}

/// Simulates run `i`: the problem with `digital.seed = S + i`.
pub fn run_one(problem: &Problem, opts: &SimOptions, seed: u64) -> RunResult {
    let mut p = problem.clone();
    if let Some(d) = &mut p.digital {
        d.seed = seed;
    }
    let mut trace = ErrorTrace::new(&p);
    let outcome = simulate_into(&p, opts, &mut trace)
        .map(|run| RunTrace {
            trace,
            first_entry: run.metrics.first_entry,
            settling_time: run.metrics.settling_time,
            saturated_fraction: run.metrics.saturated_fraction,
        })
        .map_err(|e| e.to_string());
    RunResult { seed, outcome }
}

/// Whether a study of `config.runs` runs is streamed under `budget` bytes
/// (its [`estimate_bytes`] is over the budget).
pub fn streams(opts: &SimOptions, config: &Config, budget: u64) -> bool {
    estimate_bytes(opts, config.runs) > budget
}

/// Simulations the study of `config` runs under `budget`, for a progress
/// bar: N in memory; the pilot and two passes when streamed (a further
/// pass, rarely needed, goes past it).
pub fn simulations(opts: &SimOptions, config: &Config, budget: u64) -> usize {
    if streams(opts, config, budget) {
        config
            .runs
            .min(stream::PILOT_RUNS)
            .saturating_add(config.runs.saturating_mul(2))
    } else {
        config.runs
    }
}

/// [`run_with_budget`] with the default [`MEMORY_BUDGET`].
pub fn run(
    problem: &Problem,
    opts: &SimOptions,
    config: &Config,
    progress: &Progress,
) -> Result<Option<MonteCarlo>, MonteCarloError> {
    run_with_budget(problem, opts, config, progress, MEMORY_BUDGET)
}

/// Runs the study on `config.threads` workers (never more than the runs or
/// the cores) and reduces it to bands and a summary. Each run's trace is
/// folded in as soon as the run ends and dropped, so only one trace per
/// worker is held besides what the study keeps: every value when that is
/// at most `budget` bytes ([`Study`]), else O(samples) by repeated passes
/// ([`stream`]; the same results, bit for bit). The study is the same
/// whatever the order the runs end in. Returns `Ok(None)` when `progress`
/// was cancelled.
pub fn run_with_budget(
    problem: &Problem,
    opts: &SimOptions,
    config: &Config,
    progress: &Progress,
    budget: u64,
) -> Result<Option<MonteCarlo>, MonteCarloError> {
    check(problem, opts, config)?;
    let workers = crate::jobs::workers(config.threads, config.runs);
    let pool = crate::jobs::pool(workers).map_err(MonteCarloError::Threads)?;
    if streams(opts, config, budget) {
        let stride = opts.sample_count().min(usize::MAX as u64) as usize;
        return stream::study(
            &pool,
            config.runs,
            stride,
            opts.sample_dt,
            config.base_seed,
            estimate_bytes(opts, config.runs),
            progress,
            stream::Plan::for_columns(stride + 3),
            |i| run_one(problem, opts, config.base_seed + i as u64),
        );
    }
    let study = Mutex::new(Study::new(opts, config)?);
    pool.install(|| {
        (0..config.runs)
            .into_par_iter()
            .with_max_len(4)
            .for_each(|i| {
                if progress.cancelled() {
                    return;
                }
                let r = run_one(problem, opts, config.base_seed + i as u64);
                study
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .add(i, r);
                progress.finished_one();
            })
    });
    let study = study.into_inner().unwrap_or_else(PoisonError::into_inner);
    if study.added < config.runs {
        return Ok(None);
    }
    study.finish().map(Some)
}

/// A study being reduced: the runs are added one by one, in any order, each
/// trace folded in and dropped. Keeps what the exact percentiles need (see
/// the module's notes on memory), nothing per run beyond that.
#[derive(Debug)]
pub struct Study {
    sample_dt: f64,
    base_seed: u64,
    /// Samples per run (the stride of `values`).
    stride: usize,
    /// |ẽ| of the finished runs, run after run (in the order they ended:
    /// each band is sorted before use), `stride` values each (a shorter run
    /// padded with zeros, past the bands' end).
    values: Vec<f64>,
    /// Finished runs in the set, per sample.
    inside: Vec<usize>,
    /// Fewest samples of a finished run (the bands stop there).
    samples: Option<usize>,
    added: usize,
    finished: usize,
    entries: Vec<f64>,
    settlings: Vec<f64>,
    saturated: Vec<f64>,
    failures: Vec<Failure>,
    failed: usize,
}

/// Columns gathered at once when the bands are taken: the values of one run
/// for 8 consecutive samples share a cache line.
const BLOCK: usize = 8;

impl Study {
    /// An empty study of `config.runs` runs, its memory reserved (an error,
    /// not an abort, when the allocator refuses; the pages are only touched
    /// as the runs come in).
    pub fn new(opts: &SimOptions, config: &Config) -> Result<Study, MonteCarloError> {
        let runs = config.runs;
        let samples = opts.sample_count();
        let oom = |reason: String| MonteCarloError::OutOfMemory {
            runs,
            samples,
            bytes: estimate_bytes(opts, runs),
            reason,
        };
        let stride = usize::try_from(samples).map_err(|e| oom(e.to_string()))?;
        let total = stride
            .checked_mul(runs)
            .ok_or_else(|| oom("more values than the address space holds".into()))?;
        let mut values = Vec::new();
        values
            .try_reserve_exact(total)
            .map_err(|e| oom(e.to_string()))?;
        let reserved = |v: &mut Vec<f64>| v.try_reserve_exact(runs).map_err(|e| oom(e.to_string()));
        let (mut entries, mut settlings, mut saturated) = (Vec::new(), Vec::new(), Vec::new());
        reserved(&mut entries)?;
        reserved(&mut settlings)?;
        reserved(&mut saturated)?;
        Ok(Study {
            sample_dt: opts.sample_dt,
            base_seed: config.base_seed,
            stride,
            values,
            inside: vec![0; stride],
            samples: None,
            added: 0,
            finished: 0,
            entries,
            settlings,
            saturated,
            failures: Vec::new(),
            failed: 0,
        })
    }

    /// Folds in run `run` (the runs may come in any order; each once).
    pub fn add(&mut self, run: usize, r: RunResult) {
        self.added += 1;
        let t = match r.outcome {
            Ok(t) => t,
            Err(reason) => {
                self.failed += 1;
                note_failure(
                    &mut self.failures,
                    Failure {
                        run,
                        seed: r.seed,
                        reason,
                    },
                );
                return;
            }
        };
        self.finished += 1;
        // A run has at most sample_count() samples (the integrator's
        // output stops there).
        let len = t.trace.error.len().min(self.stride);
        self.samples = Some(self.samples.map_or(len, |n| n.min(len)));
        self.values.extend_from_slice(&t.trace.error[..len]);
        self.values.resize(self.finished * self.stride, 0.0);
        for (count, &inside) in self.inside.iter_mut().zip(&t.trace.inside[..len]) {
            *count += usize::from(inside);
        }
        self.entries.extend(t.first_entry);
        self.settlings.extend(t.settling_time);
        self.saturated.push(t.saturated_fraction);
    }

    /// The bands and the summary (an error when every run failed).
    pub fn finish(mut self) -> Result<MonteCarlo, MonteCarloError> {
        listed(&mut self.failures);
        if self.finished == 0 {
            let first = self.failures.first();
            return Err(MonteCarloError::AllFailed {
                runs: self.added,
                seed: first.map_or(self.base_seed, |f| f.seed),
                reason: first.map_or_else(String::new, |f| f.reason.clone()),
            });
        }
        let n = self.samples.unwrap_or(0);
        let mut bands = Bands::default();
        let mut columns = vec![vec![0.0; self.finished]; BLOCK.min(n)];
        for first in (0..n).step_by(BLOCK) {
            let width = BLOCK.min(n - first);
            for (k, run) in self.values.chunks_exact(self.stride).enumerate() {
                for (c, &v) in columns.iter_mut().zip(&run[first..first + width]) {
                    c[k] = v;
                }
            }
            for (j, column) in columns.iter_mut().take(width).enumerate() {
                let s = first + j;
                column.sort_by(f64::total_cmp);
                bands.t.push(s as f64 * self.sample_dt);
                bands.p5.push(percentile(column, 0.05));
                bands.p50.push(percentile(column, 0.5));
                bands.p95.push(percentile(column, 0.95));
                bands.max.push(column[column.len() - 1]);
                bands
                    .inside_fraction
                    .push(self.inside[s] as f64 / self.finished as f64);
            }
        }
        let summary = Summary {
            runs: self.added,
            base_seed: self.base_seed,
            finished: self.finished,
            entered: self.entries.len(),
            settled: self.settlings.len(),
            first_entry: Percentiles::of(self.entries),
            settling_time: Percentiles::of(self.settlings),
            saturated_fraction: Percentiles::of(self.saturated),
            failed: self.failed,
            failures: self.failures,
        };
        Ok(MonteCarlo {
            bands,
            summary,
            streamed: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_matches_numpy_linear() {
        // Worked by hand with numpy's rule (virtual index (n − 1)q, then lerp).
        let x = [0.5, 1.0, 4.0, 7.0, 10.0];
        assert_eq!(percentile(&x, 0.0), 0.5);
        assert_eq!(percentile(&x, 1.0), 10.0);
        assert_eq!(percentile(&x, 0.5), 4.0);
        // (n − 1)q = 0.2: 0.5 + 0.5·0.2 = 0.6
        assert!((percentile(&x, 0.05) - 0.6).abs() < 1e-15);
        // (n − 1)q = 3.8: 10 − 3·0.2 = 9.4
        assert!((percentile(&x, 0.95) - 9.4).abs() < 4.0 * f64::EPSILON * 9.4);
        assert_eq!(percentile(&[3.0], 0.95), 3.0);
        // One run: every percentile is that run.
        let y = [2.0, 2.0];
        assert_eq!(percentile(&y, 0.05), 2.0);
    }

    /// A finished run with `error` as its trace, or a failure.
    /// Bands and summary of the runs `results` (in index order): a [`Study`]
    /// fed with every result.
    fn reduce(
        opts: &SimOptions,
        config: &Config,
        results: &[RunResult],
    ) -> Result<MonteCarlo, MonteCarloError> {
        let mut study = Study::new(
            opts,
            &Config {
                runs: results.len(),
                ..*config
            },
        )?;
        for (i, r) in results.iter().enumerate() {
            study.add(i, r.clone());
        }
        study.finish()
    }

    fn fake(seed: u64, error: Option<&[f64]>) -> RunResult {
        let p = crate::scenario::Scenario::paper().problem;
        RunResult {
            seed,
            outcome: match error {
                Some(e) => {
                    let mut trace = ErrorTrace::new(&p);
                    trace.error = e.to_vec();
                    trace.inside = e.iter().map(|&v| v < 0.5).collect();
                    Ok(RunTrace {
                        trace,
                        first_entry: e.iter().position(|&v| v < 0.5).map(|i| i as f64),
                        settling_time: None,
                        saturated_fraction: e[0] / 10.0,
                    })
                }
                None => Err(format!("run {seed} failed")),
            },
        }
    }

    #[test]
    fn the_study_is_the_same_whatever_order_the_runs_end_in() {
        let opts = SimOptions {
            t_end: 0.02,
            ..SimOptions::default()
        };
        let traces: Vec<Option<Vec<f64>>> = (0..23u32)
            .map(|i| {
                let x = f64::from((i * 7919) % 23);
                (i % 5 != 3).then(|| vec![x, 1.0 / (1.0 + x), x.sqrt()])
            })
            .collect();
        let config = Config {
            runs: traces.len(),
            base_seed: 10,
            threads: 1,
        };
        let results: Vec<RunResult> = traces
            .iter()
            .enumerate()
            .map(|(i, t)| fake(10 + i as u64, t.as_deref()))
            .collect();
        let in_order = reduce(&opts, &config, &results).unwrap();
        let mut study = Study::new(&opts, &config).unwrap();
        for (i, r) in results.iter().enumerate().rev() {
            study.add(i, r.clone());
        }
        let reversed = study.finish().unwrap();
        assert_eq!(in_order, reversed);
        // And the bands are the percentiles of each sample's column.
        for s in 0..3 {
            let column: Vec<f64> = traces.iter().flatten().map(|t| t[s]).collect();
            let p = Percentiles::of(column.clone()).unwrap();
            assert_eq!(in_order.bands.p5[s].to_bits(), p.p5.to_bits());
            assert_eq!(in_order.bands.p50[s].to_bits(), p.p50.to_bits());
            assert_eq!(in_order.bands.p95[s].to_bits(), p.p95.to_bits());
            let max = column.iter().copied().fold(f64::MIN, f64::max);
            assert_eq!(in_order.bands.max[s], max);
        }
        let runs: Vec<usize> = in_order.summary.failures.iter().map(|f| f.run).collect();
        assert_eq!(runs, vec![3, 8, 13, 18]);
        assert_eq!(in_order.summary.finished, 19);
    }

    #[test]
    fn check_rejects_bad_input() {
        let p = crate::scenario::Scenario::paper().problem;
        let c = Config {
            runs: 3,
            base_seed: 1,
            threads: 1,
        };
        let o = SimOptions::default();
        assert_eq!(check(&p, &o, &c), Err(MonteCarloError::NotDigital));
        let mut q = p.clone();
        q.digital = Some(crate::sim::Digital {
            sample_period: 0.01,
            delay: 0.0,
            noise_position: 0.0,
            noise_heading: 0.0,
            seed: 1,
            trigger: crate::sim::Trigger::Periodic,
        });
        assert_eq!(check(&q, &o, &c), Ok(()));
        assert!(!has_noise(&q));
        let zero = Config { runs: 0, ..c };
        assert_eq!(check(&q, &o, &zero), Err(MonteCarloError::NoRuns));
        let big = Config {
            base_seed: u64::MAX - 1,
            ..c
        };
        assert!(matches!(
            check(&q, &o, &big),
            Err(MonteCarloError::SeedOverflow { .. })
        ));
        // 20 s: 2001 samples + 2000 periods of 0.01 s + 400 steps of h_max
        // = 4401 steps a run; 10¹¹ steps allow 22 722 108 runs.
        assert_eq!(estimate_work(&q, &o), (2001, 2000, 400));
        let most = (MAX_WORK / 4401.0) as usize;
        assert_eq!(most, 22_722_108);
        assert_eq!(check(&q, &o, &Config { runs: most, ..c }), Ok(()));
        let e = check(
            &q,
            &o,
            &Config {
                runs: most + 1,
                ..c
            },
        );
        assert!(
            matches!(
                e,
                Err(MonteCarloError::TooLong {
                    samples: 2001,
                    per_run: 4401,
                    ..
                })
            ),
            "{e:?}"
        );
    }

    /// Fake run `i` of a study with ties: three samples (one the same in
    /// every run, one with few distinct values, one spread), failures every
    /// 7th run, entries and settlings only for some runs.
    fn tied(seed: u64, i: usize) -> RunResult {
        let x = ((i as u64).wrapping_mul(2_654_435_761) % 10_007) as f64;
        if i % 7 == 5 {
            return fake(seed, None);
        }
        let mut r = fake(
            seed,
            Some(&[0.25, (x % 3.0) * 0.125, x * 1e-3 + 1e-9 * x.sin()]),
        );
        if let Ok(t) = &mut r.outcome {
            t.settling_time = (i % 3 == 0).then_some(x * 0.01);
            t.first_entry = (i % 4 != 1).then_some((x % 17.0) * 0.5);
        }
        r
    }

    /// The in-memory study and the streamed one (under `plan`, on
    /// `threads` workers) of `runs` runs of `f`.
    fn both(
        runs: usize,
        threads: usize,
        plan: stream::Plan,
        f: impl Fn(u64, usize) -> RunResult + Sync,
    ) -> (MonteCarlo, MonteCarlo) {
        let opts = SimOptions {
            t_end: 0.02,
            ..SimOptions::default()
        };
        let config = Config {
            runs,
            base_seed: 3,
            threads,
        };
        let mut study = Study::new(&opts, &config).unwrap();
        for i in 0..runs {
            study.add(i, f(3 + i as u64, i));
        }
        let memory = study.finish().unwrap();
        let pool = crate::jobs::pool(threads).unwrap();
        let streamed = stream::study(
            &pool,
            runs,
            3,
            opts.sample_dt,
            3,
            estimate_bytes(&opts, runs),
            &Progress::new(),
            plan,
            |i| f(3 + i as u64, i),
        )
        .unwrap()
        .unwrap();
        (memory, streamed)
    }

    fn assert_same_bits(a: &MonteCarlo, b: &MonteCarlo) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (x, y) in [
            (&a.bands.t, &b.bands.t),
            (&a.bands.p5, &b.bands.p5),
            (&a.bands.p50, &b.bands.p50),
            (&a.bands.p95, &b.bands.p95),
            (&a.bands.max, &b.bands.max),
            (&a.bands.inside_fraction, &b.bands.inside_fraction),
        ] {
            assert_eq!(bits(x), bits(y));
        }
        assert_eq!(a.summary, b.summary);
        assert_eq!(
            table::summary_json(a).to_string(),
            table::summary_json(b).to_string()
        );
    }

    #[test]
    fn the_streamed_study_gives_the_in_memory_bits_with_ties_on_any_thread_count() {
        // The default plan (two passes), and 4 bins of at most 4 values:
        // many refining passes through the tied bins.
        for plan in [
            stream::Plan::for_columns(6),
            stream::Plan { bins: 4, cap: 4 },
        ] {
            for threads in [1, 2] {
                let (memory, streamed) = both(3000, threads, plan, tied);
                assert_same_bits(&memory, &streamed);
                let passes = streamed.streamed.unwrap().passes;
                assert!(passes >= 2, "{passes}");
                if plan.bins == 4 {
                    assert!(passes > 3, "{passes}: the small plan refines");
                }
            }
        }
        // Few runs (all in the pilot), one run, and every run equal (no
        // noise: one pass, every rank a single key).
        for runs in [1, 2, 9, 300] {
            let (memory, streamed) = both(runs, 2, stream::Plan { bins: 4, cap: 4 }, tied);
            assert_same_bits(&memory, &streamed);
        }
        // Settling only after the pilot: that column's first pass bins the
        // whole key range, and further passes narrow it.
        let late = |seed, i: usize| {
            let mut r = tied(seed, i);
            if let Ok(t) = &mut r.outcome {
                t.settling_time = (i >= 2 * stream::PILOT_RUNS).then_some(i as f64 * 0.001);
            }
            r
        };
        let (memory, streamed) = both(1500, 2, stream::Plan::for_columns(6), late);
        assert_same_bits(&memory, &streamed);
        assert!(memory.summary.settling_time.is_some());
        let same = |seed, _| fake(seed, Some(&[0.5, 0.25, 3.0]));
        let (memory, streamed) = both(500, 2, stream::Plan { bins: 4, cap: 4 }, same);
        assert_same_bits(&memory, &streamed);
        assert_eq!(streamed.streamed.unwrap().passes, 1);
        assert_eq!(streamed.bands.p50, vec![0.5, 0.25, 3.0]);
    }

    #[test]
    fn the_failures_list_keeps_the_first_thousand_and_counts_the_rest() {
        let f = |seed, i: usize| fake(seed, (i % 3 == 0).then_some(&[1.0, i as f64, 2.0][..]));
        let (memory, streamed) = both(4000, 2, stream::Plan::for_columns(6), f);
        assert_same_bits(&memory, &streamed);
        let s = &memory.summary;
        assert_eq!(s.failed, 2666);
        assert_eq!(s.failures.len(), MAX_LISTED_FAILURES);
        assert_eq!(s.failures[0].run, 1);
        assert_eq!(s.failures[999].run, 1499);
        assert_eq!(table::summary_json(&memory)["failures_not_listed"], 1666);
    }

    #[test]
    fn the_streamed_study_keeps_a_bound_independent_of_the_runs() {
        let plan = stream::Plan::for_columns(6);
        let spread = |seed: u64, i: usize| {
            let x = (seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64;
            fake(seed, Some(&[x, x * x, (i % 11) as f64 + x]))
        };
        let mut kept = Vec::new();
        for runs in [1_000, 30_000] {
            let (memory, streamed) = both(runs, 2, plan, spread);
            assert_same_bits(&memory, &streamed);
            let st = streamed.streamed.unwrap();
            kept.push(st.retained_bytes);
            // The windows' bound, and room for the failures list and the
            // per-column bookkeeping: nothing grows with the runs.
            assert!(
                st.retained_bytes <= plan.bound_bytes(6) + 64 * 1024,
                "{runs} runs kept {} bytes",
                st.retained_bytes
            );
        }
        // 30 × the runs; the in-memory study would keep 30 × the bytes.
        assert!(kept[1] <= plan.bound_bytes(6) + 64 * 1024);
    }

    #[test]
    fn a_cancelled_streamed_study_returns_none() {
        let opts = SimOptions::default();
        let progress = Progress::new();
        let pool = crate::jobs::pool(1).unwrap();
        let r = stream::study(
            &pool,
            5000,
            3,
            opts.sample_dt,
            0,
            0,
            &progress,
            stream::Plan::for_columns(6),
            |i| {
                if i == 1000 {
                    progress.cancel();
                }
                tied(i as u64, i)
            },
        );
        assert_eq!(r, Ok(None));
        assert!(progress.done() < 2000, "{}", progress.done());
    }
}
