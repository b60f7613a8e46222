//! The command-line front end: `intertrack simulate`, `intertrack check`.
//!
//! This is the binary's edge: errors become one line on stderr and an exit
//! code (2 for bad input, 1 for a simulation that could not finish).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use crate::output;
use crate::scenario::{Scenario, ScenarioError, DEFAULT_SCENARIO, PAPER_TOML};
use crate::sim::{simulate, Mode, Run};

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
    intertrack check --set theta0=2\n\n\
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
    Check(ScenarioArgs),
    /// Render frames offscreen (no display needed): PNG, frame directory, GIF,
    /// APNG, or MP4 through ffmpeg.
    ///
    /// The world view shows the reference path and P, the robot (chassis,
    /// wheels, M→N link), the trails of M, N and P (N's coloured by mode),
    /// the Ωρ box around P turned with the robot, and the predicted path; the
    /// phase view shows the error (ẽx, ẽy) with Ωρ and the inscribed disc.
    Render(RenderArgs),
    /// Open the interactive tuning app (the default with no subcommand).
    ///
    /// Sliders re-simulate the whole horizon on every change; the theorem
    /// panel, plots and scene follow live. Needs a display; without one use
    /// `intertrack render`.
    Gui(GuiArgs),
}

#[derive(Args, Debug, Default)]
struct GuiArgs {
    /// Scenario file (TOML). Default: the last one used, else the paper's example.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override a scenario value, e.g. --set rho=12 (as for simulate).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Inner window size in points, e.g. 1280x800.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    size: Option<[u32; 2]>,
    /// Start playing at once.
    #[arg(long)]
    play: bool,
    /// Quit after this many seconds (wall clock).
    #[arg(long, value_name = "SECONDS")]
    exit_after: Option<f64>,
    /// Save the whole window's last frame to this PNG before quitting
    /// (with --exit-after, or when the window is closed).
    #[arg(long, value_name = "FILE")]
    screenshot: Option<PathBuf>,
    /// Do not read or write the remembered settings.
    #[arg(long)]
    no_remember: bool,
}

#[derive(Args, Debug)]
struct RenderArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// One frame at this time (s). Default: t_end, when no sequence is asked for.
    #[arg(long, value_name = "T", allow_negative_numbers = true, conflicts_with_all = ["from", "to", "fps"])]
    time: Option<f64>,
    /// First frame of a sequence (s). Default 0.
    #[arg(long, value_name = "T0", allow_negative_numbers = true)]
    from: Option<f64>,
    /// Last frame of a sequence (s). Default t_end.
    #[arg(long, value_name = "T1", allow_negative_numbers = true)]
    to: Option<f64>,
    /// Frames per simulated second of a sequence. Default 30.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    fps: Option<f64>,
    /// Image size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = parse_size)]
    size: [u32; 2],
    /// Which view(s).
    #[arg(long, value_enum, default_value_t = ViewArg::Both)]
    view: ViewArg,
    /// Text and furniture over the scene: none; hud = grid, ticks, scale bar,
    /// time and mode; full = also the legend.
    #[arg(long, value_enum, default_value_t = OverlayArg::Full)]
    overlay: OverlayArg,
    /// Colour theme.
    #[arg(long, value_enum, default_value_t = ThemeArg::Light)]
    theme: ThemeArg,
    /// a.png (one frame), a directory (frame_00000.png, …), a.gif, a.apng or a.mp4.
    #[arg(long, value_name = "PATH", default_value = "frame.png")]
    out: PathBuf,
    /// Multisampling: auto (4 on a GPU, 1 on a software rasterizer such as
    /// lavapipe, where 4 triples the frame time), 1 or 4. Lines and the
    /// edges of filled shapes are anti-aliased without it.
    #[arg(long, value_name = "auto|1|4", default_value = "auto", value_parser = parse_msaa)]
    msaa: u32,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ViewArg {
    World,
    Phase,
    Both,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum OverlayArg {
    None,
    Hud,
    Full,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ThemeArg {
    Light,
    Dark,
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
    /// Override a scenario value, e.g. --set rho=12 --set schedule.width=0.05.
    /// Short keys: k1 k2 rho set controller period width schedule seed d x0
    /// y0 theta0 reference t_end sample_dt; any dotted key works too.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Horizon in seconds (same as --set t_end=SECONDS).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    t_end: Option<String>,
}

#[derive(Args, Debug)]
struct SimulateArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Output sample step in seconds (same as --set sample_dt=SECONDS).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    sample_dt: Option<String>,
    /// Where to write the CSV: a file (written atomically) or - for stdout.
    #[arg(long, value_name = "FILE|-", default_value = "-")]
    out: String,
    /// Write the summary as JSON to FILE instead of text to stderr.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Print no summary.
    #[arg(long, short)]
    quiet: bool,
}

/// What went wrong, with its exit code.
#[derive(Debug)]
enum Failure {
    Input(anyhow::Error),
    Run(anyhow::Error),
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure::Input(e.into())
    }
}

