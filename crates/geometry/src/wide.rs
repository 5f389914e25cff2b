//! An 8-wide BVH with float bounds in structure-of-arrays layout, so one SIMD slab test
//! (Kay & Kajiya) checks a ray against eight child boxes at once (one AVX instruction per step
//! where the CPU has AVX, two SSE ones elsewhere, through the `wide` crate):
//! t_near = max over axes of (near − o)·d⁻¹, t_far = min over axes of (far − o)·d⁻¹, where the
//! sign of d⁻¹ says which of an axis's two planes is near, and a child is entered when
//! t_near ≤ t_far·(1 + 2γ₃) (the robust bound of Ize 2013). It is made by
//! collapsing obvhs's PLOC binary BVH: each node adopts the children of its largest children
//! until it has eight. Leaves hold their triangles in groups of four ([`crate::tri4`]).
//! Closest-hit traversal visits children near to far and skips any whose entry lies beyond the
//! closest hit so far; any-hit traversal stops at the first triangle hit.

use crate::huge::HugeArray;
use crate::tri4::Tri4;
use glam::Vec3;
use obvhs::bvh2::Bvh2;
use obvhs::rt_triangle::RtTriangle;
use wide::f32x8;

/// A child reference: an inner node index, or a leaf's first triangle group and group count.
const LEAF: u32 = 1 << 31;
/// Bits of a leaf reference holding the first group.
const FIRST_BITS: u32 = 26;
/// Largest number of four-triangle groups in one leaf.
pub(crate) const MAX_LEAF: u32 = 32;
/// An empty child slot.
const EMPTY: u32 = u32::MAX;
/// Children per node.
pub(crate) const WIDTH: usize = 8;
/// Entries of the fixed traversal stack (on the call stack: no allocation per ray).
pub(crate) const STACK: usize = 256;
/// 1 + 2γ₃ with γₙ = nε/(1 − nε): makes the slab test conservative under rounding.
const ROBUST: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Eight child boxes and references.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(crate) struct Node8 {
    /// Slab planes per axis: `planes[2a]` the lower bounds on axis a, `planes[2a + 1]` the upper.
    planes: [[f32; WIDTH]; 6],
    child: [u32; WIDTH],
    /// Bit i set when slot i holds a child (an empty slot's zero box could pass the slab test).
    used: u32,
}

/// The hierarchy: nodes (root first) and the leaves' triangles, packed four to a group, on huge
/// pages ([`crate::huge`]).
pub(crate) struct Wide {
    pub nodes: HugeArray<Node8>,
    /// Triangle groups in leaf order.
    pub groups: HugeArray<Tri4>,
    /// The scene triangle in each lane of each group (`u32::MAX` for an empty lane).
    pub group_triangles: HugeArray<[u32; 4]>,
    /// Depth of the deepest inner node (the root is 0).
    pub depth: u32,
}

/// The hierarchy while the collapse grows it.
#[derive(Default)]
struct Parts {
    nodes: Vec<Node8>,
    groups: Vec<Tri4>,
    group_triangles: Vec<[u32; 4]>,
    depth: u32,
}

impl Parts {
    /// Moves the arrays to their final, huge-page home.
    fn finish(self) -> Wide {
        Wide {
            nodes: HugeArray::from_slice(&self.nodes),
            groups: HugeArray::from_slice(&self.groups),
            group_triangles: HugeArray::from_slice(&self.group_triangles),
            depth: self.depth,
        }
    }
}

/// A ray prepared for slab tests.
#[derive(Clone, Copy)]
pub(crate) struct SlabRay {
    /// −o·d⁻¹ per axis, so that (lo − o)·d⁻¹ = lo·d⁻¹ + (−o·d⁻¹) is one fused multiply-add.
    neg_o_inv: [f32x8; 3],
    inv: [f32x8; 3],
    /// Per axis, the plane the ray meets first (lower for a positive d⁻¹) and the one it leaves by.
    near_plane: [usize; 3],
    far_plane: [usize; 3],
    pub t_min: f32,
    pub t_max: f32,
}

