//! The one world <-> terminal transform.
//!
//! The canvas draws in braille: every cell holds 2 x 4 dots. A terminal cell
//! is about twice as tall as it is wide, so a dot is about square, and the
//! transform uses the same number of dots per world unit in x and in y: a
//! circle stays round. World y points up, terminal rows count down, so y is
//! flipped.
//!
//! Dot coordinates follow ratatui's canvas: dot `(0, 0)` is the top-left dot
//! of the canvas, and a world point maps to
//! `dot_x = (x - left) * s`, `dot_y = (top - y) * s`, rounded to the nearest
//! dot, where `s` is dots per world unit and `[left, right] x [bottom, top]`
//! are the canvas bounds, `(right - left) * s = dots_wide - 1`.

use ratatui::layout::Rect;

use crate::model::{Point, Vector};

/// Braille dots per cell, across and down.
pub const DOTS_X: u16 = 2;
pub const DOTS_Y: u16 = 4;

/// What the user chose to see: a centre and the half-extents of a world box
/// that must fit in the canvas (the box is widened along one axis to keep
/// the aspect ratio true).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub center: Point,
    pub half: Vector,
}

/// A view laid on a canvas area: the transform itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewport {
    pub area: Rect,
    pub center: Point,
    /// Dots per world unit, in x and in y alike.
    pub scale: f64,
}

impl Viewport {
    /// Fits `view` in `area`; `None` when the area has no cell or the view is
    /// degenerate.
    pub fn new(area: Rect, view: &View) -> Option<Viewport> {
        if area.width == 0 || area.height == 0 {
            return None;
        }
        let (w, h) = Self::dot_size(area);
        let (hx, hy) = (view.half.x.abs(), view.half.y.abs());
        let sx = if hx > 0.0 { (w - 1.0) / (2.0 * hx) } else { f64::INFINITY };
        let sy = if hy > 0.0 { (h - 1.0) / (2.0 * hy) } else { f64::INFINITY };
        let scale = sx.min(sy);
        if !scale.is_finite() || scale <= 0.0 || !view.center.x.is_finite() || !view.center.y.is_finite() {
            return None;
        }
        Some(Viewport { area, center: view.center, scale })
    }

    fn dot_size(area: Rect) -> (f64, f64) {
        (f64::from(area.width * DOTS_X), f64::from(area.height * DOTS_Y))
    }

    /// The canvas size in dots, across and down.
    pub fn dots(&self) -> (usize, usize) {
        (usize::from(self.area.width * DOTS_X), usize::from(self.area.height * DOTS_Y))
    }

    /// `[left, right]`, the world x range of the canvas.
    pub fn x_bounds(&self) -> [f64; 2] {
        let half = (Self::dot_size(self.area).0 - 1.0) / (2.0 * self.scale);
        [self.center.x - half, self.center.x + half]
    }

    /// `[bottom, top]`, the world y range of the canvas.
    pub fn y_bounds(&self) -> [f64; 2] {
        let half = (Self::dot_size(self.area).1 - 1.0) / (2.0 * self.scale);
        [self.center.y - half, self.center.y + half]
    }

    /// Continuous dot coordinates of a world point (may be outside the canvas).
    pub fn world_to_dot(&self, p: Point) -> (f64, f64) {
        let left = self.x_bounds()[0];
        let top = self.y_bounds()[1];
        ((p.x - left) * self.scale, (top - p.y) * self.scale)
    }

    /// The world point at continuous dot coordinates.
    pub fn dot_to_world(&self, dx: f64, dy: f64) -> Point {
        let left = self.x_bounds()[0];
        let top = self.y_bounds()[1];
        Point::new(left + dx / self.scale, top - dy / self.scale)
    }

    /// The terminal cell `(column, row)` showing a world point, `None` when
    /// it is outside the canvas.
    pub fn world_to_cell(&self, p: Point) -> Option<(u16, u16)> {
        let (dx, dy) = self.world_to_dot(p);
        let (dx, dy) = (dx.round(), dy.round());
        let (w, h) = self.dots();
        if !(dx >= 0.0 && dy >= 0.0 && dx < w as f64 && dy < h as f64) {
            return None;
        }
        let col = self.area.x + (dx as u16) / DOTS_X;
        let row = self.area.y + (dy as u16) / DOTS_Y;
        Some((col, row))
    }

    /// The world point at the centre of a terminal cell (cells outside the
    /// canvas give points outside its bounds).
    pub fn cell_to_world(&self, col: u16, row: u16) -> Point {
        let dx = (f64::from(col) - f64::from(self.area.x)) * f64::from(DOTS_X) + 0.5;
        let dy = (f64::from(row) - f64::from(self.area.y)) * f64::from(DOTS_Y) + 1.5;
        self.dot_to_world(dx, dy)
    }

    /// World length of one cell's width (the small step of the keyboard).
    pub fn cell_width(&self) -> f64 {
        f64::from(DOTS_X) / self.scale
    }
}

