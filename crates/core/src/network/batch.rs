//! V, and ∇V if asked, at many points at once in plain binary64: for the float searches,
//! which evaluate V at thousands of candidates and then at each round's steps. Not rigorous
//! (no enclosure is claimed); the proofs use [`Evaluate::eval`] over intervals.
//!
//! The bits are those of [`Evaluate::eval`] in the [`F64`] algebra, point by point
//! (tested): each sum is b + Σ wᵢ xᵢ by fused multiply-adds in the same order, tanh is
//! [`float::tanh_branchless`] (the bits of [`float::tanh`]; a block of arguments all on one
//! side of 0.55 takes that side's form alone, the same bits), and the other activations are
//! [`activation::eval_f64`] itself. Only the layout differs: the points go
//! through the network in blocks of [`BLOCK`], each neuron's values for a block's points
//! side by side, so that each weight multiplies a row of points, the loops over points
//! vectorise, and a block's sums stay in registers over a whole row of weights.

use super::{Evaluate, Jet, Workspace};
use crate::activation::{self, Order};
use crate::arith::F64;
use crate::float;
use clfcert_input::activation::Activation;
use clfcert_input::network::{Layer, Network};

/// Points evaluated together: the sums of a block's points are carried side by side, in
/// registers, over a whole row of weights.
pub const BLOCK: usize = 8;

/// Parts of at most this many points are evaluated one point at a time, by `eval` itself
/// (the same bits): a block's work is the same for one point as for eight.
const ALONE: usize = 2;

/// A block's buffers, `[neuron][point]`: the values and the two gradient channels.
type Channels = [Vec<f64>; 3];

/// Scratch space for [`Batch::eval`], sized for one network.
#[derive(Clone, Debug)]
pub struct Batch {
    cur: Channels,
    next: Channels,
    jets: Vec<Jet<f64>>,
    one: Workspace<f64>,
}

impl Batch {
    pub fn new(net: &Network) -> Batch {
        let buf = || std::array::from_fn(|_| vec![0.0; net.max_width() * BLOCK]);
        Batch {
            cur: buf(),
            next: buf(),
            jets: Vec::new(),
            one: Workspace::new(net, 0.0),
        }
    }

    /// V at each point and, with `gradient`, (∂V/∂d, ∂V/∂θ) (else zeros), in the points'
    /// order; the Hessian entries are zeros. The bits of `eval` in `F64` at each point.
    pub fn eval(&mut self, net: &Network, pts: &[[f64; 2]], gradient: bool) -> &[Jet<f64>] {
        assert!(
            self.cur[0].len() >= net.max_width() * BLOCK,
            "batch built for another network"
        );
        self.jets.clear();
        for part in pts.chunks(BLOCK) {
            if part.len() <= ALONE {
                let order = if gradient {
                    Order::Gradient
                } else {
                    Order::Value
                };
                let one = |p: &[f64; 2]| net.eval(&mut F64, *p, order, &mut self.one);
                self.jets.extend(part.iter().map(one));
            } else if gradient {
                self.block::<true>(net, part);
            } else {
                self.block::<false>(net, part);
            }
        }
        &self.jets
    }

    /// One block of at most [`BLOCK`] points (the rest of the block is the origin: finite
    /// values, never read); their jets are appended.
    fn block<const G: bool>(&mut self, net: &Network, pts: &[[f64; 2]]) {
        let (first, rest) = net.layers().split_first().expect("a network has layers");
        let x: [[f64; BLOCK]; 2] =
            std::array::from_fn(|k| std::array::from_fn(|l| pts.get(l).map_or(0.0, |p| p[k])));
        for j in 0..first.outputs {
            let (w, b, at) = (first.row(j), first.bias[j], j * BLOCK..(j + 1) * BLOCK);
            // b + w₀x₀ + w₁x₁, as `affine` sums it.
            let z = &mut self.cur[0][at.clone()];
            for ((z, x0), x1) in z.iter_mut().zip(&x[0]).zip(&x[1]) {
                *z = w[1].mul_add(*x1, w[0].mul_add(*x0, b));
            }
            if G {
                // ∂z/∂x is the weight row.
                self.cur[1][at.clone()].fill(w[0]);
                self.cur[2][at].fill(w[1]);
            }
        }
        activate::<G>(first.activation, &mut self.cur, first.outputs, true);
        for layer in rest {
            dense::<G>(layer, &self.cur, &mut self.next);
            activate::<G>(layer.activation, &mut self.next, layer.outputs, false);
            std::mem::swap(&mut self.cur, &mut self.next);
        }
        let [v, g0, g1] = &self.cur;
        // Without the gradient its buffers hold an earlier evaluation's: zeros instead.
        self.jets.extend((0..pts.len()).map(|p| Jet {
            v: v[p],
            g: if G { [g0[p], g1[p]] } else { [0.0; 2] },
            h: [0.0; 3],
        }));
    }
}

