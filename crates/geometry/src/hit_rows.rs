//! A camera tile's closest hits described sixteen lanes at once, as rows a shader reads (Embree's
//! `RTCHit16` layout, with the shading fields added): for hit lane k, of group g and lane l, with
//! barycentrics (b1, b2),
//!
//!   position = v0 − e1·b1 + e2·b2,   geometric normal = n / |n|,   n = (v1 − v0) × (v2 − v0),
//!   shading normal = s / |s|,  s = n0·(1 − b1 − b2) + n1·b1 + n2·b2  (vertex normals; smooth
//!   meshes only, the geometric normal where s has no length),
//!
//! written once over a lane type ([`Loaded::describe`]): one lane for [`Bvh::closest_hit`],
//! sixteen for a camera tile. Only the loads differ: lane by lane, or (where the CPU has
//! AVX-512) gathers of the same elements. Closest-hit packets of [`FEW_LANES`] rays or fewer are
//! walked ray by ray.

use crate::PACKET;
use crate::bvh::{Bvh, LaneInfo};
use crate::packet::RayPacket;
use crate::packet_leaf::FoundRows;
use lanes::gather::{Indices, fits, gather_f32, gather_u32};
use lanes::mask::first;
use lanes::{Float, V3, lanes, v3};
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
    /// [`Hit::triangle`](crate::Hit::triangle).
    pub triangle: [u32; PACKET],
    /// [`Hit::barycentrics`](crate::Hit::barycentrics) (b1, b2), one row each.
    pub barycentrics: [[f32; PACKET]; 2],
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
        triangle: [0; PACKET],
        barycentrics: [[0.0; PACKET]; 2],
    };
}

/// Closest-hit packets of at most this many rays are walked ray by ray
/// ([`Bvh::closest_hit_rows_of`]): a packet's walk costs about as much for a few lanes as for
/// sixteen (the sphere Cornell box's secondary rays, 512², one thread:
/// 13.8–14.2 → 14.8–15.9 Mrays/s; BENCHMARKS.md).
pub const FEW_LANES: u32 = 4;

/// Three rows of gathered lanes, one per axis.
type Rows3 = [[f32; PACKET]; 3];

/// What a shader reads of the hits of one lane or of sixteen: [`Hit`](crate::Hit)'s position
/// and normals over a lane type, and each lane's material.
pub(crate) struct Described<F> {
    pub position: V3<F>,
    pub geometric_normal: V3<F>,
    pub shading_normal: V3<F>,
    pub material: [u32; PACKET],
}

/// The loaded inputs of the module's formulas, lane by lane: each hit triangle's v0, e1, e2
/// and unnormalised normal, its corners' vertex normals (for the lanes of `smooth`) and its
/// material.
struct Loaded<F> {
    v0: V3<F>,
    e1: V3<F>,
    e2: V3<F>,
    n: V3<F>,
    vn: [V3<F>; 3],
    smooth: u32,
    material: [u32; PACKET],
}

impl<F: Float> Loaded<F> {
    /// The module's formulas at barycentrics (b1, b2), all lanes at once.
    #[inline(always)]
    fn describe(&self, b1: F, b2: F) -> Described<F> {
        let (v0, e1, e2) = (&self.v0, &self.e1, &self.e2);
        let position = std::array::from_fn(|a| v0[a] - e1[a] * b1 + e2[a] * b2);
        let geometric = v3::normalize(&self.n);
        let mut shading = geometric;
        if self.smooth != 0 {
            let w0 = F::splat(1.0) - b1 - b2;
            let [n0, n1, n2] = &self.vn;
            let s = std::array::from_fn(|a| n0[a] * w0 + n1[a] * b1 + n2[a] * b2);
            // Vec3::try_normalize, else the geometric normal; flat lanes keep it too.
            let unit = v3::normalize_or(&s, &geometric);
            shading = v3::select(F::mask(self.smooth), &unit, &geometric);
        }
        Described {
            position,
            geometric_normal: geometric,
            shading_normal: shading,
            material: self.material,
        }
    }
}

