//! The resource comparison: is intermittent control worth it?
//!
//! A layer beside [`crate::atlas`] (on [`crate::scenario`], [`crate::atlas`]
//! and [`crate::jobs`]); no rendering, no I/O. A [`Plan`] is a base scenario
//! (a [`Template`]: the file and the user's `--set`s), the [`Variant`]s to
//! run on it, and the [`VariantSweep`]s to trace as curves. Each variant is a
//! list of scenario overrides ([`Builtin::sets`]) applied on top of the base,
//! then the variant's own `:K=V` overrides.
//!
//! So that the resource axis means the same for every variant, the digital
//! comparison (the default) runs every variant on a digital controller at
//! the scenario's `digital.sample_period` ([`Plan::sample_period`];
//! [`DEFAULT_SAMPLE_PERIOD`] where the scenario has none, keeping the
//! scenario's delay and noise where it has them). The continuous-time
//! comparison ([`Time::Continuous`]) removes the scenario's `[digital]`:
//! the laws run as ideal continuous-time laws, and only the variants that
//! are digital by definition (`event`, `sampled`) get a fresh `[digital]`
//! at the comparison's Ts (without the scenario's delay and noise).
//!
//! [`run`] runs every run of the plan on [`crate::jobs::workers`] threads
//! and returns one [`Row`] per run in plan order (variants first, in order,
//! then each sweep's points); each row's cell is exactly what
//! `intertrack simulate --json` reports for the same overrides
//! ([`crate::atlas::run_scenario`]), so no byte of [`csv`] depends on the
//! thread count.
//!
//! ```
//! use intertrack_core::compare::{self, Plan, Time, Variant, VariantSweep};
//! use intertrack_core::jobs::Progress;
//! use intertrack_core::scenario::{Template, PAPER_TOML};
//! let base = Template::parse(PAPER_TOML, "paper.toml", &["theta0=2".into(), "t_end=2".into()]).unwrap();
//! let variants = vec![Variant::parse("paper").unwrap(), Variant::parse("continuous").unwrap()];
//! let sweeps = vec![VariantSweep::parse("paper:duty=0.2:0.8:3").unwrap()];
//! let plan = Plan::new(&base, variants, sweeps, Time::Digital).unwrap();
//! assert_eq!(plan.sample_period(), 0.001);
//! let rows = compare::run(&plan, 1, &Progress::new()).unwrap().unwrap();
//! assert_eq!(rows.len(), 5);
//! let csv = String::from_utf8(compare::csv(&plan, &rows)).unwrap();
//! assert!(csv.starts_with("variant,key,value,status,"));
//! assert!(csv.lines().nth(3).unwrap().starts_with("paper,duty,0.2,"));
//! ```

mod variant;

pub use variant::{
    Builtin, Variant, VariantSweep, EVENT_EPSILON, EVENT_MIN_INTERVAL, EVENT_SIGMA, SAMPLED_FACTOR,
};

use rayon::prelude::*;

use crate::atlas::{self, table, AtlasError, Axis, Cell, Status, Sweep};
use crate::jobs::Progress;
use crate::output::push_f64;
use crate::scenario::{resolve_key, Scenario, ScenarioError, Template};

/// The comparison's sample period where the scenario has no `[digital]` (s).
pub const DEFAULT_SAMPLE_PERIOD: f64 = 0.001;

/// Most runs in one comparison.
pub const MAX_RUNS: usize = 100_000;

/// The columns before the atlas's metric columns.
pub const LEAD_COLUMNS: &str = "variant,key,value";

/// Why a comparison could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// A command-line argument breaks a rule.
    #[error("{arg}: {rule}")]
    BadArgument {
        /// The argument as given.
        arg: String,
        /// The rule it breaks.
        rule: String,
    },
    /// A variant's scenario is invalid.
    #[error("variant `{variant}`: {reason}")]
    Variant {
        /// The variant's label (or the sweep as typed).
        variant: String,
        /// What is wrong with its scenario.
        reason: ScenarioError,
    },
    /// A swept variant: every point is invalid.
    #[error("--sweep-variant {spec}: every one of the {n} points is invalid; the first: {reason}")]
    AllInvalid {
        /// The sweep as typed.
        spec: String,
        /// Number of points.
        n: usize,
        /// Why the first point is invalid.
        reason: String,
    },
    /// The base scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// An error of the atlas machinery (threads).
    #[error(transparent)]
    Atlas(#[from] AtlasError),
}

