//! An image texture as a mip-map pyramid of linear RGBA texels, read by bilinear and trilinear
//! lookups (pbrt's `MIPMap`, isotropic).
//!
//! - Texel (i, j) of a w × h level has its centre at ((i + ½)/w, (j + ½)/h); v = 0 is the
//!   image's bottom row (OBJ's convention), so row j counts up from the bottom.
//! - Bilinear: x = s·w − ½ (s the coordinate wrapped into [0, 1)), i = ⌊x⌋, f = x − i, and the
//!   four texels around (x, y) weighted (1 − f)(1 − g), f(1 − g), (1 − f)g, fg; at a texel
//!   centre that is the texel itself.
//! - Level k + 1 is level k box-filtered to ⌈w/2⌉ × ⌈h/2⌉ (a level of odd size averages the
//!   last texels' box with what the edge repeats), down to 1 × 1.
//! - Trilinear: level λ (0 the full image, clamped to the pyramid) blends levels ⌊λ⌋ and ⌊λ⌋ + 1
//!   by λ's fraction. λ comes from the footprint: a lookup whose footprint spans `width` in
//!   (u, v) units reads level log2(width · √(w·h)), its width in texels (ray cones' Δ₀ term,
//!   ½·log2 of the texel area per unit of (u, v) area).
//! - Wrap: repeat (u mod 1) or clamp (to [0, 1]); NaN and infinities read as 0.
//! - Heights (a bump map: the mean of the image's RGB) come with their slope in (s, t) units,
//!   the bilinear interpolant's derivative from the same four texels, blended between levels
//!   as the values are: one lookup gives the filtered height and slope (exact on a ramp).
//! - Storage: colour images keep linear floats (decoded from sRGB once, exactly); data images
//!   (alpha, shininess) of 8 bits keep their bytes, read as c/255, their coarser levels the
//!   means rounded back to bytes; bump maps keep one float a texel, the mean of its RGB. All
//!   levels share one buffer, level after level, so that one index names any level's texel.
//!
//! The sixteen-lane lookups of a ray batch are in [`crate::texture_simd`].

use glam::Vec4;

/// How coordinates outside [0, 1] are read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// The texture repeats (the default).
    Repeat,
    /// The edge texels extend outwards.
    Clamp,
}

/// A coordinate brought into [0, 1]: its fraction (repeat) or clamped; NaN and infinities 0.
#[inline(always)]
pub(crate) fn wrap_coordinate(s: f32, wrap: Wrap) -> f32 {
    match wrap {
        Wrap::Repeat if s.is_finite() => s - s.floor(),
        Wrap::Clamp if s.is_finite() => s.clamp(0.0, 1.0),
        _ => 0.0,
    }
}

/// The two texel indices along an axis of `n` texels that x = s·n − ½ falls between (its
/// floor `i` given, a whole number in [−1, n] for s ∈ [0, 1]), each wrapped or clamped into
/// [0, n).
#[inline(always)]
pub(crate) fn indices(i: i32, n: usize, wrap: Wrap) -> (usize, usize) {
    let (i, last) = (i as i64, n as i64 - 1);
    let (i0, i1) = match wrap {
        Wrap::Repeat => (
            if i < 0 { last } else { i.min(last) },
            if i + 1 > last { 0 } else { i + 1 },
        ),
        Wrap::Clamp => (i.clamp(0, last), (i + 1).clamp(0, last)),
    };
    (i0 as usize, i1 as usize)
}

/// A pyramid's texels, level after level, each row-major from the bottom row up.
#[derive(Clone, Debug)]
enum Texels {
    /// An 8-bit data image: c/255.
    Bytes(Vec<[u8; 4]>),
    /// Linear values.
    Floats(Vec<[f32; 4]>),
    /// A height field: one value a texel (the mean of the image's RGB).
    Heights(Vec<f32>),
}

/// An 8-bit data texel as linear RGBA: c/255.
#[inline(always)]
fn byte_texel([r, g, b, a]: [u8; 4]) -> Vec4 {
    Vec4::new(r as f32, g as f32, b as f32, a as f32) / 255.0
}

/// A height texel as RGBA: the height in every colour channel, opaque.
#[inline(always)]
fn height_texel(h: f32) -> Vec4 {
    Vec4::new(h, h, h, 1.0)
}

/// The texels of four taps, written out (an array's `map` was not inlined).
#[inline(always)]
fn four(at: [usize; 4], texel: impl Fn(usize) -> Vec4) -> [Vec4; 4] {
    [texel(at[0]), texel(at[1]), texel(at[2]), texel(at[3])]
}

/// One level of the pyramid: its size and where its texels start in the pyramid's.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Level {
    pub width: usize,
    pub height: usize,
    /// The pyramid index of the level's first texel.
    pub offset: usize,
}

