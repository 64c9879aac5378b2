//! The fixture of the monitor crate's tests: the circle mission of the shipped 2-6-1 for the
//! paper's car, its certificate and monitor images (made by the prover and kept current by
//! the workspace's `tests/monitor_fixture.rs`), read from the repository (also under
//! qemu-aarch64, which sees the host's files).
#![allow(dead_code)]

use clfcert_cert::Certificate;
use clfcert_core::network::Evaluate;
use clfcert_input::network::Network;
use clfcert_monitor::{Config, Guard, Measurement, Monitor};
use std::path::PathBuf;
use std::sync::OnceLock;

pub fn repo(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
}

pub fn data(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(p)
}

pub const MODEL: &str = "certificates/paper_car_2x6.json";
pub const PATH: &str = "paths/circle.toml";

pub struct Fx {
    pub cert: Certificate,
    pub network: Network,
    pub guard: Guard,
}

pub fn fx() -> &'static Fx {
    static F: OnceLock<Fx> = OnceLock::new();
    F.get_or_init(|| {
        let text = std::fs::read_to_string(data("circle.cert.json")).unwrap();
        let cert = Certificate::parse(&text).unwrap();
        let network = clfcert_input::model::load_model(&repo(MODEL))
            .unwrap()
            .network;
        let guard = Guard::from_audited(&cert).unwrap();
        Fx {
            cert,
            network,
            guard,
        }
    })
}

/// The monitor of the fixture's image (untagged), with the default configuration.
pub fn from_image() -> Monitor {
    Monitor::load_image(
        &data("circle.image.json"),
        &data("circle.cert.json"),
        &repo(MODEL),
        Some(&repo(PATH)),
        None,
        None,
    )
    .unwrap()
}

/// A monitor of the fixture's certificate under `config`.
pub fn with(config: Config) -> Monitor {
    let f = fx();
    Monitor::new(f.network.clone(), f.guard, config).unwrap()
}

pub fn meas(d: f64, theta: f64, t: f64) -> Measurement {
    Measurement::new(d, theta, 0.5, 0.25, t)
}

/// V at a point (binary64).
pub fn v(d: f64, t: f64) -> f64 {
    fx().network.value_f64([d, t])
}
