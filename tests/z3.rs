//! z3 in the proof: residual boxes, thin slivers, exact ReLU decisions, certificates that
//! replay, cross-checks and the z3-only engine, proofs split into shards.
mod common;

use clfcert::bnb::{Budget, Silent};
use clfcert::certify::{Engine, Options, certify};
use clfcert::conditions::Setup;
use clfcert::residual::Z3Options;
use clfcert::smt::replay::Z3Replay;
use clfcert_cert::ConditionKind::{self, *};
use clfcert_cert::verdict::Verdict;
use clfcert_cert::{Method, Proof};
use clfcert_check::{Inputs, audit};
use clfcert_core::network::Evaluate;
use clfcert_input::activation::Activation;
use clfcert_input::network::Network;
use common::*;
use std::process::Command;

/// The shipped 2-6-1 violates the decrease condition in a small pocket around the origin
/// whose outermost point lies at radius ≈ 0.01874569 (found with clfcert itself; the
/// thresholds below were located by bisection on r_in and sit on either side of it).
const R_IN_Z3_CLOSES: f64 = 0.018745703125;
const R_IN_SLIVER: f64 = 0.0187455078125;

fn opts(z3: bool) -> Options {
    Options {
        budget: Budget::default(),
        z3: z3.then(Z3Options::default),
        ..Options::new(vec![Decrease])
    }
}

fn setup_with_r_in(r_in: f64) -> (clfcert_input::model::Model, Setup) {
    let m = shipped("paper_car_2x6.json");
    let mut p = paper();
    p.r_in = r_in;
    let s = Setup::new(m.network.clone(), p.validated().unwrap(), None);
    (m, s)
}

#[test]
fn z3_closes_residual_boxes_that_intervals_cannot() {
    let (m, s) = setup_with_r_in(R_IN_Z3_CLOSES);
    // Intervals alone: the boxes crossing the inner circle near the pocket contain violating
    // points of the inner disc; at the minimum width they stay open.
    let o = certify(&s, &opts(false), &Silent);
    let d = o.get(Decrease).unwrap();
    assert_eq!(
        d.verdict,
        Verdict::Inconclusive,
        "if intervals alone now certify this, move R_IN_Z3_CLOSES closer"
    );
    assert!(!d.open_boxes().is_empty());
    // With z3: the exact circle excludes the inner disc and the query is unsat.
    let o = certify(&s, &opts(true), &Silent);
    let d = o.get(Decrease).unwrap();
    assert_eq!(d.verdict, Verdict::Certified, "{:?}", d.z3);
    assert!(d.z3.closed >= 1 && d.z3.sat_confirmed == 0);
    // The certificate replays: plain audit cannot check the z3 leaves, --with-z3 can.
    let cert = clfcert::certificate::build(&m, &s, &o);
    let text = cert.to_json();
    let back = clfcert_input::certificate::parse_certificate(std::path::Path::new("c.json"), &text)
        .unwrap();
    let plain = audit(&back, &Inputs::new(&m, &s.params, None));
    assert!(!plain.valid && plain.smt_unchecked >= 1);
    assert!(
        plain.problems.is_empty() && plain.conditions.iter().all(|c| c.problems.is_empty()),
        "{:?} {:?}",
        plain.problems,
        plain
            .conditions
            .iter()
            .flat_map(|c| c.problems.clone())
            .collect::<Vec<_>>()
    );
    let full = audit(
        &back,
        &Inputs::new(&m, &s.params, None).with_smt(&Z3Replay::new(&m, &s.params, None, 20_000)),
    );
    assert!(
        full.valid,
        "{:?}",
        full.conditions
            .iter()
            .flat_map(|c| c.problems.clone())
            .collect::<Vec<_>>()
    );
    // A stored query replaced by a trivially unsatisfiable one is caught.
    let mut forged = back.clone();
    if let Proof::Cover { cover } = &mut forged.conditions[0].proof {
        let leaf = cover
            .leaves
            .iter_mut()
            .find(|l| l.by == Method::Smt)
            .unwrap();
        leaf.smt[0] = "(assert false)\n(check-sat)\n".into();
    }
    let r = audit(
        &forged,
        &Inputs::new(&m, &s.params, None).with_smt(&Z3Replay::new(&m, &s.params, None, 20_000)),
    );
    assert!(
        !r.valid
            && r.conditions[0]
                .problems
                .iter()
                .any(|p| p.to_string().contains("stored query"))
    );
}

