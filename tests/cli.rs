//! The `clfcert` binary: exit codes, the JSON output deserialized into its typed structs,
//! JUnit, certificates and audit, and bad input (ripgrep's habits).
mod common;

use clfcert::report::CertifyReport;
use clfcert_cert::verdict::Verdict;
use clfcert_cert::{ConditionKind, sha256_hex};
use clfcert_check::AuditReport;
use common::path;
use std::process::Output;

const M6: &str = "certificates/paper_car_2x6.json";
const CAR: &str = "certificates/paper_car.toml";

use common::clfcert;

fn code(o: &Output) -> i32 {
    o.status.code().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn json(o: &Output) -> CertifyReport {
    serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stdout)))
}

#[test]
fn certified_model_exits_0_with_typed_json() {
    let o = clfcert(&["certify", M6, "--vehicle", CAR, "--json"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let r = json(&o);
    assert_eq!(r.verdict, Verdict::Certified);
    assert_eq!(r.claim, clfcert_cert::Claim::ClosedLoop);
    let names: Vec<ConditionKind> = r.conditions.iter().map(|c| c.name).collect();
    use ConditionKind::*;
    assert_eq!(
        names,
        vec![
            Decrease,
            Positivity,
            Roa,
            ControllerBound,
            ControllerDecrease
        ]
    );
    assert!(
        r.conditions
            .iter()
            .all(|c| c.verdict == Verdict::Certified && c.margin.is_some())
    );
    let d = &r.conditions[0];
    let [lo, hi] = d.margin.unwrap();
    assert!(lo <= hi && hi < 0.0);
    assert!(r.counterexample.is_none());
    assert_eq!(
        r.model_sha256,
        sha256_hex(&std::fs::read(path(M6)).unwrap())
    );
    assert!(r.v0[0] <= r.v0[1] && r.boxes > 0 && r.seconds > 0.0);
    assert_eq!(r.parameters.r_out, 0.8);
    // The raw JSON has the documented top-level keys.
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "verdict",
        "conditions",
        "counterexample",
        "V0",
        "boxes",
        "seconds",
        "model_sha256",
        "parameters",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
}

#[test]
fn refuted_model_exits_1_with_a_counterexample() {
    let o = clfcert(&[
        "certify",
        "certificates/paper_car_2x6.onnx",
        "--vehicle",
        CAR,
        "--max-steer",
        "0.3",
        "--json",
    ]);
    assert_eq!(code(&o), 1);
    let r = json(&o);
    assert_eq!(r.verdict, Verdict::Refuted);
    let c = r.counterexample.unwrap();
    assert_eq!(c.condition, ConditionKind::Decrease);
    assert!(c.value[0] >= 0.0, "the enclosure lies on the wrong side");
    assert_eq!(r.parameters.max_steer, 0.3);
}

#[test]
fn budget_exhaustion_exits_2_and_lists_open_boxes() {
    let o = clfcert(&[
        "certify",
        M6,
        "--vehicle",
        CAR,
        "--json",
        "--max-boxes",
        "20",
        "--conditions",
        "decrease",
    ]);
    assert_eq!(code(&o), 2);
    let r = json(&o);
    let d = &r.conditions[0];
    assert_eq!(d.verdict, Verdict::Inconclusive);
    assert_eq!(d.stopped, Some(clfcert::bnb::Stop::MaxBoxes));
    assert!(d.unresolved_count > 0 && !d.unresolved.is_empty());
    assert!(
        d.margin.is_none(),
        "no margin is claimed for an open condition"
    );
}

#[test]
fn human_report_and_junit() {
    let dir = tempfile::tempdir().unwrap();
    let junit = dir.path().join("r.xml");
    let o = clfcert(&[
        "certify",
        M6,
        "--vehicle",
        CAR,
        "--max-steer",
        "0.3",
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 1);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("verdict: REFUTED") && out.contains("counterexample (decrease)"),
        "{out}"
    );
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.starts_with("<?xml"));
    assert_eq!(x.matches("<testcase ").count(), 5);
    assert!(x.contains("<failure type=\"refuted\""));
    assert!(x.contains("name=\"positivity\""));
}

#[test]
fn certificate_round_trip_through_audit() {
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("c.json");
    let c = cert.to_str().unwrap();
    assert_eq!(
        code(&clfcert(&[
            "certify",
            M6,
            "--vehicle",
            CAR,
            "-q",
            "--certificate",
            c
        ])),
        0
    );
    let o = clfcert(&["audit", c, "--model", M6, "--vehicle", CAR, "--json"]);
    assert_eq!(code(&o), 0, "{}", String::from_utf8_lossy(&o.stdout));
    let a: AuditReport = serde_json::from_slice(&o.stdout).unwrap();
    assert!(a.valid && a.leaves_checked > 0);
    // Another vehicle, another model, a tampered certificate: invalid (exit 1), with reasons.
    let o = clfcert(&[
        "audit",
        c,
        "--model",
        M6,
        "--vehicle",
        CAR,
        "--wheelbase",
        "0.31",
    ]);
    assert_eq!(code(&o), 1);
    assert!(String::from_utf8_lossy(&o.stdout).contains("parameters"));
    let o = clfcert(&[
        "audit",
        c,
        "--model",
        "certificates/paper_car_2x16x16.json",
        "--vehicle",
        CAR,
    ]);
    assert_eq!(code(&o), 1);
    assert!(String::from_utf8_lossy(&o.stdout).contains("SHA-256"));
    let text = std::fs::read_to_string(&cert).unwrap();
    let bad = text.replacen("\"by\":\"mean_value\"", "\"by\":\"outside\"", 1);
    std::fs::write(&cert, bad).unwrap();
    let o = clfcert(&["audit", c, "--model", M6, "--vehicle", CAR]);
    assert_eq!(code(&o), 1);
    assert!(String::from_utf8_lossy(&o.stdout).contains("not proved disjoint"));
    std::fs::write(&cert, "{not json").unwrap();
    assert_eq!(
        code(&clfcert(&["audit", c, "--model", M6, "--vehicle", CAR])),
        65
    );
}

#[test]
fn usage_errors_exit_64() {
    assert_eq!(code(&clfcert(&["certify"])), 64);
    assert_eq!(
        code(&clfcert(&["certify", M6, "--vehicle", CAR, "--bogus"])),
        64
    );
    assert_eq!(
        code(&clfcert(&[
            "certify",
            M6,
            "--vehicle",
            CAR,
            "--conditions",
            "speed"
        ])),
        64
    );
    assert_eq!(
        code(&clfcert(&[
            "certify",
            M6,
            "--vehicle",
            CAR,
            "--min-width",
            "0"
        ])),
        64
    );
    assert_eq!(code(&clfcert(&["frobnicate"])), 64);
    assert_eq!(code(&clfcert(&["--help"])), 0);
    assert_eq!(code(&clfcert(&["--version"])), 0);
}

#[test]
fn bad_input_exits_65_naming_file_and_field_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cert = dir.path().join("never.json");
    let c = cert.to_str().unwrap();
    let v = dir.path().join("v.toml");
    let text = std::fs::read_to_string(path(CAR))
        .unwrap()
        .replace("speed = 0.5", "speed = -0.5");
    std::fs::write(&v, text).unwrap();
    let o = clfcert(&[
        "certify",
        M6,
        "--vehicle",
        v.to_str().unwrap(),
        "--certificate",
        c,
    ]);
    assert_eq!(code(&o), 65);
    let e = stderr(&o);
    assert!(
        e.contains("v.toml") && e.contains("vehicle.speed") && e.contains("> 0"),
        "{e}"
    );
    assert!(!cert.exists());
    let o = clfcert(&["certify", "no/such/model.onnx", "--vehicle", CAR]);
    assert_eq!(code(&o), 65);
    assert!(stderr(&o).contains("no/such/model.onnx"));
    let o = clfcert(&["certify", "tests/data/onnx/bad_conv.onnx", "--vehicle", CAR]);
    assert_eq!(code(&o), 65);
    assert!(stderr(&o).contains("\"Conv\""));
    let o = clfcert(&["certify", M6, "--vehicle", CAR, "--curvature", "2"]);
    assert_eq!(code(&o), 65);
    assert!(stderr(&o).contains("--curvature"), "{}", stderr(&o));
    let o = clfcert(&["certify", M6, "--vehicle", CAR, "--controller", "1,x"]);
    assert_eq!(code(&o), 65);
    // An unwritable certificate path is exit 73 (cannot create output), one message.
    let o = clfcert(&[
        "certify",
        M6,
        "--vehicle",
        CAR,
        "--certificate",
        "README.md/c.json",
    ]);
    assert_eq!(code(&o), 73);
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
}

