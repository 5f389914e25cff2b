//! The binary tree of obvhs's PLOC builder (parallel locally-ordered clustering: leaves sorted
//! along a Morton curve, each merged with its nearest neighbour by surface area within a
//! window, pass after pass), then obvhs's reinsertion and leaf collapse, exactly as its
//! `build_bvh2_from_tris` without pre-splits. What differs is memory: the leaves are made
//! straight from the scene's triangles, with no copy of them in obvhs's `Triangle` (48 bytes a
//! triangle), and the builder's sort and merge buffers are freed before the reinsertion passes
//! rather than after them.

use crate::scene::SceneGeometry;
use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::leaf_collapser::collapse;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::ploc::{PlocBuilder, PlocSearchDistance};
use obvhs::triangle::Triangle;
use rayon::prelude::*;

/// The binary tree over the scene's triangles with `params` (whose `pre_split` must be off:
/// splits need the triangles as obvhs takes them).
pub(crate) fn build(geometry: &SceneGeometry, params: &BvhBuildParams) -> Bvh2 {
    debug_assert!(
        !params.pre_split,
        "pre-splits go through obvhs's own builder"
    );
    let n = geometry.triangles.len();
    let mut bvh = Bvh2::zeroed(n);
    bvh.reset_for_reuse(n, Some((0..n as u32).collect()));
    if n == 0 {
        return bvh;
    }
    let mut builder = PlocBuilder::with_capacity(n);
    // Leaf i holds triangle i, its box the one obvhs's Triangle::aabb gives; the scene's box is
    // their union, taken in the same pass.
    let total = builder
        .current_nodes
        .par_iter_mut()
        .with_min_len(1 << 12)
        .enumerate()
        .fold(Aabb::empty, |mut total, (i, node)| {
            let [v0, v1, v2] = geometry.corners(i).map(Vec3A::from);
            let aabb = Triangle { v0, v1, v2 }.aabb();
            total.extend(aabb.min).extend(aabb.max);
            *node = Bvh2Node::new(aabb, 1, i as u32);
            total
        })
        .reduce(Aabb::empty, |a, b| a.union(&b));
    let (precision, threshold) = (params.sort_precision, params.search_depth_threshold);
    let b = &mut builder;
    match params.ploc_search_distance {
        PlocSearchDistance::Minimum => {
            b.build_ploc_from_leaves::<1, false>(&mut bvh, total, precision, threshold)
        }
        PlocSearchDistance::VeryLow => {
            b.build_ploc_from_leaves::<2, false>(&mut bvh, total, precision, threshold)
        }
        PlocSearchDistance::Low => {
            b.build_ploc_from_leaves::<6, false>(&mut bvh, total, precision, threshold)
        }
        PlocSearchDistance::Medium => {
            b.build_ploc_from_leaves::<14, false>(&mut bvh, total, precision, threshold)
        }
        PlocSearchDistance::High => {
            b.build_ploc_from_leaves::<24, false>(&mut bvh, total, precision, threshold)
        }
        PlocSearchDistance::VeryHigh => {
            b.build_ploc_from_leaves::<32, false>(&mut bvh, total, precision, threshold)
        }
    }
    drop(builder);
    crate::huge::release_free_memory(n);
    let mut reinsertion = ReinsertionOptimizer::default();
    reinsertion.run(&mut bvh, params.reinsertion_batch_ratio, None);
    collapse(
        &mut bvh,
        params.max_prims_per_leaf.clamp(1, 255),
        params.collapse_traversal_cost,
    );
    let ratio =
        params.reinsertion_batch_ratio * params.post_collapse_reinsertion_batch_ratio_multiplier;
    reinsertion.run(&mut bvh, ratio, None);
    bvh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::BuildPreset;
    use obvhs::bvh2::builder::build_bvh2_from_tris;
    use std::time::Duration;

    /// Below obvhs's parallel threshold (where its scene box is the leaves' own), the tree is
    /// obvhs's own builder's, node for node, for every preset without pre-splits.
    #[test]
    fn same_tree_as_obvhs_builder() {
        for (n, seed) in [(1, 3), (2, 5), (37, 7), (5000, 11), (40_000, 13)] {
            let tris = crate::test_rng::triangle_soup(n, seed, 4.0, 0.5);
            let g = crate::test_rng::soup_scene(&tris);
            for preset in BuildPreset::ALL {
                let params = preset.params();
                if params.pre_split {
                    continue;
                }
                let ours = build(&g, &params);
                let theirs = build_bvh2_from_tris(&tris, params, &mut Duration::default());
                assert_eq!(
                    ours.primitive_indices, theirs.primitive_indices,
                    "{n} {preset:?}"
                );
                assert_eq!(ours.nodes.len(), theirs.nodes.len());
                for (a, b) in ours.nodes.iter().zip(&theirs.nodes) {
                    assert_eq!(
                        bytemuck::bytes_of(a),
                        bytemuck::bytes_of(b),
                        "{n} {preset:?}"
                    );
                }
            }
        }
    }

    /// Past the threshold the scene box is the leaves' exact union (obvhs's own also takes in
    /// the origin there): a valid tree all the same (obvhs's check: every triangle in one
    /// leaf whose box holds it, every box holding its children).
    #[test]
    fn large_scene_tree_is_valid() {
        let tris = crate::test_rng::triangle_soup(600_000, 17, 4.0, 0.01)
            .into_iter()
            .map(|t| {
                // Off the origin, where obvhs's box and the exact one differ.
                let d = Vec3A::splat(10.0);
                Triangle {
                    v0: t.v0 + d,
                    v1: t.v1 + d,
                    v2: t.v2 + d,
                }
            })
            .collect::<Vec<_>>();
        let g = crate::test_rng::soup_scene(&tris);
        let b = build(&g, &BuildPreset::Medium.params());
        b.validate(&tris, false, false);
    }
}
