//! Sixteen texture lookups at once, one per lane of a ray batch ([`crate::texture`]'s rules):
//! the coordinates wrapped, the mip level clamped and split, the bilinear positions and
//! weights worked out for all lanes together; only the texel reads are lane by lane. The
//! one-ray oracle reads through the same functions with one lane in use, so both give the same
//! bits.

use crate::texture::{Level, Texture, Wrap, indices};

use lanes::{Float, lanes};
use wide::f32x16;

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

/// Per lane, the first level a lookup at `level` reads (clamped to the pyramid; NaN, negative
/// and −∞ read the full image) and the second level's weight.
#[inline(always)]
fn split_levels(t: &Texture, level: f32x16) -> ([usize; 16], f32x16) {
    let top = f32x16::splat((t.level_count() - 1) as f32);
    let level = f32x16::select(level.gt(f32x16::ZERO), level.min(top), f32x16::ZERO);
    let l0 = level.floor();
    // Whole numbers in [0, top]: the SIMD conversion is exact.
    let l = l0.trunc_int().to_array();
    (std::array::from_fn(|k| l[k] as usize), level - l0)
}

/// Where the lanes of `mask` read one of their two levels: per lane the level, its size, the
/// floor of the texel position (x0, y0) and the bilinear positions (f, g).
struct Place {
    level: [usize; 16],
    width: f32x16,
    height: f32x16,
    /// The level's width and height in texels.
    columns: [i32; 16],
    rows: [i32; 16],
    x0: [i32; 16],
    y0: [i32; 16],
    f: f32x16,
    g: f32x16,
}

/// The places of (s, t) in the lanes' levels `l`.
#[inline(always)]
fn place(t: &Texture, l: [usize; 16], (s, tt): (f32x16, f32x16)) -> Place {
    // Each level halves the one below, rounding up ([`Texture::new`]'s pyramid): level l of an
    // n-texel side has ⌈n / 2ˡ⌉ = ((n − 1) >> l) + 1 texels, worked out for all sixteen lanes at
    // once. Sides are below 2³¹, so there are at most 32 levels and l ≤ 31 fits an i32 shift.
    let (w0, h0) = t.size();
    let (w0, h0) = (w0 as i32, h0 as i32);
    let (mut columns, mut rows) = ([1i32; 16], [1i32; 16]);
    for k in 0..16 {
        let shift = l[k] as u32;
        columns[k] = ((w0 - 1) >> shift) + 1;
        rows[k] = ((h0 - 1) >> shift) + 1;
    }
    let (width, height) = (
        f32x16::new(columns.map(|c| c as f32)),
        f32x16::new(rows.map(|r| r as f32)),
    );
    let half = f32x16::splat(0.5);
    let x = s * width - half;
    let y = tt * height - half;
    let (x0, y0) = (x.floor(), y.floor());
    Place {
        level: l,
        width,
        height,
        columns,
        rows,
        // Whole numbers in [−1, n] (the coordinates are in [0, 1]): converted exactly.
        x0: x0.trunc_int().to_array(),
        y0: y0.trunc_int().to_array(),
        f: x - x0,
        g: y - y0,
    }
}

