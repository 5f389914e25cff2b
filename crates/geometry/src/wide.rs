//! A 4-wide BVH with float bounds in structure-of-arrays layout, so one SIMD slab test
//! (Kay & Kajiya) checks a ray against four child boxes at once:
//! t_near = max over axes of min((lo − o)·d⁻¹, (hi − o)·d⁻¹), t_far likewise with max/min, and a
//! child is entered when t_near ≤ t_far·(1 + 2γ₃) (the robust bound of Ize 2013). It is made by
//! collapsing obvhs's PLOC binary BVH: each node adopts the children of its largest children
//! until it has four. Closest-hit traversal visits children near to far and skips any whose
//! entry lies beyond the closest hit so far; any-hit traversal stops at the first triangle hit.

use glam::{BVec4A, Vec3, Vec4};
use obvhs::bvh2::Bvh2;

/// A child reference: an inner node index, or a leaf's first triangle and count.
const LEAF: u32 = 1 << 31;
/// Bits of a leaf reference holding the first triangle (leaf order).
const FIRST_BITS: u32 = 26;
/// Largest triangle count of one leaf.
pub(crate) const MAX_LEAF: u32 = 32;
/// An empty child slot.
const EMPTY: u32 = u32::MAX;
/// Entries of the fixed traversal stack (on the call stack: no allocation per ray).
pub(crate) const STACK: usize = 128;
/// 1 + 2γ₃ with γₙ = nε/(1 − nε): makes the slab test conservative under rounding.
const ROBUST: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Four child boxes and references.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
pub(crate) struct Node4 {
    lo: [Vec4; 3],
    hi: [Vec4; 3],
    child: [u32; 4],
    /// Bit i set when slot i holds a child (an empty slot's box would pass a min/max slab test).
    used: u32,
}

/// The hierarchy: nodes (root first) and the leaf order of triangles.
pub(crate) struct Wide {
    pub nodes: Vec<Node4>,
    /// `order[i]` is the triangle stored at leaf position i.
    pub order: Vec<u32>,
    /// Depth of the deepest inner node (the root is 0).
    pub depth: u32,
}

/// A ray prepared for slab tests.
#[derive(Clone, Copy)]
pub(crate) struct SlabRay {
    /// −o·d⁻¹ per axis, so that (lo − o)·d⁻¹ = lo·d⁻¹ + (−o·d⁻¹) is one fused multiply-add.
    neg_o_inv: [Vec4; 3],
    inv: [Vec4; 3],
    pub t_min: f32,
    pub t_max: f32,
}

impl SlabRay {
    /// Broadcasts the origin and safe reciprocal direction.
    pub fn new(origin: Vec3, direction: Vec3, t_min: f32, t_max: f32) -> Self {
        // A zero component gets a huge finite reciprocal: (lo − o)·inv stays a number (±∞ at
        // worst, never 0·∞), and min/max then make the slab test independent of its sign.
        let inv = |d: f32| {
            if d.abs() < 1e-30 {
                1e30f32.copysign(d)
            } else {
                1.0 / d
            }
        };
        let inv = Vec3::new(inv(direction.x), inv(direction.y), inv(direction.z));
        let noi = -origin * inv;
        SlabRay {
            neg_o_inv: [Vec4::splat(noi.x), Vec4::splat(noi.y), Vec4::splat(noi.z)],
            inv: [Vec4::splat(inv.x), Vec4::splat(inv.y), Vec4::splat(inv.z)],
            t_min,
            t_max,
        }
    }
}

impl Node4 {
    /// Which of the four children the ray enters within [t_min, t_max], and their entry distances.
    #[inline(always)]
    fn hit(&self, r: &SlabRay) -> (u32, Vec4) {
        let mut near = Vec4::splat(r.t_min);
        let mut far = Vec4::splat(r.t_max);
        for a in 0..3 {
            let t0 = self.lo[a].mul_add(r.inv[a], r.neg_o_inv[a]);
            let t1 = self.hi[a].mul_add(r.inv[a], r.neg_o_inv[a]);
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        let mask: BVec4A = near.cmple(far * ROBUST);
        (mask.bitmask() & self.used, near)
    }
}

/// The reference as (first, count) if it is a leaf.
#[inline(always)]
pub(crate) fn leaf(child: u32) -> Option<(usize, usize)> {
    (child & LEAF != 0).then(|| {
        let first = (child & ((1 << FIRST_BITS) - 1)) as usize;
        let count = ((child >> FIRST_BITS) & (MAX_LEAF - 1)) as usize + 1;
        (first, count)
    })
}

impl Wide {
    /// Collapses a binary BVH (built over `n` primitives) into four-wide nodes.
    pub fn from_bvh2(bvh2: &Bvh2) -> Self {
        let mut wide = Wide {
            nodes: Vec::new(),
            order: bvh2.primitive_indices.clone(),
            depth: 0,
        };
        if bvh2.nodes.is_empty() || bvh2.primitive_indices.is_empty() {
            return wide;
        }
        let root = &bvh2.nodes[0];
        if root.is_leaf() {
            // A single leaf: one node with one child.
            wide.nodes.push(Node4::empty());
            wide.set_child(0, 0, bvh2, 0);
            return wide;
        }
        wide.nodes.push(Node4::empty());
        let mut work = vec![(0usize, 0u32, 0u32)]; // (bvh2 inner node, wide node, depth)
        while let Some((b, w, depth)) = work.pop() {
            wide.depth = wide.depth.max(depth);
            let children = collapse(bvh2, b);
            for (slot, &c) in children.iter().enumerate() {
                if bvh2.nodes[c].is_leaf() {
                    wide.set_child(w, slot, bvh2, c);
                } else {
                    let idx = wide.nodes.len() as u32;
                    wide.nodes.push(Node4::empty());
                    wide.set_child(w, slot, bvh2, c);
                    wide.nodes[w as usize].child[slot] = idx;
                    work.push((c, idx, depth + 1));
                }
            }
        }
        wide
    }

