//! The app's state as plain Rust, testable without a window:
//! parameters → scenario → run (and the continuous baseline), the playback
//! clock and the view options. Panels edit it; the app glue draws it.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::render::{Camera2d, ViewLayout};
use crate::scenario::{Scenario, ScenarioError};
use crate::sim::{simulate, ControllerKind, Problem, Reference, Run, Schedule, SimError};

/// Smallest |d| the sliders allow (m): d = 0 is excluded by the model.
pub const D_MIN_ABS: f64 = 0.01;
/// Smallest gain, ρ and period the sliders allow.
pub const POSITIVE_MIN: f64 = 1e-3;
/// Δ is kept in `[WIDTH_MIN_FRACTION·T, (1 − WIDTH_MIN_FRACTION)·T]`.
pub const WIDTH_MIN_FRACTION: f64 = 0.005;
/// Playback speeds allowed.
pub const SPEED_RANGE: (f64, f64) = (0.1, 10.0);

pub use crate::scenario::SHIPPED;

/// Why a model operation failed (shown in the status line).
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Loading or parsing a scenario failed.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Writing a file failed.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The destination.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

/// Playback of a finished run: simulated time, running or not, speed.
#[derive(Clone, Debug, PartialEq)]
pub struct Clock {
    /// Current simulated time (s), in `[0, t_end]`.
    pub t: f64,
    /// Whether time advances with the wall clock.
    pub playing: bool,
    /// Simulated seconds per wall second, in [`SPEED_RANGE`].
    pub speed: f64,
    /// End of the horizon (s).
    pub t_end: f64,
}

impl Clock {
    /// A paused clock at t = 0.
    pub fn new(t_end: f64) -> Self {
        Clock {
            t: 0.0,
            playing: false,
            speed: 1.0,
            t_end,
        }
    }

    /// Advances by `wall_dt` wall seconds when playing; stops at the end.
    pub fn advance(&mut self, wall_dt: f64) {
        if !self.playing || !wall_dt.is_finite() || wall_dt <= 0.0 {
            return;
        }
        self.t += wall_dt * self.speed;
        if self.t >= self.t_end {
            self.t = self.t_end;
            self.playing = false;
        }
    }

    /// Play or pause; playing from the end restarts at 0.
    pub fn toggle(&mut self) {
        if !self.playing && self.t >= self.t_end {
            self.t = 0.0;
        }
        self.playing = !self.playing;
    }

    /// Pauses and moves to the start of the next period of length `period`.
    pub fn step_period(&mut self, period: f64) {
        self.playing = false;
        if period > 0.0 {
            let k = (self.t / period + 1e-9).floor() + 1.0;
            self.t = (k * period).min(self.t_end);
        }
    }

    /// Back to t = 0 (keeps playing if it was).
    pub fn reset(&mut self) {
        self.t = 0.0;
    }

    /// Moves to `t`, clamped to the horizon.
    pub fn seek(&mut self, t: f64) {
        if t.is_finite() {
            self.t = t.clamp(0.0, self.t_end);
        }
    }

    /// Sets the speed, clamped to [`SPEED_RANGE`].
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(SPEED_RANGE.0, SPEED_RANGE.1);
        }
    }

    /// Changes the horizon and keeps `t` inside it.
    pub fn set_end(&mut self, t_end: f64) {
        self.t_end = t_end;
        self.t = self.t.min(t_end);
    }

    /// Index of the sample shown at the current time (nearest on the grid).
    pub fn sample_index(&self, sample_dt: f64, n_samples: usize) -> usize {
        if n_samples == 0 || sample_dt <= 0.0 {
            return 0;
        }
        ((self.t / sample_dt).round().max(0.0) as usize).min(n_samples - 1)
    }
}

/// What the central view shows and how.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewOptions {
    /// World, phase plane or both.
    pub layout: ViewLayout,
    /// Dark theme.
    pub dark: bool,
    /// Grid, ticks and scale bar.
    pub show_grid: bool,
    /// Legend.
    pub show_legend: bool,
    /// Keep the world camera on the robot.
    pub follow: bool,
    /// Draw the continuous baseline's path (ghost) and its metrics.
    pub ghost: bool,
    /// Hide every panel: the scene fills the window.
    pub presentation: bool,
    /// Show the keyboard help overlay.
    pub help: bool,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            layout: ViewLayout::Both,
            dark: false,
            show_grid: true,
            show_legend: true,
            follow: false,
            ghost: true,
            presentation: false,
            help: false,
        }
    }
}