/// The four texel indices of lane k's place.
#[inline(always)]
fn taps<'t>(t: &'t Texture, p: &Place, k: usize, wrap: Wrap) -> (&'t Level, [usize; 4]) {
    let level = t.level(p.level[k]);
    let (w, h) = (p.columns[k] as usize, p.rows[k] as usize);
    let ((i0, i1), (j0, j1)) = (indices(p.x0[k], w, wrap), indices(p.y0[k], h, wrap));
    (level, [j0 * w + i0, j0 * w + i1, j1 * w + i0, j1 * w + i1])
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

/// The lanes' two levels (the second the next one up, or the top again) and the second's weight.
#[inline(always)]
fn two_levels(t: &Texture, level: f32x16) -> ([usize; 16], [usize; 16], f32x16) {
    let (l0, frac) = split_levels(t, level);
    let top = t.level_count() - 1;
    (l0, l0.map(|l| (l + 1).min(top)), frac)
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

/// The placement of the lanes of `mask` at (s, t), wrapped, at pyramid level `level`.
#[inline(always)]
fn placement(
    t: &Texture,
    (s, tt): (f32x16, f32x16),
    level: f32x16,
    wrap: Wrap,
    mask: u32,
) -> Placement {
    let st = (wrapped(s, wrap), wrapped(tt, wrap));
    let (l0, l1, frac) = two_levels(t, level);
    Placement {
        a: place(t, l0, st),
        b: place(t, l1, st),
        frac,
        second: f32x16::bits(frac.gt(f32x16::ZERO)) & mask,
    }
}

/// The eight taps of each lane's two levels, with the bilinear weights times (1 − λ's fraction)
/// and the fraction: `each(k, first level and taps, its weights, second level and taps and
/// weights if read)`.
#[inline(always)]
fn each_lane<'t>(
    t: &'t Texture,
    p: &Placement,
    wrap: Wrap,
    mask: u32,
    mut each: impl FnMut(
        usize,
        (&'t Level, [usize; 4], [f32; 4]),
        Option<(&'t Level, [usize; 4], [f32; 4])>,
    ),
) {
    let (wa, wb) = (weights(&p.a, f32x16::ONE - p.frac), weights(&p.b, p.frac));
    for k in lanes(mask) {
        let (level, at) = taps(t, &p.a, k, wrap);
        let first = (level, at, [wa[0][k], wa[1][k], wa[2][k], wa[3][k]]);
        let second = (p.second & (1 << k) != 0).then(|| {
            let (level, at) = taps(t, &p.b, k, wrap);
            (level, at, [wb[0][k], wb[1][k], wb[2][k], wb[3][k]])
        });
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
    let p = placement(t, st, level, wrap, mask);
    let mut v = [[0.0f32; 16]; 4];
    each_lane(t, &p, wrap, mask, |k, (level, at, w), second| {
        put_texel(&mut v, k, blend_two((level, at, w), second));
    });
    v.map(f32x16::new)
}

/// A lane's value from its first level's taps, plus its second level's if it reads one.
#[inline(always)]
fn blend_two(
    (level, at, w): (&Level, [usize; 4], [f32; 4]),
    second: Option<(&Level, [usize; 4], [f32; 4])>,
) -> glam::Vec4 {
    let mut sum = level.blend(at, w);
    if let Some((level, at, w)) = second {
        sum += level.blend(at, w);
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
fn slopes(p: &Place, corners: &[[f32; 16]; 4]) -> [f32x16; 3] {
    let [a, b, c, d] = corners.map(f32x16::new);
    let (f, g, one) = (p.f, p.g, f32x16::ONE);
    let h = (a * (one - f) + b * f) * (one - g) + (c * (one - f) + d * f) * g;
    let ds = ((b - a) * (one - g) + (d - c) * g) * p.width;
    let dt = ((c - a) * (one - f) + (d - b) * f) * p.height;
    [h, ds, dt]
}

/// The corners' heights of one level's taps, into lane k of `corners`.
#[inline(always)]
fn put_heights(corners: &mut [[f32; 16]; 4], k: usize, level: &Level, at: [usize; 4]) {
    for (c, &i) in corners.iter_mut().zip(&at) {
        c[k] = level.height_at(i);
    }
}

/// The heights and slopes of a placement's corners, blended between levels as [`trilinear`]
/// blends values.
#[inline(always)]
fn blend_slopes(p: &Placement, ca: &[[f32; 16]; 4], cb: &[[f32; 16]; 4]) -> [f32x16; 3] {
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
    let p = placement(t, st, level, wrap, mask);
    let (mut ca, mut cb) = ([[0.0f32; 16]; 4], [[0.0f32; 16]; 4]);
    each_lane(t, &p, wrap, mask, |k, (level, at, _), second| {
        put_heights(&mut ca, k, level, at);
        if let Some((level, at, _)) = second {
            put_heights(&mut cb, k, level, at);
        }
    });
    blend_slopes(&p, &ca, &cb)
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
    let p = placement(colour, st, level, wrap, mask);
    let mut v = [[0.0f32; 16]; 4];
    let (mut ca, mut cb) = ([[0.0f32; 16]; 4], [[0.0f32; 16]; 4]);
    each_lane(colour, &p, wrap, mask, |k, first, second| {
        put_texel(&mut v, k, blend_two(first, second));
        // The same level numbers and texel indices in the height field's pyramid.
        put_heights(&mut ca, k, heights.level(p.a.level[k]), first.1);
        if let Some((_, at, _)) = second {
            put_heights(&mut cb, k, heights.level(p.b.level[k]), at);
        }
    });
    (v.map(f32x16::new), blend_slopes(&p, &ca, &cb))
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

    #[test]
    fn a_colour_map_and_its_bump_map_read_together_give_what_each_gives_alone() {
        let colour = (0..9 * 6)
            .map(|k| [(k * 5 % 13) as f32, (k % 4) as f32, 0.25 * k as f32, 1.0])
            .collect();
        let colour = Texture::new(9, 6, colour, false).unwrap();
        let heights =
            Texture::heights(9, 6, (0..9 * 6).map(|k| (k * k % 17) as f32).collect()).unwrap();
        let s = f32x16::new(std::array::from_fn(|k| -0.4 + 0.17 * k as f32));
        let tt = f32x16::new(std::array::from_fn(|k| 0.9 - 0.21 * k as f32));
        // Levels below, inside and above the pyramid, whole and between two.
        let level = f32x16::new(std::array::from_fn(|k| -0.5 + 0.45 * k as f32));
        let bits = |r: &[f32x16]| {
            r.iter()
                .map(|v| v.to_array().map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        for wrap in [Wrap::Repeat, Wrap::Clamp] {
            for mask in [0xffff, 0b1010_0110_0001_1001, 1] {
                let (c, h) = trilinear_with_heights(&colour, &heights, (s, tt), level, wrap, mask);
                let alone_c = trilinear(&colour, (s, tt), level, wrap, mask);
                let alone_h = trilinear_heights(&heights, (s, tt), level, wrap, mask);
                assert_eq!(bits(&c), bits(&alone_c), "{wrap:?} {mask:#x}: colours");
                assert_eq!(bits(&h), bits(&alone_h), "{wrap:?} {mask:#x}: heights");
            }
        }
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
