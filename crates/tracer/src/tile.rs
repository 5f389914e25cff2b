//! One sample of a 4×4 tile, its sixteen pixels at once, as stages over ray batches
//! ([`crate::batch`]): the camera batch's closest hits come back as rows (one lane per pixel);
//! [`Tile::shade`] lights them with the model written over sixteen lanes
//! ([`lighting::Prepared::incidence`], [`lighting::terms`]) and queues one shadow batch per
//! light sample ([`crate::light_stage`]); [`Tile::trace_shadows`] traces each
//! ([`geometry::Bvh::occluded_rows`]) and adds what comes back clear ([`crate::shadow_stage`]). Each pixel's sums over its samples are rows of the picture's parts
//! ([`Part`]), so one SIMD operation adds a part for the whole tile. Every lane takes the same
//! operations in the same order as one pixel traced on its own, so the film is the same bits as
//! the one-ray-at-a-time oracle's (tested).

use crate::batch::{Purpose, RayBatch, ShadowQueue};
use crate::light_stage::{Hits, LightWork};
use crate::parts::Part;
use crate::render::RenderOptions;
use crate::scene::Scene;
use crate::stats::RayCounts;
use geometry::{HitRows, PACKET};
use glam::Vec3;
use lanes::{V3, lane_mask, lanes, v3};
use lighting::{Reflectance, Surface};
use wide::f32x16;

/// Sixteen lanes' sums, one row per channel.
type Rows = V3<f32x16>;

/// Every part of every pixel at zero.
const NO_SUMS: [Rows; Part::COUNT] = [[f32x16::ZERO; 3]; Part::COUNT];

/// What every tile of a frame shares: the scene and how it is rendered.
pub(crate) struct Frame<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The render's options.
    pub options: &'a RenderOptions<'a>,
}

/// Where a tile writes its per-light layers: the band's buffers (pixel-major, `stride` values
/// a pixel), and the band pixel of each of the tile's lanes. Empty unless every layer is kept.
pub(crate) struct LightLayers<'b> {
    /// The band pixel of each lane.
    pub pixels: &'b [usize],
    /// Values per pixel (the number of lights, at least 1).
    pub stride: usize,
    /// Per pixel and light, the samples that reached the light.
    pub vis: &'b mut [f32],
    /// Per pixel and light, the luminance its shadows took.
    pub blocked: &'b mut [f32],
}

impl LightLayers<'_> {
    /// The index of lane `k`'s value for light `l`.
    #[inline]
    pub(crate) fn at(&self, k: usize, l: usize) -> usize {
        self.pixels[k] * self.stride + l
    }
}

/// A tile's working state, reused from tile to tile (no allocation per pixel or ray).
pub(crate) struct Tile {
    /// The sample's camera rays, one per lane.
    pub camera: RayBatch,
    /// Their closest hits.
    hits: HitRows,
    /// This sample's lit parts, summed over the lights in order (the other rows unused).
    pub(crate) sample: [Rows; Part::COUNT],
    /// The sample's shadow batches.
    pub(crate) shadows: ShadowQueue,
    /// Each pixel's sums over its samples, one lane per pixel and one entry per part. A lane
    /// takes the same additions in the same order as a pixel traced on its own.
    pub sums: [Rows; Part::COUNT],
}

/// Adds `x` to `sum`, lane by lane.
#[inline(always)]
pub(crate) fn add(sum: &mut Rows, x: &Rows) {
    *sum = v3::add(sum, x);
}

/// The ka, kd and ke rows and the [`Reflectance`] of each hit lane's material. Lanes that
/// missed hold no meaning.
fn materials(scene: &Scene, hits: &HitRows) -> ([Rows; 2], Reflectance<f32x16>) {
    let material = |k: usize| &scene.materials[hits.material[k] as usize];
    let mut hit = lanes(hits.found);
    let Some(first) = hit.next() else {
        return ([[f32x16::ZERO; 3]; 2], Reflectance::of(&scene.materials[0]));
    };
    if hit.all(|k| hits.material[k] == hits.material[first]) {
        // One material for the whole packet (the common case): its colours in every lane.
        let m = material(first);
        return ([v3::splat(m.ka), v3::splat(m.ke)], Reflectance::of(m));
    }
    let mut rows = [[[0.0f32; PACKET]; 3]; 4];
    let mut ns = [0.0f32; PACKET];
    let (mut phong, mut shiny) = (0u32, 0u32);
    for k in lanes(hits.found) {
        let m = material(k);
        for (row, v) in rows.iter_mut().zip([m.ka, m.ke, m.kd, m.ks]) {
            (row[0][k], row[1][k], row[2][k]) = (v.x, v.y, v.z);
        }
        ns[k] = m.ns;
        phong |= u32::from(m.specular_model == lighting::SpecularModel::Phong) << k;
        shiny |= u32::from(m.ks != Vec3::ZERO) << k;
    }
    let [ka, ke, kd, ks] = rows.map(|r| v3::rows(&r));
    let reflectance = Reflectance {
        kd,
        ks,
        ns: f32x16::new(ns),
        phong: lane_mask(phong),
        shiny: lane_mask(shiny),
    };
    ([ka, ke], reflectance)
}

