//! `clfcert monitor` as a process: the JSON-lines protocol deserialized into the typed
//! structs of `clfcert::monitor::wire`, the log, the UDP mode and the refusals.
mod common;

use clfcert::monitor::wire::{ResetDone, Response};
use clfcert::monitor::{Reason, Verdict};
use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

fn base_args(cmd: &mut Command) -> &mut Command {
    let root = common::root();
    cmd.arg("monitor")
        .arg("--certificate")
        .arg(common::mission_certificate("straight.toml"))
        .arg("--model")
        .arg(root.join("certificates/paper_car_2x6.json"))
        .arg("--vehicle")
        .arg(root.join("certificates/paper_car.toml"))
        .arg("--path")
        .arg(root.join("paths/straight.toml"))
}

fn req(d: f64, t: f64, u: f64) -> String {
    format!(r#"{{"d":{d},"theta":0.0,"speed":0.5,"kappa":0.0,"t":{t},"err_d":0.001,"u":{u}}}"#)
}

#[test]
fn stdin_protocol_and_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("decisions.jsonl");
    let mut child = base_args(&mut Command::new(env!("CARGO_BIN_EXE_clfcert")))
        .arg("--log")
        .arg(&log)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let input = [
        req(0.02, 0.0, 0.1),
        req(0.02, 0.01, 0.2),
        "not json".to_string(),
        req(0.02, 0.02, 0.1), // after the emergency: starts over
        r#"{"reset": true}"#.to_string(),
        req(0.9, 0.03, 0.0), // outside the region
        r#"{"d":0.0,"theta":0.0,"speed":0.5,"t":0.04,"u":0.0}"#.to_string(), // no kappa
    ]
    .join("\n");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<&str> = std::str::from_utf8(&out.stdout).unwrap().lines().collect();
    assert_eq!(lines.len(), 7, "{lines:?}");
    let r: Vec<Option<Response>> = lines.iter().map(|l| serde_json::from_str(l).ok()).collect();
    let get = |i: usize| {
        r[i].clone()
            .unwrap_or_else(|| panic!("line {i}: {}", lines[i]))
    };
    assert_eq!(get(0).verdict, Verdict::Accept);
    assert_eq!(get(0).seq, 1);
    assert_eq!(get(1).verdict, Verdict::Accept);
    assert_eq!(get(1).steer, 0.2);
    let bad = get(2);
    assert_eq!(
        (bad.verdict, bad.reason),
        (Verdict::Emergency, Reason::NonFiniteInput)
    );
    assert!(bad.error.is_some());
    assert_eq!(get(3).verdict, Verdict::Accept);
    let reset: ResetDone = serde_json::from_str(lines[4]).unwrap();
    assert_eq!(
        reset,
        ResetDone {
            seq: 5,
            reset: true
        }
    );
    let outside = get(5);
    assert_eq!(outside.verdict, Verdict::Emergency);
    assert_eq!(outside.reason, Reason::OutsideCertifiedSet);
    let missing = get(6);
    assert!(missing.error.unwrap().contains("kappa"));
    // The log: a start line with the assumptions, then one line per request.
    let text = std::fs::read_to_string(&log).unwrap();
    let entries: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(entries.len(), 8);
    assert_eq!(entries[0]["event"], "start");
    let s = &entries[0]["summary"];
    assert_eq!(s["config"]["latency_max"], 0.002);
    assert!(s["level"].as_f64().unwrap() > 0.5);
    assert!(entries[1..].iter().all(|e| e["event"] == "decision"));
    assert_eq!(entries[3]["request"], "not json");
    assert_eq!(entries[2]["response"]["steer"], 0.2);
}

/// Regression (review): invalid UTF-8 on stdin ended the process without an answer.
#[test]
fn invalid_utf8_and_huge_lines_are_answered() {
    let mut child = base_args(&mut Command::new(env!("CARGO_BIN_EXE_clfcert")))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut input = req(0.02, 0.0, 0.1).into_bytes();
    input.extend_from_slice(b"\n\xff\xfe\n");
    input.extend(std::iter::repeat_n(b'1', 100_000));
    input.push(b'\n');
    input.extend_from_slice(req(0.02, 0.01, 0.1).as_bytes());
    input.push(b'\n');
    child.stdin.take().unwrap().write_all(&input).unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let r: Vec<Response> = std::str::from_utf8(&out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(r.len(), 4);
    assert_eq!(r[1].verdict, Verdict::Emergency);
    assert!(r[1].error.is_some() && r[2].error.is_some());
    assert_eq!(r[3].seq, 4);
}

#[test]
fn udp_mode_answers_on_loopback() {
    let mut child = base_args(&mut Command::new(env!("CARGO_BIN_EXE_clfcert")))
        .args(["--udp", "127.0.0.1:0"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut addr = None;
    for _ in 0..10 {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(a) = line.trim().strip_prefix("clfcert monitor: listening on ") {
            addr = Some(a.to_string());
            break;
        }
    }
    let addr = addr.expect("the monitor prints its address");
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    socket
        .set_read_timeout(Some(std::time::Duration::from_secs(20)))
        .unwrap();
    let mut buf = [0u8; 1024];
    for (k, u) in [0.1, 0.0].into_iter().enumerate() {
        socket
            .send_to(req(0.01, k as f64 * 0.01, u).as_bytes(), &addr)
            .unwrap();
        let (n, _) = socket.recv_from(&mut buf).unwrap();
        let r: Response = serde_json::from_slice(&buf[..n]).unwrap();
        assert_eq!((r.seq, r.verdict), (k as u64 + 1, Verdict::Accept));
    }
    socket.send_to(b"shutdown", &addr).unwrap();
    assert_eq!(child.wait().unwrap().code(), Some(0));
}

#[test]
fn refuses_non_loopback_and_mismatched_certificates() {
    let out = base_args(&mut Command::new(env!("CARGO_BIN_EXE_clfcert")))
        .args(["--udp", "0.0.0.0:7400"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(64));
    assert!(String::from_utf8_lossy(&out.stderr).contains("loopback"));
    // The 2-6-1 certificate against the 2-16-16-1 model: refused, nothing served.
    let root = common::root();
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .arg("monitor")
        .arg("--certificate")
        .arg(common::mission_certificate("straight.toml"))
        .arg("--model")
        .arg(root.join("certificates/paper_car_2x16x16.json"))
        .arg("--vehicle")
        .arg(root.join("certificates/paper_car.toml"))
        .arg("--path")
        .arg(root.join("paths/straight.toml"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("refusing to start"), "{err}");
    assert!(out.stdout.is_empty());
    // A configuration that is not valid.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("m.toml");
    std::fs::write(
        &cfg,
        "state_error = [0.005, -1.0]\nlatency_max = 0.002\ndt_max = 0.01\n",
    )
    .unwrap();
    let out = base_args(&mut Command::new(env!("CARGO_BIN_EXE_clfcert")))
        .arg("--config")
        .arg(&cfg)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(65));
    assert!(String::from_utf8_lossy(&out.stderr).contains("state_error"));
}
