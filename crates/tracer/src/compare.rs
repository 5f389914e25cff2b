//! `penumbra compare`: from one render, the shadowed image, the unshadowed image, a heat map of
//! what the shadows take away, and the umbrae and penumbrae apart, side by side and labelled,
//! with a colour scale; and for each light, the share of the image it leaves in shadow, in its
//! umbra (no sample reached it) and in its penumbra (some did, not all), and the share of the
//! light it takes away.
//!
//! The umbra panel shows, at each pixel, the light whose shadow takes the most there: blue
//! where none of its samples reached the light (umbra), orange growing with 1 − v where a
//! fraction v of them did (penumbra), black where nothing is shadowed.
//!
//! The heat map shows d = Y(unshadowed) − Y(shadowed) (Rec. 709 luminance) divided by its largest
//! value, through the "hot" colour map: r = 3t, g = 3t − 1, b = 3t − 2, each clamped to [0, 1].

use crate::film::{Film, luminance};
use crate::output::Picture;
use crate::tonemap::Tone;

/// Label strip height, colour-scale height and the gaps around panels, in pixels.
const LABEL: u32 = 24;
const SCALE: u32 = 36;
const GAP: u32 = 8;
/// Font scale of the 8 × 8 bitmap font.
const TEXT_SCALE: u32 = 2;

/// What one light's shadows do to the picture.
#[derive(Clone, Debug, PartialEq)]
pub struct LightShadowReport {
    /// The light's name.
    pub name: String,
    /// Mean over pixels of the fraction of samples that did not reach the light.
    pub shadowed_share: f64,
    /// Share of the pixels none of whose samples reached the light.
    pub umbra_share: f64,
    /// Share of the pixels some but not all of whose samples reached the light.
    pub penumbra_share: f64,
    /// Luminance the light's shadows remove, as a fraction of the unshadowed image's luminance.
    pub light_taken: f64,
}

/// Per-light shadow statistics of a film.
pub fn shadow_reports(film: &Film, names: &[String]) -> Vec<LightShadowReport> {
    let n = film.pixels().max(1) as f64;
    let total: f64 = (0..film.pixels())
        .map(|i| luminance(film.unshadowed(i)) as f64)
        .sum();
    names
        .iter()
        .enumerate()
        .map(|(l, name)| LightShadowReport {
            name: name.clone(),
            shadowed_share: film.visibility[l]
                .iter()
                .map(|&v| 1.0 - v as f64)
                .sum::<f64>()
                / n,
            umbra_share: film.visibility[l].iter().filter(|&&v| v == 0.0).count() as f64 / n,
            penumbra_share: film.visibility[l]
                .iter()
                .filter(|&&v| v > 0.0 && v < 1.0)
                .count() as f64
                / n,
            light_taken: film.blocked[l].iter().map(|&b| b as f64).sum::<f64>() / total.max(1e-30),
        })
        .collect()
}

/// The "hot" colour map at t ∈ [0, 1], as 8-bit RGB.
pub fn hot(t: f32) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0) * 3.0;
    [t, t - 1.0, t - 2.0].map(|c| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
}

/// The side-by-side comparison picture.
pub fn compare_picture(film: &Film, exposure: f32, tone: Tone) -> Picture {
    let (w, h) = (film.width, film.height);
    let shadowed = Picture::from_linear(w, h, film.shadowed_image(), exposure, tone);
    let unshadowed = Picture::from_linear(w, h, &film.unshadowed_image(), exposure, tone);
    let diff: Vec<f32> = (0..film.pixels())
        .map(|i| (luminance(film.unshadowed(i)) - luminance(film.shadowed(i))).max(0.0))
        .collect();
    let max = diff.iter().copied().fold(0.0f32, f32::max);
    let heat: Vec<u8> = diff
        .iter()
        .flat_map(|&d| hot(if max > 0.0 { d / max } else { 0.0 }))
        .collect();

    let shade = umbrae(film);
    let width = 4 * w + 5 * GAP;
    let height = LABEL + h + SCALE + GAP;
    let mut canvas = Canvas {
        width,
        height,
        rgb: vec![32; (width * height * 3) as usize],
    };
    let panels = [
        (&shadowed.rgb, "shadowed"),
        (&unshadowed.rgb, "unshadowed"),
        (&heat, "shadow loss"),
        (&shade, "umbra/penumbra"),
    ];
    for (k, (rgb, label)) in panels.iter().enumerate() {
        let x0 = GAP + k as u32 * (w + GAP);
        canvas.blit(x0, LABEL, w, h, rgb);
        canvas.text(x0, 4, label);
    }
    // Colour scale under the heat map: 0 at the left, the largest loss at the right.
    let x0 = GAP + 2 * (w + GAP);
    let bar_y = LABEL + h + 4;
    for x in 0..w {
        let c = hot(x as f32 / (w.max(2) - 1) as f32);
        for y in bar_y..bar_y + 10 {
            canvas.put(x0 + x, y, c);
        }
    }
    canvas.text(x0, bar_y + 14, "0");
    let label = format!("{max:.3}");
    let lw = label.len() as u32 * 8 * TEXT_SCALE;
    canvas.text((x0 + w).saturating_sub(lw), bar_y + 14, &label);
    Picture {
        width,
        height,
        rgb: canvas.rgb,
    }
}

/// The umbra panel (see the module doc), as 8-bit RGB.
fn umbrae(film: &Film) -> Vec<u8> {
    (0..film.pixels())
        .flat_map(|i| {
            // The light whose shadow takes the most here, and its visibility.
            let worst = (0..film.blocked.len())
                .filter(|&l| film.visibility[l][i] < 1.0)
                .max_by(|&a, &b| film.blocked[a][i].total_cmp(&film.blocked[b][i]));
            match worst.map(|l| film.visibility[l][i]) {
                None => [0, 0, 0],
                Some(v) if v <= 0.0 => [40, 90, 255],
                Some(v) => [255.0, 160.0, 40.0].map(|c: f32| (c * (1.0 - v) + 0.5) as u8),
            }
        })
        .collect()
}

/// An RGB drawing surface.
struct Canvas {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Canvas {
    fn put(&mut self, x: u32, y: u32, c: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = ((y * self.width + x) * 3) as usize;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn blit(&mut self, x0: u32, y0: u32, w: u32, h: u32, rgb: &[u8]) {
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 3) as usize;
                self.put(x0 + x, y0 + y, [rgb[i], rgb[i + 1], rgb[i + 2]]);
            }
        }
    }

    /// Draws text in white with the 8 × 8 public-domain bitmap font, scaled.
    fn text(&mut self, x0: u32, y0: u32, s: &str) {
        use font8x8::UnicodeFonts;
        for (k, ch) in s.chars().enumerate() {
            let Some(glyph) = font8x8::BASIC_FONTS.get(ch) else {
                continue;
            };
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        for dy in 0..TEXT_SCALE {
                            for dx in 0..TEXT_SCALE {
                                let x = x0 + (k as u32 * 8 + col) * TEXT_SCALE + dx;
                                self.put(x, y0 + row as u32 * TEXT_SCALE + dy, [255; 3]);
                            }
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hot_map_runs_black_red_yellow_white() {
        assert_eq!(hot(0.0), [0, 0, 0]);
        assert_eq!(hot(1.0 / 3.0), [255, 0, 0]);
        assert_eq!(hot(2.0 / 3.0), [255, 255, 0]);
        assert_eq!(hot(1.0), [255, 255, 255]);
    }
}
