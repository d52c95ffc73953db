//! A counting global allocator for the hostile-input tests: it tracks the live
//! and peak bytes, and refuses (returns null, so the process aborts with
//! "memory allocation of N bytes failed") any single request above [`CAP`], so
//! a hostile header can never make a test machine allocate gigabytes.
//!
//! Include it by path in the test files that install it:
//!
//! ```ignore
//! #[path = "common/alloc.rs"]
//! mod alloc;
//! #[global_allocator]
//! static ALLOC: alloc::Counting = alloc::Counting;
//! ```
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// The largest single allocation allowed: 256 MiB.
pub const CAP: usize = 256 << 20;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static LARGEST: AtomicUsize = AtomicUsize::new(0);

/// The allocator.
pub struct Counting;

fn grew(size: usize) {
    let now = CURRENT.fetch_add(size, Relaxed) + size;
    PEAK.fetch_max(now, Relaxed);
    LARGEST.fetch_max(size, Relaxed);
}

// SAFETY: every call is forwarded to `System` unchanged; only counters are kept.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > CAP {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as is.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > CAP {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as is.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        CURRENT.fetch_sub(layout.size(), Relaxed);
        // SAFETY: forwarded as is.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > CAP {
            return std::ptr::null_mut();
        }
        // SAFETY: forwarded as is.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            CURRENT.fetch_sub(layout.size(), Relaxed);
            grew(new_size);
        }
        p
    }
}

/// What [`measure`] saw.
#[derive(Debug, Clone, Copy)]
pub struct Usage {
    /// Peak live bytes above those live at the start.
    pub peak: usize,
    /// The largest single request.
    pub largest: usize,
}

static MEASURING: Mutex<()> = Mutex::new(());

/// Runs `f` and reports its peak memory and largest allocation. Measurements
/// do not overlap (other threads of the test binary may still allocate, so the
/// figures are upper bounds).
pub fn measure<T>(f: impl FnOnce() -> T) -> (T, Usage) {
    let _one = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    let start = CURRENT.load(Relaxed);
    PEAK.store(start, Relaxed);
    LARGEST.store(0, Relaxed);
    let out = f();
    let usage = Usage {
        peak: PEAK.load(Relaxed).saturating_sub(start),
        largest: LARGEST.load(Relaxed),
    };
    (out, usage)
}
