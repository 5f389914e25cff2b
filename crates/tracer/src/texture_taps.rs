//! A level's four bilinear taps for sixteen lanes at once, read from a pyramid of RGBA floats
//! into rows, one per tap and channel: `rows[tap][channel][lane]`. Where AVX is there, two
//! lanes' texels go into one 256-bit register and four such registers are transposed in their
//! 128-bit halves (unpack, then shuffle), giving a channel of eight lanes in order, kept in
//! registers; a loop of loads otherwise. Either way the rows hold the texels' floats as they
//! are, so a blend of them in rows gives the bits a blend lane by lane gives.

use wide::f32x16;

/// One level's taps for sixteen lanes: `[tap][channel]`, sixteen lanes a row.
pub(crate) type TapRows = [[f32x16; 4]; 4];

/// The texels at pyramid indices `at[tap][lane]` of `texels`, into rows.
///
/// # Safety
/// Every index of `at` (all sixteen lanes, used or not) must be inside `texels`.
#[inline(always)]
pub(crate) unsafe fn tap_rows(texels: &[[f32; 4]], at: &[[i32; 16]; 4]) -> TapRows {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
    {
        // SAFETY: the caller's.
        unsafe { transposed(texels, at) }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
    {
        // SAFETY: the caller's.
        unsafe { one_by_one(texels, at) }
    }
}

/// [`tap_rows`] lane by lane.
///
/// # Safety
/// As [`tap_rows`].
#[cfg_attr(all(target_arch = "x86_64", target_feature = "avx"), allow(dead_code))]
#[inline(always)]
unsafe fn one_by_one(texels: &[[f32; 4]], at: &[[i32; 16]; 4]) -> TapRows {
    let mut rows = [[[0.0f32; 16]; 4]; 4];
    for (tap, row) in rows.iter_mut().enumerate() {
        for k in 0..16 {
            // SAFETY: the caller's.
            let texel = unsafe { texels.get_unchecked(at[tap][k] as usize) };
            for c in 0..4 {
                row[c][k] = texel[c];
            }
        }
    }
    rows.map(|tap| tap.map(f32x16::new))
}

/// [`tap_rows`] by AVX: for each tap and each half of the lanes, lanes j and j + 4 in one
/// register (j < 4), the four registers transposed within their 128-bit halves.
///
/// # Safety
/// As [`tap_rows`].
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
#[inline(always)]
unsafe fn transposed(texels: &[[f32; 4]], at: &[[i32; 16]; 4]) -> TapRows {
    use std::arch::x86_64::*;
    let base = texels.as_ptr().cast::<f32>();
    // Built by value, not stored into zeroed rows (which costs a memset a call).
    std::array::from_fn(|tap| {
        let halves: [[__m256; 4]; 2] = std::array::from_fn(|half| {
            let lane = |k: usize| at[tap][8 * half + k] as usize;
            // SAFETY: the build targets AVX (this function's cfg); each load reads the four
            // floats of a texel inside `texels` (the caller's).
            let r: [__m256; 4] = std::array::from_fn(|j| unsafe {
                let low = _mm_loadu_ps(base.add(4 * lane(j)));
                let high = _mm_loadu_ps(base.add(4 * lane(j + 4)));
                _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(low), high)
            });
            // SAFETY: register arithmetic only, on a build that targets AVX.
            unsafe { transpose4x2(r) }
        });
        // SAFETY: an `f32x16` is two registers of eight floats, lanes 0–7 then 8–15.
        std::array::from_fn(|c| unsafe {
            std::mem::transmute::<[__m256; 2], f32x16>([halves[0][c], halves[1][c]])
        })
    })
}

/// Two 4 × 4 transposes, one in each 128-bit half: element c of the result's row j is element
/// j of input c's half.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
#[inline(always)]
unsafe fn transpose4x2(r: [std::arch::x86_64::__m256; 4]) -> [std::arch::x86_64::__m256; 4] {
    use std::arch::x86_64::*;
    // SAFETY: the caller's: the build targets AVX.
    unsafe {
        let t0 = _mm256_unpacklo_ps(r[0], r[1]);
        let t1 = _mm256_unpackhi_ps(r[0], r[1]);
        let t2 = _mm256_unpacklo_ps(r[2], r[3]);
        let t3 = _mm256_unpackhi_ps(r[2], r[3]);
        [
            _mm256_shuffle_ps::<0x44>(t0, t2),
            _mm256_shuffle_ps::<0xEE>(t0, t2),
            _mm256_shuffle_ps::<0x44>(t1, t3),
            _mm256_shuffle_ps::<0xEE>(t1, t3),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_lanes_taps_become_rows_as_one_by_one_loads_give() {
        let texels: Vec<[f32; 4]> = (0..50)
            .map(|i| std::array::from_fn(|c| (4 * i + c) as f32 * 0.25 - 7.0))
            .collect();
        let at: [[i32; 16]; 4] =
            std::array::from_fn(|t| std::array::from_fn(|k| ((k * 11 + t * 5 + 3) % 50) as i32));
        // SAFETY: every index is below 50.
        let rows = unsafe { tap_rows(&texels, &at) }.map(|t| t.map(|c| c.to_array()));
        for (t, row) in rows.iter().enumerate() {
            for k in 0..16 {
                for c in 0..4 {
                    let want = texels[at[t][k] as usize][c];
                    assert_eq!(row[c][k].to_bits(), want.to_bits(), "tap {t} lane {k} {c}");
                }
            }
        }
        // SAFETY: as above.
        let one = unsafe { one_by_one(&texels, &at) }.map(|t| t.map(|c| c.to_array()));
        assert_eq!(one, rows);
    }
}
