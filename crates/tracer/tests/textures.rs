//! Textures end to end: texels at their centres through a render, cut-outs in camera and shadow
//! rays, bad and missing images, aliasing measured against a supersampled reference, and the
//! shared assets' maps.

mod common;

use common::{pixel_ray, render, render_with, scene_file};
use geometry::BuildPreset;
use glam::Vec3;
use std::path::Path;
use tracer::{Part, Scene, TextureMode};

/// `text` as `s.toml` in `dir`, so that its maps' relative paths are found there.
fn scene_in(dir: &Path, text: &str) -> Result<Scene, String> {
    Scene::from_text(text, &dir.join("s.toml"), BuildPreset::Medium).map_err(|e| e.to_string())
}

/// The exact sRGB decoding of an 8-bit value, in f64.
/// Writes `m.obj` into `d`, one textured triangle of material `a` from `m.mtl`, and gives the
/// text of a scene showing it.
fn one_triangle_obj(d: &Path) -> &'static str {
    std::fs::write(
        d.join("m.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 0 -1\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\n",
    )
    .unwrap();
    "[camera]\neye = [0, 2, 0.1]\ntarget = [0, 0, 0]\n[[objects]]\nmesh = \"m.obj\"\n"
}

fn srgb(c: u8) -> f64 {
    let c = c as f64 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn a_quad_mapped_one_to_one_onto_the_texels_shows_each_texels_linear_value() {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (5u32, 3u32);
    let texel = |i: u32, j: u32| {
        [
            (37 * i + 91 * j) as u8,
            (200 - 45 * i) as u8,
            (13 + 60 * j) as u8,
        ]
    };
    image::RgbImage::from_fn(w, h, |i, j| image::Rgb(texel(i, j)))
        .save(dir.path().join("t.png"))
        .unwrap();
    // Looking straight down from far above at a 5 × 3 quad (uv over [0, 1]², v = 1 at the far
    // edge) whose image fills the 5 × 3 picture: pixel centres fall on texel centres, and each
    // pixel's cone is one texel wide there (level 0). Ambient 1, ka following kd, no lights:
    // each pixel is kd × the texel.
    let scene = scene_in(
        dir.path(),
        "ambient = [1, 1, 1]\n\
         [camera]\neye = [0, 1000, 0]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\nfov = 0.1718872096239171\n\
         [image]\nwidth = 5\nheight = 3\nspp = 1\n\
         [materials.m]\nkd = [1, 1, 1]\nkd_map = \"t.png\"\n\
         [[objects]]\nshape = \"quad\"\nsize = [5, 1, 3]\nmaterial = \"m\"\n",
    )
    .unwrap();
    let (film, _) = render(&scene);
    let ambient = film.part(Part::Ambient);

    for j in 0..h {
        for i in 0..w {
            let got = ambient[(j * w + i) as usize];
            let want = texel(i, j).map(srgb);
            for c in 0..3 {
                let err = (got[c] as f64 - want[c]).abs();
                assert!(
                    err < 2e-5,
                    "texel ({i}, {j}) channel {c}: {} vs {}",
                    got[c],
                    want[c]
                );
            }
        }
    }
}

#[test]
fn scaled_coordinates_repeat_or_clamp_as_the_material_says() {
    let dir = tempfile::tempdir().unwrap();
    // Two texels, black then white, over a 4 × 1 quad whose coordinates are doubled: the four
    // pixels read s = 0.25, 0.75, 1.25, 1.75.
    image::RgbImage::from_fn(2, 1, |i, _| image::Rgb([255 * i as u8; 3]))
        .save(dir.path().join("bw.png"))
        .unwrap();
    for (wrap, want) in [
        ("repeat", [0.0, 1.0, 0.0, 1.0]),
        ("clamp", [0.0, 1.0, 1.0, 1.0]),
    ] {
        let text = format!(
            "ambient = [1, 1, 1]\n\
             [camera]\neye = [0, 1000, 0]\ntarget = [0, 0, 0]\nup = [0, 0, -1]\nfov = 0.05729578\n\
             [image]\nwidth = 4\nheight = 1\nspp = 1\n\
             [materials.m]\nkd = [1, 1, 1]\nkd_map = \"bw.png\"\nuv_scale = [2, 1]\nwrap = \"{wrap}\"\n\
             [[objects]]\nshape = \"quad\"\nsize = [4, 1, 1]\nmaterial = \"m\"\n"
        );
        let scene = scene_in(dir.path(), &text).unwrap();
        let (film, _) = render(&scene);
        let got: Vec<f32> = film.part(Part::Ambient).iter().map(|c| c.x).collect();
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-4, "{wrap}: {got:?}");
        }
    }
}

