//! The variants of a comparison: the built-in laws, `NAME[:K=V,...]`, and a
//! variant traced along a key, `NAME[:K=V,...]:KEY=LO:HI:N`.

use super::CompareError;
use crate::atlas::Axis;
use crate::sim::Short;

/// σ of the `event` variant: a new command when |ẽ − ẽ(t_k)| ≥ σ|ẽ| + ε.
pub const EVENT_SIGMA: f64 = 0.1;
/// ε of the `event` variant (m).
pub const EVENT_EPSILON: f64 = 0.001;
/// The least time between two updates of the `event` variant (s).
pub const EVENT_MIN_INTERVAL: f64 = 0.0;
/// The `sampled` variant samples at this many times the comparison's Ts.
pub const SAMPLED_FACTOR: f64 = 10.0;

/// A built-in variant: one way of spending the control resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// The scenario as given (the paper's law: (3.2) outside Ωρ, (3.1) inside).
    Paper,
    /// (3.1) everywhere: `controller.kind = "continuous"`.
    Continuous,
    /// (3.2)'s windows inside Ωρ too: `controller.inside = "intermittent"`.
    IntermittentEverywhere,
    /// The paper's law, a new command only on events
    /// (`digital.trigger = "event"`, σ = [`EVENT_SIGMA`], ε = [`EVENT_EPSILON`],
    /// min_interval = [`EVENT_MIN_INTERVAL`]), checked at the comparison's Ts.
    Event,
    /// The paper's law sampled at [`SAMPLED_FACTOR`] × the comparison's Ts.
    Sampled,
    /// `schedule.kind = "impulsive"` with the scenario's period.
    Impulsive,
}

impl Builtin {
    /// Every built-in variant, in the default order of a comparison.
    pub const ALL: [Builtin; 6] = [
        Builtin::Paper,
        Builtin::Continuous,
        Builtin::IntermittentEverywhere,
        Builtin::Event,
        Builtin::Sampled,
        Builtin::Impulsive,
    ];

    /// The name as typed (`intermittent-everywhere`, …).
    pub fn name(self) -> &'static str {
        match self {
            Builtin::Paper => "paper",
            Builtin::Continuous => "continuous",
            Builtin::IntermittentEverywhere => "intermittent-everywhere",
            Builtin::Event => "event",
            Builtin::Sampled => "sampled",
            Builtin::Impulsive => "impulsive",
        }
    }

    /// The names, space-separated (for messages and help texts).
    pub fn names() -> String {
        Builtin::ALL.map(Builtin::name).join(" ")
    }

    /// The built-in variant called `name`.
    pub fn parse(name: &str) -> Option<Builtin> {
        Builtin::ALL.into_iter().find(|b| b.name() == name)
    }

    /// Whether the variant is a digital controller by definition (it gets a
    /// `[digital]` section in the continuous-time comparison too).
    pub fn is_digital(self) -> bool {
        matches!(self, Builtin::Event | Builtin::Sampled)
    }

    /// The `--set` overrides that make the variant from the scenario.
    ///
    /// `ts` is the comparison's sample period; `digital` says whether the
    /// scenario the overrides apply to already has a `[digital]` section at
    /// `ts` (the digital comparison), else a digital variant adds one;
    /// `period` is the scenario's schedule period (for `impulsive`).
    ///
    /// ```
    /// use intertrack_core::compare::Builtin;
    /// assert!(Builtin::Paper.sets(0.001, true, 0.1).is_empty());
    /// assert_eq!(Builtin::Sampled.sets(0.001, true, 0.1), ["digital.sample_period=0.01"]);
    /// assert_eq!(Builtin::Continuous.sets(0.001, true, 0.1), ["controller.kind=continuous"]);
    /// ```
    pub fn sets(self, ts: f64, digital: bool, period: f64) -> Vec<String> {
        let mut sets = Vec::new();
        match self {
            Builtin::Paper => {}
            Builtin::Continuous => sets.push("controller.kind=continuous".to_string()),
            Builtin::IntermittentEverywhere => {
                sets.push("controller.kind=intermittent".to_string());
                sets.push("controller.inside=intermittent".to_string());
            }
            Builtin::Event => {
                if !digital {
                    sets.push(format!("digital.sample_period={ts:?}"));
                }
                sets.push("digital.trigger=event".to_string());
                sets.push(format!("digital.trigger_sigma={EVENT_SIGMA:?}"));
                sets.push(format!("digital.trigger_epsilon={EVENT_EPSILON:?}"));
                sets.push(format!("digital.min_interval={EVENT_MIN_INTERVAL:?}"));
            }
            Builtin::Sampled => {
                sets.push(format!("digital.sample_period={:?}", SAMPLED_FACTOR * ts));
            }
            Builtin::Impulsive => {
                sets.push("schedule.kind=impulsive".to_string());
                sets.push(format!("schedule.period={period:?}"));
            }
        }
        sets
    }
}

