//! `intertrack sweep` and `intertrack sweep merge`: the parameter atlas.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};

use super::{check_outputs, load_template, parse_size, with_progress_bar, Failure, ScenarioArgs};
use crate::atlas::{self, table, Axis, Cell, Metric, Progress, Shard, Status, Sweep};
use crate::output::{self, Destination};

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
    /// The metric of the heatmap (a CSV column name).
    #[arg(long, value_name = "NAME", default_value = "settling_time")]
    pub(super) metric: String,
    /// PNG size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    pub(super) size: [u32; 2],
    /// Worker threads (default: one per core). Results do not depend on it.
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
    /// The metric of the heatmap.
    #[arg(long, value_name = "NAME", default_value = "settling_time")]
    pub(super) metric: String,
    /// PNG size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    pub(super) size: [u32; 2],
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
        let workers = if threads == 0 {
            rayon::current_num_threads()
        } else {
            threads
        };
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
        let (x, y) = sweep.values(i);
        let at = match y {
            Some(y) => format!(
                "{}={x}, {}={y}",
                sweep.x.key,
                sweep.y.as_ref().map_or("", |a| a.key.as_str())
            ),
            None => format!("{}={x}", sweep.x.key),
        };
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
fn quiet_device_select() {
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
        let bytes = std::fs::read(path)
            .map_err(|e| input(anyhow::anyhow!("cannot read part {}: {e}", path.display())))?;
        parts.push((path.display().to_string(), bytes));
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
