//! `clfcert monitor --certificate C --model M --vehicle V [--path P] [--config F]
//! [--udp ADDR] [--log FILE]`: the runtime monitor as a process, for a ROS 2 or other bridge.
//!
//! Protocol (one JSON object per line on stdin, or per datagram with `--udp`):
//! a request in, a response out (`clfcert::monitor::wire`) (stdout, or a datagram to the sender). Requests are
//! measurements with the proposed steering `u`, or `{"reset": true}`. A request that cannot
//! be parsed is answered by the decision for a non-finite measurement (an Emergency, with
//! `error` set) — the bridge never waits for an answer that does not come.
//!
//! The log (`--log`) is JSON lines: first `{"event":"start", "summary": …}` with the level
//! guarded, the parameter ranges and the configured assumptions, then one line per request
//! with the request and the decision. Each line is written with one `write` call before the
//! answer is sent, so the log survives a crash of this process (not a power loss: no fsync).
//! The UDP mode binds only loopback addresses.

use super::inputs::{self, Inputs};
use anyhow::Context;
use clap::Args as ClapArgs;
use clfcert::error::Error;
use clfcert::monitor::wire::{Request, ResetDone, Response};
use clfcert::monitor::{Config, Decision, Measurement, Monitor};
use clfcert_cert::verdict::exit;
use std::io::{BufRead, Write};
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;

#[derive(ClapArgs)]
pub struct Args {
    /// The certificate to guard (for a mission: the mission certificate, with --path).
    #[arg(long, value_name = "FILE")]
    pub certificate: PathBuf,
    /// The model file the certificate is about.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// The path file of a mission certificate.
    #[arg(long, value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// The monitor's assumptions (TOML; see docs/monitor.md). Default: 5 mm / 5 mrad
    /// estimate error, 2 ms latency, 12 ms period.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Serve UDP datagrams on this loopback address (e.g. 127.0.0.1:7400; port 0 picks
    /// one, printed on stderr) instead of stdin/stdout.
    #[arg(long, value_name = "ADDR")]
    pub udp: Option<SocketAddr>,
    /// Append-only decision log (JSON lines, flushed per line).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
}

struct Server {
    monitor: Monitor,
    log: Option<std::fs::File>,
    seq: u64,
}

impl Server {
    fn handle(&mut self, line: &str) -> anyhow::Result<String> {
        self.seq += 1;
        let response = match Request::parse(line) {
            Ok(Request::Reset) => {
                self.monitor.reset();
                serde_json::to_value(ResetDone {
                    seq: self.seq,
                    reset: true,
                })?
            }
            Ok(Request::Check(w)) => {
                let d = self.monitor.check(&w.measurement(), w.u);
                serde_json::to_value(Response::new(self.seq, d, None))?
            }
            Err(e) => {
                let d = self.not_understood();
                serde_json::to_value(Response::new(self.seq, d, Some(e)))?
            }
        };
        let out = response.to_string();
        if let Some(f) = &mut self.log {
            let request = serde_json::from_str::<serde_json::Value>(line)
                .unwrap_or_else(|_| serde_json::Value::String(line.to_string()));
            let entry = serde_json::json!({ "event": "decision", "request": request, "response": &response });
            f.write_all(format!("{entry}\n").as_bytes())
                .context("writing the log")?;
        }
        Ok(out)
    }

    /// A log line for an event other than a decision.
    fn log_event(&mut self, event: &str, from: &str) -> anyhow::Result<()> {
        if let Some(f) = &mut self.log {
            let entry = serde_json::json!({ "event": event, "from": from });
            f.write_all(format!("{entry}\n").as_bytes())
                .context("writing the log")?;
        }
        Ok(())
    }

