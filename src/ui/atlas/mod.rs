//! The Atlas panel's state, as plain Rust (no egui, winit or wgpu): which two
//! parameters are swept and how, the background [`job::Job`] filling the
//! cells (coarse grid first), the debounced restart when the base scenario
//! changes, and the [`HeatmapInput`] the app's heatmap texture is drawn
//! from. The egui view is [`view::atlas_window`].
//!
//! A cell is computed by [`atlas::run_cell`], the same code as `intertrack
//! sweep`; a click loads the cell's overrides into the model through
//! [`Model::edit`](super::Model::edit) (the usual full re-simulation).

pub mod job;
pub mod view;

use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use crate::atlas::{self, Axis, Boundary, Cell, Metric, Status, Sweep};
use crate::headless::atlas::{heatmap_input_with, BOUNDARY_RESOLUTION};
use crate::render::heatmap::{HeatValue, HeatmapInput, StatusStyle};
use crate::render::Rgba;
use crate::scenario::{resolve_key, Scenario, Template};
use job::{stand_in, Job};

/// How long the base must stay unchanged before the atlas restarts.
pub const DEBOUNCE: Duration = Duration::from_millis(300);
/// Legend name of cells not computed yet.
pub const PENDING: &str = "computing…";

/// One axis as edited in the panel.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisEdit {
    /// A sweepable key (`duty`, a short `--set` name or a dotted key).
    pub key: String,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of cells.
    pub n: usize,
    /// Logarithmic spacing.
    pub log: bool,
}

impl AxisEdit {
    fn axis(&self, flag: &str) -> Result<Axis, String> {
        Axis::parse(
            flag,
            &format!("{}={:?}:{:?}:{}", self.key, self.lo, self.hi, self.n),
            self.log,
        )
        .map_err(|e| e.to_string())
    }
}

/// What a running atlas computes: the axes and the base it was started from.
#[derive(Clone, Debug, PartialEq)]
struct Spec {
    x: AxisEdit,
    y: AxisEdit,
    threads: usize,
    /// The base scenario's TOML without the swept keys.
    base_key: String,
}

struct Running {
    spec: Spec,
    sweep: Arc<Sweep>,
    job: Job<Cell>,
    boundary: Option<Boundary>,
    boundary_rx: Option<mpsc::Receiver<Boundary>>,
    logged: bool,
    /// Frames (updates) while the cells filled, and the longest gap
    /// between two of them: how the window kept drawing.
    frames: u32,
    last_frame: Instant,
    longest_gap: Duration,
}

/// The Atlas panel's state.
pub struct AtlasState {
    /// Whether the panel is shown (and its atlas kept up to date).
    pub open: bool,
    /// The horizontal axis.
    pub x: AxisEdit,
    /// The vertical axis.
    pub y: AxisEdit,
    /// The metric coloured.
    pub metric: Metric,
    /// Worker threads (0: one per core but one, at least one).
    pub threads: usize,
    /// Where exports go (`.csv` and `.png` are appended to this stem).
    pub export_stem: String,
    /// The last error or export message.
    pub message: Option<String>,
    /// Bumped whenever [`AtlasState::input`] changes (the texture is redrawn).
    pub revision: u64,
    running: Option<Running>,
    /// The spec whose sweep could not be made (not retried until it changes).
    failed: Option<Spec>,
    /// What the last update wanted (changes restart the debounce).
    last_wanted: Option<Spec>,
    /// A restart is due this long after the last change.
    restart_at: Option<Instant>,
    /// What the model looked like when last seen: revision, base key, the
    /// current point in the plane and the sweepable keys.
    seen_revision: Option<u64>,
    base_key: String,
    point: Option<[f64; 2]>,
    keys: Vec<String>,
    input: Option<HeatmapInput>,
    timing_log: bool,
}

