//! Another renderer's pictures: POV-Ray 3.7 renders the same triangles, camera, materials and
//! lights, and its PNG must be penumbra's, pixel for pixel, but for the few pixels where the two
//! shadow tests disagree on a grazing edge. The models coincide term by term:
//!
//! - POV-Ray's `ambient a`, `diffuse d` and `phong p phong_size n` on a pigment C give
//!   a·C·Ia + d·C·(N·L)·I + p·(V·R)^n·I, the textbook's ka·Ia + kd·(N·L)·I + ks·(V·R)^ns·I
//!   with ka = a·C, kd = d·C, ks = p (`specular = "phong"`); its `specular p roughness 1/n`
//!   is ks·(N·H)^ns (`"blinn-phong"`);
//! - `fade_distance f fade_power 2` is 2 / (1 + (d/f)²), the textbook's 1 / (a0 + a1·d + a2·d²)
//!   with (a0, a1, a2) = (0.5, 0, 0.5/f²), and `fade_power 1` is (0.5, 0.5/f, 0);
//! - a `spotlight` whose `radius` equals its `falloff` θ, with `tightness` t, is (V_light·V_obj)^t
//!   inside the cone of half-angle θ and 0 outside: the textbook's spotlight; a `radius` r below
//!   θ multiplies it by POV-Ray's cubic spline between cos θ and cos r, penumbra's
//!   `"smoothstep"` falloff with `inner_cutoff = r`;
//! - a `parallel` light far away is a directional light;
//! - `emission e` is ke = e·C;
//! - `reflection r` is kr = r; a pigment's `transmit t` with `interior { ior n }` is kt = t and
//!   ior = n, its ambient, emission and diffuse scaled by 1 − t, its shadow filtered by t (as
//!   penumbra's shadows through glass are by kt); its `filter f` (rgbf) is kt = f·C, what
//!   passes tinted by the pigment;
//! - `reflection { 0, r fresnel on }` with `conserve_energy` on such glass is kr = r with
//!   `fresnel = true`: r times the exact dielectric reflectance F, kt times 1 − F (all of it
//!   mirrored at total internal reflection, where F = 1, so here the two agree at every depth);
//! - `max_trace_level` counts the camera ray as the first level: N is `max_depth` = N − 1;
//! - a pigment's `image_map` with `interpolate 2` under `uv_mapping` is an MTL material's
//!   `map_Ka` and `map_Kd` read bilinearly (`textures = "bilinear"`: POV-Ray has no mip-maps),
//!   sRGB decoded, texel centres at (i + ½)/n, v up the image, repeating;
//! - `normal_vectors` are an OBJ's `vn`, interpolated across each triangle and normalised;
//! - `area_light A, B, n1, n2` without `jitter` or `adaptive` is a rect light with
//!   `edges = [A, B]` and `grid = [n1, n2]`: the same points, corners included, weighed as
//!   POV-Ray's recursive quarters weigh them (`lighting::Area::grid_weight`; on a grid of 5 the
//!   middle points weigh twice the edges'), and its `area_illumination on` is
//!   `illumination = "mean"` (the mean of the samples' terms times the fraction seen).
//!
//! POV-Ray is left-handed, so every point is mirrored z → −z in its scene (as
//! `../shared/peers/povray_render.py` does), and its `angle` is the horizontal field of view. CI
//! installs POV-Ray (`.ci/run`); elsewhere the test runs where `povray` is on the path.

#[path = "../common/mod.rs"]
mod common;
mod finish;
mod mesh;

use common::{penumbra, stderr};
use finish::{Finish, texture};
use geometry::primitives;
use glam::Vec3;
use mesh::{Mesh, mesh2, obj, placed, pov, shading};
use std::fmt::Write;
use std::path::Path;
use std::process::Command;

/// The camera, 160 × 120 with a vertical field of view of 40°.
const EYE: [f64; 3] = [0.4, 2.2, 5.5];
const TARGET: [f64; 3] = [0.0, 0.4, 0.0];
const WIDTH: u32 = 160;
const HEIGHT: u32 = 120;
const FOV: f64 = 40.0;

