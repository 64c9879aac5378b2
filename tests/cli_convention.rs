//! One CLI convention over every subcommand (docs/cli.md), checked from a table: the shared
//! flags are in every help text, which carries no clap attribute names; with `--json` an
//! error is a JSON object on stdout with the exit status, besides the message on stderr;
//! successful runs with `--json` print one JSON object; `-q` leaves stderr empty; `-` reads
//! standard input where a file is read.
mod common;

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Output, Stdio};

const M6: &str = "certificates/paper_car_2x6.json";
const CAR: &str = "certificates/paper_car.toml";
const CERT: &str = "certificates/paper_car_2x6.cert.json";
const NOPE: &str = "no/such/file.json";

/// Every subcommand, and a command line of it that fails on a missing input (or a bad value)
/// with the exit status given.
fn table() -> Vec<(&'static str, Vec<&'static str>, i32)> {
    vec![
        ("certify", vec!["certify", NOPE, "--vehicle", CAR], 65),
        (
            "audit",
            vec!["audit", NOPE, "--model", M6, "--vehicle", CAR],
            65,
        ),
        ("analyze", vec!["analyze", NOPE, "--vehicle", CAR], 65),
        (
            "mission",
            vec![
                "mission",
                "paths/circle.toml",
                "--model",
                NOPE,
                "--vehicle",
                CAR,
            ],
            65,
        ),
        (
            "simulate",
            vec![
                "simulate",
                "--path",
                "paths/circle.toml",
                "--model",
                NOPE,
                "--vehicle",
                CAR,
            ],
            65,
        ),
        (
            "monitor",
            vec![
                "monitor",
                "--certificate",
                NOPE,
                "--model",
                M6,
                "--vehicle",
                CAR,
            ],
            65,
        ),
        (
            "monitor-image",
            vec![
                "monitor-image",
                NOPE,
                "--model",
                M6,
                "--vehicle",
                CAR,
                "-o",
                "x.json",
            ],
            65,
        ),
        ("train", vec!["train", "--vehicle", NOPE, "--out", "x"], 65),
        ("gate", vec!["gate", "no/such/dir"], 65),
        (
            "report",
            vec![
                "report",
                NOPE,
                "--model",
                M6,
                "--vehicle",
                CAR,
                "-o",
                "x.html",
            ],
            65,
        ),
        ("merge", vec!["merge", NOPE, "-o", "x.json"], 65),
        ("completions", vec!["completions", "no-such-shell"], 64),
        ("man", vec!["man", "--dir", "README.md/man"], 73),
    ]
}

fn run(args: &[&str], stdin: Option<&[u8]>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_clfcert"));
    c.args(args)
        .current_dir(common::root())
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = c.spawn().unwrap();
    if let Some(bytes) = stdin {
        child.stdin.take().unwrap().write_all(bytes).unwrap();
    }
    child.wait_with_output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn every_subcommand_documents_the_shared_flags() {
    let top = text(&run(&["--help"], None).stdout);
    let listed: Vec<&str> = table().iter().map(|t| t.0).collect();
    for (name, _, _) in table() {
        let o = run(&[name, "--help"], None);
        assert_eq!(o.status.code(), Some(0), "{name} --help");
        let h = text(&o.stdout);
        for flag in ["--json", "-q, --quiet", "--threads <N>", "Worker threads"] {
            assert!(h.contains(flag), "{name} --help lacks {flag}:\n{h}");
        }
        for internal in [
            "allow_hyphen",
            "Option<",
            "PathBuf",
            "#[",
            "value_enum",
            "ClapArgs",
        ] {
            assert!(
                !h.contains(internal),
                "{name} --help shows {internal:?}:\n{h}"
            );
        }
        assert!(top.contains(name), "clfcert --help does not list {name}");
    }
    // Every subcommand clap knows is in the table.
    let subs: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|s| s != "help")
        .collect();
    assert_eq!(subs, listed);
}

