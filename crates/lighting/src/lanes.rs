//! The lighting model at sixteen surface points at once, one point per SIMD lane: lane k of
//! [`Prepared::illuminate_lanes`] is what [`Prepared::illuminate`] gives at point k, and lane k
//! of [`light_terms_lanes`] what [`light_terms`] gives, bit for bit. Each formula is worked out
//! with the same operations in the same order, a branch becoming a per-lane selection; what
//! takes a power (a spot's falloff, a highlight) is left to the scalar functions, lane by lane.

use crate::light::{Incident, LightKind, Prepared};
use crate::material::Material;
use crate::shading::{LightTerms, SurfacePoint, light_terms};
use glam::Vec3;
use wide::f32x16;

/// Sixteen 3-vectors (points, directions or colours), one row per axis or channel.
pub type Rows = [f32x16; 3];

/// Sixteen surface points as they are seen: [`SurfacePoint`] lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceLanes {
    /// Positions.
    pub position: Rows,
    /// Unit shading normals (either side).
    pub normal: Rows,
    /// Unit vectors towards the viewer.
    pub view: Rows,
}

/// The light arriving at sixteen points: [`Incident`] lane by lane, in the lanes of `arrives`
/// (the others hold no meaning).
#[derive(Clone, Copy, Debug)]
pub struct IncidentLanes {
    /// Unit vectors towards the light.
    pub l: Rows,
    /// Distances to the light.
    pub distance: f32x16,
    /// I_l·f_rad·f_ang per channel.
    pub intensity: Rows,
    /// The lanes light arrives at: bit k for lane k.
    pub arrives: u32,
}

/// One light's diffuse and specular terms at sixteen points: [`LightTerms`] lane by lane.
#[derive(Clone, Copy, Debug)]
pub struct TermLanes {
    /// kd·I·max(N·L, 0).
    pub diffuse: Rows,
    /// ks·I·(highlight)^ns.
    pub specular: Rows,
}

/// The vector `v` in every lane.
fn splat(v: Vec3) -> Rows {
    v.to_array().map(f32x16::splat)
}

/// Lane `k` of `rows`.
pub fn lane(rows: &Rows, k: usize) -> Vec3 {
    Vec3::new(
        rows[0].as_array()[k],
        rows[1].as_array()[k],
        rows[2].as_array()[k],
    )
}

/// a·b, lane by lane, summed as [`Vec3::dot`] sums.
fn dot(a: &Rows, b: &Rows) -> f32x16 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The lanes set in `mask`, lowest first.
pub fn lanes(mut mask: u32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            k
        })
    })
}

impl Prepared<'_> {
    /// The light arriving at the points of the lanes of `used`: lane by lane what
    /// [`Prepared::illuminate`] gives, with `arrives` the lanes where that is not `None`.
    pub fn illuminate_lanes(&self, p: &Rows, used: u32) -> IncidentLanes {
        let color = splat(self.light.color);
        let (position, attenuation) = match &self.light.kind {
            LightKind::Directional { direction } => {
                return IncidentLanes {
                    l: splat(-*direction),
                    distance: f32x16::splat(f32::INFINITY),
                    intensity: color,
                    arrives: used,
                };
            }
            LightKind::Point {
                position,
                attenuation,
            }
            | LightKind::Spot {
                position,
                attenuation,
                ..
            } => (*position, attenuation),
        };
        // Towards the light: v = light − p, d = |v|, L = v·(1/d), where 0 < d < ∞.
        let v = std::array::from_fn(|a| f32x16::splat(position[a]) - p[a]);
        let d = dot(&v, &v).sqrt();
        let mut arrives =
            used & (d.simd_gt(f32x16::ZERO) & d.simd_lt(f32x16::splat(f32::INFINITY))).to_bitmask();
        let inv = f32x16::ONE / d;
        let l: Rows = v.map(|c| c * inv);
        // f_rad = 1/(a0 + a1·d + a2·d²); the scalar path skips dividing by exactly 1, which
        // gives the same 1.
        let denominator = f32x16::splat(attenuation.a0)
            + f32x16::splat(attenuation.a1) * d
            + f32x16::splat(attenuation.a2) * d * d;
        let mut factor = f32x16::ONE / denominator;
        if let LightKind::Spot { axis, .. } = &self.light.kind {
            // V_obj = −L; f_ang lane by lane (a power), and only lanes inside the cone lit.
            let minus_l = l.map(|c| -c);
            let cos_alpha = dot(&splat(*axis), &minus_l).to_array();
            let mut f_ang = [0.0f32; 16];
            // `prepare`, the only maker of a `Prepared`, gives every spot its cone.
            if let Some(cone) = self.cone {
                lanes(arrives).for_each(|k| f_ang[k] = cone.factor(cos_alpha[k]));
            }
            let f_ang = f32x16::new(f_ang);
            arrives &= f_ang.simd_gt(f32x16::ZERO).to_bitmask();
            factor *= f_ang;
        }
        IncidentLanes {
            l,
            distance: d,
            intensity: color.map(|c| c * factor),
            arrives,
        }
    }
}

