//! Ideal specular reflection and refraction (Whitted's model), written once over a lane type:
//!
//! - mirror direction  R = D + 2(cos θi)N, with cos θi = −D·N and N on the side D comes from;
//! - Snell's law  η1 sin θi = η2 sin θt; with η = η1/η2, sin²θt = η²(1 − cos²θi), and the
//!   refracted direction T = ηD + (η cos θi − cos θt)N; past the critical angle (sin²θt > 1)
//!   there is no T: total internal reflection;
//! - the exact Fresnel reflectance of a dielectric for unpolarised light,
//!   F = (r_s² + r_p²)/2, r_s = (η cos θi − cos θt)/(η cos θi + cos θt),
//!   r_p = (cos θi − η cos θt)/(cos θi + η cos θt); F = 1 under total internal reflection.
//!   At normal incidence F = ((n − 1)/(n + 1))² for a relative index n.
//!
//! A surface of mirror reflectance kr and transmittance kt sends kr (or kr·F with `fresnel`)
//! of the light along R and kt (or kt·(1 − F)) along T; with no T, the transmitted share goes
//! along R as well. A ray enters a surface when it meets the front of its geometric normal
//! (from outside, η = 1/ior) and leaves it from behind (η = ior).

use crate::material::Material;
use glam::Vec3;
use lanes::{Float, V3, v3};

/// Where a ray meets a surface that reflects or transmits, per lane.
#[derive(Clone, Copy, Debug)]
pub struct Interface<F: Float> {
    /// Unit direction of the arriving ray.
    pub direction: V3<F>,
    /// Unit shading normal (either side).
    pub normal: V3<F>,
    /// Whether the ray arrives at the front of the geometric normal (it enters).
    pub entering: F::Mask,
}

/// The secondary rays of an [`Interface`]: their directions and the share of light each carries.
#[derive(Clone, Copy, Debug)]
pub struct Split<F: Float> {
    /// The mirror direction.
    pub reflected: V3<F>,
    /// The refracted direction (meaningless where `total` holds).
    pub refracted: V3<F>,
    /// Lanes in total internal reflection: no refracted ray.
    pub total: F::Mask,
    /// The share carried along the mirror direction, per channel.
    pub kr: V3<F>,
    /// The share carried along the refracted direction, per channel (0 where `total`).
    pub kt: V3<F>,
}

/// What [`split`] reads of a material, one per lane.
#[derive(Clone, Copy, Debug)]
pub struct Optics<F: Float> {
    /// Mirror reflectance.
    pub kr: V3<F>,
    /// Transmittance.
    pub kt: V3<F>,
    /// Index of refraction.
    pub ior: F,
    /// Lanes whose shares follow the Fresnel term.
    pub fresnel: F::Mask,
}

impl<F: Float> Optics<F> {
    /// One material in every lane.
    pub fn of(m: &Material) -> Self {
        Optics {
            kr: v3::splat(m.kr),
            kt: v3::splat(m.kt),
            ior: F::splat(m.ior),
            fresnel: F::mask(if m.fresnel { u32::MAX } else { 0 }),
        }
    }
}

/// R = D + 2(cos θi)N for the unit normal `n` facing the ray (cos θi = −D·N ≥ 0).
#[inline(always)]
pub fn reflect<F: Float>(d: &V3<F>, n: &V3<F>, cos_i: F) -> V3<F> {
    let two_cos = cos_i + cos_i;
    std::array::from_fn(|a| d[a] + two_cos * n[a])
}

/// Snell's law: the refracted direction of `d` through the unit normal `n` facing it, for the
/// relative index `eta` = η1/η2, and cos θt; `None` lanes (sin²θt > 1) are marked in the mask.
#[inline(always)]
pub fn refract<F: Float>(d: &V3<F>, n: &V3<F>, cos_i: F, eta: F) -> (V3<F>, F, F::Mask) {
    let one = F::splat(1.0);
    let sin2_t = eta * eta * (one - cos_i * cos_i);
    let total = sin2_t.gt(one);
    let cos_t = (one - sin2_t).max(F::splat(0.0)).sqrt();
    let k = eta * cos_i - cos_t;
    (std::array::from_fn(|a| eta * d[a] + k * n[a]), cos_t, total)
}

