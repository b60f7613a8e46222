//! `intertrack compare`: is intermittent control worth it? The laws as
//! variants of one scenario, their resource against their tracking.

use std::io::Write;
use std::time::Instant;

use clap::Args;

use super::{check_outputs, load_template, parse_size, with_progress_bar, Failure, ScenarioArgs};
use crate::atlas::{Metric, Progress, Status};
use crate::compare::{
    self, Builtin, CompareError, Plan, Row, SampleSource, Time, Variant, VariantSweep,
};
use crate::output::{self, Destination};
use crate::scenario::Template;
use crate::sim::Short;

/// `intertrack compare …`
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    intertrack compare --set theta0=2 --png pareto.png\n  \
    intertrack compare --set theta0=2 --variant paper --variant sampled:digital.sample_period=0.033 --out -\n  \
    intertrack compare --set theta0=2 --sweep-variant paper:duty=0.05:0.95:64 --out compare.csv --png pareto.png\n  \
    intertrack compare --set theta0=2 --continuous-time --x-metric active_fraction --y-metric effort_l2\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 a run could not finish.")]
pub(super) struct CompareArgs {
    #[command(flatten)]
    pub(super) scenario: ScenarioArgs,
    /// A variant to run: NAME[:K=V,...], NAME one of paper, continuous,
    /// intermittent-everywhere, event, sampled, impulsive; K=V overrides for
    /// this variant only. Repeatable; default: all six.
    #[arg(long = "variant", value_name = "NAME[:K=V,...]")]
    pub(super) variants: Vec<String>,
    /// Trace a variant along a key as a curve: NAME[:K=V,...]:KEY=LO:HI:N
    /// (duty for the intermittent laws, digital.trigger_sigma for event,
    /// digital.sample_period for sampled). Repeatable.
    #[arg(long = "sweep-variant", value_name = "NAME:KEY=LO:HI:N")]
    pub(super) sweeps: Vec<String>,
    /// Compare the ideal continuous-time laws: the scenario's [digital] is
    /// removed (event and sampled keep a digital controller of their own).
    #[arg(long)]
    pub(super) continuous_time: bool,
    /// Write the CSV (one row per run) to a file (atomically) or - for stdout.
    #[arg(long, value_name = "FILE.csv|-")]
    pub(super) out: Option<Destination>,
    /// Draw the Pareto plot (resource against tracking) to this PNG (our
    /// renderer, offscreen); - for stdout.
    #[arg(long, value_name = "FILE.png|-")]
    pub(super) png: Option<Destination>,
    /// The resource, the plot's x: a numeric CSV column (default
    /// update_rate; active_fraction with --continuous-time).
    #[arg(long, value_name = "METRIC")]
    pub(super) x_metric: Option<String>,
    /// The tracking, the plot's y: a numeric CSV column (default iae).
    #[arg(long, value_name = "METRIC")]
    pub(super) y_metric: Option<String>,
    /// PNG size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1000x800", value_parser = parse_size)]
    pub(super) size: [u32; 2],
    /// Worker threads (default: one per core), capped at the number of runs
    /// and of cores. Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub(super) threads: Option<usize>,
    /// No progress bar and no summary.
    #[arg(long, short)]
    pub(super) quiet: bool,
}

/// The long help of `intertrack compare`, with the CSV header.
pub(super) fn long_about() -> String {
    format!(
        "Run the laws as variants of one scenario and set their resource against their tracking: a CSV row per run, a summary, and a Pareto plot.\n\n\
         So that the resource means the same for every variant, each runs on a digital controller at the scenario's digital.sample_period (1 ms where it has none); --continuous-time compares the ideal laws instead. Variants: {}.\n\n\
         Columns: {}",
        Builtin::names(),
        compare::header()
    )
}

fn input(e: impl Into<anyhow::Error>) -> Failure {
    Failure::Input(e.into())
}

fn compare_failure(e: CompareError) -> Failure {
    match e {
        CompareError::Atlas(_) => Failure::Run(e.into()),
        _ => Failure::Input(e.into()),
    }
}

/// (label, why) of a variant left out.
type LeftOut = (String, String);

