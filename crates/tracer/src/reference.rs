//! The render loop's oracle (tests only): every sample of every pixel traced on its own, one
//! camera ray, one shadow ray and one mirror or refracted ray at a time (recursively, the
//! mirror ray first), summed in the same order as the packet renderer. The tiled packet render
//! must give the same film, bit for bit.

use crate::bounce_stage::BRANCH_BUDGET;
use crate::film::{Film, Layers, Parts, luminance};
use crate::parts::Part;
use crate::render::shadow_reach;
use crate::sampler::{light_sample, sample_offset};
use crate::scene::{Scene, SceneLight};
use crate::shadow_stage::{Crossings, shadows_pass_through, visibility};
use crate::texture_stage::{TextureHit, has_cutouts, in_hole, texture_hit};
use geometry::{Ray, offset_ray_origin};
use glam::Vec3;
use lighting::{Illumination, Incident, LightTerms, SurfacePoint, light_terms, split_one};

/// Renders `scene` pixel by pixel, sample by sample, with shadows.
pub(crate) fn render_one_ray_at_a_time(scene: &Scene) -> Film {
    let s = &scene.settings;
    let mut film = Film::new(s.width, s.height, Layers::All);
    let lights = scene.lights.len();
    let pixels = s.width as usize * s.height as usize;
    film.visibility = vec![vec![0.0; pixels]; lights];
    film.blocked = vec![vec![0.0; pixels]; lights];
    let inv = 1.0 / s.spp as f32;
    let see_through = shadows_pass_through(scene, s);
    for i in 0..pixels {
        let (x, y) = (i as u32 % s.width, i as u32 / s.width);
        // The pixel's sums over its samples, one per part.
        let mut sum: Parts = [Vec3::ZERO; Part::COUNT];
        for sample in 0..s.spp {
            let (dx, dy) = sample_offset(x, y, sample, s.spp, s.seed);
            let ray = scene
                .camera
                .ray(x as f32 + dx, y as f32 + dy, s.width, s.height);
            let path = Path {
                pixel: i as u32,
                sample,
                weight: Vec3::ONE,
                depth: 0,
                branch: None,
                see_through,
                cone: 0.0,
            };
            let mut layers = Some((&mut film.visibility, &mut film.blocked));
            trace(scene, &ray, &path, &mut sum, &mut layers, &mut 0);
        }
        film.set(i, &sum.map(|p| p * inv));
        for l in 0..lights {
            film.visibility[l][i] *= inv;
            film.blocked[l][i] *= inv;
        }
    }
    film
}

/// Where a ray stands on its way from the camera.
#[derive(Clone, Copy)]
struct Path {
    /// The image pixel and camera sample it belongs to.
    pixel: u32,
    sample: u32,
    /// The share of its light that reaches the pixel.
    weight: Vec3,
    /// Bounces from the camera.
    depth: u32,
    /// None for a camera ray; else whether its branch began with a mirror bounce.
    branch: Option<bool>,
    /// Whether shadow rays may pass through surfaces (the frame's, as the renderer's).
    see_through: bool,
    /// The ray cone's width where the ray begins.
    cone: f32,
}

/// The per-light layers a camera ray writes: visibility and blocked luminance.
type LightLayers<'a> = Option<(&'a mut Vec<Vec<f32>>, &'a mut Vec<Vec<f32>>)>;