/// The lights: a point light faded with the square of distance (its fade distance last), a
/// spotlight faded linearly (cone half-angle, tightness, fade distance last), a parallel light.
const POINT: ([f64; 3], [f64; 3], f64) = ([1.5, 3.0, 2.0], [1.0, 0.9, 0.8], 3.0);
const SPOT: ([f64; 3], [f64; 3], [f64; 3], f64, f64, f64) = (
    [-2.0, 3.0, 1.0],
    [-0.6, 0.0, 0.2],
    [0.9, 1.2, 1.5],
    25.0,
    10.0,
    2.5,
);
const SUN: ([f64; 3], [f64; 3]) = ([-0.3, -1.0, -0.5], [0.25, 0.25, 0.2]);

/// The soft light's edges (POV-Ray's `area_light` axes).
const EDGES: [[f64; 3]; 2] = [[1.6, 0.0, 0.0], [0.0, 0.0, 1.6]];

/// Both scene files of `look`'s surfaces (and, for [`Look::Soft`], its area light) in `dir`,
/// casting shadows or not, with `depth` bounces.
fn scenes(dir: &Path, look: Look, shadows: bool, depth: u32) -> (String, String) {
    let meshes = surfaces(look);
    let soft = match look {
        Look::Soft { n, each } => Some((n, each)),
        _ => None,
    };
    let aspect = f64::from(WIDTH) / f64::from(HEIGHT);
    let horizontal = 2.0
        * ((FOV / 2.0).to_radians().tan() * aspect)
            .atan()
            .to_degrees();
    // Objects that cast no shadows: a `shadowless` POV-Ray spotlight would also lose its cone
    // (it lights everywhere, measured; its fading stays), so every object takes `no_shadow`.
    let no_shadow = if shadows { "" } else { " no_shadow" };
    let mut p = format!(
        "#version 3.7;\nglobal_settings {{ assumed_gamma 1.0 ambient_light rgb 1 max_trace_level {} }}\n\
         background {{ color rgb 0 }}\n\
         camera {{ perspective location {} up y right x*{aspect} sky <0, 1, 0> angle {horizontal} look_at {} }}\n",
        depth + 1,
        pov(EYE),
        pov(TARGET)
    );
    let (pos, colour, fade) = POINT;
    let area = match soft {
        Some((n, each)) => format!(
            " area_light {}, {}, {n}, {n}{}",
            pov(EDGES[0]),
            pov(EDGES[1]),
            if each { " area_illumination on" } else { "" }
        ),
        None => String::new(),
    };
    writeln!(
        p,
        "light_source {{ {} color rgb <{}, {}, {}> fade_distance {fade} fade_power 2{area} }}",
        pov(pos),
        colour[0],
        colour[1],
        colour[2]
    )
    .unwrap();
    let (at, aim, colour, angle, tightness, fade) = SPOT;
    // The hot spot's radius: the cone's own (a hard edge), or the soft spot's inner angle.
    let radius = match look {
        Look::SoftSpot(inner) => inner,
        _ => angle,
    };
    writeln!(
        p,
        "light_source {{ {} color rgb <{}, {}, {}> spotlight point_at {} radius {radius} falloff {angle} tightness {tightness} fade_distance {fade} fade_power 1 }}",
        pov(at),
        colour[0],
        colour[1],
        colour[2],
        pov(aim)
    )
    .unwrap();
    let (dir_, colour) = SUN;
    let far = dir_.map(|x| -100.0 * x);
    writeln!(
        p,
        "light_source {{ {} color rgb <{}, {}, {}> parallel point_at <0, 0, 0> }}",
        pov(far),
        colour[0],
        colour[1],
        colour[2]
    )
    .unwrap();
    let v = |x: [f64; 3]| format!("[{}, {}, {}]", x[0], x[1], x[2]);
    let mut t = format!(
        "ambient = [1, 1, 1]\n[camera]\neye = {}\ntarget = {}\nup = [0, 1, 0]\nfov = {FOV}\n\
         [image]\nwidth = {WIDTH}\nheight = {HEIGHT}\nspp = 1\nmax_depth = {depth}\ntextures = \"bilinear\"\n",
        v(EYE),
        v(TARGET)
    );
    for (i, (m, finish)) in meshes.iter().enumerate() {
        let file = dir.join(format!("mesh{i}.obj"));
        p.push_str(&mesh2(m, &format!("{}{no_shadow}", finish.pov())));
        if finish.mapped {
            // The MTL's own material, its maps read bilinearly (POV-Ray has no mip-maps).
            let (mtl, text) = (format!("mesh{i}.mtl"), obj(m));
            std::fs::write(dir.join(&mtl), finish.mtl()).unwrap();
            std::fs::write(&file, format!("mtllib {mtl}\nusemtl mapped\n{text}")).unwrap();
            let f = file.display();
            writeln!(
                t,
                "[[objects]]\nmesh = \"{f}\"\nshading = \"{}\"",
                shading(m)
            )
            .unwrap();
            continue;
        }
        std::fs::write(&file, obj(m)).unwrap();
        t.push_str(&finish.toml(&format!("m{i}")));
        writeln!(
            t,
            "[[objects]]\nmesh = \"{}\"\nshading = \"{}\"\nmaterial = \"m{i}\"",
            file.display(),
            shading(m)
        )
        .unwrap();
    }
    writeln!(
        t,
        "[[lights]]\ntype = \"point\"\nposition = {}\ncolor = {}\nattenuation = [0.5, 0, {}]",
        v(POINT.0),
        v(POINT.1),
        0.5 / (POINT.2 * POINT.2)
    )
    .unwrap();
    if let Some((n, each)) = soft {
        let edges = format!("[{}, {}]", v(EDGES[0]), v(EDGES[1]));
        let mode = if each { "mean" } else { "centre" };
        writeln!(
            t,
            "shape = \"rect\"\nedges = {edges}\ngrid = [{n}, {n}]\nillumination = \"{mode}\""
        )
        .unwrap();
    }
    let axis = [0, 1, 2].map(|k| SPOT.1[k] - SPOT.0[k]);
    writeln!(
        t,
        "[[lights]]\ntype = \"spot\"\nposition = {}\naxis = {}\ncolor = {}\ncutoff = {}\nexponent = {}\nattenuation = [0.5, {}, 0]",
        v(SPOT.0),
        v(axis),
        v(SPOT.2),
        SPOT.3,
        SPOT.4,
        0.5 / SPOT.5
    )
    .unwrap();
    if let Look::SoftSpot(inner) = look {
        writeln!(t, "falloff = \"smoothstep\"\ninner_cutoff = {inner}").unwrap();
    }
    writeln!(
        t,
        "[[lights]]\ntype = \"directional\"\ndirection = {}\ncolor = {}",
        v(SUN.0),
        v(SUN.1)
    )
    .unwrap();
    (p, t)
}

