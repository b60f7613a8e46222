//! `intertrack simulate` and `intertrack check`, and the text report.

use std::time::{Duration, Instant};

use clap::Args;

use super::{check_outputs, load, CheckArgs, Failure, ScenarioArgs};
use crate::output::{self, Destination};
use crate::scenario::Scenario;
use crate::sim::{simulate, simulate_into, Mode, Run, Sample, SampleSink, Short};

#[derive(Args, Debug)]
pub(super) struct SimulateArgs {
    #[command(flatten)]
    pub(super) scenario: ScenarioArgs,
    /// Output sample step in seconds (same as --set sample_dt=SECONDS).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub(super) sample_dt: Option<String>,
    /// Where to write the CSV: a file (written atomically) or - for stdout.
    /// Rows are streamed as they are computed; on stdout a run that fails
    /// midway (exit 1) leaves the rows before the failure.
    #[arg(long, value_name = "FILE|-", default_value = "-")]
    pub(super) out: Destination,
    /// Write the summary as JSON to FILE (or - for stdout, when --out is a
    /// file) instead of text to stderr.
    #[arg(long, value_name = "FILE|-")]
    pub(super) json: Option<Destination>,
    /// Print no summary, and no progress (a run that takes more than a
    /// second shows on stderr how far it has got: a bar on a terminal, a
    /// line every 2 s otherwise).
    #[arg(long, short)]
    pub(super) quiet: bool,
}

fn run_failed(scenario: &Scenario) -> impl FnOnce(crate::sim::SimError) -> Failure + '_ {
    |e| Failure::Run(anyhow::Error::new(e).context(format!("scenario {}", scenario.name)))
}

fn run(scenario: &Scenario) -> Result<Run, Failure> {
    simulate(&scenario.problem, &scenario.options).map_err(run_failed(scenario))
}

pub(super) fn run_simulate(args: &SimulateArgs) -> Result<(), Failure> {
    output::one_stdout(&[("--out", Some(&args.out)), ("--json", args.json.as_ref())])?;
    let scenario = load(&args.scenario, &[("sample_dt", &args.sample_dt)])?;
    let outputs = [("--out", Some(&args.out)), ("--json", args.json.as_ref())];
    check_outputs(&outputs, &args.scenario)?;
    // Rows are formatted on worker threads while the simulation runs and
    // written here in order: memory does not grow with the number of rows.
    let mut out = args.out.create()?;
    // One core simulates; the others format (at least one formatter).
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let formatters = cores.saturating_sub(1).max(1);
    let first_report = (!args.quiet).then(progress_after);
    let t_end = scenario.options.t_end;
    let (run, written) = output::stream_csv(&mut out, formatters, |sink| match first_report {
        Some(after) => {
            let mut sink = Progress::new(sink, t_end, after);
            simulate_into(&scenario.problem, &scenario.options, &mut sink)
        }
        None => simulate_into(&scenario.problem, &scenario.options, sink),
    });
    let run = run.map_err(run_failed(&scenario))?;
    if let Err(e) = written {
        return Err(args.out.io_error(e).into());
    }
    // Both outputs complete before either is renamed into place.
    let mut outputs = output::Outputs::default();
    outputs.add(out)?;
    if let Some(json) = &args.json {
        let mut text = serde_json::to_string_pretty(&output::summary_json(&run, t_end))
            .map_err(|e| Failure::Run(e.into()))?;
        text.push('\n');
        outputs.write(json, text.as_bytes())?;
    }
    outputs.commit()?;
    if args.json.is_none() && !args.quiet {
        eprint!(
            "{}",
            changed_by(report(&scenario, &run), &args.scenario.sets)
        );
    }
    Ok(())
}

/// How long a run goes before its first progress line: 1 s, or
/// `INTERTRACK_PROGRESS_AFTER` seconds.
fn progress_after() -> Duration {
    std::env::var("INTERTRACK_PROGRESS_AFTER")
        .ok()
        .and_then(|s| s.parse::<f64>().ok())
        .and_then(|s| Duration::try_from_secs_f64(s).ok())
        .unwrap_or(Duration::from_secs(1))
}

/// Progress lines after the first one, this far apart.
const REPORT_EVERY: Duration = Duration::from_secs(2);

/// Samples between two looks at the clock (a look costs about as much as
/// a tenth of a row).
const LOOK_EVERY: u32 = 16;

/// A sink that passes the samples on and, once a run has taken longer than
/// `after`, shows on stderr how far it has got: a slow (stiff) run is not a
/// silent one, and the user can stop it. On a terminal that is a progress
/// bar over simulated time, like `sweep`'s and `render`'s; elsewhere (a
/// log, a pipe) a line every [`REPORT_EVERY`].
struct Progress<'a> {
    inner: &'a mut dyn SampleSink,
    t_end: f64,
    start: Instant,
    next_report: Duration,
    count: u32,
    /// Whether stderr is a terminal.
    terminal: bool,
    /// The bar, once shown (terminal only).
    bar: Option<indicatif::ProgressBar>,
}

