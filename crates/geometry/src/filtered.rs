//! Any-hit queries whose caller decides, hit by hit, what blocks: the ray meets every triangle
//! on [0, t_max] at most once (in traversal order, not distance order), and the filter says of
//! each candidate whether it blocks (traversal stops) or lets the ray pass (traversal goes on).
//! A tracer uses it for surfaces a shadow ray passes through (glass filtering the light, cut-out
//! textures); the plain [`Bvh::occluded`] is the filter that blocks at every hit.

use crate::PACKET;
use crate::bvh::{Bvh, Query};
use crate::hit::Ray;
use crate::packet::{Packet, RayPacket};
use crate::packet_leaf::test_group;
use crate::packet_walk::Blocks;
use glam::{Vec2, Vec3};
use lanes::lanes;

/// A triangle a ray meets, as the filter of [`Bvh::occluded_filtered`] sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// The triangle's index in the scene.
    pub triangle: u32,
    /// Its scene-wide material index.
    pub material: u32,
    /// The distance along the ray.
    pub t: f32,
    /// Barycentrics (b1, b2) of the point met.
    pub barycentrics: Vec2,
}

impl Bvh {
    /// The candidate of group `g`'s triangle in lane `lane`, met at t with barycentrics b.
    #[inline(always)]
    pub(crate) fn candidate(&self, g: usize, lane: usize, t: f32, b: Vec2) -> Candidate {
        Candidate {
            triangle: self.wide().group_triangles[g][lane],
            material: self.lane_attributes(g * 4 + lane).material(),
            t,
            barycentrics: b,
        }
    }

    /// [`Bvh::occluded_filtered`] of a query, from `node` down.
    #[inline(always)]
    fn filtered_from(
        &self,
        node: u32,
        r: Query,
        mut blocks: impl FnMut(&Candidate) -> bool,
    ) -> bool {
        self.any_from(node, r, |g, h| {
            let mut hit = h.mask;
            // Lanes read from arrays: a vector indexed by a variable lane compiles to a jump
            // table, whose indirect jump is a guess.
            let (t, b1, b2) = (h.t.to_array(), h.b1.to_array(), h.b2.to_array());
            while hit != 0 {
                let lane = hit.trailing_zeros() as usize & 3;
                hit &= hit - 1;
                let b = Vec2::new(b1[lane], b2[lane]);
                if blocks(&self.candidate(g, lane, t[lane], b)) {
                    return true;
                }
            }
            false
        })
        .0
    }

    /// True when some triangle on the ray with t in [0, t_max] blocks, as `blocks` decides for
    /// each triangle met (each at most once); false when every one lets the ray pass.
    pub fn occluded_filtered(
        &self,
        origin: Vec3,
        direction: Vec3,
        t_max: f32,
        blocks: impl FnMut(&Candidate) -> bool,
    ) -> bool {
        self.query(&Ray::new(origin, direction), 0.0, t_max)
            .is_some_and(|r| self.filtered_from(0, r, blocks))
    }

    /// [`Bvh::occluded_filtered`] for the lanes of `used` below `rays.len`, traced as one
    /// occlusion packet (as [`Bvh::occluded_rows`]): bit i set when ray i is blocked; `blocks`
    /// is told the lane. Other lanes read 0. Each lane is offered the same triangles as its
    /// ray alone would be, though not necessarily in the same order.
    pub fn occluded_rows_filtered(
        &self,
        rays: &RayPacket,
        t_max: [f32; PACKET],
        used: u32,
        blocks: impl FnMut(usize, &Candidate) -> bool,
    ) -> u32 {
        let mut p = Packet::of_rows::<false>(self, rays, 0.0, t_max, used);
        self.packet_any_with(&mut p, &mut Filter(blocks))
    }
}

/// A caller's filter as what blocks an occlusion packet's lanes.
struct Filter<F>(F);

impl<F: FnMut(usize, &Candidate) -> bool> Blocks for Filter<F> {
    #[inline(always)]
    fn group(&mut self, bvh: &Bvh, g: usize, p: &mut Packet) -> u32 {
        test_group(&bvh.wide().groups[g], p, |tests, _| {
            let mut blocked = 0u32;
            for (tri, (mask, t, b1, b2)) in tests.iter().enumerate() {
                let (t, b1, b2) = (t.as_array(), b1.as_array(), b2.as_array());
                for lane in lanes(mask.to_bitmask() & !blocked) {
                    let c = bvh.candidate(g, tri, t[lane], Vec2::new(b1[lane], b2[lane]));
                    if (self.0)(lane, &c) {
                        blocked |= 1 << lane;
                    }
                }
            }
            blocked
        })
    }

