//! The image layer (issue 6): the scene's attached image, warped along the
//! curve by [`crate::warp`] and painted under it in half blocks, redrawn from
//! the current state at every draw (so after each solve).
//!
//! A scene attaches an image with a top-level field kept as written by the
//! scene format:
//!
//! ```json
//! "image": { "path": "paisley.png", "width": 64 }
//! ```
//!
//! `path` is relative to the scene file's directory (or absolute), `width`
//! the ribbon's width in world units (see the README's "Image warping").
//!
//! Painting: every canvas cell shows two image pixels, the upper as the
//! foreground of `▀` and the lower as its background (true colour). Cells
//! where the curve's braille is drawn keep it, over the image's mean colour
//! there. Without colour (`NO_COLOR`), a cell shows a shade by luminance
//! (`░ ▒ ▓ █`) where at least half of it is covered, so the image reads
//! without colour too, and the curve stays drawn over it.

use std::path::{Path, PathBuf};

use ratatui::buffer::Buffer;
use ratatui::style::Color;

use super::transform::Viewport;
use crate::model::{Curve, State};
use crate::scene::Scene;
use crate::warp::{Rect, Ribbon, Texture, load_texture, sample_grid};

/// The attached image, ready to draw on any state of the scene's curve.
pub struct ImageLayer {
    texture: Texture,
    ribbon: Ribbon,
    /// The image file, as given in the scene.
    pub name: String,
    /// Shown or hidden (the `i` toggle); hidden at first.
    pub visible: bool,
}

impl std::fmt::Debug for ImageLayer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImageLayer")
            .field("name", &self.name)
            .field("size", &(self.texture.width(), self.texture.height()))
            .field("width", &self.ribbon.width())
            .field("visible", &self.visible)
            .finish()
    }
}

/// Why an attached image could not be used, as a message for the status row.
fn bad(msg: impl std::fmt::Display) -> String {
    format!("the scene's \"image\": {msg}")
}

impl ImageLayer {
    /// The scene's attached image, loaded: `Ok(None)` when the scene has no
    /// `"image"` field, `Err` (a message naming the problem) when the field
    /// is malformed or the file cannot be read.
    pub fn from_scene(scene: &Scene, scene_path: Option<&Path>, curve: &Curve) -> Result<Option<ImageLayer>, String> {
        let Some(spec) = scene.extra.get("image") else { return Ok(None) };
        let path = spec.get("path").and_then(|p| p.as_str()).ok_or_else(|| {
            bad("needs \"path\", the image file (PNG), as in {\"path\": \"strip.png\", \"width\": 20}")
        })?;
        let width = spec
            .get("width")
            .and_then(|w| w.as_f64())
            .ok_or_else(|| bad("needs \"width\", the ribbon's width in world units (a number)"))?;
        let dir = scene_path.and_then(Path::parent).unwrap_or(Path::new(""));
        let file: PathBuf = dir.join(path);
        let texture = load_texture(&file).map_err(bad)?;
        let ribbon = Ribbon::new(curve, width, texture.width(), texture.height()).map_err(bad)?;
        Ok(Some(ImageLayer { texture, ribbon, name: path.to_string(), visible: false }))
    }

