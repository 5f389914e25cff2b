//! Attenuation of a local light with distance and with angle.
//!
//! **Radial** (Hearn & Baker eq. 10-2): f_rad(d) = 1 / (a0 + a1·d + a2·d²); 1 for lights at
//! infinity. OpenGL's default is (a0, a1, a2) = (1, 0, 0): no attenuation.
//!
//! **Angular**, for a spotlight with unit axis V_light, cutoff half-angle θ_l and exponent a_l,
//! with V_obj the unit vector from the light to the surface point (eq. 10-5):
//!
//! | case | f_ang |
//! |---|---|
//! | not a spotlight | 1 |
//! | V_light·V_obj < cos θ_l (outside the cone) | 0 |
//! | otherwise | (V_light·V_obj)^a_l |
//!
//! Two more, explicitly named, soften the cone's edge between an inner angle θ_inner and the
//! cutoff, with t = clamp((cos α − cos θ_l) / (cos θ_inner − cos θ_l), 0, 1): glTF's
//! `KHR_lights_punctual`, f_ang = t², and the cubic smooth step of POV-Ray's `spotlight` (between
//! its `falloff` and `radius`, times cos^tightness α) and pbrt-v4's (between `coneangle` and
//! `coneangle − conedelta`, no power), f_ang = cos^a_l α · t²(3 − 2t).

use crate::error::LightingError;
use crate::validate::finite;
use lanes::Float;

/// Radial attenuation coefficients: f_rad(d) = 1 / (a0 + a1·d + a2·d²).
///
/// | key | meaning | default |
/// |---|---|---|
/// | `a0` | constant term (GL_CONSTANT_ATTENUATION) | 1 |
/// | `a1` | linear term per unit distance (GL_LINEAR_ATTENUATION) | 0 |
/// | `a2` | quadratic term per unit distance² (GL_QUADRATIC_ATTENUATION) | 0 |
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadialAttenuation {
    /// Constant coefficient.
    pub a0: f32,
    /// Linear coefficient.
    pub a1: f32,
    /// Quadratic coefficient.
    pub a2: f32,
}

impl Default for RadialAttenuation {
    fn default() -> Self {
        Self::NONE
    }
}

impl RadialAttenuation {
    /// OpenGL's default (1, 0, 0): no attenuation.
    pub const NONE: RadialAttenuation = RadialAttenuation {
        a0: 1.0,
        a1: 0.0,
        a2: 0.0,
    };

    /// Physical inverse-square falloff (0, 0, 1).
    pub const INVERSE_SQUARE: RadialAttenuation = RadialAttenuation {
        a0: 0.0,
        a1: 0.0,
        a2: 1.0,
    };

    /// Checked coefficients: finite, non-negative and not all zero.
    pub fn new(a0: f32, a1: f32, a2: f32) -> Result<Self, LightingError> {
        for (name, v) in [("a0", a0), ("a1", a1), ("a2", a2)] {
            let field = format!("attenuation.{name}");
            if finite(&field, v)? < 0.0 {
                return Err(LightingError::new(
                    field,
                    format!("expected a coefficient ≥ 0, found {v}"),
                ));
            }
        }
        if a0 == 0.0 && a1 == 0.0 && a2 == 0.0 {
            return Err(LightingError::new(
                "attenuation",
                "a0, a1 and a2 are all zero: f_rad = 1/0; expected at least one positive coefficient",
            ));
        }
        Ok(RadialAttenuation { a0, a1, a2 })
    }

    /// f_rad(d) = 1 / (a0 + a1·d + a2·d²), at one distance or at sixteen.
    #[inline(always)]
    pub fn factor<F: Float>(&self, d: F) -> F {
        let denominator = F::splat(self.a0) + F::splat(self.a1) * d + F::splat(self.a2) * d * d;
        F::splat(1.0) / denominator
    }
}

