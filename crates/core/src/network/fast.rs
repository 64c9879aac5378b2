//! V in plain binary64 for the controllers and the simulator: the layers flattened, two
//! buffers allocated once, no allocation per call. Not rigorous ([`float`]'s tanh); the proofs
//! use [`Evaluate::eval`](super::Evaluate::eval) over intervals instead.

use crate::float;
use clfcert_input::activation::Activation;
use clfcert_input::network::Network;

/// A network prepared for fast point evaluation.
#[derive(Clone, Debug)]
pub struct FastNet {
    layers: Vec<FLayer>,
    a: Vec<f64>,
    b: Vec<f64>,
    base: Vec<f64>,
    /// Batch buffers, neuron-major with a stride of `BATCH`.
    ba: Vec<f64>,
    bb: Vec<f64>,
}

/// A layer, flattened: `outputs × inputs` weights row-major.
#[derive(Clone, Debug)]
struct FLayer {
    inputs: usize,
    outputs: usize,
    w: Vec<f64>,
    bias: Vec<f64>,
    act: Activation,
}

/// The largest batch of [`FastNet::batch_along_theta`].
pub const BATCH: usize = 64;

/// An activation over a row, branch-free for tanh (so the loop vectorises).
#[inline]
fn act_row(a: Activation, row: &mut [f64]) {
    match a {
        Activation::Tanh => {
            for z in row.iter_mut() {
                *z = float::tanh_branchless(*z);
            }
        }
        _ => {
            for z in row.iter_mut() {
                *z = act(a, *z);
            }
        }
    }
}

impl FastNet {
    pub fn new(net: &Network) -> FastNet {
        let w = net.max_width().max(2);
        FastNet {
            layers: net
                .layers()
                .iter()
                .map(|l| FLayer {
                    inputs: l.inputs,
                    outputs: l.outputs,
                    w: l.weight.clone(),
                    bias: l.bias.clone(),
                    act: l.activation,
                })
                .collect(),
            a: vec![0.0; w],
            b: vec![0.0; w],
            base: vec![0.0; w],
            ba: vec![0.0; w * BATCH],
            bb: vec![0.0; w * BATCH],
        }
    }

    /// V(d, θ_k) for every θ_k, into `out`, evaluated as a batch: the activations are held
    /// neuron-major (`[neuron][candidate]`) so that each neuron's row vectorises.
    pub fn batch_along_theta(&mut self, d: f64, thetas: &[f64], out: &mut [f64]) {
        let k = thetas.len();
        if k > BATCH {
            return self.values_along_theta(d, thetas, out);
        }
        let (a, b) = (&mut self.ba, &mut self.bb);
        let first = &self.layers[0];
        for j in 0..first.outputs {
            let (w0, w1) = (first.w[2 * j], first.w[2 * j + 1]);
            let base = w0.mul_add(d, first.bias[j]);
            let row = &mut a[j * BATCH..j * BATCH + k];
            for (r, t) in row.iter_mut().zip(thetas) {
                *r = w1.mul_add(*t, base);
            }
            act_row(first.act, row);
        }
        for l in &self.layers[1..] {
            for j in 0..l.outputs {
                let row = &mut b[j * BATCH..j * BATCH + k];
                row.fill(l.bias[j]);
                for (i, wji) in l.w[j * l.inputs..(j + 1) * l.inputs].iter().enumerate() {
                    let src = &a[i * BATCH..i * BATCH + k];
                    for (r, s) in row.iter_mut().zip(src) {
                        *r = wji.mul_add(*s, *r);
                    }
                }
                act_row(l.act, row);
            }
            std::mem::swap(a, b);
        }
        out[..k].copy_from_slice(&a[..k]);
    }

