//! Human-readable reports (tabled).

use clfcert::bnb::Stop;
use clfcert::report::{CertifyReport, End};
use clfcert_cert::verdict::Verdict;
use tabled::settings::Style;
use tabled::{Table, Tabled};

/// A number in a short fixed form.
pub fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:.3e}")
    }
}

pub fn interval(m: Option<[f64; 2]>) -> String {
    m.map(|[a, b]| format!("[{}, {}]", num(a), num(b)))
        .unwrap_or_else(|| "-".into())
}

/// A margin, its end that z3 proved strictly written as such (`< 0, strict (z3)`).
fn margin(m: Option<[f64; 2]>, open: Option<End>) -> String {
    match (m, open) {
        (Some([a, _]), Some(End::Hi)) => format!("[{}, < 0 strict (z3)]", num(a)),
        (Some([_, b]), Some(End::Lo)) => format!("[> 0 strict (z3), {}]", num(b)),
        _ => interval(m),
    }
}

#[derive(Tabled)]
struct Row {
    condition: String,
    verdict: String,
    #[tabled(rename = "margin [lo, hi]")]
    margin: String,
    boxes: usize,
    time: String,
    note: String,
}

/// Why a search stopped, in the words of the flag that set the limit.
fn stop(s: Stop) -> &'static str {
    match s {
        Stop::MaxBoxes => "--max-boxes reached",
        Stop::Timeout => "--timeout reached",
        Stop::MinWidth => "--min-width reached",
        Stop::Memory => "--max-memory reached",
        Stop::Interrupted => "interrupted",
        Stop::Arithmetic => "the floating-point environment is not IEEE 754's default",
    }
}

pub fn certify(r: &CertifyReport) -> String {
    let rows: Vec<Row> = r
        .conditions
        .iter()
        .map(|c| Row {
            condition: c.name.name().into(),
            verdict: c.verdict.to_string(),
            margin: margin(c.margin, c.open_end),
            boxes: c.boxes,
            time: format!("{:.3} s", c.seconds),
            note: match (c.verdict, &c.counterexample, &c.note) {
                (_, Some(x), _) => format!(
                    "fails at (d, theta) = ({}, {})",
                    num(x.state[0]),
                    num(x.state[1])
                ),
                (Verdict::Inconclusive, _, n) => format!(
                    "{} open boxes{}{}",
                    c.unresolved_count,
                    c.stopped
                        .map(|s| format!(" ({})", stop(s)))
                        .unwrap_or_default(),
                    n.as_ref().map(|n| format!("; {n}")).unwrap_or_default()
                ),
                (_, _, Some(n)) => n.clone(),
                _ => c.margin_meaning.clone(),
            },
        })
        .collect();
    let p = &r.parameters;
    let mut s = format!(
        "clfcert certify {} ({}, sha256 {}…)\n",
        r.model,
        r.network,
        &r.model_sha256[..12]
    );
    s += &format!(
        "vehicle: v = {} m/s, L = {} m, u_max = {} rad ({:.3} deg); A: {} <= |x| <= {}; kappa = {} 1/m\n",
        p.speed,
        p.wheelbase,
        p.max_steer,
        p.max_steer.to_degrees(),
        p.r_in,
        p.r_out,
        p.curvature
    );
    if let Some(w) = &p.disturbance {
        s += &format!(
            "disturbance: |w_d| <= {} m/s (slip), |w_theta| <= {} rad/s ({:.4} deg/s yaw-rate error); the decrease conditions are robust to it\n",
            w.d,
            w.theta,
            w.theta.to_degrees()
        );
    }
    if let Some(k) = r.controller {
        s += &format!("controller: u = {} d_e + {} theta_e\n", k.k[0], k.k[1]);
    }
    s += &Table::new(rows).with(Style::rounded()).to_string();
    s += "\n";
    if let Some(x) = &r.counterexample {
        s += &format!(
            "counterexample ({}): (d, theta) = ({:e}, {:e}), value in [{:e}, {:e}] {}\n",
            x.condition.name(),
            x.state[0],
            x.state[1],
            x.value[0],
            x.value[1],
            x.at
        );
    }
    s += &format!("V(0) in {}\n", interval(Some(r.v0)));
    let needed: Vec<&str> = r.claim.required().iter().map(|k| k.name()).collect();
    s += &format!("claim {} ({}): {}\n", r.claim, needed.join(", "), r.verdict);
    for c in &r.conditions {
        let why = || clfcert::smt::available().err().unwrap_or_default();
        if c.z3.unavailable {
            s += &format!(
                "z3 ({}): not asked, its residual boxes stay open: {}\n",
                c.name.name(),
                why()
            );
        }
        if c.cross_check.as_ref().is_some_and(|x| x.unavailable) {
            s += &format!(
                "cross-check ({}): not run, z3 is not available: {}\n",
                c.name.name(),
                why()
            );
        }
        if c.z3.queries > 0 {
            s += &format!(
                "z3 ({}): {} queries on residual boxes, {} closed, {} counterexamples, {} unconfirmed, {} unknown{} ({:.3} s)\n",
                c.name.name(),
                c.z3.queries,
                c.z3.closed,
                c.z3.sat_confirmed,
                c.z3.sat_unconfirmed,
                c.z3.unknown,
                if c.z3.skipped > 0 {
                    format!(", {} not sent (--timeout reached)", c.z3.skipped)
                } else {
                    String::new()
                },
                c.z3.seconds
            );
        }
        if let Some(x) = c.cross_check.as_ref().filter(|x| !x.unavailable) {
            s += &format!(
                "cross-check ({}): {} interval leaves re-proved by z3: {} agree, {} z3 could not prove, {} unknown, {} DISAGREE\n",
                c.name.name(),
                x.checked,
                x.agreed,
                x.unconfirmed,
                x.unknown,
                x.disagreements.len()
            );
        }
    }
    if let Some(c) = &r.certificate {
        s += &format!("certificate written to {c}\n");
    }
    s += &format!(
        "verdict: {} ({} boxes, {:.3} s)\n",
        r.verdict.as_str().to_uppercase(),
        r.boxes,
        r.seconds
    );
    s
}
