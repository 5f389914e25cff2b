//! The bounding volume hierarchy over a scene's triangles: an 8-wide compressed BVH (CWBVH,
//! Ylitie et al. 2017) built by obvhs with PLOC, its triangles copied into leaf order so that
//! traversal reads them sequentially. Two queries: the closest hit in (t_min, t_max], and whether
//! anything at all lies in (0, t_max), which stops at the first triangle found.
//!
//! obvhs pitfalls handled here: `Triangle::compute_barycentric` is wrongly scaled, so
//! barycentrics come from the `RtTriangle` layout; the node test ignores `ray.tmin`, so callers
//! offset origins with [`crate::offset_ray_origin`]; the traversal stack holds 32 entries, so a
//! deeper tree is refused at build time; a −0.0 direction component would invert its slab test; and early exit uses a labelled block, since a plain
//! `break` in `traverse!` only leaves its inner loop.

use crate::error::BvhError;
use crate::hit::{Hit, Ray, RayHit};
use crate::scene::SceneGeometry;
use crate::stats::BvhStats;
use crate::triangle::intersect;
// `UVec2` must be in scope for obvhs's `traverse!` macro.
use glam::{UVec2, Vec2, Vec3, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::ray::Ray as ORay;
use obvhs::rt_triangle::RtTriangle;
use obvhs::triangle::Triangle;
use obvhs::{BvhBuildParams, traverse};
use std::str::FromStr;
use std::time::{Duration, Instant};

/// Depth at which obvhs's fixed 32-entry traversal stack could overflow.
pub const MAX_TRAVERSAL_DEPTH: u32 = 32;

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
    cwbvh: CwBvh,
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
        let cwbvh = if tris.is_empty() {
            CwBvh::default()
        } else {
            build_cwbvh_from_tris(&tris, preset.params(), &mut Duration::default())
        };
        let depth = tree_depth(&cwbvh);
        check_depth(depth)?;
        let leaf_to_triangle = cwbvh.primitive_indices.clone();
        let leaf_triangles = leaf_to_triangle
            .iter()
            .map(|&i| RtTriangle::from(&tris[i as usize]))
            .collect();
        let mut bvh = Bvh {
            stats: BvhStats {
                triangles: geometry.triangles.len(),
                degenerate_dropped: geometry.degenerate_dropped,
                nodes: cwbvh.nodes.len(),
                depth,
                build_time: start.elapsed(),
                bvh_bytes: 0,
                mesh_bytes: geometry.bytes(),
            },
            geometry,
            cwbvh,
            leaf_triangles,
            leaf_to_triangle,
        };
        bvh.stats.bvh_bytes = bvh.cwbvh.nodes.len() * size_of::<obvhs::cwbvh::node::CwBvhNode>()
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
        let mut node_ray = node_test_ray(&r);
        let mut best = None;
        let mut state = self.cwbvh.new_traversal(r.direction);
        let mut node;
        traverse!(
            self.cwbvh,
            node,
            state,
            node.intersect_ray(&node_ray, state.oct_inv4),
            {
                let id = state.primitive_id as usize;
                let t = intersect(&self.leaf_triangles[id], &r);
                if t < r.tmax {
                    best = Some((t, id));
                    r.tmax = t;
                    node_ray.tmax = t + NODE_EPSILON;
                }
            }
        );
        best
    }

    /// Any-hit traversal that stops at the first triangle found; also counts triangle tests.
    fn traverse_any(&self, r: ORay) -> (bool, u32) {
        let node_ray = node_test_ray(&r);
        let mut tests = 0;
        let mut occluded = false;
        let mut state = self.cwbvh.new_traversal(r.direction);
        let mut node;
        // The labelled block is what actually ends traversal at the first hit.
        'traversal: {
            traverse!(
                self.cwbvh,
                node,
                state,
                node.intersect_ray(&node_ray, state.oct_inv4),
                {
                    tests += 1;
                    // intersect() answers INFINITY for a miss, a t within [tmin, tmax] for a hit.
                    if intersect(&self.leaf_triangles[state.primitive_id as usize], &r)
                        < f32::INFINITY
                    {
                        occluded = true;
                        break 'traversal;
                    }
                }
            );
        }
        (occluded, tests)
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
        (ray.is_valid() && interval_ok && !self.leaf_triangles.is_empty()).then(|| {
            // Adding +0.0 turns -0.0 into +0.0: obvhs inverts a -0.0 component to -1/ε while
            // its octant test reads it as positive, and the ray would then miss every box.
            let direction = Vec3A::from(ray.direction) + Vec3A::ZERO;
            ORay::new(ray.origin.into(), direction, t_min, t_max)
        })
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

/// obvhs's CWBVH node test clamps each box's entry to this parameter and ignores `ray.tmin`.
const NODE_EPSILON: f32 = 1e-4;

/// The ray the node test sees: moved back by [`NODE_EPSILON`] so that every box reaching t ≥ 0
/// of the real ray is entered (the clamp would otherwise drop hits closer than 1e-4). Triangles
/// are still tested with the real ray and its exact interval.
fn node_test_ray(r: &ORay) -> ORay {
    ORay::new(
        r.origin - r.direction * NODE_EPSILON,
        r.direction,
        0.0,
        r.tmax + NODE_EPSILON,
    )
}

/// Depth of the deepest node below the root (the root has depth 0).
fn tree_depth(bvh: &CwBvh) -> u32 {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut stack = vec![(0u32, 0u32)];
    while let Some((index, depth)) = stack.pop() {
        deepest = deepest.max(depth);
        let node = &bvh.nodes[index as usize];
        for child in 0..8 {
            if !node.is_child_empty(child) && !node.is_leaf(child) {
                stack.push((node.child_node_index(child), depth + 1));
            }
        }
    }
    deepest
}

/// Refuses a tree whose traversal could overflow obvhs's fixed stack.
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
        assert_eq!(
            check_depth(MAX_TRAVERSAL_DEPTH),
            Err(BvhError::TooDeep {
                depth: 32,
                limit: 32
            })
        );
    }

    #[test]
    fn our_depth_matches_obvhs_validation() {
        let mesh = crate::primitives::icosphere(1.0, 5);
        let mut g = SceneGeometry::new();
        g.add("s", &mesh, 0);
        let bvh = Bvh::new(g).unwrap();
        let tris: Vec<RtTriangle> = bvh.leaf_triangles.clone();
        let report = bvh.cwbvh.validate(&tris, true);
        assert_eq!(bvh.stats.depth, report.max_depth);
        assert!(bvh.stats.depth > 1);
    }
}
