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

/// Writes an output file atomically, or to standard output when there is
/// none or it is `-` (as `-` reads standard input for a key script).
pub fn output(path: Option<&std::path::Path>, text: &str) -> CliResult {
    match path {
        Some(p) if p != std::path::Path::new("-") => Ok(crate::scene::write_atomic(p, text.as_bytes())?),
        _ => stdout(text),
    }
}

/// A plain error message for the command line.
pub fn fail(msg: impl Into<String>) -> Box<dyn std::error::Error> {
    msg.into().into()
}

pub use crate::scene::same_file;

/// Refuses an output file that is the command's own input (through any
/// spelling or link): writing it would lose the input, which `what` names
/// (as in "--out X is the scene being drawn: ...").
pub fn not_the_input(out: Option<&std::path::Path>, input: &std::path::Path, what: &str) -> CliResult {
    match out {
        Some(p) if p != std::path::Path::new("-") && same_file(p, input) => {
            Err(fail(format!("--out {} is {what}; write it to another file", p.display())))
        }
        _ => Ok(()),
    }
}

/// Opens a scene file (read, parse, build), its errors named by the file
/// (a read error names it already), and warns on standard error of
/// top-level fields that look like misspelt ones (see [`near_miss_warnings`]).
pub fn open_scene(path: &std::path::Path) -> Result<(crate::scene::Scene, crate::scene::Loaded), Box<dyn std::error::Error>> {
    let (scene, loaded) = open_scene_quietly(path)?;
    for w in scene_warnings(&scene, &loaded) {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok((scene, loaded))
}

/// [`open_scene`] without the warnings (the editor shows them itself).
pub fn open_scene_quietly(path: &std::path::Path) -> Result<(crate::scene::Scene, crate::scene::Loaded), Box<dyn std::error::Error>> {
    crate::scene::Scene::open(path).map_err(|e| match e {
        crate::scene::SceneError::Io { .. } => fail(e.to_string()),
        e => fail(format!("{}: {e}", path.display())),
    })
}

/// What to say of an opened scene that is valid but likely not what was
/// meant: each top-level field that looks like a misspelt one
/// ([`crate::scene::Scene::near_misses`]: kept, not read), angles that
/// look like degrees ([`crate::scene::Scene::angle_slips`]), then each load
/// that acts on held dofs only ([`crate::model::Problem::loads_on_held_dofs`]).
pub fn scene_warnings(scene: &crate::scene::Scene, loaded: &crate::scene::Loaded) -> Vec<String> {
    let misspelt = scene.near_misses().into_iter().map(|(key, field)| format!("`{key}` is not a field flexcurve reads (kept as it is, unused): did you mean `{field}`?"));
    let loads = &loaded.problem.loads;
    let idle = loaded.problem.loads_on_held_dofs().into_iter().map(|i| format!("loads[{i}] acts on vertex {} where the constraints hold it: the support takes it, it bends nothing", loads[i].vertex));
    misspelt.chain(scene.angle_slips()).chain(idle).collect()
}
