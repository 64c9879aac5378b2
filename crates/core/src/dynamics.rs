//! The path-following error model and the decrease quantities of docs/math.md, generic over the
//! algebra.
//!
//!   ḋ = v sin θ,   θ̇ = v tan(u)/L − v κ cos θ / (1 − d κ)            (|d κ| < 1)
//!
//! Since θ̇ is affine in tan u, the least Lie derivative over |u| ≤ u_max is
//!   D(x, κ) = v · D̃(x, κ),   D̃ = V_d sin θ − V_θ κ cos θ/(1 − dκ) − (T/L) |V_θ|,
//! with T = tan u_max. Facts used by the prover (docs/math.md): v > 0 only scales D; D̃ grows with
//! L, so the largest wheelbase is the worst case; at each x, D̃ is monotone in κ, so an
//! interval of curvatures reduces to its two endpoints.
//!
//! With additive disturbances |w_d| ≤ a on ḋ and |w_θ| ≤ b on θ̇ (docs/math.md,
//! "Disturbance"), the least over u of the largest over w of ∇V·(f + w) is
//!   D + a|V_d| + b|V_θ| = v · (D̃ + (a/v)|V_d| + (b/v)|V_θ|),
//! whose sign is worst at the slowest speed: the robust D̃ takes the weights
//! [w_d, w_θ] = [a, b]/v_lo.

use crate::arith::Algebra;
use crate::float;

/// κ cos θ / (1 − d κ): the curvature term of θ̇ divided by v (0 when κ = 0).
pub fn curvature_term<A: Algebra>(alg: &mut A, d: &A::S, cos_t: &A::S, kappa: f64) -> A::S {
    if kappa == 0.0 {
        return alg.cst(0.0);
    }
    let one = alg.cst(1.0);
    let dk = alg.scale(d, kappa);
    let den = alg.sub(&one, &dk);
    let num = alg.scale(cos_t, kappa);
    alg.div(&num, &den)
}

/// The error state as the formulas use it: d and the sine and cosine of θ.
#[derive(Clone, Debug)]
pub struct Frenet<S> {
    pub d: S,
    pub sin_t: S,
    pub cos_t: S,
}

impl<S: Clone> Frenet<S> {
    /// From d and θ (sin and cos by the algebra).
    pub fn new<A: Algebra<S = S>>(alg: &mut A, d: &S, t: &S) -> Frenet<S> {
        Frenet {
            d: d.clone(),
            sin_t: alg.sin(t),
            cos_t: alg.cos(t),
        }
    }
}

/// D̃(x, κ) from the gradient g = (V_d, V_θ); `authority` is T/L (an enclosure of the
/// exact value for interval algebras). With disturbance weights `dist` = [w_d, w_θ], the
/// robust D̃ + w_d |V_d| + w_θ |V_θ|, with the two |V_θ| terms combined as (T/L − w_θ)|V_θ|
/// (tighter for intervals); `None` is the nominal D̃, computed exactly as without weights.
pub fn decrease_tilde<A: Algebra>(
    alg: &mut A,
    g: &[A::S; 2],
    x: &Frenet<A::S>,
    kappa: f64,
    authority: &A::S,
    dist: Option<&[A::S; 2]>,
) -> A::S {
    let drift = alg.mul(&g[0], &x.sin_t);
    let phi = curvature_term(alg, &x.d, &x.cos_t, kappa);
    let curv = alg.mul(&g[1], &phi);
    let abs = alg.abs(&g[1]);
    let a = alg.sub(&drift, &curv);
    match dist {
        None => {
            let steer = alg.mul(authority, &abs);
            alg.sub(&a, &steer)
        }
        Some(w) => {
            let net = alg.sub(authority, &w[1]);
            let steer = alg.mul(&net, &abs);
            let abs_d = alg.abs(&g[0]);
            let slip = alg.mul(&w[0], &abs_d);
            let b = alg.sub(&a, &steer);
            alg.add(&b, &slip)
        }
    }
}

