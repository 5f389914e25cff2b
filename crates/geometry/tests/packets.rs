//! Packet traversal returns, lane for lane, what single-ray traversal returns: coherent camera
//! tiles, shadow rays towards a light, incoherent rays, partial packets and invalid lanes.

mod common;

use common::{Rng, bvh_of, bvh_of_obj};
use geometry::{Bvh, FEW_LANES, HitRows, PACKET, Ray, RayPacket, primitives};
use glam::Vec3;

/// Traces `rays` in packets and one by one and asserts the same answers.
fn check(bvh: &Bvh, rays: &[Ray], t_max: f32) -> (usize, usize) {
    let (mut hits, mut occluded) = (0, 0);
    for chunk in rays.chunks(PACKET) {
        let mut closest = vec![None; chunk.len()];
        bvh.intersect_packet(chunk, 0.0, t_max, &mut closest);
        let mut occ = vec![false; chunk.len()];
        bvh.occluded_packet(chunk, &vec![t_max; chunk.len()], &mut occ);
        let mut full = vec![None; chunk.len()];
        bvh.closest_hit_packet(chunk, 0.0, t_max, &mut full);
        for (ray, (f, c)) in chunk.iter().zip(full.iter().zip(&closest)) {
            assert_eq!(f.map(|f| f.t), c.map(|c| c.t));
            if let Some(f) = f {
                assert_eq!(*f, bvh.closest_hit(ray, f.t, f.t).unwrap(), "{ray:?}");
            }
        }
        for ((ray, packet), &o) in chunk.iter().zip(&closest).zip(&occ) {
            let single = bvh.intersect(ray, 0.0, t_max);
            match (packet, single) {
                (Some(p), Some(s)) => {
                    assert_eq!(p.t.to_bits(), s.t.to_bits(), "{ray:?}");
                    // The packet's triangle, at its barycentrics, is where the ray is at t.
                    let [a, b, c] = bvh.geometry().corners(p.triangle as usize);
                    let (b1, b2) = (p.barycentrics.x, p.barycentrics.y);
                    let at = a * (1.0 - b1 - b2) + b * b1 + c * b2;
                    let scale = 1.0 + ray.at(p.t).length();
                    assert!((at - ray.at(p.t)).length() <= 1e-4 * scale, "{ray:?}");
                    // Two triangles hit at exactly the same t may be chosen either way.
                    if p.triangle == s.triangle {
                        assert_eq!(p.barycentrics, s.barycentrics);
                        assert_eq!(p.normal, s.normal);
                    }
                    hits += 1;
                }
                (p, s) => assert_eq!(p.is_some(), s.is_some(), "{ray:?}"),
            }
            assert_eq!(o, bvh.occluded(ray.origin, ray.direction, t_max), "{ray:?}");
            occluded += usize::from(o);
        }
    }
    (hits, occluded)
}

/// Camera rays through a grid of pixels, in 4×4 tiles.
fn camera_tiles(lo: Vec3, hi: Vec3, n: usize) -> Vec<Ray> {
    let c = (lo + hi) * 0.5;
    let eye = c + Vec3::new(0.0, 0.2, 1.2) * (hi - lo).length();
    let f = (c - eye).normalize();
    let r = f.cross(Vec3::Y).normalize() * 0.4;
    let u = r.cross(f).normalize() * 0.4;
    let mut rays = Vec::new();
    for ty in (0..n).step_by(4) {
        for tx in (0..n).step_by(4) {
            for k in 0..16 {
                let (x, y) = (tx + k % 4, ty + k / 4);
                let sx = 2.0 * (x as f32 + 0.5) / n as f32 - 1.0;
                let sy = 1.0 - 2.0 * (y as f32 + 0.5) / n as f32;
                rays.push(Ray::new(eye, (f + sx * r + sy * u).normalize()));
            }
        }
    }
    rays
}

#[test]
fn camera_and_shadow_packets_agree_with_single_rays_on_the_bunny() {
    let bvh = bvh_of_obj("bunny/stanford-bunny.obj.gz");
    let (lo, hi) = bvh.geometry().bounds().unwrap();
    let camera = camera_tiles(lo, hi, 96);
    let (hits, _) = check(&bvh, &camera, f32::INFINITY);
    assert!(hits > 2000, "{hits} camera hits");
    // Shadow rays from each hit towards a light, unnormalised, t in [0, 1 − 1e-4].
    let light = (lo + hi) * 0.5 + Vec3::new(0.5, 1.0, 0.8) * (hi - lo).length();
    let shadow: Vec<Ray> = camera
        .iter()
        .filter_map(|r| {
            let h = bvh.intersect(r, 0.0, f32::INFINITY)?;
            let n = h.normal.normalize() * -h.normal.dot(r.direction).signum();
            let o = r.at(h.t) + n * 1e-4 * (hi - lo).length();
            Some(Ray::new(o, light - o))
        })
        .collect();
    let (_, occluded) = check(&bvh, &shadow, 1.0 - 1e-4);
    assert!(occluded > 100 && occluded < shadow.len(), "{occluded}");
}

