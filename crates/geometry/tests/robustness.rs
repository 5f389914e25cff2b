//! Inputs that must neither panic nor hang: NaN and infinite rays, zero-area triangles, an empty
//! scene, zero-length directions and inverted intervals. Also: the shadow query really stops at the
//! first triangle it finds, and offset origins never re-hit their own surface.

mod common;

use common::{Rng, bvh_of};
use geometry::{Bvh, Mesh, Ray, SceneGeometry, Vec3, offset_ray_origin, primitives};

fn awkward_rays() -> Vec<(Ray, f32)> {
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let mut v = Vec::new();
    for o in [
        Vec3::ZERO,
        Vec3::splat(nan),
        Vec3::new(inf, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 5.0),
    ] {
        for d in [
            Vec3::ZERO,
            Vec3::splat(nan),
            Vec3::new(0.0, inf, 0.0),
            -Vec3::Z,
            Vec3::X,
        ] {
            for t in [0.0, 1.0, inf, nan, -1.0] {
                v.push((Ray::new(o, d), t));
            }
        }
    }
    v
}

#[test]
fn nan_and_infinite_rays_neither_panic_nor_hit() {
    let bvh = bvh_of(&primitives::icosphere(1.0, 2));
    for (ray, t) in awkward_rays() {
        let valid = ray.is_valid() && t >= 0.0;
        let hit = bvh.closest_hit(&ray, 0.0, t);
        let occ = bvh.occluded(ray.origin, ray.direction, t);
        if !valid {
            assert!(hit.is_none() && !occ, "{ray:?} {t}");
        }
    }
    // A valid ray still hits.
    assert!(
        bvh.closest_hit(
            &Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z),
            0.0,
            f32::INFINITY
        )
        .is_some()
    );
}

#[test]
fn empty_scenes_and_zero_area_triangles_are_harmless() {
    let empty = Bvh::new(SceneGeometry::new()).unwrap();
    assert_eq!(empty.stats().triangles, 0);
    let degenerate = Mesh::new(
        "flat",
        vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::X * 2.0,
            Vec3::Y,
            Vec3::splat(f32::NAN),
        ],
        vec![[0, 1, 2], [0, 0, 3], [0, 1, 4]],
    );
    let mut g = SceneGeometry::new();
    g.add("flat", &degenerate, 0);
    assert_eq!(g.degenerate_dropped, 3);
    let bvh = Bvh::new(g).unwrap();
    for b in [&empty, &bvh] {
        for (ray, t) in awkward_rays() {
            assert!(b.closest_hit(&ray, 0.0, t).is_none());
            assert!(!b.occluded(ray.origin, ray.direction, t));
        }
    }
}

#[test]
fn occlusion_stops_at_the_first_triangle() {
    // 2,000 parallel quads stacked along z; a shadow ray through all of them.
    let mut g = SceneGeometry::new();
    for i in 0..1000 {
        let q = primitives::quad(1.0, 1.0).transformed(&geometry::Transform {
            translate: Vec3::new(0.0, 0.0, i as f32 * 0.01),
            rotate_degrees: Vec3::new(90.0, 0.0, 0.0),
            ..Default::default()
        });
        g.add("q", &q, 0);
    }
    let bvh = Bvh::new(g).unwrap();
    let (occluded, tests) = bvh.occluded_counting(Vec3::new(0.1, 0.1, -1.0), Vec3::Z, 100.0);
    assert!(occluded);
    // A traversal that did not stop would test every quad on the line (1,000 or more).
    assert!(
        tests < 64,
        "{tests} triangle tests for one occluded shadow ray"
    );
}

#[test]
fn offset_origins_do_not_hit_their_own_surface() {
    // Points on a large, far-from-origin sphere; secondary rays leave into the outer hemisphere.
    let sphere = primitives::icosphere(1000.0, 3).transformed(&geometry::Transform::translation(
        Vec3::new(5000.0, -3000.0, 2000.0),
    ));
    let bvh = bvh_of(&sphere);
    let centre = Vec3::new(5000.0, -3000.0, 2000.0);
    let mut rng = Rng(3);
    let mut self_hits = 0;
    for _ in 0..20_000 {
        let target = centre + rng.dir() * 2000.0;
        let Some(hit) = bvh.closest_hit(&Ray::new(target, centre - target), 0.0, f32::INFINITY)
        else {
            continue;
        };
        let mut d = rng.dir();
        if d.dot(hit.geometric_normal) < 0.0 {
            d = -d;
        }
        let o = offset_ray_origin(hit.position, hit.geometric_normal, d);
        // Outward from a convex surface, nothing can be hit.
        if bvh
            .closest_hit(&Ray::new(o, d), 0.0, f32::INFINITY)
            .is_some()
        {
            self_hits += 1;
        }
        if bvh.occluded(o, d, 1e4) {
            self_hits += 1;
        }
    }
    assert_eq!(self_hits, 0);
}

