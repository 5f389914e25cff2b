//! The bounding volume hierarchy over a scene's triangles. obvhs builds a binary BVH with PLOC
//! (its build presets select the quality); [`crate::wide`] collapses it into four-wide nodes with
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
//! come from the `RtTriangle` layout). Our slab test uses min/max (sign-agnostic) and the ray's
//! own interval; our stack is checked against the tree's depth at build time.

use crate::error::BvhError;
use crate::hit::{Hit, Ray, RayHit};
use crate::scene::SceneGeometry;
use crate::stats::BvhStats;
use crate::triangle::intersect;
use crate::wide::{STACK, SlabRay, Wide, leaf};
use glam::{Vec2, Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::ray::Ray as ORay;
use obvhs::rt_triangle::RtTriangle;
use obvhs::triangle::Triangle;
use std::mem::MaybeUninit;
use std::str::FromStr;
use std::time::{Duration, Instant};

/// Depth at which the fixed traversal stack could overflow: ordered traversal keeps at most three
/// pending children per level, plus the four of the node being expanded.
pub const MAX_TRAVERSAL_DEPTH: u32 = (STACK as u32 - 4) / 3;

/// obvhs's build presets, from fastest build to fastest traversal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildPreset {
    /// One primitive per leaf, no optimisation.
    Fastest,
    /// Little reinsertion.
    VeryFast,
    /// PLOC search radius 6.
    Fast,
    /// PLOC search radius 14; about Embree's build time (the default).
    #[default]
    Medium,
    /// Spatial pre-splits and wide search.
    Slow,
    /// Full reinsertion.
    VerySlow,
}

impl BuildPreset {
    /// Every preset, in order.
    pub const ALL: [BuildPreset; 6] = [
        Self::Fastest,
        Self::VeryFast,
        Self::Fast,
        Self::Medium,
        Self::Slow,
        Self::VerySlow,
    ];

    /// The preset's name as written on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fastest => "fastest",
            Self::VeryFast => "very-fast",
            Self::Fast => "fast",
            Self::Medium => "medium",
            Self::Slow => "slow",
            Self::VerySlow => "very-slow",
        }
    }

    /// obvhs's parameters for this preset.
    fn params(self) -> BvhBuildParams {
        match self {
            Self::Fastest => BvhBuildParams::fastest_build(),
            Self::VeryFast => BvhBuildParams::very_fast_build(),
            Self::Fast => BvhBuildParams::fast_build(),
            Self::Medium => BvhBuildParams::medium_build(),
            Self::Slow => BvhBuildParams::slow_build(),
            Self::VerySlow => BvhBuildParams::very_slow_build(),
        }
    }
}

impl FromStr for BuildPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|p| p.name()).collect();
                format!(
                    "unknown BVH preset `{s}`: expected one of {}",
                    names.join(", ")
                )
            })
    }
}

/// A scene's triangles with the hierarchy over them.
pub struct Bvh {
    geometry: SceneGeometry,
    wide: Wide,
    /// Triangles in leaf order: `leaf_triangles[i]` is triangle `leaf_to_triangle[i]`.
    leaf_triangles: Vec<RtTriangle>,
    leaf_to_triangle: Vec<u32>,
    stats: BvhStats,
}

impl Bvh {
    /// Builds the hierarchy with obvhs's medium preset.
    pub fn new(geometry: SceneGeometry) -> Result<Self, BvhError> {
        Self::build(geometry, BuildPreset::Medium)
    }