impl Texels {
    /// The number of texels.
    fn len(&self) -> usize {
        match self {
            Texels::Bytes(t) => t.len(),
            Texels::Floats(t) => t.len(),
            Texels::Heights(t) => t.len(),
        }
    }

    /// Texel `k` (a pyramid index) as linear RGBA.
    #[inline(always)]
    fn fetch(&self, k: usize) -> Vec4 {
        match self {
            Texels::Bytes(t) => byte_texel(t[k]),
            Texels::Floats(t) => Vec4::from_array(t[k]),
            Texels::Heights(t) => height_texel(t[k]),
        }
    }

    /// The level above `level` appended: each texel the mean of the (up to) 2 × 2 linear
    /// texels under it, stored as these are.
    fn push_half(&mut self, level: &Level) -> Level {
        let (w, h) = (level.width.div_ceil(2), level.height.div_ceil(2));
        let next = Level {
            width: w,
            height: h,
            offset: level.offset + level.width * level.height,
        };
        let mean = |k: usize| -> Vec4 {
            let (i, j) = (k % w, k / w);
            let at = |di: usize, dj: usize| {
                let x = (2 * i + di).min(level.width - 1);
                let y = (2 * j + dj).min(level.height - 1);
                self.fetch(level.offset + y * level.width + x)
            };
            ((at(0, 0) + at(1, 0)) + (at(0, 1) + at(1, 1))) * 0.25
        };
        let means: Vec<Vec4> = (0..w * h).map(mean).collect();
        match self {
            Texels::Bytes(t) => t.extend(means.iter().map(|m| {
                (*m * 255.0)
                    .round()
                    .clamp(Vec4::ZERO, Vec4::splat(255.0))
                    .to_array()
                    .map(|c| c as u8)
            })),
            Texels::Floats(t) => t.extend(means.iter().map(|m| m.to_array())),
            Texels::Heights(t) => t.extend(means.iter().map(|m| m.x)),
        }
        next
    }
}

/// The bilinear weights of (f, g): (1 − f)(1 − g), f(1 − g), (1 − f)g, fg.
#[inline(always)]
pub(crate) fn weights(f: f32, g: f32) -> [f32; 4] {
    [(1.0 - f) * (1.0 - g), f * (1.0 - g), (1.0 - f) * g, f * g]
}

