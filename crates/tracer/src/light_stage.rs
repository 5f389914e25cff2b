//! The shading stage's lights: for each light and each of its samples, the incident light and
//! terms at a batch's hits and one [`ShadowBatch`] queued with the contribution each lane adds
//! if its shadow ray comes back clear. A point light is one sample at its position. A shaped
//! light ([`lighting::Area`]) takes `samples` points of its shape per lane, placed by
//! [`crate::sampler::light_sample`] (or a rect's grid, its points weighed as POV-Ray weighs
//! them, [`lighting::Area::grid_weight`]):
//!
//! - `centre` illumination: the terms are the point light's at the centre (so the unshadowed
//!   parts are the same bits as the point light's), every sample's batch carrying them, and the
//!   shadow stage scales them by the fraction of samples that came back clear;
//! - `shape` illumination: each sample's terms from its own point, each batch carrying its own;
//!   the unshadowed parts take their mean, the shadowed parts the mean of the clear ones;
//! - `mean` illumination (POV-Ray's `area_illumination`): the mean of the samples' terms, every
//!   sample's batch carrying it as a centre-lit one does, so that the shadow stage scales it by
//!   the fraction of samples that came back clear.

use crate::batch::ShadowBatch;
use crate::batch::ShadowQueue;
use crate::parts::Part;
use crate::render::shadow_reach;
use crate::sampler::{LightScramble, LightScrambles};
use crate::scene::SceneLight;
use crate::tile::add;
use geometry::{PACKET, offset_ray_origins};
use glam::Vec3;
use lanes::{Float, V3, lane_mask, v3};
use lighting::{Area, Illumination, Incidence, Reflectance, Surface, Terms, terms};
use wide::f32x16;

/// What every light lights in a batch: its hits' surfaces and materials, the rays' weights, and
/// where the light samples come from.
pub(crate) struct Hits<'a> {
    pub surface: &'a Surface<f32x16>,
    /// Geometric normals, for the shadow rays' origin offsets.
    pub geometric: &'a V3<f32x16>,
    pub reflectance: &'a Reflectance<f32x16>,
    pub weight: &'a V3<f32x16>,
    /// The lanes that hit.
    pub found: u32,
    /// The frame's seed, each lane's pixel and the batch's camera sample index.
    pub seed: u64,
    pub pixel: &'a [u32; PACKET],
    pub sample: u32,
}

/// Where a shaped light's sample points of [0, 1)² come from.
enum Pattern {
    /// A rect's grid ([`Area::grid_point`]), the same in every lane.
    Grid([u32; 2]),
    /// Each lane's scrambles of the light's sequence.
    Scrambled(LightScrambles),
}

impl Pattern {
    /// Sample `index`'s weight relative to the samples' mean: a grid point's
    /// ([`Area::grid_weight`]), 1 for scrambled samples.
    fn weight(&self, index: u32) -> f32 {
        match self {
            Pattern::Grid(grid) => Area::grid_weight(*grid, index),
            Pattern::Scrambled(_) => 1.0,
        }
    }
}

impl Hits<'_> {
    /// A light's terms for `incident` at the hits, weighted by the rays' weights.
    #[inline(always)]
    fn terms(&self, incident: &Incidence<f32x16>) -> Terms<f32x16> {
        let t = terms(self.surface, self.reflectance, incident);
        Terms {
            diffuse: v3::mul(&t.diffuse, self.weight),
            specular: v3::mul(&t.specular, self.weight),
        }
    }

    /// Where light `l`'s sample points come from at the hits: its grid, the same for every
    /// lane, or each lane's scrambles of the light's sequence, gathered for sixteen at once.
    fn pattern(&self, area: &Area, l: usize) -> Pattern {
        if let Some(grid) = area.grid {
            return Pattern::Grid(grid);
        }
        let each = std::array::from_fn(|k| LightScramble::new(self.seed, self.pixel[k], l as u32));
        Pattern::Scrambled(LightScrambles::new(&each))
    }

    /// Sample `index` of the light's shape around `position`, in the lanes of `mask`: each
    /// lane's point of [0, 1)² from the light's `pattern` (½, ½ in the other lanes), the
    /// sixteen shape points at once.
    fn points(
        &self,
        area: &Area,
        position: Vec3,
        pattern: &Pattern,
        index: u32,
        mask: u32,
    ) -> V3<f32x16> {
        let [u, v] = match pattern {
            Pattern::Grid(grid) => Area::grid_point(*grid, index).map(f32x16::splat),
            Pattern::Scrambled(s) => s.points(self.sample * area.samples + index),
        };
        let (on, half) = (lane_mask(mask), f32x16::splat(0.5));
        let uv = [on.bitselect(u, half), on.bitselect(v, half)];
        area.points(position, &self.surface.position, uv, mask)
    }
}

