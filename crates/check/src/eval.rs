//! The checker's own arithmetic: V, its gradient and Hessian over a box with inari's
//! intervals and inari's MPFR-backed tanh, exp, ln, sin, cos, tan (correctly rounded,
//! slow, simple). Shares no evaluation code with the prover, which uses table-based
//! enclosures and a generic evaluator.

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

/// σ, σ′, σ″ over z; at a kink of Relu/LeakyRelu σ′ is Clarke's [α, 1] and σ″ unbounded.
fn act(a: Activation, z: Interval) -> (Interval, Interval, Interval) {
    match a {
        Activation::Identity => (z, ONE, ZERO),
        Activation::Tanh => {
            let t = z.tanh();
            let d1 = ONE - t.sqr();
            (t, d1, pt(-2.0) * t * d1)
        }
        Activation::Sigmoid => {
            let s = (ONE + (-z).exp()).recip();
            let d1 = s * (ONE - s);
            (s, d1, d1 * (ONE - pt(2.0) * s))
        }
        Activation::Softplus => {
            let v = (z.exp() + ONE).ln();
            let s = (ONE + (-z).exp()).recip();
            (v, s, s * (ONE - s))
        }
        Activation::Relu => kinked(z, 0.0),
        Activation::LeakyRelu { alpha } => kinked(z, alpha),
    }
}

fn kinked(z: Interval, alpha: f64) -> (Interval, Interval, Interval) {
    let a = pt(alpha);
    // f(z) = max(z, 0) + α·min(z, 0), monotone for α ≥ 0.
    let v = z.max(ZERO) + a * z.min(ZERO);
    if z.inf() > 0.0 {
        (v, ONE, ZERO)
    } else if z.sup() < 0.0 {
        (v, a, ZERO)
    } else {
        (v, span(alpha.min(1.0), 1.0), Interval::ENTIRE)
    }
}

/// V and its derivatives up to `order` (0, 1, 2) over the box x.
pub(crate) fn taylor(net: &Network, x: [Interval; 2], order: u8) -> Taylor {
    let n0 = 2;
    let mut v: Vec<Interval> = x.to_vec();
    let mut g: Vec<[Interval; 2]> = vec![[ONE, ZERO], [ZERO, ONE]];
    let mut h: Vec<[Interval; 3]> = vec![[ZERO; 3]; n0];
    for layer in net.layers() {
        let mut nv = Vec::with_capacity(layer.outputs);
        let mut ng = Vec::with_capacity(layer.outputs);
        let mut nh = Vec::with_capacity(layer.outputs);
        for j in 0..layer.outputs {
            let w = &layer.weight[j * layer.inputs..(j + 1) * layer.inputs];
            let mut z = pt(layer.bias[j]);
            let mut zg = [ZERO; 2];
            let mut zh = [ZERO; 3];
            for i in 0..layer.inputs {
                let wi = pt(w[i]);
                z += wi * v[i];
                if order >= 1 {
                    for k in 0..2 {
                        zg[k] += wi * g[i][k];
                    }
                }
                if order >= 2 {
                    for k in 0..3 {
                        zh[k] += wi * h[i][k];
                    }
                }
            }
            let (s0, s1, s2) = act(layer.activation, z);
            nv.push(s0);
            if order >= 1 {
                ng.push([s1 * zg[0], s1 * zg[1]]);
            }
            if order >= 2 {
                let cross =
                    |a: Interval, b: Interval, same: bool| if same { a.sqr() } else { a * b };
                if layer.activation == Activation::Identity {
                    nh.push(zh);
                } else {
                    nh.push([
                        s2 * cross(zg[0], zg[0], true) + s1 * zh[0],
                        s2 * cross(zg[0], zg[1], false) + s1 * zh[1],
                        s2 * cross(zg[1], zg[1], true) + s1 * zh[2],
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
    Taylor {
        v: v[0],
        g: if order >= 1 { g[0] } else { [ZERO; 2] },
        h: if order >= 2 { h[0] } else { [ZERO; 3] },
    }
}