#[test]
fn incoherent_partial_and_invalid_packets_agree_with_single_rays() {
    let bvh = bvh_of(&primitives::icosphere(1.0, 3));
    let mut rng = Rng(5);
    let mut rays: Vec<Ray> = (0..2000)
        .map(|_| Ray::new(rng.dir() * 2.0 * rng.f32(), rng.dir()))
        .collect();
    // Invalid lanes hit nothing and disturb no other lane; the last packet is partial.
    rays[3].direction = Vec3::ZERO;
    rays[17].origin.x = f32::NAN;
    rays[40].direction = Vec3::new(0.0, -0.0, -1.0);
    rays.truncate(1990);
    let (hits, occluded) = check(&bvh, &rays, f32::INFINITY);
    assert!(hits > 500 && occluded == hits, "{hits} {occluded}");
    let (short, _) = check(&bvh, &rays, 0.5);
    assert!(short < hits, "{short}");
    // Any number of rays at once: traced sixteen at a time, answered in order.
    let mut all = vec![None; rays.len()];
    bvh.intersect_packet(&rays, 0.0, f32::INFINITY, &mut all);
    for (ray, a) in rays.iter().zip(&all) {
        assert_eq!(
            a.map(|h| h.t),
            bvh.intersect(ray, 0.0, f32::INFINITY).map(|h| h.t)
        );
    }
    let mut occ = vec![false; rays.len()];
    bvh.occluded_packet(&rays, &vec![0.5; rays.len()], &mut occ);
    for (ray, &o) in rays.iter().zip(&occ) {
        assert_eq!(o, bvh.occluded(ray.origin, ray.direction, 0.5));
    }
    // Occlusion of rows: only the chosen lanes are traced, each as on its own.
    let mut traced = 0;
    for (c, chunk) in rays.chunks(PACKET).enumerate() {
        let mut rows = RayPacket::EMPTY;
        rows.len = chunk.len();
        let mut t_max = [0.0; PACKET];
        for (k, r) in chunk.iter().enumerate() {
            for a in 0..3 {
                (rows.origins[a][k], rows.directions[a][k]) = (r.origin[a], r.direction[a]);
            }
            t_max[k] = 0.3 + 0.1 * (k % 7) as f32;
        }
        let used = (rng.next_u64() as u32 | 1 << 31) ^ (c as u32 & 1);
        let occluded = bvh.occluded_rows(&rows, t_max, used);
        for (k, r) in chunk.iter().enumerate() {
            let expected = used & (1 << k) != 0 && bvh.occluded(r.origin, r.direction, t_max[k]);
            assert_eq!(occluded & (1 << k) != 0, expected, "packet {c} lane {k}");
            traced += usize::from(expected);
        }
        assert_eq!(occluded >> chunk.len(), 0, "no lane past the rays");
    }
    assert!(traced > 100, "{traced} occluded");
}

