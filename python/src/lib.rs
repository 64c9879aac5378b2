//! `clfcert._clfcert`: the Python bindings of clfcert, a thin layer over the Rust API (the
//! same functions the `clfcert` command line calls). The Python package `clfcert` re-exports
//! everything here; `clfcert/_clfcert.pyi` types it.
//!
//! Every long call (certify, audit, analyze, mission, building a monitor) runs with the GIL
//! released and can be interrupted with Ctrl-C (`run::interruptible`). Errors are Python
//! exceptions mapped from the typed Rust errors (the `errors` module); no Rust panic reaches Python.

mod analyze;
mod audit;
mod certify;
mod errors;
mod mission;
mod model;
mod monitor;
mod run;
mod source;
mod vehicle;

use pyo3::prelude::*;

#[pymodule]
fn _clfcert(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ClfcertError", py.get_type::<errors::ClfcertError>())?;
    m.add("InputError", py.get_type::<errors::InputError>())?;
    m.add("UsageError", py.get_type::<errors::UsageError>())?;
    m.add("InternalError", py.get_type::<errors::InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<model::Model>()?;
    m.add_class::<vehicle::Vehicle>()?;
    m.add_class::<certify::Condition>()?;
    m.add_class::<certify::CertifyResult>()?;
    m.add_class::<audit::AuditResult>()?;
    m.add_class::<analyze::Enclosure>()?;
    m.add_class::<analyze::AnalyzeResult>()?;
    m.add_class::<mission::MissionResult>()?;
    m.add_class::<monitor::Monitor>()?;
    m.add_class::<monitor::Decision>()?;
    m.add_function(wrap_pyfunction!(model::load_model, m)?)?;
    m.add_function(wrap_pyfunction!(certify::certify, m)?)?;
    m.add_function(wrap_pyfunction!(audit::audit, m)?)?;
    m.add_function(wrap_pyfunction!(analyze::analyze, m)?)?;
    m.add_function(wrap_pyfunction!(mission::mission, m)?)?;
    Ok(())
}
