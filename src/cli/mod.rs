//! The command-line front end: `intertrack simulate`, `check`, `render`,
//! `sweep`, `montecarlo`, `compare`, `keys`, `gui`.
//!
//! This is the binary's edge: errors become one line on stderr and an exit
//! code (2 for bad input, 1 for a simulation that could not finish). Each
//! subcommand lives in a file of its own; this file holds the parser, the
//! shared scenario arguments and the exit-code policy.

mod compare;
mod gui;
mod keys;
mod montecarlo;
mod render;
mod simulate;
mod sweep;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::jobs::Progress;
use crate::output::OutputError;
use crate::scenario::{Scenario, ScenarioError, Template, DEFAULT_SCENARIO, PAPER_TOML};
use compare::{run_compare, CompareArgs};
use gui::{run_gui, GuiArgs};
use keys::{run_keys, KeysArgs};
use montecarlo::{run_montecarlo, MonteCarloArgs};
use render::{run_render, RenderArgs};
pub use simulate::report;
use simulate::{run_check, run_simulate, SimulateArgs};
use sweep::{run_sweep, SweepArgs};

/// Trajectory tracking of a wheeled mobile robot by intermittent control.
///
/// A unicycle carries a point N at distance d ahead of its axle centre M; N
/// must track a reference point P. Inside the box Ωρ = {ρ|ẽx| ≤ 1, ρ|ẽy| ≤ 1}
/// of the body-frame error ẽ = P − N the continuous law (3.1) acts; outside,
/// the intermittent law (3.2) applies gains k/Δk on [kT, kT+Δk) and no input
/// for the rest of each period T (He, Han, Wei & Li, MBE 21(3), 2024).
#[derive(Parser, Debug)]
#[command(name = "intertrack", version, about, long_about)]
#[command(after_help = "Examples:\n  \
    intertrack simulate --out paper.csv\n  \
    intertrack simulate --scenario assets/scenarios/sliding.toml --set rho=12 --out -\n  \
    intertrack check --set theta0=2\n  \
    intertrack sweep --set theta0=2 --x period=0.02:0.5:64 --y duty=0.1:0.9:64 --png atlas.png\n  \
    intertrack montecarlo --scenario assets/scenarios/gritsbot.toml --set digital.noise_position=0.005 --runs 1000\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 the simulation could not finish.")]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate a scenario and write the sampled trajectory as CSV.
    ///
    /// Columns: t,x_m,y_m,theta,x_n,y_n,x_p,y_p,e_x,e_y,v,omega,lyapunov,mode
    /// with one row at each t = 0, dt, 2dt, … ≤ t_end; mode is inside, on,
    /// off or sliding; theta is unwrapped. A summary of the metrics and the
    /// theorem check goes to stderr (or to --json FILE).
    Simulate(SimulateArgs),
    /// Print the theorem check (condition (3.3) read two ways) and the metrics.
    Check(CheckArgs),
    /// Render frames offscreen (no display needed): PNG, frame directory, GIF,
    /// APNG, or MP4 through ffmpeg.
    ///
    /// The world view shows the reference path and P, the robot (chassis,
    /// wheels, M→N link), the trails of M, N and P (N's coloured by mode),
    /// the Ωρ box around P turned with the robot, and the predicted path; the
    /// phase view shows the error (ẽx, ẽy) with Ωρ and the inscribed disc.
    Render(RenderArgs),
    /// Map where and how well the law works over one or two parameters (the
    /// atlas): one simulation per cell on every core, a CSV row per cell
    /// (y outer, x inner), and a heatmap against Theorem 1's boundary.
    #[command(long_about = sweep::long_about())]
    Sweep(SweepArgs),
    /// Run a digital controller N times over its measurement noise (run i
    /// is `simulate` with digital.seed = S + i) and write percentile bands
    /// of the true error.
    ///
    /// Columns: t,err_p5,err_p50,err_p95,err_max,inside_fraction: at each
    /// sample time the 5/50/95th percentiles of |ẽ| over the runs (numpy's
    /// linear rule), its maximum, and the fraction of runs in the switching
    /// set. The summary (runs, settled, percentiles of first-entry and
    /// settling times, failures) goes to stderr or --json FILE. Needs a
    /// [digital] section; without noise every run is the same (a note says so).
    Montecarlo(MonteCarloArgs),
    /// Is intermittent control worth it? Run the laws as variants of one
    /// scenario (paper, continuous, intermittent-everywhere, event, sampled,
    /// impulsive) and set their resource against their tracking: a CSV row
    /// per run and a Pareto plot.
    #[command(long_about = compare::long_about())]
    Compare(CompareArgs),
    /// List every scenario key: its short name, kind of value, unit,
    /// default and the rule it must obey (`--markdown`: as a Markdown table,
    /// the text of docs/keys.md).
    Keys(KeysArgs),
    /// Open the interactive tuning app (the default with no subcommand).
    ///
    /// Sliders re-simulate the whole horizon on every change; the theorem
    /// panel, plots and scene follow live. Needs a display; without one use
    /// `intertrack render`.
    Gui(GuiArgs),
}