/// `out` ← the layer's pre-activations z = W a + b (and ∂z/∂x = W ∂a/∂x) from `prev`.
fn dense<const G: bool>(layer: &Layer, prev: &Channels, out: &mut Channels) {
    let n = layer.inputs * BLOCK;
    let [a, d0, d1] = prev.each_ref().map(|c| c[..n].chunks_exact(BLOCK));
    for j in 0..layer.outputs {
        let mut z = [layer.bias[j]; BLOCK];
        let mut g = [[0.0; BLOCK]; 2];
        let inputs = a.clone().zip(d0.clone()).zip(d1.clone());
        for (&wi, ((a, d0), d1)) in layer.row(j).iter().zip(inputs) {
            fma_row(&mut z, wi, a);
            if G {
                fma_row(&mut g[0], wi, d0);
                fma_row(&mut g[1], wi, d1);
            }
        }
        let at = j * BLOCK..(j + 1) * BLOCK;
        out[0][at.clone()].copy_from_slice(&z);
        if G {
            out[1][at.clone()].copy_from_slice(&g[0]);
            out[2][at].copy_from_slice(&g[1]);
        }
    }
}

/// acc ← w·x + acc, lane by lane (one rounding each).
#[inline(always)]
fn fma_row(acc: &mut [f64; BLOCK], w: f64, x: &[f64]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a = w.mul_add(*x, *a);
    }
}

/// The first `rows` neurons' channels: a = σ(z) and ∂a/∂x = σ′(z)·∂z/∂x, as `finish_row`
/// computes them; for a hidden identity ∂z/∂x itself. (In the first layer ∂z/∂x is the
/// weight, which `scale` multiplies by σ′(z), the identity's 1 included.)
fn activate<const G: bool>(act: Activation, ch: &mut Channels, rows: usize, first: bool) {
    let n = rows * BLOCK;
    let [v, g0, g1] = ch;
    let (v, g0, g1) = (&mut v[..n], &mut g0[..n], &mut g1[..n]);
    match act {
        Activation::Identity if !first => {}
        Activation::Tanh => {
            // A neuron's block of nearby points is usually all on one side of 0.55, where
            // one of the two forms of tanh_branchless gives its bits.
            for zs in v.chunks_exact_mut(BLOCK) {
                if zs.iter().all(|z| z.abs() < 0.55) {
                    zs.iter_mut()
                        .for_each(|z| *z = float::tanh_branchless_small(*z));
                } else if zs.iter().all(|z| z.abs() >= 0.55) {
                    zs.iter_mut()
                        .for_each(|z| *z = float::tanh_branchless_large(*z));
                } else {
                    zs.iter_mut().for_each(|z| *z = float::tanh_branchless(*z));
                }
            }
            if G {
                for ((t, a), b) in v.iter().zip(g0.iter_mut()).zip(g1.iter_mut()) {
                    let s = 1.0 - t * t;
                    (*a, *b) = (s * *a, s * *b);
                }
            }
        }
        _ => {
            for ((z, a), b) in v.iter_mut().zip(g0.iter_mut()).zip(g1.iter_mut()) {
                let (y, d1, _) = activation::eval_f64(act, *z);
                *z = y;
                if G {
                    (*a, *b) = (d1 * *a, d1 * *b);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
