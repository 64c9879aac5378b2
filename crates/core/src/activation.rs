//! Activation functions and their sound enclosures.
//!
//! [`enclose`] maps a pre-activation interval z to enclosures of σ(z), σ′(z) and σ″(z) over
//! all of z, in portable arithmetic ([`Ivl`]), so the prover (inari) and the runtime monitor
//! (portable intervals) share one implementation.
//!
//! Piecewise-linear activations (Relu, LeakyRelu) are not differentiable at 0. Their
//! derivative enclosure is the Clarke generalized derivative: [0, 1] (LeakyRelu: [α, 1])
//! whenever z contains 0 — exactly what docs/math.md requires for a sound decrease condition on
//! the kinks. Their second derivative is unbounded across a kink, so it is the entire line
//! there, which switches off every second-order (mean-value) argument on such boxes.

use crate::arith::Ivl;
use crate::elementary;
use crate::float;
use clfcert_input::activation::Activation;

/// σ(z), σ′(z), σ″(z) in plain binary64 ([`float`]: the same bits everywhere): for
/// simulation, sampling and training only, never for a proof. At a kink it returns the right
/// derivative.
#[inline]
pub fn eval_f64(act: Activation, z: f64) -> (f64, f64, f64) {
    match act {
        Activation::Identity => (z, 1.0, 0.0),
        Activation::Tanh => {
            let t = float::tanh(z);
            let s = 1.0 - t * t;
            (t, s, -2.0 * t * s)
        }
        Activation::Relu => {
            if z > 0.0 {
                (z, 1.0, 0.0)
            } else {
                (0.0, 0.0, 0.0)
            }
        }
        Activation::LeakyRelu { alpha } => {
            if z > 0.0 {
                (z, 1.0, 0.0)
            } else {
                (alpha * z, alpha, 0.0)
            }
        }
        Activation::Sigmoid => {
            let s = 1.0 / (1.0 + float::exp(-z));
            let d = s * (1.0 - s);
            (s, d, d * (1.0 - 2.0 * s))
        }
        Activation::Softplus => {
            let sp = if z > 30.0 {
                z + float::exp(-z)
            } else {
                float::ln_1p(float::exp(z))
            };
            let s = 1.0 / (1.0 + float::exp(-z));
            (sp, s, s * (1.0 - s))
        }
    }
}

/// How many derivatives an evaluation carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Order {
    Value = 0,
    Gradient = 1,
    Hessian = 2,
}

/// Enclosures of σ, σ′, σ″ over a pre-activation set (σ′, σ″ only up to the order asked).
#[derive(Clone, Copy, Debug)]
pub struct ActJet<S> {
    pub v: S,
    pub d1: S,
    pub d2: S,
}

/// s(1 − s) over s ∈ [lo, hi] ⊆ [0, 1] (unimodal, maximum 1/4 at s = 1/2).
fn logistic_slope(s: Ivl) -> Ivl {
    let q = |x: f64| Ivl::point(x) * (Ivl::point(1.0) - Ivl::point(x));
    let (a, b) = (q(s.lo), q(s.hi));
    let hi = if s.lo <= 0.5 && s.hi >= 0.5 {
        0.25
    } else {
        a.hi.max(b.hi)
    };
    Ivl::new(a.lo.min(b.lo).max(0.0), hi.min(0.25))
}

/// Enclosures of σ(z), σ′(z), σ″(z) for all z in `z` (Clarke-sound at kinks).
#[inline]
pub fn enclose(act: Activation, z: Ivl, order: Order) -> ActJet<Ivl> {
    let zero = Ivl::ZERO;
    match act {
        Activation::Identity => ActJet {
            v: z,
            d1: Ivl::ONE,
            d2: zero,
        },
        Activation::Tanh => {
            let v = Ivl::new(elementary::tanh(z.lo).0, elementary::tanh(z.hi).1);
            if order == Order::Value {
                return ActJet {
                    v,
                    d1: zero,
                    d2: zero,
                };
            }
            // tanh′ = 1 − tanh², tanh″ = 2t(t² − 1), evaluated on the enclosure of t.
            let t2 = v.sqr();
            let s = Ivl::ONE - t2;
            let d1 = Ivl::new(s.lo.max(0.0), s.hi.min(1.0));
            let d2 = if order == Order::Hessian {
                (v * (t2 - Ivl::ONE)).scale(2.0)
            } else {
                zero
            };
            ActJet { v, d1, d2 }
        }
        Activation::Relu => leaky(z, 0.0),
        Activation::LeakyRelu { alpha } => leaky(z, alpha),
        Activation::Sigmoid => {
            let v = Ivl::new(elementary::logistic(z.lo).0, elementary::logistic(z.hi).1);
            if order == Order::Value {
                return ActJet {
                    v,
                    d1: zero,
                    d2: zero,
                };
            }
            let d1 = logistic_slope(v);
            let d2 = d1 * (Ivl::ONE - v.scale(2.0));
            ActJet { v, d1, d2 }
        }
        Activation::Softplus => {
            let v = Ivl::new(elementary::softplus(z.lo).0, elementary::softplus(z.hi).1);
            if order == Order::Value {
                return ActJet {
                    v,
                    d1: zero,
                    d2: zero,
                };
            }
            let d1 = Ivl::new(elementary::logistic(z.lo).0, elementary::logistic(z.hi).1);
            ActJet {
                v,
                d1,
                d2: logistic_slope(d1),
            }
        }
    }
}

