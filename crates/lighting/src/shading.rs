//! The local lighting model at one surface point, returned as its parts:
//!
//! - ambient  = ka·Ia (never shadowed)
//! - emission = ke (never shadowed)
//! - for each light l with incident intensity I_l·f_rad·f_ang (see [`crate::Light::illuminate`]):
//!   diffuse_l = kd·I·max(N·L, 0); specular_l = ks·I·max(N·H, 0)^ns (Blinn-Phong, H = unit(L + V))
//!   or ks·I·max(V·R, 0)^ns (Phong, R = 2(N·L)N − L); both zero where N·L ≤ 0.
//!
//! The shadowed colour is ambient + emission + Σ v_l·(diffuse_l + specular_l) with the
//! visibility v_l ∈ [0, 1] supplied by the tracer; the unshadowed colour is the same sum with
//! every v_l = 1. Both are summed in the same order from the same parts, so the shadowed colour
//! never exceeds the unshadowed one and equals it bit for bit where nothing is blocked.
//!
//! Two-sided lighting, as OpenGL's GL_LIGHT_MODEL_TWO_SIDE: a surface seen from behind is lit as
//! its front, its shading normal turned towards the viewer.

use crate::Rgb;
use crate::light::Incident;
use crate::material::{Material, SpecularModel};
use glam::Vec3;

/// Where and how a surface is seen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position of the point.
    pub position: Vec3,
    /// Unit shading normal (either side; it is turned towards the viewer).
    pub normal: Vec3,
    /// Unit vector from the point towards the viewer.
    pub view: Vec3,
}

impl SurfacePoint {
    /// The shading normal on the viewer's side.
    pub fn facing_normal(&self) -> Vec3 {
        if self.normal.dot(self.view) < 0.0 {
            -self.normal
        } else {
            self.normal
        }
    }
}

/// One light's contribution before visibility.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightTerms {
    /// kd·I·max(N·L, 0).
    pub diffuse: Rgb,
    /// ks·I·(highlight)^ns, zero where N·L ≤ 0.
    pub specular: Rgb,
}

/// The parts of a shaded point, and the shadowed and unshadowed sums built from them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Shaded {
    /// ka·Ia.
    pub ambient: Rgb,
    /// ke.
    pub emission: Rgb,
    /// Σ v_l·diffuse_l.
    pub diffuse: Rgb,
    /// Σ v_l·specular_l.
    pub specular: Rgb,
    /// Σ diffuse_l.
    pub unshadowed_diffuse: Rgb,
    /// Σ specular_l.
    pub unshadowed_specular: Rgb,
}

impl Shaded {
    /// ambient + emission + diffuse + specular, with shadows.
    pub fn shadowed(&self) -> Rgb {
        self.ambient + self.emission + self.diffuse + self.specular
    }

    /// ambient + emission + diffuse + specular, as if no light were blocked.
    pub fn unshadowed(&self) -> Rgb {
        self.ambient + self.emission + self.unshadowed_diffuse + self.unshadowed_specular
    }

    /// Adds one light's terms with visibility `v` (in light order, as [`shade`] does).
    pub fn add_light(&mut self, terms: &LightTerms, v: f32) {
        self.add_shadowed_light(terms, v);
        self.unshadowed_diffuse += terms.diffuse;
        self.unshadowed_specular += terms.specular;
    }

    /// [`Shaded::add_light`] for the shadowed parts only (what a picture alone needs).
    pub fn add_shadowed_light(&mut self, terms: &LightTerms, v: f32) {
        self.diffuse += terms.diffuse * v;
        self.specular += terms.specular * v;
    }
}

/// ka·Ia.
pub fn ambient_term(material: &Material, ambient: Rgb) -> Rgb {
    material.ka * ambient
}

/// The diffuse and specular terms of one light at a point, before visibility.
#[inline]
pub fn light_terms(surface: &SurfacePoint, material: &Material, incident: &Incident) -> LightTerms {
    let n = surface.facing_normal();
    let l = incident.l;
    let n_dot_l = n.dot(l);
    // Lit from the front: chosen by a select, not a branch (which way it goes is a coin toss
    // from one pixel to the next along a silhouette).
    let front = n_dot_l > 0.0;
    let diffuse = material.kd * incident.intensity * n_dot_l;
    let diffuse = Vec3::select(glam::BVec3::splat(front), diffuse, Vec3::ZERO);
    if material.ks == Vec3::ZERO {
        // No highlight to weigh: skip the power (the result would be ks·… = 0 anyway).
        return LightTerms {
            diffuse,
            specular: Vec3::ZERO,
        };
    }
    if !front {
        return LightTerms::default();
    }
    let highlight = match material.specular_model {
        SpecularModel::BlinnPhong => n.dot((l + surface.view).normalize_or_zero()),
        SpecularModel::Phong => surface.view.dot(2.0 * n_dot_l * n - l),
    };
    LightTerms {
        diffuse,
        specular: material.ks * incident.intensity * highlight.max(0.0).powf(material.ns),
    }
}

/// Shades a point: `lights` yields each light's incident light (`None` where it sends nothing)
/// and visibility; `per_light` receives each light's terms, in order (cleared first, so a reused
/// buffer allocates nothing).
pub fn shade<I>(
    surface: &SurfacePoint,
    material: &Material,
    ambient: Rgb,
    lights: I,
    per_light: &mut Vec<LightTerms>,
) -> Shaded
where
    I: IntoIterator<Item = (Option<Incident>, f32)>,
{
    per_light.clear();
    let mut shaded = Shaded {
        ambient: ambient_term(material, ambient),
        emission: material.ke,
        ..Shaded::default()
    };
    for (incident, visibility) in lights {
        let terms = incident
            .map(|i| light_terms(surface, material, &i))
            .unwrap_or_default();
        shaded.add_light(&terms, visibility);
        per_light.push(terms);
    }
    shaded
}