/// One ray: its hit's local parts into `sum` (its own parts for a camera ray, its branch's
/// for a secondary one), then its mirror ray and its refracted ray, each traced the same way.
fn trace(
    scene: &Scene,
    ray: &Ray,
    path: &Path,
    sum: &mut Parts,
    layers: &mut LightLayers,
    followed: &mut u32,
) {
    let i = path.pixel as usize;
    let mut local: Parts = [Vec3::ZERO; Part::COUNT];
    let mut add = |part: Part, v: Vec3| local[part.index()] += v;
    let w = path.weight;
    let mode = scene.settings.textures;
    let mut hit = if has_cutouts(scene, mode) {
        let keep = |c: &geometry::Candidate| !in_hole(scene, mode, c);
        scene
            .bvh
            .closest_hit_filtered(ray, 0.0, f32::INFINITY, keep)
    } else {
        scene.bvh.closest_hit(ray, 0.0, f32::INFINITY)
    };
    let spread = scene.camera.pixel_spread(scene.settings.height);
    let cone = hit.as_ref().map_or(0.0, |h| path.cone + spread * h.t);
    let mut textured_material = None;
    if let Some(h) = &mut hit {
        let at = TextureHit {
            material: h.material,
            triangle: h.triangle,
            barycentrics: h.barycentrics,
            cone_width: cone,
            direction: ray.direction,
            geometric: h.geometric_normal,
            shading: h.shading_normal,
        };
        if let Some(t) = texture_hit(scene, mode, &at) {
            let mut m = scene.materials[h.material as usize].clone();
            (m.ka, m.kd, m.ks, m.ke, m.ns) = (t.ka, t.kd, t.ks, t.ke, t.ns);
            h.shading_normal = t.normal;
            textured_material = Some(m);
        }
    }
    if let Some(hit) = &hit {
        let material = textured_material
            .as_ref()
            .unwrap_or(&scene.materials[hit.material as usize]);
        let surface = SurfacePoint {
            position: hit.position,
            normal: hit.shading_normal,
            view: -ray.direction,
        };
        add(
            Part::Ambient,
            lighting::ambient_term(material, scene.ambient) * w,
        );
        add(Part::Emission, material.ke * w);
        let mut shaded = [Vec3::ZERO; 4];
        for (l, sl) in scene.lights.iter().enumerate() {
            let at = Point {
                hit,
                surface: &surface,
                material,
                path,
            };
            let parts = light_parts(scene, l, sl, &at);
            shaded[0] += parts.shadowed.diffuse;
            shaded[1] += parts.shadowed.specular;
            shaded[2] += parts.unshadowed.diffuse;
            shaded[3] += parts.unshadowed.specular;
            if let Some((vis, blocked)) = layers {
                let f = visibility(parts.fraction);
                vis[l][i] += f;
                if f < 1.0 {
                    let d = parts.unshadowed.diffuse - parts.shadowed.diffuse;
                    let s = parts.unshadowed.specular - parts.shadowed.specular;
                    blocked[l][i] += luminance(d + s);
                }
            }
        }
        add(Part::Diffuse, shaded[0]);
        add(Part::Specular, shaded[1]);
        add(Part::UnshadowedDiffuse, shaded[2]);
        add(Part::UnshadowedSpecular, shaded[3]);
    } else {
        add(Part::Emission, scene.settings.background * w);
        if let Some((vis, _)) = layers {
            vis.iter_mut().for_each(|v| v[i] += 1.0);
        }
    }
    match path.branch {
        None => (0..Part::COUNT).for_each(|p| sum[p] += local[p]),
        Some(mirror) => {
            let (shadowed, unshadowed) = if mirror {
                (Part::Reflection, Part::UnshadowedReflection)
            } else {
                (Part::Transmission, Part::UnshadowedTransmission)
            };
            for (part, list) in [shadowed, unshadowed].iter().zip(&Part::LOCAL) {
                let [a, e, d, s] = list.map(|p| local[p.index()]);
                sum[part.index()] += a + e + d + s;
            }
        }
    }
    let Some(hit) = hit else { return };
    let m = &scene.materials[hit.material as usize];
    if m.kr == Vec3::ZERO && m.kt == Vec3::ZERO {
        return;
    }
    let entering = ray.direction.dot(hit.geometric_normal) < 0.0;
    let (r, kr, t, kt) = split_one(ray.direction, hit.shading_normal, entering, m);
    let s = &scene.settings;
    // The rules, mirror ray first; then each ray followed, mirror ray first.
    let mut next = Vec::new();
    for (mirror, dir, share) in [(true, Some(r), kr), (false, t, kt)] {
        let Some(dir) = dir else { continue };
        let weight = w * share;
        if share.max_element() <= 0.0 || weight.max_element() < s.bailout {
            continue;
        }
        if path.depth + 1 > s.max_depth || *followed >= BRANCH_BUDGET {
            continue;
        }
        *followed += 1;
        let origin = offset_ray_origin(hit.position, hit.geometric_normal, dir);
        let p = Path {
            weight,
            depth: path.depth + 1,
            branch: Some(path.branch.unwrap_or(mirror)),
            cone,
            ..*path
        };
        next.push((Ray::new(origin, dir), p));
    }
    let mut no_layers = None;
    for (ray, p) in &next {
        trace(scene, ray, p, sum, &mut no_layers, followed);
    }
}

