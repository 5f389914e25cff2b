//! One sample of a 4×4 tile, its sixteen pixels at once, as stages over ray batches
//! ([`crate::batch`]): a batch's closest hits come back as rows (one lane per pixel);
//! [`Tile::shade`] lights them with the model written over sixteen lanes
//! ([`lighting::Prepared::incidence`], [`lighting::terms`]) and queues one shadow batch per
//! light sample ([`crate::light_stage`]); [`Tile::trace_shadows`] traces each and adds what
//! comes back clear ([`crate::shadow_stage`]); [`Tile::bounce`] queues the mirror and refracted
//! batches the hits send on ([`crate::bounce_stage`]), traced in turn, depth first, each adding
//! its local model to the reflection or transmission part. Each pixel's sums over its samples
//! are rows of the picture's parts ([`Part`]), so one SIMD operation adds a part for the whole
//! tile. Every lane takes the same operations in the same order as one pixel traced on its own,
//! so the film is the same bits as the one-ray-at-a-time oracle's (tested).

use crate::batch::{Purpose, RayBatch, ShadowQueue};
use crate::light_stage::{Hits, LightWork};
use crate::parts::Part;
use crate::render::RenderOptions;
use crate::scene::Scene;
use crate::stats::RayCounts;
use crate::texture_stage::{TexturedLanes, has_cutouts, has_shading_maps, in_hole};
use geometry::{HitRows, PACKET};
use glam::Vec3;
use lanes::{V3, lane_mask, lanes, v3};
use lighting::{Reflectance, Surface};
use wide::f32x16;

/// Sixteen lanes' sums, one row per channel.
type Rows = V3<f32x16>;

/// Every part of every pixel at zero.
const NO_SUMS: [Rows; Part::COUNT] = [[f32x16::ZERO; 3]; Part::COUNT];

/// The parts a camera batch's hits fill: the local model's, shadowed and unshadowed.
const CAMERA_PARTS: [Part; 6] = [
    Part::Ambient,
    Part::Emission,
    Part::Diffuse,
    Part::Specular,
    Part::UnshadowedDiffuse,
    Part::UnshadowedSpecular,
];

/// What every tile of a frame shares: the scene and how it is rendered.
pub(crate) struct Frame<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The render's options.
    pub options: &'a RenderOptions<'a>,
    /// Whether some material reflects or transmits (kr or kt > 0): hits may send rays on.
    pub bounces: bool,
    /// Whether some material transmits (kt > 0): shadow rays may pass through surfaces.
    pub see_through: bool,
    /// Whether some material has maps that shade (read unless textures are off).
    pub textured: bool,
    /// Whether some material has a cut-out map: traversal asks of each hit if it is there.
    pub cutouts: bool,
    /// The camera's pixel spread γ, which ray cones widen by per unit of distance.
    pub spread: f32,
}

