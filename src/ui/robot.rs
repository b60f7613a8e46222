//! The real-robot side of the app's state, as plain Rust: repairs of the
//! actuator and digital settings, the robot presets, the ideal-robot
//! comparison run and the Monte Carlo band computed in the background.
//!
//! The band never blocks the UI thread: [`RobotStudy::update`] (called on
//! every re-simulation) starts a worker thread for the current problem and
//! cancels a stale one; [`RobotStudy::poll`] (called every frame) picks up a
//! finished result.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::model::positive;
use crate::montecarlo::{self, Bands, Config, MonteCarlo, Progress, Summary};
use crate::scenario::{Scenario, MAX_DELAY_PERIODS};
use crate::sim::{simulate, Actuators, Digital, Problem, Run, SimOptions, Trigger, Wheels};

/// Runs the band starts with when noise is switched on.
pub const DEFAULT_RUNS: usize = 100;
/// Largest number of runs the control allows.
pub const MAX_RUNS: usize = 5000;
/// Smallest limit, sample period the editors allow.
pub const LIMIT_MIN: f64 = 1e-3;

/// A robot the Robot section can switch to: limits, controller and size.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotPreset {
    /// Name on the button.
    pub name: &'static str,
    /// Actuator limits and gains (`None`: ideal).
    pub actuators: Option<Actuators>,
    /// Digital controller (`None`: continuous time).
    pub digital: Option<Digital>,
    /// Drawn chassis width (m).
    pub width: Option<f64>,
}

/// The presets: the ideal robot and the shipped real ones (their
/// `[actuators]`, `[digital]` and `robot.width`, read from the shipped files).
pub fn presets() -> Vec<RobotPreset> {
    let mut out = vec![RobotPreset {
        name: "ideal",
        actuators: None,
        digital: None,
        width: None,
    }];
    for (name, file) in [("GRITSbot", "gritsbot"), ("TurtleBot3", "turtlebot3")] {
        // The shipped files are checked by the test suite; a broken one is skipped.
        if let Ok(s) = Scenario::shipped(file, &[]) {
            out.push(RobotPreset {
                name,
                actuators: s.problem.actuators,
                digital: s.problem.digital,
                width: s.problem.robot.width,
            });
        }
    }
    out
}

/// Applies a preset's robot to `problem` (gains, reference and start stay).
pub fn apply_preset(problem: &mut Problem, preset: &RobotPreset) {
    problem.actuators = preset.actuators.clone();
    problem.digital = preset.digital;
    problem.robot.width = preset.width;
}

/// The same problem on the ideal robot: no limits, gains, disturbance or
/// sampling.
pub fn ideal(problem: &Problem) -> Problem {
    Problem {
        actuators: None,
        disturbance: None,
        digital: None,
        ..problem.clone()
    }
}

/// Whether the problem has any part of the real-robot layer.
pub fn is_real(problem: &Problem) -> bool {
    problem.actuators.is_some() || problem.disturbance.is_some() || problem.digital.is_some()
}

fn non_negative(x: &mut f64) {
    positive(x, 0.0);
}

/// Repairs the real-robot settings into ones the scenario rules accept:
/// limits > 0, finite gains, Ts > 0 (or 0 with the event trigger),
/// 0 ≤ τ ≤ 100·Ts, σ ≥ 0, finite
/// disturbance. Values already valid are left untouched.
pub fn sanitize_robot(problem: &mut Problem) {
    if let Some(a) = &mut problem.actuators {
        for l in [&mut a.v_limit, &mut a.omega_limit].into_iter().flatten() {
            positive(l, LIMIT_MIN);
        }
        if let Some(w) = &mut a.wheels {
            positive(&mut w.radius, LIMIT_MIN);
            positive(&mut w.track, LIMIT_MIN);
            positive(&mut w.limit, LIMIT_MIN);
        }
        for g in [&mut a.v_gain, &mut a.omega_gain] {
            if !g.is_finite() {
                *g = 1.0;
            }
        }
    }
    if let Some(d) = &mut problem.digital {
        non_negative(&mut d.delay);
        // Ts = 0 is continuous event triggering: no period to repair or to
        // bound τ by.
        let unsampled = d.sample_period == 0.0 && matches!(d.trigger, Trigger::Event { .. });
        if !unsampled {
            positive(&mut d.sample_period, LIMIT_MIN);
            d.delay = d.delay.min(MAX_DELAY_PERIODS * d.sample_period);
        }
        non_negative(&mut d.noise_position);
        non_negative(&mut d.noise_heading);
    }
    if let Some(w) = &mut problem.disturbance {
        for x in [
            &mut w.vx,
            &mut w.vy,
            &mut w.omega,
            &mut w.vx_amp,
            &mut w.vy_amp,
            &mut w.frequency,
        ] {
            if !x.is_finite() {
                *x = 0.0;
            }
        }
    }
}

