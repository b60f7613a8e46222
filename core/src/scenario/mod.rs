//! Scenario files: one TOML file describes a whole experiment.
//!
//! ```toml
//! name = "paper"
//! [robot]        # d, x0, y0, theta0, width (drawn size, default |d|)
//! [reference]    # kind = "paper" | "circle" | "line" | "figure-eight"
//! [controller]   # kind = "intermittent" | "continuous", k1, k2, rho, set = "box" | "disc"
//! [schedule]     # kind = "periodic" | "list" | "random", period, width | widths | width_min/width_max/seed
//! [simulation]   # t_end, sample_dt, rtol, atol, settle_tol, h_max, max_steps
//! [actuators]    # optional: v_limit, omega_limit, wheel_radius, track, wheel_limit,
//!                #   saturation = "clip" | "scale", v_gain, omega_gain
//! [disturbance]  # optional: vx, vy, omega, vx_amp, vy_amp, frequency
//! [digital]      # optional: sample_period, delay, noise_position, noise_heading, seed
//!                #   trigger = "periodic" | "event", trigger_sigma, trigger_epsilon, min_interval
//! ```
//!
//! Every key, with its short name, unit, default and rule, is one entry of
//! [`keys::KEYS`] (what `intertrack keys` prints). Every value is validated
//! with a message that names the key, the value and the rule. `--set KEY=VALUE` overrides are applied to the parsed
//! document before validation, so they obey exactly the same rules.

pub mod keys;
pub mod limits;
mod schema;

use std::path::{Path, PathBuf};

pub use keys::ALIASES;
use keys::{keys_of_kind, KNOWN_KEYS};
use schema::FileScenario;
pub use schema::{seed_rule, MAX_DELAY_PERIODS, MAX_SEED, MIN_ATOL};

use crate::sim::{Problem, SimOptions};

/// The paper's example, shipped as `assets/scenarios/paper.toml`.
pub const PAPER_TOML: &str = include_str!("../../../assets/scenarios/paper.toml");

/// The scenarios shipped in `assets/scenarios`, embedded in the binary:
/// (name, TOML text). [`Scenario::shipped`] loads one by name.
pub const SHIPPED: [(&str, &str); 12] = [
    ("paper", PAPER_TOML),
    (
        "intermittent",
        include_str!("../../../assets/scenarios/intermittent.toml"),
    ),
    (
        "sliding",
        include_str!("../../../assets/scenarios/sliding.toml"),
    ),
    (
        "aperiodic",
        include_str!("../../../assets/scenarios/aperiodic.toml"),
    ),
    (
        "theorem-fails",
        include_str!("../../../assets/scenarios/theorem-fails.toml"),
    ),
    (
        "printed-only",
        include_str!("../../../assets/scenarios/printed-only.toml"),
    ),
    ("disc", include_str!("../../../assets/scenarios/disc.toml")),
    (
        "figure-eight",
        include_str!("../../../assets/scenarios/figure-eight.toml"),
    ),
    (
        "continuous",
        include_str!("../../../assets/scenarios/continuous.toml"),
    ),
    (
        "gritsbot",
        include_str!("../../../assets/scenarios/gritsbot.toml"),
    ),
    (
        "turtlebot3",
        include_str!("../../../assets/scenarios/turtlebot3.toml"),
    ),
    (
        "impulsive",
        include_str!("../../../assets/scenarios/impulsive.toml"),
    ),
];

/// Path of the default scenario, relative to the repository root.
pub const DEFAULT_SCENARIO: &str = "assets/scenarios/paper.toml";

/// Largest scenario text read or parsed (1 MiB): a scenario is a few
/// hundred bytes; the bound keeps a huge or endless file (`/dev/zero`) from
/// being read and parsed whole.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Most widths in a `list` schedule (it repeats: list one cycle).
pub const MAX_LIST_WIDTHS: usize = 10_000;

/// Reads a scenario file of at most [`MAX_SCENARIO_BYTES`], reading no
/// more than one byte past the bound.
fn read_scenario(path: &Path) -> Result<String, ScenarioError> {
    use std::io::Read;
    let io = |source| ScenarioError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut text = String::new();
    file.take(MAX_SCENARIO_BYTES as u64 + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    check_size(&text, &path.display().to_string())?;
    Ok(text)
}

/// Refuses a scenario text over [`MAX_SCENARIO_BYTES`].
fn check_size(text: &str, origin: &str) -> Result<(), ScenarioError> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge {
            origin: origin.to_string(),
        });
    }
    Ok(())
}

