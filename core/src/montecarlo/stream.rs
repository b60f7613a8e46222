//! Exact percentiles in memory independent of the number of runs: multi-pass
//! selection over runs that can be repeated (run i is a pure function of
//! its seed S + i).
//!
//! Every value is mapped to its `total_cmp` order key (a `u64`; [`key`]), so
//! the order of the keys is the order [`Percentiles::of`] and the in-memory
//! bands sort by. A column is one output sample's |ẽ| over the runs, or one
//! of the summary's three per-run times; the ranks each column needs are the
//! two order statistics around each percentile's linear-rule position.
//!
//! - Pilot: the first [`PILOT_RUNS`] runs give each column a key range.
//! - Pass 1, over every run: per column a histogram of [`Plan::bins`] equal
//!   bins of that key range (and the counts below and above it), the exact
//!   count, minimum and maximum, and everything else the summary needs (the
//!   in-set counts, the failures). Each needed rank now lies in one bin.
//! - Further passes: a rank's bin is collected (its values kept, sorted and
//!   read) when it holds at most [`Plan::cap`] values, else split into
//!   [`Plan::bins`] bins again; a bin of a single key is read with no pass.
//!   Each split divides the key range by `bins`, so a rank is found in at
//!   most ⌈64 / log₂ bins⌉ + 1 passes; two when the bins are fine enough
//!   for the runs (a pass per further factor of about `bins` in N).
//!
//! Memory: at most 6 windows per column, each `bins` counts or at most
//! `cap` values of 8 bytes: columns × 6 × 8 × max(bins, cap) bytes, whatever
//! the number of runs ([`Plan::bound_bytes`]).

use std::sync::{Mutex, PoisonError};

use rayon::prelude::*;

use super::{
    interpolate, linear_rank, Bands, Failure, MonteCarlo, MonteCarloError, Percentiles, Progress,
    RunResult, Streamed, Summary, QUANTILES,
};

/// Runs whose ranges seed the first pass's bins.
pub const PILOT_RUNS: usize = 256;

/// Largest number of bins per window.
pub const MAX_BINS: usize = 1024;

/// Fewest bins per window (however many columns).
pub const MIN_BINS: usize = 16;

/// Bytes the windows of all columns may take together (when the columns
/// allow at least [`MIN_BINS`] bins).
pub const STREAM_BYTES: u64 = 64 << 20;

/// The `total_cmp` order of `v` as an unsigned integer.
pub fn key(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

/// The value whose [`key`] is `k`.
pub fn value(k: u64) -> f64 {
    if k >> 63 == 1 {
        f64::from_bits(k & !(1 << 63))
    } else {
        f64::from_bits(!k)
    }
}

/// How finely the windows cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// Bins of a histogram window.
    pub bins: usize,
    /// Most values a collected window keeps.
    pub cap: usize,
}

impl Plan {
    /// The plan for `columns` columns: as many bins as [`STREAM_BYTES`]
    /// allows, between [`MIN_BINS`] and [`MAX_BINS`].
    pub fn for_columns(columns: usize) -> Plan {
        let per = STREAM_BYTES / (columns.max(1) as u64 * 6 * 8);
        let bins = (per as usize).clamp(MIN_BINS, MAX_BINS);
        Plan { bins, cap: bins }
    }

    /// The most bytes the windows of `columns` columns keep.
    pub fn bound_bytes(&self, columns: usize) -> u64 {
        columns as u64 * 6 * 8 * self.bins.max(self.cap) as u64
    }
}

/// A key range of one column and what a pass keeps of it.
#[derive(Debug)]
struct Window {
    lo: u64,
    hi: u64,
    kind: Kind,
}

#[derive(Debug)]
enum Kind {
    /// Counts per bin of `width` keys, and of the values below `lo`.
    Hist {
        width: u64,
        counts: Vec<u64>,
        below: u64,
    },
    /// The values in the range: `expected` of them, `offset` values of
    /// the column below it.
    Collect {
        values: Vec<f64>,
        expected: u64,
        offset: u64,
    },
}

impl Window {
    fn hist(lo: u64, hi: u64, bins: usize) -> Window {
        let width = (hi - lo) / bins as u64 + 1;
        let used = ((hi - lo) / width + 1) as usize;
        Window {
            lo,
            hi,
            kind: Kind::Hist {
                width,
                counts: vec![0; used],
                below: 0,
            },
        }
    }

    fn add(&mut self, k: u64, v: f64) {
        match &mut self.kind {
            Kind::Hist {
                width,
                counts,
                below,
            } => {
                if k < self.lo {
                    *below += 1;
                } else if k <= self.hi {
                    counts[((k - self.lo) / *width) as usize] += 1;
                }
            }
            Kind::Collect { values, .. } => {
                if (self.lo..=self.hi).contains(&k) {
                    values.push(v);
                }
            }
        }
    }