impl IncidentLanes {
    /// Lane `k` as an [`Incident`].
    pub fn lane(&self, k: usize) -> Incident {
        Incident {
            l: lane(&self.l, k),
            distance: self.distance.as_array()[k],
            intensity: lane(&self.intensity, k),
        }
    }
}

/// One light's terms at sixteen points, for the lanes of `incident.arrives`: lane by lane what
/// [`light_terms`] gives for the lane's surface, material and incident light. `kd` holds each
/// lane's diffuse colour; the lanes of `shiny` (a material with ks ≠ 0) are worked out by
/// `light_terms` itself with `material(k)`, the others have no highlight. Other lanes are zero.
pub fn light_terms_lanes<'m>(
    surface: &SurfaceLanes,
    kd: &Rows,
    incident: &IncidentLanes,
    shiny: u32,
    material: impl Fn(usize) -> &'m Material,
) -> TermLanes {
    // The normal on the viewer's side, then kd·I·(N·L) where N·L > 0.
    let back = dot(&surface.normal, &surface.view).simd_lt(f32x16::ZERO);
    let n: Rows = surface.normal.map(|c| back.bitselect(-c, c));
    let n_dot_l = dot(&n, &incident.l);
    let front = n_dot_l.simd_gt(f32x16::ZERO) & lane_mask(incident.arrives);
    let diffuse = std::array::from_fn(|a| {
        front.bitselect((kd[a] * incident.intensity[a]) * n_dot_l, f32x16::ZERO)
    });
    let mut terms = TermLanes {
        diffuse,
        specular: [f32x16::ZERO; 3],
    };
    let shiny = shiny & incident.arrives;
    if shiny != 0 {
        let mut rows = [terms.diffuse, terms.specular].map(|r| r.map(|c| c.to_array()));
        for k in lanes(shiny) {
            let point = SurfacePoint {
                position: lane(&surface.position, k),
                normal: lane(&surface.normal, k),
                view: lane(&surface.view, k),
            };
            let t: LightTerms = light_terms(&point, material(k), &incident.lane(k));
            for (row, v) in rows.iter_mut().zip([t.diffuse, t.specular]) {
                (row[0][k], row[1][k], row[2][k]) = (v.x, v.y, v.z);
            }
        }
        let [diffuse, specular] = rows.map(|r| r.map(f32x16::new));
        terms = TermLanes { diffuse, specular };
    }
    terms
}

impl TermLanes {
    /// The lanes where the light adds something: (diffuse + specular).max_element() > 0, as the
    /// scalar test reads it (NaN included).
    pub fn contributes(&self) -> u32 {
        let sum: Rows = std::array::from_fn(|a| self.diffuse[a] + self.specular[a]);
        // Vec3::max_element: max(max(x, y), z) with max(a, b) = if a > b { a } else { b }.
        let max = |a: f32x16, b: f32x16| a.simd_gt(b).bitselect(a, b);
        max(max(sum[0], sum[1]), sum[2])
            .simd_gt(f32x16::ZERO)
            .to_bitmask()
    }

    /// Lane `k` as [`LightTerms`].
    pub fn lane(&self, k: usize) -> LightTerms {
        LightTerms {
            diffuse: lane(&self.diffuse, k),
            specular: lane(&self.specular, k),
        }
    }
}

