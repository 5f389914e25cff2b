//! The lighting model against hand-computed values, the lecture's colour examples, and its
//! algebra: never negative or NaN, linear in light colour, superposition over lights, parts that
//! sum to the total.

use glam::Vec3;
use lighting::*;
use proptest::prelude::*;

fn up_surface(view: Vec3) -> SurfacePoint {
    SurfacePoint {
        position: Vec3::ZERO,
        normal: Vec3::Y,
        view: view.normalize(),
    }
}

fn overhead(color: Rgb) -> Incident {
    Incident {
        l: Vec3::Y,
        distance: 1.0,
        intensity: color,
    }
}

#[test]
fn hand_computed_blinn_phong_and_phong() {
    // L at 60° from N in the xy-plane, V at 30° on the other side: H is at 15° from N.
    let l = Vec3::new(60f32.to_radians().sin(), 60f32.to_radians().cos(), 0.0);
    let v = Vec3::new(-(30f32.to_radians().sin()), 30f32.to_radians().cos(), 0.0);
    let inc = Incident {
        l,
        distance: 2.0,
        intensity: Vec3::new(1.0, 0.5, 2.0),
    };
    let m = Material::plastic(Vec3::new(0.5, 0.4, 0.3), Vec3::splat(0.25), 10.0);
    let s = up_surface(v);
    let t = light_terms(&s, &m, &inc);
    let cos60 = 0.5f32;
    assert!((t.diffuse - Vec3::new(0.5, 0.2, 0.6) * cos60).length() < 1e-6);
    let nh = 15f32.to_radians().cos();
    assert!((t.specular - Vec3::new(1.0, 0.5, 2.0) * 0.25 * nh.powf(10.0)).length() < 1e-5);
    // Phong: R is L mirrored about N, at 60° on V's side; V·R = cos(30°).
    let p = light_terms(&s, &m.clone().with_phong(), &inc);
    let vr = 30f32.to_radians().cos();
    assert!((p.specular - Vec3::new(1.0, 0.5, 2.0) * 0.25 * vr.powf(10.0)).length() < 1e-5);
    assert_eq!(p.diffuse, t.diffuse);
    assert!((ambient_term(&m, Vec3::splat(0.2)) - Vec3::new(0.1, 0.08, 0.06)).length() < 1e-7);
}

#[test]
fn red_surface_under_green_light_is_black() {
    let red = Material::plastic(Vec3::X, Vec3::X, 8.0);
    let t = light_terms(&up_surface(Vec3::Y), &red, &overhead(Vec3::Y));
    assert_eq!(t.diffuse, Vec3::ZERO);
    assert_eq!(t.specular, Vec3::ZERO);
}

#[test]
fn lecture_spheres_under_red_light() {
    // White reflects all the red, a red surface all of it too, and a blue surface that keeps a
    // small red component reflects exactly that much.
    let red_light = overhead(Vec3::new(1.0, 0.0, 0.0));
    let s = up_surface(Vec3::Y);
    let white = light_terms(&s, &Material::matte(Vec3::ONE), &red_light);
    let red = light_terms(&s, &Material::matte(Vec3::X), &red_light);
    let blue = light_terms(&s, &Material::matte(Vec3::new(0.05, 0.05, 0.9)), &red_light);
    assert_eq!(white.diffuse, Vec3::X);
    assert_eq!(red.diffuse, Vec3::X);
    assert_eq!(blue.diffuse, Vec3::new(0.05, 0.0, 0.0));
}

#[test]
fn nothing_from_below_the_horizon() {
    let m = Material::plastic(Vec3::ONE, Vec3::ONE, 1.0);
    for l in [-Vec3::Y, Vec3::X, Vec3::new(0.3, -0.01, 0.0).normalize()] {
        let inc = Incident {
            l,
            distance: 1.0,
            intensity: Vec3::ONE,
        };
        assert_eq!(
            light_terms(&up_surface(Vec3::Y), &m, &inc),
            LightTerms::default(),
            "{l}"
        );
    }
}

#[test]
fn back_faces_are_lit_as_their_front() {
    let m = Material::plastic(Vec3::splat(0.7), Vec3::splat(0.2), 16.0);
    let inc = Incident {
        l: Vec3::new(0.0, 1.0, 0.2).normalize(),
        distance: 1.0,
        intensity: Vec3::ONE,
    };
    let front = light_terms(&up_surface(Vec3::new(0.3, 1.0, 0.0)), &m, &inc);
    let flipped = SurfacePoint {
        normal: -Vec3::Y,
        ..up_surface(Vec3::new(0.3, 1.0, 0.0))
    };
    assert_eq!(light_terms(&flipped, &m, &inc), front);
}

fn unit() -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(-1.0f32..1.0)
        .prop_filter_map("non-zero", |a| Vec3::from(a).try_normalize())
}

