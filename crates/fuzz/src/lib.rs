//! Fuzzing every clfcert input format on the stable toolchain (issue: reliability at scale).
//!
//! Each [`targets::Target`] feeds seeded mutations ([`mutate`]) of a seed corpus to the entry
//! point the CLI or the monitor process uses, and [`campaign`] checks, for every input:
//! - **no panic** (each input runs under `catch_unwind`; a panic is a finding, its input kept);
//! - **no hang**: a watchdog thread ends the process (exit 3, the input written next to the
//!   report) when one input takes longer than [`Limits::seconds`];
//! - **bounded allocation**: the peak bytes allocated while an input runs (a counting global
//!   allocator, [`alloc::Counting`]) stay within [`Limits::bytes`];
//! - **typed, located rejections**: a rejected file names itself and what is wrong (the CLI's
//!   `file: line N: key: …`); a monitor answer is JSON with its sequence number and, for a
//!   request it could not read, a non-empty `error`.
//!
//! `scripts/fuzz.sh` runs 10⁶ inputs per format and prints the counts; `cargo test` runs 10⁴
//! per format (`tests/smoke.rs`).

pub mod alloc;
pub mod mutate;
pub mod targets;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use targets::{Outcome, Target};

/// The bounds every input must keep.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// Wall time of one input.
    pub seconds: f64,
    /// Peak bytes allocated while one input runs.
    pub bytes: usize,
}

impl Default for Limits {
    /// 5 s and 256 MiB per input (a seed takes well under 10 ms and a few MiB).
    fn default() -> Self {
        Limits {
            seconds: 5.0,
            bytes: 256 << 20,
        }
    }
}

/// What a campaign found.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub name: &'static str,
    pub inputs: u64,
    pub accepted: u64,
    pub rejected: u64,
    /// Findings: (what, the input).
    pub panics: Vec<(String, Vec<u8>)>,
    pub unlocated: Vec<(String, Vec<u8>)>,
    pub over_memory: Vec<(usize, Vec<u8>)>,
    pub slowest: Duration,
    pub peak_bytes: usize,
    pub seconds: f64,
}

impl Report {
    pub fn clean(&self) -> bool {
        self.panics.is_empty() && self.unlocated.is_empty() && self.over_memory.is_empty()
    }
}

/// Kept findings per kind (the counts are complete).
const KEEP: usize = 20;

/// A watchdog for one campaign: the start of the current input (ns since `origin`, 0 idle).
struct Watchdog {
    started: Arc<AtomicU64>,
    origin: Instant,
    done: Arc<std::sync::atomic::AtomicBool>,
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Relaxed);
    }
}

impl Watchdog {
    fn start(name: &'static str, limit: f64, current: Arc<std::sync::Mutex<Vec<u8>>>) -> Watchdog {
        let started = Arc::new(AtomicU64::new(0));
        let origin = Instant::now();
        let s = started.clone();
        let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let stop = done.clone();
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(100));
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let t = s.load(Ordering::Relaxed);
                if t != 0 && origin.elapsed().as_nanos() as u64 - t > (limit * 1e9) as u64 {
                    let input = current.lock().map(|c| c.clone()).unwrap_or_default();
                    let file = format!("fuzz-hang-{name}.bin");
                    let _ = std::fs::write(&file, &input);
                    eprintln!("{name}: an input ran longer than {limit} s; it is in {file}");
                    std::process::exit(3);
                }
            }
        });
        Watchdog {
            started,
            origin,
            done,
        }
    }
    fn begin(&self) {
        let now = self.origin.elapsed().as_nanos() as u64;
        self.started.store(now.max(1), Ordering::Relaxed);
    }
    fn end(&self) {
        self.started.store(0, Ordering::Relaxed);
    }
}

/// Runs `count` mutated inputs of `t` from `seed`.
pub fn campaign(t: &mut Target, count: u64, seed: u64, limits: Limits) -> Report {
    let start = Instant::now();
    let mut rng = mutate::Rng::new(seed ^ fnv(t.name));
    let current = Arc::new(std::sync::Mutex::new(Vec::new()));
    let dog = Watchdog::start(t.name, limits.seconds, current.clone());
    let mut r = Report {
        name: t.name,
        ..Report::default()
    };
    alloc::track_this_thread();
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for i in 0..count {
        // The seeds themselves first, then mutations.
        let input = match t.seeds.get(i as usize) {
            Some(s) => s.clone(),
            None => mutate::input(&mut rng, &t.seeds),
        };
        if let Ok(mut c) = current.lock() {
            c.clone_from(&input);
        }
        let base = alloc::reset_peak();
        let t0 = Instant::now();
        dog.begin();
        let out = catch_unwind(AssertUnwindSafe(|| t.run(&input)));
        dog.end();
        r.slowest = r.slowest.max(t0.elapsed());
        let used = usize::try_from(alloc::peak() - base).unwrap_or(0);
        r.peak_bytes = r.peak_bytes.max(used);
        if used > limits.bytes && r.over_memory.len() < KEEP {
            r.over_memory.push((used, input.clone()));
        }
        r.inputs += 1;
        match out {
            Ok(Outcome::Accepted) => r.accepted += 1,
            Ok(Outcome::Rejected(_)) => r.rejected += 1,
            Ok(Outcome::Unlocated(m)) => {
                r.rejected += 1;
                if r.unlocated.len() < KEEP {
                    r.unlocated.push((m, input));
                }
            }
            Err(p) => {
                let m = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "a panic".into());
                if r.panics.len() < KEEP {
                    r.panics.push((m, input));
                }
            }
        }
    }
    std::panic::set_hook(hook);
    r.seconds = start.elapsed().as_secs_f64();
    r
}

/// FNV-1a of a name: each target gets its own stream for one seed.
fn fnv(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}
