//! Queries for one box: "is there a point of box ∩ set where the condition fails?"
//!
//! The box's own bounds and the set's exact polynomial constraints describe box ∩ set
//! exactly; every interval enclosure passed along (from the contracted box) is implied by
//! them. Smooth networks go through the generic network evaluation on the [`Smt`] algebra.
//! Piecewise-linear networks get an exact encoding of V (`ite`) and, for the decrease
//! condition, of the Clarke generalized gradient: with U the neurons whose pre-activation
//! may vanish on the box, ∂V(x) ⊆ conv{ξ(v) : v ∈ Πᵢ∈U {αᵢ, 1}, v consistent with x}, where
//! ξ(v) is the (constant) gradient of the linear piece with derivative pattern v and a
//! pattern is consistent with x when vᵢ = 1 if zᵢ(x) > 0 and vᵢ = αᵢ if zᵢ(x) < 0 (Clarke's
//! chain rule; the gradient is multilinear in the pattern, so the hull of the image of the
//! box of patterns is the hull of its vertices). The violation is searched over that hull
//! with convex weights λ_v, so a violation on a kink, for any generalized gradient, is found.

use super::rat;
use super::term::{Smt, Term};
use crate::conditions::Setup;
use crate::interval::iv;
use clfcert_cert::{Box2, Shape};
use clfcert_core::activation::Order;
use clfcert_core::arith::Algebra;
use clfcert_core::dynamics::{Frenet, decrease_tilde};
use clfcert_core::network::{Evaluate, Workspace};
use clfcert_core::region::{Overlap, ShapeOps};
use clfcert_input::activation::Activation;
use rug::Rational;

/// What a query tries to violate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Claim {
    /// D̃(x, κ) < 0 at the largest wheelbase (the query asks for D̃ ≥ 0).
    Decrease { kappa: f64 },
    /// V > level (the query asks for V ≤ level).
    Above(f64),
    /// V < level (the query asks for V ≥ level).
    Below(f64),
}

/// At most this many possibly-kinked neurons per box (2^k vertices).
pub const MAX_KINKS: usize = 8;

/// The query for `claim` on `b` ∩ `shape`, or `None` when no query is needed (the box misses
/// the set) or possible (too many kinks, or kinked neurons in a network that is not
/// piecewise linear).
pub fn query(setup: &Setup, shape: Shape, b: &Box2, claim: Claim) -> Option<String> {
    let e = match shape.overlap(b) {
        Overlap::Disjoint => return None,
        Overlap::Meets(e) => e,
    };
    let mut s = Smt::new();
    let d = Term {
        e: s.q.named("d"),
        iv: iv(e.d.lo, e.d.hi),
    };
    let t = Term {
        e: s.q.named("t"),
        iv: iv(e.t.lo, e.t.hi),
    };
    // box ∩ set, exactly.
    s.q.assert(format!("(<= {} d {})", rat(b.d.lo), rat(b.d.hi)));
    s.q.assert(format!("(<= {} t {})", rat(b.t.lo), rat(b.t.hi)));
    let n2 = "(+ (* d d) (* t t))";
    let sq = |r: f64| format!("(* {0} {0})", rat(r));
    match shape {
        Shape::Annulus { r_in, r_out } => {
            s.q.assert(format!("(<= {} {n2})", sq(r_in)));
            s.q.assert(format!("(<= {n2} {})", sq(r_out)));
        }
        Shape::Disc { r } => s.q.assert(format!("(<= {n2} {})", sq(r))),
        Shape::Circle { r } => s.q.assert(format!("(= {n2} {})", sq(r))),
    }
    let net = &setup.net;
    match claim {
        Claim::Above(level) | Claim::Below(level) => {
            let mut ws = Workspace::new(net, d.clone());
            let v = net.eval(&mut s, [d, t], Order::Value, &mut ws).v;
            let op = if matches!(claim, Claim::Above(_)) {
                "<="
            } else {
                ">="
            };
            s.q.assert(format!("({op} {} {})", v.e, rat(level)));
        }
        Claim::Decrease { kappa } => {
            let g = if net.is_piecewise_linear() {
                clarke_gradient(setup, &mut s, &d, &t)?
            } else {
                let mut ws = Workspace::new(net, d.clone());
                net.eval(&mut s, [d.clone(), t.clone()], Order::Gradient, &mut ws)
                    .g
            };
            let (sin_t, cos_t) = (s.sin(&t), s.cos(&t));
            let a = setup.authority;
            let auth = s.free("k", a);
            // The disturbance weights, as free constants within their enclosures (absent
            // without a disturbance, so that queries without one are unchanged).
            let dist = setup.dist.map(|w| [s.free("wd", w[0]), s.free("wt", w[1])]);
            let fx = Frenet { d, sin_t, cos_t };
            let dt = decrease_tilde(&mut s, &g, &fx, kappa, &auth, dist.as_ref());
            s.q.assert(format!("(>= {} 0.0)", dt.e));
        }
    }
    Some(s.q.text())
}

