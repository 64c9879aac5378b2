//! The checker: every edit of a certificate, model or vehicle file is caught or still
//! honestly verified; and prove → write → check with a fresh checker round-trips.
mod common;

use clfcert::certify::{Options, certify};
use clfcert::conditions::Setup;
use clfcert_cert::{Certificate, ConditionKind};
use clfcert_check::{Inputs, audit};
use clfcert_core::network::Evaluate;
use clfcert_input::activation::Activation;
use clfcert_input::model::parse_model;
use clfcert_input::network::Network;
use clfcert_input::vehicle::parse_vehicle;
use common::*;
use proptest::prelude::*;
use serde_json::Value;
use std::path::Path;

fn certificate_for(name: &str) -> (clfcert_input::model::Model, Setup, Certificate) {
    let m = shipped(name);
    let setup = Setup::new(m.network.clone(), paper(), m.controller);
    let o = certify(
        &setup,
        &Options::new(ConditionKind::ALL.to_vec()),
        &clfcert::bnb::Silent,
    );
    let c = clfcert::certificate::build(&m, &setup, &o);
    (m, setup, c)
}

/// JSON pointers of every number in a value.
fn numbers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Number(_) => out.push(at),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| numbers(x, format!("{at}/{i}"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| numbers(x, format!("{at}/{k}"), out)),
        _ => {}
    }
}

/// Max of D̃ (f64, dense grid) over a box ∩ A, or None when no sample lies in A.
fn sampled_max_d(net: &Network, b: [f64; 4]) -> Option<f64> {
    use clfcert_core::activation::Order;
    use clfcert_core::arith::F64;
    use clfcert_core::dynamics::{Frenet, decrease_tilde};
    let p = paper();
    let mut ws = clfcert_core::network::Workspace::new(net, 0.0);
    let mut best: Option<f64> = None;
    let n = if b[1] - b[0] > 1.0 { 300 } else { 24 };
    for i in 0..=n {
        for k in 0..=n {
            let x = [
                b[0] + (b[1] - b[0]) * i as f64 / n as f64,
                b[2] + (b[3] - b[2]) * k as f64 / n as f64,
            ];
            let r = x[0].hypot(x[1]);
            if r < p.r_in || r > p.r_out {
                continue;
            }
            let j = net.eval(&mut F64, x, Order::Gradient, &mut ws);
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let d = decrease_tilde(&mut F64, &j.g, &fx, 0.0, &(p.max_steer.tan() / 0.3), None);
            best = Some(best.map_or(d, |b: f64| b.max(d)));
        }
    }
    best
}

/// Min of V (f64, dense grid) over A.
fn annulus_min_v(net: &Network) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..=200 {
        for k in 0..=200 {
            let x = [-0.8 + 1.6 * i as f64 / 200.0, -0.8 + 1.6 * k as f64 / 200.0];
            let r = x[0].hypot(x[1]);
            if (0.2..=0.8).contains(&r) {
                best = best.min(net.value_f64(x));
            }
        }
    }
    best
}

