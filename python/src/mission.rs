//! `clfcert.mission`: certifies a path and a start pose (`clfcert mission`).

use crate::audit::path_file;
use crate::errors;
use crate::model::Model;
use crate::run::interruptible;
use crate::source;
use crate::vehicle::Vehicle;
use clfcert::conditions::Setup;
use clfcert::mission::{MissionVerdict, Options};
use clfcert_cert::Pose;
use pyo3::prelude::*;

/// The result of `mission`.
#[pyclass(frozen, module = "clfcert")]
pub struct MissionResult {
    /// `"certified"`, `"rejected"` or `"inconclusive"`.
    #[pyo3(get)]
    verdict: &'static str,
    /// Why it is not certified (empty when certified).
    #[pyo3(get)]
    reasons: Vec<String>,
    /// The funnel's level c_m (None when no funnel was computed).
    #[pyo3(get)]
    c_m: Option<f64>,
    /// The certified deviation of the rear axle from the path, (lo, hi) in metres.
    #[pyo3(get)]
    deviation: Option<(f64, f64)>,
    /// The mission certificate (JSON), for `audit(..., path=...)` and the monitor; None
    /// unless certified.
    #[pyo3(get)]
    certificate: Option<String>,
    report: String,
}

#[pymethods]
impl MissionResult {
    #[getter]
    fn certified(&self) -> bool {
        self.verdict == "certified"
    }

    /// The report of `clfcert mission --json` for this path, as a dict.
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (&self.report,))
    }

    fn write_certificate(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let Some(c) = &self.certificate else {
            return Err(errors::usage(
                "the mission is not certified: there is no certificate to write",
            ));
        };
        let p = source::path(path, "path")?;
        clfcert::certificate::write_atomic(&p, c.as_bytes()).map_err(errors::prover)
    }

    fn __bool__(&self) -> bool {
        self.certified()
    }

    fn __repr__(&self) -> String {
        format!(
            "MissionResult({}, c_m {:?}, {} reasons)",
            self.verdict,
            self.c_m,
            self.reasons.len()
        )
    }
}

fn verdict(v: MissionVerdict) -> &'static str {
    match v {
        MissionVerdict::Certified => "certified",
        MissionVerdict::Rejected => "rejected",
        MissionVerdict::Inconclusive => "inconclusive",
    }
}

/// The monitor configuration argument: a path to its TOML file, None for the default, or
/// False for no monitor.
pub fn monitor_config(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<clfcert_monitor::Config>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Some(clfcert_monitor::Config::default()));
    };
    if let Ok(b) = obj.cast::<pyo3::types::PyBool>() {
        return if b.is_true() {
            Ok(Some(clfcert_monitor::Config::default()))
        } else {
            Ok(None)
        };
    }
    let inp = source::input(obj, "<monitor config>", false)?;
    let text = String::from_utf8(inp.bytes).map_err(|_| {
        errors::input(&clfcert_input::error::InputError::whole(
            &inp.name,
            "not UTF-8",
        ))
    })?;
    clfcert_monitor::Config::parse(&inp.name, &text)
        .map(Some)
        .map_err(|e| errors::input(&e))
}

/// Certifies the mission of `path` (a path file) for `model` and `vehicle`.
#[pyfunction]
#[pyo3(signature = (path, model, vehicle, *, start = None, dt = None, monitor_config = None, controller = None, tol = 1e-3, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn mission(
    py: Python<'_>,
    path: &Bound<'_, PyAny>,
    model: &Model,
    vehicle: &Vehicle,
    start: Option<(f64, f64, f64)>,
    dt: Option<f64>,
    monitor_config: Option<&Bound<'_, PyAny>>,
    controller: Option<&Bound<'_, PyAny>>,
    tol: f64,
    threads: Option<usize>,
) -> PyResult<MissionResult> {
    let loaded = path_file(path)?;
    if !(tol > 0.0 && tol < 0.5) || dt.is_some_and(|d| !(d > 0.0 && d < 1.0)) {
        return Err(errors::usage("tol must be in (0, 0.5) and dt in (0, 1) s"));
    }
    if start.is_some_and(|(x, y, h)| !(x.is_finite() && y.is_finite() && h.is_finite())) {
        return Err(errors::argument("start", "expected finite (x, y, heading)"));
    }
    let monitor = self::monitor_config(monitor_config)?;
    let ctl = crate::certify::controller(model, controller)?;
    let setup = Setup::new(model.inner.network.clone(), vehicle.params.clone(), ctl);
    let (checked, base) = interruptible(py, threads, |cancel| {
        let opts = Options {
            start: start.map(|(x, y, heading)| Pose { x, y, heading }),
            dt,
            tol,
            monitor,
            cancel,
        };
        let base = clfcert::mission::base(&setup, cancel);
        let c = clfcert::mission::check(&setup, &base, &loaded.path, loaded.car, &opts);
        (c, base)
    })?;
    let cert = checked.certificate(&model.inner, &setup, &base);
    let r = &checked.report;
    Ok(MissionResult {
        verdict: verdict(r.verdict),
        reasons: r.reasons.clone(),
        c_m: r.funnel.as_ref().map(|f| f.c_m),
        deviation: r
            .funnel
            .as_ref()
            .map(|f| (f.deviation.outer[0], f.deviation.outer[1])),
        certificate: cert.map(|c| c.to_json()),
        report: serde_json::to_string(r).map_err(|e| errors::internal(e.to_string()))?,
    })
}
