//! Closest-hit queries whose caller decides, candidate by candidate, which triangles are there
//! (a cut-out texture's holes are not): the nearest triangle on [t_min, t_max] that `keep`
//! accepts. The walk is the single ray's near-to-far walk ([`crate::walk`]) with the filter
//! asked before a hit shortens the ray, so a rejected triangle hides nothing behind it.
//!
//! A packet's rows take the plain packet query first and re-walk, one ray at a time with the
//! filter, only the lanes whose nearest hit the filter rejects: the same answer as the
//! filtered walk of every lane, at the plain query's cost where nothing is cut out.

use crate::bvh::{Bvh, Found, Query};
use crate::filtered::Candidate;
use crate::hit::{Hit, Ray};
use crate::hit_rows::HitRows;
use crate::near_far::{NearStack, SLOTS};
use crate::packet::RayPacket;
use crate::walk::{Single, Walker, walk};
use crate::wide::{Node8, WIDTH, Wide};
use glam::{Vec2, Vec3};
use lanes::lanes;
use wide::f32x16;

/// One ray's closest-hit walk, keeping only the triangles `keep` accepts: the single ray's
/// walk ([`Single`]'s boxes, reach and prefetches) with its own leaf test.
struct Kept<K> {
    ray: Single,
    keep: K,
}

impl<K: FnMut(&Candidate) -> bool> Walker for Kept<K> {
    #[inline(always)]
    fn enter(&mut self, wide: &Wide, node: &Node8) -> (u32, [f32; WIDTH]) {
        self.ray.enter(wide, node)
    }

    fn leaf(&mut self, bvh: &Bvh, first: usize, count: usize) {
        let wide = bvh.wide();
        let r = &mut self.ray;
        for g in first..first + count {
            let h = wide.groups[g].intersect(&r.ray4, r.query.tmin, r.slab.t_max);
            let (ts, b1, b2) = (h.t.to_array(), h.b1.to_array(), h.b2.to_array());
            for lane in lanes(h.mask) {
                let lane = lane & 3;
                let t = ts[lane];
                if r.best.is_some() && t >= r.slab.t_max {
                    continue;
                }
                let barycentrics = Vec2::new(b1[lane], b2[lane]);
                if !(self.keep)(&bvh.candidate(g, lane, t, barycentrics)) {
                    continue;
                }
                r.slab.t_max = t;
                r.best = Some(Found {
                    t,
                    group: g,
                    lane,
                    barycentrics,
                });
            }
        }
    }

    #[inline(always)]
    fn reach(&self) -> f32 {
        self.ray.reach()
    }

    #[inline(always)]
    fn pushed(&self, wide: &Wide, child: u32) {
        self.ray.pushed(wide, child)
    }
}

impl Bvh {
    /// Where the filtered walk of a checked query found its nearest kept triangle.
    fn closest_kept(&self, r: Query, keep: impl FnMut(&Candidate) -> bool) -> Option<Found> {
        let mut w = Kept {
            ray: Single::new(r),
            keep,
        };
        let mut slots = SLOTS;
        walk::<_, false>(self, &mut w, &mut NearStack::new(&mut slots), 0);
        w.ray.best
    }

    /// The nearest hit with t in [t_min, t_max] among the triangles `keep` accepts (as
    /// [`Bvh::closest_hit`] otherwise).
    pub fn closest_hit_filtered(
        &self,
        ray: &Ray,
        t_min: f32,
        t_max: f32,
        keep: impl FnMut(&Candidate) -> bool,
    ) -> Option<Hit> {
        let r = self.query(ray, t_min, t_max)?;
        let found = self.closest_kept(r, keep)?;
        Some(self.describe_hit(ray, &found))
    }

    /// [`Bvh::closest_hit_rows_of`] among the triangles `keep` accepts (told the lane): lane k
    /// holds what [`Bvh::closest_hit_filtered`] gives lane k's ray, bit for bit.
    pub fn closest_hit_rows_filtered(
        &self,
        rays: &RayPacket,
        (t_min, t_max): (f32, f32),
        used: u32,
        out: &mut HitRows,
        mut keep: impl FnMut(usize, &Candidate) -> bool,
    ) {
        let mut hits = self.camera_rows(rays, t_min, t_max, used);
        let (mut t, mut b1, mut b2) = (hits.t.to_array(), hits.b1.to_array(), hits.b2.to_array());
        for k in lanes(hits.found) {
            let slot = hits.slot[k] as usize;
            let c = self.candidate(slot / 4, slot % 4, t[k], Vec2::new(b1[k], b2[k]));
            if keep(k, &c) {
                continue;
            }
            let ray = Ray::new(
                Vec3::new(rays.origins[0][k], rays.origins[1][k], rays.origins[2][k]),
                Vec3::new(
                    rays.directions[0][k],
                    rays.directions[1][k],
                    rays.directions[2][k],
                ),
            );
            let found = self
                .query(&ray, t_min, t_max)
                .and_then(|r| self.closest_kept(r, |c| keep(k, c)));
            match found {
                Some(f) => {
                    hits.slot[k] = (f.group * 4 + f.lane) as u32;
                    (t[k], b1[k], b2[k]) = (f.t, f.barycentrics.x, f.barycentrics.y);
                }
                None => hits.found &= !(1 << k),
            }
        }
        (hits.t, hits.b1, hits.b2) = (f32x16::new(t), f32x16::new(b1), f32x16::new(b2));
        self.write_rows(&hits, out);
    }
}

