//! `clfcert-fuzz [--count N] [--seed S] [TARGET...]`: runs the fuzz campaigns and prints one
//! line of counts per target; exit 1 on a finding (its inputs are written to
//! `fuzz-findings/`), 3 on a hang, 64 on a bad argument.

use clfcert_fuzz::targets::{NAMES, all, repo_root};
use clfcert_fuzz::{Limits, campaign};

#[global_allocator]
static ALLOC: clfcert_fuzz::alloc::Counting = clfcert_fuzz::alloc::Counting;

fn main() {
    let mut count = 10_000u64;
    let mut seed = 1u64;
    let mut only: Vec<String> = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut num = |what: &str| -> u64 {
            match args.next().and_then(|v| v.replace('_', "").parse().ok()) {
                Some(n) => n,
                None => {
                    eprintln!("clfcert-fuzz: {what} needs a number");
                    std::process::exit(64);
                }
            }
        };
        match a.as_str() {
            "--count" => count = num("--count"),
            "--seed" => seed = num("--seed"),
            "-h" | "--help" => {
                println!(
                    "clfcert-fuzz [--count N] [--seed S] [TARGET...]\ntargets: {}",
                    NAMES.join(" ")
                );
                return;
            }
            t if NAMES.contains(&t) => only.push(t.to_string()),
            other => {
                eprintln!(
                    "clfcert-fuzz: unknown argument {other:?} (targets: {})",
                    NAMES.join(" ")
                );
                std::process::exit(64);
            }
        }
    }
    let dir = std::env::temp_dir().join(format!("clfcert-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    let mut findings = 0;
    println!(
        "{:20} {:>9} {:>9} {:>9} {:>6} {:>6} {:>6} {:>10} {:>9} {:>8}",
        "target",
        "inputs",
        "accepted",
        "rejected",
        "panics",
        "unloc",
        "memory",
        "slowest_ms",
        "peak_MiB",
        "seconds"
    );
    for mut t in all(&repo_root(), &dir) {
        if !only.is_empty() && !only.iter().any(|o| o == t.name) {
            continue;
        }
        let r = campaign(&mut t, count, seed, Limits::default());
        println!(
            "{:20} {:>9} {:>9} {:>9} {:>6} {:>6} {:>6} {:>10.2} {:>9.2} {:>8.1}",
            r.name,
            r.inputs,
            r.accepted,
            r.rejected,
            r.panics.len(),
            r.unlocated.len(),
            r.over_memory.len(),
            r.slowest.as_secs_f64() * 1e3,
            r.peak_bytes as f64 / (1 << 20) as f64,
            r.seconds
        );
        if !r.clean() {
            findings += 1;
            let out = std::path::Path::new("fuzz-findings").join(r.name);
            let _ = std::fs::create_dir_all(&out);
            let all = r
                .panics
                .iter()
                .map(|(m, i)| ("panic", m.clone(), i))
                .chain(r.unlocated.iter().map(|(m, i)| ("unlocated", m.clone(), i)))
                .chain(
                    r.over_memory
                        .iter()
                        .map(|(n, i)| ("memory", format!("{n} bytes"), i)),
                );
            for (k, (kind, msg, input)) in all.enumerate() {
                eprintln!("{}: {kind}: {msg}", r.name);
                let _ = std::fs::write(out.join(format!("{kind}-{k}.bin")), input);
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    std::process::exit(if findings > 0 { 1 } else { 0 });
}