impl Bvh {
    /// The module's formulas for the hits in the lanes of `found`, lane k of group · 4 + lane
    /// `slot[k]` with barycentrics (b1, b2) in lane k: the corners, edges and vertex normals
    /// loaded lane by lane, the arithmetic done for all lanes at once.
    #[inline(always)]
    pub(crate) fn describe<F: Float>(
        &self,
        found: u32,
        slot: &[u32; PACKET],
        b1: F,
        b2: F,
    ) -> Described<F> {
        let (mut v0, mut e1, mut e2): (Rows3, Rows3, Rows3) = Default::default();
        let mut vn: [Rows3; 3] = Default::default();
        let mut material = [0u32; PACKET];
        let mut smooth = 0u32;
        let normals = &self.geometry().normals;
        for k in lanes(found) {
            let slot = slot[k] as usize;
            let group = &self.wide().groups[slot / 4];
            let [c, a, b] = group.corner_and_edges(slot % 4);
            let info = self.lane_attributes(slot);
            material[k] = info.material();
            for axis in 0..3 {
                (v0[axis][k], e1[axis][k], e2[axis][k]) = (c[axis], a[axis], b[axis]);
            }
            if info.smooth() {
                smooth |= 1 << k;
                for (rows, &i) in vn.iter_mut().zip(&info.vertices) {
                    let v = normals[i as usize];
                    (rows[0][k], rows[1][k], rows[2][k]) = (v.x, v.y, v.z);
                }
            }
        }
        let row = |r: &Rows3| r.each_ref().map(F::load);
        let (e1, e2) = (row(&e1), row(&e2));
        // [`Tri4::normal`] of the edges, all lanes at once (products and differences lane by
        // lane: the same bits as one lane's).
        let n = crate::tri4::cross(&e1, &e2).map(|r| -r);
        Loaded {
            v0: row(&v0),
            e1,
            e2,
            n,
            vn: vn.map(|r| row(&r)),
            smooth,
            material,
        }
        .describe(b1, b2)
    }

    /// [`Bvh::describe`] of sixteen lanes with every load a gather ([`lanes::gather`]): the
    /// same elements read, so the same bits. `None` when an array is too long for the
    /// gathers' 32-bit element offsets.
    #[inline(always)]
    fn describe16(
        &self,
        found: u32,
        slot: &[u32; PACKET],
        b1: f32x16,
        b2: f32x16,
    ) -> Option<Described<f32x16>> {
        let groups: &[f32] = bytemuck::cast_slice(&self.wide().groups[..]);
        let infos = self.lane_infos();
        let (firsts, info): (&[u32], &[u32]) =
            (infos.firsts(), bytemuck::cast_slice(infos.entries()));
        let normals: &[f32] = bytemuck::cast_slice(&self.geometry().normals[..]);
        if !(fits(groups.len()) && fits(info.len()) && fits(normals.len()) && fits(firsts.len())) {
            return None;
        }
        // A group is 36 floats: v0, e1 and e2, each three rows of four lanes.
        let corner = Indices::new(slot.map(|s| (s / 4) * 36 + s % 4), found);
        let field = |f: u32| -> V3<f32x16> {
            std::array::from_fn(|a| gather_f32(groups, &corner.offset((f * 3 + a as u32) * 4)))
        };
        let ng = crate::tri4::cross(&field(1), &field(2));
        let first = gather_u32(firsts, &Indices::new(slot.map(|s| s / 4), found)).to_array();
        let entry = std::array::from_fn(|k| (first[k] + slot[k] % 4) * LaneInfo::WORDS);
        let at = Indices::new(entry, found);
        let flags = gather_u32(info, &at.offset(LaneInfo::MATERIAL)).to_array();
        let smooth = lanes(found).fold(0, |m, k| {
            m | u32::from(flags[k] & LaneInfo::SMOOTH != 0) << k
        });
        let vn = std::array::from_fn(|c| {
            let vertex = gather_u32(info, &at.offset(c as u32)).to_array();
            let at = Indices::new(vertex.map(|v| v.wrapping_mul(3)), smooth);
            std::array::from_fn(|a| gather_f32(normals, &at.offset(a as u32)))
        });
        let loaded = Loaded {
            v0: field(0),
            e1: field(1),
            e2: field(2),
            n: ng.map(|r| -r),
            vn,
            smooth,
            material: flags.map(|w| w & LaneInfo::MATERIAL_BITS),
        };
        Some(loaded.describe(b1, b2))
    }

    /// The closest hits of a packet's lanes below `rays.len` with t in [t_min, t_max], described
    /// as rows: lane k of `out` holds the fields [`Bvh::closest_hit`] gives lane k's ray, bit for
    /// bit, and `out.found` says which lanes hit.
    pub fn closest_hit_rows(&self, rays: &RayPacket, t_min: f32, t_max: f32, out: &mut HitRows) {
        self.closest_hit_rows_of(rays, t_min, t_max, u32::MAX, out);
    }

    /// [`Bvh::closest_hit_rows`] of the lanes of `used` only (the others read as misses): a
    /// batch of secondary rays, where only some pixels' rays go on. Up to [`FEW_LANES`] rays are
    /// walked one by one, the rest as a packet: the same hits either way, bit for bit.
    pub fn closest_hit_rows_of(
        &self,
        rays: &RayPacket,
        t_min: f32,
        t_max: f32,
        used: u32,
        out: &mut HitRows,
    ) {
        let used = used & first(rays.len.min(PACKET));
        let hits = if used.count_ones() <= FEW_LANES {
            self.rows_one_by_one(rays, t_min, t_max, used)
        } else {
            self.camera_rows(rays, t_min, t_max, used)
        };
        self.write_rows(&hits, out);
    }

