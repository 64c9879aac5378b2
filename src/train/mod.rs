//! `clfcert train`: learns a CLF with the prover in the loop (counterexample-guided).
//!
//! Each round trains the MLP on the Lyapunov-risk objective ([`loss`]) with Adam, then runs
//! `certify` (decrease, positivity, roa) on the network exactly as it will be written. A
//! certified round ends training. Otherwise the prover's counterexamples, the centres of
//! the boxes it left open and the worst violations of a float scan are added to the
//! training set (with a few jittered copies), and the next round starts. A round budget
//! and a wall-clock budget bound the run; running out is reported as "not certified", never
//! as success. Seeded: the same options give the same network.
//!
//! The start is the LQR of the linearised model ([`lqr`]): V is first fitted to the
//! quadratic xᵀPx (scaled to 1 on the outer circle), a CLF of the linearisation.

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

pub mod loss;
pub mod lqr;
pub mod mlp;
pub mod roa;

use crate::bnb::{Budget, Silent};
use crate::certify::{Options as CertifyOptions, Outcome, certify};
use crate::conditions::Setup;
use crate::simulate::Rng;
use clfcert_cert::{ConditionKind, LinearController, Params};
use clfcert_core::float;
use clfcert_core::region::BoxOps;
use clfcert_input::network::Network;
use loss::{Parts, Plant, Samples, Weights};
use mlp::Mlp;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// Scan violations added per round (the worst ones).
const SCAN_ADD: usize = 40;

/// Copies of each added point (the point and jittered neighbours).
const JITTER: usize = 8;

/// What to train.
#[derive(Clone, Debug)]
pub struct Options {
    pub hidden: Vec<usize>,
    pub seed: u64,
    /// CEGIS rounds at most.
    pub rounds: usize,
    /// Adam steps per round.
    pub epochs: usize,
    pub learning_rate: f64,
    /// Initial samples of A.
    pub samples: usize,
    pub weights: Weights,
    /// Wall-clock budget of the whole run.
    pub timeout: Duration,
    /// The prover's budget per round.
    pub prover_boxes: usize,
    /// Also train a linear law u = k·x (from the LQR gain), with closed-loop decrease in
    /// the objective and the controller conditions in the proof.
    pub controller: bool,
    /// The ROA objective's target d-extent (m): round shaping, the fill term, and training
    /// until the certified maximal ROA reaches it on both sides ([`roa`]).
    pub extent: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            hidden: vec![6],
            seed: 1,
            rounds: 30,
            epochs: 400,
            learning_rate: 0.01,
            samples: 1500,
            weights: Weights::default(),
            timeout: Duration::from_secs(600),
            prover_boxes: 400_000,
            controller: false,
            extent: None,
        }
    }
}

impl Options {
    /// The ROA objective (`train --objective roa`): the β_in/β* term of the loss, and with
    /// a target extent the round shaping, the fill term and the reach as stopping rule.
    pub fn roa_objective(mut self, extent: Option<f64>) -> Options {
        self.weights.roa = ROA_WEIGHT;
        self.extent = extent;
        self
    }
}

/// The weight of the β_in/β* term of the ROA objective.
pub const ROA_WEIGHT: f64 = 0.2;

/// One round, as reported.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Round {
    pub round: usize,
    pub loss: f64,
    /// The loss's decrease, positivity, closed-loop and level-set parts.
    pub parts: [f64; 4],
    /// Training samples of A violating decrease or positivity after the round's training.
    pub violations: usize,
    /// Per condition: name, verdict, margin.
    pub conditions: Vec<(String, String, Option<[f64; 2]>)>,
    pub boxes: usize,
    /// Points added for the next round: the prover's counterexamples, open-box centres, and
    /// scan violations.
    pub counterexamples: usize,
    pub open_boxes: usize,
    pub scan: usize,
    /// With a target extent: the certified reach of the maximal ROA in d, [−, +] side (m),
    /// of a certified round.
    pub reach: Option<[f64; 2]>,
    pub seconds: f64,
}

/// The result of a training run.
#[derive(Clone, Debug)]
pub struct Trained {
    pub network: Network,
    pub certified: bool,
    pub rounds: Vec<Round>,
    /// The last round's prover outcome.
    pub outcome: Outcome,
    pub seconds: f64,
    pub lqr: lqr::Lqr,
    /// The trained linear law, when one was asked for.
    pub controller: Option<LinearController>,
    /// With a target extent: the certified reach of the written network's maximal ROA in
    /// d ([−, +] side, m); `None` when no round was certified (or none asked).
    pub reach: Option<[f64; 2]>,
}

