//! `clfcert-monitor`: the runtime monitor as a process on the car, built from a monitor image
//! (no checker, no solver, no MPFR on board).
//!
//! ```text
//! clfcert-monitor run --image IMAGE --certificate CERT --model MODEL [--path PATH]
//!                     [--config MONITOR.toml] [--key KEY] [--log FILE]
//!                     [--udp 127.0.0.1:PORT --peer 127.0.0.1:PORT]
//! clfcert-monitor keygen KEY
//! ```
//!
//! `run` serves JSON lines on stdin (answers on stdout) or, with `--udp`, datagrams over the
//! authenticated link from `--peer` only (which needs `--key`). Exit status: 0 at the end of
//! the input, 1 when the image does not match the files (it refuses to start), 64 for bad
//! arguments, 65 for unreadable files, 70 for an output that cannot be written.

use clfcert_monitor::link::Link;
use clfcert_monitor::serve::Server;
use clfcert_monitor::{Monitor, MonitorError};
use std::io::Write;
use std::net::{SocketAddr, UdpSocket};
use std::path::PathBuf;

const USAGE: &str = "usage: clfcert-monitor run --image IMAGE --certificate CERT --model MODEL \
[--path PATH] [--config FILE] [--key KEY] [--log FILE] [--udp ADDR --peer ADDR]\n       \
clfcert-monitor keygen KEY";

#[derive(Default)]
struct Args {
    image: Option<PathBuf>,
    certificate: Option<PathBuf>,
    model: Option<PathBuf>,
    path: Option<PathBuf>,
    config: Option<PathBuf>,
    key: Option<PathBuf>,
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
            "--key" => a.key = Some(value()?.into()),
            "--log" => a.log = Some(value()?.into()),
            "--udp" => a.udp = Some(addr(value()?, "--udp")?),
            "--peer" => a.peer = Some(addr(value()?, "--peer")?),
            other => return Err(format!("unknown argument {other:?}")),
        }
    }
    if a.image.is_none() || a.certificate.is_none() || a.model.is_none() {
        return Err("--image, --certificate and --model are needed".into());
    }
    if a.udp.is_some() && (a.peer.is_none() || a.key.is_none()) {
        return Err(
            "--udp needs --peer (the one address served) and --key (the link's key)".into(),
        );
    }
    if a.udp.is_none() && a.peer.is_some() {
        return Err("--peer goes with --udp".into());
    }
    Ok(a)
}

fn keygen(file: &str) -> i32 {
    let mut key = [0u8; 32];
    let got = std::fs::File::open("/dev/urandom").and_then(|mut f| {
        use std::io::Read;
        f.read_exact(&mut key)
    });
    if let Err(e) = got {
        eprintln!("clfcert-monitor: no randomness from /dev/urandom: {e}");
        return 70;
    }
    let text = clfcert_monitor::image::hex(&key) + "\n";
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    match o.open(file).and_then(|mut f| f.write_all(text.as_bytes())) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!(
                "clfcert-monitor: cannot create {file}: {e} (an existing key is never overwritten)"
            );
            73
        }
    }
}

fn run(a: Args) -> i32 {
    let key_bytes = match &a.key {
        None => None,
        Some(k) => match std::fs::read_to_string(k)
            .map_err(|e| e.to_string())
            .and_then(|t| clfcert_monitor::image::parse_key(&t))
        {
            Ok(k) => Some(k),
            Err(e) => {
                eprintln!("clfcert-monitor: {}: {e}", k.display());
                return 65;
            }
        },
    };
    let monitor = match Monitor::load_image(
        a.image.as_deref().expect("checked"),
        a.certificate.as_deref().expect("checked"),
        a.model.as_deref().expect("checked"),
        a.path.as_deref(),
        a.config.as_deref(),
        a.key.as_deref(),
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
    let served = match (a.udp, a.peer, key_bytes) {
        (Some(addr), Some(peer), Some(key)) => match UdpSocket::bind(addr) {
            Ok(socket) => {
                if let Ok(local) = socket.local_addr() {
                    eprintln!("clfcert-monitor: listening on {local}, for {peer}");
                }
                server.udp(&socket, &mut Link::new(key, peer))
            }
            Err(e) => {
                eprintln!("clfcert-monitor: cannot bind {addr}: {e}");
                return 70;
            }
        },
        _ => server.stdio(std::io::stdin().lock(), std::io::stdout().lock()),
    };
    match served {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("clfcert-monitor: {e}");
            70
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
        Some("keygen") if args.len() == 2 => keygen(&args[1]),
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
