//! Ray packets: up to [`PACKET`] coherent rays (a 4×4 tile of camera rays, or shadow rays
//! towards one light) traced through the eight-wide BVH together, one ray per SIMD lane
//! (Wald et al. 2001; Embree's `rtcIntersect16`). Each node is fetched once for the whole packet
//! and each child box is slab-tested against all sixteen rays at once; a triangle is tested
//! against all rays at once with the same Möller–Trumbore arithmetic, in the same order, as the
//! single-ray test, so every lane gets exactly the single-ray answer. A pending node keeps each
//! lane's entry distance, so lanes that found a nearer hit meanwhile skip it. Closest-hit
//! packets whose rays share their direction signs (camera tiles, nearly all of them) test each
//! node once against the packet's bounds instead ([`crate::frustum`], Embree's traversal of
//! coherent packets) and every leaf reached ray by ray; occlusion packets keep the per-ray box
//! tests (their origins spread over a surface, and the bounds culled too little to pay).
//!
//! This file holds the packet types; the traversal is in [`crate::packet_walk`], the leaf
//! kernels in [`crate::packet_leaf`], the public queries in [`crate::packet_query`].

use crate::PACKET;
use crate::bvh::{Bvh, Query};
use crate::frustum::RayRange;
use crate::hit::Ray;
use crate::lane_reduce::{ALL, range_of};
use crate::wide::{Node8, ROBUST};
use glam::Vec3;
use lanes::lane_mask;
use lanes::mask::first;
use wide::f32x16;

/// Up to [`PACKET`] rays in structure-of-arrays form (Embree's `RTCRay16` layout), as a camera
/// makes them for a tile sixteen lanes at once: traced without first being gathered from one
/// [`Ray`] each. Lanes from `len` on are unused.
#[derive(Clone, Copy, Debug)]
pub struct RayPacket {
    /// x, y and z of each lane's origin.
    pub origins: [[f32; PACKET]; 3],
    /// x, y and z of each lane's direction.
    pub directions: [[f32; PACKET]; 3],
    /// How many lanes hold rays.
    pub len: usize,
}

impl RayPacket {
    /// No rays.
    pub const EMPTY: RayPacket = RayPacket {
        origins: [[0.0; PACKET]; 3],
        directions: [[0.0; PACKET]; 3],
        len: 0,
    };

    /// `len` rays from one origin along `directions`.
    #[inline(always)]
    pub fn from_origin(origin: Vec3, directions: [[f32; PACKET]; 3], len: usize) -> Self {
        RayPacket {
            // Written a row at a time: a row stored lane by lane stalls the wide load of it.
            origins: origin.to_array().map(|c| f32x16::splat(c).to_array()),
            directions,
            len,
        }
    }

    /// Up to [`PACKET`] rays gathered into rows; lanes from `rays.len()` on are zero and unused.
    pub fn from_rays(rays: &[Ray]) -> Self {
        assert!(rays.len() <= PACKET, "at most {PACKET} rays in a packet");
        let mut p = RayPacket {
            len: rays.len(),
            ..RayPacket::EMPTY
        };
        for (i, ray) in rays.iter().enumerate() {
            for a in 0..3 {
                p.origins[a][i] = ray.origin[a];
                p.directions[a][i] = ray.direction[a];
            }
        }
        p
    }

    /// Lane `i`'s ray.
    pub fn ray(&self, i: usize) -> Ray {
        let lane = |rows: &[[f32; PACKET]; 3]| Vec3::new(rows[0][i], rows[1][i], rows[2][i]);
        Ray::new(lane(&self.origins), lane(&self.directions))
    }
}

/// Sixteen rays in structure-of-arrays form with their intervals.
pub(crate) struct Packet {
    pub o: [f32x16; 3],
    pub d: [f32x16; 3],
    inv: [f32x16; 3],
    neg_o_inv: [f32x16; 3],
    pub t_min: f32x16,
    /// Per lane: the interval's end, shrunk to the nearest hit so far (−∞ for an unused lane).
    pub t_max: f32x16,
    /// Lanes holding a valid ray.
    pub valid: u32,
    /// The origins and directions of the valid rays (empty unless asked for).
    pub range: RayRange,
}

