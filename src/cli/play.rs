//! `flexcurve play SCENE.json KEYS [--size 80x24] [--out RESULT.json]
//! [--svg OUT.svg] [--screen] [--snapshots DIR] [--timeout SECONDS] [--strict] [--progress | --no-progress]`: replays a key script on a scene, headless,
//! through the editor's own run loop (see [`crate::playback`]).
//!
//! Outputs: the final scene (the core's result format, with `state` and
//! `report`) is written atomically to `--out`; without `--out` it goes to
//! standard output, unless `--screen` or `--svg -` is given, in which case
//! standard output gets the final screen as text, or the SVG, instead.
//! `--svg` also writes the final curve as SVG (`-`: standard output). At
//! most one output goes to standard output. The same inputs give
//! byte-identical outputs.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use super::{CliResult, fail, stdout};
use crate::app;
use crate::playback::record::BUILTIN;
use crate::playback::{self, MAX_SIZE, PlaybackError};
use crate::svg;

/// The largest key-script file read (a script holds at most
/// [`playback::script::MAX_STEPS`] steps; this leaves room for comments).
pub const MAX_SCRIPT_BYTES: u64 = 16 << 20;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene to start from (`@builtin`: the editor's built-in scene).
    pub scene: PathBuf,
    /// The key script (`-` for standard input). Notation: see the README.
    pub keys: PathBuf,
    /// Terminal size, COLSxROWS.
    #[arg(long, default_value = "80x24", value_parser = parse_size)]
    pub size: (u16, u16),
    /// Where to write the final scene (standard output when omitted and
    /// neither --screen nor `--svg -` is given, or when `-`).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Also write the final curve as SVG (as `flexcurve export` draws it
    /// with its default options; `-`: standard output).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Print the final screen as text on standard output.
    #[arg(long)]
    pub screen: bool,
    /// Write each `@snapshot NAME` screen as text to DIR/NAME.txt (the
    /// directory is made if missing).
    #[arg(long, value_name = "DIR")]
    pub snapshots: Option<PathBuf>,
    /// Stop after this many seconds: the solve under way is cancelled and
    /// play fails, naming the key it stopped at (or the scene's first
    /// solve), with nothing written.
    #[arg(long, value_name = "SECONDS", value_parser = parse_timeout)]
    pub timeout: Option<std::time::Duration>,
    /// Exit non-zero, after writing the outputs, if the editor showed an
    /// error on the way (a key or command that does not exist, a failed solve...), each
    /// listed with the position of its key.
    #[arg(long)]
    pub strict: bool,
    /// Show where the replay is on standard error (the key, mouse event or
    /// resize being replayed, of how many events, and the time so far) once
    /// it has run half a second: a
    /// line rewritten in place on a terminal, which is the default there;
    /// elsewhere (or where TERM is dumb), with this flag, a line a second.
    #[arg(long, conflicts_with = "no_progress")]
    pub progress: bool,
    /// Show no progress, even on a terminal.
    #[arg(long)]
    pub no_progress: bool,
}

/// The progress display (`--progress`): a thread that shows the latest
/// [`playback::Progress`] on standard error, from half a second on, every
/// tenth of a second in place (on a terminal: one line, cut to its width),
/// else a line a second.
struct Ticker {
    latest: std::sync::Arc<std::sync::Mutex<Option<playback::Progress>>>,
    stop: std::sync::mpsc::Sender<()>,
    thread: std::thread::JoinHandle<()>,
}

impl Ticker {
    const FROM: std::time::Duration = std::time::Duration::from_millis(500);

    fn start(in_place: bool) -> Ticker {
        use std::io::Write;
        let latest = std::sync::Arc::new(std::sync::Mutex::new(None::<playback::Progress>));
        let (stop, stopped) = std::sync::mpsc::channel::<()>();
        let seen = std::sync::Arc::clone(&latest);
        let every = std::time::Duration::from_millis(if in_place { 100 } else { 1000 });
        let thread = std::thread::spawn(move || {
            let started = std::time::Instant::now();
            let mut shown = false;
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) = stopped.recv_timeout(if shown { every } else { Self::FROM }) {
                let at = *seen.lock().unwrap_or_else(|e| e.into_inner());
                let time = started.elapsed().as_secs_f64();
                let what = match at {
                    None => "opening the scene (its first solve)".to_string(),
                    Some(p) => format!("{} {} of {} ({})", p.kind.name(), p.event, p.events, p.at),
                };
                let line = format!("play: {what}, {time:.1} s");
                let mut err = std::io::stderr().lock();
                // (a failed write to standard error is nothing to stop for;
                // a line wider than the terminal would wrap, and the next
                // one start on the row below)
                let _ = if in_place {
                    let width = crossterm::terminal::size().map_or(80, |(w, _)| usize::from(w)).max(2);
                    let line: String = line.chars().take(width - 1).collect();
                    write!(err, "\r{line}\x1b[K")
                } else {
                    writeln!(err, "{line}")
                };
                let _ = err.flush();
                shown = true;
            }
            if shown && in_place {
                let _ = write!(std::io::stderr(), "\r\x1b[K");
            }
        });
        Ticker { latest, stop, thread }
    }

    fn show(&self, p: playback::Progress) {
        *self.latest.lock().unwrap_or_else(|e| e.into_inner()) = Some(p);
    }

    /// Stops the display, the line cleared off a terminal.
    fn stop(self) {
        drop(self.stop);
        let _ = self.thread.join();
    }
}

