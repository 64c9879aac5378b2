//! `clfcert monitor` (a full audit, then the monitor) and `clfcert-monitor run` (the car's
//! binary, from a monitor image) as processes: the JSON-lines protocol deserialized into the
//! typed structs of `clfcert_monitor::wire`, the log, the authenticated UDP link (forged,
//! replayed, reordered, foreign and flooding datagrams), and the refusals.
mod common;

use clfcert_monitor::link::{ANSWER, REQUEST, open, seal};
use clfcert_monitor::wire::{ResetDone, Response};
use clfcert_monitor::{Reason, Verdict};
use std::io::{BufRead, BufReader, Write};
use std::net::UdpSocket;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn data(p: &str) -> PathBuf {
    common::path("crates/monitor/tests/data").join(p)
}

/// `clfcert monitor` on the circle mission of the monitor crate's fixture.
fn monitor(extra: &[&str]) -> Command {
    let root = common::root();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_clfcert"));
    cmd.arg("monitor")
        .arg("--certificate")
        .arg(data("circle.cert.json"))
        .arg("--model")
        .arg(root.join("certificates/paper_car_2x6.json"))
        .arg("--vehicle")
        .arg(root.join("certificates/paper_car.toml"))
        .arg("--path")
        .arg(root.join("paths/circle.toml"))
        .args(extra);
    cmd
}

