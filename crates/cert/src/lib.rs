//! The wire format of clfcert: the certificate and the plain values it is made of.
//!
//! This crate holds data, not behaviour. The prover (`clfcert`) builds these values, the
//! independent checker (`clfcert-check`) reads them; neither's code is here, so the checker
//! can depend on the format without depending on the prover. What is here besides the types:
//! their JSON text (one canonical writer, one reader with located errors), the SHA-256 that
//! binds a certificate to its inputs, and the invariants of the parameters. The format is
//! specified in `docs/certificate.md`.

pub mod certificate;
pub mod condition;
pub mod geometry;
pub mod params;
mod read;
pub mod verdict;

pub use certificate::*;
pub use condition::{Claim, ConditionKind};
pub use geometry::{Box2, Pose, Shape};
pub use params::{Disturbance, Footprint, ParamError, Params, Range};
pub use verdict::{Verdict, exit};

use sha2::{Digest, Sha256};

/// Lowercase hex SHA-256 of `bytes`: how a certificate names the files it is about.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
