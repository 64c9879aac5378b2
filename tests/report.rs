//! The reviewer's report (`clfcert report`, `certify --report`, `mission --report`): what its
//! banner says for a certified, a refuted, an edited and a mission certificate, that it is
//! self-contained and small, and — in headless Chromium (required, never skipped) — that its
//! banner, tables and figures render, visible, with no console error and no load from
//! outside the file.
//!
//! `CLFCERT_SCREENSHOTS=DIR cargo test --release --test report` also writes the screenshots
//! (docs/report-*.png come from it).
mod common;

use common::{clfcert, root};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const MODEL: &str = "certificates/trained_2x6.json";
const VEHICLE: &str = "certificates/trained_2x6.toml";
const TRACK: &str = "tests/data/track_400m.csv";

fn out_dir() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| tempfile::tempdir().unwrap()).path()
}

fn run(args: &[&str]) -> (i32, String) {
    let o = clfcert(args);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code().unwrap_or(-1), text)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The report of the shipped certified model.
fn certified() -> &'static PathBuf {
    static R: OnceLock<PathBuf> = OnceLock::new();
    R.get_or_init(|| {
        let out = out_dir().join("certified.html");
        let (code, text) = run(&[
            "report",
            "certificates/trained_2x6.cert.json",
            "--model",
            MODEL,
            "--vehicle",
            VEHICLE,
            "-o",
            s(&out),
        ]);
        assert_eq!(code, 0, "{text}");
        assert!(text.contains("CERTIFIED: closed_loop"), "{text}");
        out
    })
}

/// The report of a refuted model, written by `certify --report`.
fn refuted() -> &'static PathBuf {
    static R: OnceLock<PathBuf> = OnceLock::new();
    R.get_or_init(|| {
        let (cert, out) = (
            out_dir().join("refuted.cert.json"),
            out_dir().join("refuted.html"),
        );
        let (code, text) = run(&[
            "certify",
            "tests/data/refuted_2x6.json",
            "--vehicle",
            VEHICLE,
            "--certificate",
            s(&cert),
            "--report",
            s(&out),
        ]);
        assert_eq!(code, 1, "{text}");
        assert!(
            text.contains("report: ") && text.contains("REFUTED"),
            "{text}"
        );
        out
    })
}

/// The report of a certified mission on a 400 m track, written by `mission --report`.
fn mission() -> &'static PathBuf {
    static R: OnceLock<PathBuf> = OnceLock::new();
    R.get_or_init(|| {
        let (cert, out) = (
            out_dir().join("track.mission.json"),
            out_dir().join("track.html"),
        );
        let (code, text) = run(&[
            "mission",
            TRACK,
            "--model",
            MODEL,
            "--vehicle",
            VEHICLE,
            "--certificate",
            s(&cert),
            "--report",
            s(&out),
        ]);
        assert_eq!(code, 0, "{text}");
        assert!(text.contains("CERTIFIED: mission"), "{text}");
        out
    })
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}

/// The banner's tone class and title.
fn banner(html: &str) -> (String, String) {
    let at = html
        .find("<header id=\"banner\" class=\"banner ")
        .expect("a banner");
    let rest = &html[at + 34..];
    let tone = rest[..rest.find('"').unwrap()].to_string();
    let h = &rest[rest.find("<h1>").unwrap() + 4..];
    (tone, h[..h.find("</h1>").unwrap()].to_string())
}

/// No reference out of the file: links only to its own anchors, no `src`, no `url()` but
/// `url(#…)`, no `@import`, no scheme but the SVG namespace.
fn assert_self_contained(html: &str) {
    let body = html.replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
    for bad in [
        "http:", "https:", "file:", "src=", "@import", "<script", "<link", "<img", "<iframe",
    ] {
        assert!(!body.contains(bad), "the report holds {bad:?}");
    }
    for (i, _) in body.match_indices("href=\"") {
        assert_eq!(&body[i + 6..i + 7], "#", "{}", &body[i..i + 60]);
    }
    for (i, _) in body.match_indices("url(") {
        assert_eq!(&body[i + 4..i + 5], "#", "{}", &body[i..i + 30]);
    }
    // Every internal link has its target.
    for (i, _) in body.match_indices("href=\"#") {
        let id = &body[i + 7..];
        let id = &id[..id.find('"').unwrap()];
        assert!(
            body.contains(&format!("id=\"{id}\"")),
            "no target for #{id}"
        );
    }
}

