//! Checks the figures of `analyze --certificate`: each proof's cover is re-verified like a
//! condition's, and the figure's certified end must follow from what the proofs state.
//!
//! | figure | its proofs | certified end implied |
//! |---|---|---|
//! | `beta_in` | V < b on the inner disc | `value[1]` ≥ b |
//! | `beta_star` | V > b on the outer circle | `value[0]` ≤ b |
//! | `u_req.tan`, `u_req.tan.roa`, `u_req.tan.mission` | D̃ < 0 with authority t/L_max, κ = 0 (on the ROA S_c ∩ A; on S_cap ∩ A, cap < β*, for a mission, whose check needs cap ≥ c_m) | `value[1]` ≥ t |
//! | `curvature.direct.A`, `.roa`, `.mission`, `.level` | D̃ < 0 for κ = ±k (on S_c ∩ A), k·d_max < 1 with d_max from the set's extents, proved at the level c itself | `value[0]` ≤ k |
//! | `curvature.paper.*`, `.exact.*` | none: Prop. 1 recomputed from the u_req figure (on the ROA with its d-extents at that figure's cap) | `value[0]` ≤ formula |
//! | `{roa,start,steady,steady_sampled,mission,level}.{d,theta}.{max,min}` | V > c on D_out ∩ {x ≥ b} (resp. ≤), c the set's level (below) | `value[1]` ≥ b (resp. `value[0]` ≤ b) |
//! | `on_path.theta.max`, `.min` | V < β* on the segment {0} × [0, θ] (resp. [θ, 0]) | `value[0]` ≤ θ (resp. `value[1]` ≥ θ) |
//! | `disturbance.{A,roa}.{d,theta}` | D̃ + w_d·|V_d| + w_θ·|V_θ| < 0 for the curvature endpoints with the stated disturbance (on the ROA S_c ∩ A) | `value[0]` ≤ that disturbance's d (resp. theta) |
//! | `start.level` | V < c on the point box {x0} ⊂ D_out | `value[1]` ≥ c |
//! | `ultimate.level` | D̃ + w_d·|V_d| + w_θ·|V_θ| < 0 with the vehicle's disturbance on the inner disc ∩ {V ≥ c}, c < β* | `value[1]` ≥ c |
//! | `ultimate.{d,theta}.{max,min}` | as `roa.*`, at a level c ≥ `ultimate.level`'s certified end | as `roa.*` |
//! | `convergence_time_s` | V > m on A; D̃ < −δ on the ROA S_c ∩ A | `value[1]` ≥ (c − m)/(v_lo δ) |
//!
//! Each figure is listed once; `mission.*` and `*.mission` only in a mission certificate; and
//! every figure but those about A itself needs decrease and roa certified (`judge`).
//!
//! The extents of one set are all proved at one level c, the set's; the region of
//! attraction's c is the binary64 number just below β*'s certified end (the caps of the proofs
//! "on the ROA" above are that c), and `steady`, `steady_sampled`, `start`, `mission` and
//! `level` have β_in's certified end ≤ c < β*.
//!
//! `steady_sampled.*` is the set S_{β_in + ε} of the certificate's `sampling` (dt, ε): its
//! level must reach β_in's certified end + ε, and ε [`rise`]'s own bound for dt.
//!
//! `start.{d,theta}.*` are at a level at least `start.level`'s, V < c proved on the point
//! box of the start state x0 (a point of D_out).
//!
//! Not re-derived: the attained ends (informational).

mod judge;

use crate::checker::{Checker, Dec, Goal, weights};
use crate::eval::{pt, span, taylor};
use crate::problem::{Fault, Place, Problem};
use crate::sets::Set;
use clfcert_cert::{Certificate, ClaimProof, FigureCert, FigureClaim, Sampling};

/// Prop. 1 of the paper, restated from docs/math.md ("Curvature limit"): with
/// gap = tan u_max − tan u_req and d_max bounding |d| where decrease is needed, the curvature
/// limits (strict: |κ| < limit), each a certified lower bound (rounded down).
pub(crate) mod prop1 {
    use crate::eval::pt;

    /// tan u_max − tan u_req, rounded down (`tan_max` a lower bound of tan u_max,
    /// `tan_req` an upper bound of tan u_req).
    pub(crate) fn gap(tan_max: f64, tan_req: f64) -> f64 {
        (pt(tan_max) - pt(tan_req)).inf()
    }

    /// The paper's form gap / (L + d_max) (0 when gap ≤ 0).
    pub(crate) fn paper(gap: f64, l: f64, d_max: f64) -> f64 {
        if !(gap > 0.0) {
            return 0.0;
        }
        (pt(gap) / (pt(l) + pt(d_max))).inf()
    }

    /// The exact consequence of the same argument: gap / (L + gap·d_max).
    pub(crate) fn exact(gap: f64, l: f64, d_max: f64) -> f64 {
        if !(gap > 0.0) {
            return 0.0;
        }
        (pt(gap) / (pt(l) + pt(gap) * pt(d_max))).inf()
    }
}

