//! Helpers shared by the integration tests.
#![allow(dead_code)]

use clfcert::bnb::{Budget, Silent};
use clfcert::certify::{Options, Outcome, certify};
use clfcert::conditions::Setup;
use clfcert_cert::{ConditionKind, LinearController, Params, Range};
use clfcert_input::activation::Activation;
use clfcert_input::model::{Model, load_model};
use clfcert_input::network::{Layer, Network};
use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Builds a target of the monitor crate (`--bin clfcert-monitor`, `--lib`) in this test's
/// profile (a no-op when it is current) and returns the profile's directory.
pub fn build_monitor(target: &[&str]) -> PathBuf {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_clfcert"));
    let dir = exe.parent().unwrap().to_path_buf();
    let mut args = vec!["build", "--quiet", "-p", "clfcert-monitor"];
    args.extend_from_slice(target);
    if dir.file_name().is_some_and(|n| n == "release") {
        args.push("--release");
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = std::process::Command::new(cargo)
        .args(&args)
        .current_dir(root())
        .status()
        .expect("running cargo build");
    assert!(status.success(), "cargo {args:?} failed");
    dir
}

/// The car's monitor binary, `clfcert-monitor`.
pub fn monitor_binary() -> PathBuf {
    build_monitor(&["--bin", "clfcert-monitor"]).join("clfcert-monitor")
}

/// Runs the `clfcert` binary in the repository's root.
pub fn clfcert(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap()
}

pub fn shipped(name: &str) -> Model {
    load_model(&root().join("certificates").join(name)).unwrap()
}

pub fn paper() -> Params {
    Params {
        speed: Range::point(0.5),
        wheelbase: Range::point(0.3),
        max_steer: std::f64::consts::FRAC_PI_4,
        r_in: 0.2,
        r_out: 0.8,
        curvature: Range::point(0.0),
        footprint: None,
        disturbance: None,
    }
    .validated()
    .unwrap()
}

pub fn layer(inputs: usize, weight: Vec<f64>, bias: Vec<f64>, activation: Activation) -> Layer {
    Layer {
        inputs,
        outputs: bias.len(),
        weight,
        bias,
        activation,
    }
}

/// V(d, θ) = a d + b θ + c (one identity layer).
pub fn affine(a: f64, b: f64, c: f64) -> Network {
    Network::new(vec![layer(2, vec![a, b], vec![c], Activation::Identity)]).unwrap()
}

pub fn budget() -> Budget {
    Budget {
        max_boxes: 200_000,
        min_width: 1e-5,
        deadline: None,
        ..Budget::default()
    }
}

pub fn run(
    net: &Network,
    params: &Params,
    k: Option<LinearController>,
    conds: &[ConditionKind],
) -> Outcome {
    let setup = Setup::new(net.clone(), params.clone(), k);
    let opts = Options {
        budget: budget(),
        ..Options::new(conds.to_vec())
    };
    certify(&setup, &opts, &Silent)
}

pub fn verdict_of(o: &Outcome, k: ConditionKind) -> clfcert_cert::verdict::Verdict {
    o.get(k).unwrap().verdict
}

pub fn path(p: &str) -> PathBuf {
    root().join(Path::new(p))
}

/// The workspace's one seeded stream (splitmix64, `clfcert_core::rng`); not every test
/// binary that includes this module uses it.
#[allow(unused_imports)]
pub use clfcert::simulate::Rng;

/// V and ∇V at a point in MPFR at 256 bits: an evaluation independent of the prover's and
/// far more precise, to re-check counterexamples.
pub mod mp {
    use clfcert_input::activation::Activation;
    use clfcert_input::network::Network;
    use rug::Float;

    pub const PREC: u32 = 256;

    pub fn f(x: f64) -> Float {
        Float::with_val(PREC, x)
    }

    pub fn value_grad(net: &Network, x: [f64; 2]) -> (Float, [Float; 2]) {
        let mut v = vec![f(x[0]), f(x[1])];
        let mut g = vec![[f(1.0), f(0.0)], [f(0.0), f(1.0)]];
        for l in net.layers() {
            let mut nv = Vec::new();
            let mut ng = Vec::new();
            for j in 0..l.outputs {
                let w = l.row(j);
                let mut z = f(l.bias[j]);
                let mut zg = [f(0.0), f(0.0)];
                for i in 0..l.inputs {
                    z += f(w[i]) * &v[i];
                    for k in 0..2 {
                        zg[k] += f(w[i]) * &g[i][k];
                    }
                }
                let (a, d) = match l.activation {
                    Activation::Identity => (z.clone(), f(1.0)),
                    Activation::Tanh => {
                        let t = z.clone().tanh();
                        let d = f(1.0) - t.clone() * &t;
                        (t, d)
                    }
                    Activation::Relu => {
                        if z > 0 {
                            (z.clone(), f(1.0))
                        } else {
                            (f(0.0), f(0.0))
                        }
                    }
                    Activation::LeakyRelu { alpha } => {
                        if z > 0 {
                            (z.clone(), f(1.0))
                        } else {
                            (z.clone() * f(alpha), f(alpha))
                        }
                    }
                    Activation::Sigmoid => {
                        let s = f(1.0) / ((-z.clone()).exp() + 1u32);
                        let d = s.clone() * (f(1.0) - s.clone());
                        (s, d)
                    }
                    Activation::Softplus => {
                        let sp = (z.clone().exp() + 1u32).ln();
                        let s = f(1.0) / ((-z.clone()).exp() + 1u32);
                        (sp, s)
                    }
                };
                ng.push([d.clone() * &zg[0], d * &zg[1]]);
                nv.push(a);
            }
            v = nv;
            g = ng;
        }
        (v[0].clone(), g[0].clone())
    }

    /// D̃ = V_d sin θ − V_θ κ cos θ/(1 − dκ) − tan(u_max)/L·|V_θ| at a point.
    pub fn decrease_tilde(net: &Network, x: [f64; 2], kappa: f64, max_steer: f64, l: f64) -> Float {
        let (_, g) = value_grad(net, x);
        let t = f(x[1]);
        let phi = f(kappa) * t.clone().cos() / (f(1.0) - f(x[0]) * f(kappa));
        let auth = f(max_steer).tan() / f(l);
        g[0].clone() * t.sin() - g[1].clone() * phi - auth * g[1].clone().abs()
    }
}

/// A mission certificate for the shipped 2-6-1 on `paths/NAME`, made once per test binary
/// by the CLI (in a directory under the system temp dir, named after the process).
pub fn mission_certificate(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("clfcert-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cert = dir.join(format!("{name}.mission.json"));
    if cert.exists() {
        return cert;
    }
    let partial = dir.join(format!("{name}.{:?}.partial", std::thread::current().id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .arg("mission")
        .arg(root().join("paths").join(name))
        .arg("--model")
        .arg(root().join("certificates/paper_car_2x6.json"))
        .arg("--vehicle")
        .arg(root().join("certificates/paper_car.toml"))
        .arg("--certificate")
        .arg(&partial)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "clfcert mission {name} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::rename(&partial, &cert).unwrap();
    cert
}

/// The shipped 2-6-1 for the paper's car with the mission certificate of `paths/NAME`
/// (built in-process; the CLI-made file is `mission_certificate`).
pub struct MissionFx {
    pub cert: clfcert_cert::Certificate,
    pub model: Model,
    pub params: Params,
    pub path: clfcert_input::path::Path,
}

pub fn mission_fixture(name: &str) -> MissionFx {
    use clfcert::mission;
    let model = shipped("paper_car_2x6.json");
    let params =
        clfcert_input::vehicle::load_vehicle(&path("certificates/paper_car.toml")).unwrap();
    let setup = Setup::new(model.network.clone(), params.clone(), model.controller);
    let base = mission::base(&setup, Default::default());
    let l = clfcert_input::path::files::load(&root().join("paths").join(name)).unwrap();
    let c = mission::check(&setup, &base, &l.path, l.car, &mission::Options::default());
    let cert = c
        .certificate(&model, &setup, &base)
        .expect("a certified mission");
    MissionFx {
        cert,
        model,
        params,
        path: l.path,
    }
}

/// The shipped 2-6-1's setup and mission base (decrease, positivity, roa, β*, β_in) for the
/// vehicle file `vehicle` (a path under the repository), made once per test binary.
pub struct MissionBase {
    pub setup: Setup,
    pub base: clfcert::mission::Base,
}

pub fn mission_base(vehicle: &str) -> &'static MissionBase {
    use std::sync::{Mutex, OnceLock};
    static ALL: OnceLock<Mutex<Vec<(String, &'static MissionBase)>>> = OnceLock::new();
    let all = ALL.get_or_init(|| Mutex::new(Vec::new()));
    let mut all = all.lock().unwrap();
    if let Some((_, b)) = all.iter().find(|(v, _)| v == vehicle) {
        return b;
    }
    let m = shipped("paper_car_2x6.json");
    let p: Params = clfcert_input::vehicle::load_vehicle(&path(vehicle)).unwrap();
    let setup = Setup::new(m.network.clone(), p, None);
    let base = clfcert::mission::base(&setup, Default::default());
    let b: &'static MissionBase = Box::leak(Box::new(MissionBase { setup, base }));
    all.push((vehicle.to_string(), b));
    b
}
