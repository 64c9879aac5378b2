//! ONNX models: an MLP of `Gemm` (or `MatMul` + `Add`) layers with elementwise activations,
//! as PyTorch's `torch.onnx.export`, skl2onnx and tf2onnx write it (opset 9 or later).
//!
//! The reader follows the data path from the single graph input to the graph output:
//! - affine: `Gemm` (transA = 0, any transB; alpha/beta only when the scaled weights stay
//!   exact), `MatMul` with a constant right operand, `Add` of a constant;
//! - activations: `Tanh`, `Relu`, `LeakyRelu`, `Sigmoid`, `Softplus` (an activation that
//!   does not follow an affine map gets an exact identity layer in front);
//! - layout and type operators that keep the vector: `Identity`, `Cast` to float/double,
//!   `Reshape`, `Flatten`, `Squeeze`, `Unsqueeze` (they reorder no element of a 1×n row);
//! - shape computations off the data path (`Shape`, `Gather`, `Concat`, `Constant`, …), as
//!   exporters emit for a dynamic batch dimension, are skipped.
//!
//! Anything else is refused with the operator's name. Weights may be float32 or float64,
//! stored as `raw_data` or in the typed fields; float32 converts to binary64 exactly.

use super::ModelError;
use super::onnx_proto::*;
use crate::activation::Activation;
use crate::network::{Layer, Network};
use prost::Message;
use std::collections::{HashMap, HashSet};

/// A constant tensor of the graph.
struct Const {
    dims: Vec<i64>,
    values: Vec<f64>,
}

fn tensor_values(t: &TensorProto, what: &str) -> Result<Vec<f64>, ModelError> {
    if t.data_location == Some(1) {
        return Err(ModelError::at(
            what,
            "tensor data stored in an external file is not supported; embed the weights",
        ));
    }
    let n: i64 = t.dims.iter().product();
    let dt = t.data_type.unwrap_or(0);
    let values: Vec<f64> = match (dt, &t.raw_data) {
        (FLOAT, Some(raw)) if !raw.is_empty() || n == 0 => {
            if raw.len() % 4 != 0 {
                return Err(ModelError::at(
                    what,
                    format!("raw_data has {} bytes, not a multiple of 4", raw.len()),
                ));
            }
            raw.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
                .collect()
        }
        (DOUBLE, Some(raw)) if !raw.is_empty() || n == 0 => {
            if raw.len() % 8 != 0 {
                return Err(ModelError::at(
                    what,
                    format!("raw_data has {} bytes, not a multiple of 8", raw.len()),
                ));
            }
            raw.chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect()
        }
        (INT64, Some(raw)) if !raw.is_empty() => raw
            .chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")) as f64)
            .collect(),
        // Integer tensors (shapes, or integer weights: exact in binary64) may sit in raw_data
        // too; read there they used to count as empty ("has 0 values").
        (INT32, Some(raw)) if !raw.is_empty() => {
            if raw.len() % 4 != 0 {
                return Err(ModelError::at(
                    what,
                    format!("raw_data has {} bytes, not a multiple of 4", raw.len()),
                ));
            }
            raw.chunks_exact(4)
                .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
                .collect()
        }
        (FLOAT, _) => t.float_data.iter().map(|&v| v as f64).collect(),
        (DOUBLE, _) => t.double_data.clone(),
        (INT64, _) => t.int64_data.iter().map(|&v| v as f64).collect(),
        (INT32, _) => t.int32_data.iter().map(|&v| v as f64).collect(),
        _ => {
            return Err(ModelError::at(
                what,
                format!(
                    "tensor element type {dt} is not supported (weights must be float32 or float64)"
                ),
            ));
        }
    };
    if n < 0 || values.len() as i64 != n {
        return Err(ModelError::at(
            what,
            format!(
                "has {} values but its dims {:?} hold {n}",
                values.len(),
                t.dims
            ),
        ));
    }
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::at(
            what,
            format!("non-finite value {} at index {i}", values[i]),
        ));
    }
    Ok(values)
}

fn attr<'a>(node: &'a NodeProto, name: &str) -> Option<&'a AttributeProto> {
    node.attribute
        .iter()
        .find(|a| a.name.as_deref() == Some(name))
}

