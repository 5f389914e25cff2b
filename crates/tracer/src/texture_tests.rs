//! The texture stage's closed forms, at hits found by the BVH: the mip level a ray cone reads
//! on a plane at grazing angles, and the tilt a bump map of a linear ramp gives the normal.

use crate::scene::Scene;
use crate::settings::TextureMode;
use crate::texture_stage::{
    TextureHit, TextureHits, TexturedLanes, lookups, texture_hit, texture_lanes,
};
use geometry::{BuildPreset, Ray};
use glam::Vec3;
use std::path::Path;

/// `text` as a scene file in `dir` (so its maps' relative paths are found there).
fn scene_in(dir: &Path, text: &str) -> Scene {
    Scene::from_text(text, &dir.join("s.toml"), BuildPreset::Medium).expect("scene")
}

/// The hit of `ray` as the oracle reads its maps, at a cone of zero width.
fn texture_hit_of(ray: &Ray, hit: &geometry::Hit) -> TextureHit {
    TextureHit {
        material: hit.material,
        triangle: hit.triangle,
        barycentrics: hit.barycentrics,
        cone_width: 0.0,
        direction: ray.direction,
        geometric: hit.geometric_normal,
        shading: hit.shading_normal,
    }
}

/// A grey 8-bit PNG of `w` × `h` whose texel (i, j) (row j from the top) is `value(i, j)`.
fn grey_png(path: &Path, (w, h): (u32, u32), value: impl Fn(u32, u32) -> u8) {
    image::GrayImage::from_fn(w, h, |i, j| image::Luma([value(i, j)]))
        .save(path)
        .unwrap();
}

#[test]
fn the_mip_level_on_a_plane_at_grazing_angles_is_the_footprint_formulas() {
    let dir = tempfile::tempdir().unwrap();
    grey_png(&dir.path().join("c.png"), (256, 256), |i, j| {
        ((i / 8 + j / 8) % 2 * 255) as u8
    });
    let (side, k) = (60.0f32, 8.0f32);
    let scene = scene_in(
        dir.path(),
        "[camera]\neye = [0, 1, 5]\ntarget = [0, 1, 0]\nfov = 50\n\
         [image]\nwidth = 320\nheight = 200\n\
         [materials.floor]\nkd_map = \"c.png\"\nuv_scale = 8\n\
         [[objects]]\nshape = \"plane\"\nsize = 60\nmaterial = \"floor\"\n",
    );
    let spread = scene.camera.pixel_spread(200);
    let map = scene.maps[0].as_ref().unwrap().kd.as_ref().unwrap();
    let mut grazing = 0;
    for degrees in [60.0f32, 75.0, 80.0, 85.0, 88.0] {
        // A ray from the eye meeting the floor at `degrees` from its normal.
        let a = degrees.to_radians();
        let d = Vec3::new(0.1, -a.cos(), -a.sin()).normalize();
        let ray = Ray::new(Vec3::new(0.0, 1.0, 5.0), d);
        let hit = scene
            .bvh
            .closest_hit(&ray, 0.0, f32::INFINITY)
            .expect("the floor");
        // This hit as lane 5 of a batch.
        let row = |v: Vec3| {
            let mut r = [[0.0f32; 16]; 3];
            (r[0][5], r[1][5], r[2][5]) = (v.x, v.y, v.z);
            r
        };
        let lane5 = |x: f32| std::array::from_fn(|k| if k == 5 { x } else { 0.0 });
        let hits = TextureHits {
            found: 1 << 5,
            material: &[hit.material; 16],
            triangle: &[hit.triangle; 16],
            barycentrics: &[lane5(hit.barycentrics.x), lane5(hit.barycentrics.y)],
            cone: &lane5(spread * hit.t),
            direction: &row(d),
            geometric: &row(hit.geometric_normal),
            shading: &row(hit.shading_normal),
        };
        let mut out = TexturedLanes::NONE;
        texture_lanes(&scene, TextureMode::Mipmap, &hits, &mut out);
        assert_eq!(out.mask, 1 << 5);
        // The level the kd lookup reads: the stage's footprint, then the map's level of it.
        let at = lookups(&scene, &hits, 1 << 5);
        let level = map.level16(at.width).to_array()[5];
        // The closed form: the cone's width spread·t stretched by 1/cos θ over the floor, in
        // texels at 256·k texels per `side` units of floor.
        let cos = d.y.abs();
        let expected = (spread * hit.t / cos * 256.0 * k / side).log2(); // √(256·256) = 256
        assert!(
            (level - expected).abs() < 1e-4,
            "{degrees}°: {level} vs {expected}"
        );
        grazing += usize::from(level > 1.0);
    }
    assert!(grazing >= 3, "grazing rays read coarser levels");
}