/// How the scene's surfaces look beyond the local model.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Look {
    /// The local model alone.
    Matte,
    /// The floor and the ball reflect (POV-Ray's `reflection`, penumbra's kr).
    Mirrors,
    /// The ball lets 0.7 of the light through, with this ior (POV-Ray's `transmit`, penumbra's
    /// kt), its shadow tinted by it.
    Glass(f64),
    /// The ball is coloured glass (ior 1): POV-Ray's `filter` 0.7, what passes through it and
    /// its shadow tinted by its colour (penumbra's kt = 0.7·C).
    Tinted,
    /// The ball glows (POV-Ray's `emission`, penumbra's ke) and lets half the light through
    /// (ior 1): the lecture's globe, which emits some and passes the rest.
    Globe,
    /// Glass of ior 1.5 that reflects and lets through by the Fresnel term: the ball's
    /// reflection 1 times the reflectance, its 0.7 through times what is not reflected.
    Fresnel,
    /// The floor's colour is a texture map (POV-Ray's `image_map` with `interpolate 2`, an MTL
    /// material's `map_Ka` and `map_Kd` read bilinearly), twice across each way.
    Textured,
    /// The ball is shaded smooth, from normals given at its vertices (POV-Ray's
    /// `normal_vectors`, the OBJ's `vn`), the true sphere's, with a Blinn-Phong highlight.
    Smooth,
    /// The point light is a square of n × n samples along [`EDGES`] (POV-Ray's `area_light`
    /// without `jitter` or `adaptive`, penumbra's rect with `grid`): soft shadows; lit from
    /// each sample if `each` (POV-Ray's `area_illumination on`, penumbra's `"mean"`), else
    /// from the centre.
    Soft { n: u32, each: bool },
    /// The spotlight's edge softened from this inner angle out to its cone's (POV-Ray's
    /// `radius` below its `falloff`, penumbra's `"smoothstep"` falloff).
    SoftSpot(f64),
}

