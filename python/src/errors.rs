//! The Python exceptions, mapped from the typed Rust errors:
//!
//! | Rust | Python |
//! |---|---|
//! | `clfcert_input::error::InputError` (a file, a field or line, a problem) | `InputError` (`file`, `field`, `problem`; a `ValueError`) |
//! | `clfcert::error::Error::Usage`, bad arguments | `UsageError` (a `ValueError`) |
//! | `clfcert::error::Error::Write`, I/O | `OSError` |
//! | a panic or an internal error (a bug) | `InternalError` (a `RuntimeError`) |
//!
//! All derive from `ClfcertError`, so `except clfcert.ClfcertError` catches every one.

use clfcert_input::error::InputError as RustInputError;
use pyo3::exceptions::{PyException, PyOSError};
use pyo3::prelude::*;

pyo3::create_exception!(
    _clfcert,
    ClfcertError,
    PyException,
    "The base of every clfcert exception."
);
pyo3::create_exception!(
    _clfcert,
    InputError,
    ClfcertError,
    "An input (a file or bytes, or an argument standing for one) that cannot be read: \
     `file`, `field` (a field path or a line; None for the whole file) and `problem`."
);
pyo3::create_exception!(
    _clfcert,
    UsageError,
    ClfcertError,
    "Arguments that contradict each other or ask for the impossible."
);
pyo3::create_exception!(
    _clfcert,
    InternalError,
    ClfcertError,
    "An internal error of clfcert (a bug: please report it)."
);

/// `InputError` with its attributes.
pub fn input(e: &RustInputError) -> PyErr {
    Python::attach(|py| {
        let err = InputError::new_err(e.to_string());
        let v = err.value(py);
        let file = e.file.to_string_lossy().into_owned();
        let set = || -> PyResult<()> {
            v.setattr("file", file)?;
            v.setattr("field", e.at.clone())?;
            v.setattr("problem", e.problem.clone())
        };
        match set() {
            Ok(()) => err,
            Err(other) => other,
        }
    })
}

/// `InputError` about an argument rather than a file.
pub fn argument(field: &str, problem: impl Into<String>) -> PyErr {
    input(&RustInputError::at(
        std::path::Path::new("argument"),
        field,
        problem,
    ))
}

pub fn usage(msg: impl Into<String>) -> PyErr {
    UsageError::new_err(msg.into())
}

pub fn internal(msg: impl Into<String>) -> PyErr {
    InternalError::new_err(msg.into())
}

/// The prover's error.
pub fn prover(e: clfcert::error::Error) -> PyErr {
    use clfcert::error::Error;
    match e {
        Error::Input(i) => input(&i),
        Error::Usage(m) => usage(m),
        Error::Write { path, source } => {
            PyOSError::new_err(format!("cannot write {}: {source}", path.display()))
        }
        Error::Internal(m) => internal(m),
    }
}
