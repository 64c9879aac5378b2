//! `cargo bench --bench certify`: wall time of the whole `clfcert certify` process (decrease
//! and positivity on the paper's annulus, as the targets state), for the shipped
//! models, plus the full default run and the audit. Prints medians of repeated runs, the
//! spread, and the boxes and leaves, so growth with width and depth can be read off.
//!
//! Targets (issue 16, this machine): 2-6-1 < 2 ms, 2-16-16-1 < 25 ms, 2-64-64-1 < 0.5 s (all
//! five conditions), audit <= 0.5x certify (printed: the median of audit ÷ certify over
//! pairs of runs back to back, which a noisy machine disturbs less than a ratio of medians
//! taken apart, and that ratio too); docs/benchmarks.md has the figures.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

fn run(args: &[&str]) -> (f64, serde_json::Value) {
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run clfcert");
    let dt = t.elapsed().as_secs_f64();
    let v = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (dt, v)
}

fn stats(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let car = "certificates/paper_car.toml";
    let models = [
        ("2-6-1", "certificates/paper_car_2x6.json", 31),
        ("2-16-16-1", "certificates/paper_car_2x16x16.json", 15),
        ("2-64-64-1", "certificates/paper_car_2x64x64.json", 5),
    ];
    println!(
        "clfcert certify, whole process, {} cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    // The floor of every whole-process figure: start-up (dynamic loading of libz3,
    // libstdc++, MPFR; argument parsing) with no work.
    let start = stats((0..31).map(|_| run(&["--version"]).0).collect());
    println!(
        "process start (clfcert --version): median {:.2}ms (min {:.2}, max {:.2})",
        start.0 * 1e3,
        start.1 * 1e3,
        start.2 * 1e3
    );
    println!(
        "{:<10} {:<28} {:>10} {:>10} {:>10} {:>8} {:>8}",
        "model", "conditions", "median", "min", "max", "boxes", "leaves"
    );
    // The medians of the default run (all five conditions), which the audit checks.
    let mut all_five = Vec::new();
    for (name, file, reps) in models {
        for (label, conds) in [
            ("decrease,positivity", "decrease,positivity"),
            (
                "all (+roa, controller)",
                "decrease,positivity,roa,controller_bound,controller_decrease",
            ),
        ] {
            let mut times = Vec::new();
            let mut last = serde_json::Value::Null;
            for _ in 0..reps {
                let (dt, v) = run(&[
                    "certify",
                    file,
                    "--vehicle",
                    car,
                    "--json",
                    "-q",
                    "--conditions",
                    conds,
                ]);
                assert_eq!(v["verdict"], "certified", "{name} {conds}: {v}");
                times.push(dt);
                last = v;
            }
            let (med, lo, hi) = stats(times);
            if conds.contains("controller") {
                all_five.push(med);
            }
            let boxes = last["boxes"].as_u64().unwrap_or(0);
            let leaves: u64 = last["conditions"].as_array().map_or(0, |a| {
                a.iter().map(|c| c["leaves"].as_u64().unwrap_or(0)).sum()
            });
            println!(
                "{name:<10} {label:<28} {:>8.1}ms {:>8.1}ms {:>8.1}ms {boxes:>8} {leaves:>8}",
                med * 1e3,
                lo * 1e3,
                hi * 1e3
            );
        }
    }
    let dir = std::env::temp_dir().join(format!("clfcert-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    println!(
        "\nclfcert audit (the independent checker), whole process; ÷ certify (all five): the \
         median of audit ÷ certify over pairs run back to back (and of the medians above)"
    );
    for ((name, file, reps), certify) in models.into_iter().zip(all_five) {
        let cert = dir.join(format!("{name}.json"));
        let c = cert.to_str().unwrap();
        let all = "decrease,positivity,roa,controller_bound,controller_decrease";
        let proof = [
            "certify",
            file,
            "--vehicle",
            car,
            "-q",
            "--json",
            "--conditions",
            all,
        ];
        let (_, v) = run(&[&proof[..], &["--certificate", c]].concat());
        assert_eq!(v["verdict"], "certified", "{name}: {v}");
        let (mut times, mut ratios) = (Vec::new(), Vec::new());
        for _ in 0..reps.min(15) {
            let (dc, _) = run(&proof);
            let (dt, v) = run(&["audit", c, "--model", file, "--vehicle", car, "--json"]);
            assert_eq!(v["valid"], true);
            times.push(dt);
            ratios.push(dt / dc);
        }
        let (med, lo, hi) = stats(times);
        println!(
            "{name:<10} {:>8.1}ms (min {:.1}, max {:.1})   ÷ certify {:.2} (of medians {:.2})",
            med * 1e3,
            lo * 1e3,
            hi * 1e3,
            stats(ratios).0,
            med / certify
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    let _ = Path::new(".");
}
