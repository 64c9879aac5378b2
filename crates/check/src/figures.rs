//! Checks the figures of `analyze --certificate`: each proof's cover is re-verified like a
//! condition's, and the figure's certified end must follow from what the proofs state.
//!
//! | figure | its proofs | certified end implied |
//! |---|---|---|
//! | `beta_in` | V < b on the inner disc | `value[1]` ≥ b |
//! | `beta_star` | V > b on the outer circle | `value[0]` ≤ b |
//! | `u_req.tan`, `u_req.tan.roa` | D̃ < 0 with authority t/L_max, κ = 0 (on S_c ∩ A, c < β*) | `value[1]` ≥ t |
//! | `curvature.direct.A`, `.roa`, `.mission`, `.level` | D̃ < 0 for κ = ±k (on S_c ∩ A), k·d_max < 1 with d_max from the set's extents, proved at the level c itself | `value[0]` ≤ k |
//! | `curvature.paper.*`, `.exact.*` | none: Prop. 1 recomputed from the u_req figure (on the ROA with its d-extents at that figure's cap) | `value[0]` ≤ formula |
//! | `{roa,start,steady,steady_sampled,mission,level}.{d,theta}.{max,min}` | V > c on D_out ∩ {x ≥ b} (resp. ≤), c < β* | `value[1]` ≥ b (resp. `value[0]` ≤ b) |
//! | `on_path.theta.max`, `.min` | V < β* on the segment {0} × [0, θ] (resp. [θ, 0]) | `value[0]` ≤ θ (resp. `value[1]` ≥ θ) |
//! | `disturbance.{A,roa}.{d,theta}` | D̃ + w_d·|V_d| + w_θ·|V_θ| < 0 for the curvature endpoints with the stated disturbance (on S_c ∩ A, c < β*) | `value[0]` ≤ that disturbance's d (resp. theta) |
//! | `ultimate.level` | D̃ + w_d·|V_d| + w_θ·|V_θ| < 0 with the vehicle's disturbance on the inner disc ∩ {V ≥ c}, c < β* | `value[1]` ≥ c |
//! | `ultimate.{d,theta}.{max,min}` | as `roa.*`, at a level c < β* | as `roa.*` |
//! | `convergence_time_s` | V > m on A; D̃ < −δ on S_c ∩ A, c < β* | `value[1]` ≥ (c − m)/(v_lo δ) |
//!
//! Not re-derived: the attained ends (informational), the ε of the sampled steady state
//! (its set's level is only checked to lie below β*), and the start state's V (the level is
//! checked against β_in and β*).

use crate::checker::{Checker, Dec, Goal, weights};
use crate::eval::pt;
use crate::problem::{Fault, Place, Problem};
use crate::sets::{Set, covers_square};
use clfcert_cert::{Certificate, ClaimProof, FigureCert, FigureClaim, Shape, Sound};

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

