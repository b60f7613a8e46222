//! The table of scenario keys: one [`Key`] per key a scenario file may
//! contain, with its short `--set` alias, kind of value, unit, default, the
//! rule the validator enforces (as the message text it prints) and a label.
//!
//! [`KNOWN_KEYS`], [`ALIASES`] and the keys each kind of a section uses
//! ([`keys_of_kind`]) are derived from [`KEYS`]; `intertrack keys` prints it.

/// The kind of value a key takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A finite number (a TOML float or integer).
    Float,
    /// A TOML integer.
    Int,
    /// Any string.
    Text,
    /// One of the listed strings.
    Choice(&'static [&'static str]),
    /// Two finite numbers, `[x, y]`.
    Point,
    /// A list of numbers, `[a, b, …]`.
    Floats,
}

impl Kind {
    /// The kind as written in the reference: `float`, `int`, `string`,
    /// `"a" | "b"`, `[x, y]`, `[float, …]`.
    pub fn describe(&self) -> String {
        match self {
            Kind::Float => "float".into(),
            Kind::Int => "int".into(),
            Kind::Text => "string".into(),
            Kind::Choice(values) => values
                .iter()
                .map(|v| format!("\"{v}\""))
                .collect::<Vec<_>>()
                .join(" | "),
            Kind::Point => "[x, y]".into(),
            Kind::Floats => "[float, …]".into(),
        }
    }
}

/// One scenario key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Key {
    /// The dotted key, e.g. `controller.rho` (`name` and `description` have
    /// no section).
    pub name: &'static str,
    /// The short name `--set` accepts, and its place in [`ALIASES`] (the
    /// order help texts list the short names in).
    pub alias: Option<(&'static str, usize)>,
    /// The kind of value.
    pub kind: Kind,
    /// The unit (empty where the value has none).
    pub unit: &'static str,
    /// The default, as text (`(required)` where the key must be given).
    pub default: &'static str,
    /// The rule the validator enforces, as the text its message prints.
    pub rule: &'static str,
    /// A human label.
    pub label: &'static str,
    /// The kinds of its section (`reference.kind`, `schedule.kind`) the key
    /// applies to; `None`: every kind.
    pub only: Option<&'static [&'static str]>,
    /// A value the rule accepts, other than the default, as `--set` reads
    /// it (with the key's `needs` applied first to the paper's example).
    pub example: &'static str,
    /// The `--set` overrides the paper's example needs before the key
    /// applies (a kind of its section, the keys that go with it).
    pub needs: &'static [&'static str],
}

impl Key {
    /// The section (`robot`, `reference`, …; empty for top-level keys).
    pub fn section(&self) -> &'static str {
        self.name.split_once('.').map_or("", |(section, _)| section)
    }

    /// The key within its section (`rho` for `controller.rho`).
    pub fn field(&self) -> &'static str {
        self.name
            .split_once('.')
            .map_or(self.name, |(_, field)| field)
    }
}

const fn key(
    name: &'static str,
    kind: Kind,
    unit: &'static str,
    default: &'static str,
    rule: &'static str,
    label: &'static str,
) -> Key {
    Key {
        name,
        alias: None,
        kind,
        unit,
        default,
        rule,
        label,
        only: None,
        example: "",
        needs: &[],
    }
}

impl Key {
    const fn alias(mut self, short: &'static str, place: usize) -> Key {
        self.alias = Some((short, place));
        self
    }

    const fn example(mut self, value: &'static str) -> Key {
        self.example = value;
        self
    }

    const fn needs(mut self, sets: &'static [&'static str]) -> Key {
        self.needs = sets;
        self
    }

    const fn only(mut self, kinds: &'static [&'static str]) -> Key {
        self.only = Some(kinds);
        self
    }
}

use Kind::{Choice, Float, Floats, Int, Point, Text};

