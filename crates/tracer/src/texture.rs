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

/// One level of the pyramid.
#[derive(Clone, Debug)]
struct Level {
    width: usize,
    height: usize,
    /// Row-major from the bottom row up.
    texels: Vec<[f32; 4]>,
}

impl Level {
    /// The bilinear lookup at (u, v).
    #[inline]
    fn bilinear(&self, u: f32, v: f32, wrap: Wrap) -> [f32; 4] {
        let (w, h) = (self.width, self.height);
        let (i0, i1, f) = axis(u, w, wrap);
        let (j0, j1, g) = axis(v, h, wrap);
        let t = &self.texels;
        let (a, b) = (t[j0 * w + i0], t[j0 * w + i1]);
        let (c, d) = (t[j1 * w + i0], t[j1 * w + i1]);
        std::array::from_fn(|k| {
            (a[k] * (1.0 - f) + b[k] * f) * (1.0 - g) + (c[k] * (1.0 - f) + d[k] * f) * g
        })
    }

    /// The level above: each texel the mean of the (up to) 2 × 2 texels under it.
    fn half(&self) -> Level {
        let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
        let mut texels = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let at = |di: usize, dj: usize| {
                    let (x, y) = (
                        (2 * i + di).min(self.width - 1),
                        (2 * j + dj).min(self.height - 1),
                    );
                    self.texels[y * self.width + x]
                };
                let [a, b, c, d] = [at(0, 0), at(1, 0), at(0, 1), at(1, 1)];
                texels.push(std::array::from_fn(|k| {
                    0.25 * ((a[k] + b[k]) + (c[k] + d[k]))
                }));
            }
        }
        Level {
            width: w,
            height: h,
            texels,
        }
    }
}

/// A texture: its pyramid and how many channels the image had.
#[derive(Clone, Debug)]
pub struct Texture {
    levels: Vec<Level>,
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
        if width == 0 || height == 0 || top_down.len() != width.checked_mul(height)? {
            return None;
        }
        let mut texels = Vec::with_capacity(top_down.len());
        for row in top_down.chunks_exact(width).rev() {
            texels.extend_from_slice(row);
        }
        let mut levels = vec![Level {
            width,
            height,
            texels,
        }];
        while let Some(last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let next = last.half();
            levels.push(next);
        }
        Some(Texture { levels, has_alpha })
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
        self.levels.iter().map(|l| l.texels.len() * 16).sum()
    }

    /// The pyramid level a footprint `width` wide in (u, v) units reads: log2(width · √(w·h)).
    pub fn level_of(&self, width: f32) -> f32 {
        let (w, h) = self.size();
        (width * ((w * h) as f32).sqrt()).log2()
    }

    /// The bilinear lookup at (u, v) in the full image.
    pub fn bilinear(&self, u: f32, v: f32, wrap: Wrap) -> [f32; 4] {
        self.levels[0].bilinear(u, v, wrap)
    }

    /// The trilinear lookup at (u, v) at pyramid level `level` (clamped to the pyramid; NaN
    /// reads the full image).
    pub fn trilinear(&self, u: f32, v: f32, level: f32, wrap: Wrap) -> [f32; 4] {
        let top = (self.levels.len() - 1) as f32;
        let level = if level > 0.0 { level.min(top) } else { 0.0 };
        let l0 = level.floor();
        let t = level - l0;
        let a = self.levels[l0 as usize].bilinear(u, v, wrap);
        if t == 0.0 {
            return a;
        }
        let b = self.levels[l0 as usize + 1].bilinear(u, v, wrap);
        std::array::from_fn(|k| a[k] * (1.0 - t) + b[k] * t)
    }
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
    fn mismatched_or_empty_images_are_refused() {
        assert!(Texture::new(0, 3, vec![], false).is_none());
        assert!(Texture::new(2, 2, vec![[0.0; 4]; 3], false).is_none());
    }
}
