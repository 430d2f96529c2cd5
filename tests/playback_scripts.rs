//! Snapshot tests of key scripts: every `tests/scripts/*.keys` (played on
//! `tests/scripts/NAME.json` when it exists, else on the built-in scene) and
//! every `scenes/*.keys` (played on `scenes/NAME.json`) is replayed
//! headless at 80x24 through the editor's run loop; each `@snapshot NAME`
//! screen is an insta snapshot `screen-NAME`, and the final scene, floats
//! rounded to 6 decimals, is the snapshot `state`.
//!
//! Newton iteration and substep counts are masked (`· N it ·` on the
//! screen, `"(masked)"` in the state): they depend on the solver's tuning and
//! on the platform's floating point, while the snapshots are about the
//! equilibrium and the screen, which the rounding keeps stable.
//!
//! After an intended change of the editor's look or behaviour, review and
//! accept the new snapshots (`cargo insta review`, or
//! `INSTA_UPDATE=always cargo test --test playback_scripts` and read the diff).

use std::path::Path;

use flexcurve::app;
use flexcurve::playback;
use flexcurve::scene::Scene;

const SIZE: (u16, u16) = (80, 24);

/// The script's path from the crate root (snapshots must not name the
/// checkout's directory).
fn relative(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    path.strip_prefix(root).unwrap_or(path).display().to_string()
}

fn play(path: &Path, scene: Scene, prefix: &str) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let out = playback::run(scene, text.as_str(), SIZE).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(!out.frames.is_empty(), "{}: a test script should take at least one @snapshot", path.display());
    insta::with_settings!({ omit_expression => true, description => relative(path) }, {
        for (name, screen) in &out.frames {
            insta::assert_snapshot!(format!("{prefix}screen-{name}"), playback::stable_screen(screen));
        }
        insta::assert_snapshot!(format!("{prefix}state"), playback::stable_state(&out.final_scene));
    });
}

#[test]
fn test_scripts() {
    insta::glob!("scripts/*.keys", |path| {
        let scene_path = path.with_extension("json");
        let scene = if scene_path.exists() {
            Scene::load(&scene_path).unwrap_or_else(|e| panic!("{}: {e}", scene_path.display()))
        } else {
            app::default_scene()
        };
        play(path, scene, "");
    });
}

#[test]
fn figure_scripts() {
    let mut settings = insta::Settings::clone_current();
    settings.set_allow_empty_glob(true);
    settings.bind(|| {
        insta::glob!("../scenes", "*.keys", |path| {
            let scene_path = path.with_extension("json");
            let scene = Scene::load(&scene_path)
                .unwrap_or_else(|e| panic!("{} is played on {}: {e}", path.display(), scene_path.display()));
            play(path, scene, "scene-");
        });
    });
}
