//! The prover's side of the runtime monitor (the monitor itself is the crate
//! `clfcert-monitor`, which runs on the car): build one from a certificate after a full audit
//! with the independent checker, and write the monitor image from which the car builds one
//! without the checker (docs/monitor.md, "Construction").

use clfcert_cert::{Certificate, Claim, Params};
use clfcert_check::{Inputs, audit};
use clfcert_input::model::Model;
use clfcert_input::path::Path;
use clfcert_monitor::image::{Files, Image};
use clfcert_monitor::{Config, Guard, Monitor, MonitorError};
use ed25519_dalek::SigningKey;

/// Audits `cert` fully (every leaf, every figure, the mission section against `path`) and
/// requires it to hold the invariance claim; returns what the audit found, in words.
pub fn audit_for_monitor(
    cert: &Certificate,
    model: &Model,
    params: &Params,
    path: Option<&Path>,
) -> Result<String, MonitorError> {
    let inputs = Inputs {
        path,
        ..Inputs::new(model, params, model.controller)
    };
    let report = audit(cert, &inputs);
    if report.claim_holds && cert.claim.includes(&Claim::Invariance) {
        return Ok(format!(
            "valid: the claim {} holds ({} leaves re-verified{})",
            cert.claim,
            report.leaves_checked,
            if cert.mission.is_some() {
                "; mission section re-verified"
            } else {
                ""
            }
        ));
    }
    let mut why: Vec<String> = report.all_problems().map(|p| p.to_string()).collect();
    if !cert.claim.includes(&Claim::Invariance) {
        why.push(format!(
            "the certificate's claim {} does not include invariance",
            cert.claim
        ));
    }
    if report.mission_unchecked {
        why.push("a mission certificate needs its path file".into());
    }
    if report.smt_unchecked > 0 {
        why.push(format!(
            "{} leaves closed by z3 cannot be re-checked here",
            report.smt_unchecked
        ));
    }
    if why.is_empty() {
        why.push(format!("verdict {}", cert.verdict));
    }
    Err(MonitorError::InvalidCertificate(why.join("; ")))
}

/// A monitor for `cert`, which must pass a full audit against `model`, `params` and — for a
/// mission certificate — `path`.
pub fn build(
    cert: &Certificate,
    model: &Model,
    params: &Params,
    path: Option<&Path>,
    config: Config,
) -> Result<Monitor, MonitorError> {
    audit_for_monitor(cert, model, params, path)?;
    Monitor::new(model.network.clone(), Guard::from_audited(cert)?, config)
}

/// The monitor image of `cert` after a full audit: it binds the certificate, the model, the
/// path and the configuration by the SHA-256 of `files` and the network parsed from the
/// model, and is signed with the station's `key` if one is given. The configuration is
/// parsed and must be valid.
pub fn image(
    cert: &Certificate,
    model: &Model,
    params: &Params,
    path: Option<&Path>,
    files: &Files,
    key: Option<&SigningKey>,
) -> Result<Image, MonitorError> {
    let audit = audit_for_monitor(cert, model, params, path)?;
    let mut img = Image::new(audit, files, model.network.digest());
    if let Some(k) = key {
        img.sign(k);
    }
    // The car will build exactly this monitor: it must build here too.
    Monitor::from_image(&img, files, key.map(|k| k.verifying_key()).as_ref())?;
    Ok(img)
}
