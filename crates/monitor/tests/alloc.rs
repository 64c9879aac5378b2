//! `Monitor::check` allocates nothing: a counting global allocator over accepted, vetoed
//! and emergency decisions (this test binary's allocator counts every allocation).
mod common;

use clfcert_monitor::{Measurement, Verdict};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static A: Counting = Counting;

#[test]
fn check_never_allocates() {
    let mut m = common::from_image();
    let mut seen = [0usize; 3];
    let mut decisions = [None; 64];
    // Warm up once (nothing is lazily allocated, but make the point explicit).
    let _ = m.check(&Measurement::new(0.0, 0.0, 0.5, 0.25, -1.0), 0.0);
    m.reset();
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut x = [0.0f64, 0.1f64];
    for k in 0..400usize {
        // A NaN measurement now and then (emergencies).
        let theta = if k % 97 == 96 { f64::NAN } else { x[1] };
        let meas = Measurement::new(x[0], theta, 0.5, 0.25, k as f64 * 0.01);
        // Hard left always (accepts, then vetoes), a NaN proposal now and then (a veto).
        let u = if k % 89 == 88 { f64::NAN } else { 0.785 };
        let d = m.check(&meas, u);
        seen[d.verdict as usize] += 1;
        decisions[k % 64] = Some(d);
        if d.verdict == Verdict::Emergency {
            m.reset(); // an Emergency latches
        }
        for _ in 0..100 {
            let h = 1e-4;
            let dd = 0.5 * x[1].sin();
            let dt = 0.5 * (d.steer.tan() / 0.3 - 0.25 * x[1].cos() / (1.0 - x[0] * 0.25));
            x = [x[0] + h * dd, x[1] + h * dt];
        }
    }
    let allocs = ALLOCS.load(Ordering::SeqCst) - before;
    assert_eq!(allocs, 0, "check allocated {allocs} times");
    assert!(
        seen.iter().all(|&n| n > 0),
        "all three verdicts exercised: {seen:?}"
    );
    assert!(
        decisions
            .iter()
            .flatten()
            .any(|d| d.verdict == Verdict::Veto)
    );
}