    fn bytes(&self) -> u64 {
        match &self.kind {
            Kind::Hist { counts, .. } => counts.capacity() as u64 * 8,
            Kind::Collect { values, .. } => values.capacity() as u64 * 8,
        }
    }
}

/// Where a needed rank stands.
#[derive(Clone, Copy, Debug)]
enum Target {
    Done(f64),
    /// In window `window` of the column.
    In {
        window: usize,
    },
}

/// One column: its exact count and range (from pass 1), its pilot range,
/// the ranks it needs and the windows of the current pass.
#[derive(Debug)]
struct Column {
    count: u64,
    min: u64,
    max: u64,
    /// (rank, where it stands); empty until pass 1 is done.
    targets: Vec<(u64, Target)>,
    windows: Vec<Window>,
}

impl Column {
    fn add(&mut self, v: f64, first: bool) {
        let k = key(v);
        if first {
            if self.count == 0 {
                self.min = k;
                self.max = k;
            } else {
                self.min = self.min.min(k);
                self.max = self.max.max(k);
            }
            self.count += 1;
        }
        for w in &mut self.windows {
            w.add(k, v);
        }
    }

    /// After a pass: every pending rank read or given its next window.
    fn resolve(&mut self, plan: Plan) -> Result<(), MonteCarloError> {
        let windows = std::mem::take(&mut self.windows);
        let mut next: Vec<Window> = Vec::new();
        for (rank, target) in &mut self.targets {
            let Target::In { window } = *target else {
                continue;
            };
            let r = *rank;
            if r == 0 {
                *target = Target::Done(value(self.min));
                continue;
            }
            if r + 1 == self.count {
                *target = Target::Done(value(self.max));
                continue;
            }
            let w = windows.get(window).ok_or(MonteCarloError::NotRepeatable)?;
            // The segment [a, b] holding the rank, its count, and the
            // column's values below it.
            let (a, b, count, offset) = match &w.kind {
                Kind::Collect {
                    values,
                    expected,
                    offset,
                } => {
                    if values.len() as u64 != *expected {
                        return Err(MonteCarloError::NotRepeatable);
                    }
                    let mut sorted = values.clone();
                    sorted.sort_by(f64::total_cmp);
                    let v = r
                        .checked_sub(*offset)
                        .and_then(|i| sorted.get(i as usize))
                        .ok_or(MonteCarloError::NotRepeatable)?;
                    *target = Target::Done(*v);
                    continue;
                }
                Kind::Hist {
                    width,
                    counts,
                    below,
                } => {
                    let inside: u64 = counts.iter().sum();
                    if r < *below {
                        (self.min, w.lo.saturating_sub(1), *below, 0)
                    } else if r < below + inside {
                        let mut seen = *below;
                        let mut found = None;
                        for (bin, &c) in counts.iter().enumerate() {
                            if r < seen + c {
                                let a = w.lo + bin as u64 * width;
                                found = Some((a, (a + (width - 1)).min(w.hi), c, seen));
                                break;
                            }
                            seen += c;
                        }
                        found.ok_or(MonteCarloError::NotRepeatable)?
                    } else {
                        let above = self
                            .count
                            .checked_sub(below + inside)
                            .ok_or(MonteCarloError::NotRepeatable)?;
                        (w.hi.saturating_add(1), self.max, above, below + inside)
                    }
                }
            };
            // No value lies outside [min, max]: the offset stays.
            let (a, b) = (a.max(self.min), b.min(self.max));
            if a == b {
                *target = Target::Done(value(a));
                continue;
            }
            let index = match next.iter().position(|n| n.lo == a && n.hi == b) {
                Some(i) => i,
                None => {
                    next.push(if count as usize <= plan.cap {
                        Window {
                            lo: a,
                            hi: b,
                            kind: Kind::Collect {
                                values: Vec::with_capacity(count as usize),
                                expected: count,
                                offset,
                            },
                        }
                    } else {
                        Window::hist(a, b, plan.bins)
                    });
                    next.len() - 1
                }
            };
            *target = Target::In { window: index };
        }
        self.windows = next;
        Ok(())
    }

    fn pending(&self) -> bool {
        !self.windows.is_empty()
    }

    fn read(&self, rank: u64) -> Option<f64> {
        self.targets.iter().find_map(|&(r, t)| match t {
            Target::Done(v) if r == rank => Some(v),
            _ => None,
        })
    }

    fn bytes(&self) -> u64 {
        self.windows.iter().map(Window::bytes).sum::<u64>()
            + self.targets.capacity() as u64 * 24
            + std::mem::size_of::<Column>() as u64
    }
}