    /// Paints the image on `state` into the viewport's cells of `buf` (after
    /// the curve's canvas, before the markers).
    pub fn draw(&self, state: &State, vp: &Viewport, monochrome: bool, buf: &mut Buffer) {
        let Ok(mesh) = self.ribbon.deformed_mesh(state) else { return };
        let area = vp.area;
        let (cols, rows) = (usize::from(area.width), usize::from(area.height));
        let (w, h) = vp.dots();
        // The cells' world rectangle: dot centres are at integers, a cell
        // spans its dots' half-dot borders.
        let top_left = vp.dot_to_world(-0.5, -0.5);
        let bottom_right = vp.dot_to_world(w as f64 - 0.5, h as f64 - 0.5);
        let world = Rect::new(
            crate::model::Point::new(top_left.x, bottom_right.y),
            crate::model::Point::new(bottom_right.x, top_left.y),
        );
        let grid = sample_grid(&self.texture, &mesh, cols, 2 * rows, world);
        if grid.len() != cols * 2 * rows {
            return;
        }
        for r in 0..rows {
            for c in 0..cols {
                let upper = grid[2 * r * cols + c];
                let lower = grid[(2 * r + 1) * cols + c];
                let cell = &mut buf[(area.x + c as u16, area.y + r as u16)];
                let blank = matches!(cell.symbol(), " " | "\u{2800}");
                if monochrome {
                    if blank && let Some(glyph) = shade(upper, lower) {
                        cell.set_symbol(glyph);
                    }
                    continue;
                }
                match (blank, upper, lower) {
                    (_, None, None) => {}
                    (true, Some(u), Some(l)) => {
                        cell.set_symbol("▀").set_fg(rgb(u)).set_bg(rgb(l));
                    }
                    (true, Some(u), None) => {
                        cell.set_symbol("▀").set_fg(rgb(u));
                    }
                    (true, None, Some(l)) => {
                        cell.set_symbol("▄").set_fg(rgb(l));
                    }
                    (false, u, l) => {
                        let mean = mean(u, l);
                        cell.set_bg(rgb(mean));
                    }
                }
            }
        }
    }
}

fn rgb(p: [u8; 4]) -> Color {
    Color::Rgb(p[0], p[1], p[2])
}

/// The mean of the covered halves of a cell (at least one is covered).
fn mean(a: Option<[u8; 4]>, b: Option<[u8; 4]>) -> [u8; 4] {
    match (a, b) {
        (Some(a), Some(b)) => std::array::from_fn(|k| ((a[k] as u16 + b[k] as u16) / 2) as u8),
        (Some(p), None) | (None, Some(p)) => p,
        (None, None) => [0; 4],
    }
}