#[test]
fn a_bump_ramp_tilts_the_normal_by_the_closed_form_angle() {
    let dir = tempfile::tempdir().unwrap();
    // Heights 0, 1/255, … 255/255 across 256 texels: a ramp of slope 256/255 per unit of u.
    grey_png(&dir.path().join("ramp.png"), (256, 1), |i, _| i as u8);
    let (width, scale) = (2.0f32, 0.05f32);
    let scene = scene_in(
        dir.path(),
        "[camera]\neye = [0, 3, 0.1]\ntarget = [0, 0, 0]\n\
         [materials.m]\nbump_map = \"ramp.png\"\nbump_scale = 0.05\n\
         [[objects]]\nshape = \"quad\"\nsize = [2, 1, 1]\nmaterial = \"m\"\n",
    );
    let slope = scale * 256.0 / 255.0;
    let expected = (slope / width).atan();
    for x in [-0.5f32, -0.2, 0.1, 0.4] {
        let ray = Ray::new(Vec3::new(x, 1.0, 0.1), -Vec3::Y);
        let hit = scene
            .bvh
            .closest_hit(&ray, 0.0, f32::INFINITY)
            .expect("the quad");
        let h = texture_hit_of(&ray, &hit);
        let n = texture_hit(&scene, TextureMode::Mipmap, &h)
            .expect("bumped")
            .normal;
        let tilt = n.dot(Vec3::Y).clamp(-1.0, 1.0).acos();
        assert!(
            (tilt - expected).abs() < 1e-4,
            "x = {x}: {tilt} vs {expected}"
        );
        // Heights rise with u (towards +x): the normal leans back towards −x, in the xy-plane.
        assert!(n.x < 0.0 && n.z.abs() < 1e-6, "{n}");
        assert!(texture_hit(&scene, TextureMode::Off, &h).is_none());
    }
}

#[test]
fn a_colour_map_paired_with_its_bump_map_shades_as_the_two_apart() {
    let dir = tempfile::tempdir().unwrap();
    grey_png(&dir.path().join("c.png"), (64, 32), |i, j| {
        (i * 3 + j * 5) as u8
    });
    grey_png(&dir.path().join("h.png"), (64, 32), |i, j| {
        ((i * j) % 251) as u8
    });
    let mut scene = scene_in(
        dir.path(),
        "[camera]\neye = [0, 3, 0.1]\ntarget = [0, 0, 0]\n\
         [materials.m]\nkd_map = \"c.png\"\nbump_map = \"h.png\"\nbump_scale = 0.1\n\
         [[objects]]\nshape = \"quad\"\nsize = [2, 1, 1]\nmaterial = \"m\"\n",
    );
    let maps = scene.maps[0].clone().expect("maps");
    let kd = maps.kd.as_ref().unwrap();
    assert!(kd.texture.heights_in_alpha, "the pair shares one texture");
    assert_eq!(
        scene.textures.count, 2,
        "the colour map's floats are not kept twice"
    );
    let hits: Vec<_> = [-0.7f32, -0.3, 0.05, 0.45, 0.8]
        .iter()
        .map(|&x| {
            let ray = Ray::new(Vec3::new(x, 1.0, 0.2 - 0.1 * x), -Vec3::Y);
            let hit = scene.bvh.closest_hit(&ray, 0.0, f32::INFINITY).unwrap();
            TextureHit {
                material: hit.material,
                triangle: hit.triangle,
                barycentrics: hit.barycentrics,
                cone_width: 0.01 * (1.0 + x),
                direction: ray.direction,
                geometric: hit.geometric_normal,
                shading: hit.shading_normal,
            }
        })
        .collect();
    let paired: Vec<_> = hits
        .iter()
        .map(|h| texture_hit(&scene, TextureMode::Mipmap, h).unwrap())
        .collect();
    // The same material with its colour map apart again (loaded afresh from the file).
    let alone = scene_in(
        dir.path(),
        "[camera]\neye = [0, 3, 0.1]\ntarget = [0, 0, 0]\n\
         [materials.m]\nkd_map = \"c.png\"\n[[objects]]\nshape = \"quad\"\nmaterial = \"m\"\n",
    );
    let mut apart = (*maps).clone();
    apart.kd = alone.maps[0].as_ref().unwrap().kd.clone();
    assert!(!apart.kd.as_ref().unwrap().texture.heights_in_alpha);
    scene.maps[0] = Some(std::sync::Arc::new(apart));
    for (h, p) in hits.iter().zip(&paired) {
        let a = texture_hit(&scene, TextureMode::Mipmap, h).unwrap();
        assert_eq!(format!("{a:?}"), format!("{p:?}"), "same bits");
        assert!(a.normal != Vec3::Y, "the bump map tilts the normal");
    }
}

