//! Renders checked against closed forms: a plane under a point light equals the lecture's formula
//! at every pixel; a spot's lit disc ends at its cutoff angle; a sphere's shadow under a
//! directional light falls where geometry says.

use glam::Vec3;
use tracer::{Film, Part, Scene};

mod common;

use common::pixel_ray;

/// The scene of `text` and its render.
fn render(text: &str) -> (Scene, Film) {
    let scene = common::scene(text);
    let (film, _) = common::render(&scene);
    (scene, film)
}

const PLANE: &str = r#"
ambient = [0.1, 0.2, 0.3]
[camera]
eye = [0.3, 4, 5]
target = [0, 0, 0]
fov = 50
[image]
width = 96
height = 72
spp = 1
[materials.m]
ka = [0.5, 0.4, 0.3]
kd = [0.6, 0.5, 0.4]
ks = [0.3, 0.3, 0.3]
ns = 20
[[objects]]
shape = "plane"
size = 200
material = "m"
[[lights]]
type = "point"
position = [0.5, 3, -0.5]
color = [1.5, 1.2, 0.9]
attenuation = [1, 0.2, 0.05]
"#;

#[test]
fn plane_under_a_point_light_matches_the_closed_form_at_every_pixel() {
    let (scene, film) = render(PLANE);
    let (ka, kd, ks, ns) = (
        Vec3::new(0.5, 0.4, 0.3),
        Vec3::new(0.6, 0.5, 0.4),
        Vec3::splat(0.3),
        20.0f32,
    );
    let (ia, light, il) = (
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(0.5, 3.0, -0.5),
        Vec3::new(1.5, 1.2, 0.9),
    );
    let mut checked = 0;
    for i in 0..film.pixels() {
        let ray = pixel_ray(&scene, i);
        if ray.direction.y >= 0.0 {
            continue;
        }
        let p = ray.at(-ray.origin.y / ray.direction.y);
        let to_light = light - p;
        let d = to_light.length();
        let l = to_light / d;
        let v = -ray.direction;
        let f_rad = 1.0 / (1.0 + 0.2 * d + 0.05 * d * d);
        let n_dot_l = l.y.max(0.0);
        let h = (l + v).normalize();
        let spec = if n_dot_l > 0.0 {
            h.y.max(0.0).powf(ns)
        } else {
            0.0
        };
        let expected = ka * ia + il * f_rad * (kd * n_dot_l + ks * spec);
        let got = film.shadowed(i);
        for c in 0..3 {
            let rel = (got[c] - expected[c]).abs() / expected[c].abs().max(1e-6);
            assert!(
                rel <= 1e-4,
                "pixel {i} channel {c}: got {} expected {}",
                got[c],
                expected[c]
            );
        }
        checked += 1;
    }
    assert!(checked > 4000, "{checked}");
}

#[test]
fn a_spots_lit_disc_ends_at_its_cutoff() {
    let text = r#"
[camera]
eye = [0, 10, 0.001]
target = [0, 0, 0]
fov = 60
[image]
width = 128
height = 128
spp = 1
[[objects]]
shape = "plane"
size = 100
[[lights]]
type = "spot"
position = [0, 4, 0]
axis = [0, -1, 0]
cutoff = 35
exponent = 3
"#;
    let (scene, film) = render(text);
    let radius = 4.0 * 35f32.to_radians().tan();
    let (mut inside, mut outside) = (0, 0);
    for i in 0..film.pixels() {
        let ray = pixel_ray(&scene, i);
        let p = ray.at(-ray.origin.y / ray.direction.y);
        let r = (p.x * p.x + p.z * p.z).sqrt();
        let lit = film.part(Part::Diffuse)[i].max_element() > 0.0;
        if r < radius * 0.99 {
            assert!(lit, "pixel {i} at r = {r} should be lit (edge {radius})");
            inside += 1;
        } else if r > radius * 1.01 {
            assert!(!lit, "pixel {i} at r = {r} should be dark (edge {radius})");
            outside += 1;
        }
    }
    assert!(inside > 1000 && outside > 1000, "{inside} {outside}");
}

#[test]
fn a_spheres_shadow_falls_where_geometry_says() {
    // Light travels along (1, -1, 0)/√2: the shadow of a sphere of radius 0.5 centred 2 above
    // the floor is the set of floor points within 0.5 of the line through the centre along it.
    let text = r#"
[camera]
eye = [1, 12, 0.001]
target = [1, 0, 0]
fov = 40
[image]
width = 128
height = 128
spp = 1
[[objects]]
shape = "plane"
size = 100
[[objects]]
shape = "sphere"
radius = 0.5
subdivisions = 5
translate = [0, 2, 0]
[[lights]]
type = "directional"
direction = [1, -1, 0]
"#;
    let (scene, film) = render(text);
    let (c, dir, r) = (
        Vec3::new(0.0, 2.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0).normalize(),
        0.5f32,
    );
    let (mut shadowed, mut lit) = (0, 0);
    for i in 0..film.pixels() {
        let ray = pixel_ray(&scene, i);
        // Skip pixels that see the sphere itself (with a margin).
        let oc = ray.origin - c;
        let b = oc.dot(ray.direction);
        if b * b - (oc.length_squared() - (r * 1.02) * (r * 1.02)) >= 0.0 {
            continue;
        }
        let p = ray.at(-ray.origin.y / ray.direction.y);
        let to_line = (p - c) - dir * (p - c).dot(dir);
        let dist = to_line.length();
        let v = film.visibility[0][i];
        if dist < r * 0.98 {
            assert_eq!(
                v, 0.0,
                "pixel {i} at {dist} from the axis should be in shadow"
            );
            shadowed += 1;
        } else if dist > r * 1.02 {
            assert_eq!(v, 1.0, "pixel {i} at {dist} from the axis should be lit");
            lit += 1;
        }
    }
    assert!(shadowed > 200 && lit > 5000, "{shadowed} {lit}");
}
