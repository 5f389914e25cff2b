//! From linear radiance to an 8-bit PNG pixel: v = c·2^exposure, then a tone curve, then the
//! sRGB transfer function (IEC 61966-2-1): 12.92·v below 0.0031308, else 1.055·v^(1/2.4) − 0.055,
//! rounded to 8 bits (read from a table of the formula's steps, [`crate::srgb_table`]).
//!
//! | curve | formula |
//! |---|---|
//! | `clamp` (default) | min(v, 1) |
//! | `reinhard` | v / (1 + v) |

use std::str::FromStr;

/// The tone curve applied before sRGB encoding.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Tone {
    /// Clip at 1.
    #[default]
    Clamp,
    /// v / (1 + v).
    Reinhard,
}

impl Tone {
    /// The curve's name in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            Tone::Clamp => "clamp",
            Tone::Reinhard => "reinhard",
        }
    }
}

impl FromStr for Tone {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "clamp" => Ok(Tone::Clamp),
            "reinhard" => Ok(Tone::Reinhard),
            _ => Err(format!(
                "unknown tone curve `{s}`: expected \"clamp\" or \"reinhard\""
            )),
        }
    }
}

/// One linear channel to an 8-bit sRGB value.
pub fn encode(linear: f32, exposure: f32, tone: Tone) -> u8 {
    encode_scaled(linear, exposure.exp2(), tone)
}

/// [`encode`] with 2^exposure worked out beforehand (once per picture, not per channel).
pub fn encode_scaled(linear: f32, scale: f32, tone: Tone) -> u8 {
    encode_lanes([linear], scale, tone)[0]
}

/// Below this the sRGB curve is the straight line 12.92·v.
const LINEAR_BELOW: f32 = 0.003_130_8;

/// [`encode_scaled`] of N channels at once, each the same byte as alone: the tone curve, then the
/// sRGB curve's byte from its table ([`crate::srgb_table`], the formula's bytes exactly).
pub fn encode_lanes<const N: usize>(linear: [f32; N], scale: f32, tone: Tone) -> [u8; N] {
    crate::srgb_table::bytes(linear.map(|c| toned(c, scale, tone)))
}

/// A linear channel times `scale` through the tone curve: a value in [0, 1] (NaN reads as 0).
#[inline(always)]
fn toned(c: f32, scale: f32, tone: Tone) -> f32 {
    let v = (c * scale).max(0.0);
    let v = match tone {
        Tone::Clamp => v.min(1.0),
        Tone::Reinhard => v / (1.0 + v),
    };
    if v.is_nan() { 0.0 } else { v }
}

/// The sRGB curve's bytes of values in [0, 1] by its formula, the powers sixteen lanes at once
/// ([`lanes::pow`]): the rule the table is built from and checked against.
pub(crate) fn formula_bytes<const N: usize>(v: [f32; N]) -> [u8; N] {
    // Every lane's power, of a base the curve's line does not cover (so no lane is zero).
    let power = lanes::pow::pow(v.map(|v| v.max(LINEAR_BELOW)), [1.0 / 2.4; N]);
    std::array::from_fn(|k| {
        let s = if v[k] <= LINEAR_BELOW {
            12.92 * v[k]
        } else {
            1.055 * power[k] - 0.055
        };
        (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_reference_points() {
        assert_eq!(encode(0.0, 0.0, Tone::Clamp), 0);
        assert_eq!(encode(1.0, 0.0, Tone::Clamp), 255);
        assert_eq!(encode(7.0, 0.0, Tone::Clamp), 255);
        // Linear 0.2140 is sRGB 0.5 (127.5).
        assert!(encode(0.214_041, 0.0, Tone::Clamp).abs_diff(128) <= 1);
        // One stop up doubles before the curve; Reinhard maps 1 to 1/2.
        assert_eq!(
            encode(0.107_02, 1.0, Tone::Clamp),
            encode(0.214_04, 0.0, Tone::Clamp)
        );
        assert_eq!(
            encode(1.0, 0.0, Tone::Reinhard),
            encode(0.5, 0.0, Tone::Clamp)
        );
        assert_eq!(encode(f32::NAN, 0.0, Tone::Clamp), 0);
    }

    #[test]
    fn sixteen_channels_encode_as_the_formula_does_each_alone_and_as_libms_power_does() {
        let linear: [f32; 16] = std::array::from_fn(|k| (k as f32 * 0.071).powi(2) - 0.01);
        for tone in [Tone::Clamp, Tone::Reinhard] {
            // The table's bytes sixteen at once against the formula's one lane at a time (its
            // powers taken alone, not sixteen together).
            let wide = encode_lanes(linear, 1.5, tone);
            for (k, &c) in linear.iter().enumerate() {
                assert_eq!(wide[k], formula_bytes([toned(c, 1.5, tone)])[0]);
            }
        }
        // Every 8-bit step of the curve, against the formula with f32::powf.
        for i in 0..=4096 {
            let v = i as f32 / 4096.0;
            let s = if v <= LINEAR_BELOW {
                12.92 * v
            } else {
                1.055 * v.powf(1.0 / 2.4) - 0.055
            };
            let want = (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
            assert_eq!(encode(v, 0.0, Tone::Clamp), want, "linear {v}");
        }
    }
}
