//! The activation functions a model may use (their enclosures are in `clfcert-core`, the
//! checker's own in `clfcert-check`).

use serde::{Deserialize, Serialize};

/// An activation function applied elementwise after a layer's affine map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Activation {
    /// No activation: σ(z) = z.
    Identity,
    Tanh,
    /// max(z, 0).
    Relu,
    /// z for z ≥ 0, α·z otherwise, with 0 ≤ α ≤ 1.
    LeakyRelu {
        alpha: f64,
    },
    /// The logistic function 1/(1 + e⁻ᶻ).
    Sigmoid,
    /// ln(1 + eᶻ).
    Softplus,
}

impl Activation {
    /// The name used in model files (`"tanh"`, `"leaky_relu"`, …).
    pub fn name(&self) -> &'static str {
        match self {
            Activation::Identity => "identity",
            Activation::Tanh => "tanh",
            Activation::Relu => "relu",
            Activation::LeakyRelu { .. } => "leaky_relu",
            Activation::Sigmoid => "sigmoid",
            Activation::Softplus => "softplus",
        }
    }

    /// True for the activations with kinks (no classical derivative at 0).
    pub fn is_piecewise_linear(&self) -> bool {
        matches!(self, Activation::Relu | Activation::LeakyRelu { .. })
    }
}