/// Cameras of the two views. The app fits them when asked; the scene panel
/// pans, zooms and follows.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneCameras {
    /// Camera of the world view.
    pub world: Camera2d,
    /// Camera of the phase-plane view.
    pub phase: Camera2d,
    /// Fit both to the scene before the next frame.
    pub fit_requested: bool,
}

impl Default for SceneCameras {
    fn default() -> Self {
        SceneCameras {
            world: Camera2d::default(),
            phase: Camera2d::default(),
            fit_requested: true,
        }
    }
}

/// What a drag in the scene is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneDrag {
    /// Moving the robot's start M(0) = (x0, y0).
    Robot,
    /// Turning the start heading θ0.
    Heading,
    /// Panning the world view.
    PanWorld,
    /// Panning the phase view.
    PanPhase,
}

/// Progress of a GIF/APNG recording (driven by the app).
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingStatus {
    /// Destination.
    pub path: PathBuf,
    /// Frames written.
    pub done: usize,
    /// Frames in all.
    pub total: usize,
}

/// How long the last re-simulation took, split by stage (ms).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ResimTiming {
    /// The intermittent run.
    pub simulate_ms: f64,
    /// The continuous baseline (0 when the ghost is off).
    pub baseline_ms: f64,
}

/// The whole state of the tuning app.
#[derive(Clone, Debug)]
pub struct Model {
    /// The scenario being tuned (always valid).
    pub scenario: Scenario,
    /// Its run, or `None` when the simulation failed (see `sim_error`).
    pub run: Option<Run>,
    /// Why the last simulation failed.
    pub sim_error: Option<String>,
    /// The continuous baseline from the same initial state (when the ghost is on).
    pub baseline: Option<Run>,
    /// What the baseline was computed for (it is reused while this holds).
    baseline_key: Option<(Problem, crate::sim::SimOptions)>,
    /// Playback.
    pub clock: Clock,
    /// View options.
    pub view: ViewOptions,
    /// Incremented on every re-simulation: the scene must be re-uploaded.
    pub revision: u64,
    /// Timing of the last re-simulation.
    pub timing: ResimTiming,
    /// File the scenario came from, if any.
    pub path: Option<PathBuf>,
    /// Text of the open/save path field.
    pub path_text: String,
    /// Last message for the status line.
    pub status: String,
    /// Cameras of the scene views.
    pub cameras: SceneCameras,
    /// The drag in progress in the scene, if any.
    pub drag: Option<SceneDrag>,
    /// Recording destination typed by the user.
    pub record_path: String,
    /// Recording frame rate (frames per simulated second).
    pub record_fps: u32,
    /// A recording in progress.
    pub recording: Option<RecordingStatus>,
    /// The ideal-robot comparison and the Monte Carlo band ([`super::robot`]).
    pub robot: super::robot::RobotStudy,
    /// The Atlas panel (its sweep runs on background threads while open).
    pub atlas: super::atlas::AtlasState,
    /// The Compare window (its runs on background threads).
    pub compare: super::compare::CompareState,
}

impl Model {
    /// A model for `scenario`, simulated once.
    pub fn new(scenario: Scenario) -> Self {
        let t_end = scenario.options.t_end;
        let mut model = Model {
            scenario,
            run: None,
            sim_error: None,
            baseline: None,
            baseline_key: None,
            clock: Clock::new(t_end),
            view: ViewOptions::default(),
            revision: 0,
            timing: ResimTiming::default(),
            path: None,
            path_text: String::new(),
            status: String::new(),
            cameras: SceneCameras::default(),
            drag: None,
            record_path: "intertrack.gif".into(),
            record_fps: 25,
            recording: None,
            robot: super::robot::RobotStudy::new(),
            atlas: Default::default(),
            compare: Default::default(),
        };
        model.resimulate();
        model
    }

