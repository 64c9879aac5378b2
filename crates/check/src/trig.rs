//! The checker's own sin, cos and tan over intervals inside [−1.5, 1.5] (heading errors and
//! steering angles), from binary64 sums with stated error bounds and the checker's fast
//! intervals (`ival.rs`); outside that range inari's MPFR functions. Used on every leaf,
//! where MPFR's ≈ 1 µs a call was a fifth of the audit of a small network.
//!
//! The argument (docs/soundness.md §10):
//! - **Series.** For |x| ≤ 1.5, sin x = Σ_{k=0}^{10} (−1)^k x^{2k+1}/(2k+1)! + R_s and
//!   cos x = Σ_{k=0}^{11} (−1)^k x^{2k}/(2k)! + R_c with |R_s| ≤ |x|^23/23! ≤
//!   |x|·1.5^22/23! < |x|·3e-19 (kept relative, so sin keeps its accuracy near 0) and
//!   |R_c| ≤ |x|^24/24! ≤ 1.5^24/24! < 3e-20 (Lagrange; every derivative is bounded by 1).
//! - **Horner in binary64.** With w = x² rounded to nearest (ŵ), the polynomials
//!   S(w) = Σ_{k≤10} (−1)^k w^k/(2k+1)! (sin x = x·S(x²) + R_s) and
//!   C(w) = Σ_{k≤11} (−1)^k w^k/(2k)! are summed by Horner's rule in binary64 from
//!   coefficients rounded to nearest. The sum's distance to S(x²) (or C(x²)) is at most
//!   Higham's Σ γ₂ₖ₊₁|ĉₖ|Wᵏ (each coefficient meets 2k + 1 roundings; the leading one 2n),
//!   plus Σ |ĉₖ − cₖ|Wᵏ for the rounded coefficients, plus the largest slope Σ k|cₖ|Wᵏ⁻¹
//!   times |ŵ − x²| ≤ u·x² + 2^-1075, with W = 2.25(1 + 2u) ≥ ŵ and u = 2^-53; underflow
//!   in a product adds at most 2^-1075 times Wⁿ per step, below 1e-300 in all. With the
//!   remainders that is below 4e-16 for S and 1e-15 for C (`tests::error_bounds` computes
//!   each term in intervals), added as intervals; sin x ∈ x · (Ŝ ± 4e-16).
//! - **Monotonicity.** On [−1.5, 1.5] ⊂ (−π/2, π/2), sin and tan increase, so
//!   f([a, b]) ⊆ [lo f(a), hi f(b)]; cos increases on [−1.5, 0] and decreases on [0, 1.5],
//!   so cos([a, b]) ⊆ [min(lo cos a, lo cos b), hi cos c] with c the point of [a, b]
//!   nearest 0 (and hi 1 when c = 0, since cos ≤ 1). tan x = sin x / cos x, with
//!   cos x ≥ cos 1.5 > 0.07. Each end's polynomial is evaluated once (a point interval's
//!   once in all).

use crate::ival::{Iv, horner};
use inari::Interval;
use std::sync::LazyLock;

/// The largest |x| the series are used for.
const RANGE: f64 = 1.5;
/// The series' degrees in w = x²: sin x = x·Σ_{k≤10} sₖwᵏ, cos x = Σ_{k≤11} cₖwᵏ.
const SIN_DEGREE: usize = 10;
const COS_DEGREE: usize = 11;
/// The bound on |ŝ − sin x / x| for |x| ≤ 1.5, ŝ the binary64 Horner sum of `sin_point`
/// (`tests::error_bounds` computes the terms below in intervals and checks the total):
/// Horner's rounding Σ γ₂ₖ₊₁|ŝₖ|Wᵏ (γ₂ₙ for the leading term) ≈ 2.6e-16, the rounded
/// coefficients Σ |ŝₖ − sₖ|Wᵏ ≈ 2.1e-17, the rounded square (|ŵ − x²| ≤ u·x² + 2^-1075
/// times Σ k|sₖ|Wᵏ⁻¹, the polynomial's largest slope) ≈ 5.2e-17, and the remainder
/// 1.5^22/23! < 3e-19, where W = 2.25(1 + 2u) ≥ ŵ: ≈ 3.35e-16 in all (the test's wider
/// enclosure of the coefficient term gives 3.85e-16).
const SIN_ERR: Iv = Iv::within(4e-16);
/// The same for |ĉ − cos x|: ≈ 6.2e-16 + 1.2e-17 + 1.8e-16 + 3e-20 ≈ 8.05e-16 (the test:
/// 8.31e-16).
const COS_ERR: Iv = Iv::within(1e-15);

