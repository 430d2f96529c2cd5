//! `flexcurve [SCENE.json]`: the interactive editor (not implemented yet).

use super::CliResult;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scene to edit (a built-in default scene when omitted).
    pub scene: Option<std::path::PathBuf>,
}

pub fn run(_args: &Args) -> CliResult {
    Err(super::fail("the editor is not implemented yet"))
}
