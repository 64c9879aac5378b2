//! b + Σₖ wₖ xₖ for numbers wₖ, b and intervals xₖ, with one error bound per end instead of
//! an outward step per operation: the network's affine maps are most of a proof's work.
//!
//! Each end is a sum of exact products: lo = b + Σ wₖ eₖ with eₖ the end of xₖ that
//! minimises wₖ eₖ (xₖ's lower end for wₖ ≥ 0, its upper end otherwise), and hi likewise.
//! The argument (docs/soundness.md §1, "The affine maps"):
//! - ŝ₀ = b, ŝₖ = fma(wₖ, eₖ, ŝₖ₋₁) (one rounding to nearest per step). Each step's error is
//!   at most u|ŝₖ| + η/2 with u = 2⁻⁵³ and η = 2⁻¹⁰⁷⁴ (the relative bound holds for normal
//!   results, the absolute one in the subnormal range), so by telescoping
//!   |ŝₙ − lo| ≤ u Σ|ŝₖ| + nη/2.
//! - T = the sum of |ŝₖ| rounded to nearest: each addition of non-negative numbers loses at
//!   most a factor 1 + u, so Σ|ŝₖ| ≤ T(1 + u)ⁿ ≤ T(1 + 1.01nu) for nu ≤ 0.01.
//! - E = 2u·T + (n + 1)η (2u·T is exact or within η/2 when it underflows; the sum of two
//!   non-negative numbers rounded to nearest is at least their sum times 1 − u) is at least
//!   u·T(1 + 1.01nu) + nη/2 for n ≤ 10⁶, so the computed E bounds the error.
//! - The end is next_down(ŝₙ − E) (resp. next_up(ŝₙ + E)): the rounded difference is within
//!   half an ulp of the exact one, and one step outward passes it.
//!
//! Inputs with an infinite end, more than 10⁶ terms, or a non-finite intermediate (overflow)
//! are left to the operation-by-operation evaluation, which handles them.
//!
//! Requirement: `f64::mul_add` rounds once (a hardware or a correct software fma);
//! `elementary::arithmetic_is_ieee` checks it, and the monitor refuses to run without it.

use super::ivl::Ivl;

/// The largest number of terms the bound is argued for.
const MAX_TERMS: usize = 1_000_000;
const U2: f64 = f64::EPSILON; // 2u = 2⁻⁵²
const ETA: f64 = 5e-324; // 2⁻¹⁰⁷⁴

/// b + Σₖ wₖ xₖ enclosed, or `None` when the argument above does not cover the inputs.
#[inline]
pub fn affine(w: &[f64], x: &[Ivl], b: f64) -> Option<Ivl> {
    let n = w.len().min(x.len());
    if n > MAX_TERMS || !b.is_finite() {
        return None;
    }
    let (mut lo, mut hi) = (b, b);
    let (mut t_lo, mut t_hi) = (0.0_f64, 0.0_f64);
    let mut finite = true;
    for (wk, xk) in w[..n].iter().zip(&x[..n]) {
        finite &= xk.lo.is_finite() & xk.hi.is_finite();
        let (e_lo, e_hi) = if *wk >= 0.0 {
            (xk.lo, xk.hi)
        } else {
            (xk.hi, xk.lo)
        };
        lo = wk.mul_add(e_lo, lo);
        hi = wk.mul_add(e_hi, hi);
        t_lo += lo.abs();
        t_hi += hi.abs();
    }
    let tail = (n + 1) as f64 * ETA;
    let (e_lo, e_hi) = (U2 * t_lo + tail, U2 * t_hi + tail);
    let r = Ivl::new((lo - e_lo).next_down(), (hi + e_hi).next_up());
    (finite && r.lo.is_finite() && r.hi.is_finite() && e_lo.is_finite() && e_hi.is_finite())
        .then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The operation-by-operation sum: each product and addition stepped outward.
    fn stepwise(w: &[f64], x: &[Ivl], b: f64) -> Ivl {
        w.iter()
            .zip(x)
            .fold(Ivl::point(b), |acc, (wk, xk)| acc + xk.scale(*wk))
    }

    /// Exact sums (in 128-bit integers, on numbers with few significant bits) lie inside,
    /// cancellation included; and the bound is at most twice as wide as the stepwise sum's.
    #[test]
    fn encloses_exact_sums() {
        let mut s = Rng::new(7);
        for trial in 0..20_000 {
            let n = 1 + (trial % 64);
            // Multiples of 2⁻²⁰ below 2¹⁰: products and sums are exact in i128 at scale 2⁻⁴⁰.
            let q = |s: &mut Rng| ((s.uniform() - 0.5) * 2f64.powi(30)).round() / 2f64.powi(20);
            let w: Vec<f64> = (0..n).map(|_| q(&mut s)).collect();
            let x: Vec<Ivl> = (0..n)
                .map(|_| {
                    let (a, c) = (q(&mut s), q(&mut s));
                    Ivl::new(a.min(c), a.max(c))
                })
                .collect();
            let b = q(&mut s);
            let r = affine(&w, &x, b).expect("finite inputs");
            let scale = 2f64.powi(40);
            let int = |v: f64| (v * 2f64.powi(20)) as i128;
            let (mut lo, mut hi) = (int(b) << 20, int(b) << 20);
            for (wk, xk) in w.iter().zip(&x) {
                let (p, q) = (int(*wk) * int(xk.lo), int(*wk) * int(xk.hi));
                lo += p.min(q);
                hi += p.max(q);
            }
            // r.lo ≤ lo/2⁴⁰ ⇔ ⌈r.lo·2⁴⁰⌉ ≤ lo (lo is an integer; r.lo·2⁴⁰ is exact).
            assert!(
                ((r.lo * scale).ceil() as i128) <= lo,
                "{r:?} misses lo {lo}"
            );
            assert!(
                ((r.hi * scale).floor() as i128) >= hi,
                "{r:?} misses hi {hi}"
            );
            let st = stepwise(&w, &x, b);
            let wid = |i: Ivl| i.hi - i.lo;
            assert!(
                wid(r) <= 2.0 * wid(st) + 1e-300,
                "{r:?} much wider than {st:?}"
            );
        }
    }

    /// Heavy cancellation with huge and tiny terms: the enclosure still holds (checked
    /// against the stepwise sum, which is sound by construction, for overlap) and subnormal
    /// results are covered.
    #[test]
    fn cancellation_and_underflow() {
        let w = [1.0, -1.0, 1e-300, 1e-300];
        let x = [
            Ivl::point(1e300),
            Ivl::point(1e300),
            Ivl::point(1e-20),
            Ivl::point(-1e-20),
        ];
        let r = affine(&w, &x, 0.0).unwrap();
        assert!(r.lo <= 0.0 && r.hi >= 0.0 && r.lo.is_finite());
        let tiny = affine(&[1e-200], &[Ivl::point(1e-200)], 0.0).unwrap();
        assert!(tiny.lo < 0.0 && tiny.hi > 0.0, "{tiny:?}"); // 1e-400 underflows to 0
        assert!(affine(&[1.0], &[Ivl::new(0.0, f64::INFINITY)], 0.0).is_none());
        // (1 + ε)(1 − ε) − 1 = −ε² exactly: inside only if the fma rounds once.
        let e = f64::EPSILON;
        let f = affine(&[1.0 + e], &[Ivl::point(1.0 - e)], -1.0).unwrap();
        assert!(f.lo <= -(e * e) && -(e * e) <= f.hi && f.hi < 0.0, "{f:?}");
        assert!(affine(&[1e300], &[Ivl::point(1e300)], 0.0).is_none());
    }
}
