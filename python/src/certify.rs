//! `clfcert.certify`: the proof of a claim (`clfcert certify`), with the certificate.

use crate::errors;
use crate::model::Model;
use crate::run::interruptible;
use crate::source;
use crate::vehicle::Vehicle;
use clfcert::bnb::{Budget, Silent, deadline_in};
use clfcert::certify::{ConditionResult, Options, Outcome, certify as prove, default_claim};
use clfcert::conditions::Setup;
use clfcert::report::{BudgetReport, CertifyReport, RunInfo};
use clfcert::residual::Z3Options;
use clfcert_cert::{Claim, LinearController};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use std::sync::OnceLock;

/// The controller argument: None or `"model"` (the one stored in the model file, if any),
/// False (no controller) or `(k1, k2)` for u = k1 d_e + k2 θ_e.
pub fn controller(
    model: &Model,
    c: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<LinearController>> {
    let Some(c) = c.filter(|c| !c.is_none()) else {
        return Ok(model.inner.controller);
    };
    if let Ok(b) = c.cast::<pyo3::types::PyBool>() {
        return if b.is_true() {
            Err(errors::usage(
                "controller=True: give (k1, k2), \"model\" or False",
            ))
        } else {
            Ok(None)
        };
    }
    if let Ok(s) = c.extract::<String>() {
        return match s.as_str() {
            "model" => Ok(model.inner.controller),
            other => Err(errors::usage(format!(
                "controller={other:?}: expected \"model\", False or (k1, k2)"
            ))),
        };
    }
    let (k1, k2): (f64, f64) = c
        .extract()
        .map_err(|_| errors::usage("controller: expected \"model\", False or (k1, k2)"))?;
    if !(k1.is_finite() && k2.is_finite()) {
        return Err(errors::argument("controller", "the gains must be finite"));
    }
    Ok(Some(LinearController { k: [k1, k2] }))
}

/// The claim: a named one, a list of conditions, or the default for the controller.
pub fn claim(
    claim: Option<&str>,
    conditions: Option<Vec<String>>,
    controlled: bool,
) -> PyResult<Claim> {
    match (claim, conditions) {
        (Some(_), Some(_)) => Err(errors::usage(
            "give claim= or conditions=, not both (conditions define the claim)",
        )),
        (_, Some(names)) => {
            Claim::parse(&names.join(",")).map_err(|e| errors::usage(format!("conditions: {e}")))
        }
        (Some(name), None) => Claim::parse(name).map_err(|e| errors::usage(format!("claim: {e}"))),
        (None, None) => Ok(default_claim(controlled)),
    }
}

/// One condition's result.
#[pyclass(frozen, module = "clfcert")]
pub struct Condition {
    /// `"decrease"`, `"positivity"`, `"roa"`, `"controller_bound"`, `"controller_decrease"`.
    #[pyo3(get)]
    name: &'static str,
    /// `"certified"`, `"refuted"` or `"inconclusive"`.
    #[pyo3(get)]
    verdict: &'static str,
    /// Enclosure (lo, hi) of the condition's extreme value (see `margin_meaning`).
    #[pyo3(get)]
    margin: Option<(f64, f64)>,
    #[pyo3(get)]
    margin_meaning: &'static str,
    /// The state (d_e, θ_e) attaining the margin's attained side.
    #[pyo3(get)]
    witness: Option<(f64, f64)>,
    state: Option<[f64; 2]>,
    /// The violated quantity's enclosure at the counterexample (on the wrong side).
    #[pyo3(get)]
    counterexample_value: Option<(f64, f64)>,
    /// The parameter corner where the counterexample fails, in words.
    #[pyo3(get)]
    counterexample_at: Option<String>,
    #[pyo3(get)]
    boxes: usize,
    #[pyo3(get)]
    seconds: f64,
    /// Why the search stopped early (`"timeout"`, `"max_boxes"`, `"interrupted"`,
    /// `"arithmetic"`, …), or None.
    #[pyo3(get)]
    stopped: Option<String>,
    /// Leaves closed by z3, and z3 queries sent.
    #[pyo3(get)]
    z3_closed: usize,
    #[pyo3(get)]
    z3_queries: usize,
}

impl Condition {
    fn of(c: &ConditionResult) -> Condition {
        Condition {
            name: c.kind.name(),
            verdict: c.verdict.as_str(),
            margin: c.margin.map(|m| (m[0], m[1])),
            margin_meaning: c.kind.margin_meaning(),
            witness: c.witness.map(|w| (w[0], w[1])),
            state: c.counterexample.as_ref().map(|x| x.state),
            counterexample_value: c.counterexample.as_ref().map(|x| (x.value[0], x.value[1])),
            counterexample_at: c.counterexample.as_ref().map(|x| x.at.clone()),
            boxes: c.boxes,
            seconds: c.seconds,
            stopped: c.stopped.map(|s| {
                serde_json::to_value(s)
                    .ok()
                    .and_then(|v| v.as_str().map(String::from))
                    .unwrap_or_default()
            }),
            z3_closed: c.z3.closed,
            z3_queries: c.z3.queries,
        }
    }
}

#[pymethods]
impl Condition {
    /// The counterexample state (d_e, θ_e) as a numpy array of shape (2,), re-checked
    /// rigorously, or None.
    #[getter]
    fn counterexample<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.state.map(|s| PyArray1::from_slice(py, &s))
    }

    fn __repr__(&self) -> String {
        format!(
            "Condition({}: {}, margin {:?}, {} boxes)",
            self.name, self.verdict, self.margin, self.boxes
        )
    }
}

