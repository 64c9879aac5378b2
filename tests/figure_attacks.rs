//! Tampered analysis certificates: every figure must follow from its own proofs, at the
//! level of the set it names, on a claim that proves the level sets. The `regression_`
//! tests are a review's (2026-12-25) attacks, each of which audited valid before.
mod common;

use clfcert_cert::{
    Box2, Certificate, ClaimProof, ConditionKind, Cover, Disturbance, FigureCert, FigureClaim,
    Leaf, Method, Proof, Range, Shape, Sound, Verdict,
};
use clfcert_check::{AuditReport, Inputs, audit};

fn mentions(r: &AuditReport, what: &str) -> bool {
    r.all_problems().any(|p| p.to_string().contains(what))
}

/// The shipped analysis of the trained 2-6-1 (29 figures) and its inputs.
fn trained_analysis() -> (
    Certificate,
    clfcert_input::model::Model,
    clfcert_cert::Params,
) {
    let root = common::root().join("certificates");
    let m = clfcert_input::model::load_model(&root.join("trained_2x6.json")).unwrap();
    let p = clfcert_input::vehicle::load_vehicle(&root.join("trained_2x6.toml")).unwrap();
    let cert =
        clfcert_input::certificate::load_certificate(&root.join("trained_2x6.cert.json")).unwrap();
    (cert, m, p)
}

/// Every figure is checked against its proofs, not only the ones a test names: for each of
/// the 29 figures of a shipped analysis, its certified end moved past any proof, its sound
/// end swapped, its proofs dropped, and its proofs swapped for those of every other figure
/// that differ, must each make the audit invalid and name the figure.
///
/// Regression (2026-12-25): `roa.d.max` with the proof of `steady.d.max` (V > β_in beside
/// the bound, a smaller set than the region of attraction) audited valid, as did each of
/// the ROA's extents with the steady sets' proofs and the sampled steady set's with the
/// continuous one's: a set's extents were not tied to one level, nor the ROA's to β*.
#[test]
fn every_figure_of_an_analysis_is_checked_against_its_proofs() {
    let (cert, m, p) = trained_analysis();
    let inputs = Inputs::new(&m, &p, m.controller);
    assert!(audit(&cert, &inputs).valid);
    let n = cert.figures.len();
    assert!(n >= 29, "{n} figures");
    let (mut tried, mut missed) = (0, Vec::new());
    for i in 0..n {
        let name = cert.figures[i].name.clone();
        let mut tampered: Vec<(String, Certificate)> = Vec::new();
        let mut with = |what: String, edit: &dyn Fn(&mut clfcert_cert::FigureCert)| {
            let mut c = cert.clone();
            edit(&mut c.figures[i]);
            tampered.push((what, c));
        };
        with("its certified end past any proof".into(), &|f| {
            f.value = match f.sound {
                Sound::Lower => [1e6, 1e6],
                Sound::Upper => [-1e6, -1e6],
            }
        });
        with("its sound end swapped".into(), &|f| {
            f.sound = match f.sound {
                Sound::Lower => Sound::Upper,
                Sound::Upper => Sound::Lower,
            }
        });
        if !cert.figures[i].proofs.is_empty() {
            with("its proofs dropped".into(), &|f| f.proofs.clear());
        }
        for j in (0..n).filter(|&j| cert.figures[j].proofs != cert.figures[i].proofs) {
            let other = &cert.figures[j];
            let proofs = other.proofs.clone();
            with(format!("the proofs of {}", other.name), &|f| {
                f.proofs = proofs.clone()
            });
        }
        for (what, c) in tampered {
            let r = audit(&c, &inputs);
            if r.valid || !mentions(&r, &name) {
                missed.push(format!("{name} with {what}"));
            }
            tried += 1;
        }
    }
    assert!(missed.is_empty(), "not caught: {missed:#?}");
    assert!(tried > 29 * 20, "{tried} tampered certificates");
}

