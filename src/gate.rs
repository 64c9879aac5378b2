//! `clfcert gate DIR`: the CI gate over a directory of shipped models.
//!
//! `DIR/manifest.toml` lists every model with its vehicle file and certificate:
//!
//! ```toml
//! [[model]]
//! model = "paper_car_2x6.json"
//! vehicle = "paper_car.toml"
//! certificate = "paper_car_2x6.cert.json"
//! exports = ["paper_car_2x6.onnx"]   # other files of the same network (optional)
//! require = "invariance"              # the claim it must carry (the default)
//! ```
//!
//! The gate passes when every entry's certificate re-verifies with the independent checker
//! against the current model and vehicle files (hashes, every leaf, every figure) with the
//! verdict `certified`, certifies a claim that includes the entry's `require` (`invariance`:
//! decrease, positivity, roa; `closed_loop`: those and the two controller conditions; or a
//! comma-separated list), every export parses to exactly the same network (and, when it stores
//! one, the same linear law), and every file of the directory that the manifest does not name
//! fails to read as a model (whatever its name: the readers also go by content). Entries are
//! plain file names, each model listed once. Each failure names the file and the problem.

use clfcert_cert::{Claim, Verdict};
use clfcert_check::{Inputs, audit};
use clfcert_input::error::InputError;
use clfcert_input::model::load_model;
use clfcert_input::vehicle::load_vehicle;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    model: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    model: String,
    vehicle: String,
    certificate: String,
    #[serde(default)]
    exports: Vec<String>,
    /// The claim the certificate must carry: `invariance` (the default), `closed_loop`, or a
    /// comma-separated list of conditions.
    #[serde(default)]
    require: Option<String>,
}

/// The gate's finding for one model.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ModelReport {
    pub model: String,
    pub ok: bool,
    pub verdict: Option<Verdict>,
    pub problems: Vec<String>,
    pub seconds: f64,
}

/// The gate's report.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GateReport {
    pub ok: bool,
    pub models: Vec<ModelReport>,
    /// Model files of the directory the manifest does not list.
    pub unlisted: Vec<String>,
}

/// Runs the gate on `dir`, every audit within `deadline` (a model whose audit it cuts short
/// fails); an unreadable manifest is an input error.
pub fn gate(dir: &Path, deadline: Option<Instant>) -> Result<GateReport, InputError> {
    let mpath = dir.join("manifest.toml");
    let text = std::fs::read_to_string(&mpath)
        .map_err(|e| InputError::whole(&mpath, format!("cannot read: {e}")))?;
    let manifest: Manifest =
        toml::from_str(&text).map_err(|e| InputError::whole(&mpath, e.to_string()))?;
    if manifest.model.is_empty() {
        return Err(InputError::whole(&mpath, "lists no model"));
    }
    let mut named = std::collections::BTreeSet::new();
    let mut models_seen = std::collections::BTreeSet::new();
    for e in &manifest.model {
        for f in std::iter::once(&e.model)
            .chain([&e.vehicle, &e.certificate])
            .chain(&e.exports)
        {
            // Plain file names only: nothing outside the directory can be vouched for.
            let mut c = Path::new(f).components();
            if !matches!(
                (c.next(), c.next()),
                (Some(std::path::Component::Normal(_)), None)
            ) {
                return Err(InputError::whole(
                    &mpath,
                    format!("{f:?}: entries are plain file names in the directory"),
                ));
            }
        }
        if !models_seen.insert(e.model.clone()) {
            return Err(InputError::whole(
                &mpath,
                format!("{} is listed twice", e.model),
            ));
        }
        named.insert(e.model.clone());
        named.insert(e.vehicle.clone());
        named.insert(e.certificate.clone());
        named.extend(e.exports.iter().cloned());
    }
    let mut required = Vec::new();
    for e in &manifest.model {
        let claim = match &e.require {
            None => Claim::Invariance,
            Some(r) => Claim::parse(r)
                .map_err(|why| InputError::at(&mpath, format!("{}: require", e.model), why))?,
        };
        required.push(claim);
    }
    let models: Vec<ModelReport> = manifest
        .model
        .iter()
        .zip(&required)
        .map(|(e, r)| check(dir, e, r, deadline))
        .collect();
    // Every file the manifest does not name is tried as a model, whatever its name (the
    // readers go by content when the extension says nothing): one that reads is unlisted.
    let mut unlisted = Vec::new();
    let entries =
        std::fs::read_dir(dir).map_err(|e| InputError::whole(dir, format!("cannot list: {e}")))?;
    for f in entries {
        let f = f.map_err(|e| InputError::whole(dir, format!("cannot list: {e}")))?;
        let name = f.file_name().to_string_lossy().to_string();
        if named.contains(&name) || !f.path().is_file() {
            continue;
        }
        if load_model(&f.path()).is_ok() {
            unlisted.push(name);
        }
    }
    unlisted.sort();
    let ok = unlisted.is_empty() && models.iter().all(|m| m.ok);
    Ok(GateReport {
        ok,
        models,
        unlisted,
    })
}