/// The result of `certify`.
#[pyclass(frozen, module = "clfcert")]
pub struct CertifyResult {
    /// `"certified"`, `"refuted"` or `"inconclusive"`: of the claim.
    #[pyo3(get)]
    verdict: &'static str,
    /// The claim, e.g. `"invariance"`.
    #[pyo3(get)]
    claim: String,
    #[pyo3(get)]
    conditions: Vec<Py<Condition>>,
    #[pyo3(get)]
    seconds: f64,
    #[pyo3(get)]
    boxes: usize,
    states: Vec<[f64; 2]>,
    // The certificate and the report are written when first asked for (a CEGIS loop that
    // reads only the counterexamples does not pay for them).
    model: clfcert_input::model::Model,
    setup: Setup,
    outcome: Outcome,
    budget: BudgetReport,
    certificate: OnceLock<String>,
    report: OnceLock<String>,
}

impl CertifyResult {
    fn certificate_text(&self) -> &str {
        self.certificate.get_or_init(|| {
            clfcert::certificate::build(&self.model, &self.setup, &self.outcome).to_json()
        })
    }

    fn report_text(&self) -> PyResult<&str> {
        if let Some(r) = self.report.get() {
            return Ok(r);
        }
        let report = CertifyReport::new(
            &self.outcome,
            RunInfo {
                model_path: &self.model.path.to_string_lossy(),
                model_sha256: &self.model.sha256,
                network: self.model.network.describe(),
                params: &self.setup.params,
                controller: self.setup.controller,
                budget: self.budget.clone(),
                certificate: None,
            },
        );
        let text = serde_json::to_string(&report).map_err(|e| errors::internal(e.to_string()))?;
        Ok(self.report.get_or_init(|| text))
    }
}

#[pymethods]
impl CertifyResult {
    /// Whether the claim is certified.
    #[getter]
    fn certified(&self) -> bool {
        self.verdict == "certified"
    }

    /// The certificate (JSON text, what `clfcert certify --certificate` writes).
    #[getter]
    fn certificate(&self) -> &str {
        self.certificate_text()
    }

