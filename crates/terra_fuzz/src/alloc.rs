//! A counting global allocator: peak bytes live during one parse.
//!
//! A binary that wants allocation checks installs it:
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: terra_fuzz::alloc::CountingAlloc = terra_fuzz::alloc::CountingAlloc;
//! ```
//!
//! Counters are process-wide (the parse runs on its own thread), so the
//! runner measures one parse at a time; other threads of the harness only
//! wait meanwhile. Without the allocator installed, [`installed`] is
//! `false` and the runner skips the allocation check.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static SEEN: AtomicBool = AtomicBool::new(false);

/// The system allocator with live and peak byte counters.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAlloc;

fn add(size: usize) {
    let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
    PEAK.fetch_max(live, Ordering::Relaxed);
    if !SEEN.load(Ordering::Relaxed) {
        SEEN.store(true, Ordering::Relaxed);
    }
}

// SAFETY (the one unsafe block of the crate, allowed here only): every
// method forwards to `System` with the caller's pointer and layout
// unchanged, so `System`'s guarantees are ours; the counters are plain
// atomics (no allocation, no locks, no unwinding inside the allocator).
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            add(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            add(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from this allocator (i.e. `System`) with `layout`.
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded unchanged; the caller upholds `realloc`'s contract.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            add(new_size);
        }
        p
    }
}

/// Whether [`CountingAlloc`] is this process's global allocator (it has
/// counted an allocation).
pub fn installed() -> bool {
    // Allocate once so a fresh process has counted something.
    drop(std::hint::black_box(vec![0u8; 16]));
    SEEN.load(Ordering::Relaxed)
}

/// Start measuring: returns the bytes live now, and resets the peak to it.
pub fn start() -> usize {
    let live = LIVE.load(Ordering::Relaxed);
    PEAK.store(live, Ordering::Relaxed);
    live
}

/// Peak bytes live since [`start`] returned `baseline`, above it.
pub fn peak_since(baseline: usize) -> usize {
    PEAK.load(Ordering::Relaxed).saturating_sub(baseline)
}
