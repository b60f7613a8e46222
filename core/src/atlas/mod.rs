//! The parameter atlas: where, and how well, the law works over one or two
//! parameters, against Theorem 1's boundary.
//!
//! A layer above [`crate::sim`] and [`crate::scenario`] and below the
//! renderer's glue, the app and the CLI; it knows nothing of GPUs or files.
//!
//! - [`Axis`]: `KEY=LO:HI:N`, linear or logarithmic; the pseudo-key `duty`
//!   (Δ/T) sets the width after the period.
//! - [`Sweep`]: a base scenario ([`crate::scenario::Template`]) and the axes;
//!   cell `i` is the base with `--set KEY=VALUE` for each axis.
//! - [`run_cells`] / [`for_each_cell`]: every cell on every core (rayon);
//!   a cell keeps its [`CellSummary`] only — exactly the numbers
//!   `intertrack simulate --json` reports, from the same integrator
//!   ([`crate::sim::simulate_into`] with no samples) — so memory does not
//!   grow with t_end, and the results do not depend on the thread count.
//! - [`boundary`]: the curves where (3.3) changes truth, both readings.
//! - [`table`]: the CSV, shard parts and their byte-exact merge.
//!
//! ```
//! use intertrack_core::atlas::{run_cells, Axis, Progress, Status, Sweep};
//! use intertrack_core::scenario::{Template, PAPER_TOML};
//! let base = Template::parse(PAPER_TOML, "paper.toml", &["theta0=2".into(), "t_end=5".into()]).unwrap();
//! let x = Axis::parse("--x", "period=0.08:0.2:3", false).unwrap();
//! let sweep = Sweep::new(base, x, None).unwrap();
//! let cells = run_cells(&sweep, &[0, 1, 2], 1, &Progress::new()).unwrap().unwrap();
//! assert!(cells.iter().all(|c| c.status != Status::Invalid));
//! ```

mod axis;
mod boundary;
mod metric;
mod run;
mod sweep;
pub mod table;

pub use axis::{Axis, MAX_AXIS_CELLS};
pub use boundary::{boundary, Boundary, Curves, BOUNDARY_RESOLUTION};
pub use metric::Metric;
pub use run::{
    for_each_cell, run_cell, run_cells, run_scenario, Cell, CellSummary, Progress, Status,
};
pub use sweep::{Shard, Sweep, DUTY, MAX_CELLS};

use crate::scenario::ScenarioError;

/// Why a sweep could not be set up or merged.
#[derive(Debug, thiserror::Error)]
pub enum AtlasError {
    /// A command-line argument breaks a rule.
    #[error("{arg}: {rule}")]
    BadArgument {
        /// The argument as given.
        arg: String,
        /// The rule it breaks.
        rule: String,
    },
    /// The base scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A shard part cannot be merged.
    #[error("part {part}: {rule}")]
    BadPart {
        /// The part's file name.
        part: String,
        /// What is wrong with it.
        rule: String,
    },
    /// The worker threads could not be started.
    #[error("cannot start worker threads: {0}")]
    Threads(String),
}

/// The sweepable keys: every numeric scenario key (dotted), plus `duty`.
/// Keys whose value is a string, a list or an integer are left out.
///
/// ```
/// let keys = intertrack_core::atlas::sweepable_keys(&intertrack_core::scenario::Scenario::paper());
/// assert!(keys.contains(&"schedule.period".to_string()));
/// assert!(keys.contains(&"duty".to_string()));
/// assert!(!keys.contains(&"controller.set".to_string()));
/// ```
pub fn sweepable_keys(base: &crate::scenario::Scenario) -> Vec<String> {
    let Ok(table) = toml::from_str::<toml::Table>(&base.to_toml()) else {
        return vec![DUTY.to_string()];
    };
    let mut keys: Vec<String> = crate::scenario::known_keys()
        .iter()
        .filter(|key| {
            let Some((section, field)) = key.split_once('.') else {
                return false;
            };
            // Numeric (a float) in the base as the schema writes it.
            matches!(
                table.get(section).and_then(|s| s.get(field)),
                Some(toml::Value::Float(_))
            )
        })
        .map(|k| k.to_string())
        .collect();
    if matches!(base.problem.schedule, crate::sim::Schedule::Periodic { .. }) {
        keys.push(DUTY.to_string());
    }
    keys
}