/// The variants that can be made on `base`, and (label, why) for those
/// that cannot; an error when none can (the first one's), or when one
/// fails for another reason than its own scenario.
fn makeable(
    base: &Template,
    variants: Vec<Variant>,
    time: Time,
) -> Result<(Vec<Variant>, Vec<LeftOut>), Failure> {
    let (kept, errors) = compare::makeable(base, variants, time);
    let mut left_out = Vec::new();
    let mut first = None;
    for (_, e) in errors {
        match e {
            CompareError::Variant { variant, reason } => {
                left_out.push((variant.clone(), reason.to_string()));
                first.get_or_insert(CompareError::Variant { variant, reason });
            }
            e => return Err(compare_failure(e)),
        }
    }
    match (kept.is_empty(), first) {
        (true, Some(e)) => Err(compare_failure(e)),
        _ => Ok((kept, left_out)),
    }
}

/// `--x-metric` / `--y-metric`: the given name or the default, parsed by
/// the atlas's [`Metric`].
fn metric(flag: &str, given: Option<&str>, default: &str) -> Result<Metric, Failure> {
    let name = given.unwrap_or(default);
    Metric::parse(name).map_err(|e| {
        let rule = match e {
            crate::atlas::AtlasError::BadArgument { rule, .. } => rule,
            other => other.to_string(),
        };
        let default = if given.is_none() {
            " (the default)"
        } else {
            ""
        };
        input(anyhow::anyhow!("{flag} {name}{default}: {rule}"))
    })
}

pub(super) fn run_compare(args: &CompareArgs) -> Result<(), Failure> {
    if args.png.is_some() {
        super::sweep::quiet_device_select();
    }
    // Every argument is checked before any run.
    let time = if args.continuous_time {
        Time::Continuous
    } else {
        Time::Digital
    };
    let x_default = match time {
        Time::Digital => "update_rate",
        Time::Continuous => "active_fraction",
    };
    let x_metric = metric("--x-metric", args.x_metric.as_deref(), x_default)?;
    let y_metric = metric("--y-metric", args.y_metric.as_deref(), "iae")?;
    let variants: Vec<Variant> = if args.variants.is_empty() {
        Builtin::ALL.into_iter().map(Variant::of).collect()
    } else {
        args.variants
            .iter()
            .map(|v| Variant::parse(v))
            .collect::<Result<_, _>>()
            .map_err(compare_failure)?
    };
    let sweeps: Vec<VariantSweep> = args
        .sweeps
        .iter()
        .map(|s| VariantSweep::parse(s))
        .collect::<Result<_, _>>()
        .map_err(compare_failure)?;
    if args.threads == Some(0) {
        return Err(input(anyhow::anyhow!(
            "--threads 0: must be ≥ 1 (leave it out for one per core)"
        )));
    }
    let outputs = [("--out", args.out.as_ref()), ("--png", args.png.as_ref())];
    output::one_stdout(&outputs)?;
    check_outputs(&outputs, &args.scenario)?;
    let base = load_template(&args.scenario, &[])?;
    // The default six: a law this scenario rules out (the impulsive one
    // under actuator limits, say) is left out with a warning; a variant the
    // user names must be made.
    let variants = if args.variants.is_empty() {
        let (kept, left_out) = makeable(&base, variants, time)?;
        for (label, reason) in &left_out {
            eprintln!("warning: variant `{label}` left out: {reason}");
        }
        kept
    } else {
        variants
    };
    let plan = Plan::new(&base, variants, sweeps, time).map_err(compare_failure)?;

    let threads = args.threads.unwrap_or(0);
    let started = Instant::now();
    let progress = Progress::new();
    let rows = with_progress_bar(
        &progress,
        plan.run_count(),
        args.quiet,
        ("comparing", "runs"),
        || compare::run(&plan, threads, &progress),
    )?;
    let rows = match rows {
        Ok(Some(rows)) => rows,
        Ok(None) => {
            return Err(Failure::Run(anyhow::anyhow!(
                "the comparison was cancelled"
            )))
        }
        Err(e) => return Err(compare_failure(e)),
    };
    let elapsed = started.elapsed().as_secs_f64();
    report_reasons(&rows);

    // Every output complete before any is renamed into place.
    let mut staged = output::Outputs::default();
    if let Some(png) = &args.png {
        let bytes = png_bytes(&plan, &rows, x_metric, y_metric, args.size)?;
        staged.write(png, &bytes)?;
    }
    if let Some(o) = &args.out {
        staged.write(o, &compare::csv(&plan, &rows))?;
    }
    staged.commit()?;
    if !args.quiet {
        let text = summary(&plan, &rows, x_metric, y_metric, elapsed, threads);
        // The summary goes to stdout unless an output does.
        if outputs
            .iter()
            .any(|(_, d)| d.is_some_and(Destination::is_stdout))
        {
            eprint!("{text}");
        } else {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
        }
    }
    Ok(())
}