/// Default wheels when the editor switches them on: the GRITSbot's.
pub const DEFAULT_WHEELS: Wheels = Wheels {
    radius: 0.016,
    track: 0.105,
    limit: 12.5,
};

/// The effective bounds on |v| and |ω| (each alone) of `a`: its explicit
/// limits and what the wheel limit implies (r·w and 2r·w/track).
pub fn effective_limits(a: &Actuators) -> (Option<f64>, Option<f64>) {
    let wv = a.wheels.map(|w| w.radius * w.limit);
    let wo = a.wheels.map(|w| 2.0 * w.radius * w.limit / w.track);
    let min = |x: Option<f64>, y: Option<f64>| match (x, y) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    };
    (min(a.v_limit, wv), min(a.omega_limit, wo))
}

/// A finished band and what it was computed for.
#[derive(Clone, Debug)]
pub struct BandResult {
    /// The bands of |ẽ|.
    pub bands: Bands,
    /// The summary over the runs.
    pub summary: Summary,
    /// Wall time of the computation (ms).
    pub elapsed_ms: f64,
    /// N's path in the first [`TRAIL_RUNS`] runs (seeds S, S + 1, …), on
    /// the run's sample grid: drawn faint in the world view.
    pub trails: Vec<Vec<[f64; 2]>>,
}

/// How many runs of the study the world view draws as faint trails.
pub const TRAIL_RUNS: usize = 5;

/// N's path in runs `seed, seed + 1, …` (`count` of them), each exactly
/// `simulate` with that noise seed.
pub fn noisy_trails(
    problem: &Problem,
    options: &SimOptions,
    seed: u64,
    count: usize,
) -> Vec<Vec<[f64; 2]>> {
    (0..count as u64)
        .filter_map(|i| {
            let run = simulate(&problem.with_noise_seed(seed.checked_add(i)?), options).ok()?;
            Some(run.samples.iter().map(|s| s.n.to_array()).collect())
        })
        .collect()
}

type Finished = (MonteCarlo, Vec<Vec<[f64; 2]>>);
type Slot = Arc<Mutex<Option<Result<Option<Finished>, String>>>>;

/// A band being computed on a worker thread.
#[derive(Clone, Debug)]
struct Job {
    key: StudyKey,
    progress: Arc<Progress>,
    slot: Slot,
    started: Instant,
}

/// What a band depends on.
#[derive(Clone, Debug, PartialEq)]
struct StudyKey {
    problem: Problem,
    options: SimOptions,
    runs: usize,
}

/// The ideal-robot run and the Monte Carlo band of the model's problem.
#[derive(Clone, Debug, Default)]
pub struct RobotStudy {
    /// Runs of the band (0: off). Used only when the noise is on.
    pub runs: usize,
    /// The same problem on the ideal robot (only for a real robot).
    pub ideal: Option<Run>,
    ideal_key: Option<(Problem, SimOptions)>,
    /// The band of the current problem, once computed.
    pub band: Option<BandResult>,
    band_key: Option<StudyKey>,
    job: Option<Job>,
    /// Why the last band could not be computed.
    pub error: Option<String>,
    /// Bumped whenever `band` changes (the app re-uploads the scene, whose
    /// faint trails come from it).
    pub generation: u64,
}

impl RobotStudy {
    /// A study with the default number of runs.
    pub fn new() -> RobotStudy {
        RobotStudy {
            runs: DEFAULT_RUNS,
            ..RobotStudy::default()
        }
    }

    /// Follows a re-simulation of `scenario`: the ideal run (cached), and a
    /// band started in the background when the noise is on and the problem,
    /// the options or the run count changed. A stale job is cancelled.
    pub fn update(&mut self, scenario: &Scenario) {
        let problem = &scenario.problem;
        if is_real(problem) {
            let key = (ideal(problem), scenario.options.clone());
            if self.ideal_key.as_ref() != Some(&key) {
                self.ideal = simulate(&key.0, &key.1).ok();
                self.ideal_key = Some(key);
            }
        } else {
            self.ideal = None;
            self.ideal_key = None;
        }
        if !montecarlo::has_noise(problem) || self.runs == 0 {
            self.cancel();
            if self.band.is_some() {
                self.generation += 1;
            }
            self.band = None;
            self.band_key = None;
            self.error = None;
            return;
        }
        let key = StudyKey {
            problem: problem.clone(),
            options: scenario.options.clone(),
            runs: self.runs,
        };
        if self.band_key.as_ref() == Some(&key) || self.job.as_ref().is_some_and(|j| j.key == key) {
            return;
        }
        self.cancel();
        self.start(key);
    }

    fn cancel(&mut self) {
        if let Some(job) = self.job.take() {
            job.progress.cancel();
        }
    }

