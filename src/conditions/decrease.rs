//! The decrease condition D̃(x, κ) < 0 on a set, for every curvature endpoint, at the
//! largest wheelbase (worst case) with the authority T/L enclosed.
//!
//! Two enclosures of sup D̃ over a box E, the better one kept (both are upper bounds):
//! 1. natural: D̃ evaluated with the interval gradient of V over E;
//! 2. mean-value: D̃(E) ⊆ D̃(c) + ∇D̃(E)·(E − c) around the centre c, with ∇D̃ from the
//!    interval Hessian of V (docs/soundness.md, "Mean-value form of D"). |V_θ| is smooth
//!    where V_θ has one sign on E; otherwise sup D̃ ≤ sup g − (T/L)·inf |V_θ| with
//!    g = V_d sin θ − V_θ φ and inf |V_θ| ≥ |V_θ(c)| − |∇V_θ(E)·(E − c)|.

use super::cache::{self, JetCache};
use super::{Setup, Ws, ivx, jet, jet_portable, pad, sin_cos};
use crate::bnb::{Judge, Judgement};
use crate::interval::{Inari, iv, quotient};
use clfcert_cert::{Box2, Counterexample, Method, Shape};
use clfcert_core::activation::Order;
use clfcert_core::dynamics::{Frenet, curvature_term, decrease_tilde};
use clfcert_core::network::Jet;
use clfcert_core::region::{BoxOps, Overlap, ShapeOps};
use inari::Interval;

/// Judges D̃ < `below` on `shape` (normally D̃ < 0 on the region A).
pub struct DecreaseJudge<'a> {
    pub setup: &'a Setup,
    pub shape: Shape,
    /// Curvatures to check (endpoints of the curvature interval).
    pub kappas: Vec<f64>,
    /// The steering authority T/L_max, enclosed (`analyze` varies it to find u_req).
    pub authority: Interval,
    /// The strict upper bound to prove (0 for the decrease condition; negative values prove
    /// a margin, for the convergence-time bound).
    pub below: f64,
    /// Restrict the set to {V ≤ cap} (for S_c ∩ A): boxes with V > cap are dropped.
    pub cap: Option<f64>,
    /// Restrict the set to {V ≥ floor} (for the ultimate bound): boxes with V < floor are
    /// dropped.
    pub floor: Option<f64>,
    /// The disturbance weights (`Setup::dist`; `analyze` varies them for the margin).
    pub dist: Option<[Interval; 2]>,
    /// The run's shared jets, if any ([`super::cache`]).
    pub jets: Option<&'a JetCache>,
}

impl<'a> DecreaseJudge<'a> {
    pub fn new(setup: &'a Setup) -> Self {
        DecreaseJudge {
            setup,
            shape: setup.region,
            kappas: setup.kappas.clone(),
            authority: setup.authority,
            below: 0.0,
            cap: None,
            floor: None,
            dist: setup.dist,
            jets: None,
        }
    }
}

/// φ = κ cos θ/(1 − dκ) and its partial derivatives over a box.
struct Phi {
    v: Interval,
    dd: Interval,
    dt: Interval,
}

fn phi(d: Interval, st: Interval, ct: Interval, kappa: f64) -> Phi {
    let zero = iv(0.0, 0.0);
    if kappa == 0.0 {
        return Phi {
            v: zero,
            dd: zero,
            dt: zero,
        };
    }
    let k = iv(kappa, kappa);
    let den = iv(1.0, 1.0) - d * k;
    Phi {
        v: quotient(k * ct, den),
        dd: quotient(k.sqr() * ct, den.sqr()),
        dt: quotient(-(k * st), den),
    }
}

