//! What a Python argument that stands for a file may be: a path (`str` or `os.PathLike`),
//! the file's bytes (`bytes`, `bytearray`, `memoryview`), or a file-like object with
//! `getvalue()` or `read()` (`io.BytesIO`, an open file). Text inputs (certificates) may
//! also be given as a `str` holding the JSON itself.

use crate::errors;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyBytes, PyString};
use std::path::{Path, PathBuf};

/// The bytes of an input, and the name to give it in messages (and to guess its format by).
pub struct Input {
    pub name: PathBuf,
    pub bytes: Vec<u8>,
}

fn read(path: &Path) -> PyResult<Vec<u8>> {
    std::fs::read(path).map_err(|e| {
        errors::input(&clfcert_input::error::InputError::whole(
            path,
            format!("cannot read: {e}"),
        ))
    })
}

/// Reads `obj` (see the module documentation); `unnamed` names bytes without a file.
/// `json_text`: a `str` that starts with `{` is the content, not a path.
pub fn input(obj: &Bound<'_, PyAny>, unnamed: &str, json_text: bool) -> PyResult<Input> {
    let named = |bytes: Vec<u8>| Input {
        name: PathBuf::from(unnamed),
        bytes,
    };
    if let Ok(b) = obj.cast::<PyBytes>() {
        return Ok(named(b.as_bytes().to_vec()));
    }
    if let Ok(b) = obj.cast::<PyByteArray>() {
        return Ok(named(b.to_vec()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let text: String = s.extract()?;
        if json_text && text.trim_start().starts_with('{') {
            return Ok(named(text.as_bytes().to_vec()));
        }
    }
    if obj.hasattr("getvalue")? {
        let v = obj.call_method0("getvalue")?;
        return input(&v, unnamed, json_text);
    }
    if obj.hasattr("read")? && !obj.is_instance_of::<PyString>() {
        let v = obj.call_method0("read")?;
        return input(&v, unnamed, json_text);
    }
    if let Ok(mv) = obj.call_method0("tobytes")
        && let Ok(b) = mv.cast::<PyBytes>()
    {
        return Ok(named(b.as_bytes().to_vec()));
    }
    let path: PathBuf = obj.extract().map_err(|_| {
        errors::usage(format!(
            "expected a path, bytes or a file-like object, got {}",
            obj.get_type().name().map_or("?".into(), |n| n.to_string())
        ))
    })?;
    Ok(Input {
        bytes: read(&path)?,
        name: path,
    })
}

/// A path argument (`str` or `os.PathLike`).
pub fn path(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<PathBuf> {
    obj.extract()
        .map_err(|_| errors::usage(format!("{what}: expected a path (str or os.PathLike)")))
}
