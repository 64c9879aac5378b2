//! The checker's evaluation of the network: V, its gradient and Hessian over a box in the
//! checker's own fast intervals and tanh, exp and logistic enclosures (`ival.rs`,
//! `exp.rs`), or at a point in inari's intervals with MPFR (correctly rounded, exact where
//! the operations are). Shares no evaluation code with the prover, which uses table-based
//! enclosures and a generic evaluator.

use crate::exp;
use crate::ival::Iv;
use clfcert_input::activation::Activation;
use clfcert_input::network::Network;
use inari::{Interval, const_interval};

pub(crate) const ZERO: Interval = const_interval!(0.0, 0.0);
pub(crate) const ONE: Interval = const_interval!(1.0, 1.0);

pub(crate) fn pt(x: f64) -> Interval {
    Interval::try_from((x, x)).unwrap_or(Interval::ENTIRE)
}

pub(crate) fn span(lo: f64, hi: f64) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

/// Value, gradient and Hessian (dd, dθ, θθ) of V over a box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Taylor {
    pub v: Interval,
    pub g: [Interval; 2],
    pub h: [Interval; 3],
}

/// The two arithmetics the network is evaluated in: the checker's fast intervals with its
/// own elementary enclosures (`Iv`, for boxes: thousands per audit) and inari's intervals
/// with MPFR (`Interval`, for the few points a claim is re-checked at: counterexamples,
/// witnesses, V(0)), which are exact wherever the operations are, so a D that is exactly
/// 0 at a counterexample of a piecewise-linear network is confirmed ≥ 0.
pub(crate) trait Arith:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::AddAssign
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
{
    fn of(x: Interval) -> Self;
    fn inari(self) -> Interval;
    fn num(x: f64) -> Self;
    fn scale(self, w: f64) -> Self;
    fn sqr(self) -> Self;
    fn tanh(self) -> Self;
    fn logistic(self) -> Self;
    fn exp(self) -> Self;
}

impl Arith for Iv {
    fn of(x: Interval) -> Iv {
        Iv::of(x)
    }
    fn inari(self) -> Interval {
        self.to_inari()
    }
    fn num(x: f64) -> Iv {
        Iv::pt(x)
    }
    fn scale(self, w: f64) -> Iv {
        Iv::scale(self, w)
    }
    fn sqr(self) -> Iv {
        Iv::sqr(self)
    }
    fn tanh(self) -> Iv {
        exp::tanh(self)
    }
    fn logistic(self) -> Iv {
        exp::logistic(self)
    }
    fn exp(self) -> Iv {
        exp::exp(self)
    }
}

impl Arith for Interval {
    fn of(x: Interval) -> Interval {
        x
    }
    fn inari(self) -> Interval {
        self
    }
    fn num(x: f64) -> Interval {
        pt(x)
    }
    fn scale(self, w: f64) -> Interval {
        pt(w) * self
    }
    fn sqr(self) -> Interval {
        Interval::sqr(self)
    }
    fn tanh(self) -> Interval {
        Interval::tanh(self)
    }
    fn logistic(self) -> Interval {
        (ONE + (-self).exp()).recip()
    }
    fn exp(self) -> Interval {
        Interval::exp(self)
    }
}

/// σ, σ′, σ″ over z; at a kink of Relu/LeakyRelu σ′ is Clarke's [α, 1] and σ″ unbounded.
fn act<A: Arith>(a: Activation, z: A) -> (A, A, A) {
    let (zero, one) = (A::num(0.0), A::num(1.0));
    match a {
        Activation::Identity => (z, one, zero),
        Activation::Tanh => {
            let t = z.tanh();
            let d1 = one - t.sqr();
            (t, d1, (t * d1).scale(-2.0))
        }
        Activation::Sigmoid => {
            let s = z.logistic();
            let d1 = s * (one - s);
            (s, d1, d1 * (one - s.scale(2.0)))
        }
        Activation::Softplus => {
            let v = A::of((z.exp().inari() + ONE).ln());
            let s = z.logistic();
            (v, s, s * (one - s))
        }
        Activation::Relu => kinked(z.inari(), 0.0),
        Activation::LeakyRelu { alpha } => kinked(z.inari(), alpha),
    }
}