#[test]
fn a_normal_map_turns_the_normal_along_the_tangent_frame() {
    let dir = tempfile::tempdir().unwrap();
    // One colour each: the unit tangent-space normal n, stored as 8-bit (n + 1)/2.
    let stored = |n: Vec3| ((n + Vec3::ONE) * 0.5 * 255.0).round();
    let a = 30f32.to_radians();
    let cases = [
        ("flat.png", Vec3::Z),
        ("u.png", Vec3::new(a.sin(), 0.0, a.cos())),
        ("v.png", Vec3::new(0.0, a.sin(), a.cos())),
    ];
    for (name, n) in cases {
        let c = stored(n);
        image::RgbImage::from_pixel(4, 4, image::Rgb([c.x as u8, c.y as u8, c.z as u8]))
            .save(dir.path().join(name))
            .unwrap();
    }
    for (name, n) in cases {
        let scene = scene_in(
            dir.path(),
            &format!(
                "[camera]\neye = [0, 3, 0.1]\ntarget = [0, 0, 0]\n\
                 [materials.m]\nnormal_map = \"{name}\"\n\
                 [[objects]]\nshape = \"quad\"\nsize = [2, 1, 1]\nmaterial = \"m\"\n"
            ),
        );
        let hit_at = |x: f32, z: f32| {
            let ray = Ray::new(Vec3::new(x, 1.0, z), -Vec3::Y);
            let hit = scene.bvh.closest_hit(&ray, 0.0, f32::INFINITY).unwrap();
            (ray, hit)
        };
        // The quad's +u and +v directions, from the texture coordinates of nearby hits.
        let uv = |x: f32, z: f32| {
            let (_, h) = hit_at(x, z);
            scene.bvh.geometry().uv_at(h.triangle, h.barycentrics)
        };
        let (du, dv) = (uv(0.11, 0.1) - uv(0.1, 0.1), uv(0.1, 0.11) - uv(0.1, 0.1));
        // u runs along x and v along z on this quad, each one way or the other.
        assert!(du.x.abs() > 0.0 && du.y == 0.0 && dv.x == 0.0 && dv.y.abs() > 0.0);
        let (along_u, along_v) = (Vec3::X * du.x.signum(), Vec3::Z * dv.y.signum());
        let (ray, hit) = hit_at(0.2, -0.1);
        let h = texture_hit_of(&ray, &hit);
        let got = texture_hit(&scene, TextureMode::Mipmap, &h).unwrap().normal;
        let want = (along_u * n.x + along_v * n.y + Vec3::Y * n.z).normalize();
        // Within the 8-bit storage's rounding (half a level a channel).
        assert!(
            got.angle_between(want) < 0.01,
            "{name}: {got} against {want}"
        );
    }
}
