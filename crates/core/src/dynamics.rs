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

use crate::arith::Algebra;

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
/// exact value for interval algebras).
pub fn decrease_tilde<A: Algebra>(
    alg: &mut A,
    g: &[A::S; 2],
    x: &Frenet<A::S>,
    kappa: f64,
    authority: &A::S,
) -> A::S {
    let drift = alg.mul(&g[0], &x.sin_t);
    let phi = curvature_term(alg, &x.d, &x.cos_t, kappa);
    let curv = alg.mul(&g[1], &phi);
    let abs = alg.abs(&g[1]);
    let steer = alg.mul(authority, &abs);
    let a = alg.sub(&drift, &curv);
    alg.sub(&a, &steer)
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
    let (s, c) = x[1].sin_cos();
    [
        v * s,
        v * u.tan() / l - v * kappa * c / (1.0 - x[0] * kappa),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arith::F64;

    /// The closed form of the minimum over u against brute force over a fine grid of u.
    #[test]
    fn closed_form_matches_brute_force_over_u() {
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let (v, l, umax) = (0.5, 0.3, std::f64::consts::FRAC_PI_4);
        for _ in 0..2000 {
            let g = [rnd() * 3.0, rnd() * 3.0];
            let x = [rnd() * 0.8, rnd() * 0.8];
            let kappa = rnd() * 0.9;
            let fx = Frenet::new(&mut F64, &x[0], &x[1]);
            let dt = decrease_tilde(&mut F64, &g, &fx, kappa, &(umax.tan() / l)) * v;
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
