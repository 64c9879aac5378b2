"""Models and vehicles: files, bytes, file-like objects and numpy arrays, and every kind of
bad input raising its typed exception."""

import io
import pathlib

import numpy as np
import pytest

import clfcert
from conftest import repo


def test_a_model_reads_from_a_path_bytes_and_a_bytesio_alike():
    onnx = repo("certificates/paper_car_2x6.onnx")
    a = clfcert.load_model(onnx)
    b = clfcert.load_model(str(onnx))
    c = clfcert.load_model(onnx.read_bytes())
    d = clfcert.load_model(io.BytesIO(onnx.read_bytes()))  # what torch.onnx.export fills
    e = clfcert.load_model(bytearray(onnx.read_bytes()))
    with open(onnx, "rb") as f:
        g = clfcert.load_model(f)
    assert {m.sha256 for m in (a, b, c, d, e, g)} == {a.sha256}
    assert a.format == "onnx" and a.architecture.startswith("2-6-1")
    j = clfcert.load_model(repo("certificates/paper_car_2x6.json"))
    assert j.format == "json"
    # The ONNX export and the JSON file are the same network.
    for x in [(0.1, -0.2), (0.5, 0.3), (-0.7, 0.0)]:
        assert a.value(*x) == pytest.approx(j.value(*x), rel=1e-12)
    # A TOML weight file, as bytes (the format is told by the content).
    toml = "\n".join(
        "[[layers]]\nweight = {}\nbias = {}\nactivation = \"{}\"".format(
            [list(map(float, r)) for r in w], list(map(float, b)), act
        )
        for w, b, act in j.layers()
    )
    t = clfcert.load_model(toml.encode())
    assert t.format == "toml" and t.value(0.2, 0.1) == j.value(0.2, 0.1)


def test_numpy_round_trip_from_layers_and_back():
    m = clfcert.load_model(repo("certificates/paper_car_2x6.json"))
    layers = m.layers()
    assert [w.shape for w, _, _ in layers] == [(6, 2), (1, 6)]
    assert all(isinstance(w, np.ndarray) and w.dtype == np.float64 for w, _, _ in layers)
    again = clfcert.Model.from_layers(layers)
    for (w1, b1, a1), (w2, b2, a2) in zip(layers, again.layers()):
        assert np.array_equal(w1, w2) and np.array_equal(b1, b2) and a1 == a2
    assert again.value(0.3, -0.1) == m.value(0.3, -0.1)
    # Saved, it is a model file with the same network (and the sha256 of its bytes).
    out = pathlib.Path(__file__).parent / "__saved_model.json"
    try:
        again.save(out)
        back = clfcert.load_model(out)
        assert back.sha256 == again.sha256 and back.value(0.3, -0.1) == m.value(0.3, -0.1)
    finally:
        out.unlink(missing_ok=True)


def test_a_model_from_random_layers_with_every_activation():
    rng = np.random.default_rng(1)
    for act in ["tanh", "relu", "leaky_relu:0.1", "sigmoid", "softplus"]:
        m = clfcert.Model.from_layers(
            [(rng.normal(size=(4, 2)), rng.normal(size=4), act), (rng.normal(size=(1, 4)), np.zeros(1), "identity")]
        )
        assert m.layers()[0][2] == act


def test_vehicles_from_numbers_ranges_and_files():
    v = clfcert.Vehicle(speed=(0.45, 0.55), wheelbase=0.3, max_steer=0.78, r_in=0.2, r_out=0.8, curvature=(-0.1, 0.1))
    assert v.speed == (0.45, 0.55) and v.wheelbase == (0.3, 0.3) and v.curvature == (-0.1, 0.1)
    f = clfcert.Vehicle.from_file(repo("certificates/paper_car.toml"))
    assert f.speed == (0.5, 0.5) and f.r_out == 0.8
    assert clfcert.Vehicle.from_file(f.to_toml().encode()) == f
    body = clfcert.Vehicle.from_file(repo("certificates/paper_car_body.toml"))
    assert body.footprint is not None


def test_each_kind_of_bad_input_raises_its_exception(tmp_path):
    with pytest.raises(clfcert.InputError) as e:
        clfcert.load_model(tmp_path / "missing.onnx")
    assert "missing.onnx" in e.value.file and "cannot read" in e.value.problem
    bad = tmp_path / "bad.json"
    bad.write_text('{"layers": [{"weight": [[1, 2]], "bias": [0, 0], "activation": "tanh"}]}')
    with pytest.raises(clfcert.InputError) as e:
        clfcert.load_model(bad)
    assert e.value.file.endswith("bad.json") and e.value.field is not None
    with pytest.raises(clfcert.InputError):
        clfcert.load_model(b"\x08\x01garbage that is not onnx")
    with pytest.raises(clfcert.InputError) as e:
        clfcert.Model.from_layers([(np.ones((3, 2)), np.ones(2), "tanh")])
    assert "bias" in e.value.field
    with pytest.raises(clfcert.InputError) as e:
        clfcert.Model.from_layers([(np.ones((1, 2)), np.ones(1), "swish")])
    assert "activation" in e.value.field
    with pytest.raises(clfcert.InputError):
        clfcert.Model.from_layers([(np.ones((2, 3)), np.ones(2), "tanh")])  # 3 inputs
    with pytest.raises(clfcert.InputError) as e:
        clfcert.Vehicle(speed=-1, wheelbase=0.3, max_steer=0.7, r_in=0.2, r_out=0.8)
    assert e.value.field == "vehicle.speed"
    with pytest.raises(clfcert.InputError):
        clfcert.Vehicle(speed=(0.6, 0.5), wheelbase=0.3, max_steer=0.7, r_in=0.2, r_out=0.8)
    with pytest.raises(clfcert.InputError):
        clfcert.Vehicle(speed="fast", wheelbase=0.3, max_steer=0.7, r_in=0.2, r_out=0.8)
    v = tmp_path / "v.toml"
    v.write_text("[vehicle]\nspeed = 0.5\n")
    with pytest.raises(clfcert.InputError) as e:
        clfcert.Vehicle.from_file(v)
    assert e.value.file.endswith("v.toml")
    with pytest.raises(clfcert.UsageError):
        clfcert.load_model(3.5)
    # Every one is a ClfcertError.
    assert issubclass(clfcert.InputError, clfcert.ClfcertError)
    assert issubclass(clfcert.UsageError, clfcert.ClfcertError)
