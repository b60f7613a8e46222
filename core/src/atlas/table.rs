//! The atlas as CSV: rows, shard parts and their merge.
//!
//! A whole sweep is the header and one row per cell (y outer, x inner).
//! A shard part starts with one comment line that describes the sweep
//! (`# intertrack-sweep-part {json}`) and holds the rows of its block, so
//! `sweep merge` can check that the parts belong together, cover every
//! cell exactly once, and rebuild the sweep (for the PNG).

use serde::{Deserialize, Serialize};

use super::{AtlasError, Axis, Cell, CellSummary, Shard, Status, Sweep};
use crate::output::push_f64;
use crate::scenario::Template;

/// The metric columns after the axes, exactly.
pub const METRIC_COLUMNS: &str = "status,first_entry_time,settling_time,active_fraction,effort_l2,effort_l1,peak_v,peak_omega,switches,time_sliding,worst_ratio,holds_printed,holds_proof";

/// The first characters of a shard part.
pub const PART_MARK: &str = "# intertrack-sweep-part ";

/// The CSV header of a sweep: the axis keys as typed, then the metrics.
pub fn header(sweep: &Sweep) -> String {
    match &sweep.y {
        Some(y) => format!("{},{},{METRIC_COLUMNS}", sweep.x.key, y.key),
        None => format!("{},{METRIC_COLUMNS}", sweep.x.key),
    }
}

fn push_opt(buf: &mut Vec<u8>, v: Option<f64>, fmt: &mut ryu::Buffer) {
    if let Some(v) = v {
        push_f64(buf, v, fmt);
    }
}

/// Appends the CSV row of cell `i`.
pub fn push_row(buf: &mut Vec<u8>, sweep: &Sweep, i: usize, cell: &Cell, fmt: &mut ryu::Buffer) {
    let (x, y) = sweep.values(i);
    push_f64(buf, x, fmt);
    buf.push(b',');
    if let Some(y) = y {
        push_f64(buf, y, fmt);
        buf.push(b',');
    }
    buf.extend_from_slice(cell.status.as_str().as_bytes());
    buf.push(b',');
    if let Some(s) = &cell.summary {
        push_opt(buf, s.first_entry_time, fmt);
        buf.push(b',');
        push_opt(buf, s.settling_time, fmt);
        for v in [
            s.active_fraction,
            s.effort_l2,
            s.effort_l1,
            s.peak_v,
            s.peak_omega,
        ] {
            buf.push(b',');
            push_f64(buf, v, fmt);
        }
        buf.push(b',');
        buf.extend_from_slice(s.switches.to_string().as_bytes());
        buf.push(b',');
        push_f64(buf, s.time_sliding, fmt);
        buf.push(b',');
        push_opt(buf, s.worst_ratio, fmt);
    } else {
        buf.extend_from_slice(b",,,,,,,,,");
    }
    buf.push(b',');
    if let Some([printed, proof]) = cell.holds {
        buf.extend_from_slice(printed.to_string().as_bytes());
        buf.push(b',');
        buf.extend_from_slice(proof.to_string().as_bytes());
    } else {
        buf.push(b',');
    }
    buf.push(b'\n');
}

/// The rows of cells `first..first + cells.len()`, without the header.
pub fn rows(sweep: &Sweep, first: usize, cells: &[Cell]) -> Vec<u8> {
    let mut buf = Vec::with_capacity(cells.len() * 160);
    let mut fmt = ryu::Buffer::new();
    for (k, cell) in cells.iter().enumerate() {
        push_row(&mut buf, sweep, first + k, cell, &mut fmt);
    }
    buf
}

/// The whole CSV of a sweep (header and every row).
pub fn csv(sweep: &Sweep, cells: &[Cell]) -> Vec<u8> {
    let mut out = header(sweep).into_bytes();
    out.push(b'\n');
    out.extend_from_slice(&rows(sweep, 0, cells));
    out
}

/// Everything needed to rebuild a sweep: the scenario text and overrides and
/// the axes. Serialised into each shard part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// Format version.
    pub version: u32,
    /// Where the scenario came from.
    pub origin: String,
    /// The scenario text.
    pub scenario: String,
    /// `--set` overrides (and `--t-end`) applied to it.
    pub sets: Vec<String>,
    /// The x axis: key, lo, hi, n, log.
    pub x: AxisSpec,
    /// The y axis.
    pub y: Option<AxisSpec>,
}

/// An axis as stored in a part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisSpec {
    /// Key as typed.
    pub key: String,
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Count.
    pub n: usize,
    /// Log spacing.
    pub log: bool,
}