/// The mean-value upper bound of D̃ (robust with `dist`) over `x` (box) around `c` (point),
/// given the order-2 jet over the box and the order-1 jet at the centre. Also returns the
/// per-dimension contributions |∂D̃|·|E − c|, which guide the split.
pub fn mean_value_sup(
    auth: Interval,
    dist: Option<[Interval; 2]>,
    x: [Interval; 2],
    c: [Interval; 2],
    jb: &Jet<Interval>,
    jc: &Jet<Interval>,
    kappa: f64,
) -> (f64, [f64; 2]) {
    let (st, ct) = sin_cos(x[1]);
    let (sc, cc) = sin_cos(c[1]);
    let e = [x[0] - c[0], x[1] - c[1]];
    let [vd, vt] = jb.g;
    let [hdd, hdt, htt] = jb.h;
    let p = phi(x[0], st, ct, kappa);
    let phi_c = curvature_term(&mut Inari, &c[0], &cc, kappa);
    // ∂g/∂d and ∂g/∂θ for g = V_d sin θ − V_θ φ (without the |V_θ| term).
    let mut gd = hdd * st - hdt * p.v - vt * p.dd;
    let mut gt = hdt * st + vd * ct - htt * p.v - vt * p.dt;
    let mut gc = jc.g[0] * sc - jc.g[1] * phi_c;
    let auth = dist.map_or(auth, |w| auth - w[1]);
    let rest = match dist {
        Some(w) => slip_term(w[0], jb, jc, e, (&mut gc, &mut gd, &mut gt)),
        None => iv(0.0, 0.0),
    };
    let sign = sign_of(vt);
    let (bound, w) = if sign != 0.0 {
        // h = g − s·(T/L)·V_θ is smooth on the box.
        let s = iv(sign, sign) * auth;
        let hd = gd - hdt * s;
        let ht = gt - htt * s;
        let hc = match dist {
            // The nominal form as it always was (bounds in certificates stay bit-identical).
            None => jc.g[0] * sc - jc.g[1] * (phi_c + s),
            Some(_) => gc - jc.g[1] * s,
        };
        let bound = hc + hd * e[0] + ht * e[1];
        (bound.sup(), [(hd * e[0]).mag(), (ht * e[1]).mag()])
    } else {
        let g_sup = (gc + gd * e[0] + gt * e[1]).sup();
        let delta = hdt * e[0] + htt * e[1]; // V_θ(x) − V_θ(c)
        let abs_min = (iv(jc.g[1].mig(), jc.g[1].mig()) - iv(delta.mag(), delta.mag()))
            .inf()
            .max(0.0);
        let abs = if auth.inf() >= 0.0 {
            iv(abs_min, abs_min)
        } else {
            // The disturbance outweighs the steering: −auth·|V_θ| grows with |V_θ|.
            let abs_max = (iv(jc.g[1].mag(), jc.g[1].mag()) + iv(delta.mag(), delta.mag())).sup();
            iv(abs_min, abs_max)
        };
        let bound = iv(g_sup, g_sup) - auth * abs;
        (
            bound.sup(),
            [
                (gd * e[0]).mag() + (hdt * e[0]).mag(),
                (gt * e[1]).mag() + (htt * e[1]).mag(),
            ],
        )
    };
    if dist.is_some() {
        ((iv(bound, bound) + rest).sup(), w)
    } else {
        (bound, w)
    }
}