/// A ray's hit, as the lights see it.
struct Point<'a> {
    hit: &'a geometry::Hit,
    surface: &'a SurfacePoint,
    material: &'a lighting::Material,
    path: &'a Path,
}

/// One light's part of a sample: its unshadowed and shadowed terms, and the fraction of its
/// samples' light that reached the point, per channel.
struct LightParts {
    unshadowed: LightTerms,
    shadowed: LightTerms,
    fraction: Vec3,
}

/// The light's terms from `from` and the transmittance of its shadow ray towards `from` (cast
/// only where the light adds something).
fn sample_from(
    scene: &Scene,
    sl: &SceneLight,
    at: &Point,
    from: Vec3,
) -> Option<(LightTerms, Vec3)> {
    Some(terms_and_shadow(
        scene,
        sl,
        at,
        &incident_from(sl, at, from)?,
    ))
}

/// The light as it arrives at `at` from `from`, if it does.
fn incident_from(sl: &SceneLight, at: &Point, from: Vec3) -> Option<Incident> {
    let light = sl.light.prepare();
    let i = light.incidence_from::<f32>(&from.to_array(), &at.hit.position.to_array());
    i.arrives.then(|| Incident {
        l: Vec3::from_array(i.l),
        distance: i.distance,
        intensity: Vec3::from_array(i.intensity),
    })
}

/// The transmittance of the shadow ray from `at` along `l` for `distance`: 0 where an opaque
/// surface blocks it, the product of the kt it passes through otherwise.
fn shadow(scene: &Scene, at: &Point, l: Vec3, distance: f32) -> Vec3 {
    let o = offset_ray_origin(at.hit.position, at.hit.geometric_normal, l);
    let reach = shadow_reach(distance);
    let mode = scene.settings.textures;
    if !at.path.see_through {
        let blocked = if has_cutouts(scene, mode) {
            scene
                .bvh
                .occluded_filtered(o, l, reach, |c| !in_hole(scene, mode, c))
        } else {
            scene.bvh.occluded(o, l, reach)
        };
        return if blocked { Vec3::ZERO } else { Vec3::ONE };
    }
    let mut crossed = Crossings::NONE;
    let blocked = scene.bvh.occluded_filtered(o, l, reach, |c| {
        !in_hole(scene, mode, c) && crossed.blocks(c, &scene.materials)
    });
    if blocked {
        Vec3::ZERO
    } else {
        crossed.transmittance(&scene.materials)
    }
}

/// The light's terms at `at` for `incident`, times the path's weight.
fn weighted_terms(at: &Point, incident: &Incident) -> LightTerms {
    let t = light_terms(at.surface, at.material, incident);
    let w = at.path.weight;
    LightTerms {
        diffuse: t.diffuse * w,
        specular: t.specular * w,
    }
}

/// The terms of `incident` (weighted by the path) and its shadow ray's transmittance.
fn terms_and_shadow(
    scene: &Scene,
    sl: &SceneLight,
    at: &Point,
    incident: &Incident,
) -> (LightTerms, Vec3) {
    let t = weighted_terms(at, incident);
    let mut through = Vec3::ONE;
    if sl.shadows && (t.diffuse + t.specular).max_element() > 0.0 {
        through = shadow(scene, at, incident.l, incident.distance);
    }
    (t, through)
}

