//! Packet traversal. A pending node keeps every lane's entry distance, so lanes that found a
//! nearer hit (or, for occlusion, any hit) meanwhile skip it: [`Bvh::packet_walk`], written once
//! for both queries, the difference a const generic. Closest-hit packets take a node's entered
//! children near to far by the entry of the first lane that enters each; occlusion packets take
//! them in slot order, stop a lane at its first hit and hand the last few live lanes to the
//! single-ray any-hit walk (Embree's hybrid traversal). Closest-hit packets whose rays share
//! their direction signs are walked against the packet's bounds instead ([`Frustum`], with
//! [`crate::walk`]), each leaf reached tested ray by ray.

use crate::bvh::Bvh;
use crate::bvh::Query;
use crate::frustum::Frustum;
use crate::lane_reduce::lanes_max;
use crate::packet::Packet;
use crate::packet_leaf::{Nearest, any_in_group, take_nearest, test_group};
use crate::walk::Walker;
use crate::wide::{Node8, STACK, WIDTH, Wide, leaf};
use lanes::lane_mask;
use std::mem::MaybeUninit;
use wide::f32x16;

/// Occlusion lanes traced on alone once no more than this many remain in a subtree (Embree's
/// hybrid traversal does the same). Closest-hit packets gained nothing from it, so they don't.
const SINGLE_RAY_LANES: u32 = 3;

/// What blocks an occlusion packet's lanes: any hit ([`EveryHit`]), or what a caller's filter
/// says of each triangle met.
pub(crate) trait Blocks {
    /// The open lanes of `p` blocked by group `g`'s triangles.
    fn group(&mut self, bvh: &Bvh, g: usize, p: &mut Packet) -> u32;
    /// Whether lane `lane`'s query `q` is blocked in the subtree under `node`, walked alone.
    fn single(&mut self, bvh: &Bvh, node: u32, lane: usize, q: Query) -> bool;
}

/// The plain occlusion query: every hit blocks.
pub(crate) struct EveryHit;

impl Blocks for EveryHit {
    #[inline(always)]
    fn group(&mut self, bvh: &Bvh, g: usize, p: &mut Packet) -> u32 {
        any_in_group(&bvh.wide().groups[g], p).to_bitmask()
    }

    #[inline(always)]
    fn single(&mut self, bvh: &Bvh, node: u32, _: usize, q: Query) -> bool {
        bvh.traverse_any_from(node, q).0
    }
}

/// A coherent closest-hit packet walked against its bounds.
pub(crate) struct FrustumWalk<'p> {
    pub p: &'p mut Packet,
    pub f: &'p Frustum,
    pub best: &'p mut Nearest,
    /// The farthest any ray may still look (unused lanes hold −∞).
    pub reach: f32,
}

impl Walker for FrustumWalk<'_> {
    #[inline(always)]
    fn enter(&mut self, wide: &Wide, node: &Node8) -> (u32, [f32; WIDTH]) {
        let (mask, near) = self.f.hit(node, self.reach);
        // Every child let through is asked for before they are ordered, the one taken next
        // too: its fetch overlaps the ordering.
        let mut m = mask;
        while m != 0 {
            wide.prefetch(node.child_ref(m.trailing_zeros() as usize));
            m &= m - 1;
        }
        (mask, near)
    }

    #[inline(always)]
    fn leaf(&mut self, bvh: &Bvh, first: usize, count: usize) {
        if bvh.packet_leaf_closest(first, count, self.p, self.best) {
            self.reach = lanes_max(self.p.t_max);
        }
    }

    #[inline(always)]
    fn reach(&self) -> f32 {
        self.reach
    }

    #[inline(always)]
    fn pushed(&self, _: &Wide, _: u32) {}
}

impl Bvh {
    /// Tests a leaf's triangles against the packet, keeping each lane's nearest hit; true when
    /// some lane took a nearer one.
    #[inline(always)]
    pub(crate) fn packet_leaf_closest(
        &self,
        first: usize,
        count: usize,
        p: &mut Packet,
        best: &mut Nearest,
    ) -> bool {
        let wide = self.wide();
        let mut nearer = false;
        for g in first..first + count {
            // Asked for now, in case a lane's nearest hit ends up here (read at the end).
            wide.prefetch_triangles(g);
            nearer |= test_group(&wide.groups[g], p, |tests, p| {
                take_nearest(tests, g, p, best)
            });
        }
        nearer
    }

