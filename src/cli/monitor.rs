//! `clfcert monitor --certificate C --model M --vehicle V [--path P] [--config F]
//! [--log FILE] [--udp ADDR --peer ADDR --link-key KEY]`: the runtime monitor as a process,
//! built after a full audit of the certificate with the independent checker; and
//! `clfcert monitor-image C --model M --vehicle V [--path P] [--config F]
//! [--signing-key SECRET] -o IMAGE`: the same audit, and the image from which
//! `clfcert-monitor` builds the monitor on the car, signed with the station's Ed25519 key.
//!
//! The protocol and the log are `clfcert_monitor::serve`'s; the UDP link is authenticated
//! (`clfcert_monitor::link`): datagrams from the peer only, sequenced by the sender's clock
//! and tagged with the link key.

use super::inputs::{self, Inputs};
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::certificate::write_atomic;
use clfcert::error::Error;
use clfcert_cert::verdict::exit;
use clfcert_input::error::InputError;
use clfcert_monitor::image::Files;
use clfcert_monitor::keys;
use clfcert_monitor::link::Link;
use clfcert_monitor::serve::Server;
use clfcert_monitor::{Config, Monitor};
use std::io::Write;
use std::net::{SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};

/// The files a monitor is about.
#[derive(ClapArgs)]
pub struct Sources {
    /// The model file the certificate is about.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// The path file of a mission certificate.
    #[arg(long, value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// The monitor's assumptions (TOML, docs/monitor.md; every key has a default). Default:
    /// 5 mm / 5 mrad estimate error, 2 ms latency, 12 ms period.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
}

#[derive(ClapArgs)]
pub struct Args {
    /// The certificate to guard (for a mission: the mission certificate, with --path).
    #[arg(long, value_name = "FILE")]
    pub certificate: PathBuf,
    #[command(flatten)]
    pub sources: Sources,
    /// Serve UDP datagrams on this loopback address (e.g. 127.0.0.1:7400; port 0 picks one,
    /// printed on stderr) instead of stdin/stdout; needs --peer and --link-key.
    #[arg(long, value_name = "ADDR", requires_all = ["peer", "link_key"])]
    pub udp: Option<SocketAddr>,
    /// The only address whose datagrams are served (the car's controller).
    #[arg(long, value_name = "ADDR", requires = "udp")]
    pub peer: Option<SocketAddr>,
    /// The link key (hex, `clfcert-monitor keygen link`), shared with the controller.
    #[arg(long, value_name = "FILE", requires = "udp")]
    pub link_key: Option<PathBuf>,
    /// Append-only decision log (JSON lines, flushed per line).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    #[command(flatten)]
    pub view: View,
}

#[derive(ClapArgs)]
pub struct ImageArgs {
    /// The certificate to audit (for a mission: the mission certificate, with --path).
    pub certificate: PathBuf,
    #[command(flatten)]
    pub sources: Sources,
    /// The audit station's Ed25519 signing key (hex, `clfcert-monitor keygen image`): the
    /// image is signed, and a car given the public key accepts only signed images.
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// Where to write the image.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    #[command(flatten)]
    pub view: View,
}

fn read(p: &Path) -> Result<Vec<u8>, InputError> {
    std::fs::read(p).map_err(|e| InputError::whole(p, format!("cannot read: {e}")))
}

