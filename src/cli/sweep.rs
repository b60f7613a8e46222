//! `intertrack sweep` and `intertrack sweep merge`: the parameter atlas.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};

use super::{check_outputs, load_template, parse_size, with_progress_bar, Failure, ScenarioArgs};
use crate::atlas::{self, table, Axis, Cell, Metric, Progress, Shard, Status, Sweep};
use crate::output::{self, Destination};
use crate::sim::Short;

/// `intertrack sweep …`
#[derive(Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
#[command(after_help = "Examples:\n  \
    intertrack sweep --set theta0=2 --t-end 60 --x period=0.05:5:48 --log-x --y duty=0.05:0.95:48 --out atlas.csv --png atlas.png\n  \
    intertrack sweep --x rho=2:40:32 --log-x --metric first_entry_time --out -\n  \
    intertrack sweep --set theta0=2 --x period=0.02:2:512 --y duty=0.05:0.95:512 --shard 3/16 --out part_3.csv\n  \
    intertrack sweep merge part_*.csv --out atlas.csv --png atlas.png\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 the sweep could not finish.")]
pub(super) struct SweepArgs {
    #[command(subcommand)]
    pub(super) merge: Option<SweepCommand>,
    #[command(flatten)]
    pub(super) scenario: ScenarioArgs,
    /// The fast axis: KEY=LO:HI:N (any numeric --set key, or duty = Δ/T).
    #[arg(long, value_name = "KEY=LO:HI:N")]
    pub(super) x: Option<String>,
    /// The slow axis: KEY=LO:HI:N.
    #[arg(long, value_name = "KEY=LO:HI:N")]
    pub(super) y: Option<String>,
    /// Logarithmic spacing along x.
    #[arg(long)]
    pub(super) log_x: bool,
    /// Logarithmic spacing along y.
    #[arg(long)]
    pub(super) log_y: bool,
    /// Where to write the CSV: a file (atomically) or - for stdout.
    /// Default: stdout, unless --png is given.
    #[arg(long, value_name = "FILE.csv|-")]
    pub(super) out: Option<Destination>,
    /// Draw the heatmap of --metric to this PNG (our renderer, offscreen);
    /// - for stdout.
    #[arg(long, value_name = "FILE.png|-")]
    pub(super) png: Option<Destination>,
    #[arg(long, value_name = "NAME", default_value = "settling_time", help = metric_help())]
    pub(super) metric: String,
    /// PNG size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    pub(super) size: [u32; 2],
    /// Worker threads (default: one per core), capped at the number of
    /// cells and of cores: more would not help. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub(super) threads: Option<usize>,
    /// Compute only the I-th of N contiguous blocks of cells (1 ≤ I ≤ N), as
    /// a part for `sweep merge`.
    #[arg(long, value_name = "I/N")]
    pub(super) shard: Option<String>,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub(super) quiet: bool,
}

#[derive(Subcommand, Debug)]
pub(super) enum SweepCommand {
    /// Merge shard parts (any order) into exactly the unsharded sweep's CSV.
    Merge(MergeArgs),
}

#[derive(Args, Debug)]
pub(super) struct MergeArgs {
    /// The parts written by `sweep --shard I/N`.
    #[arg(value_name = "PART.csv", required = true)]
    pub(super) parts: Vec<PathBuf>,
    /// The merged CSV: a file (atomically) or - for stdout.
    #[arg(long, value_name = "FILE.csv|-")]
    pub(super) out: Destination,
    /// Draw the heatmap of --metric to this PNG; - for stdout.
    #[arg(long, value_name = "FILE.png|-")]
    pub(super) png: Option<Destination>,
    #[arg(long, value_name = "NAME", default_value = "settling_time", help = metric_help())]
    pub(super) metric: String,
    /// PNG size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    pub(super) size: [u32; 2],
}

/// The help of `--metric`: exactly the names [`Metric::parse`] accepts.
fn metric_help() -> String {
    format!(
        "The metric of the heatmap, a numeric CSV column: {} (holds_*: 1 or 0). Failed and invalid cells are marked whatever the metric",
        Metric::names()
    )
}

