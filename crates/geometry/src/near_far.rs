//! The closest-hit traversal order (Embree's): of the children a node's test lets through, the
//! nearest by entry distance is visited next and the others wait on a stack with their entry,
//! nearest on top; a pending child whose entry lies beyond the closest hit found since is
//! dropped when popped. One or two children (most nodes, for incoherent rays) need no sort.

use crate::wide::{STACK, WIDTH};
use std::mem::MaybeUninit;

/// Room for the pending children, on the caller's stack frame (no allocation per ray).
/// Uninitialised: zeroing it per ray costs more than the traversal of a small scene, and it is
/// borrowed rather than moved so that it is never copied. Each entry is a [`key`].
pub(crate) type Slots = [MaybeUninit<u64>; STACK];

/// An empty [`Slots`].
pub(crate) const SLOTS: Slots = [MaybeUninit::uninit(); STACK];

/// A float's bits, changed so that they order as unsigned integers as the floats order (−0 just
/// below +0): the sign bit flipped for positive floats, every bit for negative ones.
#[inline(always)]
fn orderable(x: f32) -> u32 {
    let b = x.to_bits();
    b ^ ((((b as i32) >> 31) as u32) | 0x8000_0000)
}

/// The float whose [`orderable`] bits are `k`.
#[inline(always)]
fn from_orderable(k: u32) -> f32 {
    f32::from_bits(k ^ (!(((k as i32) >> 31) as u32) | 0x8000_0000))
}

/// A child and its entry distance as one integer that orders as the distances do (ties by
/// reference), so that ordering children is integer minima and maxima, with no branch.
#[inline(always)]
fn key(entry: f32, child: u32) -> u64 {
    (u64::from(orderable(entry)) << 32) | u64::from(child)
}

