//! The global allocator of both daemons (controller and plant): it proves that a real-time
//! loop never calls into the system heap, and serves the small allocations iceoryx2 0.10 makes
//! per published sample from a preallocated, lock-free pool.
//!
//! iceoryx2 0.10 allocates one `Rc` of chunk state each time a sample is loaned
//! (`Publisher::loan_uninit` → `ChunkMutSharedState::new`), i.e. on every `send_copy`. Those
//! blocks are freed again by `send`, on the same thread. While a thread is marked with
//! [`RtSection`], every allocation of at most [`POOL_BLOCK_BYTES`] bytes is taken from a static
//! pool of [`POOL_BLOCKS`] blocks (an atomic bitmap, no lock, no syscall, memory locked with
//! the rest of the process); anything else falls through to the system allocator and is
//! counted as a heap allocation on the real-time path. The reports carry both counts, and
//! integration tests assert that the heap count is zero (controller and plant alike).
//!
//! Besides the process-wide counters, each thread keeps its own ([`thread_rt_alloc_stats`]), so
//! a test that runs several real-time sections on parallel threads (the `Hardware` conformance
//! suite) sees only its own thread's allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, UnsafeCell};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Blocks in the real-time pool.
pub const POOL_BLOCKS: usize = 512;
/// Bytes per block (alignment up to 64 is served).
pub const POOL_BLOCK_BYTES: usize = 256;
const POOL_ALIGN: usize = 64;
const WORDS: usize = POOL_BLOCKS / 64;

#[repr(C, align(64))]
struct Pool(UnsafeCell<[[u8; POOL_BLOCK_BYTES]; POOL_BLOCKS]>);
// SAFETY: each block is handed to at most one owner at a time, arbitrated by `USED`.
unsafe impl Sync for Pool {}

static POOL: Pool = Pool(UnsafeCell::new([[0; POOL_BLOCK_BYTES]; POOL_BLOCKS]));
static USED: [AtomicU64; WORDS] = [const { AtomicU64::new(0) }; WORDS];

static HEAP_ON_RT_PATH: AtomicU64 = AtomicU64::new(0);
static POOL_ON_RT_PATH: AtomicU64 = AtomicU64::new(0);
static POOL_IN_USE: AtomicU64 = AtomicU64::new(0);
static POOL_HIGH_WATER: AtomicU64 = AtomicU64::new(0);
static ABORT_ON_RT_HEAP: AtomicBool = AtomicBool::new(false);
static INSTALLED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static ON_RT_PATH: Cell<bool> = const { Cell::new(false) };
    static THREAD_HEAP: Cell<u64> = const { Cell::new(0) };
    static THREAD_POOL: Cell<u64> = const { Cell::new(0) };
}

fn count_thread(counter: &'static std::thread::LocalKey<Cell<u64>>) {
    // try_with: during thread teardown the counter may be gone; that is never the loop.
    let _ = counter.try_with(|n| n.set(n.get() + 1));
}

fn on_rt_path() -> bool {
    // try_with: during thread teardown the flag may be gone; that is never the loop.
    ON_RT_PATH.try_with(|f| f.get()).unwrap_or(false)
}

fn pool_base() -> *mut u8 {
    POOL.0.get().cast::<u8>()
}

fn in_pool(ptr: *mut u8) -> bool {
    let base = pool_base() as usize;
    let p = ptr as usize;
    p >= base && p < base + POOL_BLOCKS * POOL_BLOCK_BYTES
}

fn pool_alloc(layout: Layout) -> Option<*mut u8> {
    if layout.size() > POOL_BLOCK_BYTES || layout.align() > POOL_ALIGN {
        return None;
    }
    for (w, word) in USED.iter().enumerate() {
        let mut current = word.load(Ordering::Relaxed);
        while current != u64::MAX {
            let bit = (!current).trailing_zeros() as usize;
            match word.compare_exchange_weak(
                current,
                current | (1 << bit),
                Ordering::Acquire,
                Ordering::Relaxed,
            ) {
                Ok(_) => {
                    let in_use = POOL_IN_USE.fetch_add(1, Ordering::Relaxed) + 1;
                    POOL_HIGH_WATER.fetch_max(in_use, Ordering::Relaxed);
                    let index = w * 64 + bit;
                    // SAFETY: index < POOL_BLOCKS, so the offset stays inside the static pool.
                    return Some(unsafe { pool_base().add(index * POOL_BLOCK_BYTES) });
                }
                Err(now) => current = now,
            }
        }
    }
    None
}

fn pool_free(ptr: *mut u8) {
    let index = (ptr as usize - pool_base() as usize) / POOL_BLOCK_BYTES;
    USED[index / 64].fetch_and(!(1u64 << (index % 64)), Ordering::Release);
    POOL_IN_USE.fetch_sub(1, Ordering::Relaxed);
}

