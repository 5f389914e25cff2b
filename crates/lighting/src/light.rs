//! Light sources (Hearn & Baker §10.1): what arrives at a surface point p from each.
//!
//! | kind | L (towards the light) | distance | intensity at p |
//! |---|---|---|---|
//! | point | (P − p)/‖P − p‖ | ‖P − p‖ | I·f_rad(d) |
//! | directional (at infinity) | −direction | ∞ | I (f_rad = 1) |
//! | spot | (P − p)/‖P − p‖ | ‖P − p‖ | I·f_rad(d)·f_ang(V_light·V_obj), V_obj = −L |
//!
//! A light knows nothing of shadows: [`Light::illuminate`] returns the unshadowed intensity and
//! where the light is, and the tracer decides whether to cast a shadow ray.

use crate::Rgb;
use crate::attenuation::{RadialAttenuation, SpotCone, SpotFalloff};
use crate::error::LightingError;
use crate::shape::Area;
use crate::validate::{colour, direction, finite, finite3};
use glam::Vec3;
use lanes::{Float, V3, v3};

/// The kinds of light, with their geometric parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum LightKind {
    /// A local light radiating equally in all directions.
    Point {
        /// Position of the light.
        position: Vec3,
        /// Radial attenuation.
        attenuation: RadialAttenuation,
    },
    /// A light at infinity: parallel rays, no distance attenuation.
    Directional {
        /// Unit direction the light travels in (from the light towards the scene).
        direction: Vec3,
    },
    /// A local light limited to a cone around `axis`.
    Spot {
        /// Position of the light.
        position: Vec3,
        /// Unit cone axis V_light, pointing away from the light.
        axis: Vec3,
        /// Cone half-angle θ_l in degrees, in (0, 90].
        cutoff_degrees: f32,
        /// Angular falloff inside the cone.
        falloff: SpotFalloff,
        /// Radial attenuation.
        attenuation: RadialAttenuation,
    },
}

/// A named light source with a linear RGB colour (channels may exceed 1). What arrives at p is
/// I_l·f_rad(d)·f_ang, with f_rad = 1/(a0 + a1·d + a2·d²) for local lights (1 at infinity) and
/// f_ang = (V_light·V_obj)^a_l inside a spot's cone, 0 outside, 1 for other lights.
///
/// | parameter | kinds | unit | default (scene file) |
/// |---|---|---|---|
/// | `color` I_l | all | linear RGB | (1, 1, 1) |
/// | `position` | point, spot | scene units | required |
/// | `direction` (of travel) | directional | non-zero vector | required |
/// | `axis` V_light | spot | non-zero vector | required |
/// | `cutoff` θ_l | spot | degrees in (0, 90] | required |
/// | `exponent` a_l | spot | ≥ 0 | 1 |
/// | `attenuation` (a0, a1, a2) | point, spot | ≥ 0, not all 0 | (1, 0, 0) |
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Name used for per-light output layers.
    pub name: String,
    /// Emitted intensity I_l per channel.
    pub color: Rgb,
    /// Geometry of the light.
    pub kind: LightKind,
    /// The light's shape and its samples ([`Area`]); `None` for a point source.
    pub area: Option<Area>,
}

/// The light arriving at a point, before any shadow test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incident {
    /// Unit vector from the point towards the light.
    pub l: Vec3,
    /// Distance to the light (`f32::INFINITY` for a directional light).
    pub distance: f32,
    /// I_l·f_rad·f_ang per channel.
    pub intensity: Rgb,
}

impl Light {
    /// A point light; fails on non-finite or negative parameters.
    pub fn point(
        name: &str,
        position: Vec3,
        color: Rgb,
        attenuation: RadialAttenuation,
    ) -> Result<Self, LightingError> {
        Light {
            name: name.into(),
            color,
            kind: LightKind::Point {
                position,
                attenuation,
            },
            area: None,
        }
        .validated()
    }

    /// A light at infinity shining along `direction` (normalised here; must be non-zero).
    pub fn directional(name: &str, direction: Vec3, color: Rgb) -> Result<Self, LightingError> {
        Light {
            name: name.into(),
            color,
            kind: LightKind::Directional { direction },
            area: None,
        }
        .validated()
    }

