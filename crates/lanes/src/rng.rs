//! SplitMix64 (Steele, Lea and Flood 2014): a tiny, fast, well-mixed generator, the one penumbra
//! uses wherever it needs seeded random numbers (benchmark rays, tests). The Embree peer uses
//! the same generator, so the same seed gives the same rays there.

/// The SplitMix64 generator's state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        Self::mix(self.0)
    }

    /// SplitMix64's finaliser: a bijection of 64 bits that mixes every input bit into each output.
    #[inline]
    pub fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A double in [0, 1) from the top 53 bits.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A float in [−1, 1) from the top 24 bits.
    #[inline]
    pub fn next_signed(&mut self) -> f32 {
        ((self.next_u64() >> 40) as f32 / (1u64 << 23) as f32) - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_outputs_match_the_reference_generator() {
        // SplitMix64 seeded with 1234567, as the Embree peer's C generator (embree_native.c) gives them.
        let mut r = SplitMix64(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
    }

    #[test]
    fn unit_and_signed_values_stay_in_their_ranges() {
        let mut r = SplitMix64(9);
        for _ in 0..10_000 {
            let u = r.next_f64();
            let s = r.next_signed();
            assert!((0.0..1.0).contains(&u) && (-1.0..1.0).contains(&s));
        }
    }
}
