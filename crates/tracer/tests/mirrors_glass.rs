//! Mirrors and glass checked against closed forms: a mirror shows the lit quad it faces as the
//! local model shades it at the point the reflected ray meets; a glass slab shifts a ray by
//! d·sin(θi − θt)/cos θt and leaves its direction as it was; a red pane's shadow keeps only red;
//! `max_depth = 0` is the local model bit for bit; no ray is traced past `max_depth` or below
//! the bailout; and bad values are refused naming their key.

use geometry::{BuildPreset, offset_ray_origin};
use glam::Vec3;
use lighting::split_one;
use std::path::Path;
use tracer::{Part, Scene};

mod common;

use common::{pixel_ray, render, scene};

const MIRROR: &str = r#"
ambient = [0.1, 0.1, 0.1]
[camera]
eye = [0, 1.5, 4]
target = [0, 0, 0]
fov = 50
[image]
width = 64
height = 48
spp = 1
[materials.mirror]
ka = [0, 0, 0]
kd = [0, 0, 0]
kr = [1, 1, 1]
[materials.wall]
ka = [0.2, 0.3, 0.4]
kd = [0.7, 0.5, 0.3]
[[objects]]
shape = "quad"
size = [40, 1, 40]
material = "mirror"
[[objects]]
shape = "quad"
size = [40, 1, 40]
rotate = [90, 0, 0]
translate = [0, 0, -3]
material = "wall"
[[lights]]
type = "point"
position = [0.5, 2, -1]
color = [1.2, 1.0, 0.8]
attenuation = [1, 0.1, 0.05]
"#;

#[test]
fn a_mirror_shows_the_lit_quad_it_faces_as_seen_along_the_reflected_ray() {
    let s = scene(MIRROR);
    let (film, stats) = render(&s);
    let (ia, ka, kd) = (
        Vec3::splat(0.1),
        Vec3::new(0.2, 0.3, 0.4),
        Vec3::new(0.7, 0.5, 0.3),
    );
    let (light, il) = (Vec3::new(0.5, 2.0, -1.0), Vec3::new(1.2, 1.0, 0.8));
    let mut checked = 0;
    for i in 0..film.pixels() {
        let ray = pixel_ray(&s, i);
        if ray.direction.y >= 0.0 {
            continue;
        }
        // The floor point, the mirror ray from it, and where that meets the wall (z = −3).
        let p = ray.at(-ray.origin.y / ray.direction.y);
        let r = Vec3::new(ray.direction.x, -ray.direction.y, ray.direction.z);
        if p.z <= -3.0 || r.z >= 0.0 {
            continue;
        }
        let q = p + r * ((-3.0 - p.z) / r.z);
        if q.y > 19.0 || q.x.abs() > 19.0 {
            continue;
        }
        let to_light = light - q;
        let d = to_light.length();
        let f_rad = 1.0 / (1.0 + 0.1 * d + 0.05 * d * d);
        let n_dot_l = (to_light / d).z.max(0.0);
        let want = ka * ia + kd * il * f_rad * n_dot_l;
        let got = film.shadowed(i);
        assert!(
            (got - want).abs().max_element() < 2e-4 * want.max_element().max(1.0),
            "pixel {i}: {got} vs {want}"
        );
        // All of it arrives through the mirror: the floor itself adds nothing.
        assert_eq!(film.part(Part::Reflection)[i], got);
        assert_eq!(film.part(Part::Diffuse)[i], Vec3::ZERO);
        checked += 1;
    }
    assert!(checked > 600, "{checked} mirror pixels checked");
    assert_eq!(stats.rays.stopped_depth + stats.rays.stopped_bailout, 0);
    assert!(stats.rays.reflected >= checked as u64);
}

#[test]
fn a_glass_slab_shifts_a_ray_by_the_closed_form_offset_and_keeps_its_direction() {
    // A slab of thickness 0.5 between y = 0 and y = 0.5, of ior 1.5, traced as the bounce
    // stage traces it: hit, split, offset origin, trace on.
    let text = r#"
[camera]
eye = [0, 3, 3]
target = [0, 0, 0]
[materials.glass]
kd = [0, 0, 0]
kt = [1, 1, 1]
ior = 1.5
[[objects]]
shape = "box"
size = [40, 0.5, 40]
translate = [0, 0.25, 0]
material = "glass"
"#;
    let s = scene(text);
    let glass = &s.materials[0];
    let (thickness, n) = (0.5f32, 1.5f32);
    for deg in [0.0f32, 15.0, 30.0, 45.0, 60.0, 75.0] {
        let a = deg.to_radians();
        let d = Vec3::new(a.sin(), -a.cos(), 0.0);
        let origin = Vec3::new(0.0, 2.0, 0.0) - d * (1.5 / a.cos());
        let mut ray = geometry::Ray::new(origin, d);
        let mut points = Vec::new();
        for _ in 0..2 {
            let hit = s
                .bvh
                .closest_hit(&ray, 0.0, f32::INFINITY)
                .expect("the slab");
            let entering = ray.direction.dot(hit.geometric_normal) < 0.0;
            let (_, _, t, kt) = split_one(ray.direction, hit.shading_normal, entering, glass);
            let t = t.expect("no total reflection through parallel faces");
            assert_eq!(kt, Vec3::ONE);
            points.push(hit.position);
            let o = offset_ray_origin(hit.position, hit.geometric_normal, t);
            ray = geometry::Ray::new(o, t);
        }
        assert!(
            (ray.direction - d).length() < 1e-5,
            "{deg}°: direction kept"
        );
        let theta_t = (a.sin() / n).asin();
        let shift = thickness * (a - theta_t).sin() / theta_t.cos();
        // The exit point's distance from the line the ray would have followed.
        let off = (points[1] - origin).cross(d).length();
        assert!((off - shift).abs() < 1e-4, "{deg}°: shift {off} vs {shift}");
    }
}

