//! The trainable MLP and its reverse mode.
//!
//! V(x) = W_n σ(… σ(W_1 x + b_1) …) + b_n with σ = tanh on the hidden layers and no
//! activation on the output. The loss of [`super::loss`] depends on V and on its input
//! gradient ∇V = (V_d, V_θ), so the forward pass carries two tangents (forward mode over
//! the two inputs) and the backward pass differentiates the value and both tangents with
//! respect to the parameters — a hand-written reverse mode over one fixed graph, checked
//! against finite differences in the tests. (Why not candle or burn: docs/train.md.)
//!
//! Per layer, with a the input, ȧ_k its tangents, z = W a + b, ż_k = W ȧ_k and the output
//! y = σ(z), ẏ_k = s ⊙ ż_k where s = σ′(z) = 1 − y²; given the adjoints ȳ, ẏ̄_k:
//! z̄ = ȳ ⊙ s + Σ_k ẏ̄_k ⊙ ż_k ⊙ σ″(z) with σ″ = −2 y s, ż̄_k = ẏ̄_k ⊙ s, and then
//! W̄ += z̄ aᵀ + Σ_k ż̄_k ȧ_kᵀ, b̄ += z̄, ā = Wᵀ z̄, ǡ_k = Wᵀ ż̄_k.

use crate::simulate::Rng;
use clfcert_core::float;
use clfcert_input::activation::Activation;
use clfcert_input::network::{Layer, Network};

/// An MLP 2 → hidden… → 1 with its parameters in one vector (per layer: W row-major, b).
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    pub sizes: Vec<usize>,
    pub params: Vec<f64>,
}

/// V, ∇V at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Out {
    pub v: f64,
    pub g: [f64; 2],
}

/// What the backward pass needs from the forward pass, per layer (outputs and tangents).
#[derive(Clone, Debug, Default)]
pub struct Tape {
    /// Activations per layer (index 0 = the input), and their two tangents.
    a: Vec<Vec<f64>>,
    t: Vec<[Vec<f64>; 2]>,
    /// ż per layer (pre-activation tangents).
    zt: Vec<[Vec<f64>; 2]>,
}

impl Mlp {
    /// Xavier-uniform weights, zero biases, from the seed.
    pub fn new(hidden: &[usize], rng: &mut Rng) -> Mlp {
        let mut sizes = vec![2];
        sizes.extend_from_slice(hidden);
        sizes.push(1);
        let mut params = Vec::new();
        for w in sizes.windows(2) {
            let (i, o) = (w[0], w[1]);
            let r = (6.0 / (i + o) as f64).sqrt();
            params.extend((0..i * o).map(|_| r * (2.0 * rng.uniform() - 1.0)));
            params.extend(std::iter::repeat_n(0.0, o));
        }
        Mlp { sizes, params }
    }

    fn layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Offsets of layer l's W and b in `params`.
    fn offsets(&self, l: usize) -> (usize, usize) {
        let mut off = 0;
        for w in self.sizes.windows(2).take(l) {
            off += w[0] * w[1] + w[1];
        }
        (off, off + self.sizes[l] * self.sizes[l + 1])
    }

    fn hidden(&self, l: usize) -> bool {
        l + 1 < self.layers()
    }

    /// V and ∇V at x, recording the tape.
    pub fn forward(&self, x: [f64; 2], tape: &mut Tape) -> Out {
        let n = self.layers();
        tape.a.resize(n + 1, Vec::new());
        tape.t.resize(n + 1, [Vec::new(), Vec::new()]);
        tape.zt.resize(n, [Vec::new(), Vec::new()]);
        tape.a[0].clear();
        tape.a[0].extend_from_slice(&x);
        tape.t[0] = [vec![1.0, 0.0], vec![0.0, 1.0]];
        for l in 0..n {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (wo, bo) = self.offsets(l);
            let (w, b) = (&self.params[wo..wo + i * o], &self.params[bo..bo + o]);
            let mut y = vec![0.0; o];
            let mut yt = [vec![0.0; o], vec![0.0; o]];
            let mut zt = [vec![0.0; o], vec![0.0; o]];
            for j in 0..o {
                let row = &w[j * i..(j + 1) * i];
                let z: f64 = b[j] + row.iter().zip(&tape.a[l]).map(|(w, a)| w * a).sum::<f64>();
                for (ztk, tk) in zt.iter_mut().zip(&tape.t[l]) {
                    ztk[j] = row.iter().zip(tk).map(|(w, a)| w * a).sum();
                }
                if self.hidden(l) {
                    let t = float::tanh(z);
                    let s = 1.0 - t * t;
                    y[j] = t;
                    for k in 0..2 {
                        yt[k][j] = s * zt[k][j];
                    }
                } else {
                    y[j] = z;
                    for k in 0..2 {
                        yt[k][j] = zt[k][j];
                    }
                }
            }
            tape.a[l + 1] = y;
            tape.t[l + 1] = yt;
            tape.zt[l] = zt;
        }
        Out {
            v: tape.a[n][0],
            g: [tape.t[n][0][0], tape.t[n][1][0]],
        }
    }