/// 1 or −1 when the interval has that sign throughout, else 0.
fn sign_of(x: Interval) -> f64 {
    if x.inf() > 0.0 {
        1.0
    } else if x.sup() < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The slip term w_d·|V_d| of the robust D̃: where V_d keeps its sign on the box it joins g
/// (value at the centre and gradient over the box, added into `g`) and 0 is returned;
/// otherwise g is left alone and the term's sup w_d·(|V_d(c)| + |∇V_d(E)·(E − c)|) returned.
fn slip_term(
    w: Interval,
    jb: &Jet<Interval>,
    jc: &Jet<Interval>,
    e: [Interval; 2],
    g: (&mut Interval, &mut Interval, &mut Interval),
) -> Interval {
    let [hdd, hdt, _] = jb.h;
    let sign = sign_of(jb.g[0]);
    if sign != 0.0 {
        let sw = iv(sign, sign) * w;
        *g.0 += sw * jc.g[0];
        *g.1 += sw * hdd;
        *g.2 += sw * hdt;
        iv(0.0, 0.0)
    } else {
        let change = (hdd * e[0] + hdt * e[1]).mag();
        w * (iv(jc.g[0].mag(), jc.g[0].mag()) + iv(change, change))
    }
}

impl DecreaseJudge<'_> {
    /// D̃ enclosure at a point for curvature κ.
    pub fn at_point(&self, p: [f64; 2], kappa: f64, ws: &mut Ws) -> Interval {
        let x = [iv(p[0], p[0]), iv(p[1], p[1])];
        let j = jet(&self.setup.net, x, Order::Gradient, ws);
        self.tilde_at(x, &j.g, kappa)
    }

    /// D̃ at the point x for curvature κ, given ∇V there.
    fn tilde_at(&self, x: [Interval; 2], g: &[Interval; 2], kappa: f64) -> Interval {
        let (sin_t, cos_t) = sin_cos(x[1]);
        let fx = Frenet {
            d: x[0],
            sin_t,
            cos_t,
        };
        decrease_tilde(
            &mut Inari,
            g,
            &fx,
            kappa,
            &self.authority,
            self.dist.as_ref(),
        )
    }

    /// A counterexample at `p` if D̃(p, κ) ≥ `below` is proved for some κ and p ∈ set is
    /// proved (and V(p) ≤ cap with a cap, V(p) ≥ floor with a floor).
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
        // A quick rejection in the portable intervals: both arithmetics enclose the same
        // real D̃, so where the portable upper bound is below `below` for every κ, so is
        // the true D̃ and inari's lower bound cannot reach `below` (docs/soundness.md §1).
        let x = [iv(p[0], p[0]), iv(p[1], p[1])];
        if (self.kappas.iter()).all(|&k| self.tilde_at(x, g_portable, k).sup() < self.below) {
            return None;
        }
        if self.cap.is_some() || self.floor.is_some() {
            let v = jet(
                &self.setup.net,
                [iv(p[0], p[0]), iv(p[1], p[1])],
                Order::Value,
                ws,
            )
            .v;
            if self.cap.is_some_and(|cap| v.sup() > cap) || self.floor.is_some_and(|f| v.inf() < f)
            {
                return None;
            }
        }
        for &k in &self.kappas {
            let d = self.at_point(p, k, ws);
            if d.inf() >= self.below {
                let vd = iv(self.setup.params.speed.lo, self.setup.params.speed.hi) * d;
                return Some(Counterexample {
                    state: p,
                    value: [vd.inf(), vd.sup()],
                    at: format!(
                        "kappa = {k}, L = {} (largest wheelbase)",
                        self.setup.params.wheelbase.hi
                    ),
                    circle_angle: None,
                });
            }
        }
        None
    }
}

