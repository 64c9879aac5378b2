//! The committed C header is what cbindgen generates from the current source of the C ABI
//! (`crates/monitor/src/ffi.rs`; CI runs this: a stale header fails). `CLFCERT_BLESS=1`
//! rewrites it. A host check: cbindgen is not built for the cross targets.
#![cfg(target_arch = "x86_64")]
mod common;

#[test]
fn committed_header_is_current() {
    let crate_dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).unwrap();
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_src(crate_dir.join("src/ffi.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut out);
    let generated = String::from_utf8(out).unwrap();
    let file = common::repo("include/clfcert_monitor.h");
    if std::env::var_os("CLFCERT_BLESS").is_some() {
        std::fs::write(&file, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(
        committed == generated,
        "include/clfcert_monitor.h is stale: run `CLFCERT_BLESS=1 cargo test --release -p clfcert-monitor --test header`"
    );
}
