//! Sixteen texture lookups at once, one per lane of a ray batch ([`crate::texture`]'s rules):
//! the coordinates wrapped, the mip level clamped and split, the bilinear positions, weights and
//! the taps' texel indices in the pyramid's one buffer worked out for all lanes together in
//! SIMD; only the texel reads are lane by lane. The one-ray oracle reads through the same
//! functions with one lane in use, so both give the same bits.

use crate::texture::{Texture, Wrap};
use crate::texture_taps::tap_rows;

use lanes::{Float, lane_mask, lanes};
use wide::{f32x16, i32x16, u32x16};

/// Sixteen values per channel.
pub(crate) type Rows4 = [f32x16; 4];

/// Coordinates brought into [0, 1]: their fraction (repeat) or clamped; NaN and infinities 0.
#[inline(always)]
pub(crate) fn wrapped(s: f32x16, wrap: Wrap) -> f32x16 {
    let v = match wrap {
        Wrap::Repeat => s - s.floor(),
        Wrap::Clamp => s.max(f32x16::ZERO).min(f32x16::ONE),
    };
    f32x16::select(s.is_finite(), v, f32x16::ZERO)
}

/// log2 of each lane (NaN for negative lanes, −∞ for zero).
#[inline(always)]
pub(crate) fn log2(x: f32x16) -> f32x16 {
    x.ln() * f32x16::splat(std::f32::consts::LOG2_E)
}

/// Per lane, the two levels a lookup at `level` reads (the first clamped to the pyramid, NaN,
/// negative and −∞ reading the full image; the second the next one up, or the top again) and
/// the second level's weight.
#[inline(always)]
fn two_levels(t: &Texture, level: f32x16) -> (i32x16, i32x16, f32x16) {
    let top = t.level_count() as i32 - 1;
    let level = f32x16::select(
        level.gt(f32x16::ZERO),
        level.min(f32x16::splat(top as f32)),
        f32x16::ZERO,
    );
    let l0 = level.floor();
    // Whole numbers in [0, top]: the SIMD conversion is exact.
    let first = l0.trunc_int();
    let second = (first + i32x16::ONE).min(i32x16::splat(top));
    (first, second, level - l0)
}

/// Where the lanes read one of their two levels: per lane the level's size, the pyramid
/// indices of the four taps, (i0, j0), (i1, j0), (i0, j1), (i1, j1), and the bilinear
/// positions (f, g).
struct Place {
    width: f32x16,
    height: f32x16,
    at: [[i32; 16]; 4],
    f: f32x16,
    g: f32x16,
}

/// The two texel positions along an axis of `n` texels (per lane) that x = s·n − ½ falls
/// between, from its floor `i` (a whole number in [−1, n] for s ∈ [0, 1]), wrapped or clamped
/// into [0, n): [`crate::texture::indices`], sixteen lanes at once.
#[inline(always)]
fn axis(i: i32x16, n: i32x16, wrap: Wrap) -> (i32x16, i32x16) {
    let (last, next, zero) = (n - i32x16::ONE, i + i32x16::ONE, i32x16::ZERO);
    match wrap {
        Wrap::Repeat => (
            i.simd_lt(zero).bitselect(last, i.min(last)),
            next.simd_gt(last).bitselect(zero, next),
        ),
        Wrap::Clamp => (i.max(zero).min(last), next.max(zero).min(last)),
    }
}

