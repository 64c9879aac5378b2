//! `clfcert.Model`: a CLF network read from a file or bytes (ONNX, JSON, TOML) or built from
//! numpy arrays, with the bytes it was read from (what a certificate's `model.sha256` is of).

use crate::errors;
use crate::source;
use clfcert_core::network::Evaluate;
use clfcert_input::model::{Model as RustModel, ModelFormat, parse_model, to_json};
use clfcert_input::network::{Layer, Network};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::path::Path;

/// A layer as numpy arrays: (W, b, activation).
type NumpyLayer<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, String);

/// A CLF network V(d_e, θ_e): layers of affine maps and activations, from ℝ² to ℝ.
#[pyclass(frozen, module = "clfcert")]
pub struct Model {
    pub inner: RustModel,
    /// The bytes the model was read from (for `from_layers`, its JSON weight file).
    pub bytes: Vec<u8>,
}

/// Reads a model: a path, bytes (e.g. `torch.onnx.export` into an `io.BytesIO`, whose
/// `getvalue()` is taken), or a file-like object. The format is the file's extension, or
/// for bytes the content (`{`: JSON, `[` or `#`: TOML, else ONNX).
#[pyfunction]
pub fn load_model(source: &Bound<'_, PyAny>) -> PyResult<Model> {
    let inp = source::input(source, "<model bytes>", false)?;
    let inner = parse_model(&inp.name, &inp.bytes).map_err(|e| errors::input(&e))?;
    Ok(Model {
        inner,
        bytes: inp.bytes,
    })
}

fn layer(i: usize, item: &Bound<'_, PyAny>) -> PyResult<Layer> {
    let at = |f: &str| format!("layers[{i}].{f}");
    let (w, b, act): (PyReadonlyArray2<f64>, PyReadonlyArray1<f64>, String) =
        item.extract().map_err(|_| {
            errors::argument(
                &format!("layers[{i}]"),
                "expected (W, b, activation): a 2-D float array (outputs × inputs), a 1-D float array and a name",
            )
        })?;
    let (w, b) = (w.as_array(), b.as_array());
    let (outputs, inputs) = w.dim();
    if b.len() != outputs {
        return Err(errors::argument(
            &at("bias"),
            format!("has {} entries, the weight has {outputs} rows", b.len()),
        ));
    }
    let (name, alpha) = match act.split_once(':') {
        Some((n, a)) => (n, a.trim().parse::<f64>().ok()),
        None => (act.as_str(), None),
    };
    let activation = clfcert_input::model::activation_from_name(name, alpha).ok_or_else(|| {
        errors::argument(
            &at("activation"),
            format!(
                "{act:?} is not one of identity, tanh, relu, leaky_relu:ALPHA, sigmoid, softplus"
            ),
        )
    })?;
    Ok(Layer {
        inputs,
        outputs,
        weight: w.iter().copied().collect(),
        bias: b.iter().copied().collect(),
        activation,
    })
}

#[pymethods]
impl Model {
    /// A model from `[(W, b, activation), …]`: W a 2-D array of shape (outputs, inputs) (the
    /// layout of `torch.nn.Linear.weight`), b a 1-D array, activation a name (`"tanh"`,
    /// `"relu"`, `"leaky_relu:0.01"`, `"sigmoid"`, `"softplus"`, `"identity"`). The first
    /// layer takes (d_e, θ_e), the last gives one output.
    #[staticmethod]
    fn from_layers(layers: &Bound<'_, PyAny>) -> PyResult<Model> {
        let mut out = Vec::new();
        for (i, item) in layers.try_iter()?.enumerate() {
            out.push(layer(i, &item?)?);
        }
        let net = Network::new(out).map_err(|e| errors::argument(&e.at, e.problem))?;
        let bytes = to_json(&net, None).into_bytes();
        let inner = parse_model(Path::new("<layers>.json"), &bytes)
            .map_err(|e| errors::internal(format!("a model did not read back: {e}")))?;
        Ok(Model { inner, bytes })
    }

    /// The layers as `[(W, b, activation), …]` numpy arrays (the inverse of `from_layers`).
    fn layers<'py>(&self, py: Python<'py>) -> PyResult<Vec<NumpyLayer<'py>>> {
        self.inner
            .network
            .layers()
            .iter()
            .map(|l| {
                let rows: Vec<Vec<f64>> = (0..l.outputs).map(|j| l.row(j).to_vec()).collect();
                let w =
                    PyArray2::from_vec2(py, &rows).map_err(|e| errors::internal(e.to_string()))?;
                let name = match l.activation {
                    clfcert_input::activation::Activation::LeakyRelu { alpha } => {
                        format!("leaky_relu:{alpha}")
                    }
                    a => a.name().to_string(),
                };
                Ok((w, l.bias.clone().into_pyarray(py), name))
            })
            .collect()
    }

    /// V(d_e, θ_e) in binary64 (not an enclosure: for training and plots).
    fn value(&self, d: f64, theta: f64) -> f64 {
        self.inner.network.value_f64([d, theta])
    }

    /// The architecture, e.g. `"2-6-1 tanh/identity"`.
    #[getter]
    fn architecture(&self) -> String {
        self.inner.network.describe()
    }

    /// SHA-256 of the model's bytes (what certificates name it by).
    #[getter]
    fn sha256(&self) -> &str {
        &self.inner.sha256
    }

    /// `"onnx"`, `"json"` or `"toml"`.
    #[getter]
    fn format(&self) -> &'static str {
        match self.inner.format {
            ModelFormat::Onnx => "onnx",
            ModelFormat::Json => "json",
            ModelFormat::Toml => "toml",
        }
    }

    /// The linear controller stored in the file, `(k1, k2)` for u = k1 d_e + k2 θ_e, or None.
    #[getter]
    fn controller(&self) -> Option<(f64, f64)> {
        self.inner.controller.map(|c| (c.k[0], c.k[1]))
    }

    /// The bytes the model was read from.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.bytes)
    }

    /// Writes the model's bytes to `path` (whole or not at all), so that `clfcert audit`
    /// finds the file a certificate of this model names.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = source::path(path, "path")?;
        clfcert::certificate::write_atomic(&p, &self.bytes).map_err(errors::prover)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model({}, {}, sha256={}…)",
            self.architecture(),
            self.format(),
            &self.inner.sha256[..12]
        )
    }
}
