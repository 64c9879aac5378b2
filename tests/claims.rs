//! What "certified" means: a certificate states its claim, and `audit` and `gate` accept it
//! only with every condition the claim needs present and proved. Every single-condition
//! deletion, an empty claim, a claim edited to fewer conditions, a positivity-only
//! certificate of a model whose decrease is refuted: each rejected.
mod common;

use clfcert::gate::gate;
use clfcert_cert::{Certificate, Claim, ConditionKind, Verdict};
use clfcert_check::{Fault, Inputs, Place, audit};
use clfcert_input::certificate::load_certificate;
use common::{path, shipped};
use std::path::Path;

use common::clfcert;

fn shipped_cert() -> (
    Certificate,
    clfcert_input::model::Model,
    clfcert_cert::Params,
) {
    let cert = load_certificate(&path("certificates/paper_car_2x6.cert.json")).unwrap();
    let m = shipped("paper_car_2x6.json");
    let p = clfcert_input::vehicle::load_vehicle(&path("certificates/paper_car.toml")).unwrap();
    (cert, m, p)
}

/// A gate directory holding the 2-6-1 with `cert` as its certificate and `require` in its
/// manifest entry (none: the default).
fn gate_dir(cert: &str, vehicle: &str, require: Option<&str>) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        path("certificates/paper_car_2x6.json"),
        dir.path().join("m.json"),
    )
    .unwrap();
    std::fs::write(dir.path().join("v.toml"), vehicle).unwrap();
    std::fs::write(dir.path().join("m.cert.json"), cert).unwrap();
    let require = require
        .map(|r| format!("require = \"{r}\"\n"))
        .unwrap_or_default();
    std::fs::write(
        dir.path().join("manifest.toml"),
        format!("[[model]]\nmodel = \"m.json\"\nvehicle = \"v.toml\"\ncertificate = \"m.cert.json\"\n{require}"),
    )
    .unwrap();
    dir
}

fn paper_vehicle() -> String {
    std::fs::read_to_string(path("certificates/paper_car.toml")).unwrap()
}

#[test]
fn every_single_condition_deletion_is_rejected_by_audit_and_gate() {
    let (cert, m, p) = shipped_cert();
    assert_eq!(cert.claim, Claim::ClosedLoop);
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(r.valid && r.claim_holds, "{:?}", r.problems);
    for k in ConditionKind::ALL {
        let mut c = cert.clone();
        c.conditions.retain(|x| x.name != k);
        let r = audit(&c, &Inputs::new(&m, &p, m.controller));
        assert!(
            !r.valid && !r.claim_holds,
            "deleting {} still audits valid",
            k.name()
        );
        assert!(
            r.problems
                .iter()
                .any(|x| x.at == Place::Claim && x.fault == Fault::Missing { condition: k }),
            "{:?}",
            r.problems
        );
        assert!(r.problems.iter().any(|x| x.to_string()
            == format!("claim: condition {} missing: the claim needs it", k.name())));
        let dir = gate_dir(&c.to_json(), &paper_vehicle(), Some("closed_loop"));
        let g = gate(dir.path(), None).unwrap();
        assert!(!g.ok, "the gate passes without {}", k.name());
        assert!(
            g.models[0]
                .problems
                .iter()
                .any(|x| x.contains(&format!("condition {} missing", k.name()))),
            "{:?}",
            g.models[0].problems
        );
        // The CLI: exit 1, "condition X missing" in the output.
        let f = dir.path().join("m.cert.json");
        let v = dir.path().join("v.toml");
        let o = clfcert(&[
            "audit",
            f.to_str().unwrap(),
            "--model",
            "certificates/paper_car_2x6.json",
            "--vehicle",
            v.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&o.stdout)
        );
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            out.contains(&format!("condition {} missing", k.name())) && out.contains("INVALID")
        );
    }
}

#[test]
fn an_empty_claim_certifies_nothing() {
    let (cert, m, p) = shipped_cert();
    let mut c = cert.clone();
    c.claim = Claim::Conditions(vec![]);
    c.conditions.clear();
    let r = audit(&c, &Inputs::new(&m, &p, m.controller));
    assert!(!r.valid && !r.claim_holds);
    assert!(r.problems.iter().any(|x| x.fault == Fault::EmptyClaim));
    // A named claim with no conditions at all: each one missing.
    let mut c = cert.clone();
    c.conditions.clear();
    let r = audit(&c, &Inputs::new(&m, &p, m.controller));
    let missing = r
        .problems
        .iter()
        .filter(|x| matches!(x.fault, Fault::Missing { .. }))
        .count();
    assert_eq!(missing, 5);
    assert!(!r.valid);
}

#[test]
fn a_claim_edited_down_or_a_condition_listed_twice_is_invalid() {
    let (cert, m, p) = shipped_cert();
    // The claim names fewer conditions than the certificate lists.
    let mut c = cert.clone();
    c.claim = Claim::Invariance;
    let r = audit(&c, &Inputs::new(&m, &p, m.controller));
    assert!(!r.valid);
    assert!(r.problems.iter().any(|x| x.fault
        == Fault::Unclaimed {
            condition: ConditionKind::ControllerBound
        }));
    // A condition listed twice.
    let mut c = cert.clone();
    let d = c.conditions[0].clone();
    c.conditions.push(d);
    let r = audit(&c, &Inputs::new(&m, &p, m.controller));
    assert!(!r.valid);
    assert!(
        r.problems
            .iter()
            .any(|x| matches!(x.fault, Fault::Duplicate { .. }))
    );
}

