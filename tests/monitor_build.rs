//! Where the checker is at hand, a monitor is built only after a full audit
//! (`clfcert::monitor::build`), and `clfcert monitor-image` writes an image only for a
//! certificate that passes it.
mod common;

use clfcert_monitor::{Config, MonitorError};

#[test]
fn a_certificate_that_does_not_audit_builds_no_monitor() {
    let f = common::mission_fixture("circle.toml");
    let ok = clfcert::monitor::build(
        &f.cert,
        &f.model,
        &f.params,
        Some(&f.path),
        Config::default(),
    );
    assert!(ok.is_ok());
    let other = common::shipped("paper_car_2x16x16.json");
    let e = clfcert::monitor::build(&f.cert, &other, &f.params, Some(&f.path), Config::default());
    assert!(matches!(e, Err(MonitorError::InvalidCertificate(ref s)) if s.contains("SHA-256")));
    // Without the path of a mission certificate.
    let e = clfcert::monitor::build(&f.cert, &f.model, &f.params, None, Config::default());
    assert!(matches!(e, Err(MonitorError::InvalidCertificate(ref s)) if s.contains("path")));
    // An edited level.
    let mut c = f.cert.clone();
    c.mission.as_mut().unwrap().c_m = 0.6;
    let e = clfcert::monitor::build(&c, &f.model, &f.params, Some(&f.path), Config::default());
    assert!(matches!(e, Err(MonitorError::InvalidCertificate(_))));
    // A claim for less than invariance (the positivity condition dropped).
    let mut c = f.cert.clone();
    c.conditions
        .retain(|k| k.name != clfcert_cert::ConditionKind::Positivity);
    c.claim = clfcert_cert::Claim::Conditions(vec![
        clfcert_cert::ConditionKind::Decrease,
        clfcert_cert::ConditionKind::Roa,
    ]);
    let e = clfcert::monitor::build(&c, &f.model, &f.params, Some(&f.path), Config::default());
    assert!(matches!(e, Err(MonitorError::InvalidCertificate(ref s)) if s.contains("invariance")));
    // A bad configuration.
    let cfg = Config {
        dt_max: -1.0,
        ..Config::default()
    };
    let e = clfcert::monitor::build(&f.cert, &f.model, &f.params, Some(&f.path), cfg);
    assert!(matches!(e, Err(MonitorError::Config(ref s)) if s.contains("dt_max")));
}

#[test]
fn monitor_image_refuses_a_certificate_that_does_not_audit() {
    let data = common::path("crates/monitor/tests/data");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("i.json");
    let o = common::clfcert(&[
        "monitor-image",
        data.join("circle.cert.json").to_str().unwrap(),
        "--model",
        "certificates/paper_car_2x16x16.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--path",
        "paths/circle.toml",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!out.exists(), "nothing written");
    assert!(String::from_utf8_lossy(&o.stderr).contains("no image"));
}