/// Which comparison: digital controllers at one Ts, or the ideal laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Time {
    /// Every variant on a digital controller at the comparison's Ts.
    Digital,
    /// The ideal continuous-time laws (the scenario's `[digital]` removed;
    /// `event` and `sampled` get their own).
    Continuous,
}

/// Where the comparison's Ts comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleSource {
    /// The scenario's `digital.sample_period` (after the user's `--set`s).
    Scenario,
    /// [`DEFAULT_SAMPLE_PERIOD`]: the scenario has no `[digital]`.
    Default,
}

/// One variant of a plan, made: its overrides and its template (the base
/// with them applied), and for a swept variant the sweep of its key.
#[derive(Clone, Debug)]
pub struct Entry {
    /// The variant as given.
    pub variant: Variant,
    /// Every override applied to the base's text after the user's `--set`s:
    /// the comparison's, the variant's built-in ones, then its own.
    pub sets: Vec<String>,
    /// The variant's scenario (the sweep's base for a swept variant).
    pub template: Template,
    /// The swept key and its values; `None`: one run.
    pub sweep: Option<Sweep>,
    /// The sweep as typed (`--sweep-variant` argument), if swept.
    pub spec: Option<String>,
}

impl Entry {
    /// Number of runs: 1, or the sweep's points.
    pub fn runs(&self) -> usize {
        self.sweep.as_ref().map_or(1, Sweep::cell_count)
    }
}

/// A comparison: the variants made on one base, ready to run.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The variants, then the swept variants, in order.
    pub entries: Vec<Entry>,
    time: Time,
    sample_period: f64,
    source: SampleSource,
    dropped_digital: bool,
    /// Any sweep, to format the metric fields of a row with the atlas's
    /// [`table::push_row`].
    format: Sweep,
}

