//! `cargo bench --bench elementary`: the cost of one enclosure of tanh — the table method of
//! `src/elementary` against inari's MPFR tanh — and of one box evaluation of the 2-6-1 CLF
//! with its gradient and Hessian. Medians of 11 runs of 10⁵ (10⁴ for MPFR) calls.
use clfcert::interval::{Inari, iv};
use clfcert_core::activation::Order;
use clfcert_core::network::{Evaluate, Workspace};
use std::hint::black_box;
use std::time::Instant;

fn median_ns(reps: usize, n: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for i in 0..n {
                f(i);
            }
            t.elapsed().as_secs_f64() * 1e9 / n as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let xs: Vec<f64> = (0..1024).map(|i| -5.0 + 10.0 * i as f64 / 1024.0).collect();
    let table = median_ns(11, 100_000, |i| {
        black_box(clfcert_core::elementary::tanh(black_box(xs[i % 1024])));
    });
    let mpfr = median_ns(11, 10_000, |i| {
        let x = xs[i % 1024];
        black_box(iv(x, x + 1e-3).tanh());
    });
    let fma = median_ns(11, 100_000, |i| {
        let x = iv(xs[i % 1024], xs[i % 1024] + 1e-3);
        black_box(x.mul_add(black_box(x), black_box(x)));
    });
    println!("tanh point enclosure (table, portable): {table:8.1} ns");
    println!("tanh interval, inari MPFR:              {mpfr:8.1} ns");
    println!("inari interval mul_add (reference):     {fma:8.1} ns");
    let m = clfcert_input::model::load_model(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/certificates/paper_car_2x6.json"
    )))
    .unwrap();
    let mut ws = Workspace::new(&m.network, iv(0.0, 0.0));
    for (name, order) in [
        ("value", Order::Value),
        ("gradient", Order::Gradient),
        ("hessian", Order::Hessian),
    ] {
        let t = median_ns(11, 20_000, |i| {
            let d = xs[i % 1024] * 0.1;
            black_box(
                m.network
                    .eval(&mut Inari, [iv(d, d + 0.01), iv(0.3, 0.31)], order, &mut ws),
            );
        });
        println!("2-6-1 box evaluation, {name:8}:          {t:8.1} ns");
    }
}
