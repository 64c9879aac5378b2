//! The Lyapunov-risk objective (Chang, Roohi and Gao, "Neural Lyapunov Control", the
//! paper's reference 1), with the exact ∃u decrease form of docs/math.md.
//!
//! Over samples of A (r_in ≤ ‖x‖ ≤ r_out), of the inner disc and of the outer circle:
//! - decrease: Σ_κ relu(D̃(x, κ) + μ_d) with D̃ = V_d sin θ − V_θ κ cos θ/(1 − dκ) − (T/L_max)|V_θ|,
//!   for both ends of the curvature range (what `certify` proves, at the worst wheelbase);
//! - positivity: relu(μ_p − V(x)) on A;
//! - level sets: relu(V − c(1 − μ_r)) on the inner disc and relu(c(1 + μ_r) − V) on the
//!   outer circle, c = [`LEVEL`] (β_in < c < β*, the `roa` condition; c also fixes V's scale);
//! - origin: V(0)²;
//! - shaping: w_s (V(x) − q(x))² towards the LQR quadratic q (a start, weighted lightly);
//! - optional ROA objective: w_roa · max_inner V / min_outer V (β_in relative to β*);
//! - optional fill term (the ROA objective with a target extent): w_fill · mean over a
//!   circle of radius ρ of relu(V(x) − (1 − μ_f) min_outer V), which pushes the sublevel set
//!   at β* = min V on the outer circle out to contain that circle, so the maximal ROA
//!   reaches ρ in every direction.
//!
//! Margins μ make the float optimum land strictly inside the conditions, where the interval
//! prover can close boxes. The loss is a training device only: nothing it computes is
//! trusted; the prover judges the result.

use super::mlp::{Mlp, Tape};
use clfcert_core::float;

/// Weights and margins of the objective.
#[derive(Clone, Copy, Debug)]
pub struct Weights {
    pub mu_d: f64,
    pub mu_p: f64,
    pub mu_r: f64,
    pub origin: f64,
    pub shaping: f64,
    pub roa: f64,
    /// Weight of the prover's points against the whole sample of A.
    pub hard: f64,
    /// Weight of the fill term (0: off).
    pub fill: f64,
}

/// The fill term's margin μ_f: V on the fill circle is pushed below (1 − μ_f) β*.
pub const MU_FILL: f64 = 0.02;

impl Default for Weights {
    fn default() -> Self {
        Weights {
            mu_d: 0.02,
            mu_p: 0.01,
            mu_r: 0.1,
            origin: 1.0,
            shaping: 0.1,
            roa: 0.0,
            hard: 1.0,
            fill: 0.0,
        }
    }
}

/// The physical constants of D̃.
#[derive(Clone, Debug)]
pub struct Plant {
    /// T / L_max.
    pub authority: f64,
    /// The curvatures to check (ends of the range).
    pub kappas: Vec<f64>,
    /// 1/L at the ends of the wheelbase range (for the closed loop).
    pub inv_l: Vec<f64>,
    /// The shaping quadratic q(x) = xᵀ P x.
    pub p: [[f64; 2]; 2],
}

/// Sample sets.
#[derive(Clone, Debug, Default)]
pub struct Samples {
    pub region: Vec<[f64; 2]>,
    /// Points of A the prover found (counterexamples, open boxes), weighted as a set.
    pub hard: Vec<[f64; 2]>,
    pub inner: Vec<[f64; 2]>,
    pub outer: Vec<[f64; 2]>,
    /// Points the ROA should contain (the fill circle; empty without a target extent).
    pub fill: Vec<[f64; 2]>,
}

/// The parts of the loss (for the round report).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Parts {
    pub decrease: f64,
    pub positivity: f64,
    /// Closed-loop decrease under the linear law (when one is trained).
    pub closed_loop: f64,
    pub levels: f64,
    pub origin: f64,
    pub shaping: f64,
    pub roa: f64,
    pub fill: f64,
    /// Samples of A violating decrease or positivity (without margins).
    pub violations: usize,
}

impl Parts {
    pub fn total(&self) -> f64 {
        self.decrease
            + self.positivity
            + self.closed_loop
            + self.levels
            + self.origin
            + self.shaping
            + self.roa
            + self.fill
    }
}

/// The level separating the inner disc from the outer circle in training.
pub const LEVEL: f64 = 0.5;

fn quad(p: &[[f64; 2]; 2], x: [f64; 2]) -> f64 {
    p[0][0] * x[0] * x[0] + 2.0 * p[0][1] * x[0] * x[1] + p[1][1] * x[1] * x[1]
}