/// Re-verifies one proof's cover against its claim.
fn check_proof(ch: &Checker, what: &str, p: &ClaimProof) -> Vec<Problem> {
    let (set, dec);
    let at = Place::Figure {
        name: what.to_string(),
    };
    let fig = |why: &str| vec![Problem::new(at.clone(), Fault::Figure { why: why.into() })];
    let claim = match &p.claim {
        FigureClaim::Decrease {
            tan_steer,
            kappas,
            below,
            cap,
            disturbance,
            set: on,
            floor,
        } => {
            let l = pt(ch.p.wheelbase.hi);
            let authority = match tan_steer {
                Some(t) => pt(*t) / l,
                None => pt(ch.p.max_steer).tan() / l,
            };
            dec = Dec {
                authority,
                kappas: kappas.clone(),
                below: *below,
                cap: *cap,
                floor: *floor,
                dist: weights(disturbance.or(ch.p.disturbance), ch.p.speed.lo),
            };
            set = on
                .as_ref()
                .map_or(Set::Annulus(ch.p.r_in, ch.p.r_out), Set::of);
            if kappas.iter().any(|k| !k.is_finite()) {
                return fig("non-finite curvature");
            }
            // A negative bound would turn the disturbance into help (a review, 2026-12-25:
            // w_d = −10 m/s proved a yaw-rate margin of 1.5 rad/s where 0.98 fails).
            if disturbance.is_some_and(|w| {
                !(w.d >= 0.0 && w.theta >= 0.0 && w.d.is_finite() && w.theta.is_finite())
            }) {
                return fig("a disturbance bound that is negative or not finite");
            }
            Goal::Decrease(&dec)
        }
        FigureClaim::Above { set: s, level } => {
            set = Set::of(s);
            Goal::Above(*level)
        }
        FigureClaim::Below { set: s, level } => {
            set = Set::of(s);
            Goal::Below(*level)
        }
    };
    let c = ch.cover(&format!("figure {what}"), set, &p.cover, claim, false);
    let mut problems = c.problems;
    if c.open > 0 {
        problems.extend(fig(&format!("{} open leaves in a figure's proof", c.open)));
    }
    if !c.unchecked.is_empty() {
        problems.extend(fig("z3 leaves in a figure's proof"));
    }
    problems
}

fn fig<'a>(figs: &'a [FigureCert], name: &str) -> Option<&'a FigureCert> {
    figs.iter().find(|f| f.name == name)
}

/// ε: an upper bound of V's rise over one period `dt` started in the inner disc, under any
/// steering, at speeds up to v_max, path curvatures up to `kmax` and the vehicle's
/// disturbance |w_d| ≤ a, |w_θ| ≤ b: the state moves at most dt·(v + a) in d and dt·ω in θ
/// (ω = v (tan u_max / L_min + κ/(1 − κ r)) + b), so ε = dt · sup over that grown box of
/// |V_d| (v + a) + |V_θ| ω. `None` when the grown box reaches |d|κ ≥ 1. (The disturbance
/// was left out before a review of 2026-12-25: 3.7 % too small for w = (0.015, 0.05) at
/// dt = 0.05 s on the trained 2-6-1.)
pub(crate) fn rise(ch: &Checker, dt: f64, kmax: f64) -> Option<f64> {
    let p = ch.p;
    let (a, b) = p.disturbance.map_or((0.0, 0.0), |w| (w.d, w.theta));
    let v_max = pt(p.speed.hi);
    let v = v_max + pt(a);
    let rr = (pt(p.r_in) + pt(dt) * v).sup();
    let k = pt(kmax);
    if !((k * pt(rr)).sup() < 1.0) {
        return None;
    }
    let omega =
        v_max * (pt(p.max_steer).tan() / pt(p.wheelbase.lo) + k / (pt(1.0) - k * pt(rr))) + pt(b);
    let rt = (pt(p.r_in) + pt(dt) * omega).sup();
    // 16 × 16 boxes; the cut points are shared by neighbours, so they cover the box exactly.
    let n = 16;
    let cut = |r: f64, i: usize| {
        if i == n {
            r
        } else {
            -r + 2.0 * r * i as f64 / n as f64
        }
    };
    let mut sup = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let x = [
                span(cut(rr, i), cut(rr, i + 1)),
                span(cut(rt, j), cut(rt, j + 1)),
            ];
            let t = taylor(ch.net, x, 1);
            sup = sup.max((t.g[0].abs() * v + t.g[1].abs() * omega).sup());
        }
    }
    Some((pt(dt) * pt(sup)).sup())
}

/// Why `s` is not a sampling period with a proved rise, if it is not: dt > 0 and ε ≥ 0,
/// both finite, and ε at least [`rise`]'s own bound for curvatures up to `kmax`.
pub(crate) fn sampling_fault(ch: &Checker, s: Sampling, kmax: f64) -> Option<String> {
    if !(s.dt > 0.0 && s.dt.is_finite() && s.epsilon >= 0.0 && s.epsilon.is_finite()) {
        return Some(format!(
            "the sampling period {} s must be positive and finite and epsilon {} >= 0",
            s.dt, s.epsilon
        ));
    }
    match rise(ch, s.dt, kmax) {
        Some(e) if e <= s.epsilon => None,
        Some(e) => Some(format!(
            "epsilon {} for dt = {} s is below the recomputed bound {e}",
            s.epsilon, s.dt
        )),
        None => Some("epsilon cannot be bounded for this dt and curvature".into()),
    }
}