/// LeakyRelu with slope α ∈ [0, 1] on the negative side (Relu: α = 0).
fn leaky(z: Ivl, alpha: f64) -> ActJet<Ivl> {
    let f = |x: f64| {
        if x >= 0.0 {
            Ivl::point(x)
        } else {
            Ivl::point(x).scale(alpha)
        }
    };
    let v = f(z.lo).hull(f(z.hi)); // monotone for α ≥ 0
    if z.lo > 0.0 {
        ActJet {
            v,
            d1: Ivl::ONE,
            d2: Ivl::ZERO,
        }
    } else if z.hi < 0.0 {
        ActJet {
            v,
            d1: Ivl::point(alpha),
            d2: Ivl::ZERO,
        }
    } else {
        // z contains the kink: Clarke's generalized derivative is the hull [α, 1];
        // the second derivative does not exist there.
        ActJet {
            v,
            d1: Ivl::new(alpha.min(1.0), 1.0),
            d2: Ivl::ENTIRE,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Activation; 6] = [
        Activation::Identity,
        Activation::Tanh,
        Activation::Relu,
        Activation::LeakyRelu { alpha: 0.01 },
        Activation::Sigmoid,
        Activation::Softplus,
    ];

    /// Every enclosure contains σ, σ′, σ″ (from libm, which is accurate to a few ulps, far
    /// inside the tolerance used here) at sample points of the interval.
    #[test]
    fn enclosures_contain_sampled_values() {
        let slack = 1e-9;
        for act in ALL {
            for (lo, hi) in [
                (-3.0, -1.0),
                (-0.5, 0.7),
                (0.1, 0.2),
                (2.0, 9.0),
                (-40.0, 40.0),
                (0.0, 0.0),
            ] {
                let j = enclose(act, Ivl::new(lo, hi), Order::Hessian);
                for k in 0..=100 {
                    let z = lo + (hi - lo) * k as f64 / 100.0;
                    if act.is_piecewise_linear() && z == 0.0 {
                        continue;
                    }
                    let (v, d1, d2) = eval_f64(act, z);
                    assert!(
                        j.v.lo - slack <= v && v <= j.v.hi + slack,
                        "{act:?} value at {z}"
                    );
                    assert!(
                        j.d1.lo - slack <= d1 && d1 <= j.d1.hi + slack,
                        "{act:?} d1 at {z}"
                    );
                    assert!(
                        j.d2.lo - slack <= d2 && d2 <= j.d2.hi + slack,
                        "{act:?} d2 at {z}"
                    );
                }
            }
        }
    }

    #[test]
    fn kinks_get_the_clarke_derivative() {
        let j = enclose(Activation::Relu, Ivl::new(-1e-9, 1e-9), Order::Hessian);
        assert_eq!((j.d1.lo, j.d1.hi), (0.0, 1.0));
        assert!(j.d2.lo.is_infinite() && j.d2.hi.is_infinite());
        let j = enclose(
            Activation::LeakyRelu { alpha: 0.1 },
            Ivl::point(0.0),
            Order::Gradient,
        );
        assert_eq!((j.d1.lo, j.d1.hi), (0.1, 1.0));
        let j = enclose(Activation::Relu, Ivl::new(0.5, 1.0), Order::Hessian);
        assert_eq!((j.d1.lo, j.d1.hi, j.d2.lo, j.d2.hi), (1.0, 1.0, 0.0, 0.0));
    }
}
