//! A global allocator that backs large blocks with transparent huge pages.
//!
//! A render touches its big buffers (the image, each worker's queues and
//! tile film, the tree's arrays) for the first time inside the timed frame,
//! and every fresh 4 KiB page costs a fault: a 513² frame took about 1,850
//! of them, most of the film stage's time (PERF.md §22). Blocks of at least
//! [`LARGE`] bytes are therefore mapped on their own, aligned to 2 MiB and
//! advised `MADV_HUGEPAGE`, so that one fault maps 2 MiB. Everything
//! smaller goes to the system allocator unchanged.
//!
//! Freed large blocks are kept for reuse (up to [`KEPT`] of them and
//! [`KEPT_BYTES`] in all; a block of the same mapped length is taken) so
//! that a benchmark's repeated frames do not fault their pages in again;
//! the memory returned is then not zeroed, which `alloc` does not promise. `alloc_zeroed` of a large block always
//! maps fresh (zero) pages.
//!
//! Smaller blocks come from glibc's arenas, and a thread other than the
//! main one has its own arena, which glibc grows by one `mprotect` call per
//! block that does not fit: a worker's first tile reserved its ~100 queue
//! columns in 0.6–0.9 ms of such calls. [`tune_system_allocator`] keeps
//! blocks below [`LARGE`] in the arenas and freed memory in them, and
//! [`warm_thread_arena`] grows a new thread's arena in a few calls, before
//! any frame starts.
//!
//! Linux only; elsewhere this is the system allocator.

use std::alloc::{GlobalAlloc, Layout, System};

/// Blocks of this size or more get their own huge-page mapping.
pub const LARGE: usize = 1 << 20;
/// The huge page size of x86-64 and of aarch64 with 4 KiB pages.
const HUGE: usize = 2 << 20;
/// Freed large mappings kept for reuse, at most.
pub const KEPT: usize = 8;
/// Bytes of freed mappings kept for reuse, at most.
pub const KEPT_BYTES: usize = 32 << 20;

/// See the module docs.
pub struct LargePages;

/// How much of a new thread's arena [`warm_thread_arena`] grows: room for
/// a worker's queues (about 2 MB at the default wave capacity) and more.
pub const WARM_BYTES: usize = 4 << 20;

/// Set glibc's malloc, once, before threads start: blocks below [`LARGE`]
/// come from the arenas (not from a mapping of their own), and freed memory
/// stays in them (no trimming while a frame frees and allocates). Nothing
/// elsewhere.
pub fn tune_system_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: `mallopt` only sets malloc's parameters; it is called before
    // the thread pool exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, LARGE as libc::c_int);
        libc::mallopt(libc::M_TRIM_THRESHOLD, (64 << 20) as libc::c_int);
    }
}

/// Grow the calling thread's malloc arena by [`WARM_BYTES`] in a few large
/// steps and give the room back to it, untouched (no resident memory): the
/// thread's later small blocks (a worker's queue columns) then find room
/// without a system call each. For a pool's threads, at their start.
/// Without [`tune_system_allocator`] (a library user's process) glibc maps
/// these blocks on their own and unmaps them at once: a few wasted calls
/// per thread, nothing kept.
/// (Touching the room too, to spare a first frame its page faults, cost
/// more at start-up than it saved: PERF.md §22.)
pub fn warm_thread_arena() {
    let step = LARGE - (64 << 10);
    let blocks: Vec<Vec<u8>> = (0..WARM_BYTES.div_ceil(step)).map(|_| Vec::with_capacity(step)).collect();
    drop(std::hint::black_box(blocks));
}

#[cfg(target_os = "linux")]
mod imp {
    use super::{HUGE, KEPT};
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;

    /// Kept mappings: (address, mapped length); address 0 is an empty slot.
    static POOL: Mutex<[(usize, usize); KEPT]> = Mutex::new([(0, 0); KEPT]);
    /// Mappings made, for tests.
    pub static MAPPED: AtomicUsize = AtomicUsize::new(0);

    /// Bytes of freed mappings now kept, for tests.
    #[cfg(test)]
    pub fn kept_bytes() -> usize {
        POOL.lock().unwrap().iter().map(|e| e.1).sum()
    }

    /// Length of the mapping that holds a block of `size` bytes.
    pub fn mapped_len(size: usize) -> usize {
        size.div_ceil(HUGE) * HUGE
    }

