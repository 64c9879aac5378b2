//! `clfcert-monitor`: the runtime monitor as a process on the car, built from a monitor image
//! (no checker, no solver, no MPFR on board).
//!
//! ```text
//! clfcert-monitor run --image IMAGE --certificate CERT --model MODEL [--path PATH]
//!                     [--config MONITOR.toml] [--image-key PUBLIC] [--log FILE]
//!                     [--udp 127.0.0.1:PORT --peer 127.0.0.1:PORT --link-key KEY]
//! clfcert-monitor keygen link KEY
//! clfcert-monitor keygen image SECRET PUBLIC
//! ```
//!
//! `run` serves JSON lines on stdin (answers on stdout) or, with `--udp`, datagrams over the
//! authenticated link from `--peer` only, under the link key. With `--image-key` (the audit
//! station's public key) the image must carry a valid signature. `keygen link` writes a
//! random link key (for the controller and the monitor), `keygen image` an Ed25519 pair (the
//! secret stays at the audit station, for `clfcert monitor-image --signing-key`; the public
//! one goes on the car). Keys are written with mode 0600 and never overwrite a file.
//!
//! Exit status: 0 at the end of the input; 1 when the image does not match the files (it
//! refuses to start); 64 bad arguments; 65 an unreadable or invalid file; 71 no randomness,
//! or the socket cannot be bound; 73 a key or the log cannot be created; 74 an answer or a
//! log line cannot be written while serving.

use clfcert_monitor::link::Link;
use clfcert_monitor::serve::Server;
use clfcert_monitor::{Monitor, MonitorError};
use std::io::Write;
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;

const USAGE: &str = "usage: clfcert-monitor run --image IMAGE --certificate CERT --model MODEL \
[--path PATH] [--config FILE] [--image-key PUBLIC] [--log FILE] \
[--udp ADDR --peer ADDR --link-key KEY]\n       \
clfcert-monitor keygen link KEY\n       \
clfcert-monitor keygen image SECRET PUBLIC";

#[derive(Default)]
struct Args {
    image: Option<PathBuf>,
    certificate: Option<PathBuf>,
    model: Option<PathBuf>,
    path: Option<PathBuf>,
    config: Option<PathBuf>,
    image_key: Option<PathBuf>,
    link_key: Option<PathBuf>,
    log: Option<PathBuf>,
    udp: Option<SocketAddr>,
    peer: Option<SocketAddr>,
}