    /// The problem being tuned.
    pub fn problem(&self) -> &Problem {
        &self.scenario.problem
    }

    /// True when the run is intermittent and its error never leaves Ωρ: the
    /// schedule (T, Δ) never acts, so editing it changes nothing.
    pub fn schedule_never_acts(&self) -> bool {
        self.problem().controller.kind == crate::sim::ControllerKind::Intermittent
            && self.run.as_ref().is_some_and(|run| {
                !run.samples.is_empty()
                    && run
                        .samples
                        .iter()
                        .all(|s| s.mode == crate::sim::Mode::Inside)
            })
    }

    /// Applies an edit to the problem, repairs it into a valid state and
    /// re-simulates the whole horizon. Playback keeps its time.
    pub fn edit(&mut self, change: impl FnOnce(&mut Problem)) {
        change(&mut self.scenario.problem);
        sanitize(&mut self.scenario.problem);
        self.resimulate();
    }

    /// Re-runs the simulation (and the baseline when the ghost is on).
    pub fn resimulate(&mut self) {
        let started = Instant::now();
        let result = simulate(&self.scenario.problem, &self.scenario.options);
        let simulate_ms = started.elapsed().as_secs_f64() * 1e3;
        match result {
            Ok(run) => {
                self.run = Some(run);
                self.sim_error = None;
            }
            Err(e) => {
                self.run = None;
                self.sim_error = Some(e.to_string());
            }
        }
        let started = Instant::now();
        let key = baseline_key(&self.scenario);
        if !self.view.ghost {
            self.baseline = None;
            self.baseline_key = None;
        } else if self.baseline_key.as_ref() != Some(&key) || self.baseline.is_none() {
            // The continuous baseline ignores the schedule: T and Δ drags skip it.
            self.baseline = baseline_run(&self.scenario).ok();
            self.baseline_key = Some(key);
        }
        let baseline_ms = started.elapsed().as_secs_f64() * 1e3;
        self.timing = ResimTiming {
            simulate_ms,
            baseline_ms,
        };
        self.robot.update(&self.scenario);
        self.clock.set_end(self.scenario.options.t_end);
        self.revision += 1;
    }

    /// Turns the ghost (continuous baseline) on or off.
    pub fn set_ghost(&mut self, on: bool) {
        if self.view.ghost != on {
            self.view.ghost = on;
            self.resimulate();
        }
    }

    /// Replaces the scenario (playback restarts at 0).
    pub fn load_scenario(&mut self, mut scenario: Scenario, path: Option<PathBuf>) {
        sanitize(&mut scenario.problem);
        self.status = format!("loaded {}", scenario.name);
        self.scenario = scenario;
        self.path_text = path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default();
        self.path = path;
        self.clock = Clock {
            t: 0.0,
            ..self.clock.clone()
        };
        self.cameras.fit_requested = true;
        self.resimulate();
    }

    /// Loads one of the [`SHIPPED`] scenarios by name.
    pub fn load_shipped(&mut self, name: &str) -> Result<(), ModelError> {
        let scenario = Scenario::shipped(name, &[])?;
        self.load_scenario(scenario, None);
        Ok(())
    }

    /// Loads a scenario file.
    pub fn open(&mut self, path: &Path) -> Result<(), ModelError> {
        let scenario = Scenario::load(path, &[])?;
        self.load_scenario(scenario, Some(path.to_path_buf()));
        Ok(())
    }

    /// Saves the scenario as TOML (atomically: a temporary file, then rename).
    pub fn save(&mut self, path: &Path) -> Result<(), ModelError> {
        let text = self.scenario.to_toml();
        let write = |p: &Path| -> std::io::Result<()> {
            let tmp = p.with_extension("toml.tmp");
            std::fs::write(&tmp, text.as_bytes())?;
            std::fs::rename(&tmp, p)
        };
        write(path).map_err(|source| ModelError::Write {
            path: path.to_path_buf(),
            source,
        })?;
        self.path = Some(path.to_path_buf());
        self.status = format!("saved {}", path.display());
        Ok(())
    }

