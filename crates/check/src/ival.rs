//! The checker's fast intervals, for the network evaluation and the leaves' statements
//! (`checker.rs`, `sets.rs`): each endpoint is computed rounded to nearest and then moved
//! one binary64 number outward (`next_down` / `next_up`), with no change of the rounding
//! mode. inari switches MXCSR twice per operation, which costs more
//! than the arithmetic; the audit evaluates thousands of operations per leaf.
//!
//! Why it encloses (docs/soundness.md §10, "The checker's fast intervals"): IEEE 754 `+ − ×
//! ÷` are correctly rounded, so the exact result of one operation on two endpoints lies
//! within half an ulp of the rounded one (in the subnormal range within half the subnormal
//! spacing; beyond the largest finite number the rounded result is ±∞), and one step
//! outward passes it. With endpoints that enclose the operands, the exact interval result
//! is spanned by the exact endpoint results (the four products for ×, the two quotients
//! over a denominator not containing 0 for ÷), so the widened pair encloses it. A product
//! 0·∞ of endpoints is 0 (±∞ endpoints only mark an unbounded side and 0 times any real is
//! 0). A NaN endpoint result makes the interval the whole line, except in ÷, where the NaN
//! of an ∞/∞ corner is dropped by min/max: the other corners (±∞ or ±0) still span the
//! quotient set. Requirement: binary64 with
//! round to nearest and no flush-to-zero, which Rust guarantees on the supported targets
//! (no fast-math, no contraction into fused operations).
//!
//! No end is NaN: `of` and `out` never make one, `neg`, `abs`, `mig`, `mag` and `meet`
//! keep that, and the numbers made intervals (`pt`: weights, κ, k, radii) are validated
//! finite when they are read; computed bounds that may be infinite enter through `at`.
//!
//! Written for the checker from this statement, not shared with the prover (whose portable
//! intervals live in the core crate the checker must not depend on).

use inari::Interval;

/// A closed interval [lo, hi]; lo = −∞ or hi = +∞ mark an unbounded side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Iv {
    pub lo: f64,
    pub hi: f64,
}

pub(crate) const ENTIRE: Iv = Iv {
    lo: f64::NEG_INFINITY,
    hi: f64::INFINITY,
};

/// An endpoint product with 0·∞ taken as 0.
#[inline(always)]
pub(crate) fn prod(x: f64, y: f64) -> f64 {
    if x == 0.0 || y == 0.0 { 0.0 } else { x * y }
}

/// True when this thread's binary64 arithmetic is what the checker's enclosures assume:
/// round to nearest, ties to even, on both signs, and gradual underflow (no flush of a
/// subnormal result to zero, no subnormal operand read as zero). A library loaded into the
/// process can change either (one built with fast-math sets flush-to-zero when it loads);
/// threads inherit the setting when they are created, so `audit` asks on its own thread
/// before it starts its workers' and refuses to check anything otherwise. The operands pass
/// through `black_box`, so nothing is folded at compile time.
pub(crate) fn arithmetic_is_ieee() -> bool {
    use std::hint::black_box as opaque;
    let (one, u) = (opaque(1.0_f64), opaque(f64::EPSILON / 2.0));
    // 1 + u ties to even (1); 1 + 1.5u is nearer 1 + 2u; the same below −1.
    let nearest = one + u == 1.0
        && one + opaque(1.5) * u == 1.0 + f64::EPSILON
        && -one - opaque(1.5) * u == -1.0 - f64::EPSILON;
    let (tiny, least) = (opaque(f64::MIN_POSITIVE), opaque(f64::from_bits(1)));
    // A subnormal result kept, and a subnormal operand read as itself.
    let gradual = tiny / opaque(2.0) != 0.0
        && (tiny / opaque(2.0)) * opaque(2.0) == tiny
        && least + opaque(0.0) == least;
    nearest && gradual
}

/// Σₖ cₖxᵏ by Horner's rule in binary64, from the last coefficient down (each step one
/// product and one sum rounded to nearest; no fused operation), not enclosed: each caller
/// widens it by its own proved bound (`exp::HORNER_ERR`, `trig::SIN_ERR`, `trig::COS_ERR`).
/// Empty `c`: 0.
#[inline]
pub(crate) fn horner(c: &[f64], x: f64) -> f64 {
    let Some((last, rest)) = c.split_last() else {
        return 0.0;
    };
    rest.iter().rev().fold(*last, |p, ck| p * x + ck)
}

/// `x.next_up()`, bit for bit, without std's branches: on the bits of x + 0.0 (which turns
/// −0 into +0), +1 for a non-negative x and −1 for a negative one; +∞ and NaN stay (one
/// comparison, a select). `tests::steps_are_std_for_every_class`.
#[inline(always)]
pub(crate) fn up(x: f64) -> f64 {
    let b = (x + 0.0).to_bits();
    let r = f64::from_bits(b.wrapping_add(1).wrapping_sub((b >> 63) << 1));
    if x < f64::INFINITY { r } else { x }
}

/// `x.next_down()`, bit for bit: −up(−x).
#[inline(always)]
pub(crate) fn down(x: f64) -> f64 {
    -up(-x)
}

impl Iv {
    #[inline(always)]
    pub(crate) const fn pt(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }

    /// The number x as an interval for a computed bound that may be +∞ (a magnitude of an
    /// unbounded enclosure, say): the point, or the whole line when x is not finite, as
    /// inari's point of it. (`pt(∞)` would be [∞, ∞], which holds no real number.)
    #[inline(always)]
    pub(crate) fn at(x: f64) -> Iv {
        if x.is_finite() { Iv::pt(x) } else { ENTIRE }
    }

    /// [−e, e] (an error bound ±e, or a range).
    pub(crate) const fn within(e: f64) -> Iv {
        Iv { lo: -e, hi: e }
    }

    /// The rounded pair (lo, hi) moved one step outward; a NaN gives the whole line.
    #[inline(always)]
    fn out(lo: f64, hi: f64) -> Iv {
        if lo.is_nan() || hi.is_nan() {
            return ENTIRE;
        }
        Iv {
            lo: down(lo),
            hi: up(hi),
        }
    }

    /// From inari's interval (the empty set gives the whole line: it never occurs here).
    pub(crate) fn of(x: Interval) -> Iv {
        if x.is_empty() {
            ENTIRE
        } else {
            Iv {
                lo: x.inf(),
                hi: x.sup(),
            }
        }
    }

    /// To inari's interval.
    pub(crate) fn to_inari(self) -> Interval {
        Interval::try_from((self.lo, self.hi)).unwrap_or(Interval::ENTIRE)
    }

    /// w·x for a number w.
    #[inline(always)]
    pub(crate) fn scale(self, w: f64) -> Iv {
        if w >= 0.0 {
            Iv::out(prod(w, self.lo), prod(w, self.hi))
        } else {
            Iv::out(prod(w, self.hi), prod(w, self.lo))
        }
    }

    #[inline(always)]
    pub(crate) fn sqr(self) -> Iv {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo >= 0.0 {
            Iv::out(a, b)
        } else if self.hi <= 0.0 {
            Iv::out(b, a)
        } else {
            Iv::out(0.0, a.max(b)).max0()
        }
    }

    /// [max(lo, 0), hi]: for a square, which is never negative.
    #[inline(always)]
    fn max0(self) -> Iv {
        Iv {
            lo: self.lo.max(0.0),
            hi: self.hi,
        }
    }

    /// 1/x; the whole line when x may contain 0.
    pub(crate) fn recip(self) -> Iv {
        if self.lo > 0.0 || self.hi < 0.0 {
            Iv::out(1.0 / self.hi, 1.0 / self.lo)
        } else {
            ENTIRE
        }
    }

    /// The least |x| over the interval (its mignitude): 0 when it contains 0.
    #[inline(always)]
    pub(crate) fn mig(self) -> f64 {
        if self.lo > 0.0 {
            self.lo
        } else if self.hi < 0.0 {
            -self.hi
        } else {
            0.0
        }
    }

    /// {|x|}: exact.
    #[inline(always)]
    pub(crate) fn abs(self) -> Iv {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Iv {
                lo: 0.0,
                hi: self.mag(),
            }
        }
    }

    /// The greatest |x| over the interval (its magnitude).
    #[inline(always)]
    pub(crate) fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// x ∩ y, or x when they are disjoint (never for two enclosures of one number).
    pub(crate) fn meet(self, y: Iv) -> Iv {
        let (lo, hi) = (self.lo.max(y.lo), self.hi.min(y.hi));
        if lo <= hi { Iv { lo, hi } } else { self }
    }
}

impl std::ops::Add for Iv {
    type Output = Iv;
    #[inline(always)]
    fn add(self, y: Iv) -> Iv {
        Iv::out(self.lo + y.lo, self.hi + y.hi)
    }
}

impl std::ops::AddAssign for Iv {
    #[inline(always)]
    fn add_assign(&mut self, y: Iv) {
        *self = *self + y;
    }
}

impl std::ops::Sub for Iv {
    type Output = Iv;
    #[inline(always)]
    fn sub(self, y: Iv) -> Iv {
        Iv::out(self.lo - y.hi, self.hi - y.lo)
    }
}

