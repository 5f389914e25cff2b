//! A packet's rays bounded together (Embree's frustum traversal of coherent packets): when every
//! ray of a packet has the same direction sign on each axis, one slab test of the eight child
//! boxes, as cheap as a single ray's, answers whether any ray of the packet can enter each child.
//! Per axis a, with the origins o in [o_lo, o_hi] and reciprocal directions r in [r_lo, r_hi]
//! over the packet, the distance (P − o)·r to a plane P is bilinear in (o, r), so its extremes
//! over the packet lie at the corners of that box:
//!
//! - entry bound: min((P_near − o*)·r_lo, (P_near − o*)·r_hi), o* = o_hi if r > 0 else o_lo,
//! - exit bound: max((P_far − o†)·r_lo, (P_far − o†)·r_hi), o† = o_lo if r > 0 else o_hi,
//!
//! each widened by 2⁻²⁰·(max |P| + max |o|)·max |r| (max |P| over the whole tree), more than the
//! rounding of these products and of the per-ray test together. A child is entered when
//! max(entry bounds, t_min) ≤ min(exit bounds, max t_max)·(1 + 2γ₃): every child that some ray
//! enters passes. The bounds only choose which children the rays are then tested against one by
//! one, so every ray still gets exactly its own answer.

use crate::wide::{Node8, ROBUST, WIDTH};
use wide::f32x8;

/// Reciprocal directions beyond this size (near-zero direction components) make the bounds
/// overflow: such packets are traced ray by ray in SIMD instead.
const HUGE_RECIP: f32 = 1e20;
/// Bounds are only formed while every slab distance stays below this (absurdly large scenes are
/// traced ray by ray in SIMD instead).
const MAX_DISTANCE: f32 = 1e30;
/// The margin's factor, 2⁻²⁰.
const MARGIN: f32 = 1.0 / (1u32 << 20) as f32;

/// The bounds of a packet's rays, broadcast for slab tests of eight boxes.
pub(crate) struct Frustum {
    /// Per axis, the plane all rays meet first and the one they leave by.
    near_plane: [usize; 3],
    far_plane: [usize; 3],
    /// The origin corner of the entry bound (o*) and of the exit bound (o†).
    o_near: [f32x8; 3],
    o_far: [f32x8; 3],
    r_lo: [f32x8; 3],
    r_hi: [f32x8; 3],
    /// 2⁻²⁰·(max |P| + max |o|)·max |r|, per axis.
    slack: [f32x8; 3],
    t_min: f32x8,
}

/// The smallest and largest origin and direction component of a packet's rays, per axis.
#[derive(Clone, Copy)]
pub(crate) struct RayRange {
    /// Origins: `o[a] = [lo, hi]`.
    pub o: [[f32; 2]; 3],
    /// Directions: `d[a] = [lo, hi]`.
    pub d: [[f32; 2]; 3],
}

impl RayRange {
    /// The range of no rays.
    pub const EMPTY: RayRange = RayRange {
        o: [[f32::INFINITY, f32::NEG_INFINITY]; 3],
        d: [[f32::INFINITY, f32::NEG_INFINITY]; 3],
    };

    /// Widens the range to hold a ray (finite: no NaN to order). The packets' ranges are
    /// gathered sixteen lanes at once; this is the one-by-one rule they must match.
    #[cfg(test)]
    pub fn add(&mut self, origin: glam::Vec3, direction: glam::Vec3) {
        let widen = |r: &mut [f32; 2], x: f32| {
            r[0] = if x < r[0] { x } else { r[0] };
            r[1] = if x > r[1] { x } else { r[1] };
        };
        for a in 0..3 {
            widen(&mut self.o[a], origin[a]);
            widen(&mut self.d[a], direction[a]);
        }
    }
}

impl Frustum {
    /// The bounds of rays in `range` starting at `t_min`, in a tree whose planes lie within
    /// `coordinate_bound`; `None` when the rays differ in a direction sign, a direction
    /// component is so near zero that its reciprocal would overflow the bounds, or the slab
    /// distances could reach [`MAX_DISTANCE`].
    pub fn new(range: &RayRange, t_min: f32, coordinate_bound: [f32; 3]) -> Option<Self> {
        let splat = f32x8::splat;
        let mut f = Frustum {
            near_plane: [0; 3],
            far_plane: [0; 3],
            o_near: [splat(0.0); 3],
            o_far: [splat(0.0); 3],
            r_lo: [splat(0.0); 3],
            r_hi: [splat(0.0); 3],
            slack: [splat(0.0); 3],
            t_min: splat(t_min),
        };
        for (a, &bound) in coordinate_bound.iter().enumerate() {
            let ([o_lo, o_hi], [d_lo, d_hi]) = (range.o[a], range.d[a]);
            // One sign for all (−0.0 fails both), and |1/d| below HUGE_RECIP.
            let positive = d_lo >= 1.0 / HUGE_RECIP;
            if !positive && d_hi > -1.0 / HUGE_RECIP {
                return None;
            }
            // 1/d falls as d rises on either side of zero, and rounding keeps that order; the
            // rays' reciprocals are these same divisions.
            let (r_lo, r_hi) = (1.0 / d_hi, 1.0 / d_lo);
            let neg = usize::from(!positive);
            f.near_plane[a] = 2 * a + neg;
            f.far_plane[a] = 2 * a + 1 - neg;
            let (o_near, o_far) = if positive { (o_hi, o_lo) } else { (o_lo, o_hi) };
            f.o_near[a] = splat(o_near);
            f.o_far[a] = splat(o_far);
            f.r_lo[a] = splat(r_lo);
            f.r_hi[a] = splat(r_hi);
            let o_abs = o_lo.abs().max(o_hi.abs());
            let r_abs = r_lo.abs().max(r_hi.abs());
            // Every product (P − o)·r stays below this, so no bound overflows into ∞ − ∞.
            // (Finite rays and tree: the product is a number, perhaps ∞, never NaN.)
            let reach = (bound + o_abs) * r_abs;
            if reach >= MAX_DISTANCE {
                return None;
            }
            f.slack[a] = splat(MARGIN * reach);
        }
        Some(f)
    }

