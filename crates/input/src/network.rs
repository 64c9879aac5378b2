//! The neural CLF: a multilayer perceptron V: ℝ² → ℝ on x = (d_e, θ_e).
//!
//! A [`Network`] is validated on construction (non-empty, input 2, output 1, shapes that
//! chain, finite weights), so every later stage may rely on it. Its weights are binary64
//! numbers and V is the real-number function they define; model files in float32 convert
//! exactly.
//!
//! Evaluation is not here: the prover and the monitor evaluate it with `clfcert-core`
//! (generic over the arithmetic), the checker with its own MPFR code.

use crate::activation::Activation;
use thiserror::Error;

/// One layer: z = W a + b, then the activation.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub inputs: usize,
    pub outputs: usize,
    /// Row-major, `outputs × inputs`.
    pub weight: Vec<f64>,
    pub bias: Vec<f64>,
    pub activation: Activation,
}

impl Layer {
    /// Row `j` of the weight matrix.
    #[inline(always)]
    pub fn row(&self, j: usize) -> &[f64] {
        &self.weight[j * self.inputs..(j + 1) * self.inputs]
    }
}

/// A shape or value problem found while validating a network; `at` names the place
/// (`layers[1].weight[0][3]`).
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{at}: {problem}")]
pub struct NetworkError {
    pub at: String,
    pub problem: String,
}

fn net_err(at: impl Into<String>, problem: impl Into<String>) -> NetworkError {
    NetworkError {
        at: at.into(),
        problem: problem.into(),
    }
}

/// A validated MLP from ℝ² to ℝ.
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    layers: Vec<Layer>,
}

impl Network {
    /// Validates and builds a network.
    pub fn new(layers: Vec<Layer>) -> Result<Network, NetworkError> {
        if layers.is_empty() {
            return Err(net_err("layers", "the network has no layers"));
        }
        let mut width = 2;
        for (l, layer) in layers.iter().enumerate() {
            let at = |f: &str| format!("layers[{l}].{f}");
            if layer.inputs != width {
                let what = if l == 0 {
                    "the network input (d_e, theta_e)".to_string()
                } else {
                    format!("layer {} output", l - 1)
                };
                return Err(net_err(
                    at("weight"),
                    format!("takes {} inputs but {what} has size {width}", layer.inputs),
                ));
            }
            if layer.outputs == 0 {
                return Err(net_err(at("weight"), "layer has no outputs"));
            }
            if layer.weight.len() != layer.inputs * layer.outputs {
                return Err(net_err(
                    at("weight"),
                    format!(
                        "has {} entries, expected {}×{}",
                        layer.weight.len(),
                        layer.outputs,
                        layer.inputs
                    ),
                ));
            }
            if layer.bias.len() != layer.outputs {
                return Err(net_err(
                    at("bias"),
                    format!(
                        "has {} entries, expected {}",
                        layer.bias.len(),
                        layer.outputs
                    ),
                ));
            }
            if let Some(k) = layer.weight.iter().position(|w| !w.is_finite()) {
                return Err(net_err(
                    format!(
                        "layers[{l}].weight[{}][{}]",
                        k / layer.inputs,
                        k % layer.inputs
                    ),
                    format!("non-finite weight {}", layer.weight[k]),
                ));
            }
            if let Some(k) = layer.bias.iter().position(|b| !b.is_finite()) {
                return Err(net_err(
                    format!("layers[{l}].bias[{k}]"),
                    format!("non-finite bias {}", layer.bias[k]),
                ));
            }
            if let Activation::LeakyRelu { alpha } = layer.activation {
                if !(0.0..=1.0).contains(&alpha) {
                    return Err(net_err(
                        at("activation"),
                        format!("leaky_relu slope alpha = {alpha} outside [0, 1] is not supported"),
                    ));
                }
            }
            width = layer.outputs;
        }
        if width != 1 {
            return Err(net_err(
                format!("layers[{}]", layers.len() - 1),
                format!("the network output has size {width}; a CLF has one output"),
            ));
        }
        Ok(Network { layers })
    }

    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// SHA-256 (hex) of the network as parsed: per layer its sizes, activation (name and
    /// parameter) and the bits of every weight and bias, in order. Two files that parse to
    /// the same network have the same digest, whatever their format; a file that two
    /// parsers read differently does not.
    pub fn digest(&self) -> String {
        let mut bytes = Vec::new();
        for l in &self.layers {
            bytes.extend_from_slice(&(l.inputs as u64).to_le_bytes());
            bytes.extend_from_slice(&(l.outputs as u64).to_le_bytes());
            let name = l.activation.name().as_bytes();
            bytes.extend_from_slice(&(name.len() as u64).to_le_bytes());
            bytes.extend_from_slice(name);
            let alpha = match l.activation {
                Activation::LeakyRelu { alpha } => alpha,
                _ => 0.0,
            };
            bytes.extend_from_slice(&alpha.to_bits().to_le_bytes());
            for x in l.weight.iter().chain(&l.bias) {
                bytes.extend_from_slice(&x.to_bits().to_le_bytes());
            }
        }
        clfcert_cert::sha256_hex(&bytes)
    }

    /// The widest layer (workspace size).
    pub fn max_width(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.outputs)
            .max()
            .unwrap_or(1)
            .max(2)
    }

    /// True if some activation has kinks (Relu, LeakyRelu).
    pub fn is_piecewise_linear(&self) -> bool {
        self.layers
            .iter()
            .any(|l| l.activation.is_piecewise_linear())
    }

    /// A short description such as `2-6-1 tanh`.
    pub fn describe(&self) -> String {
        let mut dims = vec![2.to_string()];
        dims.extend(self.layers.iter().map(|l| l.outputs.to_string()));
        let mut acts: Vec<&str> = self.layers.iter().map(|l| l.activation.name()).collect();
        acts.dedup();
        format!("{} {}", dims.join("-"), acts.join("/"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-3-2-1 network.
    fn sample_net(act: Activation) -> Network {
        let layer = |inputs: usize, outputs: usize, activation| Layer {
            inputs,
            outputs,
            weight: (0..inputs * outputs)
                .map(|i| 0.3 + 0.1 * i as f64)
                .collect(),
            bias: vec![0.1; outputs],
            activation,
        };
        Network::new(vec![
            layer(2, 3, act),
            layer(3, 2, act),
            layer(2, 1, Activation::Tanh),
        ])
        .unwrap()
    }

    #[test]
    fn validation_names_the_problem() {
        let good = sample_net(Activation::Tanh);
        let mut layers = good.layers().to_vec();
        layers[1].weight[4] = f64::NAN;
        let e = Network::new(layers).unwrap_err();
        assert_eq!(e.at, "layers[1].weight[1][1]");
        let mut layers = good.layers().to_vec();
        layers[0].inputs = 3;
        assert!(
            Network::new(layers)
                .unwrap_err()
                .problem
                .contains("takes 3 inputs")
        );
        assert_eq!(Network::new(vec![]).unwrap_err().at, "layers");
        let mut layers = good.layers().to_vec();
        layers.pop();
        assert!(
            Network::new(layers)
                .unwrap_err()
                .problem
                .contains("output has size 2")
        );
        let mut layers = good.layers().to_vec();
        layers[2].bias = vec![];
        assert_eq!(Network::new(layers).unwrap_err().at, "layers[2].bias");
    }

    #[test]
    fn describe_lists_the_shape() {
        assert_eq!(sample_net(Activation::Relu).describe(), "2-3-2-1 relu/tanh");
    }
}