/// Runs the CLI with the process arguments; returns the exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Simulate(args)) => run_simulate(&args),
        Some(Command::Check(args)) => run_check(&args),
        Some(Command::Render(args)) => run_render(&args),
        Some(Command::Gui(args)) => run_gui(&args),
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

fn load(args: &ScenarioArgs, extra: &[(&str, &Option<String>)]) -> Result<Scenario, Failure> {
    let mut sets = args.sets.clone();
    let t_end = [("t_end", &args.t_end)];
    for (key, value) in t_end.iter().chain(extra) {
        if let Some(v) = value {
            sets.push(format!("{key}={v}"));
        }
    }
    let scenario = match &args.scenario {
        Some(path) => Scenario::load(path, &sets)?,
        None if Path::new(DEFAULT_SCENARIO).exists() => {
            Scenario::load(Path::new(DEFAULT_SCENARIO), &sets)?
        }
        None => Scenario::from_toml_str(PAPER_TOML, "<built-in paper.toml>", &sets)?,
    };
    Ok(scenario)
}

fn run_gui(args: &GuiArgs) -> Result<(), Failure> {
    if let Some(s) = args.exit_after {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Failure::Input(anyhow::anyhow!(
                "--exit-after {s}: must be a number of seconds ≥ 0"
            )));
        }
    }
    if let Some(path) = &args.screenshot {
        check_writable(path)?;
    }
    let scenario = match (&args.scenario, args.sets.is_empty()) {
        (Some(path), _) => Some(Scenario::load(path, &args.sets)?),
        (None, false) => Some(load(
            &ScenarioArgs {
                scenario: None,
                sets: args.sets.clone(),
                t_end: None,
            },
            &[],
        )?),
        (None, true) => None,
    };
    let options = crate::ui::GuiOptions {
        scenario,
        scenario_path: args.scenario.clone(),
        size: args.size,
        play: args.play,
        exit_after: args.exit_after,
        screenshot: args.screenshot.clone(),
        settings_path: if args.no_remember {
            None
        } else {
            crate::ui::settings::Settings::default_path()
        },
    };
    crate::ui::run(options).map_err(|e| match e {
        crate::ui::UiError::NoDisplay(_) | crate::ui::UiError::Gpu(_) => {
            Failure::Input(anyhow::Error::new(e))
        }
        _ => Failure::Run(anyhow::Error::new(e)),
    })
}

fn run(scenario: &Scenario) -> Result<Run, Failure> {
    simulate(&scenario.problem, &scenario.options).map_err(|e| {
        Failure::Run(anyhow::Error::new(e).context(format!("scenario {}", scenario.name)))
    })
}