const PANE: &str = r#"
ambient = [0, 0, 0]
[camera]
eye = [0, 6, 6]
target = [0, 0, 0]
fov = 40
[image]
width = 64
height = 64
spp = 1
[materials.floor]
kd = [0.8, 0.8, 0.8]
[materials.pane]
kd = [0, 0, 0]
kt = [1, 0, 0]
[[objects]]
shape = "plane"
size = 40
material = "floor"
[[objects]]
shape = "quad"
size = [1, 1, 1]
translate = [0, 1, 0]
material = "pane"
[[lights]]
type = "point"
position = [0, 4, 0]
color = [1, 1, 1]
"#;

#[test]
fn a_red_panes_shadow_keeps_only_red() {
    let s = scene(PANE);
    let (film, _) = render(&s);
    let light = Vec3::new(0.0, 4.0, 0.0);
    let (mut inside, mut outside) = (0, 0);
    for i in 0..film.pixels() {
        let ray = pixel_ray(&s, i);
        // Pixels that see the floor without looking through the pane.
        let p = ray.at(-ray.origin.y / ray.direction.y);
        let at_pane = ray.at((1.0 - ray.origin.y) / ray.direction.y);
        if at_pane.x.abs() < 0.52 && at_pane.z.abs() < 0.52 {
            continue;
        }
        // Where the shadow ray to the light crosses the pane's plane (y = 1).
        let c = p + (light - p) * (1.0 / 4.0);
        let (lit, shadow) = (
            film.part(Part::UnshadowedDiffuse)[i],
            film.part(Part::Diffuse)[i],
        );
        if c.x.abs() < 0.48 && c.z.abs() < 0.48 {
            assert_eq!(
                shadow,
                Vec3::new(lit.x, 0.0, 0.0),
                "pixel {i} under the pane"
            );
            assert!(lit.x > 0.0);
            inside += 1;
        } else if c.x.abs() > 0.52 || c.z.abs() > 0.52 {
            assert_eq!(shadow, lit, "pixel {i} beside the pane");
            outside += 1;
        }
    }
    assert!(inside > 30 && outside > 300, "{inside} / {outside}");
    // The same pane opaque: a black shadow.
    let opaque = scene(&PANE.replace("kt = [1, 0, 0]", "kt = [0, 0, 0]"));
    let (film, _) = render(&opaque);
    let dark = (0..film.pixels())
        .filter(|&i| film.part(Part::UnshadowedDiffuse)[i].x > 0.0)
        .filter(|&i| film.part(Part::Diffuse)[i] == Vec3::ZERO)
        .count();
    assert!(dark > 30);
}

fn spheres(max_depth: u32, bailout: f32) -> Scene {
    let mut s = common::scene_file("cornell-sphere.toml", (48, 48, 1), BuildPreset::Medium);
    (s.settings.max_depth, s.settings.bailout) = (max_depth, bailout);
    s
}

