//! Hand-built networks whose conditions hold or fail analytically.
mod common;

use clfcert_cert::ConditionKind::*;
use clfcert_cert::verdict::Verdict::*;
use clfcert_cert::{LinearController, Range};
use clfcert_input::activation::Activation;
use clfcert_input::network::Network;
use common::*;

/// V = a d + b θ + c: D̃ = a sin θ − (T/L)|b| with T/L = 1/0.3. On A, |θ| ≤ 0.8, so
/// decrease holds iff |a| sin 0.8 < |b|/0.3 (a = 1, b = 1: yes; a = 6, b = 1: fails near
/// θ = 0.8 since 6 sin θ > 3.33 for θ > 0.589).
#[test]
fn affine_v_decrease() {
    let p = paper();
    let o = run(&affine(1.0, 1.0, 5.0), &p, None, &[Decrease]);
    assert_eq!(verdict_of(&o, Decrease), Certified);
    let m = o.get(Decrease).unwrap().margin.unwrap();
    // max over A of 0.5·(sin θ − 3.333…) = 0.5·(sin 0.8 − 1/0.3) (at d = 0, θ = 0.8).
    let exact = 0.5 * (0.8f64.sin() - 1.0 / 0.3);
    assert!(
        m[0] <= exact + 1e-9 && exact <= m[1],
        "margin {m:?} vs {exact}"
    );
    assert!(m[0] > exact - 1e-6, "attained side is tight: {m:?}");
    let o = run(&affine(6.0, 1.0, 5.0), &p, None, &[Decrease]);
    assert_eq!(verdict_of(&o, Decrease), Refuted);
    let c = o.get(Decrease).unwrap().counterexample.clone().unwrap();
    assert!(c.state[1] > 0.589 && c.value[0] >= 0.0, "{c:?}");
}

/// V = d + θ + c on A: min V = c − 0.8√2 ≈ c − 1.1314. β* = c − 0.8√2 < β_in = c + 0.2√2:
/// no region of attraction, for any c.
#[test]
fn affine_v_positivity_and_roa() {
    let p = paper();
    assert_eq!(
        verdict_of(
            &run(&affine(1.0, 1.0, 1.2), &p, None, &[Positivity]),
            Positivity
        ),
        Certified
    );
    let o = run(&affine(1.0, 1.0, 1.0), &p, None, &[Positivity]);
    assert_eq!(verdict_of(&o, Positivity), Refuted);
    let c = o.get(Positivity).unwrap().counterexample.clone().unwrap();
    assert!(c.value[1] <= 0.0);
    let o = run(&affine(1.0, 1.0, 1.2), &p, None, &[Roa]);
    assert_eq!(verdict_of(&o, Roa), Refuted);
}

/// V = |d| + |θ| (Relu): on the kink θ = 0 the Clarke gradient has V_θ ∈ [−1, 1], so no
/// steering makes ξ·f < 0 for every ξ; the condition fails only on that line. It must be
/// refuted or left open, never certified.
#[test]
fn relu_violation_only_on_a_kink_is_never_certified() {
    let net = Network::new(vec![
        layer(
            2,
            vec![1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0],
            vec![0.0; 4],
            Activation::Relu,
        ),
        layer(4, vec![1.0; 4], vec![0.0], Activation::Identity),
    ])
    .unwrap();
    let o = run(&net, &paper(), None, &[Decrease]);
    assert_ne!(verdict_of(&o, Decrease), Certified);
    // Everything away from the kink line is closed: the open boxes hug θ = 0.
    let open = o.get(Decrease).unwrap().open_boxes();
    assert!(
        !open.is_empty() && open.iter().all(|b| b.t.lo >= -1e-3 && b.t.hi <= 1e-3),
        "{:?}",
        &open[..3]
    );
    // The same with LeakyRelu (Clarke derivative [alpha, 1] at the kink).
    let leaky = Network::new(vec![
        layer(
            2,
            vec![1.0, 0.0, 0.0, 1.0, 0.0, -1.0],
            vec![0.0; 3],
            Activation::LeakyRelu { alpha: 0.0 },
        ),
        layer(3, vec![1.0, 1.0, 1.0], vec![0.0], Activation::Identity),
    ])
    .unwrap();
    assert_ne!(
        verdict_of(&run(&leaky, &paper(), None, &[Decrease]), Decrease),
        Certified
    );
}

