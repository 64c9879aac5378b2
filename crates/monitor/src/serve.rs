//! The monitor as a process: JSON requests in, decisions out, every decision logged.
//!
//! Two transports: lines on standard input answered on standard output (a local pipe from a
//! bridge process), and datagrams on a loopback UDP socket over the authenticated link
//! ([`crate::link`]). Every request gets exactly one answer; a request that cannot be read
//! (not JSON, not a request, empty, longer than [`MAX_REQUEST`]) is answered by the decision
//! for a non-finite measurement (an Emergency, with `error` set), so a bridge never waits
//! for an answer that does not come.
//!
//! The log is JSON lines: first `{"event":"start", …}` (written by the caller), then one line
//! per request with the request and the decision, each written with one `write` call before
//! the answer is sent, so the log survives a crash of the process (not a power loss: there
//! is no fsync). When a decision cannot be logged, the answer is still sent and then serving
//! ends with the error (the process exits 74): a monitor does not run on without its record.
//!
//! Refused datagrams are not logged one by one (a flood must not fill the disk): the first
//! refusal and then at most one summary per [`REFUSAL_LOG_PERIOD`] give their counts by
//! kind, and a failed write of such a line is ignored. Only the configured peer gets an
//! answer to a refused datagram, at most [`REFUSAL_ANSWERS`] a second; any other sender gets
//! none (so two monitors cannot bounce refusals, and a spoofed source gains nothing).

