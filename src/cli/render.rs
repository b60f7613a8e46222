//! `intertrack render`: frames offscreen.

use clap::Args;

use super::{load, parse_size, Failure, ScenarioArgs};
use crate::output::Destination;

#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    intertrack render --out frame.png\n  \
    intertrack render --scenario assets/scenarios/sliding.toml --time 1.5 --view phase --out phase.png\n  \
    intertrack render --scenario assets/scenarios/intermittent.toml --from 0 --to 5 --fps 20 --out run.gif\n  \
    intertrack render --from 0 --to 2 --out frames/\n\n\
    Exit codes: 0 success, 2 bad input (nothing written), 1 the simulation or the rendering could not finish.")]
pub(super) struct RenderArgs {
    #[command(flatten)]
    pub(super) scenario: ScenarioArgs,
    /// One frame at this time (s). Default: t_end, when no sequence is asked for.
    #[arg(long, value_name = "T", allow_negative_numbers = true, conflicts_with_all = ["from", "to", "fps"])]
    pub(super) time: Option<f64>,
    /// First frame of a sequence (s). Default 0.
    #[arg(long, value_name = "T0", allow_negative_numbers = true)]
    pub(super) from: Option<f64>,
    /// Last frame of a sequence (s). Default t_end.
    #[arg(long, value_name = "T1", allow_negative_numbers = true)]
    pub(super) to: Option<f64>,
    /// Frames per simulated second of a sequence. Default 30.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub(super) fps: Option<f64>,
    /// Image size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1280x720", value_parser = parse_size)]
    pub(super) size: [u32; 2],
    /// Which view(s).
    #[arg(long, value_enum, default_value_t = ViewArg::Both)]
    pub(super) view: ViewArg,
    /// Text and furniture over the scene: none; hud = grid, ticks, scale bar,
    /// time and mode; full = also the legend.
    #[arg(long, value_enum, default_value_t = OverlayArg::Full)]
    pub(super) overlay: OverlayArg,
    /// Colour theme.
    #[arg(long, value_enum, default_value_t = ThemeArg::Light)]
    pub(super) theme: ThemeArg,
    /// a.png (one frame), a directory (frame_00000.png, …), a.gif, a.apng or
    /// a.mp4; - writes one frame as PNG to standard output.
    #[arg(long, value_name = "PATH|-", default_value = "frame.png")]
    pub(super) out: Destination,
    /// Multisampling: auto (4 on a GPU, 1 on a software rasterizer such as
    /// lavapipe, where 4 triples the frame time), 1 or 4. Lines and the
    /// edges of filled shapes are anti-aliased without it.
    #[arg(long, value_name = "auto|1|4", default_value = "auto", value_parser = parse_msaa)]
    pub(super) msaa: u32,
    /// No progress bar.
    #[arg(long, short)]
    pub(super) quiet: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub(super) enum ViewArg {
    World,
    Phase,
    Both,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub(super) enum OverlayArg {
    None,
    Hud,
    Full,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub(super) enum ThemeArg {
    Light,
    Dark,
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

pub(super) fn run_render(args: &RenderArgs) -> Result<(), Failure> {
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
        out: args
            .out
            .path()
            .map_or_else(|| "-".into(), |p| p.to_path_buf()),
        quiet: args.quiet,
        msaa: args.msaa,
    };
    if args.out.is_stdout() {
        return png_to_stdout(&scenario, &job).map_err(headless_failure);
    }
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
        Err(e) => Err(headless_failure(e)),
    }
}

fn headless_failure(e: crate::headless::HeadlessError) -> Failure {
    if e.is_user_error() {
        Failure::Input(e.into())
    } else {
        Failure::Run(e.into())
    }
}

/// `--out -`: one frame, encoded as PNG to standard output (a sequence has
/// no single-stream format here: use a file).
fn png_to_stdout(
    scenario: &crate::scenario::Scenario,
    job: &crate::headless::RenderJob,
) -> Result<(), crate::headless::HeadlessError> {
    use crate::headless::{frame_times, HeadlessError, SceneFrames};
    let times = frame_times(job.times, scenario.options.t_end)?;
    let &[t] = times.as_slice() else {
        return Err(HeadlessError::BadRequest(format!(
            "--out -: standard output takes one PNG frame; for {} frames use a directory, .gif, .apng or .mp4",
            times.len()
        )));
    };
    let mut frames = SceneFrames::new(scenario, scenario.options.sample_dt, job)?;
    let image = frames.image_at(t)?;
    let mut png = Vec::new();
    crate::render::encode::encode_png(&mut png, &image)?;
    Destination::Stdout
        .write_all(&png)
        .map_err(|e| HeadlessError::Io {
            path: "standard output".to_string(),
            source: std::io::Error::other(e),
        })
}
