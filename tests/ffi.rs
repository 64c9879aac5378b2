//! The C ABI from C: `examples/monitor.c` is compiled against `include/clfcert_monitor.h`
//! and the monitor crate's static library — nothing but libc and libm besides — and run on
//! the circle mission's monitor image. It checks the error paths (NULL arguments, missing
//! files, stable status names), that a faulty steering source is vetoed in closed loop on
//! the curved path (the curvature read from the monitor's path) with no Emergency, and that
//! the state stays in the region.
mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn data(p: &str) -> PathBuf {
    common::path("crates/monitor/tests/data").join(p)
}

/// Compiles the example with `cc` against the static library in `lib_dir`.
fn compile(cc: &str, lib_dir: &Path, exe: &Path) {
    let root = common::root();
    let out = Command::new(cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"])
        .arg("-I")
        .arg(root.join("include"))
        .arg(root.join("examples/monitor.c"))
        .arg(lib_dir.join("libclfcert_monitor.a"))
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(exe)
        .output()
        .expect("running cc");
    assert!(
        out.status.success(),
        "{cc} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn c_example_compiles_links_with_libc_only_and_runs_on_a_curved_mission() {
    let root = common::root();
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("monitor_c");
    let lib_dir = common::build_monitor(&["--lib"]);
    compile(
        &std::env::var("CC").unwrap_or_else(|_| "cc".into()),
        &lib_dir,
        &exe,
    );
    // What the program needs at run time: the C library and the maths library only.
    let elf = Command::new("readelf").arg("-d").arg(&exe).output();
    if let Ok(elf) = elf {
        let text = String::from_utf8_lossy(&elf.stdout);
        for line in text.lines().filter(|l| l.contains("(NEEDED)")) {
            let ok = ["libc.so", "libm.so", "libgcc_s.so", "ld-linux"]
                .iter()
                .any(|l| line.contains(l));
            assert!(ok, "the example needs more than libc and libm: {line}");
        }
    }
    let out = Command::new(&exe)
        .arg(data("circle.signed.image.json"))
        .arg(data("circle.cert.json"))
        .arg(root.join("certificates/paper_car_2x6.json"))
        .arg(root.join("paths/circle.toml"))
        .arg(data("test.image.pub"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "C example failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.trim_end().ends_with("ok"), "{stdout}");
    assert!(stdout.contains("emergency 0"), "{stdout}");
}
