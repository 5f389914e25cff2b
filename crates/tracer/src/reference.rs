//! The render loop's oracle (tests only): every sample of every pixel traced on its own, one
//! camera ray and one shadow ray at a time, summed in the same order as the packet renderer.
//! The tiled packet render must give the same film, bit for bit.

use crate::film::{Film, Layers, Parts, luminance};
use crate::parts::Part;
use crate::render::shadow_reach;
use crate::sampler::{light_sample, sample_offset};
use crate::scene::{Scene, SceneLight};
use geometry::offset_ray_origin;
use glam::Vec3;
use lighting::{Illumination, Incident, LightTerms, Shaded, SurfacePoint, light_terms};

/// Renders `scene` pixel by pixel, sample by sample, with shadows.
pub(crate) fn render_one_ray_at_a_time(scene: &Scene) -> Film {
    let s = &scene.settings;
    let mut film = Film::new(s.width, s.height, Layers::All);
    let lights = scene.lights.len();
    let pixels = s.width as usize * s.height as usize;
    film.visibility = vec![vec![0.0; pixels]; lights];
    film.blocked = vec![vec![0.0; pixels]; lights];
    let inv = 1.0 / s.spp as f32;
    for i in 0..pixels {
        let (x, y) = (i as u32 % s.width, i as u32 / s.width);
        // The pixel's sums over its samples, one per part.
        let mut sum: Parts = [Vec3::ZERO; Part::COUNT];
        let mut add = |part: Part, v: Vec3| sum[part.index()] += v;
        for sample in 0..s.spp {
            let (dx, dy) = sample_offset(x, y, sample, s.spp, s.seed);
            let ray = scene
                .camera
                .ray(x as f32 + dx, y as f32 + dy, s.width, s.height);
            let Some(hit) = scene.bvh.closest_hit(&ray, 0.0, f32::INFINITY) else {
                add(Part::Emission, s.background);
                film.visibility.iter_mut().for_each(|v| v[i] += 1.0);
                continue;
            };
            let material = &scene.materials[hit.material as usize];
            let surface = SurfacePoint {
                position: hit.position,
                normal: hit.shading_normal,
                view: -ray.direction,
            };
            add(
                Part::Ambient,
                lighting::ambient_term(material, scene.ambient),
            );
            add(Part::Emission, material.ke);
            let mut shaded = Shaded::default();
            for (l, sl) in scene.lights.iter().enumerate() {
                let at = Point {
                    hit: &hit,
                    surface: &surface,
                    material,
                    pixel: i as u32,
                    sample,
                };
                let parts = light_parts(scene, l, sl, &at);
                shaded.diffuse += parts.shadowed.diffuse;
                shaded.specular += parts.shadowed.specular;
                shaded.unshadowed_diffuse += parts.unshadowed.diffuse;
                shaded.unshadowed_specular += parts.unshadowed.specular;
                film.visibility[l][i] += parts.fraction;
                if parts.fraction < 1.0 {
                    let d = parts.unshadowed.diffuse - parts.shadowed.diffuse;
                    let s = parts.unshadowed.specular - parts.shadowed.specular;
                    film.blocked[l][i] += luminance(d + s);
                }
            }
            add(Part::Diffuse, shaded.diffuse);
            add(Part::Specular, shaded.specular);
            add(Part::UnshadowedDiffuse, shaded.unshadowed_diffuse);
            add(Part::UnshadowedSpecular, shaded.unshadowed_specular);
        }
        film.set(i, &sum.map(|p| p * inv));
        for l in 0..lights {
            film.visibility[l][i] *= inv;
            film.blocked[l][i] *= inv;
        }
    }
    film
}

/// A camera sample's hit, as the lights see it.
struct Point<'a> {
    hit: &'a geometry::Hit,
    surface: &'a SurfacePoint,
    material: &'a lighting::Material,
    pixel: u32,
    sample: u32,
}

/// One light's part of a sample: its unshadowed and shadowed terms, and the fraction of its
/// samples that reached the point.
struct LightParts {
    unshadowed: LightTerms,
    shadowed: LightTerms,
    fraction: f32,
}