/// A floor under a 2 × 2 cut-out panel at height 1 (holes where its map is transparent: discs
/// of radius 0.3 at the centres of a 4 × 4 grid of cells), lit straight down.
fn cut_out_scene(dir: &Path, eye: [f32; 3], target: [f32; 3], textures: &str) -> Scene {
    let n = 128u32;
    image::RgbaImage::from_fn(n, n, |i, j| {
        let (x, y) = ((i % 32) as f32 - 15.5, (j % 32) as f32 - 15.5);
        let hole = x * x + y * y < 9.6 * 9.6;
        image::Rgba([200, 40, 40, if hole { 0 } else { 255 }])
    })
    .save(dir.join("holes.png"))
    .unwrap();
    let text = format!(
        "ambient = [0, 0, 0]\n\
         [camera]\neye = {eye:?}\ntarget = {target:?}\nup = [0, 0, -1]\nfov = 40\n\
         [image]\nwidth = 96\nheight = 96\nspp = 1\ntextures = \"{textures}\"\n\
         [materials.panel]\nkd = [1, 1, 1]\nkd_map = \"holes.png\"\nalpha_map = \"holes.png\"\n\
         [materials.floor]\nkd = [0.5, 0.5, 0.5]\n\
         [[objects]]\nshape = \"quad\"\nsize = [2, 1, 2]\ntranslate = [0, 1, 0]\nmaterial = \"panel\"\n\
         [[objects]]\nshape = \"plane\"\nsize = 20\nmaterial = \"floor\"\n\
         [[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\n"
    );
    scene_in(dir, &text).unwrap()
}

/// Where the point (x, z) of the panel lies relative to its nearest hole's edge: negative
/// inside a hole, positive on the panel, in units of the panel's texels (64 per unit).
fn hole_margin(x: f32, z: f32) -> f32 {
    // Panel uv: u = (x + 1)/2, v = (1 − z)/2; texel (u·128, v·128), holes every 32 texels.
    let (s, t) = ((x + 1.0) * 64.0, (1.0 - z) * 64.0);
    let (cx, cy) = (s.rem_euclid(32.0) - 16.0, t.rem_euclid(32.0) - 16.0);
    (cx * cx + cy * cy).sqrt() - 9.6
}