/// The places of (s, t) in the lanes' levels `l`, each tap's index kept inside a pyramid of
/// `count` texels (they are by construction: levels clamped, coordinates wrapped; the clamp
/// makes the texel reads safe whatever the inputs, for less than a check costs).
#[inline(always)]
fn place(t: &Texture, l: i32x16, (s, tt): (f32x16, f32x16), wrap: Wrap, count: i32) -> Place {
    // Each level halves the one below, rounding up ([`Texture::new`]'s pyramid): level l of an
    // n-texel side has ⌈n / 2ˡ⌉ = ((n − 1) >> l) + 1 texels. A pyramid has at most 32 levels.
    let (w0, h0) = t.size();
    let shift: u32x16 = wide::bytemuck::cast(l);
    let columns = (i32x16::splat(w0 as i32 - 1) >> shift) + i32x16::ONE;
    let rows = (i32x16::splat(h0 as i32 - 1) >> shift) + i32x16::ONE;
    let offsets = t.offsets();
    let offset = level_offsets(offsets, l);
    let (width, height) = (columns.round_float(), rows.round_float());
    let half = f32x16::splat(0.5);
    let x = s * width - half;
    let y = tt * height - half;
    let (x0, y0) = (x.floor(), y.floor());
    // Whole numbers in [−1, n] (the coordinates are in [0, 1]): converted exactly.
    let (i0, i1) = axis(x0.trunc_int(), columns, wrap);
    let (j0, j1) = axis(y0.trunc_int(), rows, wrap);
    let (r0, r1) = (offset + j0 * columns, offset + j1 * columns);
    let last = i32x16::splat(count - 1);
    let inside = |v: i32x16| v.max(i32x16::ZERO).min(last).to_array();
    Place {
        width,
        height,
        at: [r0 + i0, r0 + i1, r1 + i0, r1 + i1].map(inside),
        f: x - x0,
        g: y - y0,
    }
}

