//! `train`: a short run from a fixed seed reaches a certified 2-6-1; a budget that is too
//! small ends "not certified" (exit 2, and the written certificate says so); the ONNX and
//! JSON written are the same network; runs are reproducible; the ROA objective with a
//! target extent writes, bit for bit, the shipped model whose certified ROA reaches it.
mod common;

use clfcert::conditions::Setup;
use clfcert::train::{Options, train};
use clfcert_cert::ConditionKind;
use clfcert_cert::verdict::Verdict;
use clfcert_core::network::Evaluate;
use clfcert_input::model::load_model;
use clfcert_input::vehicle::load_vehicle;
use std::process::Command;
use std::time::Duration;

fn car() -> clfcert_cert::Params {
    load_vehicle(&common::path("certificates/paper_car.toml")).unwrap()
}

#[test]
fn a_short_run_from_a_fixed_seed_is_certified_and_reproducible() {
    let opts = Options {
        rounds: 5,
        timeout: Duration::from_secs(120),
        ..Options::default()
    };
    let mut seen = Vec::new();
    let a = train(&car(), &opts, &mut |r| seen.push(r.clone())).unwrap();
    assert!(a.certified, "{seen:?}");
    assert_eq!(seen, a.rounds);
    // The prover's verdict, re-derived independently of the training loop.
    let setup = Setup::new(a.network.clone(), car(), None);
    let out = clfcert::certify::certify(
        &setup,
        &clfcert::certify::Options::new(vec![
            ConditionKind::Decrease,
            ConditionKind::Positivity,
            ConditionKind::Roa,
        ]),
        &clfcert::bnb::Silent,
    );
    assert_eq!(out.verdict, Verdict::Certified);
    // Same seed, same network (bit for bit: the JSON writes every weight exactly).
    let b = train(&car(), &opts, &mut |_| {}).unwrap();
    assert_eq!(
        clfcert_input::model::to_json(&a.network, None),
        clfcert_input::model::to_json(&b.network, None)
    );
    // Another seed, another network.
    let c = train(
        &car(),
        &Options {
            seed: 2,
            ..opts.clone()
        },
        &mut |_| {},
    )
    .unwrap();
    assert_ne!(a.network, c.network);
}

/// The counterexample loop at work: the ROA objective on the κ-robust car is refuted in its
/// first round, learns from the prover's counterexample and is certified later.
#[test]
fn counterexamples_feed_the_next_round() {
    let car = load_vehicle(&common::path("certificates/paper_car_k04.toml")).unwrap();
    let opts = Options {
        timeout: Duration::from_secs(120),
        ..Options::default()
    }
    .roa_objective(None);
    let r = train(&car, &opts, &mut |_| {}).unwrap();
    assert!(r.certified);
    assert!(r.rounds.len() > 1, "{:?}", r.rounds);
    let first = &r.rounds[0];
    assert!(first.conditions.iter().any(|c| c.1 == "refuted"));
    assert!(first.counterexamples > 0);
}