#[test]
fn a_certified_model_gets_a_certified_report_with_every_condition_and_figure() {
    let html = read(certified());
    assert_eq!(
        banner(&html),
        ("ok".into(), "CERTIFIED: closed_loop".into())
    );
    for name in [
        "decrease",
        "positivity",
        "roa",
        "controller_bound",
        "controller_decrease",
        "beta_star",
        "u_req.tan",
        "curvature.direct.A",
        "roa.d.max",
        "convergence_time_s",
        "steady.d.max",
    ] {
        assert!(html.contains(&format!("<code>{name}</code>")), "{name}");
    }
    let sha = clfcert_cert::sha256_hex(&std::fs::read(root().join(MODEL)).unwrap());
    assert!(html.contains(&sha));
    assert!(html.contains("clfcert audit certificates/trained_2x6.cert.json --model certificates/trained_2x6.json --vehicle certificates/trained_2x6.toml --with-z3"));
    assert_eq!(html.matches("class=\"fig\"").count(), 1);
    assert!(html.contains("id=\"math-level-sets\""));
    assert_self_contained(&html);
}

#[test]
fn a_refuted_model_gets_a_refuted_report_naming_the_counterexample() {
    let html = read(refuted());
    let (tone, title) = banner(&html);
    assert_eq!(tone, "bad");
    assert!(title.starts_with("REFUTED: decrease"), "{title}");
    assert!(html.contains("decrease fails at (d_e, θ_e) = ("), "{html}");
    assert!(html.contains("counterexample re-verified"));
    assert!(html.contains("class=\"m-cex\""));
    assert_self_contained(&html);
}