fn rgb() -> impl Strategy<Value = Rgb> {
    prop::array::uniform3(0.0f32..4.0).prop_map(Vec3::from)
}

fn material() -> impl Strategy<Value = Material> {
    (rgb(), rgb(), rgb(), rgb(), 0.0f32..200.0, any::<bool>()).prop_map(
        |(ka, kd, ks, ke, ns, phong)| {
            let m = Material {
                ka,
                kd,
                ks,
                ke,
                ns,
                ..Material::default()
            };
            if phong { m.with_phong() } else { m }
        },
    )
}

fn light() -> impl Strategy<Value = Light> {
    let att = (0.01f32..2.0, 0.0f32..1.0, 0.0f32..1.0).prop_map(|(a0, a1, a2)| RadialAttenuation {
        a0,
        a1,
        a2,
    });
    prop_oneof![
        (prop::array::uniform3(-5.0f32..5.0), rgb(), att.clone())
            .prop_map(|(p, c, a)| Light::point("p", Vec3::from(p), c, a).unwrap()),
        (unit(), rgb()).prop_map(|(d, c)| Light::directional("d", d, c).unwrap()),
        (
            prop::array::uniform3(-5.0f32..5.0),
            unit(),
            1.0f32..90.0,
            0.0f32..64.0,
            rgb(),
            att
        )
            .prop_map(|(p, axis, cut, e, c, a)| Light::spot(
                "s",
                Vec3::from(p),
                axis,
                cut,
                e,
                c,
                a
            )
            .unwrap()),
    ]
}

proptest! {
    #[test]
    fn never_negative_or_nan(m in material(), lights in prop::collection::vec(light(), 0..5),
                             n in unit(), v in unit(), p in prop::array::uniform3(-3.0f32..3.0),
                             vis in prop::collection::vec(0.0f32..=1.0, 5)) {
        let s = SurfacePoint { position: Vec3::from(p), normal: n, view: v };
        let mut terms = Vec::new();
        let shaded = shade(&s, &m, Vec3::splat(0.1), lights.iter().zip(&vis).map(|(l, &v)| (l.illuminate(s.position), v)), &mut terms);
        for c in [shaded.shadowed(), shaded.unshadowed(), shaded.diffuse, shaded.specular] {
            prop_assert!(c.is_finite() && c.min_element() >= 0.0, "{c}");
        }
        prop_assert!(shaded.shadowed().cmple(shaded.unshadowed()).all());
        prop_assert_eq!(terms.len(), lights.len());
    }

    #[test]
    fn linear_in_light_colour(m in material(), n in unit(), v in unit(), l in unit(), c in rgb(), k in 0.0f32..8.0) {
        let s = SurfacePoint { position: Vec3::ZERO, normal: n, view: v };
        let base = light_terms(&s, &m, &Incident { l, distance: 1.0, intensity: c });
        let scaled = light_terms(&s, &m, &Incident { l, distance: 1.0, intensity: c * k });
        let tol = 1e-4 * (1.0 + base.diffuse.max_element().max(base.specular.max_element()) * k);
        prop_assert!((scaled.diffuse - base.diffuse * k).abs().max_element() <= tol);
        prop_assert!((scaled.specular - base.specular * k).abs().max_element() <= tol);
    }

    #[test]
    fn superposition_and_parts_sum_to_the_total(m in material(), lights in prop::collection::vec(light(), 1..5),
                                                n in unit(), v in unit(), p in prop::array::uniform3(-3.0f32..3.0)) {
        let s = SurfacePoint { position: Vec3::from(p), normal: n, view: v };
        let ia = Vec3::splat(0.2);
        let mut terms = Vec::new();
        let all = shade(&s, &m, ia, lights.iter().map(|l| (l.illuminate(s.position), 1.0)), &mut terms);
        // Each light alone, with ambient and emission counted once.
        let mut sum = ambient_term(&m, ia) + m.ke;
        let mut scratch = Vec::new();
        for l in &lights {
            let one = shade(&s, &m, Vec3::ZERO, [(l.illuminate(s.position), 1.0)], &mut scratch);
            sum += one.diffuse + one.specular;
        }
        let tol = 1e-4 * (1.0 + sum.max_element());
        prop_assert!((all.shadowed() - sum).abs().max_element() <= tol);
        // The parts add up: total = ambient + emission + Σ per-light terms.
        let parts: Rgb = terms.iter().fold(all.ambient + all.emission, |acc, t| acc + t.diffuse + t.specular);
        prop_assert!((all.unshadowed() - parts).abs().max_element() <= tol);
        // With every light visible, shadowed and unshadowed are the same bits.
        prop_assert_eq!(all.shadowed(), all.unshadowed());
    }
}