    /// Index of the sample at the clock's time.
    pub fn sample_index(&self) -> usize {
        let n = self.run.as_ref().map_or(0, |r| r.samples.len());
        self.clock.sample_index(self.scenario.options.sample_dt, n)
    }

    /// Toggles play/pause.
    pub fn toggle_play(&mut self) {
        self.clock.toggle();
    }

    /// Centres the world camera on the robot when following.
    pub fn apply_follow(&mut self) {
        if !self.view.follow {
            return;
        }
        let i = self.sample_index();
        if let Some(s) = self.run.as_ref().and_then(|r| r.samples.get(i)) {
            self.cameras.world.follow(s.m.to_array());
        }
    }

    /// Steps to the start of the next period T.
    pub fn step_period(&mut self) {
        self.clock
            .step_period(self.scenario.problem.schedule.period());
    }
}

/// Everything the continuous baseline depends on: the problem with the
/// schedule (which it ignores) made canonical, and the run settings.
fn baseline_key(scenario: &Scenario) -> (Problem, crate::sim::SimOptions) {
    let mut problem = scenario.problem.clone();
    problem.controller.kind = ControllerKind::Continuous;
    problem.schedule = Schedule::Periodic {
        period: 1.0,
        width: 0.5,
    };
    (problem, scenario.options.clone())
}

/// The continuous baseline of `scenario`: law (3.1) everywhere, same start.
pub fn baseline_run(scenario: &Scenario) -> Result<Run, SimError> {
    let mut problem = scenario.problem.clone();
    problem.controller.kind = ControllerKind::Continuous;
    simulate(&problem, &scenario.options)
}

/// Moves `new` off the forbidden band `(−min_abs, min_abs)` around zero, in
/// the direction the user was going: a slider dragged down across zero lands
/// on `−min_abs`, up across zero on `+min_abs`.
pub fn skip_zero(old: f64, new: f64, min_abs: f64) -> f64 {
    if !new.is_finite() {
        return old;
    }
    if new.abs() >= min_abs {
        return new;
    }
    if new < old {
        -min_abs
    } else if new > old {
        min_abs
    } else if old < 0.0 {
        -min_abs
    } else {
        min_abs
    }
}

/// The app's repair of a lower bound: a value that is not finite or is
/// below `min` becomes `min` (one definition for the model, the robot
/// settings and the trigger).
pub(super) fn positive(x: &mut f64, min: f64) {
    if !x.is_finite() || *x < min {
        *x = min;
    }
}

fn finite(x: &mut f64, fallback: f64) {
    if !x.is_finite() {
        *x = fallback;
    }
}

/// Clamps Δ into the open interval (0, T) with a small margin.
pub fn clamp_width(width: f64, period: f64) -> f64 {
    let lo = WIDTH_MIN_FRACTION * period;
    let hi = (1.0 - WIDTH_MIN_FRACTION) * period;
    if width.is_finite() {
        width.clamp(lo, hi)
    } else {
        0.5 * period
    }
}

