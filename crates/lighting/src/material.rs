//! Surface materials of the local lighting model.
//!
//! | field | meaning | default | MTL |
//! |---|---|---|---|
//! | `ka` | ambient reflectance (of Ia) | = kd | `Ka` |
//! | `kd` | Lambert diffuse reflectance | 0.8 grey | `Kd` |
//! | `ks` | specular reflectance | 0 | `Ks` |
//! | `ke` | emission, added unlit and unshadowed | 0 | `Ke` |
//! | `ns` | specular (shininess) exponent, ≥ 0 | 32 | `Ns` |
//! | `specular_model` | Blinn-Phong (N·H) or Phong (V·R) | Blinn-Phong | |
//! | `kr` | mirror reflectance | 0 | `illum` 3–7: = Ks |
//! | `kt` | transmittance | 0 | `illum` 4, 6, 7, 9: `Tf`; else 1 − `d` |
//! | `ior` | index of refraction | 1 | `Ni` |
//! | `fresnel` | kr and kt scaled by the Fresnel term ([`crate::split`]) | false | `illum` 7 |
//!
//! Colours are linear RGB reflectances per channel, so a red surface (kd = (1, 0, 0)) under a
//! green light is black.

use crate::Rgb;
use crate::error::LightingError;
use crate::validate::{colour, finite};
use glam::Vec3;
use lanes::{Float, V3, v3};

/// Which highlight term the specular reflection uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpecularModel {
    /// ks·max(N·H, 0)^ns with H the unit half-vector of L and V (OpenGL's; the default).
    #[default]
    BlinnPhong,
    /// ks·max(V·R, 0)^ns with R = 2(N·L)N − L the mirror direction of L.
    Phong,
}

/// A surface's reflectances and emission: I = ka·Ia + ke + Σ_l I_l·(kd·max(N·L, 0) +
/// ks·max(N·H, 0)^ns), per RGB channel (V·R in place of N·H with [`SpecularModel::Phong`]).
///
/// | field | meaning | range | default |
/// |---|---|---|---|
/// | `ka` | ambient reflectance | RGB ≥ 0 | = kd |
/// | `kd` | diffuse reflectance | RGB ≥ 0 | 0.8 grey |
/// | `ks` | specular reflectance | RGB ≥ 0 | 0 |
/// | `ke` | emission | RGB ≥ 0 | 0 |
/// | `ns` | shininess exponent | ≥ 0 | 32 |
/// | `kr`, `kt`, `ior` | mirror, transmission, index of refraction | RGB ≥ 0, > 0 | 0, 0, 1 |
/// | `fresnel` | kr·F and kt·(1 − F) in place of kr and kt | | false |
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Ambient reflectance.
    pub ka: Rgb,
    /// Diffuse reflectance.
    pub kd: Rgb,
    /// Specular reflectance.
    pub ks: Rgb,
    /// Emitted intensity.
    pub ke: Rgb,
    /// Specular exponent.
    pub ns: f32,
    /// Highlight formula.
    pub specular_model: SpecularModel,
    /// Mirror reflectance: the share of light seen along the mirror direction.
    pub kr: Rgb,
    /// Transmittance: the share seen through the surface (and the filter of shadows through it).
    pub kt: Rgb,
    /// Index of refraction of the medium behind the surface's front.
    pub ior: f32,
    /// True: kr and kt are scaled by the dielectric Fresnel term.
    pub fresnel: bool,
}

/// The MTL statements a material is built from, absent ones as `None`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlParams {
    /// `Ka`.
    pub ka: Option<Rgb>,
    /// `Kd`.
    pub kd: Option<Rgb>,
    /// `Ks`.
    pub ks: Option<Rgb>,
    /// `Ke`.
    pub ke: Option<Rgb>,
    /// `Ns`.
    pub ns: Option<f32>,
    /// `d` (opacity).
    pub d: Option<f32>,
    /// `Ni`.
    pub ni: Option<f32>,
    /// `Tf` (transmission filter).
    pub tf: Option<Rgb>,
    /// `illum`.
    pub illum: Option<u8>,
}

impl Default for Material {
    fn default() -> Self {
        Material::matte(Vec3::splat(0.8))
    }
}

