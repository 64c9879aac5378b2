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
    /// b + Σₖ wₖ xₖ.
    fn affine(w: &[f64], x: &[Self], b: f64) -> Self {
        let mut acc = Self::num(b);
        for (wk, xk) in w.iter().zip(x) {
            acc += xk.scale(*wk);
        }
        acc
    }
    /// [`Arith::affine`] of C vectors sharing the row `w`: the same results as C calls.
    fn affine_n<const C: usize>(w: &[f64], x: [&[Self]; C], b: [f64; C]) -> [Self; C] {
        std::array::from_fn(|c| Self::affine(w, x[c], b[c]))
    }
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
    fn affine(w: &[f64], x: &[Iv], b: f64) -> Iv {
        crate::ival::affine(w, x, b)
    }
    fn affine_n<const C: usize>(w: &[f64], x: [&[Iv]; C], b: [f64; C]) -> [Iv; C] {
        crate::ival::affine_n(w, x, b)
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

/// Forward-mode value, gradient and Hessian through the layers. The channels of a layer's
/// outputs: 0 the values, 1–2 the gradient (d, θ), 3–5 the Hessian (dd, dθ, θθ).
fn forward<A: Arith>(net: &Network, x: [Interval; 2], order: u8) -> Taylor {
    let (z0, i1) = (A::num(0.0), A::num(1.0));
    let used = [1, 3, 6][usize::from(order.min(2))];
    let mut ch: Vec<Vec<A>> = vec![
        vec![A::of(x[0]), A::of(x[1])],
        vec![i1, z0],
        vec![z0, i1],
        vec![z0; 2],
        vec![z0; 2],
        vec![z0; 2],
    ];
    ch.truncate(used);
    for layer in net.layers() {
        let mut next: Vec<Vec<A>> = vec![Vec::with_capacity(layer.outputs); used];
        for j in 0..layer.outputs {
            let w = &layer.weight[j * layer.inputs..(j + 1) * layer.inputs];
            // Every channel of the row in one pass (the same sums as one at a time).
            let b = layer.bias[j];
            let z = match used {
                1 => {
                    let [v] = A::affine_n(w, [&ch[0]], [b]);
                    [v, z0, z0, z0, z0, z0]
                }
                3 => {
                    let [v, a, c] = A::affine_n(w, [&ch[0], &ch[1], &ch[2]], [b, 0.0, 0.0]);
                    [v, a, c, z0, z0, z0]
                }
                _ => {
                    let x = [&ch[0], &ch[1], &ch[2], &ch[3], &ch[4], &ch[5]].map(|c| &c[..]);
                    A::affine_n(w, x, [b, 0.0, 0.0, 0.0, 0.0, 0.0])
                }
            };
            let (s0, s1, s2) = act(layer.activation, z[0]);
            next[0].push(s0);
            if order >= 1 {
                next[1].push(s1 * z[1]);
                next[2].push(s1 * z[2]);
            }
            if order >= 2 {
                let identity = layer.activation == Activation::Identity;
                let hess = |cross: A, zh: A| if identity { zh } else { s2 * cross + s1 * zh };
                next[3].push(hess(z[1].sqr(), z[3]));
                next[4].push(hess(z[1] * z[2], z[4]));
                next[5].push(hess(z[2].sqr(), z[5]));
            }
        }
        ch = next;
    }
    let out = |c: usize| if c < used { ch[c][0].inari() } else { ZERO };
    Taylor {
        v: out(0),
        g: [out(1), out(2)],
        h: [out(3), out(4), out(5)],
    }
}
