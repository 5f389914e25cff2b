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
use crate::light::{Incidence, Incident};
use crate::material::{Material, Reflectance};
use glam::Vec3;
use lanes::{Float, V3, v3};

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
    let t = terms::<f32>(
        &Surface::from(surface),
        &Reflectance::of(material),
        &Incidence {
            l: incident.l.to_array(),
            distance: incident.distance,
            intensity: incident.intensity.to_array(),
            arrives: true,
        },
    );
    LightTerms {
        diffuse: v3::to_vec3(&t.diffuse),
        specular: v3::to_vec3(&t.specular),
    }
}

/// Where and how one surface point, or sixteen (one per lane), are seen: [`SurfacePoint`] over
/// a lane type.
#[derive(Clone, Copy, Debug)]
pub struct Surface<F> {
    /// Positions.
    pub position: V3<F>,
    /// Unit shading normals (either side; each is turned towards its viewer).
    pub normal: V3<F>,
    /// Unit vectors towards the viewer.
    pub view: V3<F>,
}

impl From<&SurfacePoint> for Surface<f32> {
    fn from(s: &SurfacePoint) -> Self {
        Surface {
            position: s.position.to_array(),
            normal: s.normal.to_array(),
            view: s.view.to_array(),
        }
    }
}

/// One light's diffuse and specular terms at one point or at sixteen: [`LightTerms`] over a lane
/// type.
#[derive(Clone, Copy, Debug)]
pub struct Terms<F> {
    /// kd·I·max(N·L, 0).
    pub diffuse: V3<F>,
    /// ks·I·(highlight)^ns, zero where N·L ≤ 0.
    pub specular: V3<F>,
}

impl<F: Float> Terms<F> {
    /// Where the light adds something: diffuse + specular > 0 in some channel.
    #[inline(always)]
    pub fn contributes(&self) -> F::Mask {
        let sum = v3::add(&self.diffuse, &self.specular);
        let zero = F::splat(0.0);
        sum[0].gt(zero) | sum[1].gt(zero) | sum[2].gt(zero)
    }
}

/// The diffuse and specular terms of one light, before visibility, at one point or at sixteen
/// (the module's formulas, lane by lane): N is the shading normal turned to the viewer;
/// diffuse = (kd·I)·(N·L) where N·L > 0; the highlight, where N·L > 0 and ks ≠ 0, is
/// N·unit(L + V) (Blinn-Phong, 0 where L + V = 0) or V·(2(N·L)N − L) (Phong), and
/// specular = (ks·I)·max(highlight, 0)^ns. Lanes where the light does not arrive hold no meaning.
#[inline(always)]
pub fn terms<F: Float>(
    surface: &Surface<F>,
    m: &Reflectance<F>,
    incident: &Incidence<F>,
) -> Terms<F> {
    let zero = F::splat(0.0);
    let back = v3::dot(&surface.normal, &surface.view).lt(zero);
    let n = v3::select(back, &v3::neg(&surface.normal), &surface.normal);
    let l = &incident.l;
    let n_dot_l = v3::dot(&n, l);
    // Lit from the front: a selection, not a branch (which way it goes is a coin toss from one
    // pixel to the next along a silhouette).
    let front = n_dot_l.gt(zero);
    let kd_i = v3::mul(&m.kd, &incident.intensity);
    let diffuse = v3::only(front, &v3::scale(&kd_i, n_dot_l));
    let lit = front & m.shiny;
    if !F::any(lit) {
        return Terms {
            diffuse,
            specular: [zero; 3],
        };
    }
    let blinn = || {
        v3::dot(
            &n,
            &v3::normalize_or(&v3::add(l, &surface.view), &[zero; 3]),
        )
    };
    let phong = || {
        let r = v3::sub(&v3::scale(&n, F::splat(2.0) * n_dot_l), l);
        v3::dot(&surface.view, &r)
    };
    let highlight = if !F::any(m.phong) {
        blinn()
    } else if !F::any(!m.phong) {
        phong()
    } else {
        F::select(m.phong, phong(), blinn())
    };
    let ks_i = v3::mul(&m.ks, &incident.intensity);
    let power = highlight.max(zero).powf(m.ns);
    Terms {
        diffuse,
        specular: v3::only(lit, &v3::scale(&ks_i, power)),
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
