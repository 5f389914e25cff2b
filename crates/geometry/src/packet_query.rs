//! The packet queries: closest hits and occlusion of up to [`PACKET`] rays at a time, given as
//! rays or as rows ([`RayPacket`]), each lane answering exactly what a single ray does. A
//! closest-hit packet whose rays share their direction signs is walked against its bounds
//! ([`FrustumWalk`]), any other by per-lane entries ([`Bvh::packet_walk`]).

use crate::PACKET;
use crate::bvh::Bvh;
use crate::frustum::Frustum;
use crate::hit::RayHit;
#[cfg(any(test, feature = "testing"))]
use crate::hit::{Hit, Ray};
use crate::lane_reduce::lanes_max;
use crate::near_far::{NearStack, SLOTS};
use crate::packet::{Packet, RayPacket};
use crate::packet_leaf::{FoundRows, Nearest, hand_out};
use crate::packet_walk::{Blocks, EveryHit, FrustumWalk};
use crate::walk::walk;
use lanes::mask::first;

impl Bvh {
    /// The closest hit of each ray of `rays` below `rays.len` with t in [t_min, t_max], handed to
    /// `each` with the lane's index (`None` for a miss or an invalid ray): the kernel's answer
    /// (Embree's `rtcIntersect16`), for every lane exactly what [`Bvh::intersect`] returns, up to
    /// the choice between triangles hit at the same distance.
    pub fn intersect_rows(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        mut each: impl FnMut(usize, Option<RayHit>),
    ) {
        hand_out(
            &self.camera_rows(rays, t_min, t_max, u32::MAX),
            rays.len,
            |i, f| each(i, f.map(|f| self.ray_hit(&f))),
        );
    }

    /// Whether the rays of `rays` in the lanes of `used` meet a triangle with t in
    /// [0, `t_max[i]`]: bit i is set when ray i is occluded, exactly what [`Bvh::occluded`]
    /// returns for it. Lanes outside `used`, or from `rays.len` on, are not traced and read 0.
    pub fn occluded_rows(&self, rays: &RayPacket, t_max: [f32; PACKET], used: u32) -> u32 {
        let mut p = Packet::of_rows::<false>(self, rays, 0.0, t_max, used);
        self.packet_any(&mut p)
    }

    /// The closest hits of a packet's lanes of `used` below `rays.len`, as rows.
    pub(crate) fn camera_rows(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        used: u32,
    ) -> FoundRows {
        let p = Packet::of_rows::<true>(self, rays, t_min, [t_max; PACKET], used);
        let mut rows = self.packed_rows(p, t_min);
        rows.found &= first(rays.len) & used;
        rows
    }

    /// Traces a closest-hit packet and gives its lanes' nearest hits as rows.
    #[inline(always)]
    fn packed_rows(&self, mut p: Packet, t_min: f32) -> FoundRows {
        let mut best = Nearest::NONE;
        if p.valid != 0 {
            match Frustum::new(&p.range, t_min, self.wide().coordinate_bound) {
                Some(f) => {
                    let reach = lanes_max(p.t_max);
                    let mut w = FrustumWalk {
                        p: &mut p,
                        f: &f,
                        best: &mut best,
                        reach,
                    };
                    let mut slots = SLOTS;
                    walk::<_, false>(self, &mut w, &mut NearStack::new(&mut slots), 0);
                }
                None => {
                    self.packet_walk::<false>(&mut p, &mut best);
                }
            }
        }
        FoundRows {
            found: !best.fresh.to_bitmask() & first(PACKET),
            slot: best.slot.to_array().map(f32::to_bits),
            t: p.t_max,
            b1: best.b1,
            b2: best.b2,
        }
    }
}

impl Bvh {
    /// The occluded lanes of an any-hit packet (none when no lane is valid).
    #[inline(always)]
    fn packet_any(&self, p: &mut Packet) -> u32 {
        self.packet_any_with(p, &mut EveryHit)
    }

    /// The lanes of an any-hit packet that `blocks` stops (none when no lane is valid).
    #[inline(always)]
    pub(crate) fn packet_any_with<B: Blocks>(&self, p: &mut Packet, blocks: &mut B) -> u32 {
        if p.valid == 0 {
            return 0;
        }
        let mut unused = Nearest::NONE;
        self.packet_walk_with::<true, _>(p, &mut unused, blocks)
    }
}

/// Slices of rays traced as packets, for tests that compare them with single rays.
#[cfg(any(test, feature = "testing"))]
impl Bvh {
    /// [`Bvh::intersect_rows`] of `rays` cut into packets of [`PACKET`], into `out`.
    pub fn intersect_packet(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        out: &mut [Option<RayHit>],
    ) {
        assert_eq!(rays.len(), out.len(), "one result per ray");
        for (rays, out) in rays.chunks(PACKET).zip(out.chunks_mut(PACKET)) {
            self.intersect_rows(&RayPacket::from_rays(rays), t_min, t_max, |i, h| out[i] = h);
        }
    }

    /// [`Bvh::intersect_packet`] with each hit described as [`Bvh::closest_hit`] describes it.
    pub fn closest_hit_packet(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        out: &mut [Option<Hit>],
    ) {
        assert_eq!(rays.len(), out.len(), "one result per ray");
        for (rays, out) in rays.chunks(PACKET).zip(out.chunks_mut(PACKET)) {
            self.closest_hit_camera(&RayPacket::from_rays(rays), t_min, t_max, out);
        }
    }

    /// The hits of a [`RayPacket`]'s lanes described one by one, into `out`.
    pub fn closest_hit_camera(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        out: &mut [Option<Hit>],
    ) {
        assert_eq!(out.len(), rays.len, "one result per ray");
        hand_out(
            &self.camera_rows(rays, t_min, t_max, u32::MAX),
            rays.len,
            |i, f| out[i] = f.map(|f| self.describe_hit(&rays.ray(i), &f)),
        );
    }

    /// [`Bvh::occluded_rows`] of `rays` cut into packets of [`PACKET`], into `out`.
    pub fn occluded_packet(&self, rays: &[Ray], t_max: &[f32], out: &mut [bool]) {
        assert!(
            rays.len() == out.len() && rays.len() == t_max.len(),
            "one t_max and result per ray"
        );
        let chunks = rays.chunks(PACKET).zip(t_max.chunks(PACKET));
        for ((rays, t_max), out) in chunks.zip(out.chunks_mut(PACKET)) {
            let mut reach = [0.0; PACKET];
            reach[..t_max.len()].copy_from_slice(t_max);
            let occluded = self.occluded_rows(&RayPacket::from_rays(rays), reach, u32::MAX);
            for (i, o) in out.iter_mut().enumerate() {
                *o = occluded & (1 << i) != 0;
            }
        }
    }
}
