//! A monitor is built from an image only with exactly the files the image binds, and with a
//! public key only from an image signed by its pair.
mod common;

use clfcert_monitor::image::{Files, Image};
use clfcert_monitor::keys::{signing_key, verifying_key};
use clfcert_monitor::{Monitor, MonitorError};
use common::{MODEL, PATH, data, repo};
use ed25519_dalek::{SigningKey, VerifyingKey};

fn read(p: std::path::PathBuf) -> Vec<u8> {
    std::fs::read(p).unwrap()
}

struct Bytes {
    cert: Vec<u8>,
    model: Vec<u8>,
    path: Vec<u8>,
}

fn bytes() -> Bytes {
    Bytes {
        cert: read(data("circle.cert.json")),
        model: read(repo(MODEL)),
        path: read(repo(PATH)),
    }
}

fn image(name: &str) -> Image {
    Image::parse(&std::fs::read_to_string(data(name)).unwrap()).unwrap()
}

fn secret() -> SigningKey {
    signing_key(&std::fs::read_to_string(data("test.image.key")).unwrap()).unwrap()
}

fn public() -> VerifyingKey {
    verifying_key(&std::fs::read_to_string(data("test.image.pub")).unwrap()).unwrap()
}

fn build(
    img: &Image,
    b: &Bytes,
    config: Option<&[u8]>,
    key: Option<&VerifyingKey>,
) -> Result<Monitor, MonitorError> {
    let model = repo(MODEL);
    let files = Files {
        certificate: &b.cert,
        model: (&model, &b.model),
        path: Some(&b.path),
        config,
    };
    Monitor::from_image(img, &files, key)
}

#[test]
fn the_image_builds_the_monitor_of_its_certificate() {
    let b = bytes();
    let m = build(&image("circle.image.json"), &b, None, None).unwrap();
    let f = common::fx();
    assert_eq!(m.level(), f.cert.mission.as_ref().unwrap().c_m);
    let t = build(
        &image("circle.signed.image.json"),
        &b,
        None,
        Some(&public()),
    )
    .unwrap();
    assert_eq!(t.level(), m.level());
    assert_eq!(secret().verifying_key(), public());
}

#[test]
fn any_other_file_is_refused() {
    let img = image("circle.image.json");
    let edit = |v: &mut Vec<u8>| {
        let i = v.iter().position(|&c| c == b'5').unwrap();
        v[i] = b'6';
    };
    for which in ["certificate", "model", "path"] {
        let mut b = bytes();
        match which {
            "certificate" => edit(&mut b.cert),
            "model" => edit(&mut b.model),
            _ => b.path.extend_from_slice(b"\n# edited\n"),
        }
        let e = build(&img, &b, None, None).err().expect("refused");
        assert!(
            matches!(&e, MonitorError::Image(s) if s.contains(which)),
            "{which}: {e}"
        );
    }
    // A configuration that was not audited (the image says: the default one).
    let e = build(&img, &bytes(), Some(b"dt_max = 0.02\n"), None)
        .err()
        .unwrap();
    assert!(e.to_string().contains("configuration"), "{e}");
    // No path file for a mission image.
    let b = bytes();
    let model = repo(MODEL);
    let files = Files {
        certificate: &b.cert,
        model: (&model, &b.model),
        path: None,
        config: None,
    };
    assert!(Monitor::from_image(&img, &files, None).is_err());
}

#[test]
fn with_a_public_key_only_a_signature_of_its_pair_is_accepted() {
    let b = bytes();
    let k = public();
    // An unsigned image, a signature of another pair, an edited signed image: refused.
    assert!(build(&image("circle.image.json"), &b, None, Some(&k)).is_err());
    let other = SigningKey::from_bytes(&[9u8; 32]).verifying_key();
    assert!(build(&image("circle.signed.image.json"), &b, None, Some(&other)).is_err());
    let mut edited = image("circle.signed.image.json");
    edited.audit.push('!');
    let e = build(&edited, &b, None, Some(&k)).err().unwrap();
    assert!(e.to_string().contains("signature"), "{e}");
    // Signing again with the secret key makes it acceptable.
    edited.sign(&secret());
    assert!(build(&edited, &b, None, Some(&k)).is_ok());
}

/// Regression (review): one key file served as the link key and the image key, so the
/// controller (which holds the link key) could tag an image with a raised level that the car
/// accepted. Images are now signed with Ed25519: whatever the controller derives from the
/// link key, an image it signs is refused by the car's public key.
#[test]
fn regression_the_link_key_cannot_make_an_image_the_car_accepts() {
    let link = std::fs::read_to_string(data("test.key")).unwrap();
    let link = clfcert_monitor::keys::link_key(&link).unwrap();
    let forger = SigningKey::from_bytes(&link[..32].try_into().unwrap());
    // The certificate with the level raised tenfold, and an image of it signed by the forger.
    let mut cert: serde_json::Value =
        serde_json::from_slice(&read(data("circle.cert.json"))).unwrap();
    let c_m = cert["mission"]["c_m"].as_f64().unwrap();
    cert["mission"]["c_m"] = serde_json::json!(10.0 * c_m);
    let b = Bytes {
        cert: cert.to_string().into_bytes(),
        ..bytes()
    };
    let model = repo(MODEL);
    let files = Files {
        certificate: &b.cert,
        model: (&model, &b.model),
        path: Some(&b.path),
        config: None,
    };
    let mut forged = Image::new("forged".into(), &files, common::fx().network.digest());
    forged.sign(&forger);
    let e = Monitor::from_image(&forged, &files, Some(&public()))
        .err()
        .unwrap();
    assert!(e.to_string().contains("signature"), "{e}");
}

/// Regression (review): the image bound the model file's bytes only; a file that another
/// parser reads as another network was not caught. The image binds the parsed network too.
#[test]
fn regression_the_image_binds_the_network_as_parsed() {
    let b = bytes();
    let mut img = image("circle.signed.image.json");
    img.network_sha256 = "0".repeat(64);
    img.sign(&secret());
    let e = build(&img, &b, None, Some(&public())).err().unwrap();
    assert!(e.to_string().contains("another network"), "{e}");
}

#[test]
fn bad_images_and_keys_are_errors_not_panics() {
    assert!(Image::parse("{}").is_err());
    assert!(Image::parse("not json").is_err());
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(data("circle.image.json")).unwrap()).unwrap();
    v["format_version"] = serde_json::json!(99);
    assert!(
        Image::parse(&v.to_string())
            .unwrap_err()
            .contains("version 99")
    );
    assert!(verifying_key("abcd").is_err());
    assert!(signing_key(&"zz".repeat(32)).is_err());
    let missing = Monitor::load_image(
        &data("nonexistent.json"),
        &data("circle.cert.json"),
        &repo(MODEL),
        None,
        None,
        None,
    );
    assert!(matches!(missing, Err(MonitorError::Input(s)) if s.contains("nonexistent")));
}
