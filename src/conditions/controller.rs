//! The paper's form of the decrease condition: a fixed linear law u = k·x (unsaturated).
//!
//! - bound: |k·x| ≤ u_max on A. The maximum of |k·x| over A is r_out·‖k‖ (attained on
//!   the outer circle in the direction of k), so this is one rigorous inequality.
//! - decrease: (∇V·f)(x, k·x)/v = V_d sin θ + V_θ (tan(k·x)/L − κ cos θ/(1 − dκ)) < 0 on A,
//!   for every L in its range (1/L enters as an interval) and both curvature endpoints.
//!   It relies on the bound (proved first): on A, k·x ∈ [−u_max, u_max].
//!   With a disturbance, w_d |V_d| + w_θ |V_θ| is added (natural form over the box, also in
//!   the mean-value bound, as the checker does).

use super::cache::{self, JetCache};
use super::{Setup, Ws, dist_term, ivx, jet, jet_portable, pad, sin_cos};
use crate::bnb::{Judge, Judgement};
use crate::interval::{Inari, iv, quotient};
use clfcert_cert::{Box2, Counterexample, LinearController, Method, Shape};
use clfcert_core::activation::Order;
use clfcert_core::dynamics::{Frenet, curvature_term, lie_tilde};
use clfcert_core::elementary::tan_interval;
use clfcert_core::region::{BoxOps, Overlap, ShapeOps};
use inari::Interval;

/// Enclosure of max over A of |k·x| = r_out ‖k‖.
pub fn max_steering(k: &LinearController, r_out: f64) -> Interval {
    let (a, b) = (iv(k.k[0], k.k[0]), iv(k.k[1], k.k[1]));
    (a.sqr() + b.sqr()).sqrt() * iv(r_out, r_out)
}

/// A point of A (just inside the outer circle, along k) where |k·x| is largest, for a
/// counterexample to the bound.
pub fn worst_point(k: &LinearController, r_out: f64) -> [f64; 2] {
    let n = (k.k[0] * k.k[0] + k.k[1] * k.k[1]).sqrt();
    let s = r_out * (1.0 - 1e-12) / n;
    [k.k[0] * s, k.k[1] * s]
}

pub struct ControllerJudge<'a> {
    pub setup: &'a Setup,
    pub k: LinearController,
    pub shape: Shape,
    /// The run's shared jets, if any ([`super::cache`]).
    pub jets: Option<&'a JetCache>,
}

