//! The fixture of the monitor crate's own tests (which run on aarch64 too, where the prover
//! cannot): the circle mission's certificate and its monitor images, made here with the
//! prover and checked to be current. `CLFCERT_BLESS=1 cargo test --test monitor_fixture`
//! writes them again.
mod common;

use common::clfcert;

#[test]
fn the_monitor_fixture_is_current() {
    let data = common::path("crates/monitor/tests/data");
    let tmp = tempfile::tempdir().unwrap();
    let cert = tmp.path().join("circle.cert.json");
    let (model, car, path) = (
        "certificates/paper_car_2x6.json",
        "certificates/paper_car.toml",
        "paths/circle.toml",
    );
    let o = clfcert(&[
        "mission",
        path,
        "--model",
        model,
        "--vehicle",
        car,
        "--certificate",
        cert.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let image = |name: &str, key: Option<&str>| {
        let out = tmp.path().join(name);
        let mut args = vec![
            "monitor-image",
            cert.to_str().unwrap(),
            "--model",
            model,
            "--vehicle",
            car,
            "--path",
            path,
            "-o",
            out.to_str().unwrap(),
        ];
        if let Some(k) = key {
            args.extend(["--signing-key", k]);
        }
        let o = clfcert(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let key = data.join("test.image.key");
    let made = [
        cert.clone(),
        image("circle.image.json", None),
        image("circle.signed.image.json", Some(key.to_str().unwrap())),
    ];
    for f in made {
        let name = f.file_name().unwrap();
        let committed = data.join(name);
        let fresh = std::fs::read(&f).unwrap();
        if std::env::var_os("CLFCERT_BLESS").is_some() {
            std::fs::write(&committed, &fresh).unwrap();
        }
        assert!(
            std::fs::read(&committed).ok() == Some(fresh),
            "{} is stale: run CLFCERT_BLESS=1 cargo test --release --test monitor_fixture",
            committed.display()
        );
    }
}
