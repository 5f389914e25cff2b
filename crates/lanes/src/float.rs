//! The lane type: the arithmetic the lighting model, ray offsets, camera rays and hit
//! descriptions need, implemented for one `f32` and for sixteen lanes of `f32x16` with the same
//! rounding (IEEE operations, lane by lane). Powers are [`crate::pow`]'s, whose lanes do not
//! depend on one another, so a power is the same bits in either instance.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};
use wide::f32x16;

/// A float of one lane (`f32`) or of sixteen (`f32x16`), with its comparison mask.
pub trait Float:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The result of a comparison: `bool`, or a lane mask.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// `x` in every lane.
    fn splat(x: f32) -> Self;
    /// The square root, correctly rounded.
    fn sqrt(self) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// `f32::max` lane by lane (a NaN lane takes the other operand).
    fn max(self, other: Self) -> Self;
    /// `f32::clamp` lane by lane.
    fn clamp(self, lo: f32, hi: f32) -> Self;
    /// xᵉ lane by lane, with a per-lane exponent ([`crate::pow`]: `f32::powf` within one ULP,
    /// its special cases exactly).
    fn powf(self, e: Self) -> Self;
    /// The float `bits(self) + trunc(ulps)` as integers: moves `self` by that many ULPs
    /// (wrapping, as `i32::wrapping_add`; `trunc` saturating, as `as i32`).
    fn add_ulps(self, ulps: Self) -> Self;
    /// self < other.
    fn lt(self, other: Self) -> Self::Mask;
    /// self > other.
    fn gt(self, other: Self) -> Self::Mask;
    /// self ≥ other.
    fn ge(self, other: Self) -> Self::Mask;
    /// self == other.
    fn eq(self, other: Self) -> Self::Mask;
    /// Per lane, `a` where `m` holds and `b` elsewhere.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// True when `m` holds in some lane.
    fn any(m: Self::Mask) -> bool;
    /// The mask as bits, bit k for lane k.
    fn bits(m: Self::Mask) -> u32;
    /// The mask of the lanes set in `bits`.
    fn mask(bits: u32) -> Self::Mask;
    /// The value from lanes gathered into an array (the scalar instance reads lane 0).
    fn load(lanes: &[f32; 16]) -> Self;
}

impl Float for f32 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> Self {
        f32::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        crate::pow::pow([self], [e])[0]
    }
    #[inline(always)]
    fn add_ulps(self, ulps: Self) -> Self {
        f32::from_bits((self.to_bits() as i32).wrapping_add(ulps as i32) as u32)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn bits(m: bool) -> u32 {
        u32::from(m)
    }
    #[inline(always)]
    fn mask(bits: u32) -> bool {
        bits & 1 != 0
    }
    #[inline(always)]
    fn load(lanes: &[f32; 16]) -> Self {
        lanes[0]
    }
}

impl Float for f32x16 {
    type Mask = f32x16;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        f32x16::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32x16::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32x16::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        // f32::max: where self is NaN, other; the lanes agree with the scalar rule otherwise.
        let take_other = other.simd_gt(self) | self.is_nan();
        take_other.bitselect(other, self)
    }
    #[inline(always)]
    fn clamp(self, lo: f32, hi: f32) -> Self {
        // f32::clamp's two steps (a NaN lane stays NaN), on all lanes at once.
        let (lo, hi) = (f32x16::splat(lo), f32x16::splat(hi));
        let x = self.simd_lt(lo).bitselect(lo, self);
        x.simd_gt(hi).bitselect(hi, x)
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        f32x16::new(crate::pow::pow(self.to_array(), e.to_array()))
    }
    #[inline(always)]
    fn add_ulps(self, ulps: Self) -> Self {
        use wide::bytemuck::cast;
        let bits: wide::i32x16 = cast(self);
        cast(bits + ulps.trunc_int())
    }
    #[inline(always)]
    fn lt(self, other: Self) -> Self {
        self.simd_lt(other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> Self {
        self.simd_gt(other)
    }
    #[inline(always)]
    fn ge(self, other: Self) -> Self {
        self.simd_ge(other)
    }
    #[inline(always)]
    fn eq(self, other: Self) -> Self {
        self.simd_eq(other)
    }
    #[inline(always)]
    fn select(m: Self, a: Self, b: Self) -> Self {
        m.bitselect(a, b)
    }
    #[inline(always)]
    fn any(m: Self) -> bool {
        m.to_bitmask() != 0
    }
    #[inline(always)]
    fn bits(m: Self) -> u32 {
        m.to_bitmask()
    }
    #[inline(always)]
    fn mask(bits: u32) -> Self {
        crate::mask::lane_mask(bits)
    }
    #[inline(always)]
    fn load(lanes: &[f32; 16]) -> Self {
        f32x16::new(*lanes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Awkward values: signed zeros, NaN, infinities, tiny and huge magnitudes.
    const ODD: [f32; 16] = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        0.3,
        7e-39,
        -3e38,
        f32::NAN,
        f32::INFINITY,
        -f32::INFINITY,
        2.0,
        1e-7,
        65536.5,
        -0.25,
        0.999,
        3.0,
    ];

    fn wide(f: impl Fn(f32) -> f32) -> f32x16 {
        f32x16::new(ODD.map(f))
    }

    #[test]
    fn every_lane_of_the_wide_instance_is_the_scalar_operation() {
        let a = f32x16::new(ODD);
        let b = wide(|x| x * 0.5 - 1.0);
        let (ra, rb) = (a.to_array(), b.to_array());
        let same = |w: f32x16, s: &dyn Fn(f32, f32) -> f32| {
            let w = w.to_array();
            for k in 0..16 {
                assert_eq!(w[k].to_bits(), s(ra[k], rb[k]).to_bits(), "lane {k}");
            }
        };
        same(Float::max(a, b), &|x, y| Float::max(x, y));
        same(Float::max(b, a), &|x, y| Float::max(y, x));
        same(Float::sqrt(a), &|x, _| Float::sqrt(x));
        same(Float::abs(a), &|x, _| Float::abs(x));
        same(Float::powf(a.abs(), b), &|x, y| Float::powf(x.abs(), y));
        same(Float::clamp(a, 0.0, 1.0), &|x, _| Float::clamp(x, 0.0, 1.0));
        let steps = f32x16::splat(256.0) * b;
        same(Float::add_ulps(a, steps), &|x, y| {
            Float::add_ulps(x, 256.0 * y)
        });
        let m = Float::lt(a, b);
        same(<f32x16 as Float>::select(m, a, b), &|x, y| {
            <f32 as Float>::select(Float::lt(x, y), x, y)
        });
        for k in 0..16 {
            assert_eq!(<f32x16 as Float>::bits(m) >> k & 1 == 1, ra[k] < rb[k]);
        }
    }

    #[test]
    fn moving_by_ulps_steps_through_neighbouring_floats() {
        assert_eq!(
            Float::add_ulps(1.0f32, 1.0),
            f32::from_bits(1.0f32.to_bits() + 1)
        );
        assert_eq!(
            Float::add_ulps(1.0f32, -2.9),
            f32::from_bits(1.0f32.to_bits() - 2)
        );
        assert_eq!(
            Float::add_ulps(-1.0f32, 3.0),
            f32::from_bits((-1.0f32).to_bits() + 3)
        );
    }
}
