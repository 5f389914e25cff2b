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

use crate::bvh::{Bvh, Found, Query};
use crate::frustum::{Frustum, RayRange};
use crate::hit::{Hit, Ray, RayHit};
use crate::near_far::{NearStack, SLOTS};
use crate::triangle::EDGE_TOLERANCE;
use crate::wide::{Node8, ROBUST, STACK, WIDTH, leaf};
use glam::{Vec2, Vec3};
use std::mem::MaybeUninit;
use wide::f32x16;

/// Rays in a packet.
pub const PACKET: usize = 16;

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

    /// Lane `i`'s ray.
    pub fn ray(&self, i: usize) -> Ray {
        let lane = |rows: &[[f32; PACKET]; 3]| Vec3::new(rows[0][i], rows[1][i], rows[2][i]);
        Ray::new(lane(&self.origins), lane(&self.directions))
    }
}

/// Sixteen rays in structure-of-arrays form with their intervals.
struct Packet {
    o: [f32x16; 3],
    d: [f32x16; 3],
    inv: [f32x16; 3],
    neg_o_inv: [f32x16; 3],
    t_min: f32x16,
    /// Per lane: the interval's end, shrunk to the nearest hit so far (−∞ for an unused lane).
    t_max: f32x16,
    /// Lanes holding a valid ray.
    valid: u32,
    /// The origins and directions of the valid rays (empty unless asked for).
    range: RayRange,
}

impl Packet {
    /// Packs `rays` (at most [`PACKET`]) with t in [t_min, t_max(i)]; invalid rays and missing
    /// lanes never hit anything. With `RANGE`, also gathers the valid rays' [`RayRange`] (only
    /// closest-hit packets use it: occlusion packets ran 8 % faster without gathering it).
    fn new<const RANGE: bool>(
        bvh: &Bvh,
        rays: &[Ray],
        t_min: f32,
        t_max: impl Fn(usize) -> f32,
    ) -> Self {
        assert!(rays.len() <= PACKET, "at most {PACKET} rays in a packet");
        // Rows: origin, direction (three each), t_max; missing lanes are zero, and invalid.
        let mut lanes = [[0.0f32; PACKET]; 7];
        for (i, ray) in rays.iter().enumerate() {
            for a in 0..3 {
                lanes[a][i] = ray.origin[a];
                lanes[3 + a][i] = ray.direction[a];
            }
            lanes[6][i] = t_max(i);
        }
        Self::from_rows::<RANGE>(bvh, &lanes, first(rays.len()), t_min)
    }

