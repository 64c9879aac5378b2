//! Budgets hold: `--timeout` bounds the whole run, z3 included; the memory cap bounds the
//! search tree; a model that no budget can decide ends inconclusive (or refuted), on time.
mod common;

use clfcert::bnb::{BYTES_PER_BOX, Budget, Silent, Stop, search};
use clfcert::conditions::Setup;
use clfcert::conditions::level::{LevelJudge, Side};
use clfcert::report::CertifyReport;
use clfcert_cert::Verdict;
use clfcert_core::region::ShapeOps;
use std::time::{Duration, Instant};

fn clfcert(args: &[&str]) -> (std::process::Output, Duration) {
    let t = Instant::now();
    let o = common::clfcert(args);
    (o, t.elapsed())
}

/// The 2-6-1 with every weight and bias 0: V ≡ 0, so neither decrease nor positivity can
/// hold, and positivity cannot be refuted either (tanh(0) is enclosed, not exact).
fn zero_model(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::path("certificates/paper_car_2x6.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for l in v["layers"].as_array_mut().unwrap() {
        for row in l["weight"].as_array_mut().unwrap() {
            for w in row.as_array_mut().unwrap() {
                *w = serde_json::json!(0.0);
            }
        }
        for b in l["bias"].as_array_mut().unwrap() {
            *b = serde_json::json!(0.0);
        }
    }
    v.as_object_mut().unwrap().remove("controller");
    let p = dir.join("zero.json");
    std::fs::write(&p, v.to_string()).unwrap();
    p
}

/// The case of the issue that found the bug: a steering limit at which the decrease
/// condition holds only by a hair, so z3 works on hundreds of residual boxes for ~30 s.
#[test]
fn timeout_bounds_the_whole_run_z3_included() {
    let (o, took) = clfcert(&[
        "certify",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--max-steer",
        "0.612176",
        "--conditions",
        "decrease",
        "--timeout",
        "2",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(took < Duration::from_secs(3), "--timeout 2 took {took:?}");
    let r: CertifyReport = serde_json::from_slice(&o.stdout).unwrap();
    let d = &r.conditions[0];
    assert_eq!(d.verdict, Verdict::Inconclusive);
    assert_eq!(d.stopped, Some(Stop::Timeout));
    assert!(d.unresolved_count > 0 && !d.unresolved.is_empty());
    assert!(d.z3.skipped > 0, "{:?}", d.z3);
}

#[test]
fn timeout_holds_on_every_shipped_model() {
    for (m, v) in [
        ("paper_car_2x6", "paper_car"),
        ("paper_car_2x16x16", "paper_car"),
        ("paper_car_2x64x64", "paper_car"),
        ("trained_2x6", "trained_2x6"),
        ("trained_2x16x16", "trained_2x16x16"),
        ("trained_2x6_k04", "trained_2x6_k04"),
    ] {
        let (o, took) = clfcert(&[
            "certify",
            &format!("certificates/{m}.json"),
            "--vehicle",
            &format!("certificates/{v}.toml"),
            "--timeout",
            "1",
            "-q",
        ]);
        assert!(matches!(o.status.code(), Some(0 | 2)), "{m}");
        assert!(
            took < Duration::from_secs(2),
            "{m}: --timeout 1 took {took:?}"
        );
    }
}

#[test]
fn a_zero_network_ends_within_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    let z = zero_model(dir.path());
    let (o, took) = clfcert(&[
        "certify",
        z.to_str().unwrap(),
        "--vehicle",
        "certificates/paper_car.toml",
        "--timeout",
        "10",
        "--max-memory",
        "256",
        "--json",
    ]);
    assert!(took < Duration::from_secs(11), "took {took:?}");
    let r: CertifyReport = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r.verdict, Verdict::Refuted, "decrease fails at every point");
    let pos = r
        .conditions
        .iter()
        .find(|c| c.name.name() == "positivity")
        .unwrap();
    assert_eq!(pos.verdict, Verdict::Inconclusive);
    assert!(matches!(pos.stopped, Some(Stop::Memory | Stop::Timeout)));
}