/// Each failed or invalid run, once per distinct reason, to stderr.
fn report_reasons(rows: &[Row]) {
    let mut seen: Vec<(&str, Status, &str, usize)> = Vec::new();
    for r in rows {
        let Some(reason) = &r.cell.reason else {
            continue;
        };
        match seen
            .iter_mut()
            .find(|(v, s, why, _)| *v == r.variant && *s == r.cell.status && *why == reason)
        {
            Some(entry) => entry.3 += 1,
            None => seen.push((&r.variant, r.cell.status, reason, 1)),
        }
    }
    for (variant, status, reason, n) in seen {
        eprintln!("warning: variant `{variant}`: {n} run(s) {status}: {reason}");
    }
}

/// The metric's value in a row, as text (`—` where undefined).
fn value_text(m: Metric, r: &Row) -> String {
    r.cell
        .summary
        .as_ref()
        .and_then(|s| m.value(s))
        .map_or("—".to_string(), six_digits)
}

/// `v` to six significant digits, for reading (the CSV has every digit).
fn six_digits(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor();
    if (-4.0..6.0).contains(&magnitude) {
        let decimals = (5.0 - magnitude).max(0.0) as usize;
        let text = format!("{v:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    } else {
        format!("{v:.5e}")
    }
}

/// The summary: the comparison's Ts, the variants, one line per run with
/// the two plotted metrics.
fn summary(
    plan: &Plan,
    rows: &[Row],
    x: Metric,
    y: Metric,
    elapsed: f64,
    threads: usize,
) -> String {
    let mut s = String::new();
    let ts = Short(plan.sample_period());
    match (plan.time(), plan.sample_source()) {
        (Time::Digital, SampleSource::Scenario) => s.push_str(&format!(
            "digital comparison: every variant on a digital controller at the scenario's Ts = {ts} s (sampled: {} s)\n",
            Short(compare::SAMPLED_FACTOR * plan.sample_period())
        )),
        (Time::Digital, SampleSource::Default) => s.push_str(&format!(
            "digital comparison: every variant on a digital controller at Ts = {ts} s (the scenario has no [digital]; sampled: {} s)\n",
            Short(compare::SAMPLED_FACTOR * plan.sample_period())
        )),
        (Time::Continuous, _) => s.push_str(&format!(
            "continuous-time comparison: the ideal laws{}; event and sampled on their own digital controller at {ts} s and {} s\n",
            if plan.dropped_digital() {
                " (the scenario's [digital] is left out)"
            } else {
                ""
            },
            Short(compare::SAMPLED_FACTOR * plan.sample_period())
        )),
    }
    let names: Vec<String> = plan
        .entries
        .iter()
        .map(|e| match &e.spec {
            Some(spec) => format!("{spec} ({} points)", e.runs()),
            None => e.variant.label.clone(),
        })
        .collect();
    s.push_str(&format!("variants: {}\n", names.join(", ")));
    let width = rows
        .iter()
        .map(|r| point_label(r).chars().count())
        .max()
        .unwrap_or(0)
        .max(7);
    s.push_str(&format!(
        "{:<width$}  {:<8}  {:>14}  {:>14}\n",
        "variant",
        "status",
        x.name(),
        y.name()
    ));
    for r in rows {
        s.push_str(&format!(
            "{:<width$}  {:<8}  {:>14}  {:>14}\n",
            point_label(r),
            r.cell.status.as_str(),
            value_text(x, r),
            value_text(y, r)
        ));
    }
    let workers = crate::jobs::workers(threads, rows.len());
    s.push_str(&format!(
        "{} runs in {:.3} s ({} thread{})\n",
        rows.len(),
        elapsed,
        workers,
        if workers == 1 { "" } else { "s" }
    ));
    s
}

/// A row's name in the summary: the variant, and its swept value.
fn point_label(r: &Row) -> String {
    match &r.point {
        Some((key, v)) => format!("{} {key}={}", r.variant, six_digits(*v)),
        None => r.variant.clone(),
    }
}

/// The Pareto plot, encoded as PNG.
fn png_bytes(
    plan: &Plan,
    rows: &[Row],
    x: Metric,
    y: Metric,
    size: [u32; 2],
) -> Result<Vec<u8>, Failure> {
    let image = crate::headless::compare::pareto_image(plan, rows, x, y, size).map_err(|e| {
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