    /// V(d, θ_i) for every θ_i, one at a time (the first layer's d-part computed once).
    pub fn values_along_theta(&mut self, d: f64, thetas: &[f64], out: &mut [f64]) {
        let first = &self.layers[0];
        debug_assert_eq!(first.inputs, 2);
        for j in 0..first.outputs {
            self.base[j] = first.w[2 * j].mul_add(d, first.bias[j]);
        }
        for (k, &t) in thetas.iter().enumerate() {
            let first = &self.layers[0];
            for j in 0..first.outputs {
                self.a[j] = act(first.act, first.w[2 * j + 1].mul_add(t, self.base[j]));
            }
            for l in &self.layers[1..] {
                dense(l, &self.a, &mut self.b);
                std::mem::swap(&mut self.a, &mut self.b);
            }
            out[k] = self.a[0];
        }
    }

    /// V(x).
    #[inline]
    pub fn value(&mut self, x: [f64; 2]) -> f64 {
        self.a[0] = x[0];
        self.a[1] = x[1];
        for l in &self.layers {
            dense(l, &self.a, &mut self.b);
            std::mem::swap(&mut self.a, &mut self.b);
        }
        self.a[0]
    }
}

/// dst = act(W src + b) for one layer.
#[inline]
fn dense(l: &FLayer, src: &[f64], dst: &mut [f64]) {
    for (j, out) in dst[..l.outputs].iter_mut().enumerate() {
        let row = &l.w[j * l.inputs..(j + 1) * l.inputs];
        let z = row
            .iter()
            .zip(src)
            .fold(l.bias[j], |z, (w, x)| w.mul_add(*x, z));
        *out = act(l.act, z);
    }
}

#[inline]
fn act(a: Activation, z: f64) -> f64 {
    match a {
        Activation::Identity => z,
        Activation::Tanh => float::tanh(z),
        Activation::Relu => z.max(0.0),
        Activation::LeakyRelu { alpha } => {
            if z > 0.0 {
                z
            } else {
                alpha * z
            }
        }
        Activation::Sigmoid => 1.0 / (1.0 + float::exp(-z)),
        Activation::Softplus => z.max(0.0) + float::ln_1p(float::exp(-z.abs())),
    }
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;
    use crate::network::Evaluate;

    #[test]
    fn agrees_with_the_generic_evaluation() {
        let m = clfcert_input::model::load_model(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../certificates/paper_car_2x16x16.json"
        )))
        .unwrap();
        let mut f = FastNet::new(&m.network);
        for (d, t) in [(0.0, 0.0), (0.3, -0.2), (-0.7, 0.5), (0.05, 0.79)] {
            let a = f.value([d, t]);
            let b = m.network.value_f64([d, t]);
            assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} {b}");
            let mut out = [0.0; 2];
            f.values_along_theta(d, &[t, -t], &mut out);
            assert!((out[0] - b).abs() <= 1e-12 * (1.0 + b.abs()));
            assert!((out[1] - m.network.value_f64([d, -t])).abs() <= 1e-12 * (1.0 + b.abs()));
        }
    }

    #[test]
    fn branchless_tanh_and_batches_agree() {
        let mut worst = 0.0f64;
        let mut x = -25.0;
        while x < 25.0 {
            let (a, b) = (float::tanh_branchless(x), x.tanh());
            worst = worst.max(((a - b) / b.abs().max(1e-300)).abs());
            x += 0.000_731;
        }
        assert!(worst < 1e-15, "relative error {worst}");
        assert_eq!(float::tanh_branchless(0.0), 0.0);
        let m = clfcert_input::model::load_model(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../certificates/paper_car_2x16x16.json"
        )))
        .unwrap();
        let mut f = FastNet::new(&m.network);
        let th: Vec<f64> = (0..31).map(|i| -0.7 + 0.05 * i as f64).collect();
        let mut a = vec![0.0; 31];
        f.batch_along_theta(0.12, &th, &mut a);
        for (k, t) in th.iter().enumerate() {
            let b = m.network.value_f64([0.12, *t]);
            assert!((a[k] - b).abs() <= 1e-12 * (1.0 + b.abs()), "{} {b}", a[k]);
        }
    }
}
