//! A counting global allocator for the `*_no_alloc` tests. Each test binary installs it:
//! `#[global_allocator] static GLOBAL: alloc_support::Counting = alloc_support::Counting;`.
#![allow(unsafe_code)] // a counting GlobalAlloc needs `unsafe impl`
#![allow(dead_code)]

use resodrive::core::TraceSink;
use resodrive::sim::engine::Engine;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Forwards to the system allocator and counts allocations (and reallocations) while
/// counting is on.
pub struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made while `f` runs.
pub fn count_in(f: impl FnOnce()) -> u64 {
    ALLOCATIONS.store(0, Ordering::Relaxed);
    COUNTING.store(true, Ordering::Relaxed);
    f();
    COUNTING.store(false, Ordering::Relaxed);
    ALLOCATIONS.load(Ordering::Relaxed)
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
