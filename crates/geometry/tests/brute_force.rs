//! The BVH's closest hit and occlusion answers equal a loop over every triangle: on random
//! triangle soups (property tests) and on real meshes from `../shared/data`.

mod common;

use common::{Rng, bvh_of, bvh_of_obj, bvh_of_obj_with};
use geometry::{BuildPreset, Bvh, Mesh, Ray, Vec3};
use proptest::prelude::*;

/// Asserts both queries agree with brute force for one ray.
fn check_ray(bvh: &Bvh, ray: &Ray, t_max: f32) {
    let fast = bvh.closest_hit(ray, 0.0, t_max);
    let slow = bvh.closest_hit_brute_force(ray, 0.0, t_max);
    match (fast, slow) {
        (None, None) => {}
        (Some(a), Some(b)) => {
            // Equal t; on a tie (a shared edge) either triangle is a right answer.
            assert_eq!(a.t, b.t, "ray {ray:?}");
            if a.triangle != b.triangle {
                assert!((a.position - b.position).length() <= 1e-5 * (1.0 + a.position.length()));
            }
        }
        (a, b) => panic!("ray {ray:?}: bvh {a:?}, brute force {b:?}"),
    }
    assert_eq!(
        bvh.occluded(ray.origin, ray.direction, t_max),
        bvh.occluded_brute_force(ray.origin, ray.direction, t_max),
        "occlusion of {ray:?} up to {t_max}"
    );
}

fn soup(coords: &[[f32; 9]]) -> Mesh {
    let positions = coords
        .iter()
        .flat_map(|c| c.chunks(3).map(Vec3::from_slice).collect::<Vec<_>>())
        .collect();
    let tris = (0..coords.len() as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    Mesh::new("soup", positions, tris)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_soups_agree_with_brute_force(
        coords in prop::collection::vec(prop::array::uniform9(-1.0f32..1.0), 1..300),
        rays in prop::collection::vec(
            (prop::array::uniform3(-2.0f32..2.0), prop::array::uniform3(-1.0f32..1.0), 0.1f32..5.0),
            1..64),
    ) {
        let bvh = bvh_of(&soup(&coords));
        for (o, d, t_max) in rays {
            let ray = Ray::new(Vec3::from(o), Vec3::from(d));
            if ray.direction.length() > 1e-3 {
                check_ray(&bvh, &ray, t_max);
                check_ray(&bvh, &ray, f32::INFINITY);
            }
        }
    }
}

/// Random rays through a mesh's bounding box plus rays aimed at points on its triangles.
fn check_mesh(rel: &str, rays: usize) {
    check_bvh(&bvh_of_obj(rel), rays);
}

fn check_bvh(bvh: &Bvh, rays: usize) {
    let (lo, hi) = bvh.geometry().bounds().unwrap();
    let (centre, extent) = ((lo + hi) * 0.5, hi - lo);
    let mut rng = Rng(7);
    let n_tris = bvh.geometry().triangles.len();
    for i in 0..rays {
        let origin = centre + (Vec3::new(rng.f32(), rng.f32(), rng.f32()) - 0.5) * extent * 1.5;
        let direction = if i % 2 == 0 {
            rng.dir()
        } else {
            // Aim at a random triangle's centroid: guarantees many hits.
            let [a, b, c] = bvh.geometry().corners(rng.next_u64() as usize % n_tris);
            (a + b + c) / 3.0 - origin
        };
        let t_max = if i % 3 == 0 {
            f32::INFINITY
        } else {
            rng.f32() * 2.0
        };
        check_ray(bvh, &Ray::new(origin, direction), t_max);
    }
}

#[test]
fn every_build_preset_agrees_with_brute_force() {
    // From one triangle per binary leaf (packed four to a leaf by the collapse) to pre-splits.
    for preset in BuildPreset::ALL {
        check_bvh(&bvh_of_obj_with("bunny/stanford-bunny.obj.gz", preset), 400);
    }
}

#[test]
fn cornell_box_agrees_with_brute_force() {
    check_mesh("cornell_box/CornellBox-Original.obj", 20_000);
}

#[test]
fn bunny_agrees_with_brute_force() {
    check_mesh("bunny/stanford-bunny.obj.gz", 3_000);
}

#[test]
fn dragon_res2_agrees_with_brute_force() {
    check_mesh("dragon/dragon_vrip_res2.obj.gz", 1_000);
}

#[test]
fn lean_intersect_agrees_with_closest_hit() {
    let bvh = bvh_of_obj("bunny/stanford-bunny.obj.gz");
    let (lo, hi) = bvh.geometry().bounds().unwrap();
    let mut rng = Rng(11);
    let mut hits = 0;
    for _ in 0..5_000 {
        let o = (lo + hi) * 0.5 + rng.dir() * (hi - lo).length();
        let ray = Ray::new(o, (lo + hi) * 0.5 - o + rng.dir() * 0.02);
        let full = bvh.closest_hit(&ray, 0.0, f32::INFINITY);
        let lean = bvh.intersect(&ray, 0.0, f32::INFINITY);
        assert_eq!(
            full.map(|h| (h.t, h.triangle, h.barycentrics)),
            lean.map(|h| (h.t, h.triangle, h.barycentrics))
        );
        if let (Some(f), Some(l)) = (full, lean) {
            assert!((l.normal.normalize() - f.geometric_normal).length() < 1e-4);
            hits += 1;
        }
    }
    assert!(hits > 1000, "{hits}");
}
