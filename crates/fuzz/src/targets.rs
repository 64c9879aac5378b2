//! One fuzz target per input format, each calling the entry point the CLI (or the monitor
//! process) uses on a file or line holding the input, and the seeds it mutates.

use clfcert_monitor::link::{self, Link};
use clfcert_monitor::serve::Server;
use clfcert_monitor::{Config, Guard, Monitor};
use std::io::Cursor;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

/// What an input did.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    Accepted,
    /// Rejected with this message.
    Rejected(String),
    /// Rejected with a message that does not say where (a finding).
    Unlocated(String),
}

/// How a target runs one input.
type Runner = Box<dyn FnMut(&[u8]) -> Outcome>;

/// A format: its name, its seeds, and how one input is run.
pub struct Target {
    pub name: &'static str,
    pub seeds: Vec<Vec<u8>>,
    run: Runner,
}

impl Target {
    /// A target running `f` on each input (for other harnesses and the harness's own tests).
    pub fn new(
        name: &'static str,
        seeds: Vec<Vec<u8>>,
        f: impl FnMut(&[u8]) -> Outcome + 'static,
    ) -> Target {
        Target {
            name,
            seeds,
            run: Box::new(f),
        }
    }

    pub fn run(&mut self, input: &[u8]) -> Outcome {
        (self.run)(input)
    }
}

/// The names of every target, in order.
pub const NAMES: [&str; 13] = [
    "model-json",
    "model-toml",
    "onnx",
    "vehicle",
    "path-toml",
    "csv-waypoints",
    "f1tenth-csv",
    "certificate",
    "mission-certificate",
    "monitor-line",
    "monitor-config",
    "udp-datagram",
    "monitor-stdin",
];

fn read(root: &Path, files: &[&str]) -> Vec<Vec<u8>> {
    files
        .iter()
        .map(|f| std::fs::read(root.join(f)).unwrap_or_else(|e| panic!("seed {f}: {e}")))
        .collect()
}

/// A rejection must name the file it is about (the CLI's location: file, then line or key).
fn located(file: &Path, msg: String) -> Outcome {
    let name = file.display().to_string();
    match msg.strip_prefix(&name) {
        Some(rest) if rest.starts_with(':') && rest.trim_start_matches(':').trim().len() > 2 => {
            Outcome::Rejected(msg)
        }
        _ => Outcome::Unlocated(msg),
    }
}

/// A target for a file format: `parse` is what the loader the CLI calls does after reading
/// the file (`file` names it); an input that is not UTF-8 where `parse` needs text is
/// written to `dir/file` and given to `load` itself, so the reading step is the CLI's too.
fn file_target<T, E: std::fmt::Display>(
    name: &'static str,
    seeds: Vec<Vec<u8>>,
    dir: &Path,
    file: &str,
    text: bool,
    parse: impl Fn(&Path, &[u8]) -> Result<T, E> + 'static,
    load: impl Fn(&Path) -> Result<T, E> + 'static,
) -> Target {
    let path = dir.join(file);
    Target {
        name,
        seeds,
        run: Box::new(move |input| {
            let r = if text && std::str::from_utf8(input).is_err() {
                std::fs::write(&path, input).expect("the fuzz directory is writable");
                load(&path)
            } else {
                parse(&path, input)
            };
            match r {
                Ok(_) => Outcome::Accepted,
                Err(e) => located(&path, e.to_string()),
            }
        }),
    }
}

/// `f` on the input as text (only called on UTF-8 inputs).
fn utf8<T>(f: impl Fn(&Path, &str) -> T) -> impl Fn(&Path, &[u8]) -> T {
    move |p, b| f(p, std::str::from_utf8(b).expect("checked by file_target"))
}

/// The TOML form of a JSON model (the same schema).
fn toml_model(json: &[u8]) -> Vec<u8> {
    let v: serde_json::Value = serde_json::from_slice(json).expect("seed model is JSON");
    toml::to_string(&v)
        .expect("a JSON model has a TOML form")
        .into_bytes()
}

fn monitor(root: &Path) -> Monitor {
    let model = clfcert_input::model::load_model(&root.join("certificates/trained_2x6.json"))
        .expect("shipped model");
    let cert = clfcert_input::certificate::load_certificate(
        &root.join("certificates/trained_2x6.cert.json"),
    )
    .expect("shipped certificate");
    let guard = Guard::from_audited(&cert).expect("the shipped certificate guards a level");
    Monitor::new(model.network, guard, Config::default()).expect("a monitor")
}