/// What a pass folds in, run after run.
#[derive(Debug)]
struct Pass {
    first: bool,
    stride: usize,
    columns: Vec<Column>,
    finished: usize,
    /// Pass 1 only: finished runs in the set, per sample.
    inside: Vec<usize>,
    /// Pass 1 only: fewest samples of a finished run.
    samples: Option<usize>,
    /// Pass 1 only: the failures of lowest index (at most
    /// [`MAX_LISTED_FAILURES`](super::MAX_LISTED_FAILURES) once sorted) and their count.
    failures: Vec<Failure>,
    failed: usize,
}

impl Pass {
    fn add(&mut self, run: usize, r: RunResult) {
        let t = match r.outcome {
            Ok(t) => t,
            Err(reason) => {
                if self.first {
                    self.failed += 1;
                    super::note_failure(
                        &mut self.failures,
                        Failure {
                            run,
                            seed: r.seed,
                            reason,
                        },
                    );
                }
                return;
            }
        };
        self.finished += 1;
        let first = self.first;
        let len = t.trace.error.len().min(self.stride);
        if first {
            self.samples = Some(self.samples.map_or(len, |n| n.min(len)));
            for (count, &inside) in self.inside.iter_mut().zip(&t.trace.inside[..len]) {
                *count += usize::from(inside);
            }
        }
        let (bands, times) = self.columns.split_at_mut(self.stride);
        for (c, &v) in bands.iter_mut().zip(&t.trace.error[..len]) {
            c.add(v, first);
        }
        let summary = [t.first_entry, t.settling_time, Some(t.saturated_fraction)];
        for (c, v) in times.iter_mut().zip(summary) {
            if let Some(v) = v {
                c.add(v, first);
            }
        }
    }