impl Default for AtlasState {
    fn default() -> Self {
        AtlasState {
            open: false,
            x: AxisEdit {
                key: "period".into(),
                lo: 0.05,
                hi: 1.0,
                n: 32,
                log: false,
            },
            y: AxisEdit {
                key: atlas::DUTY.into(),
                lo: 0.05,
                hi: 0.95,
                n: 32,
                log: false,
            },
            metric: Metric::FirstEntryTime,
            threads: 0,
            export_stem: "intertrack-atlas".into(),
            message: None,
            revision: 0,
            running: None,
            failed: None,
            last_wanted: None,
            restart_at: None,
            seen_revision: None,
            base_key: String::new(),
            point: None,
            keys: Vec::new(),
            input: None,
            timing_log: std::env::var_os("INTERTRACK_TIMING").is_some(),
        }
    }
}

/// A clone has the same settings and no computation: its atlas is computed
/// afresh when it is next updated.
impl Clone for AtlasState {
    fn clone(&self) -> Self {
        AtlasState {
            open: self.open,
            x: self.x.clone(),
            y: self.y.clone(),
            metric: self.metric,
            threads: self.threads,
            export_stem: self.export_stem.clone(),
            message: self.message.clone(),
            ..AtlasState::default()
        }
    }
}

impl std::fmt::Debug for AtlasState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("AtlasState")
            .field("open", &self.open)
            .field("x", &self.x)
            .field("y", &self.y)
            .field("metric", &self.metric)
            .field("progress", &self.progress())
            .finish_non_exhaustive()
    }
}

/// The dotted keys an axis key writes (`duty` writes `schedule.width`).
fn written_keys(key: &str) -> Vec<&'static str> {
    if key == atlas::DUTY {
        vec!["schedule.width"]
    } else {
        resolve_key(key).into_iter().collect()
    }
}

/// The scenario's TOML without the keys the axes write: equal for two
/// scenarios that differ only in the swept parameters.
fn base_key(scenario: &Scenario, x: &str, y: &str) -> String {
    let text = scenario.to_toml();
    let Ok(mut table) = toml::from_str::<toml::Table>(&text) else {
        return text;
    };
    for dotted in written_keys(x).into_iter().chain(written_keys(y)) {
        if let Some((section, field)) = dotted.split_once('.') {
            if let Some(toml::Value::Table(t)) = table.get_mut(section) {
                t.remove(field);
            }
        }
    }
    table.to_string()
}

/// Drops legend entries that no cell uses (the pending cells' placeholders
/// were counted by the legend) and renumbers the cells' statuses.
fn prune_statuses(input: &mut HeatmapInput) {
    let used: Vec<usize> = (0..input.statuses.len())
        .filter(|k| {
            input
                .values
                .iter()
                .any(|v| matches!(v, HeatValue::Status(s) if s == k))
        })
        .collect();
    input.statuses = used.iter().map(|&k| input.statuses[k].clone()).collect();
    for v in &mut input.values {
        if let HeatValue::Status(s) = v {
            *s = used.iter().position(|u| u == s).unwrap_or(0);
        }
    }
}

impl AtlasState {
    /// Axes around the scenario's current values: period from T/4 to 2.5 T
    /// (linear) against the duty cycle from 0.05 to 0.95, 32 × 32.
    pub fn around(&mut self, scenario: &Scenario) {
        let t = scenario.problem.schedule.period();
        self.x = AxisEdit {
            key: "period".into(),
            lo: 0.25 * t,
            hi: 2.5 * t,
            n: 32,
            log: false,
        };
        self.y = AxisEdit {
            key: atlas::DUTY.into(),
            lo: 0.05,
            hi: 0.95,
            n: 32,
            log: false,
        };
    }

    /// Opens the panel with axes around `scenario`'s values.
    pub fn open_around(&mut self, scenario: &Scenario) {
        self.around(scenario);
        self.open = true;
        self.restart_at = Some(Instant::now());
    }

    /// The keys the axes can sweep (for the model last seen).
    pub fn sweepable_keys(&self) -> &[String] {
        &self.keys
    }

