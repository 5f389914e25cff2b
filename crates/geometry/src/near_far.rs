//! The closest-hit traversal order (Embree's): of the children a node's test lets through, the
//! nearest by entry distance is visited next and the others wait on a stack with their entry,
//! nearest on top; a pending child whose entry lies beyond the closest hit found since is
//! dropped when popped. One or two children (most nodes, for incoherent rays) need no sort.

use crate::wide::{STACK, WIDTH};
use std::mem::MaybeUninit;

/// Room for the pending children, on the caller's stack frame (no allocation per ray).
/// Uninitialised: zeroing it per ray costs more than the traversal of a small scene, and it is
/// borrowed rather than moved so that it is never copied.
pub(crate) type Slots = [MaybeUninit<(f32, u32)>; STACK];

/// An empty [`Slots`].
pub(crate) const SLOTS: Slots = [MaybeUninit::uninit(); STACK];

/// Pending children with their entry distances.
pub(crate) struct NearStack<'s> {
    entries: &'s mut Slots,
    len: usize,
}

impl<'s> NearStack<'s> {
    /// An empty stack in `entries`.
    #[inline(always)]
    pub fn new(entries: &'s mut Slots) -> Self {
        NearStack { entries, len: 0 }
    }

    /// The stack in `entries` left with `len` pending children by an earlier borrow.
    #[inline(always)]
    pub fn resume(entries: &'s mut Slots, len: usize) -> Self {
        NearStack { entries, len }
    }

    /// How many children are pending.
    #[inline(always)]
    pub fn len(&self) -> usize {
        self.len
    }

    #[inline(always)]
    fn push(&mut self, entry: (f32, u32)) {
        self.entries[self.len].write(entry);
        self.len += 1;
    }

    /// Of the children in `mask` (bit i for slot i, entering at `near[i]`), returns the nearest
    /// and pushes the others, nearest on top, calling `pushed` for each; `None` for no child.
    #[inline(always)]
    pub fn descend(
        &mut self,
        mut mask: u32,
        near: &[f32; WIDTH],
        child: &[u32; WIDTH],
        mut pushed: impl FnMut(u32),
    ) -> Option<u32> {
        if mask == 0 {
            return None;
        }
        let i = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let (d0, c0) = (near[i], child[i]);
        if mask == 0 {
            return Some(c0);
        }
        let j = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        let (d1, c1) = (near[j], child[j]);
        if mask == 0 {
            let (nearest, far) = if d1 < d0 {
                (c1, (d0, c0))
            } else {
                (c0, (d1, c1))
            };
            pushed(far.1);
            self.push(far);
            return Some(nearest);
        }
        // Three or more: push them all, sort that run far to near, take the top.
        let base = self.len;
        self.push((d0, c0));
        self.push((d1, c1));
        while mask != 0 {
            let k = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            self.push((near[k], child[k]));
        }
        // SAFETY: slots base..len were all written just above.
        let run = unsafe {
            std::slice::from_raw_parts_mut(
                self.entries[base..self.len]
                    .as_mut_ptr()
                    .cast::<(f32, u32)>(),
                self.len - base,
            )
        };
        for a in 1..run.len() {
            let e = run[a];
            let mut b = a;
            while b > 0 && run[b - 1].0 < e.0 {
                run[b] = run[b - 1];
                b -= 1;
            }
            run[b] = e;
        }
        let (rest, top) = run.split_at(run.len() - 1);
        rest.iter().for_each(|e| pushed(e.1));
        let nearest = top[0].1;
        self.len -= 1;
        Some(nearest)
    }

    /// The nearest pending child whose entry is within `reach`; those beyond it are dropped.
    #[inline(always)]
    pub fn pop_within(&mut self, reach: f32) -> Option<u32> {
        while self.len > 0 {
            self.len -= 1;
            // SAFETY: slots below `len` were written before `len` was raised past them.
            let (entry, child) = unsafe { self.entries[self.len].assume_init() };
            if entry <= reach {
                return Some(child);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn children_come_back_nearest_first_and_beyond_reach_dropped() {
        let near = [5.0, 1.0, 3.0, 0.5, 9.0, 2.0, 7.0, 4.0];
        let child = [10, 11, 12, 13, 14, 15, 16, 17];
        for mask in 1u32..256 {
            let mut slots = SLOTS;
            let mut stack = NearStack::new(&mut slots);
            let mut pushed = Vec::new();
            let first = stack.descend(mask, &near, &child, |c| pushed.push(c));
            let mut got: Vec<u32> = first.into_iter().collect();
            while let Some(c) = stack.pop_within(f32::INFINITY) {
                got.push(c);
            }
            let mut want: Vec<(f32, u32)> = (0..8)
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| (near[i], child[i]))
                .collect();
            want.sort_by(|a, b| a.0.total_cmp(&b.0));
            assert_eq!(
                got,
                want.iter().map(|w| w.1).collect::<Vec<_>>(),
                "{mask:08b}"
            );
            pushed.sort();
            let mut rest: Vec<u32> = want[1..].iter().map(|w| w.1).collect();
            rest.sort();
            assert_eq!(pushed, rest);
        }
        let mut slots = SLOTS;
        let mut stack = NearStack::new(&mut slots);
        assert_eq!(stack.descend(0b1111, &near, &child, |_| {}), Some(13));
        // Pending: 11 (1.0), 12 (3.0), 10 (5.0); only those within 3.0 come back.
        assert_eq!(stack.pop_within(3.0), Some(11));
        assert_eq!(stack.pop_within(3.0), Some(12));
        assert_eq!(stack.pop_within(3.0), None);
        assert_eq!(stack.descend(0, &near, &child, |_| {}), None);
    }
}