impl Tile {
    /// A tile with no rays and zero sums, with room for `lights` shadow batches a sample.
    pub fn new(lights: usize) -> Self {
        Tile {
            camera: RayBatch::EMPTY,
            hits: HitRows::EMPTY,
            sample: NO_SUMS,
            shadows: ShadowQueue::with_capacity(lights),
            sums: NO_SUMS,
        }
    }

    /// The lanes whose camera ray hit.
    pub(crate) fn hits_found(&self) -> u32 {
        self.hits.found
    }

    /// Sets every pixel's sums to zero, before its first sample.
    pub fn clear_sums(&mut self) {
        self.sums = NO_SUMS;
    }

    /// One sample of every pixel of the tile: the camera batch traced, shaded and its shadow
    /// batches traced; each lane's parts added to its sums and (if `ALL`) its per-light
    /// visibility and the luminance shadows took to `layers`.
    pub fn trace_sample<const ALL: bool>(
        &mut self,
        frame: &Frame,
        layers: &mut LightLayers,
        counts: &mut RayCounts,
    ) {
        let n = layers.pixels.len();
        match self.camera.purpose {
            Purpose::Camera => counts.primary += n as u64,
        }
        let rays = &self.camera.rays;
        frame
            .scene
            .bvh
            .closest_hit_rows(rays, 0.0, f32::INFINITY, &mut self.hits);
        counts.primary_hits += u64::from(self.hits.found.count_ones());
        if ALL {
            // A miss sees every light (there is nothing to shadow).
            let lights = frame.scene.lights.len();
            for k in lanes(!self.hits.found & lanes::mask::first(n)) {
                let i = layers.at(k, 0);
                layers.vis[i..i + lights].iter_mut().for_each(|v| *v += 1.0);
            }
        }
        if self.shade::<ALL>(frame) {
            self.trace_shadows::<ALL>(frame, layers, counts);
        }
    }

    /// The shading stage: ka·Ia and ke (the background where a ray missed) into the sums; for
    /// each light, its incident light and terms at every hit, the unshadowed parts (if `ALL`)
    /// into the sample's sums, and a shadow batch queued with the contributions. False when no
    /// lane hit.
    fn shade<const ALL: bool>(&mut self, frame: &Frame) -> bool {
        let (scene, options) = (frame.scene, frame.options);
        let Tile {
            camera,
            hits,
            sample,
            shadows,
            sums,
        } = self;
        let hit = lane_mask(hits.found);
        let weight = &camera.weight;
        let ([ka, ke], reflectance) = materials(scene, hits);
        let lit_ambient = v3::mul(&v3::mul(&ka, &v3::splat(scene.ambient)), weight);
        add(
            &mut sums[Part::Ambient.index()],
            &v3::only(hit, &lit_ambient),
        );
        let background = v3::splat(options.settings.background);
        let emission = v3::select(hit, &v3::mul(&ke, weight), &v3::mul(&background, weight));
        add(&mut sums[Part::Emission.index()], &emission);
        if hits.found == 0 {
            return false;
        }
        let surface = Surface {
            position: v3::rows(&hits.position),
            normal: v3::rows(&hits.shading_normal),
            view: v3::neg(&v3::rows(&camera.rays.directions)),
        };
        let geometric = v3::rows(&hits.geometric_normal);
        let lit = Hits {
            surface: &surface,
            geometric: &geometric,
            reflectance: &reflectance,
            weight: &camera.weight,
            found: hits.found,
            seed: options.settings.seed,
            pixel: &camera.pixel,
            sample: camera.sample,
        };
        *sample = NO_SUMS;
        shadows.clear();
        let mut work = LightWork { shadows, sample };
        for (l, sl) in scene.lights.iter().enumerate() {
            work.queue_light::<ALL>(l, sl, options.shadows && sl.shadows, &lit);
        }
        true
    }
}