/// Where a light's work goes: the sample's shadow queue, and its sums of the lit parts.
pub(crate) struct LightWork<'a> {
    pub shadows: &'a mut ShadowQueue,
    pub sample: &'a mut [V3<f32x16>; Part::COUNT],
}

impl LightWork<'_> {
    /// Queues light `l`'s shadow batches for the hits, and (if `ALL`) adds its unshadowed parts
    /// to the sample's sums. `cast` is false where the light casts no shadows.
    pub(crate) fn queue_light<const ALL: bool>(
        &mut self,
        l: usize,
        sl: &SceneLight,
        cast: bool,
        hits: &Hits,
    ) {
        let light = sl.light.prepare();
        let p = &hits.surface.position;
        let (area, position) = match (&sl.light.area, sl.light.position()) {
            (Some(area), Some(position)) => (area, position),
            _ => {
                // A point (or a light at infinity): one sample, the light itself.
                let incident = light.incidence(p);
                let (t, lit, traced) = self.unshadowed::<ALL>(&incident, hits, cast);
                let batch = self.shadows.push();
                fill(
                    batch,
                    (l, 0, 1, 1.0, Illumination::Centre),
                    (lit, traced),
                    &t,
                );
                aim(batch, hits, &incident);
                return;
            }
        };
        let n = area.samples;
        match area.illumination {
            Illumination::Centre => {
                let centre = v3::splat(area.centre(position));
                let incident = light.incidence_from(&centre, p);
                let (t, lit, traced) = self.unshadowed::<ALL>(&incident, hits, cast);
                let pattern = hits.pattern(area, l);
                for i in 0..n {
                    let batch = self.shadows.push();
                    let w = pattern.weight(i);
                    fill(batch, (l, i, n, w, Illumination::Centre), (lit, traced), &t);
                    if traced != 0 {
                        let q = hits.points(area, position, &pattern, i, traced);
                        aim(batch, hits, &light.incidence_from(&q, p));
                    }
                }
            }
            Illumination::Shape => {
                let mut sum = NO_TERMS;
                let pattern = hits.pattern(area, l);
                for i in 0..n {
                    let q = hits.points(area, position, &pattern, i, hits.found);
                    let incident = light.incidence_from(&q, p);
                    let lit = f32x16::bits(incident.arrives) & hits.found;
                    // Each sample's terms carry its weight (1 but on some grids).
                    let w = pattern.weight(i);
                    let t = weighted(&hits.terms(&incident), w);
                    add_terms(&mut sum, &masked(lit, &t));
                    let traced = traced_lanes(cast, &t, lit);
                    let batch = self.shadows.push();
                    fill(batch, (l, i, n, w, Illumination::Shape), (lit, traced), &t);
                    aim(batch, hits, &incident);
                }
                self.add_unshadowed::<ALL>(&mean_of(&sum, n));
            }
            Illumination::Mean => {
                // Each sample's batch aimed at its point now, its `traced` holding where the
                // sample arrives until the batch is filled below; the terms they carry (the
                // mean of every sample's) once all are in.
                let (mut sum, mut lit) = (NO_TERMS, 0);
                let pattern = hits.pattern(area, l);
                for i in 0..n {
                    let q = hits.points(area, position, &pattern, i, hits.found);
                    let incident = light.incidence_from(&q, p);
                    let arrives = f32x16::bits(incident.arrives) & hits.found;
                    add_terms(&mut sum, &masked(arrives, &hits.terms(&incident)));
                    lit |= arrives;
                    let batch = self.shadows.push();
                    batch.traced = arrives;
                    aim(batch, hits, &incident);
                }
                let mean = mean_of(&sum, n);
                self.add_unshadowed::<ALL>(&mean);
                let traced = traced_lanes(cast, &mean, lit);
                for (i, b) in (0..n).zip(self.shadows.last_mut(n as usize)) {
                    // As a centre-lit sample: the shadow stage scales the terms by the
                    // fraction seen; a sample that does not arrive counts as seen.
                    let sample = (l, i, n, pattern.weight(i), Illumination::Centre);
                    let arrives = b.traced;
                    fill(b, sample, (lit, traced & arrives), &mean);
                }
            }
        }
    }

    /// The terms of `incident` at the hits, added to the unshadowed parts (if `ALL`), with the
    /// lanes the light arrives at and those whose shadow ray is traced.
    #[inline(always)]
    fn unshadowed<const ALL: bool>(
        &mut self,
        incident: &Incidence<f32x16>,
        hits: &Hits,
        cast: bool,
    ) -> (Terms<f32x16>, u32, u32) {
        let lit = f32x16::bits(incident.arrives) & hits.found;
        let t = hits.terms(incident);
        self.add_unshadowed::<ALL>(&masked(lit, &t));
        (t, lit, traced_lanes(cast, &t, lit))
    }

    /// Adds a light's unshadowed terms to the sample's sums (if `ALL`).
    #[inline(always)]
    fn add_unshadowed<const ALL: bool>(&mut self, t: &Terms<f32x16>) {
        if ALL {
            add(
                &mut self.sample[Part::UnshadowedDiffuse.index()],
                &t.diffuse,
            );
            add(
                &mut self.sample[Part::UnshadowedSpecular.index()],
                &t.specular,
            );
        }
    }
}

