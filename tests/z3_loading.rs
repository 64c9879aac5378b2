//! libz3 is opened when the first query is asked, not at process start
//! (`src/smt/z3lib.rs`), and a run without it says so and leaves its boxes open.
//!
//! One test per check of this process's own mappings, so that no other test of this
//! binary can have asked z3 first.
mod common;

use common::path;
use std::process::Command;

fn mapped(name: &str) -> bool {
    std::fs::read_to_string("/proc/self/maps")
        .expect("/proc/self/maps")
        .contains(name)
}

#[test]
fn libz3_is_mapped_only_once_a_query_is_asked() {
    assert!(
        mapped("libc.so"),
        "the control: shared libraries are listed"
    );
    assert!(!mapped("libz3"), "libz3 is mapped before any query");
    let q = "(declare-const d Real)\n(assert (> (* d d) 2.0))\n(check-sat)\n";
    assert!(matches!(
        clfcert::smt::solve(q, 2000),
        clfcert::smt::Answer::Sat { .. }
    ));
    assert!(mapped("libz3"), "the query ran without libz3?");
}

/// The binary needs neither libz3 nor libstdc++ to start, nor to audit without `--with-z3`
/// (glibc's loader lists what it loads under `LD_DEBUG=libs`).
#[test]
fn the_binary_starts_and_audits_without_libz3() {
    let cert = path("certificates/paper_car_2x6.cert.json");
    let model = path("certificates/paper_car_2x6.json");
    let car = path("certificates/paper_car.toml");
    let audit = [
        "audit",
        cert.to_str().unwrap(),
        "--model",
        model.to_str().unwrap(),
        "--vehicle",
        car.to_str().unwrap(),
    ];
    for args in [&["--version"][..], &audit[..]] {
        let o = Command::new(env!("CARGO_BIN_EXE_clfcert"))
            .args(args)
            .env("LD_DEBUG", "libs")
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}");
        let log = String::from_utf8_lossy(&o.stderr);
        assert!(log.contains("libmpfr"), "the control: {log}");
        assert!(
            !log.contains("libz3") && !log.contains("libstdc++"),
            "{args:?}: {log}"
        );
    }
}

/// The vehicle file of the paper's car with the inner radius where the 2-6-1's decrease
/// proof needs z3 (tests/z3.rs, `R_IN_Z3_CLOSES`).
fn needs_z3(dir: &tempfile::TempDir) -> String {
    let text = std::fs::read_to_string(path("certificates/paper_car.toml"))
        .unwrap()
        .replace("r_in = 0.2", "r_in = 0.018745703125");
    let p = dir.path().join("car.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn without_libz3_the_residual_boxes_stay_open_and_the_run_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let car = needs_z3(&dir);
    let (model, cert) = (
        path("certificates/paper_car_2x6.json"),
        dir.path().join("c.json"),
    );
    let no_z3 = dir.path().join("no-libz3.so");
    let certify = [
        "certify",
        model.to_str().unwrap(),
        "--vehicle",
        &car,
        "--conditions",
        "decrease",
        "--certificate",
        cert.to_str().unwrap(),
    ];
    let run = |args: &[&str], lib: Option<&std::path::Path>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_clfcert"));
        c.args(args);
        if let Some(lib) = lib {
            c.env("CLFCERT_LIBZ3", lib);
        }
        let o = c.output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (code, out) = run(&certify, Some(&no_z3));
    assert_eq!(code, Some(2), "{out}");
    assert!(
        out.contains("claim decrease (decrease): inconclusive"),
        "{out}"
    );
    assert!(
        out.contains("z3 (decrease): not asked") && out.contains("no-libz3.so"),
        "{out}"
    );
    // With libz3: the same run is certified by one z3 leaf, and its audit re-runs it.
    let (code, out) = run(&certify, None);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("1 closed"), "{out}");
    let audit = [
        "audit",
        "--model",
        model.to_str().unwrap(),
        "--vehicle",
        &car,
        "--with-z3",
        cert.to_str().unwrap(),
    ];
    let (code, out) = run(&audit, None);
    assert_eq!(code, Some(0), "{out}");
    // Without it, the z3 leaf is not confirmed and the audit says why.
    let (code, out) = run(&audit, Some(&no_z3));
    assert_ne!(code, Some(0), "{out}");
    assert!(out.contains("z3 is not available"), "{out}");
    // --cross-check without z3 says so instead of counting every leaf unknown.
    let paper = path("certificates/paper_car.toml");
    let cross = [
        "certify",
        model.to_str().unwrap(),
        "--vehicle",
        paper.to_str().unwrap(),
        "--conditions",
        "positivity",
        "--cross-check",
        "3",
    ];
    let (code, out) = run(&cross, Some(&no_z3));
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains("cross-check (positivity): not run, z3 is not available"),
        "{out}"
    );
    assert!(out.contains("the library CLFCERT_LIBZ3 names"), "{out}");
    // An empty CLFCERT_LIBZ3 is not set: the default library is opened.
    let (code, out) = run(&audit, Some(std::path::Path::new("")));
    assert_eq!(code, Some(0), "{out}");
}
