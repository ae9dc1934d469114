//! Test support shared by the Sinew crates: a global allocator that counts allocations per
//! thread (so the parallel test harness does not interfere), to prove code allocation-free,
//! and [`screw_bench`], an independent simulator of the screw-nut-cable bench whose logs test
//! identification on data Sinew's own models did not make.
//!
//! In a test binary:
//!
//! ```
//! #[global_allocator]
//! static GLOBAL: sinew_testing::CountingAllocator = sinew_testing::CountingAllocator;
//!
//! fn main() {
//!     let (count, v) = sinew_testing::allocations_during(|| vec![0u8; 8]);
//!     assert!(count >= 1 && v.len() == 8);
//!     let (none, sum) = sinew_testing::allocations_during(|| [1.0f64; 4].iter().sum::<f64>());
//!     assert_eq!((none, sum), (0, 4.0));
//! }
//! ```
#![deny(missing_docs)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting allocations and reallocations of the calling thread.
pub struct CountingAllocator;

// Safety: every call is forwarded unchanged to the system allocator; the counter is a
// thread-local Cell that never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made by this thread so far (needs [`CountingAllocator`] as the global
/// allocator).
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Runs `f` and returns how many allocations it made on this thread, with its result.
pub fn allocations_during<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = allocations();
    let result = f();
    (allocations() - before, result)
}

pub mod screw_bench;
