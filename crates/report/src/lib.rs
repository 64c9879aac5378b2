//! The reviewer's report (`clfcert report`, `certify --report`, `mission --report`): one
//! self-contained HTML file — inline CSS and SVG, no script, no font and no link outside
//! itself — written from a certificate **and the independent checker's audit of it**.
//!
//! This crate depends on the wire format, the checker, the readers and the portable core,
//! never on the prover (tests/architecture.rs): what the report says comes from the
//! certificate as re-verified, and its banner says CERTIFIED only when the audit found the
//! certificate valid, whole and certified for its claim ([`banner`]). The drawings evaluate
//! V and the path in binary64 (drawing only); every number in the tables is from the
//! certificate, printed outward-rounded ([`html::ival`]).

pub mod assumptions;
pub mod banner;
pub mod facts;
pub mod html;
pub mod levels;
pub mod sections;
pub mod spec;
pub mod svg;
pub mod track;

use clfcert_cert::Certificate;
use clfcert_check::AuditReport;
use clfcert_input::network::Network;
use clfcert_input::path::Path;
use clfcert_monitor::Config;
use html::esc;

/// The file names the report states (as the user gave them).
#[derive(Clone, Debug, Default)]
pub struct Files {
    pub certificate: String,
    pub model: String,
    pub vehicle: String,
    pub path: Option<String>,
}

/// Everything a report is written from.
pub struct Subject<'a> {
    pub cert: &'a Certificate,
    /// The independent checker's audit of `cert` against the files below.
    pub audit: &'a AuditReport,
    /// The model's network (for the drawing of V's level sets).
    pub network: &'a Network,
    /// The path file of a mission certificate.
    pub path: Option<&'a Path>,
    /// The runtime monitor's configuration the mission was certified for (`None`: no
    /// monitor).
    pub monitor: Option<Config>,
    pub files: Files,
    /// The command that re-checks the certificate.
    pub recheck: String,
    /// `clfcert <version>`.
    pub tool: String,
    /// When the report was written (UTC).
    pub date: String,
}

const CSS: &str = include_str!("report.css");

/// The figures' stylesheet (in the report's `<style>`, and inside a standalone SVG).
pub const FIGURE_CSS: &str = include_str!("figure.css");

/// The report's own content-security policy: the browser loads nothing for it (no script,
/// font, image or style from anywhere; inline styles only).
pub const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; img-src data:";

/// The report as one HTML document.
pub fn render(s: &Subject) -> String {
    let b = banner::banner(s.cert, s.audit);
    let title = format!("clfcert report: {} — {}", s.files.model, b.title);
    let mut lines = String::new();
    for l in &b.lines {
        lines += &format!("<li>{}</li>", esc(l));
    }
    let mut body = format!(
        "<header id=\"banner\" class=\"banner {}\"><h1>{}</h1><ul>{lines}</ul></header>",
        b.tone.class(),
        esc(&b.title)
    );
    body += &sections::checked(s);
    body += &sections::conditions(s);
    body += &sections::figures(s);
    body += &sections::mission(s);
    body += &drawings(s);
    body += &assumptions::section(s);
    body += &spec::appendix();
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{CSS}{FIGURE_CSS}</style></head><body><main>{body}</main><footer>Written by {} on {}. Self-contained: nothing outside this file is loaded.</footer></body></html>\n",
        esc(&title),
        esc(&s.tool),
        esc(&s.date)
    )
}

/// The figures: V's level sets, and for a mission the funnel and κ(s).
fn drawings(s: &Subject) -> String {
    let mut out = String::from("<section id=\"drawings\"><h2>Figures</h2>");
    out += "<figure>";
    out += &levels::figure(s.network, &facts::Levels::of(s.cert));
    out += "<figcaption>V's level sets over the outer disc: the certified levels, the region of attraction's certified extents and the start. Contours are drawn from V in binary64 on a 161 × 161 grid; the certified values are in the tables.</figcaption></figure>";
    if let (Some(m), Some(path)) = (&s.cert.mission, s.path) {
        let m = &track::MissionView::of(m, &s.cert.parameters);
        out += "<figure>";
        out += &track::funnel(path, m);
        out += "<figcaption>The funnel along the path: where the car's body can be while the state stays in S_c_m, with the track edges and obstacles.</figcaption></figure><figure>";
        out += &track::curvature(path, m);
        out += "<figcaption>The path's curvature κ(s) against the certified limit.</figcaption></figure>";
    }
    out + "</section>"
}

/// `t` as `YYYY-MM-DD HH:MM UTC` (civil calendar from the Unix time; no time-zone data).
pub fn utc_date(t: std::time::SystemTime) -> String {
    let secs = t
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's days-to-civil.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        rem % 3600 / 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    #[test]
    fn dates_are_civil_utc() {
        assert_eq!(utc_date(UNIX_EPOCH), "1970-01-01 00:00 UTC");
        // 2026-12-18 20:56:30 UTC.
        assert_eq!(
            utc_date(UNIX_EPOCH + Duration::from_secs(1_797_627_390)),
            "2026-12-18 20:56 UTC"
        );
        assert_eq!(
            utc_date(UNIX_EPOCH + Duration::from_secs(951_782_400)),
            "2000-02-29 00:00 UTC"
        );
    }
}