fn parse(args: &[String]) -> Result<Args, String> {
    let mut a = Args::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        let addr = |v: String, flag: &str| {
            let a: SocketAddr = v
                .parse()
                .map_err(|_| format!("{flag} {v:?}: not an address such as 127.0.0.1:7400"))?;
            if !a.ip().is_loopback() {
                return Err(format!(
                    "{flag} {a}: the monitor talks to loopback addresses only (127.0.0.0/8, ::1)"
                ));
            }
            Ok(a)
        };
        match flag.as_str() {
            "--image" => a.image = Some(value()?.into()),
            "--certificate" => a.certificate = Some(value()?.into()),
            "--model" => a.model = Some(value()?.into()),
            "--path" => a.path = Some(value()?.into()),
            "--config" => a.config = Some(value()?.into()),
            "--image-key" => a.image_key = Some(value()?.into()),
            "--link-key" => a.link_key = Some(value()?.into()),
            "--log" => a.log = Some(value()?.into()),
            "--udp" => a.udp = Some(addr(value()?, "--udp")?),
            "--peer" => a.peer = Some(addr(value()?, "--peer")?),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    if a.image.is_none() || a.certificate.is_none() || a.model.is_none() {
        return Err("--image, --certificate and --model are needed".into());
    }
    if a.udp.is_some() && (a.peer.is_none() || a.link_key.is_none()) {
        return Err(
            "--udp needs --peer (the one address served) and --link-key (the link's key)".into(),
        );
    }
    if a.udp.is_none() && (a.peer.is_some() || a.link_key.is_some()) {
        return Err("--peer and --link-key go with --udp".into());
    }
    Ok(a)
}

fn random32() -> Result<[u8; 32], i32> {
    let mut key = [0u8; 32];
    let got = std::fs::File::open("/dev/urandom").and_then(|mut f| {
        use std::io::Read;
        f.read_exact(&mut key)
    });
    got.map(|()| key).map_err(|e| {
        eprintln!("clfcert-monitor: no randomness from /dev/urandom: {e}");
        71
    })
}

/// Writes a new key file (mode 0600, never over an existing file).
fn write_key(file: &str, bytes: &[u8]) -> Result<(), i32> {
    let text = clfcert_monitor::keys::hex(bytes) + "\n";
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    o.open(file)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(|e| {
            eprintln!(
                "clfcert-monitor: cannot create {file}: {e} (an existing key is never overwritten)"
            );
            73
        })
}

fn keygen(args: &[String]) -> i32 {
    let done = match args {
        [kind, file] if kind == "link" => random32().and_then(|k| write_key(file, &k)),
        [kind, secret, public] if kind == "image" => random32().and_then(|seed| {
            let sk = ed25519_dalek::SigningKey::from_bytes(&seed);
            write_key(secret, &seed)?;
            write_key(public, sk.verifying_key().as_bytes())
        }),
        _ => {
            eprintln!("{USAGE}");
            Err(64)
        }
    };
    done.err().unwrap_or(0)
}

fn read_key<K>(file: &std::path::Path, parse: fn(&str) -> Result<K, String>) -> Result<K, i32> {
    std::fs::read_to_string(file)
        .map_err(|e| e.to_string())
        .and_then(|t| parse(&t))
        .map_err(|e| {
            eprintln!("clfcert-monitor: {}: {e}", file.display());
            65
        })
}

fn run(a: Args) -> i32 {
    let link_key = match a
        .link_key
        .as_deref()
        .map(|k| read_key(k, clfcert_monitor::keys::link_key))
    {
        Some(Err(code)) => return code,
        other => other.map(|k| k.expect("checked")),
    };
    let monitor = match Monitor::load_image(
        a.image.as_deref().expect("checked"),
        a.certificate.as_deref().expect("checked"),
        a.model.as_deref().expect("checked"),
        a.path.as_deref(),
        a.config.as_deref(),
        a.image_key.as_deref(),
    ) {
        Ok(m) => m,
        Err(MonitorError::Input(e)) => {
            eprintln!("clfcert-monitor: {e}");
            return 65;
        }
        Err(e) => {
            eprintln!("clfcert-monitor: refusing to start: {e}");
            return 1;
        }
    };
    let start = serde_json::json!({"event": "start", "summary": monitor.summary()});
    eprintln!("clfcert-monitor: {start}");
    let log: Option<Box<dyn Write + Send>> = match &a.log {
        None => None,
        Some(f) => match std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(f)
        {
            Ok(mut file) => {
                if file.write_all(format!("{start}\n").as_bytes()).is_err() {
                    return 73;
                }
                Some(Box::new(file))
            }
            Err(e) => {
                eprintln!("clfcert-monitor: cannot open the log {}: {e}", f.display());
                return 73;
            }
        },
    };
    let mut server = Server::new(monitor, log);
    let served = match (a.udp, a.peer, link_key) {
        (Some(addr), Some(peer), Some(key)) => match UdpSocket::bind(addr) {
            Ok(socket) => {
                // The floor before the address is announced: a peer that reads it numbers above.
                let floor = Link::clock_floor();
                if let Ok(local) = socket.local_addr() {
                    eprintln!("clfcert-monitor: listening on {local}, for {peer}");
                }
                server.udp(&socket, &mut Link::new(key, peer, floor))
            }
            Err(e) => {
                eprintln!("clfcert-monitor: cannot bind {addr}: {e}");
                return 71;
            }
        },
        _ => server.stdio(std::io::stdin().lock(), std::io::stdout().lock()),
    };
    match served {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("clfcert-monitor: {e}");
            74
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let code = match args.first().map(String::as_str) {
        Some("run") => match parse(&args[1..]) {
            Ok(a) => run(a),
            Err(e) => {
                eprintln!("clfcert-monitor: {e}\n{USAGE}");
                64
            }
        },
        Some("keygen") => keygen(&args[1..]),
        Some("--help" | "-h" | "help") => {
            println!("{USAGE}");
            0
        }
        _ => {
            eprintln!("{USAGE}");
            64
        }
    };
    std::process::exit(code);
}