    /// A textbook spotlight: cone half-angle `cutoff_degrees` in (0, 90], falloff cos^exponent.
    pub fn spot(
        name: &str,
        position: Vec3,
        axis: Vec3,
        cutoff_degrees: f32,
        exponent: f32,
        color: Rgb,
        attenuation: RadialAttenuation,
    ) -> Result<Self, LightingError> {
        Light {
            name: name.into(),
            color,
            kind: LightKind::Spot {
                position,
                axis,
                cutoff_degrees,
                falloff: SpotFalloff::Textbook { exponent },
                attenuation,
            },
            area: None,
        }
        .validated()
    }

    /// Replaces a spotlight's falloff (for example with glTF's smooth one); checked again.
    pub fn with_falloff(mut self, new: SpotFalloff) -> Result<Self, LightingError> {
        if let LightKind::Spot { falloff, .. } = &mut self.kind {
            *falloff = new;
        }
        self.validated()
    }

    /// Gives the light a shape (checked; a light at infinity has none).
    pub fn with_area(mut self, area: Area) -> Result<Self, LightingError> {
        if matches!(self.kind, LightKind::Directional { .. }) {
            return Err(LightingError::new(
                "shape",
                "a directional light is at infinity and has no shape: give a point or spot light one",
            ));
        }
        self.area = Some(area.validated()?);
        Ok(self)
    }

    /// The position of a local light; `None` for a light at infinity.
    pub fn position(&self) -> Option<Vec3> {
        match &self.kind {
            LightKind::Point { position, .. } | LightKind::Spot { position, .. } => Some(*position),
            LightKind::Directional { .. } => None,
        }
    }

    /// Checks every parameter and normalises directions.
    pub fn validated(mut self) -> Result<Self, LightingError> {
        colour("color", self.color)?;
        match &mut self.kind {
            LightKind::Point {
                position,
                attenuation,
            } => {
                check_local(*position, attenuation)?;
            }
            LightKind::Directional { direction: d } => *d = direction("direction", *d)?,
            LightKind::Spot {
                position,
                axis,
                cutoff_degrees,
                falloff,
                attenuation,
            } => {
                check_local(*position, attenuation)?;
                *axis = direction("axis", *axis)?;
                let c = finite("cutoff", *cutoff_degrees)?;
                if !(c > 0.0 && c <= 90.0) {
                    return Err(LightingError::new(
                        "cutoff",
                        format!("expected a cone half-angle in (0°, 90°], found {c}°"),
                    ));
                }
                // Each falloff's exponent and inner angle, where it has them.
                let (exponent, inner) = match *falloff {
                    SpotFalloff::Textbook { exponent } => (Some(exponent), None),
                    SpotFalloff::Smooth { inner_degrees } => (None, Some(inner_degrees)),
                    SpotFalloff::Smoothstep {
                        exponent,
                        inner_degrees,
                    } => (Some(exponent), Some(inner_degrees)),
                };
                if let Some(exponent) = exponent
                    && finite("exponent", exponent)? < 0.0
                {
                    return Err(LightingError::new(
                        "exponent",
                        format!("expected an angular exponent ≥ 0, found {exponent}"),
                    ));
                }
                if let Some(inner) = inner {
                    let i = finite("inner_cutoff", inner)?;
                    if !(0.0..c).contains(&i) {
                        return Err(LightingError::new(
                            "inner_cutoff",
                            format!("expected an inner angle in [0°, cutoff = {c}°), found {i}°"),
                        ));
                    }
                }
            }
        }
        Ok(self)
    }

    /// The light arriving at `p`: direction to the light, distance and unshadowed intensity;
    /// `None` where nothing arrives (outside a spot's cone, or at the light's own position).
    #[inline]
    pub fn illuminate(&self, p: Vec3) -> Option<Incident> {
        self.prepare().illuminate(p)
    }

    /// The light with what does not depend on the lit point (a spot's cone cosines) worked out
    /// once, to light many points.
    #[inline]
    pub fn prepare(&self) -> Prepared<'_> {
        let cone = match &self.kind {
            LightKind::Spot {
                cutoff_degrees,
                falloff,
                ..
            } => Some(SpotCone::new(*falloff, *cutoff_degrees)),
            _ => None,
        };
        Prepared { light: self, cone }
    }
}