/// A variant as given: a built-in law and its own overrides, `NAME[:K=V,...]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// The built-in law.
    pub builtin: Builtin,
    /// Its own `K=V` overrides, applied after everything else.
    pub sets: Vec<String>,
    /// The variant as typed, its name in the CSV, the summary and the plot.
    pub label: String,
}

impl Variant {
    /// The built-in variant with no overrides.
    pub fn of(builtin: Builtin) -> Variant {
        Variant {
            builtin,
            sets: Vec::new(),
            label: builtin.name().to_string(),
        }
    }

    /// Parses `NAME[:K=V,...]` (the argument of `--variant`).
    ///
    /// ```
    /// use intertrack_core::compare::{Builtin, Variant};
    /// let v = Variant::parse("sampled:digital.sample_period=0.033").unwrap();
    /// assert_eq!(v.builtin, Builtin::Sampled);
    /// assert_eq!(v.sets, ["digital.sample_period=0.033"]);
    /// assert!(Variant::parse("pid").is_err());
    /// ```
    pub fn parse(spec: &str) -> Result<Variant, CompareError> {
        let (name, rest) = match spec.split_once(':') {
            Some((name, rest)) => (name, Some(rest)),
            None => (spec, None),
        };
        let sets = match rest {
            Some(rest) => parse_sets("--variant", spec, rest.split(','))?,
            None => Vec::new(),
        };
        Ok(Variant {
            builtin: builtin("--variant", spec, name)?,
            sets,
            label: spec.trim().to_string(),
        })
    }
}

/// A variant traced along one key: `NAME[:K=V,...]:KEY=LO:HI:N` (the
/// argument of `--sweep-variant`); the last comma-separated item after the
/// name is the axis, the others are the variant's own overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct VariantSweep {
    /// The variant (its label is the name and the overrides, without the axis).
    pub variant: Variant,
    /// The key and its values, linear.
    pub axis: Axis,
    /// The argument as typed, for messages.
    pub spec: String,
}

impl VariantSweep {
    /// Parses `NAME[:K=V,...]:KEY=LO:HI:N`.
    ///
    /// ```
    /// use intertrack_core::compare::VariantSweep;
    /// let s = VariantSweep::parse("paper:duty=0.05:0.95:64").unwrap();
    /// assert_eq!((s.variant.label.as_str(), s.axis.key.as_str(), s.axis.n), ("paper", "duty", 64));
    /// let s = VariantSweep::parse("event:digital.trigger_epsilon=0.01,digital.trigger_sigma=0.01:0.5:8").unwrap();
    /// assert_eq!(s.variant.sets, ["digital.trigger_epsilon=0.01"]);
    /// assert_eq!(s.axis.key, "digital.trigger_sigma");
    /// ```
    pub fn parse(spec: &str) -> Result<VariantSweep, CompareError> {
        const FLAG: &str = "--sweep-variant";
        let bad = |rule: String| CompareError::BadArgument {
            arg: format!("{FLAG} {spec}"),
            rule,
        };
        let Some((name, rest)) = spec.split_once(':') else {
            return Err(bad(
                "expected NAME:KEY=LO:HI:N, e.g. paper:duty=0.05:0.95:64".to_string(),
            ));
        };
        let builtin = builtin(FLAG, spec, name)?;
        let mut items: Vec<&str> = rest.split(',').collect();
        let axis = items.pop().unwrap_or_default();
        let sets = parse_sets(FLAG, spec, items.iter().copied())?;
        let axis = Axis::parse(FLAG, axis, false).map_err(|e| match e {
            crate::atlas::AtlasError::BadArgument { rule, .. } => bad(rule),
            other => CompareError::Atlas(other),
        })?;
        let label = if sets.is_empty() {
            name.trim().to_string()
        } else {
            format!("{}:{}", name.trim(), sets.join(","))
        };
        Ok(VariantSweep {
            variant: Variant {
                builtin,
                sets,
                label,
            },
            axis,
            spec: spec.trim().to_string(),
        })
    }

