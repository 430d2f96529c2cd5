//! `flexcurve solve SCENE.json [--out RESULT.json]`: solves the scene's loads
//! and constraints from its starting state and writes the result (the scene
//! plus `state` and `report`) to the file, or to standard output.

use std::path::PathBuf;

use super::CliResult;
use crate::solver::{Solver, Step};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene to solve.
    pub scene: PathBuf,
    /// Where to write the result (standard output when omitted or `-`).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &Args) -> CliResult {
    let (scene, loaded) = super::open_scene(&args.scene)?;
    let problem = &loaded.problem;
    let mut solver = Solver::for_problem(problem)?;
    let start_loads = if scene.state.is_some() {
        problem.loads.as_slice()
    } else {
        &[]
    };
    let eq = solver.solve(Step {
        from: &loaded.state,
        from_loads: start_loads,
        constraints: &problem.constraints,
        loads: &problem.loads,
    })?;
    let out = scene.with_result(&eq.state, Some(&eq.report)).to_json();
    super::output(args.out.as_deref(), &out)?;
    Ok(())
}