/// The rule of a finite number, as the validator prints it.
pub(super) const FINITE: &str = "must be a finite number";
/// The rule of a positive number, as the validator prints it.
pub(super) const POSITIVE: &str = "must be > 0";
/// The rule of a point, as the validator prints it.
pub(super) const VEC2: &str = "components must be finite numbers";
const IN_PERIOD: &str = "must satisfy 0 < width < period";
const SEED: &str = "must be an integer in 0..=9223372036854775807 (a TOML integer ≥ 0)";
const LIMIT: &str = "must be > 0; wheel limits need all of actuators.wheel_radius, actuators.track and actuators.wheel_limit";
const REFERENCES: &[&str] = &["paper", "circle", "line", "figure-eight"];
const SCHEDULES: &[&str] = &["periodic", "list", "random", "impulsive"];
const CIRCLES: &[&str] = &["circle", "figure-eight"];
const CIRCLE: &[&str] = &["reference.kind=circle", "reference.radius=0.3"];
const RANDOM: &[&str] = &[
    "schedule.kind=random",
    "schedule.width_min=0.02",
    "schedule.width_max=0.08",
];
const DIGITAL: &[&str] = &["digital.sample_period=0.01"];
const EVENT: &[&str] = &["digital.sample_period=0.01", "digital.trigger=event"];

