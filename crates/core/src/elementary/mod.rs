//! Sound point enclosures of tanh, softplus, the logistic function, sin and cos, built only
//! from IEEE-754 binary64 `+`, `−`, `×` in round-to-nearest and committed tables.
//!
//! Why not libm or MPFR: libm's functions are not correctly rounded and differ by platform,
//! so no error bound can be stated for them; MPFR (inari's `tanh`) is rigorous but costs
//! about 2 µs a call, a thousand times a fused multiply-add. The branch-and-bound prover
//! and the runtime monitor evaluate millions of activations, so they use these enclosures;
//! the independent checker (`clfcert-check`) has its own, derived apart (series of expm1,
//! an addition formula on its own grid, and MPFR), so one bug cannot hit both.
//!
//! # The method (proof in `docs/soundness.md`, section "Elementary functions")
//! For f ∈ {tanh, softplus, sin, cos} and a grid g_i = i·h (h a power of two), the table
//! holds f(g_i) correctly rounded. For x, take the nearest grid point g (|x − g| ≤ h/2;
//! x − g is computed exactly by Sterbenz's lemma) and evaluate the degree-4 Taylor
//! polynomial at g in Horner form; its coefficients follow from f(g) by exact identities
//! (tanh′ = 1 − tanh², softplus′ = logistic, …). The result is within
//!
//!   E = M₅ (h/2)⁵ / 5!  +  (rounding of the coefficients and of Horner's scheme)
//!
//! of f(x), where M₅ bounds |f⁽⁵⁾| on ℝ. Each function below returns `(p − E, p + E)`
//! with E a constant that exceeds that total, so the pair encloses the exact value. The
//! tests compare both the tables and the enclosures against MPFR at 256 bits.
//!
//! Requirements: binary64 arithmetic in round-to-nearest without flush-to-zero (checked by
//! [`arithmetic_is_ieee`]); nothing else about the platform.

mod tables;

/// 2⁻⁵³, the unit roundoff of binary64.
const U: f64 = 1.1102230246251565e-16;

/// Enclosure radius of [`tanh`] on |x| < 19: truncation 16·(1/128)⁵/120 = 3.881e-12, stored
/// value ≤ u, coefficient and Horner rounding ≤ γ₈·Σ|c_k||δ|ᵏ ≤ 9.0e-16, final ± ≤ u.
const E_TANH: f64 = 3.9e-12;
/// Enclosure radius of [`softplus`] on 0 ≤ x ≤ 36: truncation 0.13·(1/64)⁵/120 = 1.01e-12
/// (|softplus⁽⁵⁾| = |logistic⁗| ≤ 0.1277); rounding ≤ γ₈·37 + 37u < 3.8e-14.
const E_SOFTPLUS: f64 = 1.06e-12;
/// Enclosure radius of `sin` and `cos` on |x| ≤ 4: truncation (1/128)⁵/120 = 2.43e-13,
/// rounding of coefficients and Horner ≤ 1.2e-15.
const E_TRIG: f64 = 2.46e-13;

/// Largest |x| the trigonometric tables cover.
pub const TRIG_DOMAIN: f64 = 4.0;

/// π/2 enclosed: `PI_2_LO < π/2 < PI_2_HI` (the binary64 neighbours of π/2; written out,
/// not taken from `std::f64::consts`, because which side of π each lies on matters).
#[allow(clippy::approx_constant)]
pub const PI_2_LO: f64 = 1.5707963267948966;
pub const PI_2_HI: f64 = 1.5707963267948968;
/// π enclosed: `PI_LO < π < PI_HI`.
#[allow(clippy::approx_constant)]
pub const PI_LO: f64 = 3.141592653589793;
pub const PI_HI: f64 = 3.1415926535897936;

/// Rounds `(lo, hi)` one ulp outward. Used where a correctly rounded operation's exact
/// result must be enclosed: the exact value lies within half an ulp of the rounded one.
#[inline]
pub fn widen(lo: f64, hi: f64) -> (f64, f64) {
    (crate::arith::ivl::down(lo), crate::arith::ivl::up(hi))
}

/// Degree-4 Horner evaluation c0 + δ(c1 + δ(c2 + δ(c3 + δ c4))).
#[inline(always)]
fn horner4(c: [f64; 5], d: f64) -> f64 {
    c[0] + d * (c[1] + d * (c[2] + d * (c[3] + d * c[4])))
}

