//! A camera tile's closest hits described sixteen lanes at once, as rows a shader reads (Embree's
//! `RTCHit16` layout, with the shading fields added): for hit lane k, of group g and lane l, with
//! barycentrics (b1, b2),
//!
//!   position = v0 − e1·b1 + e2·b2,   geometric normal = n / |n|,   n = (v1 − v0) × (v2 − v0),
//!   shading normal = s / |s|,  s = n0·(1 − b1 − b2) + n1·b1 + n2·b2  (vertex normals; smooth
//!   meshes only, the geometric normal where s has no length),
//!
//! each row worked out with the operations of [`Bvh::closest_hit`]'s scalar description in its
//! order, so that every lane holds the same bits: only the loads are lane by lane.

use crate::bvh::Bvh;
use crate::packet::{PACKET, RayPacket, lane_mask};
use wide::f32x16;

/// The closest hits of up to [`PACKET`] rays in structure-of-arrays form (Embree's `RTCHit16`
/// layout): for each lane of `found`, the [`Hit`](crate::Hit) fields a shader reads, one row per axis.
/// Lanes outside `found` hold no meaning.
#[derive(Clone, Copy, Debug)]
pub struct HitRows {
    /// Bit k set when lane k's ray hit.
    pub found: u32,
    /// [`Hit::t`](crate::Hit::t).
    pub t: [f32; PACKET],
    /// [`Hit::position`](crate::Hit::position).
    pub position: [[f32; PACKET]; 3],
    /// [`Hit::geometric_normal`](crate::Hit::geometric_normal).
    pub geometric_normal: [[f32; PACKET]; 3],
    /// [`Hit::shading_normal`](crate::Hit::shading_normal).
    pub shading_normal: [[f32; PACKET]; 3],
    /// [`Hit::material`](crate::Hit::material).
    pub material: [u32; PACKET],
}

impl HitRows {
    /// No hits.
    pub const EMPTY: HitRows = HitRows {
        found: 0,
        t: [0.0; PACKET],
        position: [[0.0; PACKET]; 3],
        geometric_normal: [[0.0; PACKET]; 3],
        shading_normal: [[0.0; PACKET]; 3],
        material: [0; PACKET],
    };
}

/// Three rows, one per axis.
type Rows3 = [[f32; PACKET]; 3];

/// `v / |v|` per lane, as glam's `Vec3::normalize` works it out (v · (1 / sqrt(v · v))), and the
/// reciprocal length.
#[inline(always)]
fn normalized(v: &[f32x16; 3]) -> ([f32x16; 3], f32x16) {
    let dot = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    let rcp = f32x16::ONE / dot.sqrt();
    (v.map(|c| c * rcp), rcp)
}

impl Bvh {
    /// [`Bvh::closest_hit_camera`] written as rows: lane k of `out` holds the fields of lane k's
    /// hit, bit for bit, and `out.found` says which lanes hit.
    pub fn closest_hit_rows(&self, rays: &RayPacket, t_min: f32, t_max: f32, out: &mut HitRows) {
        let hits = self.camera_rows(rays, t_min, t_max);
        out.found = hits.found;
        if hits.found == 0 {
            return;
        }
        out.t = hits.t.to_array();
        // The lanes' corners, edges and normals, and their vertex normals, gathered lane by lane.
        let (mut v0, mut e1, mut e2, mut n): (Rows3, Rows3, Rows3, Rows3) = Default::default();
        let mut vn: [Rows3; 3] = Default::default();
        let mut smooth = 0u32;
        let normals = &self.geometry().normals;
        let mut m = hits.found;
        while m != 0 {
            let k = m.trailing_zeros() as usize;
            m &= m - 1;
            let slot = hits.slot[k] as usize;
            let group = &self.wide().groups[slot / 4];
            let [c, a, b] = group.corner_and_edges(slot % 4);
            let g = group.normal(slot % 4);
            let info = self.lane_attributes(slot);
            out.material[k] = info.material;
            for axis in 0..3 {
                (v0[axis][k], e1[axis][k], e2[axis][k]) = (c[axis], a[axis], b[axis]);
                n[axis][k] = g[axis];
            }
            if info.smooth {
                smooth |= 1 << k;
                for (rows, &i) in vn.iter_mut().zip(&info.vertices) {
                    let v = normals[i as usize];
                    (rows[0][k], rows[1][k], rows[2][k]) = (v.x, v.y, v.z);
                }
            }
        }
        let row = |r: &Rows3| r.map(f32x16::new);
        let (v0, e1, e2, n) = (row(&v0), row(&e1), row(&e2), row(&n));
        let (b1, b2) = (hits.b1, hits.b2);
        for a in 0..3 {
            out.position[a] = (v0[a] - e1[a] * b1 + e2[a] * b2).to_array();
        }
        let (geometric, _) = normalized(&n);
        let mut shading = geometric;
        if smooth != 0 {
            let w0 = f32x16::ONE - b1 - b2;
            let [n0, n1, n2] = vn.map(|r| row(&r));
            let s: [f32x16; 3] = std::array::from_fn(|a| n0[a] * w0 + n1[a] * b1 + n2[a] * b2);
            let (unit, rcp) = normalized(&s);
            // Vec3::try_normalize: a finite, positive reciprocal length, else the geometric normal.
            let ok = rcp.simd_lt(f32x16::splat(f32::INFINITY)) & rcp.simd_gt(f32x16::ZERO);
            let take = ok & lane_mask(smooth);
            shading = std::array::from_fn(|a| take.bitselect(unit[a], geometric[a]));
        }
        for a in 0..3 {
            out.geometric_normal[a] = geometric[a].to_array();
            out.shading_normal[a] = shading[a].to_array();
        }
    }
}