/// Every scenario key, in the order of the file format.
pub const KEYS: &[Key] = &[
    key("name", Text, "", "\"unnamed\"", "any string", "scenario name").example("\"renamed\""),
    key("description", Text, "", "\"\"", "any string", "description").example("\"about\""),
    key("robot.d", Float, "m", "(required)", "must be non-zero (the paper needs d ≠ 0: with d = 0 the ẽy channel cannot be controlled)", "offset d of the tracked point N").alias("d", 9).example("0.3"),
    key("robot.x0", Float, "m", "0", FINITE, "initial x of the axle centre").alias("x0", 10).example("0.05"),
    key("robot.y0", Float, "m", "0", FINITE, "initial y of the axle centre").alias("y0", 11).example("0.02"),
    key("robot.theta0", Float, "rad", "0", FINITE, "initial heading θ(0)").alias("theta0", 12).example("2"),
    key("robot.width", Float, "m", "|d|", POSITIVE, "drawn chassis width").example("0.15"),
    key("reference.kind", Choice(REFERENCES), "", "(required)", "must be one of \"paper\", \"circle\", \"line\", \"figure-eight\"", "reference path").alias("reference", 13).example("\"circle\"").needs(&["reference.radius=0.3"]),
    key("reference.center", Point, "m", "[0, 0]", VEC2, "centre").only(CIRCLES).example("[0.1, 0.2]").needs(CIRCLE),
    key("reference.radius", Float, "m", "(required)", POSITIVE, "radius").only(&["circle"]).example("0.4").needs(&["reference.kind=circle"]),
    key("reference.rate", Float, "rad/s", "1", FINITE, "angular rate").only(CIRCLES).example("2").needs(CIRCLE),
    key("reference.phase", Float, "rad", "0", FINITE, "phase at t = 0").only(CIRCLES).example("0.5").needs(CIRCLE),
    key("reference.start", Point, "m", "[0, 0]", VEC2, "start point").only(&["line"]).example("[0.1, 0.2]").needs(&["reference.kind=line", "reference.velocity=[0.1, 0.0]"]),
    key("reference.velocity", Point, "m/s", "(required)", VEC2, "velocity").only(&["line"]).example("[0.1, 0.05]").needs(&["reference.kind=line"]),
    key("reference.half_width", Float, "m", "(required)", POSITIVE, "half width of the figure eight").only(&["figure-eight"]).example("0.3").needs(&["reference.kind=figure-eight", "reference.height=0.2"]),
    key("reference.height", Float, "m", "(required)", POSITIVE, "height of the figure eight").only(&["figure-eight"]).example("0.2").needs(&["reference.kind=figure-eight", "reference.half_width=0.3"]),
    key("controller.kind", Choice(&["intermittent", "continuous"]), "", "\"intermittent\"", "must be \"intermittent\" (the paper's law) or \"continuous\" (baseline)", "control law").alias("controller", 4).example("\"continuous\""),
    key("controller.k1", Float, "1/s", "(required)", POSITIVE, "gain k1 (ẽx channel)").alias("k1", 0).example("0.5"),
    key("controller.k2", Float, "1/(m·s)", "(required)", POSITIVE, "gain k2 (ẽy channel)").alias("k2", 1).example("2"),
    key("controller.rho", Float, "1/m", "(required)", POSITIVE, "size ρ of the switching set Ωρ").alias("rho", 2).example("5"),
    key("controller.set", Choice(&["box", "disc"]), "", "\"box\"", "must be \"box\" (the paper's Ωρ) or \"disc\" (|ẽ| ≤ 1/ρ)", "switching set").alias("set", 3).example("\"disc\""),
    key("controller.inside", Choice(&["continuous", "intermittent"]), "", "\"continuous\"", "must be \"continuous\" ((3.1) inside Ωρ, the paper) or \"intermittent\" ((3.2)'s windows inside Ωρ too)", "law inside the set").example("\"intermittent\""),
    key("schedule.kind", Choice(SCHEDULES), "", "\"periodic\"", "must be one of \"periodic\", \"list\", \"random\", \"impulsive\"", "schedule").alias("schedule", 7).example("\"impulsive\""),
    key("schedule.period", Float, "s", "(required)", POSITIVE, "period T").alias("period", 5).example("0.2"),
    key("schedule.width", Float, "s", "(required)", IN_PERIOD, "control width Δ").alias("width", 6).only(&["periodic"]).example("0.05"),
    key("schedule.widths", Floats, "s", "(required)", "must list 1 to 10000 widths, each 0 < width < period", "control widths Δk (repeating)").only(&["list"]).example("[0.03, 0.05]").needs(&["schedule.kind=list"]),
    key("schedule.width_min", Float, "s", "(required)", IN_PERIOD, "smallest random width").only(&["random"]).example("0.02").needs(&["schedule.kind=random", "schedule.width_max=0.08"]),
    key("schedule.width_max", Float, "s", "(required)", "must satisfy 0 < width < period and be ≥ schedule.width_min", "largest random width").only(&["random"]).example("0.08").needs(&["schedule.kind=random", "schedule.width_min=0.02"]),
    key("schedule.seed", Int, "", "0", SEED, "seed of the random widths").alias("seed", 8).only(&["random"]).example("7").needs(RANDOM),
    key("simulation.t_end", Float, "s", "20", "must be > 0 and ≤ 1e6 s", "run length").alias("t_end", 14).example("5"),
    key("simulation.sample_dt", Float, "s", "0.01", "must be > 0, with at most 10000000 samples over t_end", "output sample interval").alias("sample_dt", 15).example("0.02"),
    key("simulation.rtol", Float, "", "1e-10", "must be in [1e-14, 1e-2]", "relative tolerance").example("1e-9"),
    key("simulation.atol", Float, "", "1e-12", "must be ≥ 1e-15", "absolute tolerance").example("1e-11"),
    key("simulation.settle_tol", Float, "m", "1e-3", POSITIVE, "settling threshold on |ẽ|").example("0.002"),
    key("simulation.h_max", Float, "s", "0.05", POSITIVE, "largest step").example("0.01"),
    key("simulation.max_steps", Int, "", "10000000", "must be ≥ 1", "most steps").example("1000000"),
    key("actuators.v_limit", Float, "m/s", "none", POSITIVE, "speed limit").alias("v_limit", 16).example("0.5"),
    key("actuators.omega_limit", Float, "rad/s", "none", POSITIVE, "turn-rate limit").alias("omega_limit", 17).example("3"),
    key("actuators.wheel_radius", Float, "m", "none", LIMIT, "wheel radius").example("0.02").needs(&["actuators.track=0.1", "actuators.wheel_limit=20"]),
    key("actuators.track", Float, "m", "none", LIMIT, "track (wheel separation)").example("0.1").needs(&["actuators.wheel_radius=0.02", "actuators.wheel_limit=20"]),
    key("actuators.wheel_limit", Float, "rad/s", "none", LIMIT, "wheel-speed limit").alias("wheel_limit", 18).example("20").needs(&["actuators.wheel_radius=0.02", "actuators.track=0.1"]),
    key("actuators.saturation", Choice(&["clip", "scale"]), "", "\"clip\"", "must be \"clip\" (each limit in turn) or \"scale\" (one factor, same curvature)", "saturation").example("\"scale\"").needs(&["actuators.v_limit=0.5"]),
    key("actuators.v_gain", Float, "", "1", POSITIVE, "speed gain (model error)").example("0.9"),
    key("actuators.omega_gain", Float, "", "1", POSITIVE, "turn-rate gain (model error)").example("1.1"),
    key("disturbance.vx", Float, "m/s", "0", FINITE, "constant drift, x").example("0.01"),
    key("disturbance.vy", Float, "m/s", "0", FINITE, "constant drift, y").example("0.01"),
    key("disturbance.omega", Float, "rad/s", "0", FINITE, "constant turn disturbance").example("0.1"),
    key("disturbance.vx_amp", Float, "m/s", "0", FINITE, "oscillating drift amplitude, x").example("0.01"),
    key("disturbance.vy_amp", Float, "m/s", "0", FINITE, "oscillating drift amplitude, y").example("0.01"),
    key("disturbance.frequency", Float, "Hz", "0", "must be ≥ 0 (Hz)", "oscillation frequency").example("0.5"),
    key("digital.sample_period", Float, "s", "(required unless trigger = \"event\")", POSITIVE, "sample period Ts").alias("sample_period", 19).example("0.01"),
    key("digital.delay", Float, "s", "0", "must be ≥ 0 (s) and ≤ 100·digital.sample_period", "measurement-to-actuation delay").alias("delay", 20).example("0.02").needs(DIGITAL),
    key("digital.noise_position", Float, "m", "0", "must be ≥ 0 (a standard deviation)", "position noise (σ)").example("0.001").needs(DIGITAL),
    key("digital.noise_heading", Float, "rad", "0", "must be ≥ 0 (a standard deviation)", "heading noise (σ)").example("0.01").needs(DIGITAL),
    key("digital.seed", Int, "", "1", SEED, "seed of the noise").example("3").needs(DIGITAL),
    key("digital.trigger", Choice(&["periodic", "event"]), "", "\"periodic\"", "must be \"periodic\" (a command every sample) or \"event\" (a command when |ẽ − ẽ(t_k)| ≥ σ|ẽ| + ε)", "command trigger").example("\"event\"").needs(DIGITAL),
    key("digital.trigger_sigma", Float, "", "0.1", "must be in [0, 1) (the relative threshold σ); only with trigger = \"event\"", "relative event threshold σ").example("0.2").needs(EVENT),
    key("digital.trigger_epsilon", Float, "m", "0.001", "must be ≥ 0 (m), > 0 if σ and min_interval are 0; only with trigger = \"event\"", "absolute event threshold ε").example("0.002").needs(EVENT),
    key("digital.min_interval", Float, "s", "0", "must be ≥ 0 (s); only with trigger = \"event\"", "least time between events").example("0.05").needs(EVENT),
];

