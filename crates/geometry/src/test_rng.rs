//! Unit tests' random numbers: a 64-bit linear congruential generator (Knuth's MMIX constants),
//! its top 24 bits mapped to [−1, 1), so that a test's inputs are the same on every run.

/// An endless stream of numbers in [−1, 1) from `seed`.
pub(crate) fn signed_uniforms(mut seed: u64) -> impl FnMut() -> f32 {
    move || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
}
