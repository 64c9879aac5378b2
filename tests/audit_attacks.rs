//! Regression tests from an adversarial review of the independent checker: each was a
//! tampered certificate that audited valid (or a valid one that it rejected, or a panic),
//! and each must now be caught (or accepted, or an error).
mod common;

use clfcert::mission::{self, Options};
use clfcert_cert::{
    Certificate, Claim, ConditionKind, Cover, FigureClaim, Leaf, Method, Proof, Shard, Verdict,
};
use clfcert_check::{AuditReport, Inputs, audit};
use clfcert_input::path::files::{load, parse_toml};
use std::path::Path;

const CAR: &str = "certificates/paper_car.toml";
const BODY: &str = "certificates/paper_car_body.toml";

fn fixture(vehicle: &str) -> &'static common::MissionBase {
    common::mission_base(vehicle)
}

fn certify_mission(
    vehicle: &str,
    path: &clfcert_input::path::Path,
    car: Option<clfcert_cert::Pose>,
    dt: Option<f64>,
) -> Option<Certificate> {
    let f = fixture(vehicle);
    let m = common::shipped("paper_car_2x6.json");
    // The checker's attacks: no monitor start (the straight start leaves it no room).
    let opts = Options {
        dt,
        monitor: None,
        ..Options::default()
    };
    mission::check(&f.setup, &f.base, path, car, &opts).certificate(&m, &f.setup, &f.base)
}

fn shipped_mission(
    vehicle: &str,
    file: &str,
    dt: Option<f64>,
) -> (Certificate, clfcert_input::path::Path) {
    let l = load(&common::path(file)).unwrap();
    let cert = certify_mission(vehicle, &l.path, l.car, dt).expect("a certified mission");
    (cert, l.path)
}

fn check(vehicle: &str, cert: &Certificate, path: &clfcert_input::path::Path) -> AuditReport {
    let f = fixture(vehicle);
    let m = common::shipped("paper_car_2x6.json");
    audit(
        cert,
        &Inputs::new(&m, &f.setup.params, None).with_path(path),
    )
}

fn mentions(r: &AuditReport, what: &str) -> bool {
    r.all_problems().any(|p| p.to_string().contains(what))
}

/// A `vehicle`-limit mission rests on the model's own decrease proof: with that condition
/// deleted (and the claim edited to match) the mission section must not check.
#[test]
fn regression_vehicle_limit_mission_without_decrease_is_invalid() {
    let (mut cert, path) = shipped_mission(CAR, "paths/straight.toml", None);
    assert_eq!(cert.mission.as_ref().unwrap().limit.kind, "vehicle");
    assert!(check(CAR, &cert, &path).valid);
    cert.conditions
        .retain(|c| c.name != ConditionKind::Decrease);
    cert.claim = Claim::Conditions(vec![ConditionKind::Positivity, ConditionKind::Roa]);
    let r = check(CAR, &cert, &path);
    assert!(!r.valid && !r.claim_holds);
    assert!(mentions(
        &r,
        "a mission needs the invariance claim certified"
    ));
}

#[test]
fn regression_mission_with_an_open_decrease_is_invalid() {
    let (mut cert, path) = shipped_mission(CAR, "paths/straight.toml", None);
    let c = cert
        .conditions
        .iter_mut()
        .find(|c| c.name == ConditionKind::Decrease)
        .unwrap();
    c.verdict = Verdict::Inconclusive;
    c.margin = None;
    if let Proof::Cover { cover } = &mut c.proof {
        for l in cover.leaves.iter_mut() {
            l.by = Method::Open;
            l.bound = None;
        }
    }
    cert.verdict = Verdict::Inconclusive;
    let r = check(CAR, &cert, &path);
    assert!(!r.valid);
    assert!(mentions(&r, "with verdict inconclusive"));
}

