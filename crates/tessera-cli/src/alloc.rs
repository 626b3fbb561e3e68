//! The command line's memory allocator: the system allocator, with transparent huge pages
//! on Linux where they come quickly.
//!
//! A one-frame process (a thumbnail, a mesh check) writes all of its buffers for the first
//! time, and with 4 KiB pages the kernel's page faults become a large share of its time: on a
//! million-triangle binary PLY rendered at 640×480 the system time, mostly page faults, was
//! about 40 % of the CPU time. With 2 MiB pages there are 512 times fewer of them. The kernel
//! uses huge pages for a range only where asked (`madvise`) when its policy is the common
//! `madvise` setting, so they are asked for: by glibc's own tunable for its heap, and by this
//! allocator for the whole 2 MiB stretches of each block of at least [`LARGE`] bytes.
//!
//! Huge pages are not always ready. A virtual machine that hands its guest's free memory
//! back to the host (free page reporting, a few seconds after the memory is freed) finds
//! such a page anew, small page by small page, when it is next used. On a 2-core AMD EPYC
//! Zen 5 under KVM a ready huge page took 0.04–0.2 ms to fault in, 512 small pages about
//! 1 ms, and a huge page that was not ready 5–8 ms: 90 MiB took 3.5 ms as ready huge pages,
//! 40–50 ms as small pages and 250–330 ms as huge pages right after another process had
//! freed its memory. So the process takes huge pages one at a time and times them against
//! small pages: a probe of a few decides the heap's as it starts, and a block's are taken
//! only while they have paid, so that a machine without ready huge pages loses about one
//! page's time. The library sets no allocator: this is the front end's choice, like the
//! thread count.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicI64, AtomicUsize, Ordering::Relaxed};
use std::time::Instant;

/// The environment variable through which glibc's allocator takes its tunables, and the ones
/// this process sets:
/// - `glibc.malloc.hugetlb=1` (only where huge pages came quickly as the process started)
///   makes malloc itself ask for transparent huge pages for the heap it grows, which the
///   hook below cannot reach (the many blocks under [`LARGE`], and the heap they share), and
///   `glibc.malloc.top_pad=67108864` grows that heap in stretches of 64 MiB, few enough that
///   the huge page glibc itself may fault in on each is a small risk once huge pages have
///   stopped paying;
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
const HEAP: &str = "glibc.malloc.mmap_threshold=33554432:glibc.malloc.arena_max=1";
const HUGE_HEAP: &str = "glibc.malloc.hugetlb=1:glibc.malloc.top_pad=67108864:\
    glibc.malloc.mmap_threshold=33554432:glibc.malloc.arena_max=1";

/// Starts the process again with glibc's tunables set, when they are not set already (glibc
/// reads them once, as the process starts, so they cannot be set from within): the heap's
/// huge pages only when [`huge_pages_ready`], and without them no block's either. On the
/// 2CylinderEngine thumbnail (121 k triangles, 640 × 480) the kernel's page faults were about
/// 40 % of the process's CPU time and halved with the huge heap (docs/performance.md). Where
/// anything else has set `GLIBC_TUNABLES`, or the program cannot be found again, nothing
/// changes; the second start costs about a millisecond. Other C libraries ignore the
/// variable, so it also ends the loop there.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn restart_with_huge_heap() {
    use std::os::unix::process::CommandExt;
    if let Some(set) = std::env::var_os(TUNABLES) {
        if set == HEAP {
            CREDIT_US.store(-1, Relaxed);
        } else if set == HUGE_HEAP {
            // SAFETY: sbrk(0) only reads where the heap ends.
            HEAP_SMALL_FROM.store(unsafe { libc::sbrk(0) } as usize, Relaxed);
        }
        return;
    }
    let Ok(exe) = std::env::current_exe() else {
        return;
    };
    let mut args = std::env::args_os();
    let Some(arg0) = args.next() else {
        return;
    };
    let tunables = if huge_pages_ready() { HUGE_HEAP } else { HEAP };
    // `exec` returns only if it failed; then this process simply goes on.
    let _ = std::process::Command::new(exe)
        .arg0(arg0)
        .args(args)
        .env(TUNABLES, tunables)
        .exec();
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn restart_with_huge_heap() {}

/// Huge pages faulted in by [`huge_pages_ready`]: 8 MiB, a few of what a frame takes.
const PROBE_PAGES: usize = 4;

/// Whether huge pages come quickly: [`PROBE_PAGES`] of them faulted in, one at a time, each
/// timed, with half the slack a process has, so that one page that was not ready says no
/// (a kernel that refuses the calls says yes, and nothing changes). The pages go back to the
/// kernel as the process starts again, ready for it. Where they are ready the probe adds
/// about 0.4 ms to a process (`tessera check` of an empty file, 40 runs: 3.9 → 4.3 ms).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn huge_pages_ready() -> bool {
    let len = (PROBE_PAGES + 1) * HUGE_PAGE;
    // SAFETY: a private anonymous mapping of this process's own, unmapped again below;
    // nothing reads or writes it but the kernel's populating of it.
    unsafe {
        let m = libc::mmap(
            std::ptr::null_mut(),
            len,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        if m == libc::MAP_FAILED {
            return true;
        }
        let start = (m as usize).next_multiple_of(HUGE_PAGE);
        let ready = fault_in_huge(start, start + PROBE_PAGES * HUGE_PAGE, SLACK_US / 2);
        libc::munmap(m, len);
        ready
    }
}

