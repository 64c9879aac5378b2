//! The checker's own enclosures of exp, expm1, tanh and the logistic function, built from
//! binary64 round-to-nearest operations with stated error bounds and the checker's fast
//! intervals (`ival.rs`): no MPFR call on the usual path, no table, no code shared with the
//! prover (whose enclosures are table-based, docs/soundness.md §2). MPFR's correctly
//! rounded functions cost about 1 µs a call; these cost a few dozen operations. The
//! network evaluation's tanh is `tanh.rs`'s addition formula, whose grid this tanh fills.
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
const REMAINDER: Iv = Iv::within(1e-17);
/// e^ρ ρ^13 / 14! < 3e-17: expm1's remainder divided by |y| ≤ ρ.
const REMAINDER_EXPM1: Iv = Iv::within(3e-17);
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
const HORNER_ERR: Iv = Iv::within(5e-15);

/// Σ_{j=from}^{DEGREE} r^(j − from) / j! at a point |r| ≤ ρ by Horner's rule in binary64
/// (each step one product and one sum rounded to nearest), not yet enclosed: an end adds
/// or subtracts `HORNER_ERR`. `full` is from = 0; otherwise from = 1, whose steps the full
/// sum repeats before its last one (c₀).
fn horner(r: f64, full: bool) -> f64 {
    crate::ival::horner(&RECIP_FACT[usize::from(!full)..], r)
}

/// 2^k as a binary64 number, for |k| ≤ 1022.
fn pow2(k: i32) -> f64 {
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// The lower or the upper end of an enclosure.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum End {
    Lo,
    Hi,
}

impl End {
    /// The other end: what a negation or a decreasing map turns this one into.
    fn flip(self) -> End {
        match self {
            End::Lo => End::Hi,
            End::Hi => End::Lo,
        }
    }

    /// A sum (difference) of two numbers rounded to nearest, stepped once outward at this
    /// end: the end of an interval sum whose operands' ends these are (`ival.rs`).
    fn out(self, v: f64) -> f64 {
        match self {
            End::Lo => crate::ival::down(v),
            End::Hi => crate::ival::up(v),
        }
    }

    /// The product w·v (the set product, 0·∞ = 0) stepped outward: the end of an interval
    /// scaled by w whose end (the same one for w ≥ 0, the other for w < 0) v is.
    fn scale(self, w: f64, v: f64) -> f64 {
        self.out(if w == 0.0 || v == 0.0 { 0.0 } else { w * v })
    }

    /// +a at the upper end, −a at the lower: the end of [v − a, v + a] for a ≥ 0.
    fn widen(self, v: f64, a: f64) -> f64 {
        self.out(match self {
            End::Lo => v - a,
            End::Hi => v + a,
        })
    }
}

/// e^y or e^y − 1 at a point y up to its Horner sum: what is left once it is known. Each
/// end of the enclosure is computed on its own (`end`): an interval operation's end
/// depends only on its operands' ends, so this is, end by end and bit for bit, the
/// interval chain `sum ± HORNER_ERR ± E, scaled` (tested against that chain).
#[derive(Clone, Copy)]
enum Pending {
    /// The enclosure, no sum needed: beyond the range, or MPFR's where the reduction is
    /// too coarse.
    Done(Iv),
    /// e^y − 1 = y · (Σ_{j=1}^{13} y^(j−1)/j! + E/y) for |y| ≤ ρ: one sum, at y, from 1.
    Small(f64),
    /// e^y = 2^k (Σ_{j=0}^{13} r^j/j! + E) for r in the reduced interval R: the sum at R's
    /// lower end for the lower end, at its upper end for the upper end. The polynomial is
    /// increasing on [−ρ, ρ] (its derivative is at least 1/2 − ρ/3 − ρ²/8 − … > 0), so its
    /// values at R's ends bound it.
    Reduced { k: i32, r: Iv },
}

impl Pending {
    /// e^y.
    fn exp(y: f64) -> Pending {
        if y.is_nan() {
            return Pending::Done(ENTIRE);
        }
        if y > 709.8 {
            return Pending::Done(Iv {
                lo: f64::MAX,
                hi: f64::INFINITY,
            });
        }
        if y < -745.2 {
            return Pending::Done(Iv {
                lo: 0.0,
                hi: f64::from_bits(1),
            });
        }
        let k = (y / std::f64::consts::LN_2).round();
        let r = Iv::pt(y) - Iv::of(Interval::LN_2).scale(k);
        if !(r.lo >= -RHO && r.hi <= RHO) {
            let mpfr = Interval::try_from((y, y)).map_or(Interval::ENTIRE, |x| x.exp());
            return Pending::Done(Iv::of(mpfr));
        }
        Pending::Reduced { k: k as i32, r } // |k| ≤ 1076
    }

