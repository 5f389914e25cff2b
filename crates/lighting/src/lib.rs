//! The classic local lighting model (Hearn & Baker, *Computer Graphics with OpenGL*, §10; OpenGL's
//! fixed-function lighting), term by term:
//!
//! I = ka·Ia + ke + Σ_l v_l · f_rad,l · f_ang,l · I_l · (kd·max(N·L, 0) + ks·max(N·H, 0)^ns)
//!
//! with every product taken per RGB channel. Lights ([`Light`]) say what arrives at a point;
//! materials ([`Material`]) say what a surface reflects; [`shade`] combines them and returns each
//! part separately, so shadowed, unshadowed and per-term images are sums of the same numbers.
//! Visibility v_l is supplied by the caller: this crate never traces a ray.
//!
//! Each formula is written once over a lane type ([`lanes::Float`]): [`Prepared::incidence`] and
//! [`terms`] light one point (`f32`) or sixteen at once (`f32x16`), with the same bits in each
//! lane; [`Light::illuminate`] and [`light_terms`] are their one-point forms in glam's types.

#![deny(missing_docs)]

mod attenuation;
mod error;
mod grid;
mod light;
mod material;
mod opengl;
mod optics;
mod shading;
mod shape;
mod validate;

pub use attenuation::{RadialAttenuation, SpotCone, SpotFalloff, angular_attenuation};
pub use error::LightingError;
pub use light::{Incidence, Incident, Light, LightKind, Prepared};
pub use material::{Material, MtlParams, Reflectance, SpecularModel};
pub use opengl::{GlLight, SPOT_CUTOFF_NONE};
pub use optics::{Interface, Optics, Split, fresnel, reflect, refract, split, split_one};
pub use shading::{
    LightTerms, Shaded, Surface, SurfacePoint, Terms, ambient_term, light_terms, shade, terms,
};
pub use shape::{Area, Illumination, MAX_LIGHT_SAMPLES, Shape, Triangles};

/// A linear RGB colour or intensity (channels may exceed 1).
pub type Rgb = glam::Vec3;
