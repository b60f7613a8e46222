//! The Compare window's state, as plain Rust (no egui, winit or wgpu): the
//! resource comparison of `intertrack compare` for the model's scenario —
//! every built-in variant ([`crate::compare::Builtin`]) made by
//! [`crate::compare::Plan`] on the scenario with the paper's law, each on a
//! digital controller at the scenario's Ts (1 ms where it has none) — run on
//! background threads ([`super::atlas::job::Job`], sized by
//! [`crate::jobs::workers`]), and the points of its Pareto plot. The egui
//! view is [`view::compare_window`]; a click on a point loads that variant's
//! scenario through [`Model::edit`](super::Model::edit).
//!
//! A variant whose scenario cannot be made (a key this build does not know
//! yet) is listed with the reason instead of a point. The comparison is
//! made when the window opens or on *Run*; later edits leave it as it is
//! (the window says so), so that loading a point does not restart it.

pub mod view;

use std::sync::Arc;
use std::time::{Duration, Instant};

use super::atlas::job::Job;
use super::variant::Variant;
use crate::compare::{self, Builtin, Plan, Time, Variant as Law};
use crate::scenario::{Scenario, Template};
use crate::sim::{simulate, ControllerKind, InsideLaw, Metrics, Trigger};

/// A coordinate of the Pareto plot: a resource (x) or a cost (y).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParetoAxis {
    /// Discrete updates per second ([`Metrics::update_rate`]).
    UpdateRate,
    /// Fraction of the horizon with the control active.
    ActiveFraction,
    /// ∫ (v² + ω²) dt.
    EffortL2,
    /// ∫ |ẽ| dt ([`Metrics::iae`]).
    Iae,
}

impl ParetoAxis {
    /// The resources offered on x.
    pub const X: [ParetoAxis; 3] = [
        ParetoAxis::UpdateRate,
        ParetoAxis::ActiveFraction,
        ParetoAxis::EffortL2,
    ];
    /// The costs offered on y.
    pub const Y: [ParetoAxis; 2] = [ParetoAxis::Iae, ParetoAxis::EffortL2];

    /// The name on the selector and the axis.
    pub fn name(self) -> &'static str {
        match self {
            ParetoAxis::UpdateRate => "update rate (1/s)",
            ParetoAxis::ActiveFraction => "active fraction",
            ParetoAxis::EffortL2 => "∫ v² + ω² dt",
            ParetoAxis::Iae => "IAE ∫|e| dt (m·s)",
        }
    }

    /// The coordinate of a run with metrics `m` over `t_end` seconds;
    /// `None` where the run does not report it (updates not counted).
    pub fn value(self, m: &Metrics, t_end: f64) -> Option<f64> {
        let v = match self {
            ParetoAxis::UpdateRate => m.update_rate(t_end)?,
            ParetoAxis::ActiveFraction => m.active_fraction,
            ParetoAxis::EffortL2 => m.effort_l2,
            ParetoAxis::Iae => m.iae,
        };
        v.is_finite().then_some(v)
    }
}

/// One variant of the comparison.
#[derive(Clone, Debug)]
pub struct ComparePoint {
    /// The variant's name (as `intertrack compare` labels it).
    pub label: String,
    /// The variant.
    pub variant: Variant,
    /// Its scenario, loaded by a click on the point.
    pub scenario: Scenario,
    /// Its metrics, the error of its simulation, or `None` while computing.
    pub result: Option<Result<Metrics, String>>,
}

impl ComparePoint {
    /// The point's (x, y), when computed and both are reported.
    pub fn xy(&self, x: ParetoAxis, y: ParetoAxis) -> Option<[f64; 2]> {
        let Some(Ok(m)) = &self.result else {
            return None;
        };
        let t_end = self.scenario.options.t_end;
        Some([x.value(m, t_end)?, y.value(m, t_end)?])
    }
}

/// The Compare window's state.
pub struct CompareState {
    /// Whether the window is shown.
    pub open: bool,
    /// The resource on x.
    pub x: ParetoAxis,
    /// The cost on y.
    pub y: ParetoAxis,
    /// Worker threads (0: one per core; see [`crate::jobs::workers`]).
    pub threads: usize,
    /// The last error or load message.
    pub message: Option<String>,
    /// Where the view drew each plotted point last frame (index into
    /// [`CompareState::points`], screen position in points): its hit test.
    pub hit_targets: Vec<(usize, [f32; 2])>,
    points: Vec<ComparePoint>,
    unavailable: Vec<(String, String)>,
    sample_period: Option<f64>,
    /// The model revision the comparison was made for.
    made_for: Option<u64>,
    job: Option<Job<Result<Metrics, String>>>,
}

