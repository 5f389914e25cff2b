//! Lights with a shape against closed forms: a disk light behind a straight edge sees the
//! visible fraction of the disk's uncovered segment; its sampling beats independent samples;
//! in `centre` mode the unshadowed parts are the point light's to the bit; and bad shapes name
//! their key.

use geometry::BuildPreset;
use glam::Vec3;
use lanes::SplitMix64;
use std::f64::consts::PI;
use std::path::Path;
use tracer::{Film, Part, Scene};

/// Light: a disk of radius 1 at height 4 facing down; a thin quad at height 2 covers x < 0;
/// the camera, at height 1, sees the floor under the edge (the fov's rays never reach y = 2).
fn edge_scene(samples: u32, width: u32, height: u32) -> Scene {
    let text = format!(
        r#"
[camera]
eye = [0, 1, 5]
target = [0, 0, 0]
fov = 4
[image]
width = {width}
height = {height}
spp = 1
[[objects]]
shape = "plane"
size = 40
[[objects]]
shape = "quad"
size = [20, 1, 20]
translate = [-10, 2, 0]
[[lights]]
type = "point"
position = [0, 4, 0]
shape = "disk"
radius = 1
normal = [0, -1, 0]
samples = {samples}
"#
    );
    Scene::from_text(&text, Path::new("edge.toml"), BuildPreset::Fast).expect("scene")
}

mod common;

fn render(scene: &Scene, threads: usize) -> Film {
    common::render_with(scene, threads, true).0
}

/// The floor point pixel (x, y)'s centre ray meets, and the exact visible fraction there: the
/// ray from p to a light point q crosses height 2 at x = (p.x + q.x)/2, so q is seen when
/// q.x ≥ a = −p.x: the disk's segment beyond a, (acos(a) − a·√(1 − a²))/π for a unit disk.
fn exact(scene: &Scene, x: u32, y: u32) -> (Vec3, f64) {
    let s = &scene.settings;
    let ray = scene
        .camera
        .ray(x as f32 + 0.5, y as f32 + 0.5, s.width, s.height);
    let t = -ray.origin.y / ray.direction.y;
    let p = ray.origin + ray.direction * t;
    let a = -(p.x as f64);
    let f = if a <= -1.0 {
        1.0
    } else if a >= 1.0 {
        0.0
    } else {
        (a.acos() - a * (1.0 - a * a).sqrt()) / PI
    };
    (p, f)
}

#[test]
fn a_disk_behind_a_straight_edge_shows_its_uncovered_segment() {
    let scene = edge_scene(1024, 96, 8);
    let film = render(&scene, 2);
    let (mut penumbra, mut lit, mut dark) = (0, 0, 0);
    for y in 0..8 {
        for x in 0..96 {
            let (p, want) = exact(&scene, x, y);
            let got = film.visibility[0][(y * 96 + x) as usize] as f64;
            // Within 1 % of the disk, except within a hair of the closed form's two kinks.
            assert!(
                (got - want).abs() <= 0.01,
                "({x}, {y}) at {p}: {got} against {want}"
            );
            match want {
                w if w == 1.0 && p.x > 1.01 => {
                    assert_eq!(got, 1.0, "all of the light is seen at {p}");
                    lit += 1;
                }
                w if w == 0.0 && p.x < -1.01 => {
                    assert_eq!(got, 0.0, "none of the light is seen at {p}");
                    dark += 1;
                }
                w if w > 0.05 && w < 0.95 => penumbra += 1,
                _ => {}
            }
        }
    }
    assert!(
        penumbra > 50 && lit > 50 && dark > 50,
        "{penumbra} {lit} {dark}"
    );
}

