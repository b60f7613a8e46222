//! `intertrack simulate` and `intertrack check`, and the text report.

use clap::Args;

use super::{load, Failure, ScenarioArgs};
use crate::output::{self, Destination};
use crate::scenario::Scenario;
use crate::sim::{simulate, simulate_into, Mode, Run};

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
    /// Print no summary.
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
    args.out.check()?;
    if let Some(json) = &args.json {
        json.check()?;
    }
    // Rows are formatted on worker threads while the simulation runs and
    // written here in order: memory does not grow with the number of rows.
    let mut out = args.out.create()?;
    // One core simulates; the others format (at least one formatter).
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let formatters = cores.saturating_sub(1).max(1);
    let (run, written) = output::stream_csv(&mut out, formatters, |sink| {
        simulate_into(&scenario.problem, &scenario.options, sink)
    });
    let run = run.map_err(run_failed(&scenario))?;
    if let Err(e) = written {
        return Err(args.out.io_error(e).into());
    }
    out.commit()?;
    if let Some(json) = &args.json {
        let mut text = serde_json::to_string_pretty(&output::summary_json(&run))
            .map_err(|e| Failure::Run(e.into()))?;
        text.push('\n');
        json.write_all(text.as_bytes())?;
    } else if !args.quiet {
        eprint!("{}", report(&scenario, &run));
    }
    Ok(())
}

pub(super) fn run_check(args: &ScenarioArgs) -> Result<(), Failure> {
    let scenario = load(args, &[])?;
    let run = run(&scenario)?;
    print!("{}", report(&scenario, &run));
    Ok(())
}

fn fmt_time(t: Option<f64>) -> String {
    t.map_or_else(|| "never".to_string(), |t| format!("{t:.6} s"))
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
        p.robot.d,
        p.controller.k1,
        p.controller.k2,
        p.controller.rho,
        p.schedule.period(),
        match p.schedule.width_range() {
            (a, b) if a == b => format!("Δ = {a}"),
            (a, b) => format!("Δ ∈ [{a}, {b}] ({})", p.schedule.kind_name()),
        },
        p.controller.set.as_str(),
        p.controller.kind,
        p.reference.kind_name()
    );
    let _ = writeln!(
        s,
        "theorem 1, condition (3.3): v_max = {}, 2ρ·v_max·T = {:.6}",
        th.v_max, th.lhs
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
    let _ = writeln!(s, "metrics over {} s:", scenario.options.t_end);
    let _ = writeln!(s, "  first entry into the set: {}", fmt_time(m.first_entry));
    let _ = writeln!(
        s,
        "  settling time (|ẽ| < {} m for good): {}",
        scenario.options.settle_tol,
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