impl Default for CompareState {
    fn default() -> Self {
        CompareState {
            open: false,
            x: ParetoAxis::UpdateRate,
            y: ParetoAxis::Iae,
            threads: 0,
            message: None,
            hit_targets: Vec::new(),
            points: Vec::new(),
            unavailable: Vec::new(),
            sample_period: None,
            made_for: None,
            job: None,
        }
    }
}

/// A clone has the same settings and no comparison (made afresh on *Run*).
impl Clone for CompareState {
    fn clone(&self) -> Self {
        CompareState {
            open: self.open,
            x: self.x,
            y: self.y,
            threads: self.threads,
            message: self.message.clone(),
            ..CompareState::default()
        }
    }
}

impl std::fmt::Debug for CompareState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CompareState")
            .field("open", &self.open)
            .field("x", &self.x)
            .field("y", &self.y)
            .field("points", &self.points.len())
            .field("progress", &self.progress())
            .finish_non_exhaustive()
    }
}

/// `scenario` with the paper's law (the base every variant is made from):
/// intermittent, (3.1) inside Ωρ, a digital controller kept but periodic.
pub fn paper_base(scenario: &Scenario) -> Scenario {
    let mut base = scenario.clone();
    let c = &mut base.problem.controller;
    c.kind = ControllerKind::Intermittent;
    c.inside = InsideLaw::Continuous;
    if let Some(d) = &mut base.problem.digital {
        d.trigger = Trigger::Periodic;
    }
    base
}

/// The indices of the points on the Pareto front of `points` (index, [x, y]):
/// those no other point beats in both x and y (lower is better in both),
/// by increasing x.
pub fn pareto_front(points: &[(usize, [f64; 2])]) -> Vec<usize> {
    let mut sorted: Vec<&(usize, [f64; 2])> = points.iter().collect();
    sorted.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]).then(a.1[1].total_cmp(&b.1[1])));
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for &&(i, [_, y]) in &sorted {
        if y < best {
            best = y;
            front.push(i);
        }
    }
    front
}

impl CompareState {
    /// Opens the window and makes the comparison for `scenario`.
    pub fn open_for(&mut self, scenario: &Scenario, revision: u64) {
        self.open = true;
        self.start(scenario, revision);
    }

    /// Makes every variant on `scenario` (with the paper's law) and starts
    /// computing them; a variant that cannot be made is listed with why.
    pub fn start(&mut self, scenario: &Scenario, revision: u64) {
        self.job = None;
        self.points.clear();
        self.unavailable.clear();
        self.hit_targets.clear();
        self.sample_period = None;
        self.made_for = Some(revision);
        self.message = None;
        let base = paper_base(scenario);
        let template = match Template::parse(&base.to_toml(), "<app>", &[]) {
            Ok(t) => t,
            Err(e) => {
                self.message = Some(format!("error: {e}"));
                return;
            }
        };
        let laws = Builtin::ALL.into_iter().map(Law::of).collect();
        let (kept, left_out) = compare::makeable(&template, laws, Time::Digital);
        for (law, e) in left_out {
            self.unavailable
                .push((law.builtin.name().to_string(), e.to_string()));
        }
        if !kept.is_empty() {
            match Plan::new(&template, kept, vec![], Time::Digital) {
                Ok(plan) => {
                    self.sample_period = Some(plan.sample_period());
                    for entry in plan.entries {
                        let mut scenario = entry.template.base().clone();
                        scenario.name = base.name.clone();
                        self.points.push(ComparePoint {
                            variant: Variant::of_builtin(entry.variant.builtin),
                            label: entry.variant.label,
                            scenario,
                            result: None,
                        });
                    }
                }
                Err(e) => self.message = Some(format!("error: {e}")),
            }
        }
        if self.points.is_empty() {
            return;
        }
        let problems: Arc<Vec<Scenario>> =
            Arc::new(self.points.iter().map(|p| p.scenario.clone()).collect());
        let n = problems.len();
        let threads = crate::jobs::workers(self.threads, n);
        self.job = Some(Job::start(
            n,
            1,
            threads,
            Arc::new(move |i| {
                let s = &problems[i];
                simulate(&s.problem, &s.options)
                    .map(|run| run.metrics)
                    .map_err(|e| e.to_string())
            }),
        ));
    }

