//! The soundness campaign: mutants of a certified model. No refutable mutant may be
//! certified: every certified condition is cross-checked by dense sampling, and every
//! counterexample is re-evaluated in MPFR at 256 bits. Counts are printed
//! (`cargo test --release --test soundness -- --nocapture`).
mod common;

use clfcert_cert::ConditionKind::{self, *};
use clfcert_cert::Params;
use clfcert_cert::verdict::Verdict;
use clfcert_core::network::Evaluate;
use clfcert_input::network::Network;
use common::*;
use std::collections::BTreeMap;

/// Dense samples of the annulus (grid and both circles, just inside).
fn annulus_samples(p: &Params, n: usize) -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let x = [
                -p.r_out + 2.0 * p.r_out * (i as f64 + 0.5) / n as f64,
                -p.r_out + 2.0 * p.r_out * (k as f64 + 0.5) / n as f64,
            ];
            let r = x[0].hypot(x[1]);
            if r >= p.r_in && r <= p.r_out {
                v.push(x);
            }
        }
    }
    for r in [p.r_in * (1.0 + 1e-9), p.r_out * (1.0 - 1e-9)] {
        for j in 0..4 * n {
            let a = 2.0 * std::f64::consts::PI * j as f64 / (4 * n) as f64;
            v.push([r * a.cos(), r * a.sin()]);
        }
    }
    v
}

