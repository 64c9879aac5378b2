//! Model files: the neural CLF and, optionally, the linear controller trained with it.
//!
//! Formats (`docs/formats.md`): JSON and TOML weight files in one schema (the `file` module), and
//! ONNX ([`onnx`]). The format is chosen by extension (`.json`, `.toml`, `.onnx`), or by
//! content when the extension says nothing. Every problem is reported as an
//! [`InputError`] naming the file, the place in it and the problem.

mod file;
pub mod onnx;
mod onnx_proto;

pub use file::activation_from_name;

use crate::error::InputError;
use crate::network::Network;
use clfcert_cert::{LinearController, sha256_hex};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file syntax of a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelFormat {
    Json,
    Toml,
    Onnx,
}

/// A loaded model.
#[derive(Clone, Debug)]
pub struct Model {
    pub network: Network,
    /// The controller stored in the file, if any (ONNX files carry none).
    pub controller: Option<LinearController>,
    pub format: ModelFormat,
    pub path: PathBuf,
    /// SHA-256 of the file's bytes, lowercase hex.
    pub sha256: String,
}

/// A problem inside a model file, before the file name is attached.
#[derive(Debug)]
pub(crate) struct ModelError {
    pub at: Option<String>,
    pub problem: String,
}

impl ModelError {
    pub(crate) fn at(at: impl Into<String>, problem: impl Into<String>) -> Self {
        ModelError {
            at: Some(at.into()),
            problem: problem.into(),
        }
    }
    pub(crate) fn whole(problem: impl Into<String>) -> Self {
        ModelError {
            at: None,
            problem: problem.into(),
        }
    }
}

fn detect(path: &Path, bytes: &[u8]) -> ModelFormat {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("json") => ModelFormat::Json,
        Some("toml") => ModelFormat::Toml,
        Some("onnx") => ModelFormat::Onnx,
        _ => match bytes
            .strip_prefix(b"\xef\xbb\xbf")
            .unwrap_or(bytes)
            .iter()
            .find(|b| !b.is_ascii_whitespace())
        {
            Some(b'{') => ModelFormat::Json,
            Some(b'[') | Some(b'#') => ModelFormat::Toml,
            _ => ModelFormat::Onnx,
        },
    }
}

/// Parses a model from its bytes; `path` names it in messages and selects the format.
pub fn parse_model(path: &Path, bytes: &[u8]) -> Result<Model, InputError> {
    let format = detect(path, bytes);
    let wrap = |e: ModelError| InputError::new(path, e.at, e.problem);
    let (layers, controller) = match format {
        ModelFormat::Onnx => (onnx::parse(bytes).map_err(wrap)?, None),
        ModelFormat::Json | ModelFormat::Toml => {
            let text = std::str::from_utf8(bytes)
                .map_err(|e| InputError::whole(path, format!("not UTF-8 text: {e}")))?;
            file::parse(crate::error::strip_bom(text), format == ModelFormat::Json).map_err(wrap)?
        }
    };
    let network = Network::new(layers).map_err(|e| InputError::at(path, e.at, e.problem))?;
    Ok(Model {
        network,
        controller,
        format,
        path: path.to_path_buf(),
        sha256: sha256_hex(bytes),
    })
}

/// Reads and parses a model file.
pub fn load_model(path: &Path) -> Result<Model, InputError> {
    let bytes = crate::source::read_bytes(path)?;
    parse_model(path, &bytes)
}

/// Serializes a network (and controller) in the JSON weight-file schema.
pub fn to_json(net: &Network, controller: Option<&LinearController>) -> String {
    use serde_json::json;
    let layers: Vec<_> = net
        .layers()
        .iter()
        .map(|l| {
            let rows: Vec<&[f64]> = (0..l.outputs).map(|j| l.row(j)).collect();
            let mut o =
                json!({ "weight": rows, "bias": l.bias, "activation": l.activation.name() });
            if let crate::activation::Activation::LeakyRelu { alpha } = l.activation {
                o["alpha"] = json!(alpha);
            }
            o
        })
        .collect();
    let mut doc = json!({ "layers": layers });
    if let Some(c) = controller {
        doc["controller"] =
            json!({ "type": "linear", "k": c.k, "law": "u = k[0]*d_e + k[1]*theta_e" });
    }
    serde_json::to_string_pretty(&doc).expect("JSON of finite numbers")
}