const fn count_aliases() -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < KEYS.len() {
        if KEYS[i].alias.is_some() {
            n += 1;
        }
        i += 1;
    }
    n
}

const fn known_keys() -> [&'static str; KEYS.len()] {
    let mut out = [""; KEYS.len()];
    let mut i = 0;
    while i < KEYS.len() {
        out[i] = KEYS[i].name;
        i += 1;
    }
    out
}

const N_ALIASES: usize = count_aliases();

const fn aliases() -> [(&'static str, &'static str); N_ALIASES] {
    let mut out = [("", ""); N_ALIASES];
    let mut i = 0;
    while i < KEYS.len() {
        if let Some((short, place)) = KEYS[i].alias {
            out[place] = (short, KEYS[i].name);
        }
        i += 1;
    }
    out
}

/// Every key a scenario file may contain, dotted (the names of [`KEYS`]).
pub const KNOWN_KEYS: &[&str] = &known_keys();

/// Short names accepted by `--set`, and the dotted keys they stand for.
/// `seed` is the exception: `--set` reads it as the seed of the scenario's
/// random source, `schedule.seed` for a random schedule, `digital.seed` for
/// a digital controller (and refuses it where there are both or neither).
pub const ALIASES: &[(&str, &str)] = &aliases();

/// The keys each kind of a section accepts besides `kind`; used to drop
/// inapplicable keys when `--set` changes the kind. `None` where the
/// section's keys do not depend on its kind, or `kind` is not one of its.
pub fn keys_of_kind(section: &str, kind: &str) -> Option<Vec<&'static str>> {
    let in_section = || KEYS.iter().filter(move |k| k.section() == section);
    let kinds = in_section().find(|k| k.field() == "kind")?;
    let Kind::Choice(values) = kinds.kind else {
        return None;
    };
    if !values.contains(&kind) || in_section().all(|k| k.only.is_none()) {
        return None;
    }
    Some(
        in_section()
            .filter(|k| k.only.is_some_and(|only| only.contains(&kind)) || k.only.is_none())
            .map(Key::field)
            .filter(|f| *f != "kind")
            .collect(),
    )
}

