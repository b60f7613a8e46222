//! Running the `intertrack` binary as a user would.

use std::process::{Command, Output};

/// Runs `intertrack ARGS…` in the repository root and waits for it.
pub fn intertrack(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

/// The process's stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Runs `intertrack ARGS…` in `dir` (for relative paths such as `--out .`).
pub fn intertrack_in(dir: &std::path::Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// Starts `intertrack ARGS…` in the repository root without waiting, its
/// output captured.
pub fn spawn_intertrack(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_intertrack"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary starts")
}
