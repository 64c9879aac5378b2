//! The authenticated UDP link between the car's controller and the monitor.
//!
//! Every datagram is framed as `magic (4 bytes) | seq (u64, big-endian) | payload | tag`, the
//! tag being HMAC-SHA256 over everything before it under the link key. Requests carry the
//! magic `CLFQ` and the JSON request as payload; the monitor's answers carry `CLFA` (so an
//! answer sent back as a request fails its tag) and echo the request's sequence number.
//!
//! The monitor accepts a datagram only from the configured peer address, with the request
//! magic, a valid tag, and a sequence number above every one accepted before and above the
//! link's floor (so a replayed or reordered datagram is refused). The sequence number is the
//! sender's wall clock (`CLOCK_REALTIME`) in nanoseconds at sending, strictly increasing, and
//! `clfcert-monitor` sets the floor to its own clock when it starts: so a controller that
//! restarts goes on without a handshake, a lost answer is retried under a new number, and
//! datagrams recorded before the monitor (re)started are refused. If the clock steps back,
//! the link refuses until the controller's clock passes the last number accepted (fail-safe:
//! no answer, no command). A refused datagram changes nothing: the monitor's state is
//! untouched, the log counts it, and only the configured peer gets a plain (unframed,
//! untagged) JSON answer with verdict `emergency` and reason `link_rejected`, which a peer
//! that checks tags ignores (see [`crate::serve`] for the rate limits). No datagram stops
//! the monitor.

use crate::keys::{tag, verify};
use std::net::SocketAddr;

pub const REQUEST: &[u8; 4] = b"CLFQ";
pub const ANSWER: &[u8; 4] = b"CLFA";
/// The framing around a payload: magic and sequence number before it, the tag after.
pub const OVERHEAD: usize = 4 + 8 + 32;

/// Frames `payload` with `magic` and `seq` and tags it under `key`.
pub fn seal(key: &[u8], magic: &[u8; 4], seq: u64, payload: &[u8]) -> Vec<u8> {
    let mut d = Vec::with_capacity(payload.len() + OVERHEAD);
    d.extend_from_slice(magic);
    d.extend_from_slice(&seq.to_be_bytes());
    d.extend_from_slice(payload);
    let t = tag(key, &[&d]);
    d.extend_from_slice(&t);
    d
}

/// Why a datagram was refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Refused {
    /// Not from the configured peer.
    Peer(SocketAddr),
    /// Too short, or not a request's magic.
    Framing,
    /// The tag is not the datagram's under the key.
    Tag { seq: u64 },
    /// Sequence number `seq` was accepted already (`seq` = the last).
    Replay { seq: u64 },
    /// Sequence number `seq` is older than the last accepted, or not above the link's
    /// floor: `last`.
    Reordered { seq: u64, last: u64 },
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refused::Peer(a) => write!(f, "from {a}, not the configured peer"),
            Refused::Framing => f.write_str("not a framed request (magic CLFQ, seq, payload, tag)"),
            Refused::Tag { seq } => write!(f, "seq {seq}: the tag is wrong"),
            Refused::Replay { seq } => write!(f, "seq {seq}: replayed (accepted already)"),
            Refused::Reordered { seq, last } => {
                write!(f, "seq {seq}: out of order (the last accepted is {last})")
            }
        }
    }
}

impl Refused {
    /// The sequence number the refused datagram claims, when it could be read.
    pub fn seq(&self) -> u64 {
        match *self {
            Refused::Tag { seq } | Refused::Replay { seq } | Refused::Reordered { seq, .. } => seq,
            Refused::Peer(_) | Refused::Framing => 0,
        }
    }
}

/// Opens a datagram framed with `magic`: its sequence number and payload, when the tag is
/// right.
pub fn open<'a>(key: &[u8], magic: &[u8; 4], d: &'a [u8]) -> Result<(u64, &'a [u8]), Refused> {
    if d.len() < OVERHEAD || &d[..4] != magic {
        return Err(Refused::Framing);
    }
    let seq = u64::from_be_bytes(d[4..12].try_into().expect("8 bytes"));
    let (body, t) = d.split_at(d.len() - 32);
    if !verify(key, &[body], t) {
        return Err(Refused::Tag { seq });
    }
    Ok((seq, &body[12..]))
}

/// The monitor's end of the link.
pub struct Link {
    key: Vec<u8>,
    peer: SocketAddr,
    /// The last sequence number accepted, or the floor.
    last: u64,
    accepted: bool,
}

