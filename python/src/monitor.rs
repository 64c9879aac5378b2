//! `clfcert.Monitor`: the runtime monitor (`clfcert monitor`), built after a full audit of
//! its certificate, for a ROS 2 node in Python.

use crate::audit::{certificate, path_file};
use crate::errors;
use crate::mission::monitor_config;
use crate::model::Model;
use crate::run::interruptible;
use crate::vehicle::Vehicle;
use clfcert_monitor::{Measurement, Monitor as RustMonitor, MonitorError};
use pyo3::prelude::*;

/// A decision of the monitor.
#[pyclass(frozen, module = "clfcert")]
pub struct Decision {
    /// `"accept"`, `"veto"` or `"emergency"`.
    #[pyo3(get)]
    verdict: &'static str,
    /// Why not accepted (`"none"`, `"would_leave"`, `"latched"`, …; docs/monitor.md).
    #[pyo3(get)]
    reason: &'static str,
    /// The steering to apply (rad): always apply this one.
    #[pyo3(get)]
    steer: f64,
    /// `"none"`, `"level"` or `"decrease"`.
    #[pyo3(get)]
    proof: &'static str,
    /// The command's sequence number, to echo as `applied` once applied (0: an Emergency).
    #[pyo3(get)]
    command: u64,
}

#[pymethods]
impl Decision {
    fn __repr__(&self) -> String {
        format!(
            "Decision({}, reason {}, steer {}, proof {}, command {})",
            self.verdict, self.reason, self.steer, self.proof, self.command
        )
    }
}

/// The runtime monitor for a certificate (for a mission: the mission certificate and its
/// path file). Building it runs the full audit: a certificate that does not re-verify, or
/// does not certify the invariance claim, raises `InputError`.
#[pyclass(module = "clfcert")]
pub struct Monitor {
    inner: RustMonitor,
}

fn monitor_error(e: MonitorError) -> PyErr {
    match e {
        MonitorError::Config(m) => errors::argument("config", m),
        MonitorError::Arithmetic => errors::internal(e.to_string()),
        other => errors::argument("certificate", other.to_string()),
    }
}

#[pymethods]
impl Monitor {
    /// `config`: a monitor configuration file (TOML, docs/monitor.md), None for the default.
    #[new]
    #[pyo3(signature = (certificate, model, vehicle, path = None, *, config = None))]
    fn new(
        py: Python<'_>,
        certificate: &Bound<'_, PyAny>,
        model: &Model,
        vehicle: &Vehicle,
        path: Option<&Bound<'_, PyAny>>,
        config: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Monitor> {
        let (_, cert) = self::certificate(certificate)?;
        let loaded = path.map(path_file).transpose()?;
        let config = monitor_config(config)?.unwrap_or_default();
        let params = &vehicle.params;
        let built = interruptible(py, None, |_| {
            clfcert::monitor::build(
                &cert,
                &model.inner,
                params,
                loaded.as_ref().map(|l| &l.path),
                config,
            )
        })?;
        Ok(Monitor {
            inner: built.map_err(monitor_error)?,
        })
    }

    /// Gates the proposed steering `u` (rad) for a measurement of (d_e, θ_e) at speed v,
    /// path curvature κ and time t (s, monotonic); the keyword arguments add the measurement's
    /// own error bounds and the steering feedback (the measured angle, the last command
    /// applied).
    #[pyo3(signature = (d, theta, speed, kappa, t, u, *, err_d = 0.0, err_theta = 0.0, err_speed = 0.0, steer = None, err_steer = 0.0, applied = 0))]
    #[allow(clippy::too_many_arguments)]
    fn check(
        &mut self,
        d: f64,
        theta: f64,
        speed: f64,
        kappa: f64,
        t: f64,
        u: f64,
        err_d: f64,
        err_theta: f64,
        err_speed: f64,
        steer: Option<f64>,
        err_steer: f64,
        applied: u64,
    ) -> Decision {
        let m = Measurement {
            err_d,
            err_theta,
            err_speed,
            steer: steer.unwrap_or(f64::NAN),
            err_steer,
            applied,
            ..Measurement::new(d, theta, speed, kappa, t)
        };
        let x = self.inner.check(&m, u);
        Decision {
            verdict: x.verdict.as_str(),
            reason: x.reason.as_str(),
            steer: x.steer,
            proof: x.proof.as_str(),
            command: x.command,
        }
    }

    /// Forgets the previous step and a latched Emergency (time still never goes back).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Starts a new session (the clock may start again); `id` must differ from the
    /// current session's.
    fn new_session(&mut self, id: u64) -> PyResult<()> {
        self.inner
            .new_session(id)
            .map_err(|e| errors::usage(e.to_string()))
    }

    /// The guarded level c_m.
    #[getter]
    fn level(&self) -> f64 {
        self.inner.level()
    }

    /// What the monitor guards and assumes (the log's start entry), as a dict.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.inner.summary())
            .map_err(|e| errors::internal(e.to_string()))?;
        py.import("json")?.call_method1("loads", (text,))
    }
}