    fn bytes(&self) -> u64 {
        self.columns.iter().map(Column::bytes).sum::<u64>()
            + self.inside.capacity() as u64 * 8
            + self.failures.capacity() as u64 * std::mem::size_of::<Failure>() as u64
            + self
                .failures
                .iter()
                .map(|f| f.reason.capacity() as u64)
                .sum::<u64>()
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Runs `first..last` on `pool`, each folded into `state` by `add`; false
/// when `progress` was cancelled before every run was done.
fn each_run<S: Send, F: Fn(usize) -> RunResult + Sync>(
    pool: &rayon::ThreadPool,
    (first, last): (usize, usize),
    progress: &Progress,
    run: &F,
    state: &Mutex<S>,
    add: impl Fn(&mut S, usize, RunResult) + Sync,
) -> bool {
    let done = std::sync::atomic::AtomicUsize::new(0);
    pool.install(|| {
        (first..last).into_par_iter().with_max_len(4).for_each(|i| {
            if progress.cancelled() {
                return;
            }
            let r = run(i);
            add(&mut lock(state), i, r);
            done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            progress.finished_one();
        })
    });
    done.into_inner() == last - first
}

/// The study of `runs` runs of `stride` samples by multi-pass selection
/// (see the module's notes): `run(i)` must give the same result each time
/// it is called. `Ok(None)` when cancelled.
#[allow(
    clippy::too_many_arguments,
    reason = "the study's shape, its pool and its run: all needed, none grouped elsewhere"
)]
pub(super) fn study<F: Fn(usize) -> RunResult + Sync>(
    pool: &rayon::ThreadPool,
    runs: usize,
    stride: usize,
    sample_dt: f64,
    base_seed: u64,
    in_memory_bytes: u64,
    progress: &Progress,
    plan: Plan,
    run: F,
) -> Result<Option<MonteCarlo>, MonteCarloError> {
    let columns = stride + 3;
    let plan = Plan {
        bins: plan.bins.max(2),
        cap: plan.cap,
    };
    // Each split divides a key range of at most 2⁶⁴ by at least `bins`.
    let most_passes = 2 + 64_usize.div_ceil(plan.bins.ilog2() as usize);

    // Pilot: each column's range over the first runs.
    let pilot = Mutex::new(vec![None::<(u64, u64)>; columns]);
    let add_range = |ranges: &mut Vec<Option<(u64, u64)>>, c: usize, v: f64| {
        let k = key(v);
        let r = &mut ranges[c];
        *r = Some(r.map_or((k, k), |(a, b)| (a.min(k), b.max(k))));
    };
    let pilot_runs = runs.min(PILOT_RUNS);
    if !each_run(
        pool,
        (0, pilot_runs),
        progress,
        &run,
        &pilot,
        |ranges, _, r| {
            if let Ok(t) = r.outcome {
                for (s, &v) in t.trace.error.iter().take(stride).enumerate() {
                    add_range(ranges, s, v);
                }
                let times = [t.first_entry, t.settling_time, Some(t.saturated_fraction)];
                for (j, v) in times.into_iter().enumerate() {
                    if let Some(v) = v {
                        add_range(ranges, stride + j, v);
                    }
                }
            }
        },
    ) {
        return Ok(None);
    }
    let pilot = pilot.into_inner().unwrap_or_else(PoisonError::into_inner);

    // Pass 1.
    let columns: Vec<Column> = pilot
        .iter()
        .map(|range| {
            let (lo, hi) = range.unwrap_or((0, u64::MAX));
            Column {
                count: 0,
                min: 0,
                max: 0,
                targets: Vec::new(),
                windows: vec![Window::hist(lo, hi, plan.bins)],
            }
        })
        .collect();
    drop(pilot);
    let state = Mutex::new(Pass {
        first: true,
        stride,
        columns,
        finished: 0,
        inside: vec![0; stride],
        samples: None,
        failures: Vec::new(),
        failed: 0,
    });
    let fold = |p: &mut Pass, i: usize, r: RunResult| p.add(i, r);
    if !each_run(pool, (0, runs), progress, &run, &state, fold) {
        return Ok(None);
    }
    let mut first = state.into_inner().unwrap_or_else(PoisonError::into_inner);
    let mut retained = first.bytes();
    super::listed(&mut first.failures);
    if first.finished == 0 {
        let f = first.failures.first();
        return Err(MonteCarloError::AllFailed {
            runs,
            seed: f.map_or(base_seed, |f| f.seed),
            reason: f.map_or_else(String::new, |f| f.reason.clone()),
        });
    }
    let n = first.samples.unwrap_or(0);
    let mut columns = std::mem::take(&mut first.columns);
    for (c, column) in columns.iter_mut().enumerate() {
        if (c < n || c >= stride) && column.count > 0 {
            let mut ranks = Vec::new();
            for q in QUANTILES {
                let (lo, hi, _) = linear_rank(column.count as usize, q);
                ranks.extend([lo as u64, hi as u64]);
            }
            ranks.push(column.count - 1);
            ranks.sort_unstable();
            ranks.dedup();
            column.targets = ranks
                .into_iter()
                .map(|r| (r, Target::In { window: 0 }))
                .collect();
            column.resolve(plan)?;
        } else {
            column.windows.clear();
        }
    }

    // Further passes until every rank is read.
    let mut passes = 1;
    while columns.iter().any(Column::pending) {
        passes += 1;
        if passes > most_passes {
            return Err(MonteCarloError::NotRepeatable);
        }
        let state = Mutex::new(Pass {
            first: false,
            stride,
            columns,
            finished: 0,
            inside: Vec::new(),
            samples: None,
            failures: Vec::new(),
            failed: 0,
        });
        if !each_run(pool, (0, runs), progress, &run, &state, fold) {
            return Ok(None);
        }
        let pass = state.into_inner().unwrap_or_else(PoisonError::into_inner);
        if pass.finished != first.finished {
            return Err(MonteCarloError::NotRepeatable);
        }
        retained = retained.max(pass.bytes() + first.bytes());
        columns = pass.columns;
        for column in &mut columns {
            column.resolve(plan)?;
        }
    }

    let percentiles = |c: &Column| -> Result<Option<Percentiles>, MonteCarloError> {
        if c.count == 0 {
            return Ok(None);
        }
        let mut p = [0.0; 3];
        for (out, q) in p.iter_mut().zip(QUANTILES) {
            let (lo, hi, gamma) = linear_rank(c.count as usize, q);
            let a = c.read(lo as u64).ok_or(MonteCarloError::NotRepeatable)?;
            let b = c.read(hi as u64).ok_or(MonteCarloError::NotRepeatable)?;
            *out = interpolate(a, b, gamma);
        }
        Ok(Some(Percentiles {
            p5: p[0],
            p50: p[1],
            p95: p[2],
        }))
    };
    let mut bands = Bands::default();
    for (s, c) in columns.iter().take(n).enumerate() {
        let p = percentiles(c)?.ok_or(MonteCarloError::NotRepeatable)?;
        bands.t.push(s as f64 * sample_dt);
        bands.p5.push(p.p5);
        bands.p50.push(p.p50);
        bands.p95.push(p.p95);
        bands.max.push(value(c.max));
        bands
            .inside_fraction
            .push(first.inside[s] as f64 / first.finished as f64);
    }
    let summary = Summary {
        runs,
        base_seed,
        finished: first.finished,
        entered: columns[stride].count as usize,
        settled: columns[stride + 1].count as usize,
        first_entry: percentiles(&columns[stride])?,
        settling_time: percentiles(&columns[stride + 1])?,
        saturated_fraction: percentiles(&columns[stride + 2])?,
        failed: first.failed,
        failures: first.failures,
    };
    Ok(Some(MonteCarlo {
        bands,
        summary,
        streamed: Some(Streamed {
            passes,
            in_memory_bytes,
            retained_bytes: retained,
        }),
    }))
}
