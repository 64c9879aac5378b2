//! `clfcert gate`: every shipped model has a certified certificate that re-verifies against
//! the current files (what CI enforces); a tampered model, an unlisted model and a broken
//! manifest fail, naming the file.
mod common;

use clfcert::gate::{GateReport, gate};
use std::path::Path;
use std::process::Command;

fn copy_dir(from: &Path, to: &Path) {
    for f in std::fs::read_dir(from).unwrap().flatten() {
        if f.file_type().unwrap().is_file() {
            std::fs::copy(f.path(), to.join(f.file_name())).unwrap();
        }
    }
}

#[test]
fn the_shipped_certificates_pass_the_gate() {
    let r = gate(&common::path("certificates"), None).unwrap();
    assert!(r.ok, "{r:#?}");
    assert!(r.unlisted.is_empty());
    assert!(r.models.len() >= 6);
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args(["gate", "--json"])
        .arg(common::path("certificates"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let typed: GateReport = serde_json::from_slice(&out.stdout).unwrap();
    assert!(typed.ok);
}

#[test]
fn tampered_unlisted_and_unreadable_fail_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&common::path("certificates"), dir.path());
    // Drop the slow big models from the copy (they are checked above): their manifest
    // entries and every file of theirs.
    let slow = [
        "paper_car_2x64x64",
        "trained_2x64x64x64",
        "trained_2x128x128",
    ];
    let manifest = std::fs::read_to_string(dir.path().join("manifest.toml")).unwrap();
    let entries: Vec<&str> = manifest.split("[[model]]").collect();
    let kept: Vec<&str> = entries
        .iter()
        .copied()
        .filter(|e| !slow.iter().any(|s| e.contains(&format!("\"{s}.json\""))))
        .collect();
    std::fs::write(dir.path().join("manifest.toml"), kept.join("[[model]]")).unwrap();
    for f in std::fs::read_dir(dir.path()).unwrap() {
        let f = f.unwrap().path();
        let name = f.file_name().unwrap().to_str().unwrap().to_string();
        if slow.iter().any(|s| name.starts_with(&format!("{s}."))) {
            std::fs::remove_file(&f).unwrap();
        }
    }
    assert!(gate(dir.path(), None).unwrap().ok);
    // A weight changed in the last digit: the hash no longer matches.
    let m = dir.path().join("trained_2x6.json");
    let text = std::fs::read_to_string(&m).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let w = v["layers"][0]["weight"][0][0].as_f64().unwrap();
    v["layers"][0]["weight"][0][0] = serde_json::json!(w * (1.0 + 1e-12));
    std::fs::write(&m, serde_json::to_string(&v).unwrap()).unwrap();
    let r = gate(dir.path(), None).unwrap();
    assert!(!r.ok);
    let bad: Vec<_> = r.models.iter().filter(|m| !m.ok).collect();
    assert_eq!(bad.len(), 1, "{bad:#?}");
    assert_eq!(bad[0].model, "trained_2x6.json");
    assert!(
        bad[0].problems.iter().any(|p| p.contains("trained_2x6")),
        "{bad:#?}"
    );
    std::fs::write(&m, text).unwrap();
    // An ONNX export that is not the same network.
    std::fs::copy(
        dir.path().join("paper_car_2x6.onnx"),
        dir.path().join("trained_2x6.onnx"),
    )
    .unwrap();
    let r = gate(dir.path(), None).unwrap();
    assert!(!r.ok);
    assert!(
        r.models
            .iter()
            .any(|m| m.problems.iter().any(|p| p.contains("trained_2x6.onnx")))
    );
    // A model nobody listed.
    std::fs::copy(
        common::path("certificates/trained_2x6.onnx"),
        dir.path().join("trained_2x6.onnx"),
    )
    .unwrap();
    std::fs::copy(
        dir.path().join("paper_car_2x6.json"),
        dir.path().join("new_model.json"),
    )
    .unwrap();
    let junit = dir.path().join("gate.xml");
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .arg("gate")
        .arg(dir.path())
        .arg("--junit")
        .arg(&junit)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("new_model.json") && text.contains("FAILED"),
        "{text}"
    );
    // The same result as JUnit XML: one case per model, the unlisted file a failure.
    let xml = std::fs::read_to_string(&junit).unwrap();
    std::fs::remove_file(&junit).unwrap();
    let cases = xml.matches("<testcase ").count();
    assert!(cases >= 2 && xml.contains("failures=\"1\""), "{xml}");
    assert!(xml.contains("name=\"new_model.json\"") && xml.contains("not listed in manifest.toml"));
    std::fs::remove_file(dir.path().join("new_model.json")).unwrap();
    assert!(gate(dir.path(), None).unwrap().ok);
    // Regression (review): an unlisted model is found whatever its name.
    for (name, from) in [
        ("UNCERTIFIED.ONNX", "paper_car_2x6.onnx"),
        ("no_extension", "paper_car_2x6.onnx"),
        ("sneaky.cert.json", "paper_car_2x6.json"),
    ] {
        let f = dir.path().join(name);
        std::fs::copy(dir.path().join(from), &f).unwrap();
        let r = gate(dir.path(), None).unwrap();
        assert_eq!(r.unlisted, vec![name.to_string()], "{name}");
        std::fs::remove_file(&f).unwrap();
    }
    // Regression (review): a JSON export with another linear law is not the same model.
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("trained_2x6.json")).unwrap(),
    )
    .unwrap();
    v["controller"]["k"][0] = serde_json::json!(-0.1);
    std::fs::write(dir.path().join("other_law.json"), v.to_string()).unwrap();
    let manifest = std::fs::read_to_string(dir.path().join("manifest.toml")).unwrap();
    let with_export = manifest.replace(
        "exports = [\"trained_2x6.onnx\"]",
        "exports = [\"trained_2x6.onnx\", \"other_law.json\"]",
    );
    assert_ne!(with_export, manifest);
    std::fs::write(dir.path().join("manifest.toml"), &with_export).unwrap();
    let r = gate(dir.path(), None).unwrap();
    assert!(!r.ok);
    assert!(
        r.models
            .iter()
            .any(|m| m.problems.iter().any(|p| p.contains("other_law.json")))
    );
    // Regression (review): entries outside the directory are refused.
    std::fs::write(
        dir.path().join("manifest.toml"),
        manifest.replace(
            "model = \"trained_2x6.json\"",
            "model = \"../trained_2x6.json\"",
        ),
    )
    .unwrap();
    assert!(gate(dir.path(), None).is_err());
    // A broken manifest: bad input.
    std::fs::write(dir.path().join("manifest.toml"), "[[model]]\nmodel = 3\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .arg("gate")
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(65));
    assert!(String::from_utf8_lossy(&out.stderr).contains("manifest.toml"));
}

/// Regression (a review, 2026-12-25): the gate passed a partial certificate (one shard of a
/// split proof), whose verdicts are about its own boxes only; green must mean the claim.
#[test]
fn regression_a_shard_does_not_pass_the_gate() {
    let dir = tempfile::tempdir().unwrap();
    for f in ["paper_car_2x6.json", "paper_car.toml"] {
        std::fs::copy(
            common::path(&format!("certificates/{f}")),
            dir.path().join(f),
        )
        .unwrap();
    }
    let part = dir.path().join("part.cert.json");
    let o = common::clfcert(&[
        "certify",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car.toml",
        "--claim",
        "invariance",
        "--shard",
        "1/2",
        "-q",
        "--certificate",
        part.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(
        dir.path().join("manifest.toml"),
        "[[model]]\nmodel = \"paper_car_2x6.json\"\nvehicle = \"paper_car.toml\"\n\
         certificate = \"part.cert.json\"\nrequire = \"invariance\"\n",
    )
    .unwrap();
    let r = gate(dir.path(), None).unwrap();
    assert!(!r.ok, "{r:#?}");
    assert!(
        r.models[0].problems.iter().any(|p| p.contains("one shard")),
        "{r:#?}"
    );
}
