//! Read-only arrays backed by 2 MiB transparent huge pages where Linux offers them (Embree does
//! the same). A ray's walk through a BVH of several megabytes touches a new 4 KiB page at almost
//! every node, and each such page costs a TLB miss (two-level page walks under a hypervisor);
//! one huge page covers 512 of them. Large arrays are aligned to 2 MiB and advised with
//! `madvise(MADV_HUGEPAGE)` before they are first written; small ones are plain allocations.

use rayon::prelude::*;
use std::alloc::{Layout, alloc, dealloc, handle_alloc_error};
use std::mem::MaybeUninit;
use std::ops::Deref;
use std::ptr::NonNull;

/// Size and alignment of a transparent huge page.
pub(crate) const HUGE_PAGE: usize = 2 << 20;
/// Arrays at least this large go on huge pages.
const HUGE_MIN_BYTES: usize = 1 << 20;

/// A fixed-length array of plain values, on huge pages when it is large.
pub(crate) struct HugeArray<T: Copy + Send + Sync> {
    ptr: NonNull<T>,
    len: usize,
    layout: Layout,
}

// SAFETY: the array owns its values exclusively, like a `Box<[T]>`.
unsafe impl<T: Copy + Send + Sync> Send for HugeArray<T> {}
// SAFETY: shared access only reads, like `&[T]`.
unsafe impl<T: Copy + Send + Sync> Sync for HugeArray<T> {}

impl<T: Copy + Send + Sync> HugeArray<T> {
    /// Copies `values` into a new array.
    pub fn from_slice(values: &[T]) -> Self {
        Self::concat(&[values])
    }

    /// Copies the slices, one after another, into a new array.
    pub fn concat(parts: &[&[T]]) -> Self {
        let len: usize = parts.iter().map(|p| p.len()).sum();
        let mut array = Self::uninit(len);
        let mut rest = array.uninit_mut();
        let mut pairs = Vec::with_capacity(parts.len());
        for &p in parts {
            let (here, tail) = rest.split_at_mut(p.len());
            pairs.push((here, p));
            rest = tail;
        }
        // In parallel: the first touch of fresh pages (the kernel clearing them) is most of it.
        pairs.into_par_iter().for_each(|(dst, src)| {
            for (d, s) in dst.iter_mut().zip(src) {
                d.write(*s);
            }
        });
        array
    }

    /// The array of `make(0)`, …, `make(len − 1)`, made in parallel, each worker taking a run
    /// of consecutive indices in order (so `make(i)` may ask the cache for what `make(i + k)`
    /// will read).
    pub fn from_fn(len: usize, make: impl Fn(usize) -> T + Sync) -> Self {
        let mut array = Self::uninit(len);
        array
            .uninit_mut()
            .par_iter_mut()
            .with_min_len(1 << 10)
            .enumerate()
            .for_each(|(i, v)| {
                v.write(make(i));
            });
        array
    }

    /// The array whose run of values from `bounds[b]` to `bounds[b + 1]` is `fill(b, run)`'s, the
    /// runs made in parallel (`bounds` rises from 0 to the array's length). `fill` returns how
    /// many values of its run it wrote, which must be all of them.
    pub fn from_runs(
        bounds: &[usize],
        fill: impl Fn(usize, &mut [MaybeUninit<T>]) -> usize + Sync,
    ) -> Self {
        let len = bounds.last().copied().unwrap_or(0);
        let mut array = Self::uninit(len);
        let mut rest = array.uninit_mut();
        let mut runs = Vec::with_capacity(bounds.len().saturating_sub(1));
        for w in bounds.windows(2) {
            let (here, tail) = rest.split_at_mut(w[1] - w[0]);
            runs.push(here);
            rest = tail;
        }
        runs.into_par_iter().enumerate().for_each(|(b, run)| {
            let n = run.len();
            // A run left partly unwritten would be read as values: stop here instead.
            assert_eq!(fill(b, run), n, "every value of run {b} written");
        });
        array
    }

    /// The values of an array made by [`HugeArray::uninit`]: each must be written before the
    /// array is read (both callers write every one).
    fn uninit_mut(&mut self) -> &mut [MaybeUninit<T>] {
        // SAFETY: the allocation holds `len` values of T, suitably aligned (or is dangling with
        // len 0 or size 0); MaybeUninit makes no claim about their contents.
        unsafe {
            std::slice::from_raw_parts_mut(self.ptr.as_ptr().cast::<MaybeUninit<T>>(), self.len)
        }
    }