/// A texture: its pyramid and whether the image had alpha.
#[derive(Clone, Debug)]
pub struct Texture {
    levels: Vec<Level>,
    /// Every level's texels, one buffer (so that one index names a texel of any level).
    texels: Texels,
    /// Each level's pyramid offset as an `i32`, for the sixteen-lane lookups; the table has
    /// room for the most levels there can be (32, for sides below 2³¹).
    offsets: [i32; 32],
    /// True when the image had an alpha channel.
    pub has_alpha: bool,
    /// True when the alpha channel holds a bump map's heights ([`Texture::with_heights`]).
    pub(crate) heights_in_alpha: bool,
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
        Some(Self::build(
            width,
            height,
            Texels::Floats(texels),
            has_alpha,
        ))
    }

    /// A texture of 8-bit data texels (each channel read as c/255), top row first; its levels
    /// are stored as bytes too, each the mean of the values under it rounded to a byte.
    pub fn from_bytes(
        width: usize,
        height: usize,
        top_down: Vec<[u8; 4]>,
        has_alpha: bool,
    ) -> Option<Self> {
        let texels = bottom_up(width, height, top_down)?;
        Some(Self::build(width, height, Texels::Bytes(texels), has_alpha))
    }

    /// A height field of `width` × `height` heights, top row first: one float a texel, its
    /// levels the means of the heights under them.
    pub fn heights(width: usize, height: usize, top_down: Vec<f32>) -> Option<Self> {
        let texels = bottom_up(width, height, top_down)?;
        Some(Self::build(width, height, Texels::Heights(texels), false))
    }

    /// The pyramid over level 0.
    fn build(width: usize, height: usize, mut texels: Texels, has_alpha: bool) -> Self {
        let mut levels = vec![Level {
            width,
            height,
            offset: 0,
        }];
        while let Some(&last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            levels.push(texels.push_half(&last));
        }
        // At most 2³⁰ texels in level 0 ([`bottom_up`]), so fewer than 2³¹ in the pyramid.
        let mut offsets = [0i32; 32];
        for (o, l) in offsets.iter_mut().zip(&levels) {
            *o = l.offset as i32;
        }
        Texture {
            levels,
            texels,
            offsets,
            has_alpha,
            heights_in_alpha: false,
        }
    }

    /// `colour`'s texels with `heights`' in their alpha channel, (r, g, b, h) in every level:
    /// a colour map and its bump map read by one load a tap. `None` unless `colour` keeps
    /// floats, `heights` is a height field and the images are the same size (so that their
    /// pyramids have the same levels, texel for texel).
    pub(crate) fn with_heights(colour: &Texture, heights: &Texture) -> Option<Texture> {
        let (Texels::Floats(c), Texels::Heights(h)) = (&colour.texels, &heights.texels) else {
            return None;
        };
        if colour.size() != heights.size() || c.len() != h.len() {
            return None;
        }
        let texels = c
            .iter()
            .zip(h)
            .map(|(c, &h)| [c[0], c[1], c[2], h])
            .collect();
        Some(Texture {
            levels: colour.levels.clone(),
            texels: Texels::Floats(texels),
            offsets: colour.offsets,
            has_alpha: false,
            heights_in_alpha: true,
        })
    }

    /// Width and height of the full image.
    pub fn size(&self) -> (usize, usize) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// Number of pyramid levels (1 for a 1 × 1 image).
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// The pyramid offset of each level as an `i32` (entries past the top level are 0).
    #[inline(always)]
    pub(crate) fn offsets(&self) -> &[i32; 32] {
        &self.offsets
    }

    /// The pyramid's texels, if it keeps them as RGBA floats.
    #[inline(always)]
    pub(crate) fn floats(&self) -> Option<&[[f32; 4]]> {
        match &self.texels {
            Texels::Floats(t) => Some(t),
            _ => None,
        }
    }

    /// The number of texels in the pyramid.
    #[inline(always)]
    pub(crate) fn texel_count(&self) -> usize {
        self.texels.len()
    }

    /// Bytes held by every level.
    pub fn bytes(&self) -> usize {
        match &self.texels {
            Texels::Bytes(t) => t.len() * 4,
            Texels::Floats(t) => t.len() * 16,
            Texels::Heights(t) => t.len() * 4,
        }
    }

    /// Texels per unit of (u, v), √(w·h): a footprint `width` wide in (u, v) units reads
    /// pyramid level log2(width · √(w·h)).
    pub fn texels_across(&self) -> f32 {
        let (w, h) = self.size();
        ((w * h) as f32).sqrt()
    }

    /// The levels a lookup at `level` blends (clamped to the pyramid; NaN reads the full
    /// image) and the second one's weight.
    #[inline(always)]
    fn blend_of(&self, level: f32) -> (usize, f32) {
        let top = (self.levels.len() - 1) as f32;
        let level = if level > 0.0 { level.min(top) } else { 0.0 };
        let l0 = level.floor();
        (l0 as usize, level - l0)
    }

    /// The four texels around (s, t) ∈ [0, 1]² in level `l` as pyramid indices (i0, j0),
    /// (i1, j0), (i0, j1), (i1, j1), and the weights (f, g) towards the second of each.
    fn taps(&self, l: usize, s: f32, t: f32, wrap: Wrap) -> ([usize; 4], f32, f32) {
        let Level {
            width: w,
            height: h,
            offset,
        } = self.levels[l];
        let x = s * w as f32 - 0.5;
        let y = t * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let ((i0, i1), (j0, j1)) = (indices(x0 as i32, w, wrap), indices(y0 as i32, h, wrap));
        let (r0, r1) = (offset + j0 * w, offset + j1 * w);
        ([r0 + i0, r0 + i1, r1 + i0, r1 + i1], x - x0, y - y0)
    }

    /// The weighted sum of four texels (pyramid indices): a·w₀ + b·w₁ + c·w₂ + d·w₃, the
    /// bilinear weights (1 − f)(1 − g), f(1 − g), (1 − f)g, fg.
    #[inline(always)]
    pub(crate) fn blend(&self, at: [usize; 4], weights: [f32; 4]) -> Vec4 {
        // The storage matched once for the four taps (`at.map` of a fetch was a call of its
        // own, and a match per texel).
        let [a, b, c, d] = match &self.texels {
            Texels::Bytes(t) => four(at, |k| byte_texel(t[k])),
            Texels::Floats(t) => four(at, |k| Vec4::from_array(t[k])),
            Texels::Heights(t) => four(at, |k| height_texel(t[k])),
        };
        a * weights[0] + b * weights[1] + c * weights[2] + d * weights[3]
    }

    /// [`Texture::blend`] without bounds checks.
    ///
    /// # Safety
    /// Every index of `at` must be below [`Texture::texel_count`].
    #[inline(always)]
    pub(crate) unsafe fn blend_unchecked(&self, at: [usize; 4], weights: [f32; 4]) -> Vec4 {
        // SAFETY: the caller's (each index is inside the buffer).
        let [a, b, c, d] = unsafe {
            match &self.texels {
                Texels::Bytes(t) => four(at, |k| byte_texel(*t.get_unchecked(k))),
                Texels::Floats(t) => four(at, |k| Vec4::from_array(*t.get_unchecked(k))),
                Texels::Heights(t) => four(at, |k| height_texel(*t.get_unchecked(k))),
            }
        };
        a * weights[0] + b * weights[1] + c * weights[2] + d * weights[3]
    }

    /// Texel `k`'s height (a pyramid index), the mean of its RGB, without bounds checks.
    ///
    /// # Safety
    /// `k` must be below [`Texture::texel_count`].
    #[inline(always)]
    pub(crate) unsafe fn height_unchecked(&self, k: usize) -> f32 {
        // SAFETY: the caller's.
        match &self.texels {
            Texels::Heights(t) => unsafe { *t.get_unchecked(k) },
            Texels::Bytes(t) => {
                let x = byte_texel(unsafe { *t.get_unchecked(k) });
                (x.x + x.y + x.z) / 3.0
            }
            Texels::Floats(t) => {
                let x = Vec4::from_array(unsafe { *t.get_unchecked(k) });
                (x.x + x.y + x.z) / 3.0
            }
        }
    }

    /// The bilinear lookup at (u, v) of level `l`.
    fn bilinear_at(&self, l: usize, u: f32, v: f32, wrap: Wrap) -> Vec4 {
        let (s, t) = (wrap_coordinate(u, wrap), wrap_coordinate(v, wrap));
        let (at, f, g) = self.taps(l, s, t, wrap);
        self.blend(at, weights(f, g))
    }

    /// The bilinear lookup at (u, v) in the full image.
    pub fn bilinear(&self, u: f32, v: f32, wrap: Wrap) -> [f32; 4] {
        self.bilinear_at(0, u, v, wrap).to_array()
    }

    /// The trilinear lookup at (u, v) at pyramid level `level` (clamped to the pyramid; NaN
    /// reads the full image).
    pub fn trilinear(&self, u: f32, v: f32, level: f32, wrap: Wrap) -> [f32; 4] {
        let (l0, t) = self.blend_of(level);
        let a = self.bilinear_at(l0, u, v, wrap);
        if t == 0.0 {
            return a.to_array();
        }
        let b = self.bilinear_at(l0 + 1, u, v, wrap);
        (a * (1.0 - t) + b * t).to_array()
    }
}

