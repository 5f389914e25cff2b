//! The program's allocator: the system's, with every block of at least [`BLOCK_MIN_BYTES`]
//! (which glibc maps on its own) advised for 2 MiB transparent
//! huge pages before it is first touched, as glibc's `glibc.malloc.hugetlb=1` tunable does for
//! its mapped blocks. A block's first writes then fault once per 2 MiB instead of once per
//! 4 KiB: loading, building and rendering a big mesh allocate and fill hundreds of MiB of such
//! blocks (the loader's arrays, the build's buffers, the film), and 4 KiB faults had taken a
//! fifth of the full dragon's first render. Only the 2 MiB-aligned interior of a block can be
//! a huge page; the advice is a hint, and a refusal only costs speed.

use crate::huge::{HUGE_PAGE, MAP_MIN_BYTES, advise_huge};
use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of at least this many bytes are advised: glibc's mapping threshold as penumbra sets
/// it ([`crate::map_large_blocks`]), so that these are fresh mappings, not reused heap.
pub const BLOCK_MIN_BYTES: usize = MAP_MIN_BYTES;

/// The system allocator, with large blocks advised for huge pages.
pub struct HugeBlocks;

/// The 2 MiB-aligned pages inside `[ptr, ptr + bytes)`, as (start, length), if any.
fn aligned_interior(ptr: usize, bytes: usize) -> Option<(usize, usize)> {
    let start = ptr.checked_next_multiple_of(HUGE_PAGE)?;
    let end = (ptr.checked_add(bytes)? / HUGE_PAGE) * HUGE_PAGE;
    (end > start).then(|| (start, end - start))
}

/// Advises the aligned interior of a block of `bytes` at `ptr` when it is large.
fn advise(ptr: *mut u8, bytes: usize) {
    if ptr.is_null() || bytes < BLOCK_MIN_BYTES {
        return;
    }
    if let Some((start, len)) = aligned_interior(ptr as usize, bytes) {
        advise_huge(start as *mut u8, len);
    }
}

// SAFETY: every call is the system allocator's, with its arguments and results unchanged; the
// advice in between neither reads nor writes the blocks.
unsafe impl GlobalAlloc for HugeBlocks {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_whole_aligned_huge_pages_inside_a_block_are_advised() {
        let mb = 1 << 20;
        assert_eq!(aligned_interior(4096, 8 * mb), Some((2 * mb, 6 * mb)));
        assert_eq!(aligned_interior(2 * mb, 4 * mb), Some((2 * mb, 4 * mb)));
        assert_eq!(aligned_interior(4096, 3 * mb), None);
        assert_eq!(aligned_interior(usize::MAX - 4095, 8 * mb), None);
    }

    #[test]
    fn blocks_keep_their_contents_through_growth() {
        let layout = Layout::from_size_align(BLOCK_MIN_BYTES, 8).unwrap();
        // SAFETY: a non-zero layout; the block is written within its size, grown, read within
        // the old size and freed with the grown layout.
        unsafe {
            let p = HugeBlocks.alloc_zeroed(layout);
            assert!(!p.is_null());
            assert!((0..layout.size()).step_by(4096).all(|i| *p.add(i) == 0));
            *p.add(12345) = 7;
            let q = HugeBlocks.realloc(p, layout, 3 * BLOCK_MIN_BYTES);
            assert_eq!(*q.add(12345), 7);
            HugeBlocks.dealloc(q, Layout::from_size_align(3 * BLOCK_MIN_BYTES, 8).unwrap());
        }
    }
}