    /// The nearest hits of the lanes of `used`, each ray walked on its own (the single-ray
    /// traversal of [`Bvh::closest_hit`]).
    fn rows_one_by_one(&self, rays: &RayPacket, t_min: f32, t_max: f32, used: u32) -> FoundRows {
        let (mut found, mut slot) = (0u32, [0u32; PACKET]);
        let (mut t, mut b1, mut b2) = ([0.0f32; PACKET], [0.0f32; PACKET], [0.0f32; PACKET]);
        for k in lanes(used) {
            let Some(query) = self.query(&rays.ray(k), t_min, t_max) else {
                continue;
            };
            if let Some(f) = self.traverse_closest(query) {
                found |= 1 << k;
                slot[k] = (f.group * 4 + f.lane) as u32;
                (t[k], b1[k], b2[k]) = (f.t, f.barycentrics.x, f.barycentrics.y);
            }
        }
        FoundRows {
            found,
            slot,
            t: f32x16::new(t),
            b1: f32x16::new(b1),
            b2: f32x16::new(b2),
        }
    }

    /// The rows of traversal's nearest hits, described.
    pub(crate) fn write_rows(&self, hits: &FoundRows, out: &mut HitRows) {
        out.found = hits.found;
        if hits.found == 0 {
            return;
        }
        out.t = hits.t.to_array();
        out.barycentrics = [hits.b1.to_array(), hits.b2.to_array()];
        let triangles = &self.wide().group_triangles;
        for k in lanes(hits.found) {
            let slot = hits.slot[k] as usize;
            out.triangle[k] = triangles[slot / 4][slot % 4];
        }
        // Gathers where AVX-512 has them; elsewhere the lane-by-lane loads, which beat both
        // the gathers' loop of loads and AVX2's eight-lane gathers (BENCHMARKS.md, AVX2).
        let gathered = if cfg!(target_feature = "avx512f") {
            self.describe16(hits.found, &hits.slot, hits.b1, hits.b2)
        } else {
            None
        };
        let d = gathered
            .unwrap_or_else(|| self.describe::<f32x16>(hits.found, &hits.slot, hits.b1, hits.b2));
        out.material = d.material;
        out.position = v3::arrays(&d.position);
        out.geometric_normal = v3::arrays(&d.geometric_normal);
        out.shading_normal = v3::arrays(&d.shading_normal);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::primitives::icosphere;
    use crate::scene::SceneGeometry;

    /// The gathers' description (AVX-512's path, run here with its loop of loads) gives the
    /// lane-by-lane one's bits for every lane of every group: corners, normals worked out from
    /// the edges, vertex normals through the lanes' compacted attributes, and materials.
    #[test]
    fn gathered_and_lane_by_lane_descriptions_agree() {
        let tris = crate::test_rng::triangle_soup(3000, 17, 3.0, 0.4);
        let mut g = SceneGeometry::new();
        g.add("sphere", &icosphere(1.5, 3).with_material(1), 0);
        crate::test_rng::add_soup(&mut g, &tris, 2);
        let bvh = Bvh::new(g).expect("a tree");
        let slots: Vec<u32> = (0..bvh.wide().group_triangles.len())
            .flat_map(|group| {
                let lanes = bvh.wide().group_triangles[group];
                (0..4)
                    .filter(move |&l| lanes[l] != u32::MAX)
                    .map(move |l| (group * 4 + l) as u32)
            })
            .collect();
        let mut u = crate::test_rng::signed_uniforms(5);
        let (mut smooth, mut flat) = (0, 0);
        for chunk in slots.chunks(PACKET) {
            let mut slot = [0u32; PACKET];
            slot[..chunk.len()].copy_from_slice(chunk);
            let found = first(chunk.len());
            let b: [[f32; PACKET]; 2] =
                std::array::from_fn(|_| std::array::from_fn(|_| 0.25 + 0.2 * u()));
            let (b1, b2) = (f32x16::new(b[0]), f32x16::new(b[1]));
            let one = bvh.describe::<f32x16>(found, &slot, b1, b2);
            let all = bvh.describe16(found, &slot, b1, b2).expect("small arrays");
            let bits = |v: &V3<f32x16>| v.map(|r| r.to_array().map(f32::to_bits));
            for k in lanes(found) {
                let at = |v: &V3<f32x16>| bits(v).map(|r| r[k]);
                assert_eq!(at(&one.position), at(&all.position), "lane {k}");
                assert_eq!(at(&one.geometric_normal), at(&all.geometric_normal));
                assert_eq!(at(&one.shading_normal), at(&all.shading_normal));
                assert_eq!(one.material[k], all.material[k]);
                match one.material[k] {
                    1 => smooth += 1,
                    2 => flat += 1,
                    m => panic!("material {m}"),
                }
            }
        }
        assert!(smooth > 100 && flat == 3000, "{smooth} {flat}");
    }
}
