//! The render loop. For each pixel and each of its samples (a stratified jittered grid), a camera
//! ray finds the closest surface; at the hit, for each light, `illuminate` gives the incident
//! light and, where the light would add anything, a shadow ray from an offset origin decides
//! its visibility: towards a local light, stopping short of it, or against an infinite light's
//! direction, unbounded. The lighting crate turns that into the parts the film keeps.
//!
//! Bands of rows are rendered in parallel with rayon, each straight into its own slice of the
//! film, with its own counters summed afterwards; a pixel's value depends only on its own samples,
//! so the result is the same bits for any number of threads and any schedule.

use crate::error::TracerError;
use crate::film::{Film, PixelSum, luminance};
use crate::sampler::sample_offset;
use crate::scene::{Scene, Settings};
use crate::stats::{RayCounts, RenderStats};
use geometry::{Ray, offset_ray_origin};
use glam::Vec3;
use lighting::{Shaded, SurfacePoint, light_terms};
use rayon::prelude::*;
use std::time::Instant;

/// Rows per band: the unit of parallel work.
const BAND: u32 = 8;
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
    /// Called after each band of rows with the number of pixels it finished and the rays it traced.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
}

/// One band's slices of the film's layers, and of the per-light buffers (pixel-major).
type Band<'f> = (
    (&'f mut [Vec3], &'f mut [Vec3], &'f mut [Vec3]),
    (&'f mut [Vec3], &'f mut [Vec3], &'f mut [Vec3]),
    (&'f mut [f32], &'f mut [f32]),
);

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
    let lights = scene.lights.len();
    // Per-light values are gathered pixel-major (stride ≥ 1 keeps chunking valid with no lights).
    let stride = lights.max(1);
    let mut film = Film::new(s.width, s.height);
    let pixels = s.width as usize * s.height as usize;
    // Both start at zero and gather sums over each pixel's samples.
    let mut vis = vec![0.0f32; pixels * stride];
    let mut blocked = vec![0.0f32; pixels * stride];
    let n = (s.width * BAND) as usize;
    let start = Instant::now();
    let counts: Vec<RayCounts> = pool.install(|| {
        let f = &mut film;
        (
            (
                f.ambient.par_chunks_mut(n),
                f.emission.par_chunks_mut(n),
                f.diffuse.par_chunks_mut(n),
            ),
            (
                f.specular.par_chunks_mut(n),
                f.unshadowed_diffuse.par_chunks_mut(n),
                f.unshadowed_specular.par_chunks_mut(n),
            ),
            (
                vis.par_chunks_mut(n * stride),
                blocked.par_chunks_mut(n * stride),
            ),
        )
            .into_par_iter()
            .enumerate()
            .map(|(b, band)| {
                // The last band may hold fewer rows than BAND.
                let band_pixels = band.0.0.len() as u64;
                let counts = render_band(scene, options, b as u32 * BAND, band, stride);
                if let Some(p) = options.progress {
                    p(band_pixels, counts.primary + counts.shadow);
                }
                counts
            })
            .collect()
    });
    let render_time = start.elapsed();
    let layer = |buf: &[f32], l: usize| buf.iter().skip(l).step_by(stride).copied().collect();
    film.visibility = (0..lights).map(|l| layer(&vis, l)).collect();
    film.blocked = (0..lights).map(|l| layer(&blocked, l)).collect();
    let mut rays = RayCounts::default();
    counts.into_iter().for_each(|c| rays += c);
    let stats = RenderStats {
        rays,
        render_time,
        threads: pool.current_num_threads(),
    };
    Ok((film, stats))
}

/// Renders the rows from `y0` into one band of the film.
fn render_band(
    scene: &Scene,
    options: &RenderOptions,
    y0: u32,
    band: Band,
    stride: usize,
) -> RayCounts {
    let s = options.settings;
    let ((ambient, emission, diffuse), (specular, ud, us), (vis, blocked)) = band;
    let lights = scene.lights.len();
    let inv = 1.0 / s.spp as f32;
    let mut counts = RayCounts::default();
    for k in 0..ambient.len() {
        let (x, y) = (k as u32 % s.width, y0 + k as u32 / s.width);
        let mut sum = PixelSum::default();
        let (v, b) = (
            &mut vis[k * stride..k * stride + lights],
            &mut blocked[k * stride..k * stride + lights],
        );
        for sample in 0..s.spp {
            let (dx, dy) = sample_offset(x, y, sample, s.spp, s.seed);
            let ray = scene
                .camera
                .ray(x as f32 + dx, y as f32 + dy, s.width, s.height);
            trace(scene, options, &ray, &mut sum, v, b, &mut counts);
        }
        ambient[k] = sum.ambient * inv;
        emission[k] = sum.emission * inv;
        diffuse[k] = sum.diffuse * inv;
        specular[k] = sum.specular * inv;
        ud[k] = sum.unshadowed_diffuse * inv;
        us[k] = sum.unshadowed_specular * inv;
        v.iter_mut().for_each(|v| *v *= inv);
        b.iter_mut().for_each(|b| *b *= inv);
    }
    counts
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