    /// The heatmap as it stands (coarse cells stand in for pending ones).
    pub fn input(&self) -> Option<&HeatmapInput> {
        self.input.as_ref()
    }

    /// Cells computed and cells in all, and the fill time once complete.
    pub fn progress(&self) -> Option<(usize, usize, Option<Duration>)> {
        self.running.as_ref().map(|r| {
            let (done, total) = r.job.progress();
            (done, total, r.job.finished())
        })
    }

    /// Whether cells are still being computed.
    pub fn busy(&self) -> bool {
        self.running.as_ref().is_some_and(|r| {
            (r.job.finished().is_none() && !r.job.cancelled())
                || (r.job.finished().is_some() && r.boundary.is_none())
        }) || self.restart_at.is_some()
    }

    /// Stops the computation (what is computed stays shown).
    pub fn cancel(&mut self) {
        if let Some(r) = &self.running {
            r.job.cancel();
        }
        self.restart_at = None;
    }

    /// Restarts at once (the Restart button).
    pub fn restart_now(&mut self) {
        self.restart_at = Some(Instant::now());
    }

    /// One frame's work (never waits): notices base changes (restart,
    /// debounced) and edited axes, starts the job when due, takes in the
    /// cells that arrived and rebuilds the heatmap when anything changed.
    pub fn update(&mut self, scenario: &Scenario, revision: u64, now: Instant) {
        if !self.open {
            return;
        }
        let mut changed = false;
        if self.seen_revision != Some(revision) {
            self.seen_revision = Some(revision);
            self.keys = atlas::sweepable_keys(scenario);
            self.base_key = base_key(scenario, &self.x.key, &self.y.key);
            let point = self.point_of(scenario);
            if point != self.point {
                self.point = point;
                changed = true;
            }
        }
        let wanted = Spec {
            x: self.x.clone(),
            y: self.y.clone(),
            threads: self.threads,
            base_key: self.base_key.clone(),
        };
        // Debounce: every change of what is wanted (an axis edit, a base
        // parameter) postpones the restart to DEBOUNCE after it; a restart
        // asked for now (opening, the Restart button) stays due.
        if self.last_wanted.as_ref() != Some(&wanted) {
            let stale = self.running.as_ref().is_none_or(|r| r.spec != wanted)
                && self.failed.as_ref() != Some(&wanted);
            let due_now = self.restart_at.is_some_and(|at| at <= now);
            if stale && !due_now {
                self.restart_at = Some(now + DEBOUNCE);
            }
            self.last_wanted = Some(wanted.clone());
        }
        if self.restart_at.is_some_and(|at| now >= at) {
            self.restart_at = None;
            self.start(scenario, wanted);
            changed = true;
        }
        if let Some(r) = &mut self.running {
            if r.job.finished().is_none() {
                let gap = now.saturating_duration_since(r.last_frame);
                r.longest_gap = r.longest_gap.max(gap);
                r.frames += 1;
                r.last_frame = now;
            }
            changed |= r.job.poll();
            // The (3.3) boundary is traced once the cells are in (on rayon's
            // pool, which would otherwise take the cores from the cells).
            if r.job.finished().is_some() && r.boundary.is_none() && r.boundary_rx.is_none() {
                let (tx, rx) = mpsc::channel();
                let sweep = r.sweep.clone();
                std::thread::spawn(move || {
                    let _ = tx.send(atlas::boundary(&sweep, BOUNDARY_RESOLUTION));
                });
                r.boundary_rx = Some(rx);
            }
            if let Some(rx) = &r.boundary_rx {
                if let Ok(b) = rx.try_recv() {
                    r.boundary = Some(b);
                    r.boundary_rx = None;
                    changed = true;
                }
            }
            if let (Some(took), false) = (r.job.finished(), r.logged) {
                r.logged = true;
                if self.timing_log {
                    let (n, _) = r.job.progress();
                    eprintln!(
                        "atlas: {n} cells ({}x{}) filled in {:.1} ms on {} threads ({:.0} cells/s); \
                         the window drew {} frames meanwhile, at most {:.1} ms apart",
                        r.sweep.nx(),
                        r.sweep.ny(),
                        took.as_secs_f64() * 1e3,
                        r.job.threads(),
                        n as f64 / took.as_secs_f64().max(1e-9),
                        r.frames,
                        r.longest_gap.as_secs_f64() * 1e3
                    );
                }
            }
        }
        if changed || self.input.is_none() {
            self.rebuild();
        }
    }