/// Enclosure of tanh(x) for x ≥ 0 (finite).
#[inline]
fn tanh_nonneg(a: f64) -> (f64, f64) {
    if a >= 19.0 {
        // 1 − tanh(a) = 2/(e^{2a} + 1) < 2e^{−38} < 6.3e−17 < 2⁻⁵³.
        return (1.0 - U, 1.0);
    }
    let i = (a * 64.0).round() as usize; // ≤ 1216
    let d = a - (i as f64) * (1.0 / 64.0); // exact (Sterbenz), |d| ≤ 1/128
    let t = tables::TANH[i];
    let s = 1.0 - t * t; // tanh′ = 1 − t²
    let t2 = t * t;
    // Taylor coefficients p_k(t)/k! with tanh⁽ᵏ⁾ = p_k(tanh): p2 = −2t(1−t²),
    // p3 = (1−t²)(6t²−2), p4 = t(1−t²)(16−24t²), |p5| ≤ 16.
    let c = [t, s, -t * s, s * (t2 - 1.0 / 3.0), t * s * (2.0 / 3.0 - t2)];
    let p = horner4(c, d);
    ((p - E_TANH).max(-1.0), (p + E_TANH).min(1.0))
}

/// Enclosure `(lo, hi)` of tanh(x): lo ≤ tanh(x) ≤ hi. NaN gives (−1, 1).
#[inline]
pub fn tanh(x: f64) -> (f64, f64) {
    if x.is_nan() {
        return (-1.0, 1.0);
    }
    if x >= 0.0 {
        tanh_nonneg(x)
    } else {
        let (lo, hi) = tanh_nonneg(-x);
        (-hi, -lo)
    }
}

/// Enclosure of softplus(a) = ln(1 + eᵃ) for a ≥ 0 (finite).
#[inline]
fn softplus_nonneg(a: f64) -> (f64, f64) {
    if a > 36.0 {
        // softplus(a) = a + ln(1 + e^{−a}) ∈ [a, a + e^{−36}] and e^{−36} < 2.4e−16 < ulp(a)/2.
        return (a, a.next_up());
    }
    let i = (a * 32.0).round() as usize; // ≤ 1152
    let d = a - (i as f64) * (1.0 / 32.0); // exact, |d| ≤ 1/64
    let s = tables::LOGISTIC[i];
    let s1 = s * (1.0 - s); // logistic′
    // softplus^(k+1) = logistic^(k): q1 = s(1−s), q2 = q1(1−2s), q3 = q1(1−6s+6s²).
    let c = [
        tables::SOFTPLUS[i],
        s,
        s1 * 0.5,
        s1 * (1.0 - 2.0 * s) * (1.0 / 6.0),
        s1 * (1.0 - 6.0 * s + 6.0 * s * s) * (1.0 / 24.0),
    ];
    let p = horner4(c, d);
    (p - E_SOFTPLUS, p + E_SOFTPLUS)
}

/// Enclosure of softplus(x) = ln(1 + eˣ). NaN gives (0, ∞).
#[inline]
pub fn softplus(x: f64) -> (f64, f64) {
    if x.is_nan() {
        return (0.0, f64::INFINITY);
    }
    if x >= 0.0 {
        softplus_nonneg(x)
    } else if x < -36.0 {
        // 0 < softplus(x) < eˣ < e^{−36} < 2.4e−16.
        (0.0, 2.4e-16)
    } else {
        // softplus(x) = softplus(−x) + x; the subtraction is widened by one ulp.
        let (lo, hi) = softplus_nonneg(-x);
        let (lo, hi) = widen(lo + x, hi + x);
        (lo.max(0.0), hi)
    }
}

/// Enclosure of the logistic function 1/(1 + e⁻ˣ) = (1 + tanh(x/2))/2.
#[inline]
pub fn logistic(x: f64) -> (f64, f64) {
    let (tl, th) = tanh(x * 0.5); // x/2 is exact unless it underflows; tanh is then ≈ 0 anyway
    let (lo, hi) = widen((1.0 + tl) * 0.5, (1.0 + th) * 0.5);
    (lo.max(0.0), hi.min(1.0))
}

/// Taylor coefficients of sin around grid point i/64 (s = sin g, c = cos g).
#[inline]
fn sin_coeffs(s: f64, c: f64) -> [f64; 5] {
    [s, c, -0.5 * s, c * (-1.0 / 6.0), s * (1.0 / 24.0)]
}

/// Enclosure of sin(a) and cos(a) for 0 ≤ a ≤ 4.
#[inline]
fn sincos_nonneg(a: f64) -> ((f64, f64), (f64, f64)) {
    let i = (a * 64.0).round() as usize; // ≤ 256
    let d = a - (i as f64) * (1.0 / 64.0);
    let (s, c) = (tables::SIN[i], tables::COS[i]);
    let ps = horner4(sin_coeffs(s, c), d);
    // cos(g + d) = c − s d − c d²/2 + s d³/6 + c d⁴/24: the sin expansion with (c, −s).
    let pc = horner4(sin_coeffs(c, -s), d);
    (
        ((ps - E_TRIG).max(-1.0), (ps + E_TRIG).min(1.0)),
        ((pc - E_TRIG).max(-1.0), (pc + E_TRIG).min(1.0)),
    )
}