    fn start(&mut self, key: StudyKey) {
        let progress = Arc::new(Progress::new());
        let slot: Slot = Arc::new(Mutex::new(None));
        let (p, s, k) = (progress.clone(), slot.clone(), key.clone());
        // Leave a core to the UI thread.
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get().saturating_sub(1))
            .max(1);
        let config = Config {
            runs: key.runs,
            base_seed: key.problem.digital.map_or(1, |d| d.seed),
            threads,
        };
        let spawned = std::thread::Builder::new()
            .name("montecarlo".into())
            .spawn(move || {
                let r = montecarlo::run(&k.problem, &k.options, &config, &p)
                    .map_err(|e| e.to_string())
                    .map(|mc| {
                        mc.map(|mc| {
                            let n = TRAIL_RUNS.min(config.runs);
                            let trails = noisy_trails(&k.problem, &k.options, config.base_seed, n);
                            (mc, trails)
                        })
                    });
                if let Ok(mut slot) = s.lock() {
                    *slot = Some(r);
                }
            });
        match spawned {
            Ok(_) => {
                self.job = Some(Job {
                    key,
                    progress,
                    slot,
                    started: Instant::now(),
                });
                self.error = None;
            }
            Err(e) => self.error = Some(format!("cannot start the Monte Carlo worker: {e}")),
        }
    }

    /// Takes a finished band, if the worker is done. Returns whether the
    /// band changed.
    pub fn poll(&mut self) -> bool {
        let Some(job) = &self.job else {
            return false;
        };
        let result = match job.slot.lock() {
            Ok(mut slot) => slot.take(),
            Err(_) => Some(Err("the Monte Carlo worker panicked".into())),
        };
        let Some(result) = result else {
            return false;
        };
        let elapsed_ms = job.started.elapsed().as_secs_f64() * 1e3;
        let key = job.key.clone();
        self.job = None;
        match result {
            Ok(Some((mc, trails))) => {
                self.band = Some(BandResult {
                    bands: mc.bands,
                    summary: mc.summary,
                    elapsed_ms,
                    trails,
                });
                self.band_key = Some(key);
                self.error = None;
                self.generation += 1;
                true
            }
            // Cancelled: a newer job replaced it.
            Ok(None) => false,
            Err(e) => {
                self.band = None;
                self.band_key = None;
                self.error = Some(e);
                self.generation += 1;
                true
            }
        }
    }

    /// (runs done, runs in all) of the band being computed, if any.
    pub fn in_progress(&self) -> Option<(usize, usize)> {
        self.job.as_ref().map(|j| (j.progress.done(), j.key.runs))
    }

    /// Whether the band shown is the current problem's (not a stale one).
    pub fn band_is_current(&self, scenario: &Scenario) -> bool {
        self.band_key
            .as_ref()
            .is_some_and(|k| k.problem == scenario.problem && k.options == scenario.options)
    }

    /// Waits (blocking) until no band is being computed. For tests and
    /// headless use only; the app polls instead.
    pub fn wait(&mut self, timeout: std::time::Duration) -> bool {
        let start = Instant::now();
        while self.job.is_some() {
            if self.poll() || self.job.is_none() {
                break;
            }
            if start.elapsed() > timeout {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitize_repairs_what_the_scenario_rules_reject() {
        let mut p = Scenario::paper().problem;
        p.actuators = Some(Actuators {
            v_limit: Some(-1.0),
            omega_limit: Some(f64::NAN),
            ..Actuators::default()
        });
        p.digital = Some(Digital {
            sample_period: 0.0,
            delay: 5.0,
            noise_position: -0.1,
            noise_heading: 0.0,
            seed: 1,
            trigger: crate::sim::Trigger::Periodic,
        });
        sanitize_robot(&mut p);
        let a = p.actuators.as_ref().unwrap();
        assert_eq!(
            (a.v_limit, a.omega_limit),
            (Some(LIMIT_MIN), Some(LIMIT_MIN))
        );
        let d = p.digital.unwrap();
        assert_eq!(d.sample_period, LIMIT_MIN);
        assert_eq!(d.delay, MAX_DELAY_PERIODS * LIMIT_MIN);
        assert_eq!(d.noise_position, 0.0);
        // The repaired problem passes the scenario's own validation.
        let s = Scenario {
            problem: p,
            ..Scenario::paper()
        };
        assert!(Scenario::from_toml_str(&s.to_toml(), "repaired", &[]).is_ok());
    }

    #[test]
    fn presets_carry_the_shipped_robots() {
        let p = presets();
        assert_eq!(p.len(), 3);
        let grits = &p[1];
        assert_eq!(grits.digital.map(|d| d.sample_period), Some(0.033));
        let a = grits.actuators.as_ref().unwrap();
        assert_eq!(a.v_limit, Some(0.2));
        let (v, _) = effective_limits(a);
        assert_eq!(v, Some(0.2));
    }
}