    /// Adds to `grad` the gradient with respect to the parameters of
    /// `bar_v·V + bar_g[0]·V_d + bar_g[1]·V_θ` at the point of the last `forward`.
    pub fn backward(&self, tape: &Tape, bar_v: f64, bar_g: [f64; 2], grad: &mut [f64]) {
        let n = self.layers();
        let mut ybar = vec![bar_v];
        let mut ytbar = [vec![bar_g[0]], vec![bar_g[1]]];
        for l in (0..n).rev() {
            let (i, o) = (self.sizes[l], self.sizes[l + 1]);
            let (wo, bo) = self.offsets(l);
            let mut zbar = vec![0.0; o];
            let mut ztbar = [vec![0.0; o], vec![0.0; o]];
            for j in 0..o {
                if self.hidden(l) {
                    let y = tape.a[l + 1][j];
                    let s = 1.0 - y * y;
                    let s2 = -2.0 * y * s;
                    zbar[j] = ybar[j] * s
                        + s2 * (ytbar[0][j] * tape.zt[l][0][j] + ytbar[1][j] * tape.zt[l][1][j]);
                    for k in 0..2 {
                        ztbar[k][j] = ytbar[k][j] * s;
                    }
                } else {
                    zbar[j] = ybar[j];
                    for k in 0..2 {
                        ztbar[k][j] = ytbar[k][j];
                    }
                }
            }
            let mut abar = vec![0.0; i];
            let mut atbar = [vec![0.0; i], vec![0.0; i]];
            for j in 0..o {
                for m in 0..i {
                    let w = self.params[wo + j * i + m];
                    grad[wo + j * i + m] += zbar[j] * tape.a[l][m]
                        + ztbar[0][j] * tape.t[l][0][m]
                        + ztbar[1][j] * tape.t[l][1][m];
                    abar[m] += w * zbar[j];
                    atbar[0][m] += w * ztbar[0][j];
                    atbar[1][m] += w * ztbar[1][j];
                }
                grad[bo + j] += zbar[j];
            }
            ybar = abar;
            ytbar = atbar;
        }
    }

    /// The network clfcert certifies: the same weights, tanh hidden layers, identity output.
    pub fn network(&self) -> Network {
        let layers = (0..self.layers())
            .map(|l| {
                let (i, o) = (self.sizes[l], self.sizes[l + 1]);
                let (wo, bo) = self.offsets(l);
                Layer {
                    inputs: i,
                    outputs: o,
                    weight: self.params[wo..wo + i * o].to_vec(),
                    bias: self.params[bo..bo + o].to_vec(),
                    activation: if self.hidden(l) {
                        Activation::Tanh
                    } else {
                        Activation::Identity
                    },
                }
            })
            .collect();
        Network::new(layers).expect("an Mlp has finite weights and chained shapes")
    }

    pub fn all_finite(&self) -> bool {
        self.params.iter().all(|p| p.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clfcert_core::network::Evaluate;

    /// The reverse mode against central differences, for a random weighting of V and ∇V.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn backward_matches_finite_differences() {
        let mut rng = Rng::new(7);
        for hidden in [vec![6], vec![5, 4]] {
            let mut m = Mlp::new(&hidden, &mut rng);
            for p in m.params.iter_mut() {
                *p += 0.3 * (2.0 * rng.uniform() - 1.0);
            }
            let x = [0.31, -0.47];
            let (cv, cg) = (0.7, [-1.3, 0.4]);
            let f = |m: &Mlp| {
                let o = m.forward(x, &mut Tape::default());
                cv * o.v + cg[0] * o.g[0] + cg[1] * o.g[1]
            };
            let mut tape = Tape::default();
            m.forward(x, &mut tape);
            let mut grad = vec![0.0; m.params.len()];
            m.backward(&tape, cv, cg, &mut grad);
            for k in 0..m.params.len() {
                let h = 1e-6;
                let mut a = m.clone();
                a.params[k] += h;
                let mut b = m.clone();
                b.params[k] -= h;
                let fd = (f(&a) - f(&b)) / (2.0 * h);
                assert!(
                    (fd - grad[k]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "{hidden:?} param {k}: reverse {} vs differences {fd}",
                    grad[k]
                );
            }
            // The tangents are the input gradient.
            let o = m.forward(x, &mut tape);
            let h = 1e-6;
            let vd = (m.network().value_f64([x[0] + h, x[1]])
                - m.network().value_f64([x[0] - h, x[1]]))
                / (2.0 * h);
            assert!((vd - o.g[0]).abs() < 1e-6);
            assert!((m.network().value_f64(x) - o.v).abs() < 1e-12);
        }
    }
}
