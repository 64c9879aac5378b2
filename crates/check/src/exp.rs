//! The checker's own enclosures of exp, expm1, tanh and the logistic function, built from
//! binary64 round-to-nearest operations with stated error bounds and the checker's fast
//! intervals (`ival.rs`): no MPFR call on the usual path, no table, no code shared with the
//! prover (whose enclosures are table-based, docs/soundness.md §2). MPFR's correctly
//! rounded functions cost about 1 µs a call; these cost a few dozen operations, and the
//! audit evaluates one tanh per neuron per box.
//!
//! The argument (docs/soundness.md §10, "The checker's exp and tanh"):
//! - **Range reduction.** For a point y, k = round(y / ln 2) (any integer is valid; this
//!   one makes r small), and r = y − k·ln 2 is enclosed from inari's enclosure of ln 2 by
//!   interval operations, so the true r lies in the computed interval R. We require
//!   |R| ≤ 0.35 (it is ≈ 0.347 at most for this k) and otherwise fall back to MPFR.
//! - **Taylor with remainder.** For |r| ≤ ρ = 0.35, e^r = Σ_{j=0}^{13} r^j/j! + E with
//!   |E| ≤ e^ρ ρ^14/14! < 1.42 · 4.1e-7 / 8.7e10 < 1e-17 (Lagrange's form), a tenth of an
//!   ulp of e^r. The polynomial is increasing in r on [−ρ, ρ], so over R it lies between
//!   its values at R's ends; each is evaluated by Horner's rule in binary64 with the
//!   coefficients 1/j! rounded to nearest, whose error (Higham's bound γ₂ₙ Σ|ĉⱼ||r|^j for
//!   degree n ≤ 13, plus u Σ cⱼ|r|^j for the coefficients) is below 27.1u·e^ρ < 5e-15; that
//!   and E are added as intervals.
//! - **Scaling.** e^y = 2^k e^r; the factor 2^k is applied as two exact powers of two in the
//!   normal range, each multiplication outward-rounded, so underflow and overflow round
//!   outward. Beyond the binary64 range the enclosure is [0, 2^-1074] or [MAX, +∞].
//! - **expm1.** For |y| ≤ 0.35 the same series without its constant term, written
//!   y · (Σ_{j=1}^{13} y^(j−1)/j! + E/y) with |E/y| ≤ e^ρ ρ^13/14! < 3e-17 (and Horner's
//!   error on that sum, below 5e-15 as above since Σ_{j≥1} ρ^(j−1)/j! < e^ρ), which keeps
//!   its relative accuracy near 0; otherwise e^y − 1.
//! - **tanh** is odd and increasing: tanh([a, b]) = [inf T(a), sup T(b)] for point
//!   enclosures T. For x > 0, tanh x = −m/(2 + m) with m = expm1(−2x) ∈ (−1, 0]: with
//!   m in an interval M, the interval quotient −M/(2 + M) contains the true value. For
//!   x ≥ 20, tanh x ∈ [1 − 2e^-40, 1) ⊂ [1 − 2^-53, 1].
//! - **The logistic function** σ(z) = 1/(1 + e^{−z}) is increasing: σ([a, b]) =
//!   [inf S(a), sup S(b)] with S(x) = 1/(1 + E(−x)).
//!
//! `tests`: every enclosure contains MPFR's correctly rounded one ([RD, RU]) on dense and
//! random arguments, and is at most a few ulps wider.

use crate::ival::{ENTIRE, Iv};
use inari::Interval;
use std::sync::LazyLock;

/// The degree of the Taylor polynomials.
const DEGREE: usize = 13;
/// The largest |r| the series is used for.
const RHO: f64 = 0.35;
/// e^ρ ρ^14 / 14! < 1e-17 for ρ = 0.35 (checked in `tests::remainder_bounds`).
const REMAINDER: Iv = Iv {
    lo: -1e-17,
    hi: 1e-17,
};
/// e^ρ ρ^13 / 14! < 3e-17: expm1's remainder divided by |y| ≤ ρ.
const REMAINDER_EXPM1: Iv = Iv {
    lo: -3e-17,
    hi: 3e-17,
};
const ONE: Iv = Iv::pt(1.0);

/// 1/j! rounded to nearest, for j = 0..=DEGREE (j! is exact in binary64).
static RECIP_FACT: LazyLock<[f64; DEGREE + 1]> = LazyLock::new(|| {
    let mut c = [1.0; DEGREE + 1];
    let mut f = 1.0_f64;
    for (j, cj) in c.iter_mut().enumerate().skip(1) {
        f *= j as f64; // exact: j! < 2^53 for j ≤ 18
        *cj = 1.0 / f;
    }
    c
});