    /// The answer to a request that cannot be read: what a non-finite measurement gets.
    fn not_understood(&mut self) -> Decision {
        let nan = Measurement {
            d: f64::NAN,
            theta: f64::NAN,
            speed: f64::NAN,
            kappa: f64::NAN,
            t: f64::NAN,
            err_d: 0.0,
            err_theta: 0.0,
        };
        self.monitor.check(&nan, 0.0)
    }
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    if let Some(addr) = a.udp
        && !addr.ip().is_loopback()
    {
        return Err(Error::Usage(format!(
            "--udp {addr}: the monitor binds only loopback addresses (127.0.0.0/8, ::1)"
        ))
        .into());
    }
    let cert = clfcert_input::certificate::load_certificate(&a.certificate)?;
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let config = match &a.config {
        Some(f) => Config::load(f)?,
        None => Config::default(),
    };
    let path = a
        .path
        .as_deref()
        .map(clfcert_input::path::files::load)
        .transpose()?
        .map(|l| l.path);
    let monitor = match Monitor::new(&cert, &model, &params, path.as_ref(), config) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("clfcert monitor: refusing to start: {e}");
            return Ok(exit::REFUTED);
        }
    };
    let summary = serde_json::json!({
        "event": "start",
        "certificate": a.certificate.display().to_string(),
        "model": a.model.display().to_string(),
        "summary": monitor.summary(),
    });
    eprintln!("clfcert monitor: {summary}");
    let log = match &a.log {
        Some(f) => {
            let mut file = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(f)
                .with_context(|| format!("opening the log {}", f.display()))?;
            file.write_all(format!("{summary}\n").as_bytes())?;
            Some(file)
        }
        None => None,
    };
    let mut server = Server {
        monitor,
        log,
        seq: 0,
    };
    match a.udp {
        Some(addr) => serve_udp(&mut server, addr),
        None => serve_stdio(&mut server),
    }
}

/// The longest request read (a line or a datagram); longer ones are answered as unreadable.
const MAX_REQUEST: usize = 64 * 1024;

fn serve_stdio(server: &mut Server) -> anyhow::Result<i32> {
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    let mut stdout = std::io::stdout().lock();
    let mut buf = Vec::new();
    loop {
        buf.clear();
        // Read one line, but never more than MAX_REQUEST + 1 bytes of it into memory.
        let n = std::io::Read::take(&mut input, MAX_REQUEST as u64 + 1)
            .read_until(b'\n', &mut buf)
            .context("reading stdin")?;
        if n == 0 {
            return Ok(exit::OK);
        }
        let too_long = buf.len() > MAX_REQUEST && buf.last() != Some(&b'\n');
        if too_long {
            // Skip the rest of the line.
            let mut rest = Vec::new();
            input
                .read_until(b'\n', &mut rest)
                .context("reading stdin")?;
        }
        // Invalid UTF-8 is not valid JSON: answered as unreadable, never dropped.
        let text = String::from_utf8_lossy(&buf);
        let line = text.trim();
        if line.is_empty() {
            continue;
        }
        let out = if too_long {
            server.handle("(a request longer than 64 KiB)")?
        } else {
            server.handle(line)?
        };
        writeln!(stdout, "{out}")?;
        stdout.flush()?;
    }
}

fn serve_udp(server: &mut Server, addr: SocketAddr) -> anyhow::Result<i32> {
    let socket = UdpSocket::bind(addr).with_context(|| format!("binding {addr}"))?;
    eprintln!("clfcert monitor: listening on {}", socket.local_addr()?);
    let mut buf = vec![0u8; MAX_REQUEST + 1];
    loop {
        let (n, from) = match socket.recv_from(&mut buf) {
            Ok(x) => x,
            Err(e) => {
                eprintln!("clfcert monitor: receiving: {e} (still serving)");
                continue;
            }
        };
        if !from.ip().is_loopback() {
            continue;
        }
        let text = String::from_utf8_lossy(&buf[..n.min(MAX_REQUEST)]);
        let line = text.trim();
        if line == "shutdown" {
            server.log_event("shutdown", &from.to_string())?;
            return Ok(exit::OK);
        }
        let out = if n > MAX_REQUEST {
            server.handle("(a datagram longer than 64 KiB)")?
        } else {
            server.handle(line)?
        };
        if let Err(e) = socket.send_to(out.as_bytes(), from) {
            eprintln!("clfcert monitor: answering {from}: {e} (still serving)");
        }
    }
}
