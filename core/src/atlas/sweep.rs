//! A sweep: a base scenario and one or two axes; the cells and their
//! parameters.

use super::{AtlasError, Axis};
use crate::scenario::{resolve_key, Scenario, ScenarioError, Template};
use crate::sim::Schedule;

/// Most cells in one sweep.
pub const MAX_CELLS: usize = 1_000_000;

/// The pseudo-key for the duty cycle Δ/T: it sets `schedule.width` to
/// duty × period, after the period (swept or not) is set.
pub const DUTY: &str = "duty";

/// A base scenario swept along one or two axes.
///
/// Cells are numbered y outer, x inner: cell `i` has x index `i % nx` and y
/// index `i / nx`. A cell's scenario is the base with `--set KEY=VALUE` for
/// each axis (the duty last), validated by the same rules as `--set`.
///
/// ```
/// use intertrack_core::atlas::{Axis, Sweep};
/// use intertrack_core::scenario::{Template, PAPER_TOML};
/// let base = Template::parse(PAPER_TOML, "paper.toml", &[]).unwrap();
/// let x = Axis::parse("--x", "period=0.1:0.4:4", false).unwrap();
/// let y = Axis::parse("--y", "duty=0.25:0.75:3", false).unwrap();
/// let sweep = Sweep::new(base, x, Some(y)).unwrap();
/// assert_eq!(sweep.cell_count(), 12);
/// let s = sweep.scenario(5).unwrap(); // x index 1, y index 1
/// assert_eq!(s.problem.schedule.period(), 0.2);
/// assert_eq!(s.problem.schedule.width(0), 0.5 * 0.2);
/// ```
#[derive(Clone, Debug)]
pub struct Sweep {
    template: Template,
    /// The fastest-varying axis.
    pub x: Axis,
    /// The slow axis, if any.
    pub y: Option<Axis>,
    /// The dotted keys of x and y (`duty` stays `duty`).
    dotted: [Option<&'static str>; 2],
}

impl Sweep {
    /// Checks the axes against the base scenario: known numeric keys (or
    /// `duty`, which needs a periodic schedule), different keys, at most
    /// [`MAX_CELLS`] cells.
    pub fn new(template: Template, x: Axis, y: Option<Axis>) -> Result<Sweep, AtlasError> {
        let check = |flag: &str, axis: &Axis| -> Result<Option<&'static str>, AtlasError> {
            let bad = |rule: String| AtlasError::BadArgument {
                arg: format!("{flag} {}", axis.spec()),
                rule,
            };
            if axis.key == DUTY {
                return match template.base().problem.schedule {
                    Schedule::Periodic { .. } => Ok(None),
                    _ => Err(bad(format!(
                        "`duty` sets schedule.width = duty × period, so it needs a periodic schedule (this one is `{}`)",
                        template.base().problem.schedule.kind_name()
                    ))),
                };
            }
            let Some(dotted) = resolve_key(&axis.key) else {
                return Err(bad(format!(
                    "unknown key `{}`; sweep a numeric --set key (k1 k2 rho period width d x0 y0 theta0 t_end …, any dotted key) or `duty`",
                    axis.key
                )));
            };
            // A numeric key accepts a number by the schema; a value rule
            // (e.g. width < period) only makes some cells invalid.
            for v in [axis.lo, axis.hi] {
                if let Err(ScenarioError::BadSet { reason, .. }) =
                    template.instantiate(&[format!("{dotted}={v:?}")])
                {
                    return Err(bad(format!(
                        "`{}` is not a numeric key ({reason})",
                        axis.key
                    )));
                }
            }
            Ok(Some(dotted))
        };
        let dx = check("--x", &x)?;
        let dy = match &y {
            Some(y) => check("--y", y)?,
            None => None,
        };
        if let Some(y) = &y {
            let same = match (dx, dy) {
                (Some(a), Some(b)) => a == b,
                (None, None) => true,
                _ => false,
            };
            if same {
                return Err(AtlasError::BadArgument {
                    arg: format!("--y {}", y.spec()),
                    rule: format!("sweeps the same key as --x ({})", x.key),
                });
            }
        }
        let cells = x.n.saturating_mul(y.as_ref().map_or(1, |y| y.n));
        if cells > MAX_CELLS {
            return Err(AtlasError::BadArgument {
                arg: format!(
                    "--x {}{}",
                    x.spec(),
                    y.as_ref()
                        .map_or(String::new(), |y| format!(" --y {}", y.spec()))
                ),
                rule: format!("{cells} cells; at most {MAX_CELLS} are allowed"),
            });
        }
        Ok(Sweep {
            template,
            x,
            y,
            dotted: [dx, dy],
        })
    }

    /// The base scenario (the template with no axis applied).
    pub fn base(&self) -> &Scenario {
        self.template.base()
    }

    /// The template the cells are made from.
    pub fn template(&self) -> &Template {
        &self.template
    }

