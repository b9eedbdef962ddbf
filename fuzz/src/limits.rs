//! The resource contract of `tetvr::io::inputs`, enforced: a counting global allocator that refuses
//! (returns null for) any allocation past the input's heap limit, so an input that would allocate
//! gigabytes aborts at once with the size it asked for, and `check`, which runs one input and asserts
//! the peak heap, the time and the error's form. Shared by the fuzz targets and the corpus replay
//! (`tests/fuzz_corpus.rs` includes this file).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use std::time::{Duration, Instant};
use tetvr::io::inputs::{heap_limit, read_input, TIME_CONSTANT, TIME_PER_BYTE};

pub struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// Allocations past this many live bytes fail (usize::MAX: no limit, between inputs).
static LIMIT: AtomicUsize = AtomicUsize::new(usize::MAX);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let now = CURRENT.fetch_add(layout.size(), Relaxed) + layout.size();
        if now > LIMIT.load(Relaxed) {
            CURRENT.fetch_sub(layout.size(), Relaxed);
            return std::ptr::null_mut();
        }
        PEAK.fetch_max(now, Relaxed);
        let p = unsafe { System.alloc(layout) };
        if p.is_null() {
            CURRENT.fetch_sub(layout.size(), Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let grow = new_size.saturating_sub(layout.size());
        let now = CURRENT.fetch_add(grow, Relaxed) + grow;
        if now > LIMIT.load(Relaxed) {
            CURRENT.fetch_sub(grow, Relaxed);
            return std::ptr::null_mut();
        }
        PEAK.fetch_max(now, Relaxed);
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if p.is_null() {
            CURRENT.fetch_sub(grow, Relaxed);
        } else {
            CURRENT.fetch_sub(layout.size().saturating_sub(new_size), Relaxed);
        }
        p
    }
}

/// What one input did.
pub struct Outcome {
    pub error: Option<String>,
    pub peak_bytes: usize,
    pub elapsed: Duration,
}

/// Read `data` as `kind` under its heap limit; assert the contract: within the time (times
/// `time_slack`: sanitizers and slow machines), and an error, if any, on one line naming the input.
pub fn check(kind: &str, data: &[u8], time_slack: u32) -> Outcome {
    let base = CURRENT.load(Relaxed);
    PEAK.store(base, Relaxed);
    LIMIT.store(base.saturating_add(heap_limit(kind, data.len())), Relaxed);
    let start = Instant::now();
    let result = read_input(kind, data);
    let elapsed = start.elapsed();
    LIMIT.store(usize::MAX, Relaxed);
    let peak_bytes = PEAK.load(Relaxed).saturating_sub(base);
    let allowed = (TIME_CONSTANT + TIME_PER_BYTE * data.len() as u32) * time_slack;
    assert!(elapsed <= allowed, "{kind}: {} bytes took {elapsed:?}, the contract allows {allowed:?}", data.len());
    let error = result.err().map(|e| e.to_string());
    if let Some(message) = &error {
        assert!(!message.is_empty() && !message.contains('\n'), "{kind}: the error is not one line: {message:?}");
        assert!(message.contains("input") || message.contains("no-such-folder"), "{kind}: the error does not name the file: {message}");
    }
    Outcome { error, peak_bytes, elapsed }
}
