//! xᵉ for many lanes at once, as 2^(e·log₂x) worked in double precision (the way glibc's `powf`
//! works it, without its tables, so that sixteen lanes vectorise):
//!
//! - x = m·2ᵏ with m ∈ [√½, √2), ln m = 2·atanh(s) = 2(s + s³/3 + s⁵/5 + …), s = (m − 1)/(m + 1),
//!   |s| ≤ 0.172, summed to s¹⁵ (relative error below 10⁻¹²);
//! - y = e·(k + ln m / ln 2), y = n + f with n = round(y), and 2^f = exp(f·ln 2) summed to the
//!   tenth power (relative error below 10⁻¹¹), times 2ⁿ by its exponent bits;
//! - rounded once to f32: the correctly rounded xᵉ but where xᵉ lies within about 10⁻¹¹·|e·log₂x|
//!   of a halfway point between two floats, and then one ULP off (glibc's `powf` allows 0.82).
//!
//! Lanes the formula does not cover — x ≤ 0, x or e not finite, e = 0 — take `f32::powf`, so
//! every special case (0ᵉ, 1^NaN, NaN⁰, negative bases) is libm's. The result of a lane does not
//! depend on its neighbours, so one lane and sixteen give the same bits.

/// Lane by lane, `x[k]` to the power `e[k]` (see the module's formulas). Each step is a loop
/// over the lanes of plain arrays, which the compiler turns into SIMD.
#[inline(always)]
pub fn pow<const N: usize>(x: [f32; N], e: [f32; N]) -> [f32; N] {
    // x = m·2ᵏ with m ∈ [√½, √2), from a double's bits (an f32's subnormals are normal there).
    let (mut m, mut k) = ([0.0f64; N], [0.0f64; N]);
    for i in 0..N {
        let bits = (x[i] as f64).to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
        let mantissa = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
        let high = mantissa > std::f64::consts::SQRT_2;
        m[i] = if high { mantissa * 0.5 } else { mantissa };
        k[i] = (exponent + i64::from(high)) as f64;
    }
    let mut y = [0.0f64; N];
    for i in 0..N {
        let s = (m[i] - 1.0) / (m[i] + 1.0);
        let s2 = s * s;
        // 2·atanh(s) = 2s(1 + s²/3 + s⁴/5 + … + s¹⁴/15), Horner in s².
        let mut p: f64 = 1.0 / 15.0;
        for d in [13.0, 11.0, 9.0, 7.0, 5.0, 3.0, 1.0] {
            p = p.mul_add(s2, 1.0 / d);
        }
        let ln_m = 2.0 * s * p;
        // Beyond ±1000 the f32 result is 0 or ∞ whatever y is: clamped, 2ⁿ stays normal.
        y[i] = (e[i] as f64 * ln_m.mul_add(LOG2_E, k[i])).clamp(-1000.0, 1000.0);
    }
    let mut out = [0.0f32; N];
    for i in 0..N {
        let n = y[i].round_ties_even();
        let t = (y[i] - n) * LN_2;
        // exp(t) = Σ tʲ/j!, j ≤ 10, Horner.
        let mut q: f64 = 1.0 / 3_628_800.0; // 1/10!
        for d in FACTORIALS {
            q = q.mul_add(t, 1.0 / d);
        }
        // 2ⁿ from its biased exponent n + 1023, read from the low bits of 2⁵² + n + 1023 (a
        // float-to-integer cast would not vectorise).
        let biased = (n + (1023.0 + 4_503_599_627_370_496.0)).to_bits() & 0x7ff;
        let two_n = f64::from_bits(biased << 52);
        out[i] = (q * two_n) as f32;
    }
    // The lanes the formula does not cover take libm's value.
    // (`&` and `|`, not `&&` and `||`: the test of all lanes vectorises.)
    let covered = |i: usize| {
        (x[i] > 0.0) & (x[i] < f32::INFINITY) & (e[i].abs() < f32::INFINITY) & (e[i] != 0.0)
    };
    if (0..N).fold(false, |any, i| any | !covered(i)) {
        for i in (0..N).filter(|&i| !covered(i)) {
            out[i] = x[i].powf(e[i]);
        }
    }
    out
}

/// 9!, 8!, …, 1!, 0!: the denominators of exp's Horner steps after 1/10!.
const FACTORIALS: [f64; 10] = [
    362_880.0, 40_320.0, 5_040.0, 720.0, 120.0, 24.0, 6.0, 2.0, 1.0, 1.0,
];

/// 1/ln 2.
const LOG2_E: f64 = std::f64::consts::LOG2_E;
/// ln 2.
const LN_2: f64 = std::f64::consts::LN_2;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SplitMix64;

    /// Distance in ULPs between two positive floats (or 0 when both are the same).
    fn ulps(a: f32, b: f32) -> u32 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
    }

    #[test]
    fn powers_are_within_one_ulp_of_the_exact_value_and_mostly_libms() {
        let mut rng = SplitMix64(7);
        let (mut worst, mut differ) = (0, 0);
        let cases = 200_000;
        for i in 0..cases {
            // Cosines (the model's bases) and wider bases; exponents of highlights and spots,
            // and fractional and negative ones.
            let x = match i % 3 {
                0 => rng.next_f64() as f32,
                1 => (rng.next_f64() * 4.0) as f32,
                _ => (rng.next_f64() * 1e-3) as f32,
            };
            let e = match i % 4 {
                0 => (rng.next_f64() * 200.0) as f32,
                1 => (rng.next_f64() * 5.0) as f32,
                2 => -(rng.next_f64() * 20.0) as f32,
                _ => (rng.next_f64() * 2000.0).round() as f32,
            };
            let got = pow([x], [e])[0];
            let exact = (x as f64).powf(e as f64) as f32;
            let u = ulps(got, exact);
            assert!(u <= 1, "{x}^{e}: {got} against {exact}");
            worst = worst.max(u);
            differ += usize::from(got.to_bits() != x.powf(e).to_bits());
        }
        assert!(
            differ < cases / 1000,
            "{differ} of {cases} differ from f32::powf"
        );
        println!("worst {worst} ulp; {differ} of {cases} differ from f32::powf");
    }

    #[test]
    fn special_cases_are_libms() {
        let xs = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            -2.5,
            f32::INFINITY,
            f32::NAN,
            1e-40,
            0.5,
            3.0,
        ];
        let es = [
            0.0,
            -0.0,
            1.0,
            3.0,
            -3.0,
            0.5,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NAN,
        ];
        for &x in &xs {
            for &e in &es {
                let (got, want) = (pow([x], [e])[0], x.powf(e));
                let same = got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan());
                assert!(same, "{x}^{e}: {got} against libm's {want}");
            }
        }
        // Overflow and underflow round as the exact value does.
        assert_eq!(pow([2.0], [200.0])[0], f32::INFINITY);
        assert_eq!(pow([0.5], [200.0])[0], 0.0);
        assert_eq!(pow([2.0], [-149.0])[0], f32::from_bits(1)); // the smallest subnormal
    }

    #[test]
    fn a_lane_is_the_same_bits_alone_and_among_sixteen() {
        let mut rng = SplitMix64(3);
        for _ in 0..1000 {
            let x: [f32; 16] = std::array::from_fn(|_| rng.next_f64() as f32);
            let e: [f32; 16] = std::array::from_fn(|_| (rng.next_f64() * 100.0) as f32);
            let wide = pow(x, e);
            for k in 0..16 {
                assert_eq!(wide[k].to_bits(), pow([x[k]], [e[k]])[0].to_bits());
            }
        }
    }
}
