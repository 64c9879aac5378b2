//! `clfcert.audit`: the independent checker (`clfcert audit`), on a certificate given as
//! JSON text, bytes, a path or a `CertifyResult`.

use crate::certify::controller;
use crate::errors;
use crate::model::Model;
use crate::run::interruptible;
use crate::source;
use crate::vehicle::Vehicle;
use clfcert::bnb::deadline_in;
use clfcert::conditions::Setup;
use clfcert::smt::replay::Z3Replay;
use clfcert_cert::Certificate;
use clfcert_check::{AuditReport, Inputs, SmtReplay, audit as check};
use pyo3::prelude::*;

/// The text of a certificate argument: a `CertifyResult` (its certificate), JSON text, bytes,
/// a path or a file-like object.
pub fn certificate(obj: &Bound<'_, PyAny>) -> PyResult<(std::path::PathBuf, Certificate)> {
    let inp = match obj.getattr("certificate") {
        Ok(text) if !obj.is_instance_of::<pyo3::types::PyString>() => {
            source::input(&text, "<certificate>", true)?
        }
        _ => source::input(obj, "<certificate>", true)?,
    };
    let text = String::from_utf8(inp.bytes).map_err(|_| {
        errors::input(&clfcert_input::error::InputError::whole(
            &inp.name,
            "not UTF-8 text",
        ))
    })?;
    let cert = clfcert_input::certificate::parse_certificate(&inp.name, &text)
        .map_err(|e| errors::input(&e))?;
    Ok((inp.name, cert))
}

/// A mission's path file.
pub fn path_file(obj: &Bound<'_, PyAny>) -> PyResult<clfcert_input::path::files::Loaded> {
    let p = source::path(obj, "path")?;
    clfcert_input::path::files::load(&p).map_err(|e| errors::input(&e))
}

/// What the checker found.
#[pyclass(frozen, module = "clfcert")]
pub struct AuditResult {
    /// Every claim of the certificate was re-verified.
    #[pyo3(get)]
    valid: bool,
    /// The claim the certificate states holds (valid, whole, certified, every condition).
    #[pyo3(get)]
    claim_holds: bool,
    #[pyo3(get)]
    claim: String,
    /// The verdict the certificate states.
    #[pyo3(get)]
    verdict: &'static str,
    /// Every problem found, in words (empty when valid).
    #[pyo3(get)]
    problems: Vec<String>,
    /// Leaves closed by z3 that were not re-checked (audit with `with_z3=True`).
    #[pyo3(get)]
    smt_unchecked: usize,
    /// The time budget (`timeout`) ran out before every leaf was re-checked.
    #[pyo3(get)]
    out_of_time: bool,
    #[pyo3(get)]
    leaves_checked: usize,
    #[pyo3(get)]
    seconds: f64,
    report: String,
}

impl AuditResult {
    fn of(r: &AuditReport) -> PyResult<AuditResult> {
        Ok(AuditResult {
            valid: r.valid,
            claim_holds: r.claim_holds,
            claim: r.claim.to_string(),
            verdict: r.verdict.as_str(),
            problems: r.all_problems().map(|p| p.to_string()).collect(),
            smt_unchecked: r.smt_unchecked,
            out_of_time: r.out_of_time,
            leaves_checked: r.leaves_checked,
            seconds: r.seconds,
            report: serde_json::to_string(r).map_err(|e| errors::internal(e.to_string()))?,
        })
    }
}

#[pymethods]
impl AuditResult {
    /// The report of `clfcert audit --json`, as a dict.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (&self.report,))
    }

    fn __bool__(&self) -> bool {
        self.valid
    }

    fn __repr__(&self) -> String {
        let py = |b: bool| if b { "True" } else { "False" };
        format!(
            "AuditResult(valid={}, claim={:?}, claim_holds={}, {} problems)",
            py(self.valid),
            self.claim,
            py(self.claim_holds),
            self.problems.len()
        )
    }
}

/// Re-checks `certificate` against the model, the vehicle and (a mission) the path file.
#[pyfunction]
#[pyo3(signature = (certificate, model, vehicle, *, path = None, controller = None, with_z3 = false, z3_timeout_ms = 20_000, timeout = None))]
#[allow(clippy::too_many_arguments)]
pub fn audit(
    py: Python<'_>,
    certificate: &Bound<'_, PyAny>,
    model: &Model,
    vehicle: &Vehicle,
    path: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyAny>>,
    with_z3: bool,
    z3_timeout_ms: u32,
    timeout: Option<f64>,
) -> PyResult<AuditResult> {
    let deadline = deadline_in(timeout).map_err(|e| errors::usage(format!("timeout: {e}")))?;
    let (_, cert) = self::certificate(certificate)?;
    let ctl = self::controller(model, controller)?;
    let loaded = path.map(path_file).transpose()?;
    let params = &vehicle.params;
    let report = interruptible(py, None, |_| {
        let z3 = with_z3.then(|| Z3Replay {
            setup: Setup::new(model.inner.network.clone(), params.clone(), ctl),
            timeout_ms: z3_timeout_ms,
        });
        let inputs = Inputs {
            model: &model.inner,
            params,
            controller: ctl,
            path: loaded.as_ref().map(|l| &l.path),
            smt: z3.as_ref().map(|r| r as &dyn SmtReplay),
            deadline,
        };
        check(&cert, &inputs)
    })?;
    AuditResult::of(&report)
}