#[test]
fn a_counterexample_in_a_thin_sliver_by_the_inner_circle_is_found_and_rechecked() {
    let (m, s) = setup_with_r_in(R_IN_SLIVER);
    assert_eq!(
        certify(&s, &opts(false), &Silent)
            .get(Decrease)
            .unwrap()
            .verdict,
        Verdict::Inconclusive
    );
    let o = certify(&s, &opts(true), &Silent);
    let d = o.get(Decrease).unwrap();
    assert_eq!(d.verdict, Verdict::Refuted);
    let c = d.counterexample.as_ref().unwrap();
    let r = c.state[0].hypot(c.state[1]);
    assert!(
        (R_IN_SLIVER..R_IN_SLIVER * (1.0 + 1e-4)).contains(&r),
        "in the sliver: |x| = {r}"
    );
    // Re-evaluated in MPFR at 256 bits, independently of both engines.
    let dt = mp::decrease_tilde(&m.network, c.state, 0.0, s.params.max_steer, 0.3);
    assert!(dt >= 0, "MPFR: D~ = {}", dt.to_f64());
    // The refuted certificate audits (its counterexample re-checked).
    let cert = clfcert::certificate::build(&m, &s, &o);
    assert!(audit(&cert, &Inputs::new(&m, &s.params, None)).valid);
}

fn relu(weights: Vec<f64>, bias: Vec<f64>, out: Vec<f64>) -> Network {
    Network::new(vec![
        layer(2, weights, bias, Activation::Relu),
        layer(out.len(), out, vec![0.0], Activation::Identity),
    ])
    .unwrap()
}

fn decide(net: &Network, conds: &[ConditionKind]) -> clfcert::certify::Outcome {
    let s = Setup::new(net.clone(), paper(), None);
    // A coarse minimum width: the kink lines reach it quickly, so z3 sees their boxes.
    let o = Options {
        budget: Budget {
            max_boxes: 200_000,
            min_width: 0.02,
            deadline: None,
            ..Budget::default()
        },
        z3: Some(Z3Options {
            timeout_ms: 5_000,
            depth: 1,
            ..Z3Options::default()
        }),
        ..Options::new(conds.to_vec())
    };
    certify(&s, &o, &Silent)
}

/// Hand-built Relu networks with known answers, decided with z3 on.
#[test]
fn relu_networks_with_known_answers() {
    // V = |d| + |θ|: fails exactly on the kink θ = 0 (no steering works for every
    // generalized gradient). z3 sees the violation on the kink; it must never be certified.
    let v = relu(
        vec![1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0],
        vec![0.0; 4],
        vec![1.0; 4],
    );
    let o = decide(&v, &[Decrease, Positivity]);
    assert_ne!(o.get(Decrease).unwrap().verdict, Verdict::Certified);
    assert!(
        o.get(Decrease).unwrap().z3.sat_unconfirmed > 0,
        "z3 found the kink violations"
    );
    assert_eq!(o.get(Positivity).unwrap().verdict, Verdict::Certified);
    // V = |d| + 3(θ + 2): kinks only at d = 0, where V_θ = 3 keeps D̃ < 0: certified.
    let v = relu(
        vec![1.0, 0.0, -1.0, 0.0, 0.0, 1.0],
        vec![0.0, 0.0, 2.0],
        vec![1.0, 1.0, 3.0],
    );
    assert_eq!(
        decide(&v, &[Decrease]).get(Decrease).unwrap().verdict,
        Verdict::Certified
    );
    // V = 6(d + 2) + (θ + 2): D̃ = 6 sin θ − 1/0.3 > 0 for θ > 0.589: refuted.
    let v = relu(vec![1.0, 0.0, 0.0, 1.0], vec![2.0, 2.0], vec![6.0, 1.0]);
    assert_eq!(
        decide(&v, &[Decrease]).get(Decrease).unwrap().verdict,
        Verdict::Refuted
    );
    // V = relu(θ) − relu(θ) + 0.5(θ + 5) + 0·…: intervals see V_θ ∈ [−0.5, 1.5] on the kink
    // and cannot close it; the truth (V_θ = 0.5) is certifiable but the per-neuron Clarke
    // encoding also admits −0.5, so z3 leaves it open too: never certified wrongly.
    let v = relu(
        vec![0.0, 1.0, 0.0, 1.0, 0.0, 1.0],
        vec![0.0, 0.0, 5.0],
        vec![1.0, -1.0, 0.5],
    );
    assert_ne!(
        decide(&v, &[Decrease]).get(Decrease).unwrap().verdict,
        Verdict::Refuted
    );
}