/// The scene's surfaces: a grey floor, a red box (a Blinn-Phong highlight) and a blue ball (a
/// Phong one), as `look` has them.
fn surfaces(look: Look) -> Vec<(Mesh, Finish)> {
    let finish = |pigment, ambient, diffuse, phong, size, reflection: f64| Finish {
        pigment,
        ambient,
        diffuse,
        phong,
        size,
        reflection: if look == Look::Mirrors {
            reflection
        } else {
            0.0
        },
        transmit: 0.0,
        ior: 1.0,
        mapped: false,
        blinn: false,
        fresnel: false,
        emission: 0.0,
        filter: false,
    };
    let mut ball = finish([0.2, 0.5, 0.9], 0.1, 0.6, 0.5, 80.0, 0.25);
    ball.blinn = look == Look::Smooth;
    if let Look::Glass(ior) = look {
        (ball.transmit, ball.ior) = (0.7, ior);
    }
    if look == Look::Tinted {
        (ball.transmit, ball.filter) = (0.7, true);
    }
    if look == Look::Globe {
        (ball.transmit, ball.emission) = (0.5, 0.6);
    }
    if look == Look::Fresnel {
        (ball.transmit, ball.ior, ball.reflection, ball.fresnel) = (0.7, 1.5, 1.0, true);
    }
    let mut ground = finish([0.8, 0.8, 0.8], 0.1, 0.6, 0.0, 40.0, 0.35);
    ground.mapped = look == Look::Textured;
    let ball_mesh = primitives::uv_sphere(0.55, 3);
    vec![
        (
            placed(primitives::quad(4.0, 4.0), [0.0; 3], Some(2.0), false),
            ground,
        ),
        (
            placed(
                primitives::cuboid(Vec3::new(0.8, 0.9, 0.8)),
                [-0.8, 0.45, -0.2],
                None,
                false,
            ),
            Finish {
                blinn: true,
                ..finish([0.9, 0.3, 0.2], 0.1, 0.7, 0.4, 30.0, 0.0)
            },
        ),
        (
            placed(ball_mesh, [0.7, 0.55, 0.3], None, look == Look::Smooth),
            ball,
        ),
    ]
}

/// Whether POV-Ray is on the path (CI installs it).
fn povray_found() -> bool {
    let found = Command::new("povray").arg("--version").output().is_ok();
    assert!(
        found || std::env::var_os("CI").is_none(),
        "CI installs povray"
    );
    found
}