/// The audit reads its certificate beside the model and vehicle files (on two threads); the
/// error it reports is still the first in that order: certificate, model, vehicle.
#[test]
fn an_audit_reports_the_first_unreadable_input() {
    let cert = "certificates/paper_car_2x6.cert.json";
    let cases = [
        (
            ["no/cert.json", "no/model.json", "no/car.toml"],
            "no/cert.json",
        ),
        ([cert, "no/model.json", "no/car.toml"], "no/model.json"),
        ([cert, M6, "no/car.toml"], "no/car.toml"),
    ];
    for ([c, m, v], named) in cases {
        let o = clfcert(&["audit", c, "--model", m, "--vehicle", v]);
        assert_eq!(code(&o), 65, "{named}");
        let e = stderr(&o);
        assert!(e.contains(named) && e.lines().count() == 1, "{named}: {e}");
    }
}

/// Regression (issue 15): an unwritable --certificate, --plot or --report is exit 73 with one
/// message naming the path, in every command that writes one.
#[test]
fn regression_unwritable_outputs_are_exit_73() {
    // Under a regular file: not creatable even by root.
    let bad = "README.md/out";
    for args in [
        vec!["certify", M6, "--vehicle", CAR, "--certificate", bad],
        vec![
            "analyze",
            M6,
            "--vehicle",
            CAR,
            "--no-direct",
            "--no-disturbance",
            "--plot",
            bad,
        ],
        vec![
            "analyze",
            M6,
            "--vehicle",
            CAR,
            "--no-direct",
            "--no-disturbance",
            "--certificate",
            bad,
        ],
        vec![
            "mission",
            "paths/circle.toml",
            "--model",
            M6,
            "--vehicle",
            CAR,
            "--certificate",
            bad,
        ],
        vec![
            "mission",
            "paths/circle.toml",
            "--model",
            M6,
            "--vehicle",
            CAR,
            "--plot",
            "README.md/out.svg",
        ],
    ] {
        let o = clfcert(&args);
        assert_eq!(code(&o), 73, "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("README.md/out") && e.lines().count() == 1,
            "{args:?}: {e}"
        );
    }
}

