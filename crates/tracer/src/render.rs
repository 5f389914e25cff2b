//! The render loop. For each pixel and each of its samples (a stratified jittered grid), a camera
//! ray finds the closest surface; at the hit, for each light, `illuminate` gives the incident
//! light and, where the light would add anything, a shadow ray from an offset origin decides
//! its visibility: towards a local light, stopping short of it, or against an infinite light's
//! direction, unbounded. The lighting crate turns that into the parts the film keeps.
//!
//! A 4×4 tile's sample is one packet (`tile.rs`): its camera rays are traced together, their
//! hits come back as rows of sixteen lanes, and each light's incident light, terms, shadow-ray
//! origins and shadow rays are worked out for all sixteen lanes at once, each lane the same bits
//! as one point at a time would give.
//!
//! Bands of rows are rendered in parallel with rayon, each straight into its own slices of the
//! film's kept layers, with its own counters summed afterwards; a pixel's value depends only on
//! its own samples, so the result is the same bits for any number of threads and any schedule.

use crate::batch::RayBatch;
use crate::error::TracerError;
use crate::film::{Film, Layers};
use crate::parts::Part;
use crate::sampler::sample_offset;
use crate::scene::Scene;
use crate::settings::Settings;
use crate::stats::{RayCounts, RenderStats};
use crate::tile::{Frame, LightLayers, Tile};
use geometry::{PACKET, huge_vec};
use glam::Vec3;
use lanes::{V3, v3};
use rayon::prelude::*;
use std::time::Instant;
use wide::f32x16;

/// Rows per band: the unit of parallel work.
const BAND: u32 = 8;
/// Side of the square pixel tile traced as packets.
pub const TILE: usize = 4;
/// A local light's shadow ray stops this fraction of the distance short of the light.
pub const SHADOW_SHORTFALL: f32 = 1e-4;

/// How to render, beyond the scene's own settings.
#[derive(Clone, Copy)]
pub struct RenderOptions<'a> {
    /// Image settings (normally the scene's, possibly overridden).
    pub settings: &'a Settings,
    /// Worker threads; 0 means one per core.
    pub threads: usize,
    /// False renders without shadow rays (every light fully visible).
    pub shadows: bool,
    /// The layers to keep: the picture only, or every part and per-light layer.
    pub layers: Layers,
    /// Called after each band of rows with the number of pixels it finished and the rays it traced.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
}

/// One band's slices of the film: the picture, and (empty unless all layers are kept) the part
/// layers and the per-light buffers (pixel-major).
struct Band<'f> {
    image: &'f mut [Vec3],
    parts: [&'f mut [Vec3]; Part::COUNT],
    vis: &'f mut [f32],
    blocked: &'f mut [f32],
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
    let all = options.layers == Layers::All;
    let lights = scene.lights.len();
    // Per-light values are gathered pixel-major (stride ≥ 1 keeps chunking valid with no lights).
    let stride = lights.max(1);
    // The film holds the window (the whole image, or a region of it).
    let (wx, wy, ww, wh) = s.window();
    let mut film = Film::new(ww, wh, options.layers);
    (film.origin, film.display) = ([wx, wy], [s.width, s.height]);
    let pixels = ww as usize * wh as usize;
    // Both start at zero and gather sums over each pixel's samples.
    let per_light = if all { pixels * stride } else { 0 };
    let mut vis = huge_vec(per_light, 0.0f32);
    let mut blocked = huge_vec(per_light, 0.0f32);
    let n = (ww * BAND) as usize;
    let frame = Frame::new(scene, options);
    let start = Instant::now();
    let clock = crate::stage_clock::Calibration::start();
    let (counts, image): (Vec<RayCounts>, _) = pool.install(|| {
        // The picture is taken out while the part layers are borrowed, and put back after.
        let mut image = std::mem::take(&mut film.image);
        // A layer that is not kept is empty: its bands get empty slices (`unwrap_or_default`).
        let mut parts = film.parts.each_mut().map(|layer| layer.chunks_mut(n));
        let mut vis = vis.chunks_mut(n * stride);
        let mut blocked = blocked.chunks_mut(n * stride);
        let bands: Vec<Band> = image
            .chunks_mut(n)
            .map(|image| Band {
                image,
                parts: parts.each_mut().map(|p| p.next().unwrap_or_default()),
                vis: vis.next().unwrap_or_default(),
                blocked: blocked.next().unwrap_or_default(),
            })
            .collect();
        let counts = bands
            .into_par_iter()
            .enumerate()
            .map(|(b, band)| {
                // The last band may hold fewer rows than BAND.
                let band_pixels = band.image.len() as u64;
                let origin = [wx, wy + b as u32 * BAND];
                let counts = if all {
                    render_band::<true>(&frame, origin, band, stride)
                } else {
                    render_band::<false>(&frame, origin, band, stride)
                };
                if let Some(p) = options.progress {
                    p(band_pixels, counts.primary + counts.shadow);
                }
                counts
            })
            .collect();
        (counts, image)
    });
    let render_time = start.elapsed();
    film.image = image;
    if all {
        let layer = |buf: &[f32], l: usize| buf.iter().skip(l).step_by(stride).copied().collect();
        if lights == 1 {
            // One light: the pixel-major buffers already are its layers.
            (film.visibility, film.blocked) = (vec![vis], vec![blocked]);
        } else {
            film.visibility = (0..lights).map(|l| layer(&vis, l)).collect();
            film.blocked = (0..lights).map(|l| layer(&blocked, l)).collect();
        }
    }
    let mut rays = RayCounts::default();
    counts.into_iter().for_each(|c| rays += c);
    let stats = RenderStats {
        rays,
        render_time,
        threads: pool.current_num_threads(),
        nanos_per_tick: clock.nanos_per_tick(),
    };
    Ok((film, stats))
}