#[test]
fn max_depth_zero_renders_the_local_model_bit_for_bit() {
    let (film, stats) = render(&spheres(0, 1.0 / 255.0));
    assert_eq!(stats.rays.secondary(), 0);
    assert!(
        stats.rays.stopped_depth > 0,
        "the balls' rays, stopped at depth 0"
    );
    // The same scene whose balls neither reflect nor transmit.
    let path = common::scene_path("cornell-sphere.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let local = text
        .replace("kr = [0.95, 0.95, 0.95]", "")
        .replace("kr = [1, 1, 1]", "")
        .replace("kt = [1, 1, 1]", "")
        .replace("fresnel = true", "");
    let mut s = Scene::from_text(&local, &path, BuildPreset::Medium).unwrap();
    (s.settings.width, s.settings.height, s.settings.spp) = (48, 48, 1);
    let (plain, plain_stats) = render(&s);
    assert_eq!(
        plain_stats.rays.secondary() + plain_stats.rays.stopped_depth,
        0
    );
    assert_eq!(film.image, plain.image);
    assert_eq!(film, plain);
}

#[test]
fn no_ray_is_traced_past_max_depth_or_below_the_bailout() {
    // Each depth traces exactly the rays the one before stopped at its limit.
    let mut last = render(&spheres(0, 1.0 / 255.0)).1.rays;
    for depth in 1..=4 {
        let r = render(&spheres(depth, 1.0 / 255.0)).1.rays;
        assert_eq!(
            r.secondary(),
            last.secondary() + last.stopped_depth,
            "depth {depth}"
        );
        assert!(r.stopped_bailout >= last.stopped_bailout);
        last = r;
    }
    // No bailout: nothing stops by weight. A bailout of 1: no mirror (kr 0.95) goes on, and
    // only the glass's total internal reflections (kr + kt = 1 ≥ 1) could.
    let free = render(&spheres(4, 0.0)).1.rays;
    assert_eq!(free.stopped_bailout, 0);
    assert!(free.secondary() >= last.secondary());
    let strict = render(&spheres(4, 1.0)).1.rays;
    assert!(strict.secondary() < last.secondary() / 10, "{strict:?}");
    assert!(strict.stopped_bailout > 0);
    // Glass with no bailout and the deepest recursion: both rays of every glass hit go on,
    // and the budget per camera sample is what ends the tree.
    let (width, budget) = (24u64, 256u64);
    let mut s = spheres(64, 0.0);
    (s.settings.width, s.settings.height) = (width as u32, width as u32);
    let r = render(&s).1.rays;
    assert!(r.stopped_budget > 0, "{r:?}");
    assert!(r.secondary() <= budget * r.primary, "{r:?}");
}

#[test]
fn bad_optics_values_are_refused_naming_their_key() {
    let base = "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n";
    let cases = [
        (
            "[materials.m]\nior = 0\n",
            "materials.m.ior",
            "index of refraction > 0",
        ),
        ("[materials.m]\nior = -1.5\n", "materials.m.ior", "> 0"),
        (
            "[materials.m]\nkr = [0.6, 0.6, 0.6]\nkt = [0.5, 0.3, 0.3]\n",
            "materials.m.kt",
            "kr + kt is 1.1 in the red channel",
        ),
        (
            "[materials.m]\nkr = [1, 1, 1]\nkt = [1, 1.2, 1]\nfresnel = true\n",
            "materials.m.kt",
            "kr or kt is 1.2 in the green channel",
        ),
        ("[image]\nmax_depth = 65\n", "image.max_depth", "0 to 64"),
        ("[image]\nbailout = 2\n", "image.bailout", "[0, 1]"),
        ("[image]\nmax_depth = -1\n", "image.max_depth", "u32"),
    ];
    for (table, key, says) in cases {
        let text = format!("{base}{table}");
        let e = Scene::from_text(&text, Path::new("bad.toml"), BuildPreset::Medium)
            .err()
            .unwrap_or_else(|| panic!("accepted: {table}"))
            .to_string();
        assert!(e.contains(key) && e.contains(says), "{table}: {e}");
        assert!(e.starts_with("bad.toml:"), "{e}");
    }
    // A fresnel material may have kr = kt = 1: its shares kr·F + kt·(1 − F) stay ≤ 1.
    let glass = "[materials.g]\nkr = [1, 1, 1]\nkt = [1, 1, 1]\nfresnel = true\n";
    assert!(
        Scene::from_text(
            &format!("{base}{glass}"),
            Path::new("ok.toml"),
            BuildPreset::Medium
        )
        .is_ok()
    );
}

#[test]
fn an_mtl_material_above_unity_is_a_warning_and_stand_ins_are_checked() {
    let dir = std::env::temp_dir().join(format!("penumbra-mtl-optics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl shiny\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl shiny\nKd 0.1 0.1 0.1\nKs 0.9 0.9 0.9\nTf 0.5 0.5 0.5\nillum 6\n",
    )
    .unwrap();
    let base = "[camera]\neye = [0, 0, 5]\ntarget = [0, 0, 0]\n[materials.plain]\nkd = [1, 1, 1]\n";
    let load = |objects: &str| {
        let text = format!("{base}[[objects]]\nmesh = \"m.obj\"\n{objects}");
        Scene::from_text(&text, &dir.join("s.toml"), BuildPreset::Medium)
    };
    let s = load("").expect("renders as given");
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("m.mtl:1") && w.contains("`shiny`") && w.contains("1.4")),
        "{:?}",
        s.warnings
    );
    let m = &s.materials[s.material_names.iter().position(|n| n == "shiny").unwrap()];
    assert_eq!((m.kr, m.kt), (Vec3::splat(0.9), Vec3::splat(0.5)));
    // A stand-in replaces it by name, without a warning.
    let s = load("materials = { shiny = \"plain\" }\n").unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let last = s.materials.last().unwrap();
    assert_eq!((last.kd, last.kr), (Vec3::ONE, Vec3::ZERO));
    for (objects, says) in [
        ("materials = { dull = \"plain\" }\n", "no material `dull`"),
        (
            "materials = { shiny = \"nothing\" }\n",
            "no material named `nothing`",
        ),
        (
            "material = \"plain\"\nmaterials = { shiny = \"plain\" }\n",
            "give one",
        ),
    ] {
        let e = load(objects).err().expect("refused").to_string();
        assert!(
            e.contains("objects[0].materials") && e.contains(says),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
