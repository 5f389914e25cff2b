//! Where in a pixel each sample falls: a stratified jittered grid. With n samples the pixel is
//! cut into m × ⌈n/m⌉ cells (m = ⌈√n⌉); sample s lies at a random point of cell s. One sample is
//! the pixel centre. The random numbers are a hash of (seed, x, y, s, dimension), so a sample
//! depends on nothing else: not on the thread, the tile order or the other pixels.
//!
//! Where a shaped light's samples fall ([`light_sample`]): the first two dimensions of Sobol's
//! sequence, Owen-scrambled and shuffled by hashing (Burley 2020, "Practical hash-based Owen
//! scrambling"), with a scramble of their own for each (seed, pixel, light), so that
//! neighbouring pixels share no pattern; a pixel's camera samples take consecutive runs of the
//! sequence, so all its light samples together stay stratified.

use lanes::gather::{Indices, gather_u32};
use wide::{f32x16, u32x16};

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

/// Light sample `index` of a pixel's sequence for one light: camera sample s's i-th of n
/// samples is index s·n + i. A point of [0, 1)².
pub fn light_sample(seed: u64, pixel: u32, light: u32, index: u32) -> [f32; 2] {
    LightScramble::new(seed, pixel, light).point(index)
}

/// The scrambles of one pixel's sequence for one light, worked out once for its samples.
#[derive(Clone, Copy, Debug, Default)]
pub struct LightScramble {
    shuffle: u32,
    x: u32,
    y: u32,
}

impl LightScramble {
    /// The scrambles of `pixel`'s sequence for `light` under `seed`.
    pub fn new(seed: u64, pixel: u32, light: u32) -> Self {
        let h = hash(seed ^ 0x5851_F42D_4C95_7F2D, pixel, light, 0, 7);
        LightScramble {
            shuffle: h as u32,
            x: (h >> 32) as u32,
            y: hash(h, pixel, light, 1, 9) as u32,
        }
    }

    /// Sample `index` of the sequence: a point of [0, 1)².
    #[inline]
    pub fn point(&self, index: u32) -> [f32; 2] {
        let i = owen(index, self.shuffle);
        [
            to_unit(owen(i.reverse_bits(), self.x)),
            to_unit(owen(sobol_second(i), self.y)),
        ]
    }
}

/// Sixteen pixels' [`LightScramble`]s for one light, whose points are worked out sixteen at
/// once with the same integer operations (so each lane is the same bits as
/// [`LightScramble::point`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightScrambles {
    shuffle: u32x16,
    x: u32x16,
    y: u32x16,
}

impl LightScrambles {
    /// The lanes' scrambles gathered.
    pub fn new(s: &[LightScramble; 16]) -> Self {
        let row = |f: fn(&LightScramble) -> u32| u32x16::new(std::array::from_fn(|k| f(&s[k])));
        LightScrambles {
            shuffle: row(|s| s.shuffle),
            x: row(|s| s.x),
            y: row(|s| s.y),
        }
    }

    /// Sample `index` of each lane's sequence: [`LightScramble::point`] in every lane.
    #[inline]
    pub fn points(&self, index: u32) -> [f32x16; 2] {
        // owen(index, shuffle), the index's reversal shared by every lane.
        let i = reverse16(laine_karras16(
            u32x16::splat(index.reverse_bits()) + self.shuffle,
        ));
        [
            to_unit16(owen16(reverse16(i), self.x)),
            to_unit16(owen16(sobol_second16(i), self.y)),
        ]
    }
}

/// `u32::reverse_bits` in each lane: with GFNI, each byte's bits reversed by one affine
/// transformation over GF(2) and the bytes of each lane swapped by one shuffle.
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "gfni",
    target_feature = "avx512bw"
))]
#[inline(always)]
fn reverse16(x: u32x16) -> u32x16 {
    use std::arch::x86_64::{
        __m512i, _mm512_gf2p8affine_epi64_epi8, _mm512_set_epi8, _mm512_set1_epi64,
        _mm512_shuffle_epi8,
    };
    // SAFETY: the build targets GFNI and AVX-512BW (this function's cfg); __m512i and u32x16
    // are both sixteen u32 lanes, 64 bytes.
    unsafe {
        let v = std::mem::transmute::<u32x16, __m512i>(x);
        // The matrix whose rows pick bit 7 − j for bit j: a byte's bits in reverse order.
        let flip = _mm512_gf2p8affine_epi64_epi8::<0>(
            v,
            _mm512_set1_epi64(0x8040_2010_0804_0201_u64 as i64),
        );
        // Each lane's four bytes in reverse order (the shuffle works within 128-bit parts).
        #[rustfmt::skip]
        let order = _mm512_set_epi8(
            12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3,
            12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3,
            12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3,
            12, 13, 14, 15, 8, 9, 10, 11, 4, 5, 6, 7, 0, 1, 2, 3,
        );
        std::mem::transmute::<__m512i, u32x16>(_mm512_shuffle_epi8(flip, order))
    }
}

/// `u32::reverse_bits` in each lane: swaps of ever larger digit groups.
#[cfg(not(all(
    target_arch = "x86_64",
    target_feature = "gfni",
    target_feature = "avx512bw"
)))]
#[inline(always)]
fn reverse16(x: u32x16) -> u32x16 {
    let swap = |x: u32x16, m: u32, s: u32| {
        let m = u32x16::splat(m);
        ((x >> s) & m) | ((x & m) << s)
    };
    let x = swap(x, 0x5555_5555, 1);
    let x = swap(x, 0x3333_3333, 2);
    let x = swap(x, 0x0f0f_0f0f, 4);
    let x = swap(x, 0x00ff_00ff, 8);
    (x >> 16) | (x << 16)
}

