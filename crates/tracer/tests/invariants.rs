//! Invariants of one render: shadows only take light away, and only where a light is blocked;
//! ambient and emission ignore shadows; rendering without shadows gives the unshadowed layer;
//! the picture is the same bits for any number of threads; and it is the exact sum of its
//! layers. Each holds with mirrors and glass too (the sphere Cornell box).

use geometry::BuildPreset;
use tracer::{Film, Part, Scene};

fn cornell() -> Scene {
    common::scene_file("cornell-box.toml", (96, 96, 4), BuildPreset::Medium)
}

fn spots() -> Scene {
    common::scene_file("spotlights.toml", (80, 60, 3), BuildPreset::Fast)
}

/// The sphere Cornell box (a mirror ball and a glass ball), small.
fn spheres() -> Scene {
    common::scene_file("cornell-sphere.toml", (64, 64, 2), BuildPreset::Medium)
}

mod common;

fn render(scene: &Scene, threads: usize, shadows: bool) -> Film {
    common::render_with(scene, threads, shadows).0
}

#[test]
fn shadowed_never_exceeds_unshadowed_and_equals_it_where_nothing_is_blocked() {
    for scene in [cornell(), spots(), spheres()] {
        let film = render(&scene, 2, true);
        let mut blocked_pixels = 0;
        for i in 0..film.pixels() {
            let (s, u) = (film.shadowed(i), film.unshadowed(i));
            assert!(s.cmple(u).all(), "pixel {i}: {s} > {u}");
            let seen_beyond = [Part::Reflection, Part::Transmission]
                .iter()
                .any(|&p| film.part(p)[i] != glam::Vec3::ZERO);
            for (shadowed, unshadowed) in [
                (Part::Reflection, Part::UnshadowedReflection),
                (Part::Transmission, Part::UnshadowedTransmission),
            ] {
                let (s, u) = (film.part(shadowed)[i], film.part(unshadowed)[i]);
                assert!(s.cmple(u).all(), "pixel {i}: {shadowed:?} {s} > {u}");
            }
            // The visibility layers see the camera ray's hit only.
            if !seen_beyond && film.visibility.iter().all(|v| v[i] == 1.0) {
                assert_eq!(s, u, "pixel {i} is blocked from no light");
            } else {
                blocked_pixels += 1;
            }
        }
        assert!(
            blocked_pixels > 20,
            "the scene should have shadows: {blocked_pixels}"
        );
    }
}

#[test]
fn ambient_and_emission_are_unchanged_by_shadows_and_no_shadows_is_the_unshadowed_layer() {
    for scene in [cornell(), spots(), spheres()] {
        let with = render(&scene, 2, true);
        let without = render(&scene, 2, false);
        assert_eq!(with.part(Part::Ambient), without.part(Part::Ambient));
        assert_eq!(with.part(Part::Emission), without.part(Part::Emission));
        assert_eq!(without.shadowed_image(), with.unshadowed_image());
        assert!(without.visibility.iter().flatten().all(|&v| v == 1.0));
    }
}

#[test]
fn one_and_two_threads_give_the_same_bits() {
    for scene in [cornell(), spots(), spheres()] {
        assert_eq!(render(&scene, 1, true), render(&scene, 2, true));
    }
}

#[test]
fn layers_sum_exactly_to_the_images() {
    for scene in [spots(), spheres()] {
        let film = render(&scene, 2, true);
        let sum = |i: usize, parts: &[Part]| {
            parts
                .iter()
                .map(|&p| film.part(p)[i])
                .fold(glam::Vec3::ZERO, |a, b| a + b)
        };
        for i in 0..film.pixels() {
            use Part::*;
            let rgb = [
                Ambient,
                Emission,
                Diffuse,
                Specular,
                Reflection,
                Transmission,
            ];
            assert_eq!(film.shadowed(i), sum(i, &rgb));
            let unshadowed = [
                Ambient,
                Emission,
                UnshadowedDiffuse,
                UnshadowedSpecular,
                UnshadowedReflection,
                UnshadowedTransmission,
            ];
            assert_eq!(film.unshadowed(i), sum(i, &unshadowed));
        }
    }
    // The emissive light panel of the Cornell box shows as emission.
    let film = render(&cornell(), 2, true);
    assert!(film.part(Part::Emission).iter().any(|e| e.x > 0.5));
}