impl SlabRay {
    /// Broadcasts the origin and safe reciprocal direction.
    pub fn new(origin: Vec3, direction: Vec3, t_min: f32, t_max: f32) -> Self {
        // A zero component gets a huge finite reciprocal with the component's sign: (lo − o)·inv
        // stays a number (±∞ at worst, never 0·∞), and the sign picks the near plane.
        let inv = Vec3::from_array(direction.to_array().map(safe_recip));
        let noi = -origin * inv;
        let neg = inv.to_array().map(|i| usize::from(i.is_sign_negative()));
        SlabRay {
            near_plane: [neg[0], 2 + neg[1], 4 + neg[2]],
            far_plane: [1 - neg[0], 3 - neg[1], 5 - neg[2]],
            neg_o_inv: [
                f32x8::splat(noi.x),
                f32x8::splat(noi.y),
                f32x8::splat(noi.z),
            ],
            inv: [
                f32x8::splat(inv.x),
                f32x8::splat(inv.y),
                f32x8::splat(inv.z),
            ],
            t_min,
            t_max,
        }
    }
}

impl Node8 {
    /// Which of the eight children the ray enters within [t_min, t_max], and their entry distances.
    /// The ray's direction signs pick each axis's near and far plane, so no min/max per axis.
    #[inline(always)]
    fn hit(&self, r: &SlabRay) -> (u32, [f32; WIDTH]) {
        let t = |plane: usize, a: usize| {
            f32x8::new(self.planes[plane]).mul_add(r.inv[a], r.neg_o_inv[a])
        };
        let [n0, n1, n2] = [0, 1, 2].map(|a| t(r.near_plane[a], a));
        let [f0, f1, f2] = [0, 1, 2].map(|a| t(r.far_plane[a], a));
        // No NaN can arise (see SlabRay::new), so the plain min/max instructions suffice.
        let near = n0.fast_max(n1).fast_max(n2.fast_max(f32x8::splat(r.t_min)));
        let far = f0.fast_min(f1).fast_min(f2.fast_min(f32x8::splat(r.t_max)));
        let mask = near.simd_le(far * f32x8::splat(ROBUST));
        (mask.to_bitmask() & self.used, near.to_array())
    }
}

