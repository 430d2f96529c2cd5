//! A procedural paisley strip, the kind of slender image the paper bends in
//! its figure 9: a row of boteh motifs (curled teardrops, alternately up and
//! down) between two gold borders, anti-aliased by 3 x 3 supersampling.
//! Deterministic: the same size always gives the same pixels.

use super::Canvas;

type Rgb = [f64; 3];

const GROUND: Rgb = [128.0, 24.0, 38.0];
const GOLD: Rgb = [224.0, 174.0, 64.0];
const DARK: Rgb = [40.0, 16.0, 30.0];
const TEAL: Rgb = [32.0, 118.0, 128.0];
const CREAM: Rgb = [246.0, 232.0, 196.0];
const ROSE: Rgb = [206.0, 70.0, 96.0];

/// Colour of the strip at `(x, y)`, both in units of the strip's height
/// (`y` in [0, 1], top down).
fn colour(x: f64, y: f64) -> Rgb {
    // Borders: gold bands with a row of dark beads.
    let band = 0.11;
    if !(band..=1.0 - band).contains(&y) {
        let yc = if y < band { band / 2.0 } else { 1.0 - band / 2.0 };
        let bead = ((x * 12.0).fract() - 0.5) / 12.0;
        let edge = (y - band).abs().min((y - (1.0 - band)).abs());
        if edge < 0.012 {
            return DARK;
        }
        return if bead.hypot(y - yc) < 0.025 { DARK } else { GOLD };
    }
    // One motif per unit of length, alternately pointing up and down.
    let k = x.floor();
    let flip = if (k as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
    let (qx, qy) = (x - k - 0.5, (y - 0.5) * flip);
    // Body centre, and the boundary radius as a function of the angle: an
    // egg drawn out into a tip, then swirled so that the tip curls.
    let (bx, by) = (qx + 0.04, qy - 0.05);
    let rho = bx.hypot(by);
    let r0 = 0.17;
    let phi = by.atan2(bx) - 5.0 * (rho - r0).max(0.0);
    let lobe = ((1.0 + (phi - 1.9).cos()) / 2.0).powi(8);
    let boundary = r0 * (1.0 + 1.5 * lobe);
    let d = rho / boundary;
    if d <= 1.0 {
        return match d {
            d if d > 0.86 => GOLD,
            d if d > 0.76 => DARK,
            d if d > 0.42 => {
                // Petals around the centre.
                let petal = (8.0 * by.atan2(bx)).cos();
                if petal > 0.35 { CREAM } else { TEAL }
            }
            d if d > 0.3 => GOLD,
            d if d > 0.14 => CREAM,
            _ => ROSE,
        };
    }
    // Ground with small gold dots between the motifs.
    let (dx, dy) = (x - k - 0.02, y - 0.5 + 0.26 * flip);
    if dx.hypot(dy) < 0.03 || (x - k - 0.98).hypot(y - 0.5 - 0.26 * flip) < 0.03 {
        return GOLD;
    }
    GROUND
}

/// A paisley strip of `width x height` pixels (opaque RGBA8); a motif every
/// `height` pixels along it.
pub fn paisley(width: u32, height: u32) -> Canvas {
    const N: usize = 3;
    let h = height.max(1) as f64;
    let mut pixels = Vec::with_capacity(width as usize * height as usize * 4);
    for j in 0..height {
        for i in 0..width {
            let mut sum = [0.0; 3];
            for sj in 0..N {
                for si in 0..N {
                    let x = (i as f64 + (si as f64 + 0.5) / N as f64) / h;
                    let y = (j as f64 + (sj as f64 + 0.5) / N as f64) / h;
                    let c = colour(x, y);
                    for k in 0..3 {
                        sum[k] += c[k];
                    }
                }
            }
            let n = (N * N) as f64;
            pixels.extend(sum.map(|v| (v / n).round().clamp(0.0, 255.0) as u8));
            pixels.push(255);
        }
    }
    Canvas { width, height, pixels }
}