#[test]
fn a_budget_too_small_ends_not_certified() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args(["train", "--hidden", "6", "--timeout", "0.000001", "-q"])
        .arg("--vehicle")
        .arg(common::path("certificates/paper_car.toml"))
        .arg("--out")
        .arg(dir.path().join("tiny"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{stdout}");
    assert!(stdout.contains("NOT CERTIFIED"), "{stdout}");
    let cert =
        clfcert_input::certificate::load_certificate(&dir.path().join("tiny.cert.json")).unwrap();
    assert_ne!(cert.verdict, Verdict::Certified);
}

#[test]
fn written_files_are_one_network_and_audit() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args([
            "train",
            "--hidden",
            "6",
            "--rounds",
            "5",
            "--controller",
            "linear",
            "-q",
        ])
        .arg("--vehicle")
        .arg(common::path("certificates/paper_car.toml"))
        .arg("--out")
        .arg(dir.path().join("m"))
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let f = |ext: &str| dir.path().join(format!("m.{ext}"));
    let json = load_model(&f("json")).unwrap();
    let onnx = load_model(&f("onnx")).unwrap();
    assert_eq!(json.network, onnx.network);
    // The learned law is in the JSON (ONNX holds the network only), inside the bound.
    let k = json.controller.expect("a linear law").k;
    assert!(0.8 * k[0].hypot(k[1]) <= std::f64::consts::FRAC_PI_4);
    for i in 0..50 {
        let x = [
            0.8 * ((i * 7 % 50) as f64 / 25.0 - 1.0),
            0.8 * (i as f64 / 25.0 - 1.0),
        ];
        assert_eq!(json.network.value_f64(x), onnx.network.value_f64(x));
    }
    // The written vehicle file is the same parameters, and the certificate audits.
    assert_eq!(load_vehicle(&f("toml")).unwrap(), car());
    let audit = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .arg("audit")
        .arg(f("cert.json"))
        .arg("--model")
        .arg(f("json"))
        .arg("--vehicle")
        .arg(f("toml"))
        .output()
        .unwrap();
    assert_eq!(audit.status.code(), Some(0));
    let cert = clfcert_input::certificate::load_certificate(&f("cert.json")).unwrap();
    let names: Vec<&str> = cert.conditions.iter().map(|c| c.name.name()).collect();
    for c in [
        "decrease",
        "positivity",
        "roa",
        "controller_bound",
        "controller_decrease",
    ] {
        assert!(names.contains(&c), "{names:?}");
    }
    assert_eq!(cert.verdict, Verdict::Certified);
    let summary = std::fs::read_to_string(f("summary.txt")).unwrap();
    assert!(summary.contains("maximal ROA") && summary.contains("curvature limits"));
}

/// The shipped trained models against dense sampling (a cross-check of their certified
/// verdicts, independent of the prover): decrease, positivity and the level sets hold at
/// every point of a 240 × 240 grid of A.
#[test]
fn shipped_trained_models_hold_on_a_dense_grid() {
    use clfcert::train::loss::dtilde;
    use clfcert_core::activation::Order;
    use clfcert_core::arith::F64;
    use clfcert_core::network::Workspace;
    for (stem, vehicle) in [
        ("trained_2x6", "trained_2x6.toml"),
        ("trained_2x16x16", "trained_2x16x16.toml"),
        ("trained_2x6_k04", "trained_2x6_k04.toml"),
        ("trained_roa_2x6", "trained_roa_2x6.toml"),
        ("trained_roa_2x16x16", "trained_roa_2x16x16.toml"),
        ("trained_roa_2x6_r12", "trained_roa_2x6_r12.toml"),
        ("trained_2x64x64x64", "trained_2x64x64x64.toml"),
        ("trained_2x128x128", "trained_2x128x128.toml"),
    ] {
        let m = common::shipped(&format!("{stem}.json"));
        let p = load_vehicle(&common::path(&format!("certificates/{vehicle}"))).unwrap();
        let net = &m.network;
        let mut ws = Workspace::new(net, 0.0);
        let a = p.max_steer.tan() / p.wheelbase.hi;
        let n = 240;
        let (mut max_in, mut min_out) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..=n {
            for j in 0..=n {
                let x = [
                    p.r_out * (2.0 * i as f64 / n as f64 - 1.0),
                    p.r_out * (2.0 * j as f64 / n as f64 - 1.0),
                ];
                let r = x[0].hypot(x[1]);
                let jet = net.eval(&mut F64, x, Order::Gradient, &mut ws);
                if r <= p.r_in {
                    max_in = max_in.max(jet.v);
                }
                if r < p.r_in || r > p.r_out {
                    continue;
                }
                assert!(jet.v > 0.0, "{stem}: V({x:?}) = {}", jet.v);
                for k in p.curvature.endpoints() {
                    let d = dtilde(jet.g, x, k, a).0;
                    assert!(d < 0.0, "{stem}: D({x:?}, {k}) = {d}");
                }
            }
        }
        for k in 0..3600 {
            let phi = std::f64::consts::TAU * k as f64 / 3600.0;
            min_out = min_out.min(net.value_f64([p.r_out * phi.cos(), p.r_out * phi.sin()]));
        }
        assert!(
            max_in < min_out,
            "{stem}: beta_in {max_in} >= beta* {min_out}"
        );
    }
}