/// Reads `COLSxROWS` (`80x24`).
pub fn parse_size(s: &str) -> Result<(u16, u16), String> {
    let bad = || format!("bad size \"{s}\": expected COLSxROWS, for example 80x24, each 1 to {MAX_SIZE}");
    let (c, r) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let c: u16 = c.trim().parse().map_err(|_| bad())?;
    let r: u16 = r.trim().parse().map_err(|_| bad())?;
    if !(1..=MAX_SIZE).contains(&c) || !(1..=MAX_SIZE).contains(&r) {
        return Err(bad());
    }
    Ok((c, r))
}

/// Reads a positive number of seconds (`2.5`).
pub fn parse_timeout(s: &str) -> Result<std::time::Duration, String> {
    let bad = || format!("bad timeout \"{s}\": expected a positive number of seconds, for example 2.5");
    let secs: f64 = s.trim().parse().map_err(|_| bad())?;
    if !(secs > 0.0) {
        return Err(bad());
    }
    std::time::Duration::try_from_secs_f64(secs).ok().filter(|d| !d.is_zero()).ok_or_else(bad)
}

fn read_script(path: &Path) -> Result<String, Box<dyn std::error::Error>> {
    let name = path.display();
    let mut bytes = Vec::new();
    let read = if path == Path::new("-") {
        std::io::stdin().lock().take(MAX_SCRIPT_BYTES + 1).read_to_end(&mut bytes)
    } else {
        std::fs::File::open(path).and_then(|f| f.take(MAX_SCRIPT_BYTES + 1).read_to_end(&mut bytes))
    };
    read.map_err(|e| fail(format!("{name}: {e}")))?;
    if bytes.len() as u64 > MAX_SCRIPT_BYTES {
        return Err(fail(format!("{name}: a key script is at most {MAX_SCRIPT_BYTES} bytes")));
    }
    String::from_utf8(bytes).map_err(|e| fail(format!("{name}: not UTF-8 text: {e}")))
}

/// Whether an output is named `-`, standard output.
fn dash(path: &Option<PathBuf>) -> bool {
    path.as_deref() == Some(Path::new("-"))
}

/// Refuses two outputs on standard output (they would interleave), before
/// any work.
fn one_standard_output(args: &Args) -> CliResult {
    let takers: Vec<&str> = [(dash(&args.out), "--out -"), (dash(&args.svg), "--svg -"), (args.screen, "--screen")]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect();
    match takers[..] {
        [a, b] => Err(fail(format!("{a} and {b} both write to standard output: give one of them a file"))),
        [a, b, c] => Err(fail(format!("{a}, {b} and {c} all write to standard output: give all but one of them a file"))),
        _ => Ok(()),
    }
}

/// Refuses an output file named twice, the key script as an output, or
/// the scene as the SVG: one write would undo the other, or the script or
/// the scene be lost. (`--out` onto the scene is allowed: the result is a
/// scene too, the one replayed plus its state.)
fn distinct_outputs(args: &Args) -> CliResult {
    let files = |p: &Option<PathBuf>| p.clone().filter(|p| p != Path::new("-"));
    if let (Some(out), Some(svg)) = (files(&args.out), files(&args.svg))
        && super::same_file(&out, &svg)
    {
        return Err(fail(format!("--out and --svg both write to {}: give them different files", out.display())));
    }
    if let Some(svg) = files(&args.svg)
        && args.scene != Path::new(BUILTIN)
        && super::same_file(&svg, &args.scene)
    {
        return Err(fail(format!("--svg {} is the scene being replayed: write the SVG to another file", svg.display())));
    }
    for (name, p) in [("--out", files(&args.out)), ("--svg", files(&args.svg))] {
        if let Some(p) = p
            && args.keys != Path::new("-")
            && super::same_file(&p, &args.keys)
        {
            return Err(fail(format!("{name} {} is the key script being replayed: write the output to another file", p.display())));
        }
    }
    Ok(())
}