    /// Rebuilds the heatmap for a new metric (or other view change).
    pub fn rebuild(&mut self) {
        self.input = self.running.as_ref().map(|r| self.input_of(r));
        self.revision += 1;
    }

    /// The current model's point in the swept plane, if both keys have values.
    fn point_of(&self, scenario: &Scenario) -> Option<[f64; 2]> {
        let template = Template::parse(&scenario.to_toml(), "<app>", &[]).ok()?;
        let sweep = Sweep::new(
            template,
            self.x.axis("x").ok()?,
            Some(self.y.axis("y").ok()?),
        )
        .ok()?;
        match sweep.base_point() {
            (Some(x), Some(y)) => Some([x, y]),
            _ => None,
        }
    }

    fn start(&mut self, scenario: &Scenario, spec: Spec) {
        self.running = None;
        let made = (|| -> Result<Sweep, String> {
            let template =
                Template::parse(&scenario.to_toml(), "<app>", &[]).map_err(|e| e.to_string())?;
            Sweep::new(template, spec.x.axis("x")?, Some(spec.y.axis("y")?))
                .map_err(|e| e.to_string())
        })();
        let sweep = match made {
            Ok(s) => Arc::new(s),
            Err(e) => {
                self.message = Some(format!("error: {e}"));
                self.failed = Some(spec);
                return;
            }
        };
        self.message = None;
        self.failed = None;
        // By default one core is left to the UI thread (the window keeps
        // drawing while the cells fill).
        let threads = match spec.threads {
            0 => {
                std::thread::available_parallelism().map_or(1, |n| n.get().saturating_sub(1).max(1))
            }
            n => n,
        };
        let for_cells = sweep.clone();
        let job = Job::start(
            sweep.nx(),
            sweep.ny(),
            threads,
            Arc::new(move |i| atlas::run_cell(&for_cells, i)),
        );
        self.running = Some(Running {
            spec,
            sweep,
            job,
            boundary: None,
            boundary_rx: None,
            logged: false,
            frames: 0,
            last_frame: Instant::now(),
            longest_gap: Duration::ZERO,
        });
    }

    fn input_of(&self, r: &Running) -> HeatmapInput {
        let (nx, ny) = (r.sweep.nx(), r.sweep.ny());
        let results = r.job.results();
        let placeholder = Cell {
            status: Status::Invalid,
            summary: None,
            holds: None,
            reason: None,
        };
        let mut pending = Vec::new();
        let cells: Vec<Cell> = (0..nx * ny)
            .map(|i| {
                let (ix, iy) = (i % nx, i / nx);
                match stand_in(results, nx, ny, ix, iy) {
                    Some(c) => c.clone(),
                    None => {
                        pending.push(i);
                        placeholder.clone()
                    }
                }
            })
            .collect();
        let boundary = r.boundary.clone().unwrap_or_default();
        let mut input = heatmap_input_with(&r.sweep, &cells, self.metric, &boundary);
        if !pending.is_empty() {
            let k = input.statuses.len();
            input.statuses.push(StatusStyle {
                name: PENDING.into(),
                color: Rgba::rgb8(0x80, 0x80, 0x80).with_alpha(0.35),
            });
            for i in pending {
                input.values[i] = HeatValue::Status(k);
            }
            prune_statuses(&mut input);
        }
        input.marker = self.point.or(input.marker);
        input
    }

