//! Binary64 elementary functions that give the same bits on every platform: `exp`, `ln`,
//! `ln_1p`, `tanh`, `sin`, `cos`, `tan`, `hypot` and `powi`, built from IEEE 754 `+ − × ÷`, fused
//! multiply-add and `sqrt` alone. IEEE 754 rounds each of those correctly, and Rust never
//! contracts or reorders float operations, so the results depend on nothing but the inputs.
//!
//! Why not libm: glibc picks among compiled variants of `exp`, `expm1`, `sin`, `tan`, … by
//! CPU (with FMA or without), changes its algorithms between releases, and other platforms'
//! libms differ again. A float computation that calls libm can so give other bits on
//! another machine. `train` runs thousands of float steps, and the float searches of
//! `certify` choose its counterexamples and witnesses; one different bit changes the
//! network it writes. The float computations of this crate, and of the prover's modules whose
//! results are written (trained weights, witnesses, levels, sample points), use this module:
//! they deny clippy's `disallowed-methods`, which `clippy.toml` sets to libm's functions
//! (docs/determinism.md lists what still calls libm).
//!
//! Not rigorous: each function is within a few ulps of the exact value on the range its
//! documentation names (tested against libm in `tests`), and no bound is claimed or used.
//! Proofs use enclosures ([`crate::elementary`], inari), never these.

/// ln 2 split: the high part has 21 trailing zero bits, so k·LN2_HI is exact for |k| < 2^21.
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

/// e^x. Within 2 ulps for |x| ≤ 709; `inf` above ln(f64::MAX), 0 below the least subnormal's
/// log, NaN for NaN.
pub fn exp(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x > 709.782_712_893_384 {
        return f64::INFINITY;
    }
    if x < -745.133_219_101_941_2 {
        return 0.0;
    }
    // x = k ln 2 + r, |r| ≤ ln 2 / 2 (and a little more from the rounding of k).
    let k = (x * std::f64::consts::LOG2_E).round();
    let r = (x - k * LN2_HI) - k * LN2_LO;
    scale2(exp_poly(r), k as i32)
}

/// p · 2^k for the k of [`exp`] (−1076 ≤ k ≤ 1025): one rounding at most, in the last step.
fn scale2(p: f64, k: i32) -> f64 {
    let pow2 = |e: i32| f64::from_bits(((e + 1023) as u64) << 52);
    if k > 1023 {
        p * pow2(1023) * pow2(k - 1023)
    } else if k >= -1022 {
        p * pow2(k)
    } else {
        // Below the normal range: scale in the normal range first, then round once.
        p * pow2(k + 600) * pow2(-600)
    }
}

/// e^r for |r| ≤ 0.35 by its Taylor polynomial of degree 13 (remainder < 5e-18).
#[inline]
fn exp_poly(r: f64) -> f64 {
    const C: [f64; 14] = inverse_factorials();
    let mut p = C[13];
    for c in C[..13].iter().rev() {
        p = p.mul_add(r, *c);
    }
    p
}

/// 1/n! for n = 0, 1, …, N − 1 (each quotient rounded once, at compile time).
const fn inverse_factorials<const N: usize>() -> [f64; N] {
    let mut t = [0.0; N];
    let mut f = 1.0;
    let mut n = 0;
    while n < N {
        if n > 0 {
            f *= n as f64;
        }
        t[n] = 1.0 / f;
        n += 1;
    }
    t
}

/// e^x − 1 for 0 ≤ x ≤ 1.1 by its Taylor polynomial of degree 18 (remainder < 6e-17).
#[inline]
fn expm1_small(x: f64) -> f64 {
    const INV: [f64; 19] = inverse_factorials();
    let mut s = INV[18];
    for c in INV[1..18].iter().rev() {
        s = s.mul_add(x, *c);
    }
    s * x
}

