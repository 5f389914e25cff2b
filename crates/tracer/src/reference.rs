//! The render loop's oracle (tests only): every sample of every pixel traced on its own, one
//! camera ray and one shadow ray at a time, summed in the same order as the packet renderer.
//! The tiled packet render must give the same film, bit for bit.

use crate::film::{Film, Layers, Parts, luminance};
use crate::parts::Part;
use crate::render::shadow_reach;
use crate::sampler::sample_offset;
use crate::scene::Scene;
use geometry::offset_ray_origin;
use glam::Vec3;
use lighting::{Shaded, SurfacePoint, light_terms};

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
                let mut v = 1.0;
                if let Some(incident) = sl.light.illuminate(hit.position) {
                    let terms = light_terms(&surface, material, &incident);
                    if sl.shadows && (terms.diffuse + terms.specular).max_element() > 0.0 {
                        let o = offset_ray_origin(hit.position, hit.geometric_normal, incident.l);
                        if scene
                            .bvh
                            .occluded(o, incident.l, shadow_reach(incident.distance))
                        {
                            v = 0.0;
                            film.blocked[l][i] += luminance(terms.diffuse + terms.specular);
                        }
                    }
                    shaded.add_light(&terms, v);
                }
                film.visibility[l][i] += v;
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