impl Plan {
    /// Makes every variant on `base` (the scenario and the user's `--set`s)
    /// and checks it: each variant's scenario is valid and within the limits
    /// (an error names the variant), each sweep's key is a numeric key (or
    /// `duty`), two variants have different labels, at most [`MAX_RUNS`]
    /// runs. With `time` continuous, a user `--set` of a `digital.` key is
    /// refused (there is no digital controller to set).
    pub fn new(
        base: &Template,
        variants: Vec<Variant>,
        sweeps: Vec<VariantSweep>,
        time: Time,
    ) -> Result<Plan, CompareError> {
        let scenario = base.base();
        let (sample_period, source) = match &scenario.problem.digital {
            Some(d) => (d.sample_period, SampleSource::Scenario),
            None => (DEFAULT_SAMPLE_PERIOD, SampleSource::Default),
        };
        let period = scenario.problem.schedule.period();
        // The text the variants are made from, and the comparison's own sets.
        let (text, comparison_sets, dropped_digital) = match time {
            Time::Digital => {
                let sets = match source {
                    SampleSource::Scenario => Vec::new(),
                    SampleSource::Default => {
                        vec![format!("digital.sample_period={sample_period:?}")]
                    }
                };
                (base.text().to_string(), sets, false)
            }
            Time::Continuous => {
                if let Some(set) = base.sets().iter().find(|s| {
                    let key = s.split_once('=').map_or(s.as_str(), |(k, _)| k).trim();
                    resolve_key(key).is_some_and(|k| k.starts_with("digital."))
                }) {
                    return Err(CompareError::BadArgument {
                        arg: format!("--set {set}"),
                        rule: "--continuous-time compares the laws without a digital controller; give digital keys to a variant (event:digital.sample_period=…) or leave out --continuous-time".to_string(),
                    });
                }
                let (text, dropped) = without_digital(base.text());
                (text, Vec::new(), dropped)
            }
        };
        let digital = time == Time::Digital;
        let make =
            |variant: &Variant, name: &str| -> Result<(Vec<String>, Template), CompareError> {
                let mut sets = comparison_sets.clone();
                sets.extend(variant.builtin.sets(sample_period, digital, period));
                sets.extend(variant.sets.iter().cloned());
                let all: Vec<String> = base.sets().iter().chain(&sets).cloned().collect();
                let err = |reason| CompareError::Variant {
                    variant: name.to_string(),
                    reason,
                };
                let template = Template::parse(&text, base.origin(), &all).map_err(err)?;
                Ok((sets, template))
            };
        let mut entries = Vec::with_capacity(variants.len() + sweeps.len());
        for variant in variants {
            if let Some(e) = entries
                .iter()
                .find(|e: &&Entry| e.variant.label == variant.label)
            {
                return Err(CompareError::BadArgument {
                    arg: format!("--variant {}", variant.label),
                    rule: format!("given twice (as `{}`)", e.variant.label),
                });
            }
            let (sets, template) = make(&variant, &variant.label)?;
            template
                .base()
                .check_limits(template.origin())
                .map_err(|reason| CompareError::Variant {
                    variant: variant.label.clone(),
                    reason,
                })?;
            entries.push(Entry {
                variant,
                sets,
                template,
                sweep: None,
                spec: None,
            });
        }
        for s in sweeps {
            let (sets, template) = make(&s.variant, &s.spec)?;
            let sweep =
                Sweep::new(template.clone(), s.axis.clone(), None).map_err(|e| match e {
                    AtlasError::BadArgument { rule, .. } => CompareError::BadArgument {
                        arg: format!("--sweep-variant {}", s.spec),
                        rule,
                    },
                    other => CompareError::Atlas(other),
                })?;
            entries.push(Entry {
                variant: s.variant,
                sets,
                template,
                sweep: Some(sweep),
                spec: Some(s.spec),
            });
        }
        let runs: usize = entries.iter().map(Entry::runs).sum();
        if runs > MAX_RUNS {
            return Err(CompareError::BadArgument {
                arg: "--sweep-variant".to_string(),
                rule: format!("{runs} runs in all; at most {MAX_RUNS} are allowed"),
            });
        }
        let format = Sweep::new(
            base.clone(),
            Axis {
                key: "t_end".to_string(),
                lo: 1.0,
                hi: 2.0,
                n: 2,
                log: false,
            },
            None,
        )?;
        Ok(Plan {
            entries,
            time,
            sample_period,
            source,
            dropped_digital,
            format,
        })
    }

    /// The comparison's Ts (s): the scenario's `digital.sample_period`, or
    /// [`DEFAULT_SAMPLE_PERIOD`].
    pub fn sample_period(&self) -> f64 {
        self.sample_period
    }

    /// Where [`Plan::sample_period`] comes from.
    pub fn sample_source(&self) -> SampleSource {
        self.source
    }

    /// Digital or continuous time.
    pub fn time(&self) -> Time {
        self.time
    }

    /// Whether the continuous-time comparison removed the scenario's own
    /// `[digital]` section.
    pub fn dropped_digital(&self) -> bool {
        self.dropped_digital
    }

    /// Number of runs: one per variant, one per point of each sweep.
    pub fn run_count(&self) -> usize {
        self.entries.iter().map(Entry::runs).sum()
    }

    /// Every run as (entry, point): `None` for a variant's one run.
    fn jobs(&self) -> Vec<(usize, Option<usize>)> {
        let mut jobs = Vec::with_capacity(self.run_count());
        for (k, e) in self.entries.iter().enumerate() {
            match &e.sweep {
                None => jobs.push((k, None)),
                Some(s) => jobs.extend((0..s.cell_count()).map(|i| (k, Some(i)))),
            }
        }
        jobs
    }
}

/// The scenario text without its `[digital]` section (and whether it had
/// one); the text itself when it has none.
fn without_digital(text: &str) -> (String, bool) {
    let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
        return (text.to_string(), false);
    };
    if table.remove("digital").is_none() {
        return (text.to_string(), false);
    }
    match toml::to_string(&table) {
        Ok(text) => (text, true),
        Err(_) => (text.to_string(), false),
    }
}

/// The result of one run of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Index into [`Plan::entries`].
    pub entry: usize,
    /// The variant's label.
    pub variant: String,
    /// The swept key and its value at this point; `None` for a variant's run.
    pub point: Option<(String, f64)>,
    /// The point's index along the sweep; `None` for a variant's run.
    pub index: Option<usize>,
    /// The run's result: status and the atlas's summary (the numbers of
    /// `simulate --json`).
    pub cell: Cell,
}

