//! `cargo bench --bench mission`: wall time of `clfcert mission` (whole process) on closed
//! F1TENTH-format tracks of 10³, 10⁴ and 10⁵ points (the 400 m oval of
//! tests/data/track_400m.csv, sampled more or less densely), and on the shipped paths;
//! medians of repeated runs. Target: < 1 s for the 1,000-point track.
use std::f64::consts::PI;
use std::fmt::Write;
use std::process::Command;
use std::time::Instant;

/// The 400 m oval (two 120 m straights, one with a chicane, two semicircles) with n points.
fn track(n: usize) -> String {
    let r = 160.0 / (2.0 * PI);
    let mut out = String::from("# x_m, y_m, w_tr_right_m, w_tr_left_m\n");
    for i in 0..n {
        let s = 400.0 * i as f64 / n as f64;
        let (x, y) = if s < 120.0 {
            let bump = if (20.0..=100.0).contains(&s) {
                0.4 * (1.0 - (2.0 * PI * (s - 20.0) / 40.0).cos())
            } else {
                0.0
            };
            (s, -r + bump)
        } else if s < 120.0 + PI * r {
            let a = -PI / 2.0 + (s - 120.0) / r;
            (120.0 + r * a.cos(), r * a.sin())
        } else if s < 240.0 + PI * r {
            (120.0 - (s - 120.0 - PI * r), r)
        } else {
            let a = PI / 2.0 + (s - 240.0 - PI * r) / r;
            (r * a.cos(), r * a.sin())
        };
        let t = i as f64 / n as f64;
        let _ = writeln!(
            out,
            "{x:.9},{y:.9},{:.3},{:.3}",
            1.35 + 0.25 * (6.0 * PI * t).sin(),
            1.35 + 0.25 * (4.0 * PI * t).cos()
        );
    }
    out
}

fn time(args: &[&str], reps: usize) -> (f64, f64, f64, String) {
    let mut times = Vec::new();
    let mut verdict = String::new();
    for _ in 0..reps {
        let t = Instant::now();
        let out = Command::new(env!("CARGO_BIN_EXE_clfcert"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        times.push(t.elapsed().as_secs_f64());
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        verdict = v["verdict"].as_str().unwrap_or("?").to_string();
    }
    times.sort_by(f64::total_cmp);
    (times[reps / 2], times[0], times[reps - 1], verdict)
}

fn main() {
    let dir = tempfile::tempdir().unwrap();
    let model = [
        "--model",
        "certificates/trained_2x6.json",
        "--vehicle",
        "certificates/trained_2x6.toml",
        "--json",
    ];
    println!(
        "{:<34} {:>10} {:>10} {:>10}  verdict",
        "path", "median", "min", "max"
    );
    for (n, reps) in [(1_000usize, 11usize), (10_000, 5), (100_000, 3)] {
        let file = dir.path().join(format!("track{n}.csv"));
        std::fs::write(&file, track(n)).unwrap();
        let f = file.to_str().unwrap();
        let mut args = vec!["mission", f];
        args.extend(model);
        let (med, lo, hi, v) = time(&args, reps);
        println!(
            "{:<34} {:>8.0}ms {:>8.0}ms {:>8.0}ms  {v}",
            format!("oval, {n} points"),
            med * 1e3,
            lo * 1e3,
            hi * 1e3
        );
    }
    let mut args = vec![
        "mission",
        "paths/avoidance.toml",
        "paths/circle.toml",
        "paths/reject_obstacle.toml",
        "paths/reject_start.toml",
        "paths/reject_tight_curve.toml",
        "paths/reject_track_narrow.csv",
        "paths/straight.toml",
        "paths/track_oval.csv",
        "paths/waypoints_s_curve.csv",
        "--model",
        "certificates/paper_car_2x6.json",
        "--vehicle",
        "certificates/paper_car_body.toml",
        "--json",
    ];
    let (med, lo, hi, v) = time(&args, 5);
    args.clear();
    println!(
        "{:<34} {:>8.0}ms {:>8.0}ms {:>8.0}ms  {v}",
        "paths/* (9 paths, one process)",
        med * 1e3,
        lo * 1e3,
        hi * 1e3
    );
}