#[test]
fn the_memory_cap_bounds_the_search_tree() {
    let dir = tempfile::tempdir().unwrap();
    let m = clfcert_input::model::load_model(&zero_model(dir.path())).unwrap();
    let setup = Setup::new(m.network.clone(), common::paper(), None);
    let judge = LevelJudge {
        setup: &setup,
        shape: setup.region,
        side: Side::Above,
        level: 0.0,
        refute: true,
    };
    for cap in [1 << 16, 1 << 20, 8 << 20] {
        let budget = Budget {
            max_memory: cap,
            ..Budget::default()
        };
        let s = search(&judge, setup.region.root(), &budget, &Silent);
        assert_eq!(s.stopped, Some(Stop::Memory));
        assert!(s.tree.boxes.len() * BYTES_PER_BOX <= cap, "cap {cap}");
        assert!(
            s.tree.boxes.len() * BYTES_PER_BOX * 4 >= cap,
            "cap {cap}: far below it"
        );
        assert!(!s.open_boxes().is_empty());
    }
}

/// A cancelled run (Python's Ctrl-C) stops as at a deadline: soon, inconclusive, with the
/// searches marked interrupted — never certified.
#[test]
fn a_cancelled_run_stops_soon_and_is_inconclusive() {
    use clfcert::cancel::CancelGuard;
    use clfcert::certify::{Options, certify};
    let m = common::shipped("paper_car_2x64x64.json");
    let p =
        clfcert_input::vehicle::load_vehicle(&common::path("certificates/paper_car.toml")).unwrap();
    let setup = Setup::new(m.network.clone(), p, None);
    let guard = CancelGuard::new();
    let opts = Options {
        budget: Budget {
            cancel: guard.token(),
            ..Budget::default()
        },
        ..Options::new(clfcert_cert::Claim::Invariance)
    };
    let t0 = Instant::now();
    let outcome = std::thread::scope(|s| {
        let run = s.spawn(|| certify(&setup, &opts, &Silent));
        // Soon: the whole run is about 0.2 s on two idle cores now (it was seconds when this
        // test waited 100 ms), and a run that ends first is certified, not interrupted.
        std::thread::sleep(Duration::from_millis(20));
        guard.cancel();
        run.join().unwrap()
    });
    let took = t0.elapsed();
    assert_eq!(outcome.verdict, Verdict::Inconclusive);
    assert!(
        outcome
            .conditions
            .iter()
            .any(|c| c.stopped == Some(Stop::Interrupted)),
        "{:?}",
        outcome
            .conditions
            .iter()
            .map(|c| c.stopped)
            .collect::<Vec<_>>()
    );
    assert!(took < Duration::from_secs(2), "{took:?}");
}

/// Regression: `analyze` (Python's `timeout`) ran past its deadline by a second and more on
/// the 2-64-64-1: each figure left still ran its float worst-point search, and the SIVIA
/// paving of S_c ran to the end, neither looking at the budget. Now both stop with it (a
/// stopped paving leaves the undecided boxes as boundary boxes).
#[test]
fn analyze_stops_at_its_deadline() {
    use clfcert::analyze::{Options, analyze};
    let m = common::shipped("paper_car_2x64x64.json");
    let p =
        clfcert_input::vehicle::load_vehicle(&common::path("certificates/paper_car.toml")).unwrap();
    let setup = Setup::new(m.network.clone(), p, None);
    for secs in [0.3, 0.8] {
        let t0 = Instant::now();
        let opts = Options {
            budget: Budget {
                deadline: Some(t0 + Duration::from_secs_f64(secs)),
                ..Budget::default()
            },
            ..Options::default()
        };
        let done = analyze(&setup, &opts);
        let took = t0.elapsed();
        // The whole analysis takes seconds; what is over the deadline is the work between
        // two looks at the budget (0.15 s measured on two idle cores).
        assert!(
            took < Duration::from_secs_f64(secs + 0.8),
            "{secs} s: {took:?}"
        );
        if let Some(roa) = &done.analysis.roa {
            let area = roa.paving.area;
            assert!(area[0] <= area[1], "{area:?}");
        }
    }
}