/// A validated experiment: the problem and the run settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// What the scenario shows.
    pub description: String,
    /// The closed-loop problem.
    pub problem: Problem,
    /// Horizon, sampling and tolerances.
    pub options: SimOptions,
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario file {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML is malformed or has keys or types the schema rejects.
    #[error("{origin}:{line}:{column}: {message}")]
    Parse {
        /// File name (or `<built-in>`).
        origin: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The scenario text is longer than [`MAX_SCENARIO_BYTES`].
    #[error("{origin}: the scenario is more than {MAX_SCENARIO_BYTES} bytes (1 MiB), the most read; a scenario is a few hundred bytes (a list schedule lists at most {MAX_LIST_WIDTHS} widths)")]
    TooLarge {
        /// File name (or `<built-in>`).
        origin: String,
    },
    /// A value breaks a rule of the model.
    #[error("{origin}: invalid {key} = {value}: {rule}")]
    Invalid {
        /// File name (or `<built-in>`).
        origin: String,
        /// Dotted key, e.g. `schedule.width`.
        key: String,
        /// The offending value as given.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// No shipped scenario has that name.
    #[error("no shipped scenario is called `{name}`; shipped: {known}")]
    UnknownShipped {
        /// The name asked for.
        name: String,
        /// The shipped names, comma-separated.
        known: String,
    },
    /// A `--set` argument is not of the form KEY=VALUE or names an unknown key.
    #[error("--set {arg}: {reason}")]
    BadSet {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        reason: String,
    },
}

impl Scenario {
    /// The paper's example (θ(0) = 0, an assumption: the paper gives none).
    ///
    /// ```
    /// let s = intertrack_core::scenario::Scenario::paper();
    /// assert_eq!(s.problem.robot.d, 0.2);
    /// assert_eq!(s.problem.controller.rho, 9.8);
    /// ```
    pub fn paper() -> Scenario {
        match Scenario::from_toml_str(PAPER_TOML, "<built-in paper.toml>", &[]) {
            Ok(s) => s,
            // The shipped file is checked by the test suite.
            Err(e) => panic!("the built-in paper scenario is invalid: {e}"),
        }
    }

    /// One of the [`SHIPPED`] scenarios by name, with `--set` overrides.
    ///
    /// ```
    /// use intertrack_core::scenario::Scenario;
    /// let s = Scenario::shipped("gritsbot", &["t_end=5"]).unwrap();
    /// assert!(s.problem.actuators.is_some());
    /// assert!(Scenario::shipped("nope", &[]).is_err());
    /// ```
    pub fn shipped(name: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
        let Some((_, text)) = SHIPPED.iter().find(|(n, _)| *n == name) else {
            let known: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
            return Err(ScenarioError::UnknownShipped {
                name: name.to_string(),
                known: known.join(", "),
            });
        };
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scenario::from_toml_str(text, &format!("<built-in {name}.toml>"), &sets)
    }

    /// Loads a scenario file and applies `--set` overrides.
    pub fn load(path: &Path, sets: &[String]) -> Result<Scenario, ScenarioError> {
        let text = read_scenario(path)?;
        Scenario::from_toml_str(&text, &path.display().to_string(), sets)
    }

    /// Parses scenario text (named `origin` in messages) and applies overrides.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        sets: &[String],
    ) -> Result<Scenario, ScenarioError> {
        check_size(text, origin)?;
        let parse_error = |e: toml::de::Error| {
            let (line, column) = e
                .span()
                .map(|span| line_column(text, span.start))
                .unwrap_or((1, 1));
            let message = e.message().trim();
            // Name the key the line sets, if it is one of ours; a seed out
            // of range gets the seeds' rule.
            let message = match key_at(text, line) {
                Some(key) if key.ends_with(".seed") && message.contains("integer") => {
                    format!("{key} {}", seed_rule())
                }
                Some(key) => format!("{key}: {message}"),
                None => message.to_string(),
            };
            ScenarioError::Parse {
                origin: origin.to_string(),
                line,
                column,
                message,
            }
        };
        // First pass with spans: syntax, unknown keys and types in the file.
        let file: FileScenario = toml::from_str(text).map_err(parse_error)?;
        let file = if sets.is_empty() {
            file
        } else {
            let mut table: toml::Table = toml::from_str(text).map_err(parse_error)?;
            for arg in sets {
                apply_set(&mut table, arg)?;
                // Check after each override, so the message names the culprit.
                if let Err(e) = table.clone().try_into::<FileScenario>() {
                    return Err(ScenarioError::BadSet {
                        arg: arg.clone(),
                        reason: e
                            .message()
                            .trim()
                            .replace("expected f64", "expected a number")
                            .replace("expected i64", "expected an integer"),
                    });
                }
            }
            table
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::BadSet {
                    arg: sets.join(" "),
                    reason: e.message().trim().to_string(),
                })?
        };
        let scenario = file.validate(origin)?;
        scenario.check_limits(origin)?;
        Ok(scenario)
    }

    /// Checks [`limits`]: magnitudes that would overflow and settings too
    /// stiff for the step budget (the error names the key). Scenarios from
    /// files and `--set` are checked on loading; call this after changing a
    /// scenario's problem or options in code (a sweep, an editor).
    pub fn check_limits(&self, origin: &str) -> Result<(), ScenarioError> {
        limits::check(&self.problem, &self.options).map_err(|e| ScenarioError::Invalid {
            origin: origin.to_string(),
            key: e.key,
            value: e.value,
            rule: e.rule,
        })
    }

    /// Serialises the scenario back to TOML (the same format as the files).
    pub fn to_toml(&self) -> String {
        schema::to_toml(self)
    }
}