#[test]
fn a_positivity_only_certificate_of_a_refuted_model_fails_the_gate() {
    // With a 0.5 rad steering limit the 2-6-1's decrease condition is refuted, but V > 0 on
    // A still holds: a certificate of positivity alone is valid, and certifies only that.
    let vehicle = paper_vehicle().replace("max_steer = 0.7853981633974483", "max_steer = 0.5");
    assert_ne!(vehicle, paper_vehicle());
    let dir = tempfile::tempdir().unwrap();
    let v = dir.path().join("v.toml");
    std::fs::write(&v, &vehicle).unwrap();
    let c = dir.path().join("pos.json");
    let (vs, cs) = (v.to_str().unwrap(), c.to_str().unwrap());
    let m6 = "certificates/paper_car_2x6.json";
    let plain = clfcert(&["certify", m6, "--vehicle", vs, "-q"]);
    assert_eq!(
        plain.status.code(),
        Some(1),
        "decrease must be refuted here"
    );
    let o = clfcert(&[
        "certify",
        m6,
        "--vehicle",
        vs,
        "--conditions",
        "positivity",
        "-q",
        "--certificate",
        cs,
    ]);
    assert_eq!(o.status.code(), Some(0));
    let cert = load_certificate(&c).unwrap();
    assert_eq!(
        cert.claim,
        Claim::Conditions(vec![ConditionKind::Positivity])
    );
    assert_eq!(cert.verdict, Verdict::Certified);
    // audit: a valid record of what it claims, positivity, and nothing more.
    let o = clfcert(&["audit", cs, "--model", m6, "--vehicle", vs]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("claim positivity holds"));
    // The gate needs invariance by default: it fails and names what is missing.
    let text = std::fs::read_to_string(&c).unwrap();
    let g = gate(gate_dir(&text, &vehicle, None).path(), None).unwrap();
    assert!(!g.ok);
    let problems = g.models[0].problems.join("\n");
    assert!(
        problems.contains("requires invariance (missing: decrease, roa)"),
        "{problems}"
    );
    let o = clfcert(&[
        "gate",
        gate_dir(&text, &vehicle, None).path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    // Asked for positivity only, the gate passes it.
    assert!(
        gate(gate_dir(&text, &vehicle, Some("positivity")).path(), None)
            .unwrap()
            .ok
    );
}

#[test]
fn the_manifest_names_the_claim_and_a_bad_one_is_an_input_error() {
    let text = std::fs::read_to_string(path("certificates/paper_car_2x6.cert.json")).unwrap();
    assert!(
        gate(
            gate_dir(&text, &paper_vehicle(), Some("closed_loop")).path(),
            None
        )
        .unwrap()
        .ok
    );
    assert!(
        gate(
            gate_dir(&text, &paper_vehicle(), Some("invariance")).path(),
            None
        )
        .unwrap()
        .ok
    );
    let e = gate(
        gate_dir(&text, &paper_vehicle(), Some("everything")).path(),
        None,
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("require") && e.to_string().contains("everything"),
        "{e}"
    );
    let shipped = std::fs::read_to_string(path("certificates/manifest.toml")).unwrap();
    assert!(shipped.contains("require = \"closed_loop\""));
}

#[test]
fn a_shard_never_holds_its_claim() {
    let dir = tempfile::tempdir().unwrap();
    let part = dir.path().join("p.json");
    let o = clfcert(&[
        "certify",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--shard",
        "1/2",
        "-q",
        "--certificate",
        part.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, m, p) = shipped_cert();
    let c = load_certificate(&part).unwrap();
    let r = audit(&c, &Inputs::new(&m, &p, m.controller));
    assert!(r.valid && r.partial && !r.claim_holds);
}

#[test]
fn certify_writes_the_claim_it_was_asked_for() {
    let dir = tempfile::tempdir().unwrap();
    let c = dir.path().join("c.json");
    let cs = c.to_str().unwrap();
    let m6 = "certificates/paper_car_2x6.json";
    let car = "certificates/paper_car.toml";
    let run = |extra: &[&str]| {
        let mut a = vec!["certify", m6, "--vehicle", car, "-q", "--certificate", cs];
        a.extend_from_slice(extra);
        clfcert(&a)
    };
    assert!(run(&["--claim", "invariance"]).status.success());
    assert_eq!(
        load_certificate(Path::new(cs)).unwrap().claim,
        Claim::Invariance
    );
    assert!(run(&[]).status.success());
    assert_eq!(
        load_certificate(Path::new(cs)).unwrap().claim,
        Claim::ClosedLoop
    );
    assert_eq!(
        run(&["--claim", "invariance", "--conditions", "decrease"])
            .status
            .code(),
        Some(64)
    );
    assert_eq!(run(&["--claim", "most"]).status.code(), Some(64));
    assert_eq!(
        run(&["--conditions", "decrease,bogus"]).status.code(),
        Some(64)
    );
}