/// A certified round kept by the ROA objective: its network, proof and linear law.
type Kept = (Network, Outcome, Option<[f64; 2]>);

/// Adam on a parameter vector.
struct Adam {
    m: Vec<f64>,
    v: Vec<f64>,
    t: i32,
}

impl Adam {
    fn new(n: usize) -> Adam {
        Adam {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    fn step(&mut self, p: &mut [f64], g: &[f64], lr: f64) {
        let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-8);
        self.t += 1;
        let (c1, c2) = (1.0 - float::powi(b1, self.t), 1.0 - float::powi(b2, self.t));
        for i in 0..p.len() {
            self.m[i] = b1 * self.m[i] + (1.0 - b1) * g[i];
            self.v[i] = b2 * self.v[i] + (1.0 - b2) * g[i] * g[i];
            p[i] -= lr * (self.m[i] / c1) / ((self.v[i] / c2).sqrt() + eps);
        }
    }
}

fn annulus_point(rng: &mut Rng, r0: f64, r1: f64) -> [f64; 2] {
    let r = (r0 * r0 + (r1 * r1 - r0 * r0) * rng.uniform()).sqrt();
    let a = std::f64::consts::TAU * rng.uniform();
    [r * float::cos(a), r * float::sin(a)]
}

fn in_region(x: [f64; 2], p: &Params) -> bool {
    let r = float::hypot(x[0], x[1]);
    r >= p.r_in && r <= p.r_out
}

/// The plant constants of the loss for `p` (T/L at the largest wheelbase, the curvature
/// ends) and the LQR at the nominal speed and wheelbase. The shaping quadratic is the LQR's,
/// or with `round` the nearly round one of [`roa::round_quadratic`].
fn plant(p: &Params, round: bool) -> Option<(Plant, lqr::Lqr)> {
    let v = 0.5 * (p.speed.lo + p.speed.hi);
    let l = 0.5 * (p.wheelbase.lo + p.wheelbase.hi);
    let q = lqr::lqr(v, l, [1.0, 1.0], 1.0)?;
    let shape = if round {
        roa::round_quadratic(q.p)
    } else {
        q.p
    };
    // Scale xᵀPx to 1 at its smallest on the outer circle.
    let (a, b, c) = (shape[0][0], shape[0][1], shape[1][1]);
    let lam_min = 0.5 * (a + c) - (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let s = 1.0 / (lam_min * p.r_out * p.r_out);
    let pl = Plant {
        authority: float::tan(p.max_steer) / p.wheelbase.hi,
        kappas: p.curvature.endpoints(),
        inv_l: p.wheelbase.endpoints().iter().map(|l| 1.0 / l).collect(),
        p: [[a * s, b * s], [b * s, c * s]],
    };
    Some((pl, q))
}

fn prove(
    net: &Network,
    p: &Params,
    k: Option<[f64; 2]>,
    boxes: usize,
    deadline: Instant,
) -> Outcome {
    let setup = Setup::new(net.clone(), p.clone(), k.map(|k| LinearController { k }));
    let opts = CertifyOptions {
        budget: Budget {
            max_boxes: boxes,
            min_width: 1e-5,
            deadline: Some(deadline),
            ..Budget::default()
        },
        z3: None,
        ..CertifyOptions::new(crate::certify::default_claim(k.is_some()))
    };
    certify(&setup, &opts, &Silent)
}

/// Trains; `report` is called after every round.
pub fn train(p: &Params, o: &Options, report: &mut dyn FnMut(&Round)) -> Result<Trained, String> {
    let start = Instant::now();
    let deadline = start
        .checked_add(o.timeout)
        .ok_or("the timeout is too large for this platform's clock")?;
    let (plant, lqr) =
        plant(p, o.extent.is_some()).ok_or("the LQR of the linearised model has no solution")?;
    let mut rng = Rng::new(o.seed);
    let mut m = Mlp::new(&o.hidden, &mut rng);
    let mut s = Samples {
        region: (0..o.samples)
            .map(|_| annulus_point(&mut rng, p.r_in, p.r_out))
            .collect(),
        hard: Vec::new(),
        inner: (0..300)
            .map(|i| annulus_point(&mut rng, if i < 200 { 0.0 } else { p.r_in }, p.r_in))
            .collect(),
        outer: (0..300)
            .map(|_| annulus_point(&mut rng, p.r_out, p.r_out))
            .collect(),
        fill: match o.extent {
            Some(t) => roa::fill_circle(&mut rng, roa::fill_radius(t, p.r_out), 300),
            None => Vec::new(),
        },
    };
    let mut weights = o.weights;
    if o.extent.is_some() {
        weights.fill = roa::FILL_WEIGHT;
    }
    // With a target extent: the certified network with the largest reach so far, its
    // proof, its reach and its linear law.
    let mut best: Option<([f64; 2], Kept)> = None;
    // The LQR start: fit V to the scaled quadratic.
    let fit = Weights {
        mu_d: f64::NEG_INFINITY,
        mu_p: f64::NEG_INFINITY,
        mu_r: f64::NEG_INFINITY,
        origin: 1.0,
        shaping: 1.0,
        roa: 0.0,
        hard: 0.0,
        fill: 0.0,
    };
    fit_steps(&mut m, &plant, &fit, &s, 1500, o.learning_rate);
    // The linear law starts at the LQR gain (u = −Kx), kept inside the steering bound:
    // max over A of |k·x| = r_out‖k‖ ≤ 0.999 u_max.
    let k_max = 0.999 * p.max_steer / p.r_out;
    let project = |k: &mut [f64; 2]| {
        let n = float::hypot(k[0], k[1]);
        if n > k_max {
            k[0] *= k_max / n;
            k[1] *= k_max / n;
        }
    };
    let mut k = o.controller.then(|| {
        let mut k = [-lqr.k[0], -lqr.k[1]];
        project(&mut k);
        k
    });
    let mut adam_k = Adam::new(2);
    let mut rounds = Vec::new();
    let mut last = None;
    let mut adam = Adam::new(m.params.len());
    for round in 1..=o.rounds {
        let t0 = Instant::now();
        let mut parts = Parts::default();
        let mut grad = vec![0.0; m.params.len()];
        for _ in 0..o.epochs {
            grad.iter_mut().for_each(|g| *g = 0.0);
            let mut gk = [0.0; 2];
            parts = loss::loss(&m, &plant, &weights, &s, k, Some(&mut grad), Some(&mut gk));
            adam.step(&mut m.params, &grad, o.learning_rate);
            if let Some(k) = k.as_mut() {
                adam_k.step(k, &gk, o.learning_rate);
                project(k);
            }
        }
        if !m.all_finite() {
            return Err(format!(
                "training diverged in round {round} (non-finite weights)"
            ));
        }
        let net = m.network();
        let outcome = prove(&net, p, k, o.prover_boxes, deadline);
        let certified = outcome
            .conditions
            .iter()
            .all(|c| c.verdict == clfcert_cert::verdict::Verdict::Certified);
        // Counterexamples and open boxes for the next round.
        let mut added = (0, 0, 0);
        let mut new_pts: Vec<[f64; 2]> = Vec::new();
        let mut new_inner: Vec<[f64; 2]> = Vec::new();
        let mut new_outer: Vec<[f64; 2]> = Vec::new();
        for c in &outcome.conditions {
            if let Some(ce) = &c.counterexample {
                added.0 += 1;
                if c.kind == ConditionKind::Roa {
                    new_inner.push(ce.state);
                    if let Some(phi) = ce.circle_angle {
                        new_outer.push([p.r_out * float::cos(phi), p.r_out * float::sin(phi)]);
                    }
                } else {
                    new_pts.push(ce.state);
                }
            }
            for b in c.open_boxes().iter().take(300) {
                added.1 += 1;
                let x = b.center();
                if c.kind == ConditionKind::Roa {
                    if float::hypot(x[0], x[1]) <= p.r_in {
                        new_inner.push(x);
                    } else {
                        new_outer.push(x);
                    }
                } else {
                    new_pts.push(x);
                }
            }
        }
        // A float scan of A for the worst violations (a training aid; the prover judges).
        let mut worst: Vec<(f64, [f64; 2])> = Vec::new();
        let n = 80;
        let mut tape = mlp::Tape::default();
        for i in 0..n {
            for j in 0..n {
                let x = [
                    p.r_out * (2.0 * (i as f64 + 0.5) / n as f64 - 1.0),
                    p.r_out * (2.0 * (j as f64 + 0.5) / n as f64 - 1.0),
                ];
                if !in_region(x, p) {
                    continue;
                }
                let out = m.forward(x, &mut tape);
                let mut d = plant
                    .kappas
                    .iter()
                    .map(|&k| loss::dtilde(out.g, x, k, plant.authority).0)
                    .fold(f64::NEG_INFINITY, f64::max);
                if let Some(gain) = k {
                    for &kappa in &plant.kappas {
                        for &inv_l in &plant.inv_l {
                            d = d.max(loss::closed_loop(out.g, x, kappa, inv_l, gain).0);
                        }
                    }
                }
                let bad = (d + 0.5 * weights.mu_d).max(0.5 * weights.mu_p - out.v);
                if bad > 0.0 {
                    worst.push((bad, x));
                }
            }
        }
        worst.sort_by(|a, b| b.0.total_cmp(&a.0));
        added.2 = worst.len().min(SCAN_ADD);
        new_pts.extend(worst.iter().take(SCAN_ADD).map(|w| w.1));
        // The prover's points (and the scan's) join the hard set with jittered copies: a
        // violation is often a thin sliver (near V_θ = 0, where only V_d sin θ < 0 helps).
        for x in new_pts {
            for k in 0..JITTER {
                let j = if k == 0 { 0.0 } else { 0.004 };
                let y = [
                    x[0] + j * (2.0 * rng.uniform() - 1.0),
                    x[1] + j * (2.0 * rng.uniform() - 1.0),
                ];
                if in_region(y, p) {
                    s.hard.push(y);
                }
            }
        }
        s.inner.extend(new_inner);
        s.outer.extend(new_outer);
        let reach = match o.extent {
            Some(_) if certified => {
                roa::certified_reach(&net, p, k.map(|k| LinearController { k }), deadline)
            }
            _ => None,
        };
        let reached = match (o.extent, reach) {
            (None, _) => certified,
            (Some(t), Some(r)) => roa::worse_side(r) >= t,
            (Some(_), None) => false,
        };
        if let Some(r) = reach {
            roa::keep_better(&mut best, r, || (net.clone(), outcome.clone(), k));
            if !reached {
                weights.fill = roa::grow(weights.fill);
            }
        }
        let r = Round {
            round,
            loss: parts.total(),
            parts: [
                parts.decrease,
                parts.positivity,
                parts.closed_loop,
                parts.levels,
            ],
            violations: parts.violations,
            conditions: outcome
                .conditions
                .iter()
                .map(|c| {
                    (
                        c.kind.name().to_string(),
                        c.verdict.as_str().to_string(),
                        c.margin,
                    )
                })
                .collect(),
            boxes: outcome.boxes(),
            counterexamples: added.0,
            open_boxes: added.1,
            scan: added.2,
            reach,
            seconds: t0.elapsed().as_secs_f64(),
        };
        report(&r);
        rounds.push(r);
        let stop = reached || Instant::now() >= deadline;
        last = Some((net, outcome, certified));
        if stop {
            break;
        }
    }
    // With a target extent, the best certified network (the last one may not be);
    // otherwise the last round's network and proof (with no round at all: the LQR start,
    // proved).
    let mut reach = None;
    if let Some((r, (net, outcome, gain))) = best {
        last = Some((net, outcome, true));
        reach = Some(r);
        k = gain;
    }
    let (network, outcome, certified) = match last {
        Some(x) => x,
        None => {
            let net = m.network();
            let outcome = prove(&net, p, k, o.prover_boxes, deadline);
            let ok = outcome
                .conditions
                .iter()
                .all(|c| c.verdict == clfcert_cert::verdict::Verdict::Certified);
            (net, outcome, ok)
        }
    };
    Ok(Trained {
        network,
        certified,
        rounds,
        outcome,
        seconds: start.elapsed().as_secs_f64(),
        lqr,
        controller: k.map(|k| LinearController { k }),
        reach,
    })
}

fn fit_steps(m: &mut Mlp, plant: &Plant, w: &Weights, s: &Samples, steps: usize, lr: f64) {
    let mut adam = Adam::new(m.params.len());
    let mut grad = vec![0.0; m.params.len()];
    for _ in 0..steps {
        grad.iter_mut().for_each(|g| *g = 0.0);
        loss::loss(m, plant, w, s, None, Some(&mut grad), None);
        adam.step(&mut m.params, &grad, lr);
    }
}
