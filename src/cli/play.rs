//! `flexcurve play` (not implemented yet).

use super::CliResult;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: &Args) -> CliResult {
    Err(super::fail("`flexcurve play` is not implemented yet"))
}
