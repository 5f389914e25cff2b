//! Large blocks mapped on their own, 2 MiB-aligned, and kept for reuse once freed. In this
//! program's life a big mesh's blocks come and go in phases: the loader's arrays, then the
//! build's buffers, then the tree and the frame. A page the process touches for the first time
//! costs the kernel a fault and a clearing (under a hypervisor, often a fault of the host's as
//! well), while a page it touched before costs nothing. So a freed block is kept, up to
//! [`KEPT_MAX_BYTES`] in all, and the next large block is made from one of them: its tail cut
//! off when it is larger than asked (the cut pages go back to the kernel), or grown with
//! `mremap` when it is smaller (its pages move, uncopied, and only the new tail is fresh).
//! A block kept and never asked for again costs resident memory; [`release_kept`] hands every
//! kept block back once a tree is built, before a frame's buffers are made (the peak resident
//! set of `render` and `bench` on the full dragon stays as it was, 140 and 175 MiB).

use crate::huge::HUGE_PAGE;
use std::sync::atomic::{AtomicBool, Ordering};

/// Freed blocks kept at most, in bytes.
pub const KEPT_MAX_BYTES: usize = 96 << 20;
/// The small page's size.
const PAGE: usize = 4096;
/// Freed blocks kept at most, in number.
const SLOTS: usize = 8;

/// A mapping: its start (a multiple of [`HUGE_PAGE`]) and its length (of [`PAGE`]).
#[derive(Clone, Copy)]
struct Block {
    start: usize,
    len: usize,
}

/// The kept blocks, behind a spin lock (the allocator may not allocate, nor block for long:
/// every system call is made outside the lock).
struct Kept {
    lock: AtomicBool,
    blocks: std::cell::UnsafeCell<[Option<Block>; SLOTS]>,
}

// SAFETY: `blocks` is only touched while `lock` is held.
unsafe impl Sync for Kept {}

static KEPT: Kept = Kept {
    lock: AtomicBool::new(false),
    blocks: std::cell::UnsafeCell::new([None; SLOTS]),
};

impl Kept {
    /// Runs `f` on the slots, under the lock.
    fn with<R>(&self, f: impl FnOnce(&mut [Option<Block>; SLOTS]) -> R) -> R {
        while self
            .lock
            .compare_exchange_weak(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_err()
        {
            std::hint::spin_loop();
        }
        // SAFETY: the lock is held, so this is the only reference.
        let r = f(unsafe { &mut *self.blocks.get() });
        self.lock.store(false, Ordering::Release);
        r
    }
}

/// The length of the mapping that holds `bytes`: whole 4 KiB pages (its start is 2 MiB-aligned;
/// a last part shorter than a huge page stays on small pages, not counted whole as resident).
pub fn mapped_len(bytes: usize) -> usize {
    bytes.next_multiple_of(PAGE)
}

/// The kept block to make a block of `len` from: the smallest at least as long, else the
/// longest; taken out of the slots.
fn take(len: usize) -> Option<Block> {
    KEPT.with(|slots| {
        let pick = |b: &Block| {
            (
                b.len < len,
                if b.len >= len {
                    b.len
                } else {
                    usize::MAX - b.len
                },
            )
        };
        let (i, _) = slots
            .iter()
            .enumerate()
            .filter_map(|(i, b)| b.map(|b| (i, pick(&b))))
            .min_by_key(|&(_, key)| key)?;
        slots[i].take()
    })
}

/// A fresh mapping of `len` bytes at a 2 MiB boundary, advised for huge pages; null if the
/// kernel refuses.
fn map_fresh(len: usize) -> *mut u8 {
    let Some(start) = reserve(len) else {
        return std::ptr::null_mut();
    };
    // SAFETY: the range was just reserved by this thread; it becomes readable and writable.
    let ok = unsafe {
        libc::mprotect(
            start as *mut libc::c_void,
            len,
            libc::PROT_READ | libc::PROT_WRITE,
        ) == 0
    };
    if !ok {
        unmap(start, len);
        return std::ptr::null_mut();
    }
    crate::huge::advise_huge(start as *mut u8, len);
    start as *mut u8
}

/// An inaccessible range of `len` bytes at a 2 MiB boundary (the reserved excess unmapped).
fn reserve(len: usize) -> Option<usize> {
    let padded = len.checked_add(HUGE_PAGE)?;
    // SAFETY: a new private anonymous mapping, at an address of the kernel's choosing.
    let raw = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            padded,
            libc::PROT_NONE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS | libc::MAP_NORESERVE,
            -1,
            0,
        )
    };
    if raw == libc::MAP_FAILED {
        return None;
    }
    let raw = raw as usize;
    let start = raw.next_multiple_of(HUGE_PAGE);
    unmap(raw, start - raw);
    unmap(start + len, raw + padded - (start + len));
    Some(start)
}