impl std::ops::Neg for Iv {
    type Output = Iv;
    #[inline(always)]
    fn neg(self) -> Iv {
        Iv {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl std::ops::Mul for Iv {
    type Output = Iv;
    #[inline(always)]
    fn mul(self, y: Iv) -> Iv {
        if self.lo == self.hi {
            return y.scale(self.lo);
        }
        if y.lo == y.hi {
            return self.scale(y.lo);
        }
        if let Some(r) = self.mul_signed(y).or_else(|| y.mul_signed(self)) {
            return r;
        }
        let p = [
            prod(self.lo, y.lo),
            prod(self.lo, y.hi),
            prod(self.hi, y.lo),
            prod(self.hi, y.hi),
        ];
        Iv::out(
            p[0].min(p[1]).min(p[2].min(p[3])),
            p[0].max(p[1]).max(p[2].max(p[3])),
        )
    }
}

impl Iv {
    /// x·y for x ≥ 0 (none for another x, or a NaN end): the two of the four end products that are the
    /// least and the greatest for y's signs. Rounding is monotone, so they are also the
    /// least and the greatest of the four rounded products: `mul`'s result bit for bit,
    /// with two products instead of four and no comparisons of them.
    #[inline(always)]
    fn mul_signed(self, y: Iv) -> Option<Iv> {
        // No NaN end (every comparison with one is false), x ≥ 0.
        if !(self.lo >= 0.0 && self.hi >= self.lo && y.hi >= y.lo) {
            return None;
        }
        let (lo, hi) = if y.lo >= 0.0 {
            (prod(self.lo, y.lo), prod(self.hi, y.hi))
        } else if y.hi <= 0.0 {
            (prod(self.hi, y.lo), prod(self.lo, y.hi))
        } else {
            (prod(self.hi, y.lo), prod(self.hi, y.hi))
        };
        Some(Iv::out(lo, hi))
    }
}

impl std::ops::Div for Iv {
    type Output = Iv;
    fn div(self, y: Iv) -> Iv {
        if !(y.lo > 0.0 || y.hi < 0.0) {
            return ENTIRE;
        }
        let ordered = self.hi >= self.lo && y.hi >= y.lo; // and no NaN end
        if ordered && self.lo >= 0.0 && y.lo > 0.0 && self.hi.is_finite() && y.hi.is_finite() {
            // x ≥ 0 over y > 0, all finite: lo/y.hi and hi/y.lo are the least and the
            // greatest of the four exact quotients, so (rounding being monotone) of the four
            // rounded ones too: the same enclosure with two divisions.
            return Iv::out(self.lo / y.hi, self.hi / y.lo);
        }
        let q = [
            self.lo / y.lo,
            self.lo / y.hi,
            self.hi / y.lo,
            self.hi / y.hi,
        ];
        Iv::out(
            q[0].min(q[1]).min(q[2].min(q[3])),
            q[0].max(q[1]).max(q[2].max(q[3])),
        )
    }
}

/// One sum, b + Σₖ wₖ xₖ, through [`affine_layer`] (one row, one channel): for the tests.
#[cfg(test)]
pub(crate) fn affine(w: &[f64], x: &[Iv], b: f64) -> Iv {
    let x: Vec<[Iv; 1]> = x.iter().map(|v| [*v]).collect();
    affine_layer(&w[..w.len().min(x.len())], &[b], &x)[0][0]
}

/// b + Σₖ wₖ xₖ for numbers wₖ, b and intervals xₖ, with one error bound per end instead of
/// a step outward per operation (docs/soundness.md §10, "affine maps"). Each end is a sum
/// of exact products, S = b + Σₖ wₖ eₖ with eₖ the end of xₖ that makes the product
/// smallest (largest), picked by the sign of wₖ (rounding to nearest is monotone, so
/// w·lo ≤ w·hi for w ≥ 0 after rounding too). It is summed to nearest, p̂ₖ = wₖ eₖ, in two
/// chains (the even terms from b, the odd ones from 0) joined by one last addition. Each
/// product errs by at most u|wₖ eₖ| + η/2 (u = 2⁻⁵³, η = 2⁻¹⁰⁷⁴: relative for normal
/// results, absolute below). At most n additions round (the odd chain's first one adds to
/// 0, which is exact, and the join is one more), each by at most u times the magnitude of
/// its exact result, a sum of rounded partial sums of the terms, so at most (1 + u)ⁿσ with
/// σ = |b| + Σ|p̂ₖ| (a sum in the subnormal range is exact). With M the largest magnitude
/// of the channel's ends over all the inputs, |eₖ| ≤ M, so |b| + Σ|wₖ eₖ| ≤
/// R = |b| + M·Σ|wₖ| and σ ≤ (1 + u)R + nη/2: the error is at most
/// (1 + 10⁻⁹)(n + 1)u·R + (n/2 + 1)η for n ≤ 10⁶ (the cross term nu(1 + u)ⁿ·nη/2 is below
/// 10⁻⁴η). R̂ = |b| + Ŵ·M computed to nearest (Ŵ the sum of the |wₖ|, non-negative terms)
/// is at least (1 − u)ⁿ⁺¹R − η/2, so E = 2u(n + 1)·R̂ + (n + 2)η, rounded as it is
/// computed, bounds the error (the factor 2 absorbs the relative roundings of R̂ and E, the
/// tail their absolute losses below the normal range); the end is ŝₙ ∓ E stepped once
/// outward. An infinite end makes M infinite and a NaN weight Ŵ NaN; then, as with more
/// terms or an overflow anywhere in a chain (±∞ plus a number stays ±∞, ∞ − ∞ is NaN), E or
/// a sum ŝₙ is not finite and the operation-by-operation sum runs, whose products take 0·∞
/// as 0 (the set-arithmetic product). The sums are tested before the outward step, which
/// would turn +∞ into the largest finite number.
///
/// This is done for every row of a layer (`weight` row-major, one row per bias) on C
/// channels of its neuron-major inputs (`x[k]` holds input k's channels), the bias on
/// channel 0 only (the value; the derivatives' sums start at 0). Each channel's operations
/// are the ones above, in the same order, with the same Ŵ and its own M, so each result is
/// the one the channel alone gives, bit for bit: only the layout differs. The ends of all C
/// channels (up to six) lie side by side ([`Flat`]), so a step's sums are one run of
/// contiguous lanes, and the chains of dependent additions run together.
pub(crate) fn affine_layer<const C: usize>(
    weight: &[f64],
    bias: &[f64],
    x: &[[Iv; C]],
) -> Vec<[Iv; C]> {
    let n = x.len();
    let flat = Flat::new(x, SCRATCH.take());
    let rows = bias
        .len()
        .min(weight.len().checked_div(n).unwrap_or(bias.len()));
    let out = (0..rows)
        .map(|j| {
            let w = &weight[j * n..(j + 1) * n];
            let mut v = [Iv::pt(0.0); C];
            let bad = flat.sums(w, bias[j], &mut v);
            // A non-finite sum: operation by operation.
            for (c, v) in v.iter_mut().enumerate().filter(|(c, _)| bad >> c & 1 == 1) {
                let mut acc = Iv::pt(if c == 0 { bias[j] } else { 0.0 });
                for (wk, xk) in w.iter().zip(x) {
                    acc += xk[c].scale(*wk);
                }
                *v = acc;
            }
            v
        })
        .collect();
    SCRATCH.set(flat.buf);
    out
}

thread_local! {
    /// [`Flat`]'s buffer, kept per thread between layers and boxes (taken while in use, so
    /// a nested use would start an empty one): no allocation and no zeroing per layer.
    static SCRATCH: std::cell::Cell<Vec<f64>> = const { std::cell::Cell::new(Vec::new()) };
}

/// The most channels [`Flat`] lays side by side (value, gradient, Hessian).
const MAX_CHANNELS: usize = 6;

/// A layer's inputs, flat: input k's channel c has its lower end at `ends[2(k·C + c)]`
/// and its upper end next to it; `swapped` holds each pair the other way round. A step
/// with a weight w ≥ 0 reads `ends`, one with w < 0 (or NaN) `swapped`: either way the
/// two products w·e come out in order (rounding to nearest is monotone), with no choice
/// made per term, and a step's 2C sums are one run of contiguous lanes. `mag[l]` is M,
/// the largest |end| of lane l's channel l / 2 over the inputs (NaN if an end is NaN),
/// once per lane.
struct Flat {
    /// `ends` is `buf[..half]`, `swapped` `buf[half..2·half]`.
    half: usize,
    buf: Vec<f64>,
    mag: [f64; 2 * MAX_CHANNELS],
}

impl Flat {
    /// Lays `x` out in `buf` (grown if it is too short; what lies beyond is not read).
    fn new<const C: usize>(x: &[[Iv; C]], mut buf: Vec<f64>) -> Flat {
        let lanes = 2 * C.min(MAX_CHANNELS);
        // The ends, then the swapped copy, written in place.
        let half = lanes * x.len();
        if buf.len() < 2 * half {
            buf.resize(2 * half, 0.0);
        }
        let (ends, swapped) = buf[..2 * half].split_at_mut(half);
        let mut mag = [0.0_f64; MAX_CHANNELS];
        let rows = ends
            .chunks_exact_mut(lanes)
            .zip(swapped.chunks_exact_mut(lanes));
        for (xk, (e, sw)) in x.iter().zip(rows) {
            for (c, (v, m)) in xk[..lanes / 2].iter().zip(&mut mag).enumerate() {
                (e[2 * c], e[2 * c + 1]) = (v.lo, v.hi);
                (sw[2 * c], sw[2 * c + 1]) = (v.hi, v.lo);
                for e in [v.lo.abs(), v.hi.abs()] {
                    if e.is_nan() || e > *m {
                        *m = e; // a NaN stays: no comparison with it is true
                    }
                }
            }
        }
        Flat {
            half,
            buf,
            mag: std::array::from_fn(|l| mag[l / 2]),
        }
    }

    /// b + Σₖ wₖ xₖ⁰ and Σₖ wₖ xₖᶜ for the other channels, into `out` (laid out by
    /// [`Flat::new`] for the same C); the returned mask has bit c set where channel c's
    /// sum or its error bound is not finite (an infinite end or a NaN weight: the caller's
    /// operation-by-operation sum, which takes 0·∞ as 0, runs) or is not laid out.
    #[inline]
    fn sums<const C: usize>(&self, w: &[f64], b: f64, out: &mut [Iv; C]) -> u64 {
        // Two lanes a channel, as `Flat::new` laid them (known when this is compiled).
        match C.min(MAX_CHANNELS) {
            1 => self.sums_of::<C, 2>(w, b, out),
            2 => self.sums_of::<C, 4>(w, b, out),
            3 => self.sums_of::<C, 6>(w, b, out),
            4 => self.sums_of::<C, 8>(w, b, out),
            5 => self.sums_of::<C, 10>(w, b, out),
            _ => self.sums_of::<C, 12>(w, b, out),
        }
    }

    /// [`Flat::sums`] on L lanes (L/2 channels).
    #[inline(always)]
    fn sums_of<const C: usize, const L: usize>(&self, w: &[f64], b: f64, out: &mut [Iv; C]) -> u64 {
        // Per lane (a channel's end) the running sum, and the bias's magnitude in E.
        let (mut s, mut bias) = ([0.0_f64; L], [0.0_f64; L]);
        (s[0], s[1], bias[0], bias[1]) = (b, b, b.abs(), b.abs());
        let (ends, swapped) = self.buf[..2 * self.half].split_at(self.half);
        let (n, w_abs) = lanes(w, ends, swapped, &mut s);
        // (n + 2)η: the subnormal number whose bits are n + 2.
        let (factor, tail) = (
            f64::EPSILON * (n as f64 + 1.0),
            f64::from_bits(n as u64 + 2),
        );
        // Lane l is an end of channel l / 2, whose E is the same for both. The upper end
        // is up(ŝ + E); the lower, down(ŝ − E) = −up(E − ŝ) bit for bit (rounding to
        // nearest is odd, and `up` takes −0 as +0), so every lane takes the same steps on
        // σŝ with σ = ±1 (exact) and the lanes run in vector registers. `check` is 0
        // where E, ŝ and the end are all finite (0·x is ±0 then, NaN otherwise).
        let (mut r, mut check) = ([0.0_f64; L], [0.0_f64; L]);
        for l in 0..L {
            let e = factor * (bias[l] + w_abs * self.mag[l]) + tail;
            let sign = if l % 2 == 0 { -1.0 } else { 1.0 };
            r[l] = sign * up(sign * s[l] + e);
            check[l] = e * 0.0 + s[l] * 0.0 + r[l] * 0.0;
        }
        let mut bad = u64::MAX >> (64 - C.clamp(1, 64));
        for (c, o) in out.iter_mut().enumerate().take(L / 2) {
            *o = Iv {
                lo: r[2 * c],
                hi: r[2 * c + 1],
            };
            if n <= 1_000_000 && check[2 * c] == 0.0 && check[2 * c + 1] == 0.0 {
                bad &= !(1 << c);
            }
        }
        bad
    }
}

/// The sums of L lanes over the terms k, sₗ += wₖ·eₖₗ with eₖ input k's row of `ends`
/// (wₖ ≥ 0) or of `swapped`, and beside them Σ|wₖ| (to nearest, in order). Kept apart
/// (and in this form) so that the compiler keeps the lanes in vector registers.
#[inline(never)]
fn lanes<'a, const L: usize>(
    w: &[f64],
    ends: &'a [f64],
    swapped: &'a [f64],
    s: &mut [f64; L],
) -> (usize, f64) {
    let n = w.len().min(ends.len() / L).min(swapped.len() / L);
    let (w, ends, swapped) = (&w[..n], &ends[..n * L], &swapped[..n * L]);
    // Two chains, the even terms and the odd ones, added at the end: half the latency.
    let (mut even, mut odd, mut w_abs) = (*s, [0.0_f64; L], 0.0_f64);
    let pick = |wk: f64, e: &'a [f64], sw: &'a [f64]| if wk >= 0.0 { e } else { sw };
    // Two inputs' ends per step, split at L: no bounds check per term in the loop.
    let pairs = (w.chunks_exact(2))
        .zip(ends.chunks_exact(2 * L))
        .zip(swapped.chunks_exact(2 * L));
    for ((wp, e), sw) in pairs {
        let ((e0, e1), (s0, s1)) = (e.split_at(L), sw.split_at(L));
        let (a, b) = (pick(wp[0], e0, s0), pick(wp[1], e1, s1));
        for l in 0..L {
            even[l] += wp[0] * a[l];
            odd[l] += wp[1] * b[l];
        }
        w_abs += wp[0].abs();
        w_abs += wp[1].abs();
    }
    if n % 2 == 1 {
        let (wk, k) = (w[n - 1], (n - 1) * L);
        let a = pick(wk, &ends[k..k + L], &swapped[k..k + L]);
        for l in 0..L {
            even[l] += wk * a[l];
        }
        w_abs += wk.abs();
    }
    for l in 0..L {
        s[l] = even[l] + odd[l];
    }
    (n, w_abs)
}

/// The tests' seeded stream (Knuth's MMIX linear congruential step): the next state.
#[cfg(test)]
pub(crate) fn lcg(s: &mut u64) -> u64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    *s
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// `f` with the x86-64 MXCSR's rounding, flush-to-zero and denormals-are-zero bits
    /// set to `bits` on this thread, restored after (the other bits kept).
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn with_mxcsr<T>(bits: u32, f: impl FnOnce() -> T) -> T {
        let mut old = 0_u32;
        // SAFETY: stmxcsr/ldmxcsr only read and write this thread's MXCSR; the old value
        // is put back before returning (a panic in f, a failed test, may leave it set on
        // this test thread only, which then ends).
        unsafe { std::arch::asm!("stmxcsr [{}]", in(reg) &mut old) };
        let new = (old & !0xe040) | bits;
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &new) };
        let r = f();
        unsafe { std::arch::asm!("ldmxcsr [{}]", in(reg) &old) };
        r
    }

    /// The MXCSR bit for flush-to-zero.
    #[cfg(target_arch = "x86_64")]
    pub(crate) const FLUSH_TO_ZERO: u32 = 0x8000;

    /// The environment check holds here and fails under each change of the x86-64 MXCSR
    /// that breaks the enclosures: flush-to-zero, denormals-are-zero, and every rounding
    /// mode but nearest.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn arithmetic_check_refuses_every_other_environment() {
        assert!(arithmetic_is_ieee());
        assert!(
            with_mxcsr(0, arithmetic_is_ieee),
            "round to nearest, gradual underflow"
        );
        for (name, bits) in [
            ("flush-to-zero", FLUSH_TO_ZERO),
            ("denormals-are-zero", 0x0040),
            ("round down", 0x2000),
            ("round up", 0x4000),
            ("round toward zero", 0x6000),
        ] {
            assert!(!with_mxcsr(bits, arithmetic_is_ieee), "{name} accepted");
        }
    }

    /// `up` and `down` are std's `next_up` and `next_down`, bit for bit, on every class of
    /// binary64 number (zeros, subnormals, normals, the largest, infinities, NaNs with any
    /// payload) and on random bit patterns.
    #[test]
    fn steps_are_std_for_every_class() {
        let mut v = vec![
            0.0,
            f64::from_bits(1),
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE.next_down(),
            1.0,
            f64::MAX,
            f64::INFINITY,
            f64::EPSILON,
            f64::NAN,
            f64::from_bits(0x7fff_ffff_ffff_ffff),
            f64::from_bits(0x7ff0_0000_0000_0001),
        ];
        let mut s = 11_u64;
        for _ in 0..200_000 {
            v.push(f64::from_bits(lcg(&mut s)));
        }
        let n = v.len();
        for i in 0..n {
            v.push(-v[i]);
        }
        for x in v {
            assert_eq!(up(x).to_bits(), x.next_up().to_bits(), "up {x:e}");
            assert_eq!(down(x).to_bits(), x.next_down().to_bits(), "down {x:e}");
        }
    }

    /// Intervals with ordinary, tiny, huge, subnormal, zero and infinite endpoints.
    pub(crate) fn samples() -> Vec<Iv> {
        let mut ends = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            -3.5,
            1e-310,
            -5e-324,
            1e300,
            -1e308,
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut s = 0x9e37_79b9_7f4a_7c15_u64;
        for _ in 0..60 {
            let u = (lcg(&mut s) >> 11) as f64 / (1u64 << 53) as f64;
            ends.push((u - 0.5) * 10f64.powi(((s >> 3) % 9) as i32 - 4));
        }
        let mut out = vec![];
        for &a in &ends {
            for &b in &ends {
                if a <= b && !(a == b && a.is_infinite()) {
                    out.push(Iv { lo: a, hi: b });
                }
            }
        }
        out
    }

    fn contains(ours: Iv, exact: Interval) {
        assert!(
            ours.lo <= exact.inf() && exact.sup() <= ours.hi,
            "{ours:?} misses inari's [{}, {}]",
            exact.inf(),
            exact.sup()
        );
    }

    /// Every operation contains inari's result (directed rounding, IEEE 1788) on every pair.
    #[test]
    fn operations_contain_inaris() {
        let v = samples();
        for &x in &v {
            let xi = x.to_inari();
            contains(x.sqr(), xi.sqr());
            contains(-x, -xi);
            contains(x.abs(), xi.abs());
            // mig and mag are exact: inari's, bit for bit.
            assert_eq!(x.mig().to_bits(), xi.mig().to_bits(), "mig {x:?}");
            assert_eq!(x.mag().to_bits(), xi.mag().to_bits(), "mag {x:?}");
            if !xi.contains(0.0) {
                contains(x.recip(), xi.recip());
            }
            for w in [0.0, 2.5, -0.3, 1e-300, -7.0] {
                contains(x.scale(w), Interval::try_from((w, w)).unwrap() * xi);
            }
            for &y in v.iter().step_by(7) {
                let yi = y.to_inari();
                contains(x + y, xi + yi);
                contains(x - y, xi - yi);
                contains(x * y, xi * yi);
                if !yi.contains(0.0) {
                    contains(x / y, xi / yi);
                }
            }
        }
    }

    /// One channel's sum written plainly from the argument above (the even and the odd
    /// terms in two chains, the error bound from Σ|wₖ| and the largest |end|), the
    /// operation-by-operation fallback included: the independent reference for every input,
    /// infinite ends and NaN weights too.
    fn affine_plain(w: &[f64], x: &[Iv], b: f64) -> Iv {
        let n = w.len().min(x.len());
        let (mut lo, mut hi, mut lo_odd, mut hi_odd) = (b, b, 0.0_f64, 0.0_f64);
        let (mut w_abs, mut m) = (0.0_f64, 0.0_f64);
        for (k, (wk, xk)) in w.iter().zip(x).enumerate() {
            let (e0, e1) = if *wk >= 0.0 {
                (xk.lo, xk.hi)
            } else {
                (xk.hi, xk.lo)
            };
            if k % 2 == 0 {
                lo += wk * e0;
                hi += wk * e1;
            } else {
                lo_odd += wk * e0;
                hi_odd += wk * e1;
            }
            w_abs += wk.abs();
        }
        for xk in &x[..n] {
            for e in [xk.lo.abs(), xk.hi.abs()] {
                if e.is_nan() || e > m {
                    m = e;
                }
            }
        }
        let e =
            f64::EPSILON * (n as f64 + 1.0) * (b.abs() + w_abs * m) + f64::from_bits(n as u64 + 2);
        let (s_lo, s_hi) = (lo + lo_odd, hi + hi_odd);
        let r = Iv {
            lo: down(s_lo - e),
            hi: up(s_hi + e),
        };
        if [e, s_lo, s_hi, r.lo, r.hi].iter().all(|v| v.is_finite()) {
            return r;
        }
        let mut acc = Iv::pt(b);
        for (wk, xk) in w.iter().zip(x) {
            acc += xk.scale(*wk);
        }
        acc
    }

    /// The first M channels of neuron-major inputs.
    fn first<const M: usize>(x: &[[Iv; 6]]) -> Vec<[Iv; M]> {
        x.iter().map(|v| std::array::from_fn(|c| v[c])).collect()
    }

    /// Every row and channel of `affine_layer` (6, 5, 3 and 1 channels, 12, 10, 6 and 2
    /// lanes) gives, bit for bit, what `affine` gives on the channel alone, which is what the
    /// plain per-channel loop gives on every input (ordinary, tiny, huge, subnormal, zero and
    /// infinite ends; ±0 and NaN weights).
    #[test]
    fn affine_layer_is_affine_per_row_and_channel_bit_for_bit() {
        let pool = samples();
        let mut s = 5_u64;
        let mut next = || lcg(&mut s);
        let unit = |r: u64| (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        let bits = |i: Iv| (i.lo.to_bits(), i.hi.to_bits());
        for trial in 0..3_000 {
            let (n, rows) = (trial % 50, 1 + trial % 3);
            let w: Vec<f64> = (0..n * rows)
                .map(|k| match (trial + k) % 23 {
                    0 => 0.0,
                    1 => -0.0,
                    2 if trial % 7 == 0 => f64::NAN,
                    _ => unit(next()) * 4.0,
                })
                .collect();
            let xs: Vec<Vec<Iv>> = (0..6)
                .map(|_| {
                    (0..n)
                        .map(|_| pool[(next() % pool.len() as u64) as usize])
                        .collect()
                })
                .collect();
            let b: Vec<f64> = (0..rows).map(|_| unit(next())).collect();
            let six: Vec<[Iv; 6]> = (0..n).map(|k| std::array::from_fn(|c| xs[c][k])).collect();
            let l6 = affine_layer(&w, &b, &six);
            let l5 = affine_layer(&w, &b, &first::<5>(&six));
            let l3 = affine_layer(&w, &b, &first::<3>(&six));
            let l1 = affine_layer(&w, &b, &first::<1>(&six));
            assert_eq!(
                (l6.len(), l5.len(), l3.len(), l1.len()),
                (rows, rows, rows, rows)
            );
            for j in 0..rows {
                let wj = &w[j * n..(j + 1) * n];
                for c in 0..6 {
                    let bc = if c == 0 { b[j] } else { 0.0 };
                    let one = affine(wj, &xs[c], bc);
                    let plain = affine_plain(wj, &xs[c], bc);
                    assert_eq!(
                        bits(one),
                        bits(plain),
                        "row {j} channel {c}: {one:?} vs {plain:?}"
                    );
                    assert_eq!(bits(l6[j][c]), bits(one), "row {j} channel {c}");
                    if c < 5 {
                        assert_eq!(bits(l5[j][c]), bits(one), "5: row {j} channel {c}");
                    }
                    if c < 3 {
                        assert_eq!(bits(l3[j][c]), bits(one), "3: row {j} channel {c}");
                    }
                    if c == 0 {
                        assert_eq!(bits(l1[j][0]), bits(one), "1: row {j}");
                    }
                }
            }
        }
    }

    /// The one-bound sum contains the exact sum (rationals) on random rows with
    /// cancellation, tiny, subnormal and huge terms.
    #[test]
    fn affine_contains_the_exact_sum() {
        use rug::Rational;
        let exact = |x: f64| Rational::from_f64(x).unwrap();
        let finite: Vec<Iv> = samples()
            .into_iter()
            .filter(|i| i.lo.is_finite() && i.hi.is_finite() && i.hi.abs().max(i.lo.abs()) < 1e150)
            .collect();
        let mut s = 11_u64;
        let mut next = || lcg(&mut s);
        let unit = |r: u64| (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        for trial in 0..5_000 {
            let n = 1 + trial % 40;
            let w: Vec<f64> = (0..n).map(|_| unit(next()) * 4.0).collect();
            let x: Vec<Iv> = (0..n)
                .map(|_| finite[(next() % finite.len() as u64) as usize])
                .collect();
            let b = unit(next()) * 8.0;
            let ours = affine(&w, &x, b);
            let (mut lo, mut hi) = (exact(b), exact(b));
            for (wk, xk) in w.iter().zip(&x) {
                let (p, q) = (exact(*wk) * exact(xk.lo), exact(*wk) * exact(xk.hi));
                let (a, c) = if p <= q { (p, q) } else { (q, p) };
                lo += a;
                hi += c;
            }
            assert!(
                exact(ours.lo) <= lo && hi <= exact(ours.hi),
                "{w:?} {x:?} {b}: {ours:?}"
            );
        }
        // Products that round in the subnormal range: the (n + 1)η tail is needed.
        let r = affine(&[0.75; 1000], &[Iv::pt(5e-324); 1000], 0.0);
        let sum = exact(0.75) * exact(5e-324) * Rational::from(1000);
        assert!(exact(r.lo) <= sum && sum <= exact(r.hi), "{r:?}");
        // Every sum rounding down by almost half an ulp: each term is 1 plus just under half
        // an ulp of its chain's next sum (the even and the odd terms are two chains). The
        // error is then ≈ n²u/5, a tenth of the bound: a bound a sixteenth as large fails.
        for n in [1000, 4000] {
            let mut chains = [0.0_f64; 2];
            let terms: Vec<f64> = (0..n)
                .map(|k| {
                    let s = &mut chains[k % 2];
                    let ulp = (*s + 1.0).next_up() - (*s + 1.0);
                    let x = 1.0 + (ulp / 2.0 - f64::EPSILON).max(0.0);
                    *s += x;
                    x
                })
                .collect();
            let x: Vec<Iv> = terms.iter().map(|t| Iv::pt(*t)).collect();
            let r = affine(&vec![1.0; n], &x, 0.0);
            let sum = terms.iter().fold(Rational::new(), |s, t| s + exact(*t));
            assert!(exact(r.lo) <= sum && sum <= exact(r.hi), "{n}: {r:?}");
            let err = (sum - exact(chains[0] + chains[1])).abs().to_f64();
            let bound = r.hi - (chains[0] + chains[1]);
            assert!(err > bound / 16.0, "{n}: error {err:e}, bound {bound:e}");
        }
        // Regression (review): a lane that overflows takes the stepwise sum even where the
        // outward step would have made it finite (+∞ steps down to the largest number). Only
        // an inverted interval reaches it (the lower lane overflows, the upper does not).
        let big = Iv {
            lo: 8.988465674311567e307,
            hi: 0.0,
        };
        let r = affine(&[1.0, 1.0], &[big, big], 2.4075e293);
        let stepwise = (Iv::pt(2.4075e293) + big.scale(1.0)) + big.scale(1.0);
        let bits = |i: Iv| (i.lo.to_bits(), i.hi.to_bits());
        assert_eq!(bits(r), bits(stepwise), "{r:?}");
        // An infinite end falls back to the stepwise sum; times a zero weight it is 0.
        let r = affine(&[1.0, -2.0], &[ENTIRE, Iv::pt(1.0)], 0.0);
        assert_eq!((r.lo, r.hi), (f64::NEG_INFINITY, f64::INFINITY));
        let r = affine(&[0.0, 1.0], &[ENTIRE, Iv::pt(1.0)], 0.0);
        assert!(r.lo <= 1.0 && 1.0 <= r.hi && r.hi - r.lo < 1e-15, "{r:?}");
    }

    /// The product by signs is the four-product one bit for bit, on every pair of the
    /// sample intervals (zero, infinite, subnormal and NaN ends included).
    #[test]
    fn products_by_signs_are_the_four_products_bit_for_bit() {
        let four = |x: Iv, y: Iv| {
            let p = [
                prod(x.lo, y.lo),
                prod(x.lo, y.hi),
                prod(x.hi, y.lo),
                prod(x.hi, y.hi),
            ];
            Iv::out(
                p[0].min(p[1]).min(p[2].min(p[3])),
                p[0].max(p[1]).max(p[2].max(p[3])),
            )
        };
        let mut v = samples();
        v.push(Iv {
            lo: f64::NAN,
            hi: 1.0,
        });
        v.push(Iv {
            lo: 0.0,
            hi: f64::NAN,
        });
        let bits = |i: Iv| (i.lo.to_bits(), i.hi.to_bits());
        let mut signed = 0;
        for &x in &v {
            for &y in &v {
                if x.lo == x.hi || y.lo == y.hi {
                    continue; // the scaling paths
                }
                signed += usize::from(x.mul_signed(y).is_some() || y.mul_signed(x).is_some());
                assert_eq!(bits(x * y), bits(four(x, y)), "{x:?} * {y:?}");
            }
        }
        assert!(signed > v.len() * v.len() / 8, "{signed}");
    }

    /// The quotient by signs is the four-quotient one bit for bit, on every pair of the
    /// sample intervals (inverted ones too).
    #[test]
    fn quotients_by_signs_are_the_four_quotients_bit_for_bit() {
        let four = |x: Iv, y: Iv| {
            if !(y.lo > 0.0 || y.hi < 0.0) {
                return ENTIRE;
            }
            let q = [x.lo / y.lo, x.lo / y.hi, x.hi / y.lo, x.hi / y.hi];
            Iv::out(
                q[0].min(q[1]).min(q[2].min(q[3])),
                q[0].max(q[1]).max(q[2].max(q[3])),
            )
        };
        let mut v = samples();
        v.push(Iv { lo: 2.0, hi: 1.0 });
        v.push(Iv {
            lo: 4.67e-117,
            hi: 5.02e-132,
        });
        let bits = |i: Iv| (i.lo.to_bits(), i.hi.to_bits());
        let mut fast = 0;
        for &x in &v {
            for &y in &v {
                fast += usize::from(x.lo >= 0.0 && y.lo > 0.0 && x.hi.is_finite());
                assert_eq!(bits(x / y), bits(four(x, y)), "{x:?} / {y:?}");
            }
        }
        assert!(fast > v.len() * v.len() / 10, "{fast}");
    }

    #[test]
    fn zero_times_infinity_is_zero_and_nan_is_entire() {
        let z = Iv::pt(0.0);
        let u = Iv {
            lo: 1.0,
            hi: f64::INFINITY,
        };
        assert_eq!((z * u).lo, 0.0_f64.next_down());
        assert!((z * u).hi > 0.0 && (z * u).hi < 1e-300);
        assert_eq!(Iv::pt(f64::NAN) + u, ENTIRE);
        assert_eq!(ENTIRE.recip(), ENTIRE);
        assert_eq!(Iv::pt(1.0) / Iv { lo: -1.0, hi: 1.0 }, ENTIRE);
    }
}