impl Material {
    /// A purely diffuse surface; ka = kd.
    pub fn matte(kd: Rgb) -> Self {
        Material {
            ka: kd,
            kd,
            ks: Vec3::ZERO,
            ke: Vec3::ZERO,
            ns: 32.0,
            specular_model: SpecularModel::BlinnPhong,
            kr: Vec3::ZERO,
            kt: Vec3::ZERO,
            ior: 1.0,
            fresnel: false,
        }
    }

    /// A diffuse surface with a white-ish highlight of reflectance `ks` and exponent `ns`.
    pub fn plastic(kd: Rgb, ks: Rgb, ns: f32) -> Self {
        Material {
            ks,
            ns,
            ..Material::matte(kd)
        }
    }

    /// A highlight-dominated surface whose specular colour is `ks`, with little diffuse.
    pub fn metal(ks: Rgb, ns: f32) -> Self {
        Material {
            ks,
            ns,
            ..Material::matte(ks * 0.1)
        }
    }

    /// A surface that emits `ke` (and reflects nothing).
    pub fn emissive(ke: Rgb) -> Self {
        Material {
            ke,
            ..Material::matte(Vec3::ZERO)
        }
    }

    /// Uses Phong's V·R highlight instead of Blinn-Phong's N·H.
    pub fn with_phong(mut self) -> Self {
        self.specular_model = SpecularModel::Phong;
        self
    }

    /// Builds a material from MTL data: Ka absent means ka = kd; `illum` 0 and 1 have no
    /// highlight; `illum` 3 to 7 reflect (kr = Ks); the transparent models (`illum` 4, 6, 7
    /// and 9) transmit their filter `Tf` where given; otherwise opacity `d` gives kt = 1 − d;
    /// `illum` 7 ("Fresnel on") splits kr and kt by the Fresnel term. (`illum` 5's Fresnel is
    /// not applied: a mirror without transmission keeps kr = Ks.)
    pub fn from_mtl(m: &MtlParams) -> Result<Self, LightingError> {
        let base = Material::default();
        let kd = m.kd.unwrap_or(base.kd);
        let illum = m.illum.unwrap_or(2);
        let ks = if illum < 2 {
            Vec3::ZERO
        } else {
            m.ks.unwrap_or(Vec3::ZERO)
        };
        Material {
            ka: m.ka.unwrap_or(kd),
            kd,
            ks,
            ke: m.ke.unwrap_or(Vec3::ZERO),
            ns: m.ns.unwrap_or(base.ns),
            specular_model: SpecularModel::BlinnPhong,
            kr: if (3..=7).contains(&illum) {
                ks
            } else {
                Vec3::ZERO
            },
            kt: match m.tf {
                Some(tf) if matches!(illum, 4 | 6 | 7 | 9) => tf,
                _ => Vec3::splat(1.0 - m.d.unwrap_or(1.0).clamp(0.0, 1.0)),
            },
            ior: m.ni.unwrap_or(1.0),
            fresnel: illum == 7,
        }
        .validated()
    }

    /// The first channel (0, 1, 2 for r, g, b) in which the surface could send on more light
    /// than reaches it, with the amount: kr + kt above 1, or with `fresnel` (whose shares
    /// kr·F + kt·(1 − F) never exceed the larger) kr or kt above 1.
    pub fn over_unity(&self) -> Option<(usize, f32)> {
        let most = if self.fresnel {
            self.kr.max(self.kt)
        } else {
            self.kr + self.kt
        };
        let c = most.to_array().iter().position(|&s| s > 1.0)?;
        Some((c, most[c]))
    }