/// tanh z: z itself below 3.7e-9 (where tanh z = z in binary64), e/(e + 2) with
/// e = e^{2|z|} − 1 below 0.55 (no cancellation), 1 − 2/(e^{2|z|} + 1) below 19.1, ±1
/// above; the sign of z. Within 3 ulps everywhere.
#[inline]
pub fn tanh(z: f64) -> f64 {
    let a = z.abs();
    if a < 3.7e-9 {
        return z;
    }
    if a > 19.1 {
        return z.signum();
    }
    let t = if a < 0.55 {
        let e = expm1_small(2.0 * a);
        e / (e + 2.0)
    } else {
        1.0 - 2.0 / (exp(2.0 * a) + 1.0)
    };
    t.copysign(z)
}

/// [`tanh`] without branches, bit for bit (so that loops over it vectorise and give the
/// same bits as the scalar function): both of [`tanh`]'s forms are computed and one is
/// selected. The large form's e^{2|z|} is [`exp`]'s computation on [1.1, 38.2], where its
/// range checks never fire and its scaling is one multiplication by 2^k. NaN for NaN.
#[inline(always)]
pub fn tanh_branchless(z: f64) -> f64 {
    let a = z.abs();
    let t = if a < 0.55 {
        tanh_small(a)
    } else {
        tanh_large(a)
    };
    // A select, so that NaN stays NaN (every comparison above is false for it).
    let t = if a.is_nan() { a } else { t };
    t.copysign(z)
}

/// [`tanh_branchless`] where |z| < 0.55 (its small form alone), bit for bit; for a run
/// of arguments known to lie there.
#[inline(always)]
pub fn tanh_branchless_small(z: f64) -> f64 {
    tanh_small(z.abs()).copysign(z)
}

/// [`tanh_branchless`] where |z| ≥ 0.55 (its large form alone), bit for bit.
#[inline(always)]
pub fn tanh_branchless_large(z: f64) -> f64 {
    tanh_large(z.abs()).copysign(z)
}

/// tanh a for 0 ≤ a < 0.55 as [`tanh`] computes it: e/(e + 2), e = e^{2a} − 1; a itself
/// below 3.7e-9. Branch-free (the argument is clamped, the cases selected).
#[inline(always)]
fn tanh_small(a: f64) -> f64 {
    let e = expm1_small(2.0 * a.min(0.55));
    let small = e / (e + 2.0);
    if a < 3.7e-9 { a } else { small }
}

/// tanh a for a ≥ 0.55 as [`tanh`] computes it: 1 − 2/(e^{2a} + 1) up to 19.1, 1 above.
/// Branch-free, as [`tanh_small`].
#[inline(always)]
fn tanh_large(a: f64) -> f64 {
    let x = 2.0 * a.clamp(0.55, 19.1);
    let k = (x * std::f64::consts::LOG2_E).round();
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let pow2 = f64::from_bits(((k as i64 + 1023) as u64) << 52);
    let large = 1.0 - 2.0 / (exp_poly(r) * pow2 + 1.0);
    if a > 19.1 { 1.0 } else { large }
}

/// 2·atanh s = ln((1 + s)/(1 − s)) for |s| ≤ 0.25 by its series 2(s + s³/3 + s⁵/5 + …),
/// 16 terms (remainder < 1e-20).
#[inline]
fn atanh2(s: f64) -> f64 {
    const C: [f64; 16] = {
        let mut t = [0.0; 16];
        let mut k = 0;
        while k < 16 {
            t[k] = 1.0 / (2 * k + 3) as f64;
            k += 1;
        }
        t
    };
    let q = s * s;
    let mut p = C[15];
    for c in C[..15].iter().rev() {
        p = p.mul_add(q, *c);
    }
    // 2s + 2s·q·(1/3 + q/5 + …): the leading term exact.
    let t = 2.0 * s;
    t.mul_add(q * p, t)
}