fn attr_i(node: &NodeProto, name: &str, default: i64) -> i64 {
    attr(node, name).and_then(|a| a.i).unwrap_or(default)
}

fn attr_f(node: &NodeProto, name: &str, default: f64) -> f64 {
    attr(node, name)
        .and_then(|a| a.f)
        .map_or(default, |f| f as f64)
}

/// Multiplies by `s` and insists the products are exact (so the certified network is the
/// one ONNX describes in real arithmetic).
fn scaled_exactly(v: &mut [f64], s: f64, what: &str) -> Result<(), ModelError> {
    if s == 1.0 {
        return Ok(());
    }
    for x in v.iter_mut() {
        let p = *x * s;
        if s.mul_add(*x, -p) != 0.0 || !p.is_finite() {
            return Err(ModelError::at(
                what,
                format!("scaling by {s} is not exact in binary64; export with alpha = beta = 1"),
            ));
        }
        *x = p;
    }
    Ok(())
}

/// A node's display name for messages: `node 3 (Gemm "fc1")`.
fn node_name(i: usize, node: &NodeProto) -> String {
    let op = node.op_type.as_deref().unwrap_or("?");
    match node.name.as_deref() {
        Some(n) if !n.is_empty() => format!("node {i} ({op} {n:?})"),
        _ => format!("node {i} ({op})"),
    }
}

/// Operators that exporters emit to compute shapes; skipped when off the data path.
const SHAPE_OPS: &[&str] = &[
    "Shape",
    "Gather",
    "Concat",
    "Constant",
    "Unsqueeze",
    "Squeeze",
    "Cast",
    "Identity",
    "Reshape",
    "Slice",
    "ConstantOfShape",
    "Range",
];

struct Reader {
    consts: HashMap<String, Const>,
    /// Values computed off the data path (shape arithmetic).
    side: HashSet<String>,
    layers: Vec<Layer>,
    /// True while the last layer is an affine map whose activation is not yet set.
    open: bool,
    width: usize,
    current: String,
}

impl Reader {
    fn konst(&self, name: &str, at: &str) -> Result<&Const, ModelError> {
        self.consts.get(name).ok_or_else(|| {
            ModelError::at(at, format!("operand {name:?} must be a constant (initializer); computed weights are not supported"))
        })
    }

    fn push_affine(&mut self, inputs: usize, outputs: usize, weight: Vec<f64>, bias: Vec<f64>) {
        self.layers.push(Layer {
            inputs,
            outputs,
            weight,
            bias,
            activation: Activation::Identity,
        });
        self.width = outputs;
        self.open = true;
    }

    fn identity_layer(&mut self, bias: Vec<f64>) {
        let n = self.width;
        let mut w = vec![0.0; n * n];
        for i in 0..n {
            w[i * n + i] = 1.0;
        }
        self.push_affine(n, n, w, bias);
    }

    fn bias_vector(&self, c: &Const, n: usize, at: &str) -> Result<Vec<f64>, ModelError> {
        let rank_ok = match c.dims.as_slice() {
            [] => true,
            [k] => *k as usize == n || *k == 1,
            [1, k] => *k as usize == n || *k == 1,
            _ => false,
        };
        if !rank_ok {
            return Err(ModelError::at(
                at,
                format!(
                    "bias of shape {:?} does not match the layer width {n}",
                    c.dims
                ),
            ));
        }
        Ok(if c.values.len() == n {
            c.values.clone()
        } else {
            vec![c.values[0]; n]
        })
    }