/// V = |d| + 3(θ + 2): kinks at d = 0, but V_θ = 3 everywhere, so D̃ ≤ |sin θ| − 10 < 0 even
/// for every Clarke gradient: certified despite the kinks.
#[test]
fn relu_kink_that_does_not_matter_is_certified() {
    let net = Network::new(vec![
        layer(
            2,
            vec![1.0, 0.0, -1.0, 0.0, 0.0, 1.0],
            vec![0.0, 0.0, 2.0],
            Activation::Relu,
        ),
        layer(3, vec![1.0, 1.0, 3.0], vec![0.0], Activation::Identity),
    ])
    .unwrap();
    let o = run(&net, &paper(), None, &[Decrease, Positivity]);
    assert_eq!(verdict_of(&o, Decrease), Certified);
    assert_eq!(verdict_of(&o, Positivity), Certified);
}

/// V = tanh(d): negative for d < 0.
#[test]
fn tanh_of_d_is_not_positive() {
    let net = Network::new(vec![layer(2, vec![1.0, 0.0], vec![0.0], Activation::Tanh)]).unwrap();
    let o = run(&net, &paper(), None, &[Positivity]);
    assert_eq!(verdict_of(&o, Positivity), Refuted);
}

/// Controller known answers: r_out |k| > u_max refutes the bound; u = −θ with V = d + θ + c
/// gives sin θ − tan(θ)/L > 0 for θ < 0.
#[test]
fn linear_controller_known_answers() {
    let p = paper();
    let v = affine(1.0, 1.0, 5.0);
    let o = run(
        &v,
        &p,
        Some(LinearController { k: [1.0, 1.0] }),
        &[ControllerBound, ControllerDecrease],
    );
    assert_eq!(verdict_of(&o, ControllerBound), Refuted);
    assert_eq!(
        verdict_of(&o, ControllerDecrease),
        Inconclusive,
        "not attempted without the bound"
    );
    let o = run(
        &affine(0.0, 1.0, 5.0),
        &p,
        Some(LinearController { k: [0.0, -0.5] }),
        &[ControllerBound, ControllerDecrease],
    );
    assert_eq!(verdict_of(&o, ControllerBound), Certified);
    // V = θ + 5: V_d = 0, V_θ = 1: lie = tan(−θ/2)/L < 0 iff θ > 0: fails for θ < 0.
    assert_eq!(verdict_of(&o, ControllerDecrease), Refuted);
    // V = θ²-like is not affine; use V = −θ·0 + … : a law that works, u = -0.9 sign... (skipped)
}

/// The speed only scales D; the largest wheelbase is the worst case; curvature intervals
/// reduce to their endpoints (docs/math.md). With κ ∈ [0, k] the decrease of V = d + θ + 5 fails
/// once the curvature term can beat the steering authority.
#[test]
fn parameter_intervals_follow_the_facts() {
    let v = affine(1.0, 1.0, 5.0);
    let mut p = paper();
    p.speed = Range { lo: 0.1, hi: 3.0 };
    assert_eq!(
        verdict_of(&run(&v, &p, None, &[Decrease]), Decrease),
        Certified
    );
    // D̃ = sin θ − κ cos θ/(1 − dκ) − (T/L) with T/L = 1/L: fails when 1/L < sin θ + κ…
    let mut p = paper();
    p.wheelbase = Range { lo: 0.1, hi: 1.3 }; // at L = 1.3: sin 0.8 = 0.717 < 0.769: holds
    assert_eq!(
        verdict_of(&run(&v, &p, None, &[Decrease]), Decrease),
        Certified
    );
    p.wheelbase = Range { lo: 0.1, hi: 1.5 }; // at L = 1.5: 0.667 < 0.717: fails
    assert_eq!(
        verdict_of(&run(&v, &p, None, &[Decrease]), Decrease),
        Refuted
    );
    let mut p = paper();
    p.curvature = Range { lo: -1.2, hi: 0.0 }; // −κ cos θ/(1 − dκ) with κ < 0 adds up to 1.2/(1 − 0.8·1.2)...
    let o = run(&v, &p.clone().validated().unwrap(), None, &[Decrease]);
    assert_eq!(verdict_of(&o, Decrease), Refuted);
    p.curvature = Range { lo: -0.5, hi: 0.5 };
    // sup of sin θ + 0.5·cos θ/(1 − 0.8·0.5)… ≤ 0.717 + 0.834 < 3.33: holds.
    assert_eq!(
        verdict_of(&run(&v, &p, None, &[Decrease]), Decrease),
        Certified
    );
}

/// With r_in = 0 a smooth V cannot be certified: say so instead of searching.
#[test]
fn zero_inner_radius_is_explained() {
    let mut p = paper();
    p.r_in = 0.0;
    let m = shipped("paper_car_2x6.json");
    let o = run(&m.network, &p, None, &[Decrease]);
    let c = o.get(Decrease).unwrap();
    assert_eq!(c.verdict, Inconclusive);
    assert!(c.note.as_ref().unwrap().contains("r_in = 0"));
    assert_eq!(c.boxes, 0);
}
