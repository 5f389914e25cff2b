//! A stream of rays traced in turns returns, ray for ray and bit for bit, what single-ray
//! traversal returns: the same traversal, only interleaved. So does `intersect_stream`, which
//! takes turns only on trees too big for the caches.

mod common;

use common::{Rng, bvh_of, bvh_of_obj};
use geometry::{Bvh, Ray, STREAM, primitives};
use glam::Vec3;

/// Traces `rays` in turns, as `intersect_stream` chooses and one by one, asserts equal
/// answers, and counts the hits.
fn check(bvh: &Bvh, rays: &[Ray], t_min: f32, t_max: f32) -> usize {
    let (mut turns, mut streamed) = (vec![None; rays.len()], vec![None; rays.len()]);
    bvh.intersect_in_turns(rays, t_min, t_max, &mut turns);
    bvh.intersect_stream(rays, t_min, t_max, &mut streamed);
    for ((ray, t), s) in rays.iter().zip(&turns).zip(&streamed) {
        let single = bvh.intersect(ray, t_min, t_max);
        assert_eq!(*t, single, "{ray:?}");
        assert_eq!(*s, single, "{ray:?}");
    }
    turns.iter().flatten().count()
}

#[test]
fn a_trees_walked_bytes_are_its_nodes_and_groups() {
    // A tree's walked bytes are its nodes and its 144-byte groups of four triangles (the
    // leaves' bytes less each group's four 4-byte triangle numbers).
    let small = bvh_of(&primitives::icosphere(1.0, 3));
    let bunny = bvh_of_obj("bunny/stanford-bunny.obj.gz");
    for bvh in [&small, &bunny] {
        let s = bvh.stats();
        assert_eq!(bvh.walked_bytes(), s.node_bytes + s.leaf_bytes / 160 * 144);
    }
    // 1,280 triangles: under 256 KiB, the smallest L2 of recent x86-64 cores.
    assert!(small.walked_bytes() < 256 << 10, "{}", small.walked_bytes());
    assert!(small.walked_bytes() <= geometry::stream_above_bytes());
    // 69,451 triangles: at least 17,363 groups, 2.5 MB, beyond the 512 KiB of a Zen 3 core.
    assert!(bunny.walked_bytes() > 2_500_000);
}

/// Rays with origins in the box grown by a tenth and directions uniform on the sphere.
fn random_rays(bvh: &Bvh, n: usize, seed: u64) -> Vec<Ray> {
    let (lo, hi) = bvh.geometry().bounds().unwrap();
    let (lo, hi) = (lo - (hi - lo) * 0.1, hi + (hi - lo) * 0.1);
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let u = Vec3::new(rng.f32(), rng.f32(), rng.f32());
            Ray::new(lo + (hi - lo) * u, rng.dir())
        })
        .collect()
}

#[test]
fn incoherent_rays_on_the_bunny_agree_with_single_rays() {
    let bvh = bvh_of_obj("bunny/stanford-bunny.obj.gz");
    let rays = random_rays(&bvh, 5000, 11);
    let hits = check(&bvh, &rays, 0.0, f32::INFINITY);
    assert!(hits > 1000 && hits < rays.len(), "{hits}");
    // A shorter interval loses hits, and the stream loses the same ones.
    let diag = {
        let (lo, hi) = bvh.geometry().bounds().unwrap();
        (hi - lo).length()
    };
    let near = check(&bvh, &rays, 0.01 * diag, 0.2 * diag);
    assert!(near > 0 && near < hits, "{near}");
}

#[test]
fn invalid_rays_and_streams_shorter_than_the_flight_agree() {
    let bvh = bvh_of(&primitives::icosphere(1.0, 3));
    let mut rays = random_rays(&bvh, 997, 3);
    // Invalid rays hit nothing and disturb no other; so does an empty interval.
    rays[0].direction = Vec3::ZERO;
    rays[5].origin.x = f32::NAN;
    rays[9].direction = Vec3::new(0.0, -0.0, -1.0);
    rays[10].direction = Vec3::new(f32::INFINITY, 0.0, 0.0);
    let hits = check(&bvh, &rays, 0.0, f32::INFINITY);
    assert!(hits > 300, "{hits}");
    check(&bvh, &rays, 1.0, 0.5);
    for n in [0, 1, STREAM - 1, STREAM, STREAM + 1] {
        check(&bvh, &rays[..n], 0.0, f32::INFINITY);
    }
    // Every ray invalid: all answered at once.
    let dead = vec![Ray::new(Vec3::ZERO, Vec3::ZERO); 2 * STREAM];
    assert_eq!(check(&bvh, &dead, 0.0, f32::INFINITY), 0);
}
