//! The report's sections below the banner: what was checked, the conditions, the certified
//! figures, the mission, and the assumptions a reviewer must accept.

use crate::Subject;
use crate::facts::meaning;
use crate::html::{esc, facts, ival, num, spec_link, table};
use clfcert_cert::{Method, Proof, Range, Sound};
use clfcert_check::ConditionAudit;

fn range(r: &Range, unit: &str) -> String {
    if r.is_point() {
        format!("{} {unit}", num(r.lo))
    } else {
        format!("[{}, {}] {unit}", num(r.lo), num(r.hi))
    }
}

/// Model, vehicle, region, path, tool, date and the re-check command.
pub fn checked(s: &Subject) -> String {
    let c = s.cert;
    let p = &c.parameters;
    let mut rows = vec![
        (
            "model",
            format!("{} — {}", esc(&s.files.model), esc(&c.model.network)),
        ),
        (
            "model SHA-256",
            format!("<code>{}</code>", esc(&c.model.sha256)),
        ),
        ("speed v", range(&p.speed, "m/s")),
        ("wheelbase L", range(&p.wheelbase, "m")),
        (
            "steering limit u_max",
            format!(
                "{} rad ({}°)",
                num(p.max_steer),
                num(p.max_steer.to_degrees())
            ),
        ),
        (
            "curvature κ the conditions hold for",
            range(&p.curvature, "1/m"),
        ),
        (
            "Lyapunov region A",
            format!("{} ≤ ‖(d_e, θ_e)‖ ≤ {}", num(p.r_in), num(p.r_out)),
        ),
        (
            "parameters SHA-256",
            format!("<code>{}</code>", esc(&c.parameters_sha256)),
        ),
    ];
    if let Some(fp) = &p.footprint {
        rows.push((
            "footprint",
            format!(
                "width {} m, front overhang {} m, rear overhang {} m",
                num(fp.width),
                num(fp.front_overhang),
                num(fp.rear_overhang)
            ),
        ));
    }
    if let Some(k) = &c.controller {
        rows.push((
            "linear law",
            format!("u = {}·d_e + {}·θ_e", num(k.k[0]), num(k.k[1])),
        ));
    }
    if let (Some(m), Some(path)) = (&c.mission, s.path) {
        let (lo, hi) = (m.curvature[0], m.curvature[1]);
        rows.push((
            "path",
            format!(
                "{} — {} segments, length {} m{}",
                esc(&s.files.path.clone().unwrap_or_default()),
                path.segments.len(),
                num(path.length()),
                if path.closed { ", closed" } else { "" }
            ),
        ));
        rows.push((
            "path SHA-256",
            format!("<code>{}</code>", esc(&path.sha256)),
        ));
        rows.push((
            "path curvature (certified enclosure)",
            format!(
                "{} 1/m (|κ| ≤ {})",
                ival(m.curvature),
                num(lo.abs().max(hi.abs()))
            ),
        ));
    }
    rows.push((
        "certificate",
        format!(
            "{} — written by {}, format {} v{}",
            esc(&s.files.certificate),
            esc(&c.tool),
            esc(&c.format),
            c.format_version
        ),
    ));
    rows.push(("report", format!("{} on {}", esc(&s.tool), esc(&s.date))));
    rows.push((
        "audit",
        format!(
            "{} leaves and {} figures re-checked in {} s",
            s.audit.leaves_checked,
            s.audit.figures_checked,
            num(s.audit.seconds)
        ),
    ));
    rows.push((
        "re-check it",
        format!("<code class=\"cmd\">{}</code>", esc(&s.recheck)),
    ));
    format!(
        "<section id=\"checked\"><h2>What was checked</h2>{}</section>",
        facts(&rows)
    )
}

/// How a condition's proof closed its leaves: counts per method.
fn closed_by(proof: &Proof) -> String {
    let count = |leaves: &[clfcert_cert::Leaf], out: &mut [usize; 5]| {
        for l in leaves {
            let i = match l.by {
                Method::Interval => 0,
                Method::MeanValue => 1,
                Method::Smt => 2,
                Method::Outside => 3,
                Method::Open | Method::Shard => 4,
            };
            out[i] += 1;
        }
    };
    let mut n = [0usize; 5];
    match proof {
        Proof::Cover { cover } => count(&cover.leaves, &mut n),
        Proof::Levels { disc, circle, .. } => {
            count(&disc.leaves, &mut n);
            count(&circle.leaves, &mut n);
        }
        Proof::Bound { upper } => return format!("closed form: r_out·‖k‖ ≤ {}", num(*upper)),
        Proof::None => {
            return "no proof: refuted by the counterexample in the banner, or not attempted"
                .into();
        }
    }
    let names = [
        "intervals",
        "mean-value form",
        "z3",
        "outside the set",
        "open",
    ];
    let parts: Vec<String> = n
        .iter()
        .zip(names)
        .filter(|(k, _)| **k > 0)
        .map(|(k, name)| format!("{name} {k}"))
        .collect();
    parts.join(", ")
}

fn recheck(a: Option<&ConditionAudit>, refuted: bool) -> String {
    match a {
        Some(a) if a.ok && refuted => format!(
            "<span class=\"ok\">counterexample re-verified</span> ({} s)",
            num(a.seconds)
        ),
        Some(a) if !a.problems.is_empty() => format!(
            "<span class=\"bad\">INVALID</span>: {}",
            esc(&a
                .problems
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join("; "))
        ),
        Some(a) if a.smt_unchecked > 0 => format!(
            "<span class=\"warn\">{} z3 leaves not re-run</span>",
            a.smt_unchecked
        ),
        Some(a) if a.ok => format!(
            "<span class=\"ok\">re-verified</span> ({} s)",
            num(a.seconds)
        ),
        Some(_) => "<span class=\"warn\">not re-verified</span>".into(),
        None => "<span class=\"warn\">not checked</span>".into(),
    }
}

