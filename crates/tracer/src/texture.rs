//! An image texture as a mip-map pyramid of linear RGBA texels, read by bilinear and trilinear
//! lookups (pbrt's `MIPMap`, isotropic).
//!
//! - Texel (i, j) of a w × h level has its centre at ((i + ½)/w, (j + ½)/h); v = 0 is the
//!   image's bottom row (OBJ's convention), so row j counts up from the bottom.
//! - Bilinear: x = u·w − ½, i = ⌊x⌋, f = x − i, and the four texels around (x, y) weighted
//!   (1 − f)(1 − g), f(1 − g), (1 − f)g, fg; at a texel centre that is the texel itself.
//! - Level k + 1 is level k box-filtered to ⌈w/2⌉ × ⌈h/2⌉ (a level of odd size averages the
//!   last texels' box with what the edge repeats), down to 1 × 1.
//! - Trilinear: level λ (0 the full image, clamped to the pyramid) blends levels ⌊λ⌋ and ⌊λ⌋ + 1
//!   by λ's fraction. λ comes from the footprint: a lookup whose footprint spans `width` in
//!   (u, v) units reads level log2(width · √(w·h)), its width in texels (ray cones' Δ₀ term,
//!   ½·log2 of the texel area per unit of (u, v) area).
//! - Wrap: repeat (u mod 1) or clamp (to [0, 1]).
//! - Heights (a bump map: the mean of the image's RGB) come with their slope in (s, t) units,
//!   the bilinear interpolant's derivative from the same four texels, blended between levels
//!   as the values are: one lookup gives the filtered height and slope (exact on a ramp).
//! - 8-bit images keep their bytes (4 a texel), decoded on reading by a table (sRGB exactly, or
//!   linear); their coarser levels are the means of the linear values encoded back to the
//!   nearest byte (as pbrt-v4 stores 8-bit pyramids). Other images keep linear floats.

/// How coordinates outside [0, 1] are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// The texture repeats (the default).
    Repeat,
    /// The edge texels extend outwards.
    Clamp,
}

/// The two texel indices along an axis of `n` texels that a coordinate falls between, and its
/// weight towards the second: x = s·n − ½ with s the coordinate wrapped (its fraction) or
/// clamped to [0, 1]; the indices ⌊x⌋ and ⌊x⌋ + 1, wrapped or clamped into [0, n).
#[inline(always)]
fn axis(s: f32, n: usize, wrap: Wrap) -> (usize, usize, f32) {
    let s = match wrap {
        // NaN and infinities read as 0.
        Wrap::Repeat if s.is_finite() => s - s.floor(),
        Wrap::Clamp if s.is_finite() => s.clamp(0.0, 1.0),
        _ => 0.0,
    };
    let x = s * n as f32 - 0.5;
    let x0 = x.floor();
    let f = x - x0;
    // x0 ∈ [−1, n − ½]: the index below, then the one above, each brought into [0, n).
    let i = x0 as i64;
    let last = n as i64 - 1;
    let (i0, i1) = match wrap {
        Wrap::Repeat => (
            if i < 0 { last } else { i.min(last) },
            if i + 1 > last { 0 } else { i + 1 },
        ),
        Wrap::Clamp => (i.clamp(0, last), (i + 1).clamp(0, last)),
    };
    (i0 as usize, i1 as usize, f)
}

/// A level's texels, row-major from the bottom row up: bytes (an 8-bit image, read through the
/// texture's decoding table) or linear floats.
#[derive(Clone, Debug)]
enum Texels {
    Bytes(Vec<[u8; 4]>),
    Floats(Vec<[f32; 4]>),
}

/// One level of the pyramid.
#[derive(Clone, Debug)]
struct Level {
    width: usize,
    height: usize,
    texels: Texels,
}

/// How stored bytes become linear numbers: RGB by a table (sRGB or linear), alpha as c/255.
#[derive(Clone, Debug)]
struct Decode {
    rgb: Box<[f32; 256]>,
}

impl Decode {
    /// Texel `k` of `texels` as linear RGBA.
    #[inline(always)]
    fn texel(&self, texels: &Texels, k: usize) -> [f32; 4] {
        match texels {
            Texels::Bytes(t) => {
                let [r, g, b, a] = t[k];
                let rgb = &self.rgb;
                [
                    rgb[r as usize],
                    rgb[g as usize],
                    rgb[b as usize],
                    a as f32 / 255.0,
                ]
            }
            Texels::Floats(t) => t[k],
        }
    }