    /// The sweep and the cell `i` under a hit, with the computed result.
    pub fn cell(&self, ix: usize, iy: usize) -> Option<(&Sweep, usize, Option<&Cell>)> {
        let r = self.running.as_ref()?;
        let (nx, ny) = (r.sweep.nx(), r.sweep.ny());
        (ix < nx && iy < ny).then(|| {
            let i = iy * nx + ix;
            (&*r.sweep, i, r.job.results()[i].as_ref())
        })
    }

    /// The scenario of cell `(ix, iy)` made from `current` (the model's
    /// scenario now, so edits made since the atlas started are kept).
    pub fn cell_scenario(
        &self,
        current: &Scenario,
        ix: usize,
        iy: usize,
    ) -> Result<Scenario, String> {
        let (sweep, i, _) = self.cell(ix, iy).ok_or("no atlas yet")?;
        let (xv, yv) = sweep.values(i);
        let template =
            Template::parse(&current.to_toml(), "<app>", &[]).map_err(|e| e.to_string())?;
        template
            .instantiate(&sweep.sets_at(xv, yv))
            .map_err(|e| e.to_string())
    }

    /// Waits (up to `timeout`) until every cell is in; for tests and scripts.
    pub fn wait(&mut self, scenario: &Scenario, revision: u64, timeout: Duration) -> bool {
        let until = Instant::now() + timeout;
        loop {
            self.update(scenario, revision, Instant::now());
            if !self.busy() {
                return self
                    .running
                    .as_ref()
                    .is_some_and(|r| r.job.finished().is_some() && r.boundary.is_some());
            }
            if Instant::now() >= until {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// The CSV of the finished atlas (as `intertrack sweep` writes it).
    pub fn csv(&self) -> Result<Vec<u8>, String> {
        let r = self.running.as_ref().ok_or("no atlas yet")?;
        let cells: Option<Vec<Cell>> = r.job.results().iter().cloned().collect();
        let cells = cells.ok_or("the atlas is not complete yet")?;
        Ok(atlas::table::csv(&r.sweep, &cells))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::heatmap::{ColorScale, HeatAxis};

    #[test]
    fn unused_legend_entries_are_dropped_and_statuses_renumbered() {
        let style = |name: &str| StatusStyle {
            name: name.into(),
            color: Rgba::rgb8(0, 0, 0),
        };
        let mut input = HeatmapInput {
            title: String::new(),
            x: HeatAxis {
                label: "x".into(),
                lo: 0.0,
                hi: 1.0,
                n: 3,
                log: false,
            },
            y: None,
            values: vec![
                HeatValue::Status(2),
                HeatValue::Value(1.0),
                HeatValue::Status(0),
            ],
            scale: ColorScale {
                label: String::new(),
                lo: 0.0,
                hi: 1.0,
                log: false,
            },
            statuses: vec![style("a"), style("b"), style(PENDING)],
            marker: None,
            curves: vec![],
        };
        prune_statuses(&mut input);
        let names: Vec<&str> = input.statuses.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["a", PENDING]);
        assert_eq!(
            input.values,
            [
                HeatValue::Status(1),
                HeatValue::Value(1.0),
                HeatValue::Status(0)
            ]
        );
    }

    #[test]
    fn the_base_key_ignores_the_swept_keys_only() {
        let paper = Scenario::paper();
        let mut swept = paper.clone();
        if let crate::sim::Schedule::Periodic { period, width } = &mut swept.problem.schedule {
            *period *= 1.5;
            *width *= 0.5;
        }
        assert_eq!(
            base_key(&paper, "period", atlas::DUTY),
            base_key(&swept, "period", atlas::DUTY)
        );
        let mut other = paper.clone();
        other.problem.controller.k1 *= 2.0;
        assert_ne!(
            base_key(&paper, "period", atlas::DUTY),
            base_key(&other, "period", atlas::DUTY)
        );
    }
}