fn parse_size(s: &str) -> Result<[u32; 2], String> {
    let err = || format!("`{s}`: expected WxH, e.g. 1280x720");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let w: u32 = w.trim().parse().map_err(|_| err())?;
    let h: u32 = h.trim().parse().map_err(|_| err())?;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(format!("`{s}`: width and height must be in 1..=8192"));
    }
    Ok([w, h])
}

#[derive(Args, Debug)]
struct ScenarioArgs {
    /// Scenario file (TOML). Default: assets/scenarios/paper.toml (the
    /// paper's example; a built-in copy is used if the file is not found).
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    #[arg(long = "set", value_name = "KEY=VALUE", help = set_help())]
    sets: Vec<String>,
    /// Horizon in seconds (same as --set t_end=SECONDS).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    t_end: Option<String>,
}

/// The help of `--set`, with every short key (from the scenario's table).
fn set_help() -> String {
    format!(
        "Override a scenario value, e.g. --set rho=12 --set schedule.width=0.05. Short keys: {}; any dotted key works too. `seed` is the scenario's one random source: schedule.seed for a random schedule, digital.seed for a [digital] controller.",
        crate::scenario::short_keys()
    )
}

/// `intertrack check`: the scenario and where the summary goes.
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    intertrack check --set theta0=2\n  \
    intertrack check --scenario assets/scenarios/printed-only.toml --json summary.json\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 the simulation could not finish.")]
struct CheckArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Write the summary as JSON (the same as `simulate --json`) to FILE, or
    /// - for stdout, instead of the text report.
    #[arg(long, value_name = "FILE|-")]
    json: Option<crate::output::Destination>,
}

/// What went wrong, with its exit code.
#[derive(Debug)]
enum Failure {
    Input(anyhow::Error),
    Run(anyhow::Error),
}

impl From<OutputError> for Failure {
    fn from(e: OutputError) -> Self {
        Failure::Input(e.into())
    }
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Input(e.into())
    }
}

