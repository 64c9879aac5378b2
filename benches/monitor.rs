//! `cargo bench --bench monitor`: the distribution of one `Monitor::check` for the shipped
//! 2-6-1 (mission certificate of the circle; full two-phase proof with the reach box) on a
//! closed-loop trajectory, and the allocations made by the checks (a counting allocator).
//! Targets: median < 1 µs, 99.9th percentile < 5 µs, 0 allocations.
use clfcert::conditions::Setup;
use clfcert::mission;
use clfcert::mission::Options;
use clfcert::monitor::{Config, Measurement, Monitor, Verdict};
use clfcert_input::path::files::load;
use clfcert_input::vehicle::load_vehicle;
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
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let model =
        clfcert_input::model::load_model(&root.join("certificates/paper_car_2x6.json")).unwrap();
    let params = load_vehicle(&root.join("certificates/paper_car.toml")).unwrap();
    let setup = Setup::new(model.network.clone(), params.clone(), model.controller);
    let base = mission::base(&setup);
    let l = load(&root.join("paths/circle.toml")).unwrap();
    let c = mission::check(&setup, &base, &l.path, l.car, &Options::default());
    let cert = c
        .certificate(&model, &setup, &base)
        .expect("certified mission");
    let base = Monitor::new(&cert, &model, &params, Some(&l.path), Config::default()).unwrap();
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
        run(&mut m, name, source);
    }
}

/// A closed loop: Frenet model, 10 ms steps, `source` proposing; prints the distribution of
/// the check's time per verdict and the allocations.
fn run(m: &mut Monitor, name: &str, source: &dyn Fn([f64; 2]) -> f64) {
    let (v, len, k) = (0.5, 0.3, 0.25);
    let mut x = [-0.1f64, 0.2f64];
    let n = 200_000;
    let mut times: [Vec<f64>; 3] = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    let before = ALLOCS.load(Ordering::Relaxed);
    for i in 0..n {
        let t = i as f64 * 0.01;
        let meas = Measurement {
            d: x[0],
            theta: x[1],
            speed: v,
            kappa: k,
            t,
            err_d: 0.0,
            err_theta: 0.0,
        };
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
