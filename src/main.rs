use clap::{Parser, Subcommand};
use flexcurve::cli;

/// A terminal curve editor in which a planar curve bends like an elastic rod.
///
/// Without a subcommand, opens the editor on SCENE (or a built-in default).
#[derive(Debug, Parser)]
#[command(name = "flexcurve", version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    edit: cli::edit::Args,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve a scene's constraints and loads, write the equilibrium.
    Solve(cli::solve::Args),
    /// Replay a key script on a scene, headless.
    Play(cli::play::Args),
    /// Read a curve from an SVG path into a scene.
    Import(cli::import::Args),
    /// Write a scene's curve as SVG.
    Export(cli::export::Args),
    /// Deform an image with the curve's centre line.
    Warp(cli::warp::Args),
    /// Time drag steps on long curves.
    Bench(cli::bench::Args),
}

fn main() -> std::process::ExitCode {
    let args = Cli::parse();
    let result = match &args.command {
        None => cli::edit::run(&args.edit),
        Some(Command::Solve(a)) => cli::solve::run(a),
        Some(Command::Play(a)) => cli::play::run(a),
        Some(Command::Import(a)) => cli::import::run(a),
        Some(Command::Export(a)) => cli::export::run(a),
        Some(Command::Warp(a)) => cli::warp::run(a),
        Some(Command::Bench(a)) => cli::bench::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // (not eprintln!, which panics when standard error is gone: a
            // terminal that hung up)
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