/// The light's terms from `from` and whether its shadow ray towards `from` is blocked (cast
/// only where the light adds something).
fn sample_from(
    scene: &Scene,
    sl: &SceneLight,
    at: &Point,
    from: Vec3,
) -> Option<(LightTerms, bool)> {
    let light = sl.light.prepare();
    let i = light.incidence_from::<f32>(&from.to_array(), &at.hit.position.to_array());
    if !i.arrives {
        return None;
    }
    let incident = Incident {
        l: Vec3::from_array(i.l),
        distance: i.distance,
        intensity: Vec3::from_array(i.intensity),
    };
    Some(terms_and_shadow(scene, sl, at, &incident))
}

/// The terms of `incident` and whether its shadow ray is blocked.
fn terms_and_shadow(
    scene: &Scene,
    sl: &SceneLight,
    at: &Point,
    incident: &Incident,
) -> (LightTerms, bool) {
    let t = light_terms(at.surface, at.material, incident);
    let mut blocked = false;
    if sl.shadows && (t.diffuse + t.specular).max_element() > 0.0 {
        let o = offset_ray_origin(at.hit.position, at.hit.geometric_normal, incident.l);
        blocked = scene
            .bvh
            .occluded(o, incident.l, shadow_reach(incident.distance));
    }
    (t, blocked)
}

/// Light `l`'s part of the sample, one sample point at a time (`crate::shadow_stage`'s rules).
fn light_parts(scene: &Scene, l: usize, sl: &SceneLight, at: &Point) -> LightParts {
    let none = LightTerms::default();
    let (area, position) = match (&sl.light.area, sl.light.position()) {
        (Some(area), Some(position)) => (area, position),
        _ => {
            let Some(incident) = sl.light.illuminate(at.hit.position) else {
                return LightParts {
                    unshadowed: none,
                    shadowed: none,
                    fraction: 1.0,
                };
            };
            let (t, blocked) = terms_and_shadow(scene, sl, at, &incident);
            let v = if blocked { 0.0 } else { 1.0 };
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
    let point = |i: u32| {
        let u = light_sample(scene.settings.seed, at.pixel, l as u32, at.sample * n + i);
        area.point(position, at.hit.position, u)
    };
    let fraction = |c: u32| {
        if n == 1 {
            c as f32
        } else {
            c as f32 / n as f32
        }
    };
    match area.illumination {
        Illumination::Centre => {
            let centre = area.centre(position);
            let Some((t, _)) = sample_from(scene, sl, at, centre) else {
                return LightParts {
                    unshadowed: none,
                    shadowed: none,
                    fraction: 1.0,
                };
            };
            let cast = sl.shadows && (t.diffuse + t.specular).max_element() > 0.0;
            let clear = (0..n)
                .filter(|&i| {
                    !cast || {
                        let q = point(i).to_array();
                        let p = at.hit.position.to_array();
                        let d = sl.light.prepare().incidence_from::<f32>(&q, &p);
                        let l = Vec3::from_array(d.l);
                        let o = offset_ray_origin(at.hit.position, at.hit.geometric_normal, l);
                        !scene.bvh.occluded(o, l, shadow_reach(d.distance))
                    }
                })
                .count() as u32;
            let f = fraction(clear);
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
            let (mut lit, mut clear, mut reached) = (none, none, 0);
            for i in 0..n {
                match sample_from(scene, sl, at, point(i)) {
                    None => reached += 1,
                    Some((t, blocked)) => {
                        lit.diffuse += t.diffuse;
                        lit.specular += t.specular;
                        if !blocked {
                            clear.diffuse += t.diffuse;
                            clear.specular += t.specular;
                            reached += 1;
                        }
                    }
                }
            }
            let inv = 1.0 / n as f32;
            let mean = |t: LightTerms| LightTerms {
                diffuse: t.diffuse * inv,
                specular: t.specular * inv,
            };
            LightParts {
                unshadowed: mean(lit),
                shadowed: mean(clear),
                fraction: fraction(reached),
            }
        }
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

    #[test]
    fn packet_tiles_render_the_same_bits_as_one_ray_at_a_time() {
        for scene in [
            scene("cornell-box.toml", 61, 47, 2),
            scene("spotlights.toml", 50, 38, 3),
            scene("colours.toml", 33, 30, 1),
            scene("sun.toml", 45, 29, 2),
            scene("attenuation.toml", 37, 26, 1),
            scene("soft-shadows.toml", 41, 23, 2),
        ] {
            let options = RenderOptions {
                settings: &scene.settings,
                threads: 2,
                shadows: true,
                layers: Layers::All,
                progress: None,
            };
            let (film, _) = render(&scene, &options).expect("render");
            let reference = render_one_ray_at_a_time(&scene);
            assert_eq!(film, reference);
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
