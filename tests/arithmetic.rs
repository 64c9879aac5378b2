//! The prover proves nothing in a floating-point environment its enclosures do not hold in
//! (flush-to-zero, denormals-are-zero, a directed rounding mode: what a fast-math library
//! loaded into a Python process may leave behind). `certify` looks on its own thread, and
//! every search on the thread that judges each box; the checker does the same for `audit`.
#![cfg(target_arch = "x86_64")]
mod common;

use clfcert::bnb::{Silent, Stop};
use clfcert::certify::{Options, Outcome, certify};
use clfcert::conditions::Setup;
use clfcert_cert::{Claim, Verdict};
use common::{path, shipped};

/// The x86-64 MXCSR bits: flush-to-zero, denormals-are-zero, and the three directed
/// roundings.
const MODES: [(&str, u32); 5] = [
    ("flush-to-zero", 0x8000),
    ("denormals-are-zero", 0x0040),
    ("round down", 0x2000),
    ("round up", 0x4000),
    ("round toward zero", 0x6000),
];

/// The MXCSR of this thread with the rounding, flush-to-zero and denormals-are-zero bits
/// set to `bits` (the other bits kept).
fn set_mxcsr(bits: u32) -> u32 {
    let mut old = 0_u32;
    // SAFETY: stmxcsr/ldmxcsr read and write this thread's MXCSR only.
    unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut old) };
    let new = (old & !0xe040) | bits;
    unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &new) };
    old
}

/// `f` with this thread's MXCSR so set, restored after.
fn with_mxcsr<T>(bits: u32, f: impl FnOnce() -> T) -> T {
    let old = set_mxcsr(bits);
    let r = f();
    unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &old) };
    r
}

/// The shipped 2-6-1 with its controller.
fn setup() -> Setup {
    let m = shipped("paper_car_2x6.json");
    let car = clfcert_input::vehicle::load_vehicle(&path("certificates/paper_car.toml")).unwrap();
    Setup::new(m.network, car, m.controller)
}

/// `certify`, every condition asked for.
fn run() -> Outcome {
    certify(&setup(), &Options::new(Claim::ClosedLoop), &Silent)
}

fn proved_nothing(o: &Outcome, mode: &str) {
    assert_eq!(o.verdict, Verdict::Inconclusive, "{mode}");
    assert_eq!(o.conditions.len(), 5, "{mode}");
    for c in &o.conditions {
        assert_eq!(
            c.verdict,
            Verdict::Inconclusive,
            "{mode}: {}",
            c.kind.name()
        );
        assert_eq!(
            c.stopped,
            Some(Stop::Arithmetic),
            "{mode}: {}",
            c.kind.name()
        );
        assert_eq!(c.boxes, 0, "{mode}: {}", c.kind.name());
    }
}

#[test]
fn regression_certify_under_flush_to_zero_proves_nothing() {
    // The control: the same run in the default environment certifies.
    assert_eq!(run().verdict, Verdict::Certified);
    for (mode, bits) in MODES {
        proved_nothing(&with_mxcsr(bits, run), mode);
    }
    assert_eq!(
        run().verdict,
        Verdict::Certified,
        "the environment restored"
    );
}

/// Worker threads started in flush-to-zero (the run itself called from one of them).
#[test]
fn searches_on_workers_in_flush_to_zero_judge_nothing() {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .start_handler(|_| {
            set_mxcsr(0x8000);
        })
        .build()
        .unwrap();
    proved_nothing(&pool.install(run), "flush-to-zero workers");
}

/// The budget's look at the environment, which every search makes before each box.
#[test]
fn the_budget_stops_a_search_in_a_non_ieee_environment() {
    let b = clfcert::bnb::Budget::default();
    assert_eq!(b.expired(), None);
    for (mode, bits) in MODES {
        assert_eq!(
            with_mxcsr(bits, || b.expired()),
            Some(Stop::Arithmetic),
            "{mode}"
        );
    }
}

/// `analyze` in flush-to-zero: its base run proves nothing and no figure is certified (its
/// certificate would carry none); in the default environment the same analysis certifies
/// figures.
#[test]
fn analyze_under_flush_to_zero_certifies_no_figure() {
    let opts = clfcert::analyze::Options {
        direct: false,
        disturbance: false,
        ..Default::default()
    };
    let s = setup();
    let run = || clfcert::analyze::analyze(&s, &opts);
    let bad = with_mxcsr(0x8000, run);
    assert_eq!(bad.analysis.decrease, Verdict::Inconclusive);
    assert!(!bad.analysis.roa_certified);
    assert!(bad.figures.is_empty(), "{} figures", bad.figures.len());
    let good = run();
    assert_eq!(good.analysis.decrease, Verdict::Certified);
    assert!(good.analysis.roa_certified && !good.figures.is_empty());
}
