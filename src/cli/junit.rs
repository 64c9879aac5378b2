//! JUnit XML for CI systems: one test case per condition (certified passes, refuted is a
//! failure, inconclusive an error).

use clfcert::report::CertifyReport;
use clfcert_cert::verdict::Verdict;
use std::fmt::Write;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

pub fn render(r: &CertifyReport) -> String {
    let failures = r
        .conditions
        .iter()
        .filter(|c| c.verdict == Verdict::Refuted)
        .count();
    let errors = r
        .conditions
        .iter()
        .filter(|c| c.verdict == Verdict::Inconclusive)
        .count();
    let n = r.conditions.len();
    let suite = esc(&format!("clfcert certify {}", r.model));
    let class = esc(&format!(
        "clfcert.certify.{}",
        std::path::Path::new(&r.model)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    ));
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"clfcert\" tests=\"{n}\" failures=\"{failures}\" errors=\"{errors}\" time=\"{:.6}\">",
        r.seconds
    );
    let _ = writeln!(
        x,
        "  <testsuite name=\"{suite}\" tests=\"{n}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"0\" time=\"{:.6}\">",
        r.seconds
    );
    for c in &r.conditions {
        let _ = writeln!(
            x,
            "    <testcase classname=\"{class}\" name=\"{}\" time=\"{:.6}\">",
            c.name.name(),
            c.seconds
        );
        let margin = c
            .margin
            .map(|m| format!("margin [{}, {}] ({})", m[0], m[1], c.margin_meaning))
            .unwrap_or_default();
        match c.verdict {
            Verdict::Certified => {}
            Verdict::Refuted => {
                let detail = c
                    .counterexample
                    .as_ref()
                    .map(|x| {
                        format!(
                            "counterexample at {:?}: value in [{}, {}] {}",
                            x.state, x.value[0], x.value[1], x.at
                        )
                    })
                    .unwrap_or_default();
                let _ = writeln!(
                    x,
                    "      <failure type=\"refuted\" message=\"{}: refuted\">{}</failure>",
                    c.name.name(),
                    esc(&detail)
                );
            }
            Verdict::Inconclusive => {
                let detail = format!(
                    "{} open boxes; {}",
                    c.unresolved_count,
                    c.note.clone().unwrap_or_default()
                );
                let _ = writeln!(
                    x,
                    "      <error type=\"inconclusive\" message=\"{}: inconclusive\">{}</error>",
                    c.name.name(),
                    esc(&detail)
                );
            }
        }
        let _ = writeln!(
            x,
            "      <system-out>{}</system-out>",
            esc(&format!("{}; {margin}", c.statement))
        );
        let _ = writeln!(x, "    </testcase>");
    }
    x.push_str("  </testsuite>\n</testsuites>\n");
    x
}

/// The gate as JUnit XML: one test case per model (a failure lists its problems) and one
/// failing case per model file the manifest does not list.
pub fn gate(r: &clfcert::gate::GateReport, dir: &str) -> String {
    let n = r.models.len() + r.unlisted.len();
    let failures = r.models.iter().filter(|m| !m.ok).count() + r.unlisted.len();
    let time: f64 = r.models.iter().map(|m| m.seconds).sum();
    let suite = esc(&format!("clfcert gate {dir}"));
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"clfcert\" tests=\"{n}\" failures=\"{failures}\" errors=\"0\" time=\"{time:.6}\">"
    );
    let _ = writeln!(
        x,
        "  <testsuite name=\"{suite}\" tests=\"{n}\" failures=\"{failures}\" errors=\"0\" skipped=\"0\" time=\"{time:.6}\">"
    );
    for m in &r.models {
        let verdict = m.verdict.map_or("unreadable", |v| v.as_str());
        let _ = writeln!(
            x,
            "    <testcase classname=\"clfcert.gate\" name=\"{}\" time=\"{:.6}\">",
            esc(&m.model),
            m.seconds
        );
        if !m.ok {
            let _ = writeln!(
                x,
                "      <failure message=\"{}\">{}</failure>",
                esc(&format!("{} ({verdict})", m.model)),
                esc(&m.problems.join("\n"))
            );
        }
        x += "    </testcase>\n";
    }
    for u in &r.unlisted {
        let _ = writeln!(
            x,
            "    <testcase classname=\"clfcert.gate\" name=\"{}\" time=\"0\">\n      <failure message=\"not listed in manifest.toml (no certificate)\"/>\n    </testcase>",
            esc(u)
        );
    }
    x += "  </testsuite>\n</testsuites>\n";
    x
}
