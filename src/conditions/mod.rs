//! The CLF conditions of docs/math.md as box judges for the branch and bound ([`crate::bnb`]).
//!
//! - [`decrease`]: D(x, κ) < 0 on A for all parameters (the exact ∃u closed form);
//! - [`level`]: V above / below a level on a set (positivity V > 0 on A, and the two halves
//!   of the ROA condition β_in < β*);
//! - [`controller`]: the learned linear law u = k·x (paper's form).
//!
//! All enclosures here are inari intervals; the activations come from
//! [`clfcert_core::activation`], sin/cos from [`clfcert_core::elementary`].

#![deny(clippy::disallowed_methods)] // libm refused: clfcert_core::float (docs/determinism.md)

pub mod cache;
pub mod controller;
pub mod decrease;
pub mod level;

use crate::interval::{Inari, iv};
use clfcert_cert::{Box2, Disturbance, LinearController, Params, Shape};
use clfcert_core::activation::Order;
use clfcert_core::arith::{Ivl, Portable};
use clfcert_core::network::{Evaluate, Jet, Workspace};
use clfcert_input::network::Network;
use inari::Interval;

/// Everything the judges need, derived once from the model and the parameters.
#[derive(Clone, Debug)]
pub struct Setup {
    pub net: Network,
    pub params: Params,
    pub controller: Option<LinearController>,
    /// The Lyapunov region A.
    pub region: Shape,
    /// T = tan(u_max), enclosed (MPFR, once).
    pub tan_max: Interval,
    /// T / L_max: the steering authority in D̃ at the worst wheelbase.
    pub authority: Interval,
    /// 1/L over the wheelbase range.
    pub inv_l: Interval,
    /// The curvatures to check: the endpoints of the curvature interval.
    pub kappas: Vec<f64>,
    /// The vehicle's disturbance as weights [a, b]/v_lo of |V_d| and |V_θ| in D̃
    /// (`clfcert_core::dynamics`); `None` without one.
    pub dist: Option<[Interval; 2]>,
}

/// w_d |V_d| + w_θ |V_θ| over the gradient enclosure `g` (0 without a disturbance): the
/// disturbance's share of the robust Lie derivative (natural form).
pub fn dist_term(dist: Option<[Interval; 2]>, g: &[Interval; 2]) -> Interval {
    match dist {
        Some(w) => w[0] * g[0].abs() + w[1] * g[1].abs(),
        None => iv(0.0, 0.0),
    }
}

/// The weights [a, b]/v_lo of a disturbance in D̃'s units, enclosed.
pub fn dist_weights(w: Option<Disturbance>, v_lo: f64) -> Option<[Interval; 2]> {
    w.map(|w| {
        [
            iv(w.d, w.d) / iv(v_lo, v_lo),
            iv(w.theta, w.theta) / iv(v_lo, v_lo),
        ]
    })
}

impl Setup {
    pub fn new(net: Network, params: Params, controller: Option<LinearController>) -> Setup {
        let tan_max = iv(params.max_steer, params.max_steer).tan();
        let l = iv(params.wheelbase.lo, params.wheelbase.hi);
        let authority = tan_max / iv(params.wheelbase.hi, params.wheelbase.hi);
        Setup {
            region: Shape::Annulus {
                r_in: params.r_in,
                r_out: params.r_out,
            },
            kappas: params.curvature.endpoints(),
            dist: dist_weights(params.disturbance, params.speed.lo),
            inv_l: l.recip(),
            tan_max,
            authority,
            net,
            params,
            controller,
        }
    }

    /// Scales a D̃-type bound to D = v·D̃ at the worst speed for a negative margin (the
    /// slowest), rounded outward; `upper` selects the rounding direction.
    pub fn scale_by_speed(&self, x: f64, upper: bool) -> f64 {
        let v = iv(self.params.speed.lo, self.params.speed.lo);
        let p = v * iv(x, x);
        if upper { p.sup() } else { p.inf() }
    }
}

/// Per-thread scratch: the network workspaces of the two arithmetics.
pub struct Ws {
    pub net: Workspace<Interval>,
    pub portable: Workspace<Ivl>,
}

impl Ws {
    pub fn new(net: &Network) -> Ws {
        Ws {
            portable: Workspace::new(net, Ivl::point(0.0)),
            net: Workspace::new(net, iv(0.0, 0.0)),
        }
    }
}

/// The box as inari intervals.
pub fn ivx(b: &Box2) -> [Interval; 2] {
    [iv(b.d.lo, b.d.hi), iv(b.t.lo, b.t.hi)]
}

/// sin and cos of an interval of θ.
pub fn sin_cos(t: Interval) -> (Interval, Interval) {
    use clfcert_core::arith::Algebra;
    (Inari.sin(&t), Inari.cos(&t))
}

/// Evaluates the network over a box (or point) up to `order`. A box is evaluated in the
/// portable intervals (round to nearest, one ulp outward: no rounding-mode switch per
/// operation, which made inari's products most of a proof's time); a point in inari's,
/// which are exact wherever the operations are (so a D that is exactly 0 at a
/// counterexample of a piecewise-linear network is refuted, not left inconclusive).
/// docs/soundness.md §1 argues both.
pub fn jet(net: &Network, x: [Interval; 2], order: Order, ws: &mut Ws) -> Jet<Interval> {
    if x[0].is_singleton() && x[1].is_singleton() {
        return net.eval(&mut Inari, x, order, &mut ws.net);
    }
    jet_portable(net, x, order, ws)
}

/// [`jet`] in the portable intervals even at a point: for the centre of a mean-value form,
/// where the last ulp never decides a verdict.
pub fn jet_portable(net: &Network, x: [Interval; 2], order: Order, ws: &mut Ws) -> Jet<Interval> {
    let xp = [0, 1].map(|i| Ivl::new(x[i].inf(), x[i].sup()));
    let j = net.eval(&mut Portable, xp, order, &mut ws.portable);
    let c = |y: Ivl| iv(y.lo, y.hi);
    Jet {
        v: c(j.v),
        g: j.g.map(c),
        h: j.h.map(c),
    }
}

/// Records a bound a hair weaker than computed, so that the independent checker, whose
/// activation enclosures (MPFR) differ from the prover's in the last digits, can confirm
/// it. `upper` = the bound is an upper bound. Returns `x` if padding would cross `limit`.
pub fn pad(x: f64, upper: bool, limit: f64) -> f64 {
    let p = 1e-12 * (1.0 + x.abs());
    let y = if upper { x + p } else { x - p };
    if (upper && y < limit) || (!upper && y > limit) {
        y
    } else {
        x
    }
}