fn note_heap() {
    HEAP_ON_RT_PATH.fetch_add(1, Ordering::Relaxed);
    count_thread(&THREAD_HEAP);
    if ABORT_ON_RT_HEAP.load(Ordering::Relaxed) {
        std::process::abort();
    }
}

/// The system allocator, with the real-time pool and counters described in the module docs.
pub struct CountingAllocator;

// SAFETY: pool blocks are exclusively owned between alloc and dealloc (atomic bitmap); every
// other request is forwarded to the system allocator unchanged.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if on_rt_path() {
            INSTALLED.store(true, Ordering::Relaxed);
            if let Some(p) = pool_alloc(layout) {
                POOL_ON_RT_PATH.fetch_add(1, Ordering::Relaxed);
                count_thread(&THREAD_POOL);
                return p;
            }
            note_heap();
        }
        System.alloc(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if in_pool(ptr) {
            pool_free(ptr);
        } else {
            System.dealloc(ptr, layout)
        }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = self.alloc(layout);
        if in_pool(p) {
            p.write_bytes(0, layout.size());
            p
        } else if p.is_null() {
            p
        } else {
            // `alloc` went to the system allocator; zero it ourselves to keep one path.
            p.write_bytes(0, layout.size());
            p
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if in_pool(ptr) {
            if new_size <= POOL_BLOCK_BYTES {
                return ptr;
            }
            let Ok(new_layout) = Layout::from_size_align(new_size, layout.align()) else {
                return core::ptr::null_mut();
            };
            let p = self.alloc(new_layout);
            if !p.is_null() {
                core::ptr::copy_nonoverlapping(ptr, p, layout.size());
                pool_free(ptr);
            }
            return p;
        }
        if on_rt_path() {
            INSTALLED.store(true, Ordering::Relaxed);
            note_heap();
        }
        System.realloc(ptr, layout, new_size)
    }
}

/// Marks the current thread as on the real-time path while alive.
pub struct RtSection(());

impl RtSection {
    /// Starts pooling and counting this thread's allocations.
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

/// Makes the first system-heap allocation on the real-time path abort the process, so a
/// debugger shows where it came from (`ARMLOOP_ABORT_ON_RT_ALLOC=1` for either daemon).
pub fn abort_on_rt_heap_allocation(enabled: bool) {
    ABORT_ON_RT_HEAP.store(enabled, Ordering::Relaxed);
}

/// Touches every pool page so that the loop never page-faults on it.
pub fn prefault_pool() {
    for i in 0..POOL_BLOCKS {
        // SAFETY: volatile read inside the static pool.
        unsafe {
            core::ptr::read_volatile(pool_base().add(i * POOL_BLOCK_BYTES));
        }
    }
}

/// Counters of the real-time path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RtAllocStats {
    /// Allocations that went to the system heap while on the real-time path (must be 0).
    pub heap: u64,
    /// Allocations served by the preallocated pool (iceoryx2's per-sample state).
    pub pool: u64,
    /// Most pool blocks in use at once.
    pub pool_high_water: u64,
}

/// The counters so far (meaningful only where [`CountingAllocator`] is the global allocator).
pub fn rt_alloc_stats() -> RtAllocStats {
    RtAllocStats {
        heap: HEAP_ON_RT_PATH.load(Ordering::Relaxed),
        pool: POOL_ON_RT_PATH.load(Ordering::Relaxed),
        pool_high_water: POOL_HIGH_WATER.load(Ordering::Relaxed),
    }
}

/// This thread's counters so far (`pool_high_water` is the process-wide one).
pub fn thread_rt_alloc_stats() -> RtAllocStats {
    RtAllocStats {
        heap: THREAD_HEAP.try_with(Cell::get).unwrap_or(0),
        pool: THREAD_POOL.try_with(Cell::get).unwrap_or(0),
        pool_high_water: POOL_HIGH_WATER.load(Ordering::Relaxed),
    }
}

/// True once [`CountingAllocator`] has served an allocation on a real-time path, i.e. it is
/// the process's global allocator and the counters mean something. A caller that needs to
/// know for sure allocates once inside an [`RtSection`] first ([`counting_is_active`]).
pub fn counting_allocator_seen() -> bool {
    INSTALLED.load(Ordering::Relaxed)
}

/// Allocates one small block inside an [`RtSection`] and tells whether the counters saw it:
/// false where [`CountingAllocator`] is not the global allocator (then every count is 0 and
/// proves nothing).
pub fn counting_is_active() -> bool {
    let before = thread_rt_alloc_stats();
    {
        let _rt = RtSection::enter();
        let probe = std::hint::black_box(Box::new(0u64));
        drop(probe);
    }
    let after = thread_rt_alloc_stats();
    after.heap + after.pool > before.heap + before.pool
}
