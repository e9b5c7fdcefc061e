//! A counting global allocator: counts every allocation made by a thread while it is marked as
//! being on the real-time path, so a run can prove that its loop never allocates.
//!
//! The `controller` binary installs [`CountingAllocator`]; the loop marks its cycles with
//! [`RtSection`]; the count goes into the report, and an integration test asserts it is zero.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static RT_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static ON_RT_PATH: Cell<bool> = const { Cell::new(false) };
}

/// The system allocator, counting allocations made on the real-time path.
pub struct CountingAllocator;

fn note() {
    // try_with: during thread teardown the flag may be gone; that is never the loop.
    if ON_RT_PATH.try_with(|f| f.get()).unwrap_or(false) {
        RT_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: delegates every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        System.realloc(ptr, layout, new_size)
    }
}

/// Marks the current thread as on the real-time path while alive.
pub struct RtSection(());

impl RtSection {
    /// Starts counting this thread's allocations.
    pub fn enter() -> Self {
        ON_RT_PATH.with(|f| f.set(true));
        Self(())
    }
}

impl Drop for RtSection {
    fn drop(&mut self) {
        ON_RT_PATH.with(|f| f.set(false));
    }
}

/// Allocations counted on the real-time path so far (only meaningful where
/// [`CountingAllocator`] is the global allocator).
pub fn rt_allocations() -> u64 {
    RT_ALLOCATIONS.load(Ordering::Relaxed)
}
