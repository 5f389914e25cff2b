//! The shadow stage: each queued [`crate::batch::ShadowBatch`] traced as one occlusion packet (its
//! traced lanes only), in queue order, and what came back added to the sample's shadowed parts
//! once a light's last sample is in. A shadow ray's transmittance T (per channel) is 1 when it
//! comes back clear, 0 when an opaque surface blocks it, and the product of the kt of every
//! surface it passes through otherwise (straight through, as POV-Ray's `filter`: no caustics).
//! Per lane and light, with n samples whose transmittances, each times its sample's weight w
//! (1, but for the points of some grids: [`lighting::Area::grid_weight`], of mean 1), sum to c
//! (a lane the light does not arrive at counts as reached, as with a point light):
//!
//! - `centre` illumination: shadowed = the centre's terms × c/n (so never above the unshadowed
//!   terms, and a point light's n = 1 gives the terms or zero);
//! - `shape` illumination: shadowed = (Σ of each sample's terms × w × T)·(1/n), the unshadowed
//!   being (Σ of every sample's terms × w)·(1/n), added in the same order (so never below);
//! - `mean` illumination: as `centre`, the terms being the mean of every sample's (the light
//!   stage queues its batches as centre-lit ones);
//! - a cut-out's holes ([`crate::texture_stage::in_hole`]) let every shadow ray through;
//! - the visibility layer takes c/n (the channels' mean where they differ), and the blocked
//!   layer the luminance of unshadowed − shadowed.

use crate::batch::{RayBatch, ShadowBatch};
use crate::film::luminance;
use crate::light_stage::{NO_TERMS, add_terms, masked, mean_of};
use crate::parts::Part;
use crate::stats::RayCounts;
use crate::texture_stage::in_hole;
use crate::tile::{Frame, LightLayers, Tile, add};
use geometry::PACKET;
use glam::Vec3;
use lanes::{V3, lane_mask, lanes, v3};
use lighting::{Illumination, Terms};
use wide::f32x16;

/// Whether shadow rays of `scene` rendered with `settings` may pass through surfaces: some
/// material transmits (kt > 0), and bounces are followed (with `max_depth` = 0 every surface
/// blocks, as the local model has it).
pub(crate) fn shadows_pass_through(
    scene: &crate::scene::Scene,
    settings: &crate::Settings,
) -> bool {
    settings.max_depth > 0 && scene.materials.iter().any(|m| m.kt != Vec3::ZERO)
}

/// Each lane's transmittance, per channel.
type Transmittance = V3<f32x16>;

/// The transmittance of a batch's traced lanes, and the lanes fully blocked. Without
/// see-through materials, one occlusion packet: 1 or 0. With them, each ray asks of every
/// surface it meets: an opaque one blocks it, any other is one more [`Crossings`].
fn transmittance(frame: &Frame, b: &ShadowBatch) -> (Transmittance, u32) {
    let bvh = &frame.scene.bvh;
    let one = [f32x16::ONE; 3];
    if b.traced == 0 {
        return (one, 0);
    }
    let (scene, mode) = (frame.scene, frame.options.settings.textures);
    if !frame.see_through {
        let blocked = if frame.cutouts {
            bvh.occluded_rows_filtered(&b.rays, b.reach, b.traced, |_, c| !in_hole(scene, mode, c))
        } else {
            bvh.occluded_rows(&b.rays, b.reach, b.traced)
        };
        return (v3::only(lane_mask(!blocked), &one), blocked);
    }
    let materials = &scene.materials;
    let mut crossed = [Crossings::NONE; PACKET];
    let cutouts = frame.cutouts;
    let blocked = bvh.occluded_rows_filtered(&b.rays, b.reach, b.traced, |k, c| {
        !(cutouts && in_hole(scene, mode, c)) && crossed[k].blocks(c, materials)
    });
    // Untraced lanes pass everything (1), as in the plain packet's answer.
    let mut rows = [[0.0f32; PACKET]; 3];
    for (k, c) in crossed.iter_mut().enumerate() {
        let t = if blocked & (1 << k) != 0 {
            Vec3::ZERO
        } else {
            c.transmittance(materials)
        };
        (rows[0][k], rows[1][k], rows[2][k]) = (t.x, t.y, t.z);
    }
    (v3::rows(&rows), blocked)
}

/// Surfaces kept per shadow ray to be multiplied in order (more are multiplied as met).
const KEPT: usize = 12;

/// The see-through surfaces a shadow ray passed, multiplied in order of distance (then of
/// material) once all are in, so that its transmittance does not depend on the order the
/// traversal met them: a packet and a lone ray give the same bits.
#[derive(Clone, Copy)]
pub(crate) struct Crossings {
    /// How many are kept.
    n: usize,
    /// Their distances and materials.
    kept: [(f32, u32); KEPT],
    /// The product of the kt of those past the first `KEPT`, in the order met.
    rest: Vec3,
    /// 1 in each channel every surface passed lets through some of, 0 in the others.
    open: Vec3,
}

