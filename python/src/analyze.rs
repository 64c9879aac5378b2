//! `clfcert.analyze`: the certified figures (`clfcert analyze`), each an enclosure with its
//! certified end, and the certificate that backs them.

use crate::errors;
use crate::model::Model;
use crate::run::interruptible;
use crate::source;
use crate::vehicle::Vehicle;
use clfcert::analyze::{Options, analyze as run_analysis};
use clfcert::bnb::Budget;
use clfcert::conditions::Setup;
use clfcert_cert::{Disturbance, FigureCert, Sound};
use pyo3::prelude::*;
use std::collections::BTreeMap;

/// A certified figure: [lo, hi] encloses it, and the end named by `certified` is proved (a
/// lower bound for `"lower"`, an upper bound for `"upper"`); the other end is attained.
#[pyclass(frozen, module = "clfcert")]
pub struct Enclosure {
    #[pyo3(get)]
    lo: f64,
    #[pyo3(get)]
    hi: f64,
    /// `"lower"` or `"upper"`.
    #[pyo3(get)]
    certified: &'static str,
}

impl Enclosure {
    fn of(f: &FigureCert) -> Enclosure {
        Enclosure {
            lo: f.value[0],
            hi: f.value[1],
            certified: match f.sound {
                Sound::Lower => "lower",
                Sound::Upper => "upper",
            },
        }
    }
}

#[pymethods]
impl Enclosure {
    /// The certified bound (lo for `"lower"`, hi for `"upper"`).
    #[getter]
    fn bound(&self) -> f64 {
        if self.certified == "lower" {
            self.lo
        } else {
            self.hi
        }
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        (self.lo, self.hi)
            .into_pyobject(py)?
            .try_iter()
            .map(|i| i.into_any())
    }

    fn __repr__(&self) -> String {
        format!("[{}, {}] ({} certified)", self.lo, self.hi, self.certified)
    }
}

/// The result of `analyze`.
#[pyclass(frozen, module = "clfcert")]
pub struct AnalyzeResult {
    /// Each figure by its certificate name (`"beta_star"`, `"u_req.tan"`, `"roa.d.max"`, …).
    #[pyo3(get)]
    figures: BTreeMap<String, Py<Enclosure>>,
    /// The certificate of the conditions the figures rest on, with every figure (JSON).
    #[pyo3(get)]
    certificate: String,
    analysis: String,
}

#[pymethods]
impl AnalyzeResult {
    /// The report of `clfcert analyze --json`, as a dict.
    #[getter]
    fn analysis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (&self.analysis,))
    }

    fn write_certificate(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = source::path(path, "path")?;
        clfcert::certificate::write_atomic(&p, self.certificate.as_bytes()).map_err(errors::prover)
    }

    fn __repr__(&self) -> String {
        format!("AnalyzeResult({} figures)", self.figures.len())
    }
}

/// The certified figures of `model` for `vehicle`.
#[pyfunction]
#[pyo3(signature = (model, vehicle, *, start = None, dt = 150e-6, tol = 1e-3, direct = true, level = None, disturbance = true, disturbance_direction = None, controller = None, timeout = None, threads = None))]
#[allow(clippy::too_many_arguments)]
pub fn analyze(
    py: Python<'_>,
    model: &Model,
    vehicle: &Vehicle,
    start: Option<(f64, f64)>,
    dt: f64,
    tol: f64,
    direct: bool,
    level: Option<f64>,
    disturbance: bool,
    disturbance_direction: Option<(f64, f64)>,
    controller: Option<&Bound<'_, PyAny>>,
    timeout: Option<f64>,
    threads: Option<usize>,
) -> PyResult<AnalyzeResult> {
    if level.is_some_and(|c| !c.is_finite()) {
        return Err(errors::argument("level", "expected a finite level"));
    }
    if !(tol > 0.0 && tol < 0.5 && dt > 0.0 && dt.is_finite()) {
        return Err(errors::usage("tol must be in (0, 0.5) and dt positive"));
    }
    if start.is_some_and(|(d, t)| !(d.is_finite() && t.is_finite())) {
        return Err(errors::argument("start", "expected finite (d, theta)"));
    }
    let dir = match disturbance_direction {
        None => None,
        Some((a, b))
            if a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0 && (a > 0.0 || b > 0.0) =>
        {
            Some(Disturbance { d: a, theta: b })
        }
        Some(_) => {
            return Err(errors::argument(
                "disturbance_direction",
                "expected (a0, b0): finite, >= 0, not both 0",
            ));
        }
    };
    let ctl = crate::certify::controller(model, controller)?;
    let setup = Setup::new(model.inner.network.clone(), vehicle.params.clone(), ctl);
    let base = Options::default();
    let deadline = crate::certify::budget(timeout, base.budget.max_boxes, base.budget.min_width)?;
    let done = interruptible(py, threads, |cancel| {
        let opts = Options {
            start: start.map(|(d, t)| [d, t]),
            dt,
            tol,
            direct,
            level,
            disturbance,
            disturbance_direction: dir,
            claim: clfcert::certify::default_claim(ctl.is_some()),
            budget: Budget {
                cancel,
                deadline: deadline.deadline,
                ..base.budget
            },
        };
        run_analysis(&setup, &opts)
    })?;
    let mut cert = clfcert::certificate::build(&model.inner, &setup, &done.base);
    done.attach(&mut cert);
    let figures = done
        .figures
        .iter()
        .map(|f| Ok((f.name.clone(), Py::new(py, Enclosure::of(f))?)))
        .collect::<PyResult<_>>()?;
    Ok(AnalyzeResult {
        figures,
        certificate: cert.to_json(),
        analysis: serde_json::to_string(&done.analysis)
            .map_err(|e| errors::internal(e.to_string()))?,
    })
}
