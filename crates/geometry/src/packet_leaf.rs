//! A packet's leaf kernels: each triangle of a leaf group tested against all sixteen rays at
//! once, with the arithmetic of the single-ray test operation for operation, and the hits taken
//! as the closest-hit query keeps them ([`take_nearest`]) or as the any-hit query does
//! ([`any_in_group`]). A group of one or two triangles is tested twice, a fuller one four
//! times (a padding lane's NaN corners hit nothing); all of a group's tests are made before any
//! hit is taken, so that they overlap instead of each waiting on the branch after the last.

use crate::PACKET;
use crate::bvh::Found;
use crate::lane_reduce::ALL;
use crate::packet::Packet;
use crate::tri4::Tri4;
use crate::triangle::EDGE_TOLERANCE;
use glam::Vec2;
use wide::f32x16;

/// One triangle's test against every ray: the lanes hit (a lane mask), and t, b1, b2.
pub(crate) type LaneHits = (f32x16, f32x16, f32x16, f32x16);

/// Per lane: the nearest hit's barycentrics and where it was found (group · 4 + lane).
pub(crate) struct Nearest {
    pub b1: f32x16,
    pub b2: f32x16,
    /// Lanes without a hit yet (all bits set).
    pub fresh: f32x16,
    /// Per lane, group · 4 + lane as a float's bits (so that it is blended as the other rows).
    pub slot: f32x16,
}

impl Nearest {
    /// No hit in any lane.
    pub const NONE: Nearest = Nearest {
        b1: f32x16::ZERO,
        b2: f32x16::ZERO,
        fresh: ALL,
        slot: f32x16::ZERO,
    };
}

/// The nearest hits of a packet's lanes, as rows: what [`Found`] holds for each lane of `found`.
pub(crate) struct FoundRows {
    /// Bit k set when lane k hit.
    pub found: u32,
    /// Per lane, group · 4 + lane of the triangle hit.
    pub slot: [u32; PACKET],
    /// Per lane, t of the hit.
    pub t: f32x16,
    /// Per lane, the hit's barycentric b1 …
    pub b1: f32x16,
    /// … and b2.
    pub b2: f32x16,
}

/// Hands each of the first `len` lanes' hit in `rows` (or `None`) to `each`, with its index.
#[inline(always)]
pub(crate) fn hand_out(rows: &FoundRows, len: usize, mut each: impl FnMut(usize, Option<Found>)) {
    let t = rows.t.to_array();
    let (b1, b2) = (rows.b1.to_array(), rows.b2.to_array());
    for i in 0..len {
        let f = (rows.found & (1 << i) != 0).then(|| Found {
            t: t[i],
            group: rows.slot[i] as usize / 4,
            lane: rows.slot[i] as usize % 4,
            barycentrics: Vec2::new(b1[i], b2[i]),
        });
        each(i, f);
    }
}

/// One triangle broadcast to all lanes, tested against every ray of the packet: the arithmetic
/// of [`crate::tri4::Tri4::intersect`], operation for operation. Returns the lanes hit within
/// [t_min, t_max] (as a lane mask) and t, b1, b2.
#[inline(always)]
fn intersect_lanes(tri: &[f32; 12], p: &Packet) -> LaneHits {
    let s = |k: usize| f32x16::splat(tri[k]);
    let (v0, e1, e2, ng) = (
        [s(0), s(1), s(2)],
        [s(3), s(4), s(5)],
        [s(6), s(7), s(8)],
        [s(9), s(10), s(11)],
    );
    let dot = |a: &[f32x16; 3], b: &[f32x16; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let c = [v0[0] - p.o[0], v0[1] - p.o[1], v0[2] - p.o[2]];
    let d = &p.d;
    let rr = crate::tri4::cross(d, &c);
    let det = dot(&ng, d);
    let inv_det = f32x16::ONE / det;
    let b1 = dot(&rr, &e2) * inv_det;
    let b2 = dot(&rr, &e1) * inv_det;
    let b0 = f32x16::ONE - b1 - b2;
    let t = dot(&ng, &c) * inv_det;
    let tol = f32x16::splat(-EDGE_TOLERANCE);
    let inside = b1.simd_ge(tol) & b2.simd_ge(tol) & b0.simd_ge(tol) & det.simd_ne(f32x16::ZERO);
    let within = t.simd_ge(p.t_min) & t.simd_le(p.t_max);
    (inside & within, t, b1, b2)
}

/// Takes, in lane order, the hits of group `g`'s triangles that are nearer than each ray's
/// nearest so far; true when some lane took one. `tests` were made against the rays' intervals
/// before any of them was taken: an interval only shrinks, so checking t against the current
/// end again gives what testing the triangles one after another gives. Branch-free: a triangle
/// no lane takes blends nothing (whether a lane takes a hit is hard to predict).
#[inline(always)]
pub(crate) fn take_nearest(
    tests: &[LaneHits],
    g: usize,
    p: &mut Packet,
    best: &mut Nearest,
) -> bool {
    let mut nearer = false;
    for (lane, &(mask, t, b1, b2)) in tests.iter().enumerate() {
        // The first hit may lie exactly at t_max; later ones must be nearer.
        let take = mask & (best.fresh | t.simd_lt(p.t_max));
        nearer |= take.to_bitmask() != 0;
        p.t_max = take.bitselect(t, p.t_max);
        best.b1 = take.bitselect(b1, best.b1);
        best.b2 = take.bitselect(b2, best.b2);
        best.fresh = take.bitselect(f32x16::ZERO, best.fresh);
        let slot = f32x16::splat(f32::from_bits((g * 4 + lane) as u32));
        best.slot = take.bitselect(slot, best.slot);
    }
    nearer
}

/// The tests of a group's triangles against the packet, handed to `take` with the packet: two
/// for a group of one or two triangles, four otherwise.
#[inline(always)]
pub(crate) fn test_group<R>(
    group: &Tri4,
    p: &mut Packet,
    take: impl FnOnce(&[LaneHits], &mut Packet) -> R,
) -> R {
    // The four normals put in memory (black_box), so that each triangle's test broadcasts its
    // three from there, one load each, instead of shuffling them out of a register first:
    // under cachegrind the bunny's primary kernel ran 112.2M instructions without this,
    // 107.1M with it, and 105.4M when the groups stored their normals.
    let ng = std::hint::black_box(group.normals());
    let test = |lane: usize| intersect_lanes(&group.lane(lane, &ng), p);
    if group.is_empty(2) {
        let tests = [test(0), test(1)];
        take(&tests, p)
    } else {
        let tests = [test(0), test(1), test(2), test(3)];
        take(&tests, p)
    }
}

/// The lanes that meet one of the group's triangles within their interval (a lane mask).
#[inline(always)]
pub(crate) fn any_in_group(group: &Tri4, p: &mut Packet) -> f32x16 {
    test_group(group, p, |tests, _| {
        tests.iter().fold(f32x16::ZERO, |m, t| m | t.0)
    })
}
