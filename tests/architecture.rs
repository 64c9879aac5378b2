//! The crate graph is the architecture (docs/architecture.md): the checker never depends on
//! the prover, the wire format and the readers on nothing of either, the portable core on
//! no solver and no MPFR. Checked on `cargo tree`'s normal (non-dev) dependencies.
mod common;

use std::collections::BTreeSet;
use std::process::Command;

/// The crates `package` depends on (normal dependencies, the whole tree).
fn tree(package: &str) -> BTreeSet<String> {
    let o = Command::new(env!("CARGO"))
        .args([
            "tree",
            "--offline",
            "-p",
            package,
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .current_dir(common::root())
        .output()
        .expect("cargo tree runs");
    assert!(
        o.status.success(),
        "cargo tree -p {package}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

fn assert_none(package: &str, forbidden: &[&str]) {
    let deps = tree(package);
    assert!(deps.contains(package), "{package}: {deps:?}");
    let bad: Vec<&&str> = forbidden.iter().filter(|f| deps.contains(**f)).collect();
    assert!(bad.is_empty(), "{package} depends on {bad:?}");
}

#[test]
fn the_checker_depends_on_no_prover_code_and_no_solver() {
    assert_none(
        "clfcert-check",
        &[
            "clfcert",
            "clfcert-core",
            "z3",
            "z3-sys",
            "libloading",
            "clarabel",
            "nalgebra",
            "plotters",
        ],
    );
    let deps = tree("clfcert-check");
    for needed in ["clfcert-cert", "clfcert-input", "inari"] {
        assert!(deps.contains(needed), "the checker should use {needed}");
    }
}

#[test]
fn the_wire_format_and_the_readers_hold_no_arithmetic() {
    let arithmetic = [
        "clfcert",
        "clfcert-core",
        "clfcert-check",
        "inari",
        "rug",
        "z3",
        "libloading",
    ];
    assert_none("clfcert-cert", &arithmetic);
    assert_none("clfcert-input", &arithmetic);
}

#[test]
fn the_portable_core_links_no_solver_and_no_mpfr() {
    assert_none(
        "clfcert-core",
        &[
            "clfcert",
            "clfcert-check",
            "inari",
            "rug",
            "gmp-mpfr-sys",
            "z3",
            "z3-sys",
            "libloading",
        ],
    );
}

#[test]
fn the_monitor_links_no_solver_no_mpfr_and_no_checker() {
    assert_none(
        "clfcert-monitor",
        &[
            "clfcert",
            "clfcert-check",
            "inari",
            "rug",
            "gmp-mpfr-sys",
            "z3",
            "z3-sys",
            "libloading",
            "cc",
        ],
    );
    assert!(tree("clfcert-monitor").contains("clfcert-core"));
}

/// The Python package is a leaf of the graph: no crate of the workspace depends on it, and
/// PyO3 enters nowhere else.
#[test]
fn the_python_bindings_are_a_leaf() {
    for package in [
        "clfcert",
        "clfcert-check",
        "clfcert-monitor",
        "clfcert-core",
        "clfcert-input",
        "clfcert-cert",
    ] {
        assert_none(package, &["clfcert-py", "pyo3", "numpy"]);
    }
    let py = tree("clfcert-py");
    for needed in ["clfcert", "clfcert-check", "clfcert-monitor", "pyo3"] {
        assert!(py.contains(needed), "clfcert-py should use {needed}");
    }
}

#[test]
fn the_report_is_written_from_the_checker_never_from_the_prover() {
    assert_none(
        "clfcert-report",
        &[
            "clfcert",
            "z3",
            "z3-sys",
            "libloading",
            "clarabel",
            "nalgebra",
            "plotters",
        ],
    );
    let deps = tree("clfcert-report");
    for needed in ["clfcert-cert", "clfcert-check"] {
        assert!(deps.contains(needed), "the report should use {needed}");
    }
}

/// The fuzz harness drives the readers and the monitor, as the CLI and the car do, and links
/// neither the prover nor a solver (its findings are about the parsers, not about proofs).
#[test]
fn the_fuzz_harness_uses_the_readers_and_the_monitor_only() {
    assert_none(
        "clfcert-fuzz",
        &[
            "clfcert",
            "clfcert-check",
            "z3",
            "z3-sys",
            "libloading",
            "inari",
            "gmp-mpfr-sys",
        ],
    );
    let deps = tree("clfcert-fuzz");
    for needed in ["clfcert-input", "clfcert-monitor"] {
        assert!(
            deps.contains(needed),
            "the fuzz harness should use {needed}"
        );
    }
}

/// The prover reaches z3 through its C API, opened at the first query (`src/smt/z3lib.rs`):
/// no z3 binding crate links libz3 into every process.
#[test]
fn the_prover_opens_z3_at_run_time_and_links_no_z3_crate() {
    assert_none("clfcert", &["z3", "z3-sys"]);
    assert!(tree("clfcert").contains("libloading"));
}
