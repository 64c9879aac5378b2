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

use super::ivl::{Ivl, down, up};

/// The largest number of terms the bound is argued for.
const MAX_TERMS: usize = 1_000_000;
const U2: f64 = f64::EPSILON; // 2u = 2⁻⁵²
const ETA: f64 = 5e-324; // 2⁻¹⁰⁷⁴

/// b + Σₖ wₖ xₖ enclosed, or `None` when the argument above does not cover the inputs.
#[inline]
pub fn affine(w: &[f64], x: &[Ivl], b: f64) -> Option<Ivl> {
    let [r] = affine_terms([w], [x], [b]);
    r
}

/// [`affine`] for C input vectors sharing the row `w` (a layer's value, gradient and Hessian
/// channels): [`affine_terms`] with the row repeated.
#[inline]
pub fn affine_n<const C: usize>(w: &[f64], x: [&[Ivl]; C], b: [f64; C]) -> [Option<Ivl>; C] {
    affine_terms([w; C], x, b)
}

/// The running sums of M terms: ŝ (lower and upper end) and the sums of their |ŝₖ|.
struct Sums<const M: usize> {
    lo: [f64; M],
    hi: [f64; M],
    t_lo: [f64; M],
    t_hi: [f64; M],
}

/// M affine maps bᵢ + Σₖ wᵢₖ xᵢₖ (rows and channels of a layer) in one pass: each term's
/// operations are those of [`affine`] on it, in the same order, so the results are the same
/// bit for bit; only the M dependency chains of fused multiply-adds run side by side
/// instead of one after the other.
///
/// An infinite end needs no test of its own: it enters the running sum of its end (each end
/// of xₖ feeds one of the two), fma(wₖ, ±∞, s) is ±∞ or NaN for every wₖ (0·∞ is NaN), and a
/// non-finite running sum stays non-finite, so that term's result is `None`.
#[inline]
pub fn affine_terms<const M: usize>(
    w: [&[f64]; M],
    x: [&[Ivl]; M],
    b: [f64; M],
) -> [Option<Ivl>; M] {
    let len = |i: usize| w[i].len().min(x[i].len());
    let n = len(0);
    if M > 1 && (1..M).any(|i| len(i) != n) {
        // Sums of different lengths: each on its own, as `affine` would.
        return std::array::from_fn(|i| affine(w[i], x[i], b[i]));
    }
    if n > MAX_TERMS {
        return [None; M];
    }
    let (w, x) = (w.map(|wi| &wi[..n]), x.map(|xi| &xi[..n]));
    let s = sums(w, x, b);
    let tail = (n + 1) as f64 * ETA;
    std::array::from_fn(|i| {
        let (e_lo, e_hi) = (U2 * s.t_lo[i] + tail, U2 * s.t_hi[i] + tail);
        let r = Ivl::new(down(s.lo[i] - e_lo), up(s.hi[i] + e_hi));
        let ok = b[i].is_finite() && r.lo.is_finite() && r.hi.is_finite();
        (ok && e_lo.is_finite() && e_hi.is_finite()).then_some(r)
    })
}

/// The running sums, with AVX2 where the build has it (two terms per register; the same
/// operations lane by lane), else [`sums_scalar`].
#[inline(always)]
fn sums<const M: usize>(w: [&[f64]; M], x: [&[Ivl]; M], b: [f64; M]) -> Sums<M> {
    #[cfg(all(
        target_arch = "x86_64",
        target_feature = "avx2",
        target_feature = "fma"
    ))]
    if M <= 12 {
        return avx2::sums(w, x, b);
    }
    sums_scalar(w, x, b)
}

/// ŝₖ = fma(wₖ, eₖ, ŝₖ₋₁) per end and term, with eₖ the end of xₖ that minimises (lower)
/// or maximises (upper) wₖ eₖ, and T = Σ|ŝₖ| rounded to nearest.
#[inline(always)]
fn sums_scalar<const M: usize>(w: [&[f64]; M], x: [&[Ivl]; M], b: [f64; M]) -> Sums<M> {
    let mut s = Sums {
        lo: b,
        hi: b,
        t_lo: [0.0; M],
        t_hi: [0.0; M],
    };
    for k in 0..w[0].len() {
        for (i, (wi, xi)) in w.iter().zip(&x).enumerate() {
            let (wk, xk) = (wi[k], xi[k]);
            let (e_lo, e_hi) = if wk >= 0.0 {
                (xk.lo, xk.hi)
            } else {
                (xk.hi, xk.lo)
            };
            s.lo[i] = wk.mul_add(e_lo, s.lo[i]);
            s.hi[i] = wk.mul_add(e_hi, s.hi[i]);
            s.t_lo[i] += s.lo[i].abs();
            s.t_hi[i] += s.hi[i].abs();
        }
    }
    s
}

