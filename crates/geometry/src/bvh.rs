//! The bounding volume hierarchy over a scene's triangles. obvhs builds a binary BVH with PLOC
//! (its build presets select the quality); [`crate::wide`] collapses it into eight-wide nodes with
//! float bounds that one SIMD slab test checks at once, and the triangles are copied into leaf
//! order so that traversal reads them sequentially. Two queries: the closest hit in
//! [t_min, t_max], and whether anything at all lies in [0, t_max], which stops at the first
//! triangle found.
//!
//! Why our own traversal, and which obvhs pitfalls that avoids: its CWBVH node test clamps entry
//! distances to 1e-4 and ignores `ray.tmin` (hits closer than that were lost); a −0.0 direction
//! component inverts its slab test (the octant test and the reciprocal disagree on the sign); its
//! fixed 32-entry stack silently overwrites its last slot; a plain `break` in `traverse!` only
//! leaves the inner loop; and `Triangle::compute_barycentric` is wrongly scaled (barycentrics here
//! come from the `RtTriangle` layout). Our slab test picks planes by the reciprocal's sign (so −0.0
//! is handled) and uses the ray's own interval; our stack is checked against the tree's depth at
//! build time.

use crate::bvh_cache;
use crate::cache::Cache;
use crate::error::BvhError;
use crate::hit::{Hit, Ray, RayHit};
pub(crate) use crate::lane_info::LaneInfo;
use crate::lane_info::LaneInfos;
use crate::near_far::{NearStack, SLOTS};
use crate::preset::BuildPreset;
use crate::scene::SceneGeometry;
use crate::stats::BvhStats;
use crate::tri4::{Ray4, Tri4};
use crate::walk::{Single, walk};
use crate::wide::{STACK, SlabRay, WIDTH, Wide, leaf};
use glam::{Vec2, Vec3, Vec3A};
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::triangle::Triangle;
use rayon::prelude::*;
use std::mem::MaybeUninit;
use std::time::{Duration, Instant};

/// Depth at which the fixed traversal stack could overflow: traversal keeps at most seven pending
/// children per level, plus the eight of the node being expanded.
pub const MAX_TRAVERSAL_DEPTH: u32 = (STACK as u32 - WIDTH as u32) / (WIDTH as u32 - 1);

/// A scene's triangles with the hierarchy over them.
pub struct Bvh {
    geometry: SceneGeometry,
    wide: Wide,
    /// Each group lane's triangle attributes, copied in the tree's order ([`crate::lane_info`]).
    lane_info: LaneInfos,
    stats: BvhStats,
}

impl Bvh {
    /// Builds the hierarchy with the default preset ([`BuildPreset::Fast`]).
    pub fn new(geometry: SceneGeometry) -> Result<Self, BvhError> {
        Self::build(geometry, BuildPreset::default())
    }

    /// Builds the hierarchy with the given preset; fails if it is too deep to traverse.
    pub fn build(geometry: SceneGeometry, preset: BuildPreset) -> Result<Self, BvhError> {
        Self::build_cached(geometry, preset, None)
    }

    /// Builds the hierarchy as [`Bvh::build`] does, through a cache: a tree built before over
    /// the same positions and triangles with the same preset is read back instead of built.
    pub fn build_cached(
        geometry: SceneGeometry,
        preset: BuildPreset,
        cache: Option<&Cache>,
    ) -> Result<Self, BvhError> {
        let start = Instant::now();
        // On a pool's worker, so that each parallel step of the build runs there at once: from
        // any other thread, every step would be handed to the pool and waited for, at a cost
        // (tens of microseconds each) that outweighs a small mesh's whole build.
        rayon::scope(|_| Self::build_from(geometry, preset, cache, start))
    }

