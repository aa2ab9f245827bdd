//! Transparent huge pages for large, freshly allocated buffers.
//!
//! The candidate grid is ~100 MB of new memory on every run (Case 3: 1000 × 1440 cells),
//! first touched by the threads that fill it. With 4 kB pages that is ~25 000 page faults,
//! measured at a fifth of the whole run's CPU time (`perf record` of `redres plan
//! configs/case3.toml --no-figures`); with 2 MB pages it is ~50. Linux gives huge pages to
//! a region only when asked (`/sys/kernel/mm/transparent_hugepage/enabled` = `madvise`, as
//! on most distributions), so [`advise`] asks. Hand-written because no maintained crate
//! offers `madvise` on memory it did not map itself; measured in BENCHMARKS.md.
//!
//! The advice changes no byte of the buffer and nothing else about it: it is ignored where
//! huge pages are off or unsupported, and on other systems [`advise`] does nothing.

/// Buffers smaller than this are left alone (a few huge pages at most; not worth a call).
const MIN_BYTES: usize = 8 << 20;

/// Ask the kernel to back the whole pages of `buf` with huge pages when it first touches
/// them. Call it before writing to a new buffer (pages already touched keep 4 kB pages).
pub(crate) fn advise<T>(buf: &mut [T]) {
    let bytes = std::mem::size_of_val(buf);
    if bytes < MIN_BYTES {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let start = buf.as_mut_ptr() as usize;
        let first = start.next_multiple_of(PAGE);
        let len = (start + bytes).saturating_sub(first) / PAGE * PAGE;
        // SAFETY: [first, first + len) lies within `buf`, which this process owns; the
        // advice keeps its contents and validity (MADV_HUGEPAGE only sets how future faults
        // are served). A failure (e.g. EINVAL where THP is not built in) is harmless: the
        // pages stay 4 kB.
        unsafe {
            libc::madvise(first as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
        }
    }
}