#[test]
fn cross_check_agrees_and_the_z3_engine_does_not_contradict_intervals() {
    let m = shipped("paper_car_2x6.json");
    let s = Setup::new(m.network.clone(), paper(), None);
    let o = certify(
        &s,
        &Options {
            cross_check: 12,
            ..Options::new(vec![Decrease, Positivity])
        },
        &Silent,
    );
    for c in &o.conditions {
        let x = c.cross_check.as_ref().unwrap();
        assert_eq!(x.checked, 12);
        assert!(x.disagreements.is_empty());
        assert!(x.agreed > 0, "{:?}", x);
    }
    // The z3-only engine on the same model: whatever it decides must agree with intervals.
    let z = certify(
        &s,
        &Options {
            engine: Engine::Z3 { depth: 6 },
            ..Options::new(vec![Decrease, Positivity])
        },
        &Silent,
    );
    for c in &z.conditions {
        assert_ne!(c.verdict, Verdict::Refuted, "{:?}", c.kind);
        assert!(c.z3.queries > 0);
    }
    // And on a refutable variant both engines refute.
    let mut p = paper();
    p.max_steer = 0.3;
    let s = Setup::new(m.network.clone(), p, None);
    let z = certify(
        &s,
        &Options {
            engine: Engine::Z3 { depth: 4 },
            ..Options::new(vec![Decrease])
        },
        &Silent,
    );
    assert_eq!(z.verdict, Verdict::Refuted);
}

/// The soundness campaign of the certify issue around the pocket, with z3 on: mutants whose
/// residual boxes go to z3 (r_in in the window where intervals alone are inconclusive, the
/// output bias nudged). No certified mutant may have a violating sample, and every
/// counterexample must hold in MPFR.
#[test]
fn soundness_campaign_with_z3_on_residual_boxes() {
    use clfcert_core::activation::Order;
    use clfcert_core::arith::F64;
    use clfcert_core::dynamics::{Frenet, decrease_tilde};
    let base = shipped("paper_car_2x6.json").network;
    let mut used_z3 = 0;
    let mut counts = [0usize; 3];
    for i in 0..24 {
        let mut p = paper();
        p.r_in = 0.018744 + 0.000002 * (i / 2) as f64 / 12.0;
        let nudge = if i % 2 == 0 { 0.0 } else { 1e-9 };
        let mut layers = base.layers().to_vec();
        layers[1].bias[0] += nudge;
        let net = Network::new(layers).unwrap();
        let s = Setup::new(net.clone(), p.clone(), None);
        let o = certify(&s, &opts(true), &Silent);
        let d = o.get(Decrease).unwrap();
        used_z3 += (d.z3.queries > 0) as usize;
        counts[d.verdict as usize] += 1;
        match d.verdict {
            Verdict::Certified => {
                // Dense polar samples of the band next to the inner circle, where the pocket is.
                let mut ws = clfcert_core::network::Workspace::new(&net, 0.0);
                for j in 0..4000 {
                    let phi = -0.9 + 0.5 * j as f64 / 4000.0;
                    for k in 0..40 {
                        let r = p.r_in * (1.0 + 1e-12 + 1e-7 * k as f64);
                        let x = [r * phi.cos(), r * phi.sin()];
                        let g = net.eval(&mut F64, x, Order::Gradient, &mut ws).g;
                        let dt = decrease_tilde(
                            &mut F64,
                            &g,
                            &Frenet::new(&mut F64, &x[0], &x[1]),
                            0.0,
                            &(p.max_steer.tan() / 0.3),
                            None,
                        );
                        assert!(dt < 0.0, "mutant {i} certified but D >= 0 at {x:?}");
                    }
                }
            }
            Verdict::Refuted => {
                let c = d.counterexample.as_ref().unwrap();
                assert!(
                    mp::decrease_tilde(&net, c.state, 0.0, p.max_steer, 0.3) >= 0,
                    "mutant {i}: bad counterexample"
                );
            }
            Verdict::Inconclusive => {}
        }
    }
    println!(
        "z3 campaign: certified {}, inconclusive {}, refuted {}; z3 used in {used_z3} of 24",
        counts[0], counts[1], counts[2]
    );
    assert!(used_z3 >= 8, "the campaign must exercise z3");
}

