//! The LQR start: the linearised error model at the origin on a straight path,
//! ḋ = v θ, θ̇ = (v/L) u (tan u ≈ u), with cost ∫ xᵀQx + r u², solved for the Riccati
//! matrix P by Kleinman's iteration (each step a Lyapunov equation, solved as a 4×4 linear
//! system with nalgebra). P shapes V's start (V ≈ xᵀPx scaled) and K = r⁻¹BᵀP is the gain.

use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

/// P (symmetric) and K of the continuous-time LQR.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lqr {
    pub p: [[f64; 2]; 2],
    pub k: [f64; 2],
}

/// Solves AᵀP + PA + M = 0 for P (A stable).
fn lyapunov(a: &Matrix2<f64>, m: &Matrix2<f64>) -> Option<Matrix2<f64>> {
    // vec(AᵀP + PA) = (I ⊗ Aᵀ + Aᵀ ⊗ I) vec(P), column-major vec.
    let at = a.transpose();
    let i = Matrix2::<f64>::identity();
    let mut k = Matrix4::<f64>::zeros();
    for r in 0..2 {
        for c in 0..2 {
            for p in 0..2 {
                for q in 0..2 {
                    // Block (r, c) of I ⊗ Aᵀ is i[r][c]·Aᵀ; of Aᵀ ⊗ I is at[r][c]·I.
                    k[(r * 2 + p, c * 2 + q)] += i[(r, c)] * at[(p, q)] + at[(r, c)] * i[(p, q)];
                }
            }
        }
    }
    let rhs = -Vector4::new(m[(0, 0)], m[(1, 0)], m[(0, 1)], m[(1, 1)]);
    let x = k.lu().solve(&rhs)?;
    let p = Matrix2::new(x[0], x[2], x[1], x[3]);
    Some(0.5 * (p + p.transpose()))
}

/// The LQR of the linearised model for speed `v`, wheelbase `l`, state weight diag(qd, qθ)
/// and control weight `r`.
pub fn lqr(v: f64, l: f64, q: [f64; 2], r: f64) -> Option<Lqr> {
    let a = Matrix2::new(0.0, v, 0.0, 0.0);
    let b = Vector2::new(0.0, v / l);
    let qm = Matrix2::new(q[0], 0.0, 0.0, q[1]);
    // A stabilising start: u = −(k1 d + k2 θ) with a critically damped closed loop.
    let w = 1.0;
    let mut k = nalgebra::RowVector2::new(w * w * l / (v * v), 2.0 * w * l / v);
    let mut p = Matrix2::zeros();
    for _ in 0..50 {
        let acl = a - b * k;
        let next = lyapunov(&acl, &(qm + k.transpose() * k * r))?;
        let done = (next - p).norm() < 1e-13 * next.norm();
        p = next;
        k = (b.transpose() * p) / r;
        if done {
            break;
        }
    }
    p.iter().all(|x| x.is_finite()).then(|| Lqr {
        p: [[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]],
        k: [k[0], k[1]],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Riccati residual AᵀP + PA − PBr⁻¹BᵀP + Q vanishes and P is positive definite.
    #[test]
    fn riccati_residual_vanishes() {
        let (v, l, q, r) = (0.5, 0.3, [1.0, 0.5], 2.0);
        let s = lqr(v, l, q, r).unwrap();
        let p = Matrix2::new(s.p[0][0], s.p[0][1], s.p[1][0], s.p[1][1]);
        let a = Matrix2::new(0.0, v, 0.0, 0.0);
        let b = Vector2::new(0.0, v / l);
        let res = a.transpose() * p + p * a - p * b * b.transpose() * p / r
            + Matrix2::new(q[0], 0.0, 0.0, q[1]);
        assert!(res.norm() < 1e-9, "{res}");
        assert!(p[(0, 0)] > 0.0 && p.determinant() > 0.0);
        assert!((s.k[0] - (b.transpose() * p)[0] / r).abs() < 1e-12);
    }
}
