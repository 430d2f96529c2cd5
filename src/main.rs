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

/// The subcommand a first argument that is neither one nor a file was
/// likely meant to be (`slove`: `solve`): followed by more arguments it is
/// refused naming it (`flexcurve slove a.json` used to say "the subcommand
/// 'a.json' cannot be used with '[SCENE]'"); alone, it opens a new scene
/// as any name does, and the status line asks (a word such as `bend` may
/// be the name meant).
fn mistyped_subcommand(first: &str) -> Option<String> {
    use clap::CommandFactory;
    let path = std::path::Path::new(first);
    if first.starts_with('-') || path.extension().is_some() || first.contains(std::path::MAIN_SEPARATOR) || path.exists() {
        return None;
    }
    let mut names: Vec<String> = Cli::command().get_subcommands().map(|c| c.get_name().to_string()).collect();
    names.push("help".into());
    if names.iter().any(|n| n == first) {
        return None;
    }
    names.into_iter().map(|n| (strsim::levenshtein(&n, first), n)).filter(|(d, n)| *d <= 2 && *d < n.len()).min().map(|(_, n)| n)
}

fn main() -> std::process::ExitCode {
    let first = std::env::args_os().nth(1).and_then(|a| a.into_string().ok());
    let meant = first.as_deref().and_then(mistyped_subcommand);
    if let (Some(first), Some(meant)) = (&first, &meant)
        && std::env::args_os().nth(2).is_some_and(|a| !a.to_string_lossy().starts_with('-'))
    {
        use std::io::Write;
        let _ = writeln!(std::io::stderr(), "error: {first} is neither a subcommand nor a file: did you mean `flexcurve {meant}`?");
        return std::process::ExitCode::from(2);
    }
    let mut args = Cli::parse();
    args.edit.near_subcommand = meant;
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