/// ln x. Within 2 ulps for every positive x (subnormals too); −inf at 0, NaN below 0 and
/// for NaN, inf at inf.
pub fn ln(x: f64) -> f64 {
    if x.is_nan() || x < 0.0 {
        return f64::NAN;
    }
    if x == 0.0 {
        return f64::NEG_INFINITY;
    }
    if x == f64::INFINITY {
        return x;
    }
    // x = m·2^e with √½ < m ≤ √2.
    let (x, e0) = if x < f64::MIN_POSITIVE {
        (x * f64::from_bits((1023u64 + 54) << 52), -54)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i32 - 1023 + e0;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    if m > std::f64::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    // m − 1 is exact (Sterbenz); |s| ≤ 0.172.
    let s = (m - 1.0) / (m + 1.0);
    let ef = e as f64;
    ef.mul_add(LN2_HI, ef.mul_add(LN2_LO, atanh2(s)))
}

/// ln(1 + y) for y > −1, accurate for small y (the series in y/(2 + y) below |y| = 0.4).
/// Within 3 ulps; −inf at −1, NaN below −1 and for NaN.
pub fn ln_1p(y: f64) -> f64 {
    if y.is_nan() || y < -1.0 {
        return f64::NAN;
    }
    if y.abs() < f64::EPSILON * f64::EPSILON {
        return y; // ln(1 + y) = y − y²/2 + …: y itself, subnormals included
    }
    if y.abs() < 0.4 {
        // |s| ≤ 0.25.
        atanh2(y / (2.0 + y))
    } else {
        ln(1.0 + y)
    }
}

/// π/2 in four parts, each of the first three with 33 significant bits (fdlibm's), so
/// that k·part is exact for |k| < 2^20.
const PIO2: [f64; 4] = [
    f64::from_bits(0x3FF9_21FB_5440_0000),
    f64::from_bits(0x3DD0_B461_1A60_0000),
    f64::from_bits(0x3BA3_198A_2E00_0000),
    f64::from_bits(0x397B_839A_2520_49C1),
];

/// Past this |x| (|k| ≥ 2^20) the reduction below is not exact: sin, cos and tan are NaN there.
const REDUCE_MAX: f64 = 1.6e6;

/// x = k·π/2 + r with |r| ≤ π/4 (and a little more from the rounding of k), k mod 4, for
/// |x| ≤ [`REDUCE_MAX`]; r is NaN beyond, and for NaN and ±inf. Cody and Waite's reduction:
/// r is within an ulp of the exact remainder (k·part is exact for |k| < 2^20).
#[inline]
fn reduce(x: f64) -> (u32, f64) {
    if x.abs() <= std::f64::consts::FRAC_PI_4 {
        return (0, x);
    }
    if x.is_nan() || x.abs() > REDUCE_MAX {
        return (0, f64::NAN);
    }
    let k = (x * std::f64::consts::FRAC_2_PI).round();
    let r = (((x - k * PIO2[0]) - k * PIO2[1]) - k * PIO2[2]) - k * PIO2[3];
    ((k as i64 & 3) as u32, r)
}

/// The coefficients ±1/n! of a sine or cosine series after its leading terms, for Horner's
/// rule in z = r²: the highest first, n = top, top − 2, …, low, the sign of rⁿ's term
/// (− where n ≡ minus (mod 4)). Computed at compile time, so that the kernels' loops run over
/// constants and unroll.
const fn series<const N: usize, const K: usize>(top: usize, minus: usize) -> [f64; K] {
    let f: [f64; N] = inverse_factorials();
    let mut c = [0.0; K];
    let mut i = 0;
    while i < K {
        let n = top - 2 * i;
        c[i] = if n % 4 == minus { -f[n] } else { f[n] };
        i += 1;
    }
    c
}

/// sin r for |r| ≤ 0.8 by its Taylor polynomial of degree 21 (remainder < 1e-24).
#[inline]
fn sin_kernel(r: f64) -> f64 {
    // 1/21!, −1/19!, …, −1/3!: p = −1/3! + z/5! − z²/7! + … + z⁹/21!
    const C: [f64; 10] = series::<22, 10>(21, 3);
    if r == 0.0 {
        return r; // ±0 keeps its sign
    }
    let z = r * r;
    let mut p = C[0];
    for c in &C[1..] {
        p = p.mul_add(z, *c);
    }
    (r * z).mul_add(p, r)
}

/// cos r for |r| ≤ 0.8 by its Taylor polynomial of degree 22 (remainder < 1e-24).
#[inline]
fn cos_kernel(r: f64) -> f64 {
    // −1/22!, 1/20!, …, 1/4!: p = 1/4! − z/6! + … − z⁹/22!
    const C: [f64; 10] = series::<23, 10>(22, 2);
    let z = r * r;
    let mut p = C[0];
    for c in &C[1..] {
        p = p.mul_add(z, *c);
    }
    // 1 − (z/2 − z²·p).
    1.0 - (0.5 * z - (z * z) * p)
}

/// sin x. Within 2.5 ulps for |x| ≤ 1.6e6 (an absolute 2e-16 near its zeros); NaN for NaN,
/// ±inf and |x| > 1.6e6 (no exact reduction there).
pub fn sin(x: f64) -> f64 {
    let (k, r) = reduce(x);
    quadrant(k, r)
}

/// cos x, as [`sin`]: cos x = sin(x + π/2), one quadrant on.
pub fn cos(x: f64) -> f64 {
    let (k, r) = reduce(x);
    quadrant(k + 1, r)
}

/// (sin x, cos x) with one reduction.
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (k, r) = reduce(x);
    (quadrant(k, r), quadrant(k + 1, r))
}

