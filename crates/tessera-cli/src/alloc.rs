//! The command line's memory allocator: the system allocator, with every large block marked
//! for transparent huge pages on Linux.
//!
//! A one-frame process (a thumbnail, a mesh check) writes all of its buffers for the first
//! time, and with 4 KiB pages the kernel's page faults become a large share of its time: on a
//! million-triangle binary PLY rendered at 640×480 the system time, mostly page faults, was
//! about 40 % of the CPU time. With
//! 2 MiB pages there are 512 times fewer of them. The kernel uses huge pages for a range only
//! where asked (`madvise`) when its policy is the common `madvise` setting, so the allocator
//! asks for blocks of at least [`LARGE`] bytes, the aligned 2 MiB stretches inside them.
//! Measured with `hyperfine -N` on that thumbnail (`scripts/thumbnails`' PLY, 2-core AMD EPYC
//! Zen 3), see docs/performance.md. The library sets no allocator: this is the front end's
//! choice, like the thread count.

use std::alloc::{GlobalAlloc, Layout, System};

/// The environment variable through which glibc's allocator takes its tunables, and the ones
/// this process sets:
/// - `glibc.malloc.hugetlb=1` makes malloc itself ask for transparent huge pages for the heap
///   it grows and the blocks it maps, which the hook below cannot reach (the many blocks under
///   [`LARGE`], and the heap they share);
/// - `glibc.malloc.mmap_threshold=33554432` (32 MiB, the most glibc takes) serves blocks
///   below it from that heap rather than from a mapping of their own, which would be faulted
///   in page by page and handed back to the kernel when freed; in the heap the memory a
///   freed block leaves is taken again by the next ones, already there (the million-triangle
///   PLY thumbnail: 15,600 page faults without it, 9,800 with it);
/// - `glibc.malloc.arena_max=1` keeps the worker threads' blocks in that one heap too: each
///   thread's own arena is a mapping the huge-page tunable does not reach (that thumbnail's
///   setup buffers were most of the 9,800; 1,300 with it), at the price of the threads
///   sharing the heap's lock, which the few large blocks of a frame do not feel.
const TUNABLES: &str = "GLIBC_TUNABLES";
const HUGE_HEAP: &str =
    "glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=33554432:glibc.malloc.arena_max=1";

/// Starts the process again with glibc's huge-page tunable set, when it is not set already
/// (glibc reads its tunables once, as the process starts, so they cannot be set from within).
/// On the 2CylinderEngine thumbnail (121 k triangles, 640 × 480) the kernel's page faults
/// were about 40 % of the process's CPU time and halved with it (docs/performance.md). Where
/// anything has set `GLIBC_TUNABLES`, or the program cannot be found again, nothing changes;
/// the second start costs about a millisecond. Other C libraries ignore the variable, so it
/// also ends the loop there.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn restart_with_huge_heap() {
    use std::os::unix::process::CommandExt;
    if std::env::var_os(TUNABLES).is_some() {
        return;
    }
    let Ok(exe) = std::env::current_exe() else {
        return;
    };
    let mut args = std::env::args_os();
    let Some(arg0) = args.next() else {
        return;
    };
    // `exec` returns only if it failed; then this process simply goes on.
    let _ = std::process::Command::new(exe)
        .arg0(arg0)
        .args(args)
        .env(TUNABLES, HUGE_HEAP)
        .exec();
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn restart_with_huge_heap() {}

/// Blocks from this size up are advised (the mesh's arrays, vertex and triangle buffers,
/// frames); smaller ones are left as the system allocator gives them.
pub const LARGE: usize = 4 << 20;
const HUGE_PAGE: usize = 2 << 20;

pub struct HugePages;

/// The whole 2 MiB pages inside [p, p + len), as [start, end), if there are any.
fn aligned_part(p: usize, len: usize) -> Option<(usize, usize)> {
    let start = p.checked_next_multiple_of(HUGE_PAGE)?;
    let end = p.checked_add(len)? / HUGE_PAGE * HUGE_PAGE;
    (end > start).then_some((start, end))
}

/// Asks for huge pages on the 2 MiB-aligned part of [p, p + len). A kernel without them
/// refuses, which changes nothing, so the result is ignored.
#[cfg(target_os = "linux")]
fn advise(p: *mut u8, len: usize) {
    if let Some((start, end)) = aligned_part(p as usize, len) {
        // SAFETY: madvise only changes how the kernel backs pages of this process's own
        // mapping, which the allocator just handed out whole; it reads or writes no memory.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_: *mut u8, _: usize) {}

// SAFETY: every block comes from and goes back to `System` with the layout it was asked
// with; `advise` does not touch the block's contents.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() && layout.size() >= LARGE {
            advise(p, layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() && layout.size() >= LARGE {
            advise(p, layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(p, layout) }
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let q = unsafe { System.realloc(p, layout, new_size) };
        if !q.is_null() && new_size >= LARGE {
            advise(q, new_size);
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_whole_huge_pages_inside_the_block_are_advised() {
        const M: usize = HUGE_PAGE;
        assert_eq!(aligned_part(3 * M, 2 * M), Some((3 * M, 5 * M)));
        assert_eq!(aligned_part(3 * M + 16, 4 * M), Some((4 * M, 7 * M)));
        assert_eq!(aligned_part(3 * M + 16, M), None);
        assert_eq!(aligned_part(3 * M + 16, 2 * M - 16), Some((4 * M, 5 * M)));
        assert_eq!(aligned_part(usize::MAX - 10, 5 * M), None);
    }

    #[test]
    fn large_blocks_are_usable_and_kept() {
        // A block past the threshold, grown by reallocation and zeroed: its contents survive.
        let mut v: Vec<u32> = Vec::with_capacity(LARGE / 4 + 1);
        v.extend(0..(LARGE / 4 + 1) as u32);
        v.extend(0..(LARGE / 2) as u32);
        assert_eq!(v[LARGE / 4], (LARGE / 4) as u32);
        assert_eq!(v[v.len() - 1], (LARGE / 2 - 1) as u32);
        let z = vec![0u64; LARGE];
        assert!(z.iter().all(|&x| x == 0));
    }
}
