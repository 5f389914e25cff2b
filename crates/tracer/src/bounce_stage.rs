//! The bounce stage (Whitted's recursion, as pbrt's and POV-Ray's ray tracers do it): at a
//! batch's hits on surfaces with kr or kt, the mirror and refracted rays ([`lighting::split`]:
//! Snell's law, total internal reflection, the Fresnel term where asked) are queued as new
//! batches of the same tile, lane k still pixel k, each lane's weight the batch's times the
//! share its surface sends that way. A lane goes on only while its weight reaches the
//! `bailout` in some channel and its depth stays within `max_depth`; the rest are counted by
//! the rule that stopped them. Rays start off the surface on their own side of it
//! ([`geometry::offset_ray_origins`]); the refracted batch is queued first, so that the mirror
//! batch (and all it sends on) is traced first, as a recursive tracer would. A camera sample
//! follows at most [`BRANCH_BUDGET`] secondary rays per pixel, taken in the recursion's order,
//! so that no scene (glass with a bailout of 0, say, where both rays of every hit go on) makes
//! the tree of rays grow without bound; the rays refused are counted too.

use crate::batch::{Purpose, RayBatch};
use crate::stats::RayCounts;
use crate::tile::{Frame, Tile, shared_material};
use geometry::{HitRows, PACKET, RayPacket, offset_ray_origins};
use glam::Vec3;
use lanes::{Float, V3, lane_mask, lanes, v3};
use lighting::{Interface, Optics, split};
use wide::f32x16;

/// Secondary rays a pixel's camera sample may follow.
pub(crate) const BRANCH_BUDGET: u32 = 256;

/// The kr, kt, ior and Fresnel choice of each hit lane's material, and the lanes whose
/// material sends rays on (kr or kt > 0).
fn optics(frame: &Frame, hits: &HitRows) -> (Optics<f32x16>, u32) {
    let materials = &frame.scene.materials;
    let sends = |m: &lighting::Material| m.kr != Vec3::ZERO || m.kt != Vec3::ZERO;
    if let Some(id) = shared_material(hits) {
        let m = &materials[id as usize];
        return (Optics::of(m), if sends(m) { hits.found } else { 0 });
    }
    let mut rows = [[[0.0f32; PACKET]; 3]; 2];
    let mut ior = [1.0f32; PACKET];
    let (mut fresnel, mut on) = (0u32, 0u32);
    for k in lanes(hits.found) {
        let m = &materials[hits.material[k] as usize];
        for (row, v) in rows.iter_mut().zip([m.kr, m.kt]) {
            (row[0][k], row[1][k], row[2][k]) = (v.x, v.y, v.z);
        }
        ior[k] = m.ior;
        fresnel |= u32::from(m.fresnel) << k;
        on |= u32::from(sends(m)) << k;
    }
    let [kr, kt] = rows.map(|r| v3::rows(&r));
    let optics = Optics {
        kr,
        kt,
        ior: f32x16::new(ior),
        fresnel: lane_mask(fresnel),
    };
    (optics, on)
}

/// The lanes of `mask` whose weight reaches `bailout` in some channel.
fn heavy(weight: &V3<f32x16>, bailout: f32, mask: u32) -> u32 {
    let max = weight[0].max(weight[1]).max(weight[2]);
    f32x16::bits(max.ge(f32x16::splat(bailout))) & mask
}

/// The lanes of `mask` with some channel above zero.
fn nonzero(share: &V3<f32x16>, mask: u32) -> u32 {
    let max = share[0].max(share[1]).max(share[2]);
    f32x16::bits(max.gt(f32x16::ZERO)) & mask
}

impl Tile {
    /// The bounce stage of a traced and shaded batch: queues its mirror and refracted batches
    /// (the module's rules), counting the lanes stopped by depth or weight.
    pub(crate) fn bounce(&mut self, frame: &Frame, batch: &RayBatch, counts: &mut RayCounts) {
        let settings = frame.options.settings;
        let hits = &self.hits;
        let (optics, on) = optics(frame, hits);
        if on == 0 {
            return;
        }
        let direction = v3::rows(&batch.rays.directions);
        let geometric = v3::rows(&hits.geometric_normal);
        let position = v3::rows(&hits.position);
        let at = Interface {
            direction,
            normal: v3::rows(&hits.shading_normal),
            entering: v3::dot(&direction, &geometric).lt(f32x16::ZERO),
        };
        let s = split(&at, &optics);
        let refracts = on & !f32x16::bits(s.total);
        let depth = batch.depth + 1;
        // The rules, mirror ray first (as the recursion takes them), then queued refracted
        // batch first, so that the mirror batch is taken next.
        let mut go = [0u32; 2];
        for (b, (share, lanes_on)) in [(&s.kr, on), (&s.kt, refracts)].into_iter().enumerate() {
            let weight = v3::mul(&batch.weight, share);
            let live = nonzero(share, lanes_on);
            let heavy = heavy(&weight, settings.bailout, live);
            counts.stopped_bailout += u64::from((live & !heavy).count_ones());
            if depth > settings.max_depth {
                counts.stopped_depth += u64::from(heavy.count_ones());
                continue;
            }
            for k in lanes(heavy) {
                if self.followed[k] < BRANCH_BUDGET {
                    self.followed[k] += 1;
                    go[b] |= 1 << k;
                } else {
                    counts.stopped_budget += 1;
                }
            }
        }
        for (purpose, dir, share, go) in [
            (Purpose::Refracted, &s.refracted, &s.kt, go[1]),
            (Purpose::Reflected, &s.reflected, &s.kr, go[0]),
        ] {
            if go == 0 {
                continue;
            }
            let weight = v3::mul(&batch.weight, share);
            let origins = offset_ray_origins(&position, &geometric, dir);
            self.pending.push(RayBatch {
                rays: RayPacket {
                    origins: v3::arrays(&origins),
                    directions: v3::arrays(dir),
                    len: PACKET,
                },
                used: go,
                weight: v3::only(lane_mask(go), &weight),
                pixel: batch.pixel,
                sample: batch.sample,
                purpose,
                depth,
                cone: self.cone_at_hit,
                branch: match batch.branch {
                    Purpose::Camera => purpose,
                    branch => branch,
                },
            });
        }
    }
}