    /// [`Packet::new`] for the rays of a [`RayPacket`] in the lanes of `used` (below `rays.len`),
    /// lane i with t in [t_min, `t_max[i]`]: the same rows, so the same packet bit for bit, without
    /// gathering them ray by ray.
    fn of_rows<const RANGE: bool>(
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
    fn query(&self, i: usize) -> Query {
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
    fn enter(&self, node: &Node8, slot: usize) -> (u32, f32x16) {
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

/// The mask of lanes 0 … `len` − 1.
fn first(len: usize) -> u32 {
    ((1u64 << len) - 1) as u32
}

/// The largest of the sixteen lanes (never NaN here).
#[inline(always)]
fn lanes_max(v: f32x16) -> f32 {
    lanes_extreme::<true>(v)
}

/// The largest (`MAX`) or smallest of the sixteen lanes (never NaN here). With AVX-512, the
/// instruction set's own reduction; of −0 and +0 it may return either, as the portable halving
/// below may too (its callers that care look for the first zero themselves).
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
#[inline(always)]
fn lanes_extreme<const MAX: bool>(v: f32x16) -> f32 {
    use std::arch::x86_64::{_mm512_loadu_ps, _mm512_reduce_max_ps, _mm512_reduce_min_ps};
    let lanes = v.to_array();
    // SAFETY: the build targets AVX-512F (this function's cfg), and the load reads the sixteen
    // floats of a live array.
    unsafe {
        let m = _mm512_loadu_ps(lanes.as_ptr());
        if MAX {
            _mm512_reduce_max_ps(m)
        } else {
            _mm512_reduce_min_ps(m)
        }
    }
}

/// The largest (`MAX`) or smallest of the sixteen lanes (never NaN here), halving the lanes each
/// step: plain comparisons compile to SIMD maxima, where `f32::max`'s NaN rule kept it lane by
/// lane (a fifth of a camera packet's traversal time, by the profile).
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
#[inline(always)]
fn lanes_extreme<const MAX: bool>(v: f32x16) -> f32 {
    let mut lanes = v.to_array();
    let mut n = PACKET / 2;
    while n > 0 {
        for i in 0..n {
            let beyond = if MAX {
                lanes[i + n] > lanes[i]
            } else {
                lanes[i + n] < lanes[i]
            };
            if beyond {
                lanes[i] = lanes[i + n];
            }
        }
        n /= 2;
    }
    lanes[0]
}

/// The [`RayRange`] of the rays in the `valid` lanes (`keep` as a selection mask), bit for bit
/// what adding them one by one in lane order gives: of equal extremes that keeps the first,
/// which matters only between −0 and +0 (any other equal floats have the same bits).
#[inline(always)]
fn range_of(o: &[f32x16; 3], d: &[f32x16; 3], valid: u32, keep: f32x16) -> RayRange {
    let extreme = |row: f32x16, max: bool| {
        let fill = f32x16::splat(if max {
            f32::NEG_INFINITY
        } else {
            f32::INFINITY
        });
        let row = keep.bitselect(row, fill);
        let m = if max {
            lanes_extreme::<true>(row)
        } else {
            lanes_extreme::<false>(row)
        };
        if m == 0.0 {
            // The first valid lane holding a zero, with its sign.
            let first = row.simd_eq(f32x16::ZERO).to_bitmask() & valid;
            row.as_array()[first.trailing_zeros() as usize & (PACKET - 1)]
        } else {
            m
        }
    };
    if valid == 0 {
        return RayRange::EMPTY;
    }
    // A row whose valid lanes all equal the first (a camera's origin): adding them one by one,
    // no later lane is ever below or above it, so the first lane's value is both extremes.
    let first = valid.trailing_zeros() as usize & (PACKET - 1);
    let span = |r: &f32x16| {
        let v = r.as_array()[first];
        if r.simd_eq(f32x16::splat(v)).to_bitmask() & valid == valid {
            [v, v]
        } else {
            [extreme(*r, false), extreme(*r, true)]
        }
    };
    RayRange {
        o: o.map(|r| span(&r)),
        d: d.map(|r| [extreme(r, false), extreme(r, true)]),
    }
}

/// Occlusion lanes traced on alone once no more than this many remain in a subtree (Embree's
/// hybrid traversal does the same). Closest-hit packets gained nothing from it, so they don't.
const SINGLE_RAY_LANES: u32 = 3;

/// A lane bit mask as a SIMD selection mask.
#[inline]
pub(crate) fn lane_mask(bits: u32) -> f32x16 {
    f32x16::new(std::array::from_fn(|i| {
        f32::from_bits(if bits & (1 << i) != 0 { u32::MAX } else { 0 })
    }))
}

/// Per lane: the nearest hit's barycentrics and where it was found (group · 4 + lane).
struct Nearest {
    b1: f32x16,
    b2: f32x16,
    /// Lanes without a hit yet (all bits set).
    fresh: f32x16,
    /// Per lane, group · 4 + lane as a float's bits (so that it is blended as the other rows).
    slot: f32x16,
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
fn hand_out(rows: &FoundRows, len: usize, mut each: impl FnMut(usize, Option<Found>)) {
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

/// A lane mask with every lane set.
const ALL: f32x16 = f32x16::splat(f32::from_bits(u32::MAX));

/// One triangle broadcast to all lanes, tested against every ray of the packet: the arithmetic
/// of [`crate::tri4::Tri4::intersect`], operation for operation. Returns the lanes hit within
/// [t_min, t_max] (as a lane mask) and t, b1, b2.
#[inline(always)]
fn intersect_lanes(tri: &[f32; 12], p: &Packet) -> (f32x16, f32x16, f32x16, f32x16) {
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
    let rr = [
        d[1] * c[2] - d[2] * c[1],
        d[2] * c[0] - d[0] * c[2],
        d[0] * c[1] - d[1] * c[0],
    ];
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
/// no lane takes blends nothing (a branch on it mispredicted often enough to cost 3–4 %).
#[inline(always)]
fn take_nearest(
    tests: &[(f32x16, f32x16, f32x16, f32x16)],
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

impl Bvh {
    /// The closest hit of each ray with t in [t_min, t_max], into `out` (`None` for a miss or an
    /// invalid ray), traced [`PACKET`] rays at a time: for every ray exactly what
    /// [`Bvh::intersect`] returns, up to the choice between triangles hit at the same distance.
    pub fn intersect_packet(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        out: &mut [Option<RayHit>],
    ) {
        assert_eq!(rays.len(), out.len(), "one result per ray");
        self.packet_found(rays, t_min, t_max, |i, f| {
            out[i] = f.map(|f| self.ray_hit(&f))
        });
    }

    /// [`Bvh::closest_hit`] for each ray of a packet, into `out`, with the same answers as
    /// [`Bvh::intersect_packet`] and the hit's attributes filled in.
    pub fn closest_hit_packet(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        out: &mut [Option<Hit>],
    ) {
        assert_eq!(rays.len(), out.len(), "one result per ray");
        self.packet_found(rays, t_min, t_max, |i, f| {
            out[i] = f.map(|f| self.describe_hit(&rays[i], &f))
        });
    }

    /// [`Bvh::intersect_packet`] for the rays of a camera tile, handed over in
    /// structure-of-arrays form: the same answers, bit for bit, for each lane below `rays.len`,
    /// handed to `each` with the lane's index (so that they go straight where they are kept).
    pub fn intersect_camera(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        mut each: impl FnMut(usize, Option<RayHit>),
    ) {
        self.camera_found(rays, t_min, t_max, |i, f| {
            each(i, f.map(|f| self.ray_hit(&f)))
        });
    }

    /// [`Bvh::closest_hit_packet`] for the rays of a camera tile, handed over in
    /// structure-of-arrays form: the same answers, bit for bit, for each lane below `rays.len`.
    pub fn closest_hit_camera(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        out: &mut [Option<Hit>],
    ) {
        assert_eq!(out.len(), rays.len, "one result per ray");
        self.camera_found(rays, t_min, t_max, |i, f| {
            out[i] = f.map(|f| self.describe_hit(&rays.ray(i), &f))
        });
    }

    /// Whether each ray meets a triangle with t in [0, `t_max[i]`], into `out`, traced [`PACKET`]
    /// rays at a time: for every ray exactly what [`Bvh::occluded`] returns.
    pub fn occluded_packet(&self, rays: &[Ray], t_max: &[f32], out: &mut [bool]) {
        assert!(
            rays.len() == out.len() && rays.len() == t_max.len(),
            "one t_max and result per ray"
        );
        let chunks = rays.chunks(PACKET).zip(t_max.chunks(PACKET));
        for ((rays, t_max), out) in chunks.zip(out.chunks_mut(PACKET)) {
            let p = Packet::new::<false>(self, rays, 0.0, |i| t_max[i]);
            let occluded = if p.valid != 0 { self.packet_any(p) } else { 0 };
            for (i, o) in out.iter_mut().enumerate() {
                *o = occluded & (1 << i) != 0;
            }
        }
    }

    /// Whether the rays of `rays` in the lanes of `used` meet a triangle with t in
    /// [0, `t_max[i]`]: bit i is set when ray i is occluded, exactly what [`Bvh::occluded`]
    /// returns for it. Lanes outside `used`, or from `rays.len` on, are not traced and read 0.
    pub fn occluded_rows(&self, rays: &RayPacket, t_max: [f32; PACKET], used: u32) -> u32 {
        let p = Packet::of_rows::<false>(self, rays, 0.0, t_max, used);
        let valid = p.valid;
        if valid != 0 {
            self.packet_any(p) & valid
        } else {
            0
        }
    }

    /// Traces closest-hit packets of up to [`PACKET`] rays and hands each ray's result, by its
    /// index in `rays`, to `each`.
    fn packet_found(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        mut each: impl FnMut(usize, Option<Found>),
    ) {
        for (c, chunk) in rays.chunks(PACKET).enumerate() {
            self.one_packet_found(chunk, t_min, t_max, |i, f| each(c * PACKET + i, f));
        }
    }

    /// [`Bvh::packet_found`] for at most [`PACKET`] rays.
    fn one_packet_found(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        each: impl FnMut(usize, Option<Found>),
    ) {
        let p = Packet::new::<true>(self, rays, t_min, |_| t_max);
        hand_out(&self.packed_rows(p, t_min), rays.len(), each);
    }

    /// [`Bvh::one_packet_found`] for the rays of a [`RayPacket`].
    fn camera_found(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        each: impl FnMut(usize, Option<Found>),
    ) {
        hand_out(&self.camera_rows(rays, t_min, t_max), rays.len, each);
    }

    /// The closest hits of a camera tile's lanes below `rays.len`, as rows.
    pub(crate) fn camera_rows(&self, rays: &RayPacket, t_min: f32, t_max: f32) -> FoundRows {
        let p = Packet::of_rows::<true>(self, rays, t_min, [t_max; PACKET], u32::MAX);
        let mut rows = self.packed_rows(p, t_min);
        rows.found &= first(rays.len);
        rows
    }

    /// Traces a closest-hit packet and gives its lanes' nearest hits as rows.
    #[inline(always)]
    fn packed_rows(&self, mut p: Packet, t_min: f32) -> FoundRows {
        let mut best = Nearest {
            b1: f32x16::ZERO,
            b2: f32x16::ZERO,
            fresh: ALL,
            slot: f32x16::ZERO,
        };
        if p.valid != 0 {
            match Frustum::new(&p.range, t_min, self.wide().coordinate_bound) {
                Some(f) => self.frustum_closest(&mut p, &f, &mut best),
                None => self.packet_closest(&mut p, &mut best),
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

    /// Closest-hit packet traversal: children are visited in the order of their entry distance
    /// for the first lane that enters them, the others wait on the stack with every lane's entry.
    fn packet_closest(&self, p: &mut Packet, best: &mut Nearest) {
        let wide = self.wide();
        let mut stack_node = [MaybeUninit::<u32>::uninit(); STACK];
        let mut stack_near = [MaybeUninit::<f32x16>::uninit(); STACK];
        let mut sp = 0;
        let mut node = 0u32;
        let mut near = p.t_min;
        // A node's entered children: each lane's entry distance by slot, and (key, slot) sorted.
        let mut entries = [f32x16::ZERO; WIDTH];
        let mut order = [(0.0f32, 0usize); WIDTH];
        loop {
            // `node` is entered by some lane; expand it until a leaf or a dead end.
            loop {
                if let Some((first, count)) = leaf(node) {
                    let live = near.simd_le(p.t_max).to_bitmask();
                    if live != 0 {
                        // This traversal checks each lane's own entry at every pop: it keeps no reach.
                        self.packet_leaf_closest(first, count, p, best);
                    }
                    break;
                }
                let n = &wide.nodes[node as usize];
                let mut k = 0;
                let mut used = n.used();
                while used != 0 {
                    let slot = used.trailing_zeros() as usize;
                    used &= used - 1;
                    let (mask, entry) = p.enter(n, slot);
                    if mask != 0 {
                        entries[slot] = entry;
                        let key = entry.as_array()[mask.trailing_zeros() as usize];
                        // Insertion into the short sorted list of (key, slot).
                        let mut j = k;
                        while j > 0 && order[j - 1].0 > key {
                            order[j] = order[j - 1];
                            j -= 1;
                        }
                        order[j] = (key, slot);
                        k += 1;
                    }
                }
                if k == 0 {
                    break;
                }
                for &(_, slot) in order[1..k].iter().rev() {
                    stack_node[sp].write(n.child_ref(slot));
                    stack_near[sp].write(entries[slot]);
                    sp += 1;
                }
                let slot = order[0].1;
                (node, near) = (n.child_ref(slot), entries[slot]);
            }
            // Pop the next node that some lane can still reach before its nearest hit.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                // SAFETY: slots below `sp` were written before `sp` was raised past them.
                let (n, e) =
                    unsafe { (stack_node[sp].assume_init(), stack_near[sp].assume_init()) };
                if e.simd_le(p.t_max).to_bitmask() & p.valid != 0 {
                    (node, near) = (n, e);
                    break;
                }
            }
        }
    }

    /// Closest-hit traversal of a packet whose rays share their direction signs: nodes are
    /// tested once against the packet's bounds ([`Frustum`]), children taken near to far by
    /// their bound as a single ray takes them ([`crate::near_far`]), and every leaf reached is
    /// tested ray by ray.
    fn frustum_closest(&self, p: &mut Packet, f: &Frustum, best: &mut Nearest) {
        let wide = self.wide();
        let mut slots = SLOTS;
        let mut stack = NearStack::new(&mut slots);
        // The farthest any ray may still look (unused lanes hold −∞).
        let mut reach = lanes_max(p.t_max);
        let mut cur = 0u32;
        loop {
            match leaf(cur) {
                Some((first, count)) => {
                    if self.packet_leaf_closest(first, count, p, best) {
                        reach = lanes_max(p.t_max);
                    }
                }
                None => {
                    let n = &wide.nodes[cur as usize];
                    let (mask, near) = f.hit(n, reach);
                    // Every child let through is asked for before they are ordered, the one
                    // taken next too: its fetch overlaps the ordering (full dragon −2.4 %).
                    let mut m = mask;
                    while m != 0 {
                        wide.prefetch(n.child_ref(m.trailing_zeros() as usize));
                        m &= m - 1;
                    }
                    if let Some(c) = stack.descend(mask, &near, n.child_refs_all(), |_| {}) {
                        cur = c;
                        continue;
                    }
                }
            }
            match stack.pop_within(reach) {
                Some(c) => cur = c,
                None => return,
            }
        }
    }

    /// Tests a leaf's triangles against the packet, keeping each lane's nearest hit; true when
    /// some lane took a nearer one. A group's triangles are tested before any hit is taken, so
    /// that the tests overlap instead of each waiting on the branch after the last; a group of
    /// one or two triangles is tested twice, a fuller one four times (a padding lane's NaN
    /// corners hit nothing).
    #[inline(always)]
    fn packet_leaf_closest(
        &self,
        first: usize,
        count: usize,
        p: &mut Packet,
        best: &mut Nearest,
    ) -> bool {
        let wide = self.wide();
        let mut nearer = false;
        for g in first..first + count {
            let group = &wide.groups[g];
            // Asked for now, in case a lane's nearest hit ends up here (read at the end).
            wide.prefetch_triangles(g);
            let test = |lane: usize| intersect_lanes(&group.lane(lane), p);
            nearer |= if group.is_empty(2) {
                let tests = [test(0), test(1)];
                take_nearest(&tests, g, p, best)
            } else {
                let tests = [test(0), test(1), test(2), test(3)];
                take_nearest(&tests, g, p, best)
            };
        }
        nearer
    }

    /// Any-hit packet traversal: a lane stops at its first hit, the packet when every lane has.
    fn packet_any(&self, mut p: Packet) -> u32 {
        let wide = self.wide();
        let mut stack_node = [MaybeUninit::<u32>::uninit(); STACK];
        let mut stack_near = [MaybeUninit::<f32x16>::uninit(); STACK];
        stack_node[0].write(0);
        stack_near[0].write(p.t_min);
        let mut sp = 1;
        // A finished lane's interval is emptied (t_max = −∞), so nothing it meets counts again.
        let mut occluded = 0u32;
        while sp > 0 {
            sp -= 1;
            // SAFETY: slots below `sp` were written before `sp` was raised past them.
            let (node, near) =
                unsafe { (stack_node[sp].assume_init(), stack_near[sp].assume_init()) };
            let live = near.simd_le(p.t_max).to_bitmask() & p.valid & !occluded;
            if live == 0 {
                continue;
            }
            if live.count_ones() <= SINGLE_RAY_LANES && leaf(node).is_none() {
                // Too few lanes left for SIMD over rays: each finishes the subtree alone.
                let mut m = live;
                while m != 0 {
                    let lane = m.trailing_zeros() as usize;
                    m &= m - 1;
                    if self.traverse_any_from(node, p.query(lane)).0 {
                        occluded |= 1 << lane;
                    }
                }
                if occluded & p.valid == p.valid {
                    return p.valid;
                }
                p.t_max = lane_mask(occluded).bitselect(f32x16::NEG_INFINITY, p.t_max);
                continue;
            }
            if let Some((first, count)) = leaf(node) {
                // A group's triangles tested together, as in `packet_leaf_closest`.
                for g in first..first + count {
                    let group = &wide.groups[g];
                    // Only open lanes can hit: the others' intervals are empty.
                    let test = |lane: usize| intersect_lanes(&group.lane(lane), &p).0;
                    let mask = if group.is_empty(2) {
                        test(0) | test(1)
                    } else {
                        (test(0) | test(1)) | (test(2) | test(3))
                    };
                    let bits = mask.to_bitmask();
                    if bits != 0 {
                        occluded |= bits;
                        if occluded & p.valid == p.valid {
                            return p.valid;
                        }
                        p.t_max = mask.bitselect(f32x16::NEG_INFINITY, p.t_max);
                    }
                }
                continue;
            }
            let n = &wide.nodes[node as usize];
            // All eight boxes tested before any child is pushed, so that the tests overlap
            // instead of each waiting on the branch after the last (unused slots are masked).
            let tests: [(u32, f32x16); WIDTH] = std::array::from_fn(|slot| p.enter(n, slot));
            let mut entered = 0u32;
            for (slot, (mask, _)) in tests.iter().enumerate() {
                entered |= u32::from(*mask != 0) << slot;
            }
            let mut m = entered & n.used();
            while m != 0 {
                let slot = m.trailing_zeros() as usize;
                m &= m - 1;
                wide.prefetch(n.child_ref(slot));
                stack_node[sp].write(n.child_ref(slot));
                stack_near[sp].write(tests[slot].1);
                sp += 1;
            }
        }
        occluded & p.valid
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
                let p = Packet::new::<true>(&bvh, &rays, t_min, |i| t_max[i]);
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