/// A light ready to light many points: [`Light::illuminate`], bit for bit, without working out
/// a spot's cone again at each point.
#[derive(Clone, Copy, Debug)]
pub struct Prepared<'a> {
    pub(crate) light: &'a Light,
    pub(crate) cone: Option<SpotCone>,
}

/// The light arriving at one point or at sixteen (one per lane): [`Incident`] over a lane type,
/// meaningful in the lanes of `arrives`.
#[derive(Clone, Copy, Debug)]
pub struct Incidence<F: Float> {
    /// Unit vectors towards the light.
    pub l: V3<F>,
    /// Distances to the light (∞ for a light at infinity).
    pub distance: F,
    /// I_l·f_rad·f_ang per channel.
    pub intensity: V3<F>,
    /// Where light arrives: not at the light's own position, nor outside a spot's cone.
    pub arrives: F::Mask,
}

impl Prepared<'_> {
    /// The light arriving at `p`, as [`Light::illuminate`] gives it.
    #[inline]
    pub fn illuminate(&self, p: Vec3) -> Option<Incident> {
        let i = self.incidence::<f32>(&p.to_array());
        i.arrives.then(|| Incident {
            l: v3::to_vec3(&i.l),
            distance: i.distance,
            intensity: v3::to_vec3(&i.intensity),
        })
    }

    /// The light arriving at the points `p` (one per lane): the table of the module, with
    /// L = v·(1/d), v = P − p, d = |v|, light arriving where 0 < d < ∞ and, for a spot, where
    /// f_ang > 0.
    #[inline(always)]
    pub fn incidence<F: Float>(&self, p: &V3<F>) -> Incidence<F> {
        match &self.light.kind {
            LightKind::Directional { direction } => Incidence {
                l: v3::splat(-*direction),
                distance: F::splat(f32::INFINITY),
                intensity: v3::splat(self.light.color),
                arrives: F::mask(u32::MAX),
            },
            LightKind::Point { position, .. } | LightKind::Spot { position, .. } => {
                self.incidence_from(&v3::splat(*position), p)
            }
        }
    }

    /// The light arriving at the points `p` from the points `from` of a local light (its
    /// position, or points of its shape, one per lane): the module's formulas with P = `from`.
    /// A light at infinity is treated as unattenuated there.
    #[inline(always)]
    pub fn incidence_from<F: Float>(&self, from: &V3<F>, p: &V3<F>) -> Incidence<F> {
        let color = v3::splat(self.light.color);
        let attenuation = match &self.light.kind {
            LightKind::Point { attenuation, .. } | LightKind::Spot { attenuation, .. } => {
                *attenuation
            }
            LightKind::Directional { .. } => RadialAttenuation::NONE,
        };
        let v = v3::sub(from, p);
        let d = v3::dot(&v, &v).sqrt();
        let mut arrives = d.gt(F::splat(0.0)) & d.lt(F::splat(f32::INFINITY));
        let l = v3::scale(&v, F::splat(1.0) / d);
        let mut factor = attenuation.factor(d);
        if let (LightKind::Spot { axis, .. }, Some(cone)) = (&self.light.kind, self.cone) {
            // V_obj = −L: from the light to the surface point.
            let f_ang = cone.factor(v3::dot(&v3::splat(*axis), &v3::neg(&l)));
            arrives = arrives & f_ang.gt(F::splat(0.0));
            factor = factor * f_ang;
        }
        Incidence {
            l,
            distance: d,
            intensity: v3::scale(&color, factor),
            arrives,
        }
    }
}