fn bx(a: f64, b: f64, c: f64, d: f64) -> Box2 {
    Box2 {
        d: Range { lo: a, hi: b },
        t: Range { lo: c, hi: d },
    }
}
fn one(b: Box2, by: Method, bound: Option<f64>) -> Cover {
    Cover {
        root: b,
        splits: ".".into(),
        leaves: vec![Leaf {
            b,
            by,
            bound,
            smt: vec![],
        }],
    }
}
const SQ: (f64, f64, f64, f64) = (-0.8, 0.8, -0.8, 0.8);
fn sq() -> Box2 {
    bx(SQ.0, SQ.1, SQ.2, SQ.3)
}
fn put(cert: &mut Certificate, name: &str, value: f64, sound: Sound, proofs: Vec<ClaimProof>) {
    let f = FigureCert {
        name: name.into(),
        value: [value, value],
        sound,
        proofs,
    };
    match cert.figures.iter_mut().find(|g| g.name == name) {
        Some(g) => *g = f,
        None => cert.figures.push(f),
    }
}

/// Every ROA figure at the level (and cap) `c`, with the extents [0, 0], a curvature limit of
/// 1000 1/m, a 100 m/s disturbance margin and a convergence time of 0 s; with c below min V,
/// S_c is empty and every proof capped on it vacuous. The extents are one-leaf `interval`
/// proofs of V > c, the decrease proofs one `outside` leaf. Returns the extents' proof.
fn vacuous_roa(cert: &mut Certificate, c: f64) -> impl Fn(Box2) -> Vec<ClaimProof> + use<> {
    let above = move |b: Box2| {
        vec![ClaimProof {
            claim: FigureClaim::Above {
                set: Shape::Disc { r: 0.8 },
                level: c,
            },
            cover: one(b, Method::Interval, Some(c + 1.0)),
        }]
    };
    let extents = [
        ("roa.d.min", Sound::Lower, bx(-0.8, 0.0, -0.8, 0.8)),
        ("roa.d.max", Sound::Upper, bx(0.0, 0.8, -0.8, 0.8)),
        ("roa.theta.min", Sound::Lower, bx(-0.8, 0.8, -0.8, 0.0)),
        ("roa.theta.max", Sound::Upper, bx(-0.8, 0.8, 0.0, 0.8)),
    ];
    for (name, sound, b) in extents {
        put(cert, name, 0.0, sound, above(b));
    }
    let u = vec![dec(c, vec![0.0], 0.0, Some(0.0), None)];
    put(cert, "u_req.tan.roa", 0.0, Sound::Upper, u);
    let k = vec![dec(c, vec![-1000.0, 1000.0], 0.0, None, None)];
    put(cert, "curvature.direct.roa", 1000.0, Sound::Lower, k);
    let w = Some(Disturbance {
        d: 100.0,
        theta: 100.0,
    });
    let d = vec![dec(c, vec![0.0], 0.0, None, w)];
    put(cert, "disturbance.roa.d", 100.0, Sound::Lower, d);
    put(cert, "disturbance.roa.theta", 100.0, Sound::Lower, vec![]);
    let m_above = ClaimProof {
        claim: FigureClaim::Above {
            set: Shape::Annulus {
                r_in: 0.2,
                r_out: 0.8,
            },
            level: c + 1.0,
        },
        cover: one(sq(), Method::Interval, Some(c + 2.0)),
    };
    let t = vec![m_above, dec(c, vec![0.0], c, None, None)];
    put(cert, "convergence_time_s", 0.0, Sound::Upper, t);
    above
}

/// F1/F2: every `roa` figure (and `ultimate.*`) at the level c = −1000, below min V: S_c is
/// empty, each proof is vacuous, yet the audit was valid and the claim held.
#[test]
fn regression_the_roa_figures_at_a_vacuous_level_are_invalid() {
    let (mut cert, m, p) = trained_analysis();
    let above = vacuous_roa(&mut cert, -1000.0);
    put(
        &mut cert,
        "ultimate.d.min",
        0.0,
        Sound::Lower,
        above(bx(-0.8, 0.0, -0.8, 0.8)),
    );
    put(
        &mut cert,
        "ultimate.d.max",
        0.0,
        Sound::Upper,
        above(bx(0.0, 0.8, -0.8, 0.8)),
    );
    put(&mut cert, "curvature.paper.roa", 3.3, Sound::Lower, vec![]);
    put(&mut cert, "curvature.exact.roa", 3.3, Sound::Lower, vec![]);
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(
        !r.valid,
        "accepted: the roa figures at a level below beta_in"
    );
    for name in [
        "roa.d.min",
        "ultimate.d.max",
        "u_req.tan.roa",
        "disturbance.roa.d",
        "convergence_time_s",
    ] {
        assert!(
            mentions(&r, &format!("figure {name}")),
            "{name}: {:?}",
            r.all_problems().map(|p| p.to_string()).collect::<Vec<_>>()
        );
    }
}