fn req(d: f64, t: f64, u: f64) -> String {
    format!(r#"{{"d":{d},"theta":0.0,"speed":0.5,"kappa":0.25,"t":{t},"err_d":0.001,"u":{u}}}"#)
}

fn run_lines(mut cmd: Command, input: &str) -> (Option<i32>, Vec<String>, String) {
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    let lines = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect();
    (
        out.status.code(),
        lines,
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn stdin_protocol_and_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("decisions.jsonl");
    let input = [
        req(0.02, 0.0, 0.1),
        req(0.02, 0.01, 0.2),
        "not json".to_string(),
        req(0.02, 0.02, 0.1), // after the emergency: latched until a reset
        r#"{"reset": true}"#.to_string(),
        req(0.9, 0.03, 0.0), // outside the region
        r#"{"d":0.0,"theta":0.0,"speed":0.5,"t":0.04,"u":0.0}"#.to_string(), // no kappa
        String::new(),       // an empty line is a request too: answered
    ]
    .join("\n")
        + "\n";
    let (code, lines, err) = run_lines(monitor(&["--log", log.to_str().unwrap()]), &input);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(lines.len(), 8, "{lines:?}");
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
    assert_eq!(
        (get(3).verdict, get(3).reason),
        (Verdict::Emergency, Reason::Latched)
    );
    let reset: ResetDone = serde_json::from_str(&lines[4]).unwrap();
    assert_eq!(
        reset,
        ResetDone {
            seq: 5,
            reset: true,
            session: 0,
            error: None,
        }
    );
    assert_eq!(get(5).verdict, Verdict::Emergency);
    assert_eq!(get(5).reason, Reason::OutsideCertifiedSet);
    assert!(get(6).error.unwrap().contains("kappa"));
    assert!(get(7).error.is_some() && get(7).seq == 8);
    // The log: a start line with the assumptions, then one line per request.
    let text = std::fs::read_to_string(&log).unwrap();
    let entries: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(entries.len(), 9);
    assert_eq!(entries[0]["event"], "start");
    let s = &entries[0]["summary"];
    assert_eq!(s["config"]["latency_max"], 0.002);
    assert!(s["level"].as_f64().unwrap() > 0.1);
    assert!(entries[1..].iter().all(|e| e["event"] == "decision"));
    assert_eq!(entries[3]["request"], "not json");
    assert_eq!(entries[2]["response"]["steer"], 0.2);
}

/// Regression (campaign): after a reset an older timestamp was accepted (a replay after a
/// reconnect went unnoticed), and the integrator had to latch an Emergency itself. A reset
/// keeps the clock; only a new session id lets it start again, and a session id is used once.
#[test]
fn regression_a_reset_keeps_the_clock_and_a_session_id_is_used_once() {
    let input = [
        req(0.02, 5.0, 0.1),
        r#"{"reset": true}"#.to_string(),
        req(0.02, 1.0, 0.1), // older than before the reset: a replay
        r#"{"reset": true}"#.to_string(),
        r#"{"reset": true, "session": 0}"#.to_string(), // the current session's id
        r#"{"reset": true, "session": 7}"#.to_string(),
        req(0.02, 1.0, 0.1), // a new session: the clock starts again
        r#"{"reset": true, "session": 7}"#.to_string(),
    ]
    .join("\n")
        + "\n";
    let (code, lines, err) = run_lines(monitor(&[]), &input);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(lines.len(), 8, "{lines:?}");
    let r = |i: usize| serde_json::from_str::<Response>(&lines[i]).unwrap();
    let done = |i: usize| serde_json::from_str::<ResetDone>(&lines[i]).unwrap();
    assert_eq!(r(0).verdict, Verdict::Accept);
    assert!(r(0).command > 0);
    assert_eq!(
        (r(2).verdict, r(2).reason),
        (Verdict::Emergency, Reason::StaleMeasurement)
    );
    assert!(done(3).reset && done(3).session == 0);
    let refused = done(4);
    assert!(!refused.reset && refused.error.unwrap().contains("session ids increase"));
    assert!(done(5).reset && done(5).session == 7);
    assert_eq!(r(6).verdict, Verdict::Accept, "{}", lines[6]);
    assert!(!done(7).reset && done(7).session == 7);
}

/// Regression (review): invalid UTF-8 on stdin ended the process without an answer.
#[test]
fn invalid_utf8_and_huge_lines_are_answered() {
    let mut input = req(0.02, 0.0, 0.1).into_bytes();
    input.extend_from_slice(b"\n\xff\xfe\n");
    input.extend(std::iter::repeat_n(b'1', 100_000));
    input.push(b'\n');
    input.extend_from_slice(req(0.02, 0.01, 0.1).as_bytes());
    input.push(b'\n');
    let mut child = monitor(&[])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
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

/// The car's binary, built from the image, answers the same lines as `clfcert monitor`
/// built by a full audit.
#[test]
fn the_car_binary_from_the_image_decides_as_the_audited_monitor() {
    let root = common::root();
    let mut input = String::new();
    for k in 0..60 {
        // Now and then a measurement that jumps (an Emergency), and full lock (a veto, or an
        // accept while the reach box stays in the set).
        let d = if k % 11 == 10 {
            0.2
        } else {
            0.01 * (k as f64 * 0.3).sin()
        };
        let u = if k % 7 == 6 { 0.785 } else { 0.06 };
        input += &req(d, k as f64 * 0.01, u);
        input.push('\n');
    }
    let (code, audited, err) = run_lines(monitor(&[]), &input);
    assert_eq!(code, Some(0), "{err}");
    let mut car = Command::new(common::monitor_binary());
    car.arg("run")
        .arg("--image")
        .arg(data("circle.signed.image.json"))
        .arg("--certificate")
        .arg(data("circle.cert.json"))
        .arg("--model")
        .arg(root.join("certificates/paper_car_2x6.json"))
        .arg("--path")
        .arg(root.join("paths/circle.toml"))
        .arg("--image-key")
        .arg(data("test.image.pub"));
    let (code, onboard, err) = run_lines(car, &input);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(audited.len(), 60);
    assert_eq!(onboard, audited);
    for kind in ["accept", "emergency"] {
        assert!(
            audited.iter().any(|l| l.contains(&format!("\"{kind}\""))),
            "{kind}"
        );
    }
}

/// A monitor process on UDP for the peer `peer`, with the fixture's link key (and `extra`
/// arguments); returns it and its address (the caller kills and waits for it).
#[allow(clippy::zombie_processes)]
fn udp_monitor(peer: std::net::SocketAddr, extra: &[&str]) -> (Child, String) {
    let key = data("test.key");
    let peer = peer.to_string();
    let mut args = vec![
        "--udp",
        "127.0.0.1:0",
        "--peer",
        peer.as_str(),
        "--link-key",
        key.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let mut child = monitor(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    for _ in 0..10 {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap() == 0 {
            break;
        }
        if let Some(a) = line.trim().strip_prefix("clfcert monitor: listening on ") {
            let addr = a.split(',').next().unwrap().to_string();
            std::thread::spawn(move || for _ in stderr.lines() {});
            return (child, addr);
        }
    }
    panic!("the monitor prints its address");
}

fn key() -> Vec<u8> {
    clfcert_monitor::keys::link_key(&std::fs::read_to_string(data("test.key")).unwrap()).unwrap()
}

/// Sequence numbers as a controller makes them: its clock in nanoseconds (the monitor's
/// floor is its clock when it started, before this).
fn clock_seq() -> u64 {
    clfcert_monitor::link::Link::clock_floor()
}

/// Receives until an answer: a tagged one (Ok) or a plain refusal (Err).
fn answer(s: &UdpSocket) -> Result<(u64, Response), Response> {
    let mut buf = vec![0u8; 70_000];
    let (n, _) = s.recv_from(&mut buf).expect("an answer");
    match open(&key(), ANSWER, &buf[..n]) {
        Ok((seq, p)) => Ok((seq, serde_json::from_slice(p).unwrap())),
        Err(_) => Err(serde_json::from_slice(&buf[..n]).expect("a plain refusal")),
    }
}

#[test]
fn the_udp_link_serves_the_peer_and_refuses_everything_else() {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.jsonl");
    let (mut child, addr) = udp_monitor(s.local_addr().unwrap(), &["--log", log.to_str().unwrap()]);
    let k = key();
    let base = clock_seq();
    let send = |seq: u64, payload: &str| {
        s.send_to(&seal(&k, REQUEST, base + seq, payload.as_bytes()), &addr)
            .unwrap();
    };
    // Two good requests: tagged answers echoing the sequence numbers.
    send(1, &req(0.01, 0.0, 0.06));
    let (seq, r) = answer(&s).unwrap();
    assert_eq!(
        (seq, r.seq, r.verdict),
        (base + 1, base + 1, Verdict::Accept)
    );
    send(2, &req(0.01, 0.01, 0.06));
    assert_eq!(answer(&s).unwrap().1.verdict, Verdict::Accept);
    let refused = |r: Result<(u64, Response), Response>, what: &str| {
        let r = r.expect_err(what);
        assert_eq!(
            (r.verdict, r.reason),
            (Verdict::Emergency, Reason::LinkRejected),
            "{what}"
        );
        r.error.unwrap()
    };
    // Forged: another key; a NaN measurement that would end the induction if it were taken.
    let forged = seal(
        &[1u8; 32],
        REQUEST,
        base + 3,
        req(f64::NAN, 0.02, 0.0).as_bytes(),
    );
    s.send_to(&forged, &addr).unwrap();
    assert!(refused(answer(&s), "forged").contains("tag"));
    // Replayed: request 2 again.
    send(2, &req(0.01, 0.01, 0.06));
    assert!(refused(answer(&s), "replayed").contains("replayed"));
    // `shutdown` is just a datagram that is not a request.
    s.send_to(b"shutdown", &addr).unwrap();
    refused(answer(&s), "shutdown");
    // Recorded before the monitor started (a small number): refused.
    s.send_to(
        &seal(&k, REQUEST, 7, req(0.01, 0.02, 0.06).as_bytes()),
        &addr,
    )
    .unwrap();
    assert!(refused(answer(&s), "recorded").contains("out of order"));
    // Nothing of that changed the monitor: the next step continues the induction.
    send(5, &req(0.01, 0.02, 0.06));
    let (seq, r) = answer(&s).unwrap();
    assert_eq!((seq, r.verdict), (base + 5, Verdict::Accept), "{r:?}");
    // Reordered: 4 after 5.
    send(4, &req(0.01, 0.03, 0.06));
    assert!(refused(answer(&s), "reordered").contains("out of order"));
    // A flood of 10^5 bad datagrams from the peer's address, then a good one: answered
    // correctly (the refusals are answered 20 a second at most).
    let junk = seal(&[2u8; 32], REQUEST, base + 1_000_000, b"{}");
    for _ in 0..100_000 {
        let _ = s.send_to(&junk, &addr);
    }
    s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    let mut good = None;
    let mut refusals = 0;
    for seq in 6..206 {
        send(seq, &req(0.01, 0.03, 0.06));
        // Drain refusals until our answer (or a quiet socket: the kernel may drop datagrams
        // under the flood, so send again with the next number).
        loop {
            let mut buf = vec![0u8; 70_000];
            match s.recv_from(&mut buf) {
                Ok((n, _)) => {
                    if let Ok((q, p)) = open(&k, ANSWER, &buf[..n]) {
                        good = Some((q, serde_json::from_slice::<Response>(p).unwrap()));
                        break;
                    }
                    refusals += 1;
                }
                Err(_) => break,
            }
        }
        if good.is_some() {
            break;
        }
    }
    let (q, r) = good.expect("the good request is answered after the flood");
    assert!(q >= base + 6);
    assert_eq!(r.verdict, Verdict::Accept, "{r:?}");
    assert!(
        refusals <= 200,
        "{refusals} refusals answered during the flood"
    );
    // Still alive: no datagram stops it.
    assert!(child.try_wait().unwrap().is_none());
    child.kill().unwrap();
    child.wait().unwrap();
    // The flood is in the log as a few summaries, not 10^5 lines.
    let text = std::fs::read_to_string(&log).unwrap();
    let lines = text.lines().count();
    assert!(lines < 100, "{lines} log lines");
    assert!(text.contains("\"event\":\"refused\""), "{text}");
}

/// Regression (review): refusals were answered to any sender, so one spoofed datagram made
/// two monitors bounce refusals for ever (124,318 a second each) and every junk datagram was
/// a log line. A sender that is not the peer now gets no answer at all.
#[test]
fn regression_a_foreign_sender_gets_no_answer() {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let (mut child, addr) = udp_monitor(s.local_addr().unwrap(), &[]);
    let other = UdpSocket::bind("127.0.0.1:0").unwrap();
    other
        .set_read_timeout(Some(Duration::from_millis(500)))
        .unwrap();
    // With the right key even.
    let d = seal(
        &key(),
        REQUEST,
        clock_seq(),
        req(0.01, 0.02, 0.0).as_bytes(),
    );
    other.send_to(&d, &addr).unwrap();
    other.send_to(b"junk", &addr).unwrap();
    let mut buf = [0u8; 1024];
    assert!(
        other.recv_from(&mut buf).is_err(),
        "a foreign sender got an answer"
    );
    assert!(child.try_wait().unwrap().is_none());
    child.kill().unwrap();
    child.wait().unwrap();
}

#[test]
fn refusals() {
    let key = data("test.key");
    let key = key.to_str().unwrap();
    let (code, _, err) = run_lines(
        monitor(&[
            "--udp",
            "0.0.0.0:7400",
            "--peer",
            "127.0.0.1:7401",
            "--link-key",
            key,
        ]),
        "",
    );
    assert_eq!(code, Some(64));
    assert!(err.contains("loopback"), "{err}");
    let (code, _, err) = run_lines(
        monitor(&["--udp", "127.0.0.1:0", "--peer", "127.0.0.1:7401"]),
        "",
    );
    assert_eq!(code, Some(64), "{err}");
    assert!(err.contains("--link-key"), "{err}");
    // The 2-6-1 certificate against the 2-16-16-1 model: refused, nothing served.
    let root = common::root();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_clfcert"));
    cmd.arg("monitor")
        .arg("--certificate")
        .arg(data("circle.cert.json"))
        .arg("--model")
        .arg(root.join("certificates/paper_car_2x16x16.json"))
        .arg("--vehicle")
        .arg(root.join("certificates/paper_car.toml"))
        .arg("--path")
        .arg(root.join("paths/circle.toml"));
    let (code, out, err) = run_lines(cmd, "");
    assert_eq!(code, Some(1));
    assert!(err.contains("refusing to start"), "{err}");
    assert!(out.is_empty());
    // A configuration value out of range: the key and the value are named.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("m.toml");
    std::fs::write(&cfg, "state_error = [0.005, -1.0]\n").unwrap();
    let (code, _, err) = run_lines(monitor(&["--config", cfg.to_str().unwrap()]), "");
    assert_eq!(code, Some(65));
    assert!(err.contains("state_error") && err.contains("-1"), "{err}");
    // The car's binary: an image for other files refuses to start.
    let mut car = Command::new(common::monitor_binary());
    car.arg("run")
        .arg("--image")
        .arg(data("circle.image.json"))
        .arg("--certificate")
        .arg(data("circle.cert.json"))
        .arg("--model")
        .arg(root.join("certificates/paper_car_2x16x16.json"))
        .arg("--path")
        .arg(root.join("paths/circle.toml"));
    let (code, _, err) = run_lines(car, "");
    assert_eq!(code, Some(1));
    assert!(err.contains("model"), "{err}");
}
