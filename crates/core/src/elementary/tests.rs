//! The elementary enclosures against MPFR at 256 bits.
use super::*;
use rug::Float;
use std::cmp::Ordering;

const PREC: u32 = 256;

fn exact(f: &str, x: f64) -> Float {
    let x = Float::with_val(PREC, x);
    match f {
        "tanh" => x.tanh(),
        "softplus" => (x.exp() + 1u32).ln(),
        "logistic" => Float::with_val(PREC, 1u32) / ((-x).exp() + 1u32),
        "sin" => x.sin(),
        "cos" => x.cos(),
        _ => unreachable!(),
    }
}

fn encl(f: &str, x: f64) -> (f64, f64) {
    match f {
        "tanh" => tanh(x),
        "softplus" => softplus(x),
        "logistic" => logistic(x),
        "sin" => sin_cos(x).unwrap().0,
        "cos" => sin_cos(x).unwrap().1,
        _ => unreachable!(),
    }
}

fn assert_encloses(f: &str, x: f64) {
    let (lo, hi) = encl(f, x);
    let e = exact(f, x);
    assert!(
        e.partial_cmp(&lo) != Some(Ordering::Less) && e.partial_cmp(&hi) != Some(Ordering::Greater),
        "{f}({x:e}) = {} not in [{lo:e}, {hi:e}]",
        e.to_f64()
    );
    assert!(
        hi - lo <= 1e-11 || f == "softplus" && x > 36.0,
        "{f}({x}) too wide: {}",
        hi - lo
    );
}