#[test]
fn a_cut_outs_shadow_has_its_holes_and_camera_rays_pass_through_them() {
    let dir = tempfile::tempdir().unwrap();
    // From below the panel, looking down at the floor: lit exactly under the holes.
    let scene = cut_out_scene(dir.path(), [0.3, 0.8, 0.2], [0.3, 0.0, 0.2], "mipmap");
    let (film, _) = render(&scene);
    let diffuse = film.part(Part::Diffuse);
    let (mut lit, mut dark) = (0, 0);
    for (i, d) in diffuse.iter().enumerate() {
        let ray = pixel_ray(&scene, i);
        let floor = ray.origin + ray.direction * (-ray.origin.y / ray.direction.y);
        if floor.x.abs() > 0.98 || floor.z.abs() > 0.98 {
            continue; // beyond the panel
        }
        let margin = hole_margin(floor.x, floor.z);
        if margin.abs() < 1.5 {
            continue; // within a texel and a half of a hole's edge
        }
        if margin < 0.0 {
            assert_eq!(d.x, 0.5, "pixel {i} under a hole is lit");
            lit += 1;
        } else {
            assert_eq!(d.x, 0.0, "pixel {i} under the panel is in shadow");
            dark += 1;
        }
    }
    assert!(lit > 300 && dark > 1500, "{lit} lit, {dark} shadowed");
    // From above: through a hole the floor (grey, lit), elsewhere the panel (red, lit).
    let above = cut_out_scene(dir.path(), [0.3, 3.0, 0.2], [0.3, 0.0, 0.2], "mipmap");
    let (film, _) = render(&above);
    let image = &film.image;
    let (mut floor, mut panel) = (0, 0);
    for (i, c) in image.iter().enumerate() {
        let ray = pixel_ray(&above, i);
        let p = ray.origin + ray.direction * ((1.0 - ray.origin.y) / ray.direction.y);
        if p.x.abs() > 0.98 || p.z.abs() > 0.98 || hole_margin(p.x, p.z).abs() < 1.5 {
            continue;
        }
        if hole_margin(p.x, p.z) < 0.0 {
            assert!((c.x - c.y).abs() < 1e-6, "pixel {i}: the grey floor, {c}");
            floor += 1;
        } else {
            assert!(c.x > 4.0 * c.y, "pixel {i}: the red panel, {c}");
            panel += 1;
        }
    }
    assert!(floor > 300 && panel > 1500, "{floor} floor, {panel} panel");
    // With textures off the panel is whole: nothing under it is lit.
    let off = cut_out_scene(dir.path(), [0.3, 0.8, 0.2], [0.3, 0.0, 0.2], "off");
    let (film, _) = render(&off);
    assert!(film.part(Part::Diffuse).iter().all(|d| d.x == 0.0));
}

#[test]
fn maps_named_as_on_another_machine_are_found_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("Textures")).unwrap();
    image::RgbImage::from_pixel(2, 2, image::Rgb([255, 0, 0]))
        .save(d.join("Textures/Red.png"))
        .unwrap();
    let scene_text = one_triangle_obj(d);
    for (statement, warned) in [
        // Windows' separators: the file itself, no warning.
        ("map_Kd Textures\\Red.png", false),
        ("map_Kd \"Textures/Red.png\"", false),
        // Another case, from a file system that ignores it.
        ("map_Kd textures/red.PNG", true),
        // The author's absolute path: its last components beside the MTL file.
        ("map_Kd C:\\Users\\me\\project\\Textures\\Red.png", true),
        ("map_Kd /home/me/project/textures/red.png", true),
    ] {
        std::fs::write(
            d.join("m.mtl"),
            format!("newmtl a\nKd 1 1 1\n{statement}\n"),
        )
        .unwrap();
        let scene = scene_in(d, scene_text).expect("a scene");
        let kd = scene.maps[0].as_ref().and_then(|m| m.kd.as_ref());
        assert!(kd.is_some(), "{statement}: the map is found");
        let w = scene.warnings.join("\n");
        assert_eq!(w.contains("is used instead"), warned, "{statement}: {w}");
        if warned {
            assert!(w.contains("m.mtl:3") && w.contains("Red.png"), "{w}");
        }
    }
    // The scene file's keys alike (a TOML literal string keeps its backslashes).
    for (key, warned) in [
        ("'Textures\\Red.png'", false),
        ("'textures\\RED.png'", true),
    ] {
        let text = format!(
            "[camera]\neye = [0, 2, 0.1]\ntarget = [0, 0, 0]\n[materials.m]\nkd_map = {key}\n\
             [[objects]]\nshape = \"quad\"\nmaterial = \"m\"\n"
        );
        let scene = scene_in(d, &text).expect("a scene");
        assert!(
            scene.maps[0].as_ref().is_some_and(|m| m.kd.is_some()),
            "{key}"
        );
        let w = scene.warnings.join("\n");
        assert_eq!(w.contains("is used instead"), warned, "{key}: {w}");
    }
    // A name found nowhere is still a warning and the constant.
    std::fs::write(
        d.join("m.mtl"),
        "newmtl a\nKd 1 1 1\nmap_Kd C:\\x\\Blue.png\n",
    )
    .unwrap();
    let scene = scene_in(d, scene_text).expect("a scene");
    assert!(scene.maps.iter().all(|m| m.is_none()));
    assert!(
        scene
            .warnings
            .join("\n")
            .contains("the material's constant is used")
    );
}

