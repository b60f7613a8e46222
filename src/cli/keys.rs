//! `intertrack keys`: every scenario key with its unit, default and rule.

use std::io::Write;

use clap::Args;

use super::Failure;
use crate::scenario::keys;

/// `intertrack keys [--markdown]`
#[derive(Args, Debug)]
#[command(after_help = "Examples:\n  \
    intertrack keys\n  \
    intertrack keys --markdown")]
pub(super) struct KeysArgs {
    /// Print a Markdown table (the text of docs/keys.md) instead of aligned
    /// plain text.
    #[arg(long)]
    markdown: bool,
}

/// Prints the table of keys to stdout.
pub(super) fn run_keys(args: &KeysArgs) -> Result<(), Failure> {
    let text = if args.markdown {
        keys::reference_markdown()
    } else {
        keys::reference_text()
    };
    // A closed pipe (`intertrack keys | head`) is not an error.
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Failure::Run(
            anyhow::Error::new(e).context("writing stdout"),
        )),
        _ => Ok(()),
    }
}
