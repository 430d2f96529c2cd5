//! `flexcurve warp` end to end: files in, PNG out, clear errors.

use std::path::{Path, PathBuf};
use std::process::Command;

use flexcurve::warp::{Canvas, encode_png, paisley};

const SAMPLE: &str = "scenes/paisley.png";
const SAMPLE_SIZE: (u32, u32) = (512, 128);

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexcurve"))
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flexcurve-warp-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write_png(path: &Path, canvas: &Canvas) {
    std::fs::write(path, encode_png(canvas).unwrap()).unwrap();
}

fn read_png(path: &Path) -> image::RgbaImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8()
}

/// A straight scene from (0, 0) to (len, 0), with uneven vertices.
fn straight_scene(len: f64) -> String {
    let xs = [0.0, 0.1, 0.25, 0.3, 0.55, 0.7, 0.9, 1.0];
    let pts: Vec<String> = xs.iter().map(|t| format!("[{}, 0]", t * len)).collect();
    format!(r#"{{ "version": 1, "curve": {{ "points": [{}] }} }}"#, pts.join(", "))
}

/// The committed sample image is the procedural paisley strip, pixel for
/// pixel. `FLEXCURVE_WRITE_SAMPLES=1 cargo test --test warp_cli` rewrites it.
#[test]
fn sample_image_is_the_procedural_paisley() {
    let (w, h) = SAMPLE_SIZE;
    let want = paisley(w, h);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(SAMPLE);
    if std::env::var_os("FLEXCURVE_WRITE_SAMPLES").is_some() {
        // RGB: the strip is opaque, and the file is smaller.
        let rgb: Vec<u8> = want.pixels.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        image::RgbImage::from_raw(w, h, rgb).unwrap().save(&path).unwrap();
    }
    let got = read_png(&path);
    assert_eq!((got.width(), got.height()), (w, h));
    assert!(got.as_raw() == &want.pixels, "{SAMPLE} differs from warp::paisley({w}, {h})");
    assert!(std::fs::metadata(&path).unwrap().len() < 100_000, "{SAMPLE} should stay small");
}

/// The rest state at the default (the image's own) scale and no margin
/// gives the image back, within one grey level; the same command twice
/// writes the same bytes.
#[test]
fn warp_of_the_rest_state_is_the_image() {
    let dir = temp_dir("rest");
    let (w, h) = (160, 40);
    let src = paisley(w, h);
    write_png(&dir.join("in.png"), &src);
    std::fs::write(dir.join("scene.json"), straight_scene(80.0)).unwrap();
    let run = |out: &str| {
        let status = bin()
            .args(["warp", "scene.json", "in.png", "--width", "20", "--margin", "0", "-o", out])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    };
    run("out.png");
    run("again.png");
    let out = read_png(&dir.join("out.png"));
    assert_eq!((out.width(), out.height()), (w, h));
    for (i, (a, b)) in out.as_raw().iter().zip(&src.pixels).enumerate() {
        assert!((*a as i32 - *b as i32).abs() <= 1, "byte {i}: {a} vs {b}");
    }
    assert_eq!(std::fs::read(dir.join("out.png")).unwrap(), std::fs::read(dir.join("again.png")).unwrap());
}

/// `--solve` draws the same picture as `flexcurve solve` followed by a warp
/// of its result, and that picture is not the rest one.
#[test]
fn solve_then_warp_is_warp_with_solve() {
    let dir = temp_dir("solve");
    write_png(&dir.join("in.png"), &paisley(128, 32));
    let scene = r#"{ "version": 1,
      "curve": { "points": [[0, 0], [8, 0], [16, 0], [24, 0], [32, 0], [40, 0], [48, 0], [56, 0], [64, 0]] },
      "constraints": [ { "vertex": 0, "fix": ["x", "y", "theta"] }, { "vertex": 8, "position": [50, 25] } ] }"#;
    std::fs::write(dir.join("scene.json"), scene).unwrap();
    let ok = |args: &[&str]| {
        let out = bin().args(args).current_dir(&dir).output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    };
    ok(&["solve", "scene.json", "-o", "result.json"]);
    ok(&["warp", "result.json", "in.png", "--width", "16", "-o", "a.png"]);
    ok(&["warp", "scene.json", "in.png", "--width", "16", "--solve", "-o", "b.png"]);
    ok(&["warp", "scene.json", "in.png", "--width", "16", "-o", "rest.png"]);
    let a = std::fs::read(dir.join("a.png")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.png")).unwrap());
    assert_ne!(a, std::fs::read(dir.join("rest.png")).unwrap());
}

/// Bad input: a clear message naming the problem, a failure status, and no
/// output file.
#[test]
fn bad_input_is_refused_clearly() {
    let dir = temp_dir("bad");
    write_png(&dir.join("in.png"), &paisley(64, 16));
    std::fs::write(dir.join("garbage.png"), b"not a png at all").unwrap();
    std::fs::write(dir.join("scene.json"), straight_scene(64.0)).unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["scene.json", "missing.png", "--width", "4"], "missing.png"),
        (&["scene.json", "garbage.png", "--width", "4"], "garbage.png"),
        (&["scene.json", "in.png", "--width", "0"], "ribbon width"),
        (&["scene.json", "in.png", "--width", "-3"], "ribbon width"),
        (&["missing.json", "in.png", "--width", "4"], "missing.json"),
        (&["scene.json", "in.png", "--width", "4", "--scale", "1000"], "--scale"),
        // (past what a picture's side can count: said as too large, not as an empty view)
        (&["scene.json", "in.png", "--width", "4", "--scale", "1e12"], "far too large: pass a smaller scale"),
        (&["scene.json", "in.png", "--width", "4", "--rows", "0"], "rows"),
    ];
    for (args, needle) in cases {
        let out = bin().arg("warp").args(*args).args(["-o", "out.png"]).current_dir(&dir).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(err.contains(needle), "{args:?}: the message should name {needle:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!dir.join("out.png").exists(), "{args:?} wrote a file");
    }
}