/// The error of `horner` for |r| ≤ ρ: γ₂₆ Σ ĉⱼ|r|^j + u Σ cⱼ|r|^j ≤ 27.1u · e^ρ < 4.3e-15
/// (Σ cⱼ ρ^j ≤ e^ρ < 1.42; degree ≤ 13, so at most 26 roundings; ĉⱼ within u·cⱼ of 1/j!),
/// plus at most 26·2^-1075 where a product underflows: below 5e-15.
const HORNER_ERR: Iv = Iv {
    lo: -5e-15,
    hi: 5e-15,
};

/// Σ_{j=from}^{DEGREE} r^(j − from) / j! at a point |r| ≤ ρ by Horner's rule in binary64
/// (each step one product and one sum rounded to nearest), enclosed with `HORNER_ERR`.
fn horner(r: f64, from: usize) -> Iv {
    let c = &*RECIP_FACT;
    let mut p = c[DEGREE];
    for cj in c[from..DEGREE].iter().rev() {
        p = p * r + cj;
    }
    Iv::pt(p) + HORNER_ERR
}

/// The same over an interval R ⊆ [−ρ, ρ]: the polynomial is increasing there (its
/// derivative is at least 1/2 − ρ/3 − ρ²/8 − … > 0), so its values at R's ends bound it.
fn series(r: Iv, from: usize) -> Iv {
    if r.lo == r.hi {
        return horner(r.lo, from);
    }
    Iv {
        lo: horner(r.lo, from).lo,
        hi: horner(r.hi, from).hi,
    }
}

/// 2^k as a binary64 number, for |k| ≤ 1022.
fn pow2(k: i32) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// An enclosure of e^y for a point y.
pub(crate) fn exp_point(y: f64) -> Iv {
    if y.is_nan() {
        return ENTIRE;
    }
    if y > 709.8 {
        return Iv {
            lo: f64::MAX,
            hi: f64::INFINITY,
        };
    }
    if y < -745.2 {
        return Iv {
            lo: 0.0,
            hi: f64::from_bits(1),
        };
    }
    let k = (y / std::f64::consts::LN_2).round();
    let r = Iv::pt(y) - Iv::of(Interval::LN_2).scale(k);
    if !(r.lo >= -RHO && r.hi <= RHO) {
        return Iv::of(Interval::try_from((y, y)).map_or(Interval::ENTIRE, |x| x.exp()));
    }
    let k = k as i32; // |k| ≤ 1076
    let (k1, k2) = (k / 2, k - k / 2);
    (series(r, 0) + REMAINDER).scale(pow2(k1)).scale(pow2(k2))
}

/// An enclosure of e^y − 1 for a point y.
fn expm1_point(y: f64) -> Iv {
    if y.abs() <= RHO {
        // y · (Σ_{j=1}^{13} y^(j−1)/j! + E/y), |E/y| ≤ e^ρ |y|^13/14! < 3e-17.
        (series(Iv::pt(y), 1) + REMAINDER_EXPM1).scale(y)
    } else {
        exp_point(y) - ONE
    }
}

/// An enclosure of tanh x for a point x.
fn tanh_point(x: f64) -> Iv {
    if x == 0.0 {
        return Iv::pt(0.0);
    }
    if x.is_nan() {
        return Iv { lo: -1.0, hi: 1.0 };
    }
    let t = if x.abs() >= 20.0 {
        Iv {
            lo: 1.0_f64.next_down(),
            hi: 1.0,
        }
    } else {
        let m = expm1_point(-2.0 * x.abs()); // −2|x| is exact
        (-m / (Iv::pt(2.0) + m)).meet(Iv { lo: 0.0, hi: 1.0 })
    };
    if x < 0.0 { -t } else { t }
}

/// f over [a, b] for an increasing f from enclosures at points, with f's limits at ±∞.
fn increasing(z: Iv, at: impl Fn(f64) -> Iv, limits: (f64, f64)) -> Iv {
    let (a, b) = (z.lo, z.hi);
    let lo = if a == f64::NEG_INFINITY {
        limits.0
    } else {
        at(a).lo
    };
    let hi = if b == f64::INFINITY {
        limits.1
    } else if a == b {
        at(a).hi
    } else {
        at(b).hi
    };
    Iv { lo, hi }
}

/// tanh over an interval.
pub(crate) fn tanh(z: Iv) -> Iv {
    increasing(z, tanh_point, (-1.0, 1.0))
}

/// e^z over an interval.
pub(crate) fn exp(z: Iv) -> Iv {
    increasing(z, exp_point, (0.0, f64::INFINITY))
}