fn check(dir: &Path, e: &Entry, required: &Claim, deadline: Option<Instant>) -> ModelReport {
    let t = Instant::now();
    let mut problems = Vec::new();
    let mut verdict = None;
    let loaded = (
        load_model(&dir.join(&e.model)),
        load_vehicle(&dir.join(&e.vehicle)),
        clfcert_input::certificate::load_certificate(&dir.join(&e.certificate)),
    );
    match loaded {
        (Ok(model), Ok(params), Ok(cert)) => {
            let inputs = Inputs {
                model: &model,
                params: &params,
                controller: model.controller,
                path: None,
                smt: None,
                deadline,
            };
            let r = audit(&cert, &inputs);
            verdict = Some(r.verdict);
            problems.extend(r.all_problems().map(|p| format!("{}: {p}", e.certificate)));
            if r.smt_unchecked > 0 {
                problems.push(format!(
                    "{}: {} leaves closed by z3 are not re-checked by the gate",
                    e.certificate, r.smt_unchecked
                ));
            }
            if r.out_of_time {
                problems.push(format!(
                    "{}: the time budget (--timeout) ran out with {} leaves not re-checked",
                    e.certificate, r.leaves_out_of_time
                ));
            }
            if !r.valid && problems.is_empty() {
                problems.push(format!("{}: does not re-verify", e.certificate));
            }
            if r.partial {
                problems.push(format!(
                    "{}: one shard of a split proof (merge the parts, then gate the whole)",
                    e.certificate
                ));
            }
            if r.verdict != Verdict::Certified {
                problems.push(format!(
                    "{}: verdict {} (the gate needs certified)",
                    e.certificate,
                    r.verdict.as_str()
                ));
            }
            let missing: Vec<&str> = required
                .required()
                .into_iter()
                .filter(|k| !cert.claim.required().contains(k))
                .map(|k| k.name())
                .collect();
            if !missing.is_empty() {
                problems.push(format!(
                    "{}: certifies the claim {}, the manifest requires {} (missing: {})",
                    e.certificate,
                    cert.claim,
                    required,
                    missing.join(", ")
                ));
            }
            for x in &e.exports {
                match load_model(&dir.join(x)) {
                    Ok(m)
                        if m.network == model.network
                            && (m.controller.is_none() || m.controller == model.controller) => {}
                    Ok(_) => problems.push(format!(
                        "{x}: not the same network (and law) as {}",
                        e.model
                    )),
                    Err(err) => problems.push(err.to_string()),
                }
            }
        }
        (m, v, c) => {
            if let Err(err) = m {
                problems.push(err.to_string());
            }
            if let Err(err) = v {
                problems.push(err.to_string());
            }
            if let Err(err) = c {
                problems.push(err.to_string());
            }
        }
    }
    ModelReport {
        model: e.model.clone(),
        ok: problems.is_empty(),
        verdict,
        problems,
        seconds: t.elapsed().as_secs_f64(),
    }
}