#[test]
fn negative_zero_direction_components_still_hit() {
    let bvh = bvh_of(&primitives::icosphere(1.0, 2));
    let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::new(-0.0, -0.0, -1.0));
    assert_eq!(
        bvh.closest_hit(&ray, 0.0, f32::INFINITY).map(|h| h.t),
        Some(4.0)
    );
    assert!(bvh.occluded(ray.origin, ray.direction, 10.0));
}

#[test]
fn rays_through_a_shared_edge_hit() {
    // The diagonal of an axis-aligned quad, hit exactly: both barycentric zeros must count.
    let bvh = bvh_of(&primitives::quad(2.0, 2.0));
    for k in -9..=9 {
        let x = k as f32 * 0.1;
        let ray = Ray::new(Vec3::new(x, 3.0, -x), -Vec3::Y);
        assert_eq!(
            bvh.closest_hit(&ray, 0.0, f32::INFINITY).map(|h| h.t),
            Some(3.0),
            "x = {x}"
        );
        assert!(bvh.occluded(ray.origin, ray.direction, 10.0));
    }
}

#[test]
fn barycentrics_reconstruct_the_hit_point() {
    // obvhs's Triangle::compute_barycentric is scaled by |e1 × e2|; ours must give weights that
    // sum to one and put the point back where the ray met the triangle.
    let bvh = bvh_of(&primitives::icosphere(3.0, 3));
    let mut rng = Rng(5);
    for _ in 0..2_000 {
        let o = rng.dir() * 10.0;
        let ray = Ray::new(o, rng.dir() * 0.3 - o);
        let Some(h) = bvh.closest_hit(&ray, 0.0, f32::INFINITY) else {
            continue;
        };
        let [a, b, c] = bvh.geometry().corners(h.triangle as usize);
        let (b1, b2) = (h.barycentrics.x, h.barycentrics.y);
        assert!(
            b1 >= -1e-5 && b2 >= -1e-5 && b1 + b2 <= 1.0 + 1e-5,
            "{b1} {b2}"
        );
        let p = a * (1.0 - b1 - b2) + b * b1 + c * b2;
        assert!((p - ray.at(h.t)).length() < 1e-4, "{p} vs {}", ray.at(h.t));
    }
}

#[test]
fn hits_closer_than_obvhs_node_epsilon_are_found() {
    // obvhs's CWBVH node test clamps box entry to t = 1e-4; a surface 1e-6 away must still be hit.
    let bvh = bvh_of(&primitives::quad(2.0, 2.0));
    for d in [1e-6f32, 1e-5, 5e-5, 1e-3] {
        let ray = Ray::new(Vec3::new(0.1, d, 0.2), -Vec3::Y);
        let h = bvh.closest_hit(&ray, 0.0, f32::INFINITY).expect("hit");
        assert!((h.t - d).abs() <= d * 1e-3, "{} vs {d}", h.t);
        assert!(bvh.occluded(ray.origin, ray.direction, 1.0));
        // And t_min is honoured: starting the interval past the surface misses it.
        assert!(bvh.closest_hit(&ray, d * 2.0, f32::INFINITY).is_none());
    }
}

#[test]
fn hits_the_edge_tolerance_accepts_are_inside_the_boxes_too() {
    // The triangle test accepts points up to a millionth (in barycentrics) outside an edge; where
    // that edge lies on a box face, the box must reach that far too, or the BVH misses a hit the
    // brute-force loop finds. The Cornell box's corners met this at 1 sample in 262,144.
    let mesh = Mesh::new(
        "t",
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(100.0, 0.0, 0.0),
            Vec3::new(0.0, 100.0, 0.0),
        ],
        vec![[0, 1, 2]],
    );
    let bvh = bvh_of(&mesh);
    for outside in [1e-6f32, 2e-5, 5e-5, 9e-5] {
        for o in [
            Vec3::new(50.0, -outside, 1.0),
            Vec3::new(-outside, 50.0, 1.0),
        ] {
            let ray = Ray::new(o, -Vec3::Z);
            let brute = bvh.closest_hit_brute_force(&ray, 0.0, 10.0).map(|h| h.t);
            assert_eq!(bvh.closest_hit(&ray, 0.0, 10.0).map(|h| h.t), brute, "{o}");
            assert_eq!(bvh.occluded(o, -Vec3::Z, 10.0), brute.is_some(), "{o}");
            let mut packet = [None];
            bvh.intersect_packet(&[ray], 0.0, 10.0, &mut packet);
            assert_eq!(packet[0].map(|h| h.t), brute, "{o}");
        }
    }
    // The tolerance really reaches past the edge (so the loop above tests something).
    let near_edge = Ray::new(Vec3::new(50.0, -2e-5, 1.0), -Vec3::Z);
    assert!(bvh.closest_hit_brute_force(&near_edge, 0.0, 10.0).is_some());
}