    /// Number of cells along x.
    pub fn nx(&self) -> usize {
        self.x.n
    }

    /// Number of cells along y (1 for a one-axis sweep).
    pub fn ny(&self) -> usize {
        self.y.as_ref().map_or(1, |y| y.n)
    }

    /// nx · ny.
    pub fn cell_count(&self) -> usize {
        self.nx() * self.ny()
    }

    /// (x index, y index) of cell `i`.
    pub fn indices(&self, i: usize) -> (usize, usize) {
        (i % self.nx(), i / self.nx())
    }

    /// The axis values of cell `i`: (x, y) as written to the CSV.
    pub fn values(&self, i: usize) -> (f64, Option<f64>) {
        let (ix, iy) = self.indices(i);
        (self.x.value(ix), self.y.as_ref().map(|y| y.value(iy)))
    }

    /// The `--set` overrides that make cell `i` from the base.
    pub fn cell_sets(&self, i: usize) -> Vec<String> {
        let (xv, yv) = self.values(i);
        self.sets_at(xv, yv)
    }

    /// The `--set` overrides for arbitrary axis values (x, y).
    pub fn sets_at(&self, xv: f64, yv: Option<f64>) -> Vec<String> {
        let mut sets = Vec::with_capacity(2);
        let mut duty = None;
        let mut period = None;
        for (dotted, v) in [(self.dotted[0], Some(xv)), (self.dotted[1], yv)] {
            let Some(v) = v else { continue };
            match dotted {
                None => duty = Some(v),
                Some(key) => {
                    if key == "schedule.period" {
                        period = Some(v);
                    }
                    sets.push(format!("{key}={v:?}"));
                }
            }
        }
        if let Some(duty) = duty {
            let period = period.unwrap_or_else(|| self.base().problem.schedule.period());
            sets.push(format!("schedule.width={:?}", duty * period));
        }
        sets
    }

    /// The validated scenario of cell `i`, checked against the limits as a
    /// scenario loaded with `--set` is ([`Scenario::check_limits`]): a cell
    /// too stiff for the step budget, or one whose magnitudes would
    /// overflow, is refused at once with the key and the time scale, instead
    /// of grinding through its whole step budget and failing.
    pub fn scenario(&self, i: usize) -> Result<Scenario, ScenarioError> {
        let scenario = self.template.instantiate(&self.cell_sets(i))?;
        scenario.check_limits(self.template.origin())?;
        Ok(scenario)
    }

    /// The base scenario's point in the plane (x, y), in axis units: the
    /// value each swept key has in the base (`duty` = Δ/T).
    pub fn base_point(&self) -> (Option<f64>, Option<f64>) {
        let value = |dotted: Option<&str>| -> Option<f64> {
            let s = self.base();
            match dotted {
                None => {
                    let sched = &s.problem.schedule;
                    Some(sched.width(0) / sched.period())
                }
                Some(key) => base_value(s, key),
            }
        };
        (
            value(self.dotted[0]),
            self.y.as_ref().and_then(|_| value(self.dotted[1])),
        )
    }
}

/// The value of a numeric dotted key in a scenario, read back from its TOML
/// form (so every key the schema writes is covered).
fn base_value(s: &Scenario, dotted: &str) -> Option<f64> {
    let table: toml::Table = toml::from_str(&s.to_toml()).ok()?;
    let (section, field) = dotted.split_once('.')?;
    match table.get(section)?.get(field)? {
        toml::Value::Float(v) => Some(*v),
        toml::Value::Integer(v) => Some(*v as f64),
        _ => None,
    }
}

/// `--shard I/N`: the I-th of N contiguous blocks of cells (1-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 1 ≤ index ≤ count.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N`.
    ///
    /// ```
    /// use intertrack_core::atlas::Shard;
    /// let s = Shard::parse("2/4").unwrap();
    /// assert_eq!(s.range(10), 2..5);
    /// assert!(Shard::parse("5/4").is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Shard, AtlasError> {
        let bad = |rule: &str| AtlasError::BadArgument {
            arg: format!("--shard {text}"),
            rule: rule.to_string(),
        };
        let Some((i, n)) = text.split_once('/') else {
            return Err(bad("expected I/N, e.g. 3/8"));
        };
        let (Ok(index), Ok(count)) = (i.trim().parse::<usize>(), n.trim().parse::<usize>()) else {
            return Err(bad("I and N must be whole numbers, as in 3/8"));
        };
        if count == 0 || index == 0 || index > count {
            return Err(bad("must satisfy 1 ≤ I ≤ N"));
        }
        Ok(Shard { index, count })
    }

    /// The cells of this shard out of `total`: [⌊(I−1)·C/N⌋, ⌊I·C/N⌋).
    pub fn range(&self, total: usize) -> std::ops::Range<usize> {
        let at = |k: usize| ((k as u128 * total as u128) / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}