/// Unmaps `[start, start + len)` (nothing when `len` is 0).
fn unmap(start: usize, len: usize) {
    if len != 0 {
        // SAFETY: the range is part of a mapping this module made and no one else refers to.
        unsafe { libc::munmap(start as *mut libc::c_void, len) };
    }
}

/// `block` made `len` long, its pages kept: cut, grown in place, or moved to a new 2 MiB
/// boundary and grown there. Null if the kernel refuses (the block is then as it was).
fn resize(block: Block, len: usize) -> *mut u8 {
    if block.len >= len {
        unmap(block.start + len, block.len - len);
        return block.start as *mut u8;
    }
    let old = block.start as *mut libc::c_void;
    // SAFETY: the block is a whole mapping of this module's; growing it in place moves nothing.
    let grown = unsafe { libc::mremap(old, block.len, len, 0) };
    if grown != libc::MAP_FAILED {
        return block.start as *mut u8;
    }
    let Some(target) = reserve(len) else {
        return std::ptr::null_mut();
    };
    // SAFETY: the block moves onto the reservation just made (which the call replaces); no one
    // refers to either range.
    let moved = unsafe {
        libc::mremap(
            old,
            block.len,
            len,
            libc::MREMAP_MAYMOVE | libc::MREMAP_FIXED,
            target as *mut libc::c_void,
        )
    };
    if moved == libc::MAP_FAILED {
        unmap(target, len);
        return std::ptr::null_mut();
    }
    target as *mut u8
}

/// A block of at least `bytes`, 2 MiB-aligned, made from a kept block when there is one; the
/// bytes a kept block had are cleared first if `zeroed`. Null if the kernel refuses.
pub fn allocate(bytes: usize, zeroed: bool) -> *mut u8 {
    let len = mapped_len(bytes);
    let Some(block) = take(len) else {
        return map_fresh(len);
    };
    let p = resize(block, len);
    if p.is_null() {
        unmap(block.start, block.len);
        return map_fresh(len);
    }
    if zeroed {
        // SAFETY: the first min(len, block.len) bytes are the old block's, mapped and writable;
        // the rest of a grown block is fresh, hence zero.
        unsafe { std::ptr::write_bytes(p, 0, block.len.min(bytes)) };
    }
    p
}

/// Frees the block of `bytes` at `ptr` (made by [`allocate`] or [`reallocate`]): kept for
/// reuse while there is room, else unmapped.
pub fn free(ptr: *mut u8, bytes: usize) {
    let block = Block {
        start: ptr as usize,
        len: mapped_len(bytes),
    };
    let kept = KEPT.with(|slots| {
        let held: usize = slots.iter().flatten().map(|b| b.len).sum();
        let room = held + block.len <= KEPT_MAX_BYTES;
        match slots.iter_mut().find(|s| s.is_none()) {
            Some(slot) if room => {
                *slot = Some(block);
                true
            }
            _ => false,
        }
    });
    if !kept {
        unmap(block.start, block.len);
    }
}

/// The block of `old_bytes` at `ptr` made `new_bytes` long, its contents kept (both sizes
/// large). Null if the kernel refuses (the block is then as it was, as `GlobalAlloc::realloc`
/// requires).
pub fn reallocate(ptr: *mut u8, old_bytes: usize, new_bytes: usize) -> *mut u8 {
    let block = Block {
        start: ptr as usize,
        len: mapped_len(old_bytes),
    };
    resize(block, mapped_len(new_bytes))
}

/// Hands every kept block back to the kernel.
pub fn release_kept() {
    let blocks = KEPT.with(|slots| std::mem::replace(slots, [None; SLOTS]));
    for b in blocks.into_iter().flatten() {
        unmap(b.start, b.len);
    }
}

