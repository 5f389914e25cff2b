//! Four triangles tested against one ray at once: the Möller–Trumbore test of
//! [`crate::triangle`] in structure-of-arrays form (Embree's "triangle4" idea), with
//! v0, e1 = v0 − v1 and e2 = v2 − v0 per lane, the normal ng = e1 × e2 worked out when a ray is
//! tested (the same products and differences as obvhs's `RtTriangle::ng`, so the same bits):
//! 144 bytes for four triangles, not 192. Unused lanes hold NaN, which fails every comparison,
//! so they never hit.

use crate::triangle::EDGE_TOLERANCE;
use glam::{Vec3, Vec4};
use obvhs::rt_triangle::RtTriangle;

/// Four triangles, lane by lane.
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(16))]
pub(crate) struct Tri4 {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
}

/// a × b, axis by axis: the products and differences of glam's `Vec3A::cross`, in any lane
/// type (a product's operands commute exactly, so the same bits).
#[inline(always)]
pub(crate) fn cross<T>(a: &[T; 3], b: &[T; 3]) -> [T; 3]
where
    T: Copy + std::ops::Mul<Output = T> + std::ops::Sub<Output = T>,
{
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// A ray broadcast to four lanes.
#[derive(Clone, Copy)]
pub(crate) struct Ray4 {
    o: [Vec4; 3],
    d: [Vec4; 3],
}

impl Ray4 {
    /// Broadcasts origin and direction.
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Ray4 {
            o: [Vec4::splat(o.x), Vec4::splat(o.y), Vec4::splat(o.z)],
            d: [Vec4::splat(d.x), Vec4::splat(d.y), Vec4::splat(d.z)],
        }
    }
}

/// The lanes hit within [t_min, t_max] (bit i for lane i), with t, b1 and b2 per lane.
pub(crate) struct Hit4 {
    pub mask: u32,
    pub t: Vec4,
    pub b1: Vec4,
    pub b2: Vec4,
}

impl Tri4 {
    /// Packs up to four triangles; missing lanes are NaN.
    pub fn pack(tris: &[RtTriangle]) -> Self {
        let mut t = Tri4 {
            v0: [Vec4::NAN; 3],
            e1: [Vec4::NAN; 3],
            e2: [Vec4::NAN; 3],
        };
        for (lane, tri) in tris.iter().enumerate().take(4) {
            for a in 0..3 {
                t.v0[a][lane] = tri.v0[a];
                t.e1[a][lane] = tri.e1[a];
                t.e2[a][lane] = tri.e2[a];
            }
        }
        t
    }

    /// True for a lane [`Tri4::pack`] left empty (NaN: every triangle packed is finite).
    #[inline(always)]
    pub fn is_empty(&self, lane: usize) -> bool {
        self.v0[0][lane].is_nan()
    }

    /// The unnormalised geometric normal (v1 − v0) × (v2 − v0) of a lane.
    pub fn normal(&self, lane: usize) -> Vec3 {
        let [_, e1, e2] = self.corner_and_edges(lane);
        -e1.cross(e2)
    }

    /// One lane's v0, e1 = v0 − v1 and e2 = v2 − v0.
    #[inline]
    pub fn corner_and_edges(&self, lane: usize) -> [Vec3; 3] {
        // Read from the group's 36 floats (v0, e1, e2, each x, y, z rows of four lanes) by
        // offset: a `Vec4` indexed by a variable lane compiles to a jump table, whose indirect
        // jump is a guess for each hit described.
        let floats: &[f32] = bytemuck::cast_slice(std::slice::from_ref(self));
        let lane = lane & 3;
        let v = |field: usize| {
            let at = |axis: usize| floats[field * 12 + axis * 4 + lane];
            Vec3::new(at(0), at(1), at(2))
        };
        [v(0), v(1), v(2)]
    }

    /// The four lanes' normals ng = e1 × e2, axis by axis.
    #[inline(always)]
    pub fn normals(&self) -> [Vec4; 3] {
        cross(&self.e1, &self.e2)
    }

    /// One lane's v0, e1, e2 and ng (of `ng`, [`Tri4::normals`]), axis by axis (NaN for an
    /// empty lane).
    #[inline(always)]
    pub fn lane(&self, lane: usize, ng: &[Vec4; 3]) -> [f32; 12] {
        let mut out = [0.0; 12];
        for a in 0..3 {
            out[a] = self.v0[a][lane];
            out[3 + a] = self.e1[a][lane];
            out[6 + a] = self.e2[a][lane];
            out[9 + a] = ng[a][lane];
        }
        out
    }

    /// Tests all four lanes.
    #[inline(always)]
    pub fn intersect(&self, r: &Ray4, t_min: f32, t_max: f32) -> Hit4 {
        let dot = |a: &[Vec4; 3], b: &[Vec4; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let c = [
            self.v0[0] - r.o[0],
            self.v0[1] - r.o[1],
            self.v0[2] - r.o[2],
        ];
        let rr = cross(&r.d, &c);
        let ng = self.normals();
        let det = dot(&ng, &r.d);
        let inv_det = Vec4::ONE / det;
        let b1 = dot(&rr, &self.e2) * inv_det;
        let b2 = dot(&rr, &self.e1) * inv_det;
        let b0 = Vec4::ONE - b1 - b2;
        let t = dot(&ng, &c) * inv_det;
        let tol = Vec4::splat(-EDGE_TOLERANCE);
        let inside = b1.cmpge(tol) & b2.cmpge(tol) & b0.cmpge(tol) & det.cmpne(Vec4::ZERO);
        let within = t.cmpge(Vec4::splat(t_min)) & t.cmple(Vec4::splat(t_max));
        Hit4 {
            mask: (inside & within).bitmask(),
            t,
            b1,
            b2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangle::intersect;
    use obvhs::ray::Ray;

    #[test]
    fn four_lanes_equal_four_scalar_tests() {
        let mut f = crate::test_rng::signed_uniforms(1);
        let mut hits = 0;
        for _ in 0..2000 {
            let tris: Vec<RtTriangle> = (0..3)
                .map(|_| {
                    let v = |f: &mut dyn FnMut() -> f32| glam::Vec3A::new(f(), f(), f());
                    RtTriangle::new(v(&mut f), v(&mut f), v(&mut f))
                })
                .collect();
            let packed = Tri4::pack(&tris);
            let (o, d) = (
                Vec3::new(f(), f(), 3.0),
                Vec3::new(f() * 0.3, f() * 0.3, -1.0),
            );
            let h = packed.intersect(&Ray4::new(o, d), 0.0, 10.0);
            assert_eq!(h.mask & 0b1000, 0, "the empty lane never hits");
            for (lane, tri) in tris.iter().enumerate() {
                let t = intersect(tri, &Ray::new(o.into(), d.into(), 0.0, 10.0));
                let lane_hit = h.mask & (1 << lane) != 0;
                assert_eq!(lane_hit, t < f32::INFINITY);
                if lane_hit {
                    assert!((h.t[lane] - t).abs() <= 1e-6 * t.abs().max(1.0));
                    hits += 1;
                }
            }
        }
        assert!(hits > 100, "{hits}");
    }
}