/// Repairs a problem into one the model accepts: gains, ρ, T > 0, d ≠ 0,
/// every Δ in (0, T), min ≤ max for random widths, finite initial pose and
/// positive reference sizes, and the real-robot settings
/// ([`super::robot::sanitize_robot`]), and an event trigger that cannot fire
/// without bound ([`super::variant::sanitize_trigger`]). Values already valid
/// are left untouched.
pub fn sanitize(problem: &mut Problem) {
    super::robot::sanitize_robot(problem);
    if let Some(d) = &mut problem.digital {
        super::variant::sanitize_trigger(&mut d.trigger);
    }
    let c = &mut problem.controller;
    positive(&mut c.k1, POSITIVE_MIN);
    positive(&mut c.k2, POSITIVE_MIN);
    positive(&mut c.rho, POSITIVE_MIN);
    let r = &mut problem.robot;
    if !r.d.is_finite() {
        r.d = D_MIN_ABS;
    }
    if r.d.abs() < D_MIN_ABS {
        r.d = if r.d < 0.0 { -D_MIN_ABS } else { D_MIN_ABS };
    }
    finite(&mut r.initial.m.x, 0.0);
    finite(&mut r.initial.m.y, 0.0);
    finite(&mut r.initial.theta, 0.0);
    match &mut problem.schedule {
        Schedule::Periodic { period, width } => {
            positive(period, POSITIVE_MIN);
            *width = clamp_width(*width, *period);
        }
        Schedule::List { period, widths } => {
            positive(period, POSITIVE_MIN);
            if widths.is_empty() {
                widths.push(0.5 * *period);
            }
            for w in widths.iter_mut() {
                *w = clamp_width(*w, *period);
            }
        }
        Schedule::Random {
            period, min, max, ..
        } => {
            positive(period, POSITIVE_MIN);
            *min = clamp_width(*min, *period);
            *max = clamp_width(*max, *period).max(*min);
        }
        Schedule::Impulsive { period } => positive(period, POSITIVE_MIN),
    }
    match &mut problem.reference {
        Reference::PaperCircle => {}
        Reference::Circle {
            center,
            radius,
            rate,
            phase,
        } => {
            finite(&mut center.x, 0.0);
            finite(&mut center.y, 0.0);
            positive(radius, POSITIVE_MIN);
            finite(rate, 0.0);
            finite(phase, 0.0);
        }
        Reference::Line { start, velocity } => {
            finite(&mut start.x, 0.0);
            finite(&mut start.y, 0.0);
            finite(&mut velocity.x, 0.0);
            finite(&mut velocity.y, 0.0);
        }
        Reference::FigureEight {
            center,
            half_width,
            height,
            rate,
            phase,
        } => {
            finite(&mut center.x, 0.0);
            finite(&mut center.y, 0.0);
            positive(half_width, POSITIVE_MIN);
            positive(height, POSITIVE_MIN);
            finite(rate, 0.0);
            finite(phase, 0.0);
        }
    }
}

/// How a line of the theorem panel should look.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tone {
    /// Plain information.
    Info,
    /// Something holds.
    Good,
    /// Something is broken or not guaranteed.
    Bad,
    /// A caveat.
    Warning,
}

/// The theorem panel's content as plain text lines.
#[derive(Clone, Debug, PartialEq)]
pub struct TheoremText {
    /// (3.3) as printed: held or broken.
    pub printed_holds: bool,
    /// (3.3) as the proof needs it: held or broken.
    pub proof_holds: bool,
    /// Lines to show, in order.
    pub lines: Vec<(Tone, String)>,
}

/// Builds the theorem panel's text for `problem` and, when available, its run.
pub fn theorem_text(problem: &Problem, run: Option<&Run>) -> TheoremText {
    let th = crate::sim::TheoremCheck::evaluate(problem);
    let mut lines = Vec::new();
    let verdict = |b: bool| if b { "holds" } else { "BROKEN" };
    let tone = |b: bool| if b { Tone::Good } else { Tone::Bad };
    lines.push((
        Tone::Info,
        format!(
            "2ρ·v_max·T = 2·{:.4}·{:.4}·{:.4} = {:.5}",
            problem.controller.rho,
            th.v_max,
            problem.schedule.period(),
            th.lhs
        ),
    ));
    lines.push((
        tone(th.printed_holds),
        format!(
            "(3.3) as printed: < max(k1, |d|k2) = {:.5} — {} (margin {:+.5}, σ = {:.5})",
            th.rhs_printed,
            verdict(th.printed_holds),
            th.margin_printed,
            th.sigma_printed
        ),
    ));
    lines.push((
        tone(th.proof_holds),
        format!(
            "(3.3) as the proof needs: < min(k1, |d|k2) = {:.5} — {} (margin {:+.5}, σ = {:.5})",
            th.rhs_proof,
            verdict(th.proof_holds),
            th.margin_proof,
            th.sigma_proof
        ),
    ));
    if th.sigma_proof > 0.0 {
        lines.push((
            Tone::Good,
            format!(
                "Every whole period spent outside Ωρ must shrink V by at least e^(−σ) = {:.5}.",
                (-th.sigma_proof).exp()
            ),
        ));
    } else {
        lines.push((
            Tone::Bad,
            "σ ≤ 0: the proof guarantees no decay of V outside Ωρ.".to_string(),
        ));
    }
    for w in &th.warnings {
        // egui's default fonts lack ẽ (U+1EBD): write the body-frame error as e.
        let w = w.replace('ẽ', "e");
        lines.push((Tone::Warning, format!("Note: {w}.")));
    }
    match run {
        None => lines.push((
            Tone::Bad,
            "The simulation failed: no contraction results.".into(),
        )),
        Some(run) if run.contractions.is_empty() => lines.push((
            Tone::Info,
            "No period was spent wholly outside Ωρ: nothing to check per period.".into(),
        )),
        Some(run) => {
            let n = run.contractions.len();
            let worst = run.contractions.iter().map(|c| c.ratio).fold(0.0, f64::max);
            let bp = run.contractions.iter().filter(|c| c.breaks_proof()).count();
            let bq = run
                .contractions
                .iter()
                .filter(|c| c.breaks_printed())
                .count();
            lines.push((
                Tone::Info,
                format!("{n} whole periods outside Ωρ; worst V((k+1)T)/V(kT) = {worst:.5}."),
            ));
            lines.push((
                if bp == 0 { Tone::Good } else { Tone::Bad },
                format!(
                    "{bp} of {n} break the proof's bound e^(−σ) = {:.5}.",
                    (-th.sigma_proof).exp()
                ),
            ));
            lines.push((
                if bq == 0 { Tone::Good } else { Tone::Bad },
                format!(
                    "{bq} of {n} break the printed bound e^(−σ) = {:.5}.",
                    (-th.sigma_printed).exp()
                ),
            ));
        }
    }
    TheoremText {
        printed_holds: th.printed_holds,
        proof_holds: th.proof_holds,
        lines,
    }
}