    /// Every counterexample state, shape (n, 2) (n = 0 when none).
    #[getter]
    fn counterexamples<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.states.iter().map(|s| s.to_vec()).collect();
        if rows.is_empty() {
            return Ok(PyArray2::zeros(py, [0, 2], false));
        }
        PyArray2::from_vec2(py, &rows).map_err(|e| errors::internal(e.to_string()))
    }

    /// The report of `clfcert certify --json`, as a dict.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?
            .call_method1("loads", (self.report_text()?,))
    }

    /// Writes the certificate to `path` (whole or not at all).
    fn write_certificate(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = source::path(path, "path")?;
        clfcert::certificate::write_atomic(&p, self.certificate_text().as_bytes())
            .map_err(errors::prover)
    }

    fn __bool__(&self) -> bool {
        self.certified()
    }

    fn __repr__(&self) -> String {
        format!(
            "CertifyResult({}: {}, {} boxes, {:.3} s)",
            self.claim, self.verdict, self.boxes, self.seconds
        )
    }
}

/// The budget of a proof.
pub fn budget(timeout: Option<f64>, max_boxes: usize, min_width: f64) -> PyResult<Budget> {
    let deadline = deadline_in(timeout).map_err(|e| errors::usage(format!("timeout: {e}")))?;
    if !(min_width > 0.0 && min_width.is_finite()) {
        return Err(errors::usage("min_width must be a positive number"));
    }
    Ok(Budget {
        max_boxes,
        min_width,
        deadline,
        ..Budget::default()
    })
}

fn result(
    py: Python<'_>,
    model: &Model,
    setup: Setup,
    outcome: Outcome,
    budget: BudgetReport,
) -> PyResult<CertifyResult> {
    let conditions = outcome
        .conditions
        .iter()
        .map(|c| Py::new(py, Condition::of(c)))
        .collect::<PyResult<_>>()?;
    Ok(CertifyResult {
        verdict: outcome.verdict.as_str(),
        claim: outcome.claim.to_string(),
        conditions,
        seconds: outcome.seconds,
        boxes: outcome.boxes(),
        states: outcome
            .conditions
            .iter()
            .filter_map(|c| c.counterexample.as_ref().map(|x| x.state))
            .collect(),
        model: model.inner.clone(),
        setup,
        outcome,
        budget,
        certificate: OnceLock::new(),
        report: OnceLock::new(),
    })
}

/// Proves a claim for `model` and `vehicle` (see the stub for the arguments).
#[pyfunction]
#[pyo3(signature = (model, vehicle, *, conditions = None, claim = None, controller = None, timeout = None, threads = None, max_boxes = 20_000_000, min_width = 1e-6, z3 = true, z3_timeout_ms = 5000))]
#[allow(clippy::too_many_arguments)]
pub fn certify(
    py: Python<'_>,
    model: &Model,
    vehicle: &Vehicle,
    conditions: Option<Vec<String>>,
    claim: Option<String>,
    controller: Option<&Bound<'_, PyAny>>,
    timeout: Option<f64>,
    threads: Option<usize>,
    max_boxes: usize,
    min_width: f64,
    z3: bool,
    z3_timeout_ms: u32,
) -> PyResult<CertifyResult> {
    let model_controller = self::controller(model, controller)?;
    let claim = self::claim(claim.as_deref(), conditions, model_controller.is_some())?;
    let b = budget(timeout, max_boxes, min_width)?;
    let setup = Setup::new(
        model.inner.network.clone(),
        vehicle.params.clone(),
        model_controller,
    );
    let outcome = interruptible(py, threads, |cancel| {
        let opts = Options {
            budget: Budget { cancel, ..b },
            z3: z3.then_some(Z3Options {
                timeout_ms: z3_timeout_ms,
                ..Z3Options::default()
            }),
            ..Options::new(claim)
        };
        prove(&setup, &opts, &Silent)
    })?;
    let br = BudgetReport {
        max_boxes,
        min_width,
        timeout_s: timeout,
    };
    result(py, model, setup, outcome, br)
}