    /// Builds the hierarchy with the given preset; fails if it is too deep to traverse.
    pub fn build(geometry: SceneGeometry, preset: BuildPreset) -> Result<Self, BvhError> {
        let start = Instant::now();
        let tris: Vec<Triangle> = (0..geometry.triangles.len())
            .map(|i| {
                let [v0, v1, v2] = geometry.corners(i).map(Vec3A::from);
                Triangle { v0, v1, v2 }
            })
            .collect();
        let wide = if tris.is_empty() {
            Wide::from_bvh2(&obvhs::bvh2::Bvh2::default())
        } else {
            let bvh2 = build_bvh2_from_tris(&tris, preset.params(), &mut Duration::default());
            if !Wide::leaves_fit(&bvh2) {
                return Err(BvhError::TooLarge {
                    triangles: tris.len(),
                });
            }
            Wide::from_bvh2(&bvh2)
        };
        check_depth(wide.depth)?;
        let leaf_to_triangle = wide.order.clone();
        let leaf_triangles = leaf_to_triangle
            .iter()
            .map(|&i| RtTriangle::from(&tris[i as usize]))
            .collect();
        let mut bvh = Bvh {
            stats: BvhStats {
                triangles: geometry.triangles.len(),
                degenerate_dropped: geometry.degenerate_dropped,
                nodes: wide.nodes.len(),
                depth: wide.depth,
                build_time: start.elapsed(),
                bvh_bytes: 0,
                mesh_bytes: geometry.bytes(),
            },
            geometry,
            wide,
            leaf_triangles,
            leaf_to_triangle,
        };
        bvh.stats.bvh_bytes = bvh.wide.nodes.len() * size_of::<crate::wide::Node4>()
            + bvh.leaf_triangles.len() * size_of::<RtTriangle>()
            + bvh.leaf_to_triangle.len() * size_of::<u32>();
        Ok(bvh)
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
        let r = self.obvhs_ray(ray, t_min, t_max)?;
        let (t, leaf) = self.traverse_closest(r)?;
        Some(self.describe_hit(ray, &r, t, leaf))
    }

    /// The closest hit reduced to what a ray-tracing kernel returns (Embree's `rtcIntersect1`
    /// answers the same): distance, triangle, barycentrics and unnormalised geometric normal.
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<RayHit> {
        let r = self.obvhs_ray(ray, t_min, t_max)?;
        let (t, leaf) = self.traverse_closest(r)?;
        let tri = &self.leaf_triangles[leaf];
        Some(RayHit {
            t,
            triangle: self.leaf_to_triangle[leaf],
            barycentrics: tri.compute_barycentric(&r),
            // RtTriangle keeps ng = (v0 − v1) × (v2 − v0) = −(v1 − v0) × (v2 − v0).
            normal: -Vec3::from(tri.ng),
        })
    }

    /// True when some triangle lies on the ray with t in [t_min, t_max]; stops at the first found.
    pub fn occluded(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        self.occluded_counting(origin, direction, t_max).0
    }

    /// [`Bvh::occluded`] that also reports how many triangles it tested (for tests and statistics).
    pub fn occluded_counting(&self, origin: Vec3, direction: Vec3, t_max: f32) -> (bool, u32) {
        let ray = Ray::new(origin, direction);
        let Some(r) = self.obvhs_ray(&ray, 0.0, t_max) else {
            return (false, 0);
        };
        self.traverse_any(r)
    }

    /// Closest-hit traversal: the parameter and leaf index of the nearest triangle.
    fn traverse_closest(&self, mut r: ORay) -> Option<(f32, usize)> {
        let mut slab = SlabRay::new(r.origin.into(), r.direction.into(), r.tmin, r.tmax);
        // Uninitialised: zeroing 1 KiB per ray costs more than the traversal of a small scene.
        let mut stack = [MaybeUninit::<(f32, u32)>::uninit(); STACK];
        stack[0].write((r.tmin, 0));
        let mut sp = 1;
        let mut best = None;
        let mut hits = [(0.0f32, 0u32); 4];
        while sp > 0 {
            sp -= 1;
            // SAFETY: slots below `sp` were written before `sp` was raised past them.
            let (entry, child) = unsafe { stack[sp].assume_init() };
            if entry > slab.t_max {
                continue;
            }
            if let Some((first, count)) = leaf(child) {
                for i in first..first + count {
                    let t = intersect(&self.leaf_triangles[i], &r);
                    // intersect() answers INFINITY for a miss and keeps t within [tmin, tmax].
                    if t < f32::INFINITY && (best.is_none() || t < r.tmax) {
                        best = Some((t, i));
                        r.tmax = t;
                        slab.t_max = t;
                    }
                }
                continue;
            }
            // Push far to near so the nearest child is expanded next.
            let k = self.wide.ordered_hits(child, &slab, &mut hits);
            for &h in hits[..k].iter().rev() {
                stack[sp].write(h);
                sp += 1;
            }
        }
        best
    }