/// The lit lanes where the light adds something, if it casts shadows: those whose shadow ray
/// is traced.
#[inline(always)]
fn traced_lanes(cast: bool, t: &Terms<f32x16>, lit: u32) -> u32 {
    if cast {
        f32x16::bits(t.contributes()) & lit
    } else {
        0
    }
}

/// No diffuse and no specular term.
pub(crate) const NO_TERMS: Terms<f32x16> = Terms {
    diffuse: [f32x16::ZERO; 3],
    specular: [f32x16::ZERO; 3],
};

/// The terms in the lanes of `mask`, +0 elsewhere.
#[inline(always)]
pub(crate) fn masked(mask: u32, t: &Terms<f32x16>) -> Terms<f32x16> {
    let on = lane_mask(mask);
    Terms {
        diffuse: v3::only(on, &t.diffuse),
        specular: v3::only(on, &t.specular),
    }
}

/// Adds `t` to `sum`, term by term.
#[inline(always)]
pub(crate) fn add_terms(sum: &mut Terms<f32x16>, t: &Terms<f32x16>) {
    add(&mut sum.diffuse, &t.diffuse);
    add(&mut sum.specular, &t.specular);
}

/// The mean of `n` samples' summed terms: the sum times 1/n.
#[inline(always)]
pub(crate) fn mean_of(sum: &Terms<f32x16>, n: u32) -> Terms<f32x16> {
    let inv = f32x16::splat(1.0 / n as f32);
    Terms {
        diffuse: v3::scale(&sum.diffuse, inv),
        specular: v3::scale(&sum.specular, inv),
    }
}

/// The terms times a sample's weight `w`.
#[inline(always)]
fn weighted(t: &Terms<f32x16>, w: f32) -> Terms<f32x16> {
    let w = f32x16::splat(w);
    Terms {
        diffuse: v3::scale(&t.diffuse, w),
        specular: v3::scale(&t.specular, w),
    }
}

/// A batch's light, sample index, sample count, weight and mode; its lanes; its contribution.
#[inline(always)]
fn fill(
    b: &mut ShadowBatch,
    (light, index, samples, weight, mode): (usize, u32, u32, f32, Illumination),
    (lit, traced): (u32, u32),
    t: &Terms<f32x16>,
) {
    (b.light, b.index, b.samples, b.weight, b.mode) = (light, index, samples, weight, mode);
    (b.lit, b.traced) = (lit, traced);
    (b.diffuse, b.specular) = (t.diffuse, t.specular);
}

/// The batch's shadow rays towards the light as `incident` sees it (its traced lanes): from the
/// hits offset off their surfaces, stopping short of the light.
#[inline(always)]
fn aim(b: &mut ShadowBatch, hits: &Hits, incident: &Incidence<f32x16>) {
    if b.traced == 0 {
        return;
    }
    let origins = offset_ray_origins(&hits.surface.position, hits.geometric, &incident.l);
    b.rays.origins = v3::arrays(&origins);
    b.rays.directions = v3::arrays(&incident.l);
    b.rays.len = PACKET;
    b.reach = incident.distance.to_array().map(shadow_reach);
}