/// The coefficients (−1)^k/(2k+1)! (sin, k ≤ 10) and (−1)^k/(2k)! (cos, k ≤ 11), each the
/// round-to-nearest quotient 1/n! of the exact n! (n ≤ 22: n!'s odd part is below 2^53, so
/// the running product is exact; `tests::error_bounds` checks it against interval factorials).
static COEF: LazyLock<([f64; SIN_DEGREE + 1], [f64; COS_DEGREE + 1])> = LazyLock::new(|| {
    let mut f = [1.0_f64; 2 * COS_DEGREE + 1];
    for n in 1..f.len() {
        f[n] = f[n - 1] * n as f64;
    }
    let sign = |k: usize| if k % 2 == 0 { 1.0 } else { -1.0 };
    let s = std::array::from_fn(|k| sign(k) / f[2 * k + 1]);
    let c = std::array::from_fn(|k| sign(k) / f[2 * k]);
    (s, c)
});

/// sin x for |x| ≤ RANGE: x · [ŝ ± SIN_ERR], widened outward.
fn sin_point(x: f64) -> Iv {
    let s = horner(&COEF.0, x * x);
    ((Iv::pt(s) + SIN_ERR) * Iv::pt(x)).meet(Iv::within(1.0))
}

/// cos x for |x| ≤ RANGE: [ĉ ± COS_ERR], widened outward.
fn cos_point(x: f64) -> Iv {
    let c = horner(&COEF.1, x * x);
    (Iv::pt(c) + COS_ERR).meet(Iv::within(1.0))
}

fn inside(z: Interval) -> bool {
    !z.is_empty() && z.inf() >= -RANGE && z.sup() <= RANGE
}

/// sin over an interval.
pub(crate) fn sin(z: Interval) -> Interval {
    if !inside(z) {
        return z.sin();
    }
    let (a, b) = (z.inf(), z.sup());
    let sa = sin_point(a);
    Iv {
        lo: sa.lo,
        hi: if b == a { sa.hi } else { sin_point(b).hi },
    }
    .to_inari()
}

/// cos over an interval.
pub(crate) fn cos(z: Interval) -> Interval {
    if !inside(z) {
        return z.cos();
    }
    let (a, b) = (z.inf(), z.sup());
    let ca = cos_point(a);
    let cb = if b == a { ca } else { cos_point(b) };
    // The maximum is at the point nearest 0: a, b, or 0 itself, where cos is 1.
    let hi = if a > 0.0 {
        ca.hi
    } else if b < 0.0 {
        cb.hi
    } else {
        1.0
    };
    Iv {
        lo: ca.lo.min(cb.lo),
        hi,
    }
    .to_inari()
}

