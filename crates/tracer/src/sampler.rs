//! Where in a pixel each sample falls: a stratified jittered grid. With n samples the pixel is
//! cut into m × ⌈n/m⌉ cells (m = ⌈√n⌉); sample s lies at a random point of cell s. One sample is
//! the pixel centre. The random numbers are a hash of (seed, x, y, s, dimension), so a sample
//! depends on nothing else: not on the thread, the tile order or the other pixels.

/// The offset in [0, 1)² of sample `s` of `n` in pixel (x, y).
pub fn sample_offset(x: u32, y: u32, s: u32, n: u32, seed: u64) -> (f32, f32) {
    if n <= 1 {
        return (0.5, 0.5);
    }
    let m = (n as f32).sqrt().ceil() as u32;
    let rows = n.div_ceil(m);
    let (cx, cy) = (s % m, s / m);
    let jx = unit_float(hash(seed, x, y, s, 0));
    let jy = unit_float(hash(seed, x, y, s, 1));
    ((cx as f32 + jx) / m as f32, (cy as f32 + jy) / rows as f32)
}

/// A well-mixed 64-bit hash of the sample's coordinates (SplitMix64's finaliser, applied twice).
fn hash(seed: u64, x: u32, y: u32, s: u32, dim: u32) -> u64 {
    let mix = |mut z: u64| {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let a = mix(seed ^ 0x9E37_79B9_7F4A_7C15 ^ ((x as u64) << 32 | y as u64));
    mix(a ^ ((s as u64) << 8 | dim as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// The top 24 bits as a float in [0, 1).
fn unit_float(h: u64) -> f32 {
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre_and_samples_fill_their_own_cells() {
        assert_eq!(sample_offset(3, 4, 0, 1, 9), (0.5, 0.5));
        for n in [2u32, 4, 5, 9, 16] {
            let m = (n as f32).sqrt().ceil() as u32;
            let rows = n.div_ceil(m);
            for s in 0..n {
                let (u, v) = sample_offset(10, 20, s, n, 1);
                assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
                assert_eq!(
                    ((u * m as f32) as u32, (v * rows as f32) as u32),
                    (s % m, s / m)
                );
            }
        }
    }

    #[test]
    fn samples_depend_on_their_coordinates_and_seed_only() {
        assert_eq!(sample_offset(1, 2, 3, 16, 7), sample_offset(1, 2, 3, 16, 7));
        assert_ne!(sample_offset(1, 2, 3, 16, 7), sample_offset(1, 2, 3, 16, 8));
        assert_ne!(sample_offset(1, 2, 3, 16, 7), sample_offset(2, 1, 3, 16, 7));
    }
}