#[test]
fn every_edit_is_caught_or_honestly_verified() {
    let (m, setup, cert) = certificate_for("paper_car_2x6.json");
    assert!(audit(&cert, &Inputs::new(&m, &setup.params, setup.controller)).valid);
    let base = serde_json::to_value(&cert).unwrap();
    let mut paths = Vec::new();
    numbers(&base, String::new(), &mut paths);
    // Every number outside the leaf lists, and a spread of the leaf numbers.
    let (leafy, other): (Vec<_>, Vec<_>) = paths
        .into_iter()
        .partition(|p| p.to_string().contains("/leaves/"));
    let mut chosen = other;
    chosen.extend(leafy.iter().step_by((leafy.len() / 300).max(1)).cloned());
    let (mut caught, mut honest) = (0, 0);
    let mut problems = Vec::new();
    for (n, at) in chosen.iter().enumerate() {
        let mut v = base.clone();
        let x = v.pointer(at).unwrap().as_f64().unwrap();
        let delta = (x.abs() * 1e-3).max(1e-6);
        let new = if n % 2 == 0 { x + delta } else { x - delta };
        *v.pointer_mut(at).unwrap() = serde_json::json!(new);
        let edited = match clfcert_input::certificate::parse_certificate(
            Path::new("c.json"),
            &v.to_string(),
        ) {
            Ok(c) => c,
            Err(_) => {
                caught += 1;
                continue;
            }
        };
        if !audit(&edited, &Inputs::new(&m, &setup.params, setup.controller)).valid {
            caught += 1;
            continue;
        }
        // Accepted: the edited claim must still be true.
        honest += 1;
        let ok = if at.ends_with("/bound") && at.contains("/conditions/0/") {
            let leaf = at.trim_end_matches("/bound");
            let b: Vec<f64> =
                serde_json::from_value(v.pointer(&format!("{leaf}/b")).unwrap().clone()).unwrap();
            sampled_max_d(&m.network, [b[0], b[1], b[2], b[3]]).is_none_or(|s| s <= new)
        } else if at.starts_with("/v0/") {
            let v0 = m.network.value_f64([0.0, 0.0]);
            let r = edited.v0;
            r[0] <= v0 && v0 <= r[1]
        } else if at == "/conditions/0/margin/1" {
            // Claim: max over A of v·D̃ <= new (v = 0.5).
            sampled_max_d(&m.network, [-0.8, 0.8, -0.8, 0.8]).unwrap() * 0.5 <= new
        } else if at == "/conditions/1/margin/0" {
            // Claim: min over A of V >= new.
            annulus_min_v(&m.network) >= new
        } else if at.contains("/margin/")
            || at.contains("/witness/")
            || at.ends_with("/bound")
            || at.ends_with("/tau")
            || at.ends_with("/outer_angle")
            || at.ends_with("/upper")
        {
            true // the other margins: re-verified by the checker from leaves and witness
        } else {
            false // boxes, parameters, controller, format: must never be accepted
        };
        if !ok {
            problems.push(format!("accepted a dishonest edit at {at}: {x} -> {new}"));
        }
    }
    println!(
        "{} edits: {caught} caught, {honest} accepted and still true",
        chosen.len()
    );
    assert!(problems.is_empty(), "{problems:#?}");
    assert!(caught > chosen.len() / 2);
    // Structural edits: the split string and the closing methods.
    let mut c = cert.clone();
    let s = c.conditions[0].proof.clone();
    if let clfcert_cert::Proof::Cover { mut cover } = s {
        let i = cover.splits.find('d').unwrap();
        cover.splits.replace_range(i..i + 1, "t");
        c.conditions[0].proof = clfcert_cert::Proof::Cover { cover };
        assert!(!audit(&c, &Inputs::new(&m, &setup.params, setup.controller)).valid);
    }
    let mut c = cert.clone();
    c.verdict = clfcert_cert::verdict::Verdict::Inconclusive;
    assert!(!audit(&c, &Inputs::new(&m, &setup.params, setup.controller)).valid);
}