impl Link {
    /// A link with `peer` under `key`, accepting sequence numbers above `floor`.
    pub fn new(key: Vec<u8>, peer: SocketAddr, floor: u64) -> Link {
        Link {
            key,
            peer,
            last: floor,
            accepted: false,
        }
    }

    /// The floor for a link that starts now: the wall clock in nanoseconds.
    pub fn clock_floor() -> u64 {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
    }

    /// Checks a datagram from `from`; only an accepted one advances the sequence.
    pub fn accept<'a>(
        &mut self,
        from: SocketAddr,
        d: &'a [u8],
    ) -> Result<(u64, &'a [u8]), Refused> {
        if from != self.peer {
            return Err(Refused::Peer(from));
        }
        let (seq, payload) = open(&self.key, REQUEST, d)?;
        let last = self.last;
        if seq == last && self.accepted {
            return Err(Refused::Replay { seq });
        }
        if seq <= last {
            return Err(Refused::Reordered { seq, last });
        }
        self.last = seq;
        self.accepted = true;
        Ok((seq, payload))
    }

    /// Frames the answer to request `seq`.
    pub fn answer(&self, seq: u64, payload: &[u8]) -> Vec<u8> {
        seal(&self.key, ANSWER, seq, payload)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link() -> (Link, SocketAddr, Vec<u8>) {
        let key = vec![7u8; 32];
        let peer: SocketAddr = "127.0.0.1:4000".parse().unwrap();
        (Link::new(key.clone(), peer, 0), peer, key)
    }

    #[test]
    fn only_fresh_tagged_requests_from_the_peer_pass() {
        let (mut l, peer, key) = link();
        let d1 = seal(&key, REQUEST, 1, b"{}");
        assert_eq!(l.accept(peer, &d1), Ok((1, &b"{}"[..])));
        assert_eq!(l.accept(peer, &d1), Err(Refused::Replay { seq: 1 }));
        let d3 = seal(&key, REQUEST, 3, b"x");
        assert!(l.accept(peer, &d3).is_ok());
        let d2 = seal(&key, REQUEST, 2, b"y");
        assert_eq!(
            l.accept(peer, &d2),
            Err(Refused::Reordered { seq: 2, last: 3 })
        );
        let other: SocketAddr = "127.0.0.1:4001".parse().unwrap();
        assert_eq!(
            l.accept(other, &seal(&key, REQUEST, 9, b"z")),
            Err(Refused::Peer(other))
        );
        // A wrong key, a flipped bit, an answer sent back, a short datagram.
        let forged = seal(&[8u8; 32], REQUEST, 9, b"z");
        assert_eq!(l.accept(peer, &forged), Err(Refused::Tag { seq: 9 }));
        let mut flipped = seal(&key, REQUEST, 9, b"z");
        flipped[12] ^= 1;
        assert_eq!(l.accept(peer, &flipped), Err(Refused::Tag { seq: 9 }));
        assert_eq!(l.accept(peer, &l.answer(9, b"z")), Err(Refused::Framing));
        assert_eq!(l.accept(peer, b"shutdown"), Err(Refused::Framing));
        // None of the refusals advanced the sequence.
        assert!(l.accept(peer, &seal(&key, REQUEST, 4, b"w")).is_ok());
    }

    /// Regression (review): after a monitor restart the link accepted recorded datagrams
    /// again; with the floor at the start's clock they are refused, and a controller that
    /// restarts its clock-based numbering goes on.
    #[test]
    fn regression_the_floor_refuses_what_was_recorded_before_the_start() {
        let key = vec![7u8; 32];
        let peer: SocketAddr = "127.0.0.1:4000".parse().unwrap();
        let recorded = seal(&key, REQUEST, 1_000, b"{}");
        let mut l = Link::new(key.clone(), peer, 5_000);
        assert_eq!(
            l.accept(peer, &recorded),
            Err(Refused::Reordered {
                seq: 1_000,
                last: 5_000
            })
        );
        assert_eq!(
            l.accept(peer, &seal(&key, REQUEST, 5_000, b"{}")),
            Err(Refused::Reordered {
                seq: 5_000,
                last: 5_000
            })
        );
        assert!(l.accept(peer, &seal(&key, REQUEST, 5_001, b"{}")).is_ok());
        assert!(Link::clock_floor() > 1_700_000_000_000_000_000);
    }
}
