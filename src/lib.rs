//! # intertrack
//!
//! Trajectory tracking of a wheeled mobile robot by intermittent control
//! (He, Han, Wei & Li, *MBE* 21(3), 2024), as an exact hybrid simulator with
//! a GPU renderer.
//!
//! The simulation core is the crate `intertrack-core` (no GPU, window or
//! terminal code), re-exported here so that `intertrack::sim::…` reads the
//! same; this crate adds the renderer, the app and the command line.
//!
//! Layers; each depends only on the ones it names:
//! - [`sim`], [`scenario`], [`output`], [`jobs`], [`atlas`], [`montecarlo`]:
//!   the core (`intertrack-core`);
//! - [`progress`]: progress bars on the terminal;
//! - [`render`]: the wgpu renderer; knows nothing of the simulation;
//! - [`headless`]: offscreen frames, sequences and animations (sim, render);
//! - [`ui`]: the interactive tuning app (sim, scenario, render, headless);
//! - [`cli`]: the command-line front end (all of the above).

pub use intertrack_core::{atlas, compare, jobs, montecarlo, output, scenario, sim};

pub mod cli;
pub mod headless;
pub mod progress;
pub mod render;
pub mod ui;

#[cfg(test)]
mod docs {
    /// The top-level documents are read by newcomers first: no merge debris.
    #[test]
    fn readme_and_architecture_have_no_conflict_markers() {
        for (name, text) in [
            ("README.md", include_str!("../README.md")),
            ("ARCHITECTURE.md", include_str!("../ARCHITECTURE.md")),
        ] {
            for (n, line) in text.lines().enumerate() {
                // (A bare `=======` line, not a Markdown heading underline.)
                let marker = line.starts_with("<<<<<<< ")
                    || line.starts_with(">>>>>>> ")
                    || line == "=======";
                assert!(!marker, "{name}:{}: merge conflict marker: {line}", n + 1);
            }
        }
    }

    use std::path::{Path, PathBuf};

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }

    /// README.md and every page under docs/.
    fn documents() -> Vec<PathBuf> {
        let mut docs = vec![root().join("README.md"), root().join("ARCHITECTURE.md")];
        let dir = root().join("docs");
        let entries = std::fs::read_dir(&dir).expect("docs/ is readable");
        let mut pages: Vec<PathBuf> = entries
            .map(|e| e.expect("a docs/ entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "md"))
            .collect();
        pages.sort();
        assert!(pages.len() >= 8, "docs/ holds {} pages", pages.len());
        docs.extend(pages);
        docs
    }

    /// The targets of a Markdown text's inline links and images, `[..](target)`.
    fn link_targets(text: &str) -> Vec<String> {
        let mut targets = Vec::new();
        let mut rest = text;
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(end) = rest.find(')') else { break };
            targets.push(rest[..end].to_string());
            rest = &rest[end..];
        }
        targets
    }

    /// Every relative link and image in README.md, ARCHITECTURE.md and
    /// docs/ names a file that exists (anchors and web addresses aside).
    #[test]
    fn every_relative_link_and_image_resolves() {
        let mut checked = 0;
        for doc in documents() {
            let text = std::fs::read_to_string(&doc).expect("a readable document");
            let dir = doc.parent().unwrap_or(Path::new("."));
            for target in link_targets(&text) {
                let path = target.split('#').next().unwrap_or("");
                if path.is_empty() || path.contains("://") || path.starts_with("mailto:") {
                    continue;
                }
                assert!(
                    dir.join(path).exists(),
                    "{}: the link ({target}) names no file",
                    doc.display()
                );
                checked += 1;
            }
        }
        assert!(checked >= 20, "only {checked} relative links were checked");
    }

    /// The commands in the shell blocks of a Markdown text that run intertrack
    /// (`intertrack …` or `cargo run --release -- …`), continuation lines
    /// joined, as argument lists that start with the program's name.
    fn commands(text: &str) -> Vec<Vec<String>> {
        let mut out = Vec::new();
        let mut in_sh = false;
        let mut pending = String::new();
        for line in text.lines() {
            if line.starts_with("```") {
                in_sh = !in_sh && (line == "```sh" || line == "```bash");
                continue;
            }
            if !in_sh {
                continue;
            }
            pending.push_str(line.trim_end_matches('\\'));
            if line.ends_with('\\') {
                pending.push(' ');
                continue;
            }
            let command = std::mem::take(&mut pending);
            let command = command.trim();
            let args = if let Some(rest) = command.strip_prefix("cargo run --release --") {
                rest
            } else if let Some(rest) = command.strip_prefix("intertrack ") {
                rest
            } else if command == "cargo run --release" {
                ""
            } else {
                continue;
            };
            // A comment, a pipe or a redirection ends the command's arguments.
            let args = args.split(['#', '|', '>']).next().unwrap_or("");
            let mut argv = vec!["intertrack".to_string()];
            argv.extend(args.split_whitespace().map(str::to_string));
            out.push(argv);
        }
        out
    }

    /// Every intertrack command in the README's (and docs/') shell blocks is
    /// accepted by the CLI's parser, and every subcommand named there answers
    /// `--help`.
    #[test]
    fn every_command_in_the_readme_and_docs_parses() {
        use clap::Parser;
        let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
        assert!(
            commands(&readme).len() >= 5,
            "the README shows its commands"
        );
        let mut subcommands = std::collections::BTreeSet::new();
        for doc in documents() {
            let text = std::fs::read_to_string(&doc).expect("a readable document");
            for argv in commands(&text) {
                if let Err(e) = crate::cli::Cli::try_parse_from(&argv) {
                    panic!(
                        "{}: `{}` does not parse: {e}",
                        doc.display(),
                        argv.join(" ")
                    );
                }
                if let Some(sub) = argv.get(1).filter(|a| !a.starts_with('-')) {
                    subcommands.insert(sub.clone());
                }
            }
        }
        assert!(subcommands.len() >= 4, "subcommands named: {subcommands:?}");
        for sub in subcommands {
            let err = crate::cli::Cli::try_parse_from(["intertrack", sub.as_str(), "--help"])
                .expect_err("--help answers with the help text");
            assert_eq!(
                err.kind(),
                clap::error::ErrorKind::DisplayHelp,
                "{sub} --help"
            );
        }
    }
}
