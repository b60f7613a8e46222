//! The on-disk schema of scenario files and its validation.

use glam::DVec2;
use serde::Deserialize;

use super::keys::{FINITE, KEYS, POSITIVE, VEC2};
use super::{Scenario, ScenarioError};
use crate::sim::{
    Actuators, Approx, Controller, ControllerKind, Digital, Disturbance, Pose, Problem, Reference,
    Robot, Saturation, Schedule, Short, SimOptions, SwitchingSet, Trigger, Wheels,
};

/// The smallest `simulation.atol` accepted: the step-size control compares
/// each step's error estimate with atol + rtol·|y|, and for a component of
/// the state near 0 the estimate's rounding noise (about 1e-16·h·|ẏ|) must
/// stay below it; with rtol ≥ 1e-14 (its own lower bound) this keeps every
/// step acceptable.
pub const MIN_ATOL: f64 = 1e-15;

/// The longest `digital.delay`, in sample periods: τ ≤ 100·Ts (the
/// validator's rule and the app's repair).
pub const MAX_DELAY_PERIODS: f64 = 100.0;

/// The largest seed (`schedule.seed`, `digital.seed`, `montecarlo --seed`
/// plus its runs): the largest TOML integer, 2⁶³ − 1, so that every seed
/// can be written in a scenario file and read back.
pub const MAX_SEED: u64 = i64::MAX as u64;

/// The rule every seed obeys, for messages.
pub fn seed_rule() -> String {
    format!("must be an integer in 0..={MAX_SEED} (a TOML integer ≥ 0)")
}