/// A key file, parsed with `parse`.
fn key<K>(
    file: Option<&Path>,
    parse: fn(&str) -> Result<K, String>,
) -> Result<Option<K>, InputError> {
    file.map(|k| {
        let t = String::from_utf8(read(k)?).map_err(|_| InputError::whole(k, "not UTF-8"))?;
        parse(&t).map_err(|e| InputError::whole(k, e))
    })
    .transpose()
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    for addr in a.udp.iter().chain(&a.peer) {
        if !addr.ip().is_loopback() {
            return Err(Error::Usage(format!(
                "{addr}: the monitor talks to loopback addresses only (127.0.0.0/8, ::1)"
            ))
            .into());
        }
    }
    let s = &a.sources;
    let key = key(a.link_key.as_deref(), keys::link_key)?;
    let cert = clfcert_input::certificate::load_certificate(&a.certificate)?;
    let model = inputs::model(&s.model)?;
    let params = inputs::params(&s.inputs)?;
    let config = match &s.config {
        Some(f) => Config::load(f)?,
        None => Config::default(),
    };
    let path = s
        .path
        .as_deref()
        .map(clfcert_input::path::files::load)
        .transpose()?
        .map(|l| l.path);
    let monitor: Monitor =
        match clfcert::monitor::build(&cert, &model, &params, path.as_ref(), config) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("clfcert monitor: refusing to start: {e}");
                return Ok(exit::REFUTED);
            }
        };
    let start = serde_json::json!({
        "event": "start",
        "certificate": a.certificate.display().to_string(),
        "model": s.model.display().to_string(),
        "summary": monitor.summary(),
    });
    a.view.note(&format!("clfcert monitor: {start}"));
    let log: Option<Box<dyn Write + Send>> = match &a.log {
        Some(f) => {
            let mut file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(f)
                .map_err(|e| Error::Write {
                    path: f.clone(),
                    source: e,
                })?;
            file.write_all(format!("{start}\n").as_bytes())?;
            Some(Box::new(file))
        }
        None => None,
    };
    let mut server = Server::new(monitor, log);
    match (a.udp, a.peer, key) {
        (Some(addr), Some(peer), Some(key)) => {
            // The floor before the address is announced: a peer that reads it numbers above.
            let floor = Link::clock_floor();
            let socket =
                UdpSocket::bind(addr).map_err(|e| Error::Usage(format!("binding {addr}: {e}")))?;
            eprintln!(
                "clfcert monitor: listening on {}, for {peer}",
                socket.local_addr()?
            );
            server.udp(&socket, &mut Link::new(key, peer, floor))?;
        }
        _ => server.stdio(std::io::stdin().lock(), std::io::stdout().lock())?,
    }
    Ok(exit::OK)
}

pub fn image(a: ImageArgs) -> anyhow::Result<i32> {
    let s = &a.sources;
    let key = key(a.signing_key.as_deref(), keys::signing_key)?;
    let cert_bytes = read(&a.certificate)?;
    let cert = clfcert_input::certificate::parse_certificate(
        &a.certificate,
        &String::from_utf8_lossy(&cert_bytes),
    )?;
    let model_bytes = read(&s.model)?;
    let model = clfcert_input::model::parse_model(&s.model, &model_bytes)?;
    let params = inputs::params(&s.inputs)?;
    let path_bytes = s.path.as_deref().map(read).transpose()?;
    let path = s
        .path
        .as_deref()
        .map(clfcert_input::path::files::load)
        .transpose()?
        .map(|l| l.path);
    let config_bytes = s.config.as_deref().map(read).transpose()?;
    if let Some(f) = &s.config {
        Config::load(f)?;
    }
    let files = Files {
        certificate: &cert_bytes,
        model: (&s.model, &model_bytes),
        path: path_bytes.as_deref(),
        config: config_bytes.as_deref(),
    };
    match clfcert::monitor::image(&cert, &model, &params, path.as_ref(), &files, key.as_ref()) {
        Ok(img) => {
            write_atomic(&a.output, img.to_json().as_bytes())?;
            let out = serde_json::json!({
                "image": a.output.display().to_string(),
                "audit": img.audit.to_string(),
                "signed": img.signature.is_some(),
            });
            a.view.print(&out, || {
                format!(
                    "monitor image written to {} ({}{})\n",
                    a.output.display(),
                    img.audit,
                    if img.signature.is_some() {
                        "; signed"
                    } else {
                        "; no signing key: not signed"
                    }
                )
            })?;
            Ok(exit::OK)
        }
        Err(e) => {
            eprintln!("clfcert monitor-image: no image: {e}");
            if a.view.json {
                let out = serde_json::json!({ "image": null, "refused": e.to_string(), "exit": exit::REFUTED });
                println!("{out}");
            }
            Ok(exit::REFUTED)
        }
    }
}
