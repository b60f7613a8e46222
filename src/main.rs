//! The `intertrack` binary: see `intertrack --help`.

fn main() -> std::process::ExitCode {
    intertrack::cli::main()
}