impl ControllerJudge<'_> {
    /// tan u for u = k·x over the box clipped to [−u_max, u_max] (sound given the bound
    /// condition), and whether the clip cut k·x's range: the law may saturate in the box.
    fn tan_u(&self, x: &[Interval; 2]) -> (Interval, bool) {
        let u = iv(self.k.k[0], self.k.k[0]) * x[0] + iv(self.k.k[1], self.k.k[1]) * x[1];
        let m = self.setup.params.max_steer;
        let saturates = !(u.inf() >= -m && u.sup() <= m);
        let u = u.intersection(iv(-m, m));
        let u = if u.is_empty() { iv(-m, m) } else { u };
        let (lo, hi) = tan_interval(u.inf(), u.sup());
        (iv(lo, hi), saturates)
    }

    fn lie(&self, x: [Interval; 2], g: &[Interval; 2], kappa: f64) -> Interval {
        let (sin_t, cos_t) = sin_cos(x[1]);
        let (t, _) = self.tan_u(&x);
        lie_tilde(
            &mut Inari,
            g,
            &Frenet {
                d: x[0],
                sin_t,
                cos_t,
            },
            kappa,
            &t,
            &self.setup.inv_l,
        )
    }

    /// (∇V·f)/v at the point x, given ∇V there, at every curvature and wheelbase corner
    /// (the condition must hold for every L in its range: failing at one refutes it).
    fn corners(&self, x: [Interval; 2], g: &[Interval; 2]) -> Vec<(f64, f64, Interval)> {
        let (sin_t, cos_t) = sin_cos(x[1]);
        let fx = Frenet {
            d: x[0],
            sin_t,
            cos_t,
        };
        let (t, _) = self.tan_u(&x);
        let mut out = Vec::new();
        for &k in &self.setup.kappas {
            for l in self.setup.params.wheelbase.endpoints() {
                let inv = iv(1.0, 1.0) / iv(l, l);
                let lie = lie_tilde(&mut Inari, g, &fx, k, &t, &inv);
                out.push((k, l, lie + dist_term(self.setup.dist, g)));
            }
        }
        out
    }

    /// The largest lower bound of (∇V·f)/v at `p` over the curvature and wheelbase corners:
    /// the attained side of the margin.
    pub fn at_point(&self, p: [f64; 2], ws: &mut Ws) -> f64 {
        let x = [iv(p[0], p[0]), iv(p[1], p[1])];
        let j = jet(&self.setup.net, x, Order::Gradient, ws);
        let lower = self.corners(x, &j.g).into_iter().map(|(_, _, d)| d.inf());
        lower.fold(f64::NEG_INFINITY, f64::max)
    }

    pub fn counterexample_at(&self, p: [f64; 2], ws: &mut Ws) -> Option<Counterexample> {
        let x = [iv(p[0], p[0]), iv(p[1], p[1])];
        let g = jet_portable(&self.setup.net, x, Order::Gradient, ws).g;
        self.counterexample_given(p, &g, ws)
    }

    /// [`Self::counterexample_at`] given ∇V at `p` in the portable intervals (a judge has
    /// it from its mean-value centre).
    fn counterexample_given(
        &self,
        p: [f64; 2],
        g_portable: &[Interval; 2],
        ws: &mut Ws,
    ) -> Option<Counterexample> {
        if !self.shape.contains_point(p) {
            return None;
        }
        let x = [iv(p[0], p[0]), iv(p[1], p[1])];
        // A quick rejection in the portable intervals: both arithmetics enclose the same
        // real value, so where the portable upper bound is negative at every corner, inari's
        // lower bound cannot reach 0 (docs/soundness.md §1).
        if (self.corners(x, g_portable).iter()).all(|c| c.2.sup() < 0.0) {
            return None;
        }
        let j = jet(&self.setup.net, x, Order::Gradient, ws);
        let (k, l, d) = (self.corners(x, &j.g).into_iter()).find(|c| c.2.inf() >= 0.0)?;
        let vd = iv(self.setup.params.speed.lo, self.setup.params.speed.hi) * d;
        Some(Counterexample {
            state: p,
            value: [vd.inf(), vd.sup()],
            at: format!("kappa = {k}, L = {l}, u = k.x"),
            circle_angle: None,
        })
    }
}

