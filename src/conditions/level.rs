//! V strictly above (or below) a level on a set: positivity (V > 0 on A) and the two halves
//! of the ROA condition (V < τ on the inner disc, V > τ on the outer circle).
//!
//! Enclosures of V over a box E: natural (order 0), then the mean-value form
//! V(E) ⊆ V(c) + ∇V(E)·(E − c) (valid for Relu networks too: V is Lipschitz and the
//! Clarke-sound gradient enclosure contains every generalized gradient on E).

use super::{Setup, Ws, ivx, jet, jet_portable, pad};
use crate::bnb::{Judge, Judgement};
use crate::interval::iv;
use clfcert_cert::{Box2, Counterexample, Method, Shape};
use clfcert_core::activation::Order;
use clfcert_core::region::{BoxOps, Overlap, ShapeOps};
use inari::Interval;

/// Which side of the level V must be on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Side {
    /// V > level.
    Above,
    /// V < level.
    Below,
}

pub struct LevelJudge<'a> {
    pub setup: &'a Setup,
    pub shape: Shape,
    pub side: Side,
    pub level: f64,
    /// Report counterexamples (positivity); off for the ROA halves, where a point on the
    /// wrong side of an arbitrary τ refutes nothing.
    pub refute: bool,
}

impl LevelJudge<'_> {
    /// V enclosure at a point.
    pub fn value_at(&self, p: [f64; 2], ws: &mut Ws) -> Interval {
        jet(
            &self.setup.net,
            [iv(p[0], p[0]), iv(p[1], p[1])],
            Order::Value,
            ws,
        )
        .v
    }

    /// V enclosure over a box (natural extension).
    pub fn value_over(&self, b: &Box2, ws: &mut Ws) -> Interval {
        jet(&self.setup.net, ivx(b), Order::Value, ws).v
    }

    fn holds(&self, v: Interval) -> bool {
        match self.side {
            Side::Above => v.inf() > self.level,
            Side::Below => v.sup() < self.level,
        }
    }

    fn bound(&self, v: Interval) -> f64 {
        match self.side {
            Side::Above => v.inf(),
            Side::Below => v.sup(),
        }
    }

    fn padded(&self, v: Interval) -> f64 {
        pad(self.bound(v), self.side == Side::Below, self.level)
    }
}

impl Judge for LevelJudge<'_> {
    type Ws = Ws;
    fn workspace(&self) -> Ws {
        Ws::new(&self.setup.net)
    }

    fn judge(&self, b: &Box2, ws: &mut Ws) -> Judgement {
        let e = match self.shape.overlap(b) {
            Overlap::Disjoint => return Judgement::Outside,
            Overlap::Meets(e) => e,
        };
        let x = ivx(&e);
        let nat = jet(&self.setup.net, x, Order::Gradient, ws);
        if self.holds(nat.v) {
            return Judgement::Closed {
                by: Method::Interval,
                bound: self.padded(nat.v),
            };
        }
        let cp = e.center();
        let c = [iv(cp[0], cp[0]), iv(cp[1], cp[1])];
        let vc = jet_portable(&self.setup.net, c, Order::Value, ws).v;
        let (ed, et) = (x[0] - c[0], x[1] - c[1]);
        let mvf = vc + nat.g[0] * ed + nat.g[1] * et;
        let best = match self.side {
            Side::Above => iv(mvf.inf().max(nat.v.inf()), f64::INFINITY),
            Side::Below => iv(f64::NEG_INFINITY, mvf.sup().min(nat.v.sup())),
        };
        if self.holds(best) {
            return Judgement::Closed {
                by: Method::MeanValue,
                bound: self.padded(best),
            };
        }
        if self.refute && self.shape.contains_point(cp) {
            let wrong = match self.side {
                Side::Above => vc.sup() <= self.level,
                Side::Below => vc.inf() >= self.level,
            };
            if wrong {
                return Judgement::Counterexample(Box::new(Counterexample {
                    state: cp,
                    value: [vc.inf(), vc.sup()],
                    at: String::new(),
                    circle_angle: None,
                }));
            }
        }
        let w = [(nat.g[0] * ed).mag(), (nat.g[1] * et).mag()];
        let dim = if w[0].is_finite() && w[1].is_finite() && w != [0.0, 0.0] {
            if w[1] > w[0] { 1 } else { 0 }
        } else {
            e.widest()
        };
        Judgement::Split { dim }
    }
}
