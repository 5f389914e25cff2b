//! An 8-wide BVH with float bounds in structure-of-arrays layout, so one SIMD slab test
//! (Kay & Kajiya) checks a ray against eight child boxes at once (one AVX instruction per step
//! where the CPU has AVX, two SSE ones elsewhere, through the `wide` crate):
//! t_near = max over axes of (near − o)·d⁻¹, t_far = min over axes of (far − o)·d⁻¹, where the
//! sign of d⁻¹ says which of an axis's two planes is near, and a child is entered when
//! t_near ≤ t_far·(1 + 2γ₃) (the robust bound of Ize 2013). It is made by collapsing obvhs's
//! PLOC binary BVH ([`crate::collapse`]: the least-cost plan, or the greedy rule for `fastest`).
//! Leaves hold their triangles in groups of four ([`crate::tri4`]). Closest-hit traversal
//! visits children near to far and skips any whose entry lies beyond the closest hit so far
//! ([`crate::walk`]); any-hit traversal stops at the first triangle hit.

use crate::huge::HugeArray;
use crate::tri4::Tri4;
use crate::triangle::EDGE_TOLERANCE;
use glam::Vec3;
use obvhs::bvh2::Bvh2;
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
/// How far a box reaches past its triangles, as a fraction of its diagonal. The triangle test
/// accepts barycentrics down to −[`EDGE_TOLERANCE`], that is points up to 2·EDGE_TOLERANCE of the
/// longest edge outside the triangle (at a corner); a box that stopped at the vertices would hide
/// those hits from the traversal while the brute-force loop still finds them.
const BOX_PAD: f32 = 4.0 * EDGE_TOLERANCE;
/// 1 + 2γ₃ with γₙ = nε/(1 − nε): makes the slab test conservative under rounding.
pub(crate) const ROBUST: f32 =
    1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);

/// Eight child boxes and references, in four cache lines (the cache stores them as they are).
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C, align(64))]
pub(crate) struct Node8 {
    /// Slab planes per axis: `planes[2a]` the lower bounds on axis a, `planes[2a + 1]` the upper.
    planes: [[f32; WIDTH]; 6],
    child: [u32; WIDTH],
    /// Bit i set when slot i holds a child (an empty slot's zero box could pass the slab test).
    used: u32,
    /// Zeros up to the fourth cache line's end (so that the node is plain bytes).
    pad: [u32; 7],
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
    /// Per axis, the largest |coordinate| of any box plane (the root's children hold them all).
    pub coordinate_bound: [f32; 3],
}

/// A ray prepared for slab tests.
#[derive(Clone, Copy)]
pub(crate) struct SlabRay {
    /// −o·d⁻¹ per axis, so that (lo − o)·d⁻¹ = lo·d⁻¹ + (−o·d⁻¹) is one fused multiply-add.
    neg_o_inv: [f32x8; 3],
    inv: [f32x8; 3],
    /// Per axis, 1 when d⁻¹ is negative: the ray meets the upper plane first and leaves by the
    /// lower one.
    neg: [usize; 3],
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
            neg,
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
    pub(crate) fn hit(&self, r: &SlabRay) -> (u32, [f32; WIDTH]) {
        let t = |plane: usize, a: usize| {
            f32x8::new(self.planes[plane]).mul_add(r.inv[a], r.neg_o_inv[a])
        };
        // Masked to one bit, the plane numbers are provably below six: no bounds checks.
        let [n0, n1, n2] = [0, 1, 2].map(|a| t(2 * a + (r.neg[a] & 1), a));
        let [f0, f1, f2] = [0, 1, 2].map(|a| t(2 * a + ((r.neg[a] & 1) ^ 1), a));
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

/// Asks the cache for the line holding the address `at` (a hint: it never faults, so any
/// address will do).
#[inline(always)]
pub(crate) fn prefetch<T>(at: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: prefetching is a hint; it never faults, whatever the address.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(at.cast::<i8>()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = at;
}

/// The reference to a leaf of `count` groups from `first`.
pub(crate) fn leaf_ref(first: u32, count: u32) -> u32 {
    LEAF | ((count - 1) << FIRST_BITS) | first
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
    /// Asks the cache for a child's node (four cache lines), or its leaf's first triangle group
    /// (three): four prefetches either way, a leaf's fourth repeating its first, so that no loop
    /// count has to be guessed by a branch.
    #[inline(always)]
    pub fn prefetch(&self, child: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let (ptr, fourth) = match leaf(child) {
                Some((first, _)) => (self.groups.as_ptr().wrapping_add(first).cast::<i8>(), 0),
                None => (
                    self.nodes
                        .as_ptr()
                        .wrapping_add(child as usize)
                        .cast::<i8>(),
                    192,
                ),
            };
            // SAFETY: prefetching is a hint; it never faults, whatever the address.
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(ptr);
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(64));
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(128));
                _mm_prefetch::<_MM_HINT_T0>(ptr.wrapping_add(fourth));
            }
        }
    }

    /// Asks the cache for the scene triangle numbers of `group` (read once the closest hit is known).
    #[inline(always)]
    pub fn prefetch_triangles(&self, group: usize) {
        prefetch(self.group_triangles.as_ptr().wrapping_add(group));
    }

    /// Which children of `node` the ray enters, in slot order (any-hit needs no order).
    #[inline(always)]
    pub fn hits(&self, node: u32, r: &SlabRay) -> (u32, &[u32; WIDTH]) {
        let n = &self.nodes[node as usize];
        (n.hit(r).0, &n.child)
    }

    /// The surface area heuristic cost of the tree (see [`crate::BvhStats::sah_cost`]).
    pub fn sah_cost(&self) -> f32 {
        self.sah_cost_grown(0.0)
    }

    /// [`Wide::sah_cost`] with every box grown by `w` on each axis (the beam heuristic of
    /// [`crate::collapse_plan`]).
    pub fn sah_cost_grown(&self, w: f32) -> f32 {
        let Some(root) = self.nodes.first() else {
            return 0.0;
        };
        let area = |n: &Node8, slot: usize| {
            let d = [0, 1, 2].map(|a| n.planes[2 * a + 1][slot] - n.planes[2 * a][slot] + w);
            d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
        };
        let slots = |n: &Node8| {
            let used = n.used;
            (0..WIDTH).filter(move |s| used & (1 << s) != 0)
        };
        let root_area = {
            let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
            for s in slots(root) {
                for a in 0..3 {
                    lo[a] = lo[a].min(root.planes[2 * a][s]);
                    hi[a] = hi[a].max(root.planes[2 * a + 1][s]);
                }
            }
            let d = [0, 1, 2].map(|a| hi[a] - lo[a] + w);
            d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
        };
        let mut cost = 1.0f64; // the root is always visited
        for n in self.nodes.iter() {
            for s in slots(n) {
                let groups = leaf(n.child[s]).map_or(1, |(_, count)| count);
                cost += f64::from(area(n, s) / root_area.max(f32::MIN_POSITIVE)) * groups as f64;
            }
        }
        cost as f32
    }

    /// True when every leaf's number of four-triangle groups, and the total, fit a leaf reference
    /// (leaves are the binary tree's, or subtrees of at most four triangles).
    pub fn leaves_fit(bvh2: &Bvh2) -> bool {
        bvh2.nodes
            .iter()
            .all(|n| !n.is_leaf() || n.prim_count.div_ceil(4) <= MAX_LEAF)
            && bvh2.primitive_indices.len() < (1 << FIRST_BITS)
    }
}