    #[inline(always)]
    fn single(&mut self, bvh: &Bvh, node: u32, lane: usize, q: Query) -> bool {
        bvh.filtered_from(node, q, |c| (self.0)(lane, c))
    }
}

#[cfg(test)]
mod tests {
    use crate::{Bvh, Mesh, SceneGeometry};
    use glam::Vec3;

    /// Three parallel unit quads across the x axis at x = 1, 2, 3, of materials 0, 1, 2.
    fn panes() -> Bvh {
        let mut g = SceneGeometry::new();
        for i in 0..3u32 {
            let x = 1.0 + i as f32;
            let corners = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)];
            let positions = corners.map(|(y, z)| Vec3::new(x, y, z)).to_vec();
            let quad = Mesh::new("pane", positions, vec![[0, 1, 2], [0, 2, 3]]).with_material(i);
            g.add(&format!("pane{i}"), &quad, 0);
        }
        Bvh::build(g, crate::BuildPreset::Medium).unwrap()
    }

    #[test]
    fn every_triangle_on_the_segment_is_offered_once_and_the_filter_decides() {
        let bvh = panes();
        let (o, d) = (Vec3::new(0.0, 0.1, 0.2), Vec3::X);
        let mut seen = Vec::new();
        let blocked = bvh.occluded_filtered(o, d, 10.0, |c| {
            seen.push((c.material, c.t));
            false
        });
        assert!(!blocked);
        seen.sort_by(|a, b| a.1.total_cmp(&b.1));
        let materials: Vec<u32> = seen.iter().map(|s| s.0).collect();
        assert_eq!(materials, [0, 1, 2], "each pane once");
        for (i, (_, t)) in seen.iter().enumerate() {
            assert!((t - (1.0 + i as f32)).abs() < 1e-5);
        }
        // Only what lies within reach is offered.
        let mut n = 0;
        bvh.occluded_filtered(o, d, 2.5, |_| {
            n += 1;
            false
        });
        assert_eq!(n, 2);
        // Blocking at material 1 stops there; the plain query is the filter that always blocks.
        assert!(bvh.occluded_filtered(o, d, 10.0, |c| c.material == 1));
        assert!(!bvh.occluded_filtered(o, d, 1.5, |c| c.material == 1));
        assert_eq!(
            bvh.occluded_filtered(o, d, 10.0, |_| true),
            bvh.occluded(o, d, 10.0)
        );
        // A ray that misses is offered nothing.
        assert!(!bvh.occluded_filtered(o, Vec3::Y, 10.0, |_| panic!("no candidate")));
    }

    #[test]
    fn a_packet_offers_each_lane_what_its_ray_alone_is_offered() {
        use crate::{PACKET, Ray, RayPacket};
        let bvh = panes();
        // Sixteen rays at slightly different heights and slopes, some missing the panes.
        let rays: Vec<Ray> = (0..PACKET)
            .map(|k| {
                let y = -0.7 + 0.09 * k as f32;
                Ray::new(Vec3::new(0.0, y, 0.1), Vec3::new(1.0, 0.02 * k as f32, 0.0))
            })
            .collect();
        let packet = RayPacket::from_rays(&rays);
        for reach in [1.5f32, 2.5, 10.0] {
            for stop_at in [None, Some(1), Some(2)] {
                let mut seen = vec![Vec::new(); PACKET];
                let blocked =
                    bvh.occluded_rows_filtered(&packet, [reach; PACKET], u32::MAX, |k, c| {
                        seen[k].push(c.triangle);
                        Some(c.material) == stop_at
                    });
                for (k, r) in rays.iter().enumerate() {
                    let mut alone = Vec::new();
                    let b = bvh.occluded_filtered(r.origin, r.direction, reach, |c| {
                        alone.push(c.triangle);
                        Some(c.material) == stop_at
                    });
                    assert_eq!(b, blocked & (1 << k) != 0, "lane {k}");
                    if !b {
                        seen[k].sort();
                        alone.sort();
                        assert_eq!(seen[k], alone, "lane {k}, reach {reach}");
                    }
                }
            }
        }
    }
}