/// tan over an interval.
pub(crate) fn tan(z: Interval) -> Interval {
    if !inside(z) {
        return z.tan();
    }
    let at = |x: f64| sin_point(x) / cos_point(x);
    Iv {
        lo: at(z.inf()).lo,
        hi: at(z.sup()).hi,
    }
    .to_inari()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ival::lcg;

    fn pt(x: f64) -> Interval {
        Interval::try_from((x, x)).unwrap()
    }

    fn args() -> Vec<f64> {
        let mut v = vec![
            0.0, 1e-300, 5e-324, 1e-9, 0.5, 1.0, 1.4999, 1.5, 1.5000001, 2.0, 10.0,
        ];
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..20_000 {
            let u = (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
            v.push(1.6 * u * 10f64.powi(-(((s >> 3) % 6) as i32)));
        }
        let n = v.len();
        for i in 0..n {
            v.push(-v[i]);
        }
        v
    }

    /// Contains MPFR's enclosure and is at most 16 ulps (of 1) wider at each end.
    fn tight(name: &str, x: [f64; 2], ours: Interval, mpfr: Interval) {
        assert!(
            mpfr.subset(ours),
            "{name}({x:?}): {ours:?} misses MPFR {mpfr:?}"
        );
        let slack = 16.0 * f64::EPSILON * mpfr.mag().max(1.0);
        assert!(
            mpfr.inf() - ours.inf() <= slack && ours.sup() - mpfr.sup() <= slack,
            "{name}({x:?}): {ours:?} too wide against {mpfr:?}"
        );
    }

    /// The terms of `SIN_ERR` or `COS_ERR` (their docs give them) in inari's intervals, for
    /// the rounded coefficients `c`, the exact ones `exact(k)` and the series' remainder.
    fn error_bound(c: &[f64], exact: impl Fn(usize) -> Interval, remainder: Interval) -> f64 {
        let u = pt(f64::EPSILON / 2.0);
        let w = pt(RANGE * RANGE) * (pt(1.0) + pt(2.0) * u);
        let gamma = |m: usize| pt(m as f64) * u / (pt(1.0) - pt(m as f64) * u);
        let n = c.len() - 1;
        let (mut rounding, mut coef, mut slope) = (pt(0.0), pt(0.0), pt(0.0));
        let mut wk = pt(1.0); // W^k
        for (k, &ck) in c.iter().enumerate() {
            if k >= 1 {
                slope += pt(k as f64) * exact(k).abs() * wk; // k|c_k| W^(k−1)
                wk *= w;
            }
            let m = if k == n { 2 * n } else { 2 * k + 1 };
            rounding += gamma(m) * pt(ck.abs()) * wk;
            coef += (pt(ck) - exact(k)).abs() * wk;
        }
        let square = u * w + pt(f64::from_bits(1)); // |ŵ − x²| ≤ u·x² + 2^-1075
        let underflow = pt(1e-300);
        (rounding + coef + slope * square + remainder + underflow).sup()
    }

    #[test]
    fn error_bounds() {
        let mut f = vec![pt(1.0)];
        for n in 1..=24 {
            f.push(f[n - 1] * pt(n as f64));
        }
        let sign = |k: usize| pt(if k % 2 == 0 { 1.0 } else { -1.0 });
        // Lagrange: |x|^23/23! ≤ |x|·1.5^22/23! and 1.5^24/24!, every derivative ≤ 1.
        let r_sin = pt(RANGE).pow(pt(22.0)) / f[23];
        let r_cos = pt(RANGE).pow(pt(24.0)) / f[24];
        let sin = error_bound(&COEF.0, |k| sign(k) / f[2 * k + 1], r_sin);
        let cos = error_bound(&COEF.1, |k| sign(k) / f[2 * k], r_cos);
        assert!(sin < SIN_ERR.hi && -SIN_ERR.lo == SIN_ERR.hi, "{sin}");
        assert!(cos < COS_ERR.hi && -COS_ERR.lo == COS_ERR.hi, "{cos}");
        // The stated magnitudes (the bounds are not loose by orders).
        assert!(sin > 3e-16 && cos > 8e-16, "{sin} {cos}");
    }

    #[test]
    fn points_contain_mpfr() {
        for x in args() {
            tight("sin", [x; 2], sin(pt(x)), pt(x).sin());
            tight("cos", [x; 2], cos(pt(x)), pt(x).cos());
            if x.abs() < 1.5 {
                // tan near 1.5 is 14: its slack scales with |tan|² (sec²).
                let m = pt(x).tan();
                let ours = tan(pt(x));
                assert!(m.subset(ours), "tan({x}): {ours:?} misses {m:?}");
                assert!(ours.wid() <= 64.0 * f64::EPSILON * (1.0 + m.mag().powi(2)));
            }
        }
    }

    #[test]
    fn intervals_contain_mpfr() {
        let v = args();
        for w in v.windows(2) {
            let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
            let z = Interval::try_from((a, b)).unwrap();
            assert!(z.sin().subset(sin(z)), "sin [{a}, {b}]");
            assert!(z.cos().subset(cos(z)), "cos [{a}, {b}]");
            assert!(z.tan().subset(tan(z)), "tan [{a}, {b}]");
        }
        // Across 0 the maximum of cos is 1.
        let z = Interval::try_from((-0.3, 0.2)).unwrap();
        assert_eq!(cos(z).sup(), 1.0);
    }
}