/// The long help of `intertrack sweep`, with the CSV header's columns as
/// they are written (after the axis keys).
pub(super) fn long_about() -> String {
    format!(
        "Map where and how well the law works over one or two parameters (the atlas): one simulation per cell on every core, a CSV row per cell (y outer, x inner), and a heatmap against Theorem 1's boundary.\n\n\
         Axes are KEY=LO:HI:N (any numeric --set key, or duty = Δ/T, which sets the width to duty × period). `sweep merge` joins --shard parts.\n\n\
         Columns: the axis keys (x, then y), then\n{}",
        table::METRIC_COLUMNS
    )
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

pub(super) fn run_sweep(args: &SweepArgs) -> Result<(), Failure> {
    if let Some(SweepCommand::Merge(m)) = &args.merge {
        if m.png.is_some() {
            quiet_device_select();
        }
        return run_merge(m);
    }
    if args.png.is_some() {
        quiet_device_select();
    }
    // Every argument is checked before any cell runs.
    let Some(x) = &args.x else {
        return Err(input(anyhow::anyhow!(
            "--x KEY=LO:HI:N is required, e.g. --x period=0.02:0.5:64"
        )));
    };
    let x = Axis::parse("--x", x, args.log_x).map_err(input)?;
    let y = match &args.y {
        Some(y) => Some(Axis::parse("--y", y, args.log_y).map_err(input)?),
        None if args.log_y => {
            return Err(input(anyhow::anyhow!("--log-y: there is no --y axis")));
        }
        None => None,
    };
    let metric = Metric::parse(&args.metric).map_err(input)?;
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(input)?;
    if shard.is_some() && args.png.is_some() {
        return Err(input(anyhow::anyhow!(
            "--png with --shard: a part is not the whole atlas; draw the PNG with `sweep merge … --png`"
        )));
    }
    if args.threads == Some(0) {
        return Err(input(anyhow::anyhow!(
            "--threads 0: must be ≥ 1 (leave it out for one per core)"
        )));
    }
    let out = match (&args.out, &args.png) {
        (Some(o), _) => Some(o.clone()),
        (None, None) => Some(Destination::Stdout),
        (None, Some(_)) => None,
    };
    let outputs = [("--out", out.as_ref()), ("--png", args.png.as_ref())];
    output::one_stdout(&outputs)?;
    check_outputs(&outputs, &args.scenario)?;
    let sweep = Sweep::new(load_template(&args.scenario, &[])?, x, y).map_err(input)?;
    if let Some(shard) = shard {
        if shard.count > sweep.cell_count() {
            return Err(input(anyhow::anyhow!(
                "--shard {}/{}: more shards than the {} cells",
                shard.index,
                shard.count,
                sweep.cell_count()
            )));
        }
    }
    let range = shard.map_or(0..sweep.cell_count(), |s| s.range(sweep.cell_count()));
    let indices: Vec<usize> = range.clone().collect();

    let threads = args.threads.unwrap_or(0);
    let started = Instant::now();
    let progress = Progress::new();
    let cells = with_progress_bar(
        &progress,
        indices.len(),
        args.quiet,
        ("sweeping", "cells"),
        || atlas::run_cells(&sweep, &indices, threads, &progress),
    )?;
    let cells = match cells {
        Ok(Some(cells)) => cells,
        Ok(None) => return Err(Failure::Run(anyhow::anyhow!("the sweep was cancelled"))),
        Err(e) => return Err(Failure::Run(e.into())),
    };
    let elapsed = started.elapsed().as_secs_f64();
    if let Some(e) = every_cell_invalid(&sweep, range.clone(), &cells) {
        return Err(input(e));
    }
    report_reasons(&sweep, range.start, &cells);

    let bytes = match shard {
        Some(s) => table::part(&sweep, s, &cells),
        None => table::csv(&sweep, &cells),
    };
    // Both outputs complete before either is renamed into place.
    let mut outputs = output::Outputs::default();
    if let Some(png) = &args.png {
        outputs.write(png, &png_bytes(&sweep, &cells, metric, args.size)?)?;
    }
    if let Some(o) = &out {
        outputs.write(o, &bytes)?;
    }
    outputs.commit()?;
    if !args.quiet {
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for c in &cells {
            *counts.entry(c.status.as_str()).or_default() += 1;
        }
        let counts: Vec<String> = Status::ALL
            .iter()
            .map(|s| format!("{} {}", s, counts.get(s.as_str()).copied().unwrap_or(0)))
            .collect();
        let workers = crate::jobs::workers(threads, indices.len());
        eprintln!(
            "swept {} cells in {:.3} s ({:.0} cells/s, {} thread{}): {}",
            cells.len(),
            elapsed,
            cells.len() as f64 / elapsed.max(1e-9),
            workers,
            if workers == 1 { "" } else { "s" },
            counts.join(", ")
        );
    }
    Ok(())
}

/// The error when no cell of the whole sweep is valid (nothing to map):
/// it names the first cell and its reason. `cells` are the results of the
/// cells `range`; for a shard, the cells outside it are checked (without
/// running them) only when every cell of the shard is invalid, and the
/// check stops at the first valid one.
fn every_cell_invalid(
    sweep: &Sweep,
    range: std::ops::Range<usize>,
    cells: &[Cell],
) -> Option<anyhow::Error> {
    if cells.iter().any(|c| c.status != Status::Invalid) {
        return None;
    }
    let outside = (0..range.start).chain(range.end..sweep.cell_count());
    let mut first_reason = None;
    for i in outside {
        match sweep.scenario(i) {
            Ok(_) => return None,
            Err(e) if i == 0 => first_reason = Some(e.to_string()),
            Err(_) => {}
        }
    }
    let reason = first_reason
        .or_else(|| cells.first().and_then(|c| c.reason.clone()))
        .unwrap_or_default();
    Some(anyhow::anyhow!(
        "{}: every one of the {} cells is invalid, nothing to map; the first, {}: {reason}",
        axes_spec(sweep),
        sweep.cell_count(),
        cell_at(sweep, 0)
    ))
}

/// The axes as given: `--x KEY=LO:HI:N [--y KEY=LO:HI:N]`.
fn axes_spec(sweep: &Sweep) -> String {
    match &sweep.y {
        Some(y) => format!("--x {} --y {}", sweep.x.spec(), y.spec()),
        None => format!("--x {}", sweep.x.spec()),
    }
}

/// Cell `i` as its axis values: `KEY=X` or `KEY=X, KEY=Y` (a value of
/// more than 16 characters in scientific notation: `1e-145`, not 145 zeros).
fn cell_at(sweep: &Sweep, i: usize) -> String {
    let (x, y) = sweep.values(i);
    match (y, &sweep.y) {
        (Some(y), Some(ya)) => format!("{}={}, {}={}", sweep.x.key, Short(x), ya.key, Short(y)),
        _ => format!("{}={}", sweep.x.key, Short(x)),
    }
}

/// Each distinct reason a cell failed or is invalid, once, to stderr.
fn report_reasons(sweep: &Sweep, first: usize, cells: &[Cell]) {
    let mut seen: BTreeMap<(Status, &str), (usize, usize)> = BTreeMap::new();
    for (k, c) in cells.iter().enumerate() {
        if let Some(reason) = &c.reason {
            seen.entry((c.status, reason.as_str()))
                .or_insert((first + k, 0))
                .1 += 1;
        }
    }
    const SHOWN: usize = 5;
    let distinct = seen.len();
    for ((status, reason), (i, n)) in seen.into_iter().take(SHOWN) {
        let at = cell_at(sweep, i);
        eprintln!("warning: {n} cell(s) {status}, first at {at}: {reason}");
    }
    if distinct > SHOWN {
        eprintln!(
            "warning: … and {} more distinct reasons (the CSV keeps every row)",
            distinct - SHOWN
        );
    }
}

/// No display is needed for the PNG (see `render`): keep Mesa's implicit
/// device-select layer from probing for one. Called before any thread starts.
pub(super) fn quiet_device_select() {
    if std::env::var_os("NODEVICE_SELECT").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
        && std::env::var_os("DISPLAY").is_none()
    {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// The heatmap of `metric`, encoded as PNG.
fn png_bytes(
    sweep: &Sweep,
    cells: &[Cell],
    metric: Metric,
    size: [u32; 2],
) -> Result<Vec<u8>, Failure> {
    let image = crate::headless::atlas::heatmap_image(sweep, cells, metric, size).map_err(|e| {
        if e.is_user_error() {
            Failure::Input(e.into())
        } else {
            Failure::Run(e.into())
        }
    })?;
    let mut png = Vec::new();
    crate::render::encode::encode_png(&mut png, &image).map_err(|e| Failure::Run(e.into()))?;
    Ok(png)
}

fn run_merge(args: &MergeArgs) -> Result<(), Failure> {
    let metric = Metric::parse(&args.metric).map_err(input)?;
    let outputs = [("--out", Some(&args.out)), ("--png", args.png.as_ref())];
    output::one_stdout(&outputs)?;
    let inputs: Vec<(&str, &std::path::Path)> = args
        .parts
        .iter()
        .map(|p| ("the input part", p.as_path()))
        .collect();
    output::distinct(&outputs, &inputs)?;
    for (_, d) in outputs {
        d.map(Destination::check).transpose()?;
    }
    let mut parts = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        parts.push((path.display().to_string(), read_part(path)?));
    }
    let merged = table::merge(&parts).map_err(input)?;
    let mut outputs = output::Outputs::default();
    if let Some(png) = &args.png {
        outputs.write(
            png,
            &png_bytes(&merged.sweep, &merged.cells, metric, args.size)?,
        )?;
    }
    outputs.write(&args.out, &merged.csv)?;
    outputs.commit()?;
    Ok(())
}

/// Longest description line of a part read: its JSON holds the scenario
/// text (at most [`crate::scenario::MAX_SCENARIO_BYTES`]), escaped.
const MAX_PART_DESCRIPTION: u64 = 8 << 20;

/// Longest part read after its description line: a row per cell of the
/// largest sweep, 512 bytes each (a row is at most ~400).
const MAX_PART_ROWS: u64 = 512 * atlas::MAX_CELLS as u64;

/// Reads a part with bounds, so that a file that is no part (`/dev/zero`,
/// a huge unrelated file) is refused after its first line, not read whole.
fn read_part(path: &std::path::Path) -> Result<Vec<u8>, Failure> {
    use std::io::{BufRead, BufReader, Read};
    let name = path.display();
    let cannot = |e: std::io::Error| input(anyhow::anyhow!("cannot read part {name}: {e}"));
    let file = std::fs::File::open(path).map_err(cannot)?;
    let mut reader = BufReader::new(file);
    let mut bytes = Vec::new();
    (&mut reader)
        .take(MAX_PART_DESCRIPTION)
        .read_until(b'\n', &mut bytes)
        .map_err(cannot)?;
    if !bytes.starts_with(table::PART_MARK.as_bytes()) {
        return Err(input(anyhow::anyhow!(
            "part {name}: does not start with `{}` (not a part written by sweep --shard)",
            table::PART_MARK.trim()
        )));
    }
    if bytes.last() != Some(&b'\n') {
        return Err(input(anyhow::anyhow!(
            "part {name}: its description line is longer than {MAX_PART_DESCRIPTION} bytes or has no end"
        )));
    }
    let before = bytes.len();
    reader
        .take(MAX_PART_ROWS + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if (bytes.len() - before) as u64 > MAX_PART_ROWS {
        return Err(input(anyhow::anyhow!(
            "part {name}: more than {MAX_PART_ROWS} bytes of rows, more than a part of the largest sweep ({} cells) holds",
            atlas::MAX_CELLS
        )));
    }
    Ok(bytes)
}