    /// The byte whose decoded value is nearest `x` (the table is increasing).
    fn encode(&self, x: f32) -> u8 {
        let above = self.rgb.partition_point(|&v| v < x).min(255);
        if above > 0 && (x - self.rgb[above - 1]) <= (self.rgb[above] - x) {
            above as u8 - 1
        } else {
            above as u8
        }
    }
}

/// The four texels around a lookup, linear, and its weights towards the second column and
/// row.
struct Corners {
    t: [[f32; 4]; 4],
    f: f32,
    g: f32,
}

impl Level {
    /// The four texels around (u, v) and the bilinear weights.
    #[inline(always)]
    fn corners(&self, decode: &Decode, u: f32, v: f32, wrap: Wrap) -> Corners {
        let (w, h) = (self.width, self.height);
        let (i0, i1, f) = axis(u, w, wrap);
        let (j0, j1, g) = axis(v, h, wrap);
        let at = |k: usize| decode.texel(&self.texels, k);
        Corners {
            t: [
                at(j0 * w + i0),
                at(j0 * w + i1),
                at(j1 * w + i0),
                at(j1 * w + i1),
            ],
            f,
            g,
        }
    }

    /// The bilinear lookup at (u, v).
    #[inline]
    fn bilinear(&self, decode: &Decode, u: f32, v: f32, wrap: Wrap) -> [f32; 4] {
        let Corners {
            t: [a, b, c, d],
            f,
            g,
        } = self.corners(decode, u, v, wrap);
        std::array::from_fn(|k| {
            (a[k] * (1.0 - f) + b[k] * f) * (1.0 - g) + (c[k] * (1.0 - f) + d[k] * f) * g
        })
    }

    /// The height (mean of RGB) at (u, v) and its slope in (s, t) units: the bilinear
    /// interpolant's derivative, ((h_b − h_a)(1 − g) + (h_d − h_c)·g)·w and likewise along t.
    #[inline]
    fn height(&self, decode: &Decode, u: f32, v: f32, wrap: Wrap) -> [f32; 3] {
        let Corners { t, f, g } = self.corners(decode, u, v, wrap);
        let [a, b, c, d] = t.map(|x| (x[0] + x[1] + x[2]) / 3.0);
        let h = (a * (1.0 - f) + b * f) * (1.0 - g) + (c * (1.0 - f) + d * f) * g;
        let ds = ((b - a) * (1.0 - g) + (d - c) * g) * self.width as f32;
        let dt = ((c - a) * (1.0 - f) + (d - b) * f) * self.height as f32;
        [h, ds, dt]
    }

    /// The level above: each texel the mean of the (up to) 2 × 2 linear texels under it,
    /// stored as this level is.
    fn half(&self, decode: &Decode) -> Level {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mean = |i: usize, j: usize| -> [f32; 4] {
            let at = |di: usize, dj: usize| {
                let x = (2 * i + di).min(self.width - 1);
                let y = (2 * j + dj).min(self.height - 1);
                decode.texel(&self.texels, y * self.width + x)
            };
            let [a, b, c, d] = [at(0, 0), at(1, 0), at(0, 1), at(1, 1)];
            std::array::from_fn(|k| 0.25 * ((a[k] + b[k]) + (c[k] + d[k])))
        };
        let texels = match &self.texels {
            Texels::Bytes(_) => Texels::Bytes(
                (0..w * h)
                    .map(|k| {
                        let [r, g, b, a] = mean(k % w, k / w);
                        let alpha = (a * 255.0).round().clamp(0.0, 255.0) as u8;
                        [decode.encode(r), decode.encode(g), decode.encode(b), alpha]
                    })
                    .collect(),
            ),
            Texels::Floats(_) => Texels::Floats((0..w * h).map(|k| mean(k % w, k / w)).collect()),
        };
        Level {
            width: w,
            height: h,
            texels,
        }
    }
}

/// A texture: its pyramid, how its bytes decode and whether the image had alpha.
#[derive(Clone, Debug)]
pub struct Texture {
    levels: Vec<Level>,
    decode: Decode,
    /// True when the image had an alpha channel.
    pub has_alpha: bool,
}

impl Texture {
    /// A texture of `width` × `height` linear texels, given top row first (as images are
    /// stored), with its pyramid built. `None` for an empty image or a texel count that does
    /// not match.
    pub fn new(
        width: usize,
        height: usize,
        top_down: Vec<[f32; 4]>,
        has_alpha: bool,
    ) -> Option<Self> {
        let texels = bottom_up(width, height, top_down)?;
        let decode = Decode {
            rgb: Box::new(std::array::from_fn(|c| c as f32 / 255.0)),
        };
        Some(Self::build(
            width,
            height,
            Texels::Floats(texels),
            decode,
            has_alpha,
        ))
    }