/// How a spotlight's intensity falls off away from its axis, with cos α = V_light·V_obj:
///
/// | falloff | inside the cone (α ≤ θ_l) | parameter |
/// |---|---|---|
/// | `Textbook` (default) | cos^a_l α | exponent a_l ≥ 0 |
/// | `Smooth` (glTF) | t², t = clamp((cos α − cos θ_l)/(cos θ_inner − cos θ_l), 0, 1) | inner angle in [0, θ_l) degrees |
/// | `Smoothstep` (POV-Ray, pbrt-v4) | cos^a_l α · t²(3 − 2t), t as for `Smooth` | exponent a_l ≥ 0, inner angle in [0, θ_l) degrees |
///
/// Outside the cone all are 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SpotFalloff {
    /// The textbook's (V_light·V_obj)^exponent inside the cutoff cone, 0 outside (the default).
    Textbook {
        /// Angular attenuation exponent a_l ≥ 0.
        exponent: f32,
    },
    /// glTF's smooth step from 1 inside `inner_degrees` to 0 at the cutoff (outer) angle.
    Smooth {
        /// Half-angle in degrees where the falloff starts, in [0, cutoff).
        inner_degrees: f32,
    },
    /// The textbook's power times the cubic smooth step t²(3 − 2t) from 1 inside
    /// `inner_degrees` to 0 at the cutoff angle (POV-Ray's `spotlight`, pbrt-v4's `spot`).
    Smoothstep {
        /// Angular attenuation exponent a_l ≥ 0 (POV-Ray's `tightness`; 0 for pbrt-v4).
        exponent: f32,
        /// Half-angle in degrees where the falloff starts, in [0, cutoff) (POV-Ray's `radius`).
        inner_degrees: f32,
    },
}

/// f_ang for a spot of the given cutoff half-angle, with cos_alpha = V_light·V_obj.
pub fn angular_attenuation(falloff: &SpotFalloff, cutoff_degrees: f32, cos_alpha: f32) -> f32 {
    SpotCone::new(*falloff, cutoff_degrees).factor::<f32>(cos_alpha)
}

/// A spotlight's cone with its cosines worked out once, so that f_ang at each of many points
/// costs no cosine: the same numbers, in the same order, as [`angular_attenuation`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotCone {
    falloff: SpotFalloff,
    cos_cutoff: f32,
    /// cos θ_inner − cos θ_l, at least 10⁻³ (the smooth falloff's denominator).
    smooth_span: f32,
}

impl SpotCone {
    /// The cone of a spot with this falloff and cutoff half-angle (degrees).
    pub fn new(falloff: SpotFalloff, cutoff_degrees: f32) -> Self {
        let cos_cutoff = cutoff_degrees.to_radians().cos();
        let smooth_span = match falloff {
            SpotFalloff::Textbook { .. } => 1.0,
            SpotFalloff::Smooth { inner_degrees }
            | SpotFalloff::Smoothstep { inner_degrees, .. } => {
                (inner_degrees.to_radians().cos() - cos_cutoff).max(1e-3)
            }
        };
        SpotCone {
            falloff,
            cos_cutoff,
            smooth_span,
        }
    }