    /// A fresh, zeroed, 2 MiB-aligned mapping of `len` bytes (a multiple of
    /// 2 MiB), advised for huge pages; null if the kernel refuses.
    pub unsafe fn map(len: usize) -> *mut u8 {
        // Map one huge page more and trim both ends to the alignment.
        let over = len + HUGE;
        let p = libc::mmap(
            std::ptr::null_mut(),
            over,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        if p == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        let start = p as usize;
        let aligned = start.next_multiple_of(HUGE);
        if aligned > start {
            libc::munmap(p, aligned - start);
        }
        let tail = start + over - (aligned + len);
        if tail > 0 {
            libc::munmap((aligned + len) as *mut libc::c_void, tail);
        }
        // Advice only: without transparent huge pages the block still works.
        libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        MAPPED.fetch_add(1, Ordering::Relaxed);
        aligned as *mut u8
    }

    /// A kept mapping of exactly `len` bytes, if any (exactly: `dealloc`
    /// knows a block's mapping only by its size).
    pub fn take(len: usize) -> Option<*mut u8> {
        let mut pool = POOL.lock().ok()?;
        let slot = pool.iter_mut().find(|e| e.0 != 0 && e.1 == len)?;
        Some(std::mem::take(slot).0 as *mut u8)
    }

    /// Keep the mapping at `p` of `len` bytes for reuse, or unmap it when
    /// the pool is full or would hold more than [`KEPT_BYTES`](super::KEPT_BYTES).
    pub unsafe fn give(p: *mut u8, len: usize) {
        if let Ok(mut pool) = POOL.lock() {
            let held: usize = pool.iter().map(|e| e.1).sum();
            if held + len <= super::KEPT_BYTES {
                if let Some(slot) = pool.iter_mut().find(|e| e.0 == 0) {
                    *slot = (p as usize, len);
                    return;
                }
            }
        }
        libc::munmap(p as *mut libc::c_void, len);
    }
}

#[cfg(target_os = "linux")]
unsafe impl GlobalAlloc for LargePages {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if l.size() < LARGE || l.align() > HUGE {
            return System.alloc(l);
        }
        let len = imp::mapped_len(l.size());
        imp::take(len).unwrap_or_else(|| imp::map(len))
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if l.size() < LARGE || l.align() > HUGE {
            return System.alloc_zeroed(l);
        }
        imp::map(imp::mapped_len(l.size()))
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        if l.size() < LARGE || l.align() > HUGE {
            return System.dealloc(p, l);
        }
        imp::give(p, imp::mapped_len(l.size()))
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        let small = |n: usize| n < LARGE || l.align() > HUGE;
        if small(l.size()) && small(new_size) {
            return System.realloc(p, l, new_size);
        }
        if !small(l.size()) && !small(new_size) && imp::mapped_len(l.size()) == imp::mapped_len(new_size) {
            return p; // the mapping already holds it
        }
        let new_l = Layout::from_size_align_unchecked(new_size, l.align());
        let q = self.alloc(new_l);
        if !q.is_null() {
            std::ptr::copy_nonoverlapping(p, q, l.size().min(new_size));
            self.dealloc(p, l);
        }
        q
    }
}

#[cfg(not(target_os = "linux"))]
unsafe impl GlobalAlloc for LargePages {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        System.alloc(l)
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        System.alloc_zeroed(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        System.realloc(p, l, new_size)
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    /// Byte `i` of a block's test pattern.
    fn pattern(i: usize) -> u8 {
        (i.wrapping_mul(2654435761) >> 13) as u8
    }

    // One test: the pool is process-wide, and tests run on parallel threads.
    // (This test binary's own global allocator is the system's, so only the
    // calls below touch the pool.)
    #[test]
    fn large_blocks_are_aligned_reused_zeroed_when_asked_and_bounded() {
        let a = LargePages;
        unsafe {
            // Aligned to the huge page; writable over the whole size asked.
            let l = Layout::from_size_align(3 << 20, 64).unwrap();
            let p = a.alloc(l);
            assert!(!p.is_null() && (p as usize).is_multiple_of(HUGE));
            for i in 0..l.size() {
                *p.add(i) = pattern(i);
            }
            // Freed, then asked again: the same mapping, no new one.
            a.dealloc(p, l);
            let made = imp::MAPPED.load(Ordering::Relaxed);
            let q = a.alloc(l);
            assert_eq!(q, p);
            assert_eq!(imp::MAPPED.load(Ordering::Relaxed), made);
            // `alloc_zeroed` never hands out the dirty block.
            a.dealloc(q, l);
            let z = a.alloc_zeroed(l);
            assert!((0..l.size()).all(|i| *z.add(i) == 0), "alloc_zeroed returned dirty memory");
            a.dealloc(z, l);
            // A kept mapping of another length is not taken (its length
            // would be lost: `dealloc` knows only the block's size).
            let small = Layout::from_size_align(LARGE, 8).unwrap();
            let big = Layout::from_size_align(20 << 20, 8).unwrap();
            let b = a.alloc(big);
            a.dealloc(b, big);
            let made = imp::MAPPED.load(Ordering::Relaxed);
            let s = a.alloc(small);
            assert_eq!(imp::MAPPED.load(Ordering::Relaxed), made + 1, "a 1 MiB block took a longer kept mapping");
            a.dealloc(s, small);

            // realloc keeps the contents across the threshold, both ways.
            let l0 = Layout::from_size_align(1000, 16).unwrap();
            let mut r = a.alloc(l0);
            for i in 0..1000 {
                *r.add(i) = pattern(i);
            }
            let mut size = 1000;
            for new in [LARGE + 5, 3 << 20, 5 << 20, (5 << 20) + 1, 3 << 20, 2000, 999] {
                r = a.realloc(r, Layout::from_size_align(size, 16).unwrap(), new);
                assert!(!r.is_null());
                for i in size.min(new)..new {
                    *r.add(i) = pattern(i);
                }
                assert!((0..new).all(|i| *r.add(i) == pattern(i)), "realloc {size} -> {new} lost bytes");
                size = new;
            }
            a.dealloc(r, Layout::from_size_align(size, 16).unwrap());

            // The pool never keeps more than its bound.
            let blocks: Vec<_> = (0..12).map(|_| (a.alloc(big), big)).collect();
            for (p, l) in blocks {
                a.dealloc(p, l);
                assert!(imp::kept_bytes() <= KEPT_BYTES, "{} bytes kept", imp::kept_bytes());
            }
        }
    }
}