    /// Any-hit traversal that stops at the first triangle found; also counts triangle tests.
    fn traverse_any(&self, r: ORay) -> (bool, u32) {
        let slab = SlabRay::new(r.origin.into(), r.direction.into(), r.tmin, r.tmax);
        let mut stack = [MaybeUninit::<u32>::uninit(); STACK];
        stack[0].write(0);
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
                        for tri in &self.leaf_triangles[first..first + count] {
                            tests += 1;
                            if intersect(tri, &r) < f32::INFINITY {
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

    /// The closest hit by testing every triangle: the oracle the BVH is checked against.
    pub fn closest_hit_brute_force(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let r = self.obvhs_ray(ray, t_min, t_max)?;
        let (mut best, mut best_leaf) = (f32::INFINITY, None);
        for (leaf, tri) in self.leaf_triangles.iter().enumerate() {
            let t = intersect(tri, &r);
            let better = t < best
                || (t == best
                    && best_leaf.is_some_and(|b: usize| {
                        self.leaf_to_triangle[leaf] < self.leaf_to_triangle[b]
                    }));
            if t < f32::INFINITY && better {
                (best, best_leaf) = (t, Some(leaf));
            }
        }
        best_leaf.map(|leaf| self.describe_hit(ray, &r, best, leaf))
    }

    /// Occlusion by testing every triangle.
    pub fn occluded_brute_force(&self, origin: Vec3, direction: Vec3, t_max: f32) -> bool {
        let ray = Ray::new(origin, direction);
        self.obvhs_ray(&ray, 0.0, t_max).is_some_and(|r| {
            self.leaf_triangles
                .iter()
                .any(|tri| intersect(tri, &r) < f32::INFINITY)
        })
    }

    /// obvhs's ray, or `None` when the ray or the interval cannot hit anything.
    fn obvhs_ray(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ORay> {
        let interval_ok = t_min >= 0.0 && t_max >= t_min; // false for NaN too
        (ray.is_valid() && interval_ok && !self.leaf_triangles.is_empty())
            .then(|| ORay::new(ray.origin.into(), ray.direction.into(), t_min, t_max))
    }

    /// Fills in the attributes of a hit on leaf-ordered triangle `leaf` at parameter `t`.
    fn describe_hit(&self, ray: &Ray, r: &ORay, t: f32, leaf: usize) -> Hit {
        let triangle = self.leaf_to_triangle[leaf];
        let info = &self.geometry.triangles[triangle as usize];
        // (b1, b2): RtTriangle's u weights v1 and v is the weight of v2.
        let b = self.leaf_triangles[leaf].compute_barycentric(r);
        let w = [1.0 - b.x - b.y, b.x, b.y];
        let [p0, p1, p2] = self.geometry.corners(triangle as usize);
        let position = p0 * w[0] + p1 * w[1] + p2 * w[2];
        let geometric_normal = (p1 - p0).cross(p2 - p0).normalize();
        let lerp3 = |a: &[Vec3]| {
            let [i0, i1, i2] = info.vertices.map(|v| v as usize);
            a[i0] * w[0] + a[i1] * w[1] + a[i2] * w[2]
        };
        let shading_normal = if info.smooth {
            lerp3(&self.geometry.normals)
                .try_normalize()
                .unwrap_or(geometric_normal)
        } else {
            geometric_normal
        };
        let uvs = &self.geometry.uvs;
        let [i0, i1, i2] = info.vertices.map(|v| v as usize);
        let uv: Vec2 = uvs[i0] * w[0] + uvs[i1] * w[1] + uvs[i2] * w[2];
        Hit {
            t,
            triangle,
            barycentrics: b,
            position,
            geometric_normal,
            shading_normal,
            uv,
            material: info.material,
            mesh: info.mesh,
            front_face: geometric_normal.dot(ray.direction) < 0.0,
        }
    }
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
    fn every_triangle_sits_in_exactly_one_leaf() {
        let mesh = crate::primitives::icosphere(1.0, 5);
        let mut g = SceneGeometry::new();
        g.add("s", &mesh, 0);
        let bvh = Bvh::new(g).unwrap();
        let mut seen = vec![0u32; bvh.leaf_triangles.len()];
        let mut stack = vec![0u32];
        let mut depth_nodes = 0;
        while let Some(n) = stack.pop() {
            depth_nodes += 1;
            let (used, children) = bvh.wide.nodes[n as usize].child_refs();
            for (slot, &c) in children.iter().enumerate() {
                match crate::wide::leaf(c) {
                    _ if used & (1 << slot) == 0 => {}
                    Some((first, count)) => (first..first + count).for_each(|i| seen[i] += 1),
                    None => stack.push(c),
                }
            }
        }
        assert_eq!(depth_nodes, bvh.wide.nodes.len());
        assert!(seen.iter().all(|&k| k == 1));
        let mut order = bvh.leaf_to_triangle.clone();
        order.sort_unstable();
        assert!(order.iter().enumerate().all(|(i, &t)| i as u32 == t));
    }
}
