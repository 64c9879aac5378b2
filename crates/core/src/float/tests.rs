//! Each function against libm (within 1 ulp itself) on dense sweeps and at the edges.

use super::*;

/// |a − b| in units of the last place of b (or of the smallest normal near 0).
fn ulps(a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    let ulp = f64::from_bits(b.abs().max(f64::MIN_POSITIVE).to_bits() + 1)
        - b.abs().max(f64::MIN_POSITIVE);
    (a - b).abs() / ulp
}

/// Points from `lo` to `hi` in `n` steps, with an irrational-looking stride.
fn sweep(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..=n).map(move |i| lo + (hi - lo) * (i as f64 * 0.618_033_988_749_895).fract())
}

fn worst(f: impl Fn(f64) -> f64, g: impl Fn(f64) -> f64, xs: impl Iterator<Item = f64>) -> f64 {
    xs.map(|x| ulps(f(x), g(x))).fold(0.0, f64::max)
}

#[test]
fn exp_is_within_two_ulps() {
    assert!(worst(exp, f64::exp, sweep(-708.0, 709.0, 200_000)) <= 2.0);
    assert!(worst(exp, f64::exp, sweep(-1.0, 1.0, 200_000)) <= 2.0);
    // Subnormal results: an absolute error of a few of the least subnormals.
    for x in [-709.5, -720.0, -740.0, -745.0] {
        assert!((exp(x) - x.exp()).abs() <= 4.0 * 5e-324, "{x}");
    }
    assert_eq!(exp(0.0), 1.0);
    assert_eq!(exp(710.0), f64::INFINITY);
    assert_eq!(exp(f64::INFINITY), f64::INFINITY);
    assert_eq!(exp(-746.0), 0.0);
    assert_eq!(exp(f64::NEG_INFINITY), 0.0);
    assert!(exp(f64::NAN).is_nan());
}

#[test]
fn ln_is_within_two_ulps_and_ln_1p_within_three() {
    assert!(worst(ln, f64::ln, sweep(1e-300, 1e300, 100_000)) <= 2.0);
    assert!(worst(ln, f64::ln, sweep(0.5, 2.0, 200_000)) <= 2.0);
    assert!(worst(ln, f64::ln, sweep(1e-320, 1e-308, 10_000)) <= 2.0);
    assert!(worst(ln_1p, f64::ln_1p, sweep(-0.999, 10.0, 200_000)) <= 3.0);
    assert!(worst(ln_1p, f64::ln_1p, sweep(-1e-6, 1e-6, 100_000)) <= 3.0);
    assert_eq!(ln(1.0), 0.0);
    assert_eq!(ln(0.0), f64::NEG_INFINITY);
    assert_eq!(ln(f64::INFINITY), f64::INFINITY);
    assert!(ln(-1.0).is_nan() && ln(f64::NAN).is_nan());
    assert_eq!(ln_1p(0.0), 0.0);
    assert_eq!(ln_1p(-1.0), f64::NEG_INFINITY);
    assert!(ln_1p(-2.0).is_nan() && ln_1p(f64::NAN).is_nan());
}

#[test]
fn tanh_is_within_three_ulps() {
    assert!(worst(tanh, f64::tanh, sweep(-25.0, 25.0, 400_000)) <= 3.0);
    assert!(worst(tanh, f64::tanh, sweep(-1e-6, 1e-6, 10_000)) <= 3.0);
    for x in [1e-10, 3.7e-9, 0.549_999, 0.55, 19.1, 19.2, 1e300] {
        assert!(ulps(tanh(x), x.tanh()) <= 3.0, "{x}");
        assert_eq!(tanh(-x), -tanh(x));
    }
    assert_eq!(tanh(f64::INFINITY), 1.0);
    assert!(tanh(f64::NAN).is_nan());
}

#[test]
fn sin_cos_and_tan_are_within_a_few_ulps() {
    // Near the zeros of sin and cos the ulp of the result is tiny: compare absolutely there.
    let close = |a: f64, b: f64| ulps(a, b) <= 2.0 || (a - b).abs() <= 2e-16;
    for x in sweep(-1e6, 1e6, 400_000).chain(sweep(-7.0, 7.0, 400_000)) {
        assert!(close(sin(x), x.sin()), "sin {x}: {} {}", sin(x), x.sin());
        assert!(close(cos(x), x.cos()), "cos {x}: {} {}", cos(x), x.cos());
        assert_eq!(sin_cos(x), (sin(x), cos(x)));
        let t = x.tan();
        assert!(
            ulps(tan(x), t) <= 4.0 || (tan(x) - t).abs() <= 4e-16 * (1.0 + t * t),
            "tan {x}"
        );
    }
    assert!(worst(sin, f64::sin, sweep(-1e-8, 1e-8, 10_000)) <= 1.0);
    assert_eq!(sin(0.0), 0.0);
    assert_eq!(cos(0.0), 1.0);
    assert!(
        sin(f64::INFINITY).is_nan() && cos(f64::NAN).is_nan() && tan(f64::NEG_INFINITY).is_nan()
    );
}

#[test]
fn hypot_is_within_one_ulp_and_never_overflows_in_between() {
    let pairs = sweep(-10.0, 10.0, 100_000).zip(sweep(-3.0, 30.0, 100_000).skip(7));
    for (a, b) in pairs {
        assert!(ulps(hypot(a, b), a.hypot(b)) <= 1.0, "{a} {b}");
    }
    assert_eq!(hypot(3e300, 4e300), 5e300);
    assert_eq!(hypot(3e-310, 4e-310), 5e-310);
    assert_eq!(hypot(0.0, -0.0), 0.0);
    assert_eq!(hypot(f64::NAN, f64::INFINITY), f64::INFINITY);
    assert!(hypot(f64::NAN, 1.0).is_nan());
}

