//! The monitor image: what `clfcert monitor-image` writes after a full audit of a
//! certificate, so that the car can build a monitor without the checker (which needs MPFR).
//!
//! ```json
//! {"format": "clfcert-monitor-image", "format_version": 2, "tool": "clfcert 0.1.0",
//!  "audit": "valid: the claim invariance holds; mission section re-verified",
//!  "certificate_sha256": "…", "model_sha256": "…", "network_sha256": "…",
//!  "path_sha256": "…", "config_sha256": "…", "signature": "…"}
//! ```
//!
//! It binds, by the SHA-256 of their bytes, the certificate, the model file, the path file
//! (a mission certificate) and the monitor configuration (absent: the default one) that were
//! audited together, and by [`Network::digest`] the network the audit station parsed from
//! the model file (so that a file two parsers could read differently is refused). On the car
//! [`Monitor::from_image`] re-hashes the files it is given and refuses any difference, then
//! takes what it guards from the certificate itself ([`Guard::from_audited`]).
//!
//! With the station's Ed25519 signing key the image carries a `signature` over
//! `"clfcert monitor image v2\n"` followed by its other fields (their JSON in this order,
//! without `signature`); a monitor given the public key refuses an image without a valid
//! signature. The car holds only the public key: nothing on the car, and no holder of the
//! link key, can make an image it accepts.
//!
//! [`Network::digest`]: clfcert_input::network::Network::digest

use crate::keys::{from_hex, hex};
use crate::{Config, Guard, Monitor, MonitorError};
use clfcert_cert::{Certificate, sha256_hex};
use ed25519_dalek::{Signature, Signer, SigningKey, VerifyingKey};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const IMAGE_FORMAT: &str = "clfcert-monitor-image";
pub const IMAGE_VERSION: u32 = 2;
/// What the signature covers before the body: no other message of the project starts so.
const DOMAIN: &[u8] = b"clfcert monitor image v2\n";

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
    /// The network parsed from the model file ([`Network::digest`]).
    ///
    /// [`Network::digest`]: clfcert_input::network::Network::digest
    pub network_sha256: String,
    #[serde(default)]
    pub path_sha256: Option<String>,
    /// None: the monitor's default configuration was audited.
    #[serde(default)]
    pub config_sha256: Option<String>,
    /// Ed25519 signature (hex) of the domain tag `DOMAIN` (`"clfcert monitor image v2\n"`) + [`Image::body`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signature: Option<String>,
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

impl Image {
    /// The image of an audited certificate and its files (their bytes), with the digest of
    /// the network the station parsed.
    pub fn new(audit: String, files: &Files, network_sha256: String) -> Image {
        Image {
            format: IMAGE_FORMAT.into(),
            format_version: IMAGE_VERSION,
            tool: format!("clfcert {}", env!("CARGO_PKG_VERSION")),
            audit,
            certificate_sha256: sha256_hex(files.certificate),
            model_sha256: sha256_hex(files.model.1),
            network_sha256,
            path_sha256: files.path.map(sha256_hex),
            config_sha256: files.config.map(sha256_hex),
            signature: None,
        }
    }

    /// The text the signature covers (after `DOMAIN`): the image's JSON without it.
    pub fn body(&self) -> String {
        let unsigned = Image {
            signature: None,
            ..self.clone()
        };
        serde_json::to_string(&unsigned).expect("an image serializes")
    }

    fn message(&self) -> Vec<u8> {
        [DOMAIN, self.body().as_bytes()].concat()
    }

    /// Signs the image with the station's key.
    pub fn sign(&mut self, key: &SigningKey) {
        self.signature = Some(hex(&key.sign(&self.message()).to_bytes()));
    }

    /// Whether the image carries a valid signature under `key` (strict Ed25519).
    pub fn verify(&self, key: &VerifyingKey) -> bool {
        let sig = self
            .signature
            .as_deref()
            .and_then(from_hex)
            .and_then(|b| <[u8; 64]>::try_from(b.as_slice()).ok());
        sig.is_some_and(|s| {
            key.verify_strict(&self.message(), &Signature::from_bytes(&s))
                .is_ok()
        })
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

    /// Checks that the image binds exactly these files and, with a public key, that its
    /// signature is right; returns the certificate.
    pub fn check(
        &self,
        files: &Files,
        key: Option<&VerifyingKey>,
    ) -> Result<Certificate, MonitorError> {
        let bad = |m: String| Err(MonitorError::Image(m));
        if key.is_some_and(|k| !self.verify(k)) {
            return bad("its signature is missing or not made with this key's pair".into());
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
        key: Option<&VerifyingKey>,
    ) -> Result<Monitor, MonitorError> {
        let cert = image.check(files, key)?;
        let model = clfcert_input::model::parse_model(files.model.0, files.model.1)
            .map_err(|e| MonitorError::Input(e.to_string()))?;
        if model.network.digest() != image.network_sha256 {
            return Err(MonitorError::Image(
                "the model file parses to another network than the one audited".into(),
            ));
        }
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
    /// (a mission), the configuration and the image's public key file (each optional one may
    /// be absent).
    pub fn load_image(
        image: &Path,
        certificate: &Path,
        model: &Path,
        path: Option<&Path>,
        config: Option<&Path>,
        key: Option<&Path>,
    ) -> Result<Monitor, MonitorError> {
        Monitor::load_image_with_path(image, certificate, model, path, config, key).map(|(m, _)| m)
    }

    /// [`Monitor::load_image`], and the path parsed from the same bytes the image's hash
    /// was checked on (a second read could find another file: a review, 2026-12-25).
    pub fn load_image_with_path(
        image: &Path,
        certificate: &Path,
        model: &Path,
        path: Option<&Path>,
        config: Option<&Path>,
        key: Option<&Path>,
    ) -> Result<(Monitor, Option<clfcert_input::path::Path>), MonitorError> {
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
                    crate::keys::verifying_key(&t)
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
        let monitor = Monitor::from_image(&img, &files, key.as_ref())?;
        let parsed = match (path, &p) {
            (Some(file), Some(bytes)) => {
                let text = std::str::from_utf8(bytes)
                    .map_err(|_| MonitorError::Input(format!("{}: not UTF-8", file.display())))?;
                let loaded = clfcert_input::path::files::parse(file, text)
                    .map_err(|e| MonitorError::Input(e.to_string()))?;
                Some(loaded.path)
            }
            _ => None,
        };
        Ok((monitor, parsed))
    }
}
