//! The C ABI from C: `examples/monitor.c` is compiled against `include/clfcert.h` and the
//! static library, and run on a mission certificate made by the CLI. It checks the error
//! paths (NULL arguments, missing files, stable status names), that a faulty steering
//! source is vetoed in closed loop and that the state stays in the region.
mod common;

use std::path::PathBuf;
use std::process::Command;

fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// Builds the static library of this profile (a no-op when current) and returns its path.
fn static_lib() -> PathBuf {
    // target/PROFILE/deps/ffi-HASH → target/PROFILE: build the library of the same profile.
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap();
    let release = dir.file_name().is_some_and(|n| n == "release");
    let mut args = vec!["build", "--lib", "--quiet"];
    if release {
        args.push("--release");
    }
    let status = Command::new(cargo())
        .args(&args)
        .current_dir(common::root())
        .status()
        .expect("running cargo build");
    assert!(status.success(), "cargo {args:?} failed");
    let lib = dir.join("libclfcert.a");
    assert!(lib.exists(), "{} missing", lib.display());
    lib
}

#[test]
fn c_example_compiles_links_and_runs() {
    let root = common::root();
    let dir = tempfile::tempdir().unwrap();
    let tmp = dir.path();
    let cert = common::mission_certificate("straight.toml");
    let lib = static_lib();
    let exe = tmp.join("monitor_c");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"])
        .arg("-I")
        .arg(root.join("include"))
        .arg(root.join("examples/monitor.c"))
        .arg(&lib)
        // The archive holds all of the z3 crate, some of whose functions name symbols
        // libz3 4.8.12 lacks; the monitor uses none of them and the linker drops them.
        .arg("-Wl,--gc-sections")
        .args([
            "-lz3",
            "-lmpfr",
            "-lgmp",
            "-lstdc++",
            "-lpthread",
            "-ldl",
            "-lm",
        ])
        .arg("-o")
        .arg(&exe)
        .output()
        .expect("running cc");
    assert!(
        out.status.success(),
        "cc failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(&exe)
        .arg(&cert)
        .arg(root.join("certificates/paper_car_2x6.json"))
        .arg(root.join("certificates/paper_car.toml"))
        .arg(root.join("paths/straight.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "C example failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.trim_end().ends_with("ok"), "{stdout}");
}