/// The smaller and the larger of two keys.
#[inline(always)]
fn order(a: u64, b: u64) -> (u64, u64) {
    (a.min(b), a.max(b))
}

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
    fn push(&mut self, key: u64, pushed: &mut impl FnMut(u32)) {
        pushed(key as u32);
        self.entries[self.len].write(key);
        self.len += 1;
    }

    /// Of the children in `mask` (bit i for slot i, entering at `near[i]`), returns the nearest
    /// and pushes the others, nearest on top, calling `pushed` for each; `None` for no child.
    /// Children entered at the same distance come in the order of their references.
    #[inline(always)]
    pub fn descend(
        &mut self,
        mask: u32,
        near: &[f32; WIDTH],
        child: &[u32; WIDTH],
        mut pushed: impl FnMut(u32),
    ) -> Option<u32> {
        let count = mask.count_ones();
        let mut mask = mask;
        let mut next = || {
            // Masked so that the index is provably in range (it is: the mask is not empty).
            let i = mask.trailing_zeros() as usize & (WIDTH - 1);
            mask &= mask - 1;
            key(near[i], child[i])
        };
        // Tested one after another, fewest children first (the commonest for incoherent
        // rays): a `match` compiles to a jump table, one indirect jump a node.
        if count <= 1 {
            return (count == 1).then(|| next() as u32);
        }
        if count == 2 {
            let (a, b) = order(next(), next());
            self.push(b, &mut pushed);
            return Some(a as u32);
        }
        match count {
            3 => {
                // A sorting network: three compare-exchanges.
                let (a, b, c) = (next(), next(), next());
                let (a, b) = order(a, b);
                let (b, c) = order(b, c);
                let (a, b) = order(a, b);
                self.push(c, &mut pushed);
                self.push(b, &mut pushed);
                Some(a as u32)
            }
            4 => {
                // Five compare-exchanges.
                let (a, b, c, d) = (next(), next(), next(), next());
                let ((a, b), (c, d)) = (order(a, b), order(c, d));
                let ((a, c), (b, d)) = (order(a, c), order(b, d));
                let (b, c) = order(b, c);
                self.push(d, &mut pushed);
                self.push(c, &mut pushed);
                self.push(b, &mut pushed);
                Some(a as u32)
            }
            n => {
                // Five or more (rare): an insertion sort of the run, far to near.
                let mut run = [0u64; WIDTH];
                for slot in run.iter_mut().take(n as usize) {
                    *slot = next();
                }
                let run = &mut run[..n as usize];
                for a in 1..run.len() {
                    let e = run[a];
                    let mut b = a;
                    while b > 0 && run[b - 1] < e {
                        run[b] = run[b - 1];
                        b -= 1;
                    }
                    run[b] = e;
                }
                let (rest, top) = run.split_at(run.len() - 1);
                rest.iter().for_each(|&k| self.push(k, &mut pushed));
                Some(top[0] as u32)
            }
        }
    }

    /// The nearest pending child whose entry is within `reach`; those beyond it are dropped.
    #[inline(always)]
    pub fn pop_within(&mut self, reach: f32) -> Option<u32> {
        while self.len > 0 {
            self.len -= 1;
            // SAFETY: slots below `len` were written before `len` was raised past them.
            let k = unsafe { self.entries[self.len].assume_init() };
            if from_orderable((k >> 32) as u32) <= reach {
                return Some(k as u32);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The children of `mask` as descending and then popping everything gives them, and those
    /// reported as pushed.
    fn drain(mask: u32, near: &[f32; WIDTH], child: &[u32; WIDTH]) -> (Vec<u32>, Vec<u32>) {
        let mut slots = SLOTS;
        let mut stack = NearStack::new(&mut slots);
        let mut pushed = Vec::new();
        let first = stack.descend(mask, near, child, |c| pushed.push(c));
        let mut got: Vec<u32> = first.into_iter().collect();
        while let Some(c) = stack.pop_within(f32::INFINITY) {
            got.push(c);
        }
        (got, pushed)
    }

    /// The children of `mask` by distance, ties by reference.
    fn by_distance(mask: u32, near: &[f32; WIDTH], child: &[u32; WIDTH]) -> Vec<u32> {
        let mut want: Vec<(f32, u32)> = (0..WIDTH)
            .filter(|i| mask & (1 << i) != 0)
            .map(|i| (near[i], child[i]))
            .collect();
        want.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        want.iter().map(|w| w.1).collect()
    }

    #[test]
    fn children_come_back_nearest_first_and_beyond_reach_dropped() {
        let near = [5.0, 1.0, 3.0, 0.5, 9.0, 2.0, 7.0, 4.0];
        let child = [10, 11, 12, 13, 14, 15, 16, 17];
        for mask in 1u32..256 {
            let (got, mut pushed) = drain(mask, &near, &child);
            let want = by_distance(mask, &near, &child);
            assert_eq!(got, want, "{mask:08b}");
            pushed.sort();
            let mut rest = want[1..].to_vec();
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

    #[test]
    fn keys_order_as_their_distances_and_give_them_back() {
        let xs = [
            f32::NEG_INFINITY,
            -3.5,
            -1e-30,
            -0.0,
            0.0,
            1e-38,
            0.5,
            2.0,
            1e30,
            f32::INFINITY,
        ];
        for (i, &x) in xs.iter().enumerate() {
            assert_eq!(from_orderable(orderable(x)).to_bits(), x.to_bits());
            for &y in &xs[i + 1..] {
                assert!(key(x, 7) < key(y, 0), "{x} {y}");
            }
        }
        // Equal distances, negative ones too, come in the order of their references.
        let near = [-1.0, 2.0, -1.0, 2.0, 2.0, -1.0, 0.0, 2.0];
        let child = [5, 3, 1, 7, 2, 4, 6, 0];
        for mask in [0b11u32, 0b101, 0b1011, 0b11010, 0b111111, 0b11111111] {
            let (got, _) = drain(mask, &near, &child);
            assert_eq!(got, by_distance(mask, &near, &child), "{mask:08b}");
        }
    }
}