/// The exact dielectric Fresnel reflectance for cos θi, cos θt and η = η1/η2 (1 where `total`).
#[inline(always)]
pub fn fresnel<F: Float>(cos_i: F, cos_t: F, eta: F, total: F::Mask) -> F {
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let f = (rs * rs + rp * rp) * F::splat(0.5);
    F::select(total, F::splat(1.0), f)
}

/// The module's split of the light at `at` between the mirror and refracted directions.
#[inline(always)]
pub fn split<F: Float>(at: &Interface<F>, m: &Optics<F>) -> Split<F> {
    let zero = F::splat(0.0);
    let d = &at.direction;
    // The shading normal on the side the ray comes from.
    let towards = v3::dot(d, &at.normal).lt(zero);
    let n = v3::select(towards, &at.normal, &v3::neg(&at.normal));
    let cos_i = (-v3::dot(d, &n)).max(zero);
    let one = F::splat(1.0);
    let eta = F::select(at.entering, one / m.ior, m.ior);
    let reflected = reflect(d, &n, cos_i);
    let (refracted, cos_t, total) = refract(d, &n, cos_i, eta);
    let f = fresnel(cos_i, cos_t, eta, total);
    let fr = F::select(m.fresnel, f, one);
    let ft = F::select(m.fresnel, one - f, one);
    let kr = v3::scale(&m.kr, fr);
    let kt = v3::scale(&m.kt, ft);
    // No refracted ray: its share goes along the mirror direction.
    let kr = v3::select(total, &v3::add(&kr, &kt), &kr);
    let kt = v3::select(total, &[zero; 3], &kt);
    Split {
        reflected,
        refracted,
        total,
        kr,
        kt,
    }
}

