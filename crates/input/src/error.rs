//! The error of every reader: the file, where in it, and the problem.

use std::fmt;
use std::path::{Path, PathBuf};

/// Bad input data: a file that cannot be read, parsed or accepted. It names the file, where
/// in it (a field path such as `layers[1].weight[0][2]`, a line, an ONNX node) and the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    pub file: PathBuf,
    /// Where in the file: a field path, a line, a node; `None` for whole-file problems.
    pub at: Option<String>,
    pub problem: String,
}

impl InputError {
    pub fn new(file: &Path, at: Option<String>, problem: impl Into<String>) -> Self {
        InputError {
            file: file.to_path_buf(),
            at,
            problem: problem.into(),
        }
    }
    pub fn at(file: &Path, at: impl Into<String>, problem: impl Into<String>) -> Self {
        InputError::new(file, Some(at.into()), problem)
    }
    pub fn whole(file: &Path, problem: impl Into<String>) -> Self {
        InputError::new(file, None, problem)
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.file.display())?;
        if let Some(at) = &self.at {
            write!(f, "{at}: ")?;
        }
        write!(f, "{}", self.problem)
    }
}

impl std::error::Error for InputError {}

/// The text without a leading UTF-8 byte-order mark: every reader skips one, whatever the
/// format (editors on Windows write it), so that lines and keys are found the same way.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix('\u{feff}').unwrap_or(text)
}

/// The message of a TOML parse error of `text`, naming the key of a "duplicate key" (the
/// parser says only that; the key is the text its span covers).
pub fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let m = e.message().trim();
    match e.span().and_then(|s| text.get(s)) {
        Some(key) if m == "duplicate key" && !key.trim().is_empty() => {
            format!("duplicate key `{}`", key.trim())
        }
        _ => m.to_string(),
    }
}

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}