    /// A texture of 8-bit texels, top row first, whose RGB bytes decode through `rgb` (an
    /// increasing table: sRGB or linear) and alpha as c/255; its levels are stored as bytes
    /// too, each the mean of the linear values under it encoded to the nearest byte.
    pub fn from_bytes(
        width: usize,
        height: usize,
        top_down: Vec<[u8; 4]>,
        rgb: [f32; 256],
        has_alpha: bool,
    ) -> Option<Self> {
        let texels = bottom_up(width, height, top_down)?;
        let decode = Decode { rgb: Box::new(rgb) };
        Some(Self::build(
            width,
            height,
            Texels::Bytes(texels),
            decode,
            has_alpha,
        ))
    }

    /// The pyramid over level 0.
    fn build(width: usize, height: usize, texels: Texels, decode: Decode, has_alpha: bool) -> Self {
        let mut levels = vec![Level {
            width,
            height,
            texels,
        }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = last.half(&decode);
            levels.push(next);
        }
        Texture {
            levels,
            decode,
            has_alpha,
        }
    }

    /// Width and height of the full image.
    pub fn size(&self) -> (usize, usize) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// Number of pyramid levels (1 for a 1 × 1 image).
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Bytes held by every level.
    pub fn bytes(&self) -> usize {
        let texel = |l: &Level| match &l.texels {
            Texels::Bytes(t) => t.len() * 4,
            Texels::Floats(t) => t.len() * 16,
        };
        self.levels.iter().map(texel).sum::<usize>() + 1024
    }

    /// The pyramid level a footprint `width` wide in (u, v) units reads: log2(width · √(w·h)).
    pub fn level_of(&self, width: f32) -> f32 {
        let (w, h) = self.size();
        (width * ((w * h) as f32).sqrt()).log2()
    }

    /// The bilinear lookup at (u, v) in the full image.
    pub fn bilinear(&self, u: f32, v: f32, wrap: Wrap) -> [f32; 4] {
        self.levels[0].bilinear(&self.decode, u, v, wrap)
    }

    /// The levels a lookup at `level` blends (clamped to the pyramid; NaN reads the full
    /// image) and the second one's weight.
    #[inline(always)]
    fn blend(&self, level: f32) -> (usize, f32) {
        let top = (self.levels.len() - 1) as f32;
        let level = if level > 0.0 { level.min(top) } else { 0.0 };
        let l0 = level.floor();
        (l0 as usize, level - l0)
    }

    /// The trilinear lookup at (u, v) at pyramid level `level` (clamped to the pyramid; NaN
    /// reads the full image).
    pub fn trilinear(&self, u: f32, v: f32, level: f32, wrap: Wrap) -> [f32; 4] {
        let (l0, t) = self.blend(level);
        let a = self.levels[l0].bilinear(&self.decode, u, v, wrap);
        if t == 0.0 {
            return a;
        }
        let b = self.levels[l0 + 1].bilinear(&self.decode, u, v, wrap);
        std::array::from_fn(|k| a[k] * (1.0 - t) + b[k] * t)
    }

    /// The height field's value and slope (h, ∂h/∂s, ∂h/∂t) at (u, v), at pyramid level
    /// `level` blended as [`Texture::trilinear`] does (`bilinear`: the full image alone).
    pub fn height(&self, u: f32, v: f32, level: f32, wrap: Wrap) -> [f32; 3] {
        let (l0, t) = self.blend(level);
        let a = self.levels[l0].height(&self.decode, u, v, wrap);
        if t == 0.0 {
            return a;
        }
        let b = self.levels[l0 + 1].height(&self.decode, u, v, wrap);
        std::array::from_fn(|k| a[k] * (1.0 - t) + b[k] * t)
    }
}