/// Regression (issue 15): physically meaningless parameters were accepted silently; they are
/// rejected naming the key, the value and the plausible range.
#[test]
fn regression_implausible_parameters_are_rejected() {
    let base = std::fs::read_to_string(common::path(CAR)).unwrap();
    for (from, to, key) in [
        ("speed = 0.5", "speed = 1e300", "vehicle.speed"),
        ("wheelbase = 0.3", "wheelbase = 1e-300", "vehicle.wheelbase"),
        ("r_out = 0.8", "r_out = 1e6", "region.r_out"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let v = dir.path().join("v.toml");
        std::fs::write(&v, base.replace(from, to)).unwrap();
        let o = clfcert(&["certify", M6, "--vehicle", v.to_str().unwrap()]);
        assert_eq!(code(&o), 65);
        let e = stderr(&o);
        assert!(e.contains(key) && e.contains("plausible range"), "{e}");
    }
    let o = clfcert(&["certify", M6, "--vehicle", CAR, "--speed", "1e300"]);
    assert_eq!(code(&o), 65);
    assert!(stderr(&o).contains("plausible"), "{}", stderr(&o));
    // A number where a range is allowed, given as a string: the message says what is expected.
    let dir = tempfile::tempdir().unwrap();
    let v = dir.path().join("v.toml");
    std::fs::write(&v, base.replace("speed = 0.5", "speed = \"fast\"")).unwrap();
    let o = clfcert(&["certify", M6, "--vehicle", v.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("expected a number or [lo, hi]"),
        "{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("untagged"));
}

/// Regression (issue 15): a UTF-8 byte-order mark is skipped the same way in every text
/// format (it broke JSON models, certificates and CSV headers, and TOML accepted it).
#[test]
fn regression_a_byte_order_mark_is_skipped_everywhere() {
    let dir = tempfile::tempdir().unwrap();
    let bom = |src: &str, name: &str| {
        let p = dir.path().join(name);
        let mut b = b"\xef\xbb\xbf".to_vec();
        b.extend(std::fs::read(common::path(src)).unwrap());
        std::fs::write(&p, b).unwrap();
        p.to_str().unwrap().to_string()
    };
    let m = bom(M6, "m.json");
    let v = bom(CAR, "v.toml");
    assert_eq!(code(&clfcert(&["certify", &m, "--vehicle", &v, "-q"])), 0);
    let c = bom("certificates/paper_car_2x6.cert.json", "c.json");
    assert_eq!(
        code(&clfcert(&["audit", &c, "--model", M6, "--vehicle", CAR])),
        0
    );
    for p in [
        "paths/circle.toml",
        "paths/waypoints_s_curve.csv",
        "paths/track_oval.csv",
    ] {
        let name = p.rsplit('/').next().unwrap();
        let f = bom(p, name);
        let o = clfcert(&[
            "mission",
            &f,
            "--model",
            M6,
            "--vehicle",
            CAR,
            "--no-monitor",
        ]);
        assert_eq!(code(&o), 0, "{p}: {}", stderr(&o));
    }
}

#[test]
fn overrides_and_controller_flags() {
    let o = clfcert(&["certify", M6, "--vehicle", CAR, "--json", "--no-controller"]);
    let r = json(&o);
    assert_eq!(r.conditions.len(), 3);
    assert!(r.controller.is_none());
    let o = clfcert(&[
        "certify",
        M6,
        "--vehicle",
        CAR,
        "--json",
        "--controller",
        "-0.4,-0.8",
        "--speed",
        "0.4,0.6",
    ]);
    let r = json(&o);
    assert_eq!(r.controller.unwrap().k, [-0.4, -0.8]);
    assert_eq!(r.parameters.speed.lo, 0.4);
    assert_eq!(r.verdict, Verdict::Certified, "speed only scales D");
}

/// Regression: the same leaves whatever the thread count (determinism of the search).
#[test]
fn certificates_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.json");
    let b = dir.path().join("b.json");
    let m = "certificates/paper_car_2x16x16.json";
    assert_eq!(
        code(&clfcert(&[
            "certify",
            m,
            "--vehicle",
            CAR,
            "-q",
            "--threads",
            "1",
            "--certificate",
            a.to_str().unwrap()
        ])),
        0
    );
    assert_eq!(
        code(&clfcert(&[
            "certify",
            m,
            "--vehicle",
            CAR,
            "-q",
            "--threads",
            "3",
            "--certificate",
            b.to_str().unwrap()
        ])),
        0
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}
