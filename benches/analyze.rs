//! `cargo bench --bench analyze`: wall time of `clfcert analyze` (whole process) on the
//! shipped models, without and with the direct curvature limits; medians of repeated runs.
//! Targets (2-6-1): everything but the direct limit < 2 s; the direct limit < 10 s.
use std::process::Command;
use std::time::Instant;

fn main() {
    println!(
        "{:<10} {:<22} {:>10} {:>10} {:>10} {:>8}",
        "model", "figures", "median", "min", "max", "proofs"
    );
    for (name, file, reps) in [
        ("2-6-1", "certificates/paper_car_2x6.json", 11),
        ("2-16-16-1", "certificates/paper_car_2x16x16.json", 3),
    ] {
        for (label, extra) in [
            ("all but direct", vec!["--no-direct"]),
            ("all (with direct)", vec![]),
        ] {
            let mut times = Vec::new();
            let mut proofs = 0;
            for _ in 0..reps {
                let t = Instant::now();
                let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
                    .args([
                        "analyze",
                        file,
                        "--vehicle",
                        "certificates/paper_car.toml",
                        "--start",
                        "0,-0.4",
                        "--json",
                    ])
                    .args(&extra)
                    .current_dir(env!("CARGO_MANIFEST_DIR"))
                    .output()
                    .unwrap();
                times.push(t.elapsed().as_secs_f64());
                let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
                proofs = v["proofs"].as_u64().unwrap_or(0);
            }
            times.sort_by(f64::total_cmp);
            println!(
                "{name:<10} {label:<22} {:>8.0}ms {:>8.0}ms {:>8.0}ms {proofs:>8}",
                times[reps / 2] * 1e3,
                times[0] * 1e3,
                times[reps - 1] * 1e3
            );
        }
    }
}
