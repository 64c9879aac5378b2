//! The monitor as a process: JSON requests in, decisions out, every decision logged.
//!
//! Two transports: lines on standard input answered on standard output (a local pipe from a
//! bridge process), and datagrams on a loopback UDP socket over the authenticated link
//! ([`crate::link`]). Every request gets exactly one answer; a request that cannot be read
//! is answered by the decision for a non-finite measurement (an Emergency, with `error`
//! set), so a bridge never waits for an answer that does not come.
//!
//! The log is JSON lines: first `{"event":"start", …}` (written by the caller), then one line
//! per request with the request and the decision, and one per refused datagram. Each line is
//! written with one `write` call before the answer is sent, so the log survives a crash of
//! the process (not a power loss: there is no fsync).

use crate::link::{Link, Refused};
use crate::wire::{Request, ResetDone, Response};
use crate::{Decision, Measurement, Monitor, Proof, Reason, Verdict};
use std::io::{self, BufRead, Read, Write};
use std::net::UdpSocket;

/// The longest request read (a line or a datagram's payload); longer ones are answered as
/// unreadable.
pub const MAX_REQUEST: usize = 64 * 1024;

pub struct Server {
    pub monitor: Monitor,
    log: Option<Box<dyn Write + Send>>,
    /// Requests answered (stdin: the answers' `seq`).
    count: u64,
}

impl Server {
    pub fn new(monitor: Monitor, log: Option<Box<dyn Write + Send>>) -> Server {
        Server {
            monitor,
            log,
            count: 0,
        }
    }

    fn log(&mut self, entry: serde_json::Value) -> io::Result<()> {
        match &mut self.log {
            Some(f) => f.write_all(format!("{entry}\n").as_bytes()),
            None => Ok(()),
        }
    }

    /// Answers one request, numbered `seq` in the answer, and logs both.
    pub fn handle(&mut self, seq: u64, line: &str) -> io::Result<String> {
        self.count += 1;
        let response = match Request::parse(line) {
            Ok(Request::Reset) => {
                self.monitor.reset();
                serde_json::to_value(ResetDone { seq, reset: true })
            }
            Ok(Request::Check(w)) => {
                let d = self.monitor.check(&w.measurement(), w.u);
                serde_json::to_value(Response::new(seq, d, None))
            }
            Err(e) => {
                let d = self.not_understood();
                serde_json::to_value(Response::new(seq, d, Some(e)))
            }
        }
        .expect("answers serialize");
        let request = serde_json::from_str::<serde_json::Value>(line)
            .unwrap_or_else(|_| serde_json::Value::String(line.to_string()));
        self.log(
            serde_json::json!({ "event": "decision", "request": request, "response": &response }),
        )?;
        Ok(response.to_string())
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

    /// Serves lines from `input` until its end, answering each on `output`.
    pub fn stdio(&mut self, mut input: impl BufRead, mut output: impl Write) -> io::Result<()> {
        let mut buf = Vec::new();
        loop {
            buf.clear();
            // One line, but never more than MAX_REQUEST + 1 bytes of it in memory.
            let n = (&mut input)
                .take(MAX_REQUEST as u64 + 1)
                .read_until(b'\n', &mut buf)?;
            if n == 0 {
                return Ok(());
            }
            let too_long = buf.len() > MAX_REQUEST && buf.last() != Some(&b'\n');
            if too_long {
                let mut rest = Vec::new();
                input.read_until(b'\n', &mut rest)?;
            }
            // Invalid UTF-8 is not valid JSON: answered as unreadable, never dropped.
            let text = String::from_utf8_lossy(&buf);
            let line = if too_long {
                "(a request longer than 64 KiB)"
            } else {
                text.trim()
            };
            let out = self.handle(self.count + 1, line)?;
            writeln!(output, "{out}")?;
            output.flush()?;
        }
    }

    /// Serves datagrams on `socket` over `link`, for ever (the process ends on a signal).
    pub fn udp(&mut self, socket: &UdpSocket, link: &mut Link) -> io::Result<()> {
        let mut buf = vec![0u8; MAX_REQUEST + crate::link::OVERHEAD + 1];
        loop {
            let (n, from) = match socket.recv_from(&mut buf) {
                Ok(x) => x,
                Err(e) => {
                    self.log(
                        serde_json::json!({"event": "receive_error", "error": e.to_string()}),
                    )?;
                    continue;
                }
            };
            let d = &buf[..n];
            match link.accept(from, d) {
                Ok((seq, payload)) => {
                    let text = String::from_utf8_lossy(payload);
                    let line = if payload.len() > MAX_REQUEST {
                        "(a request longer than 64 KiB)"
                    } else {
                        text.trim()
                    };
                    let out = self.handle(seq, line)?;
                    let _ = socket.send_to(&link.answer(seq, out.as_bytes()), from);
                }
                Err(why) => {
                    self.log(serde_json::json!({
                        "event": "refused",
                        "from": from.to_string(),
                        "why": why.to_string(),
                    }))?;
                    let _ = socket.send_to(refusal(&why).as_bytes(), from);
                }
            }
        }
    }
}

/// The plain JSON answer to a refused datagram (no framing, no tag: not an answer of the
/// link, which a peer that checks tags ignores).
pub fn refusal(why: &Refused) -> String {
    let d = Decision {
        verdict: Verdict::Emergency,
        reason: Reason::LinkRejected,
        steer: 0.0,
        proof: Proof::None,
    };
    serde_json::to_string(&Response::new(why.seq(), d, Some(why.to_string())))
        .expect("answers serialize")
}
