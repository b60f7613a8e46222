//! The atlas as CSV: rows, shard parts and their merge.
//!
//! A whole sweep is the header and one row per cell (y outer, x inner).
//! A shard part starts with one comment line that describes the sweep
//! (`# intertrack-sweep-part {json}`) and holds the rows of its block, so
//! `sweep merge` can check that the parts belong together, cover every
//! cell exactly once, and rebuild the sweep (for the PNG).
//!
//! The description carries `rows_fnv1a64`, the [`fnv1a64`] of the part's
//! rows (each row's bytes and its `\n`, after the header; the header and
//! any trailing blank lines not included), in 16 lower-case hex digits.
//! `sweep merge` recomputes it, so a row edited by hand — even to a
//! plausible number — is refused; each row is also read back and must be
//! exactly what `sweep` writes for the values it holds (finite, in range,
//! its status agreeing with its times), which names the row. A part
//! without the field (written before it existed) is refused: re-run its
//! shard.

use serde::{Deserialize, Serialize};

use super::{AtlasError, Axis, Cell, CellSummary, Shard, Status, Sweep};
use crate::output::push_f64;
use crate::scenario::Template;

/// The metric columns after the axes, exactly.
pub const METRIC_COLUMNS: &str = "status,first_entry_time,settling_time,active_fraction,effort_l2,effort_l1,peak_v,peak_omega,switches,time_sliding,worst_ratio,holds_printed,holds_proof,updates,update_rate,iae,ise,final_error";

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
    if let Some(s) = &cell.summary {
        buf.push(b',');
        if let Some(n) = s.updates {
            buf.extend_from_slice(n.to_string().as_bytes());
        }
        buf.push(b',');
        push_opt(buf, s.update_rate, fmt);
        for v in [s.iae, s.ise, s.final_error] {
            buf.push(b',');
            push_f64(buf, v, fmt);
        }
    } else {
        buf.extend_from_slice(b",,,,,");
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

    /// A stable 64-bit identity of the spec ([`fnv1a64`] of its JSON).
    pub fn id(&self) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        format!("{:016x}", fnv1a64(json.as_bytes()))
    }
}

/// The 64-bit FNV-1a hash of `bytes` (offset basis 0xcbf29ce484222325,
/// prime 0x100000001b3): the sweep's id and the row checksum of a part.
///
/// ```
/// use intertrack_core::atlas::table::fnv1a64;
/// assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
/// assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
/// ```
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The description line of a shard part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct PartInfo {
    id: String,
    shard: [usize; 2],
    cells: [usize; 2],
    total: usize,
    /// [`fnv1a64`] of the rows, 16 hex digits (absent in parts written
    /// before it was added: those are refused).
    #[serde(default)]
    rows_fnv1a64: Option<String>,
    spec: SweepSpec,
}