    /// e^y − 1: the series without its constant term near 0, else e^y − 1.
    fn expm1(y: f64) -> Pending {
        if y.abs() <= RHO {
            Pending::Small(y)
        } else {
            Pending::exp(y)
        }
    }

    /// The Horner sum the end `e` needs, (argument, full); none for `Done`.
    fn sum(self, e: End) -> Option<(f64, bool)> {
        match self {
            Pending::Done(_) => None,
            Pending::Small(y) => Some((y, false)),
            Pending::Reduced { r, .. } => Some((if e == End::Hi { r.hi } else { r.lo }, true)),
        }
    }

    /// The end `e` of the enclosure of e^y (of e^y − 1 when `m1`; `Small` is always
    /// e^y − 1), `p` being the Horner sum that `sum(e)` names (ignored for `Done`).
    fn end(self, m1: bool, e: End, p: f64) -> f64 {
        let v = match self {
            Pending::Done(v) => {
                if e == End::Lo {
                    v.lo
                } else {
                    v.hi
                }
            }
            Pending::Small(y) => {
                // (p ± HORNER_ERR ± E/y) · y: a negative y takes the sum's other end.
                let se = if y < 0.0 { e.flip() } else { e };
                let s = se.widen(se.widen(p, HORNER_ERR.hi), REMAINDER_EXPM1.hi);
                return e.scale(y, s);
            }
            Pending::Reduced { k, .. } => {
                let s = e.widen(e.widen(p, HORNER_ERR.hi), REMAINDER.hi);
                let (k1, k2) = (k / 2, k - k / 2);
                e.scale(pow2(k2), e.scale(pow2(k1), s))
            }
        };
        if m1 { e.out(v - 1.0) } else { v }
    }

    /// Both ends, each Horner sum computed as it is needed.
    fn finish(self, m1: bool) -> Iv {
        let at = |e: End| {
            let p = self.sum(e).map_or(0.0, |(r, f)| horner(r, f));
            self.end(m1, e, p)
        };
        Iv {
            lo: at(End::Lo),
            hi: at(End::Hi),
        }
    }
}

/// An enclosure of e^y for a point y.
pub(crate) fn exp_point(y: f64) -> Iv {
    Pending::exp(y).finish(false)
}

/// tanh at a point x > 0, before its series: the enclosure where none is needed, else
/// the pending m = expm1(−2x) that `tanh_end` finishes.
fn tanh_pending(x: f64) -> Result<Pending, Iv> {
    if x == 0.0 {
        return Err(Iv::pt(0.0));
    }
    if x.is_nan() {
        return Err(Iv::within(1.0));
    }
    if x >= 20.0 {
        return Err(Iv {
            lo: 1.0_f64.next_down(),
            hi: 1.0,
        });
    }
    Ok(Pending::expm1(-2.0 * x)) // −2x is exact
}

/// The end `e` of the enclosure of tanh x for x > 0 (or 0, or NaN): tanh x = −m/(2 + m)
/// with m = expm1(−2x) ∈ (−1, 0], met with [0, 1]. The quotient decreases in m, so its
/// lower end takes m's upper end and its upper end m's lower end; `p` is the Horner sum
/// of that end of m.
///
/// With M = [m₋, m₊] and D = 2 + M (≥ 1 − 2⁻⁵¹ > 0): the upper end is (−m₋)/D₋ stepped up
/// (−m₋ > 0 is the quotient's greatest numerator over its least denominator), and at most
/// one. The lower end is (−m₊)/D₊ stepped down when −m₊ > 0; should m's enclosure reach 0
/// (−m₊ ≤ 0; not seen even at x = 2⁻¹⁰⁷⁴) the least quotient is ≤ 0, which the meet makes 0.
fn tanh_end(pending: Result<Pending, Iv>, e: End, p: f64) -> f64 {
    let m = match pending {
        Err(t) => return if e == End::Lo { t.lo } else { t.hi },
        Ok(m) => m.end(true, e.flip(), p),
    };
    match e {
        End::Hi => {
            let d = End::Lo.out(2.0 + m);
            End::Hi.out(-m / d).min(1.0)
        }
        End::Lo if -m > 0.0 => {
            let d = End::Hi.out(2.0 + m);
            End::Lo.out(-m / d).max(0.0)
        }
        End::Lo => 0.0,
    }
}

