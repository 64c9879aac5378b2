//! The checker's tanh over intervals: a grid of enclosures and the addition formula
//!
//!   tanh(g + δ) = (tanh g + tanh δ) / (1 + tanh g · tanh δ),
//!
//! which needs a short odd series in a small δ instead of exp.rs's range reduction and
//! degree-13 series per end. The argument (docs/soundness.md §10, "tanh by the addition
//! formula"):
//! - **The grid.** gᵢ = i/32 for i = 0..=640 (0 to 20). `TABLE[i]` encloses tanh gᵢ; it is
//!   exp.rs's enclosure ([`crate::exp::tanh`] at the point gᵢ, from expm1's series),
//!   computed once per process. Nothing in it is committed data.
//! - **The reduction.** For 0 ≤ x < 20, i = round(32x) and δ = x − gᵢ, which is exact: δ = x
//!   for i = 0, and for i ≥ 1 |x − gᵢ| ≤ 1/64 ≤ gᵢ/2, so gᵢ/2 ≤ x ≤ 2gᵢ (Sterbenz's lemma).
//!   |δ| ≤ 1/64.
//! - **tanh δ** = Σ_{k odd ≤ 11} cₖδᵏ + R, c = 1, −1/3, 2/15, −17/315, 62/2835,
//!   −1382/155925, with |R| ≤ S₁₃|δ|¹³/13! (Lagrange: tanh⁽¹³⁾ = p₁₃(tanh) for a polynomial
//!   p₁₃, whose coefficients' magnitudes sum to S₁₃, and |tanh| < 1); S₁₃/13! < 30
//!   (`tests::remainder_bound`), so |R| < 30·64⁻¹²|δ| < 10⁻²⁰|δ|. It is summed as
//!   τ̂ = δ + δ·ŵ, ŵ = ŝ(ĉ₃ + ŝ(ĉ₅ + ŝ(ĉ₇ + ŝ(ĉ₉ + ŝĉ₁₁)))), ŝ = δ², every operation rounded to
//!   nearest and the ĉₖ the cₖ rounded to nearest. With s = δ² ≤ 2.45·10⁻⁴ and
//!   |ĉ₃ + …| ≤ 0.33337, Higham's bound for the inner sum (γ₈ times its terms' magnitudes),
//!   the coefficients' and ŝ's roundings give |ŵ − W(s)| ≤ 3.7u·s + η for the exact
//!   W(s) = s(c₃ + c₅s + …) (u = 2⁻⁵³, η = 2⁻¹⁰⁷⁴: the absolute loss of a result below the
//!   normal range); the product δ·ŵ and the last sum add u|δŵ| + η/2 and u|τ̂|. In all
//!   |τ̂ − tanh δ| ≤ 1.01u|δ| + 2η, and E = 2u|δ| + 8η, rounded as computed, exceeds it; the
//!   enclosure is [τ̂ − E, τ̂ + E], each end stepped once outward.
//! - **The formula.** F(T, τ) = (T + τ)/(1 + Tτ) has ∂F/∂T = (1 − τ²)/(1 + Tτ)² ≥ 0 and
//!   ∂F/∂τ = (1 − T²)/(1 + Tτ)² ≥ 0 on [0, 1] × [−1/32, 1/32] (where 1 + Tτ ≥ 31/32), so
//!   over enclosures [T₋, T₊] ⊆ [0, 1] of tanh g and [τ₋, τ₊] ⊆ [−1/32, 1/32] of tanh δ it
//!   lies between F(T₋, τ₋) and F(T₊, τ₊). The lower end is computed as the numerator
//!   T₋ + τ₋ stepped down over the denominator 1 + T₋τ₋ stepped up (each operation rounded
//!   to nearest and stepped outward, as in `ival.rs`), the quotient stepped down: below
//!   F(T₋, τ₋) when the numerator is ≥ 0, and negative, so below tanh x ≥ 0, otherwise.
//!   The upper end the other way round; its numerator is positive (T₊ ≥ tanh(1/32) >
//!   0.0312 > 1/64 + E ≥ |τ₊|), and its denominator above 30/32. Both are met with
//!   [0, 1]. For i = 0 the enclosure is that of tanh δ itself.
//! - **Elsewhere** as exp.rs: tanh 0 = 0; for x ≥ 20, tanh x ∈ [1 − 2⁻⁵³, 1]; tanh is odd
//!   (a negative x takes the other end of tanh |x|, negated) and increasing, so
//!   tanh([a, b]) ⊆ [lo T(a), hi T(b)], with the limits ±1 at infinite ends; NaN: [−1, 1].
//!
//! `tests`: every end contains MPFR's correctly rounded tanh on dense, random and special
//! arguments, at most 64 ulps wider (as exp.rs's, whose enclosures the table holds), and every interval's enclosure contains
//! inari's.