impl From<&Axis> for AxisSpec {
    fn from(a: &Axis) -> Self {
        AxisSpec {
            key: a.key.clone(),
            lo: a.lo,
            hi: a.hi,
            n: a.n,
            log: a.log,
        }
    }
}

impl From<&AxisSpec> for Axis {
    fn from(a: &AxisSpec) -> Self {
        Axis {
            key: a.key.clone(),
            lo: a.lo,
            hi: a.hi,
            n: a.n,
            log: a.log,
        }
    }
}

impl SweepSpec {
    /// The spec of a sweep.
    pub fn of(sweep: &Sweep) -> SweepSpec {
        let t = sweep.template();
        SweepSpec {
            version: 1,
            origin: t.origin().to_string(),
            scenario: t.text().to_string(),
            sets: t.sets().to_vec(),
            x: (&sweep.x).into(),
            y: sweep.y.as_ref().map(Into::into),
        }
    }

    /// Rebuilds the sweep.
    pub fn sweep(&self) -> Result<Sweep, AtlasError> {
        let template = Template::parse(&self.scenario, &self.origin, &self.sets)?;
        Sweep::new(template, (&self.x).into(), self.y.as_ref().map(Into::into))
    }

    /// A stable 64-bit identity of the spec (FNV-1a of its JSON).
    pub fn id(&self) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in json.bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// The description line of a shard part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct PartInfo {
    id: String,
    shard: [usize; 2],
    cells: [usize; 2],
    total: usize,
    spec: SweepSpec,
}

/// A shard part: the description line, the header and the rows of its block.
pub fn part(sweep: &Sweep, shard: Shard, cells: &[Cell]) -> Vec<u8> {
    let spec = SweepSpec::of(sweep);
    let range = shard.range(sweep.cell_count());
    let info = PartInfo {
        id: spec.id(),
        shard: [shard.index, shard.count],
        cells: [range.start, range.end],
        total: sweep.cell_count(),
        spec,
    };
    let mut out = PART_MARK.as_bytes().to_vec();
    out.extend_from_slice(serde_json::to_string(&info).unwrap_or_default().as_bytes());
    out.push(b'\n');
    out.extend_from_slice(header(sweep).as_bytes());
    out.push(b'\n');
    out.extend_from_slice(&rows(sweep, range.start, cells));
    out
}

/// A merged sweep: the rebuilt sweep, the CSV bytes of the unsharded sweep,
/// and the cells read back (for the PNG).
pub struct Merged {
    /// The sweep the parts describe.
    pub sweep: Sweep,
    /// Exactly the bytes `intertrack sweep` writes without `--shard`.
    pub csv: Vec<u8>,
    /// The cells, in order.
    pub cells: Vec<Cell>,
}