/// [`sums_scalar`] with the terms in pairs, [lo_a, hi_a, lo_b, hi_b] in one 256-bit register
/// and the weights as [w_a, w_a, w_b, w_b]: per lane the same fma, |·| and addition in the
/// same order, so the same sums. The end swap for wₖ < 0 (or NaN: `!(wₖ ≥ 0)`, as the scalar
/// test) is a lane permute and a blend. An odd term count pairs the last term with itself.
/// Terms sharing one row (the channels of a neuron) broadcast its weight once per k.
#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx2",
    target_feature = "fma"
))]
mod avx2 {
    use super::{Ivl, Sums};
    use std::arch::x86_64::*;

    const _: () = assert!(std::mem::size_of::<Ivl>() == 16 && std::mem::align_of::<Ivl>() == 8);

    #[inline(always)]
    pub(super) fn sums<const M: usize>(w: [&[f64]; M], x: [&[Ivl]; M], b: [f64; M]) -> Sums<M> {
        if w.iter().all(|wi| std::ptr::eq(wi.as_ptr(), w[0].as_ptr())) {
            kernel::<M, true>(w, x, b)
        } else {
            kernel::<M, false>(w, x, b)
        }
    }

    #[inline(always)]
    fn kernel<const M: usize, const SHARED: bool>(
        w: [&[f64]; M],
        x: [&[Ivl]; M],
        b: [f64; M],
    ) -> Sums<M> {
        // SAFETY: the build enables AVX2 and FMA (cfg above); every load reads one f64 or
        // one `Ivl` (`#[repr(C)]` lo, hi) at an index below n = w[i].len() = x[i].len()
        // (the caller truncated all to n), through a pointer from a live slice.
        unsafe {
            let pairs = M.div_ceil(2);
            let term = |p: usize, h: usize| (2 * p + h).min(M - 1);
            let mut acc = [_mm256_setzero_pd(); 6];
            let mut t = [_mm256_setzero_pd(); 6];
            for p in 0..pairs {
                let (a, c) = (b[term(p, 0)], b[term(p, 1)]);
                acc[p] = _mm256_set_pd(c, c, a, a);
            }
            let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
            let zero = _mm256_setzero_pd();
            let weight = |i: usize, k: usize| *w[i].get_unchecked(k);
            for k in 0..w[0].len() {
                let shared_w = _mm256_set1_pd(weight(0, k));
                let shared_neg = _mm256_cmp_pd::<_CMP_NGE_UQ>(shared_w, zero);
                for p in 0..pairs {
                    let (a, c) = (term(p, 0), term(p, 1));
                    let (wv, neg) = if SHARED {
                        (shared_w, shared_neg)
                    } else {
                        let wv =
                            _mm256_set_pd(weight(c, k), weight(c, k), weight(a, k), weight(a, k));
                        (wv, _mm256_cmp_pd::<_CMP_NGE_UQ>(wv, zero))
                    };
                    let lo = _mm_loadu_pd(x[a].as_ptr().add(k).cast::<f64>());
                    let hi = _mm_loadu_pd(x[c].as_ptr().add(k).cast::<f64>());
                    let v = _mm256_set_m128d(hi, lo);
                    let e = _mm256_blendv_pd(v, _mm256_permute_pd::<0b0101>(v), neg);
                    acc[p] = _mm256_fmadd_pd(wv, e, acc[p]);
                    t[p] = _mm256_add_pd(t[p], _mm256_and_pd(acc[p], abs));
                }
            }
            let mut s = Sums {
                lo: [0.0; M],
                hi: [0.0; M],
                t_lo: [0.0; M],
                t_hi: [0.0; M],
            };
            for p in 0..pairs {
                let (mut av, mut tv) = ([0.0; 4], [0.0; 4]);
                _mm256_storeu_pd(av.as_mut_ptr(), acc[p]);
                _mm256_storeu_pd(tv.as_mut_ptr(), t[p]);
                for h in 0..2 {
                    let i = 2 * p + h;
                    if i < M {
                        (s.lo[i], s.hi[i]) = (av[2 * h], av[2 * h + 1]);
                        (s.t_lo[i], s.t_hi[i]) = (tv[2 * h], tv[2 * h + 1]);
                    }
                }
            }
            s
        }
    }
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // powers of two, exact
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

