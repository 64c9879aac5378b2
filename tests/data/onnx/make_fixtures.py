"""Builds the ONNX fixtures of tests/model_formats.rs the way common exporters lay them out.

Run once with the `onnx` and `numpy` Python packages (not needed by the build or CI):
    python3 tests/data/onnx/make_fixtures.py
Each fixture's expected network is stored next to it as JSON (same weights), so the Rust
tests compare the ONNX reader against the JSON reader.
"""
import json, os
import numpy as np
import onnx
from onnx import helper as h, numpy_helper as nh, TensorProto as T

HERE = os.path.dirname(os.path.abspath(__file__))
rng = np.random.default_rng(7)

def layers(sizes, acts, dtype=np.float32):
    out = []
    for (i, o), a in zip(zip(sizes[:-1], sizes[1:]), acts):
        out.append((rng.normal(size=(o, i)).astype(dtype), rng.normal(size=(o,)).astype(dtype), a))
    return out

def save(name, graph, ls, opset=13, alpha=None):
    m = h.make_model(graph, opset_imports=[h.make_opsetid("", opset)], producer_name="fixture")
    m.ir_version = 8
    onnx.save(m, os.path.join(HERE, name + ".onnx"))
    if ls is not None:
        doc = {"layers": []}
        for w, b, a in ls:
            l = {"weight": w.astype(np.float64).tolist(), "bias": b.astype(np.float64).tolist(), "activation": a}
            if a == "leaky_relu" and alpha is not None:
                l["alpha"] = float(np.float32(alpha))
            doc["layers"].append(l)
        json.dump(doc, open(os.path.join(HERE, name + ".json"), "w"), indent=1)

def vi(name, elem, dims):
    return h.make_tensor_value_info(name, elem, dims)

OPS = {"tanh": "Tanh", "relu": "Relu", "sigmoid": "Sigmoid", "softplus": "Softplus", "leaky_relu": "LeakyRelu"}

# 1. PyTorch style: dynamic batch, Gemm(transB=1) + activation, Flatten in front, Identity behind.
ls = layers([2, 5, 4, 1], ["tanh", "tanh", "tanh"])
nodes, inits, cur = [h.make_node("Flatten", ["input"], ["flat"], axis=1)], [], "flat"
for k, (w, b, a) in enumerate(ls):
    inits += [nh.from_array(w, f"fc{k}.weight"), nh.from_array(b, f"fc{k}.bias")]
    nodes.append(h.make_node("Gemm", [cur, f"fc{k}.weight", f"fc{k}.bias"], [f"g{k}"], alpha=1.0, beta=1.0, transB=1, name=f"/fc{k}/Gemm"))
    nodes.append(h.make_node(OPS[a], [f"g{k}"], [f"a{k}"]))
    cur = f"a{k}"
nodes.append(h.make_node("Identity", [cur], ["output"]))
save("torch_gemm_dynamic", h.make_graph(nodes, "torch", [vi("input", T.FLOAT, ["batch_size", 2])], [vi("output", T.FLOAT, ["batch_size", 1])], inits), ls)

# 2. tf2onnx / skl2onnx style: MatMul + Add, float64 typed fields, Cast and a constant Reshape.
ls = layers([2, 6, 1], ["relu", "identity"], np.float64)
nodes = [h.make_node("Cast", ["x"], ["xc"], to=T.DOUBLE), h.make_node("Reshape", ["xc", "shape"], ["xr"])]
inits = [nh.from_array(np.array([-1, 2], dtype=np.int64), "shape")]
cur = "xr"
for k, (w, b, a) in enumerate(ls):
    wt = h.make_tensor(f"W{k}", T.DOUBLE, [w.shape[1], w.shape[0]], w.T.flatten().tolist())  # typed double_data
    bt = h.make_tensor(f"B{k}", T.DOUBLE, [b.shape[0]], b.tolist())
    inits += [wt, bt]
    nodes.append(h.make_node("MatMul", [cur, f"W{k}"], [f"m{k}"]))
    nodes.append(h.make_node("Add", [f"m{k}", f"B{k}"], [f"z{k}"]))
    cur = f"z{k}"
    if a != "identity":
        nodes.append(h.make_node(OPS[a], [cur], [f"a{k}"]))
        cur = f"a{k}"
nodes.append(h.make_node("Identity", [cur], ["y"]))
save("tf_matmul_add_f64", h.make_graph(nodes, "tf", [vi("x", T.DOUBLE, ["N", 2])], [vi("y", T.DOUBLE, ["N", 1])], inits), ls)