/// The most texels an image may have, 2³⁰ (32768 × 32768): its pyramid then has fewer than
/// 2³¹, so that the sixteen-lane lookups index every texel in 32 bits.
pub const MAX_TEXELS: usize = 1 << 30;

/// Rows reordered from top-down (as images are stored) to bottom-up; `None` for an empty image,
/// a texel count that does not match or more than [`MAX_TEXELS`].
fn bottom_up<T: Copy>(width: usize, height: usize, top_down: Vec<T>) -> Option<Vec<T>> {
    if width == 0 || height == 0 || top_down.len() != width.checked_mul(height)? {
        return None;
    }
    if top_down.len() > MAX_TEXELS {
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
        // The 1 × 1 level is the mean (read back to within the weights' rounding).
        let top = t.trilinear(0.3, 0.7, 99.0, Wrap::Repeat);
        for (got, want) in top.iter().zip([3.5, 1.5, 0.5, 1.0]) {
            assert!((got - want).abs() < 1e-6, "{top:?}");
        }
        // Halfway between levels 0 and 1 at a texel centre of level 1: the blend of both.
        let (l0, l1) = (
            t.trilinear(0.125, 0.25, 0.0, Wrap::Repeat),
            t.trilinear(0.125, 0.25, 1.0, Wrap::Repeat),
        );
        let mid = t.trilinear(0.125, 0.25, 0.5, Wrap::Repeat);
        assert_eq!(mid[0], 0.5 * l0[0] + 0.5 * l1[0]);
        // 8 × 4 texels: √32 texels per unit of (u, v).
        assert_eq!(t.texels_across(), 32f32.sqrt());
    }

    #[test]
    fn data_bytes_read_as_c_over_255_and_keep_bytes_in_coarser_levels() {
        // Two texels, 0 and 255: their level-1 mean is 127.5, kept as the byte 128.
        let t = Texture::from_bytes(2, 1, vec![[0, 0, 0, 255], [255, 51, 255, 0]], true).unwrap();
        assert_eq!(t.bilinear(0.25, 0.5, Wrap::Clamp), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(t.bilinear(0.75, 0.5, Wrap::Clamp), [1.0, 0.2, 1.0, 0.0]);
        let top = t.trilinear(0.5, 0.5, 1.0, Wrap::Clamp);
        assert_eq!(
            top,
            [128.0 / 255.0, 26.0 / 255.0, 128.0 / 255.0, 128.0 / 255.0]
        );
        assert_eq!(t.bytes(), 4 * 3);
    }

    #[test]
    fn mismatched_or_empty_images_are_refused() {
        assert!(Texture::new(0, 3, vec![], false).is_none());
        assert!(Texture::new(2, 2, vec![[0.0; 4]; 3], false).is_none());
    }
}