/// Serialises the tests that use the kept blocks (one process-wide set).
#[cfg(test)]
pub(crate) static TEST_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[cfg(test)]
mod tests {
    use super::*;

    const MIB: usize = 1 << 20;

    /// The kept blocks' count and bytes.
    fn kept() -> (usize, usize) {
        KEPT.with(|s| {
            (
                s.iter().flatten().count(),
                s.iter().flatten().map(|b| b.len).sum(),
            )
        })
    }

    /// Writes byte `(i * 7 + seed) as u8` at every 4 KiB page and the last byte of `[p, p + n)`.
    unsafe fn fill(p: *mut u8, n: usize, seed: u8) {
        for i in (0..n).step_by(PAGE).chain([n - 1]) {
            unsafe { *p.add(i) = (i as u8).wrapping_mul(7).wrapping_add(seed) };
        }
    }

    /// Whether [`fill`]'s bytes are there.
    unsafe fn filled(p: *const u8, n: usize, seed: u8) -> bool {
        (0..n)
            .step_by(PAGE)
            .chain([n - 1])
            .all(|i| unsafe { *p.add(i) } == (i as u8).wrapping_mul(7).wrapping_add(seed))
    }

    #[test]
    fn a_freed_block_becomes_the_next_one_cut_or_grown() {
        let _one = TEST_LOCK.lock().unwrap();
        release_kept();
        // SAFETY: each block is used within the size it was made with, then freed once.
        unsafe {
            let p = allocate(8 * MIB + 5, false);
            assert!((p as usize).is_multiple_of(HUGE_PAGE));
            fill(p, 8 * MIB + 5, 1);
            free(p, 8 * MIB + 5);
            assert_eq!(kept(), (1, 8 * MIB + PAGE));
            // Smaller: the same block, its tail cut off.
            let q = allocate(6 * MIB, true);
            assert_eq!((q, kept()), (p, (0, 0)));
            assert!(
                (0..6 * MIB).step_by(PAGE / 4).all(|i| *q.add(i) == 0),
                "cleared, as asked"
            );
            fill(q, 6 * MIB, 2);
            free(q, 6 * MIB);
            // Larger: the block grown, its bytes kept (the allocator's caller sees them only
            // through `reallocate`, but a grown block must not lose its pages).
            let r = allocate(10 * MIB, false);
            assert!((r as usize).is_multiple_of(HUGE_PAGE));
            assert!(filled(r, 6 * MIB, 2));
            assert!((6 * MIB..10 * MIB).step_by(PAGE).all(|i| *r.add(i) == 0));
            free(r, 10 * MIB);
            release_kept();
            assert_eq!(kept(), (0, 0));
        }
    }

    #[test]
    fn reallocation_keeps_the_bytes_both_ways() {
        let _one = TEST_LOCK.lock().unwrap();
        // SAFETY: the block is used within its current size and freed with it.
        unsafe {
            let p = allocate(5 * MIB, false);
            fill(p, 5 * MIB, 3);
            let q = reallocate(p, 5 * MIB, 9 * MIB);
            assert!(!q.is_null() && (q as usize).is_multiple_of(HUGE_PAGE));
            assert!(filled(q, 5 * MIB, 3));
            fill(q, 9 * MIB, 4);
            let r = reallocate(q, 9 * MIB, 4 * MIB + 1);
            assert_eq!(r, q, "shrunk in place");
            assert!(filled(r, 4 * MIB + 1, 4));
            free(r, 4 * MIB + 1);
        }
        release_kept();
    }

    #[test]
    fn kept_blocks_stay_within_their_bounds() {
        let _one = TEST_LOCK.lock().unwrap();
        release_kept();
        let sizes = [
            40 * MIB,
            30 * MIB,
            20 * MIB,
            10 * MIB,
            5 * MIB,
            5 * MIB,
            5 * MIB,
            5 * MIB,
            5 * MIB,
        ];
        let blocks: Vec<*mut u8> = sizes.iter().map(|&n| allocate(n, true)).collect();
        for (&p, &n) in blocks.iter().zip(&sizes) {
            free(p, n);
            let (count, bytes) = kept();
            assert!(
                count <= SLOTS && bytes <= KEPT_MAX_BYTES,
                "{count} blocks, {bytes} bytes"
            );
        }
        release_kept();
        assert_eq!(kept(), (0, 0));
    }
}
