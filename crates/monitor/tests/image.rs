//! A monitor is built from an image only with exactly the files the image binds, and with a
//! key only from an image that key tagged.
mod common;

use clfcert_monitor::image::{Files, Image, parse_key};
use clfcert_monitor::{Monitor, MonitorError};
use common::{MODEL, PATH, data, repo};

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

fn key() -> Vec<u8> {
    parse_key(&std::fs::read_to_string(data("test.key")).unwrap()).unwrap()
}

fn build(
    img: &Image,
    b: &Bytes,
    config: Option<&[u8]>,
    key: Option<&[u8]>,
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
    assert_eq!(m.level, f.cert.mission.as_ref().unwrap().c_m);
    let t = build(&image("circle.tagged.image.json"), &b, None, Some(&key())).unwrap();
    assert_eq!(t.level, m.level);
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
fn with_a_key_only_a_tag_of_that_key_is_accepted() {
    let b = bytes();
    let k = key();
    // An untagged image, a tag of another key, an edited tagged image: refused.
    assert!(build(&image("circle.image.json"), &b, None, Some(&k)).is_err());
    let other = vec![9u8; 32];
    assert!(build(&image("circle.tagged.image.json"), &b, None, Some(&other)).is_err());
    let mut edited = image("circle.tagged.image.json");
    edited.audit.push('!');
    let e = build(&edited, &b, None, Some(&k)).err().unwrap();
    assert!(e.to_string().contains("tag"), "{e}");
    // Signing again with the key makes it acceptable.
    edited.sign(&k);
    assert!(build(&edited, &b, None, Some(&k)).is_ok());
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
    assert!(parse_key("abcd").is_err());
    assert!(parse_key(&"zz".repeat(32)).is_err());
    assert!(parse_key(&"ab".repeat(32)).is_ok());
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