/// F3: a figure's disturbance is never checked to be >= 0. With w = (−10 m/s, 1.5 rad/s) a
/// 16×16 grid proves the "robust decrease" and `disturbance.A.theta` = 1.5 rad/s audits
/// valid, while with w = (0, 1.5) the robust decrease fails at (0.34, 0.724) (the true
/// pure yaw-rate margin is about 0.98 rad/s).
#[test]
fn regression_a_negative_figure_disturbance_is_invalid() {
    let (mut cert, m, p) = trained_analysis();
    let mut leaves = Vec::new();
    let mut splits = String::new();
    fn grid(b: Box2, depth: u32, s: &mut String, l: &mut Vec<Leaf>) {
        if depth == 8 {
            s.push('.');
            l.push(Leaf {
                b,
                by: Method::MeanValue,
                bound: Some(-1e-300),
                smt: vec![],
            });
            return;
        }
        let mid = |lo: f64, hi: f64| (0.5 * lo + 0.5 * hi).max(lo).min(hi);
        let (mut lo, mut hi) = (b, b);
        if depth % 2 == 0 {
            s.push('d');
            let x = mid(b.d.lo, b.d.hi);
            (lo.d.hi, hi.d.lo) = (x, x);
        } else {
            s.push('t');
            let x = mid(b.t.lo, b.t.hi);
            (lo.t.hi, hi.t.lo) = (x, x);
        }
        grid(lo, depth + 1, s, l);
        grid(hi, depth + 1, s, l);
    }
    grid(sq(), 0, &mut splits, &mut leaves);
    let cover = Cover {
        root: sq(),
        splits,
        leaves,
    };
    let w = Disturbance {
        d: -10.0,
        theta: 1.5,
    };
    let f = cert
        .figures
        .iter_mut()
        .find(|f| f.name == "disturbance.A.d")
        .unwrap();
    f.value = [w.d, w.d];
    f.proofs[0].cover = cover;
    if let FigureClaim::Decrease { disturbance, .. } = &mut f.proofs[0].claim {
        *disturbance = Some(w);
    }
    let t = cert
        .figures
        .iter_mut()
        .find(|f| f.name == "disturbance.A.theta")
        .unwrap();
    t.value = [w.theta, w.theta];
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(
        !r.valid,
        "accepted: disturbance.A.theta = 1.5 rad/s from a proof with w_d = -10"
    );
    assert!(mentions(&r, "negative or not finite"));
}

/// The shipped analysis for its car with a steering limit of 0.05 rad, which refutes the
/// decrease condition (`certify` finds D > 2 at (0.347, 0.721)), keeping only the level-set
/// figures (β_in, β*, the ROA, the steady sets, the headings on the path).
fn a_car_that_cannot_steer() -> (
    Certificate,
    clfcert_input::model::Model,
    clfcert_cert::Params,
) {
    let (mut cert, m, mut p) = trained_analysis();
    p.max_steer = 0.05;
    cert.parameters = p.clone();
    cert.parameters_sha256 = p.sha256();
    let keep = [
        "beta_in",
        "beta_star",
        "roa.",
        "steady.",
        "steady_sampled.",
        "on_path.",
    ];
    cert.figures
        .retain(|f| keep.iter().any(|k| f.name.starts_with(k)));
    (cert, m, p)
}

/// F5: the level-set figures (region of attraction, steady state, start states on the
/// path) are accepted with a claim of positivity alone, for a car whose steering limit
/// (0.05 rad) refutes the decrease condition (`certify` finds D > 2 at (0.347, 0.721)).
#[test]
fn regression_level_set_figures_need_the_decrease_and_roa_conditions() {
    let (mut cert, m, p) = a_car_that_cannot_steer();
    cert.claim = clfcert_cert::Claim::Conditions(vec![ConditionKind::Positivity]);
    cert.conditions
        .retain(|c| c.name == ConditionKind::Positivity);
    assert!(cert.figures.len() >= 16);
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(
        !r.valid,
        "accepted: a region of attraction without a decrease proof"
    );
    assert!(mentions(&r, "rests on the decrease and roa conditions"));
    assert!(mentions(&r, "figure roa.d.max") && !mentions(&r, "figure beta_star"));
}

