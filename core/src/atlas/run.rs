//! Running the cells of a sweep on every core.

use rayon::prelude::*;

use super::{AtlasError, Sweep};
pub use crate::jobs::Progress;
use crate::scenario::Scenario;
use crate::sim::{simulate_into, NoSamples, Run, TheoremCheck};

/// What became of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Status {
    /// The error settled (a settling time is defined).
    Settled,
    /// The error entered the switching set but did not settle by t_end.
    Entered,
    /// The error never entered the switching set.
    Outside,
    /// The simulation stopped with an error (the reason is kept).
    Failed,
    /// The cell's values break a validation rule (the rule is kept).
    Invalid,
}

impl Status {
    /// All statuses, in legend order.
    pub const ALL: [Status; 5] = [
        Status::Settled,
        Status::Entered,
        Status::Outside,
        Status::Failed,
        Status::Invalid,
    ];

    /// The CSV name.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Settled => "settled",
            Status::Entered => "entered",
            Status::Outside => "outside",
            Status::Failed => "failed",
            Status::Invalid => "invalid",
        }
    }

    /// Parses a CSV name.
    pub fn parse(text: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|s| s.as_str() == text)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A cell's summary: exactly the numbers `intertrack simulate --json`
/// reports for the same parameters (the same integrator, without samples).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CellSummary {
    /// First time the error is in the switching set.
    pub first_entry_time: Option<f64>,
    /// Time after which |ẽ| < settle_tol for good.
    pub settling_time: Option<f64>,
    /// Fraction of the horizon with the control active.
    pub active_fraction: f64,
    /// ∫ (v² + ω²) dt.
    pub effort_l2: f64,
    /// ∫ (|v| + |ω|) dt.
    pub effort_l1: f64,
    /// max |v| (m/s).
    pub peak_v: f64,
    /// max |ω| (rad/s).
    pub peak_omega: f64,
    /// Mode changes.
    pub switches: usize,
    /// Time sliding on ∂Ωρ (s).
    pub time_sliding: f64,
    /// The worst V((k+1)T)/V(kT) over whole periods outside (None: none).
    pub worst_ratio: Option<f64>,
    /// (3.3) as printed (max) holds.
    pub holds_printed: bool,
    /// (3.3) as the proof needs (min) holds.
    pub holds_proof: bool,
    /// Commands sent to the actuators (None: a continuous-time law).
    pub updates: Option<u64>,
    /// `updates` / t_end (1/s).
    pub update_rate: Option<f64>,
    /// ∫ |ẽ| dt.
    pub iae: f64,
    /// ∫ |ẽ|² dt.
    pub ise: f64,
    /// max |ẽ| over [0.9 t_end, t_end] (m).
    pub final_error: f64,
}

impl CellSummary {
    /// The summary of a run over the horizon `t_end`, as `simulate --json`
    /// computes it.
    pub fn of(run: &Run, t_end: f64) -> CellSummary {
        let m = &run.metrics;
        CellSummary {
            first_entry_time: m.first_entry,
            settling_time: m.settling_time,
            active_fraction: m.active_fraction,
            effort_l2: m.effort_l2,
            effort_l1: m.effort_l1,
            peak_v: m.peak_v,
            peak_omega: m.peak_omega,
            switches: m.switches,
            time_sliding: m.sliding_time(),
            worst_ratio: run
                .contractions
                .iter()
                .map(|c| c.ratio)
                .fold(None, |acc: Option<f64>, r| {
                    Some(acc.map_or(r, |a| a.max(r)))
                }),
            holds_printed: run.theorem.printed_holds,
            holds_proof: run.theorem.proof_holds,
            updates: m.updates,
            update_rate: m.update_rate(t_end),
            iae: m.iae,
            ise: m.ise,
            final_error: m.final_error,
        }
    }
}

/// The result of one cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// What became of it.
    pub status: Status,
    /// The summary (None for `failed` and `invalid`).
    pub summary: Option<CellSummary>,
    /// (3.3) as printed and as the proof needs; known for every valid cell,
    /// failed ones included (None for `invalid`).
    pub holds: Option<[bool; 2]>,
    /// Why it failed or is invalid.
    pub reason: Option<String>,
}

impl Cell {
    /// Status from a summary: settled, entered or outside.
    pub fn from_summary(summary: CellSummary) -> Cell {
        let status = if summary.settling_time.is_some() {
            Status::Settled
        } else if summary.first_entry_time.is_some() {
            Status::Entered
        } else {
            Status::Outside
        };
        Cell {
            status,
            holds: Some([summary.holds_printed, summary.holds_proof]),
            summary: Some(summary),
            reason: None,
        }
    }
}

/// Runs cell `i` of a sweep.
pub fn run_cell(sweep: &Sweep, i: usize) -> Cell {
    let scenario = match sweep.scenario(i) {
        Ok(s) => s,
        Err(e) => {
            return Cell {
                status: Status::Invalid,
                summary: None,
                holds: None,
                reason: Some(e.to_string()),
            }
        }
    };
    run_scenario(&scenario)
}

/// Runs one validated scenario as a cell: what [`run_cell`] does after the
/// cell's scenario is made (also the comparison's runs, [`crate::compare`]).
pub fn run_scenario(scenario: &Scenario) -> Cell {
    match simulate_into(&scenario.problem, &scenario.options, &mut NoSamples) {
        Ok(run) => Cell::from_summary(CellSummary::of(&run, scenario.options.t_end)),
        Err(e) => {
            let th = TheoremCheck::evaluate(&scenario.problem);
            Cell {
                status: Status::Failed,
                summary: None,
                holds: Some([th.printed_holds, th.proof_holds]),
                reason: Some(e.to_string()),
            }
        }
    }
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, AtlasError> {
    crate::jobs::pool(threads).map_err(AtlasError::Threads)
}

/// Runs the cells `indices` on `threads` workers (0: every core; never more
/// than the cells or the cores, [`crate::jobs::workers`]) and returns
/// their results in the order of `indices`. The results do not depend on the
/// thread count or the scheduling. With `progress` cancelled, returns
/// `Ok(None)`.
pub fn run_cells(
    sweep: &Sweep,
    indices: &[usize],
    threads: usize,
    progress: &Progress,
) -> Result<Option<Vec<Cell>>, AtlasError> {
    let cells: Vec<Option<Cell>> =
        pool(crate::jobs::workers(threads, indices.len()))?.install(|| {
            indices
                .par_iter()
                .with_max_len(4)
                .map(|&i| {
                    if progress.cancelled() {
                        return None;
                    }
                    let cell = run_cell(sweep, i);
                    progress.finished_one();
                    Some(cell)
                })
                .collect()
        });
    Ok(cells.into_iter().collect())
}

/// Runs the cells `indices` and hands each result to `report` as soon as it
/// is known (in no particular order), for a display that fills as it goes.
/// Stops early when `progress` is cancelled.
pub fn for_each_cell(
    sweep: &Sweep,
    indices: &[usize],
    threads: usize,
    progress: &Progress,
    report: impl Fn(usize, Cell) + Sync,
) -> Result<(), AtlasError> {
    pool(crate::jobs::workers(threads, indices.len()))?.install(|| {
        indices.par_iter().with_max_len(1).for_each(|&i| {
            if progress.cancelled() {
                return;
            }
            let cell = run_cell(sweep, i);
            progress.finished_one();
            report(i, cell);
        })
    });
    Ok(())
}
