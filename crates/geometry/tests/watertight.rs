//! Watertightness: rays from inside a closed icosphere escape through no crack, even when aimed
//! exactly at its vertices and edges (Embree's verify suite allows 2e-5 misses).

mod common;

use common::{Rng, bvh_of};
use geometry::{Ray, Vec3, primitives::icosphere};

#[test]
fn rays_from_inside_an_icosphere_never_escape() {
    let sphere = icosphere(1.0, 4);
    let bvh = bvh_of(&sphere);
    let mut rng = Rng(42);
    let (mut rays, mut misses) = (0u64, 0u64);
    let mut shoot = |origin: Vec3, target: Vec3| {
        rays += 1;
        if bvh
            .closest_hit(&Ray::new(origin, target - origin), 0.0, f32::INFINITY)
            .is_none()
        {
            misses += 1;
        }
    };
    let origins: Vec<Vec3> = std::iter::once(Vec3::ZERO)
        .chain((0..15).map(|_| rng.dir() * 0.5 * rng.f32()))
        .collect();
    for &o in &origins {
        for &v in &sphere.positions {
            shoot(o, v);
        }
        for t in &sphere.triangles {
            let [a, b, c] = t.map(|i| sphere.positions[i as usize]);
            shoot(o, (a + b) * 0.5);
            shoot(o, a + (c - a) * 0.3);
            shoot(o, (a + b + c) / 3.0);
        }
        for _ in 0..10_000 {
            shoot(o, o + rng.dir());
        }
    }
    assert!(rays > 400_000, "{rays}");
    let rate = misses as f64 / rays as f64;
    assert!(rate <= 2e-5, "{misses} of {rays} rays escaped ({rate:e})");
}