    /// The label of the curve: `NAME along KEY`.
    pub fn label(&self) -> String {
        format!(
            "{} along {} = {}…{}",
            self.variant.label,
            self.axis.key,
            Short(self.axis.lo),
            Short(self.axis.hi)
        )
    }
}

fn builtin(flag: &str, spec: &str, name: &str) -> Result<Builtin, CompareError> {
    Builtin::parse(name.trim()).ok_or_else(|| CompareError::BadArgument {
        arg: format!("{flag} {spec}"),
        rule: format!(
            "unknown variant `{}`; use one of {}",
            name.trim(),
            Builtin::names()
        ),
    })
}

/// The `K=V` items after a variant's name: each one `KEY=VALUE` with a key
/// and a value (the keys and values are checked by the scenario's rules
/// when the variant is made).
fn parse_sets<'a>(
    flag: &str,
    spec: &str,
    items: impl Iterator<Item = &'a str>,
) -> Result<Vec<String>, CompareError> {
    let mut sets = Vec::new();
    for item in items {
        let item = item.trim();
        match item.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() && !v.trim().is_empty() => {
                sets.push(item.to_string());
            }
            _ => {
                return Err(CompareError::BadArgument {
                    arg: format!("{flag} {spec}"),
                    rule: format!(
                        "`{item}`: expected KEY=VALUE after the name, e.g. event:digital.trigger_sigma=0.2 (several separated by commas)"
                    ),
                })
            }
        }
    }
    Ok(sets)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(r: Result<impl std::fmt::Debug, CompareError>) -> String {
        match r {
            Err(CompareError::BadArgument { rule, .. }) => rule,
            other => panic!("expected a bad argument, got {other:?}"),
        }
    }

    #[test]
    fn variants_parse_with_their_overrides() {
        for b in Builtin::ALL {
            assert_eq!(Variant::parse(b.name()).unwrap(), Variant::of(b));
        }
        let v = Variant::parse("event:digital.trigger_sigma=0.2,rho=12").unwrap();
        assert_eq!(v.builtin, Builtin::Event);
        assert_eq!(v.sets, ["digital.trigger_sigma=0.2", "rho=12"]);
        assert_eq!(v.label, "event:digital.trigger_sigma=0.2,rho=12");
    }

    #[test]
    fn bad_variants_name_the_rule() {
        assert!(rule(Variant::parse("pid")).contains("unknown variant `pid`"));
        assert!(rule(Variant::parse("paper:")).contains("expected KEY=VALUE"));
        assert!(rule(Variant::parse("paper:rho")).contains("`rho`"));
        assert!(rule(Variant::parse("paper:rho=")).contains("`rho=`"));
        assert!(rule(Variant::parse("paper:rho=1,,k1=2")).contains("expected KEY=VALUE"));
        assert!(rule(VariantSweep::parse("paper")).contains("NAME:KEY=LO:HI:N"));
        assert!(rule(VariantSweep::parse("nope:duty=0:1:3")).contains("unknown variant"));
        assert!(rule(VariantSweep::parse("paper:duty=0.1:0.9:0")).contains("2..=4096"));
        assert!(rule(VariantSweep::parse("paper:duty=0.1:0.9:99999")).contains("2..=4096"));
        assert!(rule(VariantSweep::parse("paper:duty=0.9:0.1:3")).contains("must be <"));
        assert!(rule(VariantSweep::parse("paper:duty")).contains("KEY=LO:HI:N"));
    }

    #[test]
    fn the_builtins_set_what_their_definitions_say() {
        // Digital comparison: Ts is already in the scenario.
        assert!(Builtin::Paper.sets(0.002, true, 0.1).is_empty());
        assert_eq!(
            Builtin::IntermittentEverywhere.sets(0.002, true, 0.1),
            [
                "controller.kind=intermittent",
                "controller.inside=intermittent"
            ]
        );
        assert_eq!(
            Builtin::Event.sets(0.002, true, 0.1)[0],
            "digital.trigger=event"
        );
        assert_eq!(
            Builtin::Sampled.sets(0.002, true, 0.1),
            ["digital.sample_period=0.02"]
        );
        assert_eq!(
            Builtin::Impulsive.sets(0.002, true, 0.25),
            ["schedule.kind=impulsive", "schedule.period=0.25"]
        );
        // Continuous time: the event variant brings its own [digital].
        assert_eq!(
            Builtin::Event.sets(0.002, false, 0.1)[0],
            "digital.sample_period=0.002"
        );
        assert!(Builtin::ALL
            .iter()
            .all(|b| b.is_digital() == matches!(b, Builtin::Event | Builtin::Sampled)));
    }
}