/// One row per condition: the claim, the checker's finding, margin, leaves, how closed.
pub fn conditions(s: &Subject) -> String {
    let rows: Vec<Vec<String>> = s
        .cert
        .conditions
        .iter()
        .map(|c| {
            let a = s.audit.conditions.iter().find(|x| x.name == c.name);
            vec![
                format!("<code>{}</code>", c.name.name()),
                esc(c.name.statement()),
                format!(
                    "<span class=\"{}\">{}</span>",
                    tone(c.verdict),
                    c.verdict.as_str()
                ),
                recheck(a, c.verdict == clfcert_cert::Verdict::Refuted),
                c.margin.map_or("—".into(), ival),
                esc(c.name.margin_meaning()),
                a.map_or("—".into(), |a| a.leaves.to_string()),
                esc(&closed_by(&c.proof)),
            ]
        })
        .collect();
    let needed: Vec<&str> = s.cert.claim.required().iter().map(|k| k.name()).collect();
    format!(
        "<section id=\"conditions\"><h2>Conditions</h2><p>The claim <code>{}</code> needs {} ({}). Margins are enclosures printed outward.</p>{}</section>",
        esc(&s.cert.claim.name()),
        esc(&needed.join(", ")),
        spec_link("What a certificate claims"),
        table(
            "conditions",
            &[
                "condition",
                "statement",
                "claimed",
                "independent re-check",
                "margin",
                "margin means",
                "leaves",
                "closed by"
            ],
            &rows
        )
    )
}

fn tone(v: clfcert_cert::Verdict) -> &'static str {
    match v {
        clfcert_cert::Verdict::Certified => "ok",
        clfcert_cert::Verdict::Refuted => "bad",
        clfcert_cert::Verdict::Inconclusive => "warn",
    }
}

/// The certified figures: enclosure, the proved end, meaning, spec section.
pub fn figures(s: &Subject) -> String {
    if s.cert.figures.is_empty() {
        return "<section id=\"figures\"><h2>Certified figures</h2><p>This certificate holds no figures (write them with <code>clfcert analyze --certificate</code>).</p></section>".into();
    }
    let rows: Vec<Vec<String>> = s
        .cert
        .figures
        .iter()
        .map(|f| {
            let (what, section) = meaning(&f.name);
            let proved = match f.sound {
                Sound::Lower => format!("≥ {}", crate::html::rounded(f.value[0], Some(false))),
                Sound::Upper => format!("≤ {}", crate::html::rounded(f.value[1], Some(true))),
            };
            let mut extra = String::new();
            if f.name.starts_with("u_req.tan") {
                extra = format!(
                    " (u_req ≤ {} rad)",
                    crate::html::rounded(f.value[1].atan(), Some(true))
                );
            }
            if let (true, Some(sm)) = (f.name.starts_with("steady_sampled."), &s.cert.sampling) {
                extra = format!(
                    " (period {} s, proved rise ε = {})",
                    num(sm.dt),
                    num(sm.epsilon)
                );
            }
            vec![
                format!("<code>{}</code>", esc(&f.name)),
                ival(f.value),
                format!("{proved}{extra}"),
                esc(&what),
                spec_link(section),
            ]
        })
        .collect();
    let note = if s.audit.valid {
        "Each figure's proved end was re-checked against its proofs; the other end is attained by a point (how tight the figure is)."
    } else {
        "<strong class=\"bad\">Claimed by the certificate; the audit did not verify it (see the banner).</strong>"
    };
    format!(
        "<section id=\"figures\"><h2>Certified figures</h2><p>{note}</p>{}</section>",
        table(
            "figures",
            &["figure", "enclosure", "proved", "meaning", "defined in"],
            &rows
        )
    )
}

/// The mission section of a mission certificate.
pub fn mission(s: &Subject) -> String {
    let Some(m) = &s.cert.mission else {
        return String::new();
    };
    let mut rows = vec![
        (
            "start pose",
            format!(
                "x = {} m, y = {} m, heading {} rad (at s = {} m)",
                num(m.start_pose.x),
                num(m.start_pose.y),
                num(m.start_pose.heading),
                num(m.start_s)
            ),
        ),
        (
            "start state box",
            format!(
                "d_e ∈ {}, θ_e ∈ {}",
                ival([m.start_state.d.lo, m.start_state.d.hi]),
                ival([m.start_state.t.lo, m.start_state.t.hi])
            ),
        ),
        ("V at the start", ival(m.c0)),
        ("funnel level c_m", num(m.c_m)),
        (
            "funnel half-widths",
            format!(
                "{} m left, {} m right (body included)",
                num(m.left),
                num(m.right)
            ),
        ),
        (
            "curvature limit",
            format!("{}: |κ| < {} 1/m", esc(&m.limit.kind), num(m.limit.value)),
        ),
        ("controller assumed", esc(&m.limit.controller)),
    ];
    if let Some(sm) = &m.sampling {
        rows.push((
            "sampling",
            format!(
                "period {} s, proved rise ε = {}",
                num(sm.dt),
                num(sm.epsilon)
            ),
        ));
    }
    format!(
        "<section id=\"mission\"><h2>Mission</h2>{}<p>The funnel and the limit are defined in {} and docs/mission.md.</p></section>",
        facts(&rows),
        spec_link("Curvature limit")
    )
}
