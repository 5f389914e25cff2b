//! What building the BVH produced and cost.

use std::time::Duration;

/// Statistics of one BVH build.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BvhStats {
    /// Triangles in the hierarchy.
    pub triangles: usize,
    /// Degenerate (zero-area or non-finite) triangles dropped before the build.
    pub degenerate_dropped: usize,
    /// Eight-wide nodes.
    pub nodes: usize,
    /// Depth of the deepest node (the root is 0).
    pub depth: u32,
    /// Wall-clock time of the whole build: binary BVH, collapse to 8-wide and leaf packing.
    pub build_time: Duration,
    /// The part of it obvhs spent building the binary BVH.
    pub binary_build_time: Duration,
    /// Expected cost of a ray that crosses the scene's box, under the surface area heuristic:
    /// Σ over nodes and leaves of P(enter) × (1 per node, 1 per four-triangle group), with
    /// P(enter) = box area / root box area. A build-quality figure that does not depend on timing.
    pub sah_cost: f32,
    /// Bytes held by the nodes, the packed leaf triangles and their triangle indices.
    pub bvh_bytes: usize,
    /// Of which the eight-wide nodes.
    pub node_bytes: usize,
    /// Of which the four-triangle groups and their lanes' triangle numbers.
    pub leaf_bytes: usize,
    /// Bytes held by the scene's vertex and triangle attributes.
    pub mesh_bytes: usize,
    /// Whether the tree was read from the cache rather than built (`build_time` is then the
    /// time to read it).
    pub cached: bool,
}