/// A negative sampling period gave a negative ε and let c_m fall below V at the start.
#[test]
fn regression_negative_sampling_period_is_invalid() {
    let (mut cert, path) = shipped_mission(BODY, "paths/avoidance.toml", Some(0.00015));
    assert!(check(BODY, &cert, &path).valid);
    let s = cert.mission.as_mut().unwrap().sampling.as_mut().unwrap();
    s.dt = -0.02;
    s.epsilon = -0.0632;
    let r = check(BODY, &cert, &path);
    assert!(!r.valid);
    assert!(mentions(&r, "must be positive and finite"));
    let s = cert.mission.as_mut().unwrap().sampling.as_mut().unwrap();
    (s.dt, s.epsilon) = (0.00015, -1e-9);
    assert!(!check(BODY, &cert, &path).valid);
}

fn one_shard_leaf(root: clfcert_cert::Box2) -> Cover {
    Cover {
        root,
        splits: ".".into(),
        leaves: vec![Leaf {
            b: root,
            by: Method::Shard,
            bound: None,
            smt: vec![],
        }],
    }
}

/// In a partial certificate a `shard` leaf was excused anywhere, figures included.
#[test]
fn regression_shard_leaves_must_be_initial_boxes_of_other_parts() {
    let (mut cert, path) = shipped_mission(CAR, "paths/straight.toml", None);
    cert.shard = Some(Shard::new(1, 2));
    let f = cert
        .figures
        .iter_mut()
        .find(|f| f.name == "mission.d.max")
        .unwrap();
    let mut root = f.proofs[0].cover.root;
    root.d.lo = 0.05;
    f.proofs[0].cover = one_shard_leaf(root);
    f.value = [0.0, 0.05];
    cert.mission.as_mut().unwrap().left = 0.05;
    for c in cert.conditions.iter_mut() {
        if let Proof::Cover { cover } = &mut c.proof {
            *cover = one_shard_leaf(cover.root);
        }
    }
    let r = check(CAR, &cert, &path);
    assert!(!r.valid && !r.claim_holds);
    assert!(mentions(&r, "not an initial box another part owns"));
    assert!(mentions(&r, "carries no figures"));
    assert!(mentions(&r, "carries no mission"));
}

/// Part 2 of 3 of the paper's 2-6-1 invariance proof, and the model.
fn honest_shard() -> (Certificate, clfcert_input::model::Model) {
    let m = common::shipped("paper_car_2x6.json");
    let f = fixture(CAR);
    let opts = clfcert::certify::Options {
        shard: Some(Shard::new(2, 3)),
        ..clfcert::certify::Options::new(Claim::Invariance)
    };
    let o = clfcert::certify::certify(&f.setup, &opts, &clfcert::bnb::Silent);
    (clfcert::certificate::build(&m, &f.setup, &o), m)
}

/// An honest partial certificate still audits valid; its shard leaves moved to a box the
/// part owns do not.
#[test]
fn regression_an_honest_shard_audits_and_a_moved_shard_leaf_does_not() {
    let (cert, m) = honest_shard();
    let inputs = Inputs::new(&m, &fixture(CAR).setup.params, None);
    let r = audit(&cert, &inputs);
    assert!(r.valid && r.partial && !r.claim_holds, "{:?}", r.problems);
    // Close a shard leaf's neighbour owned by this part as if it were another part's.
    let mut bad = cert.clone();
    let Proof::Cover { cover } = &mut bad.conditions[0].proof else {
        panic!("decrease has a cover")
    };
    let owned = cover
        .leaves
        .iter()
        .position(|l| l.by.closes())
        .expect("a closed leaf");
    cover.leaves[owned].by = Method::Shard;
    assert!(!audit(&bad, &inputs).valid);
}