#[test]
fn bad_textures_are_errors_at_their_mtl_line_and_missing_ones_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene_text = one_triangle_obj(d);
    std::fs::write(d.join("junk.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let mtl = |map: &str| format!("newmtl a\nKd 0.5 0.25 1\n{map}\n");
    // Corrupt: an error naming the MTL file, the line and the statement.
    std::fs::write(d.join("m.mtl"), mtl("map_Kd junk.png")).unwrap();
    let e = scene_in(d, scene_text).err().expect("refused");
    assert!(
        e.contains("m.mtl:3") && e.contains("map_Kd") && e.contains("junk.png"),
        "{e}"
    );
    // A malformed option: the same.
    std::fs::write(d.join("m.mtl"), mtl("map_Kd -s x junk.png")).unwrap();
    let e = scene_in(d, scene_text).err().expect("refused");
    assert!(e.contains("m.mtl:3") && e.contains("-s"), "{e}");
    // Missing: a warning at the same place, and the material's constant colour.
    std::fs::write(d.join("m.mtl"), mtl("map_Kd gone.png")).unwrap();
    let scene = scene_in(d, scene_text).expect("a missing map is no error");
    let w = scene.warnings.join("\n");
    assert!(
        w.contains("m.mtl:3") && w.contains("gone.png") && w.contains("not found"),
        "{w}"
    );
    assert!(scene.maps.iter().all(|m| m.is_none()));
    assert_eq!(scene.materials[0].kd, Vec3::new(0.5, 0.25, 1.0));
    // The scene file's keys: errors and warnings naming the key.
    let keyed = |map: &str| {
        format!(
            "[camera]\neye = [0, 2, 0.1]\ntarget = [0, 0, 0]\n[materials.m]\n{map}\n\
             [[objects]]\nshape = \"quad\"\nmaterial = \"m\"\n"
        )
    };
    let e = scene_in(d, &keyed("kd_map = \"junk.png\""))
        .err()
        .expect("refused");
    assert!(
        e.contains("materials.m.kd_map") && e.contains("junk.png"),
        "{e}"
    );
    let e = scene_in(d, &keyed("kd_map = \"junk.png\"\nuv_scale = [1, 2, 3]"))
        .err()
        .unwrap();
    assert!(e.contains("uv_scale"), "{e}");
    let e = scene_in(d, &keyed("uv_scale = 2")).err().expect("refused");
    assert!(e.contains("uv_scale") && e.contains("texture map"), "{e}");
    let scene = scene_in(d, &keyed("bump_map = \"gone.png\"")).expect("a warning");
    assert!(scene.warnings.join("\n").contains("materials.m.bump_map"));
    let bad_mode = "[camera]\neye = [0, 2, 1]\ntarget = [0, 0, 0]\n[image]\ntextures = \"fancy\"\n";
    let e = scene_in(d, bad_mode).err().unwrap();
    assert!(e.contains("image.textures") && e.contains("mipmap"), "{e}");
}

/// The checker floor receding to the horizon at `width` × `height`, `spp` samples, read as
/// `textures`: lit by ambient alone, so that the picture is the texture's filtered value.
fn checker_floor(width: u32, height: u32, spp: u32, textures: &str) -> Vec<Vec3> {
    let checker = common::scene_path("textures/checker.png");
    let text = format!(
        "ambient = [1, 1, 1]\n\
         [camera]\neye = [0, 1, 4]\ntarget = [0, 0.6, 0]\nfov = 50\n\
         [image]\nwidth = {width}\nheight = {height}\nspp = {spp}\ntextures = \"{textures}\"\n\
         [materials.floor]\nkd = [1, 1, 1]\nkd_map = {checker:?}\nuv_scale = 40\n\
         [[objects]]\nshape = \"plane\"\nsize = 200\nmaterial = \"floor\"\n"
    );
    let scene = Scene::from_text(&text, Path::new("floor.toml"), BuildPreset::Medium).unwrap();
    render_with(&scene, 0, false).0.image
}

#[test]
fn mip_maps_halve_the_aliasing_of_bilinear_lookups_on_a_receding_checker() {
    let (w, h) = (96, 64);
    let reference = checker_floor(w, h, 256, "bilinear");
    let error = |film: &[Vec3]| {
        let sum: f64 = film
            .iter()
            .zip(&reference)
            .map(|(a, b)| ((*a - *b).abs().element_sum() / 3.0) as f64)
            .sum();
        sum / film.len() as f64
    };
    let mip = error(&checker_floor(w, h, 1, "mipmap"));
    let bilinear = error(&checker_floor(w, h, 1, "bilinear"));
    eprintln!("mean absolute error at 1 spp: mip-mapped {mip:.4}, bilinear {bilinear:.4}");
    assert!(
        mip <= 0.5 * bilinear,
        "mip-mapped {mip} against bilinear {bilinear}"
    );
}

#[test]
fn textured_scenes_are_the_same_bits_on_one_thread_and_two() {
    let scene = scene_file("textures.toml", (64, 40, 2), BuildPreset::Medium);
    let (one, _) = render_with(&scene, 1, true);
    let (two, _) = render_with(&scene, 2, true);
    assert_eq!(one, two);
}

#[test]
fn the_shared_assets_maps_colour_spot_and_the_cathedral() {
    for name in ["spot.toml", "sibenik.toml"] {
        let mut scene = scene_file(name, (48, 36, 1), BuildPreset::Medium);
        assert!(
            scene.textures.count > 0 && scene.textures.bytes > 0,
            "{name}"
        );
        let (textured, _) = render(&scene);
        scene.settings.textures = TextureMode::Off;
        let (plain, _) = render(&scene);
        let differ = textured
            .image
            .iter()
            .zip(&plain.image)
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            differ * 10 > textured.image.len(),
            "{name}: {differ} pixels differ"
        );
    }
}

#[test]
fn mtl_normal_maps_are_read_from_norm_and_map_kn() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    image::RgbImage::from_pixel(2, 2, image::Rgb([128, 128, 255]))
        .save(d.join("n.png"))
        .unwrap();
    std::fs::write(d.join("junk.png"), b"not an image").unwrap();
    let scene_text = one_triangle_obj(d);
    for keyword in ["norm", "map_Kn"] {
        std::fs::write(
            d.join("m.mtl"),
            format!("newmtl a\nKd 1 1 1\n{keyword} n.png\n"),
        )
        .unwrap();
        let scene = scene_in(d, scene_text).expect("a scene");
        let maps = scene.maps[0].as_ref().expect("maps");
        assert!(maps.normal.is_some() && maps.shade(), "{keyword}");
        // A corrupt one is an error at its line.
        std::fs::write(
            d.join("m.mtl"),
            format!("newmtl a\nKd 1 1 1\n\n{keyword} junk.png\n"),
        )
        .unwrap();
        let e = scene_in(d, scene_text).err().expect("refused");
        assert!(e.contains("m.mtl:4") && e.contains("junk.png"), "{e}");
    }
}
