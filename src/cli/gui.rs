//! `intertrack gui`: the tuning app.

use std::path::PathBuf;

use clap::Args;

use super::{load, parse_size, Failure, ScenarioArgs};
use crate::scenario::Scenario;

#[derive(Args, Debug, Default)]
pub(super) struct GuiArgs {
    /// Scenario file (TOML). Default: the last one used, else the paper's example.
    #[arg(long, value_name = "FILE")]
    pub(super) scenario: Option<PathBuf>,
    /// Override a scenario value, e.g. --set rho=12 (as for simulate).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub(super) sets: Vec<String>,
    /// Inner window size in points, e.g. 1280x800.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub(super) size: Option<[u32; 2]>,
    /// Start playing at once.
    #[arg(long)]
    pub(super) play: bool,
    /// Quit after this many seconds (wall clock).
    #[arg(long, value_name = "SECONDS")]
    pub(super) exit_after: Option<f64>,
    /// Save the whole window's last frame to this PNG before quitting
    /// (with --exit-after, or when the window is closed).
    #[arg(long, value_name = "FILE")]
    pub(super) screenshot: Option<PathBuf>,
    /// Do not read or write the remembered settings.
    #[arg(long)]
    pub(super) no_remember: bool,
    /// Open the Atlas panel at start (period × duty around the scenario's values).
    #[arg(long)]
    pub(super) atlas: bool,
    /// Open the Compare window at start (every control-law variant on the scenario).
    #[arg(long)]
    pub(super) compare: bool,
}

pub(super) fn run_gui(args: &GuiArgs) -> Result<(), Failure> {
    if let Some(s) = args.exit_after {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Failure::Input(anyhow::anyhow!(
                "--exit-after {s}: must be a number of seconds ≥ 0"
            )));
        }
    }
    if let Some(path) = &args.screenshot {
        // The app writes the PNG itself when it quits; it has no stdout path.
        if path.as_os_str() == "-" {
            return Err(Failure::Input(anyhow::anyhow!(
                "--screenshot -: the app cannot write its screenshot to standard output; give a .png file"
            )));
        }
        crate::output::Destination::File(path.clone()).check()?;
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
        atlas: args.atlas,
        compare: args.compare,
    };
    crate::ui::run(options).map_err(|e| match e {
        crate::ui::UiError::NoDisplay(_) | crate::ui::UiError::Gpu(_) => {
            Failure::Input(anyhow::Error::new(e))
        }
        _ => Failure::Run(anyhow::Error::new(e)),
    })
}