/// (∇V·f)/v for the steering u with tan u = `tan_u`: V_d sin θ + V_θ (tan u / L − κ cos θ/(1 − dκ)).
/// `inv_l` is 1/L (an interval over the wheelbase range for interval algebras).
pub fn lie_tilde<A: Algebra>(
    alg: &mut A,
    g: &[A::S; 2],
    x: &Frenet<A::S>,
    kappa: f64,
    tan_u: &A::S,
    inv_l: &A::S,
) -> A::S {
    let drift = alg.mul(&g[0], &x.sin_t);
    let phi = curvature_term(alg, &x.d, &x.cos_t, kappa);
    let turn = alg.mul(tan_u, inv_l);
    let rate = alg.sub(&turn, &phi);
    let steer = alg.mul(&g[1], &rate);
    alg.add(&drift, &steer)
}

/// The vector field (ḋ, θ̇) at x = (d, θ) for steering u, speed v, wheelbase L, curvature κ,
/// in plain binary64 (simulation).
pub fn field_f64(x: [f64; 2], u: f64, v: f64, l: f64, kappa: f64) -> [f64; 2] {
    let (s, c) = float::sin_cos(x[1]);
    [
        v * s,
        v * float::tan(u) / l - v * kappa * c / (1.0 - x[0] * kappa),
    ]
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests {
    use super::*;
    use crate::arith::F64;

    /// Uniform numbers in (−1, 1) from a seeded LCG (the tests' inputs).
    fn uniform(mut s: u64) -> impl FnMut() -> f64 {
        move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// The robust closed form min over u of max over |w_d| ≤ a, |w_θ| ≤ b of ∇V·(f + w),
    /// against brute force over a grid of u and the corners of w.
    #[test]
    fn robust_closed_form_matches_brute_force() {
        let mut rnd = uniform(99);
        let (v, l, umax) = (0.5, 0.3, std::f64::consts::FRAC_PI_4);
        for _ in 0..500 {
            let g = [rnd() * 3.0, rnd() * 3.0];
            let x = [rnd() * 0.8, rnd() * 0.8];
            let kappa = rnd() * 0.9;
            let (a, b) = (rnd().abs() * 0.3, rnd().abs() * 0.5);
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let w = [a / v, b / v];
            let dt = decrease_tilde(&mut F64, &g, &fx, kappa, &(umax.tan() / l), Some(&w)) * v;
            let mut best = f64::INFINITY;
            for i in 0..=4000 {
                let u = -umax + 2.0 * umax * i as f64 / 4000.0;
                let f = field_f64(x, u, v, l, kappa);
                let mut worst = f64::NEG_INFINITY;
                for (wd, wt) in [(a, b), (a, -b), (-a, b), (-a, -b)] {
                    worst = worst.max(g[0] * (f[0] + wd) + g[1] * (f[1] + wt));
                }
                best = best.min(worst);
            }
            assert!(
                (best - dt).abs() < 1e-9,
                "closed form {dt} vs brute force {best}"
            );
        }
    }

    /// The closed form of the minimum over u against brute force over a fine grid of u.
    #[test]
    fn closed_form_matches_brute_force_over_u() {
        let mut rnd = uniform(12345);
        let (v, l, umax) = (0.5, 0.3, std::f64::consts::FRAC_PI_4);
        for _ in 0..2000 {
            let g = [rnd() * 3.0, rnd() * 3.0];
            let x = [rnd() * 0.8, rnd() * 0.8];
            let kappa = rnd() * 0.9;
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let dt = decrease_tilde(&mut F64, &g, &fx, kappa, &(umax.tan() / l), None) * v;
            let mut best = f64::INFINITY;
            for i in 0..=4000 {
                let u = -umax + 2.0 * umax * i as f64 / 4000.0;
                let f = field_f64(x, u, v, l, kappa);
                best = best.min(g[0] * f[0] + g[1] * f[1]);
                let lt = lie_tilde(&mut F64, &g, &fx, kappa, &u.tan(), &(1.0 / l)) * v;
                assert!((lt - (g[0] * f[0] + g[1] * f[1])).abs() < 1e-12);
            }
            assert!(
                (best - dt).abs() < 1e-9,
                "closed form {dt} vs brute force {best}"
            );
        }
    }
}