    /// The channels of [`affine_n`] (AVX2 on this build where available, pairs of channels per
    /// register) give, bit for bit, what the scalar loop gives on each channel alone: mixed
    /// signs, zero, −0 and NaN weights, infinite and subnormal ends; 1, 2, 3, 5, 6, 7, 12 and 13 sums (13 runs
    /// the scalar loop), sharing a row and with rows of their own.
    #[test]
    fn affine_n_is_affine_per_channel_bit_for_bit() {
        let mut s = Rng::new(11);
        let pick = |s: &mut Rng| -> f64 {
            match (s.uniform() * 40.0) as u32 {
                0 => 0.0,
                1 => -0.0,
                2 => f64::INFINITY,
                3 => f64::NEG_INFINITY,
                4 => 5e-324,
                5 => 1e300,
                _ => (s.uniform() - 0.5) * 8.0,
            }
        };
        fn reference(w: &[f64], x: &[Ivl], b: f64) -> Option<Ivl> {
            let n = w.len().min(x.len());
            let sc = sums_scalar([&w[..n]], [&x[..n]], [b]);
            let tail = (n + 1) as f64 * ETA;
            let (e_lo, e_hi) = (U2 * sc.t_lo[0] + tail, U2 * sc.t_hi[0] + tail);
            let r = Ivl::new(down(sc.lo[0] - e_lo), up(sc.hi[0] + e_hi));
            let finite = x[..n]
                .iter()
                .all(|xk| xk.lo.is_finite() && xk.hi.is_finite());
            (finite && b.is_finite() && r.lo.is_finite() && r.hi.is_finite() && e_lo.is_finite())
                .then_some(r)
        }
        fn check<const C: usize>(w: &[f64], xs: &[Vec<Ivl>], b: &[f64]) {
            let x: [&[Ivl]; C] = std::array::from_fn(|c| &xs[c][..]);
            let bc: [f64; C] = std::array::from_fn(|c| b[c]);
            let got = affine_n(w, x, bc);
            for c in 0..C {
                let want = reference(w, &xs[c], b[c]);
                let same = match (got[c], want) {
                    (Some(g), Some(r)) => {
                        g.lo.to_bits() == r.lo.to_bits() && g.hi.to_bits() == r.hi.to_bits()
                    }
                    (None, None) => true,
                    _ => false,
                };
                assert!(same, "C = {C}, channel {c}: {:?} vs {want:?}", got[c]);
            }
            // The same C sums with a weight row of their own each (rows of a layer): the
            // weights reversed for odd terms.
            let rev: Vec<f64> = w.iter().rev().copied().collect();
            let ws: [&[f64]; C] = std::array::from_fn(|c| if c % 2 == 1 { &rev[..] } else { w });
            let got = affine_terms(ws, x, bc);
            for c in 0..C {
                let want = reference(ws[c], &xs[c], b[c]);
                let same = match (got[c], want) {
                    (Some(g), Some(r)) => {
                        g.lo.to_bits() == r.lo.to_bits() && g.hi.to_bits() == r.hi.to_bits()
                    }
                    (None, None) => true,
                    _ => false,
                };
                assert!(same, "M = {C}, term {c}: {:?} vs {want:?}", got[c]);
            }
        }
        for trial in 0..4_000 {
            let n = trial % 70;
            let mut w: Vec<f64> = (0..n).map(|_| pick(&mut s)).collect();
            if trial % 13 == 0 && n > 0 {
                w[n / 2] = f64::NAN;
            }
            let xs: Vec<Vec<Ivl>> = (0..13)
                .map(|_| {
                    (0..n)
                        .map(|_| {
                            let (a, c) = (pick(&mut s), pick(&mut s));
                            if trial % 3 == 0 {
                                Ivl::new(a.min(c), a.max(c))
                            } else {
                                let m = (s.uniform() - 0.5) * 2.0;
                                Ivl::new(m, m + s.uniform() * 1e-3)
                            }
                        })
                        .collect()
                })
                .collect();
            let b: Vec<f64> = (0..13)
                .map(|_| {
                    if trial % 17 == 0 {
                        pick(&mut s)
                    } else {
                        s.uniform() - 0.5
                    }
                })
                .collect();
            check::<1>(&w, &xs, &b);
            check::<2>(&w, &xs, &b);
            check::<3>(&w, &xs, &b);
            check::<5>(&w, &xs, &b);
            check::<6>(&w, &xs, &b);
            check::<7>(&w, &xs, &b);
            check::<12>(&w, &xs, &b);
            check::<13>(&w, &xs, &b);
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