/// Steps of the bar over [0, t_end].
const BAR_STEPS: u64 = 1000;

/// Updates of the bar, at most this often.
const BAR_EVERY: Duration = Duration::from_millis(100);

impl<'a> Progress<'a> {
    fn new(inner: &'a mut dyn SampleSink, t_end: f64, after: Duration) -> Self {
        use std::io::IsTerminal;
        Progress {
            inner,
            t_end,
            start: Instant::now(),
            next_report: after,
            count: 0,
            terminal: std::io::stderr().is_terminal(),
            bar: None,
        }
    }

    fn look(&mut self, t: f64) {
        let elapsed = self.start.elapsed();
        if elapsed < self.next_report {
            return;
        }
        let secs = elapsed.as_secs_f64();
        // At this pace, the rest of the run takes about this long.
        let more = (t > 0.0).then(|| match (secs * (self.t_end - t) / t).max(0.0) {
            m if m < 1.0 => "under 1 s".to_string(),
            m => format!("about {m:.0} s"),
        });
        if self.terminal {
            self.next_report = elapsed + BAR_EVERY;
            let more = more.map_or_else(String::new, |m| format!(", {m} more"));
            let bar = self.bar.get_or_insert_with(new_bar);
            bar.set_message(format!("t = {t:.3} s of {:.3} s{more}", self.t_end));
            bar.set_position(bar_position(t, self.t_end));
            return;
        }
        self.next_report = elapsed + REPORT_EVERY;
        let pace = more.map_or_else(String::new, |m| format!("; at this pace {m} more"));
        eprintln!(
            "intertrack: simulating: t = {t:.3} s of {:.3} s after {secs:.1} s{pace} (Ctrl-C stops it)",
            self.t_end
        );
    }
}

/// The bar of a slow run: simulated time so far, and an estimate of the
/// rest in its message.
fn new_bar() -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(BAR_STEPS);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} simulating [{bar:40}] {msg} (Ctrl-C stops it)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Where simulated time `t` of `t_end` puts the bar.
fn bar_position(t: f64, t_end: f64) -> u64 {
    if t_end > 0.0 {
        ((t / t_end).clamp(0.0, 1.0) * BAR_STEPS as f64) as u64
    } else {
        BAR_STEPS
    }
}

impl Drop for Progress<'_> {
    /// The bar goes before the summary is printed (or the error reported).
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl SampleSink for Progress<'_> {
    fn accept(&mut self, sample: &Sample) {
        self.inner.accept(sample);
        self.count = self.count.wrapping_add(1);
        if self.count % LOOK_EVERY == 0 {
            self.look(sample.t);
        }
    }
    fn wants_samples(&self) -> bool {
        self.inner.wants_samples()
    }
    fn reserve(&mut self, count: usize) {
        self.inner.reserve(count);
    }
}

pub(super) fn run_check(args: &CheckArgs) -> Result<(), Failure> {
    let scenario = load(&args.scenario, &[])?;
    // (`--json` naming the scenario file would overwrite it.)
    check_outputs(&[("--json", args.json.as_ref())], &args.scenario)?;
    let run = run(&scenario)?;
    match &args.json {
        Some(json) => write_summary_json(json, &run, scenario.options.t_end)?,
        None => print!(
            "{}",
            changed_by(report(&scenario, &run), &args.scenario.sets)
        ),
    }
    Ok(())
}

/// `simulate --json`'s summary of `run` (the same text), written to `json`.
fn write_summary_json(json: &Destination, run: &Run, t_end: f64) -> Result<(), Failure> {
    let mut text = serde_json::to_string_pretty(&output::summary_json(run, t_end))
        .map_err(|e| Failure::Run(e.into()))?;
    text.push('\n');
    json.write_all(text.as_bytes())?;
    Ok(())
}

fn fmt_time(t: Option<f64>) -> String {
    t.map_or_else(|| "never".to_string(), |t| format!("{t:.6} s"))
}

/// The report with its first line (the scenario's name and description)
/// saying which `--set`s changed it: a description such as "θ(0) taken as
/// 0" no longer holds after `--set theta0=2`.
fn changed_by(report: String, sets: &[String]) -> String {
    if sets.is_empty() {
        return report;
    }
    let (first, rest) = report.split_once('\n').unwrap_or((&report, ""));
    format!(
        "{first} (changed by --set {})\n{rest}",
        sets.join(" --set ")
    )
}