#[test]
fn sixteen_scrambled_samples_err_less_than_sixteen_independent_ones() {
    let (w, h) = (160, 24);
    let scene = edge_scene(16, w, h);
    let film = render(&scene, 2);
    let mut rng = SplitMix64(99);
    let (mut ours, mut independent, mut n) = (0.0f64, 0.0f64, 0usize);
    for y in 0..h {
        for x in 0..w {
            let (p, want) = exact(&scene, x, y);
            if !(want > 0.02 && want < 0.98) {
                continue;
            }
            let got = film.visibility[0][(y * w + x) as usize] as f64;
            ours += (got - want).powi(2);
            // Sixteen independent points uniform on the disk, seen where q.x ≥ −p.x.
            let seen = (0..16)
                .filter(|_| {
                    let (r, phi) = (rng.next_f64().sqrt(), 2.0 * PI * rng.next_f64());
                    r * phi.cos() >= -(p.x as f64)
                })
                .count();
            independent += (seen as f64 / 16.0 - want).powi(2);
            n += 1;
        }
    }
    assert!(n > 500, "{n} pixels in the penumbra");
    let ratio = (ours / independent).sqrt();
    assert!(
        ratio <= 0.6,
        "RMS error {ratio:.3} of independent sampling's"
    );
}

/// The soft-shadows scene, and the same with every light a point.
fn soft_and_point() -> (Scene, Scene) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/soft-shadows.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    // The same lights without their shapes: the `shape` and `radius` lines after the first
    // light removed (the objects' spheres come before).
    let at = text.find("[[lights]]").unwrap();
    let lights: String = text[at..]
        .lines()
        .filter(|l| !l.starts_with("shape =") && !l.starts_with("radius ="))
        .map(|l| format!("{l}\n"))
        .collect();
    let point = format!("{}{lights}", &text[..at]);
    let load = |t: &str| {
        let mut s = Scene::from_text(t, &path, BuildPreset::Fast).expect("scene");
        (s.settings.width, s.settings.height, s.settings.spp) = (120, 60, 2);
        s
    };
    let (soft, point) = (load(&text), load(&point));
    assert!(
        soft.lights
            .iter()
            .filter(|l| l.light.area.is_some())
            .count()
            == 3
    );
    assert!(point.lights.iter().all(|l| l.light.area.is_none()));
    (soft, point)
}

#[test]
fn in_centre_mode_the_unshadowed_parts_are_the_point_lights_bit_for_bit() {
    let (soft, point) = soft_and_point();
    let (a, b) = (render(&soft, 2), render(&point, 2));
    let bits = |f: &Film, p: Part| -> Vec<[u32; 3]> {
        f.part(p)
            .iter()
            .map(|v| v.to_array().map(f32::to_bits))
            .collect()
    };
    for part in [
        Part::Ambient,
        Part::Emission,
        Part::UnshadowedDiffuse,
        Part::UnshadowedSpecular,
    ] {
        assert_eq!(bits(&a, part), bits(&b, part), "{part:?}");
    }
    // The shadows differ: softer, so some pixels are partly visible only with the shapes.
    let partly = |f: &Film| {
        f.visibility
            .iter()
            .flatten()
            .filter(|&&v| v > 0.0 && v < 1.0)
            .count()
    };
    assert!(
        partly(&a) > 4 * partly(&b).max(1),
        "{} {}",
        partly(&a),
        partly(&b)
    );
    // Shadowed never exceeds unshadowed, and one thread gives the same bits as two.
    for i in 0..a.pixels() {
        assert!(a.shadowed(i).cmple(a.unshadowed(i)).all(), "pixel {i}");
    }
    assert_eq!(render(&soft, 1), a);
}