    /// Takes in the results that arrived (never waits).
    pub fn update(&mut self) {
        let Some(job) = &mut self.job else { return };
        if job.poll() {
            for (p, r) in self.points.iter_mut().zip(job.results()) {
                if p.result.is_none() {
                    p.result = r.clone();
                }
            }
        }
    }

    /// Runs done and runs in all, and the wall time once all are in.
    pub fn progress(&self) -> Option<(usize, usize, Option<Duration>)> {
        self.job.as_ref().map(|j| {
            let (done, total) = j.progress();
            (done, total, j.finished())
        })
    }

    /// Whether runs are still being computed.
    pub fn busy(&self) -> bool {
        self.job
            .as_ref()
            .is_some_and(|j| j.finished().is_none() && !j.cancelled())
    }

    /// Stops the computation (what is computed stays shown).
    pub fn cancel(&mut self) {
        if let Some(j) = &self.job {
            j.cancel();
        }
    }

    /// Whether it was cancelled before every run was in.
    pub fn cancelled(&self) -> bool {
        self.job
            .as_ref()
            .is_some_and(|j| j.cancelled() && j.finished().is_none())
    }

    /// The variants, in the comparison's order.
    pub fn points(&self) -> &[ComparePoint] {
        &self.points
    }

    /// The variants that could not be made, with why.
    pub fn unavailable(&self) -> &[(String, String)] {
        &self.unavailable
    }

    /// The comparison's Ts (s), once made.
    pub fn sample_period(&self) -> Option<f64> {
        self.sample_period
    }

    /// Whether the model changed since the comparison was made for it.
    pub fn stale(&self, revision: u64) -> bool {
        self.made_for.is_some_and(|r| r != revision)
    }

    /// Takes the model's revision after a point was loaded, so that the
    /// comparison does not count as stale for it.
    pub fn loaded(&mut self, revision: u64) {
        self.made_for = Some(revision);
    }

    /// The plotted points (index, [x, y]) on the current axes.
    pub fn plotted(&self) -> Vec<(usize, [f64; 2])> {
        self.points
            .iter()
            .enumerate()
            .filter_map(|(i, p)| Some((i, p.xy(self.x, self.y)?)))
            .collect()
    }

    /// The point drawn within `radius` of `pos` (screen points), the nearest.
    pub fn hit(&self, pos: [f32; 2], radius: f32) -> Option<usize> {
        self.hit_targets
            .iter()
            .map(|&(i, [x, y])| (i, (x - pos[0]).hypot(y - pos[1])))
            .filter(|&(_, d)| d <= radius)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Waits (up to `timeout`) until every run is in; for tests and scripts.
    pub fn wait(&mut self, timeout: Duration) -> bool {
        let until = Instant::now() + timeout;
        loop {
            self.update();
            if self.job.as_ref().is_some_and(|j| j.finished().is_some()) {
                return true;
            }
            if !self.busy() || Instant::now() >= until {
                return false;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_the_points_nothing_beats_in_both() {
        let pts = [
            (0, [1.0, 5.0]),
            (1, [2.0, 3.0]),
            (2, [3.0, 4.0]),
            (3, [4.0, 1.0]),
            (4, [2.0, 6.0]),
        ];
        assert_eq!(pareto_front(&pts), [0, 1, 3]);
        assert!(pareto_front(&[]).is_empty());
    }

    #[test]
    fn unreported_coordinates_are_not_plotted() {
        let m = Metrics {
            active_fraction: 0.25,
            iae: 0.5,
            updates: None,
            ..Metrics::default()
        };
        assert_eq!(ParetoAxis::UpdateRate.value(&m, 10.0), None);
        assert_eq!(ParetoAxis::ActiveFraction.value(&m, 10.0), Some(0.25));
        let counted = Metrics {
            updates: Some(40),
            ..m
        };
        assert_eq!(ParetoAxis::UpdateRate.value(&counted, 10.0), Some(4.0));
    }

    #[test]
    fn the_base_has_the_papers_law_and_keeps_ts() {
        let mut s = Scenario::paper();
        Variant::EventTriggered.apply(&mut s.problem);
        Variant::Continuous.apply(&mut s.problem);
        let base = paper_base(&s);
        assert_eq!(base.problem.controller.kind, ControllerKind::Intermittent);
        assert_eq!(
            base.problem.digital.map(|d| (d.trigger, d.sample_period)),
            Some((
                Trigger::Periodic,
                super::super::variant::DEFAULT_DIGITAL.sample_period
            ))
        );
    }
}