/// sin(k·π/2 + r), from the kernel the quadrant k (mod 4) calls for.
#[inline]
fn quadrant(k: u32, r: f64) -> f64 {
    match k & 3 {
        0 => sin_kernel(r),
        1 => cos_kernel(r),
        2 => -sin_kernel(r),
        _ => -cos_kernel(r),
    }
}

/// tan x = sin x / cos x. Within 4 ulps for |x| ≤ 1.6e6; NaN beyond, as [`sin`].
pub fn tan(x: f64) -> f64 {
    let (s, c) = sin_cos(x);
    s / c
}

/// xⁿ by binary powering: the multiplications of compiler-builtins' `__powidf2`, to which
/// `f64::powi` usually compiles, so the bits are those of `powi` here, fixed (`powi`'s own
/// precision is unspecified: the compiler may expand it otherwise).
pub fn powi(x: f64, n: i32) -> f64 {
    let (mut a, mut k, mut r) = (x, n.unsigned_abs(), 1.0);
    loop {
        if k & 1 != 0 {
            r *= a;
        }
        k >>= 1;
        if k == 0 {
            break;
        }
        a *= a;
    }
    if n < 0 { 1.0 / r } else { r }
}

/// √(a² + b²) without overflow or underflow in between: inf if either is infinite, else
/// NaN if either is NaN. Within 1.5 ulps (1.12 measured against MPFR).
pub fn hypot(a: f64, b: f64) -> f64 {
    let (a, b) = (a.abs(), b.abs());
    if a == f64::INFINITY || b == f64::INFINITY {
        return f64::INFINITY;
    }
    if a.is_nan() || b.is_nan() {
        return f64::NAN;
    }
    let m = a.max(b);
    let pow2 = |e: i32| f64::from_bits(((e + 1023) as u64) << 52);
    let (up, down) = if m > pow2(500) {
        (pow2(-600), pow2(600))
    } else if m < pow2(-500) {
        (pow2(600), pow2(-600))
    } else {
        (1.0, 1.0)
    };
    let (a, b) = (a * up, b * up);
    a.mul_add(a, b * b).sqrt() * down
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // libm is the reference here
mod tests;
