//! Forward-mode evaluation of value, gradient and Hessian, generic over the algebra.
//!
//! With z = W a + b and a = σ(z) per neuron, the chain rule gives, for inputs x = (d, θ),
//!   ∂a/∂x_k      = σ′(z) ∂z/∂x_k,
//!   ∂²a/∂x_k∂x_l = σ″(z) ∂z/∂x_k ∂z/∂x_l + σ′(z) ∂²z/∂x_k∂x_l,
//! and ∂z/∂x = W ∂a/∂x (the same for second derivatives). With interval arithmetic every
//! quantity is an enclosure over the whole input box; with Clarke-sound σ′ (see
//! [`crate::activation`]) the gradient enclosure contains Clarke's generalized gradient.

use crate::activation::{ActJet, Order};
use crate::arith::{Algebra, F64};
use clfcert_input::activation::Activation;
use clfcert_input::network::{Layer, Network};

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
            let mut j = 0;
            while j < layer.outputs {
                let left = layer.outputs - j;
                j += match order {
                    _ if A::ORDERED => row_in_order(alg, layer, j, prev, out, order),
                    Order::Value if left >= 4 => rows::<A, 4>(alg, layer, j, prev, out, order),
                    Order::Gradient if left >= 2 => rows::<A, 2>(alg, layer, j, prev, out, order),
                    _ => rows::<A, 1>(alg, layer, j, prev, out, order),
                };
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

/// Rows j..j+R of `layer` into `out`; returns R.
#[inline(always)]
fn rows<A: Algebra, const R: usize>(
    alg: &mut A,
    layer: &Layer,
    j: usize,
    prev: &Buffers<A::S>,
    out: &mut Buffers<A::S>,
    order: Order,
) -> usize {
    for (r, p) in pre_rows::<A, R>(alg, layer, j, prev, order)
        .into_iter()
        .enumerate()
    {
        finish_row(alg, layer.activation, p, j + r, out, order);
    }
    R
}

/// A row's pre-activation z = w·a + b with ∂z/∂x and ∂²z/∂x² up to the order evaluated.
struct Pre<S> {
    z: S,
    g: Option<[S; 2]>,
    h: Option<[S; 3]>,
}

/// The pre-activations of rows j..j+R of `layer` from the previous layer's buffers: every
/// channel of every row in one pass ([`Algebra::affine_rows`], [`Algebra::affine_n`]), the
/// same enclosures as one sum at a time. (Rows are taken 4 at a time in the value order and
/// 2 in the gradient order, one in the Hessian order, whose six channels already fill the
/// pass: 4, 6 and 6 sums side by side.)
fn pre_rows<A: Algebra, const R: usize>(
    alg: &mut A,
    layer: &Layer,
    j: usize,
    prev: &Buffers<A::S>,
    order: Order,
) -> [Pre<A::S>; R] {
    let n = layer.inputs;
    let w: [&[f64]; R] = std::array::from_fn(|r| layer.row(j + r));
    let bias = |r: usize| layer.bias[j + r];
    let (v, g0, g1) = (&prev.v[..n], &prev.g[0][..n], &prev.g[1][..n]);
    match order {
        Order::Value => alg
            .affine_rows(w, [v], std::array::from_fn(|r| [bias(r)]))
            .map(|[z]| Pre {
                z,
                g: None,
                h: None,
            }),
        Order::Gradient => alg
            .affine_rows(w, [v, g0, g1], std::array::from_fn(|r| [bias(r), 0.0, 0.0]))
            .map(|[z, a, c]| Pre {
                z,
                g: Some([a, c]),
                h: None,
            }),
        Order::Hessian => {
            let h = [&prev.h[0][..n], &prev.h[1][..n], &prev.h[2][..n]];
            std::array::from_fn(|r| {
                let x = [v, g0, g1, h[0], h[1], h[2]];
                let [z, a, c, p, q, t] = alg.affine_n(w[r], x, [bias(r), 0.0, 0.0, 0.0, 0.0, 0.0]);
                Pre {
                    z,
                    g: Some([a, c]),
                    h: Some([p, q, t]),
                }
            })
        }
    }
}

/// Row j's outputs from its pre-activation: a = σ(z), ∂a/∂x = σ′(z) ∂z/∂x and
/// ∂²a/∂x_k∂x_l = σ″(z) ∂z/∂x_k ∂z/∂x_l + σ′(z) ∂²z/∂x_k∂x_l (z itself for the identity).
#[inline(always)]
fn finish_row<A: Algebra>(
    alg: &mut A,
    activation: Activation,
    pre: Pre<A::S>,
    j: usize,
    out: &mut Buffers<A::S>,
    order: Order,
) {
    let act = alg.activation(activation, &pre.z, order);
    out.v[j] = act.v.clone();
    let Some(zg) = pre.g else {
        return;
    };
    let identity = activation == Activation::Identity;
    if let Some(zh) = pre.h {
        for (c, zh) in zh.into_iter().enumerate() {
            out.h[c][j] = hess_out(alg, identity, &act, &zg, c, zh);
        }
    }
    for (k, zk) in zg.iter().enumerate() {
        out.g[k][j] = grad_out(alg, identity, &act, zk);
    }
}

/// Row j as the first versions evaluated it, call for call: the value's sum, σ, then each
/// derivative's sum followed by its chain rule. For an algebra that records side conditions
/// in call order ([`Algebra::ORDERED`]: z3 names its terms so), the stored queries then stay
/// byte-identical, and older certificates' z3 leaves still replay. Returns 1.
fn row_in_order<A: Algebra>(
    alg: &mut A,
    layer: &Layer,
    j: usize,
    prev: &Buffers<A::S>,
    out: &mut Buffers<A::S>,
    order: Order,
) -> usize {
    let (w, n) = (layer.row(j), layer.inputs);
    let z = alg.affine(w, &prev.v[..n], layer.bias[j]);
    let act = alg.activation(layer.activation, &z, order);
    out.v[j] = act.v.clone();
    if order == Order::Value {
        return 1;
    }
    let zg = [
        alg.affine(w, &prev.g[0][..n], 0.0),
        alg.affine(w, &prev.g[1][..n], 0.0),
    ];
    let identity = layer.activation == Activation::Identity;
    if order == Order::Hessian {
        for c in 0..HESS.len() {
            let zh = alg.affine(w, &prev.h[c][..n], 0.0);
            out.h[c][j] = hess_out(alg, identity, &act, &zg, c, zh);
        }
    }
    for (k, zk) in zg.iter().enumerate() {
        out.g[k][j] = grad_out(alg, identity, &act, zk);
    }
    1
}

/// ∂a/∂x_k = σ′(z) ∂z/∂x_k (∂z/∂x_k itself for the identity).
#[inline(always)]
fn grad_out<A: Algebra>(alg: &mut A, identity: bool, act: &ActJet<A::S>, zk: &A::S) -> A::S {
    if identity {
        zk.clone()
    } else {
        alg.mul(&act.d1, zk)
    }
}

/// Hessian component c = (k, l): σ″(z) ∂z/∂x_k ∂z/∂x_l + σ′(z) ∂²z/∂x_k∂x_l (the second
/// derivative of z itself for the identity).
#[inline(always)]
fn hess_out<A: Algebra>(
    alg: &mut A,
    identity: bool,
    act: &ActJet<A::S>,
    zg: &[A::S; 2],
    c: usize,
    zh: A::S,
) -> A::S {
    if identity {
        return zh;
    }
    let (k, l) = HESS[c];
    let prod = if k == l {
        alg.sqr(&zg[k])
    } else {
        alg.mul(&zg[k], &zg[l])
    };
    let a = alg.mul(&act.d2, &prod);
    let b = alg.mul(&act.d1, &zh);
    alg.add(&a, &b)
}
