//! The sRGB curve's 8-bit values by table, the same bytes as its formula ([`crate::tonemap`])
//! for every f32 in [0, 1]. The formula's byte only steps up as v grows, so it is fixed by the
//! 255 places it steps: steps[b], the smallest v (as its bits) whose byte is at least b, found by
//! bisection over the bit patterns of [0, 1] (ordered as the values are). Each bucket of 2^15
//! consecutive patterns holds at most one step (checked when the table is built: the narrowest
//! gap between steps, near 1, is about 2^17 patterns), so a value's byte is its bucket's first
//! byte, plus one if it lies at or past the next step: one load and one comparison where the
//! formula takes a power.

use crate::tonemap::formula_bytes;
use std::sync::OnceLock;

/// A bucket is 2^SHIFT consecutive bit patterns.
const SHIFT: u32 = 15;
/// The bits of 1.0, the largest value the table reads.
const ONE_BITS: u32 = 0x3F80_0000;
/// Buckets from 0 to 1 inclusive.
const BUCKETS: usize = (ONE_BITS >> SHIFT) as usize + 1;

/// Each bucket's first byte, and the bits where each byte starts.
struct Table {
    /// The formula's byte at the first pattern of each bucket (an array of known length, so
    /// that an index at most `ONE_BITS >> SHIFT` needs no bounds check).
    first: Box<[u8; BUCKETS]>,
    /// steps[b]: the smallest pattern whose byte is at least b (steps[0] = 0; steps[256] is
    /// past every pattern).
    steps: [u32; 257],
}

/// The formula's byte of the value with these bits.
fn formula(bits: u32) -> u8 {
    formula_bytes([f32::from_bits(bits)])[0]
}

impl Table {
    /// The module's table, from the formula.
    fn build() -> Table {
        let mut steps = [u32::MAX; 257];
        steps[0] = 0;
        for b in 1..=255u8 {
            // The formula reaches 255 at 1.0; bisect for the first pattern at or above b.
            let (mut below, mut at) = (0u32, ONE_BITS);
            if formula(0) >= b {
                at = 0;
            }
            while at - below > 1 {
                let mid = below + (at - below) / 2;
                if formula(mid) >= b {
                    at = mid;
                } else {
                    below = mid;
                }
            }
            steps[usize::from(b)] = at;
        }
        for b in 1..255 {
            assert!(
                steps[b] >> SHIFT < steps[b + 1] >> SHIFT,
                "two sRGB steps ({b}, {}) in one bucket",
                b + 1
            );
        }
        let mut first = Box::new([0u8; BUCKETS]);
        let mut b = 0usize;
        for (i, f) in (0u32..).zip(first.iter_mut()) {
            while b < 255 && steps[b + 1] <= i << SHIFT {
                b += 1;
            }
            *f = b as u8;
        }
        Table { first, steps }
    }

    /// The byte of v ∈ [0, 1] (−0 reads as 0; anything above 1 as 1).
    #[inline(always)]
    fn byte(&self, v: f32) -> u8 {
        let bits = (v.to_bits() & 0x7FFF_FFFF).min(ONE_BITS);
        let b = self.first[(bits >> SHIFT) as usize];
        b + u8::from(bits >= self.steps[usize::from(b) + 1])
    }
}

/// The table, built on first use.
fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(Table::build)
}

/// The sRGB curve's bytes of values in [0, 1], by the table: the formula's bytes.
#[inline]
pub(crate) fn bytes<const N: usize>(v: [f32; N]) -> [u8; N] {
    let t = table();
    v.map(|v| t.byte(v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn the_table_gives_the_formulas_byte_for_every_f32_from_0_to_1() {
        // All 1,065,353,217 values, sixteen at a time, against the formula.
        let chunks = (ONE_BITS as u64 + 1).div_ceil(1 << 20);
        let wrong: u64 = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let start = c << 20;
                let end = ((c + 1) << 20).min(ONE_BITS as u64 + 1);
                let mut wrong = 0u64;
                let mut at = start;
                while at < end {
                    let v: [f32; 16] =
                        std::array::from_fn(
                            |k| f32::from_bits((at + k as u64).min(end - 1) as u32),
                        );
                    let (t, f) = (bytes(v), formula_bytes(v));
                    wrong += t.iter().zip(&f).filter(|(a, b)| a != b).count() as u64;
                    at += 16;
                }
                wrong
            })
            .sum();
        assert_eq!(wrong, 0, "values whose table byte is not the formula's");
        // And the ends: −0 and values past 1 (never passed, read safely).
        assert_eq!(
            bytes([-0.0, 0.0, 1.0, 2.0, f32::INFINITY]),
            [0, 0, 255, 255, 255]
        );
    }
}