use crate::link::{Link, Refused};
use crate::wire::{Request, ResetDone, Response};
use crate::{Decision, Measurement, Monitor, Proof, Reason, Verdict};
use std::io::{self, BufRead, Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

/// The longest request read (a line or a datagram's payload); longer ones are answered as
/// unreadable.
pub const MAX_REQUEST: usize = 64 * 1024;
/// How often refusals are summarised in the log, at most.
pub const REFUSAL_LOG_PERIOD: Duration = Duration::from_secs(1);
/// Answers to refused datagrams from the peer, at most, per second.
pub const REFUSAL_ANSWERS: u32 = 20;

pub struct Server {
    pub monitor: Monitor,
    log: Option<Box<dyn Write + Send>>,
    /// Requests answered (stdin: the answers' `seq`).
    count: u64,
}

/// The refusals seen since the last summary, by kind.
#[derive(Default)]
struct Refusals {
    peer: u64,
    framing: u64,
    tag: u64,
    replay: u64,
    reordered: u64,
    logged: Option<Instant>,
    /// Answers sent in the current second, and when it began.
    answers: (u32, Option<Instant>),
}

impl Refusals {
    fn count(&mut self, why: &Refused) {
        *match why {
            Refused::Peer(_) => &mut self.peer,
            Refused::Framing => &mut self.framing,
            Refused::Tag { .. } => &mut self.tag,
            Refused::Replay { .. } => &mut self.replay,
            Refused::Reordered { .. } => &mut self.reordered,
        } += 1;
    }

    /// The summary to log now, if one is due.
    fn summary(&mut self, last: &Refused, now: Instant) -> Option<serde_json::Value> {
        if self
            .logged
            .is_some_and(|t| now.duration_since(t) < REFUSAL_LOG_PERIOD)
        {
            return None;
        }
        self.logged = Some(now);
        let v = serde_json::json!({
            "event": "refused",
            "last": last.to_string(),
            "counts": {"peer": self.peer, "framing": self.framing, "tag": self.tag,
                       "replay": self.replay, "reordered": self.reordered},
        });
        *self = Refusals {
            logged: self.logged,
            answers: self.answers,
            ..Refusals::default()
        };
        Some(v)
    }

    /// Whether another answer to a refused datagram may be sent now.
    fn may_answer(&mut self, now: Instant) -> bool {
        let (n, since) = &mut self.answers;
        if since.is_none_or(|t| now.duration_since(t) >= Duration::from_secs(1)) {
            *n = 0;
            *since = Some(now);
        }
        if *n < REFUSAL_ANSWERS {
            *n += 1;
            true
        } else {
            false
        }
    }
}

impl Server {
    pub fn new(monitor: Monitor, log: Option<Box<dyn Write + Send>>) -> Server {
        Server {
            monitor,
            log,
            count: 0,
        }
    }

    fn log(&mut self, entry: &serde_json::Value) -> io::Result<()> {
        match &mut self.log {
            Some(f) => f.write_all(format!("{entry}\n").as_bytes()),
            None => Ok(()),
        }
    }

    /// Answers one request (`line`, or `Err(why)` for one that could not be read), numbered
    /// `seq` in the answer, and logs both: the answer, and whether the log line was written.
    pub fn handle(&mut self, seq: u64, line: Result<&str, &str>) -> (String, io::Result<()>) {
        self.count += 1;
        let parsed = line.map_err(str::to_string).and_then(Request::parse);
        let response = match parsed {
            Ok(Request::Reset(session)) => {
                let done = match session {
                    None => {
                        self.monitor.reset();
                        Ok(())
                    }
                    Some(id) => self.monitor.new_session(id),
                };
                serde_json::to_value(ResetDone {
                    seq,
                    reset: done.is_ok(),
                    session: self.monitor.session(),
                    error: done.err().map(|e| e.to_string()),
                })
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
        let request = match line {
            Ok(l) => serde_json::from_str::<serde_json::Value>(l)
                .unwrap_or_else(|_| serde_json::Value::String(l.to_string())),
            Err(why) => serde_json::Value::String(format!("({why})")),
        };
        let logged = self.log(
            &serde_json::json!({ "event": "decision", "request": request, "response": &response }),
        );
        (response.to_string(), logged)
    }

    /// The answer to a request that cannot be read: what a non-finite measurement gets.
    fn not_understood(&mut self) -> Decision {
        let nan = Measurement::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        self.monitor.check(&nan, 0.0)
    }

    /// Serves lines from `input` until its end, answering each on `output`.
    pub fn stdio(&mut self, mut input: impl BufRead, mut output: impl Write) -> io::Result<()> {
        let mut buf = Vec::new();
        loop {
            buf.clear();
            let (n, whole) = read_line(&mut input, &mut buf)?;
            if n == 0 {
                return Ok(());
            }
            // Invalid UTF-8 is not valid JSON: answered as unreadable, never dropped.
            let line = if whole {
                request_text(&buf)
            } else {
                Err("a request longer than 64 KiB")
            };
            let (out, logged) = self.handle(self.count + 1, line);
            writeln!(output, "{out}")?;
            output.flush()?;
            logged?;
        }
    }

    /// Serves datagrams on `socket` over `link`, for ever (the process ends on a signal, or
    /// when a decision cannot be logged).
    pub fn udp(&mut self, socket: &UdpSocket, link: &mut Link) -> io::Result<()> {
        let mut buf = vec![0u8; MAX_REQUEST + crate::link::OVERHEAD + 1];
        let mut refusals = Refusals::default();
        loop {
            let (n, from) = match socket.recv_from(&mut buf) {
                Ok(x) => x,
                Err(e) => {
                    let _ = self.log(
                        &serde_json::json!({"event": "receive_error", "error": e.to_string()}),
                    );
                    continue;
                }
            };
            match self.datagram(link, from, &buf[..n]) {
                Ok((answer, logged)) => {
                    let _ = socket.send_to(&answer, from);
                    logged?;
                }
                Err(why) => {
                    refusals.count(&why);
                    let now = Instant::now();
                    if let Some(entry) = refusals.summary(&why, now) {
                        let _ = self.log(&entry);
                    }
                    // Only the peer hears of it, and not faster than REFUSAL_ANSWERS a second.
                    if !matches!(why, Refused::Peer(_)) && refusals.may_answer(now) {
                        let _ = socket.send_to(refusal(&why).as_bytes(), from);
                    }
                }
            }
        }
    }
}

impl Server {
    /// Answers one datagram `d` from `from` over `link`: the framed answer to an accepted
    /// request (and whether its log line was written), or why the datagram was refused.
    pub fn datagram(
        &mut self,
        link: &mut Link,
        from: SocketAddr,
        d: &[u8],
    ) -> Result<(Vec<u8>, io::Result<()>), Refused> {
        let (seq, payload) = link.accept(from, d)?;
        let line = if payload.len() > MAX_REQUEST {
            Err("a request longer than 64 KiB")
        } else {
            request_text(payload)
        };
        let (out, logged) = self.handle(seq, line);
        Ok((link.answer(seq, out.as_bytes()), logged))
    }
}

/// A request's text, trimmed, or why it cannot be one (its own message for bytes that are
/// not UTF-8).
fn request_text(bytes: &[u8]) -> Result<&str, &'static str> {
    std::str::from_utf8(bytes)
        .map(str::trim)
        .map_err(|_| "a request that is not UTF-8 text")
}

/// Reads one line into `buf`, keeping at most [`MAX_REQUEST`] + 1 bytes of it: the bytes
/// read and whether the line was whole (the rest of a longer one is discarded in chunks).
fn read_line<R: BufRead>(input: &mut R, buf: &mut Vec<u8>) -> io::Result<(usize, bool)> {
    let n = Read::take(&mut *input, MAX_REQUEST as u64 + 1).read_until(b'\n', buf)?;
    if n <= MAX_REQUEST || buf.last() == Some(&b'\n') {
        return Ok((n, true));
    }
    loop {
        let chunk = input.fill_buf()?;
        if chunk.is_empty() {
            return Ok((n, false));
        }
        match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => {
                input.consume(i + 1);
                return Ok((n, false));
            }
            None => {
                let len = chunk.len();
                input.consume(len);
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
        command: 0,
    };
    serde_json::to_string(&Response::new(why.seq(), d, Some(why.to_string())))
        .expect("answers serialize")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (review): the rest of an overlong line was read whole into memory.
    #[test]
    fn regression_an_overlong_line_is_discarded_in_chunks() {
        let mut text = vec![b'x'; 3 * MAX_REQUEST];
        text.extend_from_slice(b"\nnext\n");
        // A reader with a small buffer: the discard goes chunk by chunk.
        let mut input = io::BufReader::with_capacity(4096, &text[..]);
        let mut buf = Vec::new();
        assert_eq!(
            read_line(&mut input, &mut buf).unwrap(),
            (MAX_REQUEST + 1, false)
        );
        assert!(buf.len() <= MAX_REQUEST + 1);
        buf.clear();
        assert_eq!(read_line(&mut input, &mut buf).unwrap(), (5, true));
        assert_eq!(buf, b"next\n");
    }
}
