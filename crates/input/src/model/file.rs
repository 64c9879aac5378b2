//! The JSON / TOML weight-file schema (`docs/formats.md`), which reads the layout of
//! the reference models in `certificates/*.json` as they are:
//!
//! ```json
//! { "layers": [ { "weight": [[...], ...], "bias": [...], "activation": "tanh" }, ... ],
//!   "controller": { "type": "linear", "k": [k1, k2] } }
//! ```
//! `weight` is `[out][in]`; every layer, the output layer included, applies its activation.
//! The informational keys `vehicle`, `region`, `training`, `name`, `description` and
//! `metadata` are accepted and ignored; any other key is an error (it is probably a typo).

use super::ModelError;
use crate::activation::Activation;
use crate::network::Layer;
use clfcert_cert::LinearController;
use serde::Deserialize;
use serde::de::IgnoredAny;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileModel {
    layers: Vec<FileLayer>,
    #[serde(default)]
    controller: Option<FileController>,
    #[serde(default)]
    #[allow(dead_code)]
    vehicle: Option<IgnoredAny>,
    #[serde(default)]
    #[allow(dead_code)]
    region: Option<IgnoredAny>,
    #[serde(default)]
    #[allow(dead_code)]
    training: Option<IgnoredAny>,
    #[serde(default)]
    #[allow(dead_code)]
    name: Option<IgnoredAny>,
    #[serde(default)]
    #[allow(dead_code)]
    description: Option<IgnoredAny>,
    #[serde(default)]
    #[allow(dead_code)]
    metadata: Option<IgnoredAny>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLayer {
    weight: Vec<Vec<f64>>,
    bias: Vec<f64>,
    activation: String,
    /// Negative slope of `leaky_relu` (default 0.01, as in PyTorch and ONNX).
    #[serde(default)]
    alpha: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileController {
    #[serde(rename = "type")]
    kind: String,
    k: Vec<f64>,
    #[serde(default)]
    #[allow(dead_code)]
    law: Option<IgnoredAny>,
}

/// Parses an activation name as written in weight files and ONNX op types (case-insensitive).
pub fn activation_from_name(name: &str, alpha: Option<f64>) -> Option<Activation> {
    let a = match name.to_ascii_lowercase().replace(['-', ' '], "_").as_str() {
        "tanh" => Activation::Tanh,
        "relu" => Activation::Relu,
        "leaky_relu" | "leakyrelu" => Activation::LeakyRelu {
            alpha: alpha.unwrap_or(0.01),
        },
        "sigmoid" | "logistic" => Activation::Sigmoid,
        "softplus" => Activation::Softplus,
        "identity" | "none" | "linear" => Activation::Identity,
        _ => return None,
    };
    Some(a)
}

/// Layers and controller of a parsed file (`json` selects the syntax).
pub(super) fn parse(
    text: &str,
    json: bool,
) -> Result<(Vec<Layer>, Option<LinearController>), ModelError> {
    let model: FileModel = if json {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let inner = e.inner();
            ModelError {
                at: Some(format!("line {}: {}", inner.line(), e.path())),
                problem: strip_position(&inner.to_string()),
            }
        })?
    } else {
        let de = toml::Deserializer::parse(text).map_err(|e| toml_error(text, &e, None))?;
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            toml_error(text, e.inner(), Some(path))
        })?
    };
    let mut layers = Vec::with_capacity(model.layers.len());
    for (l, fl) in model.layers.into_iter().enumerate() {
        let inputs = fl.weight.first().map_or(0, |r| r.len());
        if let Some(r) = fl.weight.iter().position(|row| row.len() != inputs) {
            return Err(ModelError::at(
                format!("layers[{l}].weight[{r}]"),
                format!(
                    "row has {} entries but row 0 has {inputs}",
                    fl.weight[r].len()
                ),
            ));
        }
        if fl.alpha.is_some() && !fl.activation.eq_ignore_ascii_case("leaky_relu") {
            return Err(ModelError::at(
                format!("layers[{l}].alpha"),
                "alpha is only meaningful for leaky_relu",
            ));
        }
        let activation = activation_from_name(&fl.activation, fl.alpha).ok_or_else(|| {
            ModelError::at(
                format!("layers[{l}].activation"),
                format!(
                    "unsupported activation {:?} (supported: tanh, relu, leaky_relu, sigmoid, softplus, identity)",
                    fl.activation
                ),
            )
        })?;
        layers.push(Layer {
            inputs,
            outputs: fl.weight.len(),
            weight: fl.weight.into_iter().flatten().collect(),
            bias: fl.bias,
            activation,
        });
    }
    let controller = match model.controller {
        None => None,
        Some(c) => {
            if c.kind != "linear" {
                return Err(ModelError::at(
                    "controller.type",
                    format!(
                        "unsupported controller type {:?} (supported: \"linear\")",
                        c.kind
                    ),
                ));
            }
            if c.k.len() != 2 {
                return Err(ModelError::at(
                    "controller.k",
                    format!("has {} gains; a linear law u = k·x needs 2", c.k.len()),
                ));
            }
            if let Some(i) = c.k.iter().position(|k| !k.is_finite()) {
                return Err(ModelError::at(
                    format!("controller.k[{i}]"),
                    "non-finite gain",
                ));
            }
            Some(LinearController {
                k: [c.k[0], c.k[1]],
            })
        }
    };
    Ok((layers, controller))
}

/// serde_json appends " at line L column C"; the position is reported separately.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

fn toml_error(text: &str, e: &toml::de::Error, path: Option<String>) -> ModelError {
    let line = e.span().map(|s| crate::error::line_of(text, s.start));
    let at = match (line, path) {
        (Some(l), Some(p)) if !p.is_empty() && p != "." => Some(format!("line {l}: {p}")),
        (Some(l), _) => Some(format!("line {l}")),
        (None, Some(p)) => Some(p),
        (None, None) => None,
    };
    ModelError {
        at,
        problem: crate::error::toml_message(text, e),
    }
}