/// One end of the enclosure of tanh x for any x: odd, so a negative x takes the other end
/// of tanh |x|, negated. The end of tanh |x| needs the Horner sum of m's other end.
fn tanh_at(x: f64, e: End) -> f64 {
    let neg = x < 0.0;
    let (pending, pe) = if neg {
        (tanh_pending(-x), e.flip())
    } else {
        (tanh_pending(x), e)
    };
    let sum = pending.ok().and_then(|m| m.sum(pe.flip()));
    let v = tanh_end(pending, pe, sum.map_or(0.0, |(r, f)| horner(r, f)));
    if neg { -v } else { v }
}

/// tanh over an interval: tanh is increasing, so [T(a)₋, T(b)₊] for point enclosures T,
/// each end computed alone, and the limits ±1 at infinite ends (for [−0, +0] both ends
/// give 0).
pub(crate) fn tanh(z: Iv) -> Iv {
    Iv {
        lo: if z.lo == f64::NEG_INFINITY {
            -1.0
        } else {
            tanh_at(z.lo, End::Lo)
        },
        hi: if z.hi == f64::INFINITY {
            1.0
        } else {
            tanh_at(z.hi, End::Hi)
        },
    }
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

/// e^z over an interval.
pub(crate) fn exp(z: Iv) -> Iv {
    increasing(z, exp_point, (0.0, f64::INFINITY))
}

/// The logistic function 1/(1 + e^{−z}) over an interval.
pub(crate) fn logistic(z: Iv) -> Iv {
    let at = |x: f64| (ONE + exp_point(-x)).recip().meet(Iv { lo: 0.0, hi: 1.0 });
    increasing(z, at, (0.0, 1.0))
}

/// The enclosures as first written, one interval operation after another (with the same
/// `increasing` and `pow2`): the reference the end-by-end evaluation is tested against,
/// bit for bit.
#[cfg(test)]
mod reference {
    use super::{
        DEGREE, HORNER_ERR, ONE, RECIP_FACT, REMAINDER, REMAINDER_EXPM1, RHO, increasing, pow2,
    };
    use crate::ival::{ENTIRE, Iv};
    use inari::Interval;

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
            return Iv::within(1.0);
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

    /// Intervals for the bit-for-bit tests: every pair of the special ends, and random
    /// ones at every scale, of widths 0, a few ulps, 0.01 and up to 2.
    fn intervals() -> Vec<Iv> {
        let special = [
            0.0,
            -0.0,
            5e-324,
            1e-300,
            1e-17,
            0.175,
            0.17500000000000002,
            0.35,
            0.3466,
            19.999,
            20.0,
            25.0,
            709.7,
            745.1,
            1e308,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut v = vec![];
        for &a in &special {
            for &b in &special {
                for (a, b) in [(a, b), (-a, b), (a, -b), (-a, -b)] {
                    v.push(Iv { lo: a, hi: b });
                }
            }
        }
        let mut s = 77_u64;
        for _ in 0..100_000 {
            let u = (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
            let a = (2.0 * u - 1.0) * 10f64.powi(((s >> 3) % 10) as i32 - 7) * 3.0;
            let w = match (s >> 20) % 4 {
                0 => 0.0,
                1 => a.abs() * 1e-15,
                2 => 0.01,
                _ => u * 2.0,
            };
            v.push(Iv { lo: a, hi: a + w });
        }
        v
    }

    /// tanh, exp and the logistic function end by end give the interval chain's enclosures
    /// bit for bit.
    #[test]
    fn ends_are_the_interval_chain_bit_for_bit() {
        let bits = |i: Iv| (i.lo.to_bits(), i.hi.to_bits());
        for z in intervals() {
            let want = reference::tanh(z);
            assert_eq!(
                bits(tanh(z)),
                bits(want),
                "tanh {z:?}: {:?} vs {want:?}",
                tanh(z)
            );
            if z.lo.abs() < 800.0 || z.lo.is_nan() {
                assert_eq!(
                    bits(exp_point(z.lo)),
                    bits(reference::exp_point(z.lo)),
                    "{z:?}"
                );
            }
            assert_eq!(bits(exp(z)), bits(reference::exp(z)), "exp {z:?}");
            assert_eq!(bits(logistic(z)), bits(reference::logistic(z)), "σ {z:?}");
        }
    }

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