/// Runs the CLI with the process arguments; returns the exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return argument_error(&e),
    };
    if !matches!(cli.command, Some(Command::Gui(_)) | None) {
        remove_temporaries_on_signals();
    }
    let result = match cli.command {
        Some(Command::Simulate(args)) => run_simulate(&args),
        Some(Command::Check(args)) => run_check(&args),
        Some(Command::Render(args)) => run_render(&args),
        Some(Command::Gui(args)) => run_gui(&args),
        Some(Command::Sweep(args)) => run_sweep(&args),
        Some(Command::Montecarlo(args)) => run_montecarlo(&args),
        Some(Command::Compare(args)) => run_compare(&args),
        Some(Command::Keys(args)) => run_keys(&args),
        // `intertrack` alone: the app on the paper's example, already playing.
        None => run_gui(&GuiArgs {
            play: true,
            ..GuiArgs::default()
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

/// A command line clap refused: its one-line error and, where clap has one,
/// its tip, then exit 2; `--help` and `--version` print in full, exit 0.
fn argument_error(e: &clap::Error) -> ExitCode {
    if !e.use_stderr() {
        // --help, --version: not an error.
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    eprint!("{}", short_clap_error(&e.render().to_string()));
    ExitCode::from(2)
}

/// clap's rendered error (3 to 7 lines: error, tip, usage, pointer to
/// --help) cut to the error and its first tip, if any, one line each.
fn short_clap_error(rendered: &str) -> String {
    // The error is the first paragraph (a list of missing arguments follows
    // its line, indented): joined into one line.
    let error: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let mut out = if error.is_empty() {
        "error: invalid arguments".to_string()
    } else {
        error.join(" ")
    };
    out.push('\n');
    if let Some(tip) = rendered
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("tip:"))
    {
        out.push_str(&format!("  {tip}\n"));
    }
    out
}

/// On SIGINT (Ctrl-C) or SIGTERM, removes the temporary files and folders
/// of the outputs being written ([`crate::output::live::stop`]), then dies
/// of the signal as it would have without the handler (a shell shows 130
/// or 143): existing files are kept, nothing half-written is left. Dying
/// of the signal, not `exit`, also runs no exit handlers while the GPU
/// driver's threads are still at work (an `exit` there crashed lavapipe).
/// Without the handler (it could not be installed) the default applies:
/// the process dies, temporary files stay.
fn remove_temporaries_on_signals() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            crate::output::live::stop(128 + signal, || {
                let _ = signal_hook::low_level::emulate_default_handler(signal);
            });
        }
    });
}

/// The base scenario as a template: `--scenario`, else the default file,
/// else the built-in copy; with `--set`, `--t-end` and the `extra` keys.
fn load_template(
    args: &ScenarioArgs,
    extra: &[(&str, &Option<String>)],
) -> Result<Template, Failure> {
    let mut sets = args.sets.clone();
    let t_end = [("t_end", &args.t_end)];
    for (key, value) in t_end.iter().chain(extra) {
        if let Some(v) = value {
            sets.push(format!("{key}={v}"));
        }
    }
    let template = match &args.scenario {
        Some(path) => Template::load(path, &sets)?,
        None if Path::new(DEFAULT_SCENARIO).exists() => {
            Template::load(Path::new(DEFAULT_SCENARIO), &sets)?
        }
        None => Template::parse(PAPER_TOML, "<built-in paper.toml>", &sets)?,
    };
    Ok(template)
}

/// The scenario file the arguments read, if any (see [`load_template`]).
fn scenario_file(args: &ScenarioArgs) -> Option<&Path> {
    match &args.scenario {
        Some(path) => Some(path),
        None => Some(Path::new(DEFAULT_SCENARIO)).filter(|p| p.exists()),
    }
}

/// Checks a command's outputs before any work: no two are one file, none
/// is the scenario file, and each can be created
/// ([`crate::output::distinct`], [`crate::output::Destination::check`]).
fn check_outputs(
    outputs: &[(&str, Option<&crate::output::Destination>)],
    scenario: &ScenarioArgs,
) -> Result<(), Failure> {
    let inputs: Vec<(&str, &Path)> = scenario_file(scenario)
        .map(|p| ("the scenario file", p))
        .into_iter()
        .collect();
    crate::output::distinct(outputs, &inputs)?;
    for (_, d) in outputs {
        if let Some(d) = d {
            d.check()?;
        }
    }
    Ok(())
}

/// The validated scenario the arguments name (see [`load_template`]).
fn load(args: &ScenarioArgs, extra: &[(&str, &Option<String>)]) -> Result<Scenario, Failure> {
    Ok(load_template(args, extra)?.into_base())
}

/// Runs `work` on a worker thread while a progress bar on stderr follows
/// `progress` over `n` items (hidden with `quiet` or off a terminal).
fn with_progress_bar<T: Send>(
    progress: &Progress,
    n: usize,
    quiet: bool,
    (what, unit): (&str, &str),
    work: impl FnOnce() -> T + Send,
) -> Result<T, Failure> {
    std::thread::scope(|scope| {
        let worker = scope.spawn(work);
        let bar = crate::progress::progress_bar(n, quiet, what, unit);
        while !worker.is_finished() {
            bar.set_position(progress.done() as u64);
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        bar.finish_and_clear();
        worker.join()
    })
    .map_err(|_| Failure::Run(anyhow::anyhow!("a worker thread panicked ({what})")))
}
