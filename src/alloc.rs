//! The program's allocator: the system's, except that a large block (≥ 32 MiB: a big mesh's BVH
//! build buffers for triangles, boxes, sort keys and nodes) is mapped straight from the kernel on
//! a 2 MiB boundary and advised for transparent huge pages (`madvise(MADV_HUGEPAGE)`), as Embree
//! maps its own buffers. Its first touch then faults once per 2 MiB instead of once per 4 KiB
//! page, and a walk through it misses the TLB far less. Freed, it goes straight back to the
//! kernel, as glibc's allocator returns every block above its largest mmap threshold (32 MiB);
//! smaller blocks stay with glibc, which reuses freed memory without new page faults. A large
//! block asking for at most page alignment grows or moves with `mremap`, without copying.
//! Elsewhere than Linux, the system allocator alone.

#[cfg(target_os = "linux")]
pub use linux::HugeAlloc;

#[cfg(target_os = "linux")]
mod linux {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::ptr;

    /// Blocks at least this large are mapped on huge pages.
    const LARGE: usize = 32 << 20;
    /// Size and alignment of a transparent huge page.
    const HUGE_PAGE: usize = 2 << 20;

    /// The system allocator, with large blocks on huge pages.
    pub struct HugeAlloc;

    /// True when a block of this layout is mapped here rather than by the system allocator.
    fn large(size: usize, align: usize) -> bool {
        size >= LARGE && align <= HUGE_PAGE
    }

    /// The mapped length of a large block.
    fn mapped(size: usize) -> usize {
        size.next_multiple_of(HUGE_PAGE)
    }

    /// Maps `len` bytes (a multiple of 2 MiB) on a 2 MiB boundary, advised for huge pages; null
    /// if the kernel refuses.
    unsafe fn map(len: usize) -> *mut u8 {
        // SAFETY: an anonymous private mapping aliases nothing; the slack around the aligned
        // range lies inside it and is unmapped again.
        unsafe {
            let raw = libc::mmap(
                ptr::null_mut(),
                len + HUGE_PAGE,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            );
            if raw == libc::MAP_FAILED {
                return ptr::null_mut();
            }
            let start = raw as usize;
            let aligned = start.next_multiple_of(HUGE_PAGE);
            if aligned > start {
                libc::munmap(raw, aligned - start);
            }
            let end = start + len + HUGE_PAGE;
            if end > aligned + len {
                libc::munmap((aligned + len) as *mut libc::c_void, end - aligned - len);
            }
            // Advice only: a refusal costs speed, never correctness.
            libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
            aligned as *mut u8
        }
    }

    // SAFETY: large blocks are fresh anonymous mappings of at least the requested size, aligned
    // to 2 MiB (≥ the layout's alignment), zero-filled by the kernel, and unmapped with the length
    // they were mapped with; everything else is the system allocator's, with the same layout.
    unsafe impl GlobalAlloc for HugeAlloc {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            if large(layout.size(), layout.align()) {
                // SAFETY: see `map`.
                unsafe { map(mapped(layout.size())) }
            } else {
                // SAFETY: forwarded with the caller's guarantees.
                unsafe { System.alloc(layout) }
            }
        }

        unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
            if large(layout.size(), layout.align()) {
                // SAFETY: a fresh anonymous mapping is already zero.
                unsafe { map(mapped(layout.size())) }
            } else {
                // SAFETY: forwarded with the caller's guarantees.
                unsafe { System.alloc_zeroed(layout) }
            }
        }

        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            if large(layout.size(), layout.align()) {
                // SAFETY: `ptr` was mapped by `map` (or moved by `mremap`) with this length.
                unsafe { libc::munmap(ptr.cast(), mapped(layout.size())) };
            } else {
                // SAFETY: forwarded with the caller's guarantees.
                unsafe { System.dealloc(ptr, layout) }
            }
        }

        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let (was, will) = (
                large(layout.size(), layout.align()),
                large(new_size, layout.align()),
            );
            // SAFETY: each branch keeps the contract of the allocator that owns each block.
            unsafe {
                if !was && !will {
                    return System.realloc(ptr, layout, new_size);
                }
                if was && will && layout.align() <= 4096 {
                    // mremap keeps page alignment, which is all such a layout asks for.
                    let (old, new) = (mapped(layout.size()), mapped(new_size));
                    if old == new {
                        return ptr;
                    }
                    let moved = libc::mremap(ptr.cast(), old, new, libc::MREMAP_MAYMOVE);
                    if moved == libc::MAP_FAILED {
                        return ptr::null_mut();
                    }
                    libc::madvise(moved, new, libc::MADV_HUGEPAGE);
                    return moved.cast();
                }
                let new_layout = Layout::from_size_align_unchecked(new_size, layout.align());
                let fresh = self.alloc(new_layout);
                if !fresh.is_null() {
                    ptr::copy_nonoverlapping(ptr, fresh, layout.size().min(new_size));
                    self.dealloc(ptr, layout);
                }
                fresh
            }
        }
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::HugeAlloc;
    use std::alloc::{GlobalAlloc, Layout};

    const MIB: usize = 1 << 20;

    /// Fills `n` bytes at `p` with a pattern derived from `seed`.
    unsafe fn fill(p: *mut u8, n: usize, seed: u8) {
        for i in (0..n).step_by(4093) {
            // SAFETY: i < n, inside the block.
            unsafe { *p.add(i) = seed.wrapping_add(i as u8) };
        }
    }

    /// True when the pattern of `fill` is still there.
    unsafe fn holds(p: *const u8, n: usize, seed: u8) -> bool {
        // SAFETY: i < n, inside the block.
        (0..n)
            .step_by(4093)
            .all(|i| unsafe { *p.add(i) } == seed.wrapping_add(i as u8))
    }

    #[test]
    fn large_blocks_are_aligned_zeroed_and_keep_their_contents_through_realloc() {
        let a = HugeAlloc;
        // Small → small, small → large, large → larger (mremap), large → smaller, large → small.
        let sizes = [
            1000,
            3 * MIB,
            40 * MIB,
            53 * MIB + 7,
            36 * MIB,
            2 * MIB,
            100,
        ];
        // SAFETY: every pointer comes from `a` with the layout it is given back with.
        unsafe {
            let mut layout = Layout::from_size_align(sizes[0], 8).unwrap();
            let mut p = a.alloc(layout);
            assert!(!p.is_null());
            fill(p, layout.size(), 7);
            for &n in &sizes[1..] {
                let kept = layout.size().min(n);
                p = a.realloc(p, layout, n);
                assert!(!p.is_null(), "realloc to {n}");
                assert!(
                    holds(p, kept, 7),
                    "contents lost growing or shrinking to {n}"
                );
                layout = Layout::from_size_align(n, 8).unwrap();
                fill(p, n, 7);
                if n >= 32 * MIB {
                    assert_eq!(p as usize % 4096, 0, "a large block is page-aligned");
                }
            }
            a.dealloc(p, layout);

            let zeroed = Layout::from_size_align(33 * MIB, 64).unwrap();
            let z = a.alloc_zeroed(zeroed);
            assert_eq!(
                z as usize % (2 * MIB),
                0,
                "fresh large blocks start on a huge page"
            );
            assert!((0..zeroed.size()).step_by(4093).all(|i| *z.add(i) == 0));
            a.dealloc(z, zeroed);

            // A layout asking for 2 MiB alignment (the BVH's arrays) gets it.
            let huge = Layout::from_size_align(34 * MIB, 2 * MIB).unwrap();
            let h = a.alloc(huge);
            assert_eq!(h as usize % (2 * MIB), 0);
            fill(h, huge.size(), 3);
            let h = a.realloc(h, huge, 41 * MIB);
            assert_eq!(h as usize % (2 * MIB), 0, "realloc keeps a 2 MiB alignment");
            assert!(holds(h, 34 * MIB, 3));
            a.dealloc(h, Layout::from_size_align(41 * MIB, 2 * MIB).unwrap());
        }
    }

    #[test]
    fn vectors_on_the_global_allocator_grow_and_shrink_intact() {
        // Served by HugeAlloc, not glibc (whose large blocks start 16 bytes into a page).
        let fresh: Vec<u64> = Vec::with_capacity(5 << 20);
        assert_eq!(fresh.as_ptr() as usize % (2 * MIB), 0);
        let mut v: Vec<u64> = Vec::new();
        for i in 0..6_000_000u64 {
            v.push(i * 3);
        }
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64 * 3));
        v.truncate(10);
        v.shrink_to_fit();
        assert_eq!(v, (0..10).map(|i| i * 3).collect::<Vec<_>>());
        assert!(vec![0u32; 2_000_000].iter().all(|&x| x == 0));
    }
}
