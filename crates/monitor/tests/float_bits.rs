//! `clfcert_core::float` gives the same bits on every target: a digest of its results over
//! fixed sweeps, committed here, and checked on x86-64 by `cargo test` and on aarch64 under
//! qemu by scripts/aarch64.sh (this crate's tests are the ones cross-built there). `train`
//! and the float searches rely on it (docs/determinism.md).

use clfcert_core::float;

/// FNV-1a over the bits of every result.
fn digest(values: impl Iterator<Item = f64>) -> u64 {
    values.fold(0xcbf2_9ce4_8422_2325, |h, v| {
        v.to_bits().to_le_bytes().iter().fold(h, |h, b| {
            (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        })
    })
}

/// 20,001 points from `lo` to `hi`, unevenly spaced.
fn sweep(lo: f64, hi: f64) -> impl Iterator<Item = f64> {
    (0..=20_000).map(move |i| lo + (hi - lo) * (i as f64 * 0.618_033_988_749_895).fract())
}

/// Four points in every binade, from the least subnormal to the largest float.
fn binades() -> impl Iterator<Item = f64> {
    (0..2046u64 * 4).map(|i| f64::from_bits(((i / 4) << 52) | ((i % 4) * 0x3_FFFF_FFFF_FFFF + 1)))
}

#[test]
fn float_functions_give_the_committed_bits() {
    let all = sweep(-30.0, 30.0)
        .flat_map(|x| {
            let (s, c) = float::sin_cos(x);
            [
                float::tanh(x),
                float::tanh_branchless(x),
                float::exp(x),
                s,
                c,
                float::tan(x),
            ]
        })
        .chain(sweep(-745.0, 709.0).map(float::exp))
        .chain(sweep(1e-310, 1e3).map(float::ln))
        .chain(sweep(-0.999, 3.0).map(float::ln_1p))
        .chain(sweep(-1e5, 1e5).flat_map(|x| [float::sin(x), float::cos(x)]))
        .chain(sweep(-5.0, 5.0).map(|x| float::hypot(x, 1.0 - x * x)))
        .chain(binades().flat_map(|x| [float::ln(x), float::ln_1p(x)]))
        .chain(sweep(0.5, 1.5).map(|x| float::powi(x, 137)));
    assert_eq!(
        digest(all),
        0xcfab78e51033bf44,
        "float's bits changed (or differ on this target)"
    );
}