impl Packet {
    /// The rays of a [`RayPacket`] in the lanes of `used` (below `rays.len`), lane i with t in
    /// [t_min, `t_max[i]`]; invalid rays and missing lanes never hit anything. With `RANGE`, also
    /// gathers the valid rays' [`RayRange`] (the frustum test needs it, occlusion packets do not).
    pub fn of_rows<const RANGE: bool>(
        bvh: &Bvh,
        rays: &RayPacket,
        t_min: f32,
        t_max: [f32; PACKET],
        used: u32,
    ) -> Self {
        assert!(rays.len <= PACKET, "at most {PACKET} rays in a packet");
        let ([ox, oy, oz], [dx, dy, dz]) = (rays.origins, rays.directions);
        let lanes = [ox, oy, oz, dx, dy, dz, t_max];
        Self::from_rows::<RANGE>(bvh, &lanes, used & first(rays.len), t_min)
    }

    /// The packet of the lanes of `lanes` (origin, direction, t_max rows) set in `used`.
    #[inline(always)]
    fn from_rows<const RANGE: bool>(
        bvh: &Bvh,
        lanes: &[[f32; PACKET]; 7],
        used: u32,
        t_min: f32,
    ) -> Self {
        let v = |k: usize| f32x16::new(lanes[k]);
        let (o, d, t_max) = ([v(0), v(1), v(2)], [v(3), v(4), v(5)], v(6));
        // Bvh::query, sixteen at a time: a finite origin and direction, a direction that is
        // not zero, and 0 ≤ t_min ≤ t_max (false for NaN).
        let finite = |x: &f32x16| x.abs().simd_lt(f32x16::splat(f32::INFINITY));
        let ok = o.iter().chain(&d).fold(ALL, |m, x| m & finite(x))
            & (d[0].simd_ne(f32x16::ZERO)
                | d[1].simd_ne(f32x16::ZERO)
                | d[2].simd_ne(f32x16::ZERO))
            & t_max.simd_ge(f32x16::splat(t_min));
        let valid = if t_min >= 0.0 && !bvh.wide().groups.is_empty() {
            ok.to_bitmask() & used
        } else {
            0
        };
        let keep = lane_mask(valid);
        let range = if RANGE {
            range_of(&o, &d, valid, keep)
        } else {
            RayRange::EMPTY
        };
        // A lane without a valid ray: direction (1, 1, 1) and the empty interval [∞, −∞].
        let o = o.map(|x| keep.bitselect(x, f32x16::ZERO));
        let d = d.map(|x| keep.bitselect(x, f32x16::ONE));
        let t_min = keep.bitselect(f32x16::splat(t_min), f32x16::splat(f32::INFINITY));
        let t_max = keep.bitselect(t_max, f32x16::splat(f32::NEG_INFINITY));
        // crate::wide::safe_recip, sixteen at a time.
        let inv = d.map(|d| {
            let tiny = d.abs().simd_lt(f32x16::splat(1e-30));
            let signed_huge = f32x16::splat(1e30) | (d & f32x16::splat(-0.0));
            tiny.bitselect(signed_huge, f32x16::ONE / d)
        });
        Packet {
            neg_o_inv: [0, 1, 2].map(|a| -o[a] * inv[a]),
            o,
            d,
            inv,
            t_min,
            t_max,
            valid,
            range,
        }
    }

    /// Lane `i` as a single-ray query with its current interval.
    pub fn query(&self, i: usize) -> Query {
        let lane = |v: &f32x16| v.as_array()[i];
        Query {
            origin: Vec3::new(lane(&self.o[0]), lane(&self.o[1]), lane(&self.o[2])),
            direction: Vec3::new(lane(&self.d[0]), lane(&self.d[1]), lane(&self.d[2])),
            tmin: lane(&self.t_min),
            tmax: lane(&self.t_max),
        }
    }