/// A deterministic stream of test points (splitmix64).
fn points(seed: u64, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|_| {
            s = s.wrapping_add(0x9E3779B97F4A7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

#[test]
fn tables_are_correctly_rounded() {
    let check = |name: &str, t: &[f64], log2: u32, f: &str| {
        for (i, &v) in t.iter().enumerate() {
            let g = (Float::with_val(PREC, i) >> log2).to_f64(); // exact: i/2^k
            assert_eq!(exact(f, g).to_f64(), v, "{name}[{i}]");
        }
    };
    check("TANH", &tables::TANH, 6, "tanh");
    check("SOFTPLUS", &tables::SOFTPLUS, 5, "softplus");
    check("LOGISTIC", &tables::LOGISTIC, 5, "logistic");
    check("SIN", &tables::SIN, 6, "sin");
    check("COS", &tables::COS, 6, "cos");
}

#[test]
fn enclosures_contain_the_exact_values() {
    for f in ["tanh", "softplus", "logistic"] {
        for x in points(1, 20_000, -45.0, 45.0) {
            assert_encloses(f, x);
        }
        for x in points(2, 5_000, -1e-3, 1e-3) {
            assert_encloses(f, x);
        }
        // Grid midpoints (largest |δ|) and the switch-over points.
        for i in -2500..2500 {
            assert_encloses(f, (i as f64 + 0.5) / 64.0);
            assert_encloses(f, (i as f64 + 0.5) / 32.0);
        }
        for x in [
            0.0, -0.0, 19.0, 18.999999, 19.0000001, 36.0, 36.0000001, -36.0, 5e-324, -5e-324,
        ] {
            assert_encloses(f, x);
        }
    }
    for f in ["sin", "cos"] {
        for x in points(3, 20_000, -4.0, 4.0) {
            assert_encloses(f, x);
        }
        for i in -256..256 {
            assert_encloses(f, (i as f64 + 0.5) / 64.0);
        }
        for x in [0.0, 4.0, -4.0, PI_2_LO, PI_2_HI, PI_LO, -PI_HI] {
            assert_encloses(f, x);
        }
    }
}

#[test]
fn interval_trigonometry_contains_interior_points() {
    let ends = points(4, 4000, -4.0, 4.0);
    for w in ends.chunks(2) {
        let (a, b) = (w[0].min(w[1]), w[0].max(w[1]));
        let (sl, sh) = sin_interval(a, b);
        let (cl, ch) = cos_interval(a, b);
        for x in points(a.to_bits(), 20, a, b) {
            let s = Float::with_val(PREC, x).sin();
            let c = Float::with_val(PREC, x).cos();
            assert!(s >= sl && s <= sh, "sin({x}) outside sin([{a}, {b}])");
            assert!(c >= cl && c <= ch, "cos({x}) outside cos([{a}, {b}])");
        }
    }
    assert_eq!(sin_interval(1.0, 2.0).1, 1.0);
    assert_eq!(cos_interval(-0.1, 0.1).1, 1.0);
    assert_eq!(cos_interval(3.0, 3.5).0, -1.0);
    assert_eq!(sin_interval(-5.0, 0.0), (-1.0, 1.0));
}

#[test]
fn tan_bounds_bracket_tan() {
    for x in points(5, 2000, 1e-6, 1.5) {
        let t = Float::with_val(PREC, x).tan();
        assert!(t > tan_lower(x) && t < tan_upper(x), "tan({x})");
    }
    for x in points(6, 2000, -1.5, 1.5) {
        let t = Float::with_val(PREC, x).tan();
        let (lo, hi) = tan_interval(x, x);
        assert!(t >= lo && t <= hi, "tan_interval({x})");
    }
    // The binary64 nearest π/4 lies below π/4, so tan of it is below 1.
    assert!(tan_lower(std::f64::consts::FRAC_PI_4) < 1.0);
    assert!(tan_lower(std::f64::consts::FRAC_PI_4) > 1.0 - 1e-11);
}

#[test]
fn nan_and_infinity_are_enclosed_soundly() {
    assert_eq!(tanh(f64::NAN), (-1.0, 1.0));
    assert_eq!(tanh(f64::INFINITY).1, 1.0);
    assert_eq!(tanh(f64::NEG_INFINITY).0, -1.0);
    assert!(sin_cos(f64::NAN).is_none());
    assert!(softplus(f64::NAN).1.is_infinite());
}

#[test]
fn this_machine_has_ieee_arithmetic() {
    assert!(arithmetic_is_ieee());
}

/// The test vectors the monitor's tests check on every target (its aarch64 run included):
/// points and, for each, the binary64 numbers just below and above the exact value (MPFR at
/// 256 bits), one line each: `function x [y] down up`, numbers as the hex of their bits.
/// This test fails when the committed file differs from what MPFR gives here; run it with
/// `CLFCERT_BLESS=1` to write the file again.
#[test]
fn the_monitor_test_vectors_are_current() {
    let bits = |x: f64| format!("{:016x}", x.to_bits());
    let bracket = |e: &Float| {
        let down = e.to_f64_round(rug::float::Round::Down);
        let up = e.to_f64_round(rug::float::Round::Up);
        format!("{} {}", bits(down), bits(up))
    };
    let mut out = String::from(
        "# clfcert-monitor test vectors: function x [y] down up (binary64 bits in hex); \
         written by clfcert-core's the_monitor_test_vectors_are_current\n",
    );
    let mut unary = |f: &str, xs: Vec<f64>| {
        for x in xs {
            let e = match f {
                "tan" => Float::with_val(PREC, x).tan(),
                _ => exact(f, x),
            };
            out.push_str(&format!("{f} {} {}\n", bits(x), bracket(&e)));
        }
    };
    for f in ["tanh", "softplus", "logistic"] {
        let mut xs = points(11, 250, -40.0, 40.0);
        xs.extend(points(12, 50, -1e-3, 1e-3));
        xs.extend([0.0, 19.0, 36.0, -36.0, (7.0 + 0.5) / 64.0]);
        unary(f, xs);
    }
    for f in ["sin", "cos"] {
        let mut xs = points(13, 250, -4.0, 4.0);
        xs.extend([0.0, PI_2_LO, PI_LO, -PI_HI, 4.0]);
        unary(f, xs);
    }
    unary("tan", points(14, 250, -1.5, 1.5));
    let pairs = points(15, 400, -1e3, 1e3);
    for w in pairs.chunks(2) {
        let (a, b) = (Float::with_val(PREC, w[0]), Float::with_val(PREC, w[1]));
        for (op, e) in [
            ("add", Float::with_val(PREC, &a + &b)),
            ("sub", Float::with_val(PREC, &a - &b)),
            ("mul", Float::with_val(PREC, &a * &b)),
            ("div", Float::with_val(PREC, &a / &b)),
        ] {
            out.push_str(&format!(
                "{op} {} {} {}\n",
                bits(w[0]),
                bits(w[1]),
                bracket(&e)
            ));
        }
        let s = Float::with_val(PREC, w[0].abs()).sqrt();
        out.push_str(&format!("sqrt {} {}\n", bits(w[0].abs()), bracket(&s)));
    }
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../monitor/tests/data/enclosures.txt");
    if std::env::var_os("CLFCERT_BLESS").is_some() {
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::write(&file, &out).unwrap();
    }
    let committed = std::fs::read_to_string(&file).unwrap_or_default();
    assert!(
        committed == out,
        "{} is stale: run CLFCERT_BLESS=1 cargo test -p clfcert-core",
        file.display()
    );
}