    /// Room for `len` values on huge pages when large, none of them written yet.
    fn uninit(len: usize) -> Self {
        let bytes = len * size_of::<T>();
        if bytes == 0 {
            return HugeArray {
                ptr: NonNull::dangling(),
                len,
                layout: Layout::new::<()>(),
            };
        }
        let layout = if bytes >= HUGE_MIN_BYTES {
            Layout::from_size_align(bytes.next_multiple_of(HUGE_PAGE), HUGE_PAGE)
        } else {
            Layout::from_size_align(bytes, align_of::<T>())
        }
        .expect("an array that exists in memory has a valid layout");
        // SAFETY: the layout has a non-zero size.
        let raw = unsafe { alloc(layout) };
        let Some(ptr) = NonNull::new(raw.cast::<T>()) else {
            handle_alloc_error(layout)
        };
        if layout.align() == HUGE_PAGE {
            advise_huge(raw, layout.size());
        }
        HugeArray { ptr, len, layout }
    }
}

/// `n` copies of `value` in a vector whose untouched buffer is first advised for huge pages when
/// it is large (a render's film layers: one page fault per 2 MiB instead of per 4 KiB). The
/// buffer's start is not 2 MiB-aligned, so only its aligned interior can get huge pages.
pub fn huge_vec<T: Copy>(n: usize, value: T) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    let bytes = n * size_of::<T>();
    if bytes >= HUGE_MIN_BYTES {
        let start = (v.as_mut_ptr() as *mut u8 as usize).next_multiple_of(4096);
        let end = v.as_mut_ptr() as *mut u8 as usize + bytes;
        if end > start {
            advise_huge(start as *mut u8, end - start);
        }
    }
    v.resize(n, value);
    v
}

/// Asks the kernel to back the (not yet touched) range with huge pages; a refusal only costs
/// speed, so its result is ignored.
#[cfg(target_os = "linux")]
pub(crate) fn advise_huge(ptr: *mut u8, bytes: usize) {
    // SAFETY: the range lies in one live allocation and starts on a page boundary; advice does
    // not change its contents.
    unsafe { libc::madvise(ptr.cast(), bytes, libc::MADV_HUGEPAGE) };
}

#[cfg(not(target_os = "linux"))]
pub(crate) fn advise_huge(_ptr: *mut u8, _bytes: usize) {}