/// Checks every figure; returns the problems.
pub(crate) fn check(ch: &Checker, cert: &Certificate) -> Vec<Problem> {
    let judge = judge::Judge::new(ch, cert);
    let mut problems = Vec::new();
    for f in &cert.figures {
        for p in &f.proofs {
            problems.extend(check_proof(ch, &f.name, p));
        }
        let twice = cert.figures.iter().filter(|g| g.name == f.name).count() > 1;
        let judged = if twice {
            Err("the figure is listed more than once".to_string())
        } else {
            judge.figure(f)
        };
        if let Err(why) = judged {
            let at = Place::Figure {
                name: f.name.clone(),
            };
            problems.push(Problem::new(at, Fault::Figure { why }));
        }
    }
    problems
}

/// The cap of a figure's decrease proof (the level of S_cap ∩ A it covers), if it has one.
pub(crate) fn decrease_cap(f: &FigureCert) -> Option<f64> {
    match f.proofs.first().map(|p| &p.claim) {
        Some(FigureClaim::Decrease { cap, .. }) => *cap,
        _ => None,
    }
}

/// [`dmax`] when both extents are proved at exactly `level`: the d-range of S_level. A proof
/// capped at another level would make the range that of another set (regression, a review
/// of 2026-12-25: the cap of `curvature.direct.*` and of `u_req.tan.roa` was only checked
/// to lie below β*, not to be the extents' level).
pub(crate) fn dmax_at(figs: &[FigureCert], set: &str, level: f64) -> Option<f64> {
    d_range(figs, set, |f| {
        matches!(f.proofs.as_slice(), [ClaimProof {
            claim: FigureClaim::Above { level: l, .. },
            ..
        }] if *l == level)
    })
}

/// d_max of a set (`roa`, `mission`): the larger |d| of its certified extents.
pub(crate) fn dmax(figs: &[FigureCert], set: &str) -> Option<f64> {
    d_range(figs, set, |_| true)
}

/// max |d| over a set from its `{set}.d.min` and `{set}.d.max` figures, both as `keep` accepts.
fn d_range(figs: &[FigureCert], set: &str, keep: impl Fn(&FigureCert) -> bool) -> Option<f64> {
    let at = |end: &str| fig(figs, &format!("{set}.d.{end}")).filter(|f| keep(f));
    Some(at("min")?.value[0].abs().max(at("max")?.value[1].abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clfcert_cert::Disturbance;
    use std::path::Path;

    /// Regression (a review, 2026-12-25): the rise over one period left out the vehicle's
    /// disturbance, under which the steady sets hold (docs/math.md, "Disturbance"). With
    /// |w_d| ≤ a, |w_θ| ≤ b the state moves up to dt·(v + a) in d and dt·(ω + b) in θ, and V
    /// rises at up to |V_d|(v + a) + |V_θ|(ω + b); here restated on the same grid.
    #[test]
    fn regression_the_rise_covers_the_vehicles_disturbance() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../certificates");
        let model = clfcert_input::model::load_model(&root.join("trained_2x6.json")).unwrap();
        let mut p = clfcert_input::vehicle::load_vehicle(&root.join("trained_2x6.toml")).unwrap();
        let dt = 0.05;
        let plain = rise(&Checker::new(&model.network, &p, None, None), dt, 0.0).unwrap();
        let (a, b) = (0.015, 0.05);
        p.disturbance = Some(Disturbance { d: a, theta: b });
        let ch = Checker::new(&model.network, &p, None, None);
        let with = rise(&ch, dt, 0.0).unwrap();
        let v = pt(p.speed.hi);
        let om = v * (pt(p.max_steer).tan() / pt(p.wheelbase.lo));
        let rr = (pt(p.r_in) + pt(dt) * (v + pt(a))).sup();
        let rt = (pt(p.r_in) + pt(dt) * (om + pt(b))).sup();
        let n = 16;
        let cut = |r: f64, i: usize| -r + 2.0 * r * i as f64 / n as f64;
        let mut sup = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let x = [
                    span(cut(rr, i), cut(rr, i + 1)),
                    span(cut(rt, j), cut(rt, j + 1)),
                ];
                let t = taylor(ch.net, x, 1);
                sup = sup.max((t.g[0].abs() * (v + pt(a)) + t.g[1].abs() * (om + pt(b))).sup());
            }
        }
        let needed = (pt(dt) * pt(sup)).sup();
        assert!(
            with > plain * 1.01,
            "the rise ignores the disturbance: {with} vs {plain}"
        );
        assert!(with >= needed * (1.0 - 1e-12), "{with} < {needed}");
    }
}