/// The logistic function 1/(1 + e^{−z}) over an interval.
pub(crate) fn logistic(z: Iv) -> Iv {
    let at = |x: f64| (ONE + exp_point(-x)).recip().meet(Iv { lo: 0.0, hi: 1.0 });
    increasing(z, at, (0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{ONE as I1, pt, span};
    use crate::ival::lcg;

    fn args() -> Vec<f64> {
        let mut v = vec![
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            5e-324,
            1e-17,
            1e-8,
            0.175,
            0.17500000000000002,
            0.35,
            0.3466,
            0.5,
            1.0,
            19.999,
            20.0,
            20.001,
            100.0,
            700.0,
            709.7,
            -709.7,
            -744.0,
            -745.1,
            -746.0,
            1e308,
        ];
        let mut s = 0x1234_5678_9abc_def0_u64;
        for _ in 0..20_000 {
            let u = (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
            let e = ((s >> 3) % 12) as i32 - 8;
            v.push((2.0 * u - 1.0) * 10f64.powi(e));
        }
        let n = v.len();
        for i in 0..n {
            v.push(-v[i]);
        }
        v
    }

    /// Contains MPFR's [RD, RU] and is at most `ulps` wider at each end (or `abs`).
    fn tight(name: &str, x: f64, ours: Iv, mpfr: Interval, ulps: f64, abs: f64) {
        let ours = ours.to_inari();
        assert!(
            ours.inf() <= mpfr.inf() && mpfr.sup() <= ours.sup(),
            "{name}({x:e}): ours [{:e}, {:e}] misses MPFR [{:e}, {:e}]",
            ours.inf(),
            ours.sup(),
            mpfr.inf(),
            mpfr.sup()
        );
        let slack = (ulps * f64::EPSILON * mpfr.mag()).max(abs);
        assert!(
            (mpfr.inf() == ours.inf() || mpfr.inf() - ours.inf() <= slack)
                && (ours.sup() == mpfr.sup() || ours.sup() - mpfr.sup() <= slack),
            "{name}({x:e}): ours [{:e}, {:e}] too wide against [{:e}, {:e}]",
            ours.inf(),
            ours.sup(),
            mpfr.inf(),
            mpfr.sup()
        );
    }

    /// The tolerance in ulps: ln 2's enclosure is one ulp wide, so r's width grows with
    /// k ≈ x / ln 2; each interval operation adds an ulp.
    fn ulps(x: f64) -> f64 {
        64.0 + 2.0 * (x / std::f64::consts::LN_2).abs()
    }

    const TINY: f64 = 4.0 * 5e-324;

    #[test]
    fn remainder_bounds() {
        // e^ρ ρ^13 / 14! and e^ρ ρ^14 / 14!, outward-rounded with MPFR's exp.
        let rho = pt(RHO);
        let mut p = I1;
        for _ in 0..DEGREE {
            p *= rho;
        }
        let fact = (1..=DEGREE + 1).fold(1.0_f64, |f, j| f * j as f64);
        let e_expm1 = rho.exp() * p / pt(fact);
        assert!(e_expm1.sup() < REMAINDER_EXPM1.hi, "{}", e_expm1.sup());
        let e_exp = e_expm1 * rho;
        assert!(e_exp.sup() < REMAINDER.hi, "{}", e_exp.sup());
        assert_eq!(-REMAINDER.lo, REMAINDER.hi);
        assert_eq!(-REMAINDER_EXPM1.lo, REMAINDER_EXPM1.hi);
    }

    #[test]
    fn exp_contains_mpfr() {
        for x in args() {
            if x.abs() > 800.0 {
                continue;
            }
            tight("exp", x, exp_point(x), pt(x).exp(), ulps(x), TINY);
        }
        assert_eq!(exp_point(800.0).hi, f64::INFINITY);
        assert_eq!(exp_point(-800.0).lo, 0.0);
    }

    #[test]
    fn tanh_contains_mpfr() {
        for x in args() {
            // Near 0 the enclosure keeps its relative accuracy (expm1's series).
            tight("tanh", x, tanh(Iv::pt(x)), pt(x).tanh(), 64.0, TINY);
        }
    }

    #[test]
    fn logistic_contains_mpfr() {
        for x in args() {
            if x.abs() > 700.0 {
                continue;
            }
            let m = (I1 + (-pt(x)).exp()).recip();
            tight("logistic", x, logistic(Iv::pt(x)), m, ulps(x), TINY);
        }
    }

    #[test]
    fn intervals_contain_mpfrs() {
        let v = args();
        for w in v.windows(2) {
            let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
            let (z, zi) = (Iv { lo: a, hi: b }, span(a, b));
            assert!(zi.tanh().subset(tanh(z).to_inari()), "tanh [{a}, {b}]");
            let m = (I1 + (-zi).exp()).recip();
            assert!(m.subset(logistic(z).to_inari()), "logistic [{a}, {b}]");
            if b < 700.0 {
                assert!(zi.exp().subset(exp(z).to_inari()), "exp [{a}, {b}]");
            }
        }
        assert_eq!(tanh(ENTIRE), Iv { lo: -1.0, hi: 1.0 });
        assert_eq!(
            exp(Iv {
                lo: f64::NEG_INFINITY,
                hi: 0.0
            })
            .lo,
            0.0
        );
        assert_eq!(logistic(ENTIRE), Iv { lo: 0.0, hi: 1.0 });
    }
}