fn d_tilde(net: &Network, p: &Params, x: [f64; 2]) -> f64 {
    use clfcert_core::activation::Order;
    use clfcert_core::arith::F64;
    use clfcert_core::dynamics::{Frenet, decrease_tilde};
    use clfcert_core::network::Workspace;
    let mut ws = Workspace::new(net, 0.0);
    let j = net.eval(&mut F64, x, Order::Gradient, &mut ws);
    let fx = Frenet::new(&mut F64, &x[0], &x[1]);
    let auth = p.max_steer.tan() / p.wheelbase.hi;
    let w = p
        .disturbance
        .map(|w| [w.d / p.speed.lo, w.theta / p.speed.lo]);
    p.curvature
        .endpoints()
        .iter()
        .map(|&k| decrease_tilde(&mut F64, &j.g, &fx, k, &auth, w.as_ref()))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A violation found by dense sampling of a certified condition (None if there is none).
fn sampled_violation(net: &Network, p: &Params, k: ConditionKind) -> Option<String> {
    let pts = annulus_samples(p, 220);
    match k {
        Decrease => pts
            .iter()
            .find(|x| d_tilde(net, p, **x) >= 0.0)
            .map(|x| format!("D >= 0 at {x:?}")),
        Positivity => pts
            .iter()
            .find(|x| net.value_f64(**x) <= 0.0)
            .map(|x| format!("V <= 0 at {x:?}")),
        Roa => {
            let mut inner = f64::NEG_INFINITY;
            for i in 0..120 {
                for j in 0..120 {
                    let x = [
                        p.r_in * (2.0 * i as f64 / 119.0 - 1.0),
                        p.r_in * (2.0 * j as f64 / 119.0 - 1.0),
                    ];
                    if x[0].hypot(x[1]) <= p.r_in {
                        inner = inner.max(net.value_f64(x));
                    }
                }
            }
            let outer = (0..8000)
                .map(|j| {
                    let a = 2.0 * std::f64::consts::PI * j as f64 / 8000.0;
                    net.value_f64([p.r_out * a.cos(), p.r_out * a.sin()])
                })
                .fold(f64::INFINITY, f64::min);
            (inner >= outer).then(|| format!("sampled beta_in {inner} >= beta* {outer}"))
        }
        _ => None,
    }
}

/// Re-checks a counterexample in MPFR at 256 bits; returns a problem if it does not hold.
fn counterexample_fails(
    net: &Network,
    p: &Params,
    k: ConditionKind,
    c: &clfcert_cert::Counterexample,
) -> Option<String> {
    let x = c.state;
    let r = x[0].hypot(x[1]);
    match k {
        Decrease => {
            // With a disturbance, + (a/v_lo)|V_d| + (b/v_lo)|V_θ| (docs/math.md, "Disturbance").
            let robust = p.disturbance.map_or(mp::f(0.0), |w| {
                let (_, g) = mp::value_grad(net, x);
                let v = mp::f(p.speed.lo);
                mp::f(w.d) / &v * g[0].clone().abs() + mp::f(w.theta) / &v * g[1].clone().abs()
            });
            let worst = p
                .curvature
                .endpoints()
                .iter()
                .map(|&kap| mp::decrease_tilde(net, x, kap, p.max_steer, p.wheelbase.hi) + &robust)
                .max_by(|a, b| a.partial_cmp(b).unwrap())
                .unwrap();
            (worst < 0 || r < p.r_in || r > p.r_out)
                .then(|| format!("MPFR says D = {} at {x:?}", worst.to_f64()))
        }
        Positivity => {
            let (v, _) = mp::value_grad(net, x);
            (v > 0).then(|| format!("MPFR says V = {} > 0", v.to_f64()))
        }
        Roa => {
            let phi = c.circle_angle.unwrap();
            let (vin, _) = mp::value_grad(net, x);
            // The exact circle point differs from the rounded one by ~1e-16; V is Lipschitz
            // with constant < 100 here, so a gap above 1e-12 is conclusive.
            let (vout, _) = mp::value_grad(net, [p.r_out * phi.cos(), p.r_out * phi.sin()]);
            (vin.clone() - vout.clone() < -1e-12 || r > p.r_in)
                .then(|| format!("MPFR: V_in {} < V_out {}", vin.to_f64(), vout.to_f64()))
        }
        _ => None,
    }
}

fn mutate(net: &Network, f: impl Fn(usize, usize, f64, bool) -> f64) -> Network {
    let mut layers = net.layers().to_vec();
    for (li, l) in layers.iter_mut().enumerate() {
        for (i, w) in l.weight.iter_mut().enumerate() {
            *w = f(li, i, *w, false);
        }
        for (i, b) in l.bias.iter_mut().enumerate() {
            *b = f(li, i, *b, true);
        }
    }
    Network::new(layers).unwrap()
}

/// The mutants of the CI campaign (240): weight noise, shifted output and hidden biases,
/// steering limits and disturbances across the margin.
fn ci_mutants() -> Vec<(&'static str, Network, Params)> {
    let base = shipped("paper_car_2x6.json").network;
    let mut rng = Rng::new(2026);
    let mut mutants: Vec<(&'static str, Network, Params)> = Vec::new();
    for &scale in &[0.003, 0.01, 0.03, 0.1, 0.3] {
        for _ in 0..20 {
            let noise: Vec<f64> = (0..64).map(|_| rng.normal()).collect();
            let n = mutate(&base, |li, i, w, bias| {
                let g = noise[(li * 20 + i + if bias { 40 } else { 0 }) % 64];
                w * (1.0 + scale * g) + 0.1 * scale * g
            });
            mutants.push(("weights", n, paper()));
        }
    }
    for s in 0..30 {
        let shift = 0.05 + 0.05 * s as f64;
        mutants.push((
            "output bias",
            mutate(
                &base,
                |li, _, w, bias| if bias && li == 1 { w - shift } else { w },
            ),
            paper(),
        ));
    }
    for _ in 0..30 {
        let noise: Vec<f64> = (0..6).map(|_| 0.5 * rng.normal()).collect();
        mutants.push((
            "hidden bias",
            mutate(
                &base,
                |li, i, w, bias| if bias && li == 0 { w + noise[i] } else { w },
            ),
            paper(),
        ));
    }
    for s in 0..40 {
        let mut p = paper();
        p.max_steer = 0.1 + (0.78 - 0.1) * s as f64 / 39.0;
        mutants.push(("steering limit", base.clone(), p));
    }
    // The robust decrease across its margin (paper car: about 6 % of (v, v·T/L)), and with
    // perturbed weights.
    for s in 0..40 {
        let mut p = paper();
        let f = 0.005 * s as f64;
        p.disturbance = clfcert_cert::Disturbance::nonzero(0.5 * f, 0.5 / 0.3 * f);
        let net = if s % 2 == 0 {
            base.clone()
        } else {
            let noise: Vec<f64> = (0..64).map(|_| rng.normal()).collect();
            mutate(&base, |li, i, w, bias| {
                let g = noise[(li * 20 + i + if bias { 40 } else { 0 }) % 64];
                w * (1.0 + 0.02 * g)
            })
        };
        mutants.push(("disturbance", net, p));
    }
    mutants
}

/// The large campaign's extra mutants (with [`ci_mutants`], over 1,000): sign flips, narrow
/// ridges (one hidden neuron made steep), more bias shifts and weight noise, the hidden
/// activation swapped for ReLU, LeakyReLU, Softplus and Sigmoid, and the base rewritten
/// exactly as a sigmoid network (a CLF) with noise around it.
fn more_mutants() -> Vec<(&'static str, Network, Params)> {
    use clfcert_input::activation::Activation;
    let base = shipped("paper_car_2x6.json").network;
    let mut rng = Rng::new(7001);
    let mut m: Vec<(&'static str, Network, Params)> = Vec::new();
    for _ in 0..150 {
        let (li, k) = (rng.below(2), rng.below(12));
        m.push((
            "sign flip",
            mutate(&base, |l, i, w, bias| {
                if !bias && l == li && i == k % if li == 0 { 12 } else { 6 } {
                    -w
                } else {
                    w
                }
            }),
            paper(),
        ));
    }
    for _ in 0..150 {
        let (j, steep) = (rng.below(6), 5.0 + 95.0 * rng.uniform());
        m.push((
            "narrow ridge",
            mutate(&base, |l, i, w, bias| {
                // Hidden neuron j: inputs and bias scaled (a steep tanh step), its output
                // weight shrunk (a ridge of small height).
                let own = l == 0 && if bias { i == j } else { i / 2 == j };
                if own {
                    w * steep
                } else if l == 1 && !bias && i == j {
                    w * 0.3
                } else {
                    w
                }
            }),
            paper(),
        ));
    }
    for _ in 0..250 {
        let scale = [0.003, 0.01, 0.03, 0.1, 0.3][rng.below(5)];
        let noise: Vec<f64> = (0..64).map(|_| rng.normal()).collect();
        m.push((
            "weights",
            mutate(&base, |li, i, w, bias| {
                let g = noise[(li * 20 + i + if bias { 40 } else { 0 }) % 64];
                w * (1.0 + scale * g) + 0.1 * scale * g
            }),
            paper(),
        ));
    }
    for _ in 0..100 {
        let (out, hid) = (0.6 * rng.normal(), 0.4 * rng.normal());
        let j = rng.below(6);
        m.push((
            "bias shift",
            mutate(&base, |li, i, w, bias| match (li, bias) {
                (1, true) => w + out,
                (0, true) if i == j => w + hid,
                _ => w,
            }),
            paper(),
        ));
    }
    // Sigmoid networks that are CLFs: tanh(z) = 2σ(2z) − 1 rewrites the base exactly, then
    // weight noise around it.
    let sig = {
        let mut l = base.layers().to_vec();
        let w2: f64 = l[1].weight.iter().sum();
        l[0].weight.iter_mut().for_each(|w| *w *= 2.0);
        l[0].bias.iter_mut().for_each(|b| *b *= 2.0);
        l[0].activation = Activation::Sigmoid;
        l[1].weight.iter_mut().for_each(|w| *w *= 2.0);
        l[1].bias[0] -= w2;
        Network::new(l).unwrap()
    };
    for k in 0..60 {
        let scale = 0.1 * k as f64 / 60.0;
        let noise: Vec<f64> = (0..64).map(|_| rng.normal()).collect();
        m.push((
            "sigmoid CLF",
            mutate(&sig, |li, i, w, bias| {
                let g = noise[(li * 20 + i + if bias { 40 } else { 0 }) % 64];
                w * (1.0 + scale * g)
            }),
            paper(),
        ));
    }
    let acts = [
        Activation::Relu,
        Activation::LeakyRelu { alpha: 0.1 },
        Activation::Softplus,
        Activation::Sigmoid,
    ];
    for (a, act) in acts.iter().enumerate() {
        for k in 0..40 {
            let scale = 0.05 * k as f64 / 40.0;
            let noise: Vec<f64> = (0..64).map(|_| rng.normal()).collect();
            let n = mutate(&base, |li, i, w, bias| {
                let g = noise[(li * 20 + i + if bias { 40 } else { 0 }) % 64];
                w * (1.0 + scale * g)
            });
            let mut layers = n.layers().to_vec();
            layers[0].activation = *act;
            let name = ["relu", "leaky_relu", "softplus", "sigmoid"][a];
            m.push((name, Network::new(layers).unwrap(), paper()));
        }
    }
    m
}

/// Runs the campaign; prints the counts; asserts no false certification, every
/// counterexample true in MPFR, and both outcomes exercised.
fn campaign(mutants: &[(&'static str, Network, Params)], z3: bool) {
    use clfcert::bnb::Silent;
    use clfcert::certify::{Options, certify};
    use clfcert::conditions::Setup;
    let mut counts: BTreeMap<(&str, &str, Verdict), usize> = BTreeMap::new();
    let mut problems = Vec::new();
    let mut checked_cex = 0;
    for (class, net, p) in mutants {
        let setup = Setup::new(net.clone(), p.clone(), None);
        let opts = Options {
            budget: budget(),
            z3: z3.then(clfcert::residual::Z3Options::default),
            ..Options::new(vec![Decrease, Positivity, Roa])
        };
        let o = certify(&setup, &opts, &Silent);
        for c in &o.conditions {
            *counts.entry((class, c.kind.name(), c.verdict)).or_default() += 1;
            match c.verdict {
                Verdict::Certified => {
                    if let Some(v) = sampled_violation(net, p, c.kind) {
                        problems.push(format!(
                            "{class} mutant certified {} but sampling finds {v}",
                            c.kind.name()
                        ));
                    }
                }
                Verdict::Refuted => {
                    checked_cex += 1;
                    if let Some(e) =
                        counterexample_fails(net, p, c.kind, c.counterexample.as_ref().unwrap())
                    {
                        problems.push(format!(
                            "{class} mutant: bad counterexample for {}: {e}",
                            c.kind.name()
                        ));
                    }
                }
                Verdict::Inconclusive => {}
            }
        }
    }
    println!(
        "soundness campaign: {} mutants, {checked_cex} counterexamples re-checked in MPFR",
        mutants.len()
    );
    for ((class, cond, v), n) in &counts {
        println!("  {class:15} {cond:11} {v:13} {n}");
    }
    assert!(problems.is_empty(), "{problems:#?}");
    // The campaign must exercise both outcomes, or it proves nothing.
    let total = |v: Verdict| {
        counts
            .iter()
            .filter(|((_, _, x), _)| *x == v)
            .map(|(_, n)| n)
            .sum::<usize>()
    };
    assert!(
        total(Verdict::Certified) > 100 && total(Verdict::Refuted) > 50,
        "{counts:?}"
    );
}

#[test]
fn no_refutable_mutant_is_certified() {
    let m = ci_mutants();
    assert!(m.len() >= 240);
    campaign(&m, false);
}

/// The large campaign, z3 on for the residual boxes: over 1,000 mutants, including ReLU,
/// LeakyReLU, Softplus and Sigmoid networks (`scripts/soundness-campaign.sh`; about two
/// minutes).
#[test]
#[ignore]
fn a_thousand_mutants_with_z3() {
    let mut m = ci_mutants();
    m.extend(more_mutants());
    assert!(m.len() >= 1000, "{}", m.len());
    campaign(&m, true);
}