pub fn run(args: &Args) -> CliResult {
    one_standard_output(args)?;
    distinct_outputs(args)?;
    let scene = if args.scene == Path::new(BUILTIN) {
        app::default_scene()
    } else {
        super::open_scene(&args.scene)?.0
    };
    let text = read_script(&args.keys)?;
    let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
    // (a dumb terminal gets lines: it would show the line's control codes)
    let in_place = terminal && std::env::var_os("TERM").is_none_or(|t| t != "dumb");
    let ticker = ((args.progress || terminal) && !args.no_progress).then(|| Ticker::start(in_place));
    let replay = match &ticker {
        Some(t) => playback::run_watched(scene, text.as_str(), args.size, args.timeout, &mut |p| t.show(p)),
        None => playback::run_within(scene, text.as_str(), args.size, args.timeout),
    };
    if let Some(t) = ticker {
        t.stop();
    }
    let out = replay.map_err(|e| match e {
        PlaybackError::Script(e) => fail(format!("{}: {e}", args.keys.display())),
        PlaybackError::Scene(e) => fail(format!("{}: {e}", args.scene.display())),
        e @ PlaybackError::TimedOutOpening { .. } => fail(format!("{}: {e}", args.scene.display())),
        e => fail(format!("{}: {e}", args.keys.display())),
    })?;
    let json = out.final_scene.to_json();
    // Everything is computed before anything is written.
    let svg = match &args.svg {
        Some(_) => {
            let loaded = out.final_scene.build().map_err(|e| fail(format!("the final scene: {e}")))?;
            Some(svg::export(&loaded.problem, &loaded.state, &svg::ExportOptions::default()))
        }
        None => None,
    };
    if let Some(dir) = &args.snapshots {
        // (a snapshot file named as an input or another output is refused
        // before anything is written)
        let files: Vec<PathBuf> = out.frames.iter().map(|(name, _)| dir.join(format!("{name}.txt"))).collect();
        let others = [Some(&args.scene), Some(&args.keys), args.out.as_ref(), args.svg.as_ref()];
        for f in &files {
            if let Some(o) = others.iter().flatten().find(|o| o.as_path() != Path::new("-") && super::same_file(f, o)) {
                return Err(fail(format!("--snapshots would write {} over {}: take another directory", f.display(), o.display())));
            }
        }
        if dir.exists() && !dir.is_dir() {
            return Err(fail(format!("--snapshots {}: not a directory (it names one, made if missing, for a NAME.txt per @snapshot)", dir.display())));
        }
        std::fs::create_dir_all(dir).map_err(|e| fail(format!("--snapshots {}: {e}", dir.display())))?;
        for (f, (_, screen)) in files.iter().zip(&out.frames) {
            crate::scene::write_atomic(f, screen.as_bytes())?;
        }
        if out.frames.is_empty() {
            eprintln!("note: {} takes no @snapshot: --snapshots wrote nothing", args.keys.display());
        }
    }
    if let (Some(path), Some(svg)) = (&args.svg, &svg) {
        super::output(Some(path), svg)?;
    }
    if args.out.is_some() || !(args.screen || dash(&args.svg)) {
        super::output(args.out.as_deref(), &json)?;
    }
    if args.screen {
        stdout(&out.final_screen)?;
    }
    if !out.errors.is_empty() || out.opening_error.is_some() {
        let keys = args.keys.display();
        let opening = out.opening_error.iter().map(|text| format!("{}: as the editor opened it: {text}", args.scene.display()));
        let list: Vec<String> = opening.chain(out.errors.iter().map(|(at, text)| format!("{keys}: {at}: {text}"))).collect();
        if args.strict {
            return Err(fail(format!("--strict: the editor showed {} error(s):\n{}", list.len(), list.join("\n"))));
        }
        // Without --strict the replay succeeds, but not without a word (keys
        // dropped on a too-small --size, a mistyped command, went unsaid).
        let (n, first) = (list.len(), &list[0]);
        let more = if n > 1 { format!(" (and {} more: --strict lists them and exits non-zero)", n - 1) } else { " (--strict exits non-zero on it)".into() };
        let _ = writeln!(std::io::stderr(), "warning: the editor showed an error: {first}{more}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(parse_size("80x24"), Ok((80, 24)));
        assert_eq!(parse_size("100X30"), Ok((100, 30)));
        assert_eq!(parse_timeout("2.5"), Ok(std::time::Duration::from_millis(2500)));
        for bad in ["0", "-1", "nan", "inf", "1e300", "1e-10", "", "x"] {
            assert!(parse_timeout(bad).is_err(), "{bad}");
        }
        for bad in ["80", "x24", "0x24", "80x0", "1001x5", "axb", "80x24x3", ""] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }
}