impl<T: Copy + Send + Sync> Deref for HugeArray<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` holds `len` initialised values (or is dangling with len 0 or size 0).
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy + Send + Sync> Drop for HugeArray<T> {
    fn drop(&mut self) {
        if self.layout.size() != 0 {
            // SAFETY: allocated in `from_slice` with this layout.
            unsafe { dealloc(self.ptr.as_ptr().cast(), self.layout) };
        }
    }
}

impl<T: Copy + Send + Sync> Default for HugeArray<T> {
    fn default() -> Self {
        Self::from_slice(&[])
    }
}

/// Blocks of at least this many bytes are mapped on their own (by glibc, or in the program by
/// [`crate::HugeBlocks`], which keeps them for reuse once freed).
pub(crate) const MAP_MIN_BYTES: usize = 4 << 20;

/// A heap's free top is handed back to the kernel once it reaches this many bytes.
const TRIM_MIN_BYTES: usize = 2 << 20;
/// The same while freed memory is kept ([`keep_freed_memory`]): in effect never.
const KEEP_BYTES: usize = 1 << 30;

/// Fixes the allocator's threshold for mapping a block on its own at 4 MiB (call once, before
/// anything large is allocated). glibc otherwise raises the threshold to the size of each mapped
/// block freed (up to 32 MiB), so that after a big mesh's first build or frame the next one's
/// arrays of a few MiB come from the heap, whose freed middle stays resident: each later build
/// of the full dragon had peaked 5–10 MiB higher than the first. The threshold for handing a
/// heap's free top back to the kernel (glibc's 128 KiB, no longer raised with the mapping one)
/// is set at 2 MiB: a small mesh's build, whose arrays are all on the heap, then reuses the
/// pages the last build freed instead of faulting in fresh ones (the teapot's 500 builds in
/// `bench`: 58,458 page faults → 941), and the heap left resident stays small (the full
/// dragon's `bench` peak the same within 0.1 MiB).
pub fn map_large_blocks() {
    trim_freed_memory();
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a number in the allocator's parameters; it takes no pointers.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MAP_MIN_BYTES as libc::c_int);
    }
}

/// Keeps the heap's free top, however large, until the next build's end: for a process that
/// loads a scene, builds its tree and renders it (`penumbra render`). The build's phases
/// still hand back their freed memory explicitly ([`release_free_memory`]). Loading, joining
/// the meshes into the scene and building free and make small blocks in turn, and with the
/// top handed back from 2 MiB each new block faulted in (and had the kernel clear) pages just
/// given back: the full dragon's first render made 25 MiB fewer fresh pages (250 → 225 MiB)
/// with its peak the same. (Kept only during the load, or only during the build, it saved
/// under 1 MiB. `bench` peaked 29 MiB higher with it on the full dragon, 194 against 165 MiB,
/// so it does not ask.)
pub fn keep_freed_memory() {
    set_trim_threshold(KEEP_BYTES);
}

/// Hands the heap's free top back to the kernel from 2 MiB again (a build's end, and the
/// program's start).
pub(crate) fn trim_freed_memory() {
    set_trim_threshold(TRIM_MIN_BYTES);
}

/// Sets glibc's threshold for handing a heap's free top back to the kernel.
fn set_trim_threshold(bytes: usize) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a number in the allocator's parameters; it takes no pointers.
    unsafe {
        libc::mallopt(libc::M_TRIM_THRESHOLD, bytes as libc::c_int);
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    let _ = bytes;
}

/// Scenes of at least this many triangles have the allocator's free memory handed back between
/// the build's phases: below it the build's peak is small, and taking back the pages it would
/// reuse costs more than the trim saves (the bunny's 10 ms build 15–20 % slower with the trims).
const RELEASE_MIN_TRIANGLES: usize = 1 << 18;

/// Hands the allocator's free memory back to the system for a scene of `triangles` triangles
/// (glibc keeps what its threads' arenas freed resident, for reuse by blocks too small to be
/// mapped on their own: after loading a big mesh, tens of MiB that the build, whose arrays are
/// mapped, would never reuse). Nothing for scenes of fewer than 2^18 triangles.
pub fn release_free_memory(triangles: usize) {
    if triangles < RELEASE_MIN_TRIANGLES {
        return;
    }
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns free pages to the kernel; it takes no pointers.
    unsafe {
        libc::malloc_trim(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_vectors_hold_their_value() {
        for n in [0usize, 5, 1 << 20] {
            let v = huge_vec(n, 7u32);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|&x| x == 7));
        }
    }

    #[test]
    fn arrays_made_in_runs_hold_each_runs_values() {
        // Runs of uneven lengths, empty ones among them, filled with (run, position) pairs.
        let lengths = [0usize, 3, 1, 0, 4096, 7, 300_000, 0];
        let bounds: Vec<usize> = std::iter::once(0)
            .chain(lengths.iter().scan(0, |end, &n| {
                *end += n;
                Some(*end)
            }))
            .collect();
        let a = HugeArray::from_runs(&bounds, |r, run| {
            for (k, v) in run.iter_mut().enumerate() {
                v.write((r as u32, k as u32));
            }
            run.len()
        });
        assert_eq!(a.len(), lengths.iter().sum::<usize>());
        for (r, w) in bounds.windows(2).enumerate() {
            assert!((w[0]..w[1]).all(|i| a[i] == (r as u32, (i - w[0]) as u32)));
        }
        assert_eq!(HugeArray::<u8>::from_runs(&[], |_, _| 0).len(), 0);
    }

    #[test]
    #[should_panic(expected = "every value of run 1 written")]
    fn a_run_left_unwritten_stops_the_array() {
        HugeArray::<u32>::from_runs(&[0, 2, 5], |r, run| {
            let n = if r == 1 { 2 } else { run.len() };
            for v in &mut run[..n] {
                v.write(0);
            }
            n
        });
    }

    #[test]
    fn arrays_made_in_parallel_hold_each_index_value() {
        for n in [0usize, 1, 1023, 1025, 3 << 18] {
            let a = HugeArray::from_fn(n, |i| (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            assert_eq!(a.len(), n);
            assert!(
                a.iter()
                    .enumerate()
                    .all(|(i, &v)| v == (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
            );
            if size_of_val(&a[..]) >= HUGE_MIN_BYTES {
                assert_eq!(a.as_ptr() as usize % HUGE_PAGE, 0);
            }
        }
    }

    #[test]
    fn small_and_large_arrays_hold_what_was_copied() {
        for n in [0usize, 1, 1000, 3 << 18] {
            let v: Vec<u64> = (0..n as u64).map(|i| i * 2_654_435_761).collect();
            let a = HugeArray::from_slice(&v);
            assert_eq!(&a[..], &v[..]);
            let (x, y) = v.split_at(n / 3);
            assert_eq!(&HugeArray::concat(&[x, y, &[]])[..], &v[..]);
            if size_of_val(&v[..]) >= HUGE_MIN_BYTES {
                assert_eq!(a.as_ptr() as usize % HUGE_PAGE, 0);
            }
        }
    }
}