    fn data_node(&mut self, i: usize, node: &NodeProto) -> Result<(), ModelError> {
        let at = node_name(i, node);
        let op = node.op_type.as_deref().unwrap_or("");
        let out = node
            .output
            .first()
            .cloned()
            .ok_or_else(|| ModelError::at(&at, "node has no output"))?;
        let first_is_data = node.input.first().map(String::as_str) == Some(self.current.as_str());
        match op {
            "Gemm" => {
                if !first_is_data {
                    return Err(ModelError::at(
                        &at,
                        "the data vector must be Gemm's first operand",
                    ));
                }
                if attr_i(node, "transA", 0) != 0 {
                    return Err(ModelError::at(&at, "transA = 1 is not supported"));
                }
                let b = self.konst(node.input.get(1).map_or("", |s| s), &at)?;
                if b.dims.len() != 2 {
                    return Err(ModelError::at(
                        &at,
                        format!("weight has shape {:?}, expected a matrix", b.dims),
                    ));
                }
                let (r, c) = (b.dims[0] as usize, b.dims[1] as usize);
                let trans_b = attr_i(node, "transB", 0) != 0;
                let (outputs, inputs) = if trans_b { (r, c) } else { (c, r) };
                if inputs != self.width {
                    return Err(ModelError::at(
                        &at,
                        format!(
                            "weight {:?} takes {inputs} inputs but the vector has size {}",
                            b.dims, self.width
                        ),
                    ));
                }
                let mut w = if trans_b {
                    b.values.clone()
                } else {
                    transpose(&b.values, r, c)
                };
                scaled_exactly(&mut w, attr_f(node, "alpha", 1.0), &at)?;
                let mut bias = match node.input.get(2).filter(|s| !s.is_empty()) {
                    Some(name) => {
                        let c = self.konst(name, &at)?;
                        self.bias_vector(c, outputs, &at)?
                    }
                    None => vec![0.0; outputs],
                };
                scaled_exactly(&mut bias, attr_f(node, "beta", 1.0), &at)?;
                self.push_affine(inputs, outputs, w, bias);
            }
            "MatMul" => {
                if !first_is_data {
                    return Err(ModelError::at(
                        &at,
                        "the data vector must be MatMul's first operand",
                    ));
                }
                let b = self.konst(node.input.get(1).map_or("", |s| s), &at)?;
                let (r, c) = match b.dims.as_slice() {
                    [r, c] => (*r as usize, *c as usize),
                    [r] => (*r as usize, 1),
                    d => {
                        return Err(ModelError::at(
                            &at,
                            format!("weight has shape {d:?}, expected a matrix"),
                        ));
                    }
                };
                if r != self.width {
                    return Err(ModelError::at(
                        &at,
                        format!(
                            "weight {:?} takes {r} inputs but the vector has size {}",
                            b.dims, self.width
                        ),
                    ));
                }
                let w = transpose(&b.values, r, c);
                self.push_affine(r, c, w, vec![0.0; c]);
            }
            "Add" => {
                let other = node
                    .input
                    .iter()
                    .find(|s| **s != self.current)
                    .cloned()
                    .unwrap_or_default();
                if node.input.len() != 2 || !node.input.contains(&self.current) {
                    return Err(ModelError::at(
                        &at,
                        "Add must add a constant to the data vector",
                    ));
                }
                let c = self.consts.get(&other).ok_or_else(|| {
                    ModelError::at(
                        &at,
                        "Add of two computed values (a residual connection) is not supported",
                    )
                })?;
                let bias = self.bias_vector(c, self.width, &at)?;
                let last_bias_zero = self
                    .layers
                    .last()
                    .is_some_and(|l| l.bias.iter().all(|b| *b == 0.0));
                if self.open && last_bias_zero {
                    // MatMul followed by Add: the Add is the layer's bias, exactly.
                    self.layers.last_mut().expect("open layer").bias = bias;
                } else {
                    self.identity_layer(bias);
                }
            }
            "Tanh" | "Relu" | "LeakyRelu" | "Sigmoid" | "Softplus" => {
                let act = match op {
                    "Tanh" => Activation::Tanh,
                    "Relu" => Activation::Relu,
                    "LeakyRelu" => Activation::LeakyRelu {
                        alpha: attr_f(node, "alpha", 0.01),
                    },
                    "Sigmoid" => Activation::Sigmoid,
                    _ => Activation::Softplus,
                };
                if !self.open {
                    self.identity_layer(vec![0.0; self.width]);
                }
                self.layers.last_mut().expect("open layer").activation = act;
                self.open = false;
            }
            "Identity" | "Reshape" | "Flatten" | "Squeeze" | "Unsqueeze" => {
                if op == "Reshape" {
                    if let Some(shape) = node.input.get(1).and_then(|s| self.consts.get(s)) {
                        let n = self.width as f64;
                        let big = shape
                            .values
                            .iter()
                            .filter(|&&v| v != 1.0 && v != -1.0 && v != 0.0)
                            .count();
                        if big > 1
                            || shape
                                .values
                                .iter()
                                .any(|&v| v != 1.0 && v != -1.0 && v != 0.0 && v != n)
                        {
                            return Err(ModelError::at(
                                &at,
                                format!(
                                    "Reshape to {:?} does not keep a vector of size {}",
                                    shape.values, self.width
                                ),
                            ));
                        }
                    }
                }
            }
            "Cast" => {
                let to = attr_i(node, "to", 0);
                if to != FLOAT as i64 && to != DOUBLE as i64 {
                    return Err(ModelError::at(
                        &at,
                        format!(
                            "Cast to element type {to} would change the values; only float and double are accepted"
                        ),
                    ));
                }
            }
            "Shape" => {
                // Reads only the shape of the data: a side computation.
                self.side.insert(out);
                return Ok(());
            }
            other => {
                return Err(ModelError::at(
                    &at,
                    format!("unsupported operator {other:?} on the network's data path"),
                ));
            }
        }
        self.current = out;
        Ok(())
    }
}