/// The sampled steady set S_{β_in + ε}: its level must reach β_in + ε of the certificate's
/// sampling, whose ε the audit bounds itself. Regression (a review, 2026-12-25): ε was not
/// re-derived, so the four `steady_sampled.*` figures with the continuous steady set's
/// proofs (at β_in, one consistent level) audited valid.
#[test]
fn regression_the_sampled_steady_set_is_at_beta_in_plus_the_recomputed_epsilon() {
    let (cert, m, p) = trained_analysis();
    let inputs = Inputs::new(&m, &p, m.controller);
    assert!(audit(&cert, &inputs).valid);
    let s = cert
        .sampling
        .expect("the shipped analysis records its sampling");
    assert!(s.dt > 0.0 && s.epsilon > 0.0);
    let mut edits: Vec<(&str, Certificate)> = Vec::new();
    let mut c = cert.clone();
    c.sampling = None;
    edits.push(("no sampling", c));
    let mut c = cert.clone();
    c.sampling.as_mut().unwrap().epsilon *= 0.5;
    edits.push(("half the epsilon", c));
    let mut c = cert.clone();
    c.sampling.as_mut().unwrap().dt *= 10.0;
    edits.push(("ten times the period", c));
    let mut c = cert.clone();
    for end in ["d.min", "d.max", "theta.min", "theta.max"] {
        let steady = c
            .figures
            .iter()
            .find(|f| f.name == format!("steady.{end}"))
            .unwrap()
            .clone();
        let f = c
            .figures
            .iter_mut()
            .find(|f| f.name == format!("steady_sampled.{end}"))
            .unwrap();
        f.proofs = steady.proofs;
        f.value = steady.value;
    }
    edits.push(("the continuous set's proofs", c));
    for (what, c) in edits {
        let r = audit(&c, &inputs);
        assert!(!r.valid, "{what} audited valid");
        assert!(
            mentions(&r, "figure steady_sampled.d.max"),
            "{what}: {:?}",
            r.problems
        );
    }
}

fn dec(
    c: f64,
    kappas: Vec<f64>,
    below: f64,
    tan: Option<f64>,
    w: Option<Disturbance>,
) -> ClaimProof {
    ClaimProof {
        claim: FigureClaim::Decrease {
            tan_steer: tan,
            kappas,
            below,
            cap: Some(c),
            disturbance: w,
            set: None,
            floor: None,
        },
        cover: one(sq(), Method::Outside, None),
    }
}

/// Regression (a second review, 2026-12-25): the vacuous region of attraction again, with
/// β*'s certified end lowered to just above −1000 (still a true lower bound), so that the
/// ROA's level, pinned just below it, is −1000 and S_c empty.
#[test]
fn regression_a_vacuous_roa_through_an_understated_beta_star_is_invalid() {
    let (mut cert, m, p) = trained_analysis();
    let c = -1000.0f64;
    // Only the figures that the forged ROA does not contradict.
    let gone = [
        "steady",
        "ultimate",
        "on_path",
        "start",
        "curvature.paper",
        "curvature.exact",
    ];
    cert.figures
        .retain(|f| !gone.iter().any(|k| f.name.starts_with(k)));
    let bs = cert
        .figures
        .iter_mut()
        .find(|f| f.name == "beta_star")
        .unwrap();
    bs.value = [c.next_up(), c.next_up()];
    let _extent_proof = vacuous_roa(&mut cert, c);
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(
        !r.valid,
        "accepted: every ROA figure vacuous at beta* = next_up(-1000)"
    );
    assert!(mentions(
        &r,
        "figure roa.d.max: the set's level is not between beta_in and beta*"
    ));
    // Without the extents (nor the limit that needs their d-range), the proofs capped at
    // the ROA's level alone (a third review): no ROA is below beta_in.
    cert.figures
        .retain(|f| !f.name.starts_with("roa.") && f.name != "curvature.direct.roa");
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(!r.valid, "accepted: the ROA's capped figures at -1000");
    for name in ["u_req.tan.roa", "disturbance.roa.d", "convergence_time_s"] {
        assert!(mentions(&r, &format!("figure {name}")), "{name}");
    }
}