/// Renders the rows from image pixel (x0, y0) into one band of the film, in tiles of 4×4 pixels: each sample
/// index of a tile is one packet of camera rays, and each light's shadow rays from it one packet.
/// `ALL` keeps every layer; otherwise only the picture is written.
fn render_band<const ALL: bool>(
    frame: &Frame,
    [x0, y0]: [u32; 2],
    band: Band,
    stride: usize,
) -> RayCounts {
    let (scene, s) = (frame.scene, frame.options.settings);
    let Band {
        image,
        mut parts,
        vis,
        blocked,
    } = band;
    // The band's width: the window's.
    let w = s.window().2 as usize;
    let rows = image.len() / w;
    let inv = 1.0 / s.spp as f32;
    let lights = scene.lights.len();
    let mut counts = RayCounts::default();
    let mut tile = Tile::new(lights);
    // The camera rays of a tile's sample (its weights stay 1).
    let mut camera = RayBatch::EMPTY;
    let raster = scene.camera.raster(s.width, s.height);
    for ty in (0..rows).step_by(TILE) {
        for tx in (0..w).step_by(TILE) {
            let (tw, th) = (TILE.min(w - tx), TILE.min(rows - ty));
            // Band-relative pixel index and image coordinates of each lane, row by row.
            let mut pixels = [0usize; PACKET];
            let (mut px, mut py) = ([0u32; PACKET], [0u32; PACKET]);
            let n = tw * th;
            let mut set = |k: usize, (x, y): (usize, usize)| {
                (pixels[k], px[k], py[k]) = (y * w + x, x0 + x as u32, y0 + y as u32);
            };
            if n == PACKET {
                // A whole tile (nearly all of them): sixteen lanes in a loop of fixed length.
                (0..PACKET).for_each(|k| set(k, (tx + k % TILE, ty + k / TILE)));
            } else {
                let lanes = (ty..ty + th).flat_map(|y| (tx..tx + tw).map(move |x| (x, y)));
                lanes.enumerate().for_each(|(k, xy)| set(k, xy));
            }
            let mut layers = LightLayers {
                pixels: &pixels[..n],
                stride,
                vis: &mut *vis,
                blocked: &mut *blocked,
            };
            // Each lane's pixel in the image, which the light samples' scrambles read.
            camera.pixel = std::array::from_fn(|k| py[k] * s.width + px[k]);
            camera.used = lanes::mask::first(n);
            tile.clear_sums::<ALL>();
            for sample in 0..s.spp {
                let (mut sx, mut sy) = ([0.5f32; PACKET], [0.5f32; PACKET]);
                // Every lane, also those a partial tile leaves unused: a loop of fixed length.
                for k in 0..PACKET {
                    let (dx, dy) = sample_offset(px[k], py[k], sample, s.spp, s.seed);
                    (sx[k], sy[k]) = (px[k] as f32 + dx, py[k] as f32 + dy);
                }
                (camera.rays, camera.sample) = (raster.packet(&sx, &sy, n), sample);
                tile.trace_sample::<ALL>(frame, &camera, &mut layers, &mut counts);
            }
            // The means, as the oracle works them out, lane by lane: of the picture's parts
            // alone unless every layer is kept.
            let mean = |part: Part| v3::scale(&tile.sums[part.index()], f32x16::splat(inv));
            let picture = v3::arrays(&sum_rows(mean, &Part::SHADOWED));
            for (k, &p) in pixels[..n].iter().enumerate() {
                image[p] = Vec3::new(picture[0][k], picture[1][k], picture[2][k]);
            }
            if !ALL {
                continue;
            }
            let means = Part::ALL.map(mean);
            for (k, &p) in pixels[..n].iter().enumerate() {
                for (layer, part) in parts.iter_mut().zip(&means) {
                    layer[p] = v3::lane(part, k);
                }
                for buf in [&mut *vis, &mut *blocked] {
                    buf[p * stride..p * stride + lights]
                        .iter_mut()
                        .for_each(|v| *v *= inv);
                }
            }
        }
    }
    counts
}

/// The sum of the rows `part` gives for the parts named by `which`, added in that order (as
/// [`crate::film::sum_of`] adds one pixel's).
fn sum_rows(part: impl Fn(Part) -> V3<f32x16>, which: &[Part]) -> V3<f32x16> {
    let mut it = which.iter();
    let first = it.next().map_or([f32x16::ZERO; 3], |&p| part(p));
    it.fold(first, |s, &p| v3::add(&s, &part(p)))
}

/// How far a shadow ray towards a light `distance` away goes: short of a local light by
/// [`SHADOW_SHORTFALL`] of the distance (measured from the surface point, the origin's offset
/// being far smaller), without end towards a light at infinity.
pub(crate) fn shadow_reach(distance: f32) -> f32 {
    distance * (1.0 - SHADOW_SHORTFALL)
}
