//! Monte Carlo over the measurement noise of a digital controller.
//!
//! Run i (0 ≤ i < N) is exactly [`simulate`](crate::sim::simulate) of the
//! problem with `digital.seed = S + i`. Each run keeps only what the bands
//! need: the *true* |ẽ| and whether it is in the switching set, at every
//! output sample ([`ErrorTrace`], a [`SampleSink`]); no trajectories. The
//! runs go to every core (rayon) and come back in index order, so the bands
//! and the summary do not depend on the thread count or the scheduling.
//!
//! Bands: at each sample time, the 5th, 50th and 95th percentiles of |ẽ|
//! over the runs that finished ([`percentile`]: linear interpolation between
//! order statistics, numpy's default rule), its maximum, and the fraction of
//! runs in the set. No I/O here: [`table`] formats the results (the CLI writes them).

pub mod table;

use rayon::prelude::*;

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
    /// S + N − 1 does not fit in a u64.
    #[error("--seed {seed}: seed + runs − 1 (runs = {runs}) overflows a 64-bit seed")]
    SeedOverflow {
        /// The base seed.
        seed: u64,
        /// The number of runs.
        runs: usize,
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
    /// The runs that failed, in index order.
    pub failures: Vec<Failure>,
}

/// The result of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// The bands over the finished runs.
    pub bands: Bands,
    /// The summary.
    pub summary: Summary,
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
    let virtual_index = (n - 1) as f64 * q;
    let lo = virtual_index.floor();
    let gamma = virtual_index - lo;
    let lo = (lo as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    let (a, b) = (sorted[lo], sorted[hi]);
    let diff = b - a;
    if gamma >= 0.5 {
        b - diff * (1.0 - gamma)
    } else {
        a + diff * gamma
    }
}

/// Checks the study's input before any run: N ≥ 1, a digital controller,
/// S + N − 1 representable.
pub fn check(problem: &Problem, config: &Config) -> Result<(), MonteCarloError> {
    if config.runs == 0 {
        return Err(MonteCarloError::NoRuns);
    }
    if problem.digital.is_none() {
        return Err(MonteCarloError::NotDigital);
    }
    if config
        .base_seed
        .checked_add(config.runs as u64 - 1)
        .is_none()
    {
        return Err(MonteCarloError::SeedOverflow {
            seed: config.base_seed,
            runs: config.runs,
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

/// Runs the study on `config.threads` workers and reduces it to bands and a
/// summary. Returns `Ok(None)` when `progress` was cancelled.
pub fn run(
    problem: &Problem,
    opts: &SimOptions,
    config: &Config,
    progress: &Progress,
) -> Result<Option<MonteCarlo>, MonteCarloError> {
    check(problem, config)?;
    let pool = crate::jobs::pool(config.threads).map_err(MonteCarloError::Threads)?;
    let results: Vec<Option<RunResult>> = pool.install(|| {
        (0..config.runs)
            .into_par_iter()
            .with_max_len(4)
            .map(|i| {
                if progress.cancelled() {
                    return None;
                }
                let r = run_one(problem, opts, config.base_seed + i as u64);
                progress.finished_one();
                Some(r)
            })
            .collect()
    });
    let Some(results) = results.into_iter().collect::<Option<Vec<_>>>() else {
        return Ok(None);
    };
    reduce(opts, config, &results).map(Some)
}

/// Bands and summary of the runs `results` (in index order).
pub fn reduce(
    opts: &SimOptions,
    config: &Config,
    results: &[RunResult],
) -> Result<MonteCarlo, MonteCarloError> {
    let mut failures = Vec::new();
    let mut traces = Vec::with_capacity(results.len());
    for (i, r) in results.iter().enumerate() {
        match &r.outcome {
            Ok(t) => traces.push(t),
            Err(reason) => failures.push(Failure {
                run: i,
                seed: r.seed,
                reason: reason.clone(),
            }),
        }
    }
    if traces.is_empty() {
        let first = failures.first();
        return Err(MonteCarloError::AllFailed {
            runs: results.len(),
            seed: first.map_or(config.base_seed, |f| f.seed),
            reason: first.map_or_else(String::new, |f| f.reason.clone()),
        });
    }
    let n = traces
        .iter()
        .map(|t| t.trace.error.len())
        .min()
        .unwrap_or(0);
    let mut bands = Bands::default();
    let mut column = vec![0.0; traces.len()];
    for s in 0..n {
        let mut inside = 0usize;
        for (c, t) in column.iter_mut().zip(&traces) {
            *c = t.trace.error[s];
            inside += usize::from(t.trace.inside[s]);
        }
        column.sort_by(f64::total_cmp);
        bands.t.push(s as f64 * opts.sample_dt);
        bands.p5.push(percentile(&column, 0.05));
        bands.p50.push(percentile(&column, 0.5));
        bands.p95.push(percentile(&column, 0.95));
        bands.max.push(column[column.len() - 1]);
        bands
            .inside_fraction
            .push(inside as f64 / traces.len() as f64);
    }
    let entries: Vec<f64> = traces.iter().filter_map(|t| t.first_entry).collect();
    let settlings: Vec<f64> = traces.iter().filter_map(|t| t.settling_time).collect();
    let summary = Summary {
        runs: results.len(),
        base_seed: config.base_seed,
        finished: traces.len(),
        entered: entries.len(),
        settled: settlings.len(),
        first_entry: Percentiles::of(entries),
        settling_time: Percentiles::of(settlings),
        saturated_fraction: Percentiles::of(traces.iter().map(|t| t.saturated_fraction).collect()),
        failures,
    };
    Ok(MonteCarlo { bands, summary })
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

    #[test]
    fn check_rejects_bad_input() {
        let p = crate::scenario::Scenario::paper().problem;
        let c = Config {
            runs: 3,
            base_seed: 1,
            threads: 1,
        };
        assert_eq!(check(&p, &c), Err(MonteCarloError::NotDigital));
        let mut q = p.clone();
        q.digital = Some(crate::sim::Digital {
            sample_period: 0.01,
            delay: 0.0,
            noise_position: 0.0,
            noise_heading: 0.0,
            seed: 1,
        });
        assert_eq!(check(&q, &c), Ok(()));
        assert!(!has_noise(&q));
        let zero = Config { runs: 0, ..c };
        assert_eq!(check(&q, &zero), Err(MonteCarloError::NoRuns));
        let big = Config {
            base_seed: u64::MAX - 1,
            ..c
        };
        assert!(matches!(
            check(&q, &big),
            Err(MonteCarloError::SeedOverflow { .. })
        ));
    }
}