/// Light `l`'s part of the sample, one sample point at a time (`crate::shadow_stage`'s rules).
fn light_parts(scene: &Scene, l: usize, sl: &SceneLight, at: &Point) -> LightParts {
    let none = LightTerms::default();
    let nothing = LightParts {
        unshadowed: none,
        shadowed: none,
        fraction: Vec3::ONE,
    };
    let (area, position) = match (&sl.light.area, sl.light.position()) {
        (Some(area), Some(position)) => (area, position),
        _ => {
            let Some(incident) = sl.light.illuminate(at.hit.position) else {
                return nothing;
            };
            let (t, v) = terms_and_shadow(scene, sl, at, &incident);
            let shadowed = LightTerms {
                diffuse: t.diffuse * v,
                specular: t.specular * v,
            };
            return LightParts {
                unshadowed: t,
                shadowed,
                fraction: v,
            };
        }
    };
    let n = area.samples;
    let (pixel, sample) = (at.path.pixel, at.path.sample);
    let point = |i: u32| {
        let u = match area.grid {
            Some(grid) => lighting::Area::grid_point(grid, i),
            None => light_sample(scene.settings.seed, pixel, l as u32, sample * n + i),
        };
        area.point(position, at.hit.position, u)
    };
    // Sample i's weight relative to the mean: a grid point's, else 1.
    let weight = |i: u32| area.grid.map_or(1.0, |g| lighting::Area::grid_weight(g, i));
    let fraction = |c: Vec3| if n == 1 { c } else { c / n as f32 };
    match area.illumination {
        Illumination::Centre => {
            let centre = area.centre(position);
            let Some((t, _)) = sample_from(scene, sl, at, centre) else {
                return nothing;
            };
            let cast = sl.shadows && (t.diffuse + t.specular).max_element() > 0.0;
            let mut reached = Vec3::ZERO;
            for i in 0..n {
                let through = if cast {
                    let q = point(i).to_array();
                    let p = at.hit.position.to_array();
                    let d = sl.light.prepare().incidence_from::<f32>(&q, &p);
                    shadow(scene, at, Vec3::from_array(d.l), d.distance)
                } else {
                    Vec3::ONE
                };
                reached += through * weight(i);
            }
            let f = fraction(reached);
            let shadowed = LightTerms {
                diffuse: t.diffuse * f,
                specular: t.specular * f,
            };
            LightParts {
                unshadowed: t,
                shadowed,
                fraction: f,
            }
        }
        Illumination::Shape => {
            let (mut lit, mut clear, mut reached) = (none, none, Vec3::ZERO);
            for i in 0..n {
                let w = weight(i);
                match sample_from(scene, sl, at, point(i)) {
                    None => reached += Vec3::ONE * w,
                    Some((t, through)) => {
                        let (d, s) = (t.diffuse * w, t.specular * w);
                        lit.diffuse += d;
                        lit.specular += s;
                        clear.diffuse += d * through;
                        clear.specular += s * through;
                        reached += through * w;
                    }
                }
            }
            LightParts {
                unshadowed: mean_of(lit, n),
                shadowed: mean_of(clear, n),
                fraction: fraction(reached),
            }
        }
        Illumination::Mean => {
            // The mean of every sample's terms, scaled by the fraction of samples seen.
            let mut sum = none;
            let incident: Vec<Option<Incident>> =
                (0..n).map(|i| incident_from(sl, at, point(i))).collect();
            for i in incident.iter().flatten() {
                let t = weighted_terms(at, i);
                sum.diffuse += t.diffuse;
                sum.specular += t.specular;
            }
            let mean = mean_of(sum, n);
            let cast = sl.shadows && (mean.diffuse + mean.specular).max_element() > 0.0;
            let mut reached = Vec3::ZERO;
            for (i, inc) in (0..n).zip(&incident) {
                let through = match inc {
                    Some(inc) if cast => shadow(scene, at, inc.l, inc.distance),
                    _ => Vec3::ONE,
                };
                reached += through * weight(i);
            }
            let f = fraction(reached);
            LightParts {
                unshadowed: mean,
                shadowed: LightTerms {
                    diffuse: mean.diffuse * f,
                    specular: mean.specular * f,
                },
                fraction: f,
            }
        }
    }
}

