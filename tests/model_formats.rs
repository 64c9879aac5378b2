//! Model readers: ONNX as exporters write it, the JSON/TOML schema, and bad input.
use clfcert_core::network::Evaluate;
use clfcert_input::activation::Activation;
use clfcert_input::model::onnx::{self, Precision, WriteOptions};
use clfcert_input::model::{load_model, parse_model, to_json};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/onnx")
        .join(name)
}

fn cert(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("certificates")
        .join(name)
}

#[test]
fn shipped_json_and_onnx_describe_the_same_network() {
    for stem in ["paper_car_2x6", "paper_car_2x16x16", "paper_car_2x64x64"] {
        let j = load_model(&cert(&format!("{stem}.json"))).unwrap();
        let o = load_model(&cert(&format!("{stem}.onnx"))).unwrap();
        assert_eq!(j.network, o.network, "{stem}");
        assert!(j.controller.is_some() && o.controller.is_none());
        assert_eq!(j.network.layers()[0].activation, Activation::Tanh);
    }
}

#[test]
fn exporter_layouts_match_their_json_and_the_onnx_reference_evaluator() {
    for stem in [
        "torch_gemm_dynamic",
        "tf_matmul_add_f64",
        "torch_view_leaky",
        "gemm_softplus_opset9",
    ] {
        let o = load_model(&data(&format!("{stem}.onnx"))).unwrap_or_else(|e| panic!("{e}"));
        let j = load_model(&data(&format!("{stem}.json"))).unwrap();
        assert_eq!(o.network, j.network, "{stem}");
        let refs: Vec<[f64; 3]> = serde_json::from_str(
            &std::fs::read_to_string(data(&format!("{stem}.ref.json"))).unwrap(),
        )
        .unwrap();
        for [d, t, v] in refs {
            let ours = o.network.value_f64([d, t]);
            // The reference evaluator computes in float32 for float32 models.
            assert!(
                (ours - v).abs() < 1e-5,
                "{stem}: V({d}, {t}) = {ours}, ONNX says {v}"
            );
        }
    }
}

#[test]
fn bad_onnx_files_are_refused_with_the_reason() {
    let cases = [
        ("bad_input3.onnx", "size 3"),
        ("bad_output2.onnx", "one output"),
        ("bad_conv.onnx", "\"Conv\""),
        ("bad_opset8.onnx", "opset 8"),
        ("bad_nan.onnx", "non-finite"),
        ("bad_two_inputs.onnx", "2 data inputs"),
        ("bad_sub.onnx", "\"Sub\""),
        ("bad_garbage.onnx", "not a valid ONNX"),
    ];
    for (file, want) in cases {
        let e = load_model(&data(file)).expect_err(file);
        let msg = e.to_string();
        assert!(msg.contains(file) && msg.contains(want), "{file}: {msg}");
    }
}

const GOOD: &str = r#"{"layers": [
  {"weight": [[1.0, 0.5], [-0.25, 2.0]], "bias": [0.0, 0.125], "activation": "tanh"},
  {"weight": [[0.5, -1.0]], "bias": [0.375], "activation": "none"}],
 "controller": {"type": "linear", "k": [-0.4, -0.8]}, "training": {"seed": 3}}"#;

fn json_err(text: &str) -> String {
    parse_model(Path::new("m.json"), text.as_bytes())
        .unwrap_err()
        .to_string()
}

#[test]
fn json_and_toml_read_the_same_schema() {
    let j = parse_model(Path::new("m.json"), GOOD.as_bytes()).unwrap();
    let toml = r#"
[[layers]]
weight = [[1.0, 0.5], [-0.25, 2.0]]
bias = [0.0, 0.125]
activation = "tanh"
[[layers]]
weight = [[0.5, -1.0]]
bias = [0.375]
activation = "none"
[controller]
type = "linear"
k = [-0.4, -0.8]
"#;
    let t = parse_model(Path::new("m.toml"), toml.as_bytes()).unwrap();
    assert_eq!(j.network, t.network);
    assert_eq!(j.controller, t.controller);
    // Our own writer round-trips.
    let again = parse_model(
        Path::new("m.json"),
        to_json(&j.network, j.controller.as_ref()).as_bytes(),
    )
    .unwrap();
    assert_eq!(again.network, j.network);
    assert_eq!(again.controller, j.controller);
}

