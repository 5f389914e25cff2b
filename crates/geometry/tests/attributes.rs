//! A hit's attributes are those of the triangle it names, worked out here again from the scene's
//! own arrays: material and mesh exactly, and the position p = w0·v0 + w1·v1 + w2·v2, the unit
//! geometric normal, the shading normal (the unit interpolated vertex normal where the mesh is
//! smooth) and the texture coordinates interpolated with the hit's barycentrics (w0 = 1 − b1 − b2).

mod common;

use common::{Rng, data};
use geometry::{Bvh, Hit, Ray, SceneGeometry, Vec2, Vec3, load_obj};

/// Whether two vectors agree to within `tol` of the larger's length (at least 1).
fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).length() <= tol * a.length().max(b.length()).max(1.0)
}

/// Asserts that `hit` carries the attributes of its own triangle.
fn check(g: &SceneGeometry, ray: &Ray, hit: &Hit) {
    let info = g.triangles[hit.triangle as usize];
    assert_eq!(
        (hit.material, hit.mesh),
        (info.material, info.mesh),
        "{ray:?}"
    );
    let [i0, i1, i2] = info.vertices.map(|v| v as usize);
    let b = hit.barycentrics;
    let w = [1.0 - b.x - b.y, b.x, b.y];
    let blend = |a: &[Vec3]| a[i0] * w[0] + a[i1] * w[1] + a[i2] * w[2];
    let p = &g.positions;
    assert!(close(hit.position, blend(p), 1e-5), "{ray:?}: {hit:?}");
    assert!(close(hit.position, ray.at(hit.t), 1e-4), "{ray:?}: {hit:?}");
    let geometric = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalize();
    assert!(
        close(hit.geometric_normal, geometric, 1e-4),
        "{ray:?}: {hit:?}"
    );
    let shading = match info.smooth {
        true => blend(&g.normals).normalize(),
        false => hit.geometric_normal,
    };
    assert!(close(hit.shading_normal, shading, 1e-4), "{ray:?}: {hit:?}");
    let uv = match info.textured {
        true => g.uvs[i0] * w[0] + g.uvs[i1] * w[1] + g.uvs[i2] * w[2],
        false => Vec2::ZERO,
    };
    assert!(
        (hit.uv - uv).length() <= 1e-4 * uv.length().max(1.0),
        "{ray:?}: {hit:?}"
    );
    assert_eq!(
        hit.front_face,
        hit.geometric_normal.dot(ray.direction) < 0.0
    );
}

#[test]
fn hits_carry_the_attributes_of_their_own_triangle() {
    // Šibenik (14 materials, texture coordinates, flat) with the bunny (smooth) placed inside it,
    // its materials numbered after the cathedral's: two meshes, both kinds of normal.
    let mut g = SceneGeometry::new();
    let cathedral = load_obj(data("sibenik/sibenik.obj.gz")).expect("load");
    g.add("sibenik", &cathedral.mesh, 0);
    let mut bunny = load_obj(data("bunny/stanford-bunny.obj.gz"))
        .expect("load")
        .mesh;
    bunny
        .positions
        .iter_mut()
        .for_each(|p| *p = *p * 40.0 - Vec3::Y * 12.0);
    g.add("bunny", &bunny, cathedral.materials.len() as u32);
    let bvh = Bvh::new(g).expect("build");
    let g = bvh.geometry();
    let (lo, hi) = g.bounds().unwrap();
    let mut rng = Rng(5);
    let n = g.triangles.len();
    // Rays aimed at random triangles' centroids from random points in the box, in packets too.
    let rays: Vec<Ray> = (0..4096)
        .map(|_| {
            let o = lo + Vec3::new(rng.f32(), rng.f32(), rng.f32()) * (hi - lo);
            let [a, b, c] = g.corners(rng.next_u64() as usize % n);
            Ray::new(o, (a + b + c) / 3.0 - o)
        })
        .collect();
    let mut packet = vec![None; rays.len()];
    bvh.closest_hit_packet(&rays, 0.0, f32::INFINITY, &mut packet);
    let (mut meshes, mut smooth, mut textured) = ([0; 2], 0, 0);
    for (ray, packed) in rays.iter().zip(&packet) {
        let hit = bvh.closest_hit(ray, 0.0, f32::INFINITY);
        assert_eq!(hit.is_some(), packed.is_some(), "{ray:?}");
        for h in hit.iter().chain(packed) {
            check(g, ray, h);
        }
        if let Some(h) = hit {
            let info = g.triangles[h.triangle as usize];
            meshes[h.mesh as usize] += 1;
            smooth += usize::from(info.smooth);
            textured += usize::from(info.textured);
        }
    }
    // The rays met both meshes, and both smooth and textured triangles.
    assert!(meshes.iter().all(|&m| m > 100), "{meshes:?}");
    assert!(
        smooth > 100 && textured > 100,
        "{smooth} smooth, {textured} textured"
    );
}
