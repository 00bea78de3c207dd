//! Allocations counted per thread, to say that a tick, a publish or a control law allocates
//! nothing, measured rather than guessed: [`Counting`] forwards to the system allocator and
//! counts each allocation and reallocation the calling thread makes; [`allocations_in`] reads
//! the count around a closure. A test crate installs it as its global allocator:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: bridge_runtime::alloc_count::Counting = bridge_runtime::alloc_count::Counting;
//! ```
//!
//! Per thread, because the test harness's own threads and other tests running at the same time
//! allocate too, whenever they like.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting the calling thread's allocations and reallocations.
#[derive(Debug, Clone, Copy, Default)]
pub struct Counting;

thread_local! {
    static ALLOCATED: Cell<u64> = const { Cell::new(0) };
}

fn count_one() {
    // A thread being torn down has no count left to keep.
    let _ = ALLOCATED.try_with(|n| n.set(n.get() + 1));
}

/// What `f` returns, and the allocations this thread made while it ran (0 unless [`Counting`]
/// is the global allocator).
pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = ALLOCATED.with(Cell::get);
    let r = f();
    (r, ALLOCATED.with(Cell::get) - before)
}

// SAFETY: forwards every call to the system allocator with the caller's arguments; counting
// touches a thread-local cell only, which allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