/// Merges shard parts given as (name, bytes), in any order.
pub fn merge(parts: &[(String, Vec<u8>)]) -> Result<Merged, AtlasError> {
    let bad = |name: &str, rule: String| AtlasError::BadPart {
        part: name.to_string(),
        rule,
    };
    let mut infos = Vec::with_capacity(parts.len());
    for (name, bytes) in parts {
        let Ok(text) = std::str::from_utf8(bytes) else {
            return Err(bad(name, "is not UTF-8 text".into()));
        };
        let Some(first) = text.lines().next() else {
            return Err(bad(name, "is empty".into()));
        };
        let Some(json) = first.strip_prefix(PART_MARK) else {
            return Err(bad(
                name,
                format!(
                    "does not start with `{}` (not a part written by sweep --shard)",
                    PART_MARK.trim()
                ),
            ));
        };
        let info: PartInfo = serde_json::from_str(json)
            .map_err(|e| bad(name, format!("has a malformed description line: {e}")))?;
        infos.push((name.as_str(), text, info));
    }
    let Some((first_name, _, first)) = infos.first() else {
        return Err(AtlasError::BadArgument {
            arg: "sweep merge".into(),
            rule: "give at least one part".into(),
        });
    };
    let (id, count) = (first.id.clone(), first.shard[1]);
    for (name, _, info) in &infos {
        if info.id != id || info.shard[1] != count || info.total != first.total {
            return Err(bad(
                name,
                format!(
                    "belongs to another sweep than {first_name} (sweep {} of {} shards, not {} of {})",
                    info.id, info.shard[1], id, count
                ),
            ));
        }
        if info.spec.id() != info.id {
            return Err(bad(
                name,
                "its description line was edited (id mismatch)".into(),
            ));
        }
    }
    let mut by_index: Vec<Option<usize>> = vec![None; count];
    for (k, (name, _, info)) in infos.iter().enumerate() {
        let i = info.shard[0];
        if i == 0 || i > count {
            return Err(bad(name, format!("shard {i}/{count} is out of range")));
        }
        if let Some(other) = by_index[i - 1] {
            return Err(bad(
                name,
                format!("repeats shard {i}/{count} (also in {})", infos[other].0),
            ));
        }
        by_index[i - 1] = Some(k);
    }
    let missing: Vec<String> = by_index
        .iter()
        .enumerate()
        .filter(|(_, k)| k.is_none())
        .map(|(i, _)| format!("{}/{count}", i + 1))
        .collect();
    if !missing.is_empty() {
        return Err(AtlasError::BadArgument {
            arg: "sweep merge".into(),
            rule: format!("missing shard(s) {}", missing.join(", ")),
        });
    }
    let sweep = first.spec.sweep()?;
    let head = header(&sweep);
    let mut csv = head.clone().into_bytes();
    csv.push(b'\n');
    let mut cells = Vec::with_capacity(sweep.cell_count());
    for k in by_index.into_iter().flatten() {
        let (name, text, info) = &infos[k];
        let shard = Shard {
            index: info.shard[0],
            count,
        };
        let range = shard.range(sweep.cell_count());
        if info.cells != [range.start, range.end] {
            return Err(bad(name, "its cell range does not match its shard".into()));
        }
        let mut lines = text.lines().skip(1);
        if lines.next() != Some(head.as_str()) {
            return Err(bad(name, format!("its header is not `{head}`")));
        }
        let mut n = 0;
        for (j, line) in lines.enumerate() {
            let i = range.start + j;
            if i >= range.end {
                return Err(bad(
                    name,
                    format!("has more rows than its {} cells", range.len()),
                ));
            }
            let cell = parse_row(&sweep, i, line)
                .map_err(|rule| bad(name, format!("row {}: {rule}", j + 1)))?;
            cells.push(cell);
            // The row as written: the merge is byte-exact by construction.
            csv.extend_from_slice(line.as_bytes());
            csv.push(b'\n');
            n += 1;
        }
        if n != range.len() {
            return Err(bad(
                name,
                format!(
                    "has {n} rows, its shard has {} cells (truncated?)",
                    range.len()
                ),
            ));
        }
    }
    Ok(Merged { sweep, csv, cells })
}

/// Parses the row of cell `i` (checking its axis values).
fn parse_row(sweep: &Sweep, i: usize, line: &str) -> Result<Cell, String> {
    let fields: Vec<&str> = line.split(',').collect();
    let axes = if sweep.y.is_some() { 2 } else { 1 };
    if fields.len() != axes + 13 {
        return Err(format!("{} fields, expected {}", fields.len(), axes + 13));
    }
    let num = |s: &str| -> Result<f64, String> {
        s.parse::<f64>()
            .map_err(|_| format!("`{s}` is not a number"))
    };
    let opt = |s: &str| -> Result<Option<f64>, String> {
        if s.is_empty() {
            Ok(None)
        } else {
            num(s).map(Some)
        }
    };
    let (x, y) = sweep.values(i);
    if num(fields[0])? != x || (axes == 2 && Some(num(fields[1])?) != y) {
        return Err(format!(
            "axis values {} do not belong to cell {i}",
            fields[..axes].join(",")
        ));
    }
    let f = &fields[axes..];
    let status = Status::parse(f[0]).ok_or_else(|| format!("unknown status `{}`", f[0]))?;
    let boolean = |s: &str| -> Result<Option<bool>, String> {
        match s {
            "true" => Ok(Some(true)),
            "false" => Ok(Some(false)),
            "" => Ok(None),
            other => Err(format!("`{other}` is not true or false")),
        }
    };
    let holds = match (boolean(f[11])?, boolean(f[12])?) {
        (Some(a), Some(b)) => Some([a, b]),
        _ => None,
    };
    let summary = if f[3].is_empty() {
        None
    } else {
        Some(CellSummary {
            first_entry_time: opt(f[1])?,
            settling_time: opt(f[2])?,
            active_fraction: num(f[3])?,
            effort_l2: num(f[4])?,
            effort_l1: num(f[5])?,
            peak_v: num(f[6])?,
            peak_omega: num(f[7])?,
            switches: f[8]
                .parse()
                .map_err(|_| format!("`{}` is not a count", f[8]))?,
            time_sliding: num(f[9])?,
            worst_ratio: opt(f[10])?,
            holds_printed: holds.is_some_and(|h| h[0]),
            holds_proof: holds.is_some_and(|h| h[1]),
        })
    };
    Ok(Cell {
        status,
        summary,
        holds,
        reason: None,
    })
}