/// Splits `variants` into those that can each be made on `base` (in their
/// order) and each that cannot with its error: a law the scenario rules out
/// (the impulsive one under actuator limits, say) can be left out of a
/// comparison instead of failing it.
pub fn makeable(
    base: &Template,
    variants: Vec<Variant>,
    time: Time,
) -> (Vec<Variant>, Vec<(Variant, CompareError)>) {
    let (mut kept, mut left_out) = (Vec::new(), Vec::new());
    for v in variants {
        match Plan::new(base, vec![v.clone()], Vec::new(), time) {
            Ok(_) => kept.push(v),
            Err(e) => left_out.push((v, e)),
        }
    }
    (kept, left_out)
}

/// Runs every run of `plan` on `threads` workers (0: one per core; see
/// [`crate::jobs::workers`]) and returns one row per run in plan order. The
/// rows do not depend on the thread count. With `progress` cancelled,
/// returns `Ok(None)`; a sweep whose every point is invalid is an error.
pub fn run(
    plan: &Plan,
    threads: usize,
    progress: &Progress,
) -> Result<Option<Vec<Row>>, CompareError> {
    let jobs = plan.jobs();
    let pool = crate::jobs::pool(crate::jobs::workers(threads, jobs.len()))
        .map_err(AtlasError::Threads)?;
    let cells: Vec<Option<Cell>> = pool.install(|| {
        jobs.par_iter()
            .with_max_len(1)
            .map(|&(k, point)| {
                if progress.cancelled() {
                    return None;
                }
                let entry = &plan.entries[k];
                let cell = match (&entry.sweep, point) {
                    (Some(sweep), Some(i)) => atlas::run_cell(sweep, i),
                    _ => atlas::run_scenario(entry.template.base()),
                };
                progress.finished_one();
                Some(cell)
            })
            .collect()
    });
    let Some(cells) = cells.into_iter().collect::<Option<Vec<Cell>>>() else {
        return Ok(None);
    };
    let rows: Vec<Row> = jobs
        .iter()
        .zip(cells)
        .map(|(&(k, index), cell)| {
            let entry = &plan.entries[k];
            let point = match (&entry.sweep, index) {
                (Some(s), Some(i)) => Some((s.x.key.clone(), s.values(i).0)),
                _ => None,
            };
            Row {
                entry: k,
                variant: entry.variant.label.clone(),
                point,
                index: entry.sweep.as_ref().and(index),
                cell,
            }
        })
        .collect();
    for (k, e) in plan.entries.iter().enumerate() {
        let (Some(sweep), Some(spec)) = (&e.sweep, &e.spec) else {
            continue;
        };
        let mut points = rows.iter().filter(|r| r.entry == k);
        if points.clone().all(|r| r.cell.status == Status::Invalid) {
            return Err(CompareError::AllInvalid {
                spec: spec.clone(),
                n: sweep.cell_count(),
                reason: points
                    .next()
                    .and_then(|r| r.cell.reason.clone())
                    .unwrap_or_default(),
            });
        }
    }
    Ok(Some(rows))
}

/// The CSV header: `variant,key,value`, then the atlas's metric columns
/// ([`table::METRIC_COLUMNS`], `status` first).
pub fn header() -> String {
    format!("{LEAD_COLUMNS},{}", table::METRIC_COLUMNS)
}

/// `text` as one CSV field: quoted (quotes doubled) where it holds a comma,
/// a quote or a line break.
fn push_field(buf: &mut Vec<u8>, text: &str) {
    if text.contains([',', '"', '\n', '\r']) {
        buf.push(b'"');
        buf.extend_from_slice(text.replace('"', "\"\"").as_bytes());
        buf.push(b'"');
    } else {
        buf.extend_from_slice(text.as_bytes());
    }
}