/// Each lane's level offset in the pyramid, `offsets[l & 31]`: two AVX2 gathers where the
/// build has them, sixteen loads otherwise.
#[inline(always)]
fn level_offsets(offsets: &[i32; 32], l: i32x16) -> i32x16 {
    let l = l & i32x16::splat(31);
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        use std::arch::x86_64::*;
        // SAFETY: the build targets AVX2 (this block's cfg); every index is in 0..32, inside
        // the table; a pair of 256-bit registers is the sixteen lanes in order.
        unsafe {
            let [low, high] = std::mem::transmute::<i32x16, [__m256i; 2]>(l);
            let base = offsets.as_ptr();
            std::mem::transmute::<[__m256i; 2], i32x16>([
                _mm256_i32gather_epi32::<4>(base, low),
                _mm256_i32gather_epi32::<4>(base, high),
            ])
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
    {
        i32x16::new(l.to_array().map(|l| offsets[l as usize]))
    }
}

/// The four pyramid indices of lane k's place.
#[inline(always)]
fn taps(p: &Place, k: usize) -> [usize; 4] {
    [
        p.at[0][k] as usize,
        p.at[1][k] as usize,
        p.at[2][k] as usize,
        p.at[3][k] as usize,
    ]
}

/// The bilinear weights of a place, each times `scale`: (1 − f)(1 − g), f(1 − g), (1 − f)g, fg.
#[inline(always)]
fn weights(p: &Place, scale: f32x16) -> [[f32; 16]; 4] {
    let (f, g, one) = (p.f, p.g, f32x16::ONE);
    [
        ((one - f) * (one - g) * scale).to_array(),
        (f * (one - g) * scale).to_array(),
        ((one - f) * g * scale).to_array(),
        (f * g * scale).to_array(),
    ]
}

/// Where sixteen lookups read a pyramid: the places in both of their levels and the second
/// level's weight (the lanes whose weight is above 0 read it). Two textures of one size read at
/// the same (s, t) and level have the same placement.
struct Placement {
    a: Place,
    b: Place,
    frac: f32x16,
    second: u32,
}

/// The placement of the lanes of `mask` at (s, t), wrapped, at pyramid level `level`, its taps
/// inside a pyramid of `count` texels.
#[inline(always)]
fn placement(
    t: &Texture,
    (s, tt): (f32x16, f32x16),
    level: f32x16,
    wrap: Wrap,
    mask: u32,
    count: usize,
) -> Placement {
    let st = (wrapped(s, wrap), wrapped(tt, wrap));
    let (l0, l1, frac) = two_levels(t, level);
    assert!(
        (1..=i32::MAX as usize).contains(&count),
        "a pyramid of {count} texels"
    );
    let count = count as i32;
    let (a, b) = (place(t, l0, st, wrap, count), place(t, l1, st, wrap, count));
    Placement {
        a,
        b,
        frac,
        second: f32x16::bits(frac.gt(f32x16::ZERO)) & mask,
    }
}

/// The taps of each lane's two levels, with the bilinear weights times (1 − λ's fraction) and
/// the fraction: `each(k, first level's taps and weights, second's if read)`.
#[inline(always)]
fn each_lane(
    p: &Placement,
    mask: u32,
    mut each: impl FnMut(usize, ([usize; 4], [f32; 4]), Option<([usize; 4], [f32; 4])>),
) {
    let (wa, wb) = (weights(&p.a, f32x16::ONE - p.frac), weights(&p.b, p.frac));
    for k in lanes(mask) {
        let first = (taps(&p.a, k), [wa[0][k], wa[1][k], wa[2][k], wa[3][k]]);
        let second = (p.second & (1 << k) != 0)
            .then(|| (taps(&p.b, k), [wb[0][k], wb[1][k], wb[2][k], wb[3][k]]));
        each(k, first, second);
    }
}

/// The trilinear lookups of the lanes of `mask` at (s, t), wrapped, at pyramid level `level`:
/// each lane's eight taps weighted by their bilinear weights times (1 − λ's fraction) and the
/// fraction, and summed in one pass (a lane whose fraction is 0 reads one level).
pub(crate) fn trilinear(
    t: &Texture,
    st: (f32x16, f32x16),
    level: f32x16,
    wrap: Wrap,
    mask: u32,
) -> Rows4 {
    let p = placement(t, st, level, wrap, mask, t.texel_count());
    if let Some(texels) = t.floats() {
        // SAFETY: `placement` kept every lane's taps, used or not, inside the texels.
        return unsafe { float_levels(texels, &p, mask) }.0;
    }
    let mut v = [[0.0f32; 16]; 4];
    each_lane(&p, mask, |k, first, second| {
        // SAFETY: `placement` kept every tap inside the pyramid's texels.
        put_texel(&mut v, k, unsafe { blend_two(t, first, second) });
    });
    v.map(f32x16::new)
}

/// A lane's value from its first level's taps, plus its second level's if it reads one.
///
/// # Safety
/// Every tap must be a texel of `t`.
#[inline(always)]
unsafe fn blend_two(
    t: &Texture,
    (at, w): ([usize; 4], [f32; 4]),
    second: Option<([usize; 4], [f32; 4])>,
) -> glam::Vec4 {
    // SAFETY: the caller's.
    let mut sum = unsafe { t.blend_unchecked(at, w) };
    if let Some((at, w)) = second {
        // SAFETY: the caller's.
        sum += unsafe { t.blend_unchecked(at, w) };
    }
    sum
}

/// Lane k's value straight into the channels' rows (indexing a Vec4 by a variable channel is a
/// match).
#[inline(always)]
fn put_texel(v: &mut [[f32; 16]; 4], k: usize, sum: glam::Vec4) {
    let [r, g, b, a] = sum.to_array();
    (v[0][k], v[1][k], v[2][k], v[3][k]) = (r, g, b, a);
}

/// Heights (the mean of RGB) and their slopes (h, ∂h/∂s, ∂h/∂t) at a place, from its four
/// corners' heights: the bilinear interpolant and its derivative,
/// ((h_b − h_a)(1 − g) + (h_d − h_c)·g)·w and ((h_c − h_a)(1 − f) + (h_d − h_b)·f)·h.
#[inline(always)]
fn slopes(p: &Place, corners: &[f32x16; 4]) -> [f32x16; 3] {
    let [a, b, c, d] = *corners;
    let (f, g, one) = (p.f, p.g, f32x16::ONE);
    let h = (a * (one - f) + b * f) * (one - g) + (c * (one - f) + d * f) * g;
    let ds = ((b - a) * (one - g) + (d - c) * g) * p.width;
    let dt = ((c - a) * (one - f) + (d - b) * f) * p.height;
    [h, ds, dt]
}

/// The corners' heights of one level's taps, into lane k of `corners`.
///
/// # Safety
/// Every tap must be a texel of `t`.
#[inline(always)]
unsafe fn put_heights(corners: &mut [[f32; 16]; 4], k: usize, t: &Texture, at: [usize; 4]) {
    for (c, &i) in corners.iter_mut().zip(&at) {
        // SAFETY: the caller's.
        c[k] = unsafe { t.height_unchecked(i) };
    }
}

/// The heights and slopes of a placement's corners, blended between levels as [`trilinear`]
/// blends values.
#[inline(always)]
fn blend_slopes(p: &Placement, ca: &[f32x16; 4], cb: &[f32x16; 4]) -> [f32x16; 3] {
    let ha = slopes(&p.a, ca);
    if p.second == 0 {
        return ha;
    }
    let hb = slopes(&p.b, cb);
    std::array::from_fn(|c| ha[c] * (f32x16::ONE - p.frac) + hb[c] * p.frac)
}

/// The heights and slopes (h, ∂h/∂s, ∂h/∂t) of the lanes of `mask`, blended between levels as
/// [`trilinear`] blends values.
pub(crate) fn trilinear_heights(
    t: &Texture,
    st: (f32x16, f32x16),
    level: f32x16,
    wrap: Wrap,
    mask: u32,
) -> [f32x16; 3] {
    let p = placement(t, st, level, wrap, mask, t.texel_count());
    let (mut ca, mut cb) = ([[0.0f32; 16]; 4], [[0.0f32; 16]; 4]);
    each_lane(&p, mask, |k, (at, _), second| {
        // SAFETY: `placement` kept every tap inside the pyramid's texels.
        unsafe { put_heights(&mut ca, k, t, at) };
        if let Some((at, _)) = second {
            // SAFETY: as above.
            unsafe { put_heights(&mut cb, k, t, at) };
        }
    });
    blend_slopes(&p, &ca.map(f32x16::new), &cb.map(f32x16::new))
}

/// [`trilinear`] of `colour` and [`trilinear_heights`] of `heights`, a texture of the same
/// size, at the same (s, t) and level (a colour map and its bump map, as MTL files pair them):
/// the placement and each lane's taps worked out once for both, the same values.
pub(crate) fn trilinear_with_heights(
    colour: &Texture,
    heights: &Texture,
    st: (f32x16, f32x16),
    level: f32x16,
    wrap: Wrap,
    mask: u32,
) -> (Rows4, [f32x16; 3]) {
    assert_eq!(colour.size(), heights.size(), "one placement for two sizes");
    // Pyramids over images of one size have the same levels: the same indices name the same
    // places in both.
    let count = colour.texel_count().min(heights.texel_count());
    let p = placement(colour, st, level, wrap, mask, count);
    let mut v = [[0.0f32; 16]; 4];
    let (mut ca, mut cb) = ([[0.0f32; 16]; 4], [[0.0f32; 16]; 4]);
    each_lane(&p, mask, |k, first, second| {
        // SAFETY: `placement` kept every tap inside both pyramids' texels.
        unsafe {
            put_texel(&mut v, k, blend_two(colour, first, second));
            put_heights(&mut ca, k, heights, first.0);
            if let Some((at, _)) = second {
                put_heights(&mut cb, k, heights, at);
            }
        }
    });
    let (ca, cb) = (ca.map(f32x16::new), cb.map(f32x16::new));
    (v.map(f32x16::new), blend_slopes(&p, &ca, &cb))
}

/// [`trilinear_with_heights`] of a texture that holds both ([`Texture::with_heights`]): its
/// RGB the colour map's, its alpha the heights, one load a tap for both; the same values. The
/// taps of all sixteen lanes are read into rows ([`tap_rows`]) and blended there, a level at a
/// time (the second only if some lane reads it), in the order a lane-by-lane blend takes.
pub(crate) fn trilinear_rgbh(
    t: &Texture,
    st: (f32x16, f32x16),
    level: f32x16,
    wrap: Wrap,
    mask: u32,
) -> (Rows4, [f32x16; 3]) {
    debug_assert!(t.heights_in_alpha, "a texture with heights in its alpha");
    let texels = t.floats().expect("heights in the alpha of float texels");
    let p = placement(t, st, level, wrap, mask, texels.len());
    // SAFETY: `placement` kept every lane's taps, used or not, inside the texels.
    let (v, ra, rb) = unsafe { float_levels(texels, &p, mask) };
    let cb = rb.map_or([f32x16::ZERO; 4], |rb| corner_heights(&rb, p.second));
    (v, blend_slopes(&p, &corner_heights(&ra, mask), &cb))
}

/// A placement's lookups in a pyramid of float texels: the lanes' values (0 outside `mask`,
/// [`two_level_sum`]) and each level's taps' fourth channel, the second level read only if
/// some lane reads it.
///
/// # Safety
/// Every lane's taps of both levels must be texels of `texels`.
#[inline(always)]
unsafe fn float_levels(
    texels: &[[f32; 4]],
    p: &Placement,
    mask: u32,
) -> (Rows4, [f32x16; 4], Option<[f32x16; 4]>) {
    // SAFETY: the caller's.
    let (va, ra) = unsafe { level_rows(texels, &p.a, f32x16::ONE - p.frac) };
    if p.second == 0 {
        return (two_level_sum(p, &va, None, mask), ra, None);
    }
    // SAFETY: the caller's.
    let (vb, rb) = unsafe { level_rows(texels, &p.b, p.frac) };
    (two_level_sum(p, &va, Some(&vb), mask), ra, Some(rb))
}

/// One level's blend of the taps at `place`, its bilinear weights times `scale` (in the order
/// [`Texture::blend_unchecked`] takes), and the taps' fourth channel.
///
/// # Safety
/// Every lane's taps must be texels of `texels`.
#[inline(always)]
unsafe fn level_rows(texels: &[[f32; 4]], place: &Place, scale: f32x16) -> (Rows4, [f32x16; 4]) {
    let (f, g, one) = (place.f, place.g, f32x16::ONE);
    let w = [
        (one - f) * (one - g) * scale,
        f * (one - g) * scale,
        (one - f) * g * scale,
        f * g * scale,
    ];
    // SAFETY: the caller's.
    let rows = unsafe { tap_rows(texels, &place.at) };
    let v = std::array::from_fn(|c| {
        rows[0][c] * w[0] + rows[1][c] * w[1] + rows[2][c] * w[2] + rows[3][c] * w[3]
    });
    (v, rows.map(|tap| tap[3]))
}

/// The taps' alphas (the heights of [`Texture::with_heights`]), 0 outside the lanes of `keep`.
#[inline(always)]
fn corner_heights(alphas: &[f32x16; 4], keep: u32) -> [f32x16; 4] {
    let on = lane_mask(keep);
    alphas.map(|a| on.bitselect(a, f32x16::ZERO))
}

/// The sixteen lanes' values from a placement's first level `va`, plus the second level's `vb`
/// where a lane reads it (`Placement::second`), 0 outside `mask`: what [`blend_two`] gives.
#[inline(always)]
fn two_level_sum(p: &Placement, va: &Rows4, vb: Option<&Rows4>, mask: u32) -> Rows4 {
    let on = lane_mask(mask);
    let two = lane_mask(p.second);
    std::array::from_fn(|c| {
        let v = vb.map_or(va[c], |vb| two.bitselect(va[c] + vb[c], va[c]));
        on.bitselect(v, f32x16::ZERO)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_lanes_read_what_the_one_lane_lookup_reads() {
        let texels = (0..7 * 5)
            .map(|k| [(k * 7 % 11) as f32, (k % 7) as f32, 1.0, 0.5])
            .collect();
        let t = Texture::new(7, 5, texels, false).unwrap();
        let s = f32x16::new(std::array::from_fn(|k| -0.7 + 0.13 * k as f32));
        let tt = f32x16::new(std::array::from_fn(|k| 0.05 + 0.29 * k as f32));
        let level = f32x16::new(std::array::from_fn(|k| -1.0 + 0.37 * k as f32));
        for wrap in [Wrap::Repeat, Wrap::Clamp] {
            let rows = trilinear(&t, (s, tt), level, wrap, 0xffff);
            for k in 0..16 {
                let one = t.trilinear(s.to_array()[k], tt.to_array()[k], level.to_array()[k], wrap);
                for c in 0..4 {
                    let got = rows[c].to_array()[k];
                    assert!(
                        (got - one[c]).abs() < 1e-5,
                        "lane {k} channel {c}: {got} vs {}",
                        one[c]
                    );
                }
            }
        }
    }

    /// A 9 × 6 colour map and a height field of its size, and sixteen lanes' (s, t) and levels
    /// (below, inside and above the pyramid, whole and between two).
    fn pair() -> (Texture, Texture, (f32x16, f32x16), f32x16) {
        let colour = (0..9 * 6)
            .map(|k| [(k * 5 % 13) as f32, (k % 4) as f32, 0.25 * k as f32, 1.0])
            .collect();
        let colour = Texture::new(9, 6, colour, false).unwrap();
        let heights =
            Texture::heights(9, 6, (0..9 * 6).map(|k| (k * k % 17) as f32).collect()).unwrap();
        let s = f32x16::new(std::array::from_fn(|k| -0.4 + 0.17 * k as f32));
        let tt = f32x16::new(std::array::from_fn(|k| 0.9 - 0.21 * k as f32));
        let level = f32x16::new(std::array::from_fn(|k| -0.5 + 0.45 * k as f32));
        (colour, heights, (s, tt), level)
    }

    /// Rows as their bits.
    fn bits(r: &[f32x16]) -> Vec<[u32; 16]> {
        r.iter().map(|v| v.to_array().map(f32::to_bits)).collect()
    }

    #[test]
    fn a_colour_map_and_its_bump_map_read_together_give_what_each_gives_alone() {
        let (colour, heights, st, level) = pair();
        let both = Texture::with_heights(&colour, &heights).unwrap();
        for wrap in [Wrap::Repeat, Wrap::Clamp] {
            for mask in [0xffff, 0b1010_0110_0001_1001, 1] {
                let (c, h) = trilinear_with_heights(&colour, &heights, st, level, wrap, mask);
                let alone_c = trilinear(&colour, st, level, wrap, mask);
                let alone_h = trilinear_heights(&heights, st, level, wrap, mask);
                assert_eq!(bits(&c), bits(&alone_c), "{wrap:?} {mask:#x}: colours");
                assert_eq!(bits(&h), bits(&alone_h), "{wrap:?} {mask:#x}: heights");
                // One texture of (r, g, b, h) texels: the same RGB and heights.
                let (c2, h2) = trilinear_rgbh(&both, st, level, wrap, mask);
                assert_eq!(
                    bits(&c2[..3]),
                    bits(&c[..3]),
                    "{wrap:?} {mask:#x}: rgbh colours"
                );
                assert_eq!(bits(&h2), bits(&h), "{wrap:?} {mask:#x}: rgbh heights");
            }
        }
        // Only a float colour map and a height field of its size pair up.
        let small = Texture::heights(3, 2, vec![0.0; 6]).unwrap();
        assert!(Texture::with_heights(&colour, &small).is_none());
        assert!(Texture::with_heights(&heights, &heights).is_none());
    }

    #[test]
    fn a_height_ramp_has_its_slope_inside_and_wraps_at_the_edges() {
        // Heights 0, 1, …, 7 across 8 texels (the same in every channel and row).
        let texels = (0..8 * 2).map(|k| [(k % 8) as f32; 4]).collect();
        let t = Texture::new(8, 2, texels, false).unwrap();
        let at = |s: f32| {
            let h = trilinear_heights(
                &t,
                (f32x16::splat(s), f32x16::splat(0.25)),
                f32x16::ZERO,
                Wrap::Repeat,
                1,
            );
            h.map(|r| r.to_array()[0])
        };
        assert_eq!(at(3.75 / 8.0), [3.25, 8.0, 0.0]); // 1 per texel, 8 texels per unit of s
        // Between the last texel and the first, the ramp wraps: from 7 back to 0.
        assert_eq!(at(0.0)[1], -7.0 * 8.0);
        assert!((log2(f32x16::splat(8.0)).to_array()[0] - 3.0).abs() < 1e-6);
    }
}
