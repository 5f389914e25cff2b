//! The model at sixteen points at once (the `f32x16` instance of the one implementation)
//! against the lecture's formulas worked out in f64, lane by lane, for every kind of light and
//! a different material in each lane (matte, Blinn-Phong, Phong).

use glam::{DVec3, Vec3};
use lanes::{F16, Float, SplitMix64, v3};
use lighting::{Light, Material, RadialAttenuation, Reflectance, SpecularModel, Surface, terms};

fn row(f: impl Fn(usize) -> Vec3) -> [F16; 3] {
    std::array::from_fn(|a| F16::new(std::array::from_fn(|k| f(k)[a])))
}

fn lights() -> Vec<Light> {
    let fall = RadialAttenuation::new(0.5, 0.3, 0.2).unwrap();
    vec![
        Light::point(
            "p",
            Vec3::new(0.2, 1.5, -0.3),
            Vec3::new(1.0, 0.5, 2.0),
            fall,
        )
        .unwrap(),
        Light::directional("d", Vec3::new(0.3, -1.0, 0.2), Vec3::ONE).unwrap(),
        Light::spot(
            "s",
            Vec3::Y * 2.0,
            Vec3::new(0.1, -1.0, 0.0),
            35.0,
            8.0,
            Vec3::ONE,
            fall,
        )
        .unwrap(),
    ]
}

/// What arrives at p and the two terms, in f64 from the lecture's formulas.
fn expected(light: &Light, m: &Material, p: DVec3, n: DVec3, v: DVec3) -> Option<[DVec3; 2]> {
    let color = light.color.as_dvec3();
    let (l, intensity) = match &light.kind {
        lighting::LightKind::Directional { direction } => (-direction.as_dvec3(), color),
        lighting::LightKind::Point {
            position,
            attenuation,
        }
        | lighting::LightKind::Spot {
            position,
            attenuation,
            ..
        } => {
            let to = position.as_dvec3() - p;
            let d = to.length();
            let a = attenuation;
            let f_rad = 1.0 / (a.a0 as f64 + a.a1 as f64 * d + a.a2 as f64 * d * d);
            let l = to / d;
            let f_ang = match &light.kind {
                lighting::LightKind::Spot {
                    axis,
                    cutoff_degrees,
                    falloff,
                    ..
                } => {
                    let cos = axis.as_dvec3().dot(-l);
                    let lighting::SpotFalloff::Textbook { exponent } = falloff else {
                        unreachable!()
                    };
                    if cos < (*cutoff_degrees as f64).to_radians().cos() {
                        return None;
                    }
                    cos.powf(*exponent as f64)
                }
                _ => 1.0,
            };
            (l, color * f_rad * f_ang)
        }
    };
    let n = if n.dot(v) < 0.0 { -n } else { n };
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 {
        return Some([DVec3::ZERO; 2]);
    }
    let diffuse = m.kd.as_dvec3() * intensity * n_dot_l;
    let highlight = match m.specular_model {
        SpecularModel::BlinnPhong => n.dot((l + v).normalize()),
        SpecularModel::Phong => v.dot(2.0 * n_dot_l * n - l),
    };
    let specular = m.ks.as_dvec3() * intensity * highlight.max(0.0).powf(m.ns as f64);
    Some([diffuse, specular])
}

#[test]
fn sixteen_lanes_of_mixed_materials_match_the_formulas() {
    let mats = [
        Material::matte(Vec3::new(0.8, 0.2, 0.1)),
        Material::plastic(Vec3::new(0.2, 0.6, 0.9), Vec3::splat(0.5), 20.0),
        Material::plastic(Vec3::splat(0.7), Vec3::new(0.9, 0.4, 0.1), 8.0).with_phong(),
    ];
    let mut rng = SplitMix64(7);
    let mut checked = [0usize; 2];
    for _ in 0..200 {
        let mut v = || Vec3::new(rng.next_signed(), rng.next_signed(), rng.next_signed());
        let ps: Vec<Vec3> = (0..16).map(|_| v() * 0.5).collect();
        let ns: Vec<Vec3> = (0..16).map(|_| v().normalize_or(Vec3::Y)).collect();
        let vs: Vec<Vec3> = (0..16).map(|_| v().normalize_or(Vec3::Z)).collect();
        let pick = |k: usize| &mats[k % 3];
        let bits = |f: &dyn Fn(&Material) -> bool| {
            (0..16).fold(0u32, |b, k| b | u32::from(f(pick(k))) << k)
        };
        let reflectance = Reflectance {
            kd: row(|k| pick(k).kd),
            ks: row(|k| pick(k).ks),
            ns: F16::new(std::array::from_fn(|k| pick(k).ns)),
            phong: F16::mask(bits(&|m| m.specular_model == SpecularModel::Phong)),
            shiny: F16::mask(bits(&|m| m.ks != Vec3::ZERO)),
        };
        let surface = Surface {
            position: row(|k| ps[k]),
            normal: row(|k| ns[k]),
            view: row(|k| vs[k]),
        };
        for light in lights() {
            let incident = light.prepare().incidence(&surface.position);
            let t = terms(&surface, &reflectance, &incident);
            let arrives = F16::bits(incident.arrives);
            for k in 0..16 {
                let want = expected(
                    &light,
                    pick(k),
                    ps[k].as_dvec3(),
                    ns[k].as_dvec3(),
                    vs[k].as_dvec3(),
                );
                assert_eq!(
                    arrives & (1 << k) != 0,
                    want.is_some(),
                    "lane {k} of {}",
                    light.name
                );
                let Some([d, s]) = want else { continue };
                let (got_d, got_s) = (v3::lane(&t.diffuse, k), v3::lane(&t.specular, k));
                let close =
                    |a: Vec3, b: DVec3| (a.as_dvec3() - b).length() <= 1e-5 * (1.0 + b.length());
                assert!(close(got_d, d), "lane {k}: diffuse {got_d} against {d}");
                assert!(close(got_s, s), "lane {k}: specular {got_s} against {s}");
                checked[usize::from(s.length() > 0.0)] += 1;
            }
        }
    }
    // Both lanes with and without a highlight were met, many times.
    assert!(checked[0] > 500 && checked[1] > 500, "{checked:?}");
}