/// Exact Clarke-gradient terms of a piecewise-linear network over the box (see the module
/// documentation); `None` with more than [`MAX_KINKS`] possibly-kinked neurons, or with a
/// smooth activation next to a kinked neuron.
fn clarke_gradient(setup: &Setup, s: &mut Smt, d: &Term, t: &Term) -> Option<[Term; 2]> {
    let net = &setup.net;
    // Forward pass: exact values, pre-activation terms, and each neuron's derivative choices.
    let mut prev = vec![d.clone(), t.clone()];
    let mut choices: Vec<Vec<Vec<Rational>>> = Vec::new(); // [layer][neuron] -> derivative options
    let mut kinks: Vec<(usize, usize, Term, Rational)> = Vec::new(); // (layer, neuron, z, alpha)
    for (li, layer) in net.layers().iter().enumerate() {
        let mut next = Vec::with_capacity(layer.outputs);
        let mut opts = Vec::with_capacity(layer.outputs);
        for j in 0..layer.outputs {
            let z = s.affine(layer.row(j), &prev, layer.bias[j]);
            let act = s.activation(layer.activation, &z, Order::Value);
            let alpha = match layer.activation {
                Activation::Relu => Some(0.0),
                Activation::LeakyRelu { alpha } => Some(alpha),
                Activation::Identity => None,
                _ => return None, // smooth and kinked activations mixed: not piecewise linear
            };
            let o = match alpha {
                None => vec![Rational::from(1)],
                Some(a) => {
                    let a = Rational::from_f64(a).expect("finite alpha");
                    if z.iv.inf() > 0.0 {
                        vec![Rational::from(1)]
                    } else if z.iv.sup() < 0.0 {
                        vec![a]
                    } else {
                        kinks.push((li, j, z.clone(), a.clone()));
                        vec![a, Rational::from(1)]
                    }
                }
            };
            opts.push(o);
            next.push(act.v);
        }
        choices.push(opts);
        prev = next;
    }
    if kinks.len() > MAX_KINKS {
        return None;
    }
    // The gradient of each linear piece, exactly, and the convex weights.
    let mut gd = Vec::new();
    let mut gt = Vec::new();
    let mut sum = String::from("(+ 0.0");
    for mask in 0u32..(1u32 << kinks.len()) {
        let pick = |li: usize, j: usize| -> Rational {
            let opt = &choices[li][j];
            if opt.len() == 1 {
                return opt[0].clone();
            }
            let k = kinks
                .iter()
                .position(|(l, n, _, _)| *l == li && *n == j)
                .expect("kink");
            opt[((mask >> k) & 1) as usize].clone()
        };
        let xi = piece_gradient(setup, &pick);
        let lam = s.free("l", iv(0.0, 1.0)).e;
        for (k, (_, _, z, _)) in kinks.iter().enumerate() {
            if (mask >> k) & 1 == 1 {
                s.q.assert(format!("(=> (< {} 0.0) (= {lam} 0.0))", z.e));
            } else {
                s.q.assert(format!("(=> (> {} 0.0) (= {lam} 0.0))", z.e));
            }
        }
        sum.push_str(&format!(" {lam}"));
        gd.push(format!("(* {lam} {})", rational(&xi[0])));
        gt.push(format!("(* {lam} {})", rational(&xi[1])));
    }
    sum.push(')');
    s.q.assert(format!("(= {sum} 1.0)"));
    let g0 = s.define(
        "gd",
        format!("(+ 0.0 {})", gd.join(" ")),
        inari::Interval::ENTIRE,
    );
    let g1 = s.define(
        "gt",
        format!("(+ 0.0 {})", gt.join(" ")),
        inari::Interval::ENTIRE,
    );
    Some([g0, g1])
}

/// The gradient of the linear piece with derivative `pick(layer, neuron)`, exactly.
fn piece_gradient(setup: &Setup, pick: &dyn Fn(usize, usize) -> Rational) -> [Rational; 2] {
    let mut g: Vec<[Rational; 2]> = vec![
        [Rational::from(1), Rational::from(0)],
        [Rational::from(0), Rational::from(1)],
    ];
    for (li, layer) in setup.net.layers().iter().enumerate() {
        let mut next = Vec::with_capacity(layer.outputs);
        for j in 0..layer.outputs {
            let mut acc = [Rational::from(0), Rational::from(0)];
            for (i, w) in layer.row(j).iter().enumerate() {
                let w = Rational::from_f64(*w).expect("finite weight");
                for k in 0..2 {
                    acc[k] += Rational::from(&w * &g[i][k]);
                }
            }
            let p = pick(li, j);
            next.push([acc[0].clone() * &p, acc[1].clone() * &p]);
        }
        g = next;
    }
    g.swap_remove(0)
}

fn rational(r: &Rational) -> String {
    let (n, d) = (r.numer(), r.denom());
    let body = format!("(/ {}.0 {}.0)", n.clone().abs(), d);
    if *n < 0 { format!("(- {body})") } else { body }
}
