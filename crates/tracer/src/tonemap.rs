//! From linear radiance to an 8-bit PNG pixel: v = c·2^exposure, then a tone curve, then the
//! sRGB transfer function (IEC 61966-2-1): 12.92·v below 0.0031308, else 1.055·v^(1/2.4) − 0.055.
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
    let v = (linear * scale).max(0.0);
    let v = match tone {
        Tone::Clamp => v.min(1.0),
        Tone::Reinhard => v / (1.0 + v),
    };
    let v = if v.is_nan() { 0.0 } else { v };
    let s = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5).clamp(0.0, 255.0) as u8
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
}
