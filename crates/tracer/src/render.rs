//! The render loop. For each pixel and each of its samples (a stratified jittered grid), a camera
//! ray finds the closest surface; at the hit, for each light, `illuminate` gives the incident
//! light and, where the light would add anything, a shadow ray from an offset origin decides
//! its visibility: towards a local light, stopping short of it, or against an infinite light's
//! direction, unbounded. The lighting crate turns that into the parts the film keeps.
//!
//! Tiles of 16 × 16 pixels are rendered in parallel with rayon; each tile has its own buffers and
//! counters, merged in tile order afterwards, so the result is the same bits for any number of
//! threads and any schedule.

use crate::error::TracerError;
use crate::film::{Film, PixelSum, luminance};
use crate::sampler::sample_offset;
use crate::scene::{Scene, Settings};
use crate::stats::{RayCounts, RenderStats};
use geometry::{Ray, offset_ray_origin};
use lighting::{Shaded, SurfacePoint, light_terms};
use rayon::prelude::*;
use std::time::Instant;

/// Tile side in pixels.
const TILE: u32 = 16;
/// A local light's shadow ray stops this fraction of the distance short of the light.
const SHADOW_SHORTFALL: f32 = 1e-4;

/// How to render, beyond the scene's own settings.
#[derive(Clone, Copy)]
pub struct RenderOptions<'a> {
    /// Image settings (normally the scene's, possibly overridden).
    pub settings: &'a Settings,
    /// Worker threads; 0 means one per core.
    pub threads: usize,
    /// False renders without shadow rays (every light fully visible).
    pub shadows: bool,
    /// Called after each tile with the number of pixels it finished and the rays it traced.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
}

/// One rendered tile: its rectangle, its pixels' sums and visibilities, its counters.
struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    sums: Vec<PixelSum>,
    vis: Vec<f32>,
    blocked: Vec<f32>,
    counts: RayCounts,
}

/// Renders the scene into a film.
pub fn render(scene: &Scene, options: &RenderOptions) -> Result<(Film, RenderStats), TracerError> {
    let s = options.settings;
    s.validate("")?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads)
        .build()
        .map_err(|e| TracerError::Setting {
            key: "--threads".into(),
            message: e.to_string(),
        })?;
    let (tx, ty) = (s.width.div_ceil(TILE), s.height.div_ceil(TILE));
    let start = Instant::now();
    let tiles: Vec<Tile> = pool.install(|| {
        (0..tx * ty)
            .into_par_iter()
            .map(|t| {
                let tile = render_tile(scene, options, (t % tx) * TILE, (t / tx) * TILE);
                if let Some(p) = options.progress {
                    p(
                        (tile.w * tile.h) as u64,
                        tile.counts.primary + tile.counts.shadow,
                    );
                }
                tile
            })
            .collect()
    });
    let render_time = start.elapsed();
    let lights = scene.lights.len();
    let mut film = Film::new(s.width, s.height, lights);
    let mut rays = RayCounts::default();
    for tile in &tiles {
        for j in 0..tile.h {
            for i in 0..tile.w {
                let k = (j * tile.w + i) as usize;
                let p = ((tile.y0 + j) * s.width + tile.x0 + i) as usize;
                let range = k * lights..(k + 1) * lights;
                film.set(
                    p,
                    &tile.sums[k],
                    &tile.vis[range.clone()],
                    &tile.blocked[range],
                    s.spp,
                );
            }
        }
        rays += tile.counts;
    }
    let stats = RenderStats {
        rays,
        render_time,
        threads: pool.current_num_threads(),
    };
    Ok((film, stats))
}

fn render_tile(scene: &Scene, options: &RenderOptions, x0: u32, y0: u32) -> Tile {
    let s = options.settings;
    let (w, h) = (TILE.min(s.width - x0), TILE.min(s.height - y0));
    let n = scene.lights.len();
    let mut tile = Tile {
        x0,
        y0,
        w,
        h,
        sums: vec![PixelSum::default(); (w * h) as usize],
        vis: vec![0.0; (w * h) as usize * n],
        blocked: vec![0.0; (w * h) as usize * n],
        counts: RayCounts::default(),
    };
    for j in 0..h {
        for i in 0..w {
            let k = (j * w + i) as usize;
            let (x, y) = (x0 + i, y0 + j);
            for sample in 0..s.spp {
                let (dx, dy) = sample_offset(x, y, sample, s.spp, s.seed);
                let ray = scene
                    .camera
                    .ray(x as f32 + dx, y as f32 + dy, s.width, s.height);
                let vis = &mut tile.vis[k * n..(k + 1) * n];
                let blocked = &mut tile.blocked[k * n..(k + 1) * n];
                trace(
                    scene,
                    options,
                    &ray,
                    &mut tile.sums[k],
                    vis,
                    blocked,
                    &mut tile.counts,
                );
            }
        }
    }
    tile
}

/// One camera sample: adds its parts to `sum`, its per-light visibility to `vis`.
fn trace(
    scene: &Scene,
    options: &RenderOptions,
    ray: &Ray,
    sum: &mut PixelSum,
    vis: &mut [f32],
    blocked: &mut [f32],
    counts: &mut RayCounts,
) {
    counts.primary += 1;
    let Some(hit) = scene.bvh.closest_hit(ray, 0.0, f32::INFINITY) else {
        sum.emission += options.settings.background;
        vis.iter_mut().for_each(|v| *v += 1.0);
        return;
    };
    counts.primary_hits += 1;
    let material = &scene.materials[hit.material as usize];
    let surface = SurfacePoint {
        position: hit.position,
        normal: hit.shading_normal,
        view: -ray.direction,
    };
    let mut shaded = Shaded {
        ambient: lighting::ambient_term(material, scene.ambient),
        emission: material.ke,
        ..Shaded::default()
    };
    for (l, sl) in scene.lights.iter().enumerate() {
        let mut v = 1.0;
        if let Some(incident) = sl.light.illuminate(hit.position) {
            let terms = light_terms(&surface, material, &incident);
            let contributes = (terms.diffuse + terms.specular).max_element() > 0.0;
            if options.shadows && sl.shadows && contributes {
                counts.shadow += 1;
                let origin = offset_ray_origin(hit.position, hit.geometric_normal, incident.l);
                let t_max = sl.light.position().map_or(f32::INFINITY, |p| {
                    (p - origin).length() * (1.0 - SHADOW_SHORTFALL)
                });
                if scene.bvh.occluded(origin, incident.l, t_max) {
                    v = 0.0;
                    counts.shadow_blocked += 1;
                    blocked[l] += luminance(terms.diffuse + terms.specular);
                }
            }
            shaded.add_light(&terms, v);
        }
        vis[l] += v;
    }
    sum.ambient += shaded.ambient;
    sum.emission += shaded.emission;
    sum.diffuse += shaded.diffuse;
    sum.specular += shaded.specular;
    sum.unshadowed_diffuse += shaded.unshadowed_diffuse;
    sum.unshadowed_specular += shaded.unshadowed_specular;
}
