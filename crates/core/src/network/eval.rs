//! Forward-mode evaluation of value, gradient and Hessian, generic over the algebra.
//!
//! With z = W a + b and a = σ(z) per neuron, the chain rule gives, for inputs x = (d, θ),
//!   ∂a/∂x_k      = σ′(z) ∂z/∂x_k,
//!   ∂²a/∂x_k∂x_l = σ″(z) ∂z/∂x_k ∂z/∂x_l + σ′(z) ∂²z/∂x_k∂x_l,
//! and ∂z/∂x = W ∂a/∂x (the same for second derivatives). With interval arithmetic every
//! quantity is an enclosure over the whole input box; with Clarke-sound σ′ (see
//! [`crate::activation`]) the gradient enclosure contains Clarke's generalized gradient.

use crate::activation::Order;
use crate::arith::{Algebra, F64};
use clfcert_input::activation::Activation;
use clfcert_input::network::Network;

/// Value, gradient (∂/∂d, ∂/∂θ) and Hessian (dd, dθ, θθ) of V; entries beyond the order
/// evaluated hold zeros.
#[derive(Clone, Debug)]
pub struct Jet<S> {
    pub v: S,
    pub g: [S; 2],
    pub h: [S; 3],
}

/// Per-neuron buffers for one layer: value, 2 gradient and 3 Hessian components.
#[derive(Clone, Debug)]
struct Buffers<S> {
    v: Vec<S>,
    g: [Vec<S>; 2],
    h: [Vec<S>; 3],
}

impl<S: Clone> Buffers<S> {
    fn new(n: usize, fill: &S) -> Self {
        let v = vec![fill.clone(); n];
        Buffers {
            v: v.clone(),
            g: [v.clone(), v.clone()],
            h: [v.clone(), v.clone(), v],
        }
    }
}

/// Scratch space for [`Evaluate::eval`], sized for one network; reusing it makes evaluation
/// allocation-free.
#[derive(Clone, Debug)]
pub struct Workspace<S> {
    cur: Buffers<S>,
    next: Buffers<S>,
    width: usize,
}

impl<S: Clone> Workspace<S> {
    /// A workspace for `net`, its buffers filled with `fill` (any value of the scalar).
    pub fn new(net: &Network, fill: S) -> Self {
        let n = net.max_width();
        Workspace {
            cur: Buffers::new(n, &fill),
            next: Buffers::new(n, &fill),
            width: n,
        }
    }
}

/// Index pairs (k, l) of the Hessian components in `Jet::h` order.
const HESS: [(usize, usize); 3] = [(0, 0), (0, 1), (1, 1)];

/// Evaluation of a [`Network`], written once for every [`Algebra`].
pub trait Evaluate {
    /// Evaluates V and its derivatives up to `order` at `x` (a point or, for an interval
    /// algebra, a box). Allocation-free given a workspace built for this network.
    fn eval<A: Algebra>(
        &self,
        alg: &mut A,
        x: [A::S; 2],
        order: Order,
        ws: &mut Workspace<A::S>,
    ) -> Jet<A::S>;

    /// V(x) in plain binary64 (not rigorous; sampling and simulation). Allocates a
    /// workspace: use [`Evaluate::eval`] or [`crate::network::fast::FastNet`] in loops.
    fn value_f64(&self, x: [f64; 2]) -> f64;
}

impl Evaluate for Network {
    fn value_f64(&self, x: [f64; 2]) -> f64 {
        let mut ws = Workspace::new(self, 0.0);
        self.eval(&mut F64, x, Order::Value, &mut ws).v
    }

    fn eval<A: Algebra>(
        &self,
        alg: &mut A,
        x: [A::S; 2],
        order: Order,
        ws: &mut Workspace<A::S>,
    ) -> Jet<A::S> {
        assert!(
            ws.width >= self.max_width(),
            "workspace built for another network"
        );
        let grad = order >= Order::Gradient;
        let hess = order >= Order::Hessian;
        let zero = alg.cst(0.0);

        // First layer: ∂z/∂x is the weight row itself and ∂²z/∂x² = 0.
        let first = &self.layers()[0];
        for j in 0..first.outputs {
            let w = first.row(j);
            let z = alg.affine(w, &x, first.bias[j]);
            let act = alg.activation(first.activation, &z, order);
            let out = &mut ws.cur;
            out.v[j] = act.v;
            if grad {
                for (k, wk) in w.iter().enumerate() {
                    out.g[k][j] = alg.scale(&act.d1, *wk);
                }
            }
            if hess {
                for (c, &(k, l)) in HESS.iter().enumerate() {
                    out.h[c][j] = if first.activation == Activation::Identity {
                        zero.clone()
                    } else {
                        let t = alg.scale(&act.d2, w[k]);
                        alg.scale(&t, w[l])
                    };
                }
            }
        }

        for layer in &self.layers()[1..] {
            let (prev, out) = (&ws.cur, &mut ws.next);
            let n_in = layer.inputs;
            for j in 0..layer.outputs {
                let w = layer.row(j);
                let (b, v) = (layer.bias[j], &prev.v[..n_in]);
                let [g0, g1] = [&prev.g[0][..n_in], &prev.g[1][..n_in]];
                let [h0, h1, h2] = [&prev.h[0][..n_in], &prev.h[1][..n_in], &prev.h[2][..n_in]];
                // All channels of the row in one pass (the same enclosures as one by one).
                let (z, zg, zh) = match order {
                    Order::Value => (alg.affine(w, v, b), None, None),
                    Order::Gradient => {
                        let [z, a, c] = alg.affine_n(w, [v, g0, g1], [b, 0.0, 0.0]);
                        (z, Some([a, c]), None)
                    }
                    Order::Hessian => {
                        let [z, a, c, p, q, r] =
                            alg.affine_n(w, [v, g0, g1, h0, h1, h2], [b, 0.0, 0.0, 0.0, 0.0, 0.0]);
                        (z, Some([a, c]), Some([p, q, r]))
                    }
                };
                let act = alg.activation(layer.activation, &z, order);
                out.v[j] = act.v;
                let Some(zg) = zg else {
                    continue;
                };
                let identity = layer.activation == Activation::Identity;
                if let Some(zh) = zh {
                    for (c, (&(k, l), zh)) in HESS.iter().zip(zh).enumerate() {
                        out.h[c][j] = if identity {
                            zh
                        } else {
                            let prod = if k == l {
                                alg.sqr(&zg[k])
                            } else {
                                alg.mul(&zg[k], &zg[l])
                            };
                            let a = alg.mul(&act.d2, &prod);
                            let b = alg.mul(&act.d1, &zh);
                            alg.add(&a, &b)
                        };
                    }
                }
                for (k, zk) in zg.iter().enumerate() {
                    out.g[k][j] = if identity {
                        zk.clone()
                    } else {
                        alg.mul(&act.d1, zk)
                    };
                }
            }
            std::mem::swap(&mut ws.cur, &mut ws.next);
        }

        let out = &ws.cur;
        let pick = |buf: &Vec<A::S>, on: bool| if on { buf[0].clone() } else { zero.clone() };
        Jet {
            v: out.v[0].clone(),
            g: [pick(&out.g[0], grad), pick(&out.g[1], grad)],
            h: [
                pick(&out.h[0], hess),
                pick(&out.h[1], hess),
                pick(&out.h[2], hess),
            ],
        }
    }
}