/// Most samples a run may write (10 million rows).
pub const MAX_SAMPLES: u64 = 10_000_000;

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct FileScenario {
    name: Option<String>,
    description: Option<String>,
    robot: FileRobot,
    reference: FileReference,
    controller: FileController,
    schedule: FileSchedule,
    #[serde(default)]
    simulation: FileSimulation,
    actuators: Option<FileActuators>,
    disturbance: Option<FileDisturbance>,
    digital: Option<FileDigital>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileActuators {
    v_limit: Option<f64>,
    omega_limit: Option<f64>,
    wheel_radius: Option<f64>,
    track: Option<f64>,
    wheel_limit: Option<f64>,
    saturation: Option<String>,
    v_gain: Option<f64>,
    omega_gain: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileDisturbance {
    vx: Option<f64>,
    vy: Option<f64>,
    omega: Option<f64>,
    vx_amp: Option<f64>,
    vy_amp: Option<f64>,
    frequency: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileDigital {
    sample_period: Option<f64>,
    delay: Option<f64>,
    noise_position: Option<f64>,
    noise_heading: Option<f64>,
    seed: Option<i64>,
    trigger: Option<String>,
    trigger_sigma: Option<f64>,
    trigger_epsilon: Option<f64>,
    min_interval: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileRobot {
    d: f64,
    #[serde(default)]
    x0: f64,
    #[serde(default)]
    y0: f64,
    #[serde(default)]
    theta0: f64,
    width: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileReference {
    kind: String,
    center: Option<[f64; 2]>,
    radius: Option<f64>,
    rate: Option<f64>,
    phase: Option<f64>,
    start: Option<[f64; 2]>,
    velocity: Option<[f64; 2]>,
    half_width: Option<f64>,
    height: Option<f64>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileController {
    kind: Option<String>,
    k1: f64,
    k2: f64,
    rho: f64,
    set: Option<String>,
    inside: Option<String>,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct FileSchedule {
    kind: Option<String>,
    period: f64,
    width: Option<f64>,
    widths: Option<Vec<f64>>,
    width_min: Option<f64>,
    width_max: Option<f64>,
    seed: Option<i64>,
}

#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct FileSimulation {
    t_end: Option<f64>,
    sample_dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    settle_tol: Option<f64>,
    h_max: Option<f64>,
    max_steps: Option<i64>,
}

/// Collects validation failures for one origin.
struct Check<'a> {
    origin: &'a str,
}

impl Check<'_> {
    fn fail(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        rule: impl Into<String>,
    ) -> ScenarioError {
        ScenarioError::Invalid {
            origin: self.origin.to_string(),
            key: key.to_string(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }

    fn finite(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.fail(key, Short(v), FINITE))
        }
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64, ScenarioError> {
        self.finite(key, v)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(self.fail(key, Short(v), POSITIVE))
        }
    }

    /// A seed: a TOML integer ≥ 0, so in 0..=[`MAX_SEED`].
    fn seed(&self, key: &str, v: i64) -> Result<u64, ScenarioError> {
        u64::try_from(v).map_err(|_| self.fail(key, v, seed_rule()))
    }

    fn vec2(&self, key: &str, v: [f64; 2]) -> Result<DVec2, ScenarioError> {
        for c in v {
            if !c.is_finite() {
                return Err(self.fail(key, format!("{v:?}"), VEC2));
            }
        }
        Ok(DVec2::new(v[0], v[1]))
    }

    fn required<T>(&self, key: &str, v: Option<T>, kind: &str) -> Result<T, ScenarioError> {
        v.ok_or_else(|| ScenarioError::Invalid {
            origin: self.origin.to_string(),
            key: key.to_string(),
            value: "(missing)".to_string(),
            rule: format!("required for kind `{kind}`"),
        })
    }

    /// Rejects keys given for a kind they do not apply to: of the keys
    /// `given` (each with whether it is), the first, in the table's order,
    /// whose entry in [`KEYS`] does not list `kind`.
    fn unused(
        &self,
        section: &str,
        kind: &str,
        given: &[(&str, bool)],
    ) -> Result<(), ScenarioError> {
        let present = |field: &str| given.iter().any(|(key, p)| *key == field && *p);
        let refused = KEYS.iter().find(|k| {
            k.section() == section
                && k.only.is_some_and(|only| !only.contains(&kind))
                && present(k.field())
        });
        match refused {
            Some(key) => Err(ScenarioError::Invalid {
                origin: self.origin.to_string(),
                key: key.name.to_string(),
                value: "(given)".to_string(),
                rule: format!("does not apply to {section} kind `{kind}`"),
            }),
            None => Ok(()),
        }
    }
}

impl FileReference {
    /// Each optional key of the section, and whether it is given.
    fn given(&self) -> [(&'static str, bool); 8] {
        [
            ("center", self.center.is_some()),
            ("radius", self.radius.is_some()),
            ("rate", self.rate.is_some()),
            ("phase", self.phase.is_some()),
            ("start", self.start.is_some()),
            ("velocity", self.velocity.is_some()),
            ("half_width", self.half_width.is_some()),
            ("height", self.height.is_some()),
        ]
    }
}

impl FileSchedule {
    /// Each optional key of the section, and whether it is given.
    fn given(&self) -> [(&'static str, bool); 5] {
        [
            ("width", self.width.is_some()),
            ("widths", self.widths.is_some()),
            ("width_min", self.width_min.is_some()),
            ("width_max", self.width_max.is_some()),
            ("seed", self.seed.is_some()),
        ]
    }
}

impl FileScenario {
    pub(super) fn validate(self, origin: &str) -> Result<Scenario, ScenarioError> {
        let c = Check { origin };

        // Robot.
        let r = &self.robot;
        let d = c.finite("robot.d", r.d)?;
        if d == 0.0 {
            return Err(c.fail("robot.d", Short(d), "must be non-zero (the paper needs d ≠ 0: with d = 0 the ẽy channel cannot be controlled)"));
        }
        let initial = Pose {
            m: DVec2::new(c.finite("robot.x0", r.x0)?, c.finite("robot.y0", r.y0)?),
            theta: c.finite("robot.theta0", r.theta0)?,
        };
        let width = r.width.map(|w| c.positive("robot.width", w)).transpose()?;

        // Reference.
        let f = &self.reference;
        let given = f.given();
        let reference = match f.kind.as_str() {
            "paper" => {
                c.unused("reference", "paper", &given)?;
                Reference::PaperCircle
            }
            "circle" => {
                c.unused("reference", "circle", &given)?;
                Reference::Circle {
                    center: c.vec2("reference.center", f.center.unwrap_or([0.0, 0.0]))?,
                    radius: c.positive(
                        "reference.radius",
                        c.required("reference.radius", f.radius, "circle")?,
                    )?,
                    rate: c.finite("reference.rate", f.rate.unwrap_or(1.0))?,
                    phase: c.finite("reference.phase", f.phase.unwrap_or(0.0))?,
                }
            }
            "line" => {
                c.unused("reference", "line", &given)?;
                Reference::Line {
                    start: c.vec2("reference.start", f.start.unwrap_or([0.0, 0.0]))?,
                    velocity: c.vec2(
                        "reference.velocity",
                        c.required("reference.velocity", f.velocity, "line")?,
                    )?,
                }
            }
            "figure-eight" => {
                c.unused("reference", "figure-eight", &given)?;
                Reference::FigureEight {
                    center: c.vec2("reference.center", f.center.unwrap_or([0.0, 0.0]))?,
                    half_width: c.positive(
                        "reference.half_width",
                        c.required("reference.half_width", f.half_width, "figure-eight")?,
                    )?,
                    height: c.positive(
                        "reference.height",
                        c.required("reference.height", f.height, "figure-eight")?,
                    )?,
                    rate: c.finite("reference.rate", f.rate.unwrap_or(1.0))?,
                    phase: c.finite("reference.phase", f.phase.unwrap_or(0.0))?,
                }
            }
            other => {
                return Err(c.fail(
                    "reference.kind",
                    format!("\"{other}\""),
                    "must be one of \"paper\", \"circle\", \"line\", \"figure-eight\"",
                ))
            }
        };

        // Controller.
        let k = &self.controller;
        let kind = match k.kind.as_deref().unwrap_or("intermittent") {
            "intermittent" => ControllerKind::Intermittent,
            "continuous" => ControllerKind::Continuous,
            other => {
                return Err(c.fail(
                    "controller.kind",
                    format!("\"{other}\""),
                    "must be \"intermittent\" (the paper's law) or \"continuous\" (baseline)",
                ))
            }
        };
        let set = match k.set.as_deref().unwrap_or("box") {
            "box" => SwitchingSet::Box,
            "disc" => SwitchingSet::Disc,
            other => {
                return Err(c.fail(
                    "controller.set",
                    format!("\"{other}\""),
                    "must be \"box\" (the paper's Ωρ) or \"disc\" (|ẽ| ≤ 1/ρ)",
                ))
            }
        };
        let inside = match k.inside.as_deref().unwrap_or("continuous") {
            "continuous" => crate::sim::InsideLaw::Continuous,
            "intermittent" => crate::sim::InsideLaw::Intermittent,
            other => {
                return Err(c.fail(
                    "controller.inside",
                    format!("\"{other}\""),
                    "must be \"continuous\" ((3.1) inside Ωρ, the paper) or \"intermittent\" ((3.2)'s windows inside Ωρ too)",
                ))
            }
        };
        if kind == ControllerKind::Continuous && inside == crate::sim::InsideLaw::Intermittent {
            return Err(c.fail(
                "controller.inside",
                "\"intermittent\"",
                "does not apply to controller kind `continuous` (the baseline applies (3.1) everywhere, with no schedule); use controller.kind = \"intermittent\"",
            ));
        }
        let controller = Controller {
            kind,
            k1: c.positive("controller.k1", k.k1)?,
            k2: c.positive("controller.k2", k.k2)?,
            rho: c.positive("controller.rho", k.rho)?,
            set,
            inside,
        };

        // Schedule.
        let s = &self.schedule;
        let period = c.positive("schedule.period", s.period)?;
        let in_period = |key: &str, w: f64| -> Result<f64, ScenarioError> {
            c.finite(key, w)?;
            if w > 0.0 && w < period {
                Ok(w)
            } else {
                Err(c.fail(
                    key,
                    Short(w),
                    format!("must satisfy 0 < width < period (= {})", Short(period)),
                ))
            }
        };
        let given = s.given();
        let schedule = match s.kind.as_deref().unwrap_or("periodic") {
            "periodic" => {
                c.unused("schedule", "periodic", &given)?;
                Schedule::Periodic {
                    period,
                    width: in_period(
                        "schedule.width",
                        c.required("schedule.width", s.width, "periodic")?,
                    )?,
                }
            }
            "list" => {
                c.unused("schedule", "list", &given)?;
                let widths = c.required("schedule.widths", s.widths.clone(), "list")?;
                if widths.is_empty() {
                    return Err(c.fail("schedule.widths", "[]", "must list at least one width"));
                }
                if widths.len() > super::MAX_LIST_WIDTHS {
                    return Err(c.fail(
                        "schedule.widths",
                        format!("a list of {} widths", widths.len()),
                        format!(
                            "at most {} widths are allowed (the list repeats: list one cycle)",
                            super::MAX_LIST_WIDTHS
                        ),
                    ));
                }
                for (i, &w) in widths.iter().enumerate() {
                    in_period(&format!("schedule.widths[{i}]"), w)?;
                }
                Schedule::List { period, widths }
            }
            "random" => {
                c.unused("schedule", "random", &given)?;
                let min = in_period(
                    "schedule.width_min",
                    c.required("schedule.width_min", s.width_min, "random")?,
                )?;
                let max = in_period(
                    "schedule.width_max",
                    c.required("schedule.width_max", s.width_max, "random")?,
                )?;
                if min > max {
                    return Err(c.fail(
                        "schedule.width_max",
                        Short(max),
                        format!("must be ≥ schedule.width_min (= {})", Short(min)),
                    ));
                }
                Schedule::Random {
                    period,
                    min,
                    max,
                    seed: c.seed("schedule.seed", s.seed.unwrap_or(0))?,
                }
            }
            "impulsive" => {
                c.unused("schedule", "impulsive", &given)?;
                Schedule::Impulsive { period }
            }
            other => {
                return Err(c.fail(
                    "schedule.kind",
                    format!("\"{other}\""),
                    "must be one of \"periodic\", \"list\", \"random\", \"impulsive\"",
                ))
            }
        };

        // Simulation settings.
        let defaults = SimOptions::default();
        let m = &self.simulation;
        let t_end = c.positive("simulation.t_end", m.t_end.unwrap_or(defaults.t_end))?;
        if t_end > 1e6 {
            return Err(c.fail("simulation.t_end", Short(t_end), "must be ≤ 1e6 s"));
        }
        let sample_dt = c.positive(
            "simulation.sample_dt",
            m.sample_dt.unwrap_or(defaults.sample_dt),
        )?;
        let rtol = c.positive("simulation.rtol", m.rtol.unwrap_or(defaults.rtol))?;
        if !(1e-14..=1e-2).contains(&rtol) {
            return Err(c.fail("simulation.rtol", Short(rtol), "must be in [1e-14, 1e-2]"));
        }
        let atol = c.positive("simulation.atol", m.atol.unwrap_or(defaults.atol))?;
        if atol < MIN_ATOL {
            return Err(c.fail(
                "simulation.atol",
                Short(atol),
                format!("must be ≥ {MIN_ATOL:e} (below it the error estimate of a state component near 0 is rounding noise, and no step is accepted)"),
            ));
        }
        let settle_tol = c.positive(
            "simulation.settle_tol",
            m.settle_tol.unwrap_or(defaults.settle_tol),
        )?;
        let h_max = c.positive("simulation.h_max", m.h_max.unwrap_or(defaults.h_max))?;
        // A TOML integer, so at most 2⁶³ − 1 (a larger one is no TOML).
        let max_steps = match m.max_steps {
            None => defaults.max_steps,
            Some(n) => u64::try_from(n)
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| c.fail("simulation.max_steps", n, "must be ≥ 1"))?,
        };
        let options = SimOptions {
            t_end,
            sample_dt,
            rtol,
            atol,
            settle_tol,
            h_max,
            max_steps,
        };
        let n = (t_end / sample_dt + 1e-9).floor() + 1.0;
        if n > MAX_SAMPLES as f64 {
            return Err(c.fail(
                "simulation.sample_dt",
                Short(sample_dt),
                format!(
                    "gives {} samples over t_end = {} s; at most {MAX_SAMPLES} are allowed",
                    if n < 1e16 {
                        format!("{n:.0}")
                    } else {
                        Approx(n).to_string()
                    },
                    Short(t_end)
                ),
            ));
        }

        let actuators = self
            .actuators
            .as_ref()
            .map(|a| a.validate(&c))
            .transpose()?;
        let disturbance = self
            .disturbance
            .as_ref()
            .map(|d| d.validate(&c))
            .transpose()?;
        let digital = self.digital.as_ref().map(|d| d.validate(&c)).transpose()?;
        if controller.inside == crate::sim::InsideLaw::Intermittent && schedule.is_impulsive() {
            return Err(c.fail(
                "controller.inside",
                "\"intermittent\"",
                "does not apply with schedule.kind = \"impulsive\": its windows have width 0, so inside Ωρ no input would ever act",
            ));
        }
        if let (Some(a), Schedule::Impulsive { .. }) = (&actuators, &schedule) {
            if a.has_limits() && controller.kind == ControllerKind::Intermittent {
                return Err(c.fail(
                    "schedule.kind",
                    "\"impulsive\"",
                    "does not apply with actuator limits (actuators.v_limit, omega_limit, wheel_limit): an impulse needs unbounded input",
                ));
            }
        }
        if let (Some(g), Schedule::Impulsive { period }) = (&digital, &schedule) {
            if matches!(g.trigger, Trigger::Event { .. })
                && controller.kind == ControllerKind::Intermittent
            {
                return Err(c.fail(
                    "schedule.kind",
                    "\"impulsive\"",
                    "does not apply with digital.trigger = \"event\": the impulses fall on the period starts kT, not on events",
                ));
            }
            impulses_on_samples(&c, *period, g.sample_period, controller.kind)?;
            let gains = actuators
                .as_ref()
                .is_some_and(|a| a.v_gain != 1.0 || a.omega_gain != 1.0);
            if gains && controller.kind == ControllerKind::Intermittent {
                return Err(c.fail(
                    "schedule.kind",
                    "\"impulsive\"",
                    "does not apply with actuator gains under [digital]: the controller plans each jump on its model of the robot, which executes it in no time",
                ));
            }
        }

        Ok(Scenario {
            name: self.name.unwrap_or_else(|| "unnamed".to_string()),
            description: self.description.unwrap_or_default(),
            problem: Problem {
                robot: Robot { d, initial, width },
                reference,
                controller,
                schedule,
                actuators,
                disturbance,
                digital,
            },
            options,
        })
    }
}

/// Under a digital controller the impulsive law's impulses fall on samples:
/// T must be an integer multiple of Ts (within 1e-9, relative), unless the
/// continuous baseline ignores the schedule.
fn impulses_on_samples(
    c: &Check<'_>,
    period: f64,
    ts: f64,
    kind: ControllerKind,
) -> Result<(), ScenarioError> {
    let ratio = period / ts;
    let n = ratio.round();
    if kind == ControllerKind::Continuous || (n >= 1.0 && (ratio - n).abs() <= 1e-9 * n) {
        return Ok(());
    }
    Err(c.fail(
        "schedule.period",
        Short(period),
        format!(
            "must be an integer multiple of digital.sample_period (= {}) for the impulsive schedule under [digital]: the impulses are applied at samples",
            Short(ts)
        ),
    ))
}

impl FileActuators {
    fn validate(&self, c: &Check<'_>) -> Result<Actuators, ScenarioError> {
        let limit = |key: &str, v: Option<f64>| v.map(|v| c.positive(key, v)).transpose();
        let v_limit = limit("actuators.v_limit", self.v_limit)?;
        let omega_limit = limit("actuators.omega_limit", self.omega_limit)?;
        let radius = limit("actuators.wheel_radius", self.wheel_radius)?;
        let track = limit("actuators.track", self.track)?;
        let wheel_limit = limit("actuators.wheel_limit", self.wheel_limit)?;
        let wheel_keys = [
            ("actuators.wheel_radius", radius),
            ("actuators.track", track),
            ("actuators.wheel_limit", wheel_limit),
        ];
        let wheels = match (radius, track, wheel_limit) {
            (Some(radius), Some(track), Some(limit)) => Some(Wheels {
                radius,
                track,
                limit,
            }),
            (None, None, None) => None,
            _ => {
                let missing = wheel_keys
                    .iter()
                    .find(|(_, v)| v.is_none())
                    .map_or("", |k| k.0);
                let given: Vec<&str> = wheel_keys
                    .iter()
                    .filter(|(_, v)| v.is_some())
                    .map(|k| k.0)
                    .collect();
                return Err(c.fail(
                    missing,
                    "(missing)",
                    format!(
                        "wheel limits need all of actuators.wheel_radius, actuators.track and actuators.wheel_limit (given: {})",
                        given.join(", ")
                    ),
                ));
            }
        };
        let saturation = match self.saturation.as_deref().unwrap_or("clip") {
            "clip" => Saturation::Clip,
            "scale" => Saturation::Scale,
            other => return Err(c.fail(
                "actuators.saturation",
                format!("\"{other}\""),
                "must be \"clip\" (each limit in turn) or \"scale\" (one factor, same curvature)",
            )),
        };
        Ok(Actuators {
            v_limit,
            omega_limit,
            wheels,
            saturation,
            v_gain: c.positive("actuators.v_gain", self.v_gain.unwrap_or(1.0))?,
            omega_gain: c.positive("actuators.omega_gain", self.omega_gain.unwrap_or(1.0))?,
        })
    }
}

impl FileDisturbance {
    fn validate(&self, c: &Check<'_>) -> Result<Disturbance, ScenarioError> {
        let f = |key: &str, v: Option<f64>| c.finite(key, v.unwrap_or(0.0));
        let frequency = f("disturbance.frequency", self.frequency)?;
        if frequency < 0.0 {
            return Err(c.fail(
                "disturbance.frequency",
                Short(frequency),
                "must be ≥ 0 (Hz)",
            ));
        }
        Ok(Disturbance {
            vx: f("disturbance.vx", self.vx)?,
            vy: f("disturbance.vy", self.vy)?,
            omega: f("disturbance.omega", self.omega)?,
            vx_amp: f("disturbance.vx_amp", self.vx_amp)?,
            vy_amp: f("disturbance.vy_amp", self.vy_amp)?,
            frequency,
        })
    }
}

impl FileDigital {
    fn validate(&self, c: &Check<'_>) -> Result<Digital, ScenarioError> {
        let trigger = self.trigger(c)?.validate(self, c)?;
        let ts = match (self.sample_period, trigger) {
            (Some(ts), _) => c.positive("digital.sample_period", ts)?,
            // No sampling: the event rule is watched on the exact arc.
            (None, Trigger::Event { .. }) => 0.0,
            (None, Trigger::Periodic) => {
                return Err(ScenarioError::Invalid {
                    origin: c.origin.to_string(),
                    key: "digital.sample_period".to_string(),
                    value: "(missing)".to_string(),
                    rule: "required when [digital] is given (Ts > 0, s), unless digital.trigger = \"event\"".to_string(),
                })
            }
        };
        let delay = c.finite("digital.delay", self.delay.unwrap_or(0.0))?;
        if delay < 0.0 {
            return Err(c.fail("digital.delay", Short(delay), "must be ≥ 0 (s)"));
        }
        if ts > 0.0 && delay > MAX_DELAY_PERIODS * ts {
            return Err(c.fail(
                "digital.delay",
                Short(delay),
                format!(
                    "must be ≤ {MAX_DELAY_PERIODS}·digital.sample_period (= {})",
                    Short(MAX_DELAY_PERIODS * ts)
                ),
            ));
        }
        let sigma = |key: &str, v: Option<f64>| -> Result<f64, ScenarioError> {
            let v = c.finite(key, v.unwrap_or(0.0))?;
            if v < 0.0 {
                Err(c.fail(key, Short(v), "must be ≥ 0 (a standard deviation)"))
            } else {
                Ok(v)
            }
        };
        Ok(Digital {
            sample_period: ts,
            delay,
            noise_position: sigma("digital.noise_position", self.noise_position)?,
            noise_heading: sigma("digital.noise_heading", self.noise_heading)?,
            seed: c.seed("digital.seed", self.seed.unwrap_or(1))?,
            trigger,
        })
    }

    /// `digital.trigger`: periodic (the default) or event.
    fn trigger(&self, c: &Check<'_>) -> Result<FileTrigger, ScenarioError> {
        match self.trigger.as_deref().unwrap_or("periodic") {
            "periodic" => Ok(FileTrigger::Periodic),
            "event" => Ok(FileTrigger::Event),
            other => Err(c.fail(
                "digital.trigger",
                format!("\"{other}\""),
                "must be \"periodic\" (a command every sample) or \"event\" (a command when |ẽ − ẽ(t_k)| ≥ σ|ẽ| + ε)",
            )),
        }
    }
}

/// The value of `digital.trigger`, before its parameters are read.
enum FileTrigger {
    Periodic,
    Event,
}

impl FileTrigger {
    /// The trigger with its parameters: σ ∈ [0, 1), ε ≥ 0, min_interval ≥ 0
    /// (defaults 0.1, 0.001 m, 0), not all three 0 (Zeno); none of them
    /// with the periodic trigger.
    fn validate(self, d: &FileDigital, c: &Check<'_>) -> Result<Trigger, ScenarioError> {
        let given = [
            ("digital.trigger_sigma", d.trigger_sigma),
            ("digital.trigger_epsilon", d.trigger_epsilon),
            ("digital.min_interval", d.min_interval),
        ];
        if let FileTrigger::Periodic = self {
            return match given.iter().find(|(_, v)| v.is_some()) {
                Some((key, _)) => Err(c.fail(
                    key,
                    "(given)",
                    "applies only with digital.trigger = \"event\" (the trigger is periodic)",
                )),
                None => Ok(Trigger::Periodic),
            };
        }
        let sigma = c.finite("digital.trigger_sigma", d.trigger_sigma.unwrap_or(0.1))?;
        if !(0.0..1.0).contains(&sigma) {
            return Err(c.fail(
                "digital.trigger_sigma",
                Short(sigma),
                "must be in [0, 1) (the relative threshold σ)",
            ));
        }
        let epsilon = c.finite(
            "digital.trigger_epsilon",
            d.trigger_epsilon.unwrap_or(0.001),
        )?;
        if epsilon < 0.0 {
            return Err(c.fail("digital.trigger_epsilon", Short(epsilon), "must be ≥ 0 (m)"));
        }
        let min_interval = c.finite("digital.min_interval", d.min_interval.unwrap_or(0.0))?;
        if min_interval < 0.0 {
            return Err(c.fail(
                "digital.min_interval",
                Short(min_interval),
                "must be ≥ 0 (s)",
            ));
        }
        if sigma == 0.0 && epsilon == 0.0 && min_interval == 0.0 {
            return Err(c.fail(
                "digital.trigger_epsilon",
                Short(epsilon),
                "must be > 0 when digital.trigger_sigma = 0 and digital.min_interval = 0: with all three 0 the rule |ẽ − ẽ(t_k)| ≥ σ|ẽ| + ε fires at every instant (Zeno); give σ > 0, ε > 0 or min_interval > 0",
            ));
        }
        Ok(Trigger::Event {
            sigma,
            epsilon,
            min_interval,
        })
    }
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Writes a scenario in the file format.
pub(super) fn to_toml(s: &Scenario) -> String {
    use std::fmt::Write;
    let p = &s.problem;
    let mut out = String::new();
    let _ = writeln!(out, "name = {}", toml_string(&s.name));
    if !s.description.is_empty() {
        let _ = writeln!(out, "description = {}", toml_string(&s.description));
    }
    let r = &p.robot;
    let _ = writeln!(
        out,
        "\n[robot]\nd = {:?}\nx0 = {:?}\ny0 = {:?}\ntheta0 = {:?}",
        r.d, r.initial.m.x, r.initial.m.y, r.initial.theta
    );
    if let Some(w) = r.width {
        let _ = writeln!(out, "width = {w:?}");
    }
    out.push_str("\n[reference]\n");
    match &p.reference {
        Reference::PaperCircle => out.push_str("kind = \"paper\"\n"),
        Reference::Circle {
            center,
            radius,
            rate,
            phase,
        } => {
            let _ = writeln!(
                out,
                "kind = \"circle\"\ncenter = [{:?}, {:?}]\nradius = {radius:?}\nrate = {rate:?}\nphase = {phase:?}",
                center.x, center.y
            );
        }
        Reference::Line { start, velocity } => {
            let _ = writeln!(
                out,
                "kind = \"line\"\nstart = [{:?}, {:?}]\nvelocity = [{:?}, {:?}]",
                start.x, start.y, velocity.x, velocity.y
            );
        }
        Reference::FigureEight {
            center,
            half_width,
            height,
            rate,
            phase,
        } => {
            let _ = writeln!(
                out,
                "kind = \"figure-eight\"\ncenter = [{:?}, {:?}]\nhalf_width = {half_width:?}\nheight = {height:?}\nrate = {rate:?}\nphase = {phase:?}",
                center.x, center.y
            );
        }
    }
    let c = &p.controller;
    let kind = match c.kind {
        ControllerKind::Intermittent => "intermittent",
        ControllerKind::Continuous => "continuous",
    };
    let _ = writeln!(
        out,
        "\n[controller]\nkind = \"{kind}\"\nk1 = {:?}\nk2 = {:?}\nrho = {:?}\nset = \"{}\"",
        c.k1,
        c.k2,
        c.rho,
        c.set.as_str()
    );
    // Written only where it is not the default, so that the TOML of every
    // scenario without it is as before.
    if c.inside == crate::sim::InsideLaw::Intermittent {
        out.push_str("inside = \"intermittent\"\n");
    }
    out.push_str("\n[schedule]\n");
    match &p.schedule {
        Schedule::Periodic { period, width } => {
            let _ = writeln!(
                out,
                "kind = \"periodic\"\nperiod = {period:?}\nwidth = {width:?}"
            );
        }
        Schedule::List { period, widths } => {
            let list: Vec<String> = widths.iter().map(|w| format!("{w:?}")).collect();
            let _ = writeln!(
                out,
                "kind = \"list\"\nperiod = {period:?}\nwidths = [{}]",
                list.join(", ")
            );
        }
        Schedule::Random {
            period,
            min,
            max,
            seed,
        } => {
            let _ = writeln!(
                out,
                "kind = \"random\"\nperiod = {period:?}\nwidth_min = {min:?}\nwidth_max = {max:?}\nseed = {seed}"
            );
        }
        Schedule::Impulsive { period } => {
            let _ = writeln!(out, "kind = \"impulsive\"\nperiod = {period:?}");
        }
    }
    let o = &s.options;
    let _ = writeln!(
        out,
        "\n[simulation]\nt_end = {:?}\nsample_dt = {:?}\nrtol = {:?}\natol = {:?}\nsettle_tol = {:?}\nh_max = {:?}\nmax_steps = {}",
        o.t_end, o.sample_dt, o.rtol, o.atol, o.settle_tol, o.h_max, o.max_steps
    );
    if let Some(a) = &p.actuators {
        out.push_str("\n[actuators]\n");
        if let Some(l) = a.v_limit {
            let _ = writeln!(out, "v_limit = {l:?}");
        }
        if let Some(l) = a.omega_limit {
            let _ = writeln!(out, "omega_limit = {l:?}");
        }
        if let Some(w) = a.wheels {
            let _ = writeln!(
                out,
                "wheel_radius = {:?}\ntrack = {:?}\nwheel_limit = {:?}",
                w.radius, w.track, w.limit
            );
        }
        let _ = writeln!(
            out,
            "saturation = \"{}\"\nv_gain = {:?}\nomega_gain = {:?}",
            a.saturation.as_str(),
            a.v_gain,
            a.omega_gain
        );
    }
    if let Some(d) = &p.disturbance {
        let _ = writeln!(
            out,
            "\n[disturbance]\nvx = {:?}\nvy = {:?}\nomega = {:?}\nvx_amp = {:?}\nvy_amp = {:?}\nfrequency = {:?}",
            d.vx, d.vy, d.omega, d.vx_amp, d.vy_amp, d.frequency
        );
    }
    if let Some(g) = &p.digital {
        out.push_str("\n[digital]\n");
        if g.is_sampled() {
            let _ = writeln!(out, "sample_period = {:?}", g.sample_period);
        }
        let _ = writeln!(
            out,
            "delay = {:?}\nnoise_position = {:?}\nnoise_heading = {:?}\nseed = {}",
            g.delay, g.noise_position, g.noise_heading, g.seed
        );
        if let Trigger::Event {
            sigma,
            epsilon,
            min_interval,
        } = g.trigger
        {
            let _ = writeln!(
                out,
                "trigger = \"event\"\ntrigger_sigma = {sigma:?}\ntrigger_epsilon = {epsilon:?}\nmin_interval = {min_interval:?}"
            );
        }
    }
    out
}
