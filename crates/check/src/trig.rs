//! The checker's own sin, cos and tan over intervals inside [−1.5, 1.5] (heading errors and
//! steering angles), from the checker's fast intervals (`ival.rs`) only; outside that range
//! inari's MPFR functions. Used on every leaf, where MPFR's ≈ 1 µs a call was a fifth of
//! the audit of a small network.
//!
//! The argument (docs/soundness.md §10):
//! - **Series.** For |x| ≤ 1.5, sin x = Σ_{k=0}^{10} (−1)^k x^{2k+1}/(2k+1)! + R_s and
//!   cos x = Σ_{k=0}^{11} (−1)^k x^{2k}/(2k)! + R_c with |R_s| ≤ |x|^23/23! ≤
//!   |x|·1.5^22/23! < |x|·3e-19 (kept relative, so sin keeps its accuracy near 0) and
//!   |R_c| ≤ |x|^24/24! < 1.5^24/24! < 3e-20 (Lagrange; every derivative is bounded by 1).
//!   The polynomials are evaluated by Horner's rule in x² over point arguments, each
//!   coefficient 1/n! enclosed by an outward-rounded division of exact integers
//!   (n! ≤ 24!: the product is formed in intervals, so its rounding is enclosed too).
//! - **Monotonicity.** On [−1.5, 1.5] ⊂ (−π/2, π/2), sin and tan increase, so
//!   f([a, b]) ⊆ [lo f(a), hi f(b)]; cos increases on [−1.5, 0] and decreases on [0, 1.5],
//!   so cos([a, b]) ⊆ [min(lo cos a, lo cos b), hi cos c] with c the point of [a, b]
//!   nearest 0 (and hi 1 when c = 0, since cos ≤ 1). tan x = sin x / cos x, with
//!   cos x ≥ cos 1.5 > 0.07. Each end's polynomial is evaluated once (a point interval's
//!   once in all).

use crate::ival::Iv;
use inari::Interval;
use std::sync::LazyLock;

/// The largest |x| the series are used for.
const RANGE: f64 = 1.5;
/// 1.5^22/23! < 3e-19: sin's remainder divided by |x| (`tests::remainder_bounds`).
const R_SIN: Iv = Iv {
    lo: -3e-19,
    hi: 3e-19,
};
/// 1.5^24/24! < 3e-20.
const R_COS: Iv = Iv {
    lo: -3e-20,
    hi: 3e-20,
};

/// Enclosures of (−1)^k/(2k+1)! (sin, k = 0..=10) and (−1)^k/(2k)! (cos, k = 0..=11).
static COEF: LazyLock<([Iv; 11], [Iv; 12])> = LazyLock::new(|| {
    let mut f = [Iv::pt(1.0); 25];
    for n in 1..25 {
        f[n] = f[n - 1] * Iv::pt(n as f64);
    }
    let sign = |k: usize| if k % 2 == 0 { 1.0 } else { -1.0 };
    let s = std::array::from_fn(|k| f[2 * k + 1].recip().scale(sign(k)));
    let c = std::array::from_fn(|k| f[2 * k].recip().scale(sign(k)));
    (s, c)
});

fn horner(c: &[Iv], u: Iv) -> Iv {
    let mut p = c[c.len() - 1];
    for ck in c[..c.len() - 1].iter().rev() {
        p = p * u + *ck;
    }
    p
}

/// sin x for |x| ≤ RANGE.
fn sin_point(x: f64) -> Iv {
    let u = Iv::pt(x).sqr();
    ((horner(&COEF.0, u) + R_SIN) * Iv::pt(x)).meet(Iv { lo: -1.0, hi: 1.0 })
}

/// cos x for |x| ≤ RANGE.
fn cos_point(x: f64) -> Iv {
    let u = Iv::pt(x).sqr();
    (horner(&COEF.1, u) + R_COS).meet(Iv { lo: -1.0, hi: 1.0 })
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

    #[test]
    fn remainder_bounds() {
        let f = |n: u32| (1..=n).fold(1.0_f64, |f, j| f * j as f64);
        let mut p = pt(1.0);
        for n in 1..=24 {
            p *= pt(RANGE);
            if n == 22 {
                assert!((p / pt(f(23))).sup() < R_SIN.hi);
            }
        }
        assert!((p / pt(f(24))).sup() < R_COS.hi);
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