impl<'a> Frame<'a> {
    /// The frame of `scene` rendered with `options`.
    pub fn new(scene: &'a Scene, options: &'a RenderOptions<'a>) -> Self {
        let any = |f: fn(&lighting::Material) -> bool| scene.materials.iter().any(f);
        Frame {
            scene,
            options,
            bounces: any(|m| m.kr != Vec3::ZERO || m.kt != Vec3::ZERO),
            see_through: crate::shadow_stage::shadows_pass_through(scene, options.settings),
            textured: has_shading_maps(scene, options.settings.textures),
            cutouts: has_cutouts(scene, options.settings.textures),
            spread: scene.camera.pixel_spread(options.settings.height),
        }
    }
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
    /// The closest hits of the batch being shaded.
    pub(crate) hits: HitRows,
    /// The batch's local parts (ambient, emission, and each light's summed in order).
    pub(crate) sample: [Rows; Part::COUNT],
    /// Mirror and refracted batches waiting to be traced, the next on top.
    pub(crate) pending: Vec<RayBatch>,
    /// Per lane, the ray cone's width at the batch's hit.
    pub(crate) cone_at_hit: [f32; PACKET],
    /// The batch's textured lanes and their material values.
    pub(crate) textured: TexturedLanes,
    /// Per lane, the secondary rays followed so far in this camera sample.
    pub(crate) followed: [u32; PACKET],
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

/// The material every hit lane shares (the common case: the stages splat it instead of
/// gathering it lane by lane); `None` when they differ or no lane hit.
pub(crate) fn shared_material(hits: &HitRows) -> Option<u32> {
    let mut hit = lanes(hits.found);
    let first = hits.material[hit.next()?];
    hit.all(|k| hits.material[k] == first).then_some(first)
}

/// The parts a secondary batch of `branch` adds its local model to, shadowed and unshadowed
/// (`None` for camera rays, whose parts are the local model's own).
fn branch_parts(branch: Purpose) -> Option<(Part, Part)> {
    match branch {
        Purpose::Camera => None,
        Purpose::Reflected => Some((Part::Reflection, Part::UnshadowedReflection)),
        Purpose::Refracted => Some((Part::Transmission, Part::UnshadowedTransmission)),
    }
}

/// The background a batch's rays see where they miss: its colour times their weights.
fn weighted_background(frame: &Frame, batch: &RayBatch) -> Rows {
    v3::mul(&v3::splat(frame.options.settings.background), &batch.weight)
}

/// The ka and ke rows and the [`Reflectance`] of each hit lane's material, for a batch where
/// some lane hit. Lanes that missed hold no meaning.
fn materials(
    scene: &Scene,
    hits: &HitRows,
    textured: &TexturedLanes,
) -> ([Rows; 2], Reflectance<f32x16>) {
    let material = |k: usize| &scene.materials[hits.material[k] as usize];
    if let Some(id) = shared_material(hits) {
        // One material for the whole packet: its colours in every lane, the textured lanes'
        // own where its maps gave them.
        let m = &scene.materials[id as usize];
        let plain = Reflectance::of(m);
        if textured.mask == 0 {
            return ([v3::splat(m.ka), v3::splat(m.ke)], plain);
        }
        let on = lane_mask(textured.mask);
        let pick = |t: &[[f32; PACKET]; 3], k: Vec3| v3::select(on, &v3::rows(t), &v3::splat(k));
        let constants = [m.ka, m.ke, m.kd, m.ks];
        let [ka, ke, kd, ks] = std::array::from_fn(|i| pick(&textured.colours[i], constants[i]));
        let zero = f32x16::ZERO;
        let lit = !(ks[0].simd_eq(zero) & ks[1].simd_eq(zero) & ks[2].simd_eq(zero));
        let reflectance = Reflectance {
            kd,
            ks,
            ns: f32x16::select(on, f32x16::new(textured.ns), f32x16::splat(m.ns)),
            phong: plain.phong,
            shiny: lit,
        };
        return ([ka, ke], reflectance);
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
        if textured.mask & (1 << k) != 0 {
            for (row, t) in rows.iter_mut().zip(&textured.colours) {
                (row[0][k], row[1][k], row[2][k]) = (t[0][k], t[1][k], t[2][k]);
            }
            ns[k] = textured.ns[k];
        }
        phong |= u32::from(m.specular_model == lighting::SpecularModel::Phong) << k;
        shiny |=
            u32::from(rows[3][0][k] != 0.0 || rows[3][1][k] != 0.0 || rows[3][2][k] != 0.0) << k;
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
            hits: HitRows::EMPTY,
            sample: NO_SUMS,
            pending: Vec::new(),
            cone_at_hit: [0.0; PACKET],
            textured: TexturedLanes::NONE,
            followed: [0; PACKET],
            shadows: ShadowQueue::with_capacity(lights),
            sums: NO_SUMS,
        }
    }