/// Appends the CSV row of `row`: its variant, key and value (empty for a
/// variant's one run), then the metric fields exactly as the atlas writes
/// them (its [`table::push_row`] after the axis value), so every metric
/// column of `sweep` appears here too.
pub fn push_row(buf: &mut Vec<u8>, plan: &Plan, row: &Row, fmt: &mut ryu::Buffer) {
    push_field(buf, &row.variant);
    buf.push(b',');
    let mut fields = Vec::with_capacity(160);
    table::push_row(&mut fields, &plan.format, 0, &row.cell, fmt);
    // Drop the axis value (a number: no comma) and its comma.
    let metrics = fields
        .iter()
        .position(|&b| b == b',')
        .map_or(&fields[..], |i| &fields[i + 1..]);
    match &row.point {
        Some((key, value)) => {
            push_field(buf, key);
            buf.push(b',');
            push_f64(buf, *value, fmt);
            buf.push(b',');
        }
        None => buf.extend_from_slice(b",,"),
    }
    buf.extend_from_slice(metrics);
}

/// The whole CSV: the header and one row per run, in plan order.
pub fn csv(plan: &Plan, rows: &[Row]) -> Vec<u8> {
    let mut out = header().into_bytes();
    out.push(b'\n');
    let mut fmt = ryu::Buffer::new();
    for row in rows {
        push_row(&mut out, plan, row, &mut fmt);
    }
    out
}

