//! `cargo bench --bench simulate`: one Algorithm 1 step (2-6-1, 31 candidates; target
//! < 2 µs), one MPC solve, and 50 runs of the 30 m straight scenario for alg1, dlc,
//! mpc-low, mpc-high (target < 60 s, whole process). Medians of repeated measurements.
use clfcert::controllers::Plant;
use clfcert::controllers::alg1::Alg1;
use clfcert::controllers::mpc::{Mpc, Weights};
use clfcert_input::model::load_model;
use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plant = Plant {
        wheelbase: 0.3,
        max_steer: std::f64::consts::FRAC_PI_4,
        speed: 0.5,
        dt: 150e-6,
    };
    for (name, file) in [
        ("2-6-1", "certificates/paper_car_2x6.json"),
        ("2-16-16-1", "certificates/paper_car_2x16x16.json"),
    ] {
        let m = load_model(&root.join(file)).unwrap();
        let mut a = Alg1::new(&m.network, plant, None);
        let n = 20_000;
        let mut per = Vec::new();
        for rep in 0..21 {
            let t = Instant::now();
            for i in 0..n {
                let x = (i + rep) as f64 * 1e-5;
                black_box(a.choose(black_box(0.1 + x), black_box(-0.2), black_box(0.0), 0.5));
            }
            per.push(t.elapsed().as_secs_f64() / n as f64);
        }
        let (med, lo, hi) = median(per);
        println!(
            "alg1 step {name:<10} 31 candidates: median {:.3} µs (min {:.3}, max {:.3})",
            med * 1e6,
            lo * 1e6,
            hi * 1e6
        );
    }
    let mut mpc = Mpc::new(plant, Weights::low(), "mpc-low");
    let kappas = vec![0.25; 20];
    let mut per = Vec::new();
    for i in 0..201 {
        let t = Instant::now();
        black_box(mpc.solve(0.1 + i as f64 * 1e-4, -0.2, &kappas, 0.5));
        per.push(t.elapsed().as_secs_f64());
    }
    let (med, lo, hi) = median(per);
    println!(
        "mpc solve (20-step horizon): median {:.3} ms (min {:.3}, max {:.3})",
        med * 1e3,
        lo * 1e3,
        hi * 1e3
    );
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args([
            "simulate",
            "--path",
            "paths/straight.toml",
            "--model",
            "certificates/paper_car_2x6.json",
            "--vehicle",
            "certificates/paper_car.toml",
            "--controllers",
            "alg1,dlc,mpc-low,mpc-high",
            "--runs",
            "50",
            "--json",
        ])
        .current_dir(root)
        .output()
        .unwrap();
    assert!(out.status.code().is_some());
    println!(
        "simulate straight, 4 controllers x 50 runs: {:.1} s (whole process)",
        t.elapsed().as_secs_f64()
    );
}