/// A shade glyph by luminance (Rec. 709) for a cell at least half covered,
/// `None` otherwise.
fn shade(upper: Option<[u8; 4]>, lower: Option<[u8; 4]>) -> Option<&'static str> {
    if upper.is_none() && lower.is_none() {
        return None;
    }
    let p = mean(upper, lower);
    let y = 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64;
    Some(match y {
        y if y < 64.0 => "░",
        y if y < 128.0 => "▒",
        y if y < 192.0 => "▓",
        _ => "█",
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::transform::View;
    use crate::model::{Point, Vector};
    use crate::warp::{encode_png, paisley};

    /// A scene with a straight curve from (0, 0) to (40, 0) and an image
    /// attached, its PNG written to a temporary directory.
    fn setup(name: &str, image: crate::warp::Canvas) -> (Scene, PathBuf) {
        let dir = std::env::temp_dir().join(format!("flexcurve-image-layer-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("strip.png"), encode_png(&image).unwrap()).unwrap();
        let text = r#"{ "version": 1, "curve": { "points": [[0, 0], [10, 0], [20, 0], [30, 0], [40, 0]] },
                        "image": { "path": "strip.png", "width": 10 } }"#;
        (Scene::parse(text).unwrap(), dir.join("scene.json"))
    }

    fn layer(scene: &Scene, path: &Path) -> ImageLayer {
        let curve = scene.build().unwrap().problem.curve;
        ImageLayer::from_scene(scene, Some(path), &curve).unwrap().expect("an attached image")
    }

    /// A viewport on a 40 x 10 cell canvas showing x in about [-5, 45].
    fn viewport() -> Viewport {
        let area = ratatui::layout::Rect::new(0, 0, 40, 10);
        Viewport::new(area, &View { center: Point::new(20.0, 0.0), half: Vector::new(25.0, 5.0) }).unwrap()
    }

    #[test]
    fn half_blocks_carry_the_image_colours_under_the_curve() {
        // Top half red, bottom half blue: the ribbon's upper half (the
        // curve's left, world y > 0) is red.
        let mut img = paisley(80, 20);
        for (i, p) in img.pixels.chunks_exact_mut(4).enumerate() {
            let row = i / 80;
            p.copy_from_slice(if row < 10 { &[200, 0, 0, 255] } else { &[0, 0, 200, 255] });
        }
        let (scene, path) = setup("colours", img);
        let layer = layer(&scene, &path);
        let vp = viewport();
        let mut buf = Buffer::empty(vp.area);
        // The curve's braille already on one cell.
        let (cc, cr) = vp.world_to_cell(Point::new(20.0, 0.0)).unwrap();
        buf[(cc, cr)].set_symbol("⣿");
        layer.draw(&State::rest(&scene.build().unwrap().problem.curve), &vp, false, &mut buf);
        let mut red = 0;
        let mut blue = 0;
        for r in 0..vp.area.height {
            for c in 0..vp.area.width {
                let cell = &buf[(c, r)];
                let centre = vp.cell_to_world(c, r);
                let inside = centre.x > 1.0 && centre.x < 39.0 && centre.y.abs() < 4.0;
                let outside = centre.x < -2.0 || centre.x > 42.0 || centre.y.abs() > 7.0;
                if (c, r) == (cc, cr) {
                    assert_eq!(cell.symbol(), "⣿", "the curve stays drawn");
                    continue;
                }
                if outside {
                    assert_eq!(cell.symbol(), " ", "cell ({c}, {r}) is off the ribbon");
                }
                if inside {
                    assert!(matches!(cell.symbol(), "▀" | "▄"), "cell ({c}, {r}): {:?}", cell.symbol());
                    let colours = [cell.fg, cell.bg];
                    let want = if centre.y > 0.0 { Color::Rgb(200, 0, 0) } else { Color::Rgb(0, 0, 200) };
                    if centre.y.abs() > 1.5 {
                        assert!(colours.iter().all(|c| *c == want), "cell ({c}, {r}) at y {}: {colours:?}", centre.y);
                        if centre.y > 0.0 { red += 1 } else { blue += 1 }
                    }
                }
            }
        }
        assert!(red > 20 && blue > 20, "{red} red and {blue} blue cells");
    }

    #[test]
    fn without_colour_a_shade_shows_the_ribbon() {
        let (scene, path) = setup("mono", paisley(80, 20));
        let layer = layer(&scene, &path);
        let vp = viewport();
        let mut buf = Buffer::empty(vp.area);
        layer.draw(&State::rest(&scene.build().unwrap().problem.curve), &vp, true, &mut buf);
        for r in 0..vp.area.height {
            for c in 0..vp.area.width {
                let cell = &buf[(c, r)];
                let p = vp.cell_to_world(c, r);
                let shaded = matches!(cell.symbol(), "░" | "▒" | "▓" | "█");
                if p.x > 1.0 && p.x < 39.0 && p.y.abs() < 4.0 {
                    assert!(shaded, "cell ({c}, {r}) on the ribbon: {:?}", cell.symbol());
                }
                if p.x < -2.0 || p.x > 42.0 || p.y.abs() > 7.0 {
                    assert_eq!(cell.symbol(), " ");
                }
                assert_eq!(cell.fg, Color::Reset, "no colour");
            }
        }
    }

    #[test]
    fn a_bad_attachment_says_what_is_wrong() {
        let curve = Curve::new(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)], false).unwrap();
        let with = |image: &str| {
            let text = format!(r#"{{ "version": 1, "curve": {{ "points": [[0, 0], [1, 0]] }}, "image": {image} }}"#);
            ImageLayer::from_scene(&Scene::parse(&text).unwrap(), None, &curve).unwrap_err()
        };
        assert!(with(r#"{ "width": 2 }"#).contains("\"path\""));
        assert!(with(r#"{ "path": "x.png" }"#).contains("\"width\""));
        assert!(with(r#"{ "path": "no-such-file.png", "width": 2 }"#).contains("no-such-file.png"));
        let none = Scene::parse(r#"{ "version": 1, "curve": { "points": [[0, 0], [1, 0]] } }"#).unwrap();
        assert!(ImageLayer::from_scene(&none, None, &curve).unwrap().is_none());
    }
}