    /// Sets every pixel's sums to zero, before its first sample: every part's if `ALL`, else
    /// only the picture's (the only ones such a render adds to and reads).
    pub fn clear_sums<const ALL: bool>(&mut self) {
        if ALL {
            self.sums = NO_SUMS;
        } else {
            for p in Part::SHADOWED {
                self.sums[p.index()] = [f32x16::ZERO; 3];
            }
        }
    }

    /// One sample of every pixel of the tile, its camera rays `camera` (one per pixel of
    /// `layers`): the camera batch traced, shaded and its shadow batches traced, then the
    /// mirror and refracted batches it sends on, depth first; each lane's parts added to its
    /// sums and (if `ALL`) the camera hits' per-light visibility and the luminance shadows took
    /// to `layers`.
    pub fn trace_sample<const ALL: bool>(
        &mut self,
        frame: &Frame,
        camera: &RayBatch,
        layers: &mut LightLayers,
        counts: &mut RayCounts,
    ) {
        self.followed = [0; PACKET];
        self.trace_batch::<ALL>(frame, camera, Some(layers), counts);
        while let Some(batch) = self.pending.pop() {
            self.trace_batch::<ALL>(frame, &batch, None, counts);
        }
    }

    /// One batch through every stage: its closest hits, their shading and shadows, its parts
    /// into the sums, and the batches its hits send on queued. `layers` (the camera batch's
    /// only) takes the per-light layers.
    fn trace_batch<const ALL: bool>(
        &mut self,
        frame: &Frame,
        batch: &RayBatch,
        layers: Option<&mut LightLayers>,
        counts: &mut RayCounts,
    ) {
        let rays = &batch.rays;
        let bvh = &frame.scene.bvh;
        // Closest-hit time is measured where there are secondary rays to compare with.
        let timed = frame.bounces && frame.options.settings.max_depth > 0;
        let start = timed.then(crate::stage_clock::now);
        if frame.cutouts {
            let (scene, mode) = (frame.scene, frame.options.settings.textures);
            let keep = |_: usize, c: &geometry::Candidate| !in_hole(scene, mode, c);
            bvh.closest_hit_rows_filtered(
                rays,
                (0.0, f32::INFINITY),
                batch.used,
                &mut self.hits,
                keep,
            );
        } else {
            bvh.closest_hit_rows_of(rays, 0.0, f32::INFINITY, batch.used, &mut self.hits);
        }
        let ticks = start.map_or(0, |s| crate::stage_clock::now().saturating_sub(s));
        let (n, found) = (batch.used.count_ones(), self.hits.found.count_ones());
        match batch.purpose {
            Purpose::Camera => {
                (counts.primary, counts.primary_hits) = (
                    counts.primary + n as u64,
                    counts.primary_hits + found as u64,
                );
                counts.primary_ticks += ticks;
            }
            purpose => {
                match purpose {
                    Purpose::Reflected => counts.reflected += n as u64,
                    _ => counts.refracted += n as u64,
                }
                counts.secondary_hits += found as u64;
                counts.secondary_ticks += ticks;
            }
        }
        let mut layers = layers;
        if ALL && let Some(layers) = layers.as_deref_mut() {
            // A miss sees every light (there is nothing to shadow).
            let lights = frame.scene.lights.len();
            for k in lanes(!self.hits.found & batch.used) {
                let i = layers.at(k, 0);
                layers.vis[i..i + lights].iter_mut().for_each(|v| *v += 1.0);
            }
        }
        if self.hits.found == 0 {
            self.add_background::<ALL>(frame, batch);
            return;
        }
        // Only the parts a batch's sample fills (and `add_sample` reads) start at zero.
        let filled: &[Part] = if ALL { &CAMERA_PARTS } else { &Part::LOCAL[0] };
        for p in filled {
            self.sample[p.index()] = [f32x16::ZERO; 3];
        }
        self.texture(frame, batch);
        self.shade::<ALL>(frame, batch);
        self.trace_shadows::<ALL>(frame, batch, layers, counts);
        self.add_sample::<ALL>(batch);
        if frame.bounces {
            self.bounce(frame, batch, counts);
        }
    }