fn run_simulate(args: &SimulateArgs) -> Result<(), Failure> {
    let scenario = load(&args.scenario, &[("sample_dt", &args.sample_dt)])?;
    if args.out != "-" {
        check_writable(Path::new(&args.out))?;
    }
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    let run = run(&scenario)?;
    let csv = output::csv(&run);
    if args.out == "-" {
        let mut stdout = std::io::stdout().lock();
        if let Err(e) = stdout.write_all(&csv).and_then(|()| stdout.flush()) {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                return Err(Failure::Input(anyhow::anyhow!(
                    "cannot write to stdout: {e}"
                )));
            }
        }
    } else {
        output::write_atomic(Path::new(&args.out), &csv).map_err(|e| Failure::Input(e.into()))?;
    }
    if let Some(json) = &args.json {
        let text = serde_json::to_string_pretty(&output::summary_json(&run))
            .map_err(|e| Failure::Run(e.into()))?;
        output::write_atomic(json, text.as_bytes()).map_err(|e| Failure::Input(e.into()))?;
    } else if !args.quiet {
        eprint!("{}", report(&scenario, &run));
    }
    Ok(())
}

fn run_check(args: &ScenarioArgs) -> Result<(), Failure> {
    let scenario = load(args, &[])?;
    let run = run(&scenario)?;
    print!("{}", report(&scenario, &run));
    Ok(())
}

/// `--msaa auto|1|4`; auto is 0 (the adapter's default, see `RenderJob::msaa`).
fn parse_msaa(value: &str) -> Result<u32, String> {
    match value {
        "auto" => Ok(0),
        "1" => Ok(1),
        "4" => Ok(4),
        other => Err(format!("{other:?}: must be auto, 1 or 4")),
    }
}

fn run_render(args: &RenderArgs) -> Result<(), Failure> {
    use crate::headless::{self, FrameTimes, Overlay, RenderJob};
    use crate::render::ViewLayout;
    // Mesa's implicit Vulkan "device select" layer probes Wayland/X11 for a
    // default GPU and, on a machine with no display, prints "error:
    // XDG_RUNTIME_DIR is invalid…". Offscreen rendering picks its own adapter,
    // so switch the layer off (still single-threaded here; the user's own
    // setting wins).
    if std::env::var_os("NODEVICE_SELECT").is_none()
        && std::env::var_os("WAYLAND_DISPLAY").is_none()
        && std::env::var_os("DISPLAY").is_none()
    {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
    let scenario = load(&args.scenario, &[])?;
    let sequence = args.from.is_some() || args.to.is_some() || args.fps.is_some();
    let times = if sequence {
        FrameTimes::Range {
            from: args.from.unwrap_or(0.0),
            to: args.to.unwrap_or(scenario.options.t_end),
            fps: args.fps.unwrap_or(30.0),
        }
    } else {
        FrameTimes::At(args.time.unwrap_or(scenario.options.t_end))
    };
    let job = RenderJob {
        times,
        size: args.size,
        view: match args.view {
            ViewArg::World => ViewLayout::World,
            ViewArg::Phase => ViewLayout::Phase,
            ViewArg::Both => ViewLayout::Both,
        },
        overlay: match args.overlay {
            OverlayArg::None => Overlay::None,
            OverlayArg::Hud => Overlay::Hud,
            OverlayArg::Full => Overlay::Full,
        },
        dark: matches!(args.theme, ThemeArg::Dark),
        out: args.out.clone(),
        quiet: args.quiet,
        msaa: args.msaa,
    };
    match headless::render(&scenario, &job) {
        Ok(report) => {
            if !args.quiet {
                eprintln!(
                    "wrote {} frame{} to {} ({}, MSAA {}x)",
                    report.frames,
                    if report.frames == 1 { "" } else { "s" },
                    report.out.display(),
                    report.adapter,
                    report.msaa
                );
            }
            Ok(())
        }
        Err(e) if e.is_user_error() => Err(Failure::Input(e.into())),
        Err(e) => Err(Failure::Run(e.into())),
    }
}

/// Fails early, before simulating, when the destination's directory is missing.
fn check_writable(path: &Path) -> Result<(), Failure> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Failure::Input(anyhow::anyhow!(
            "cannot write {}: directory {} does not exist",
            path.display(),
            dir.display()
        )));
    }
    if path.is_dir() {
        return Err(Failure::Input(anyhow::anyhow!(
            "cannot write {}: it is a directory",
            path.display()
        )));
    }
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