/// D̃(x, κ) and its partial derivatives with respect to V_d and V_θ.
pub fn dtilde(g: [f64; 2], x: [f64; 2], kappa: f64, authority: f64) -> (f64, [f64; 2]) {
    let (s, c) = float::sin_cos(x[1]);
    let phi = kappa * c / (1.0 - x[0] * kappa);
    let v = g[0] * s - g[1] * phi - authority * g[1].abs();
    (v, [s, -phi - authority * g[1].signum()])
}

/// The closed-loop Lie derivative over v for the law u = k·x,
/// c = V_d sin θ + V_θ (tan(k·x)/L − κ cos θ/(1 − dκ)), and its partial derivatives with
/// respect to V_d, V_θ and k.
pub fn closed_loop(
    g: [f64; 2],
    x: [f64; 2],
    kappa: f64,
    inv_l: f64,
    k: [f64; 2],
) -> (f64, [f64; 2], [f64; 2]) {
    let (s, c) = float::sin_cos(x[1]);
    let phi = kappa * c / (1.0 - x[0] * kappa);
    let t = float::tan(k[0] * x[0] + k[1] * x[1]);
    let steer = t * inv_l - phi;
    let dk = g[1] * inv_l * (1.0 + t * t);
    (g[0] * s + g[1] * steer, [s, steer], [dk * x[0], dk * x[1]])
}

