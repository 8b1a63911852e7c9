//! A counting global allocator: it counts the allocations (and reallocations) made on
//! the threads that switched counting on, and passes every call to the system
//! allocator. Per thread, because the test harness's own threads allocate while a test
//! runs; a test binary installs it with
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: feedtrack_testkit::alloc::CountingAllocator =
//!     feedtrack_testkit::alloc::CountingAllocator;
//! ```
//!
//! and reads [`allocations`] before and after the work it measures, or wraps the work
//! in [`counted`]. With [`abort_on_allocation`] the first counted allocation aborts the
//! process, so a debugger's backtrace shows where it came from.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static ABORT: AtomicBool = AtomicBool::new(false);

fn counting() -> bool {
    // `try_with`: the allocator also runs while a thread's locals are torn down.
    COUNTING.try_with(Cell::get).unwrap_or(false)
}

fn count() {
    if counting() {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        if ABORT.load(Ordering::Relaxed) {
            std::process::abort();
        }
    }
}

/// The system allocator, counting on the threads that asked ([`count_on_this_thread`]).
pub struct CountingAllocator;

// SAFETY: every call is passed unchanged to the system allocator; counting only touches
// a thread-local flag and atomics, which do not allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Counts this thread's allocations from now on (a `fn()`, so it can be a thread's
/// start-up hook).
pub fn count_on_this_thread() {
    COUNTING.with(|c| c.set(true));
}

/// Stops counting this thread's allocations.
pub fn stop_counting_on_this_thread() {
    COUNTING.with(|c| c.set(false));
}

/// Allocations counted so far, on every counting thread.
pub fn allocations() -> usize {
    ALLOCATIONS.load(Ordering::SeqCst)
}

/// Whether the first counted allocation aborts the process.
pub fn abort_on_allocation(abort: bool) {
    ABORT.store(abort, Ordering::SeqCst);
}

/// Runs `work` counting this thread's allocations, and returns its result with how many
/// it made.
pub fn counted<R>(work: impl FnOnce() -> R) -> (R, usize) {
    let before = allocations();
    count_on_this_thread();
    let result = work();
    stop_counting_on_this_thread();
    (result, allocations() - before)
}
