//! V in plain binary64 for the controllers and the simulator: the layers flattened, two
//! buffers allocated once, no allocation per call. Not rigorous (libm's tanh); the proofs
//! use [`Evaluate::eval`](super::Evaluate::eval) over intervals instead.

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
                *z = tanh_branchless(*z);
            }
        }
        _ => {
            for z in row.iter_mut() {
                *z = act(a, *z);
            }
        }
    }
}

/// [`fast_tanh`] without branches: both expm1 forms are computed and one is selected;
/// 2^k is built with integer lane operations (the 1.5·2^52 rounding trick).
#[inline(always)]
pub fn tanh_branchless(z: f64) -> f64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2^52
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let a = z.abs().min(19.0);
    let x = 2.0 * a;
    // Small: the Taylor series of expm1 on [0, 1.1].
    let xs = x.min(1.1);
    let small = fast_expm1(xs);
    // Large: e^x − 1 with e^x = 2^k e^r.
    let kf = x.mul_add(std::f64::consts::LOG2_E, MAGIC) - MAGIC;
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    let ki = (kf + MAGIC).to_bits().wrapping_sub(MAGIC.to_bits());
    let scale = f64::from_bits(ki.wrapping_add(1023) << 52);
    let big = exp_poly(r) * scale - 1.0;
    let e = if a < 0.55 { small } else { big };
    (e / (e + 2.0)).copysign(z)
}

/// tanh from exp (`fast_exp`): 1 − 2/(e^{2|z|} + 1) with the sign of z, and z itself below
/// 2^-28 (where tanh z = z in binary64). Relative error a few ulps (tested against libm).
#[inline]
pub fn fast_tanh(z: f64) -> f64 {
    let a = z.abs();
    if a < 3.7e-9 {
        return z;
    }
    if a > 19.1 {
        return z.signum();
    }
    let t = if a < 0.55 {
        // Avoid the cancellation of 1 − 2/(e^{2a}+1) near 0: tanh a = e/(e + 2), e = e^{2a} − 1.
        let e = fast_expm1(2.0 * a);
        e / (e + 2.0)
    } else {
        1.0 - 2.0 / (fast_exp(2.0 * a) + 1.0)
    };
    t.copysign(z)
}

/// e^x for |x| ≤ 40: x = k ln 2 + r, |r| ≤ ln2/2, e^r by its Taylor polynomial of degree 13
/// (remainder < 2e-17), 2^k from the exponent bits.
#[inline]
pub fn fast_exp(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let k = (x * std::f64::consts::LOG2_E).round();
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let p = exp_poly(r);
    p * f64::from_bits(((k as i64 + 1023) as u64) << 52)
}

/// e^x − 1 for 0 ≤ x ≤ 1.1 by its Taylor polynomial (degree 18, remainder < 1e-17).
#[inline(always)]
fn fast_expm1(x: f64) -> f64 {
    // 1/n! for n = 1..=18.
    const INV: [f64; 18] = {
        let mut t = [0.0; 18];
        let mut f = 1.0;
        let mut n = 1;
        while n <= 18 {
            f *= n as f64;
            t[n - 1] = 1.0 / f;
            n += 1;
        }
        t
    };
    let mut s = INV[17];
    for c in INV[..17].iter().rev() {
        s = s.mul_add(x, *c);
    }
    s * x
}

#[inline]
fn exp_poly(r: f64) -> f64 {
    const C: [f64; 14] = [
        1.0,
        1.0,
        0.5,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    let mut p = C[13];
    for c in C[..13].iter().rev() {
        p = p.mul_add(r, *c);
    }
    p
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
        Activation::Tanh => fast_tanh(z),
        Activation::Relu => z.max(0.0),
        Activation::LeakyRelu { alpha } => {
            if z > 0.0 {
                z
            } else {
                alpha * z
            }
        }
        Activation::Sigmoid => 1.0 / (1.0 + (-z).exp()),
        Activation::Softplus => z.max(0.0) + (-z.abs()).exp().ln_1p(),
    }
}

#[cfg(test)]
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
            let (a, b) = (tanh_branchless(x), x.tanh());
            worst = worst.max(((a - b) / b.abs().max(1e-300)).abs());
            x += 0.000_731;
        }
        assert!(worst < 1e-15, "relative error {worst}");
        assert_eq!(tanh_branchless(0.0), 0.0);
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

    #[test]
    fn fast_tanh_and_exp_are_accurate() {
        let mut worst = 0.0f64;
        let mut x = -25.0;
        while x < 25.0 {
            let (a, b) = (fast_tanh(x), x.tanh());
            worst = worst.max(((a - b) / b.abs().max(1e-300)).abs());
            x += 0.000_731;
        }
        for x in [1e-10, -1e-10, 3e-9, 0.549_999, 0.55, -0.55, 19.0, 20.0] {
            let (a, b) = (fast_tanh(x), f64::tanh(x));
            worst = worst.max(((a - b) / b.abs()).abs());
        }
        assert!(worst < 1e-15, "relative error {worst}");
        for x in [-40.0, -3.3, -0.1, 0.0, 0.3, 1.0, 7.7, 40.0] {
            let (a, b) = (fast_exp(x), x.exp());
            assert!(((a - b) / b).abs() < 4e-16, "{x}: {a} {b}");
        }
    }
}