/// The loss and (when `grad` is given) its gradient with respect to the network's
/// parameters and, with a linear law `k`, to its gains (closed-loop decrease is then part
/// of the objective).
pub fn loss(
    m: &Mlp,
    plant: &Plant,
    w: &Weights,
    s: &Samples,
    k: Option<[f64; 2]>,
    mut grad: Option<&mut [f64]>,
    mut grad_k: Option<&mut [f64; 2]>,
) -> Parts {
    let mut tape = Tape::default();
    let mut parts = Parts::default();
    let region = s
        .region
        .iter()
        .map(|&x| (x, 1.0 / s.region.len().max(1) as f64, true));
    let hard = s
        .hard
        .iter()
        .map(|&x| (x, w.hard / s.hard.len().max(1) as f64, false));
    for (x, inv_n, shaped) in region.chain(hard) {
        let n = 1.0 / inv_n;
        let o = m.forward(x, &mut tape);
        let mut bar_v = 0.0;
        let mut bar_g = [0.0, 0.0];
        let mut violated = false;
        for &k in &plant.kappas {
            let (d, dd) = dtilde(o.g, x, k, plant.authority);
            violated |= d >= 0.0;
            if d + w.mu_d > 0.0 {
                parts.decrease += (d + w.mu_d) / n;
                bar_g[0] += dd[0] / n;
                bar_g[1] += dd[1] / n;
            }
        }
        if let Some(k) = k {
            for &kappa in &plant.kappas {
                for &inv_l in &plant.inv_l {
                    let (c, dg, dk) = closed_loop(o.g, x, kappa, inv_l, k);
                    violated |= c >= 0.0;
                    if c + w.mu_d > 0.0 {
                        parts.closed_loop += (c + w.mu_d) / n;
                        bar_g[0] += dg[0] / n;
                        bar_g[1] += dg[1] / n;
                        if let Some(gk) = grad_k.as_deref_mut() {
                            gk[0] += dk[0] / n;
                            gk[1] += dk[1] / n;
                        }
                    }
                }
            }
        }
        if w.mu_p - o.v > 0.0 {
            parts.positivity += (w.mu_p - o.v) / n;
            bar_v -= 1.0 / n;
        }
        violated |= o.v <= 0.0;
        parts.violations += usize::from(violated);
        if w.shaping > 0.0 && shaped {
            let e = o.v - quad(&plant.p, x);
            parts.shaping += w.shaping * e * e / n;
            bar_v += 2.0 * w.shaping * e / n;
        }
        if let Some(g) = grad.as_deref_mut() {
            m.backward(&tape, bar_v, bar_g, g);
        }
    }
    // Level sets: the largest V inside, the smallest on the outer circle.
    let arg = |pts: &[[f64; 2]], max: bool, tape: &mut Tape| {
        let mut best = (
            if max {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            },
            [0.0; 2],
        );
        for &x in pts {
            let v = m.forward(x, tape).v;
            if (max && v > best.0) || (!max && v < best.0) {
                best = (v, x);
            }
        }
        best
    };
    // Level sets at the fixed level c (which also fixes V's scale): every inner sample
    // below c(1 − μ_r), every outer one above c(1 + μ_r).
    for (pts, sign) in [(&s.inner, 1.0), (&s.outer, -1.0)] {
        let k = pts.len().max(1) as f64;
        let edge = LEVEL * (1.0 - sign * w.mu_r);
        for &x in pts.iter() {
            let v = m.forward(x, &mut tape).v;
            let h = sign * (v - edge);
            if h > 0.0 {
                parts.levels += h / k;
                if let Some(g) = grad.as_deref_mut() {
                    m.backward(&tape, sign / k, [0.0, 0.0], g);
                }
            }
        }
    }
    if !s.inner.is_empty() && !s.outer.is_empty() {
        let (vin, xin) = arg(&s.inner, true, &mut tape);
        let (vout, xout) = arg(&s.outer, false, &mut tape);
        let mut push = |x: [f64; 2], bar: f64, grad: &mut Option<&mut [f64]>| {
            if let Some(g) = grad.as_deref_mut() {
                m.forward(x, &mut tape);
                m.backward(&tape, bar, [0.0, 0.0], g);
            }
        };
        if w.roa > 0.0 && vout > 1e-9 {
            parts.roa = w.roa * vin / vout;
            push(xin, w.roa / vout, &mut grad);
            push(xout, -w.roa * vin / (vout * vout), &mut grad);
        }
        if w.fill > 0.0 && !s.fill.is_empty() {
            // relu(V(x) − (1 − μ_f) V(x_out)) averaged over the fill circle, x_out the
            // outer sample with the smallest V (β*'s float estimate).
            let k = s.fill.len() as f64;
            let edge = (1.0 - MU_FILL) * vout;
            let mut out_bar = 0.0;
            let mut ftape = Tape::default();
            for &x in &s.fill {
                let v = m.forward(x, &mut ftape).v;
                if v > edge {
                    parts.fill += w.fill * (v - edge) / k;
                    out_bar -= w.fill * (1.0 - MU_FILL) / k;
                    if let Some(g) = grad.as_deref_mut() {
                        m.backward(&ftape, w.fill / k, [0.0, 0.0], g);
                    }
                }
            }
            if out_bar != 0.0 {
                push(xout, out_bar, &mut grad);
            }
        }
    }
    let o = m.forward([0.0, 0.0], &mut tape);
    parts.origin = w.origin * o.v * o.v;
    if let Some(g) = grad {
        m.backward(&tape, 2.0 * w.origin * o.v, [0.0, 0.0], g);
    }
    parts
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;
    use crate::simulate::Rng;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn loss_gradient_matches_finite_differences() {
        let mut rng = Rng::new(3);
        let m = Mlp::new(&[5], &mut rng);
        let plant = Plant {
            authority: 1.0 / 0.3,
            kappas: vec![-0.3, 0.3],
            inv_l: vec![1.0 / 0.3],
            p: [[1.0, 0.2], [0.2, 0.5]],
        };
        let w = Weights {
            roa: 0.1,
            shaping: 0.1,
            fill: 0.3,
            ..Weights::default()
        };
        let pts = |n: usize, r0: f64, r1: f64, rng: &mut Rng| -> Vec<[f64; 2]> {
            (0..n)
                .map(|_| {
                    let r = r0 + (r1 - r0) * rng.uniform();
                    let a = std::f64::consts::TAU * rng.uniform();
                    [r * a.cos(), r * a.sin()]
                })
                .collect()
        };
        let s = Samples {
            region: pts(40, 0.2, 0.8, &mut rng),
            hard: pts(7, 0.2, 0.8, &mut rng),
            inner: pts(10, 0.0, 0.2, &mut rng),
            outer: pts(10, 0.8, 0.8, &mut rng),
            fill: pts(12, 0.7, 0.7, &mut rng),
        };
        let ctrl = Some([-0.6, -0.5]);
        let mut g = vec![0.0; m.params.len()];
        let mut gk = [0.0; 2];
        let parts = loss(&m, &plant, &w, &s, ctrl, Some(&mut g), Some(&mut gk));
        // The fill term is active (the random network's V on the fill circle exceeds
        // 0.98 min V on the outer one at some point), so its gradient is checked too.
        assert!(parts.fill > 0.0, "{parts:?}");
        let total = |m: &Mlp, k: Option<[f64; 2]>| loss(m, &plant, &w, &s, k, None, None).total();
        for i in 0..2 {
            let h = 1e-7;
            let (mut a, mut b) = ([-0.6, -0.5], [-0.6, -0.5]);
            a[i] += h;
            b[i] -= h;
            let fd = (total(&m, Some(a)) - total(&m, Some(b))) / (2.0 * h);
            assert!(
                (fd - gk[i]).abs() < 1e-4 * (1.0 + fd.abs()),
                "k{i}: {} vs {fd}",
                gk[i]
            );
        }
        for k in 0..m.params.len() {
            let h = 1e-7;
            let mut a = m.clone();
            a.params[k] += h;
            let mut b = m.clone();
            b.params[k] -= h;
            let fd = (total(&a, ctrl) - total(&b, ctrl)) / (2.0 * h);
            // Hinges are piecewise smooth: a kink between ±h is possible but rare.
            assert!(
                (fd - g[k]).abs() < 1e-4 * (1.0 + fd.abs()),
                "param {k}: {} vs {fd}",
                g[k]
            );
        }
    }
}
