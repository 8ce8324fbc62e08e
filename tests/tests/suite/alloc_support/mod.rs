//! A counting global allocator for the `*_no_alloc` tests, installed once for the test
//! binary (`main.rs`). It counts the allocations of the calling thread only, so tests running
//! on other threads of the harness do not disturb a count (the servo step is single-threaded:
//! an allocation it made on another thread would not be seen).
#![allow(unsafe_code)] // a counting GlobalAlloc needs `unsafe impl`
#![allow(dead_code)]

use resodrive::core::TraceSink;
use resodrive::sim::engine::Engine;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Forwards to the system allocator and counts allocations (and reallocations) of a thread
/// while its counting is on.
pub struct Counting;

thread_local! {
    // `const` initializers without destructors: plain thread-local slots, so reading them
    // from inside the allocator allocates nothing itself.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
    }
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made by this thread while `f` runs.
pub fn count_in(f: impl FnOnce()) -> u64 {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    ALLOCATIONS.with(Cell::get)
}

/// Allocations made by `steps` servo steps of `engine` into `sink`.
pub fn count<S: TraceSink + ?Sized>(engine: &mut Engine, sink: &mut S, steps: u64) -> u64 {
    count_in(|| {
        for _ in 0..steps {
            engine.step(sink);
        }
    })
}

/// Panics unless the counter is installed and sees an allocation (so a zero count means
/// something).
pub fn assert_counting() {
    let n = count_in(|| {
        std::hint::black_box(vec![0u8; 64]);
    });
    assert!(n >= 1, "the counting allocator is not installed");
}