    /// Packet traversal with per-lane entries: with `ANY`, the lanes occluded (each stops at
    /// its first hit, the packet when every lane has); otherwise each lane's nearest hit into
    /// `best` (and 0).
    pub(crate) fn packet_walk<const ANY: bool>(&self, p: &mut Packet, best: &mut Nearest) -> u32 {
        self.packet_walk_with::<ANY, _>(p, best, &mut EveryHit)
    }

    /// [`Bvh::packet_walk`] whose occlusion lanes are blocked where `blocks` says.
    #[inline(always)]
    pub(crate) fn packet_walk_with<const ANY: bool, B: Blocks>(
        &self,
        p: &mut Packet,
        best: &mut Nearest,
        blocks: &mut B,
    ) -> u32 {
        let wide = self.wide();
        let mut stack_node = [MaybeUninit::<u32>::uninit(); STACK];
        let mut stack_near = [MaybeUninit::<f32x16>::uninit(); STACK];
        stack_node[0].write(0);
        stack_near[0].write(p.t_min);
        let mut sp = 1;
        // A finished occlusion lane's interval is emptied (t_max = −∞), so nothing it meets
        // counts again.
        let mut occluded = 0u32;
        // A node's entered children by key (the first entering lane's entry) and slot.
        let mut order = [(0.0f32, 0usize); WIDTH];
        while sp > 0 {
            sp -= 1;
            // SAFETY: slots below `sp` were written before `sp` was raised past them.
            let (node, near) =
                unsafe { (stack_node[sp].assume_init(), stack_near[sp].assume_init()) };
            let live = near.simd_le(p.t_max).to_bitmask() & p.valid & !occluded;
            if live == 0 {
                continue;
            }
            if ANY && live.count_ones() <= SINGLE_RAY_LANES && leaf(node).is_none() {
                // Too few lanes left for SIMD over rays: each finishes the subtree alone.
                for lane in lanes::lanes(live) {
                    if blocks.single(self, node, lane, p.query(lane)) {
                        occluded |= 1 << lane;
                    }
                }
                if occluded & p.valid == p.valid {
                    return p.valid;
                }
                p.t_max = lane_mask(occluded).bitselect(f32x16::NEG_INFINITY, p.t_max);
                continue;
            }
            if let Some((first, count)) = leaf(node) {
                if !ANY {
                    self.packet_leaf_closest(first, count, p, best);
                    continue;
                }
                for g in first..first + count {
                    // Only open lanes can hit: the others' intervals are empty.
                    let bits = blocks.group(self, g, p);
                    if bits != 0 {
                        occluded |= bits;
                        if occluded & p.valid == p.valid {
                            return p.valid;
                        }
                        p.t_max = lane_mask(bits).bitselect(f32x16::NEG_INFINITY, p.t_max);
                    }
                }
                continue;
            }
            let n = &wide.nodes[node as usize];
            // All eight boxes tested before any child is pushed, so that the tests overlap
            // instead of each waiting on the branch after the last (unused slots are masked).
            // (Written in place: `array::from_fn` built them aside and copied them, a kilobyte
            // per node, where AVX-512 is not there to hold them in registers.)
            let (mut masks, mut entries) = ([0u32; WIDTH], [f32x16::ZERO; WIDTH]);
            let mut entered = 0u32;
            for slot in 0..WIDTH {
                let (mask, entry) = p.enter(n, slot);
                (masks[slot], entries[slot]) = (mask, entry);
                entered |= u32::from(mask != 0) << slot;
            }
            let mut push = |slot: usize| {
                stack_node[sp].write(n.child_ref(slot));
                stack_near[sp].write(entries[slot]);
                sp += 1;
            };
            if ANY {
                for slot in lanes::lanes(entered & n.used()) {
                    wide.prefetch(n.child_ref(slot));
                    push(slot);
                }
                continue;
            }
            // Near to far: insertion into the short sorted list, then pushed far first.
            let mut k = 0;
            for slot in lanes::lanes(entered & n.used()) {
                let key = entries[slot].as_array()[masks[slot].trailing_zeros() as usize];
                let mut j = k;
                while j > 0 && order[j - 1].0 > key {
                    order[j] = order[j - 1];
                    j -= 1;
                }
                order[j] = (key, slot);
                k += 1;
            }
            for &(_, slot) in order[..k].iter().rev() {
                push(slot);
            }
        }
        occluded & p.valid
    }
}