fn kinked<A: Arith>(z: Interval, alpha: f64) -> (A, A, A) {
    let a = pt(alpha);
    // f(z) = max(z, 0) + α·min(z, 0), monotone for α ≥ 0.
    let v = A::of(z.max(ZERO) + a * z.min(ZERO));
    if z.inf() > 0.0 {
        (v, A::num(1.0), A::num(0.0))
    } else if z.sup() < 0.0 {
        (v, A::num(alpha), A::num(0.0))
    } else {
        (v, A::of(span(alpha.min(1.0), 1.0)), A::of(Interval::ENTIRE))
    }
}

/// V and its derivatives up to `order` (0, 1, 2) over the box x, in the checker's fast
/// intervals (`ival.rs`): for boxes.
pub(crate) fn taylor(net: &Network, x: [Interval; 2], order: u8) -> Taylor {
    forward::<Iv>(net, x, order)
}

/// The same in inari's intervals with MPFR: for the points a claim is re-checked at.
pub(crate) fn taylor_exact(net: &Network, x: [Interval; 2], order: u8) -> Taylor {
    forward::<Interval>(net, x, order)
}

/// Forward-mode value, gradient and Hessian through the layers.
fn forward<A: Arith>(net: &Network, x: [Interval; 2], order: u8) -> Taylor {
    let (z0, i1) = (A::num(0.0), A::num(1.0));
    let mut v: Vec<A> = vec![A::of(x[0]), A::of(x[1])];
    let mut g: Vec<[A; 2]> = vec![[i1, z0], [z0, i1]];
    let mut h: Vec<[A; 3]> = vec![[z0; 3]; 2];
    for layer in net.layers() {
        let mut nv = Vec::with_capacity(layer.outputs);
        let mut ng = Vec::with_capacity(layer.outputs);
        let mut nh = Vec::with_capacity(layer.outputs);
        for j in 0..layer.outputs {
            let w = &layer.weight[j * layer.inputs..(j + 1) * layer.inputs];
            let mut z = A::num(layer.bias[j]);
            let mut zg = [z0; 2];
            let mut zh = [z0; 3];
            for i in 0..layer.inputs {
                let wi = w[i];
                z += v[i].scale(wi);
                if order >= 1 {
                    for k in 0..2 {
                        zg[k] += g[i][k].scale(wi);
                    }
                }
                if order >= 2 {
                    for k in 0..3 {
                        zh[k] += h[i][k].scale(wi);
                    }
                }
            }
            let (s0, s1, s2) = act(layer.activation, z);
            nv.push(s0);
            if order >= 1 {
                ng.push([s1 * zg[0], s1 * zg[1]]);
            }
            if order >= 2 {
                if layer.activation == Activation::Identity {
                    nh.push(zh);
                } else {
                    nh.push([
                        s2 * zg[0].sqr() + s1 * zh[0],
                        s2 * (zg[0] * zg[1]) + s1 * zh[1],
                        s2 * zg[1].sqr() + s1 * zh[2],
                    ]);
                }
            }
        }
        v = nv;
        if order >= 1 {
            g = ng;
        }
        if order >= 2 {
            h = nh;
        }
    }
    let out = |x: A| x.inari();
    Taylor {
        v: out(v[0]),
        g: if order >= 1 {
            [out(g[0][0]), out(g[0][1])]
        } else {
            [ZERO; 2]
        },
        h: if order >= 2 {
            [out(h[0][0]), out(h[0][1]), out(h[0][2])]
        } else {
            [ZERO; 3]
        },
    }
}