#[test]
fn powi_is_powi() {
    for x in [0.9, 0.999, -1.5, 2.0, 1e-3, 7.25, 0.0, -0.0] {
        for n in [-7, -1, 0, 1, 2, 3, 10, 37, 1000, 4096] {
            let (a, b) = (powi(x, n), x.powi(n));
            assert!(a == b || (a.is_nan() && b.is_nan()), "{x}^{n}: {a} {b}");
        }
    }
}

/// Points spread evenly over the exponents: every binade from the least subnormal to the
/// largest float, four per binade.
fn binades() -> impl Iterator<Item = f64> {
    (0..2046u64 * 4).map(|i| f64::from_bits(((i / 4) << 52) | ((i % 4) * 0x3_FFFF_FFFF_FFFF + 1)))
}

#[test]
fn ln_is_within_two_ulps_in_every_binade() {
    assert!(worst(ln, f64::ln, binades()) <= 2.0);
    assert!(worst(ln_1p, f64::ln_1p, binades().take(4000)) <= 3.0);
    assert_eq!(ln_1p(5e-324), 5e-324);
    assert_eq!(ln_1p(-1e-40), -1e-40);
}

#[test]
fn signed_zeros_huge_arguments_and_nan_are_kept_apart() {
    assert!(sin(-0.0).is_sign_negative() && tan(-0.0).is_sign_negative());
    assert!(sin_cos(-0.0).0.is_sign_negative());
    assert!(tanh(-0.0).is_sign_negative());
    // No exact reduction past 1.6e6: NaN, not a wrong number.
    for x in [1.7e6, -2e7, 1e20, 1e300] {
        assert!(sin(x).is_nan() && cos(x).is_nan() && tan(x).is_nan(), "{x}");
    }
    assert!(!sin(1.6e6).is_nan());
    assert!(tanh_branchless(f64::NAN).is_nan());
}

/// The bits of `tanh` itself: at and around each of its thresholds, over a dense sweep, on
/// random bit patterns (NaNs, infinities, subnormals and signed zeros among them).
#[test]
fn tanh_branchless_gives_the_bits_of_tanh() {
    // And each one-form function on its own side of 0.55 (batch.rs's runs of arguments).
    let same = |z: f64| {
        let (a, b) = (tanh_branchless(z), tanh(z));
        assert!(
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            "{z:e}: {a:e} against {b:e}"
        );
        let one = if z.abs() < 0.55 {
            tanh_branchless_small(z)
        } else if z.abs() >= 0.55 {
            tanh_branchless_large(z)
        } else {
            return; // NaN: neither side
        };
        assert_eq!(
            one.to_bits(),
            b.to_bits(),
            "{z:e}: one form {one:e} against {b:e}"
        );
    };
    for t in [
        0.0,
        3.7e-9,
        0.55,
        19.1,
        1.0,
        f64::MAX,
        f64::INFINITY,
        f64::MIN_POSITIVE,
    ] {
        let mut up = t;
        let mut down = t;
        for _ in 0..1000 {
            for z in [up, down, -up, -down] {
                same(z);
            }
            up = up.next_up();
            down = down.next_down();
        }
    }
    sweep(-25.0, 25.0, 1_000_000).for_each(same);
    sweep(-1e-8, 1e-8, 100_000).for_each(same);
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    for _ in 0..1_000_000 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        same(f64::from_bits(x));
        // Exponents near 1 (|z| from 2^-32 to 2^8), where the forms are chosen.
        same(f64::from_bits(
            (x & 0x800f_ffff_ffff_ffff) | ((991 + (x >> 52) % 40) << 52),
        ));
    }
}

/// Regression (the kernels' Horner loops ran over `step_by` with a sign test per term and
/// did not unroll: 230 instructions a sine): the constant coefficient tables give the bits
/// of the series as first written, term by term, on the kernels' whole range.
#[test]
fn the_unrolled_kernels_give_the_bits_of_the_series() {
    fn sin_series(r: f64) -> f64 {
        const F: [f64; 22] = inverse_factorials();
        if r == 0.0 {
            return r;
        }
        let z = r * r;
        let mut p = F[21];
        for n in (3..=19).rev().step_by(2) {
            let c = if n % 4 == 3 { -F[n] } else { F[n] };
            p = p.mul_add(z, c);
        }
        (r * z).mul_add(p, r)
    }
    fn cos_series(r: f64) -> f64 {
        const F: [f64; 23] = inverse_factorials();
        let z = r * r;
        let mut p = -F[22];
        for n in (4..=20).rev().step_by(2) {
            let c = if n % 4 == 0 { F[n] } else { -F[n] };
            p = p.mul_add(z, c);
        }
        1.0 - (0.5 * z - (z * z) * p)
    }
    let edges = [
        0.0,
        -0.0,
        1e-300,
        5e-324,
        0.8,
        -0.8,
        std::f64::consts::FRAC_PI_4,
    ];
    for r in sweep(-0.8, 0.8, 400_000).chain(edges) {
        assert_eq!(
            sin_kernel(r).to_bits(),
            sin_series(r).to_bits(),
            "sin {r:e}"
        );
        assert_eq!(
            cos_kernel(r).to_bits(),
            cos_series(r).to_bits(),
            "cos {r:e}"
        );
    }
}
