//! `flexcurve solve SCENE.json [--out RESULT.json]`: solves the scene's loads
//! and constraints from its starting state and writes the result (the scene
//! plus `state` and `report`) to the file, or to standard output.

use std::io::Write;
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
    // (the solver's errors named by the scene, as the scene's own are)
    let named = |e: &dyn std::fmt::Display| super::fail(format!("{}: {e}", args.scene.display()));
    let mut solver = Solver::for_problem(problem).map_err(|e| named(&e))?;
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
    })
    .map_err(|e| named(&e))?;
    let out = scene.with_result(&eq.state, Some(&eq.report)).to_json();
    super::output(args.out.as_deref(), &out)?;
    // What the result's report says, on standard error (the result itself
    // may be on standard output); a closed standard error loses only this.
    let r = &eq.report;
    let written = match args.out.as_deref() {
        Some(p) if p != std::path::Path::new("-") => format!("; wrote {}", p.display()),
        _ => String::new(),
    };
    let substeps = if r.substeps > 1 { format!(" in {} sub-steps", r.substeps) } else { String::new() };
    let _ = writeln!(
        std::io::stderr(),
        "{}: converged, {} Newton iteration{}{substeps}, residual {}, energy {}{written}",
        args.scene.display(),
        r.iterations,
        if r.iterations == 1 { "" } else { "s" },
        significant(r.residual, 2),
        significant(r.energy, 6),
    );
    Ok(())
}

/// `x` to `digits` significant digits: plainly between 1e-4 and 1e6, else
/// in exponent form; zero as `0`.
fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{}", if x == 0.0 { 0.0 } else { x });
    }
    let short = format!("{:.*e}", digits.max(1) - 1, x);
    match short.parse::<f64>() {
        Ok(v) if (1e-4..1e6).contains(&v.abs()) => format!("{v}"),
        _ => short,
    }
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn figures_keep_their_significant_digits() {
        assert_eq!(significant(0.0, 2), "0");
        assert_eq!(significant(-0.0, 2), "0");
        assert_eq!(significant(4.4408920985006e-16, 2), "4.4e-16");
        assert_eq!(significant(0.012345678, 6), "0.0123457");
        assert_eq!(significant(-1234.56789, 6), "-1234.57");
        assert_eq!(significant(3.0e7, 6), "3.00000e7");
        assert_eq!(significant(f64::INFINITY, 6), "inf");
    }
}