#[test]
fn an_edited_certificate_gets_an_invalid_report_with_the_reasons() {
    // The decrease condition's margin made twice as good by the editor: the checker catches
    // it, and the report says INVALID (exit 1, as audit).
    let text = read(&root().join("certificates/trained_2x6.cert.json"));
    let cert: serde_json::Value = serde_json::from_str(&text).unwrap();
    let m = cert["conditions"][0]["margin"][1].as_f64().unwrap();
    assert_eq!(cert["conditions"][0]["name"], "decrease");
    let edited = text.replacen(&format!("{m}"), &format!("{}", m * 2.0), 1);
    assert_ne!(edited, text);
    let (cf, out) = (
        out_dir().join("edited.cert.json"),
        out_dir().join("edited.html"),
    );
    std::fs::write(&cf, edited).unwrap();
    let (code, text) = run(&[
        "report",
        s(&cf),
        "--model",
        MODEL,
        "--vehicle",
        VEHICLE,
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 1, "{text}");
    let html = read(&out);
    let (tone, title) = banner(&html);
    assert_eq!(tone, "bad");
    assert!(title.starts_with("INVALID"), "{title}");
    assert!(html.contains("decrease"), "the reason names the condition");
    assert!(html.contains("Claimed by the certificate; the audit did not verify it"));
    // The same for a certificate of another model.
    let (code, _) = run(&[
        "report",
        "certificates/trained_2x6.cert.json",
        "--model",
        "certificates/trained_2x16x16.json",
        "--vehicle",
        VEHICLE,
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 1);
    assert!(read(&out).contains("SHA-256"), "the model binding is named");
}

#[test]
fn a_mission_on_a_400_m_track_reports_its_funnel_in_under_500_kb() {
    let p = mission();
    let html = read(p);
    let size = html.len();
    assert!(size < 500_000, "{size} bytes");
    assert_eq!(banner(&html).0, "ok");
    for id in ["fig-levels", "fig-funnel", "fig-curvature"] {
        assert!(html.contains(&format!("id=\"{id}\"")), "{id}");
    }
    assert!(
        html.contains("track edges"),
        "the corridor is in the legend"
    );
    assert!(html.contains("--path tests/data/track_400m.csv --with-z3"));
    assert_self_contained(&html);
    eprintln!("report of the 400 m mission: {size} bytes");
}

#[test]
fn a_rejected_mission_gets_no_report() {
    let out = out_dir().join("rejected.html");
    let cert = out_dir().join("rejected.mission.json");
    let (code, text) = run(&[
        "mission",
        "paths/reject_obstacle.toml",
        "--model",
        MODEL,
        "--vehicle",
        VEHICLE,
        "--certificate",
        s(&cert),
        "--report",
        s(&out),
    ]);
    assert_eq!(code, 1, "{text}");
    assert!(
        text.contains("(no report: the mission is not certified)"),
        "{text}"
    );
    assert!(!out.exists() && !cert.exists());
}

#[test]
fn report_flags_are_checked() {
    // --report needs the certificate it names; mission --report one path.
    let (code, text) = run(&["certify", MODEL, "--vehicle", VEHICLE, "--report", "x.html"]);
    assert_eq!(code, 64, "{text}");
    let (code, text) = run(&[
        "mission",
        TRACK,
        "paths/circle.toml",
        "--model",
        MODEL,
        "--vehicle",
        VEHICLE,
        "--certificate",
        s(out_dir()),
        "--report",
        "x.html",
    ]);
    assert_eq!(code, 64, "{text}");
    let (code, text) = run(&[
        "report",
        "no-such.cert.json",
        "--model",
        MODEL,
        "--vehicle",
        VEHICLE,
        "-o",
        "x.html",
    ]);
    assert_eq!(code, 65, "{text}");
    assert!(!root().join("x.html").exists());
}

/// Regression: `report` re-audited with no time budget, and `certify --timeout
/// --report` let the report's audit run past the budget the proof kept. `report --timeout`
/// bounds it as `audit --timeout` does: the leaves left are not re-checked, the report says
/// so and the exit status is 2; a bad value is a usage error.
#[test]
fn regression_report_keeps_its_time_budget() {
    let out = out_dir().join("budget.html");
    let args = |t: &'static str| {
        [
            "report",
            "certificates/trained_2x6.cert.json",
            "--model",
            MODEL,
            "--vehicle",
            VEHICLE,
            "-o",
            s(&out),
            "--timeout",
            t,
        ]
        .map(String::from)
    };
    let run_s = |a: [String; 10]| run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, text) = run_s(args("1e-9"));
    assert_eq!(code, 2, "{text}");
    let html = read(&out);
    let (tone, title) = banner(&html);
    assert_eq!(tone, "warn", "{title}");
    assert!(title.starts_with("NOT RE-CHECKED"), "{title}");
    assert!(
        html.contains("the time budget (--timeout) ran out"),
        "{title}"
    );
    let (code, text) = run_s(args("-1"));
    assert_eq!(code, 64, "{text}");
    let (code, text) = run_s(args("60"));
    assert_eq!(code, 0, "{text}");
}

/// The same for `certify --timeout --report`: the report's audit gets what is left of the
/// proof's budget. With a budget already spent the proof judges no box and the report's
/// audit re-checks none of its leaves, and says so (before, it re-checked them unbounded).
#[test]
fn regression_certify_report_keeps_the_proofs_budget() {
    let (cert, out) = (
        out_dir().join("spent.cert.json"),
        out_dir().join("spent.html"),
    );
    let (code, text) = run(&[
        "certify",
        MODEL,
        "--vehicle",
        VEHICLE,
        "--timeout",
        "1e-9",
        "--certificate",
        s(&cert),
        "--report",
        s(&out),
    ]);
    assert!(text.contains("(0 boxes"), "{code} {text}");
    let html = read(&out);
    let (tone, title) = banner(&html);
    assert_eq!(tone, "warn", "{title}");
    assert!(title.starts_with("NOT RE-CHECKED"), "{title}");
    assert!(
        html.contains("the time budget (--timeout) ran out"),
        "{title}"
    );
}

#[test]
fn file_names_with_markup_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m<script>alert(1)<\\script>.json");
    std::fs::copy(root().join(MODEL), &model).unwrap();
    let out = dir.path().join("r.html");
    let (code, text) = run(&[
        "report",
        "certificates/trained_2x6.cert.json",
        "--model",
        s(&model),
        "--vehicle",
        VEHICLE,
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 0, "{text}");
    let html = read(&out);
    assert!(!html.contains("<script"), "markup from a file name");
    assert!(html.contains("&lt;script&gt;"));
}