use common::clfcert;

/// The file of shard part k in `dir`.
fn part_file(dir: &tempfile::TempDir, k: u32) -> String {
    dir.path()
        .join(format!("p{k}.json"))
        .to_string_lossy()
        .into_owned()
}

#[test]
fn shards_merge_into_a_certificate_that_audits() {
    let dir = tempfile::tempdir().unwrap();
    let part = |k: u32| part_file(&dir, k);
    let m = "certificates/paper_car_2x6.json";
    let car = "certificates/paper_car.toml";
    for k in 1..=3 {
        let o = clfcert(&[
            "certify",
            m,
            "--vehicle",
            car,
            "-q",
            "--shard",
            &format!("{k}/3"),
            "--certificate",
            &part(k),
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        // A part audits as a partial certificate.
        assert_eq!(
            clfcert(&["audit", &part(k), "--model", m, "--vehicle", car])
                .status
                .code(),
            Some(0)
        );
    }
    let whole = dir.path().join("whole.json").to_string_lossy().into_owned();
    let o = clfcert(&["merge", &part(3), &part(1), &part(2), "-o", &whole]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let a = clfcert(&["audit", &whole, "--model", m, "--vehicle", car]);
    assert_eq!(
        a.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&a.stdout)
    );
    let c = clfcert_input::certificate::load_certificate(std::path::Path::new(&whole)).unwrap();
    assert!(c.shard.is_none() && c.verdict == Verdict::Certified);
    // A missing part.
    let o = clfcert(&["merge", &part(1), &part(3), "-o", &whole]);
    assert_eq!(o.status.code(), Some(65));
    assert!(String::from_utf8_lossy(&o.stderr).contains("parts 2 of 3 are missing"));
    // A part twice.
    let o = clfcert(&["merge", &part(1), &part(1), &part(3), "-o", &whole]);
    assert_eq!(o.status.code(), Some(65));
    // A part from another model.
    let other = dir.path().join("other.json").to_string_lossy().into_owned();
    clfcert(&[
        "certify",
        "certificates/paper_car_2x16x16.json",
        "--vehicle",
        car,
        "-q",
        "--shard",
        "2/3",
        "--certificate",
        &other,
    ]);
    let o = clfcert(&["merge", &part(1), &other, &part(3), "-o", &whole]);
    assert_eq!(o.status.code(), Some(65));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another model"));
    // A whole certificate is not a part.
    let o = clfcert(&[
        "merge",
        "certificates/paper_car_2x6.cert.json",
        "-o",
        &whole,
    ]);
    assert_eq!(o.status.code(), Some(65));
    // The local runner script does the same end to end.
    let out = dir.path().join("local.json").to_string_lossy().into_owned();
    let o = Command::new("scripts/shards/local.sh")
        .args(["2", m, car, &out])
        .env("CLFCERT", env!("CARGO_BIN_EXE_clfcert"))
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// A margin end decided by leaves z3 closed is the strict level itself: reported as open
/// (`open_end`, `< 0 strict (z3)`), never as a closed 0.0; an interval-closed one is not.
#[test]
fn a_margin_end_z3_proved_strictly_is_reported_open() {
    let run = |extra: &[&str]| {
        let mut a = vec![
            "certify",
            "certificates/paper_car_2x6.json",
            "--vehicle",
            "certificates/paper_car.toml",
            "--conditions",
            "decrease",
        ];
        a.extend_from_slice(extra);
        clfcert(&a)
    };
    let r_in = R_IN_Z3_CLOSES.to_string();
    let o = run(&["--r-in", &r_in, "--json"]);
    assert_eq!(o.status.code(), Some(0));
    let r: clfcert::report::CertifyReport = serde_json::from_slice(&o.stdout).unwrap();
    let d = &r.conditions[0];
    assert!(d.z3.closed > 0);
    assert_eq!(d.margin.unwrap()[1], 0.0);
    assert_eq!(d.open_end, Some(clfcert::report::End::Hi));
    let table = String::from_utf8_lossy(&run(&["--r-in", &r_in]).stdout).to_string();
    assert!(table.contains("< 0 strict (z3)"), "{table}");
    // Closed by intervals alone: a closed negative end, no flag.
    let o = run(&["--json"]);
    let r: clfcert::report::CertifyReport = serde_json::from_slice(&o.stdout).unwrap();
    assert!(r.conditions[0].margin.unwrap()[1] < 0.0);
    assert_eq!(r.conditions[0].open_end, None);
}

/// z3 on the robust decrease (docs/math.md, "Disturbance"): the query of a small box around
/// a state where the decrease holds nominally but fails under a disturbance is `sat` with
/// the disturbance and `unsat` without it; and a box the intervals close under the
/// disturbance is `unsat` too. A query without a disturbance is the same text as before.
#[test]
fn z3_encodes_the_robust_decrease() {
    use clfcert::smt::encode::{Claim, query};
    use clfcert::smt::{Answer, solve};
    use clfcert_cert::{Box2, Disturbance, Range};
    let m = shipped("trained_2x6.json");
    let plain = paper();
    let with = |w: Disturbance| {
        let mut p = plain.clone();
        p.disturbance = Some(w);
        Setup::new(m.network.clone(), p.validated().unwrap(), None)
    };
    let nominal = Setup::new(m.network.clone(), plain.clone(), None);
    // The state refuting the margin of trained_2x6 on A (tests/disturbance.rs), with a
    // disturbance twice the margin: (0.061 of (v, v·T/L)) × 2.
    let x = [-0.190430, 0.061127];
    let strong = with(Disturbance {
        d: 0.061,
        theta: 0.2033,
    });
    let around = |c: f64| Range {
        lo: c - 1e-4,
        hi: c + 1e-4,
    };
    let b = Box2 {
        d: around(x[0]),
        t: around(x[1]),
    };
    let shape = nominal.region;
    let ask = |s: &Setup| {
        solve(
            &query(s, shape, &b, Claim::Decrease { kappa: 0.0 }).unwrap(),
            20_000,
        )
    };
    assert!(matches!(ask(&strong), Answer::Sat { .. }));
    assert!(matches!(ask(&nominal), Answer::Unsat));
    // Far from the margin's state, a small disturbance is proved by z3 as by intervals.
    let weak = with(Disturbance {
        d: 0.003,
        theta: 0.01,
    });
    let far = Box2 {
        d: Range { lo: 0.5, hi: 0.51 },
        t: Range { lo: 0.3, hi: 0.31 },
    };
    let q = query(&weak, shape, &far, Claim::Decrease { kappa: 0.0 }).unwrap();
    assert!(q.contains("wd") && q.contains("wt"));
    assert!(matches!(solve(&q, 20_000), Answer::Unsat));
    let q0 = query(&nominal, shape, &far, Claim::Decrease { kappa: 0.0 }).unwrap();
    assert!(!q0.contains("wd") && !q0.contains("wt"));
}

/// Regression (review of 0c891f6): with the intervals first, a part that its intervals
/// proved skipped the float search, so at κ = 1.1 (where decrease fails in parts 3 and 4
/// only) parts 1 and 2 came out certified and `merge` refused the parts. Every part now
/// searches the whole set first, refutes, and the parts merge into a refuted certificate.
#[test]
fn regression_every_shard_refutes_a_condition_that_fails_in_one_part() {
    let dir = tempfile::tempdir().unwrap();
    let part = |k: u32| part_file(&dir, k);
    let (m, car) = (
        "certificates/paper_car_2x6.json",
        "certificates/paper_car.toml",
    );
    for k in 1..=4 {
        let o = clfcert(&[
            "certify",
            m,
            "--vehicle",
            car,
            "--curvature",
            "1.1",
            "--conditions",
            "decrease",
            "-q",
            "--shard",
            &format!("{k}/4"),
            "--certificate",
            &part(k),
        ]);
        assert_eq!(
            o.status.code(),
            Some(1),
            "part {k}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let whole = dir.path().join("whole.json").to_string_lossy().into_owned();
    let o = clfcert(&[
        "merge",
        &part(1),
        &part(2),
        &part(3),
        &part(4),
        "-o",
        &whole,
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let c = clfcert_input::certificate::load_certificate(std::path::Path::new(&whole)).unwrap();
    assert_eq!(c.verdict, Verdict::Refuted);
}