    /// [`Bvh::build_cached`]'s work, on a pool's worker, timed from `start`.
    fn build_from(
        mut geometry: SceneGeometry,
        preset: BuildPreset,
        cache: Option<&Cache>,
        start: Instant,
    ) -> Result<Self, BvhError> {
        // The arrays grew by doubling as meshes were added, and their spare room would be kept
        // for as long as the scene lives (the full dragon's triangles: 25.2 MB for 20.9).
        geometry.shrink_to_fit();
        // The loader's freed heap: the build's arrays are mapped on their own, never in it.
        crate::huge::release_free_memory(geometry.triangles.len());
        let key = cache.map(|_| bvh_cache::key(&geometry, preset));
        let found = cache
            .zip(key)
            .and_then(|(c, k)| bvh_cache::read(c, k, &geometry));
        let cached = found.is_some();
        let (wide, binary_time, sah_cost) = match found {
            Some((wide, sah_cost)) => (wide, Duration::ZERO, sah_cost),
            None => {
                let (wide, binary_time) = build_wide(&geometry, preset)?;
                let sah_cost = wide.sah_cost();
                if let (Some(c), Some(k)) = (cache, key) {
                    bvh_cache::write(c, k, &wide, sah_cost);
                }
                (wide, binary_time, sah_cost)
            }
        };
        // The build's freed temporaries (and the large blocks kept for reuse: the loader's and
        // the build's), before the frame's buffers are made.
        crate::huge::release_free_memory(geometry.triangles.len());
        // From here on the heap's free top goes back from 2 MiB again (`render` kept it from
        // the load on, `crate::keep_freed_memory`).
        crate::huge::trim_freed_memory();
        crate::block_cache::release_kept();
        check_depth(wide.depth)?;
        let lane_info = LaneInfos::new(&wide, &geometry);
        let mut bvh = Bvh {
            stats: BvhStats {
                triangles: geometry.triangles.len(),
                degenerate_dropped: geometry.degenerate_dropped,
                nodes: wide.nodes.len(),
                depth: wide.depth,
                build_time: start.elapsed(),
                binary_build_time: binary_time,
                sah_cost,
                bvh_bytes: 0,
                node_bytes: 0,
                leaf_bytes: 0,
                mesh_bytes: geometry.bytes(),
                cached,
            },
            geometry,
            wide,
            lane_info,
        };
        bvh.stats.node_bytes = bvh.wide.nodes.len() * size_of::<crate::wide::Node8>();
        bvh.stats.leaf_bytes = bvh.wide.groups.len() * size_of::<Tri4>()
            + bvh.wide.group_triangles.len() * size_of::<[u32; 4]>();
        bvh.stats.bvh_bytes = bvh.stats.node_bytes + bvh.stats.leaf_bytes + bvh.lane_info.bytes();
        Ok(bvh)
    }

    /// The triangles, the hierarchy dropped.
    pub fn into_geometry(self) -> SceneGeometry {
        self.geometry
    }

    /// The eight-wide hierarchy.
    pub(crate) fn wide(&self) -> &Wide {
        &self.wide
    }

    /// The attributes of the triangle in lane `slot` % 4 of group `slot` / 4.
    pub(crate) fn lane_attributes(&self, slot: usize) -> &LaneInfo {
        self.lane_info.get(slot)
    }

    /// Every group lane's attributes, in the tree's order.
    pub(crate) fn lane_infos(&self) -> &LaneInfos {
        &self.lane_info
    }

    /// True when the ray is valid and the interval can hold a hit (see [`Bvh::closest_hit`]):
    /// the rule packets check sixteen lanes at once.
    #[cfg(test)]
    pub(crate) fn accepts(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        self.query(ray, t_min, t_max).is_some()
    }

    /// The triangles and their attributes.
    pub fn geometry(&self) -> &SceneGeometry {
        &self.geometry
    }

    /// What the build produced and cost.
    pub fn stats(&self) -> &BvhStats {
        &self.stats
    }