    /// Each lane's entry distance into child `slot` of `node`, and the lanes that enter it
    /// within their interval. Directions differ in sign across a packet, so min/max per axis.
    #[inline(always)]
    pub fn enter(&self, node: &Node8, slot: usize) -> (u32, f32x16) {
        let mut near = self.t_min;
        let mut far = self.t_max;
        for a in 0..3 {
            let [lo, hi] = node.slab(a, slot);
            let t0 = f32x16::splat(lo).mul_add(self.inv[a], self.neg_o_inv[a]);
            let t1 = f32x16::splat(hi).mul_add(self.inv[a], self.neg_o_inv[a]);
            near = near.fast_max(t0.fast_min(t1));
            far = far.fast_min(t0.fast_max(t1));
        }
        (near.simd_le(far * f32x16::splat(ROBUST)).to_bitmask(), near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneGeometry;

    /// Rays with every kind of trouble a packet must refuse lane by lane (NaN, infinities, a
    /// zero direction, an empty interval) and axis-aligned ones, whose ±0 components test the
    /// range's choice between equal extremes.
    fn awkward_rays(seed: u64) -> Vec<(Ray, f32)> {
        let mut f = crate::test_rng::signed_uniforms(seed);
        let mut pick = |choices: &[f32]| {
            let u = (f() * 0.5 + 0.5) * choices.len() as f32;
            choices[(u as usize).min(choices.len() - 1)]
        };
        let odd = [0.0, -0.0, 0.5, -2.0, 1.0, f32::NAN, f32::INFINITY, 3.0];
        (0..PACKET)
            .map(|_| {
                let mut c = || pick(&odd);
                let ray = Ray::new(Vec3::new(c(), c(), c()), Vec3::new(c(), c(), c()));
                (ray, pick(&[f32::INFINITY, 5.0, -1.0, f32::NAN]))
            })
            .collect()
    }

    #[test]
    fn packing_refuses_the_lanes_a_single_ray_refuses_and_ranges_match_one_by_one() {
        let mut g = SceneGeometry::new();
        g.add("s", &crate::primitives::icosphere(1.0, 1), 0);
        let bvh = Bvh::new(g).unwrap();
        let mut seen_valid = 0;
        for seed in 0..400 {
            let rays = awkward_rays(seed);
            let n = 1 + seed as usize % PACKET;
            let (mut rays, t_max): (Vec<Ray>, Vec<f32>) = rays[..n].iter().copied().unzip();
            if seed % 3 == 0 {
                // One origin for the whole packet, as a camera's (its rows take a shortcut).
                let o = rays[seed as usize / 3 % n].origin;
                rays.iter_mut().for_each(|r| r.origin = o);
            }
            for t_min in [0.0, 0.5, -1.0] {
                let reach = std::array::from_fn(|i| t_max.get(i).copied().unwrap_or(0.0));
                let p = Packet::of_rows::<true>(
                    &bvh,
                    &RayPacket::from_rays(&rays),
                    t_min,
                    reach,
                    u32::MAX,
                );
                let mut want = RayRange::EMPTY;
                for (i, ray) in rays.iter().enumerate() {
                    let ok = bvh.accepts(ray, t_min, t_max[i]);
                    assert_eq!(
                        p.valid & (1 << i) != 0,
                        ok,
                        "{ray:?} [{t_min}, {}]",
                        t_max[i]
                    );
                    if ok {
                        want.add(ray.origin, ray.direction);
                        seen_valid += 1;
                    }
                }
                let bits = |r: &RayRange| [r.o, r.d].map(|a| a.map(|b| b.map(f32::to_bits)));
                assert_eq!(bits(&p.range), bits(&want), "seed {seed}");
                // Refused and missing lanes can never enter a box or hit a triangle.
                for i in (0..PACKET).filter(|i| p.valid & (1 << i) == 0) {
                    assert!(p.t_min.as_array()[i] > p.t_max.as_array()[i]);
                }
            }
        }
        assert!(seen_valid > 500, "{seen_valid}");
    }
}