/// A local light's position must be finite and its attenuation coefficients valid.
fn check_local(position: Vec3, a: &RadialAttenuation) -> Result<(), LightingError> {
    finite3("position", position)?;
    RadialAttenuation::new(a.a0, a.a1, a.a2).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: Rgb = Vec3::ONE;

    #[test]
    fn point_light_direction_distance_and_attenuation() {
        let a = RadialAttenuation::new(1.0, 0.1, 0.01).unwrap();
        let light =
            Light::point("p", Vec3::new(0.0, 4.0, 0.0), Vec3::new(2.0, 1.0, 0.5), a).unwrap();
        let inc = light.illuminate(Vec3::new(3.0, 0.0, 0.0)).unwrap();
        assert!((inc.distance - 5.0).abs() < 1e-6);
        assert!((inc.l - Vec3::new(-0.6, 0.8, 0.0)).length() < 1e-6);
        let f = 1.0 / (1.0 + 0.5 + 0.25);
        assert!((inc.intensity - Vec3::new(2.0, 1.0, 0.5) * f).length() < 1e-6);
        assert!(light.illuminate(Vec3::new(0.0, 4.0, 0.0)).is_none());
    }

    #[test]
    fn directional_lights_are_never_attenuated() {
        let light = Light::directional("sun", Vec3::new(0.0, -2.0, 0.0), WHITE * 3.0).unwrap();
        for p in [Vec3::ZERO, Vec3::splat(1e6), Vec3::new(-1e4, 5.0, 2.0)] {
            let inc = light.illuminate(p).unwrap();
            assert_eq!(inc.intensity, WHITE * 3.0);
            assert_eq!(inc.l, Vec3::Y);
            assert_eq!(inc.distance, f32::INFINITY);
        }
    }

    #[test]
    fn spot_is_dark_just_outside_the_cone_and_cos_a_inside() {
        let light = Light::spot(
            "s",
            Vec3::new(0.0, 1.0, 0.0),
            -Vec3::Y,
            30.0,
            4.0,
            WHITE,
            RadialAttenuation::NONE,
        )
        .unwrap();
        // On the axis: f_ang = 1.
        assert_eq!(light.illuminate(Vec3::ZERO).unwrap().intensity, WHITE);
        // At 29.9° and 30.1° off the axis.
        let at = |deg: f32| Vec3::new(deg.to_radians().tan(), 0.0, 0.0);
        let inside = light.illuminate(at(29.9)).unwrap();
        let c = 29.9f32.to_radians().cos();
        assert!((inside.intensity.x - c.powf(4.0)).abs() < 1e-5);
        assert!(light.illuminate(at(30.1)).is_none());
    }

    #[test]
    fn invalid_parameters_name_their_field() {
        let field = |r: Result<Light, LightingError>| r.unwrap_err().field;
        let none = RadialAttenuation::NONE;
        assert_eq!(
            field(Light::directional("d", Vec3::ZERO, WHITE)),
            "direction"
        );
        assert_eq!(field(Light::directional("d", Vec3::Y, -WHITE)), "color");
        assert_eq!(
            field(Light::point("p", Vec3::splat(f32::NAN), WHITE, none)),
            "position"
        );
        assert_eq!(
            field(Light::spot(
                "s",
                Vec3::ZERO,
                Vec3::Y,
                120.0,
                1.0,
                WHITE,
                none
            )),
            "cutoff"
        );
        assert_eq!(
            field(Light::spot("s", Vec3::ZERO, Vec3::Y, 0.0, 1.0, WHITE, none)),
            "cutoff"
        );
        assert_eq!(
            field(Light::spot(
                "s",
                Vec3::ZERO,
                Vec3::ZERO,
                30.0,
                1.0,
                WHITE,
                none
            )),
            "axis"
        );
        assert_eq!(
            field(Light::spot(
                "s",
                Vec3::ZERO,
                Vec3::Y,
                30.0,
                -1.0,
                WHITE,
                none
            )),
            "exponent"
        );
        let spot = Light::spot("s", Vec3::ZERO, Vec3::Y, 30.0, 1.0, WHITE, none).unwrap();
        assert_eq!(
            field(spot.with_falloff(SpotFalloff::Smooth {
                inner_degrees: 35.0
            })),
            "inner_cutoff"
        );
        let bad = RadialAttenuation {
            a0: 0.0,
            a1: 0.0,
            a2: 0.0,
        };
        assert_eq!(
            field(Light::point("p", Vec3::ZERO, WHITE, bad)),
            "attenuation"
        );
    }
}