/// Rows reordered from top-down (as images are stored) to bottom-up; `None` for an empty image
/// or a texel count that does not match.
fn bottom_up<T: Copy>(width: usize, height: usize, top_down: Vec<T>) -> Option<Vec<T>> {
    if width == 0 || height == 0 || top_down.len() != width.checked_mul(height)? {
        return None;
    }
    let mut texels = Vec::with_capacity(top_down.len());
    for row in top_down.chunks_exact(width).rev() {
        texels.extend_from_slice(row);
    }
    Some(texels)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: usize, h: usize) -> Texture {
        let texels = (0..w * h)
            .map(|k| [(k % w) as f32, (k / w) as f32, 0.5, 1.0])
            .collect();
        Texture::new(w, h, texels, false).unwrap()
    }

    #[test]
    fn texel_centres_return_the_texel_and_rows_count_from_the_bottom() {
        let t = ramp(5, 3);
        for j in 0..3 {
            for i in 0..5 {
                let (u, v) = ((i as f32 + 0.5) / 5.0, (j as f32 + 0.5) / 3.0);
                let top_row = 2 - j; // the image's row, top first
                assert_eq!(
                    t.bilinear(u, v, Wrap::Repeat),
                    [i as f32, top_row as f32, 0.5, 1.0]
                );
            }
        }
        // Halfway between two texels is their mean; repeat wraps, clamp holds the edge.
        assert_eq!(t.bilinear(0.2, 0.5, Wrap::Repeat)[0], 0.5);
        assert_eq!(t.bilinear(0.0, 0.5, Wrap::Repeat)[0], 2.0);
        assert_eq!(t.bilinear(0.0, 0.5, Wrap::Clamp)[0], 0.0);
        assert_eq!(t.bilinear(1.3, 0.5, Wrap::Clamp)[0], 4.0);
        let (a, b) = (
            t.bilinear(1.25, 0.5, Wrap::Repeat),
            t.bilinear(0.25, 0.5, Wrap::Repeat),
        );
        assert_eq!(a, b);
        assert_eq!(t.bilinear(-0.75, 0.5, Wrap::Repeat), b);
        assert_eq!(
            t.bilinear(f32::NAN, 0.5, Wrap::Repeat),
            t.bilinear(0.0, 0.5, Wrap::Repeat)
        );
    }

    #[test]
    fn the_pyramid_halves_to_one_texel_that_is_the_mean() {
        let t = ramp(8, 4);
        assert_eq!(t.level_count(), 4); // 8×4, 4×2, 2×1, 1×1
        let top = t.trilinear(0.3, 0.7, 99.0, Wrap::Repeat);
        assert_eq!(top, [3.5, 1.5, 0.5, 1.0]);
        // Halfway between levels 0 and 1 at a texel centre of level 1: the blend of both.
        let (l0, l1) = (
            t.trilinear(0.125, 0.25, 0.0, Wrap::Repeat),
            t.trilinear(0.125, 0.25, 1.0, Wrap::Repeat),
        );
        let mid = t.trilinear(0.125, 0.25, 0.5, Wrap::Repeat);
        assert_eq!(mid[0], 0.5 * l0[0] + 0.5 * l1[0]);
        // 8 × 4 texels: √32 texels per unit of (u, v).
        assert!(t.level_of(1.0 / 32f32.sqrt()).abs() < 1e-6);
        assert!((t.level_of(4.0 / 32f32.sqrt()) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn a_height_ramp_has_its_slope_inside_and_wraps_at_the_edges() {
        // Heights 0, 1, …, 7 across 8 texels (the same in every channel and row).
        let texels = (0..8 * 2).map(|k| [(k % 8) as f32; 4]).collect();
        let t = Texture::new(8, 2, texels, false).unwrap();
        let [h, ds, dt] = t.height(3.75 / 8.0, 0.25, 0.0, Wrap::Repeat);
        assert_eq!((h, ds, dt), (3.25, 8.0, 0.0)); // 1 per texel, 8 texels per unit of s
        // Between the last texel and the first, the ramp wraps: from 7 back to 0.
        assert_eq!(t.height(0.0, 0.25, 0.0, Wrap::Repeat)[1], -7.0 * 8.0);
    }

    #[test]
    fn byte_textures_decode_by_their_table_and_keep_bytes_in_coarser_levels() {
        let srgb: [f32; 256] =
            std::array::from_fn(|c| crate::texture_load::srgb_to_linear(c as f64 / 255.0));
        // Two texels, black and white: their level-1 mean is linear ½, sRGB byte 188.
        let t = Texture::from_bytes(2, 1, vec![[0, 0, 0, 255], [255, 255, 255, 0]], srgb, true)
            .unwrap();
        assert_eq!(t.bilinear(0.25, 0.5, Wrap::Clamp), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(t.bilinear(0.75, 0.5, Wrap::Clamp), [1.0, 1.0, 1.0, 0.0]);
        let top = t.trilinear(0.5, 0.5, 1.0, Wrap::Clamp);
        assert_eq!(top[0], srgb[188]);
        assert!((top[0] - 0.5).abs() < 0.003 && (top[3] - 128.0 / 255.0).abs() < 1e-6);
        assert!(t.bytes() < 4 * 3 + 1100);
    }

    #[test]
    fn mismatched_or_empty_images_are_refused() {
        assert!(Texture::new(0, 3, vec![], false).is_none());
        assert!(Texture::new(2, 2, vec![[0.0; 4]; 3], false).is_none());
    }
}
