//! The program's allocator: the system's for small blocks; every block of at least
//! [`BLOCK_MIN_BYTES`] (which glibc would map on its own) is a mapping of its own, 2 MiB-aligned,
//! advised for transparent huge pages before it is first touched ([`crate::block_cache`]), and
//! kept for reuse once freed. A block's first writes then fault once per 2 MiB instead of once
//! per 4 KiB, and a block made from a freed one is not faulted in again: loading, building and
//! rendering a big mesh allocate and fill hundreds of MiB of such blocks (the loader's arrays,
//! the build's buffers, the tree, the film), and faults had taken a fifth of the full dragon's
//! first render. The advice is a hint, and a refusal only costs speed.

use crate::block_cache;
use crate::huge::{HUGE_PAGE, MAP_MIN_BYTES};
use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of at least this many bytes are mapped on their own: glibc's mapping threshold as
/// penumbra sets it ([`crate::map_large_blocks`]).
pub const BLOCK_MIN_BYTES: usize = MAP_MIN_BYTES;

/// The system allocator, with large blocks mapped on huge pages and reused.
pub struct HugeBlocks;

/// Whether a block of this size and alignment is a mapping of [`block_cache`]'s.
fn mapped(bytes: usize, align: usize) -> bool {
    bytes >= BLOCK_MIN_BYTES && align <= HUGE_PAGE
}

// SAFETY: a block is the system allocator's or `block_cache`'s by its size and alignment alone,
// which the caller gives the same to every call about it; `block_cache` returns mappings of at
// least the size asked, aligned to 2 MiB, that no one else refers to.
unsafe impl GlobalAlloc for HugeBlocks {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if mapped(layout.size(), layout.align()) {
            return block_cache::allocate(layout.size(), false);
        }
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if mapped(layout.size(), layout.align()) {
            return block_cache::allocate(layout.size(), true);
        }
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if mapped(layout.size(), layout.align()) {
            return block_cache::free(ptr, layout.size());
        }
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let (was, now) = (
            mapped(layout.size(), layout.align()),
            mapped(new_size, layout.align()),
        );
        match (was, now) {
            (true, true) => block_cache::reallocate(ptr, layout.size(), new_size),
            // SAFETY: the caller's contract, passed on.
            (false, false) => unsafe { System.realloc(ptr, layout, new_size) },
            _ => {
                // SAFETY: the caller guarantees a valid new size for this alignment.
                let new_layout =
                    unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
                // SAFETY: a non-zero size (at least one of the two sizes is large, the other
                // non-zero by the caller's contract); the old block holds `layout.size()` bytes
                // and the new one `new_size`, and they do not overlap.
                unsafe {
                    let p = self.alloc(new_layout);
                    if !p.is_null() {
                        std::ptr::copy_nonoverlapping(ptr, p, layout.size().min(new_size));
                        self.dealloc(ptr, layout);
                    }
                    p
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_keep_their_contents_across_the_threshold_both_ways() {
        let _one = crate::block_cache::TEST_LOCK.lock().unwrap();
        let small = BLOCK_MIN_BYTES / 2;
        let sizes = [
            small,
            BLOCK_MIN_BYTES,
            3 * BLOCK_MIN_BYTES,
            small / 3,
            2 * BLOCK_MIN_BYTES,
        ];
        // SAFETY: each step reads and writes within the block's current size, and the block is
        // grown or shrunk and freed with the layout it has.
        unsafe {
            let layout = |n| Layout::from_size_align(n, 8).unwrap();
            let p0 = HugeBlocks.alloc_zeroed(layout(sizes[0]));
            assert!(!p0.is_null());
            assert!((0..sizes[0]).step_by(4096).all(|i| *p0.add(i) == 0));
            let mut p = p0;
            let mut written = 0;
            for w in sizes.windows(2) {
                for i in (written..w[0]).step_by(1024) {
                    *p.add(i) = (i / 1024) as u8;
                }
                written = w[0];
                p = HugeBlocks.realloc(p, layout(w[0]), w[1]);
                assert!(!p.is_null());
                written = written.min(w[1]);
                assert!(
                    (0..written)
                        .step_by(1024)
                        .all(|i| *p.add(i) == (i / 1024) as u8),
                    "{} → {} bytes",
                    w[0],
                    w[1]
                );
            }
            HugeBlocks.dealloc(p, layout(sizes[sizes.len() - 1]));
        }
    }

    #[test]
    fn a_zeroed_block_made_from_a_freed_one_is_zero() {
        let _one = crate::block_cache::TEST_LOCK.lock().unwrap();
        let layout = Layout::from_size_align(2 * BLOCK_MIN_BYTES, 64).unwrap();
        // SAFETY: the block is written within its size and freed with its layout.
        unsafe {
            let p = HugeBlocks.alloc(layout);
            std::ptr::write_bytes(p, 0xab, layout.size());
            HugeBlocks.dealloc(p, layout);
            let q = HugeBlocks.alloc_zeroed(layout);
            assert!((0..layout.size()).step_by(512).all(|i| *q.add(i) == 0));
            HugeBlocks.dealloc(q, layout);
        }
        crate::block_cache::release_kept();
    }
}