    /// Copies child `c`'s box into `slot` of node `w` and, for a leaf, its reference.
    fn set_child(&mut self, w: u32, slot: usize, bvh2: &Bvh2, c: usize) {
        let n = &bvh2.nodes[c];
        let node = &mut self.nodes[w as usize];
        node.used |= 1 << slot;
        let (lo, hi) = (n.aabb.min, n.aabb.max);
        for a in 0..3 {
            node.lo[a][slot] = lo[a];
            node.hi[a][slot] = hi[a];
        }
        if n.is_leaf() {
            // Leaves are split when larger than MAX_LEAF; obvhs's presets stay far below.
            let count = n.prim_count.min(MAX_LEAF);
            node.child[slot] = LEAF | ((count - 1) << FIRST_BITS) | n.first_index;
        }
    }

    /// Which children of `node` the ray enters, nearest first (closest-hit order).
    #[inline(always)]
    pub fn ordered_hits(&self, node: u32, r: &SlabRay, out: &mut [(f32, u32); 4]) -> usize {
        let n = &self.nodes[node as usize];
        let (mut mask, near) = n.hit(r);
        let mut k = 0;
        while mask != 0 {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            // Insertion into the short sorted list.
            let entry = (near[i], n.child[i]);
            let mut j = k;
            while j > 0 && out[j - 1].0 > entry.0 {
                out[j] = out[j - 1];
                j -= 1;
            }
            out[j] = entry;
            k += 1;
        }
        k
    }

    /// Which children of `node` the ray enters, in slot order (any-hit needs no order).
    #[inline(always)]
    pub fn hits(&self, node: u32, r: &SlabRay) -> (u32, &[u32; 4]) {
        let n = &self.nodes[node as usize];
        (n.hit(r).0, &n.child)
    }

    /// True when a leaf's triangle count fits its reference.
    pub fn leaves_fit(bvh2: &Bvh2) -> bool {
        bvh2.nodes
            .iter()
            .all(|n| !n.is_leaf() || n.prim_count <= MAX_LEAF)
            && bvh2.primitive_indices.len() < (1 << FIRST_BITS)
    }
}

impl Node4 {
    /// The occupied-slot mask and the four child references (for tests).
    #[cfg(test)]
    pub fn child_refs(&self) -> (u32, [u32; 4]) {
        (self.used, self.child)
    }

    fn empty() -> Self {
        Node4 {
            lo: [Vec4::ZERO; 3],
            hi: [Vec4::ZERO; 3],
            child: [EMPTY; 4],
            used: 0,
        }
    }
}

/// Up to four bvh2 nodes replacing inner node `b`: its children, with the largest inner ones
/// (by surface area) replaced by their own children while room remains.
fn collapse(bvh2: &Bvh2, b: usize) -> Vec<usize> {
    let first = bvh2.nodes[b].first_index as usize;
    let mut kids = vec![first, first + 1];
    while kids.len() < 4 {
        let best = kids
            .iter()
            .enumerate()
            .filter(|(_, c)| !bvh2.nodes[**c].is_leaf())
            .max_by(|a, b| area(bvh2, *a.1).total_cmp(&area(bvh2, *b.1)));
        let Some((i, &c)) = best else { break };
        let f = bvh2.nodes[c].first_index as usize;
        kids.swap_remove(i);
        kids.extend([f, f + 1]);
    }
    kids
}

fn area(bvh2: &Bvh2, n: usize) -> f32 {
    let d = bvh2.nodes[n].aabb.max - bvh2.nodes[n].aabb.min;
    d.x * d.y + d.y * d.z + d.z * d.x
}