/// 1/d, or ±1e30 with d's sign when |d| < 1e-30: a slab distance (lo − o)·d⁻¹ then stays a
/// number (±∞ at worst, never 0·∞), and the sign still says which plane is near.
#[inline(always)]
pub(crate) fn safe_recip(d: f32) -> f32 {
    if d.abs() < 1e-30 {
        1e30f32.copysign(d)
    } else {
        1.0 / d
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
    /// Collapses a binary BVH over `tris` into eight-wide nodes with packed leaves.
    pub fn from_bvh2(bvh2: &Bvh2, tris: &[RtTriangle]) -> Self {
        let mut wide = Parts::default();
        if bvh2.nodes.is_empty() || bvh2.primitive_indices.is_empty() {
            return wide.finish();
        }
        let root = &bvh2.nodes[0];
        if root.is_leaf() {
            // A single leaf: one node with one child.
            wide.nodes.push(Node8::empty());
            wide.set_child(0, 0, bvh2, 0, tris);
            return wide.finish();
        }
        wide.nodes.push(Node8::empty());
        let mut work = vec![(0usize, 0u32, 0u32)]; // (bvh2 inner node, wide node, depth)
        while let Some((b, w, depth)) = work.pop() {
            wide.depth = wide.depth.max(depth);
            let children = collapse(bvh2, b);
            for (slot, &c) in children.iter().enumerate() {
                if bvh2.nodes[c].is_leaf() {
                    wide.set_child(w, slot, bvh2, c, tris);
                } else {
                    let idx = wide.nodes.len() as u32;
                    wide.nodes.push(Node8::empty());
                    wide.set_child(w, slot, bvh2, c, tris);
                    wide.nodes[w as usize].child[slot] = idx;
                    work.push((c, idx, depth + 1));
                }
            }
        }
        wide.finish()
    }
}

impl Parts {
    /// Copies child `c`'s box into `slot` of node `w`; a leaf's triangles become groups.
    fn set_child(&mut self, w: u32, slot: usize, bvh2: &Bvh2, c: usize, tris: &[RtTriangle]) {
        let n = &bvh2.nodes[c];
        let leaf_ref = n.is_leaf().then(|| {
            let ids = &bvh2.primitive_indices
                [n.first_index as usize..(n.first_index + n.prim_count) as usize];
            let first = self.groups.len() as u32;
            for chunk in ids.chunks(4) {
                let mut lanes = [RtTriangle::default(); 4];
                for (lane, &i) in lanes.iter_mut().zip(chunk) {
                    *lane = tris[i as usize];
                }
                self.groups.push(Tri4::pack(&lanes[..chunk.len()]));
                let mut g = [u32::MAX; 4];
                g[..chunk.len()].copy_from_slice(chunk);
                self.group_triangles.push(g);
            }
            let count = self.groups.len() as u32 - first;
            LEAF | ((count - 1) << FIRST_BITS) | first
        });
        let node = &mut self.nodes[w as usize];
        node.used |= 1 << slot;
        let (lo, hi) = (n.aabb.min, n.aabb.max);
        for a in 0..3 {
            node.planes[2 * a][slot] = lo[a];
            node.planes[2 * a + 1][slot] = hi[a];
        }
        if let Some(r) = leaf_ref {
            node.child[slot] = r;
        }
    }
}

impl Wide {
    /// Which children of `node` the ray enters, nearest first (closest-hit order).
    #[inline(always)]
    pub fn ordered_hits(&self, node: u32, r: &SlabRay, out: &mut [(f32, u32); WIDTH]) -> usize {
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
    pub fn hits(&self, node: u32, r: &SlabRay) -> (u32, &[u32; WIDTH]) {
        let n = &self.nodes[node as usize];
        (n.hit(r).0, &n.child)
    }

    /// True when every leaf's number of four-triangle groups, and the total, fit a leaf reference.
    pub fn leaves_fit(bvh2: &Bvh2) -> bool {
        bvh2.nodes
            .iter()
            .all(|n| !n.is_leaf() || n.prim_count.div_ceil(4) <= MAX_LEAF)
            && bvh2.primitive_indices.len() < (1 << FIRST_BITS)
    }
}

impl Node8 {
    /// The occupied slots, bit i for slot i.
    #[inline(always)]
    pub fn used(&self) -> u32 {
        self.used
    }

    /// The reference in `slot`.
    #[inline(always)]
    pub fn child_ref(&self, slot: usize) -> u32 {
        self.child[slot]
    }

    /// The lower and upper bound of `slot`'s box on axis `a`.
    #[inline(always)]
    pub fn slab(&self, a: usize, slot: usize) -> [f32; 2] {
        [self.planes[2 * a][slot], self.planes[2 * a + 1][slot]]
    }

    /// The occupied-slot mask and the child references (for tests).
    #[cfg(test)]
    pub fn child_refs(&self) -> (u32, [u32; WIDTH]) {
        (self.used, self.child)
    }

    fn empty() -> Self {
        Node8 {
            planes: [[0.0; WIDTH]; 6],
            child: [EMPTY; WIDTH],
            used: 0,
        }
    }
}

/// Up to eight bvh2 nodes replacing inner node `b`: its children, with the largest inner ones
/// (by surface area) replaced by their own children while room remains.
fn collapse(bvh2: &Bvh2, b: usize) -> Vec<usize> {
    let first = bvh2.nodes[b].first_index as usize;
    let mut kids = vec![first, first + 1];
    while kids.len() < WIDTH {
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