#[test]
fn edited_model_or_vehicle_files_are_caught() {
    let (m, setup, cert) = certificate_for("paper_car_2x6.json");
    let text = std::fs::read_to_string(path("certificates/paper_car_2x6.json")).unwrap();
    // Change one digit of a weight: a different file, a different hash.
    let i = text.find("2.498809576034546").unwrap();
    let edited = format!("{}2.498809576034547{}", &text[..i], &text[i + 17..]);
    let m2 = parse_model(Path::new("m.json"), edited.as_bytes()).unwrap();
    let r = audit(&cert, &Inputs::new(&m2, &setup.params, setup.controller));
    assert!(!r.valid && r.problems[0].to_string().contains("SHA-256"));
    // Whitespace only: the same network, but the certificate binds to the file's bytes.
    let m3 = parse_model(Path::new("m.json"), format!("{text}\n").as_bytes()).unwrap();
    assert!(!audit(&cert, &Inputs::new(&m3, &setup.params, setup.controller)).valid);
    let vtext = std::fs::read_to_string(path("certificates/paper_car.toml")).unwrap();
    for (from, to) in [
        ("speed = 0.5", "speed = 0.51"),
        ("r_out = 0.8", "r_out = 0.79"),
        ("curvature = 0.0", "curvature = 0.01"),
    ] {
        let p = parse_vehicle(Path::new("v.toml"), &vtext.replace(from, to)).unwrap();
        assert!(
            !audit(&cert, &Inputs::new(&m, &p, setup.controller)).valid,
            "{to}"
        );
    }
    assert!(
        !audit(&cert, &Inputs::new(&m, &setup.params, None)).valid,
        "controller dropped"
    );
}

/// Random 2-3-1 networks: whatever the verdicts, the certificate written by the prover is
/// accepted by a fresh checker after a round trip through JSON.
fn random_net(seed: u64, act: Activation) -> Network {
    let mut r = common::Rng::new(seed);
    let mut g = || r.normal();
    let w1: Vec<f64> = (0..6).map(|_| g()).collect();
    let b1: Vec<f64> = (0..3).map(|_| 0.3 * g()).collect();
    let w2: Vec<f64> = (0..3).map(|_| g()).collect();
    Network::new(vec![
        layer(2, w1, b1, act),
        layer(3, w2, vec![1.0], Activation::Tanh),
    ])
    .unwrap()
}

/// Proves, writes, reads back and audits the certificate of `random_net(seed, act)`.
fn round_trip(seed: u64, act: Activation) -> (clfcert_check::AuditReport, Vec<ConditionKind>) {
    let net = random_net(seed, act);
    let json = clfcert_input::model::to_json(&net, None);
    let m = parse_model(Path::new("r.json"), json.as_bytes()).unwrap();
    let setup = Setup::new(m.network.clone(), paper(), None);
    let opts = Options {
        budget: clfcert::bnb::Budget {
            max_boxes: 3000,
            min_width: 1e-4,
            deadline: None,
            ..clfcert::bnb::Budget::default()
        },
        ..Options::new(vec![
            ConditionKind::Decrease,
            ConditionKind::Positivity,
            ConditionKind::Roa,
        ])
    };
    let o = certify(&setup, &opts, &clfcert::bnb::Silent);
    let text = clfcert::certificate::build(&m, &setup, &o).to_json();
    let back = clfcert_input::certificate::parse_certificate(Path::new("c.json"), &text).unwrap();
    let refuted = back
        .conditions
        .iter()
        .filter(|c| c.verdict == clfcert_cert::Verdict::Refuted)
        .map(|c| c.name)
        .collect();
    (audit(&back, &Inputs::new(&m, &setup.params, None)), refuted)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn prove_write_check_round_trips(seed in any::<u64>(), relu in any::<bool>()) {
        let act = if relu { Activation::Relu } else { Activation::Tanh };
        let (r, _) = round_trip(seed, act);
        prop_assert!(r.valid, "{:?} {:?}", r.problems, r.conditions.iter().flat_map(|c| c.problems.clone()).collect::<Vec<_>>());
    }
}

/// Regression (2026-12-21): with the checker's fast intervals, which step every result one
/// ulp outward, a counterexample of this ReLU network where D is exactly 0 was no longer
/// confirmed D >= 0 (lower bound -4.9e-324). Points are re-checked in inari with MPFR,
/// exact where the operations are.
#[test]
fn regression_a_counterexample_where_d_is_exactly_zero_is_confirmed() {
    let (r, refuted) = round_trip(1607597795181459129, Activation::Relu);
    assert!(refuted.contains(&ConditionKind::Decrease), "{refuted:?}");
    assert!(r.valid, "{:?}", r.conditions);
}