fn transpose(v: &[f64], r: usize, c: usize) -> Vec<f64> {
    let mut t = vec![0.0; v.len()];
    for i in 0..r {
        for j in 0..c {
            t[j * r + i] = v[i * c + j];
        }
    }
    t
}

fn check_dims(vi: &ValueInfoProto, want_last: usize, what: &str) -> Result<(), ModelError> {
    let Some(tt) = vi.r#type.as_ref().and_then(|t| t.tensor_type.as_ref()) else {
        return Ok(());
    };
    if let Some(et) = tt.elem_type {
        if et != FLOAT && et != DOUBLE {
            return Err(ModelError::at(
                what,
                format!("element type {et} is not float or double"),
            ));
        }
    }
    let Some(shape) = &tt.shape else {
        return Ok(());
    };
    let dims: Vec<Option<i64>> = shape.dim.iter().map(|d| d.dim_value).collect();
    if let Some(Some(last)) = dims.last() {
        if *last as usize != want_last {
            return Err(ModelError::at(
                what,
                format!(
                    "has size {last}; {}",
                    if want_last == 2 {
                        "the input must be (d_e, theta_e), size 2"
                    } else {
                        "a CLF has one output"
                    }
                ),
            ));
        }
    }
    if dims
        .iter()
        .rev()
        .skip(1)
        .any(|d| matches!(d, Some(k) if *k != 1))
    {
        return Err(ModelError::at(
            what,
            format!("shape {dims:?} is not a (batch of) vector(s)"),
        ));
    }
    Ok(())
}