impl Crossings {
    /// No surface passed.
    pub const NONE: Crossings = Crossings {
        n: 0,
        kept: [(0.0, 0); KEPT],
        rest: Vec3::ONE,
        open: Vec3::ONE,
    };

    /// Whether the surface `c` blocks the ray: an opaque one (kt = 0) does; any other is
    /// kept, and blocks only if the surfaces passed so far leave no channel.
    pub fn blocks(&mut self, c: &geometry::Candidate, materials: &[lighting::Material]) -> bool {
        let kt = materials[c.material as usize].kt;
        if kt == Vec3::ZERO {
            return true;
        }
        if self.n < KEPT {
            self.kept[self.n] = (c.t, c.material);
            self.n += 1;
        } else {
            self.rest *= kt;
        }
        // A channel is shut for good once a surface passes none of it.
        self.open = Vec3::select(kt.cmpeq(Vec3::ZERO), Vec3::ZERO, self.open);
        self.open == Vec3::ZERO
    }

    /// The product of the kt passed, nearest first.
    pub fn transmittance(&mut self, materials: &[lighting::Material]) -> Vec3 {
        let kept = &mut self.kept[..self.n];
        kept.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        kept.iter()
            .fold(Vec3::ONE, |t, &(_, m)| t * materials[m as usize].kt)
            * self.rest
    }
}

/// The visibility layer's value of a per-channel fraction: the fraction where the channels
/// agree (always, without coloured filters), else their mean.
pub(crate) fn visibility(f: Vec3) -> f32 {
    if f.x == f.y && f.y == f.z {
        f.x
    } else {
        (f.x + f.y + f.z) / 3.0
    }
}

impl Tile {
    /// The shadow stage of one batch's sample: traces the queued shadow batches and adds their
    /// contributions (the module's rules) to the sample's parts, and (the camera batch's
    /// `layers`, if `ALL`) its visibility and blocked layers.
    pub(crate) fn trace_shadows<const ALL: bool>(
        &mut self,
        frame: &Frame,
        batch: &RayBatch,
        mut layers: Option<&mut LightLayers>,
        counts: &mut RayCounts,
    ) {
        let found = self.hits.found & batch.used;
        let sample = &mut self.sample;
        // The current light's samples so far: the transmittance summed over them in each
        // lane, and the terms of the lit and of what came through (shape illumination).
        let mut reached = [f32x16::ZERO; 3];
        let (mut lit_sum, mut clear_sum) = (NO_TERMS, NO_TERMS);
        for b in self.shadows.batches() {
            let (through, blocked) = transmittance(frame, b);
            counts.shadow += u64::from(b.traced.count_ones());
            counts.shadow_blocked += u64::from(blocked.count_ones());
            // A grid point's weight (1 for other samples: the same bits).
            let counted = v3::scale(&through, f32x16::splat(b.weight));
            add(&mut reached, &v3::only(lane_mask(found), &counted));
            let t = Terms {
                diffuse: b.diffuse,
                specular: b.specular,
            };
            if b.mode == Illumination::Shape {
                add_terms(&mut lit_sum, &masked(b.lit, &t));
                let passed = Terms {
                    diffuse: v3::mul(&t.diffuse, &through),
                    specular: v3::mul(&t.specular, &through),
                };
                add_terms(&mut clear_sum, &masked(b.lit, &passed));
            }
            if b.index + 1 < b.samples {
                continue;
            }
            // The light's last sample: its shadowed parts, and its layers.
            // (A point light's one sample needs no division: c/1 = c.)
            let fraction = match b.samples {
                1 => reached,
                n => reached.map(|c| c / f32x16::splat(n as f32)),
            };
            let (unshadowed, shadowed) = match b.mode {
                // (Mean-lit lights' batches come queued as centre-lit ones.)
                Illumination::Centre | Illumination::Mean => {
                    let on = lane_mask(b.lit);
                    let shadowed = Terms {
                        diffuse: v3::only(on, &v3::mul(&t.diffuse, &fraction)),
                        specular: v3::only(on, &v3::mul(&t.specular, &fraction)),
                    };
                    (masked(b.lit, &t), shadowed)
                }
                Illumination::Shape => {
                    (mean_of(&lit_sum, b.samples), mean_of(&clear_sum, b.samples))
                }
            };
            add(&mut sample[Part::Diffuse.index()], &shadowed.diffuse);
            add(&mut sample[Part::Specular.index()], &shadowed.specular);
            if ALL && let Some(layers) = layers.as_deref_mut() {
                let f = v3::arrays(&fraction);
                for k in lanes(found) {
                    let i = layers.at(k, b.light);
                    let v = visibility(Vec3::new(f[0][k], f[1][k], f[2][k]));
                    layers.vis[i] += v;
                    if v < 1.0 {
                        let d = v3::lane(&unshadowed.diffuse, k) - v3::lane(&shadowed.diffuse, k);
                        let s = v3::lane(&unshadowed.specular, k) - v3::lane(&shadowed.specular, k);
                        layers.blocked[i] += luminance(d + s);
                    }
                }
            }
            reached = [f32x16::ZERO; 3];
            (lit_sum, clear_sum) = (NO_TERMS, NO_TERMS);
        }
    }
}
