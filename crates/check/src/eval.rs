//! The checker's evaluation of the network: V, its gradient and Hessian over a box in the
//! checker's own fast intervals and tanh, exp and logistic enclosures (`ival.rs`, `exp.rs`,
//! `tanh.rs`), or at a point in inari's intervals (correctly rounded, exact where the
//! operations are), with MPFR's tanh or, tried first, the checker's own ([`Points`]).
//! Shares no evaluation code with the prover, which uses table-based enclosures and a
//! generic evaluator.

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
    /// The affine map of a layer (`weight` row-major, one row per bias) on C channels of
    /// its neuron-major inputs (`x[k][c]`), the bias on channel 0 only: bⱼ + Σₖ wⱼₖ xₖ⁰ and
    /// Σₖ wⱼₖ xₖᶜ for the derivatives' channels.
    fn affine_layer<const C: usize>(
        weight: &[f64],
        bias: &[f64],
        x: &[[Self; C]],
    ) -> Vec<[Self; C]> {
        let n = x.len();
        let row = |j: usize| weight.get(j * n..(j + 1) * n).unwrap_or(&[]);
        let sum = |j: usize, c: usize, b: f64| {
            let mut acc = Self::num(b);
            for (wk, xk) in row(j).iter().zip(x) {
                acc += xk[c].scale(*wk);
            }
            acc
        };
        let bias_of = |b: f64, c: usize| if c == 0 { b } else { 0.0 };
        let rows = bias.iter().enumerate();
        rows.map(|(j, &b)| std::array::from_fn(|c| sum(j, c, bias_of(b, c))))
            .collect()
    }
    fn sqr(self) -> Self;
    fn abs(self) -> Self;
    fn tanh(self) -> Self;
    /// [`activate`] on each neuron of a layer, in place.
    fn activate_layer<const C: usize>(a: Activation, z: &mut [[Self; C]]) {
        activate_each(a, z)
    }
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
    fn affine_layer<const C: usize>(weight: &[f64], bias: &[f64], x: &[[Iv; C]]) -> Vec<[Iv; C]> {
        crate::ival::affine_layer(weight, bias, x)
    }
    fn sqr(self) -> Iv {
        Iv::sqr(self)
    }
    fn abs(self) -> Iv {
        Iv::abs(self)
    }
    fn tanh(self) -> Iv {
        crate::tanh::tanh(self)
    }
    /// A tanh layer in vector lanes (`layer.rs`: the same operations, bit for bit), for the
    /// channel counts [`forward`] uses.
    fn activate_layer<const C: usize>(a: Activation, z: &mut [[Iv; C]]) {
        if a == Activation::Tanh && matches!(C, 1 | 3 | 6) {
            crate::layer::tanh_layer(z)
        } else {
            activate_each(a, z)
        }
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
    fn abs(self) -> Interval {
        Interval::abs(self)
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

/// σ, σ′, σ″ over z, with tanh enclosed by `tanh`; at a kink of Relu/LeakyRelu σ′ is
/// Clarke's [α, 1] and σ″ unbounded.
fn act<A: Arith>(a: Activation, z: A, tanh: fn(A) -> A) -> (A, A, A) {
    let (zero, one) = (A::num(0.0), A::num(1.0));
    match a {
        Activation::Identity => (z, one, zero),
        Activation::Tanh => {
            let t = tanh(z);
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

/// How a point's enclosure is computed: in inari's intervals with MPFR throughout
/// (`Mpfr`: correctly rounded, exact wherever the operations are), or the same with the
/// checker's own tanh (`Fast`: `tanh.rs`, within 64 ulps, ≈ 100 operations against MPFR's
/// ≈ 30,000). MPFR's tanh of an interval lies inside the checker's (both enclose tanh, and
/// MPFR's ends are the correctly rounded ones), and inari's operations are inclusion
/// isotone, so every `Fast` enclosure contains the `Mpfr` one: a check that holds with
/// `Fast` holds with `Mpfr`. The point checks try `Fast` first and decide with `Mpfr` where
/// it does not hold ([`either`]), so their verdicts are MPFR's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Points {
    Fast,
    Mpfr,
}

/// `check(Fast) || check(Mpfr)`: a point check decided as with MPFR alone.
pub(crate) fn either(check: impl Fn(Points) -> bool) -> bool {
    check(Points::Fast) || check(Points::Mpfr)
}

/// The same in inari's intervals: for the points a claim is re-checked at.
pub(crate) fn taylor_point(net: &Network, x: [Interval; 2], order: u8, p: Points) -> Taylor {
    match (order, p) {
        (0, Points::Mpfr) => forward_c::<Interval, 1>(net, x),
        (1, Points::Mpfr) => forward_c::<Interval, 3>(net, x),
        (_, Points::Mpfr) => forward_c::<Interval, 6>(net, x),
        (0, Points::Fast) => forward_with::<Interval, 1>(net, x, activate_fast::<1>),
        (1, Points::Fast) => forward_with::<Interval, 3>(net, x, activate_fast::<3>),
        (_, Points::Fast) => forward_with::<Interval, 6>(net, x, activate_fast::<6>),
    }
}

/// Forward-mode value, gradient and Hessian through the layers, to `order`.
fn forward<A: Arith>(net: &Network, x: [Interval; 2], order: u8) -> Taylor {
    match order {
        0 => forward_c::<A, 1>(net, x),
        1 => forward_c::<A, 3>(net, x),
        _ => forward_c::<A, 6>(net, x),
    }
}

/// [`forward`] with the first C channels of every neuron (1: the value; 3: and the gradient
/// (d, θ); 6: and the Hessian (dd, dθ, θθ)), kept neuron-major: `cur[i][c]`.
fn forward_c<A: Arith, const C: usize>(net: &Network, x: [Interval; 2]) -> Taylor {
    forward_with::<A, C>(net, x, A::activate_layer::<C>)
}

/// The checker's tanh (`tanh.rs`) of an inari interval.
fn tanh_fast(x: Interval) -> Interval {
    crate::tanh::tanh(Iv::of(x)).to_inari()
}

/// [`activate_each`] in inari's intervals with the checker's tanh.
fn activate_fast<const C: usize>(a: Activation, z: &mut [[Interval; C]]) {
    for v in z {
        *v = activate(a, *v, tanh_fast);
    }
}

/// [`forward_c`] with a layer's activation done by `activate_layer`.
fn forward_with<A: Arith, const C: usize>(
    net: &Network,
    x: [Interval; 2],
    activate_layer: fn(Activation, &mut [[A; C]]),
) -> Taylor {
    let (z0, i1) = (A::num(0.0), A::num(1.0));
    let input = |i: usize| -> [A; C] {
        std::array::from_fn(|c| match c {
            0 => A::of(x[i]),
            1 | 2 if c == i + 1 => i1,
            _ => z0,
        })
    };
    let mut cur: Vec<[A; C]> = vec![input(0), input(1)];
    for layer in net.layers() {
        // Every row and channel of the layer in one pass (the same sums as one at a time).
        let mut next = A::affine_layer(&layer.weight, &layer.bias, &cur);
        activate_layer(layer.activation, &mut next);
        cur = next;
    }
    let out = |c: usize| {
        cur.first()
            .and_then(|v| v.get(c))
            .map_or(ZERO, |v| v.inari())
    };
    Taylor {
        v: out(0),
        g: [out(1), out(2)],
        h: [out(3), out(4), out(5)],
    }
}

/// A neuron's channels after its activation σ: σ(z), σ′(z)·∇z, and
/// σ″(z)·∇z∇zᵀ + σ′(z)·∇²z (just ∇²z for the identity).
fn activate<A: Arith, const C: usize>(a: Activation, z: [A; C], tanh: fn(A) -> A) -> [A; C] {
    let (s0, s1, s2) = act(a, z[0], tanh);
    let mut y = z;
    y[0] = s0;
    if C >= 3 {
        y[1] = s1 * z[1];
        y[2] = s1 * z[2];
    }
    if C >= 6 {
        let identity = a == Activation::Identity;
        let hess = |cross: A, zh: A| if identity { zh } else { s2 * cross + s1 * zh };
        y[3] = hess(z[1].sqr(), z[3]);
        y[4] = hess(z[1] * z[2], z[4]);
        y[5] = hess(z[2].sqr(), z[5]);
    }
    y
}

/// [`activate`] on each neuron of a layer, one after another.
fn activate_each<A: Arith, const C: usize>(a: Activation, z: &mut [[A; C]]) {
    for v in z {
        *v = activate(a, *v, A::tanh);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ival::lcg;
    use std::path::Path;

    fn model(file: &str) -> Network {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../certificates");
        clfcert_input::model::load_model(&root.join(file))
            .expect("model")
            .network
    }

    /// At points and small boxes every channel's `Fast` enclosure contains the `Mpfr` one
    /// (what lets a check that holds with `Fast` stand for MPFR's), and is not much wider.
    #[test]
    fn fast_points_contain_mpfr_points() {
        let mut s = 9_u64;
        let mut r = || (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        for file in ["paper_car_2x6.json", "paper_car_2x16x16.json"] {
            let net = model(file);
            for k in 0..200 {
                let c = [1.6 * r() - 0.8, 1.6 * r() - 0.8];
                let w = [0.0, 1e-12, 1e-6][k % 3];
                let x = c.map(|c| span(c - w, c + w));
                for order in 0..3 {
                    let f = taylor_point(&net, x, order, Points::Fast);
                    let m = taylor_point(&net, x, order, Points::Mpfr);
                    let (f, m) = (
                        [f.v, f.g[0], f.g[1], f.h[0], f.h[1], f.h[2]],
                        [m.v, m.g[0], m.g[1], m.h[0], m.h[1], m.h[2]],
                    );
                    for (f, m) in f.iter().zip(&m) {
                        assert!(m.subset(*f), "{file} {x:?} order {order}: {m:?} ⊄ {f:?}");
                        let slack = 16.0 * m.wid() + 1e-13 * (1.0 + m.mag());
                        assert!(f.wid() <= slack, "{f:?} vs {m:?}");
                    }
                }
            }
        }
    }

    /// `either` decides as MPFR alone: a check that only MPFR's tighter enclosure passes
    /// (V(0) within MPFR's own enclosure of it) fails with `Fast` and holds.
    #[test]
    fn either_falls_back_to_mpfr() {
        let net = model("paper_car_2x16x16.json");
        let at0 = |pts| taylor_point(&net, [ZERO, ZERO], 0, pts).v;
        let m = at0(Points::Mpfr);
        let inside = |pts| m.subset(at0(pts)) && at0(pts).subset(m);
        assert!(
            !inside(Points::Fast),
            "the fast enclosure is {:?}",
            at0(Points::Fast)
        );
        assert!(either(inside));
        assert!(!either(|_| false));
    }

    /// The forward pass with tanh layers in lanes gives the one-neuron-at-a-time chain's
    /// value, gradient and Hessian bit for bit, on the shipped tanh models (6 to 128
    /// neurons a layer: full and partial passes of `layer.rs`), at points and on boxes
    /// from a few ulps wide to the whole annulus, for every order.
    #[test]
    fn layers_in_lanes_are_the_scalar_chain_bit_for_bit() {
        let bits = |t: Taylor| {
            let all = [t.v, t.g[0], t.g[1], t.h[0], t.h[1], t.h[2]];
            all.map(|i| (i.inf().to_bits(), i.sup().to_bits()))
        };
        let mut s = 5_u64;
        let mut r = || (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        for file in [
            "paper_car_2x6.json",
            "paper_car_2x16x16.json",
            "trained_2x64x64x64.json",
            "trained_2x128x128.json",
        ] {
            let net = model(file);
            for k in 0..300 {
                let c = [1.6 * r() - 0.8, 1.6 * r() - 0.8];
                let w = [0.0, 1e-15, 1e-6, 1e-3, 0.05, 0.8][k % 6];
                let x = c.map(|c| span(c - w, c + w));
                let lanes = [
                    forward_c::<Iv, 1>(&net, x),
                    forward_c::<Iv, 3>(&net, x),
                    forward_c::<Iv, 6>(&net, x),
                ];
                let scalar = [
                    forward_with::<Iv, 1>(&net, x, activate_each::<Iv, 1>),
                    forward_with::<Iv, 3>(&net, x, activate_each::<Iv, 3>),
                    forward_with::<Iv, 6>(&net, x, activate_each::<Iv, 6>),
                ];
                for (a, b) in lanes.into_iter().zip(scalar) {
                    assert_eq!(bits(a), bits(b), "{file} at {x:?}");
                }
            }
        }
    }
}