/// Enclosures of (sin x, cos x) for |x| ≤ [`TRIG_DOMAIN`]; `None` outside it (callers fall
/// back to [−1, 1], which is always sound).
#[inline]
pub fn sin_cos(x: f64) -> Option<((f64, f64), (f64, f64))> {
    if x.is_nan() || x.abs() > TRIG_DOMAIN {
        return None;
    }
    if x >= 0.0 {
        Some(sincos_nonneg(x))
    } else {
        let ((sl, sh), c) = sincos_nonneg(-x);
        Some(((-sh, -sl), c))
    }
}

/// Enclosure of sin over the interval [lo, hi] (lo ≤ hi).
#[inline]
pub fn sin_interval(lo: f64, hi: f64) -> (f64, f64) {
    match (sin_cos(lo), sin_cos(hi)) {
        (Some((a, _)), Some((b, _))) => {
            // sin is monotone between its critical points ±π/2 (the next, ±3π/2, lie
            // outside [−4, 4]); add the extreme value of every critical point possibly inside.
            let mut r = (a.0.min(b.0), a.1.max(b.1));
            if lo <= PI_2_HI && hi >= PI_2_LO {
                r.1 = 1.0;
            }
            if lo <= -PI_2_LO && hi >= -PI_2_HI {
                r.0 = -1.0;
            }
            r
        }
        _ => (-1.0, 1.0),
    }
}

/// Enclosure of cos over the interval [lo, hi] (lo ≤ hi).
#[inline]
pub fn cos_interval(lo: f64, hi: f64) -> (f64, f64) {
    match (sin_cos(lo), sin_cos(hi)) {
        (Some((_, a)), Some((_, b))) => {
            // Critical points of cos in [−4, 4]: 0 (max) and ±π (min).
            let mut r = (a.0.min(b.0), a.1.max(b.1));
            if lo <= 0.0 && hi >= 0.0 {
                r.1 = 1.0;
            }
            if (lo <= PI_HI && hi >= PI_LO) || (lo <= -PI_LO && hi >= -PI_HI) {
                r.0 = -1.0;
            }
            r
        }
        _ => (-1.0, 1.0),
    }
}

/// A lower bound of tan(x) for 0 < x < π/2, from the sin and cos enclosures.
/// Returns 0 (a valid but useless bound) outside the tables' domain.
#[inline]
pub fn tan_lower(x: f64) -> f64 {
    match sin_cos(x) {
        Some(((sl, _), (_, ch))) if sl > 0.0 && ch > 0.0 => (sl / ch).next_down().max(0.0),
        _ => 0.0,
    }
}

/// An upper bound of tan(x) for 0 ≤ x < π/2; +∞ when cos x cannot be bounded away from 0.
#[inline]
pub fn tan_upper(x: f64) -> f64 {
    match sin_cos(x) {
        Some(((_, sh), (cl, _))) if cl > 0.0 => (sh / cl).next_up(),
        _ => f64::INFINITY,
    }
}

/// Enclosure of tan over [lo, hi] ⊂ (−π/2, π/2) (tan is increasing there).
#[inline]
pub fn tan_interval(lo: f64, hi: f64) -> (f64, f64) {
    let low = |x: f64| {
        if x >= 0.0 {
            tan_lower(x)
        } else {
            -tan_upper(-x)
        }
    };
    let high = |x: f64| {
        if x >= 0.0 {
            tan_upper(x)
        } else {
            -tan_lower(-x)
        }
    };
    (low(lo), high(hi))
}

/// Checks the arithmetic these enclosures assume: binary64 with round-to-nearest-even and
/// gradual underflow (no flush-to-zero). The operands pass through `black_box` so the
/// compiler cannot fold them.
#[inline]
pub fn arithmetic_is_ieee() -> bool {
    use std::hint::black_box;
    let one = black_box(1.0f64);
    let tiny = black_box(f64::MIN_POSITIVE);
    // Round to nearest even: 1 + u/2·(1+ε) rounds up, 1 + u ties to even (1).
    let rn = one + black_box(U) == 1.0 && one + black_box(U * 1.5) == 1.0 + 2.0 * U;
    let rn_down = -one - black_box(U * 1.5) == -1.0 - 2.0 * U;
    // Subnormals: MIN_POSITIVE / 2 is a nonzero subnormal unless flushed.
    let subnormal = tiny / black_box(2.0) != 0.0 && (tiny / 2.0) * 2.0 == tiny;
    // A fused multiply-add rounds once (`arith::dot` rests on it): (1 + 2u)(1 − 2u) − 1 is
    // exactly −4u², which a separately rounded product (1 exactly) would lose.
    let e = black_box(2.0 * U);
    let fused = (one + e).mul_add(one - e, -1.0) == -(e * e);
    rn && rn_down && subnormal && fused
}

#[cfg(test)]
mod tests;