/// The message for a key that is neither a short name nor a dotted key:
/// it lists both (`--set`, and the Python binding's `set` and `get`).
pub fn unknown_key(key: &str) -> String {
    let aliases: Vec<&str> = ALIASES.iter().map(|(a, _)| *a).collect();
    format!(
        "unknown key `{key}`; use one of {} or a dotted key such as {}",
        aliases.join(" "),
        KNOWN_KEYS.join(" ")
    )
}

/// The entry of a dotted key.
pub fn lookup(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

/// The columns of the reference, each key's cells in order: key, short
/// alias, value, unit, default, meaning, rule.
const COLUMNS: [&str; 7] = [
    "key", "short", "value", "unit", "default", "meaning", "rule",
];

fn cells(k: &Key) -> [String; 7] {
    [
        k.name.to_string(),
        k.alias.map_or(String::new(), |a| a.0.to_string()),
        k.kind.describe(),
        k.unit.to_string(),
        k.default.to_string(),
        k.label.to_string(),
        match k.only {
            Some(kinds) => format!(
                "{}; only with {}.kind = {}",
                k.rule,
                k.section(),
                kinds
                    .iter()
                    .map(|v| format!("\"{v}\""))
                    .collect::<Vec<_>>()
                    .join(" or ")
            ),
            None => k.rule.to_string(),
        },
    ]
}

/// Every key as plain text, one line each, the columns aligned (what
/// `intertrack keys` prints).
pub fn reference_text() -> String {
    let rows: Vec<[String; 7]> = KEYS.iter().map(cells).collect();
    let mut widths = COLUMNS.map(|c| c.chars().count());
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |row: &[String]| {
        let mut out = String::new();
        for (i, (cell, w)) in row.iter().zip(widths).enumerate() {
            out.push_str(cell);
            if i + 1 < row.len() {
                out.push_str(&" ".repeat(w - cell.chars().count() + 2));
            }
        }
        out.trim_end().to_string() + "\n"
    };
    let mut out = line(&COLUMNS.map(String::from));
    for row in &rows {
        out.push_str(&line(row));
    }
    out
}

/// Every key as a Markdown table (what `intertrack keys --markdown` prints,
/// committed as `docs/keys.md`).
pub fn reference_markdown() -> String {
    let escape = |cell: &str| cell.replace('|', "\\|");
    let mut out = String::from(
        "# Scenario keys\n\n\
         Every key a scenario file may contain, and what `--set` accepts (the \
         dotted key or its short name). Generated by `intertrack keys --markdown`; \
         a test keeps this file equal to its output.\n\n",
    );
    out.push_str(&format!("| {} |\n", COLUMNS.join(" | ")));
    out.push_str(&format!("|{}\n", "---|".repeat(COLUMNS.len())));
    for k in KEYS {
        let row: Vec<String> = cells(k)
            .iter()
            .enumerate()
            .map(|(i, c)| match (i, c.is_empty()) {
                (_, true) => String::new(),
                (0 | 1, false) => format!("`{c}`"),
                _ => escape(c),
            })
            .collect();
        out.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The validator refuses a value against each key's rule with the
    /// table's message: 0 for every key whose rule is [`POSITIVE`], NaN for
    /// every key whose rule is [`FINITE`] (the table drives the test).
    #[test]
    fn the_validator_refuses_with_the_tables_rule() {
        let mut checked = 0;
        for k in KEYS {
            let bad = match k.rule {
                POSITIVE => "0",
                FINITE => "nan",
                _ => continue,
            };
            let mut sets: Vec<String> = k.needs.iter().map(|s| s.to_string()).collect();
            sets.push(format!("{}={bad}", k.name));
            let err = Scenario::from_toml_str(PAPER_TOML, "paper", &sets)
                .unwrap_err()
                .to_string();
            assert!(
                err.contains(&format!("invalid {} = ", k.name)) && err.ends_with(k.rule),
                "{}: {err}",
                k.name
            );
            checked += 1;
        }
        assert!(checked >= 20, "only {checked} keys checked");
    }

    /// The delay's rule names the validator's bound.
    #[test]
    fn the_delay_rule_is_the_validators() {
        let rule = lookup("digital.delay").unwrap().rule;
        let bound = format!(
            "≤ {}·digital.sample_period",
            super::super::MAX_DELAY_PERIODS
        );
        assert!(rule.contains(&bound), "{rule}");
    }

    /// Each alias has a place of its own, so none is lost or overwritten.
    #[test]
    fn every_alias_place_is_used_once() {
        let mut places: Vec<usize> = KEYS.iter().filter_map(|k| k.alias.map(|a| a.1)).collect();
        places.sort_unstable();
        assert_eq!(places, (0..N_ALIASES).collect::<Vec<_>>());
        assert!(ALIASES.iter().all(|(a, k)| !a.is_empty() && !k.is_empty()));
    }

    /// The rule of the seeds is the validator's.
    #[test]
    fn the_seed_rule_is_the_validators() {
        assert_eq!(SEED, super::super::seed_rule());
    }

    /// The keys of each kind, as they were listed by hand before the table.
    #[test]
    fn keys_of_kind_are_those_listed_before() {
        let cases: [(&str, &str, &[&str]); 8] = [
            ("reference", "paper", &[]),
            (
                "reference",
                "circle",
                &["center", "radius", "rate", "phase"],
            ),
            ("reference", "line", &["start", "velocity"]),
            (
                "reference",
                "figure-eight",
                &["center", "half_width", "height", "rate", "phase"],
            ),
            ("schedule", "periodic", &["period", "width"]),
            ("schedule", "list", &["period", "widths"]),
            (
                "schedule",
                "random",
                &["period", "width_min", "width_max", "seed"],
            ),
            ("schedule", "impulsive", &["period"]),
        ];
        for (section, kind, want) in cases {
            let mut got = keys_of_kind(section, kind).unwrap();
            let mut want = want.to_vec();
            got.sort_unstable();
            want.sort_unstable();
            assert_eq!(got, want, "{section} {kind}");
        }
        for (section, kind) in [
            ("controller", "continuous"),
            ("reference", "nope"),
            ("digital", "event"),
            ("robot", "x"),
        ] {
            assert_eq!(keys_of_kind(section, kind), None, "{section} {kind}");
        }
    }
    /// The lists written by hand before the table, kept to show that
    /// deriving them changed nothing (order included: help texts and
    /// messages list them in this order).
    #[rustfmt::skip]
    const OLD_KNOWN_KEYS: &[&str] = &[
    "name",
    "description",
    "robot.d",
    "robot.x0",
    "robot.y0",
    "robot.theta0",
    "robot.width",
    "reference.kind",
    "reference.center",
    "reference.radius",
    "reference.rate",
    "reference.phase",
    "reference.start",
    "reference.velocity",
    "reference.half_width",
    "reference.height",
    "controller.kind",
    "controller.k1",
    "controller.k2",
    "controller.rho",
    "controller.set",
    "controller.inside",
    "schedule.kind",
    "schedule.period",
    "schedule.width",
    "schedule.widths",
    "schedule.width_min",
    "schedule.width_max",
    "schedule.seed",
    "simulation.t_end",
    "simulation.sample_dt",
    "simulation.rtol",
    "simulation.atol",
    "simulation.settle_tol",
    "simulation.h_max",
    "simulation.max_steps",
    "actuators.v_limit",
    "actuators.omega_limit",
    "actuators.wheel_radius",
    "actuators.track",
    "actuators.wheel_limit",
    "actuators.saturation",
    "actuators.v_gain",
    "actuators.omega_gain",
    "disturbance.vx",
    "disturbance.vy",
    "disturbance.omega",
    "disturbance.vx_amp",
    "disturbance.vy_amp",
    "disturbance.frequency",
    "digital.sample_period",
    "digital.delay",
    "digital.noise_position",
    "digital.noise_heading",
    "digital.seed",
    "digital.trigger",
    "digital.trigger_sigma",
    "digital.trigger_epsilon",
    "digital.min_interval",
];

    #[rustfmt::skip]
    const OLD_ALIASES: &[(&str, &str)] = &[
    ("k1", "controller.k1"),
    ("k2", "controller.k2"),
    ("rho", "controller.rho"),
    ("set", "controller.set"),
    ("controller", "controller.kind"),
    ("period", "schedule.period"),
    ("width", "schedule.width"),
    ("schedule", "schedule.kind"),
    ("seed", "schedule.seed"),
    ("d", "robot.d"),
    ("x0", "robot.x0"),
    ("y0", "robot.y0"),
    ("theta0", "robot.theta0"),
    ("reference", "reference.kind"),
    ("t_end", "simulation.t_end"),
    ("sample_dt", "simulation.sample_dt"),
    ("v_limit", "actuators.v_limit"),
    ("omega_limit", "actuators.omega_limit"),
    ("wheel_limit", "actuators.wheel_limit"),
    ("sample_period", "digital.sample_period"),
    ("delay", "digital.delay"),
];

    /// The derived lists equal the ones written by hand before.
    #[test]
    fn the_derived_lists_are_the_old_ones() {
        assert_eq!(KNOWN_KEYS, OLD_KNOWN_KEYS);
        assert_eq!(ALIASES, OLD_ALIASES);
    }
    use super::super::{schema::FileScenario, Scenario, PAPER_TOML};

    fn paper(sets: &[String]) -> Scenario {
        Scenario::from_toml_str(PAPER_TOML, "paper", sets)
            .unwrap_or_else(|e| panic!("{sets:?}: {e}"))
    }

    /// Every key of the table works through `--set` (dotted and by its
    /// short name), changes the scenario, is written by `to_toml` and reads
    /// back to the same scenario: so a key added only to the table (with
    /// its schema field and its line in `to_toml`) is tested here too.
    #[test]
    fn every_key_round_trips_through_set_and_toml() {
        for k in KEYS {
            let needs: Vec<String> = k.needs.iter().map(|s| s.to_string()).collect();
            let mut sets = needs.clone();
            sets.push(format!("{}={}", k.name, k.example));
            let after = paper(&sets);
            // (The needs alone may be refused: a radius without a circle.)
            if let Ok(before) = Scenario::from_toml_str(PAPER_TOML, "paper", &needs) {
                assert_ne!(before, after, "{}={} changes nothing", k.name, k.example);
            }
            assert_ne!(
                paper(&[]),
                after,
                "{}={} changes nothing",
                k.name,
                k.example
            );
            let text = after.to_toml();
            let table: toml::Table = toml::from_str(&text).unwrap();
            let written = match k.name.split_once('.') {
                Some((section, field)) => table.get(section).and_then(|t| t.get(field)).is_some(),
                None => table.contains_key(k.name),
            };
            assert!(written, "to_toml leaves out {}:\n{text}", k.name);
            let back = Scenario::from_toml_str(&text, "round-trip", &[]).unwrap();
            assert_eq!(back, after, "{}:\n{text}", k.name);
            if let Some((short, _)) = k.alias {
                let mut sets = needs.clone();
                sets.push(format!("{short}={}", k.example));
                assert_eq!(paper(&sets), after, "--set {short}");
                assert_eq!(super::super::resolve_key(short), Some(k.name));
            }
        }
    }

    /// Each default the table states is the validator's: a scenario without
    /// the key equals one with `key = default` (keys whose default is not a
    /// value, such as `(required)`, `none` or `|d|`, are left out).
    #[test]
    fn the_tables_defaults_are_the_validators() {
        let mut checked = 0;
        for k in KEYS {
            if k.default.starts_with('(') || k.default == "none" || k.default == "|d|" {
                continue;
            }
            let needs: Vec<String> = k.needs.iter().map(|s| s.to_string()).collect();
            let mut table: toml::Table = toml::from_str(&paper(&needs).to_toml()).unwrap();
            match k.name.split_once('.') {
                // (An optional section is given, empty, in both.)
                Some((section, field)) => {
                    let t = table
                        .entry(section.to_string())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                    if let Some(t) = t.as_table_mut() {
                        t.remove(field);
                    }
                }
                None => {
                    table.remove(k.name);
                }
            }
            let text = table.to_string();
            let without = Scenario::from_toml_str(&text, "without", &[]).unwrap();
            let with =
                Scenario::from_toml_str(&text, "with", &[format!("{}={}", k.name, k.default)])
                    .unwrap_or_else(|e| panic!("{}={}: {e}", k.name, k.default));
            assert_eq!(without, with, "{} = {}", k.name, k.default);
            checked += 1;
        }
        assert!(checked >= 35, "only {checked} defaults checked");
    }

    /// The fields of one section of the schema (top level: `None`), as
    /// serde lists them when it refuses an unknown one.
    fn schema_fields(section: Option<&str>) -> Vec<String> {
        let mut table: toml::Table = toml::from_str(PAPER_TOML).unwrap();
        let target = match section {
            None => &mut table,
            Some(section) => table
                .entry(section.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .unwrap(),
        };
        target.insert("no_such_key".into(), toml::Value::Integer(1));
        let err = table.try_into::<FileScenario>().unwrap_err().to_string();
        let (_, expected) = err
            .split_once("expected one of ")
            .unwrap_or_else(|| panic!("{err}"));
        // `expected one of `a`, `b`` then, on a line of its own, where.
        expected
            .lines()
            .next()
            .unwrap_or("")
            .trim()
            .split(", ")
            .map(|f| f.trim_matches('`').to_string())
            .collect()
    }

    /// The keys the validator accepts are the table's, section by section.
    #[test]
    fn the_table_and_the_schema_list_the_same_keys() {
        let mut sections: Vec<&str> = KEYS.iter().map(Key::section).collect();
        sections.dedup();
        for section in sections {
            let mut fields = if section.is_empty() {
                // The sections themselves are fields of the top level.
                schema_fields(None)
                    .into_iter()
                    .filter(|f| KEYS.iter().all(|k| k.section() != f))
                    .collect()
            } else {
                schema_fields(Some(section))
            };
            let mut table: Vec<String> = KEYS
                .iter()
                .filter(|k| k.section() == section)
                .map(|k| k.field().to_string())
                .collect();
            fields.sort();
            table.sort();
            assert_eq!(fields, table, "section `{section}`");
        }
    }
}
