//! A counting global allocator: the bytes live now and the peak since the last reset, counted
//! for one thread only (the one running the inputs, [`track_this_thread`]), so that another
//! thread freeing or allocating — the test harness, a watchdog — cannot move the figures.
//! The binary and the tests install it with `#[global_allocator]`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicI64, AtomicUsize, Ordering};

static LIVE: AtomicI64 = AtomicI64::new(0);
static PEAK: AtomicI64 = AtomicI64::new(0);
static TRACKED: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Const-initialised and without a destructor: reading its address never allocates,
    // so it is safe inside the allocator.
    static MARK: u8 = const { 0 };
}

fn me() -> usize {
    MARK.with(|m| m as *const u8 as usize)
}

fn tracked() -> bool {
    me() == TRACKED.load(Ordering::Relaxed)
}

/// Counts the allocations of the calling thread from now on (and no other thread's).
pub fn track_this_thread() {
    TRACKED.store(me(), Ordering::Relaxed);
}

/// The system allocator, counted.
pub struct Counting;

// SAFETY: every call is forwarded to `System` unchanged; the counters only observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's layout.
        let p = unsafe { System.alloc(l) };
        if !p.is_null() && tracked() {
            grow(l.size() as i64);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        if tracked() {
            LIVE.fetch_sub(l.size() as i64, Ordering::Relaxed);
        }
        // SAFETY: `p` came from `alloc`/`realloc` with this layout.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        // SAFETY: forwarded unchanged.
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() && tracked() {
            LIVE.fetch_sub(l.size() as i64, Ordering::Relaxed);
            grow(new as i64);
        }
        q
    }
}

fn grow(n: i64) {
    let now = LIVE.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

/// Starts a measurement: the peak becomes the bytes live now.
pub fn reset_peak() -> i64 {
    let now = LIVE.load(Ordering::Relaxed);
    PEAK.store(now, Ordering::Relaxed);
    now
}

/// The peak live bytes since [`reset_peak`].
pub fn peak() -> i64 {
    PEAK.load(Ordering::Relaxed)
}