/// The mean of `n` samples' summed terms: the sum times 1/n.
fn mean_of(t: LightTerms, n: u32) -> LightTerms {
    let inv = 1.0 / n as f32;
    LightTerms {
        diffuse: t.diffuse * inv,
        specular: t.specular * inv,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{RenderOptions, render};
    use geometry::BuildPreset;
    use std::path::Path;

    fn scene(name: &str, width: u32, height: u32, spp: u32) -> Scene {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut scene = Scene::from_text(&text, &path, BuildPreset::Medium).expect("scene");
        // Sizes that are not multiples of the 4×4 tile, so partial tiles are covered too.
        (
            scene.settings.width,
            scene.settings.height,
            scene.settings.spp,
        ) = (width, height, spp);
        scene
    }

    /// Every bounce followed that the budget allows: no bailout, the deepest recursion.
    fn deepest(mut scene: Scene) -> Scene {
        (scene.settings.max_depth, scene.settings.bailout) = (64, 0.0);
        scene
    }

    /// Every rect light sampled on an n1 × n2 grid instead of its scrambled samples (weighted
    /// unless both are powers of two), its terms from `illumination`.
    fn gridded(mut scene: Scene, [n1, n2]: [u32; 2], illumination: Illumination) -> Scene {
        for sl in &mut scene.lights {
            if let Some(area) = sl.light.area.as_mut()
                && matches!(area.shape, lighting::Shape::Rect { .. })
            {
                (area.grid, area.samples) = (Some([n1, n2]), n1 * n2);
                area.illumination = illumination;
            }
        }
        scene
    }

    /// A background that is not black, so that rays leaving the scene add to the parts
    /// (camera rays to the emission, mirror and glass rays to the reflection and transmission).
    fn sky(mut scene: Scene) -> Scene {
        scene.settings.background = Vec3::new(0.3, 0.5, 0.7);
        scene
    }

    /// No bounce followed: every surface blocks shadows, glass too.
    fn local_only(mut scene: Scene) -> Scene {
        scene.settings.max_depth = 0;
        scene
    }

    #[test]
    fn packet_tiles_render_the_same_bits_as_one_ray_at_a_time() {
        for scene in [
            scene("cornell-box.toml", 61, 47, 2),
            scene("spotlights.toml", 50, 38, 3),
            scene("colours.toml", 33, 30, 1),
            scene("sun.toml", 45, 29, 2),
            scene("attenuation.toml", 37, 26, 1),
            scene("soft-shadows.toml", 41, 23, 2),
            scene("cornell-sphere.toml", 38, 35, 2),
            scene("globe.toml", 43, 31, 2),
            scene("textures.toml", 47, 29, 2),
            scene("spot.toml", 29, 23, 1),
            scene("sibenik.toml", 31, 23, 1),
            deepest(scene("cornell-sphere.toml", 13, 11, 1)),
            sky(scene("cornell-sphere.toml", 29, 27, 1)),
            sky(scene("spotlights.toml", 21, 17, 2)),
            local_only(scene("globe.toml", 17, 13, 1)),
            gridded(
                scene("cornell-box.toml", 23, 19, 2),
                [3, 2],
                Illumination::Centre,
            ),
            gridded(
                scene("cornell-box.toml", 17, 13, 1),
                [5, 3],
                Illumination::Shape,
            ),
            gridded(
                scene("cornell-box.toml", 19, 11, 1),
                [3, 3],
                Illumination::Mean,
            ),
        ] {
            let options = RenderOptions {
                settings: &scene.settings,
                threads: 2,
                shadows: true,
                layers: Layers::All,
                progress: None,
            };
            let (film, stats) = render(&scene, &options).expect("render");
            let reference = render_one_ray_at_a_time(&scene);
            assert_eq!(film, reference);
            // The scenes with mirrors and glass show both through the recursion.
            if stats.rays.secondary() > 0 {
                for part in [Part::Reflection, Part::Transmission] {
                    let seen = film.part(part).iter().any(|v| v.max_element() > 0.0);
                    assert!(seen, "{part:?} in {}", scene.path.display());
                }
                assert!(stats.rays.refracted > 0 && stats.rays.reflected > 0);
            }
            assert!(
                film.blocked.iter().flatten().any(|&b| b > 0.0),
                "some shadow"
            );
            // The picture alone is the same bits, and nothing else is kept.
            let image_only = RenderOptions {
                layers: Layers::Image,
                ..options
            };
            let (picture, _) = render(&scene, &image_only).expect("render");
            assert_eq!(picture.image, reference.image);
            assert!(picture.parts.iter().all(|layer| layer.is_empty()));
            assert!(picture.visibility.is_empty() && picture.blocked.is_empty());
        }
    }
}
