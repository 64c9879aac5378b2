//! The CI smoke run of the fuzz campaigns: 10⁴ mutated inputs per format (the seeds among
//! them), none panicking, hanging, over the allocation bound or rejected without saying
//! where. `scripts/fuzz.sh` runs the 10⁶ campaign.

use clfcert_fuzz::targets::{NAMES, all, repo_root};
use clfcert_fuzz::{Limits, campaign};

#[global_allocator]
static ALLOC: clfcert_fuzz::alloc::Counting = clfcert_fuzz::alloc::Counting;

/// One test (the allocation counters are per process): the harness's own check, then the
/// campaigns.
#[test]
fn ten_thousand_inputs_per_format_are_handled() {
    the_harness_reports_its_findings();
    let dir = tempdir();
    let mut seen = Vec::new();
    for mut t in all(&repo_root(), &dir) {
        let r = campaign(&mut t, 10_000, 2026, Limits::default());
        println!(
            "{:20} {} inputs, {} accepted, {} rejected, slowest {:.1} ms, peak {:.2} MiB",
            r.name,
            r.inputs,
            r.accepted,
            r.rejected,
            r.slowest.as_secs_f64() * 1e3,
            r.peak_bytes as f64 / (1 << 20) as f64
        );
        assert!(
            r.clean(),
            "{}: {:?} {:?} {:?}",
            r.name,
            r.panics,
            r.unlocated,
            r.over_memory
        );
        assert_eq!(r.inputs, 10_000);
        // Both outcomes are exercised: the seeds are accepted, most mutants rejected.
        assert!(
            r.accepted >= t.seeds.len() as u64 && r.rejected > 1000,
            "{}: {r:?}",
            r.name
        );
        seen.push(r.name);
    }
    assert_eq!(seen, NAMES);
}

/// The harness finds what it claims to find: a target that panics, allocates without bound
/// or answers without a location is reported.
fn the_harness_reports_its_findings() {
    use clfcert_fuzz::targets::{Outcome, Target};
    // The seeds run first, so each finding is certain: a panic, an allocation over the
    // bound, a rejection without a location.
    let seeds = vec![
        b"seed".to_vec(),
        b"xpanic".to_vec(),
        b"big!".to_vec(),
        b"abc".to_vec(),
    ];
    let mut t = Target::new("test", seeds, |input| {
        if input.first() == Some(&b'x') {
            panic!("boom");
        }
        if input == b"big!" {
            let v = vec![1u8; 64 << 20];
            std::hint::black_box(&v);
        }
        if input.len() == 3 {
            return Outcome::Unlocated("no location".into());
        }
        Outcome::Accepted
    });
    let r = campaign(
        &mut t,
        3000,
        1,
        Limits {
            seconds: 5.0,
            bytes: 32 << 20,
        },
    );
    assert!(!r.panics.is_empty() && r.panics[0].0 == "boom");
    assert!(!r.over_memory.is_empty() && r.over_memory[0].0 >= 64 << 20);
    assert!(!r.unlocated.is_empty());
    assert!(!r.clean());
}

fn tempdir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("clfcert-fuzz-smoke-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
