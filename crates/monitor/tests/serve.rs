//! The monitor as a UDP process in the face of junk: a flood of unauthenticated datagrams
//! neither stops it (even when the log fails) nor fills its log.
mod common;

use clfcert_monitor::link::{ANSWER, Link, REQUEST, open, seal};
use clfcert_monitor::serve::Server;
use std::io::{self, Write};
use std::net::UdpSocket;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A log with room for `0` bytes, then full; counting the lines written.
#[derive(Clone)]
struct SmallLog(Arc<Mutex<(usize, usize)>>);

impl Write for SmallLog {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        let mut g = self.0.lock().unwrap();
        if b.len() > g.0 {
            return Err(io::Error::other("no space left (simulated)"));
        }
        g.0 -= b.len();
        g.1 += 1;
        Ok(b.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Regression (review): every refused datagram was a log line and a failed write of one
/// ended the server: 102 one-byte datagrams from anyone stopped the monitor once the log was
/// full. Refusals are now summarised, their log errors ignored, and the peer is still served.
#[test]
fn regression_a_flood_with_a_full_log_neither_stops_the_monitor_nor_fills_the_log() {
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let addr = sock.local_addr().unwrap();
    let peer = UdpSocket::bind("127.0.0.1:0").unwrap();
    peer.set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let key = vec![7u8; 32];
    let log = SmallLog(Arc::new(Mutex::new((2_000, 0))));
    let (l2, k2, p2) = (log.clone(), key.clone(), peer.local_addr().unwrap());
    std::thread::spawn(move || {
        let mut s = Server::new(common::from_image(), Some(Box::new(l2)));
        let _ = s.udp(&sock, &mut Link::new(k2, p2, 0));
    });
    let attacker = UdpSocket::bind("127.0.0.1:0").unwrap();
    for _ in 0..20_000 {
        let _ = attacker.send_to(b"x", addr);
    }
    // The peer is answered after the flood (the log's room is gone by now, or nearly).
    let req = br#"{"d":0.0,"theta":0.0,"speed":0.5,"kappa":0.25,"t":1.0,"u":0.07}"#;
    let mut answered = false;
    for seq in 1..50 {
        peer.send_to(&seal(&key, REQUEST, seq, req), addr).unwrap();
        let mut buf = vec![0u8; 70_000];
        if let Ok((n, _)) = peer.recv_from(&mut buf)
            && open(&key, ANSWER, &buf[..n]).is_ok()
        {
            answered = true;
            break;
        }
    }
    assert!(answered, "the peer is served after the flood");
    let lines = log.0.lock().unwrap().1;
    assert!(lines < 20, "{lines} log lines for 20,000 refusals");
}
