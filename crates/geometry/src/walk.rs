//! The near-to-far closest-hit walk, written once for every traversal that keeps one entry
//! distance per pending child ([`crate::near_far`]): a single ray ([`Single`]), each ray of a
//! stream in its turns ([`crate::stream`]), and a coherent packet tested against its bounds
//! ([`crate::frustum`]). What differs is a [`Walker`]: how a node's boxes are tested, how a
//! leaf's triangles are, how far a nearer hit may still lie, and what is asked of the cache.
//! With `YIELD`, the walk stops each time it descends into a child it has just found (asking
//! the cache for it), so that a stream can let other rays take their turn while it arrives.

use crate::bvh::{Bvh, Found, Query};
use crate::near_far::NearStack;
use crate::tri4::Ray4;
use crate::wide::{Node8, SlabRay, WIDTH, Wide, leaf};
use glam::Vec2;

/// One closest-hit traversal's tests.
pub(crate) trait Walker {
    /// The children of `node` entered within reach, and their entry distances.
    fn enter(&mut self, wide: &Wide, node: &Node8) -> (u32, [f32; WIDTH]);
    /// Tests the `count` triangle groups from `first`, keeping the nearest hits.
    fn leaf(&mut self, bvh: &Bvh, first: usize, count: usize);
    /// The farthest a nearer hit may still lie.
    fn reach(&self) -> f32;
    /// A child left pending on the stack.
    fn pushed(&self, wide: &Wide, child: u32);
}

/// Walks from `cur` until every pending child is beyond reach (`None`), or, with `YIELD`,
/// until it descends into a child just found (`Some`, the child asked of the cache).
#[inline(always)]
pub(crate) fn walk<W: Walker, const YIELD: bool>(
    bvh: &Bvh,
    w: &mut W,
    stack: &mut NearStack,
    mut cur: u32,
) -> Option<u32> {
    let wide = bvh.wide();
    loop {
        match leaf(cur) {
            Some((first, count)) => w.leaf(bvh, first, count),
            None => {
                let n = &wide.nodes[cur as usize];
                let (mask, near) = w.enter(wide, n);
                let next = stack.descend(mask, &near, n.child_refs_all(), |c| w.pushed(wide, c));
                if let Some(c) = next {
                    if YIELD {
                        wide.prefetch(c);
                        return Some(c);
                    }
                    cur = c;
                    continue;
                }
            }
        }
        // A pending child was asked of the cache when pushed: likely there by now.
        cur = stack.pop_within(w.reach())?;
    }
}

/// One ray's closest-hit traversal: slab tests of a node's eight boxes at once, a leaf's
/// groups four triangles at once, the nearest hit so far.
pub(crate) struct Single {
    pub query: Query,
    pub slab: SlabRay,
    pub ray4: Ray4,
    pub best: Option<Found>,
}

impl Single {
    /// The traversal of a checked ray, nothing found yet.
    #[inline(always)]
    pub fn new(query: Query) -> Self {
        Single {
            slab: SlabRay::new(query.origin, query.direction, query.tmin, query.tmax),
            ray4: Ray4::new(query.origin, query.direction),
            query,
            best: None,
        }
    }
}

impl Walker for Single {
    #[inline(always)]
    fn enter(&mut self, _: &Wide, node: &Node8) -> (u32, [f32; WIDTH]) {
        node.hit(&self.slab)
    }

    #[inline(always)]
    fn leaf(&mut self, bvh: &Bvh, first: usize, count: usize) {
        let wide = bvh.wide();
        for g in first..first + count {
            let h = wide.groups[g].intersect(&self.ray4, self.query.tmin, self.slab.t_max);
            let mut mask = h.mask;
            if mask == 0 {
                continue;
            }
            // Lanes read from arrays: a vector indexed by a variable lane compiles to a jump
            // table, whose indirect jump is a guess.
            let (ts, b1, b2) = (h.t.to_array(), h.b1.to_array(), h.b2.to_array());
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize & 3;
                mask &= mask - 1;
                let t = ts[lane];
                // The first hit may lie exactly at t_max; later ones must be nearer.
                if self.best.is_none() || t < self.slab.t_max {
                    self.slab.t_max = t;
                    wide.prefetch_triangles(g);
                    self.best = Some(Found {
                        t,
                        group: g,
                        lane,
                        barycentrics: Vec2::new(b1[lane], b2[lane]),
                    });
                }
            }
        }
    }

    #[inline(always)]
    fn reach(&self) -> f32 {
        self.slab.t_max
    }

    #[inline(always)]
    fn pushed(&self, wide: &Wide, child: u32) {
        wide.prefetch(child);
    }
}
