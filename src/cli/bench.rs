//! `flexcurve bench`: times drag steps on open and closed curves of 1,000,
//! 10,000 and 100,000 vertices, and the image warp of `flexcurve warp`.
//! Figures are medians; the machines are shared and noisy, so compare
//! ratios rather than absolute times.

use std::time::{Duration, Instant};

use super::CliResult;
use crate::bench::drag;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Drag steps timed per case (the median is reported).
    #[arg(long, default_value_t = 9)]
    pub steps: usize,
    /// Largest curve, in vertices (1,000, 10,000 and 100,000 by default).
    #[arg(long, default_value_t = 100_000)]
    pub max_vertices: usize,
}

fn ms(d: Duration) -> String {
    format!("{:.3}", d.as_secs_f64() * 1e3)
}

/// `println!` through [`super::stdout`]: a closed pipe ends the command
/// with an error instead of a panic.
macro_rules! out {
    () => { super::stdout("\n")? };
    ($($arg:tt)*) => { super::stdout(&format!("{}\n", format_args!($($arg)*)))? };
}

pub fn run(args: &Args) -> CliResult {
    if args.steps == 0 {
        return Err(super::fail("--steps must be at least 1"));
    }
    if cfg!(debug_assertions) {
        eprintln!("note: this is a debug build; run `cargo run --release -- bench` for real figures");
    }
    out!("drag step: one vertex moved by half a segment from an equilibrium, solved to convergence");
    out!("(medians over {} steps, in ms; iteration = step time / Newton iterations; f+s = one bare", args.steps);
    out!(" factorisation + solve of the tangent: absolute 3x3 blocks, the chain tangent a Newton");
    out!(" iteration factors, and faer's general sparse Cholesky; iter/f+s and iter/chain: medians of");
    out!(" each step's ratio to the factorisation timed right after it, of the tangent it ended on)");
    out!();
    out!(
        "{:>8} {:>6} {:>9} {:>5} {:>9} {:>9} {:>8} {:>9} {:>10} {:>9} {:>9}",
        "vertices", "curve", "step ms", "iters", "iter ms", "block f+s", "iter/f+s", "chain f+s", "iter/chain", "faer f+s", "assembly"
    );
    for n in [1_000, 10_000, 100_000].into_iter().filter(|&n| n <= args.max_vertices) {
        for closed in [false, true] {
            let f = match drag(n, closed, args.steps) {
                Ok(f) => f,
                Err(e) => {
                    // A failed case is a figure too: say so and go on.
                    out!("{:>8} {:>6}  failed: {e}", n, if closed { "closed" } else { "open" });
                    continue;
                }
            };
            out!(
                "{:>8} {:>6} {:>9} {:>5.1} {:>9} {:>9} {:>8.2} {:>9} {:>10.2} {:>9} {:>9}",
                n,
                if closed { "closed" } else { "open" },
                ms(f.step),
                f.iterations,
                ms(f.iteration),
                ms(f.factor_solve),
                f.iteration_per_factor_solve,
                ms(f.chain_factor_solve),
                f.iteration_per_chain_factor_solve,
                f.faer_factor_solve.map(ms).unwrap_or_else(|| "-".into()),
                ms(f.assembly),
            );
        }
    }
    out!();
    let case = crate::warp::bench_case();
    let mut times = Vec::new();
    for _ in 0..args.steps {
        let t0 = Instant::now();
        std::hint::black_box(case.run());
        times.push(t0.elapsed());
    }
    times.sort();
    let (w, h) = (1024u32, 256u32);
    out!(
        "warp: {w}x{h} image onto a {}-vertex curve: {} ms (median of {})",
        1000,
        ms(times[times.len() / 2]),
        args.steps
    );
    Ok(())
}