/// A parsed scenario document kept before validation, so that many
/// variants of it (the cells of a sweep) can be validated without parsing
/// the text again. Overrides obey exactly the rules of `--set`.
///
/// ```
/// use intertrack_core::scenario::{Scenario, Template, PAPER_TOML};
/// let base = Template::parse(PAPER_TOML, "paper.toml", &["theta0=2".into()]).unwrap();
/// let cell = base.instantiate(&["rho=12".into()]).unwrap();
/// let direct = Scenario::from_toml_str(PAPER_TOML, "paper.toml", &["theta0=2".into(), "rho=12".into()]).unwrap();
/// assert_eq!(cell.problem, direct.problem);
/// ```
#[derive(Clone, Debug)]
pub struct Template {
    origin: String,
    text: String,
    sets: Vec<String>,
    table: toml::Table,
    base: Scenario,
}

impl Template {
    /// Parses scenario text, applies `sets` and validates the result (so a
    /// bad base is reported once, as by [`Scenario::from_toml_str`]).
    pub fn parse(text: &str, origin: &str, sets: &[String]) -> Result<Template, ScenarioError> {
        let base = Scenario::from_toml_str(text, origin, sets)?;
        let mut table: toml::Table = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            line: 1,
            column: 1,
            message: e.message().trim().to_string(),
        })?;
        for arg in sets {
            apply_set(&mut table, arg)?;
        }
        Ok(Template {
            origin: origin.to_string(),
            text: text.to_string(),
            sets: sets.to_vec(),
            table,
            base,
        })
    }

    /// Loads a scenario file as a template.
    pub fn load(path: &Path, sets: &[String]) -> Result<Template, ScenarioError> {
        let text = read_scenario(path)?;
        Template::parse(&text, &path.display().to_string(), sets)
    }

    /// The validated base scenario (no extra overrides).
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// The validated base scenario, taking the template apart.
    pub fn into_base(self) -> Scenario {
        self.base
    }

    /// The scenario text the template was parsed from.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The overrides applied to the text.
    pub fn sets(&self) -> &[String] {
        &self.sets
    }

    /// Where the template came from (a file name or `<built-in …>`).
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The base with further `KEY=VALUE` overrides, validated.
    pub fn instantiate(&self, sets: &[String]) -> Result<Scenario, ScenarioError> {
        let mut table = self.table.clone();
        for arg in sets {
            apply_set(&mut table, arg)?;
        }
        let file: FileScenario = match table.try_into() {
            Ok(file) => file,
            Err(e) => {
                // Name the override that broke the schema.
                let e: toml::de::Error = e;
                let arg = sets
                    .iter()
                    .find(|arg| {
                        let mut t = self.table.clone();
                        apply_set(&mut t, arg).is_err() || t.try_into::<FileScenario>().is_err()
                    })
                    .cloned()
                    .unwrap_or_else(|| sets.join(" "));
                return Err(ScenarioError::BadSet {
                    arg,
                    reason: e
                        .message()
                        .trim()
                        .replace("expected f64", "expected a number")
                        .replace("expected i64", "expected an integer"),
                });
            }
        };
        file.validate(&self.origin)
    }
}