/// Traces `rays` (each run of up to [`PACKET`] sharing its first ray's origin) through the camera
/// API, directions handed over in structure-of-arrays form with the unused lanes NaN, and asserts
/// the packet API's answers for the same rays, field by field as `Debug` prints them (so −0 and
/// +0 differ); the number of hits.
fn check_camera(bvh: &Bvh, rays: &[Ray], len: usize, t_min: f32, t_max: f32) -> usize {
    let mut hits = 0;
    for chunk in rays.chunks(len) {
        let mut camera = RayPacket::from_origin(chunk[0].origin, [[f32::NAN; PACKET]; 3], 0);
        camera.len = chunk.len();
        for (k, r) in chunk.iter().enumerate() {
            assert_eq!(r.origin, chunk[0].origin);
            for a in 0..3 {
                camera.directions[a][k] = r.direction[a];
            }
            assert_eq!(format!("{:?}", camera.ray(k)), format!("{r:?}"));
        }
        let (mut packet, mut soa) = (vec![None; chunk.len()], vec![None; chunk.len()]);
        bvh.closest_hit_packet(chunk, t_min, t_max, &mut packet);
        bvh.closest_hit_camera(&camera, t_min, t_max, &mut soa);
        assert_eq!(format!("{packet:?}"), format!("{soa:?}"));
        // The same hits written as rows, field by field.
        let mut rows = HitRows::EMPTY;
        bvh.closest_hit_rows(&camera, t_min, t_max, &mut rows);
        for (k, hit) in soa.iter().enumerate() {
            assert_eq!(rows.found & (1 << k) != 0, hit.is_some(), "lane {k}");
            let Some(hit) = hit else { continue };
            let lane =
                |r: &[[f32; PACKET]; 3]| format!("{:?}", Vec3::new(r[0][k], r[1][k], r[2][k]));
            assert_eq!(format!("{:?}", rows.t[k]), format!("{:?}", hit.t));
            assert_eq!(lane(&rows.position), format!("{:?}", hit.position));
            assert_eq!(
                lane(&rows.geometric_normal),
                format!("{:?}", hit.geometric_normal)
            );
            assert_eq!(
                lane(&rows.shading_normal),
                format!("{:?}", hit.shading_normal)
            );
            assert_eq!(rows.material[k], hit.material);
        }
        assert_eq!(rows.found >> chunk.len(), 0, "no lane past the rays");
        // The lanes of a mask answer as in the whole packet, whether so few that they are
        // walked one by one or enough for a packet.
        for used in [0b1011_0110_0101_1001u32, 0b1001_0000_0010_0001, 1 << 4] {
            assert_eq!(
                used.count_ones() <= FEW_LANES,
                used != 0b1011_0110_0101_1001
            );
            let mut some = HitRows::EMPTY;
            bvh.closest_hit_rows_of(&camera, t_min, t_max, used, &mut some);
            assert_eq!(some.found, rows.found & used, "used {used:b}");
            for k in (0..PACKET).filter(|k| some.found & (1 << k) != 0) {
                let lane = |h: &HitRows| {
                    let row = |r: &[[f32; PACKET]; 3]| [r[0][k], r[1][k], r[2][k]];
                    format!(
                        "{:?}",
                        (
                            h.t[k],
                            row(&h.position),
                            row(&h.geometric_normal),
                            row(&h.shading_normal),
                            (h.material[k], h.triangle[k]),
                            (h.barycentrics[0][k], h.barycentrics[1][k]),
                        )
                    )
                };
                assert_eq!(lane(&some), lane(&rows), "lane {k}");
            }
        }
        let (mut packet, mut soa) = (vec![None; chunk.len()], vec![None; chunk.len()]);
        bvh.intersect_packet(chunk, t_min, t_max, &mut packet);
        bvh.intersect_rows(&camera, t_min, t_max, |i, h| soa[i] = h);
        assert_eq!(format!("{packet:?}"), format!("{soa:?}"));
        hits += soa.iter().flatten().count();
    }
    hits
}

#[test]
fn camera_packets_in_structure_of_arrays_answer_as_packets_of_rays() {
    let bvh = bvh_of_obj("bunny/stanford-bunny.obj.gz");
    let (lo, hi) = bvh.geometry().bounds().unwrap();
    let mut rays = camera_tiles(lo, hi, 48);
    let all = check_camera(&bvh, &rays, PACKET, 0.0, f32::INFINITY);
    assert!(all > 300, "{all} hits");
    // Partial packets, a clipped interval, an empty one, and a negative start (invalid).
    for len in [1, 5, 13] {
        assert_eq!(check_camera(&bvh, &rays, len, 0.0, f32::INFINITY), all);
    }
    let eye_to_centre = ((lo + hi) * 0.5 - rays[0].origin).length();
    let near = check_camera(&bvh, &rays, PACKET, 0.0, eye_to_centre);
    assert!(near > 0 && near < all, "{near} of {all}");
    assert_eq!(check_camera(&bvh, &rays, PACKET, 1.0, 0.5), 0);
    assert_eq!(check_camera(&bvh, &rays, PACKET, -1.0, f32::INFINITY), 0);
    // Invalid lanes (NaN, infinite or zero directions) hit nothing and disturb no other lane; a
    // −0 component takes the packet off the frustum path.
    for (k, d) in [
        (3, Vec3::ZERO),
        (17, Vec3::new(f32::NAN, 0.0, -1.0)),
        (40, Vec3::new(0.0, -0.0, -1.0)),
        (41, Vec3::new(f32::INFINITY, 0.0, -1.0)),
    ] {
        rays[k * 7].direction = d;
    }
    let broken = check_camera(&bvh, &rays, PACKET, 0.0, f32::INFINITY);
    assert!(broken > 300 && broken < all + 4, "{broken}");
}

#[test]
fn camera_rows_describe_smooth_and_flat_meshes_as_one_ray_does() {
    // A smooth sphere with a flat box poking through it: the rows' shading normals come from
    // interpolated vertex normals in some lanes and from the geometric normal in others.
    let mut g = geometry::SceneGeometry::new();
    g.add("sphere", &primitives::uv_sphere(1.0, 3), 0);
    g.add("box", &primitives::cuboid(Vec3::splat(1.5)), 1);
    assert!(g.triangles.iter().any(|t| t.smooth) && g.triangles.iter().any(|t| !t.smooth));
    let bvh = Bvh::new(g).unwrap();
    let (lo, hi) = bvh.geometry().bounds().unwrap();
    let rays = camera_tiles(lo, hi, 48);
    let all = check_camera(&bvh, &rays, PACKET, 0.0, f32::INFINITY);
    assert!(all > 500, "{all} hits");
    assert_eq!(check_camera(&bvh, &rays, 7, 0.0, f32::INFINITY), all);
}