/// [`split`] at one point in glam's types: (reflected direction, kr share, refracted direction
/// if any, kt share).
pub fn split_one(
    direction: Vec3,
    normal: Vec3,
    entering: bool,
    m: &Material,
) -> (Vec3, Vec3, Option<Vec3>, Vec3) {
    let s = split::<f32>(
        &Interface {
            direction: direction.to_array(),
            normal: normal.to_array(),
            entering,
        },
        &Optics::of(m),
    );
    let t = (!s.total).then(|| Vec3::from_array(s.refracted));
    (
        Vec3::from_array(s.reflected),
        Vec3::from_array(s.kr),
        t,
        Vec3::from_array(s.kt),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass(ior: f32, fresnel: bool) -> Material {
        Material {
            kr: Vec3::ONE,
            kt: Vec3::ONE,
            ior,
            fresnel,
            ..Material::matte(Vec3::ZERO)
        }
    }

    #[test]
    fn fresnel_at_normal_incidence_is_the_closed_form() {
        for n in [1.33f32, 1.5, 2.5] {
            let (r, kr, t, kt) = split_one(-Vec3::Y, Vec3::Y, true, &glass(n, true));
            let want = ((n - 1.0) / (n + 1.0)).powi(2);
            assert!((kr.x - want).abs() < 1e-6, "n = {n}: {} vs {want}", kr.x);
            assert!((kt.x - (1.0 - want)).abs() < 1e-6);
            assert!((r - Vec3::Y).length() < 1e-6);
            assert!((t.unwrap() + Vec3::Y).length() < 1e-6, "straight through");
            // Leaving the medium at normal incidence reflects the same share.
            let (_, back, _, _) = split_one(Vec3::Y, Vec3::Y, false, &glass(n, true));
            assert!((back.x - want).abs() < 1e-6);
        }
    }

    #[test]
    fn snell_law_holds_and_directions_stay_unit() {
        let n = 1.5f32;
        for deg in [10.0f32, 30.0, 60.0, 85.0] {
            let a = deg.to_radians();
            let d = Vec3::new(a.sin(), -a.cos(), 0.0);
            let (r, _, t, _) = split_one(d, Vec3::Y, true, &glass(n, false));
            let t = t.expect("entering never reflects totally");
            let sin_t = t.x / t.length();
            assert!((a.sin() - n * sin_t).abs() < 1e-5, "{deg}°");
            assert!((t.length() - 1.0).abs() < 1e-5 && (r.length() - 1.0).abs() < 1e-5);
            assert!((r - Vec3::new(d.x, -d.y, 0.0)).length() < 1e-6, "mirror");
        }
    }

    #[test]
    fn total_internal_reflection_beyond_the_critical_angle() {
        let n = 1.5f32;
        let critical = (1.0 / n).asin();
        let at = |a: f32| {
            // Inside the glass, going up towards its top face (normal +y), leaving it.
            let d = Vec3::new(a.sin(), a.cos(), 0.0);
            split_one(d, Vec3::Y, false, &glass(n, false))
        };
        let (_, kr, t, kt) = at(critical - 0.01);
        assert!(t.is_some() && kt == Vec3::ONE && kr == Vec3::ONE);
        let (r, kr, t, kt) = at(critical + 0.01);
        assert!(t.is_none(), "no refracted ray");
        assert_eq!((kr, kt), (Vec3::splat(2.0), Vec3::ZERO), "kt joins kr");
        assert!(r.y < 0.0, "back into the glass");
        let (_, kr, _, kt) = split_one(
            Vec3::new((critical + 0.01).sin(), (critical + 0.01).cos(), 0.0),
            Vec3::Y,
            false,
            &glass(n, true),
        );
        assert_eq!((kr, kt), (Vec3::ONE, Vec3::ZERO), "F = 1");
    }

    #[test]
    fn fresnel_grows_to_one_at_grazing_incidence_and_shares_sum_to_one() {
        let m = glass(1.5, true);
        let mut last = 0.0;
        for deg in [0.0f32, 20.0, 40.0, 60.0, 80.0, 89.9] {
            let a = deg.to_radians();
            let (_, kr, _, kt) = split_one(Vec3::new(a.sin(), -a.cos(), 0.0), Vec3::Y, true, &m);
            assert!(kr.x >= last, "{deg}°");
            assert!((kr.x + kt.x - 1.0).abs() < 1e-6);
            last = kr.x;
        }
        assert!(last > 0.9);
    }

    #[test]
    fn the_wide_instance_is_the_scalar_one_in_every_lane() {
        use wide::f32x16;
        let m = glass(1.7, true);
        let dirs: Vec<Vec3> = (0..16)
            .map(|k| {
                let a = k as f32 * 0.1;
                Vec3::new(a.sin(), -a.cos(), 0.3 * a).normalize()
            })
            .collect();
        let normal = Vec3::new(0.1, 1.0, 0.0).normalize();
        let mut rows = [[0.0f32; 16]; 3];
        for (k, d) in dirs.iter().enumerate() {
            (rows[0][k], rows[1][k], rows[2][k]) = (d.x, d.y, d.z);
        }
        let entering = 0b1010_1010_1010_1010;
        let s = split::<f32x16>(
            &Interface {
                direction: v3::rows(&rows),
                normal: v3::splat(normal),
                entering: f32x16::mask(entering),
            },
            &Optics::of(&m),
        );
        for (k, d) in dirs.iter().enumerate() {
            let (r, kr, t, kt) = split_one(*d, normal, entering & (1 << k) != 0, &m);
            assert_eq!(v3::lane(&s.reflected, k), r);
            assert_eq!((v3::lane(&s.kr, k), v3::lane(&s.kt, k)), (kr, kt));
            if let Some(t) = t {
                assert_eq!(v3::lane(&s.refracted, k), t);
            }
        }
    }
}
