//! The keys of the monitor, as hex files: the link key (a shared secret for the HMAC of the
//! UDP link, held by the car's controller and the monitor) and the image keys (an Ed25519
//! pair: the audit station signs monitor images with the secret one, the car verifies them
//! with the public one). The two are separate on purpose: the controller holds the link key,
//! and a link key must not let it make an image the car accepts.

use ed25519_dalek::{SigningKey, VerifyingKey};
use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

/// Hex digits of bytes.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Bytes from hex digits (two per byte); `None` for anything else.
pub fn from_hex(t: &str) -> Option<Vec<u8>> {
    if t.len() % 2 != 0 {
        return None;
    }
    (0..t.len() / 2)
        .map(|i| u8::from_str_radix(t.get(2 * i..2 * i + 2)?, 16).ok())
        .collect()
}

fn digits(text: &str) -> Result<Vec<u8>, String> {
    let d: String = text.chars().filter(|c| !c.is_ascii_whitespace()).collect();
    from_hex(&d).ok_or_else(|| "a key is hex digits only, two per byte".into())
}

/// A link key: at least 32 bytes as hex digits (whitespace ignored), as
/// `clfcert-monitor keygen` writes it.
pub fn link_key(text: &str) -> Result<Vec<u8>, String> {
    let key = digits(text)?;
    if key.len() < 32 {
        return Err(format!(
            "a link key is at least 32 bytes, this one has {}",
            key.len()
        ));
    }
    Ok(key)
}

fn exactly_32(text: &str, what: &str) -> Result<[u8; 32], String> {
    let key = digits(text)?;
    <[u8; 32]>::try_from(key.as_slice())
        .map_err(|_| format!("{what} is 32 bytes, this one has {}", key.len()))
}

/// The image signing key (secret): its 32-byte Ed25519 seed as hex.
pub fn signing_key(text: &str) -> Result<SigningKey, String> {
    Ok(SigningKey::from_bytes(&exactly_32(
        text,
        "an image signing key",
    )?))
}

/// The image verifying key (public): 32 bytes as hex.
pub fn verifying_key(text: &str) -> Result<VerifyingKey, String> {
    VerifyingKey::from_bytes(&exactly_32(text, "an image public key")?)
        .map_err(|_| "not an Ed25519 public key".into())
}

/// HMAC-SHA256 of `parts` (concatenated) under `key`.
pub fn tag(key: &[u8], parts: &[&[u8]]) -> [u8; 32] {
    let mut mac = <Hmac<Sha256> as KeyInit>::new_from_slice(key).expect("any key length");
    for p in parts {
        mac.update(p);
    }
    mac.finalize().into_bytes().into()
}

/// Whether `t` is the HMAC-SHA256 of `parts` under `key` (in constant time).
pub fn verify(key: &[u8], parts: &[&[u8]], t: &[u8]) -> bool {
    let mut mac = <Hmac<Sha256> as KeyInit>::new_from_slice(key).expect("any key length");
    for p in parts {
        mac.update(p);
    }
    mac.verify_slice(t).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_parse_and_name_what_is_wrong() {
        assert!(link_key("abcd").unwrap_err().contains("at least 32"));
        assert!(link_key(&"zz".repeat(32)).unwrap_err().contains("hex"));
        assert!(link_key(&"ab".repeat(32)).is_ok());
        let sk = signing_key(&"07".repeat(32)).unwrap();
        let pk = verifying_key(&hex(sk.verifying_key().as_bytes())).unwrap();
        assert_eq!(pk, sk.verifying_key());
        assert!(
            signing_key(&"07".repeat(33))
                .unwrap_err()
                .contains("32 bytes")
        );
    }
}
