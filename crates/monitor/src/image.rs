//! The monitor image: what `clfcert monitor-image` writes after a full audit of a
//! certificate, so that the car can build a monitor without the checker (which needs MPFR).
//!
//! ```json
//! {"format": "clfcert-monitor-image", "format_version": 1, "tool": "clfcert 0.1.0",
//!  "audit": "valid: the claim invariance holds; mission section re-verified",
//!  "certificate_sha256": "…", "model_sha256": "…", "path_sha256": "…", "config_sha256": "…",
//!  "tag": "…"}
//! ```
//!
//! It binds, by the SHA-256 of their bytes, the certificate, the model file, the path file
//! (a mission certificate) and the monitor configuration (absent: the default one) that were
//! audited together. On the car [`Monitor::from_image`] re-hashes the files it is given and
//! refuses any difference, then takes what it guards from the certificate itself
//! ([`Guard::from_audited`]). With a key, the image carries an HMAC-SHA256 `tag` over its
//! other fields (their JSON in this order, without `tag`), and a monitor given the key
//! refuses an image without a valid tag: only a holder of the key (the audit station) can
//! make an image the car accepts.

use crate::{Config, Guard, Monitor, MonitorError};
use clfcert_cert::{Certificate, sha256_hex};
use hmac::{Hmac, KeyInit, Mac};
use serde::{Deserialize, Serialize};
use sha2::Sha256;
use std::path::Path;

pub const IMAGE_FORMAT: &str = "clfcert-monitor-image";
pub const IMAGE_VERSION: u32 = 1;

/// A monitor image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Image {
    pub format: String,
    pub format_version: u32,
    /// `clfcert <version>` that audited and wrote it.
    pub tool: String,
    /// What the audit found (for people).
    pub audit: String,
    pub certificate_sha256: String,
    pub model_sha256: String,
    #[serde(default)]
    pub path_sha256: Option<String>,
    /// None: the monitor's default configuration was audited.
    #[serde(default)]
    pub config_sha256: Option<String>,
    /// HMAC-SHA256 (hex) of [`Image::body`] under the image key.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tag: Option<String>,
}

/// The files an image is checked against on the car, as their bytes.
#[derive(Clone, Copy, Debug)]
pub struct Files<'a> {
    pub certificate: &'a [u8],
    /// The model file, with its name (the readers go by its extension).
    pub model: (&'a Path, &'a [u8]),
    pub path: Option<&'a [u8]>,
    pub config: Option<&'a [u8]>,
}