impl View {
    /// A view of the box `[lo, hi]` with a margin of `margin` (a fraction of
    /// the box) on every side; a flat or empty box gets a sensible height.
    pub fn fit(lo: Point, hi: Point, margin: f64) -> View {
        let center = Point::new(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y));
        let mut half = 0.5 * (hi - lo);
        let big = half.x.max(half.y);
        let floor = if big > 0.0 { big * 0.05 } else { 1.0 };
        half.x = half.x.max(floor) * (1.0 + margin);
        half.y = half.y.max(floor) * (1.0 + margin);
        View { center, half }
    }

    /// Zoomed by `factor` (> 1 zooms in) about the world point `at`, which
    /// stays where it is on screen.
    pub fn zoomed(&self, factor: f64, at: Point) -> View {
        let center = at + (self.center - at) / factor;
        View { center, half: self.half / factor }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vp(w: u16, h: u16, center: Point, half: Vector) -> Viewport {
        Viewport::new(Rect::new(3, 2, w, h), &View { center, half }).unwrap()
    }

    #[test]
    fn corners_map_to_corner_cells_with_y_flipped() {
        let v = vp(40, 10, Point::new(0.0, 0.0), Vector::new(1.0, 1.0));
        let [l, r] = v.x_bounds();
        let [b, t] = v.y_bounds();
        assert_eq!(v.world_to_cell(Point::new(l, t)), Some((3, 2)));
        assert_eq!(v.world_to_cell(Point::new(r, b)), Some((3 + 39, 2 + 9)));
        // y up: a higher point is on an earlier row.
        let up = v.world_to_cell(Point::new(0.0, 0.5)).unwrap();
        let down = v.world_to_cell(Point::new(0.0, -0.5)).unwrap();
        assert!(up.1 < down.1);
        assert_eq!(v.world_to_cell(Point::new(r + 1.0, 0.0)), None);
        assert_eq!(v.world_to_cell(Point::new(0.0, b - 1.0)), None);
    }

    #[test]
    fn aspect_ratio_is_true() {
        // 40x10 cells = 80x40 dots: the box [-1,1]^2 limits the scale by y.
        let v = vp(40, 10, Point::new(0.0, 0.0), Vector::new(1.0, 1.0));
        assert_eq!(v.scale, 39.0 / 2.0);
        let [l, r] = v.x_bounds();
        let [b, t] = v.y_bounds();
        // Same world length per dot across and down.
        assert!(((r - l) / 79.0 - (t - b) / 39.0).abs() < 1e-12);
        // A unit square spans twice as many columns as rows (cells are 1:2).
        let a = v.world_to_cell(Point::new(-0.5, 0.5)).unwrap();
        let c = v.world_to_cell(Point::new(0.5, -0.5)).unwrap();
        let (cols, rows) = (c.0 - a.0, c.1 - a.1);
        assert!((cols as i32 - 2 * rows as i32).abs() <= 1, "{cols} columns, {rows} rows");
        // Fitting box always inside.
        for p in [Point::new(-1.0, -1.0), Point::new(1.0, 1.0)] {
            assert!(v.world_to_cell(p).is_some());
        }
    }

    #[test]
    fn cell_centres_round_trip() {
        let v = vp(23, 7, Point::new(5.0, -2.0), Vector::new(3.0, 0.5));
        for col in 3..3 + 23 {
            for row in 2..2 + 7 {
                let p = v.cell_to_world(col, row);
                assert_eq!(v.world_to_cell(p), Some((col, row)), "cell ({col}, {row}) -> {p:?}");
            }
        }
        let (dx, dy) = v.world_to_dot(Point::new(6.0, -1.0));
        let back = v.dot_to_world(dx, dy);
        assert!((back - Point::new(6.0, -1.0)).norm() < 1e-12);
    }

    #[test]
    fn degenerate_areas_and_views_give_none() {
        let view = View { center: Point::new(0.0, 0.0), half: Vector::new(1.0, 1.0) };
        assert!(Viewport::new(Rect::new(0, 0, 0, 5), &view).is_none());
        assert!(Viewport::new(Rect::new(0, 0, 5, 0), &view).is_none());
        let flat = View { center: Point::new(0.0, 0.0), half: Vector::new(0.0, 0.0) };
        assert!(Viewport::new(Rect::new(0, 0, 5, 5), &flat).is_none());
        // A 1x1 canvas works.
        let v = Viewport::new(Rect::new(0, 0, 1, 1), &view).unwrap();
        assert_eq!(v.world_to_cell(Point::new(0.0, 0.0)), Some((0, 0)));
    }

    #[test]
    fn zoom_keeps_the_pointer_still() {
        let view = View { center: Point::new(1.0, 2.0), half: Vector::new(4.0, 2.0) };
        let at = Point::new(3.0, 1.0);
        let z = view.zoomed(2.0, at);
        let a = Viewport::new(Rect::new(0, 0, 60, 20), &view).unwrap();
        let b = Viewport::new(Rect::new(0, 0, 60, 20), &z).unwrap();
        let (ax, ay) = a.world_to_dot(at);
        let (bx, by) = b.world_to_dot(at);
        assert!((ax - bx).abs() < 1e-9 && (ay - by).abs() < 1e-9);
        assert!((b.scale - 2.0 * a.scale).abs() < 1e-9);
    }
}
