//! inari's intervals as an [`Algebra`]: the prover's arithmetic over boxes.
//!
//! Basic operations round outward by the processor's directed rounding modes (inari);
//! sin, cos and the activations are the portable table enclosures of `clfcert-core`,
//! converted exactly (an [`Ivl`] and an inari interval hold the same two binary64 ends).

use clfcert_core::activation::{self, ActJet, Order};
use clfcert_core::arith::{Algebra, Ivl};
use clfcert_input::activation::Activation;
use inari::Interval;

/// Builds an inari interval; an invalid pair (never produced by the enclosures, which keep
/// lo ≤ hi) falls back to the entire line, which is always sound.
#[inline(always)]
pub fn iv(lo: f64, hi: f64) -> Interval {
    Interval::try_from((lo, hi)).unwrap_or(Interval::ENTIRE)
}

#[inline(always)]
fn to_ivl(x: Interval) -> Ivl {
    Ivl::new(x.inf(), x.sup())
}

#[inline(always)]
fn from_ivl(x: Ivl) -> Interval {
    iv(x.lo, x.hi)
}

/// a / b, or the whole line where inari's quotient is empty (b = {0}): IEEE 1788 divides by
/// {0} to the empty set, whose sup is −∞ and which would pass every upper bound. Regression
/// (a review, 2026-12-25): a mean-value form's centre on the curvature term's pole
/// d·κ = 1 made its bound −∞.
pub fn quotient(a: Interval, b: Interval) -> Interval {
    let q = a / b;
    if q.is_empty() { Interval::ENTIRE } else { q }
}

/// inari's intervals (outward rounding by the processor's directed rounding modes): the
/// prover's arithmetic. Elementary functions come from `clfcert_core::elementary` (the tables).
#[derive(Clone, Copy, Debug, Default)]
pub struct Inari;

impl Algebra for Inari {
    type S = Interval;
    #[inline(always)]
    fn cst(&mut self, c: f64) -> Interval {
        iv(c, c)
    }
    #[inline(always)]
    fn add(&mut self, a: &Interval, b: &Interval) -> Interval {
        *a + *b
    }
    #[inline(always)]
    fn sub(&mut self, a: &Interval, b: &Interval) -> Interval {
        *a - *b
    }
    #[inline(always)]
    fn mul(&mut self, a: &Interval, b: &Interval) -> Interval {
        *a * *b
    }
    #[inline(always)]
    fn sqr(&mut self, a: &Interval) -> Interval {
        a.sqr()
    }
    #[inline(always)]
    fn div(&mut self, a: &Interval, b: &Interval) -> Interval {
        quotient(*a, *b)
    }
    #[inline(always)]
    fn neg(&mut self, a: &Interval) -> Interval {
        -*a
    }
    #[inline(always)]
    fn abs(&mut self, a: &Interval) -> Interval {
        a.abs()
    }
    #[inline]
    fn sin(&mut self, a: &Interval) -> Interval {
        from_ivl(to_ivl(*a).sin())
    }
    #[inline]
    fn cos(&mut self, a: &Interval) -> Interval {
        from_ivl(to_ivl(*a).cos())
    }
    #[inline(always)]
    fn scale(&mut self, a: &Interval, c: f64) -> Interval {
        *a * iv(c, c)
    }
    #[inline(always)]
    fn affine(&mut self, w: &[f64], x: &[Interval], b: f64) -> Interval {
        let mut acc = iv(b, b);
        for (wi, xi) in w.iter().zip(x) {
            acc = xi.mul_add(iv(*wi, *wi), acc);
        }
        acc
    }
    #[inline]
    fn activation(&mut self, act: Activation, z: &Interval, order: Order) -> ActJet<Interval> {
        let j = activation::enclose(act, to_ivl(*z), order);
        ActJet {
            v: from_ivl(j.v),
            d1: from_ivl(j.d1),
            d2: from_ivl(j.d2),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clfcert_core::arith::F64;
    use clfcert_core::network::{Evaluate, Workspace};
    use clfcert_input::network::{Layer, Network};

    /// Boxes evaluated with inari contain every sampled point's value and derivatives.
    #[test]
    fn interval_jets_contain_point_jets() {
        for act in [
            Activation::Tanh,
            Activation::Sigmoid,
            Activation::Softplus,
            Activation::Relu,
        ] {
            let layer = |inputs: usize, outputs: usize, w: &[f64], b: &[f64], activation| Layer {
                inputs,
                outputs,
                weight: w.to_vec(),
                bias: b.to_vec(),
                activation,
            };
            let net = Network::new(vec![
                layer(
                    2,
                    3,
                    &[1.3, -0.7, 0.4, 2.1, -1.5, 0.2],
                    &[0.1, -0.3, 0.05],
                    act,
                ),
                layer(3, 2, &[0.9, -1.1, 0.6, 0.3, 0.8, -0.4], &[0.2, 0.0], act),
                layer(2, 1, &[1.2, -0.9], &[0.3], Activation::Tanh),
            ])
            .unwrap();
            let (d, t) = ((-0.4, -0.1), (0.2, 0.45));
            let mut ws = Workspace::new(&net, iv(0.0, 0.0));
            let bx = net.eval(
                &mut Inari,
                [iv(d.0, d.1), iv(t.0, t.1)],
                Order::Hessian,
                &mut ws,
            );
            let mut pws = Workspace::new(&net, 0.0);
            for i in 0..=20 {
                for k in 0..=20 {
                    let x = [
                        d.0 + (d.1 - d.0) * i as f64 / 20.0,
                        t.0 + (t.1 - t.0) * k as f64 / 20.0,
                    ];
                    let j = net.eval(&mut F64, x, Order::Hessian, &mut pws);
                    let inside = |e: Interval, v: f64| e.inf() - 1e-12 <= v && v <= e.sup() + 1e-12;
                    assert!(inside(bx.v, j.v), "{act:?} value");
                    for c in 0..2 {
                        assert!(inside(bx.g[c], j.g[c]), "{act:?} grad");
                    }
                    if !act.is_piecewise_linear() {
                        for c in 0..3 {
                            assert!(inside(bx.h[c], j.h[c]), "{act:?} hess");
                        }
                    }
                }
            }
        }
    }
}