#[test]
fn bad_weight_files_name_the_field() {
    let cases = [
        (
            GOOD.replace("\"bias\": [0.375]", "\"bias\": [0.375, 1.0]"),
            "layers[1].bias",
        ),
        (
            GOOD.replace("[0.5, -1.0]", "[0.5, -1.0, 3.0]"),
            "takes 3 inputs",
        ),
        (
            GOOD.replace("[-0.25, 2.0]", "[-0.25]"),
            "layers[0].weight[1]",
        ),
        (
            GOOD.replace("\"tanh\"", "\"swish\""),
            "layers[0].activation",
        ),
        (GOOD.replace("\"training\"", "\"trainign\""), "trainign"),
        (GOOD.replace("2.0]", "1e999]"), "line"),
        (GOOD.replace("[-0.4, -0.8]", "[-0.4]"), "controller.k"),
        (GOOD.replace("\"linear\"", "\"mlp\""), "controller.type"),
        (
            GOOD.replace("[[0.5, -1.0]]", "[[0.5, -1.0], [1.0, 1.0]]")
                .replace("[0.375]", "[0.375, 0.0]"),
            "one output",
        ),
        (r#"{"layers": []}"#.to_string(), "no layers"),
        (
            r#"{"layers": [{"weight": [[1,2]], "bias": [0], "activation": "relu", "alpha": 0.1}]}"#
                .to_string(),
            "alpha",
        ),
        ("not json".to_string(), "m.json"),
    ];
    for (text, want) in cases {
        let msg = json_err(&text);
        assert!(
            msg.starts_with("m.json: ") && msg.contains(want),
            "want {want:?} in: {msg}"
        );
    }
    let toml_msg = parse_model(Path::new("m.toml"), b"[[layers]]\nweight = 3\n")
        .unwrap_err()
        .to_string();
    assert!(
        toml_msg.contains("line 2") && toml_msg.contains("layers"),
        "{toml_msg}"
    );
}

#[test]
fn onnx_writer_round_trips_in_every_layout() {
    let j = parse_model(Path::new("m.json"), GOOD.as_bytes()).unwrap();
    for precision in [Precision::F32, Precision::F64] {
        for matmul in [false, true] {
            for dynamic_batch in [false, true] {
                for raw in [false, true] {
                    let o = WriteOptions {
                        precision,
                        matmul,
                        dynamic_batch,
                        raw,
                    };
                    let bytes = onnx::write(&j.network, &o).unwrap();
                    let back = parse_model(Path::new("m.onnx"), &bytes)
                        .unwrap_or_else(|e| panic!("{o:?}: {e}"));
                    assert_eq!(back.network, j.network, "{o:?}");
                }
            }
        }
    }
    let inexact = parse_model(
        Path::new("m.json"),
        GOOD.replace("0.125]", "0.1]").as_bytes(),
    )
    .unwrap();
    assert!(
        onnx::write(&inexact.network, &WriteOptions::default())
            .unwrap_err()
            .contains("float32")
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), ext in 0..3usize) {
        let name = ["x.json", "x.toml", "x.onnx"][ext];
        let _ = parse_model(Path::new(name), &bytes);
    }

    #[test]
    fn mutated_files_never_panic(pos in 0..GOOD.len(), byte in any::<u8>(), cut in 0..GOOD.len()) {
        let mut b = GOOD.as_bytes().to_vec();
        b[pos] = byte;
        let _ = parse_model(Path::new("x.json"), &b);
        let _ = parse_model(Path::new("x.json"), &GOOD.as_bytes()[..cut]);
        let onnx_bytes = std::fs::read(cert("paper_car_2x6.onnx")).unwrap();
        let mut o = onnx_bytes.clone();
        let p = pos % o.len();
        o[p] = byte;
        let _ = parse_model(Path::new("x.onnx"), &o);
        let _ = parse_model(Path::new("x.onnx"), &onnx_bytes[..cut % onnx_bytes.len()]);
    }
}