#[test]
fn with_json_every_error_is_a_json_object_on_stdout() {
    for (name, args, code) in table() {
        let mut a = args.clone();
        a.push("--json");
        let o = run(&a, None);
        assert_eq!(o.status.code(), Some(code), "{name}: {}", text(&o.stderr));
        let v: Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{name}: stdout is not JSON ({e}): {}", text(&o.stdout)));
        assert_eq!(v["exit"], code, "{name}: {v}");
        let msg = v["error"]["message"].as_str().unwrap_or("");
        assert!(
            !msg.is_empty() && v["error"]["kind"].is_string(),
            "{name}: {v}"
        );
        assert!(
            text(&o.stderr).contains("error"),
            "{name}: no message on stderr"
        );
        // Without --json, stdout stays empty.
        let o = run(&args, None);
        assert_eq!(o.status.code(), Some(code));
        assert!(o.stdout.is_empty(), "{name}: {}", text(&o.stdout));
    }
}

#[test]
fn successful_runs_print_one_json_object_and_quiet_runs_nothing_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let html = dir.path().join("r.html");
    let man = dir.path().join("man");
    let cases: Vec<Vec<&str>> = vec![
        vec!["certify", M6, "--vehicle", CAR],
        vec!["audit", CERT, "--model", M6, "--vehicle", CAR],
        vec![
            "analyze",
            M6,
            "--vehicle",
            CAR,
            "--no-direct",
            "--no-disturbance",
        ],
        vec![
            "mission",
            "paths/circle.toml",
            "--model",
            M6,
            "--vehicle",
            CAR,
        ],
        vec![
            "simulate",
            "--path",
            "paths/circle.toml",
            "--model",
            M6,
            "--vehicle",
            CAR,
            "--runs",
            "2",
            "--dt",
            "0.01",
            "--controllers",
            "dlc",
        ],
        vec![
            "report",
            CERT,
            "--model",
            M6,
            "--vehicle",
            CAR,
            "-o",
            html.to_str().unwrap(),
        ],
        vec!["completions", "bash"],
        vec!["man", "--dir", man.to_str().unwrap()],
    ];
    for args in cases {
        let mut a = args.clone();
        a.extend(["--json", "-q"]);
        let o = run(&a, None);
        assert!(
            matches!(o.status.code(), Some(0 | 1)),
            "{args:?}: {}",
            text(&o.stderr)
        );
        let v: Result<Value, _> = serde_json::from_slice(&o.stdout);
        assert!(
            v.is_ok_and(|v| v.is_object()),
            "{args:?}: {}",
            text(&o.stdout)
        );
        assert!(
            o.stderr.is_empty(),
            "{args:?} -q wrote on stderr: {}",
            text(&o.stderr)
        );
    }
}

#[test]
fn a_dash_reads_standard_input_where_a_file_is_read() {
    let read = |p: &str| std::fs::read(common::path(p)).unwrap();
    let o = run(
        &["certify", "-", "--vehicle", CAR, "--json"],
        Some(&read(M6)),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(
        &["certify", M6, "--vehicle", "-", "--json"],
        Some(&read(CAR)),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(
        &["audit", "-", "--model", M6, "--vehicle", CAR],
        Some(&read(CERT)),
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for p in ["paths/circle.toml", "paths/track_oval.csv"] {
        let o = run(
            &[
                "mission",
                "-",
                "--model",
                M6,
                "--vehicle",
                CAR,
                "--no-monitor",
            ],
            Some(&read(p)),
        );
        assert_eq!(o.status.code(), Some(0), "{p}: {}", text(&o.stderr));
    }
    // Standard input is read once.
    let o = run(&["certify", "-", "--vehicle", "-"], Some(&read(M6)));
    assert_eq!(o.status.code(), Some(65));
    assert!(text(&o.stderr).contains("standard input is read once"));
}