use crate::ival::{Iv, down, up};
use std::sync::LazyLock;

/// The grid's spacing is 1/`SCALE`.
const SCALE: f64 = 32.0;
/// The grid's last index: g = 20.
const LAST: usize = 640;
/// Where tanh is within 2⁻⁵³ of 1 (1 − tanh x < 2e⁻⁴⁰ for x ≥ 20).
const FLAT: f64 = 20.0;

/// cₖ for k = 3, 5, …, 11 (tanh δ = δ + c₃δ³ + …), rounded to nearest (`const` division is
/// IEEE division).
const C: [f64; 5] = [
    -1.0 / 3.0,
    2.0 / 15.0,
    -17.0 / 315.0,
    62.0 / 2835.0,
    -1382.0 / 155925.0,
];

/// Enclosures of tanh(i/32), i = 0..=640, from exp.rs.
static TABLE: LazyLock<Vec<Iv>> = LazyLock::new(|| {
    (0..=LAST)
        .map(|i| crate::exp::tanh(Iv::pt(i as f64 / SCALE)))
        .collect()
});

/// τ̂ = δ + δ·ŵ (the series to δ¹¹ to nearest) and its error bound E = 2u|δ| + 8η.
#[inline(always)]
fn series(d: f64) -> (f64, f64) {
    let s = d * d;
    let q = (((C[4] * s + C[3]) * s + C[2]) * s + C[1]) * s + C[0];
    let t = d + d * (s * q);
    (t, f64::EPSILON * d.abs() + f64::from_bits(8))
}

/// The lower (`hi` false) or upper end of an enclosure of tanh x for x ≥ 0 (or NaN).
#[inline(always)]
fn end_nonneg(table: &[Iv], x: f64, hi: bool) -> f64 {
    if !(x < FLAT) {
        return if x.is_nan() {
            if hi { 1.0 } else { -1.0 }
        } else if hi {
            1.0
        } else {
            1.0_f64.next_down()
        };
    }
    if x == 0.0 {
        return 0.0;
    }
    let i = (x * SCALE).round_ties_even() as usize; // 0 ≤ i ≤ 640
    let d = x - i as f64 / SCALE; // exact
    let (t, e) = series(d);
    let tau = if hi { up(t + e) } else { down(t - e) };
    match table.get(i).filter(|_| i > 0) {
        Some(g) => formula(*g, tau, hi),
        None => tau.clamp(0.0, 1.0),
    }
}

/// The lower (upper) end of F(T, τ) = (T + τ)/(1 + Tτ) over T ∈ g ⊆ [0, 1] and τ's lower
/// (upper) end `tau`, |τ| ≤ 1/32: each operation to nearest and stepped outward, met
/// with [0, 1].
#[inline(always)]
fn formula(g: Iv, tau: f64, hi: bool) -> f64 {
    if hi {
        let n = up(g.hi + tau);
        let den = down(1.0 + down(g.hi * tau));
        up(n / den).min(1.0)
    } else {
        let n = down(g.lo + tau);
        let den = up(1.0 + up(g.lo * tau));
        down(n / den).max(0.0)
    }
}

/// One end of an enclosure of tanh x for any x (odd: the other end of tanh |x|, negated).
#[inline(always)]
fn end(table: &[Iv], x: f64, hi: bool) -> f64 {
    if x < 0.0 {
        -end_nonneg(table, -x, !hi)
    } else {
        end_nonneg(table, x, hi)
    }
}

/// tanh over z: [lo T(a), hi T(b)], the limits at infinite ends.
#[inline(always)]
fn over(table: &[Iv], z: Iv) -> Iv {
    Iv {
        lo: if z.lo == f64::NEG_INFINITY {
            -1.0
        } else {
            end(table, z.lo, false)
        },
        hi: if z.hi == f64::INFINITY {
            1.0
        } else {
            end(table, z.hi, true)
        },
    }
}

/// An enclosure of tanh over z.
pub(crate) fn tanh(z: Iv) -> Iv {
    over(&TABLE, z)
}

