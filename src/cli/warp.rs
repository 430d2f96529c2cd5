//! `flexcurve warp` (not implemented yet).

use super::CliResult;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn run(_args: &Args) -> CliResult {
    Err(super::fail("`flexcurve warp` is not implemented yet"))
}
