//! Lane masks: bit k of a `u32` for lane k, and the same set of lanes as a SIMD selection mask
//! (all ones in a chosen lane, zero elsewhere) for `bitselect`.

use wide::{f32x16, u32x16};

/// All ones in the lanes set in `bits`, zero elsewhere.
#[inline]
pub fn lane_mask(bits: u32) -> f32x16 {
    // Lane k keeps bit k of the splatted bits and compares it with itself: sixteen lanes in
    // three SIMD operations, not sixteen scalar tests.
    const BIT: u32x16 = u32x16::new(lane_bits());
    let on = (u32x16::splat(bits) & BIT).simd_eq(BIT);
    wide::bytemuck::cast(on)
}

/// Bit k in lane k.
const fn lane_bits() -> [u32; 16] {
    let mut bits = [0; 16];
    let mut k = 0;
    while k < 16 {
        bits[k] = 1 << k;
        k += 1;
    }
    bits
}

/// The lanes set in `mask`, lowest first.
#[inline]
pub fn lanes(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            k
        })
    })
}

/// The mask of lanes 0 … `len` − 1 (`len` ≤ 32).
#[inline]
pub fn first(len: usize) -> u32 {
    ((1u64 << len) - 1) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masks_bits_and_lanes_agree() {
        for bits in [0u32, 1, 0x8001, 0xFFFF, 0x5A5A] {
            let m = lane_mask(bits);
            assert_eq!(m.to_bitmask(), bits);
            let listed: Vec<usize> = lanes(bits).collect();
            assert_eq!(listed.len(), bits.count_ones() as usize);
            assert!(listed.iter().all(|&k| bits & (1 << k) != 0));
            assert!(listed.windows(2).all(|w| w[0] < w[1]));
        }
        assert_eq!(first(0), 0);
        assert_eq!(first(16), 0xFFFF);
        assert_eq!(first(32), u32::MAX);
    }
}