/// Regression (a review, 2026-12-25): a shard's numbers were not checked. With `count` 0
/// the audit divided by zero and panicked; with `depth` 0 one `shard` leaf, the whole
/// domain, was "left to another part". Each is now a problem of the claim, and such a
/// shard excuses no leaf.
#[test]
fn regression_a_shard_that_no_split_makes_is_a_problem_not_a_panic() {
    let (cert, m) = honest_shard();
    let inputs = Inputs::new(&m, &fixture(CAR).setup.params, None);
    assert!(audit(&cert, &inputs).valid);
    type Edit = (&'static str, fn(&mut Shard));
    let edits: [Edit; 4] = [
        ("no parts", |s| s.count = 0),
        ("part 0", |s| s.index = 0),
        ("part 4 of 3", |s| s.index = 4),
        ("depth 0", |s| s.depth = 0),
    ];
    for (what, edit) in edits {
        let mut c = cert.clone();
        edit(c.shard.as_mut().unwrap());
        let r = audit(&c, &inputs);
        assert!(
            !r.valid && mentions(&r, "shard: "),
            "{what}: {:?}",
            r.problems
        );
    }
    // Depth 0: the whole domain one shard leaf, which part 2 does not own.
    let mut c = cert.clone();
    c.shard.as_mut().unwrap().depth = 0;
    for k in c.conditions.iter_mut() {
        if let Proof::Cover { cover } = &mut k.proof {
            *cover = one_shard_leaf(cover.root);
        }
    }
    assert!(!audit(&c, &inputs).valid);
}

/// Far from the origin the path's evaluation error exceeds the fixed 1e-7 widening of the
/// start box; the checker counted it twice and rejected certificates the prover made. Both
/// now account it, so the prover's certificate audits valid.
#[test]
fn regression_far_from_origin_start_box_is_accepted() {
    for (name, text) in [
        (
            "line_far.toml",
            "[start]\nx = 600000.0\ny = 0.0\nheading = 0.0\n[car]\nx = 600000.0\ny = 0.05\nheading = 0.1\n[[segment]]\ntype = \"line\"\nlength = 30.0\n",
        ),
        (
            "clothoid_far.toml",
            "[start]\nx = 3000.0\ny = 0.0\nheading = 0.0\n[car]\nx = 3000.0\ny = 0.05\nheading = 0.1\n[[segment]]\ntype = \"clothoid\"\nk0 = 0.0\nk1 = 0.002\nlength = 1000.0\n",
        ),
    ] {
        let l = parse_toml(Path::new(name), text).unwrap();
        let seg = &l.path.segments[0];
        let start = clfcert_core::path::truth::Start::exact(seg.start);
        let off = clfcert_core::path::truth::at(seg, &start, seg.length).offset(&seg.end());
        assert!(
            seg.start.x >= 3000.0 && off.pos > 1e-12,
            "{name}: not a far case ({off:?})"
        );
        let cert = certify_mission(CAR, &l.path, l.car, None).expect("certified by the prover");
        let r = check(CAR, &cert, &l.path);
        assert!(
            r.valid,
            "{name}: {:?}",
            r.all_problems().collect::<Vec<_>>()
        );
    }
}

/// A figure's cover root with lo > hi (reachable through the library, not through JSON)
/// made `audit` panic in the midpoint's clamp; it is a problem now.
#[test]
fn regression_figure_root_with_lo_above_hi_is_a_problem_not_a_panic() {
    let (mut cert, path) = shipped_mission(CAR, "paths/straight.toml", None);
    let f = cert
        .figures
        .iter_mut()
        .find(|f| f.name == "mission.d.max")
        .unwrap();
    let r0 = &mut f.proofs[0].cover.root;
    (r0.d.lo, r0.d.hi) = (r0.d.hi, r0.d.lo);
    let r = check(CAR, &cert, &path);
    assert!(!r.valid && mentions(&r, "has lo > hi"));
}

/// A large arc radius made R (sin(h + φ) − sin h) lose R·ulp, beyond the stated error of
/// the path's evaluation. The chord form keeps the binary64 positions close, the
/// enclosures of the true points (`path::truth`) hold the exact ones (MPFR, 256 bits) and
/// stay tight, and radii past 1000 km are refused.
#[test]
fn regression_large_radius_arc_positions_are_within_their_bound() {
    use clfcert_core::path::truth;
    use rug::Float;
    let exact = |x0: f64, y0: f64, h: f64, r: f64, u: f64| {
        let f = |x: f64| Float::with_val(256, x);
        let phi = f(u) / f(r);
        let (s0, c0) = (f(h).sin(), f(h).cos());
        let hp = f(h) + &phi;
        let x = f(x0) + f(r) * (hp.clone().sin() - s0);
        let y = f(y0) - f(r) * (hp.cos() - c0);
        (x, y)
    };
    for (r, angle, h) in [
        (1e6, 5e-4, 0.3),
        (-1e6, 1e-3, -1.2),
        (250.0, 3.0, 2.0),
        (0.5, 5.0, 0.0),
    ] {
        let text = format!(
            "[start]\nx = 1000.0\ny = -20.0\nheading = {h}\n[[segment]]\ntype = \"arc\"\nradius = {r}\nangle = {angle}\n"
        );
        let l = parse_toml(Path::new("arc.toml"), &text).unwrap();
        let seg = &l.path.segments[0];
        let chain = seg.chain();
        let start = truth::Start::exact(seg.start);
        for ((u, p), off) in chain.iter().zip(truth::offsets(seg, &start, &chain)) {
            let (x, y) = exact(1000.0, -20.0, h, r, *u);
            let t = truth::at(seg, &start, *u);
            let inside = |i: clfcert_core::arith::Ivl, v: &Float| *v >= i.lo && *v <= i.hi;
            assert!(
                inside(t.p[0], &x) && inside(t.p[1], &y),
                "R = {r}: at u = {u} the true point is outside {:?}",
                t.p
            );
            let e = (p.x - x.to_f64()).hypot(p.y - y.to_f64());
            assert!(
                e <= off.pos && off.pos < 1e-9,
                "R = {r}: at u = {u} the error {e}, the bound {}",
                off.pos
            );
        }
    }
    let text = "[start]\nx = 0.0\ny = 0.0\nheading = 0.0\n[[segment]]\ntype = \"arc\"\nradius = 1e9\nangle = 1e-4\n";
    let e = parse_toml(Path::new("huge.toml"), text)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("a larger radius is a line"), "{e}");
}

