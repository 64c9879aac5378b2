//! Reading certificate files (the format itself is `clfcert-cert`).

use crate::error::InputError;
use clfcert_cert::Certificate;
use std::path::Path;

/// Parses a certificate's text; `path` names it in messages.
pub fn parse_certificate(path: &Path, text: &str) -> Result<Certificate, InputError> {
    Certificate::parse(crate::error::strip_bom(text))
        .map_err(|e| InputError::at(path, e.at, e.problem))
}

/// Reads and parses a certificate file.
pub fn load_certificate(path: &Path) -> Result<Certificate, InputError> {
    let text = crate::source::read_text(path)?;
    parse_certificate(path, &text)
}