const LINES: &[&str] = &[
    r#"{"d": 0.01, "theta": -0.02, "speed": 0.5, "kappa": 0.0, "t": 0.5, "u": 0.1}"#,
    r#"{"d": 0.02, "theta": 0.01, "speed": 0.5, "kappa": 0.0, "t": 0.51, "u": -0.05, "err_d": 0.001, "err_theta": 0.002, "err_speed": 0.0, "steer": 0.1, "err_steer": 0.0, "applied": 1}"#,
    r#"{"reset": true}"#,
    r#"{"reset": true, "session": 3}"#,
];

const CONFIG: &str = "state_error = [0.005, 0.005]\nlatency_max = 0.002\ndt_max = 0.012\nservo_rate = 6.0\ndelta_s = 1e-6\nkv = 0.0003\nspeed_error = 0.0\nsteer_error = 0.0\nkappa_tolerance = 1e-6\nlatch_emergency = true\ndisturbance = [0.0, 0.0]\n";

/// Every target, with its seeds read from the repository at `root`; file targets write
/// their inputs into `dir`.
pub fn all(root: &Path, dir: &Path) -> Vec<Target> {
    use clfcert_input::certificate::{load_certificate, parse_certificate};
    use clfcert_input::model::{load_model, parse_model};
    use clfcert_input::path::files::{load, parse_csv, parse_toml};
    use clfcert_input::vehicle::{load_vehicle, parse_vehicle};
    let models = read(
        root,
        &[
            "certificates/trained_2x6.json",
            "tests/data/refuted_2x6.json",
        ],
    );
    let toml_models: Vec<Vec<u8>> = models.iter().map(|m| toml_model(m)).collect();
    let mut vehicles = read(
        root,
        &[
            "certificates/paper_car.toml",
            "certificates/paper_car_body.toml",
            "certificates/paper_car_k04.toml",
        ],
    );
    let mut disturbed = vehicles[0].clone();
    disturbed.extend_from_slice(b"\n[disturbance]\nd = 0.01\ntheta = 0.02\n");
    vehicles.push(disturbed);
    let lines: Vec<Vec<u8>> = LINES.iter().map(|l| l.as_bytes().to_vec()).collect();
    let key = vec![7u8; 32];
    let peer: SocketAddr = "127.0.0.1:9".parse().expect("an address");
    let datagrams: Vec<Vec<u8>> = LINES
        .iter()
        .enumerate()
        .map(|(i, l)| link::seal(&key, link::REQUEST, 1 + i as u64, l.as_bytes()))
        .collect();
    let mut server = Server::new(monitor(root), None);
    let mut stdin_server = Server::new(monitor(root), None);
    let mut udp_server = Server::new(monitor(root), None);
    let mut link = Link::new(key.clone(), peer, 0);
    let mut seq = 1u64 << 32;
    vec![
        file_target(
            "model-json",
            models,
            dir,
            "fuzz.json",
            false,
            parse_model,
            load_model,
        ),
        file_target(
            "model-toml",
            toml_models,
            dir,
            "fuzz.toml",
            false,
            parse_model,
            load_model,
        ),
        file_target(
            "onnx",
            read(
                root,
                &[
                    "certificates/trained_2x6.onnx",
                    "tests/data/onnx/gemm_softplus_opset9.onnx",
                ],
            ),
            dir,
            "fuzz.onnx",
            false,
            parse_model,
            load_model,
        ),
        file_target(
            "vehicle",
            vehicles,
            dir,
            "vehicle.toml",
            true,
            utf8(parse_vehicle),
            load_vehicle,
        ),
        file_target(
            "path-toml",
            read(
                root,
                &[
                    "paths/circle.toml",
                    "paths/avoidance.toml",
                    "paths/straight.toml",
                ],
            ),
            dir,
            "path.toml",
            true,
            utf8(parse_toml),
            load,
        ),
        file_target(
            "csv-waypoints",
            read(
                root,
                &[
                    "paths/waypoints_s_curve.csv",
                    "tests/data/spline_arc_length.csv",
                ],
            ),
            dir,
            "waypoints.csv",
            true,
            utf8(parse_csv),
            load,
        ),
        file_target(
            "f1tenth-csv",
            read(
                root,
                &["paths/track_oval.csv", "paths/reject_track_narrow.csv"],
            ),
            dir,
            "track.csv",
            true,
            utf8(parse_csv),
            load,
        ),
        file_target(
            "certificate",
            read(root, &["crates/fuzz/seeds/invariance.cert.json"]),
            dir,
            "fuzz.cert.json",
            true,
            utf8(parse_certificate),
            load_certificate,
        ),
        file_target(
            "mission-certificate",
            read(root, &["crates/fuzz/seeds/mission.cert.json"]),
            dir,
            "mission.cert.json",
            true,
            utf8(parse_certificate),
            load_certificate,
        ),
        Target {
            name: "monitor-line",
            seeds: lines.clone(),
            run: Box::new(move |input| {
                let text = String::from_utf8_lossy(input);
                answer(&server.handle(1, Ok(text.trim())).0)
            }),
        },
        file_target(
            "monitor-config",
            vec![CONFIG.as_bytes().to_vec(), b"dt_max = 0.02\n".to_vec()],
            dir,
            "monitor.toml",
            true,
            utf8(Config::parse),
            Config::load,
        ),
        Target {
            name: "udp-datagram",
            seeds: datagrams,
            run: Box::new(move |input| {
                // Half the inputs are re-sealed under the key with a fresh sequence number,
                // so that the payload reaches the request parser.
                seq += 1;
                let d = if seq % 2 == 0 && input.len() >= link::OVERHEAD {
                    let payload = &input[12..input.len() - 32];
                    link::seal(&key, link::REQUEST, seq, payload)
                } else {
                    input.to_vec()
                };
                match udp_server.datagram(&mut link, peer, &d) {
                    Ok((framed, _)) => match link::open(&key, link::ANSWER, &framed) {
                        Ok((_, a)) => answer(&String::from_utf8_lossy(a)),
                        Err(e) => Outcome::Unlocated(format!("an unreadable answer: {e}")),
                    },
                    Err(why) => Outcome::Rejected(why.to_string()),
                }
            }),
        },
        Target {
            name: "monitor-stdin",
            seeds: lines
                .iter()
                .map(|l| [l.as_slice(), b"\n"].concat())
                .collect(),
            run: Box::new(move |input| {
                // Several lines at once: the process's loop must answer each, in order.
                let mut out = Vec::new();
                stdin_server
                    .stdio(Cursor::new(input), &mut out)
                    .expect("writing to memory");
                let newlines = input.iter().filter(|b| **b == b'\n').count();
                let want = newlines + usize::from(!input.is_empty() && !input.ends_with(b"\n"));
                let answers: Vec<&[u8]> = out
                    .split(|b| *b == b'\n')
                    .filter(|l| !l.is_empty())
                    .collect();
                if answers.len() != want {
                    return Outcome::Unlocated(format!("{want} lines, {} answers", answers.len()));
                }
                let outs: Vec<Outcome> = answers
                    .iter()
                    .map(|a| answer(&String::from_utf8_lossy(a)))
                    .collect();
                let find = |f: fn(&Outcome) -> bool| outs.iter().find(|o| f(o)).cloned();
                find(|o| matches!(o, Outcome::Unlocated(_)))
                    .or_else(|| find(|o| matches!(o, Outcome::Rejected(_))))
                    .unwrap_or(Outcome::Accepted)
            }),
        },
    ]
}

/// A monitor answer: JSON with a sequence number and a verdict; a request it could not read
/// carries an `error` (its location is the sequence number).
fn answer(text: &str) -> Outcome {
    let v: serde_json::Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => return Outcome::Unlocated(format!("an answer that is not JSON: {e}: {text}")),
    };
    if v.get("seq").is_none() {
        return Outcome::Unlocated(format!("an answer without seq: {text}"));
    }
    match v.get("error").and_then(|e| e.as_str()) {
        Some(e) if !e.trim().is_empty() => Outcome::Rejected(e.to_string()),
        Some(_) => Outcome::Unlocated(format!("an empty error: {text}")),
        None if v.get("verdict").is_some() || v.get("reset").is_some() => Outcome::Accepted,
        None => Outcome::Unlocated(format!("an answer without verdict: {text}")),
    }
}

/// The repository root (the crate is `crates/fuzz`).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}