impl Node8 {
    /// Fills `slot` with a child's box, grown by [`BOX_PAD`] of its diagonal, and reference.
    pub fn set(&mut self, slot: usize, lo: glam::Vec3A, hi: glam::Vec3A, child: u32) {
        let pad = glam::Vec3A::splat((hi - lo).length() * BOX_PAD);
        let (lo, hi) = (lo - pad, hi + pad);
        self.used |= 1 << slot;
        for a in 0..3 {
            self.planes[2 * a][slot] = lo[a];
            self.planes[2 * a + 1][slot] = hi[a];
        }
        self.child[slot] = child;
    }

    /// Replaces the reference in `slot`.
    pub fn set_ref(&mut self, slot: usize, child: u32) {
        self.child[slot] = child;
    }

    /// Moves the node's references by `nodes` inner nodes and `groups` triangle groups (a
    /// subtree placed after others).
    pub fn shift_refs(&mut self, nodes: u32, groups: u32) {
        let mut used = self.used;
        while used != 0 {
            let slot = used.trailing_zeros() as usize;
            used &= used - 1;
            let c = &mut self.child[slot];
            *c += if *c & LEAF != 0 { groups } else { nodes };
        }
    }

    /// The eight children's bounds on one slab plane (`2a` lower, `2a + 1` upper on axis a).
    #[inline(always)]
    pub fn planes(&self, plane: usize) -> f32x8 {
        f32x8::new(self.planes[plane])
    }

    /// Per axis, the largest |coordinate| of the occupied slots' planes.
    pub fn coordinate_bound(&self) -> [f32; 3] {
        let mut bound = [0.0f32; 3];
        for slot in (0..WIDTH).filter(|s| self.used & (1 << s) != 0) {
            for (a, b) in bound.iter_mut().enumerate() {
                let [lo, hi] = self.slab(a, slot);
                *b = b.max(lo.abs()).max(hi.abs());
            }
        }
        bound
    }

    /// The occupied slots, bit i for slot i.
    #[inline(always)]
    pub fn used(&self) -> u32 {
        self.used
    }

    /// The eight child references (an empty slot's is meaningless).
    #[inline(always)]
    pub fn child_refs_all(&self) -> &[u32; WIDTH] {
        &self.child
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

    /// The occupied-slot mask and the child references.
    pub fn child_refs(&self) -> (u32, [u32; WIDTH]) {
        (self.used, self.child)
    }

    /// True if each occupied slot's reference is a leaf within `groups` groups or an inner node
    /// after `index` and within `nodes`, and no slot past the eighth is marked (so that a tree
    /// read from a file has no cycle and no reference out of bounds).
    pub fn sound(&self, index: usize, nodes: usize, groups: usize) -> bool {
        let (used, child) = (self.used, &self.child);
        used >> WIDTH == 0
            && (0..WIDTH)
                .filter(|s| used & (1 << s) != 0)
                .all(|s| match leaf(child[s]) {
                    Some((first, count)) => first + count <= groups,
                    None => (child[s] as usize) > index && (child[s] as usize) < nodes,
                })
    }

    /// A node with no children.
    pub fn empty() -> Self {
        Node8 {
            planes: [[0.0; WIDTH]; 6],
            child: [EMPTY; WIDTH],
            used: 0,
            pad: [0; 7],
        }
    }
}