/// All ones in the lanes set in `mask`, zero elsewhere: a lane mask for `bitselect`.
pub fn lane_mask(mask: u32) -> f32x16 {
    f32x16::new(std::array::from_fn(|k| {
        f32::from_bits(if mask & (1 << k) != 0 { u32::MAX } else { 0 })
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Light, RadialAttenuation, SpecularModel, SpotFalloff};

    /// A small deterministic generator (SplitMix64) of floats in [−1, 1).
    struct Rng(u64);
    impl Rng {
        fn f(&mut self) -> f32 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 23) as f32 - 1.0
        }
        fn v(&mut self) -> Vec3 {
            Vec3::new(self.f(), self.f(), self.f())
        }
    }

    fn rows(f: impl Fn(usize) -> Vec3) -> Rows {
        std::array::from_fn(|a| f32x16::new(std::array::from_fn(|k| f(k)[a])))
    }

    fn bits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    fn lights() -> Vec<Light> {
        let fall = RadialAttenuation::new(0.5, 0.3, 0.2).unwrap();
        let mut smooth = Light::spot("s", Vec3::Y, -Vec3::Y, 50.0, 1.0, Vec3::ONE, fall).unwrap();
        if let LightKind::Spot { falloff, .. } = &mut smooth.kind {
            *falloff = SpotFalloff::Smooth {
                inner_degrees: 20.0,
            };
        }
        vec![
            Light::point(
                "p",
                Vec3::new(0.2, 1.5, -0.3),
                Vec3::new(1.0, 0.5, 2.0),
                fall,
            )
            .unwrap(),
            Light::point("q", Vec3::ZERO, Vec3::ONE, RadialAttenuation::NONE).unwrap(),
            Light::directional("d", Vec3::new(0.3, -1.0, 0.2).normalize(), Vec3::ONE).unwrap(),
            Light::spot(
                "t",
                Vec3::Y,
                Vec3::new(0.1, -1.0, 0.0).normalize(),
                35.0,
                8.0,
                Vec3::ONE,
                fall,
            )
            .unwrap(),
            smooth,
        ]
    }

    #[test]
    fn every_lane_is_the_scalar_model_bit_for_bit() {
        let mut rng = Rng(7);
        let mut shiny = Material::matte(Vec3::new(0.9, 0.4, 0.1));
        shiny.ks = Vec3::new(0.5, 0.6, 0.7);
        let mut phong = shiny.clone();
        phong.specular_model = SpecularModel::Phong;
        let matte = Material::matte(Vec3::new(0.2, 0.8, 0.5));
        let materials = [matte, shiny, phong];
        let (mut arrived, mut lit, mut missed) = (0, 0, 0);
        for round in 0..200 {
            // Lane 0 sits on the light at the origin (nothing arrives there); lane 1 is unused.
            let points: Vec<Vec3> = (0..16)
                .map(|k| if k == 0 { Vec3::ZERO } else { rng.v() })
                .collect();
            let normals: Vec<Vec3> = (0..16).map(|_| rng.v().normalize()).collect();
            let views: Vec<Vec3> = (0..16).map(|_| rng.v().normalize()).collect();
            let pick = |k: usize| &materials[(k + round) % 3];
            let used = !0b10 & 0xFFFF;
            let surface = SurfaceLanes {
                position: rows(|k| points[k]),
                normal: rows(|k| normals[k]),
                view: rows(|k| views[k]),
            };
            let shiny_lanes = (0..16)
                .filter(|&k| pick(k).ks != Vec3::ZERO)
                .fold(0, |m, k| m | 1 << k);
            for light in &lights() {
                let prepared = light.prepare();
                let incident = prepared.illuminate_lanes(&surface.position, used);
                let terms = light_terms_lanes(
                    &surface,
                    &rows(|k| pick(k).kd),
                    &incident,
                    shiny_lanes,
                    pick,
                );
                let contributes = terms.contributes();
                for k in 0..16 {
                    let one = prepared
                        .illuminate(points[k])
                        .filter(|_| used & (1 << k) != 0);
                    assert_eq!(incident.arrives & (1 << k) != 0, one.is_some(), "lane {k}");
                    let Some(one) = one else {
                        missed += 1;
                        assert_eq!(terms.lane(k), LightTerms::default());
                        continue;
                    };
                    arrived += 1;
                    let lanes = incident.lane(k);
                    assert_eq!(bits(lanes.l), bits(one.l));
                    assert_eq!(lanes.distance.to_bits(), one.distance.to_bits());
                    assert_eq!(bits(lanes.intensity), bits(one.intensity));
                    let point = SurfacePoint {
                        position: points[k],
                        normal: normals[k],
                        view: views[k],
                    };
                    let t = light_terms(&point, pick(k), &one);
                    assert_eq!(bits(terms.lane(k).diffuse), bits(t.diffuse), "lane {k}");
                    assert_eq!(bits(terms.lane(k).specular), bits(t.specular), "lane {k}");
                    let adds = (t.diffuse + t.specular).max_element() > 0.0;
                    assert_eq!(contributes & (1 << k) != 0, adds);
                    lit += usize::from(adds);
                }
            }
        }
        // Each case was met: light arriving and not, adding something and not.
        assert!(
            missed > 1000 && arrived > 5000 && lit > 2000 && lit < arrived,
            "{missed} {arrived} {lit}"
        );
    }
}
