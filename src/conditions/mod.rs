//! The CLF conditions of docs/math.md as box judges for the branch and bound ([`crate::bnb`]).
//!
//! - [`decrease`]: D(x, κ) < 0 on A for all parameters (the exact ∃u closed form);
//! - [`level`]: V above / below a level on a set (positivity V > 0 on A, and the two halves
//!   of the ROA condition β_in < β*);
//! - [`controller`]: the learned linear law u = k·x (paper's form).
//!
//! All enclosures here are inari intervals; the activations come from
//! [`crate::activation`], sin/cos from [`crate::elementary`].

pub mod controller;
pub mod decrease;
pub mod level;

use crate::interval::{Inari, iv};
use clfcert_cert::{Box2, LinearController, Params, Shape};
use clfcert_core::activation::Order;
use clfcert_core::network::{Evaluate, Jet, Workspace};
use clfcert_input::network::Network;
use inari::Interval;
use serde::{Deserialize, Serialize};

/// The conditions clfcert can prove.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConditionKind {
    /// D(x, κ) < 0 on A: some admissible steering decreases V.
    Decrease,
    /// V > 0 on A (the paper's positivity).
    Positivity,
    /// β_in < β*: the level sets between them are invariant (docs/math.md, "Level sets").
    Roa,
    /// |k·x| ≤ u_max on A for the learned linear law.
    ControllerBound,
    /// ∇V·f(x, k·x) < 0 on A for the learned linear law.
    ControllerDecrease,
}

impl ConditionKind {
    pub const ALL: [ConditionKind; 5] = [
        ConditionKind::Decrease,
        ConditionKind::Positivity,
        ConditionKind::Roa,
        ConditionKind::ControllerBound,
        ConditionKind::ControllerDecrease,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            ConditionKind::Decrease => "decrease",
            ConditionKind::Positivity => "positivity",
            ConditionKind::Roa => "roa",
            ConditionKind::ControllerBound => "controller_bound",
            ConditionKind::ControllerDecrease => "controller_decrease",
        }
    }

    pub fn from_name(s: &str) -> Option<ConditionKind> {
        ConditionKind::ALL.into_iter().find(|k| k.name() == s)
    }

    /// What the condition states, for reports.
    pub fn statement(&self) -> &'static str {
        match self {
            ConditionKind::Decrease => "max over A of D(x,k) < 0 (some |u| <= u_max decreases V)",
            ConditionKind::Positivity => "min over A of V > 0",
            ConditionKind::Roa => "beta_in = max V on |x| <= r_in  <  beta* = min V on |x| = r_out",
            ConditionKind::ControllerBound => "max over A of |k.x| <= u_max (unsaturated law)",
            ConditionKind::ControllerDecrease => "max over A of grad V . f(x, k.x) < 0",
        }
    }

    /// The unit of the margin.
    pub fn margin_meaning(&self) -> &'static str {
        match self {
            ConditionKind::Decrease => "max_A D (slowest speed), must be < 0",
            ConditionKind::Positivity => "min_A V, must be > 0",
            ConditionKind::Roa => "beta* - beta_in, must be > 0",
            ConditionKind::ControllerBound => "u_max - max_A |k.x| (rad), must be >= 0",
            ConditionKind::ControllerDecrease => {
                "max_A grad V . f(x, k.x) (slowest speed), must be < 0"
            }
        }
    }
}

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

/// Per-thread scratch: a network workspace.
pub struct Ws {
    pub net: Workspace<Interval>,
}

impl Ws {
    pub fn new(net: &Network) -> Ws {
        Ws {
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

/// Evaluates the network over a box (or point) up to `order`.
pub fn jet(net: &Network, x: [Interval; 2], order: Order, ws: &mut Ws) -> Jet<Interval> {
    net.eval(&mut Inari, x, order, &mut ws.net)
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