/// Reads an ONNX model into layers.
/// ONNX lists a graph's nodes in topological order: a node that uses a value a node at or
/// after it produces means a cycle (or a file out of order), refused with its own message.
fn topological(nodes: &[NodeProto]) -> Result<(), ModelError> {
    let mut producer: HashMap<&str, usize> = HashMap::new();
    for (j, n) in nodes.iter().enumerate() {
        for o in &n.output {
            producer.entry(o.as_str()).or_insert(j);
        }
    }
    for (i, n) in nodes.iter().enumerate() {
        for input in n.input.iter().filter(|s| !s.is_empty()) {
            if let Some(&j) = producer.get(input.as_str())
                && j >= i
            {
                return Err(ModelError::at(
                    node_name(i, n),
                    format!(
                        "uses {input:?}, which {} produces: the graph has a cycle or is not in topological order",
                        if j == i {
                            "this node itself".to_string()
                        } else {
                            node_name(j, &nodes[j])
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}

pub(super) fn parse(bytes: &[u8]) -> Result<Vec<Layer>, ModelError> {
    if bytes.is_empty() {
        return Err(ModelError::whole(
            "the file is empty (0 bytes): not an ONNX model",
        ));
    }
    let model = ModelProto::decode(bytes)
        .map_err(|e| ModelError::whole(format!("not a valid ONNX (protobuf) file: {e}")))?;
    let opset = model
        .opset_import
        .iter()
        .find(|o| matches!(o.domain.as_deref(), None | Some("") | Some("ai.onnx")))
        .and_then(|o| o.version);
    match opset {
        None if model.graph.is_none() => {
            return Err(ModelError::whole(
                "not an ONNX model: it declares no opset and has no graph",
            ));
        }
        None => {
            return Err(ModelError::at(
                "opset_import",
                "no default-domain opset is declared",
            ));
        }
        Some(v) if v < 9 => {
            return Err(ModelError::at(
                "opset_import",
                format!("opset {v} is older than 9 (not supported)"),
            ));
        }
        _ => {}
    }
    let graph = model
        .graph
        .ok_or_else(|| ModelError::whole("the model has no graph"))?;
    let mut consts = HashMap::new();
    for (i, t) in graph.initializer.iter().enumerate() {
        let name = t.name.clone().unwrap_or_default();
        let values = tensor_values(t, &format!("initializer {name:?}")).map_err(|e| {
            if e.at.is_none() {
                ModelError::at(format!("initializer {i}"), e.problem)
            } else {
                e
            }
        })?;
        consts.insert(
            name,
            Const {
                dims: t.dims.clone(),
                values,
            },
        );
    }
    let inputs: Vec<&ValueInfoProto> = graph
        .input
        .iter()
        .filter(|v| !consts.contains_key(v.name.as_deref().unwrap_or("")))
        .collect();
    let input = match inputs.as_slice() {
        [one] => *one,
        [] => return Err(ModelError::at("graph.input", "the graph has no data input")),
        more => {
            return Err(ModelError::at(
                "graph.input",
                format!("the graph has {} data inputs; a CLF takes one", more.len()),
            ));
        }
    };
    check_dims(
        input,
        2,
        &format!("input {:?}", input.name.as_deref().unwrap_or("")),
    )?;
    let mut r = Reader {
        consts,
        side: HashSet::new(),
        layers: Vec::new(),
        open: false,
        width: 2,
        current: input.name.clone().unwrap_or_default(),
    };
    topological(&graph.node)?;
    for (i, node) in graph.node.iter().enumerate() {
        if !matches!(node.domain.as_deref(), None | Some("") | Some("ai.onnx")) {
            return Err(ModelError::at(
                node_name(i, node),
                format!(
                    "operator domain {:?} is not supported",
                    node.domain.as_deref().unwrap_or("")
                ),
            ));
        }
        let op = node.op_type.as_deref().unwrap_or("");
        if node.input.contains(&r.current) {
            r.data_node(i, node)?;
            continue;
        }
        // Off the data path: only shape arithmetic on constants and side values.
        let known = |s: &String| s.is_empty() || r.consts.contains_key(s) || r.side.contains(s);
        if !SHAPE_OPS.contains(&op) {
            return Err(ModelError::at(
                node_name(i, node),
                format!("unsupported operator {op:?}"),
            ));
        }
        if !node.input.iter().all(known) {
            return Err(ModelError::at(
                node_name(i, node),
                "uses a value that is neither a constant nor the network's data vector (branching graphs are not supported)",
            ));
        }
        if op == "Constant" {
            if let (Some(t), Some(name)) = (
                attr(node, "value").and_then(|a| a.t.as_ref()),
                node.output.first(),
            ) {
                let values = tensor_values(t, &node_name(i, node))?;
                r.consts.insert(
                    name.clone(),
                    Const {
                        dims: t.dims.clone(),
                        values,
                    },
                );
                continue;
            }
        }
        r.side.extend(node.output.iter().cloned());
    }
    let output = match graph.output.as_slice() {
        [one] => one,
        [] => return Err(ModelError::at("graph.output", "the graph has no output")),
        more => {
            return Err(ModelError::at(
                "graph.output",
                format!("the graph has {} outputs; a CLF has one", more.len()),
            ));
        }
    };
    let out_name = output.name.clone().unwrap_or_default();
    if out_name != r.current {
        return Err(ModelError::at(
            "graph.output",
            format!(
                "output {out_name:?} is not the end of the MLP chain (which ends at {:?})",
                r.current
            ),
        ));
    }
    check_dims(output, 1, &format!("output {out_name:?}"))?;
    if r.layers.is_empty() {
        return Err(ModelError::whole("the graph contains no layer"));
    }
    Ok(r.layers)
}

/// How [`write()`] lays out the graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    F32,
    F64,
}

/// Options of [`write()`].
#[derive(Clone, Copy, Debug)]
pub struct WriteOptions {
    pub precision: Precision,
    /// `MatMul` + `Add` per layer instead of `Gemm`.
    pub matmul: bool,
    /// A symbolic batch dimension `N` instead of 1.
    pub dynamic_batch: bool,
    /// Weights in `raw_data` instead of the typed fields.
    pub raw: bool,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            precision: Precision::F32,
            matmul: false,
            dynamic_batch: false,
            raw: true,
        }
    }
}

fn tensor(name: &str, dims: Vec<i64>, v: &[f64], o: &WriteOptions) -> TensorProto {
    let mut t = TensorProto {
        dims,
        name: Some(name.into()),
        ..Default::default()
    };
    match (o.precision, o.raw) {
        (Precision::F32, true) => {
            t.data_type = Some(FLOAT);
            t.raw_data = Some(v.iter().flat_map(|x| (*x as f32).to_le_bytes()).collect());
        }
        (Precision::F32, false) => {
            t.data_type = Some(FLOAT);
            t.float_data = v.iter().map(|x| *x as f32).collect();
        }
        (Precision::F64, true) => {
            t.data_type = Some(DOUBLE);
            t.raw_data = Some(v.iter().flat_map(|x| x.to_le_bytes()).collect());
        }
        (Precision::F64, false) => {
            t.data_type = Some(DOUBLE);
            t.double_data = v.to_vec();
        }
    }
    t
}

fn value_info(name: &str, width: usize, o: &WriteOptions) -> ValueInfoProto {
    let batch = if o.dynamic_batch {
        Dimension {
            dim_value: None,
            dim_param: Some("N".into()),
        }
    } else {
        Dimension {
            dim_value: Some(1),
            dim_param: None,
        }
    };
    let elem = if o.precision == Precision::F32 {
        FLOAT
    } else {
        DOUBLE
    };
    ValueInfoProto {
        name: Some(name.into()),
        r#type: Some(TypeProto {
            tensor_type: Some(TypeProtoTensor {
                elem_type: Some(elem),
                shape: Some(TensorShapeProto {
                    dim: vec![
                        batch,
                        Dimension {
                            dim_value: Some(width as i64),
                            dim_param: None,
                        },
                    ],
                }),
            }),
        }),
    }
}

/// Writes `net` as an ONNX model (opset 13, input `x` [batch, 2], output `V` [batch, 1]).
/// With float32 precision every weight must be exactly representable in float32, so the
/// file describes the same network; otherwise this returns an error naming the weight.
pub fn write(net: &Network, o: &WriteOptions) -> Result<Vec<u8>, String> {
    if o.precision == Precision::F32 {
        for (l, layer) in net.layers().iter().enumerate() {
            for (k, w) in layer.weight.iter().chain(&layer.bias).enumerate() {
                if (*w as f32) as f64 != *w {
                    return Err(format!(
                        "layers[{l}] value {k} ({w}) is not exactly representable in float32"
                    ));
                }
            }
        }
    }
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let mut cur = "x".to_string();
    let n = net.layers().len();
    for (l, layer) in net.layers().iter().enumerate() {
        let (w, b) = (format!("W{}", l + 1), format!("b{}", l + 1));
        let z = format!("z{}", l + 1);
        let last = l + 1 == n;
        let after = if last && layer.activation == Activation::Identity {
            "V".to_string()
        } else {
            z.clone()
        };
        if o.matmul {
            let wt = transpose(&layer.weight, layer.outputs, layer.inputs); // [in][out]
            inits.push(tensor(
                &w,
                vec![layer.inputs as i64, layer.outputs as i64],
                &wt,
                o,
            ));
            inits.push(tensor(&b, vec![layer.outputs as i64], &layer.bias, o));
            let m = format!("m{}", l + 1);
            nodes.push(NodeProto {
                input: vec![cur.clone(), w],
                output: vec![m.clone()],
                op_type: Some("MatMul".into()),
                ..Default::default()
            });
            nodes.push(NodeProto {
                input: vec![m, b],
                output: vec![after.clone()],
                op_type: Some("Add".into()),
                ..Default::default()
            });
        } else {
            inits.push(tensor(
                &w,
                vec![layer.outputs as i64, layer.inputs as i64],
                &layer.weight,
                o,
            ));
            inits.push(tensor(&b, vec![layer.outputs as i64], &layer.bias, o));
            let trans = AttributeProto {
                name: Some("transB".into()),
                i: Some(1),
                r#type: Some(2),
                ..Default::default()
            };
            nodes.push(NodeProto {
                input: vec![cur.clone(), w, b],
                output: vec![after.clone()],
                op_type: Some("Gemm".into()),
                attribute: vec![trans],
                ..Default::default()
            });
        }
        cur = after;
        let op = match layer.activation {
            Activation::Identity => None,
            Activation::Tanh => Some("Tanh"),
            Activation::Relu => Some("Relu"),
            Activation::LeakyRelu { .. } => Some("LeakyRelu"),
            Activation::Sigmoid => Some("Sigmoid"),
            Activation::Softplus => Some("Softplus"),
        };
        if let Some(op) = op {
            let a = if last {
                "V".to_string()
            } else {
                format!("a{}", l + 1)
            };
            let mut attribute = vec![];
            if let Activation::LeakyRelu { alpha } = layer.activation {
                if (alpha as f32) as f64 != alpha {
                    return Err(format!(
                        "layers[{l}] leaky_relu alpha {alpha} is not a float32 (ONNX stores it as one)"
                    ));
                }
                attribute.push(AttributeProto {
                    name: Some("alpha".into()),
                    f: Some(alpha as f32),
                    r#type: Some(1),
                    ..Default::default()
                });
            }
            nodes.push(NodeProto {
                input: vec![cur.clone()],
                output: vec![a.clone()],
                op_type: Some(op.into()),
                attribute,
                ..Default::default()
            });
            cur = a;
        }
    }
    let model = ModelProto {
        ir_version: Some(8),
        producer_name: Some(format!("clfcert {}", env!("CARGO_PKG_VERSION"))),
        graph: Some(GraphProto {
            node: nodes,
            name: Some("clf".into()),
            initializer: inits,
            input: vec![value_info("x", 2, o)],
            output: vec![value_info("V", 1, o)],
        }),
        opset_import: vec![OperatorSetIdProto {
            domain: Some(String::new()),
            version: Some(13),
        }],
    };
    Ok(model.encode_to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::activation::Activation;
    use crate::network::{Layer, Network};

    fn net() -> Network {
        Network::new(vec![
            Layer {
                inputs: 2,
                outputs: 2,
                weight: vec![1.0, 2.0, -1.0, 0.5],
                bias: vec![0.0, 1.0],
                activation: Activation::Tanh,
            },
            Layer {
                inputs: 2,
                outputs: 1,
                weight: vec![1.0, -1.0],
                bias: vec![0.0],
                activation: Activation::Identity,
            },
        ])
        .unwrap()
    }

    fn model() -> ModelProto {
        ModelProto::decode(write(&net(), &WriteOptions::default()).unwrap().as_slice()).unwrap()
    }

    /// Regression (issue 15): a graph whose nodes are out of order (or cyclic) said
    /// "branching graphs are not supported"; it is now named as such.
    #[test]
    fn regression_a_cycle_or_out_of_order_graph_has_its_own_message() {
        let mut m = model();
        let g = m.graph.as_mut().unwrap();
        assert!(g.node.len() >= 2);
        g.node.reverse();
        let e = parse(&m.encode_to_vec()).unwrap_err();
        assert!(
            e.problem.contains("cycle or is not in topological order"),
            "{e:?}"
        );
        // A node feeding itself.
        let mut m = model();
        let g = m.graph.as_mut().unwrap();
        let out = g.node[0].output[0].clone();
        g.node[0].input.push(out);
        let e = parse(&m.encode_to_vec()).unwrap_err();
        assert!(e.problem.contains("this node itself"), "{e:?}");
    }

    /// Regression (issue 15): int32 weights stored in raw_data read as "0 values"; they are
    /// read (integers are exact in binary64).
    #[test]
    fn regression_int32_weights_in_raw_data_are_read() {
        let mut m = model();
        let g = m.graph.as_mut().unwrap();
        let t = g
            .initializer
            .iter_mut()
            .find(|t| t.dims == vec![2, 2])
            .expect("the first layer's weight");
        let ints: [i32; 4] = [1, 2, -1, 3];
        t.data_type = Some(INT32);
        t.raw_data = Some(ints.iter().flat_map(|v| v.to_le_bytes()).collect());
        t.float_data.clear();
        let layers = parse(&m.encode_to_vec()).unwrap();
        let mut w = layers[0].weight.clone();
        w.sort_by(f64::total_cmp);
        assert_eq!(w, vec![-1.0, 1.0, 2.0, 3.0]);
    }
}