    /// Which children of `node` some ray may enter before `t_max` (the largest over the rays),
    /// and a lower bound of each child's entry distance over the rays.
    #[inline(always)]
    pub fn hit(&self, node: &Node8, t_max: f32) -> (u32, [f32; WIDTH]) {
        let mut near = self.t_min;
        let mut far = f32x8::splat(t_max);
        for a in 0..3 {
            let dn = node.planes(self.near_plane[a]) - self.o_near[a];
            let df = node.planes(self.far_plane[a]) - self.o_far[a];
            let entry = (dn * self.r_lo[a]).fast_min(dn * self.r_hi[a]) - self.slack[a];
            let exit = (df * self.r_lo[a]).fast_max(df * self.r_hi[a]) + self.slack[a];
            near = near.fast_max(entry);
            far = far.fast_min(exit);
        }
        let mask = near.simd_le(far * f32x8::splat(ROBUST));
        (mask.to_bitmask() & node.used(), near.to_array())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wide::SlabRay;
    use glam::{Vec3, Vec3A};

    /// Every child box that one of the rays enters by its own slab test also passes the
    /// packet's bounds: random packets (tight and spread origins, narrow and wide cones, all
    /// eight octants) against random boxes near them.
    #[test]
    fn the_bounds_pass_every_box_a_ray_enters() {
        let mut f = crate::test_rng::signed_uniforms(7);
        let (mut entered, mut passed, mut packets) = (0u32, 0u32, 0u32);
        for trial in 0..3000 {
            let spread = [0.0, 0.01, 0.5][trial % 3];
            let cone = [0.02, 0.3][trial % 2];
            let centre = Vec3::new(f(), f(), f()) * 3.0;
            let axis = Vec3::new(f(), f(), f()).normalize_or(Vec3::X);
            let rays: Vec<(Vec3, Vec3)> = (0..16)
                .map(|_| {
                    let o = centre + Vec3::new(f(), f(), f()) * spread;
                    let d = (axis + Vec3::new(f(), f(), f()) * cone).normalize_or(axis);
                    (o, d)
                })
                .collect();
            let mut range = RayRange::EMPTY;
            rays.iter().for_each(|&(o, d)| range.add(o, d));
            let mut node = Node8::empty();
            for slot in 0..WIDTH {
                // Boxes along the packet's way, of every size.
                let c = centre + axis * (f() * 4.0 + 2.0) + Vec3::new(f(), f(), f()) * 0.5;
                let h = Vec3::new(f().abs(), f().abs(), f().abs()) * [0.01, 0.1, 1.0][slot % 3];
                node.set(slot, Vec3A::from(c - h), Vec3A::from(c + h), slot as u32);
            }
            let bound = node.coordinate_bound();
            let Some(frustum) = Frustum::new(&range, 0.0, bound) else {
                continue;
            };
            packets += 1;
            let t_max = if trial % 4 == 0 { 3.0 } else { f32::INFINITY };
            let by_rays = rays.iter().fold(0, |m, &(o, d)| {
                m | node.hit(&SlabRay::new(o, d, 0.0, t_max)).0
            });
            let by_bounds = frustum.hit(&node, t_max).0;
            assert_eq!(
                by_rays & !by_bounds,
                0,
                "trial {trial}: a box a ray enters was culled"
            );
            entered += by_rays.count_ones();
            passed += by_bounds.count_ones();
        }
        assert!(packets > 2000 && entered > 1000, "{packets} {entered}");
        // Mixed signs, a direction along a plane, or distances near f32's limit: no bounds.
        let mut mixed = RayRange::EMPTY;
        mixed.add(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.5));
        mixed.add(Vec3::ZERO, Vec3::new(-1.0, 0.5, 0.5));
        assert!(Frustum::new(&mixed, 0.0, [1.0; 3]).is_none());
        let mut flat = RayRange::EMPTY;
        flat.add(Vec3::ZERO, Vec3::new(1.0, 0.0, 0.5));
        assert!(Frustum::new(&flat, 0.0, [1.0; 3]).is_none());
        let mut far = RayRange::EMPTY;
        far.add(Vec3::splat(1e35), Vec3::new(0.5, 0.5, 0.5));
        assert!(Frustum::new(&far, 0.0, [1e35; 3]).is_none());
        assert!(Frustum::new(&far, 0.0, [1.0; 3]).is_none());
        let mut fine = RayRange::EMPTY;
        fine.add(Vec3::ONE, Vec3::new(0.5, -0.5, 0.5));
        assert!(Frustum::new(&fine, 0.0, [10.0; 3]).is_some());
        // Conservative, but not vacuous: the bounds cull boxes no ray enters.
        assert!(passed < packets * WIDTH as u32, "{passed}");
    }
}
