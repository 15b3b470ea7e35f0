//! Giving freed heap back to the operating system.
//!
//! A simulated traverse holds every 26.7 Hz stream until the simulation
//! returns (about half a kB per sample, 0.5 GB over 1 km); the run drops
//! them once the learner's events are built. glibc's allocator keeps such
//! freed memory mapped when live allocations sit above it in the heap, so
//! without a trim the resident set of a long run would carry the
//! simulation's streams to its end.

/// Returns the free pages of every malloc arena to the kernel
/// (`malloc_trim(0)`, glibc 2.8+: free pages anywhere in the heap, not only
/// at its top). Does nothing with other allocators or C libraries.
pub(crate) fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `malloc_trim` takes a padding size and only returns pages
        // the allocator holds as free; it touches no memory Rust owns.
        #[allow(unsafe_code)]
        unsafe {
            libc::malloc_trim(0);
        }
    }
}