    /// f_ang with cos_alpha = V_light·V_obj, at one point or at sixteen.
    #[inline(always)]
    pub fn factor<F: Float>(&self, cos_alpha: F) -> F {
        let cutoff = F::splat(self.cos_cutoff);
        let inside = !cos_alpha.lt(cutoff);
        // The smooth falloffs' t (the module's formula).
        let t = || ((cos_alpha - cutoff) / F::splat(self.smooth_span)).clamp(0.0, 1.0);
        let f = match self.falloff {
            SpotFalloff::Textbook { exponent } => cos_alpha.powf(F::splat(exponent)),
            SpotFalloff::Smooth { .. } => {
                let t = t();
                t * t
            }
            SpotFalloff::Smoothstep { exponent, .. } => {
                let t = t();
                cos_alpha.powf(F::splat(exponent)) * (t * t * (F::splat(3.0) - F::splat(2.0) * t))
            }
        };
        F::select(inside, f, F::splat(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radial_factor_is_the_lecture_formula() {
        let a = RadialAttenuation::new(1.0, 0.5, 0.25).unwrap();
        assert_eq!(a.factor(0.0), 1.0);
        assert!((a.factor(2.0) - 1.0 / (1.0 + 1.0 + 1.0)).abs() < 1e-7);
        assert!((a.factor(4.0) - 1.0 / 7.0).abs() < 1e-7);
        assert_eq!(RadialAttenuation::default().factor(123.0), 1.0);
        assert!((RadialAttenuation::INVERSE_SQUARE.factor(3.0) - 1.0 / 9.0).abs() < 1e-7);
    }

    #[test]
    fn invalid_coefficients_name_the_field() {
        let e = RadialAttenuation::new(1.0, -0.1, 0.0).unwrap_err();
        assert_eq!(e.field, "attenuation.a1");
        assert_eq!(
            RadialAttenuation::new(0.0, 0.0, 0.0).unwrap_err().field,
            "attenuation"
        );
        assert_eq!(
            RadialAttenuation::new(f32::NAN, 0.0, 0.0)
                .unwrap_err()
                .field,
            "attenuation.a0"
        );
    }

    #[test]
    fn textbook_spot_is_zero_outside_cos_power_inside_one_on_axis() {
        let f = SpotFalloff::Textbook { exponent: 3.0 };
        let cut = 30.0f32;
        let edge = cut.to_radians().cos();
        assert_eq!(angular_attenuation(&f, cut, 1.0), 1.0);
        assert_eq!(angular_attenuation(&f, cut, edge - 1e-4), 0.0);
        let inside = edge + 1e-3;
        assert!((angular_attenuation(&f, cut, inside) - inside.powi(3)).abs() < 1e-6);
        let c = 25f32.to_radians().cos();
        assert!((angular_attenuation(&f, cut, c) - c * c * c).abs() < 1e-6);
        // Exponent 0: a hard-edged uniform cone.
        assert_eq!(
            angular_attenuation(&SpotFalloff::Textbook { exponent: 0.0 }, cut, inside),
            1.0
        );
    }

    #[test]
    fn smooth_falloff_is_continuous_at_both_edges() {
        let f = SpotFalloff::Smooth {
            inner_degrees: 20.0,
        };
        let (cut, inner) = (40.0f32, 20.0f32);
        let at = |deg: f32| angular_attenuation(&f, cut, deg.to_radians().cos());
        assert!(at(cut - 0.01) < 1e-6 && at(cut + 0.01) == 0.0);
        assert!((at(inner + 0.01) - 1.0).abs() < 1e-3 && at(inner - 0.01) == 1.0);
        // Monotone in between.
        let samples: Vec<f32> = (0..=40).map(|i| at(inner + i as f32 * 0.5)).collect();
        assert!(samples.windows(2).all(|w| w[1] <= w[0] + 1e-7));
        // Halfway between the two cosines, t = ½ and f_ang = ¼.
        let mid = (inner.to_radians().cos() + cut.to_radians().cos()) / 2.0;
        assert!((angular_attenuation(&f, cut, mid) - 0.25).abs() < 1e-5);
    }

    #[test]
    fn smoothstep_falloff_is_the_power_times_the_cubic_step() {
        let (cut, inner) = (40.0f32, 20.0f32);
        let (c_cut, c_inner) = (cut.to_radians().cos(), inner.to_radians().cos());
        for exponent in [0.0f32, 1.0, 7.5] {
            let f = SpotFalloff::Smoothstep {
                exponent,
                inner_degrees: inner,
            };
            let at = |c: f32| angular_attenuation(&f, cut, c);
            // Inside the inner cone the textbook's power alone; outside the cutoff nothing.
            let c = 15f32.to_radians().cos();
            assert!((at(c) - c.powf(exponent)).abs() < 1e-6, "{exponent}");
            assert_eq!(at(c_cut - 1e-4), 0.0);
            assert!(at(c_cut + 1e-6) < 1e-6);
            // A quarter of the way up from the cutoff's cosine, t = ¼: 3t² − 2t³ = 5/32.
            let q = c_cut + (c_inner - c_cut) / 4.0;
            let want = q.powf(exponent) * 5.0 / 32.0;
            assert!(
                (at(q) - want).abs() < 1e-5,
                "{exponent}: {} vs {want}",
                at(q)
            );
            // Halfway, t = ½: the step is ½.
            let m = (c_cut + c_inner) / 2.0;
            assert!((at(m) - m.powf(exponent) / 2.0).abs() < 1e-5, "{exponent}");
        }
    }
}