#[test]
fn shape_and_mean_illumination_average_the_terms_over_the_samples() {
    let (soft, _) = soft_and_point();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/soft-shadows.toml");
    let lit = |mode: &str| {
        let text = std::fs::read_to_string(&path).unwrap().replace(
            "radius = 1.0\n",
            &format!("radius = 1.0\nillumination = \"{mode}\"\n"),
        );
        let mut scene = Scene::from_text(&text, &path, BuildPreset::Fast).expect("scene");
        (
            scene.settings.width,
            scene.settings.height,
            scene.settings.spp,
        ) = (120, 60, 2);
        render(&scene, 2)
    };
    let (a, shape, mean) = (render(&soft, 2), lit("shape"), lit("mean"));
    // The last light's terms now come from its samples: its unshadowed light changes, the
    // others' stays, and shadowed still never exceeds unshadowed.
    let moved = (0..a.pixels())
        .filter(|&i| a.part(Part::UnshadowedSpecular)[i] != shape.part(Part::UnshadowedSpecular)[i])
        .count();
    assert!(moved > 0);
    for b in [&shape, &mean] {
        for i in 0..b.pixels() {
            assert!(b.shadowed(i).cmple(b.unshadowed(i)).all(), "pixel {i}");
        }
    }
    // Both take the same mean of the samples' terms; only the shadowed parts differ, where
    // some samples are seen and others not (a sample's own terms with its own ray, against the
    // mean times the fraction seen).
    for part in [Part::UnshadowedDiffuse, Part::UnshadowedSpecular] {
        assert_eq!(shape.part(part), mean.part(part), "{part:?}");
    }
    let parted = (0..a.pixels())
        .filter(|&i| shape.shadowed(i) != mean.shadowed(i))
        .count();
    assert!(parted > 0);
}

/// A 1 × 1 quad at height 3 over a floor with a small box between them: lit by the quad itself
/// as a glowing mesh, or by a rect light of the same size, place and colour (the quad then an
/// ordinary object, so the geometry is the same).
fn glowing(as_rect: bool) -> Scene {
    let (material, light) = if as_rect {
        (
            "[materials.lamp]\nke = [2, 2, 2]\n",
            "[[lights]]\ntype = \"point\"\nname = \"lamp\"\nposition = [0, 3, 0]\ncolor = [2, 2, 2]\n\
             shape = \"rect\"\nsize = [1, 1]\nnormal = [0, -1, 0]\nup = [0, 0, 1]\nsamples = 64\n",
        )
    } else {
        ("[materials.lamp]\nke = [2, 2, 2]\nemitter = true\n", "")
    };
    let samples = if as_rect { "" } else { "samples = 64\n" };
    let text = format!(
        "[camera]\neye = [0, 2, 6]\ntarget = [0, 0, 0]\nfov = 30\n[image]\nwidth = 48\nheight = 36\n\
         spp = 1\n{material}[[objects]]\nshape = \"plane\"\nsize = 20\n[[objects]]\nshape = \"box\"\n\
         size = 0.4\ntranslate = [0.2, 1, 0]\n[[objects]]\nname = \"lamp\"\nshape = \"quad\"\n\
         size = [1, 1, 1]\ntranslate = [0, 3, 0]\nmaterial = \"lamp\"\n{samples}{light}"
    );
    Scene::from_text(&text, Path::new("glow.toml"), BuildPreset::Fast).expect("scene")
}

#[test]
fn a_glowing_quad_lights_as_a_rect_light_of_its_size_and_colour() {
    let (mesh, rect) = (glowing(false), glowing(true));
    assert_eq!(mesh.lights.len(), 1);
    assert_eq!(mesh.lights[0].light.name, "lamp");
    let (a, b) = (render(&mesh, 2), render(&rect, 2));
    // The same centre, colour and attenuation: the unshadowed light is the same bits.
    assert_eq!(
        a.part(Part::UnshadowedDiffuse),
        b.part(Part::UnshadowedDiffuse)
    );
    // The same shape sampled two ways: the visible fractions agree to within the sampling.
    let (va, vb) = (&a.visibility[0], &b.visibility[0]);
    let mean: f32 = va.iter().zip(vb).map(|(x, y)| (x - y).abs()).sum::<f32>() / va.len() as f32;
    let partly = va.iter().filter(|&&v| v > 0.0 && v < 1.0).count();
    assert!(partly > 20, "{partly} pixels in the penumbra");
    assert!(mean < 0.01, "mean difference {mean}");
}
