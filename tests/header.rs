//! The committed C header is what cbindgen generates from the current source of the C ABI
//! (`src/monitor/ffi.rs`; CI runs this: a stale header fails). `CLFCERT_BLESS=1` rewrites it.
mod common;

#[test]
fn committed_header_is_current() {
    let root = common::root();
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).unwrap();
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_src(root.join("src/monitor/ffi.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut out);
    let generated = String::from_utf8(out).unwrap();
    let file = root.join("include/clfcert.h");
    if std::env::var_os("CLFCERT_BLESS").is_some() {
        std::fs::create_dir_all(root.join("include")).unwrap();
        std::fs::write(&file, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(
        committed == generated,
        "include/clfcert.h is stale: run `CLFCERT_BLESS=1 cargo test --release --test header`"
    );
}