/// The two pictures of the scene, penumbra's and POV-Ray's, as 8-bit RGB, with `depth` bounces
/// (POV-Ray counts the camera ray as its first trace level).
fn both(shadows: bool, look: Look, depth: u32) -> (image::RgbImage, image::RgbImage) {
    let dir = tempfile::tempdir().unwrap();
    texture(dir.path());
    let (p, t) = scenes(dir.path(), look, shadows, depth);
    let (pov_file, toml) = (dir.path().join("s.pov"), dir.path().join("s.toml"));
    std::fs::write(&pov_file, p).unwrap();
    std::fs::write(&toml, t).unwrap();
    let ours = dir.path().join("penumbra.png");
    let mut args = vec![
        "render",
        toml.to_str().unwrap(),
        "-q",
        "-o",
        ours.to_str().unwrap(),
    ];
    if !shadows {
        args.push("--no-shadows");
    }
    let o = penumbra(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = Command::new("povray")
        .current_dir(dir.path())
        .args([
            &format!("+W{WIDTH}"),
            &format!("+H{HEIGHT}"),
            "-A",
            "-D",
            "+FN",
            "+WT1",
            "+Opov.png",
            "+Is.pov",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |f: &str| image::open(dir.path().join(f)).unwrap().to_rgb8();
    (read("penumbra.png"), read("pov.png"))
}

/// The pixels whose channels differ by more than one level, the largest difference, and the
/// pixels lit above the ambient (by some light) in POV-Ray's picture.
fn differences(a: &image::RgbImage, b: &image::RgbImage) -> (usize, u8, usize) {
    assert_eq!(a.dimensions(), b.dimensions());
    let (mut off, mut largest, mut bright) = (0, 0, 0);
    for (x, y) in a.pixels().zip(b.pixels()) {
        let d = (0..3).map(|c| x[c].abs_diff(y[c])).max().unwrap();
        off += usize::from(d > 1);
        largest = largest.max(d);
        bright += usize::from(y.0.iter().any(|&c| c > 120));
    }
    (off, largest, bright)
}

#[test]
fn penumbra_paints_povrays_picture_of_the_same_scene() {
    if !povray_found() {
        eprintln!("povray not found: skipped");
        return;
    }
    let pixels = (WIDTH * HEIGHT) as usize;
    let mut matte = None;
    // Glass of ior 1.5 is compared at one bounce: past it, rays entering the ball's
    // upper rim are totally reflected inside, and there the two part on purpose. penumbra sends
    // the transmitted share kt along the mirror direction (the rule: what would have
    // passed is reflected), POV-Ray the whole light (its `transmit` filters only light that
    // passes), so its rim is brighter: with only the ball's ambient at two bounces, its 8-bit
    // pixels came out 2.40 and 2.20 times one hit's ambient, the rules' 1 + 0.7·(1 + 1) and
    // 1 + 0.7 + 0.7² = 2.19, on about 0.3 % of the pixels. At ior 1 (no bending, no total reflection) every depth agrees.
    let cases = [
        (true, Look::Matte, 5),
        (false, Look::Matte, 5),
        (true, Look::Mirrors, 5),
        (true, Look::Glass(1.0), 5),
        (true, Look::Glass(1.5), 1),
        (true, Look::Fresnel, 5),
        (true, Look::Globe, 5),
        (true, Look::Tinted, 5),
        (true, Look::Textured, 5),
        (true, Look::Smooth, 5),
        (true, Look::Soft { n: 2, each: false }, 5),
        (true, Look::Soft { n: 5, each: false }, 5),
        (true, Look::Soft { n: 5, each: true }, 5),
        (true, Look::SoftSpot(12.0), 5),
    ];
    for (shadows, look, depth) in cases {
        let (ours, theirs) = both(shadows, look, depth);
        if look == Look::Matte && shadows {
            matte = Some(ours.clone());
        } else if shadows {
            // Each look shows: pixels change where the surfaces reflect, let through (and under
            // the glass ball, whose shadow lightens), carry the map, turn smooth or soften.
            let changed = differences(&ours, matte.as_ref().unwrap()).0;
            assert!(
                changed > pixels / 50,
                "{changed} pixels changed by {look:?}"
            );
        }
        let (off, largest, bright) = differences(&ours, &theirs);
        eprintln!(
            "shadows {shadows}, {look:?}, depth {depth}: {off} of {pixels} pixels off by more \
             than 1, largest {largest}"
        );
        // Something is lit: the picture is not a black or ambient frame.
        assert!(bright > pixels / 4, "{bright} bright pixels");
        // Without shadows, no pixel may differ by more than a rounding; with them, only the
        // few where the two shadow tests part on a grazing edge (one such pixel here).
        let allowed = if shadows { pixels / 1000 } else { 0 };
        assert!(off <= allowed, "{off} pixels differ (largest {largest})");
    }
}
