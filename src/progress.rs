//! Progress bars on the terminal (indicatif) for the command line and
//! headless rendering. Kept out of the core crate, which links no terminal
//! code.

/// A progress bar on stderr for `n` items of work (`what`, e.g. "sweeping";
/// `unit`, e.g. "cells"), or a hidden one with `quiet`, for fewer than two
/// items, or when stderr is not a terminal.
pub fn progress_bar(n: usize, quiet: bool, what: &str, unit: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if quiet || n < 2 || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(&format!(
        "{{spinner}} {what} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{per_sec}}, eta {{eta}}"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}