/// The human-readable theorem check and metrics.
pub fn report(scenario: &Scenario, run: &Run) -> String {
    use std::fmt::Write as _;
    let th = &run.theorem;
    let m = &run.metrics;
    let p = &scenario.problem;
    let mut s = String::new();
    let holds = |b: bool| if b { "holds" } else { "FAILS" };
    let _ = writeln!(s, "scenario: {} — {}", scenario.name, scenario.description);
    let _ = writeln!(
        s,
        "  d = {}, k1 = {}, k2 = {}, rho = {}, T = {}, widths {}, set = {}, controller = {:?}, reference = {}",
        Short(p.robot.d),
        Short(p.controller.k1),
        Short(p.controller.k2),
        Short(p.controller.rho),
        Short(p.schedule.period()),
        match p.schedule.width_range() {
            _ if p.schedule.is_impulsive() => "Δ → 0 (impulsive)".to_string(),
            (a, b) if a == b => format!("Δ = {}", Short(a)),
            (a, b) => format!(
                "Δ ∈ [{}, {}] ({})",
                Short(a),
                Short(b),
                p.schedule.kind_name()
            ),
        },
        p.controller.set.as_str(),
        p.controller.kind,
        p.reference.kind_name()
    );
    let _ = writeln!(
        s,
        "theorem 1, condition (3.3): v_max = {}, 2ρ·v_max·T = {:.6}",
        Short(th.v_max),
        th.lhs
    );
    let _ = writeln!(
        s,
        "  as printed  2ρv_maxT < max(k1,|d|k2) = {:.6}: {} (margin {:+.6}, σ = {:.6})",
        th.rhs_printed,
        holds(th.printed_holds),
        th.margin_printed,
        th.sigma_printed
    );
    let _ = writeln!(
        s,
        "  proof needs 2ρv_maxT < min(k1,|d|k2) = {:.6}: {} (margin {:+.6}, σ = {:.6})",
        th.rhs_proof,
        holds(th.proof_holds),
        th.margin_proof,
        th.sigma_proof
    );
    for w in &th.warnings {
        let _ = writeln!(s, "  warning: {w}");
    }
    let broken_proof = run.contractions.iter().filter(|c| c.breaks_proof()).count();
    let broken_printed = run
        .contractions
        .iter()
        .filter(|c| c.breaks_printed())
        .count();
    if run.contractions.is_empty() {
        let _ = writeln!(
            s,
            "  contraction: no period was spent wholly outside the set"
        );
    } else {
        let worst = run.contractions.iter().map(|c| c.ratio).fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "  contraction over {} whole periods outside: worst V((k+1)T)/V(kT) = {:.6}; bound e^-σ: proof {:.6} ({} broken), printed {:.6} ({} broken)",
            run.contractions.len(),
            worst,
            (-th.sigma_proof).exp(),
            broken_proof,
            (-th.sigma_printed).exp(),
            broken_printed
        );
        for c in run
            .contractions
            .iter()
            .filter(|c| c.breaks_printed())
            .take(5)
        {
            let _ = writeln!(
                s,
                "    period {} breaks the printed bound: ratio {:.6}",
                c.k, c.ratio
            );
        }
    }
    let _ = writeln!(s, "metrics over {} s:", Short(scenario.options.t_end));
    let _ = writeln!(s, "  first entry into the set: {}", fmt_time(m.first_entry));
    let _ = writeln!(
        s,
        "  settling time (|ẽ| < {} m for good): {}",
        Short(scenario.options.settle_tol),
        fmt_time(m.settling_time)
    );
    let _ = writeln!(
        s,
        "  control active: {:.2} % of the time",
        100.0 * m.active_fraction
    );
    let _ = writeln!(
        s,
        "  effort: ∫(v²+ω²)dt = {:.6}, ∫(|v|+|ω|)dt = {:.6}; peak |v| = {:.6} m/s, peak |ω| = {:.6} rad/s",
        m.effort_l2, m.effort_l1, m.peak_v, m.peak_omega
    );
    if p.actuators.is_some() || p.digital.is_some() {
        let _ = writeln!(
            s,
            "  saturated: {:.4} s ({:.2} % of the time); commanded peak |v| = {:.6} m/s, peak |ω| = {:.6} rad/s",
            m.time_saturated,
            100.0 * m.saturated_fraction,
            m.peak_v_commanded,
            m.peak_omega_commanded
        );
    }
    let times: Vec<String> = Mode::ALL
        .iter()
        .map(|mode| format!("{} {:.4} s", mode, m.time_in_mode[mode.index()]))
        .collect();
    let _ = writeln!(
        s,
        "  mode switches: {}; time {}",
        m.switches,
        times.join(", ")
    );
    let _ = writeln!(
        s,
        "  solver: {} steps ({} rejected), {} evaluations, {} events",
        run.stats.accepted, run.stats.rejected, run.stats.evaluations, run.stats.events
    );
    s
}