    /// The closest hit with t in [t_min, t_max], or `None`; invalid rays (NaN, infinite or zero
    /// direction) hit nothing.
    pub fn closest_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let r = self.query(ray, t_min, t_max)?;
        let found = self.traverse_closest(r)?;
        Some(self.describe_hit(ray, &found))
    }

    /// The closest hit reduced to what a ray-tracing kernel returns (Embree's `rtcIntersect1`
    /// answers the same): distance, triangle, barycentrics and unnormalised geometric normal.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<RayHit> {
        let r = self.query(ray, t_min, t_max)?;
        let f = self.traverse_closest(r)?;
        Some(self.ray_hit(&f))
    }

    /// The kernel's answer for a hit found by traversal.
    pub(crate) fn ray_hit(&self, f: &Found) -> RayHit {
        RayHit {
            t: f.t,
            triangle: self.wide.group_triangles[f.group][f.lane],
            barycentrics: f.barycentrics,
            normal: self.wide.groups[f.group].normal(f.lane),
        }
    }

    /// True when some triangle lies on the ray with t in [0, t_max]; stops at the first found.
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        self.query(&Ray::new(origin, direction), 0.0, t_max)
            .is_some_and(|r| self.traverse_any(r).0)
    }

    #[cfg(any(test, feature = "testing"))]
    /// [`Bvh::occluded`] that also reports how many triangle lanes it tested, four per SIMD group
    /// (for tests and statistics).
    pub fn occluded_counting(&self, origin: Vec3, direction: Vec3, t_max: f32) -> (bool, u32) {
        let ray = Ray::new(origin, direction);
        let Some(r) = self.query(&ray, 0.0, t_max) else {
            return (false, 0);
        };
        self.traverse_any(r)
    }

    /// Closest-hit traversal ([`crate::walk`]): where the nearest triangle was found. Inlined
    /// into its callers: called on its own, its walk ran 10–13 % slower.
    #[inline(always)]
    pub(crate) fn traverse_closest(&self, r: Query) -> Option<Found> {
        let mut slots = SLOTS;
        let mut stack = NearStack::new(&mut slots);
        let mut single = Single::new(r);
        walk::<_, false>(self, &mut single, &mut stack, 0);
        single.best
    }

    /// Any-hit traversal that stops at the first triangle found; also counts lanes tested.
    fn traverse_any(&self, r: Query) -> (bool, u32) {
        self.traverse_any_from(0, r)
    }

    /// [`Bvh::traverse_any`] of the subtree under inner node `node`.
    pub(crate) fn traverse_any_from(&self, node: u32, r: Query) -> (bool, u32) {
        self.any_from(node, r, |_, h| h.mask != 0)
    }

    /// Any-hit traversal of the subtree under `node` that asks `blocks` about each leaf group
    /// the ray meets (its index, and which lanes it hits where): stops at the first true.
    /// Also counts lanes tested.
    #[inline(always)]
    pub(crate) fn any_from(
        &self,
        node: u32,
        r: Query,
        mut blocks: impl FnMut(usize, &crate::tri4::Hit4) -> bool,
    ) -> (bool, u32) {
        let slab = SlabRay::new(r.origin, r.direction, r.tmin, r.tmax);
        let ray4 = Ray4::new(r.origin, r.direction);
        let mut stack = [MaybeUninit::<u32>::uninit(); STACK];
        stack[0].write(node);
        let mut sp = 1;
        let mut tests = 0;
        while sp > 0 {
            sp -= 1;
            // SAFETY: slots below `sp` were written before `sp` was raised past them.
            let (mut mask, children) = self.wide.hits(unsafe { stack[sp].assume_init() }, &slab);
            while mask != 0 {
                let child = children[mask.trailing_zeros() as usize];
                mask &= mask - 1;
                match leaf(child) {
                    Some((first, count)) => {
                        for (g, group) in self.wide.groups[first..first + count].iter().enumerate()
                        {
                            tests += 4;
                            if blocks(first + g, &group.intersect(&ray4, r.tmin, r.tmax)) {
                                return (true, tests);
                            }
                        }
                    }
                    None => {
                        stack[sp].write(child);
                        sp += 1;
                    }
                }
            }
        }
        (false, tests)
    }

    #[cfg(any(test, feature = "testing"))]
    /// The closest hit by testing every triangle: the oracle the BVH is checked against (with
    /// the same triangle test, so distances agree to the bit).
    pub fn closest_hit_brute_force(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let r = self.query(ray, t_min, t_max)?;
        let ray4 = Ray4::new(ray.origin, ray.direction);
        let mut best: Option<Found> = None;
        for (g, group) in self.wide.groups.iter().enumerate() {
            let h = group.intersect(&ray4, r.tmin, r.tmax);
            for lane in (0..4).filter(|l| h.mask & (1 << l) != 0) {
                let t = h.t[lane];
                let id = self.wide.group_triangles[g][lane];
                let better = best.as_ref().is_none_or(|b| {
                    t < b.t || (t == b.t && id < self.wide.group_triangles[b.group][b.lane])
                });
                if better {
                    let barycentrics = Vec2::new(h.b1[lane], h.b2[lane]);
                    best = Some(Found {
                        t,
                        group: g,
                        lane,
                        barycentrics,
                    });
                }
            }
        }
        best.map(|f| self.describe_hit(ray, &f))
    }

    #[cfg(any(test, feature = "testing"))]
    /// Occlusion by testing every triangle.
    pub fn occluded_brute_force(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        let ray = Ray::new(origin, direction);
        let ray4 = Ray4::new(origin, direction);
        self.query(&ray, 0.0, t_max).is_some_and(|r| {
            self.wide
                .groups
                .iter()
                .any(|g| g.intersect(&ray4, r.tmin, r.tmax).mask != 0)
        })
    }

    /// The query, or `None` when the ray or the interval cannot hit anything.
    pub(crate) fn query(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Query> {
        let interval_ok = t_min >= 0.0 && t_max >= t_min; // false for NaN too
        (ray.is_valid() && interval_ok && !self.wide.groups.is_empty()).then_some(Query {
            origin: ray.origin,
            direction: ray.direction,
            tmin: t_min,
            tmax: t_max,
        })
    }

    /// Fills in the attributes of a hit found by traversal ([`Bvh::describe`] of one lane).
    pub(crate) fn describe_hit(&self, ray: &Ray, f: &Found) -> Hit {
        let b = f.barycentrics;
        let slot = f.group * 4 + f.lane;
        let d = self.describe::<f32>(1, &[slot as u32; crate::PACKET], b.x, b.y);
        let info = self.lane_info.get(slot);
        let uv = if info.textured() {
            let [i0, i1, i2] = info.vertices.map(|v| v as usize);
            let uvs = &self.geometry.uvs;
            uvs[i0] * (1.0 - b.x - b.y) + uvs[i1] * b.x + uvs[i2] * b.y
        } else {
            Vec2::ZERO
        };
        let geometric_normal = Vec3::from_array(d.geometric_normal);
        let triangle = self.wide.group_triangles[f.group][f.lane];
        Hit {
            t: f.t,
            triangle,
            barycentrics: b,
            position: Vec3::from_array(d.position),
            geometric_normal,
            shading_normal: Vec3::from_array(d.shading_normal),
            uv,
            material: info.material(),
            mesh: self.geometry.triangles[triangle as usize].mesh,
            front_face: geometric_normal.dot(ray.direction) < 0.0,
        }
    }
}