/// The decay envelope of Theorem 1 for plotting V on a log scale:
/// `V(0)·e^(−σ t/T)` (σ as the proof needs), at the given times.
pub fn decay_envelope(problem: &Problem, v0: f64, times: &[f64]) -> Vec<[f64; 2]> {
    let th = crate::sim::TheoremCheck::evaluate(problem);
    let period = problem.schedule.period();
    times
        .iter()
        .map(|&t| [t, v0 * (-th.sigma_proof * t / period).exp()])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The app's repair leaves alone every scenario the validator accepts:
    /// for each key of the table, the paper's example with the key's
    /// example value (and what it needs) comes out of `sanitize` unchanged.
    #[test]
    fn the_repair_keeps_every_keys_valid_example() {
        use crate::scenario::{keys::KEYS, Scenario, PAPER_TOML};
        for k in KEYS {
            let mut sets: Vec<String> = k.needs.iter().map(|s| s.to_string()).collect();
            sets.push(format!("{}={}", k.name, k.example));
            let s = Scenario::from_toml_str(PAPER_TOML, "paper", &sets).unwrap();
            let mut repaired = s.problem.clone();
            sanitize(&mut repaired);
            assert_eq!(repaired, s.problem, "{}={}", k.name, k.example);
        }
    }

    #[test]
    fn skip_zero_follows_the_drag() {
        assert_eq!(skip_zero(0.02, 0.005, 0.01), -0.01);
        assert_eq!(skip_zero(-0.02, -0.001, 0.01), 0.01);
        assert_eq!(skip_zero(0.2, 0.3, 0.01), 0.3);
        assert_eq!(skip_zero(0.2, 0.0, 0.01), -0.01);
        assert_eq!(skip_zero(0.0, 0.0, 0.01), 0.01);
    }

    #[test]
    fn clock_steps_periods_and_stops_at_the_end() {
        let mut c = Clock::new(1.0);
        c.step_period(0.3);
        assert!((c.t - 0.3).abs() < 1e-12);
        c.step_period(0.3);
        assert!((c.t - 0.6).abs() < 1e-12);
        c.toggle();
        c.advance(10.0);
        assert_eq!(c.t, 1.0);
        assert!(!c.playing);
        c.toggle();
        assert_eq!(c.t, 0.0);
        assert!(c.playing);
        assert_eq!(c.sample_index(0.01, 101), 0);
        c.seek(0.456);
        assert_eq!(c.sample_index(0.01, 101), 46);
        c.set_speed(100.0);
        assert_eq!(c.speed, 10.0);
    }
}
