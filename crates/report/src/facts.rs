//! What the report reads out of a certificate: the levels and sets for the level-set figure,
//! and what each certified figure means (with the `docs/math.md` section that defines it).

use crate::html::num;
use clfcert_cert::{Certificate, FigureClaim};

/// The levels and sets drawn in the level-set figure.
pub struct Levels {
    pub r_in: f64,
    pub r_out: f64,
    /// (css class, level, legend text).
    pub levels: Vec<(&'static str, f64, String)>,
    /// The ROA's certified extents [d_lo, d_hi, θ_lo, θ_hi] (outer bounds).
    pub roa_box: Option<[f64; 4]>,
    /// The mission's start box [d_lo, d_hi, θ_lo, θ_hi].
    pub start: Option<[f64; 4]>,
    /// Counterexample states and the condition each refutes.
    pub counterexamples: Vec<([f64; 2], String)>,
}

fn value(cert: &Certificate, name: &str) -> Option<[f64; 2]> {
    cert.figures
        .iter()
        .find(|f| f.name == name)
        .map(|f| f.value)
}

/// The start state of `analyze --start`: the point box of `start.level`'s proof (the state
/// the `start.*` figures are about; the audit checks it is a point of D_out).
fn start_point(cert: &Certificate) -> Option<clfcert_cert::Box2> {
    let f = cert.figures.iter().find(|f| f.name == "start.level")?;
    f.proofs.first().map(|p| p.cover.root)
}

/// The level c of the set whose extents a figure group (`roa`, `start`, …) states: the
/// level in the proofs' `V > c` claims.
/// (The audit requires one level for all of a set's extents.)
fn set_level(cert: &Certificate, group: &str) -> Option<f64> {
    let prefix = format!("{group}.");
    cert.figures
        .iter()
        .filter(|f| f.name.starts_with(&prefix))
        .flat_map(|f| &f.proofs)
        .find_map(|p| match p.claim {
            FigureClaim::Above { level, .. } => Some(level),
            _ => None,
        })
}

impl Levels {
    pub fn of(cert: &Certificate) -> Levels {
        let p = &cert.parameters;
        let mut levels = Vec::new();
        if let Some(b) = value(cert, "beta_in") {
            levels.push((
                "c-betain",
                b[1],
                format!("V = β_in ≤ {} (the inner disc's level)", num(b[1])),
            ));
        }
        if let Some(b) = value(cert, "beta_star") {
            levels.push((
                "c-betastar",
                b[0],
                format!("V = β* ≥ {} (no set below it can be left)", num(b[0])),
            ));
        }
        if let Some(m) = &cert.mission {
            levels.push((
                "c-cm",
                m.c_m,
                format!("V = c_m = {} (the mission's funnel)", num(m.c_m)),
            ));
        } else if let Some(c) = set_level(cert, "start") {
            let at = start_point(cert).map_or(String::new(), |x| {
                format!(" ({}, {})", num(x.d.lo), num(x.t.lo))
            });
            levels.push((
                "c-cm",
                c,
                format!("V = {} (the set from the start state{at})", num(c)),
            ));
        }
        let roa_box = match (
            value(cert, "roa.d.min"),
            value(cert, "roa.d.max"),
            value(cert, "roa.theta.min"),
            value(cert, "roa.theta.max"),
        ) {
            (Some(a), Some(b), Some(c), Some(d)) => Some([a[0], b[1], c[0], d[1]]),
            _ => None,
        };
        let start = cert
            .mission
            .as_ref()
            .map(|m| m.start_state)
            .or_else(|| start_point(cert))
            .map(|b| [b.d.lo, b.d.hi, b.t.lo, b.t.hi]);
        let counterexamples = cert
            .conditions
            .iter()
            .filter_map(|c| {
                c.counterexample
                    .as_ref()
                    .map(|x| (x.state, c.name.name().to_string()))
            })
            .collect();
        Levels {
            r_in: p.r_in,
            r_out: p.r_out,
            levels,
            roa_box,
            start,
            counterexamples,
        }
    }
}

/// What a certified figure means in one line, and the `docs/math.md` section defining it.
pub fn meaning(name: &str) -> (String, &'static str) {
    const LEVELS: &str = "Level sets";
    const UREQ: &str = "Minimal required steering u_req";
    const CURV: &str = "Curvature limit";
    const SAMPLED: &str = "Sampled control: what the runtime monitor proves";
    const DIST: &str = "Disturbance";
    let on = |set: &str| match set {
        "A" => "on all of the Lyapunov region A",
        "roa" => "on the region of attraction S_c ∩ A",
        "mission" => "on the mission's funnel S_{c_m} ∩ A",
        "level" => "on S_C ∩ A at the level C of analyze --level",
        _ => "on the stated set",
    };
    let parts: Vec<&str> = name.split('.').collect();
    let set_of = |g: &str| match g {
        "roa" => "the maximal region of attraction S_c (c just below β*)",
        "start" => "the invariant set from the start state (the certified maximum deviation)",
        "mission" => "the mission's funnel S_{c_m}",
        "level" => "the set S_C at the level C of analyze --level",
        "steady" => "the steady-state set S_{β_in} (continuous time)",
        "steady_sampled" => "the steady-state set S_{β_in + ε} under sampled control",
        "ultimate" => "the set the state converges into under the vehicle's disturbance",
        _ => "the set",
    };
    match parts.as_slice() {
        ["beta_star"] => ("β*: proved lower bound of min V on the outer circle ‖x‖ = r_out".into(), LEVELS),
        ["beta_in"] => ("β_in: proved upper bound of max V on the inner disc ‖x‖ ≤ r_in".into(), LEVELS),
        ["u_req", "tan"] => ("tan u_req: the least steering authority with which V still decreases on all of A (κ = 0)".into(), UREQ),
        ["u_req", "tan", set] => (format!("tan u_req {}", on(set)), UREQ),
        ["curvature", "direct", set] => (format!("largest |κ| for which decrease is proved directly, {}", on(set)), CURV),
        ["curvature", "paper", set] => (format!("the paper's curvature bound (Prop. 1) from u_req, {}", on(set)), CURV),
        ["curvature", "exact", set] => (format!("the exact form of Prop. 1 from u_req, {}", on(set)), CURV),
        ["on_path", "theta", end] => (format!("{end} heading error on the path (d = 0) inside the region of attraction"), LEVELS),
        [g, coord, end] if matches!(*coord, "d" | "theta") && matches!(*end, "min" | "max") => {
            let what = if *coord == "d" { "lateral deviation d (m)" } else { "heading error θ (rad)" };
            let section = if g.starts_with("steady_sampled") { SAMPLED } else { LEVELS };
            (format!("{end} {what} over {}", set_of(g)), section)
        }
        ["disturbance", set, "d"] => (format!("largest lateral slip |w_d| (m/s) withstood along the margin's direction, {}", on(set)), DIST),
        ["disturbance", set, "theta"] => (format!("largest yaw-rate error |w_θ| (rad/s) withstood along the margin's direction, {}", on(set)), DIST),
        ["start", "level"] => ("V at the start state: the level of the set it starts in".into(), LEVELS),
        ["ultimate", "level"] => ("ultimate bound: the level of the set S_c the state converges into under the vehicle's disturbance".into(), DIST),
        ["convergence_time_s"] => ("time within which the state enters the inner disc from the ROA under the minimiser (s)".into(), LEVELS),
        _ => ("(no description)".into(), LEVELS),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_figure_name_the_checker_knows_has_a_meaning() {
        for name in [
            "beta_star",
            "beta_in",
            "u_req.tan",
            "u_req.tan.roa",
            "curvature.direct.A",
            "curvature.direct.roa",
            "curvature.direct.mission",
            "curvature.paper.A",
            "curvature.exact.roa",
            "roa.d.min",
            "roa.theta.max",
            "start.d.max",
            "mission.theta.min",
            "steady.d.max",
            "steady_sampled.theta.min",
            "on_path.theta.max",
            "convergence_time_s",
            "disturbance.A.d",
            "disturbance.roa.theta",
            "ultimate.level",
            "ultimate.d.max",
            "start.level",
            "u_req.tan.mission",
        ] {
            assert_ne!(meaning(name).0, "(no description)", "{name}");
        }
        assert_eq!(
            meaning("steady_sampled.d.max").1,
            "Sampled control: what the runtime monitor proves"
        );
    }
}