/// `audit --timeout`: leaves the budget leaves are not re-checked, which is neither valid nor
/// invalid (exit 2), and says so; a budget that suffices changes nothing.
#[test]
fn audit_timeout_leaves_the_rest_unchecked_and_exits_2() {
    use clfcert_check::{Inputs, audit};
    let m = common::shipped("paper_car_2x64x64.json");
    let p = common::paper();
    let cert = clfcert_input::certificate::load_certificate(&common::path(
        "certificates/paper_car_2x64x64.cert.json",
    ))
    .unwrap();
    let inputs = Inputs::new(&m, &p, m.controller);
    // A deadline already past: no leaf is checked, and nothing is reported wrong.
    let r = audit(&cert, &inputs.with_deadline(Some(Instant::now())));
    assert!(
        r.out_of_time && !r.valid && !r.claim_holds && !r.failed(),
        "{r:?}"
    );
    assert!(r.leaves_out_of_time >= r.leaves_checked && r.leaves_checked > 0);
    // Every cover's leaves were left; controller_bound, a closed form, was still checked.
    let covers = r.conditions.iter().filter(|c| c.leaves > 0);
    assert!(covers.clone().all(|c| !c.ok && c.out_of_time == c.leaves));
    assert!(covers.count() >= 4);
    // A budget that suffices: the audit of old.
    let r = audit(
        &cert,
        &inputs.with_deadline(clfcert::bnb::deadline_in(Some(600.0)).unwrap()),
    );
    assert!(r.valid && r.claim_holds && !r.out_of_time && r.leaves_out_of_time == 0);
    // The command: a 1 ms budget on a proof whose audit takes ~0.2 s.
    let args = |t: &str| {
        [
            "audit",
            "certificates/paper_car_2x64x64.cert.json",
            "--model",
            "certificates/paper_car_2x64x64.json",
            "--vehicle",
            "certificates/paper_car.toml",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([format!("--timeout={t}")])
        .collect::<Vec<_>>()
    };
    let run = |t: &str| {
        let a = args(t);
        clfcert(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let (o, took) = run("0.001");
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{out}");
    assert!(out.contains("the time budget (--timeout) ran out"), "{out}");
    assert!(out.contains("not re-checked"), "{out}");
    assert!(
        took < Duration::from_secs(2),
        "--timeout 0.001 took {took:?}"
    );
    let (o, _) = run("1e300");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    for bad in ["0", "-1", "nan", "inf"] {
        let (o, _) = run(bad);
        assert_eq!(o.status.code(), Some(64), "--timeout {bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--timeout"));
    }
}

/// Regression: `certify --timeout 1e300` panicked converting the budget to a `Duration`
/// (an internal error, exit 70). A budget past the clock's range is no budget.
#[test]
fn regression_a_huge_timeout_is_no_budget_not_a_panic() {
    let (o, _) = clfcert(&[
        "certify",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--conditions",
        "positivity",
        "--timeout",
        "1e300",
        "-q",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // z3 reads a time-out of 0 as none: the flag refuses it.
    for cmd in [
        &["certify", "certificates/paper_car_2x6.json"][..],
        &[
            "audit",
            "certificates/paper_car_2x6.cert.json",
            "--model",
            "certificates/paper_car_2x6.json",
        ][..],
    ] {
        let mut args = cmd.to_vec();
        args.extend([
            "--vehicle",
            "certificates/paper_car.toml",
            "--z3-timeout",
            "0",
        ]);
        let (o, _) = clfcert(&args);
        assert_eq!(o.status.code(), Some(64), "{args:?}");
    }
    assert_eq!(clfcert::bnb::deadline_in(Some(1e300)), Ok(None));
    assert!(clfcert::bnb::deadline_in(Some(f64::NAN)).is_err());
    assert!(clfcert::bnb::deadline_in(Some(-0.0)).is_err());
    assert_eq!(clfcert::bnb::deadline_in(None), Ok(None));
}

/// `gate --timeout`: a model whose audit the budget cuts short fails the gate, by name.
#[test]
fn gate_timeout_fails_the_models_it_cuts_short() {
    let (o, _) = clfcert(&["gate", "certificates", "--timeout", "0.000001"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(out.contains("the time budget (--timeout) ran out"), "{out}");
    assert!(out.contains("gate certificates: FAILED"), "{out}");
    let r = clfcert::gate::gate(&common::path("certificates"), Some(Instant::now())).unwrap();
    assert!(!r.ok && r.models.iter().all(|m| !m.ok));
}