const VEHICLE: &str = "[vehicle]\nspeed = [0.4, 0.6]\nwheelbase = 0.3\nmax_steer = 0.7853981633974483\n\
                       [region]\nr_in = 0.2\nr_out = 0.8\n[path]\ncurvature = [-0.5, 0.5]\n";

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn vehicle_and_certificate_parsers_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300),
                                                   pos in 0..VEHICLE.len(), byte in any::<u8>()) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let _ = clfcert_input::vehicle::parse_vehicle(Path::new("v.toml"), &text);
        let _ = clfcert_input::certificate::parse_certificate(Path::new("c.json"), &text);
        let mut b = VEHICLE.as_bytes().to_vec();
        b[pos] = byte;
        let _ = clfcert_input::vehicle::parse_vehicle(Path::new("v.toml"), &String::from_utf8_lossy(&b));
        let _ = clfcert_input::vehicle::parse_vehicle(Path::new("v.toml"), &VEHICLE[..pos]);
        let text = std::fs::read_to_string(cert("paper_car_2x6.cert.json")).unwrap();
        let mut c = text.as_bytes().to_vec();
        let p = (pos * 97) % c.len();
        c[p] = byte;
        if let Ok(c) = clfcert_input::certificate::parse_certificate(Path::new("c.json"), &String::from_utf8_lossy(&c)) {
            // A certificate that parses but was edited: the checker must not panic on it.
            let m = load_model(&cert("paper_car_2x6.json")).unwrap();
            let _ = clfcert_check::audit(&c, &clfcert_check::Inputs::new(&m, &c.parameters.clone(), m.controller));
        }
    }
}

/// Regression (issue 15): an empty file and a protobuf message that is no model said "no
/// default-domain opset is declared"; each now says what the file is not.
#[test]
fn regression_empty_and_non_model_onnx_files_have_their_own_messages() {
    let err = |b: &[u8]| {
        parse_model(Path::new("m.onnx"), b)
            .err()
            .unwrap()
            .to_string()
    };
    assert!(
        err(b"").contains("m.onnx: the file is empty"),
        "{}",
        err(b"")
    );
    assert!(err(b"\x08\x07").contains("no opset and has no graph"));
    assert!(err(b"hello world").contains("not a valid ONNX (protobuf) file"));
}

/// The certificate reader parses a well-formed file the fast way (no path tracking) and
/// keeps every message of the slow one: an unsupported version, a foreign format, and a
/// wrong field named by line and JSON path.
#[test]
fn certificate_errors_name_the_version_the_format_and_the_place() {
    let text = std::fs::read_to_string(cert("paper_car_2x6.cert.json")).unwrap();
    let parse = |t: &str| clfcert_input::certificate::parse_certificate(Path::new("c.json"), t);
    let ok = parse(&text).expect("the shipped certificate parses");
    assert_eq!(ok.format_version, 2);
    let err = |t: String| parse(&t).expect_err("refused").to_string();
    let e = err(text.replacen("\"format_version\": 2", "\"format_version\": 3", 1));
    assert!(e.contains("version 3 is not supported"), "{e}");
    let e = err(text.replacen("\"clfcert-certificate\"", "\"other-tool\"", 1));
    assert!(e.contains("is not a clfcert certificate"), "{e}");
    let e = err(text.replacen("\"r_in\": 0.2", "\"r_in\": \"0.2\"", 1));
    assert!(e.contains("line 10: parameters.r_in"), "{e}");
}