/// The dotted key a `--set` key stands for (aliases resolved), if known.
///
/// ```
/// assert_eq!(intertrack_core::scenario::resolve_key("rho"), Some("controller.rho"));
/// assert_eq!(intertrack_core::scenario::resolve_key("schedule.width"), Some("schedule.width"));
/// assert_eq!(intertrack_core::scenario::resolve_key("nope"), None);
/// ```
pub fn resolve_key(key: &str) -> Option<&'static str> {
    let dotted = ALIASES
        .iter()
        .find(|(alias, _)| *alias == key)
        .map(|(_, full)| *full)
        .unwrap_or(key);
    KNOWN_KEYS.iter().find(|k| **k == dotted).copied()
}

/// Every key a scenario may contain, dotted (what `--set` accepts besides the
/// short aliases in [`ALIASES`]).
pub fn known_keys() -> &'static [&'static str] {
    KNOWN_KEYS
}

/// The known dotted key that line `line` (1-based) of `text` sets: its
/// `key =` under the last `[section]` header above it.
fn key_at(text: &str, line: usize) -> Option<&'static str> {
    let lines: Vec<&str> = text.lines().collect();
    let here = lines.get(line.checked_sub(1)?)?;
    let (key, _) = here.split_once('=')?;
    let key = key.trim();
    let section = lines[..line - 1]
        .iter()
        .rev()
        .map(|l| l.trim())
        .find(|l| l.starts_with('[') && l.ends_with(']'))
        .map(|l| l.trim_matches(['[', ']']).trim());
    let dotted = match section {
        Some(section) => format!("{section}.{key}"),
        None => key.to_string(),
    };
    KNOWN_KEYS.iter().find(|k| **k == dotted).copied()
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// What the short key `seed` stands for in `table`: the seed of its one
/// random source, `schedule.seed` for a random schedule's widths or
/// `digital.seed` for a digital controller's noise; refused where the
/// scenario has both or neither.
fn seed_key(table: &toml::Table) -> Result<&'static str, String> {
    let random = table
        .get("schedule")
        .and_then(|s| s.get("kind"))
        .and_then(toml::Value::as_str)
        == Some("random");
    let digital = table.contains_key("digital");
    match (random, digital) {
        (true, false) => Ok("schedule.seed"),
        (false, true) => Ok("digital.seed"),
        (true, true) => Err(
            "the short key `seed` is ambiguous here: the schedule is random and there is a [digital] controller; use schedule.seed (the widths) or digital.seed (the measurement noise)".into(),
        ),
        (false, false) => Err(
            "the short key `seed` stands for schedule.seed (a random schedule's widths) or digital.seed (a [digital] controller's noise), and this scenario has neither".into(),
        ),
    }
}

/// The short keys `--set` accepts, space-separated, for help texts: the
/// keys of [`ALIASES`], in their order.
///
/// ```
/// let keys = intertrack_core::scenario::short_keys();
/// assert!(keys.starts_with("k1 k2 rho") && keys.contains(" delay"));
/// ```
pub fn short_keys() -> String {
    let keys: Vec<&str> = ALIASES.iter().map(|(alias, _)| *alias).collect();
    keys.join(" ")
}