/// Checks every figure; returns the problems.
pub(crate) fn check(ch: &Checker, cert: &Certificate) -> Vec<Problem> {
    let figs = &cert.figures;
    let mut problems = Vec::new();
    let r_out = ch.p.r_out;
    let beta_star = fig(figs, "beta_star").and_then(|f| match f.proofs.first().map(|p| &p.claim) {
        Some(FigureClaim::Above {
            set: Shape::Circle { r },
            level,
        }) if *r == r_out && f.value[0] <= *level => Some(f.value[0]),
        _ => None,
    });
    let beta_in = fig(figs, "beta_in").map(|f| f.value[1]);
    let below_star = |c: f64| beta_star.is_some_and(|b| c < b);
    for f in figs {
        for p in &f.proofs {
            problems.extend(check_proof(ch, &f.name, p));
        }
        let expect_sound = |s: Sound| {
            if f.sound != s {
                Some("the certified end is the wrong one".to_string())
            } else {
                None
            }
        };
        let claims: Vec<&FigureClaim> = f.proofs.iter().map(|p| &p.claim).collect();
        let root = f.proofs.first().map(|p| p.cover.root);
        let bad = |m: &str| Some(m.to_string());
        let mut parts = f.name.split('.');
        let head = parts.next().unwrap_or("");
        let issue: Option<String> = match (f.name.as_str(), claims.as_slice()) {
            (
                "beta_in",
                [
                    FigureClaim::Below {
                        set: Shape::Disc { r },
                        level,
                    },
                ],
            ) => {
                if *r != ch.p.r_in
                    || !root.is_some_and(|b| covers_square(&b, *r))
                    || !(f.value[1] >= *level)
                {
                    bad("the proof does not cover the inner disc at the stated level")
                } else {
                    expect_sound(Sound::Upper)
                }
            }
            (
                "beta_star",
                [
                    FigureClaim::Above {
                        set: Shape::Circle { r },
                        level,
                    },
                ],
            ) => {
                if *r != r_out
                    || !root.is_some_and(|b| covers_square(&b, *r))
                    || !(f.value[0] <= *level)
                {
                    bad("the proof does not cover the outer circle at the stated level")
                } else {
                    expect_sound(Sound::Lower)
                }
            }
            (
                "u_req.tan" | "u_req.tan.roa",
                [
                    FigureClaim::Decrease {
                        tan_steer: Some(t),
                        kappas,
                        below,
                        cap,
                        disturbance: None,
                        set: None,
                        floor: None,
                    },
                ],
            ) => {
                let cap_ok = if f.name.ends_with(".roa") {
                    cap.is_some_and(below_star)
                } else {
                    cap.is_none()
                };
                if kappas != &[0.0]
                    || *below != 0.0
                    || !cap_ok
                    || !root.is_some_and(|b| covers_square(&b, r_out))
                    || !(f.value[1] >= *t)
                {
                    bad(
                        "the proof is not D < 0 at kappa = 0 with the stated steering on the region",
                    )
                } else {
                    expect_sound(Sound::Upper)
                }
            }
            (
                "curvature.direct.A"
                | "curvature.direct.roa"
                | "curvature.direct.mission"
                | "curvature.direct.level",
                [
                    FigureClaim::Decrease {
                        tan_steer: None,
                        kappas,
                        below,
                        cap,
                        disturbance: None,
                        set: None,
                        floor: None,
                    },
                ],
            ) => {
                let k = kappas.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let sym = kappas == &[0.0] || (kappas.len() == 2 && kappas[0] == -kappas[1]);
                let set = f.name.rsplit('.').next().unwrap_or("");
                let on_set = set != "A";
                // The d-range of the set the proof covers: its extents at the proof's cap.
                let d_max = if on_set {
                    cap.and_then(|c| dmax_at(figs, set, c))
                } else {
                    Some(r_out)
                };
                let cap_ok = if on_set {
                    cap.is_some_and(below_star)
                } else {
                    cap.is_none()
                };
                let valid = d_max.is_some_and(|dm| (pt(k) * pt(dm)).sup() < 1.0);
                if d_max.is_none() {
                    bad("the set's d-extents at the level of the proof's cap are missing")
                } else if !sym
                    || *below != 0.0
                    || !cap_ok
                    || !valid
                    || !root.is_some_and(|b| covers_square(&b, r_out))
                    || !(f.value[0] <= k)
                {
                    bad("the proof is not D < 0 for kappa = +-k on the region")
                } else {
                    expect_sound(Sound::Lower)
                }
            }
            (
                _,
                [
                    FigureClaim::Decrease {
                        tan_steer: None,
                        kappas,
                        below,
                        cap,
                        disturbance: Some(w),
                        set: None,
                        floor: None,
                    },
                ],
            ) if head == "disturbance" => {
                let set = parts.next().unwrap_or("");
                let bound = (parts.next() == Some("d") && parts.next().is_none()).then_some(w.d);
                let cap_ok = match set {
                    "A" => cap.is_none(),
                    "roa" => cap.is_some_and(below_star),
                    _ => false,
                };
                if kappas != &ch.dec.kappas
                    || *below != 0.0
                    || !cap_ok
                    || !root.is_some_and(|b| covers_square(&b, r_out))
                    || !bound.is_some_and(|b| f.value[0] <= b)
                {
                    bad(
                        "the proof is not the robust decrease at the stated disturbance on the region",
                    )
                } else {
                    expect_sound(Sound::Lower)
                }
            }
            (
                "ultimate.level",
                [
                    FigureClaim::Decrease {
                        tan_steer: None,
                        kappas,
                        below,
                        cap: None,
                        disturbance: None,
                        set: Some(Shape::Disc { r }),
                        floor: Some(c),
                    },
                ],
            ) => {
                if *r != ch.p.r_in
                    || kappas != &ch.dec.kappas
                    || *below != 0.0
                    || !below_star(*c)
                    || !root.is_some_and(|b| covers_square(&b, *r))
                    || !(f.value[1] >= *c)
                {
                    bad(
                        "the proof is not the robust decrease on the inner disc above the stated level",
                    )
                } else {
                    expect_sound(Sound::Upper)
                }
            }
            (name, []) if head == "disturbance" && name.ends_with(".theta") => {
                // The yaw-rate end of the margin whose `.d` figure carries the proof.
                let d_name = format!("{}.d", name.trim_end_matches(".theta"));
                let w = fig(figs, &d_name).and_then(|d| match d.proofs.as_slice() {
                    [
                        ClaimProof {
                            claim:
                                FigureClaim::Decrease {
                                    disturbance: Some(w),
                                    ..
                                },
                            ..
                        },
                    ] => Some(*w),
                    _ => None,
                });
                match w {
                    Some(w) if f.value[0] <= w.theta => expect_sound(Sound::Lower),
                    Some(_) => bad("the stated yaw-rate margin exceeds the proved disturbance"),
                    None => bad(&format!("the figure {d_name} that proves it is missing")),
                }
            }
            (name, [])
                if name.starts_with("curvature.paper.") || name.starts_with("curvature.exact.") =>
            {
                let roa = name.ends_with(".roa");
                let u = fig(figs, if roa { "u_req.tan.roa" } else { "u_req.tan" });
                // The ROA's d-range at the level the u_req figure's proof is capped at.
                let d_max = match (roa, u) {
                    (true, Some(u)) => decrease_cap(u).and_then(|c| dmax_at(figs, "roa", c)),
                    (true, None) => None,
                    (false, _) => Some(r_out),
                };
                match (u, d_max) {
                    (Some(u), Some(dm)) => {
                        let gap = prop1::gap(pt(ch.p.max_steer).tan().inf(), u.value[1]);
                        let l = ch.p.wheelbase.hi;
                        let v = if name.contains(".paper.") {
                            prop1::paper(gap, l, dm)
                        } else {
                            prop1::exact(gap, l, dm)
                        };
                        if f.value[0] <= v {
                            expect_sound(Sound::Lower)
                        } else {
                            bad(&format!(
                                "recomputed limit {v} is below the stated {}",
                                f.value[0]
                            ))
                        }
                    }
                    _ => bad(
                        "the u_req figure, or the ROA's d-extents at the level of its proof's cap, are missing",
                    ),
                }
            }
            (
                _,
                [
                    FigureClaim::Above {
                        set: Shape::Disc { r },
                        level,
                    },
                ],
            ) if matches!(
                head,
                "roa" | "start" | "steady" | "steady_sampled" | "mission" | "level" | "ultimate"
            ) && *r == r_out =>
            {
                let coord = parts.next().unwrap_or("");
                let side = parts.next().unwrap_or("");
                let level_ok = below_star(*level)
                    && (!matches!(
                        head,
                        "steady" | "steady_sampled" | "start" | "mission" | "level"
                    ) || beta_in.is_some_and(|b| *level >= b));
                let b = root.expect("proof");
                let (lo, hi) = if coord == "d" { (b.d, b.t) } else { (b.t, b.d) };
                let others = hi.lo <= -r_out && hi.hi >= r_out;
                let ok = match side {
                    "max" => {
                        others && lo.hi >= r_out && f.value[1] >= lo.lo && f.sound == Sound::Upper
                    }
                    "min" => {
                        others && lo.lo <= -r_out && f.value[0] <= lo.hi && f.sound == Sound::Lower
                    }
                    _ => false,
                };
                if !matches!(coord, "d" | "theta") || !ok {
                    bad("the proof's region does not bound the stated extent")
                } else if !level_ok {
                    bad("the set's level is not between beta_in and beta*")
                } else {
                    None
                }
            }
            (
                "on_path.theta.max" | "on_path.theta.min",
                [
                    FigureClaim::Below {
                        set: Shape::Disc { r },
                        level,
                    },
                ],
            ) => {
                let b = root.expect("proof");
                let seg = b.d.lo == 0.0 && b.d.hi == 0.0;
                let ok = if f.name.ends_with("max") {
                    b.t.lo <= 0.0 && f.value[0] <= b.t.hi && f.sound == Sound::Lower
                } else {
                    b.t.hi >= 0.0 && f.value[1] >= b.t.lo && f.sound == Sound::Upper
                };
                if *r != r_out || !seg || !ok || !beta_star.is_some_and(|bs| *level <= bs) {
                    bad("the proof is not V < beta* on the stated segment of the path")
                } else {
                    None
                }
            }
            (
                "convergence_time_s",
                [
                    FigureClaim::Above {
                        set: Shape::Annulus { r_in, r_out: ro },
                        level: m,
                    },
                    FigureClaim::Decrease {
                        tan_steer: None,
                        kappas,
                        below,
                        cap: Some(c),
                        disturbance: None,
                        set: None,
                        floor: None,
                    },
                ],
            ) => {
                let delta = -*below;
                let t = ((pt(*c) - pt(*m)) / (pt(ch.p.speed.lo) * pt(delta))).sup();
                let region = *r_in == ch.p.r_in && *ro == r_out && kappas == &ch.dec.kappas;
                if !region
                    || !(delta > 0.0)
                    || !below_star(*c)
                    || !(f.value[1] >= t)
                    || f.proofs
                        .iter()
                        .any(|p| !covers_square(&p.cover.root, r_out))
                {
                    bad("the proofs do not bound the convergence time as stated")
                } else {
                    expect_sound(Sound::Upper)
                }
            }
            _ => bad("unknown figure, or proofs that do not fit it"),
        };
        problems.extend(issue.map(|why| {
            Problem::new(
                Place::Figure {
                    name: f.name.clone(),
                },
                Fault::Figure { why },
            )
        }));
    }
    problems
}

/// d_max of a set (`roa`, `mission`): the larger |d| of its certified extents.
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

pub(crate) fn dmax(figs: &[FigureCert], set: &str) -> Option<f64> {
    d_range(figs, set, |_| true)
}

/// max |d| over a set from its `{set}.d.min` and `{set}.d.max` figures, both as `keep` accepts.
fn d_range(figs: &[FigureCert], set: &str, keep: impl Fn(&FigureCert) -> bool) -> Option<f64> {
    let at = |end: &str| fig(figs, &format!("{set}.d.{end}")).filter(|f| keep(f));
    Some(at("min")?.value[0].abs().max(at("max")?.value[1].abs()))
}