/// A shard part: the description line, the header and the rows of its block.
pub fn part(sweep: &Sweep, shard: Shard, cells: &[Cell]) -> Vec<u8> {
    let spec = SweepSpec::of(sweep);
    let range = shard.range(sweep.cell_count());
    let rows = rows(sweep, range.start, cells);
    let info = PartInfo {
        id: spec.id(),
        shard: [shard.index, shard.count],
        cells: [range.start, range.end],
        total: sweep.cell_count(),
        rows_fnv1a64: Some(format!("{:016x}", fnv1a64(&rows))),
        spec,
    };
    let mut out = PART_MARK.as_bytes().to_vec();
    out.extend_from_slice(serde_json::to_string(&info).unwrap_or_default().as_bytes());
    out.push(b'\n');
    out.extend_from_slice(header(sweep).as_bytes());
    out.push(b'\n');
    out.extend_from_slice(&rows);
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
    // Each part on its own: its description line is intact and has a row
    // checksum; then the parts agree with the first.
    for (name, _, info) in &infos {
        let spec_id = info.spec.id();
        if spec_id != info.id {
            return Err(bad(
                name,
                format!(
                    "its description line was edited: it says sweep {}, its sweep description hashes to {spec_id}",
                    info.id
                ),
            ));
        }
        if info.rows_fnv1a64.is_none() {
            return Err(bad(
                name,
                format!(
                    "has no row checksum (`rows_fnv1a64`): it was written by an older intertrack; re-run `intertrack sweep … --shard {}/{}` for it",
                    info.shard[0], info.shard[1]
                ),
            ));
        }
    }
    let (id, count) = (first.id.clone(), first.shard[1]);
    for (name, _, info) in &infos {
        let differs = if info.id != id {
            Some(format!(
                "is a part of sweep {}, {first_name} of sweep {id}",
                info.id
            ))
        } else if info.shard[1] != count {
            Some(format!(
                "is one of {} shards, {first_name} one of {count}",
                info.shard[1]
            ))
        } else if info.total != first.total {
            Some(format!(
                "says its sweep has {} cells, {first_name} says {}",
                info.total, first.total
            ))
        } else {
            None
        };
        if let Some(rule) = differs {
            return Err(bad(
                name,
                format!("belongs to another sweep than {first_name}: it {rule}"),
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
    if first.total != sweep.cell_count() {
        return Err(bad(
            first_name,
            format!(
                "says its sweep has {} cells, the sweep it describes has {}",
                first.total,
                sweep.cell_count()
            ),
        ));
    }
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
            return Err(bad(
                name,
                format!(
                    "its cell range {}..{} is not that of shard {}/{count} ({}..{})",
                    info.cells[0], info.cells[1], shard.index, range.start, range.end
                ),
            ));
        }
        let mut lines = text.lines().skip(1);
        match lines.next() {
            Some(h) if h == head => {}
            Some(h) => return Err(bad(name, format!("its header is `{h}`, not `{head}`"))),
            None => return Err(bad(name, format!("has no header (`{head}`)"))),
        }
        let mut rows: Vec<&str> = lines.collect();
        // A trailing newline or blank lines are not rows.
        while rows.last().is_some_and(|l| l.trim().is_empty()) {
            rows.pop();
        }
        if rows.len() > range.len() {
            return Err(bad(
                name,
                format!(
                    "has {} rows, more than the {} cells of its shard",
                    rows.len(),
                    range.len()
                ),
            ));
        }
        let start = csv.len();
        let mut fmt = ryu::Buffer::new();
        let mut canonical = Vec::with_capacity(256);
        for (j, line) in rows.iter().enumerate() {
            let i = range.start + j;
            let cell = parse_row(&sweep, i, line)
                .map_err(|rule| bad(name, format!("row {}: {rule}", j + 1)))?;
            // The row must be exactly what `sweep` writes for its values.
            canonical.clear();
            push_row(&mut canonical, &sweep, i, &cell, &mut fmt);
            if canonical.strip_suffix(b"\n") != Some(line.as_bytes()) {
                return Err(bad(
                    name,
                    format!(
                        "row {}: `{line}` is not as `sweep` writes it (`{}`)",
                        j + 1,
                        String::from_utf8_lossy(&canonical).trim_end()
                    ),
                ));
            }
            cells.push(cell);
            // The row as written: the merge is byte-exact by construction.
            csv.extend_from_slice(line.as_bytes());
            csv.push(b'\n');
        }
        if rows.len() != range.len() {
            return Err(bad(
                name,
                format!(
                    "has {} rows, its shard has {} cells (truncated?)",
                    rows.len(),
                    range.len()
                ),
            ));
        }
        let sum = format!("{:016x}", fnv1a64(&csv[start..]));
        if info.rows_fnv1a64.as_deref() != Some(sum.as_str()) {
            return Err(bad(
                name,
                format!(
                    "its rows do not match their checksum (rows_fnv1a64 {} in its description line, {sum} of the rows): a row was edited or damaged; re-run `intertrack sweep … --shard {}/{count}`",
                    info.rows_fnv1a64.as_deref().unwrap_or("none"),
                    shard.index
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
    let columns = METRIC_COLUMNS.split(',').count();
    if fields.len() != axes + columns {
        return Err(format!(
            "{} fields, expected {}",
            fields.len(),
            axes + columns
        ));
    }
    let num = |s: &str| -> Result<f64, String> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!("`{s}` is not a finite number")),
        }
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
        // Times, fractions, efforts, speeds and ratios are never negative.
        let names = METRIC_COLUMNS.split(',').collect::<Vec<_>>();
        // (The verdicts at 11 and 12 are not numbers.)
        for (k, name) in names.iter().enumerate().skip(1) {
            if k == 11 || k == 12 {
                continue;
            }
            if let Some(v) = opt(f[k])? {
                if v < 0.0 || (*name == "active_fraction" && v > 1.0) {
                    let range = if *name == "active_fraction" {
                        "in [0, 1]"
                    } else {
                        "≥ 0"
                    };
                    return Err(format!("{name} = {} must be {range}", f[k]));
                }
            }
        }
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
            updates: if f[13].is_empty() {
                None
            } else {
                Some(
                    f[13]
                        .parse()
                        .map_err(|_| format!("`{}` is not a count", f[13]))?,
                )
            },
            update_rate: opt(f[14])?,
            iae: num(f[15])?,
            ise: num(f[16])?,
            final_error: num(f[17])?,
        })
    };
    // The status agrees with the times, as `sweep` derives it.
    let expected = match &summary {
        Some(s) => Cell::from_summary(s.clone()).status,
        None if holds.is_some() => Status::Failed,
        None => Status::Invalid,
    };
    if status != expected {
        return Err(format!(
            "status `{status}` does not agree with its metrics (they make it `{expected}`)"
        ));
    }
    Ok(Cell {
        status,
        summary,
        holds,
        reason: None,
    })
}