    /// Adds what a batch where every ray missed sees, the background weighted by the rays'
    /// weights, to the sums: as [`Tile::add_sample`] adds it after [`Tile::shade`] (each of
    /// the other parts would add +0, which leaves a sum as it is).
    fn add_background<const ALL: bool>(&mut self, frame: &Frame, batch: &RayBatch) {
        let seen = v3::only(lane_mask(batch.used), &weighted_background(frame, batch));
        let sums = &mut self.sums;
        match branch_parts(batch.branch) {
            None => add(&mut sums[Part::Emission.index()], &seen),
            Some((shadowed, unshadowed)) => {
                add(&mut sums[shadowed.index()], &seen);
                if ALL {
                    add(&mut sums[unshadowed.index()], &seen);
                }
            }
        }
    }

    /// Adds the batch's local parts to the sums: a camera batch's each to its own part; a
    /// secondary batch's shadowed sum (ambient + emission + diffuse + specular, in that order)
    /// to its branch's part and (if `ALL`) the unshadowed sum to its unshadowed twin.
    fn add_sample<const ALL: bool>(&mut self, batch: &RayBatch) {
        let (sample, sums) = (&self.sample, &mut self.sums);
        let Some((shadowed, unshadowed)) = branch_parts(batch.branch) else {
            let parts: &[Part] = if ALL { &CAMERA_PARTS } else { &Part::LOCAL[0] };
            for p in parts {
                add(&mut sums[p.index()], &sample[p.index()]);
            }
            return;
        };
        let local = |parts: &[Part; 4]| {
            let [a, e, d, s] = parts.map(|p| &sample[p.index()]);
            v3::add(&v3::add(&v3::add(a, e), d), s)
        };
        add(&mut sums[shadowed.index()], &local(&Part::LOCAL[0]));
        if ALL {
            add(&mut sums[unshadowed.index()], &local(&Part::LOCAL[1]));
        }
    }

    /// The shading stage: ka·Ia and ke (the background where a ray missed) into the sample's
    /// parts; for each light, its incident light and terms at every hit, the unshadowed parts
    /// (if `ALL`) into the sample's parts, and a shadow batch queued with the contributions.
    /// Everything is weighted by the rays' weights. For a batch where some lane hit.
    fn shade<const ALL: bool>(&mut self, frame: &Frame, batch: &RayBatch) {
        let (scene, options) = (frame.scene, frame.options);
        let Tile {
            hits,
            sample,
            shadows,
            ..
        } = self;
        let hit = lane_mask(hits.found);
        let weight = &batch.weight;
        let background = weighted_background(frame, batch);
        let used = lane_mask(batch.used);
        let ([ka, ke], reflectance) = materials(scene, hits, &self.textured);
        let lit_ambient = v3::mul(&v3::mul(&ka, &v3::splat(scene.ambient)), weight);
        add(
            &mut sample[Part::Ambient.index()],
            &v3::only(hit, &lit_ambient),
        );
        let emission = v3::select(hit, &v3::mul(&ke, weight), &background);
        add(
            &mut sample[Part::Emission.index()],
            &v3::only(used, &emission),
        );
        let surface = Surface {
            position: v3::rows(&hits.position),
            normal: v3::rows(&hits.shading_normal),
            view: v3::neg(&v3::rows(&batch.rays.directions)),
        };
        let geometric = v3::rows(&hits.geometric_normal);
        let lit = Hits {
            surface: &surface,
            geometric: &geometric,
            reflectance: &reflectance,
            weight,
            found: hits.found,
            seed: options.settings.seed,
            pixel: &batch.pixel,
            sample: batch.sample,
        };
        shadows.clear();
        let mut work = LightWork { shadows, sample };
        for (l, sl) in scene.lights.iter().enumerate() {
            work.queue_light::<ALL>(l, sl, options.shadows && sl.shadows, &lit);
        }
    }
}