#[cfg(test)]
mod tests {
    use crate::{BuildPreset, Bvh, HitRows, PACKET, Ray, RayPacket, SceneGeometry, primitives};
    use glam::Vec3;

    /// Stacked spheres and panes: many triangles behind one another along the rays.
    fn layers() -> Bvh {
        let mut g = SceneGeometry::new();
        for i in 0..4 {
            let mut s = primitives::icosphere(0.6 + 0.2 * i as f32, 2);
            s.positions
                .iter_mut()
                .for_each(|p| *p += Vec3::new(0.0, 0.0, -0.3 * i as f32));
            g.add("sphere", &s, i);
        }
        Bvh::build(g, BuildPreset::Medium).unwrap()
    }

    #[test]
    fn the_nearest_kept_triangle_is_found_as_by_testing_every_one() {
        let bvh = layers();
        let keep = |c: &crate::Candidate| !c.triangle.is_multiple_of(3) && c.material != 1;
        let mut next = crate::test_rng::signed_uniforms(7);
        for _ in 0..400 {
            let o = Vec3::new(1.5 * next(), 1.5 * next(), 3.0);
            let d = Vec3::new(0.3 * next(), 0.3 * next(), -1.0).normalize();
            let ray = Ray::new(o, d);
            let got = bvh.closest_hit_filtered(&ray, 0.0, f32::INFINITY, keep);
            // Brute force: every hit along the ray, the nearest kept one.
            let mut best: Option<(f32, u32)> = None;
            let mut t_min = 0.0;
            while let Some(h) = bvh.closest_hit_brute_force(&ray, t_min, f32::INFINITY) {
                let c = crate::Candidate {
                    triangle: h.triangle,
                    material: h.material,
                    t: h.t,
                    barycentrics: h.barycentrics,
                };
                if keep(&c) {
                    best = Some((h.t, h.triangle));
                    break;
                }
                t_min = f32::from_bits(h.t.to_bits() + 1);
            }
            assert_eq!(got.map(|h| (h.t, h.triangle)), best);
            // Keeping everything is the plain query.
            let all = bvh.closest_hit_filtered(&ray, 0.0, f32::INFINITY, |_| true);
            assert_eq!(all, bvh.closest_hit(&ray, 0.0, f32::INFINITY));
        }
    }

    #[test]
    fn packet_rows_equal_each_lane_alone() {
        let bvh = layers();
        let keep = |c: &crate::Candidate| c.triangle.is_multiple_of(2);
        let mut next = crate::test_rng::signed_uniforms(3);
        for _ in 0..40 {
            let base = Vec3::new(next(), next(), 3.0);
            let rays: Vec<Ray> = (0..PACKET)
                .map(|k| {
                    let o = base + Vec3::new(0.05 * (k % 4) as f32, 0.05 * (k / 4) as f32, 0.0);
                    Ray::new(o, Vec3::new(0.2 * next(), 0.0, -1.0).normalize())
                })
                .collect();
            let packet = RayPacket::from_rays(&rays);
            let mut rows = HitRows::EMPTY;
            let used = 0b1011_1111_1111_0111;
            bvh.closest_hit_rows_filtered(
                &packet,
                (0.0, f32::INFINITY),
                used,
                &mut rows,
                |_, c| keep(c),
            );
            for (k, r) in rays.iter().enumerate() {
                let alone = bvh
                    .closest_hit_filtered(r, 0.0, f32::INFINITY, keep)
                    .filter(|_| used & (1 << k) != 0);
                assert_eq!(rows.found & (1 << k) != 0, alone.is_some(), "lane {k}");
                if let Some(h) = alone {
                    assert_eq!(rows.t[k], h.t);
                    assert_eq!(rows.triangle[k], h.triangle);
                    assert_eq!(rows.barycentrics[0][k], h.barycentrics.x);
                    assert_eq!(rows.position[0][k], h.position.x);
                    assert_eq!(rows.shading_normal[2][k], h.shading_normal.z);
                }
            }
        }
    }
}
