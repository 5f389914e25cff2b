//! Sixteen loads at once: lane k of a gather is `base[index[k]]` where bit k of the mask is set,
//! zero elsewhere (AVX-512's `vgatherdps`/`vpgatherdd` where the build targets it, a loop of
//! loads otherwise). Either way a lane reads the same element, so the result is the same bits.
//! Every index in use is checked against the slice's length first: a gather never reads out of
//! bounds.

use wide::{f32x16, u32x16};

/// Lane positions to load from, with the lanes in use and the largest index among them (which
/// a gather checks against its slice once, whatever it loads).
#[derive(Clone, Copy, Debug)]
pub struct Indices {
    index: [u32; 16],
    mask: u32,
    /// The largest index in use plus one (0 when no lane is in use).
    end: usize,
}

impl Indices {
    /// Lane k loads element `index[k]` when bit k of `mask` is set.
    #[inline(always)]
    pub fn new(index: [u32; 16], mask: u32) -> Self {
        let mask = mask & 0xffff;
        let end = if mask == 0 {
            0
        } else {
            largest(&index, mask) as usize + 1
        };
        Indices { index, mask, end }
    }

    /// The lanes in use.
    pub fn mask(&self) -> u32 {
        self.mask
    }

    /// The same lanes `by` elements further on (element `index[k] + by`).
    #[inline(always)]
    pub fn offset(&self, by: u32) -> Self {
        Indices {
            index: self.index.map(|i| i.wrapping_add(by)),
            mask: self.mask,
            end: if self.mask == 0 {
                0
            } else {
                self.end + by as usize
            },
        }
    }

    /// Panics unless every lane in use lies inside a slice of `len` elements, and the indices fit
    /// the gather's signed 32-bit offsets.
    #[inline(always)]
    fn check(&self, len: usize) {
        assert!(
            self.end <= len && (self.mask == 0 || self.end <= i32::MAX as usize),
            "gather index {} out of bounds of {len} elements",
            self.end.saturating_sub(1)
        );
    }
}

/// The largest index among the lanes of `mask` (not 0), by AVX-512's masked reduction.
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
fn largest(index: &[u32; 16], mask: u32) -> u32 {
    use std::arch::x86_64::{__m512i, _mm512_loadu_si512, _mm512_mask_reduce_max_epu32};
    // SAFETY: the build targets AVX-512F (this function's cfg); the load reads a live array of
    // sixteen u32.
    unsafe {
        let v = _mm512_loadu_si512(index.as_ptr().cast::<__m512i>());
        _mm512_mask_reduce_max_epu32(mask as u16, v)
    }
}

/// The largest index among the lanes of `mask` (not 0).
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
#[inline(always)]
fn largest(index: &[u32; 16], mask: u32) -> u32 {
    crate::lanes(mask).fold(0, |e, k| e.max(index[k]))
}

/// True if every element of a slice of `len` elements can be gathered (the gathers' element
/// offsets are signed 32-bit).
pub fn fits(len: usize) -> bool {
    len <= i32::MAX as usize
}

/// Lane k: `base[at.index[k]]` for the lanes in use, 0.0 for the others.
#[inline(always)]
pub fn gather_f32(base: &[f32], at: &Indices) -> f32x16 {
    f32x16::from_bits(gather_u32(bytemuck_f32(base), at))
}

/// Lane k: `base[at.index[k]]` for the lanes in use, 0 for the others.
#[inline(always)]
pub fn gather_u32(base: &[u32], at: &Indices) -> u32x16 {
    at.check(base.len());
    if at.mask == 0 {
        return u32x16::ZERO;
    }
    gather_checked(base, at)
}

/// The slice's floats as their bits.
#[inline(always)]
fn bytemuck_f32(base: &[f32]) -> &[u32] {
    // SAFETY: f32 and u32 have the same size and alignment, and every bit pattern is a u32.
    unsafe { std::slice::from_raw_parts(base.as_ptr().cast::<u32>(), base.len()) }
}

/// The gather, with every index in use known to be inside `base` and below 2³¹.
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
fn gather_checked(base: &[u32], at: &Indices) -> u32x16 {
    use std::arch::x86_64::{
        __m512i, _mm512_loadu_si512, _mm512_mask_i32gather_epi32, _mm512_setzero_si512,
    };
    // SAFETY: the build targets AVX-512F (this function's cfg); the index load reads a live
    // array of sixteen u32; the gather reads only the lanes of the mask, each (checked by the
    // caller) inside `base` and below 2³¹, so its sign-extended offset is the index.
    let v = unsafe {
        let index = _mm512_loadu_si512(at.index.as_ptr().cast::<__m512i>());
        _mm512_mask_i32gather_epi32::<4>(
            _mm512_setzero_si512(),
            at.mask as u16,
            index,
            base.as_ptr().cast(),
        )
    };
    // SAFETY: __m512i and u32x16 are both sixteen u32 lanes, 64 bytes.
    unsafe { std::mem::transmute::<__m512i, u32x16>(v) }
}

/// The gather, with every index in use known to be inside `base`: a load per lane.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
#[inline(always)]
fn gather_checked(base: &[u32], at: &Indices) -> u32x16 {
    let mut out = [0u32; 16];
    for k in crate::lanes(at.mask) {
        out[k] = base[at.index[k] as usize];
    }
    u32x16::new(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gather_reads_each_lane_in_use_and_zero_elsewhere() {
        let base: Vec<u32> = (0..100).map(|i| i * 3 + 1).collect();
        let index = std::array::from_fn(|k| (k as u32 * 37) % 100);
        let mask = 0b1011_0110_1110_0101;
        let got = gather_u32(&base, &Indices::new(index, mask)).to_array();
        for k in 0..16 {
            let want = if mask & (1 << k) != 0 {
                base[index[k] as usize]
            } else {
                0
            };
            assert_eq!(got[k], want, "lane {k}");
        }
        let floats: Vec<f32> = (0..100).map(|i| i as f32 * 0.5 - 3.0).collect();
        let at = Indices::new(index, 0xffff).offset(2);
        let got = gather_f32(&floats[..], &at).to_array();
        for k in 0..16 {
            assert_eq!(got[k].to_bits(), floats[index[k] as usize + 2].to_bits());
        }
    }

    #[test]
    fn lanes_out_of_use_may_hold_any_index() {
        let base = [5u32, 6, 7];
        let index = std::array::from_fn(|k| if k == 3 { 2 } else { u32::MAX });
        let got = gather_u32(&base, &Indices::new(index, 1 << 3)).to_array();
        assert_eq!(got[3], 7);
        assert_eq!(got.iter().sum::<u32>(), 7);
        assert_eq!(gather_u32(&[], &Indices::new(index, 0)).to_array(), [0; 16]);
    }

    #[test]
    #[should_panic(expected = "out of bounds")]
    fn an_index_past_the_end_is_refused() {
        let index = std::array::from_fn(|k| k as u32);
        gather_u32(&[1, 2, 3], &Indices::new(index, 0b1000));
    }
}
