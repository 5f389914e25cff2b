//! OpenGL's fixed-function light parameters (glLightfv), mapped one to one onto [`Light`]:
//!
//! | OpenGL | default | penumbra |
//! |---|---|---|
//! | GL_POSITION (x, y, z, w) | (0, 0, 1, 0) | w = 0: directional light travelling along −(x, y, z); otherwise a local light at (x, y, z)/w |
//! | GL_DIFFUSE | (1, 1, 1) | the light's colour |
//! | GL_SPOT_DIRECTION | (0, 0, −1) | the spot axis V_light |
//! | GL_SPOT_CUTOFF | 180 (no spot) | cutoff θ_l in degrees; 180 means a point light |
//! | GL_SPOT_EXPONENT | 0 | angular exponent a_l |
//! | GL_CONSTANT/LINEAR/QUADRATIC_ATTENUATION | 1, 0, 0 | a0, a1, a2 |

use crate::Rgb;
use crate::attenuation::RadialAttenuation;
use crate::error::LightingError;
use crate::light::Light;
use glam::{Vec3, Vec4};

/// GL_SPOT_CUTOFF's special value meaning "not a spotlight".
pub const SPOT_CUTOFF_NONE: f32 = 180.0;

/// A light described by OpenGL's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlLight {
    /// GL_POSITION, homogeneous.
    pub position: Vec4,
    /// GL_DIFFUSE (used as the light's colour).
    pub diffuse: Rgb,
    /// GL_SPOT_DIRECTION.
    pub spot_direction: Vec3,
    /// GL_SPOT_EXPONENT.
    pub spot_exponent: f32,
    /// GL_SPOT_CUTOFF in degrees.
    pub spot_cutoff: f32,
    /// GL_CONSTANT_ATTENUATION.
    pub constant_attenuation: f32,
    /// GL_LINEAR_ATTENUATION.
    pub linear_attenuation: f32,
    /// GL_QUADRATIC_ATTENUATION.
    pub quadratic_attenuation: f32,
}

impl Default for GlLight {
    /// OpenGL's defaults for GL_LIGHT0.
    fn default() -> Self {
        GlLight {
            position: Vec4::new(0.0, 0.0, 1.0, 0.0),
            diffuse: Vec3::ONE,
            spot_direction: Vec3::new(0.0, 0.0, -1.0),
            spot_exponent: 0.0,
            spot_cutoff: SPOT_CUTOFF_NONE,
            constant_attenuation: 1.0,
            linear_attenuation: 0.0,
            quadratic_attenuation: 0.0,
        }
    }
}

impl GlLight {
    /// The equivalent penumbra light.
    pub fn to_light(&self, name: &str) -> Result<Light, LightingError> {
        let p = self.position;
        if p.w == 0.0 {
            if self.spot_cutoff != SPOT_CUTOFF_NONE {
                return Err(LightingError::new(
                    "GL_SPOT_CUTOFF",
                    "a light at infinity (w = 0) cannot be a spotlight: expected 180",
                ));
            }
            return Light::directional(name, -p.truncate(), self.diffuse);
        }
        let position = p.truncate() / p.w;
        let attenuation = RadialAttenuation::new(
            self.constant_attenuation,
            self.linear_attenuation,
            self.quadratic_attenuation,
        )?;
        if self.spot_cutoff == SPOT_CUTOFF_NONE {
            Light::point(name, position, self.diffuse, attenuation)
        } else {
            Light::spot(
                name,
                position,
                self.spot_direction,
                self.spot_cutoff,
                self.spot_exponent,
                self.diffuse,
                attenuation,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::light::LightKind;

    #[test]
    fn defaults_are_a_directional_light_shining_down_minus_z() {
        let light = GlLight::default().to_light("l0").unwrap();
        assert_eq!(
            light.kind,
            LightKind::Directional {
                direction: -Vec3::Z
            }
        );
    }

    #[test]
    fn spot_parameters_map_one_to_one() {
        let gl = GlLight {
            position: Vec4::new(2.0, 4.0, 6.0, 2.0),
            spot_cutoff: 45.0,
            spot_exponent: 8.0,
            spot_direction: Vec3::new(0.0, -2.0, 0.0),
            linear_attenuation: 0.5,
            ..GlLight::default()
        };
        let light = gl.to_light("spot").unwrap();
        let p = Vec3::new(1.0, 2.0, 3.0) - Vec3::new(0.0, 1.0, 0.0) * 2.0;
        let inc = light.illuminate(p).unwrap();
        // Straight below the light on its axis: f_ang = 1, d = 2, f_rad = 1/(1 + 0.5·2).
        assert!((inc.intensity - Vec3::splat(0.5)).length() < 1e-6);
        assert!(
            GlLight {
                spot_cutoff: 95.0,
                ..gl
            }
            .to_light("x")
            .is_err()
        );
        let point = GlLight {
            spot_cutoff: 180.0,
            ..gl
        }
        .to_light("x")
        .unwrap();
        assert!(matches!(point.kind, LightKind::Point { .. }));
    }
}