#[test]
fn bad_train_arguments_are_refused_before_training() {
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_clfcert"))
            .arg("train")
            .args(args)
            .output()
            .unwrap()
    };
    let car = common::path("certificates/paper_car.toml");
    let car = car.to_str().unwrap();
    let out = run(&["--vehicle", car, "--hidden", "0", "--out", "/tmp/x"]);
    assert_eq!(out.status.code(), Some(64));
    // Regression: an --out in a missing directory exited 64 (usage), where every other
    // command's unwritable output exits 73; it is still refused before training.
    let out = run(&["--vehicle", car, "--out", "/nonexistent/dir/x"]);
    assert_eq!(out.status.code(), Some(73));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot write /nonexistent/dir/x") && err.contains("not a directory"));
    // Regression (review): a huge timeout overflowed the clock (a panic, exit 70).
    let out = run(&["--vehicle", car, "--timeout", "1e30", "--out", "/tmp/x"]);
    assert_eq!(out.status.code(), Some(64));
    // r_in = 0: no CLF decreases at the origin; refused instead of spending the budget.
    let dir = tempfile::tempdir().unwrap();
    let v0 = dir.path().join("r0.toml");
    let text = std::fs::read_to_string(common::path("certificates/paper_car.toml")).unwrap();
    std::fs::write(&v0, text.replace("r_in = 0.2", "r_in = 0.0")).unwrap();
    let out = run(&["--vehicle", v0.to_str().unwrap(), "--out", "/tmp/x"]);
    assert_eq!(out.status.code(), Some(64));
    assert!(String::from_utf8_lossy(&out.stderr).contains("r_in"));
    let out = run(&["--vehicle", "/nonexistent.toml", "--out", "/tmp/x"]);
    assert_eq!(out.status.code(), Some(65));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nonexistent.toml"));
}

/// `clfcert train` for the paper's car with the ROA objective, writing `dir/NAME.*`.
fn train_roa(dir: &std::path::Path, name: &str, extra: &[&str]) -> std::process::Output {
    let car = common::path("certificates/paper_car.toml");
    let out = dir.join(name);
    let mut args = vec![
        "train",
        "--vehicle",
        car.to_str().unwrap(),
        "--objective",
        "roa",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    common::clfcert(&args)
}

/// The ROA objective (issue: beat the paper's 0.66 m): the documented command trains, in
/// seconds, exactly the shipped model (same bytes), and the written certificate audits.
#[test]
fn the_roa_objective_trains_the_shipped_model_reaching_its_target() {
    let dir = tempfile::tempdir().unwrap();
    let o = train_roa(
        dir.path(),
        "roa",
        &["--hidden", "6", "--target-extent", "0.72"],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("certified ROA reaches d in"), "{stderr}");
    let written = std::fs::read(dir.path().join("roa.json")).unwrap();
    let shipped = std::fs::read(common::path("certificates/trained_roa_2x6.json")).unwrap();
    assert!(
        written == shipped,
        "the command no longer reproduces the shipped model"
    );
    let f = |e: &str| {
        dir.path()
            .join(format!("roa.{e}"))
            .to_str()
            .unwrap()
            .to_string()
    };
    let audit = common::clfcert(&[
        "audit",
        &f("cert.json"),
        "--model",
        &f("json"),
        "--vehicle",
        &f("toml"),
        "-q",
    ]);
    assert_eq!(
        audit.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&audit.stdout)
    );
}