    /// Checks that colours are finite and non-negative and the exponent is ≥ 0.
    pub fn validated(self) -> Result<Self, LightingError> {
        // kd before ka, which defaults to it.
        for (field, c) in [
            ("kd", self.kd),
            ("ka", self.ka),
            ("ks", self.ks),
            ("ke", self.ke),
            ("kr", self.kr),
            ("kt", self.kt),
        ] {
            colour(field, c)?;
        }
        if finite("ns", self.ns)? < 0.0 {
            return Err(LightingError::new(
                "ns",
                format!("expected a shininess ≥ 0, found {}", self.ns),
            ));
        }
        if finite("ior", self.ior)? <= 0.0 {
            return Err(LightingError::new(
                "ior",
                format!("expected an index of refraction > 0, found {}", self.ior),
            ));
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mtl_conventions() {
        let m = Material::from_mtl(&MtlParams {
            kd: Some(Vec3::new(0.5, 0.2, 0.1)),
            ks: Some(Vec3::splat(0.3)),
            d: Some(0.25),
            illum: Some(1),
            ..MtlParams::default()
        })
        .unwrap();
        assert_eq!(m.ka, m.kd);
        assert_eq!(m.ks, Vec3::ZERO, "illum 1 has no highlight");
        assert_eq!(m.kt, Vec3::splat(0.75));
        let mirror = Material::from_mtl(&MtlParams {
            ks: Some(Vec3::splat(0.9)),
            illum: Some(3),
            ..MtlParams::default()
        })
        .unwrap();
        assert_eq!(mirror.kr, Vec3::splat(0.9));
        assert!(!mirror.fresnel && mirror.kt == Vec3::ZERO);
        // A transparent model transmits its filter; others ignore it (a light's `Tf 1 1 1`).
        let tf = Vec3::new(0.9, 0.5, 0.1);
        let glass = Material::from_mtl(&MtlParams {
            tf: Some(tf),
            ni: Some(1.5),
            illum: Some(7),
            ..MtlParams::default()
        })
        .unwrap();
        assert_eq!((glass.kt, glass.ior, glass.fresnel), (tf, 1.5, true));
        let opaque = Material::from_mtl(&MtlParams {
            tf: Some(tf),
            illum: Some(2),
            ..MtlParams::default()
        })
        .unwrap();
        assert_eq!(opaque.kt, Vec3::ZERO);
    }

    #[test]
    fn named_constructors_say_what_they_are() {
        let gold = Material::metal(Vec3::new(1.0, 0.8, 0.3), 200.0);
        assert_eq!((gold.ks, gold.ns), (Vec3::new(1.0, 0.8, 0.3), 200.0));
        assert!(gold.kd.max_element() < gold.ks.min_element());
        let lamp = Material::emissive(Vec3::splat(5.0));
        assert_eq!(
            (lamp.ke, lamp.kd, lamp.ks),
            (Vec3::splat(5.0), Vec3::ZERO, Vec3::ZERO)
        );
        let red = Material::plastic(Vec3::X, Vec3::splat(0.5), 16.0).with_phong();
        assert_eq!(red.specular_model, SpecularModel::Phong);
        for m in [gold, lamp, red, Material::matte(Vec3::ONE)] {
            assert!(m.validated().is_ok());
        }
    }

    #[test]
    fn invalid_fields_are_named() {
        let e = Material {
            ns: -1.0,
            ..Material::default()
        }
        .validated()
        .unwrap_err();
        assert_eq!(e.field, "ns");
        // A matte material's ka is its kd: the kd the user gave is named.
        let e = Material::matte(Vec3::new(0.5, -0.1, 0.0))
            .validated()
            .unwrap_err();
        assert_eq!(e.field, "kd");
        let e = Material {
            ka: Vec3::new(0.5, -0.1, 0.0),
            ..Material::default()
        }
        .validated()
        .unwrap_err();
        assert_eq!(e.field, "ka");
        let e = Material::plastic(Vec3::ONE, Vec3::splat(f32::NAN), 8.0)
            .validated()
            .unwrap_err();
        assert_eq!(e.field, "ks");
    }
}

/// What [`crate::terms`] reads of the materials of one point or of sixteen (one per lane): kd,
/// ks and ns per lane, which lanes use Phong's highlight and which have one at all (ks ≠ 0).
#[derive(Clone, Copy, Debug)]
pub struct Reflectance<F: Float> {
    /// Diffuse reflectance.
    pub kd: V3<F>,
    /// Specular reflectance.
    pub ks: V3<F>,
    /// Specular exponent.
    pub ns: F,
    /// Lanes whose highlight is Phong's V·R (the others Blinn-Phong's N·H).
    pub phong: F::Mask,
    /// Lanes with a highlight: ks ≠ 0.
    pub shiny: F::Mask,
}

impl<F: Float> Reflectance<F> {
    /// One material in every lane.
    #[inline]
    pub fn of(m: &Material) -> Self {
        let all = |b: bool| F::mask(if b { u32::MAX } else { 0 });
        Reflectance {
            kd: v3::splat(m.kd),
            ks: v3::splat(m.ks),
            ns: F::splat(m.ns),
            phong: all(m.specular_model == SpecularModel::Phong),
            shiny: all(m.ks != Vec3::ZERO),
        }
    }
}