/// The hash permutation of [`owen`], between its reversals, in each lane.
#[inline(always)]
fn laine_karras16(mut v: u32x16) -> u32x16 {
    for c in [0x6c50_b47c, 0xb82f_1e52, 0xc7af_e638, 0x8d22_f6e6] {
        v ^= v * u32x16::splat(c);
    }
    v
}

/// [`owen`] in each lane.
#[inline(always)]
fn owen16(x: u32x16, seed: u32x16) -> u32x16 {
    reverse16(laine_karras16(reverse16(x) + seed))
}

/// [`sobol_second`] in each lane: its four byte tables read by gathers ([`lanes::gather`]).
#[inline(always)]
fn sobol_second16(i: u32x16) -> u32x16 {
    let table = SOBOL_BYTES.as_flattened();
    let i = i.to_array();
    (0..4u32).fold(u32x16::ZERO, |r, k| {
        let at = Indices::new(i.map(|v| 256 * k + ((v >> (8 * k)) & 0xff)), u32::MAX);
        r ^ gather_u32(table, &at)
    })
}

/// [`to_unit`] in each lane (24-bit integers and a power of two: exact).
#[inline(always)]
fn to_unit16(x: u32x16) -> f32x16 {
    let top: u32x16 = x >> 8u32;
    let top = wide::i32x16::new(top.to_array().map(|v| v as i32));
    top.round_float() * f32x16::splat(1.0 / (1u32 << 24) as f32)
}

/// Sobol's second dimension for index i, most significant digit first: direction numbers
/// v_1 = ½, v_{k+1} = v_k ⊕ v_k/2, r = ⊕ of v_k over the set bits k of i. Linear over GF(2),
/// so it is read byte by byte from [`SOBOL_BYTES`] (the index is a full 32-bit scrambled
/// number, whose bits one by one took half of a soft-shadowed frame's time).
#[inline]
fn sobol_second(i: u32) -> u32 {
    let t = &SOBOL_BYTES;
    let b = i.to_le_bytes().map(usize::from);
    t[0][b[0]] ^ t[1][b[1]] ^ t[2][b[2]] ^ t[3][b[3]]
}

/// The definition of [`sobol_second`], bit by bit, starting at direction number `v` for bit 0.
const fn sobol_bits(mut i: u32, mut v: u32) -> u32 {
    let mut r = 0u32;
    while i != 0 {
        if i & 1 != 0 {
            r ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    r
}

/// [`sobol_bits`] of each value of each byte of an index: table k holds byte k's part.
const SOBOL_BYTES: [[u32; 256]; 4] = {
    let mut t = [[0u32; 256]; 4];
    let mut v = 1u32 << 31;
    let mut k = 0;
    while k < 4 {
        let mut b = 0;
        while b < 256 {
            t[k][b] = sobol_bits(b as u32, v);
            b += 1;
        }
        // The direction number of bit 8(k + 1).
        let mut step = 0;
        while step < 8 {
            v ^= v >> 1;
            step += 1;
        }
        k += 1;
    }
    t
};

/// A nested uniform (Owen) scramble of the digits of x (most significant first), by Laine and
/// Karras's hash permutation of the reversed bits.
fn owen(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits().wrapping_add(seed);
    v ^= v.wrapping_mul(0x6c50_b47c);
    v ^= v.wrapping_mul(0xb82f_1e52);
    v ^= v.wrapping_mul(0xc7af_e638);
    v ^= v.wrapping_mul(0x8d22_f6e6);
    v.reverse_bits()
}

/// The top 24 bits of x as a float in [0, 1).
fn to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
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
    fn a_pixels_light_samples_are_stratified_and_pixels_differ() {
        // 16 samples: one in each of the 4 × 4 cells of the square (a (0, 2)-net in base 2).
        for pixel in [0u32, 1, 77, 4096] {
            let mut cells = [0u32; 16];
            for i in 0..16 {
                let [u, v] = light_sample(3, pixel, 1, i);
                assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
                cells[(u * 4.0) as usize + 4 * (v * 4.0) as usize] += 1;
            }
            assert_eq!(cells, [1; 16], "pixel {pixel}");
            // The next camera sample's 16 keep the 32 stratified in halves too.
            let mut halves = [0u32; 2];
            for i in 0..32 {
                halves[(light_sample(3, pixel, 1, i)[0] * 2.0) as usize] += 1;
            }
            assert_eq!(halves, [16, 16]);
        }
        assert_ne!(light_sample(3, 0, 1, 0), light_sample(3, 1, 1, 0));
        assert_ne!(light_sample(3, 0, 1, 0), light_sample(3, 0, 2, 0));
        assert_ne!(light_sample(3, 0, 1, 0), light_sample(4, 0, 1, 0));
    }

    #[test]
    fn the_byte_tables_are_the_bit_by_bit_definition() {
        let mut rng = lanes::SplitMix64(5);
        let some = (0..20_000).map(|_| rng.next_u64() as u32);
        for i in (0..70_000u32)
            .chain([u32::MAX, 1 << 31, 0x8000_0001])
            .chain(some)
        {
            assert_eq!(sobol_second(i), sobol_bits(i, 1 << 31), "{i:#x}");
        }
    }

    #[test]
    fn sixteen_lanes_at_once_are_each_lanes_point() {
        let scrambles: [LightScramble; 16] =
            std::array::from_fn(|k| LightScramble::new(7, 1000 + 37 * k as u32, 2));
        let wide = LightScrambles::new(&scrambles);
        for index in (0..300).chain([u32::MAX, 1 << 31, 123_456_789]) {
            let [u, v] = wide.points(index);
            for (k, s) in scrambles.iter().enumerate() {
                assert_eq!([u.as_array()[k], v.as_array()[k]], s.point(index));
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