/// Regression (a review, 2026-12-25): a figure that takes its d-range from a set's extents
/// (`curvature.direct.roa`, and Prop. 1's `curvature.{paper,exact}.roa` through
/// `u_req.tan.roa`) had its proof's cap checked only to lie below β*, not to be the level
/// the extents are proved at. Capped 0.01 lower, the proof covers a smaller set than the
/// one the figure is named for, and the certificate audited valid.
#[test]
fn regression_a_figure_capped_at_another_level_than_its_sets_extents_is_invalid() {
    let root = common::root().join("certificates");
    let m = clfcert_input::model::load_model(&root.join("trained_2x6.json")).unwrap();
    let p = clfcert_input::vehicle::load_vehicle(&root.join("trained_2x6.toml")).unwrap();
    let cert =
        clfcert_input::certificate::load_certificate(&root.join("trained_2x6.cert.json")).unwrap();
    let inputs = Inputs::new(&m, &p, m.controller);
    assert!(audit(&cert, &inputs).valid);
    for (name, fails) in [
        ("curvature.direct.roa", "curvature.direct.roa"),
        ("u_req.tan.roa", "curvature.exact.roa"),
    ] {
        let mut c = cert.clone();
        let f = c.figures.iter_mut().find(|f| f.name == name).unwrap();
        let FigureClaim::Decrease { cap: Some(cap), .. } = &mut f.proofs[0].claim else {
            panic!("{name}: not a capped decrease proof")
        };
        *cap -= 0.01;
        let r = audit(&c, &inputs);
        assert!(!r.valid, "{name} capped at another level audited valid");
        assert!(
            mentions(&r, fails) && mentions(&r, "at the level of"),
            "{name}: {:?}",
            r.all_problems().map(|p| p.to_string()).collect::<Vec<_>>()
        );
    }
}