/// Blocks from this size up get huge pages of their own (the mesh's arrays, vertex and
/// triangle buffers, frames); smaller ones are left as the heap gives them.
pub const LARGE: usize = 4 << 20;
const HUGE_PAGE: usize = 2 << 20;

pub struct HugePages;

/// The whole 2 MiB pages inside [p, p + len), as [start, end), if there are any.
fn aligned_part(p: usize, len: usize) -> Option<(usize, usize)> {
    let start = p.checked_next_multiple_of(HUGE_PAGE)?;
    let end = p.checked_add(len)? / HUGE_PAGE * HUGE_PAGE;
    (end > start).then_some((start, end))
}

/// What faulting in 2 MiB as 512 small pages costs, about (2-core AMD EPYC Zen 5 under KVM:
/// 90 MiB in 40–50 ms).
const SMALL_PAGES_US: i64 = 1000;

/// A huge page faulted in faster than this was there already (the heap's memory taken
/// again): it saved nothing against small pages, which would have been there too. Clearing
/// a new 2 MiB page alone takes longer.
const ALREADY_THERE_US: i64 = 20;

/// How much slower than small pages a process's huge pages may have been, in all, before the
/// rest of it goes to small pages: less than one huge page that was not ready, so that the
/// first such page ends them, unless those before it had saved more than it cost.
const SLACK_US: i64 = 3000;

/// The time huge pages have saved against small pages so far, plus [`SLACK_US`], in µs;
/// below zero the process asks for no more of them.
static CREDIT_US: AtomicI64 = AtomicI64::new(SLACK_US);

/// Faults in [start, end) (whole huge pages) as huge pages, one at a time, each timed against
/// small pages, while the credit stays at or above `floor`; when it falls below, the rest of
/// the range goes to small pages and false is returned. A kernel without these calls refuses
/// them, which leaves the pages to be faulted in as they are used.
#[cfg(target_os = "linux")]
fn fault_in_huge(start: usize, end: usize, floor: i64) -> bool {
    let at = |s: usize| s as *mut libc::c_void;
    // SAFETY: madvise changes only how the kernel backs pages of this process's own mapping
    // (a block the allocator handed out whole, or the probe's); populating faults pages in
    // as writing would, without changing what they hold.
    unsafe {
        if libc::madvise(at(start), end - start, libc::MADV_HUGEPAGE) != 0 {
            return true;
        }
        let mut s = start;
        while s < end {
            let t0 = Instant::now();
            if libc::madvise(at(s), HUGE_PAGE, libc::MADV_POPULATE_WRITE) != 0 {
                return true; // before Linux 5.14: the pages stay advised, faulted in as used
            }
            s += HUGE_PAGE;
            let took = t0.elapsed().as_micros().min(1 << 40) as i64;
            if took < ALREADY_THERE_US {
                continue;
            }
            let saved = SMALL_PAGES_US - took;
            if CREDIT_US.fetch_add(saved, Relaxed) + saved < floor {
                if s < end {
                    libc::madvise(at(s), end - s, libc::MADV_NOHUGEPAGE);
                }
                return false;
            }
        }
    }
    true
}

#[cfg(not(target_os = "linux"))]
fn fault_in_huge(_: usize, _: usize, _: i64) -> bool {
    true
}

/// The heap from here up has not yet been told to take small pages; zero where the heap was
/// not started with glibc's huge pages (and so needs no telling).
static HEAP_SMALL_FROM: AtomicUsize = AtomicUsize::new(0);

/// Once huge pages have stopped paying, in a heap started with them: the heap grown since the
/// last call is told to take small pages (glibc asks for huge ones on each stretch it grows
/// by, and may have faulted one in itself before this sees it).
#[cfg(target_os = "linux")]
fn heap_to_small_pages() {
    // SAFETY: sbrk(0) only reads where the heap ends.
    let top = unsafe { libc::sbrk(0) } as usize;
    let from = HEAP_SMALL_FROM.load(Relaxed);
    if top > from
        && HEAP_SMALL_FROM
            .compare_exchange(from, top, Relaxed, Relaxed)
            .is_ok()
    {
        let from = from / 4096 * 4096;
        // SAFETY: only how the kernel backs the heap's pages from now on changes.
        unsafe {
            libc::madvise(from as *mut libc::c_void, top - from, libc::MADV_NOHUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn heap_to_small_pages() {}

/// For a block just handed out: while huge pages pay, a large block's own; once they do not,
/// small pages for the heap too.
fn advise(p: *mut u8, len: usize) {
    if p.is_null() {
    } else if CREDIT_US.load(Relaxed) < 0 {
        if HEAP_SMALL_FROM.load(Relaxed) != 0 {
            heap_to_small_pages();
        }
    } else if len >= LARGE {
        if let Some((start, end)) = aligned_part(p as usize, len) {
            fault_in_huge(start, end, 0);
        }
    }
}

// SAFETY: every block comes from and goes back to `System` with the layout it was asked
// with; `advise` does not change the block's contents.
unsafe impl GlobalAlloc for HugePages {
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

    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(p, layout) }
    }

    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, passed on.
        let q = unsafe { System.realloc(p, layout, new_size) };
        advise(q, new_size);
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