impl Judge for DecreaseJudge<'_> {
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
        let (sin_t, cos_t) = sin_cos(x[1]);
        let fx = Frenet {
            d: x[0],
            sin_t,
            cos_t,
        };
        // The Hessian at once: most judged boxes go on to the mean-value form, and its
        // jet holds the value and gradient the natural form needs (the same numbers).
        let j2 = cache::hessian(self.jets, &s.net, x, ws);
        let j1 = &j2;
        if self.cap.is_some_and(|cap| j1.v.inf() > cap)
            || self.floor.is_some_and(|f| j1.v.sup() < f)
        {
            return Judgement::Outside; // the box lies outside S_cap (or below the floor)
        }
        let below = self.below;
        let mut worst = f64::NEG_INFINITY;
        let mut pending = Vec::new();
        for &k in &self.kappas {
            let d = decrease_tilde(
                &mut Inari,
                &j1.g,
                &fx,
                k,
                &self.authority,
                self.dist.as_ref(),
            )
            .sup();
            if d < below {
                worst = worst.max(d);
            } else {
                pending.push((k, d));
            }
        }
        if pending.is_empty() {
            return Judgement::Closed {
                by: Method::Interval,
                bound: pad(worst, true, below),
            };
        }
        let cp = e.center();
        let c = [iv(cp[0], cp[0]), iv(cp[1], cp[1])];
        let jc = cache::gradient(self.jets, &s.net, c, ws);
        let mut open = false;
        let mut contrib = [0.0f64; 2];
        for (k, nat) in pending {
            let (m, w) = mean_value_sup(self.authority, self.dist, x, c, &j2, &jc, k);
            let bound = nat.min(m);
            if bound < below {
                worst = worst.max(bound);
            } else {
                open = true;
                contrib = [contrib[0].max(w[0]), contrib[1].max(w[1])];
            }
        }
        if !open {
            return Judgement::Closed {
                by: Method::MeanValue,
                bound: pad(worst, true, below),
            };
        }
        if let Some(cex) = self.counterexample_given(cp, &jc.g, ws) {
            return Judgement::Counterexample(Box::new(cex));
        }
        let dim = if contrib[0].is_finite() && contrib[1].is_finite() && contrib != [0.0, 0.0] {
            if contrib[1] > contrib[0] { 1 } else { 0 }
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

    /// Regression (a review, 2026-12-25): a box whose mean-value centre lies exactly on the
    /// curvature term's pole d·κ = 1 (κ = ±2 with the centre at d = 0.5, as `analyze`'s
    /// direct curvature search can try) divided by {0}, which inari makes the empty set;
    /// its sup −∞ closed the box, with bound −1.104 where a point of A has D̃ = 12.41. Now
    /// such boxes are not closed below a value that a point of them in A reaches.
    #[test]
    fn regression_a_centre_on_the_curvature_pole_closes_nothing() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("certificates");
        let m = clfcert_input::model::load_model(&dir.join("paper_car_2x6.json")).unwrap();
        let p = clfcert_input::vehicle::load_vehicle(&dir.join("paper_car.toml")).unwrap();
        let s = Setup::new(m.network, p, None);
        let mut judge = DecreaseJudge::new(&s);
        judge.kappas = vec![-2.0, 2.0];
        let mut ws = Ws::new(&s.net);
        let (mut boxes, mut points) = (0, 0);
        for (lo, hi) in [(0.25, 0.75), (0.45, 0.55), (0.375, 0.625)] {
            for i in 0..24 {
                let t = -0.6 + 0.05 * i as f64;
                let b = Box2 {
                    d: Range { lo, hi },
                    t: Range {
                        lo: t,
                        hi: t + 0.05,
                    },
                };
                boxes += 1;
                let Judgement::Closed { bound, .. } = judge.judge(&b, &mut ws) else {
                    continue;
                };
                for q in (0..=8).map(|u| [lo + (hi - lo) * u as f64 / 8.0, t + 0.025]) {
                    if !s.region.contains_point(q) || q[0] * 2.0 >= 1.0 {
                        continue; // outside A, or at or past the pole
                    }
                    for kappa in [-2.0, 2.0] {
                        let d = judge.at_point(q, kappa, &mut ws).inf();
                        assert!(d <= bound, "{b:?} closed below {bound}, at {q:?}: {d}");
                        points += 1;
                    }
                }
            }
        }
        assert_eq!(boxes, 72);
        // Before the fix 18 of the boxes closed, and points of them were checked and failed.
        eprintln!("{points} points of closed boxes checked");
        // The curvature term at the pole itself is the whole line, not the empty set.
        let at = iv(0.5, 0.5);
        let p = phi(at, iv(0.6, 0.6), iv(0.8, 0.8), 2.0);
        for v in [p.v, p.dd, p.dt] {
            assert!(!v.is_empty() && v.sup() == f64::INFINITY, "{v:?}");
        }
        let c = curvature_term(&mut Inari, &at, &iv(0.8, 0.8), 2.0);
        assert!(!c.is_empty() && c.sup() == f64::INFINITY, "{c:?}");
    }
}