impl Judge for ControllerJudge<'_> {
    type Ws = Ws;
    fn workspace(&self) -> Ws {
        Ws::new(&self.setup.net)
    }

    fn judge(&self, b: &Box2, ws: &mut Ws) -> Judgement {
        let e = match self.shape.overlap(b) {
            Overlap::Disjoint => return Judgement::Outside,
            Overlap::Meets(e) => e,
        };
        let s = self.setup;
        let x = ivx(&e);
        // The Hessian at once: most judged boxes go on to the mean-value form, and its
        // jet holds the value and gradient the natural form needs (the same numbers).
        let j2 = cache::hessian(self.jets, &s.net, x, ws);
        let j1 = &j2;
        let nat: Vec<f64> = s
            .kappas
            .iter()
            .map(|&k| (self.lie(x, &j1.g, k) + dist_term(s.dist, &j1.g)).sup())
            .collect();
        if nat.iter().all(|&d| d < 0.0) {
            let worst = nat.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            return Judgement::Closed {
                by: Method::Interval,
                bound: pad(worst, true, 0.0),
            };
        }
        // Mean-value form (docs/soundness.md §6): ∂h/∂x from the Hessian of V and
        // sec²(sat(u))·sat′(u) with sat′ ∈ [0, 1]: the box reaches past A, where the law is
        // not proved unsaturated, so where the clip cut u's range sat′ may be 0 (or, at the
        // limit, anything in [0, 1]), and sec² is widened to [0, sec²].
        let cp = e.center();
        let c = [iv(cp[0], cp[0]), iv(cp[1], cp[1])];
        let jc = cache::gradient(self.jets, &s.net, c, ws);
        let (st, ct) = sin_cos(x[1]);
        let (tau, saturates) = self.tan_u(&x);
        let sec2 = iv(1.0, 1.0) + tau.sqr();
        let sec2 = if saturates { iv(0.0, sec2.sup()) } else { sec2 };
        let m = s.inv_l;
        let [vd, vt] = j2.g;
        let [hdd, hdt, htt] = j2.h;
        let (k1, k2) = (iv(self.k.k[0], self.k.k[0]), iv(self.k.k[1], self.k.k[1]));
        let ed = [x[0] - c[0], x[1] - c[1]];
        let dist = dist_term(s.dist, &j2.g);
        let mut worst = f64::NEG_INFINITY;
        let mut open = false;
        let mut w = [0.0f64; 2];
        for (i, &kappa) in s.kappas.iter().enumerate() {
            let phi = curvature_term(&mut Inari, &x[0], &ct, kappa);
            let kk = iv(kappa, kappa);
            let den = iv(1.0, 1.0) - x[0] * kk;
            let (phi_d, phi_t) = if kappa == 0.0 {
                (iv(0.0, 0.0), iv(0.0, 0.0))
            } else {
                (
                    quotient(kk.sqr() * ct, den.sqr()),
                    quotient(-(kk * st), den),
                )
            };
            let rate = tau * m - phi;
            let hd = hdd * st + hdt * rate + vt * (sec2 * k1 * m - phi_d);
            let ht = hdt * st + vd * ct + htt * rate + vt * (sec2 * k2 * m - phi_t);
            let hc = self.lie(c, &jc.g, kappa);
            let bound = (hc + hd * ed[0] + ht * ed[1] + dist).sup().min(nat[i]);
            if bound < 0.0 {
                worst = worst.max(bound);
            } else {
                open = true;
                w = [w[0].max((hd * ed[0]).mag()), w[1].max((ht * ed[1]).mag())];
            }
        }
        if !open {
            return Judgement::Closed {
                by: Method::MeanValue,
                bound: pad(worst, true, 0.0),
            };
        }
        if let Some(cex) = self.counterexample_given(cp, &jc.g, ws) {
            return Judgement::Counterexample(Box::new(cex));
        }
        let dim = if w[0].is_finite() && w[1].is_finite() && w != [0.0, 0.0] {
            if w[1] > w[0] { 1 } else { 0 }
        } else {
            e.widest()
        };
        Judgement::Split { dim }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clfcert_cert::Range;
    use std::path::Path;

    /// The prover's side of the checker's
    /// `regression_the_closed_loop_mean_value_form_holds_where_the_law_saturates` (a review,
    /// 2026-12-25: the mean-value form took the law's derivative as sec²(k·x)·k over the
    /// whole box, though it is 0 where the law saturates, and a box reaches past A). No
    /// point of A in a leaf closed by either form has a value (a lower bound of it) above
    /// the leaf's bound, on grids of boxes, with the paper's steering limit and with 0.5
    /// rad. This test did not fail on the old form, because the natural form, which the
    /// judge also takes, kept these leaves' bounds true; the checker's test, of the
    /// mean-value form alone, did.
    #[test]
    fn leaf_bounds_hold_where_the_law_saturates() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates");
        let m = clfcert_input::model::load_model(&dir.join("paper_car_2x6.json")).unwrap();
        let mut p = clfcert_input::vehicle::load_vehicle(&dir.join("paper_car.toml")).unwrap();
        let (mut mean_value, mut points) = (0, 0);
        for max_steer in [p.max_steer, 0.5] {
            p.max_steer = max_steer;
            let s = Setup::new(m.network.clone(), p.clone(), m.controller);
            let judge = ControllerJudge {
                setup: &s,
                k: m.controller.expect("a learned law"),
                shape: s.region,
                jets: None,
            };
            let mut ws = Ws::new(&s.net);
            for w in [0.025, 0.05, 0.1] {
                let n = (1.6 / w) as usize;
                let range = |i: usize| Range {
                    lo: -0.8 + w * i as f64,
                    hi: -0.8 + w * (i + 1) as f64,
                };
                for j in 0..n * n {
                    let b = Box2 {
                        d: range(j / n),
                        t: range(j % n),
                    };
                    let Judgement::Closed { by, bound } = judge.judge(&b, &mut ws) else {
                        continue;
                    };
                    mean_value += usize::from(by == Method::MeanValue);
                    let k = 8;
                    for (u, v) in (0..(k + 1) * (k + 1)).map(|i| (i / (k + 1), i % (k + 1))) {
                        let along = |r: Range, i: usize| r.lo + (r.hi - r.lo) * i as f64 / k as f64;
                        let q = [along(b.d, u), along(b.t, v)];
                        if s.region.contains_point(q) {
                            let value = judge.at_point(q, &mut ws);
                            assert!(
                                value <= bound,
                                "{b:?} ({by:?}) at {q:?}: {value} above {bound}"
                            );
                            points += 1;
                        }
                    }
                }
            }
        }
        assert!(
            mean_value > 100,
            "{mean_value} leaves closed by the mean-value form"
        );
        assert!(points > 10_000, "{points} points");
    }
}