// ---- In a real browser ------------------------------------------------------------------

/// Headless Chromium (Debian's, installed by scripts/install-deps.sh). Missing is a failure.
fn chromium() -> PathBuf {
    for c in ["chromium", "chromium-browser", "google-chrome"] {
        if let Ok(o) = Command::new("sh")
            .args(["-c", &format!("command -v {c}")])
            .output()
        {
            if o.status.success() {
                return PathBuf::from(String::from_utf8_lossy(&o.stdout).trim());
            }
        }
    }
    panic!(
        "chromium is missing: run scripts/install-deps.sh (the report's browser test is never skipped)"
    );
}

/// Runs before anything else in the page: records console errors and warnings, script
/// errors, failed loads and content-security-policy violations; after load, measures the
/// banner, every table and every figure, and counts the resources the page fetched.
const PROBE: &str = r#"<script>
(function () {
  var log = [];
  ['error', 'warn'].forEach(function (k) {
    var f = console[k];
    console[k] = function () { log.push(k + ': ' + Array.prototype.join.call(arguments, ' ')); f.apply(console, arguments); };
  });
  window.addEventListener('error', function (e) { log.push('error event: ' + (e.message || (e.target && (e.target.src || e.target.href)) || e.type)); }, true);
  document.addEventListener('securitypolicyviolation', function (e) { log.push('csp: ' + e.blockedURI + ' ' + e.violatedDirective); });
  function box(el) {
    var r = el.getBoundingClientRect(), st = getComputedStyle(el);
    return { w: r.width, h: r.height, x: r.left, right: r.right, shown: st.display !== 'none' && st.visibility !== 'hidden' && st.opacity !== '0',
             text: (el.textContent || '').slice(0, 120), paths: el.querySelectorAll('path, circle, rect').length, id: el.id || '' };
  }
  window.addEventListener('load', function () {
    var out = {
      log: log,
      width: document.documentElement.scrollWidth,
      viewport: window.innerWidth,
      banner: document.getElementById('banner') ? box(document.getElementById('banner')) : null,
      tables: Array.prototype.map.call(document.querySelectorAll('table'), box),
      figures: Array.prototype.map.call(document.querySelectorAll('svg.fig'), box),
      resources: performance.getEntriesByType('resource').map(function (e) { return e.name; })
    };
    var pre = document.createElement('pre');
    pre.id = '__probe';
    pre.textContent = JSON.stringify(out);
    document.body.appendChild(pre);
  });
})();
</script>"#;

/// Chromium's findings on a copy of the report with [`PROBE`] injected first in <head>, and
/// the policy loosened only as far as the probe needs (its own inline script).
fn probe(report: &Path) -> serde_json::Value {
    let html = read(report);
    let csp = "default-src 'none'; style-src 'unsafe-inline'; img-src data:";
    assert!(
        html.contains(csp),
        "the report states its own no-load policy"
    );
    let probed = html
        .replacen(csp, &format!("{csp}; script-src 'unsafe-inline'"), 1)
        .replacen("<head>", &format!("<head>{PROBE}"), 1);
    let copy = report.with_extension("probe.html");
    std::fs::write(&copy, probed).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let o = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--window-size=1100,1400",
            &format!("--user-data-dir={}", s(profile.path())),
            "--dump-dom",
        ])
        .arg(format!("file://{}", s(&copy)))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dom = String::from_utf8_lossy(&o.stdout).to_string();
    let at = dom.find("<pre id=\"__probe\">").expect("the probe ran") + 18;
    let json = &dom[at..at + dom[at..].find("</pre>").unwrap()];
    let json = json
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    serde_json::from_str(&json).unwrap()
}