/// A checked ray and its interval.
#[derive(Clone, Copy)]
pub(crate) struct Query {
    pub origin: Vec3,
    pub direction: Vec3,
    pub tmin: f32,
    pub tmax: f32,
}

/// Where traversal found a hit: its distance, group and lane, and barycentrics (b1, b2).
pub(crate) struct Found {
    pub t: f32,
    pub group: usize,
    pub lane: usize,
    pub barycentrics: Vec2,
}

/// The eight-wide tree over the geometry's triangles, and the time the binary one took.
fn build_wide(geometry: &SceneGeometry, preset: BuildPreset) -> Result<(Wide, Duration), BvhError> {
    if geometry.triangles.is_empty() {
        let empty = crate::collapse::collapse(obvhs::bvh2::Bvh2::default(), geometry, None);
        return Ok((empty, Duration::ZERO));
    }
    let t = Instant::now();
    if preset == BuildPreset::Morton {
        // The scene's own triangles, read in place: no copy for obvhs.
        let bvh2 = crate::morton::build(geometry);
        let binary_time = t.elapsed();
        let w = collapse_checked(bvh2, geometry, preset)?;
        return Ok((w, binary_time));
    }
    let params = preset.params();
    if params.pre_split {
        // Splits need the triangles as obvhs takes them.
        let tris = build_triangles(geometry);
        let bvh2 = build_bvh2_from_tris(&tris, params, &mut Duration::default());
        let binary_time = t.elapsed();
        let w = collapse_checked(bvh2, &tris[..], preset)?;
        return Ok((w, binary_time));
    }
    let bvh2 = crate::ploc::build(geometry, &params);
    let binary_time = t.elapsed();
    let w = collapse_checked(bvh2, geometry, preset)?;
    Ok((w, binary_time))
}

/// The eight-wide tree collapsed from `bvh2` over `tris`, if its leaves fit the wide format.
fn collapse_checked<T: crate::collapse::Corners + ?Sized>(
    bvh2: obvhs::bvh2::Bvh2,
    tris: &T,
    preset: BuildPreset,
) -> Result<Wide, BvhError> {
    if !Wide::leaves_fit(&bvh2) {
        return Err(BvhError::TooLarge {
            triangles: bvh2.primitive_indices.len(),
        });
    }
    Ok(crate::collapse::collapse(bvh2, tris, preset.plan_beam()))
}

