//! A stream of independent rays traced in turns: [`STREAM`] closest-hit traversals are kept in
//! flight, and each turn advances one of them until it descends into a child it has just found
//! entered, whose node or leaf is then asked of the cache. By the time the ray's next turn comes,
//! after [`STREAM`] − 1 other turns, that child has arrived, so the cache misses of incoherent
//! rays, which a single traversal must wait for one after another, overlap (the idea of
//! interleaved or "coroutine" lookups in pointer-chasing structures). Children left on the stack
//! are prefetched when pushed, so a ray that pops one goes on in the same turn. Each ray's
//! traversal is the single-ray walk of [`Bvh::intersect`] ([`crate::walk`] with `YIELD`), step
//! for step, so each answer is the same to the bit; only the order in which steps of different
//! rays run changes. A tree small enough to stay in the core's caches ([`stream_above_bytes`])
//! has no miss for the turns to hide, so [`Bvh::intersect_stream`] traces its rays one at a
//! time.

use crate::bvh::Bvh;
use crate::hit::{Ray, RayHit};
use crate::near_far::{NearStack, SLOTS, Slots};
use crate::walk::{Single, walk};

/// Rays in flight at once: enough steps between two turns of a ray to cover a miss to the last
/// level cache.
pub const STREAM: usize = 8;

/// [`Bvh::intersect_stream`] keeps rays in flight only for trees whose nodes and triangle
/// groups (what a traversal reads, [`Bvh::walked_bytes`]) take more bytes than this: a core's
/// L2 cache, as Linux's sysfs gives it (512 KiB where it does not). Below, it traces them one
/// at a time. Measured on Zen 3 (512 KiB of L2), in the ratio to Embree's `rtcIntersect1`
/// (BENCHMARKS.md, issue 26): one at a time gained 7 % on a tree of 67 KiB (Suzanne) and
/// 3.5 % on 239 KiB (the low-resolution bunny), about 1 % on 362–385 KiB (Spot, the teapot),
/// and lost 3.5 % on 720 KiB (dragon res4).
pub fn stream_above_bytes() -> usize {
    crate::cache_size::l2_bytes()
}

/// One ray's traversal between two of its turns.
struct Flight {
    /// Which ray of the stream this is.
    index: usize,
    ray: Single,
    /// The node or leaf to visit next.
    cur: u32,
    /// Pending children (see [`NearStack`]), `pending` of them.
    pending: usize,
}

impl Bvh {
    /// The closest hit of each ray with t in [t_min, t_max], into `out` (`None` for a miss or an
    /// invalid ray): for every ray exactly what [`Bvh::intersect`] returns. For incoherent rays,
    /// which packets do not suit: [`Bvh::intersect_in_turns`] where the tree's walked bytes
    /// exceed [`stream_above_bytes`], one ray after another below.
    pub fn intersect_stream(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        out: &mut [Option<RayHit>],
    ) {
        assert_eq!(rays.len(), out.len(), "one result per ray");
        if self.walked_bytes() > stream_above_bytes() {
            self.intersect_in_turns(rays, t_min, t_max, out);
        } else {
            for (ray, o) in rays.iter().zip(out.iter_mut()) {
                *o = self.intersect(ray, t_min, t_max);
            }
        }
    }

    /// What a closest-hit traversal reads: the tree's nodes and triangle groups, in bytes.
    pub fn walked_bytes(&self) -> usize {
        let wide = self.wide();
        std::mem::size_of_val(&wide.nodes[..]) + std::mem::size_of_val(&wide.groups[..])
    }

    /// [`Bvh::intersect_stream`] with [`STREAM`] rays in flight at once, whatever the tree's
    /// size: for every ray exactly what [`Bvh::intersect`] returns.
    pub fn intersect_in_turns(
        &self,
        rays: &[Ray],
        t_min: f32,
        t_max: f32,
        out: &mut [Option<RayHit>],
    ) {
        assert_eq!(rays.len(), out.len(), "one result per ray");
        let mut stacks: [Slots; STREAM] = [SLOTS; STREAM];
        let mut flights: [Option<Flight>; STREAM] = Default::default();
        let mut next = 0;
        // Takes off the next ray that can hit anything; rays that cannot are answered at once.
        let take_off = |next: &mut usize, out: &mut [Option<RayHit>]| -> Option<Flight> {
            while *next < rays.len() {
                let index = *next;
                *next += 1;
                match self.query(&rays[index], t_min, t_max) {
                    Some(query) => {
                        return Some(Flight {
                            index,
                            ray: Single::new(query),
                            cur: 0,
                            pending: 0,
                        });
                    }
                    None => out[index] = None,
                }
            }
            None
        };
        for f in &mut flights {
            *f = take_off(&mut next, out);
        }
        let mut airborne = flights.iter().filter(|f| f.is_some()).count();
        while airborne > 0 {
            for (slot, stack) in flights.iter_mut().zip(&mut stacks) {
                let Some(f) = slot else { continue };
                if self.step(f, stack) {
                    continue;
                }
                out[f.index] = f.ray.best.as_ref().map(|b| self.ray_hit(b));
                *slot = take_off(&mut next, out);
                airborne -= usize::from(slot.is_none());
            }
        }
    }

    /// Advances a ray until it descends into a child just found (asked of the cache for its
    /// next turn); false once it is done.
    #[inline(always)]
    fn step(&self, f: &mut Flight, slots: &mut Slots) -> bool {
        let mut stack = NearStack::resume(slots, f.pending);
        match walk::<_, true>(self, &mut f.ray, &mut stack, f.cur) {
            Some(c) => {
                f.cur = c;
                f.pending = stack.len();
                true
            }
            None => false,
        }
    }
}