/// Hex digits of bytes.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The key of an image or a link: a file holding at least 32 bytes as hex digits
/// (whitespace ignored), as `clfcert-monitor keygen` writes it.
pub fn parse_key(text: &str) -> Result<Vec<u8>, String> {
    let digits: String = text.chars().filter(|c| !c.is_ascii_whitespace()).collect();
    let key = from_hex(&digits).ok_or("a key is hex digits only, two per byte")?;
    if key.len() < 32 {
        return Err(format!(
            "a key is at least 32 bytes, this one has {}",
            key.len()
        ));
    }
    Ok(key)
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

impl Image {
    /// The image of an audited certificate and its files (their bytes).
    pub fn new(audit: String, files: &Files) -> Image {
        Image {
            format: IMAGE_FORMAT.into(),
            format_version: IMAGE_VERSION,
            tool: format!("clfcert {}", env!("CARGO_PKG_VERSION")),
            audit,
            certificate_sha256: sha256_hex(files.certificate),
            model_sha256: sha256_hex(files.model.1),
            path_sha256: files.path.map(sha256_hex),
            config_sha256: files.config.map(sha256_hex),
            tag: None,
        }
    }

    /// The text the tag authenticates: the image's JSON without the tag.
    pub fn body(&self) -> String {
        let untagged = Image {
            tag: None,
            ..self.clone()
        };
        serde_json::to_string(&untagged).expect("an image serializes")
    }

    /// Adds the tag under `key`.
    pub fn sign(&mut self, key: &[u8]) {
        self.tag = Some(hex(&tag(key, &[self.body().as_bytes()])));
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("an image serializes") + "\n"
    }

    pub fn parse(text: &str) -> Result<Image, String> {
        let i: Image = serde_json::from_str(text).map_err(|e| e.to_string())?;
        if i.format != IMAGE_FORMAT {
            return Err(format!("{:?} is not a clfcert monitor image", i.format));
        }
        if i.format_version != IMAGE_VERSION {
            return Err(format!(
                "version {} is not supported (this monitor reads version {IMAGE_VERSION})",
                i.format_version
            ));
        }
        Ok(i)
    }

    /// Checks that the image binds exactly these files and, with a key, that its tag is
    /// right; returns the certificate.
    pub fn check(&self, files: &Files, key: Option<&[u8]>) -> Result<Certificate, MonitorError> {
        let bad = |m: String| Err(MonitorError::Image(m));
        if let Some(key) = key {
            let ok = self
                .tag
                .as_deref()
                .and_then(from_hex)
                .is_some_and(|t| verify(key, &[self.body().as_bytes()], &t));
            if !ok {
                return bad("its tag is missing or not made with this key".into());
            }
        }
        let same = |what: &str, want: &Option<String>, got: Option<&[u8]>| match (want, got) {
            (None, None) => Ok(()),
            (Some(w), Some(b)) if *w == sha256_hex(b) => Ok(()),
            (Some(_), Some(_)) => Err(format!("the {what} file is not the one audited")),
            (Some(_), None) => Err(format!("the audited {what} file is not given")),
            (None, Some(_)) => Err(format!("a {what} file is given, but none was audited")),
        };
        same(
            "certificate",
            &Some(self.certificate_sha256.clone()),
            Some(files.certificate),
        )
        .and_then(|_| {
            same(
                "model",
                &Some(self.model_sha256.clone()),
                Some(files.model.1),
            )
        })
        .and_then(|_| same("path", &self.path_sha256, files.path))
        .and_then(|_| same("configuration", &self.config_sha256, files.config))
        .map_err(MonitorError::Image)?;
        let text = std::str::from_utf8(files.certificate)
            .map_err(|_| MonitorError::Input("the certificate is not UTF-8".into()))?;
        let cert = Certificate::parse(text).map_err(|e| MonitorError::Input(e.to_string()))?;
        // The certificate names its model and path by hash too: they must agree.
        if cert.model.sha256 != self.model_sha256 {
            return bad("the certificate is about another model file".into());
        }
        if cert.mission.as_ref().map(|m| &m.path_sha256) != self.path_sha256.as_ref() {
            return bad("the certificate is about another path file".into());
        }
        Ok(cert)
    }
}

impl Monitor {
    /// Builds a monitor from an image and the files it binds (see the module documentation).
    pub fn from_image(
        image: &Image,
        files: &Files,
        key: Option<&[u8]>,
    ) -> Result<Monitor, MonitorError> {
        let cert = image.check(files, key)?;
        let model = clfcert_input::model::parse_model(files.model.0, files.model.1)
            .map_err(|e| MonitorError::Input(e.to_string()))?;
        let config = match files.config {
            None => Config::default(),
            Some(b) => {
                let text = std::str::from_utf8(b)
                    .map_err(|_| MonitorError::Input("the configuration is not UTF-8".into()))?;
                Config::parse(Path::new("config"), text)
                    .map_err(|e| MonitorError::Config(e.to_string()))?
            }
        };
        Monitor::new(model.network, Guard::from_audited(&cert)?, config)
    }

    /// [`Monitor::from_image`] from files: the image, the certificate, the model, the path
    /// (a mission), the configuration and the key file (each optional one may be absent).
    pub fn load_image(
        image: &Path,
        certificate: &Path,
        model: &Path,
        path: Option<&Path>,
        config: Option<&Path>,
        key: Option<&Path>,
    ) -> Result<Monitor, MonitorError> {
        let read = |p: &Path| {
            std::fs::read(p)
                .map_err(|e| MonitorError::Input(format!("{}: cannot read: {e}", p.display())))
        };
        let text = String::from_utf8(read(image)?)
            .map_err(|_| MonitorError::Input(format!("{}: not UTF-8", image.display())))?;
        let img = Image::parse(&text)
            .map_err(|e| MonitorError::Input(format!("{}: {e}", image.display())))?;
        let key = match key {
            None => None,
            Some(k) => {
                let t = String::from_utf8(read(k)?)
                    .map_err(|_| MonitorError::Input(format!("{}: not UTF-8", k.display())))?;
                Some(
                    parse_key(&t)
                        .map_err(|e| MonitorError::Input(format!("{}: {e}", k.display())))?,
                )
            }
        };
        let (c, m) = (read(certificate)?, read(model)?);
        let p = path.map(read).transpose()?;
        let g = config.map(read).transpose()?;
        let files = Files {
            certificate: &c,
            model: (model, &m),
            path: p.as_deref(),
            config: g.as_deref(),
        };
        Monitor::from_image(&img, &files, key.as_deref())
    }
}