/// The scene's triangles as obvhs takes them, in the scene's order.
pub(crate) fn build_triangles(geometry: &SceneGeometry) -> Vec<Triangle> {
    (0..geometry.triangles.len())
        .into_par_iter()
        .map(|i| {
            let [v0, v1, v2] = geometry.corners(i).map(Vec3A::from);
            Triangle { v0, v1, v2 }
        })
        .collect()
}

/// Refuses a tree whose traversal could overflow the fixed stack.
fn check_depth(depth: u32) -> Result<(), BvhError> {
    if depth >= MAX_TRAVERSAL_DEPTH {
        return Err(BvhError::TooDeep {
            depth,
            limit: MAX_TRAVERSAL_DEPTH,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_at_the_stack_limit_is_refused() {
        assert_eq!(check_depth(MAX_TRAVERSAL_DEPTH - 1), Ok(()));
        let limit = MAX_TRAVERSAL_DEPTH;
        assert_eq!(
            check_depth(limit),
            Err(BvhError::TooDeep {
                depth: limit,
                limit
            })
        );
    }

    #[test]
    fn sah_cost_of_one_leaf_is_the_root_plus_one_group() {
        // Four triangles in two far-apart squares pack into one leaf whose box is the root's:
        // cost = 1 (root) + 1 group × area/area = 2.
        let corners = |x: f32| [0.0, 1.0, 1.0, 0.0].map(|dx| x + dx);
        let positions: Vec<Vec3> = [0.0, 9.0]
            .into_iter()
            .flat_map(|x| {
                let (xs, zs) = (corners(x), [0.0, 0.0, 1.0, 1.0]);
                (0..4).map(move |i| Vec3::new(xs[i], 0.0, zs[i]))
            })
            .collect();
        let tris = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        let mut g = SceneGeometry::new();
        g.add("q", &crate::Mesh::new("q", positions, tris), 0);
        let bvh = Bvh::new(g).unwrap();
        assert_eq!(bvh.stats().sah_cost, 2.0);
        let mut g = SceneGeometry::new();
        g.add("s", &crate::primitives::icosphere(1.0, 4), 0);
        assert!(Bvh::new(g).unwrap().stats().sah_cost > 2.0);
    }

    #[test]
    fn every_triangle_sits_in_exactly_one_leaf_inside_its_boxes() {
        for preset in BuildPreset::ALL {
            let mesh = crate::primitives::icosphere(1.0, 5);
            let mut g = SceneGeometry::new();
            g.add("s", &mesh, 0);
            check_leaves(&Bvh::build(g, preset).unwrap());
        }
    }

    /// Every triangle sits in exactly one leaf, and inside the box of each slot above it.
    fn check_leaves(bvh: &Bvh) {
        let mut seen = vec![0u32; bvh.wide.groups.len()];
        // (node, the boxes of the slots above it)
        let mut stack = vec![(0u32, Vec::<(Vec3, Vec3)>::new())];
        let mut depth_nodes = 0;
        while let Some((n, boxes)) = stack.pop() {
            depth_nodes += 1;
            let node = &bvh.wide.nodes[n as usize];
            let (used, children) = node.child_refs();
            for (slot, &c) in children.iter().enumerate() {
                if used & (1 << slot) == 0 {
                    continue;
                }
                let [x, y, z] = [0, 1, 2].map(|a| node.slab(a, slot));
                let mut inner = boxes.clone();
                inner.push((Vec3::new(x[0], y[0], z[0]), Vec3::new(x[1], y[1], z[1])));
                match crate::wide::leaf(c) {
                    Some((first, count)) => {
                        seen[first..first + count].iter_mut().for_each(|s| *s += 1);
                        let tris = bvh.wide.group_triangles[first..first + count].iter();
                        for &t in tris.flatten().filter(|&&t| t != u32::MAX) {
                            for p in bvh.geometry.corners(t as usize) {
                                let inside = |(lo, hi): &(Vec3, Vec3)| {
                                    p.cmpge(*lo).all() && p.cmple(*hi).all()
                                };
                                assert!(inner.iter().all(inside));
                            }
                        }
                    }
                    None => stack.push((c, inner)),
                }
            }
        }
        assert_eq!(depth_nodes, bvh.wide.nodes.len());
        assert!(seen.iter().all(|&k| k == 1));
        let mut order: Vec<u32> = bvh
            .wide
            .group_triangles
            .iter()
            .flatten()
            .copied()
            .filter(|&t| t != u32::MAX)
            .collect();
        order.sort_unstable();
        assert!(order.iter().enumerate().all(|(i, &t)| i as u32 == t));
    }
}