/// The shipped ROA models: `analyze` reproduces the certified reach of their maximal ROA on
/// both sides of the path (points proved inside S_c), beyond the paper's 0.66 m.
#[test]
fn shipped_roa_models_reach_their_targets() {
    for (stem, target) in [
        ("trained_roa_2x6", 0.72),
        ("trained_roa_2x16x16", 0.72),
        ("trained_roa_2x6_r12", 1.0),
    ] {
        let o = common::clfcert(&[
            "analyze",
            common::path(&format!("certificates/{stem}.json"))
                .to_str()
                .unwrap(),
            "--vehicle",
            common::path(&format!("certificates/{stem}.toml"))
                .to_str()
                .unwrap(),
            "--no-disturbance",
            "--json",
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(0), "{stem}");
        let a: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let inner = &a["roa"]["d"]["inner"];
        let (neg, pos) = (inner[0].as_f64().unwrap(), inner[1].as_f64().unwrap());
        assert!(
            -neg >= target && pos >= target,
            "{stem}: d in [{neg}, {pos}]"
        );
    }
}

#[test]
fn target_extent_arguments_are_checked() {
    let car = common::path("certificates/paper_car.toml");
    let car = car.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec!["train", "--vehicle", car, "--out", "/tmp/clfcert-never"];
        args.extend_from_slice(extra);
        common::clfcert(&args)
    };
    let o = run(&["--target-extent", "0.7"]);
    assert_eq!(o.status.code(), Some(64));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--objective roa"));
    let o = run(&["--objective", "roa", "--target-extent", "0.8"]);
    assert_eq!(o.status.code(), Some(64));
    assert!(String::from_utf8_lossy(&o.stderr).contains("r_out"));
    // --r-out is validated like the vehicle file's r_out.
    let o = run(&["--r-out", "0.1"]);
    assert_eq!(o.status.code(), Some(65));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--r-out"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A target the ROA does not reach within the budget ends with exit 2, not 0, and says so
/// in the JSON (`target_reached: false`). Here (0.79 m, beyond what this car's 2-6-1 reaches
/// with the fill circle at 0.99 r_out) no round is even certified; which certified round is
/// kept when some are is `train::roa::tests::the_best_certified_round_is_kept`.
#[test]
fn an_unreached_target_extent_ends_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let o = train_roa(
        dir.path(),
        "short",
        &["--target-extent", "0.79", "--rounds", "3", "--json"],
    );
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["target_reached"], false, "{j}");
    // The verdict is the written certificate's, whatever it is; a reach only with one.
    assert_eq!(j["reach"].is_null(), j["verdict"] != "certified", "{j}");
}

/// Regression: the shipped models were reproducible only on a CPU where glibc chose its FMA
/// variants of `expm1`, `sin` and the like. With them switched off (as on a CPU without FMA;
/// other platforms' libms differ likewise) the documented command wrote another network.
/// Training now calls no libm function (`clfcert_core::float`, docs/determinism.md).
#[test]
fn regression_train_writes_the_shipped_model_whichever_libm_variant_glibc_picks() {
    let dir = tempfile::tempdir().unwrap();
    let car = common::path("certificates/paper_car.toml");
    let out = dir.path().join("roa");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args([
            "train",
            "--vehicle",
            car.to_str().unwrap(),
            "--objective",
            "roa",
        ])
        .args(["--hidden", "6", "--target-extent", "0.72", "-q"])
        .arg("--out")
        .arg(&out)
        // glibc's tunable: pick the variants for a CPU without AVX2 and FMA.
        .env("GLIBC_TUNABLES", "glibc.cpu.hwcaps=-AVX2,-FMA")
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let written = std::fs::read(dir.path().join("roa.json")).unwrap();
    let shipped = std::fs::read(common::path("certificates/trained_roa_2x6.json")).unwrap();
    assert!(written == shipped, "another libm variant, another network");
}