/// `text` with its control characters escaped (`\n`, `\t`, `\u{1b}`), so
/// that a message quoting it stays on one line.
fn one_line(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Whether `text` is written as a decimal integer (a sign, digits and `_`),
/// whatever its size.
fn looks_like_an_integer(text: &str) -> bool {
    let digits = text.strip_prefix(['+', '-']).unwrap_or(text);
    !digits.is_empty()
        && digits.starts_with(|c: char| c.is_ascii_digit())
        && digits.chars().all(|c| c.is_ascii_digit() || c == '_')
}

/// Applies one `KEY=VALUE` override to a parsed document.
fn apply_set(table: &mut toml::Table, arg: &str) -> Result<(), ScenarioError> {
    let bad = |reason: String| ScenarioError::BadSet {
        arg: one_line(arg),
        reason,
    };
    // One override is one line: a line break (or any control character but
    // a tab) would make the TOML snippet below more than one `key = value`.
    if let Some(c) = arg.chars().find(|&c| c.is_control() && c != '\t') {
        return Err(bad(format!(
            "contains {}: give one KEY=VALUE per --set, on one line",
            match c {
                '\n' | '\r' => "a line break".to_string(),
                c => format!("the control character U+{:04X}", c as u32),
            }
        )));
    }
    let Some((key, value)) = arg.split_once('=') else {
        return Err(bad("expected KEY=VALUE, e.g. --set rho=9.8".into()));
    };
    let key = key.trim();
    let value = value.trim();
    let dotted = if key == "seed" {
        seed_key(table).map_err(bad)?
    } else {
        ALIASES
            .iter()
            .find(|(alias, _)| *alias == key)
            .map_or(key, |(_, full)| *full)
    };
    if !KNOWN_KEYS.contains(&dotted) {
        return Err(bad(keys::unknown_key(key)));
    }
    if value.is_empty() {
        return Err(bad(format!("no value given for `{key}`")));
    }
    // A TOML value if it parses as one (numbers, booleans, arrays, nan, inf),
    // otherwise a bare word such as `disc`.
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => match (t.remove("v"), t.is_empty()) {
            (Some(v), true) => v,
            // `1 [robot]`-like text that TOML reads as more than one value.
            _ => return Err(bad(format!("`{value}` is not one value"))),
        },
        Err(_) if looks_like_an_integer(value) => {
            let rule = if dotted.ends_with(".seed") {
                format!("{dotted} {}", seed_rule())
            } else {
                format!("a TOML integer must be in {}..={}", i64::MIN, i64::MAX)
            };
            return Err(bad(format!("`{value}` is out of range: {rule}")));
        }
        Err(_) => toml::Value::String(value.to_string()),
    };
    let Some((section, field)) = dotted.split_once('.') else {
        table.insert(dotted.to_string(), parsed);
        return Ok(());
    };
    let entry = table
        .entry(section.to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let toml::Value::Table(section_table) = entry else {
        return Err(bad(format!("`{section}` is not a table in the scenario")));
    };
    // Changing a section's kind drops the keys the new kind does not use,
    // so that `--set schedule=random --set schedule.width_min=…` works.
    if field == "kind" {
        if let Some(keep) = parsed.as_str().and_then(|k| keys_of_kind(section, k)) {
            section_table.retain(|key, _| key == "kind" || keep.contains(&key));
        }
    }
    section_table.insert(field.to_string(), parsed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Switching a section's kind drops the keys only the old kind used,
    /// for each kind switched to (else the new kind's schema refuses them).
    /// Each case: keys of one kind, the switch, then what the new kind needs.
    #[test]
    fn switching_to_each_kind_drops_the_old_kinds_keys() {
        let cases: [(&[&str], &[&str]); 8] = [
            (
                &[
                    "reference.kind=line",
                    "reference.velocity=[0.1, 0.0]",
                    "reference.kind=circle",
                ],
                &["reference.radius=0.3", "reference.rate=1"],
            ),
            (
                &[
                    "reference.kind=circle",
                    "reference.radius=0.3",
                    "reference.kind=line",
                ],
                &["reference.velocity=[0.1, 0.0]"],
            ),
            (
                &[
                    "reference.kind=circle",
                    "reference.radius=0.3",
                    "reference.kind=figure-eight",
                ],
                &[
                    "reference.half_width=0.3",
                    "reference.height=0.2",
                    "reference.rate=1",
                ],
            ),
            (
                &[
                    "reference.kind=line",
                    "reference.start=[0.0, 0.1]",
                    "reference.kind=paper",
                ],
                &[],
            ),
            (
                &[
                    "schedule.kind=random",
                    "schedule.width_min=0.02",
                    "schedule.kind=periodic",
                ],
                &["schedule.width=0.05"],
            ),
            (
                &[
                    "schedule.kind=periodic",
                    "schedule.width=0.05",
                    "schedule.kind=list",
                ],
                &["schedule.widths=[0.05]"],
            ),
            (
                &[
                    "schedule.kind=list",
                    "schedule.widths=[0.05]",
                    "schedule.kind=random",
                ],
                &["schedule.width_min=0.02", "schedule.width_max=0.05"],
            ),
            (
                &[
                    "schedule.kind=random",
                    "schedule.width_min=0.02",
                    "schedule.kind=impulsive",
                ],
                &[],
            ),
        ];
        for (switch, then) in cases {
            let sets: Vec<&str> = switch.iter().chain(then).copied().collect();
            if let Err(e) = paper(&sets) {
                panic!("{sets:?}: {e}");
            }
        }
    }

    /// The impulsive schedule parses from `kind` and `period`, is written
    /// back by `to_toml` and read again to the same scenario; its width keys,
    /// actuator limits, and (under [digital]) a period that is no multiple of
    /// Ts or actuator gains are refused, naming the key, the value and the
    /// rule.
    #[test]
    fn the_impulsive_schedule_parses_round_trips_and_refuses_what_does_not_apply() {
        let s = match paper(&["schedule.kind=impulsive", "period=0.2"]) {
            Ok(s) => s,
            Err(e) => panic!("{e}"),
        };
        assert_eq!(
            s.problem.schedule,
            crate::sim::Schedule::Impulsive { period: 0.2 }
        );
        let text = s.to_toml();
        assert!(
            text.contains("kind = \"impulsive\"\nperiod = 0.2\n"),
            "{text}"
        );
        match Scenario::from_toml_str(&text, "round trip", &[]) {
            Ok(back) => assert_eq!(back.problem, s.problem),
            Err(e) => panic!("{e}"),
        }
        let refused = |sets: &[&str], needles: &[&str]| {
            let mut all = vec!["schedule.kind=impulsive"];
            all.extend_from_slice(sets);
            match paper(&all) {
                Ok(_) => panic!("{all:?} accepted"),
                Err(e) => {
                    let msg = e.to_string();
                    for n in needles {
                        assert!(msg.contains(n), "{all:?}: {msg:?} lacks {n:?}");
                    }
                }
            }
        };
        for key in [
            "width=0.05",
            "schedule.widths=[0.05]",
            "schedule.width_min=0.01",
            "schedule.width_max=0.05",
            "schedule.seed=3",
        ] {
            let name = key.split('=').next().unwrap_or_default();
            let name = if name == "width" {
                "schedule.width"
            } else {
                name
            };
            refused(
                &[key],
                &[name, "does not apply to schedule kind `impulsive`"],
            );
        }
        refused(&["v_limit=0.5"], &["schedule.kind", "actuator limits"]);
        refused(
            &["digital.sample_period=0.03"],
            &[
                "schedule.period",
                "0.1",
                "integer multiple of digital.sample_period (= 0.03)",
            ],
        );
        refused(
            &["digital.sample_period=0.025", "actuators.v_gain=0.9"],
            &["schedule.kind", "actuator gains under [digital]"],
        );
        refused(
            &["digital.trigger=event", "digital.sample_period=0.025"],
            &["schedule.kind", "digital.trigger = \"event\""],
        );
        refused(
            &["digital.trigger=event"],
            &["schedule.kind", "digital.trigger = \"event\""],
        );
        refused(
            &["controller.inside=intermittent"],
            &["controller.inside", "schedule.kind = \"impulsive\""],
        );
        // Multiples within rounding are accepted; the continuous baseline
        // ignores the schedule.
        for sets in [
            &["digital.sample_period=0.025"][..],
            &["period=0.3", "digital.sample_period=0.1"],
            &["digital.sample_period=0.03", "controller=continuous"],
        ] {
            let mut all = vec!["schedule.kind=impulsive"];
            all.extend_from_slice(sets);
            if let Err(e) = paper(&all) {
                panic!("{all:?}: {e}");
            }
        }
    }

    #[test]
    fn line_column_counts_from_one() {
        assert_eq!(line_column("a\nbc\nd", 3), (2, 2));
        assert_eq!(line_column("abc", 0), (1, 1));
    }

    fn paper(sets: &[&str]) -> Result<Scenario, ScenarioError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Scenario::from_toml_str(PAPER_TOML, "paper", &sets)
    }

    #[test]
    fn a_template_keeps_its_origin_and_overrides() {
        let sets = vec!["theta0=2".to_string(), "rho=5".to_string()];
        let template = Template::parse(PAPER_TOML, "paper.toml", &sets).unwrap();
        assert_eq!(template.sets(), &sets[..]);
        assert_eq!(template.origin(), "paper.toml");
        assert_eq!(template.text(), PAPER_TOML);
        assert_eq!(template.base().problem.controller.rho, 5.0);
    }

    /// Of several overrides, the one that breaks the schema is named alone.
    #[test]
    fn instantiate_names_the_override_that_breaks_the_schema() {
        let template = Template::parse(PAPER_TOML, "paper.toml", &[]).unwrap();
        let sets = [
            "theta0=2".to_string(),
            "rho=abc".to_string(),
            "k1=1".to_string(),
        ];
        match template.instantiate(&sets) {
            Err(ScenarioError::BadSet { arg, reason }) => {
                assert_eq!(arg, "rho=abc", "{reason}");
                assert!(reason.contains("expected a number"), "{reason}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn every_known_key_and_alias_resolves() {
        assert!(known_keys().contains(&"controller.rho"));
        assert!(known_keys().contains(&"reference.half_width"));
        for key in known_keys() {
            assert_eq!(resolve_key(key), Some(*key));
        }
        for (alias, full) in ALIASES {
            assert_eq!(resolve_key(alias), Some(*full), "{alias}");
        }
        assert_eq!(resolve_key("nope"), None);
    }

    /// `--set reference=KIND` drops the keys the new kind does not use and
    /// keeps the ones it shares.
    #[test]
    fn changing_the_reference_kind_keeps_only_the_keys_the_new_kind_uses() {
        let circle = [
            "reference=circle",
            "reference.center=[1, 2]",
            "reference.radius=0.5",
            "reference.rate=0.3",
        ];
        let eight = paper(
            &[
                &circle[..],
                &[
                    "reference=figure-eight",
                    "reference.half_width=1",
                    "reference.height=0.5",
                ],
            ]
            .concat(),
        )
        .unwrap();
        match eight.problem.reference {
            crate::sim::Reference::FigureEight { center, rate, .. } => {
                assert_eq!((center.x, center.y, rate), (1.0, 2.0, 0.3));
            }
            other => panic!("{other:?}"),
        }
        let back = paper(&[&circle[..], &["reference=paper"]].concat()).unwrap();
        assert_eq!(back.problem.reference, crate::sim::Reference::PaperCircle);
    }

    #[test]
    fn random_widths_may_be_equal_but_not_reversed() {
        let random = |min: &str, max: &str| {
            paper(&[
                "schedule=random",
                &format!("schedule.width_min={min}"),
                &format!("schedule.width_max={max}"),
            ])
        };
        assert!(random("0.05", "0.05").is_ok());
        let e = random("0.06", "0.05").unwrap_err().to_string();
        assert!(
            e.contains("schedule.width_max") && e.contains("must be ≥ schedule.width_min"),
            "{e}"
        );
    }

    #[test]
    fn the_horizon_is_at_most_1e6_s() {
        let e = paper(&["t_end=2e6"]).unwrap_err().to_string();
        assert!(
            e.contains("simulation.t_end") && e.contains("must be ≤ 1e6 s"),
            "{e}"
        );
    }

    #[test]
    fn lists_and_texts_have_bounds() {
        let list = |n: usize| {
            let widths = vec!["0.05"; n].join(",");
            paper(&["schedule.kind=list", &format!("schedule.widths=[{widths}]")])
        };
        assert!(list(MAX_LIST_WIDTHS).is_ok());
        let e = list(MAX_LIST_WIDTHS + 1).unwrap_err().to_string();
        assert!(
            e.contains("schedule.widths = a list of 10001 widths: at most 10000"),
            "{e}"
        );
        let text = format!(
            "{PAPER_TOML}
#{}
",
            "x".repeat(MAX_SCENARIO_BYTES)
        );
        let e = Scenario::from_toml_str(&text, "big.toml", &[]).unwrap_err();
        assert!(matches!(e, ScenarioError::TooLarge { .. }), "{e}");
    }

    #[test]
    fn at_most_ten_million_samples() {
        let e = paper(&["t_end=1e5", "sample_dt=0.01"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("simulation.sample_dt") && e.contains("gives 10000001 samples"),
            "{e}"
        );
    }
}
