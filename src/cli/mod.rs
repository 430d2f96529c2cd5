//! The command line: one file per subcommand, each with its own clap
//! arguments and a `run` function. `main.rs` only dispatches.

pub mod bench;
pub mod edit;
pub mod export;
pub mod import;
pub mod play;
pub mod solve;
pub mod warp;

/// What a subcommand returns: an error is printed as `error: ...` and the
/// process exits non-zero.
pub type CliResult = Result<(), Box<dyn std::error::Error>>;

/// Writes to standard output; a closed pipe (`flexcurve bench | head`) is
/// an error, not a panic.
pub fn stdout(text: &str) -> CliResult {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|()| out.flush()).map_err(|e| fail(format!("standard output: {e}")))
}

/// A plain error message for the command line.
pub fn fail(msg: impl Into<String>) -> Box<dyn std::error::Error> {
    msg.into().into()
}