/// [`tanh`] of each of `z`, in place.
pub(crate) fn tanh_all(z: &mut [Iv]) {
    let table = &TABLE[..];
    for v in z {
        *v = over(table, *v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{pt, span};
    use crate::ival::lcg;
    use inari::Interval;

    /// S₁₃/13!: tanh⁽ᵏ⁾ = pₖ(tanh) with p₁ = 1 − t², pₖ₊₁ = pₖ′·(1 − t²); exact integers.
    #[test]
    fn remainder_bound() {
        let mut p: Vec<i128> = vec![0, 1]; // p₀ = t
        for _ in 0..13 {
            let d: Vec<i128> = (1..p.len()).map(|i| i as i128 * p[i]).collect();
            let mut q = vec![0_i128; d.len() + 2];
            for (i, c) in d.iter().enumerate() {
                q[i] += c;
                q[i + 2] -= c;
            }
            p = q;
        }
        let s: i128 = p.iter().map(|c| c.abs()).sum();
        let fact: i128 = (1..=13).product();
        assert!(s < 30 * fact, "S13/13! = {}", s as f64 / fact as f64);
        // p₁₃(0) = 13!·c₁₃: the series' next coefficient, 21844/6081075.
        assert_eq!(p[0] * 6081075, 21844 * fact);
        // The remainder bound stated: 30·64⁻¹² < 10⁻²⁰.
        assert!(30.0 * 64f64.powi(-12) < 1e-20);
    }

    /// The coefficients are the series' (cₖ = 2²ⁿ(2²ⁿ − 1)B₂ₙ/(2n)!, k = 2n − 1), checked
    /// by the identity tanh′ = 1 − tanh² on the truncated series.
    #[test]
    fn coefficients_are_the_series() {
        // Exact rationals as (numerator, denominator) for c₁..c₁₁, odd k.
        let c: [(i128, i128); 6] = [
            (1, 1),
            (-1, 3),
            (2, 15),
            (-17, 315),
            (62, 2835),
            (-1382, 155925),
        ];
        // (k+1)c_{k+2}·… : the coefficient of x^(2m) in tanh′ equals that in 1 − tanh².
        let frac = |(a, b): (i128, i128)| rug::Rational::from((a, b));
        for m in 1..6 {
            let lhs = frac(c[m]) * rug::Rational::from(2 * m as i128 + 1);
            let mut rhs = rug::Rational::new();
            for j in 0..m {
                rhs -= frac(c[j]) * frac(c[m - 1 - j]);
            }
            assert_eq!(lhs, rhs, "x^{}", 2 * m);
        }
        for (k, (a, b)) in c[1..].iter().enumerate() {
            assert_eq!(C[k], *a as f64 / *b as f64);
        }
    }

    /// The series' error, measured against MPFR at 256 bits, is within the bound the
    /// argument states, 1.01u|δ| + 2η, which E exceeds: at consecutive floats next to
    /// ±1/64 (where the dropped terms would matter most), a dense sweep and tiny δ.
    #[test]
    fn series_error_is_within_its_bound() {
        use rug::Float;
        let (u, eta) = (f64::EPSILON / 2.0, f64::from_bits(1));
        let mut ds = vec![0.0, 5e-324, 1e-310, 1e-300, 1e-20];
        let (mut a, mut b) = (1.0_f64 / 64.0, 1.0_f64 / 64.0);
        for _ in 0..20_000 {
            ds.extend([a, b]);
            (a, b) = (a.next_down(), b.next_up());
        }
        ds.retain(|d| d.abs() <= 1.0 / 64.0);
        ds.extend((1..=20_000).map(|k| k as f64 / 20_000.0 / 64.0));
        let mut worst = 0.0_f64;
        for d in ds.iter().flat_map(|d| [*d, -*d]) {
            let (t, e) = series(d);
            let exact = Float::with_val(256, d).tanh();
            let err = (Float::with_val(256, t) - &exact).abs();
            let bound = Float::with_val(256, 1.01 * u * d.abs()) + 2.0 * eta;
            assert!(err <= bound, "δ = {d}: error {err} > {bound}");
            assert!(Float::with_val(256, e) >= bound, "δ = {d}");
            if d.abs() > 1e-3 {
                worst = worst.max((err / (u * d.abs())).to_f64());
            }
        }
        // The bound is not loose by more than a small factor: the error reaches 0.4u|δ|.
        assert!(worst > 0.4, "worst {worst}");
    }

    /// Each end of the formula is on its side of the exact F(T, τ) at the given ends, in
    /// exact rationals, over random T ∈ [1/32, 1] (the table's range for i ≥ 1) and
    /// |τ| ≤ 1/64.
    #[test]
    fn formula_ends_enclose_the_exact_quotient() {
        use rug::Rational;
        let mut s = 11_u64;
        let mut r = || (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
        for k in 0..100_000 {
            let t = if k % 10 == 0 {
                1.0 - r() * 1e-15
            } else {
                1.0 / 32.0 + r() * 31.0 / 32.0
            };
            let tau = (r() - 0.5) / 32.0; // |τ| ≤ 1/64
            let g = Iv { lo: t, hi: t };
            let exact = |t: f64| {
                let (t, tau) = (
                    Rational::from_f64(t).unwrap(),
                    Rational::from_f64(tau).unwrap(),
                );
                (t.clone() + &tau) / (Rational::from(1) + t * tau)
            };
            let (lo, hi) = (formula(g, tau, false), formula(g, tau, true));
            assert!(Rational::from_f64(lo).unwrap() <= exact(t), "T {t} τ {tau}");
            assert!(Rational::from_f64(hi).unwrap() >= exact(t), "T {t} τ {tau}");
        }
    }

    fn args() -> Vec<f64> {
        let mut v = vec![0.0, -0.0, 1e-300, 5e-324, 1e-20, 19.99, 20.0, 20.1, 1e300];
        for i in 0..=LAST {
            let g = i as f64 / SCALE;
            // Around each grid point and each midpoint, consecutive floats.
            for c in [g, g + 1.0 / 64.0] {
                let (mut a, mut b) = (c, c);
                for _ in 0..4 {
                    v.extend([a, b]);
                    (a, b) = (a.next_down(), b.next_up());
                }
            }
        }
        for i in 0..40_000 {
            v.push(i as f64 * 21.0 / 40_000.0);
        }
        let mut s = 7_u64;
        for _ in 0..40_000 {
            let x = f64::from_bits(lcg(&mut s) >> 2); // up to ≈ 2^510, all scales
            if x.is_finite() {
                v.push(x);
            }
            v.push((lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64 * 25.0);
        }
        let neg: Vec<f64> = v.iter().map(|x| -x).collect();
        v.extend(neg);
        v
    }

    #[test]
    fn ends_contain_mpfr_and_are_tight() {
        let table = &TABLE[..];
        for x in args() {
            let exact = pt(x).tanh();
            let (lo, hi) = (end(table, x, false), end(table, x, true));
            assert!(
                lo <= exact.inf() && exact.sup() <= hi,
                "tanh {x}: [{lo}, {hi}]"
            );
            let slack = 64.0 * f64::EPSILON * exact.mag() + f64::from_bits(32);
            assert!(
                exact.inf() - lo <= slack && hi - exact.sup() <= slack,
                "tanh {x}: [{lo}, {hi}] vs {exact:?}"
            );
        }
        assert_eq!((end(table, 0.0, false), end(table, -0.0, true)), (0.0, 0.0));
    }

    #[test]
    fn intervals_contain_inaris() {
        let v = args();
        for w in v.windows(2) {
            let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
            let ours = tanh(Iv { lo: a, hi: b });
            assert!(span(a, b).tanh().subset(ours.to_inari()), "[{a}, {b}]");
        }
        let inf = f64::INFINITY;
        assert_eq!(tanh(Iv { lo: -inf, hi: inf }), Iv { lo: -1.0, hi: 1.0 });
        let nan = Iv {
            lo: f64::NAN,
            hi: f64::NAN,
        };
        assert_eq!(tanh(nan), Iv { lo: -1.0, hi: 1.0 });
        let mut all = v[..1000].iter().map(|x| Iv::pt(*x)).collect::<Vec<_>>();
        tanh_all(&mut all);
        for (t, x) in all.iter().zip(&v) {
            assert_eq!(*t, tanh(Iv::pt(*x)));
        }
    }

    /// The table's every entry contains MPFR's tanh at its grid point.
    #[test]
    fn table_encloses_the_grid() {
        for (i, t) in TABLE.iter().enumerate() {
            let exact = Interval::try_from((i as f64 / SCALE, i as f64 / SCALE))
                .unwrap()
                .tanh();
            assert!(exact.subset(t.to_inari()), "{i}: {t:?}");
            assert!(t.lo >= 0.0 && t.hi <= 1.0);
        }
    }
}
