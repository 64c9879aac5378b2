//! `cargo bench -p clfcert-monitor --bench check`: the distribution of one `Monitor::check`
//! for the shipped 2-6-1 (the circle mission, built from its monitor image: the full
//! two-phase proof with the reach box) on a closed-loop trajectory, and the allocations made
//! by the checks (a counting allocator). Targets on x86-64: median < 1 µs, 99.9th percentile
//! < 5 µs, 0 allocations. `scripts/aarch64.sh` also runs it under qemu-aarch64 (for
//! information: emulated time says little about a real board).
use clfcert_monitor::{Measurement, Monitor, Verdict};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static A: Counting = Counting;

fn main() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (data, repo) = (here.join("tests/data"), here.join("../.."));
    let base = Monitor::load_image(
        &data.join("circle.image.json"),
        &data.join("circle.cert.json"),
        &repo.join("certificates/paper_car_2x6.json"),
        Some(&repo.join("paths/circle.toml")),
        None,
        None,
    )
    .unwrap();
    let n = std::env::var("CLFCERT_BENCH_CALLS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200_000);
    // A good controller (every command accepted), then a hard-left source (most vetoed: the
    // fallback's candidates are proved in cost order until one holds).
    let good = |x: [f64; 2]| (0.0748 - 0.8 * x[0] - 1.2 * x[1]).clamp(-0.78, 0.78);
    let hard_left = |_: [f64; 2]| 0.78;
    for (name, source) in [
        ("proportional controller", &good as &dyn Fn([f64; 2]) -> f64),
        ("hard-left source", &hard_left),
    ] {
        let mut m = base.clone();
        m.reset();
        run(&mut m, name, source, n);
    }
}

/// A closed loop: Frenet model, 10 ms steps, `source` proposing; prints the distribution of
/// the check's time per verdict and the allocations.
fn run(m: &mut Monitor, name: &str, source: &dyn Fn([f64; 2]) -> f64, n: usize) {
    let (v, len, k) = (0.5, 0.3, 0.25);
    let mut x = [-0.1f64, 0.2f64];
    let mut times: [Vec<f64>; 3] = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    let before = ALLOCS.load(Ordering::Relaxed);
    for i in 0..n {
        let t = i as f64 * 0.01;
        let meas = Measurement::new(x[0], x[1], v, k, t);
        let u = source(x);
        let t0 = Instant::now();
        let d = m.check(&meas, u);
        times[d.verdict as usize].push(t0.elapsed().as_nanos() as f64);
        if d.verdict == Verdict::Emergency {
            m.reset();
        }
        for _ in 0..10 {
            let h = 1e-3;
            let dd = v * x[1].sin();
            let dt = v * (d.steer.tan() / len - k * x[1].cos() / (1.0 - x[0] * k));
            x = [x[0] + h * dd, x[1] + h * dt];
        }
        // Restart from a fresh state now and then, so the proof sees varied states.
        if i % 2000 == 1999 {
            x = [
                0.15 * ((i / 2000) as f64).sin(),
                0.2 * ((i / 2000) as f64).cos(),
            ];
            m.reset();
        }
    }
    let allocs = ALLOCS.load(Ordering::Relaxed) - before; // `times` was allocated before
    let mut all: Vec<f64> = times.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let q = |v: &[f64], p: f64| v[((v.len() as f64 - 1.0) * p) as usize] / 1e3;
    println!(
        "monitor check (2-6-1, {name}, {n} calls): median {:.3} µs, p90 {:.3}, p99 {:.3}, p99.9 {:.3}, max {:.3} µs; allocations {allocs}",
        q(&all, 0.5),
        q(&all, 0.9),
        q(&all, 0.99),
        q(&all, 0.999),
        q(&all, 1.0)
    );
    for (i, verdict) in ["accept", "veto", "emergency"].iter().enumerate() {
        let mut v = times[i].clone();
        if v.is_empty() {
            continue;
        }
        v.sort_by(f64::total_cmp);
        println!(
            "  {verdict}: {} calls, median {:.3} µs, p99 {:.3}, p99.9 {:.3}",
            v.len(),
            q(&v, 0.5),
            q(&v, 0.99),
            q(&v, 0.999)
        );
    }
}