/// Regression (a second review, 2026-12-25): `u_req.tan.mission` and
/// `disturbance.mission.{d,theta}` capped at −1000 (vacuous), in a certificate without a
/// mission, audited valid: a funnel's cap was only checked to lie below β*.
#[test]
fn regression_mission_figures_at_a_vacuous_cap_are_invalid() {
    let (mut cert, m, p) = trained_analysis();
    assert!(cert.mission.is_none());
    let c = -1000.0;
    put(
        &mut cert,
        "u_req.tan.mission",
        0.0,
        Sound::Upper,
        vec![dec(c, vec![0.0], 0.0, Some(0.0), None)],
    );
    let w = Disturbance {
        d: 100.0,
        theta: 100.0,
    };
    let kap = match &cert
        .figures
        .iter()
        .find(|f| f.name == "disturbance.roa.d")
        .unwrap()
        .proofs[0]
        .claim
    {
        FigureClaim::Decrease { kappas, .. } => kappas.clone(),
        _ => unreachable!(),
    };
    put(
        &mut cert,
        "disturbance.mission.d",
        100.0,
        Sound::Lower,
        vec![dec(c, kap, 0.0, None, Some(w))],
    );
    put(
        &mut cert,
        "disturbance.mission.theta",
        100.0,
        Sound::Lower,
        vec![],
    );
    let r = audit(&cert, &Inputs::new(&m, &p, m.controller));
    assert!(
        !r.valid,
        "accepted: tan u_req = 0 and a 100 m/s margin on a mission's funnel (no mission)"
    );
    assert!(
        mentions(&r, "figure u_req.tan.mission") && mentions(&r, "figure disturbance.mission.d")
    );
}

/// Regression (a second review, 2026-12-25): the level-set figures beside the invariance
/// claim with its decrease condition left inconclusive (no proof), for a car whose
/// decrease is refuted, audited valid (the claim itself inconclusive).
#[test]
fn regression_level_set_figures_with_an_unproved_decrease_are_invalid() {
    let (mut cert, m, p) = a_car_that_cannot_steer();
    cert.controller = None;
    cert.claim = clfcert_cert::Claim::Invariance;
    let need = cert.claim.required();
    cert.conditions.retain(|c| need.contains(&c.name));
    for c in &mut cert.conditions {
        if c.name == ConditionKind::Decrease {
            c.verdict = Verdict::Inconclusive;
            c.proof = Proof::None;
            c.margin = None;
            c.witness = None;
            c.counterexample = None;
        }
    }
    cert.verdict = Verdict::Inconclusive;
    let r = audit(&cert, &Inputs::new(&m, &p, None));
    assert!(
        !r.valid,
        "accepted: region-of-attraction figures without a decrease proof"
    );
    assert!(mentions(
        &r,
        "figure roa.d.max: the figure rests on the decrease and roa"
    ));
}

/// Regression (a fifth review, 2026-12-25): figures that are true but named for what they
/// are not were accepted: a second `beta_star` (which one the sets rest on is then
/// unclear), the ROA's extents under the name of a mission's funnel in a certificate
/// without a mission, and Prop. 1's limit on A named for `analyze --level`'s set.
#[test]
fn regression_figures_named_for_what_they_are_not_are_invalid() {
    let (cert, m, p) = trained_analysis();
    let inputs = Inputs::new(&m, &p, m.controller);
    let named = |from: &str, to: &str| {
        let mut f = cert
            .figures
            .iter()
            .find(|f| f.name == from)
            .unwrap()
            .clone();
        f.name = to.into();
        f
    };
    let mut twice = cert.clone();
    twice.figures.push(named("beta_star", "beta_star"));
    let mut funnel = cert.clone();
    for end in ["d.min", "d.max", "theta.min", "theta.max"] {
        funnel
            .figures
            .push(named(&format!("roa.{end}"), &format!("mission.{end}")));
    }
    let mut level = cert.clone();
    level
        .figures
        .push(named("curvature.paper.A", "curvature.paper.level"));
    for (what, c, name, why) in [
        ("two beta_star", twice, "beta_star", "listed more than once"),
        (
            "mission extents",
            funnel,
            "mission.d.max",
            "without a mission",
        ),
        (
            "paper.level",
            level,
            "curvature.paper.level",
            "unknown figure",
        ),
    ] {
        let r = audit(&c, &inputs);
        assert!(!r.valid, "{what} audited valid");
        assert!(
            mentions(&r, &format!("figure {name}: ")) && mentions(&r, why),
            "{what}: {:?}",
            r.problems
        );
    }
}