/// The validated scenario a row's numbers come from (for a display that
/// opens one run): the variant's, or its sweep's point; `None` for a row
/// of another plan.
pub fn scenario(plan: &Plan, row: &Row) -> Option<Result<Scenario, ScenarioError>> {
    let e = plan.entries.get(row.entry)?;
    Some(match (&e.sweep, row.index) {
        (Some(s), Some(i)) => s.scenario(i),
        _ => Ok(e.template.base().clone()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atlas::CellSummary;
    use crate::scenario::PAPER_TOML;
    use crate::sim::simulate;

    fn base(sets: &[&str]) -> Template {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Template::parse(PAPER_TOML, "paper.toml", &sets).unwrap()
    }

    fn variants(specs: &[&str]) -> Vec<Variant> {
        specs.iter().map(|s| Variant::parse(s).unwrap()).collect()
    }

    #[test]
    fn the_digital_comparison_adds_ts_or_keeps_the_scenarios() {
        let plan = Plan::new(
            &base(&["t_end=1"]),
            variants(&["paper", "sampled"]),
            vec![],
            Time::Digital,
        )
        .unwrap();
        assert_eq!(plan.sample_source(), SampleSource::Default);
        assert_eq!(plan.entries[0].sets, ["digital.sample_period=0.001"]);
        let d = |e: &Entry| e.template.base().problem.digital.map(|d| d.sample_period);
        assert_eq!(d(&plan.entries[0]), Some(0.001));
        assert_eq!(d(&plan.entries[1]), Some(0.01));
        // A scenario with [digital]: its Ts, delay and noise are kept.
        let b = base(&[
            "t_end=1",
            "digital.sample_period=0.004",
            "digital.delay=0.002",
        ]);
        let plan = Plan::new(
            &b,
            variants(&["continuous", "sampled:digital.sample_period=0.05"]),
            vec![],
            Time::Digital,
        )
        .unwrap();
        assert_eq!(
            (plan.sample_period(), plan.sample_source()),
            (0.004, SampleSource::Scenario)
        );
        let g = plan.entries[0].template.base().problem.digital.unwrap();
        assert_eq!((g.sample_period, g.delay), (0.004, 0.002));
        let g = plan.entries[1].template.base().problem.digital.unwrap();
        assert_eq!((g.sample_period, g.delay), (0.05, 0.002));
    }

    #[test]
    fn the_continuous_time_comparison_removes_the_digital_controller() {
        let b = base(&["t_end=1"]);
        let plan = Plan::new(
            &b,
            variants(&["paper", "sampled"]),
            vec![],
            Time::Continuous,
        )
        .unwrap();
        assert!(plan.entries[0].template.base().problem.digital.is_none());
        assert!(!plan.dropped_digital());
        // Sampled is digital by definition: 10 × the default Ts.
        let g = plan.entries[1].template.base().problem.digital.unwrap();
        assert_eq!(g.sample_period, 0.01);
        // A scenario's own [digital] is removed (and said so).
        let text = format!("{PAPER_TOML}\n[digital]\nsample_period = 0.02\ndelay = 0.01\n");
        let b = Template::parse(&text, "d.toml", &[]).unwrap();
        let plan = Plan::new(
            &b,
            variants(&["paper", "sampled"]),
            vec![],
            Time::Continuous,
        )
        .unwrap();
        assert!(plan.dropped_digital());
        assert!(plan.entries[0].template.base().problem.digital.is_none());
        let g = plan.entries[1].template.base().problem.digital.unwrap();
        assert_eq!((g.sample_period, g.delay), (0.2, 0.0));
        // A user's digital key makes no sense there.
        let b = base(&["delay=0.001", "sample_period=0.01"]);
        let e = Plan::new(&b, variants(&["paper"]), vec![], Time::Continuous).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--set delay=0.001: --continuous-time"),
            "{e}"
        );
    }

    #[test]
    fn bad_variants_are_errors_naming_the_variant() {
        let b = base(&["t_end=1"]);
        let e = Plan::new(&b, variants(&["paper:rho=-1"]), vec![], Time::Digital).unwrap_err();
        assert!(e.to_string().starts_with("variant `paper:rho=-1`: "), "{e}");
        let e = Plan::new(&b, variants(&["paper:nokey=1"]), vec![], Time::Digital).unwrap_err();
        assert!(e.to_string().contains("unknown key `nokey`"), "{e}");
        let e = Plan::new(&b, variants(&["paper", "paper"]), vec![], Time::Digital).unwrap_err();
        assert!(e.to_string().contains("given twice"), "{e}");
        let s = VariantSweep::parse("paper:nokey=0:1:3").unwrap();
        let e = Plan::new(&b, vec![], vec![s], Time::Digital).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--sweep-variant paper:nokey=0:1:3: unknown key"),
            "{e}"
        );
    }

    #[test]
    fn a_sweep_of_invalid_points_only_is_an_error() {
        let b = base(&["t_end=1"]);
        // width = duty × T ≥ T is invalid at every point.
        let s = VariantSweep::parse("paper:duty=1.5:2:3").unwrap();
        let plan = Plan::new(&b, vec![], vec![s], Time::Digital).unwrap();
        let e = run(&plan, 1, &Progress::new()).unwrap_err();
        assert!(matches!(e, CompareError::AllInvalid { n: 3, .. }), "{e}");
    }

    #[test]
    fn rows_are_the_single_runs_in_plan_order_on_any_thread_count() {
        let b = base(&["theta0=2", "t_end=3"]);
        let sweeps = vec![
            VariantSweep::parse("sampled:digital.sample_period=0.002:0.05:4").unwrap(),
            VariantSweep::parse("paper:duty=0.2:0.9:3").unwrap(),
        ];
        let plan = Plan::new(
            &b,
            variants(&["paper", "continuous", "sampled"]),
            sweeps,
            Time::Digital,
        )
        .unwrap();
        assert_eq!(plan.run_count(), 10);
        let one = run(&plan, 1, &Progress::new()).unwrap().unwrap();
        let two = run(&plan, 2, &Progress::new()).unwrap().unwrap();
        assert_eq!(csv(&plan, &one), csv(&plan, &two));
        let labels: Vec<&str> = one.iter().map(|r| r.variant.as_str()).collect();
        assert_eq!(
            labels,
            [
                "paper",
                "continuous",
                "sampled",
                "sampled",
                "sampled",
                "sampled",
                "sampled",
                "paper",
                "paper",
                "paper"
            ]
        );
        // Each row is the single run of its scenario, made the way a user
        // types it: the base's sets, then the entry's, then the point's.
        for row in &one {
            let e = &plan.entries[row.entry];
            let mut sets: Vec<String> = vec!["theta0=2".into(), "t_end=3".into()];
            sets.extend(e.sets.iter().cloned());
            if let (Some(s), Some((_, v)), Some(i)) = (&e.sweep, &row.point, row.index) {
                assert_eq!(s.values(i).0, *v);
                sets.extend(s.cell_sets(i));
            }
            let s = Scenario::from_toml_str(PAPER_TOML, "paper.toml", &sets).unwrap();
            let made = scenario(&plan, row).unwrap().unwrap();
            assert_eq!((&made.problem, &made.options), (&s.problem, &s.options));
            let want = CellSummary::of(&simulate(&s.problem, &s.options).unwrap(), s.options.t_end);
            assert_eq!(row.cell.summary.as_ref(), Some(&want), "{}", row.variant);
        }
        // The variants differ where their laws do.
        assert_ne!(one[0].cell.summary, one[1].cell.summary);
        assert_ne!(one[0].cell.summary, one[2].cell.summary);
    }

    #[test]
    fn cancelled_runs_return_none() {
        let plan = Plan::new(
            &base(&["t_end=1"]),
            variants(&["paper"]),
            vec![],
            Time::Digital,
        )
        .unwrap();
        let p = Progress::new();
        p.cancel();
        assert!(run(&plan, 1, &p).unwrap().is_none());
    }

    #[test]
    fn rows_carry_the_atlas_metric_fields_after_variant_key_value() {
        let b = base(&["theta0=2", "t_end=2"]);
        let plan = Plan::new(
            &b,
            variants(&["paper:rho=12,k1=0.3"]),
            vec![VariantSweep::parse("paper:rho=4:16:2").unwrap()],
            Time::Digital,
        )
        .unwrap();
        let rows = run(&plan, 1, &Progress::new()).unwrap().unwrap();
        let text = String::from_utf8(csv(&plan, &rows)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            format!("variant,key,value,{}", table::METRIC_COLUMNS)
        );
        let n = lines[0].split(',').count();
        assert!(
            lines[1].starts_with("\"paper:rho=12,k1=0.3\",,,"),
            "{}",
            lines[1]
        );
        assert!(lines[2].starts_with("paper,rho,4.0,"), "{}", lines[2]);
        assert!(lines[3].starts_with("paper,rho,16.0,"), "{}", lines[3]);
        // The metric fields are the atlas's row for the same cell.
        let sweep = plan.entries[1].sweep.as_ref().unwrap();
        let atlas_rows = String::from_utf8(table::rows(
            sweep,
            0,
            &[rows[1].cell.clone(), rows[2].cell.clone()],
        ))
        .unwrap();
        for (line, atlas) in lines[2..].iter().zip(atlas_rows.lines()) {
            assert_eq!(
                line.split_once(',').unwrap().1.split_once(',').unwrap().1,
                atlas
            );
            assert_eq!(line.split(',').count(), n);
        }
    }

    /// Runs `spec` and `paper` on θ0 = 2 over 3 s and returns their rows.
    fn against_paper(spec: &str) -> (Row, Row) {
        let b = base(&["theta0=2", "t_end=3"]);
        let plan = Plan::new(&b, variants(&["paper", spec]), vec![], Time::Digital).unwrap();
        let mut rows = run(&plan, 1, &Progress::new()).unwrap().unwrap();
        let v = rows.pop().unwrap();
        (rows.pop().unwrap(), v)
    }

    #[test]
    fn intermittent_everywhere_differs_from_the_paper_inside_the_set() {
        let (paper, v) = against_paper("intermittent-everywhere");
        assert_ne!(paper.cell.summary, v.cell.summary);
        let (p, e) = (paper.cell.summary.unwrap(), v.cell.summary.unwrap());
        assert!(e.active_fraction < p.active_fraction, "{e:?} vs {p:?}");
    }

    #[test]
    fn event_triggering_is_its_own_variant_and_sweeps_along_sigma() {
        let (paper, v) = against_paper("event");
        assert_ne!(paper.cell.summary, v.cell.summary);
        let b = base(&["theta0=2", "t_end=3"]);
        let s = VariantSweep::parse("event:digital.trigger_sigma=0.05:0.5:3").unwrap();
        let plan = Plan::new(&b, vec![], vec![s], Time::Digital).unwrap();
        let rows = run(&plan, 1, &Progress::new()).unwrap().unwrap();
        assert!(
            rows.iter().all(|r| r.cell.status != Status::Invalid),
            "{rows:?}"
        );
    }

    #[test]
    fn the_impulsive_schedule_is_its_own_variant() {
        let (paper, v) = against_paper("impulsive");
        assert_ne!(paper.cell.summary, v.cell.summary);
    }
}