# 3. PyTorch x.view(x.size(0), -1): Shape -> Gather -> Unsqueeze -> Concat -> Reshape.
ls = layers([2, 4, 1], ["leaky_relu", "sigmoid"])
nodes = [
    h.make_node("Shape", ["x"], ["s"]),
    h.make_node("Constant", [], ["zero"], value=nh.from_array(np.array(0, dtype=np.int64))),
    h.make_node("Gather", ["s", "zero"], ["n"], axis=0),
    h.make_node("Unsqueeze", ["n", "axes"], ["n1"]),
    h.make_node("Constant", [], ["minus1"], value=nh.from_array(np.array([-1], dtype=np.int64))),
    h.make_node("Concat", ["n1", "minus1"], ["shape"], axis=0),
    h.make_node("Reshape", ["x", "shape"], ["xv"]),
]
inits = [nh.from_array(np.array([0], dtype=np.int64), "axes")]
cur = "xv"
for k, (w, b, a) in enumerate(ls):
    wt = h.make_tensor(f"W{k}", T.FLOAT, list(w.shape), w.flatten().tolist())  # typed float_data
    inits += [wt, nh.from_array(b, f"b{k}")]
    nodes.append(h.make_node("Gemm", [cur, f"W{k}", f"b{k}"], [f"g{k}"], transB=1))
    if a == "leaky_relu":
        nodes.append(h.make_node("LeakyRelu", [f"g{k}"], [f"a{k}"], alpha=0.1))
    else:
        nodes.append(h.make_node(OPS[a], [f"g{k}"], [f"a{k}"]))
    cur = f"a{k}"
save("torch_view_leaky", h.make_graph(nodes, "view", [vi("x", T.FLOAT, ["batch", 2])], [vi(cur, T.FLOAT, ["batch", 1])], inits), ls, alpha=0.1)

# 4. Softplus hidden layer, no output activation, Gemm without transB (weights [in][out]), opset 9.
ls = layers([2, 3, 1], ["softplus", "identity"])
nodes, inits, cur = [], [], "x"
for k, (w, b, a) in enumerate(ls):
    inits += [nh.from_array(np.ascontiguousarray(w.T), f"W{k}"), nh.from_array(b, f"b{k}")]
    out = "V" if k == len(ls) - 1 and a == "identity" else f"g{k}"
    nodes.append(h.make_node("Gemm", [cur, f"W{k}", f"b{k}"], [out]))
    cur = out
    if a != "identity":
        nodes.append(h.make_node(OPS[a], [cur], [f"a{k}"]))
        cur = f"a{k}"
save("gemm_softplus_opset9", h.make_graph(nodes, "sp", [vi("x", T.FLOAT, [1, 2])], [vi("V", T.FLOAT, [1, 1])], inits), ls, opset=9)

# Bad files: each must be refused with a message naming the problem.
def simple(name, w1shape=(4, 2), w2shape=(1, 4), op="Tanh", extra_nodes=(), in_dims=(1, 2), out_dims=(1, 1), opset=13, w1=None, inputs=None):
    w1 = w1 if w1 is not None else rng.normal(size=w1shape).astype(np.float32)
    inits = [nh.from_array(w1, "W1"), nh.from_array(np.zeros(w1shape[0], np.float32), "b1"),
             nh.from_array(rng.normal(size=w2shape).astype(np.float32), "W2"), nh.from_array(np.zeros(w2shape[0], np.float32), "b2")]
    nodes = [h.make_node("Gemm", ["x", "W1", "b1"], ["g1"], transB=1), h.make_node(op, ["g1"], ["a1"]),
             h.make_node("Gemm", ["a1", "W2", "b2"], ["V"], transB=1)] + list(extra_nodes)
    ins = inputs or [vi("x", T.FLOAT, list(in_dims))]
    save(name, h.make_graph(nodes, name, ins, [vi("V" if not extra_nodes else extra_nodes[-1].output[0], T.FLOAT, list(out_dims))], inits), None, opset=opset)

simple("bad_input3", w1shape=(4, 3), in_dims=(1, 3))
simple("bad_output2", w2shape=(2, 4), out_dims=(1, 2))
simple("bad_conv", op="Conv")
simple("bad_opset8", opset=8)
w = rng.normal(size=(4, 2)).astype(np.float32); w[1, 1] = np.nan
simple("bad_nan", w1=w)
simple("bad_two_inputs", inputs=[vi("x", T.FLOAT, [1, 2]), vi("y", T.FLOAT, [1, 2])])
simple("bad_sub", extra_nodes=[h.make_node("Sub", ["V", "b2"], ["out"])])
open(os.path.join(HERE, "bad_garbage.onnx"), "wb").write(b"\x08\x07\xff\xff\xff\xff garbage")
print("fixtures written")

# Reference outputs from ONNX's own reference evaluator, for the good fixtures.
from onnx.reference import ReferenceEvaluator
for name in ["torch_gemm_dynamic", "tf_matmul_add_f64", "torch_view_leaky", "gemm_softplus_opset9"]:
    m = onnx.load(os.path.join(HERE, name + ".onnx"))
    onnx.checker.check_model(m)
    ev = ReferenceEvaluator(m)
    dt = np.float64 if "f64" in name else np.float32
    pts = rng.uniform(-0.8, 0.8, size=(16, 2)).astype(dt)
    (y,) = ev.run(None, {m.graph.input[0].name: pts})
    json.dump([[float(p[0]), float(p[1]), float(v[0])] for p, v in zip(pts, y)], open(os.path.join(HERE, name + ".ref.json"), "w"))
print("references written")
