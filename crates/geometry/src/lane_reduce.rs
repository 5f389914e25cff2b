//! Reductions over a packet's sixteen lanes: the largest or smallest lane, and the bounds of the
//! valid rays' origins and directions ([`RayRange`]) exactly as adding them one by one gives.

use crate::PACKET;
use crate::frustum::RayRange;
use wide::f32x16;

/// A lane mask with every lane set.
pub(crate) const ALL: f32x16 = f32x16::splat(f32::from_bits(u32::MAX));

/// The largest of the sixteen lanes (never NaN here).
#[inline(always)]
pub(crate) fn lanes_max(v: f32x16) -> f32 {
    lanes_extreme::<true>(v)
}

/// The largest (`MAX`) or smallest of the sixteen lanes (never NaN here). With AVX-512, the
/// instruction set's own reduction; of −0 and +0 it may return either, as the portable halving
/// below may too (its callers that care look for the first zero themselves).
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
fn lanes_extreme<const MAX: bool>(v: f32x16) -> f32 {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_reduce_max_ps, _mm512_reduce_min_ps};
    let lanes = v.to_array();
    // SAFETY: the build targets AVX-512F (this function's cfg), and the load reads the sixteen
    // floats of a live array.
    unsafe {
        let m = _mm512_loadu_ps(lanes.as_ptr());
        if MAX {
            _mm512_reduce_max_ps(m)
        } else {
            _mm512_reduce_min_ps(m)
        }
    }
}

/// The largest (`MAX`) or smallest of the sixteen lanes (never NaN here), halving the lanes each
/// step: plain comparisons compile to SIMD maxima, where `f32::max`'s NaN rule kept it lane by
/// lane.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
#[inline(always)]
fn lanes_extreme<const MAX: bool>(v: f32x16) -> f32 {
    let mut lanes = v.to_array();
    let mut n = PACKET / 2;
    while n > 0 {
        for i in 0..n {
            let beyond = if MAX {
                lanes[i + n] > lanes[i]
            } else {
                lanes[i + n] < lanes[i]
            };
            if beyond {
                lanes[i] = lanes[i + n];
            }
        }
        n /= 2;
    }
    lanes[0]
}

/// The [`RayRange`] of the rays in the `valid` lanes (`keep` as a selection mask), bit for bit
/// what adding them one by one in lane order gives: of equal extremes that keeps the first,
/// which matters only between −0 and +0 (any other equal floats have the same bits).
#[inline(always)]
pub(crate) fn range_of(o: &[f32x16; 3], d: &[f32x16; 3], valid: u32, keep: f32x16) -> RayRange {
    let extreme = |row: f32x16, max: bool| {
        let fill = f32x16::splat(if max {
            f32::NEG_INFINITY
        } else {
            f32::INFINITY
        });
        let row = keep.bitselect(row, fill);
        let m = if max {
            lanes_extreme::<true>(row)
        } else {
            lanes_extreme::<false>(row)
        };
        if m == 0.0 {
            // The first valid lane holding a zero, with its sign.
            let first = row.simd_eq(f32x16::ZERO).to_bitmask() & valid;
            row.as_array()[first.trailing_zeros() as usize & (PACKET - 1)]
        } else {
            m
        }
    };
    if valid == 0 {
        return RayRange::EMPTY;
    }
    // A row whose valid lanes all equal the first (a camera's origin): adding them one by one,
    // no later lane is ever below or above it, so the first lane's value is both extremes.
    let first = valid.trailing_zeros() as usize & (PACKET - 1);
    let span = |r: &f32x16| {
        let v = r.as_array()[first];
        if r.simd_eq(f32x16::splat(v)).to_bitmask() & valid == valid {
            [v, v]
        } else {
            [extreme(*r, false), extreme(*r, true)]
        }
    };
    RayRange {
        o: o.map(|r| span(&r)),
        d: d.map(|r| [extreme(r, false), extreme(r, true)]),
    }
}