/// A full-page screenshot; returns the PNG's bytes.
fn screenshot(report: &Path, height: u32) -> Vec<u8> {
    let png = report.with_extension("png");
    let profile = tempfile::tempdir().unwrap();
    let o = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--hide-scrollbars",
            "--force-device-scale-factor=0.6",
            &format!("--window-size=1000,{height}"),
            &format!("--user-data-dir={}", s(profile.path())),
            &format!("--screenshot={}", s(&png)),
        ])
        .arg(format!("file://{}", s(report)))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "a PNG");
    assert!(
        bytes.len() > 20_000,
        "a screenshot with something on it: {} bytes",
        bytes.len()
    );
    if let Ok(dir) = std::env::var("CLFCERT_SCREENSHOTS") {
        let name = format!(
            "report-{}.png",
            report.file_stem().unwrap().to_string_lossy()
        );
        std::fs::write(Path::new(&dir).join(name), &bytes).unwrap();
    }
    bytes
}

fn visible(b: &serde_json::Value, what: &str, viewport: f64) {
    assert_eq!(b["shown"], true, "{what} hidden: {b}");
    let (w, h) = (b["w"].as_f64().unwrap(), b["h"].as_f64().unwrap());
    assert!(w > 50.0 && h > 20.0, "{what} has no size: {b}");
    assert!(
        b["x"].as_f64().unwrap() >= 0.0 && b["right"].as_f64().unwrap() <= viewport + 0.5,
        "{what} off the page: {b}"
    );
}

/// The checks every report must pass in the browser; returns the figures' ids.
fn renders(report: &Path, banner_text: &str, tables: usize) -> Vec<String> {
    let p = probe(report);
    assert_eq!(p["log"], serde_json::json!([]), "console or load errors");
    assert_eq!(
        p["resources"],
        serde_json::json!([]),
        "the page loaded something"
    );
    let viewport = p["viewport"].as_f64().unwrap();
    assert!(
        p["width"].as_f64().unwrap() <= viewport,
        "the page scrolls sideways: {p}"
    );
    let b = &p["banner"];
    visible(b, "banner", viewport);
    assert!(b["text"].as_str().unwrap().contains(banner_text), "{b}");
    let t = p["tables"].as_array().unwrap();
    assert!(t.len() >= tables, "{} tables", t.len());
    for (i, x) in t.iter().enumerate() {
        visible(x, &format!("table {i}"), viewport);
    }
    let figs = p["figures"].as_array().unwrap();
    for f in figs {
        visible(f, "figure", viewport);
        assert!(f["h"].as_f64().unwrap() > 150.0, "{f}");
        assert!(f["paths"].as_u64().unwrap() >= 8, "an empty figure: {f}");
    }
    figs.iter()
        .map(|f| f["id"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn browser_renders_the_report_of_a_certified_model() {
    let figs = renders(certified(), "CERTIFIED: closed_loop", 3);
    assert_eq!(figs, ["fig-levels"]);
    screenshot(certified(), 2600);
}

#[test]
fn browser_renders_the_report_of_a_refuted_model() {
    let figs = renders(refuted(), "REFUTED", 2);
    assert_eq!(figs, ["fig-levels"]);
    screenshot(refuted(), 1900);
}

#[test]
fn browser_renders_the_report_of_a_mission() {
    let figs = renders(mission(), "CERTIFIED: mission", 4);
    assert_eq!(figs, ["fig-levels", "fig-funnel", "fig-curvature"]);
    screenshot(mission(), 3400);
}

#[test]
fn browser_probe_sees_load_attempts_script_errors_and_hidden_parts() {
    // The probe itself must be able to fail: a page that tries to load an image from
    // outside, throws, and hides its banner.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.html");
    std::fs::write(
        &bad,
        format!(
            "<!DOCTYPE html><html><head><meta http-equiv=\"Content-Security-Policy\" content=\"{}\"></head><body><header id=\"banner\" style=\"display:none\">CERTIFIED</header><img src=\"https://example.invalid/x.png\"><script>undefined_function();</script><svg class=\"fig\" width=\"10\" height=\"10\"></svg></body></html>",
            clfcert_report::CSP
        ),
    )
    .unwrap();
    let p = probe(&bad);
    let log = p["log"].to_string();
    assert!(log.contains("csp: https://example.invalid"), "{log}");
    assert!(log.contains("undefined_function"), "{log}");
    assert_eq!(p["banner"]["shown"], false);
    assert_eq!(p["figures"][0]["paths"], 0);
}
