//! The portable enclosures the monitor's proofs run on, against values MPFR computed on the
//! host (`tests/data/enclosures.txt`, kept current by clfcert-core's tests): on every target
//! this runs on — aarch64 under qemu included — each enclosure contains the exact value.
use clfcert_core::arith::Ivl;
use clfcert_core::elementary::{logistic, sin_cos, softplus, tan_interval, tanh};

fn num(h: &str) -> f64 {
    f64::from_bits(u64::from_str_radix(h, 16).expect("hex bits"))
}

#[test]
fn every_enclosure_contains_the_exact_value() {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/enclosures.txt"),
    )
    .unwrap();
    let mut checked = 0;
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let w: Vec<&str> = line.split(' ').collect();
        let (down, up) = (num(w[w.len() - 2]), num(w[w.len() - 1]));
        let x = num(w[1]);
        let y = || num(w[2]);
        let (lo, hi) = match w[0] {
            "tanh" => tanh(x),
            "softplus" => softplus(x),
            "logistic" => logistic(x),
            "sin" => sin_cos(x).expect("in the domain").0,
            "cos" => sin_cos(x).expect("in the domain").1,
            "tan" => tan_interval(x, x),
            op => {
                let (a, b) = (Ivl::point(x), Ivl::point(y()));
                let r = match op {
                    "add" => a + b,
                    "sub" => a - b,
                    "mul" => a * b,
                    "div" => a / b,
                    "sqrt" => a.sqrt(),
                    other => panic!("unknown vector {other}"),
                };
                (r.lo, r.hi)
            }
        };
        assert!(
            lo <= down && up <= hi,
            "{line}: [{lo:e}, {hi:e}] does not contain [{down:e}, {up:e}]"
        );
        checked += 1;
    }
    assert!(checked > 2500, "{checked} vectors");
}
