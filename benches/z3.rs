//! `cargo bench --bench z3`: what z3 adds to the interval prover.
//!
//! 1. The shipped models: leaves closed by intervals and by z3, total time with and without
//!    z3; the z3-only engine (one query per box of a 2^6 grid): queries, time per query.
//! 2. A thin-margin model: the shipped 2-6-1 with r_in just above the radius r* of the
//!    pocket around the origin where its decrease condition fails. The smaller r_in − r*,
//!    the thinner the margin; which engine certifies down to which gap.
use clfcert::bnb::Silent;
use clfcert::certify::{Engine, Evidence, Options, Outcome, certify};
use clfcert::conditions::Setup;
use clfcert::residual::Z3Options;
use clfcert_cert::ConditionKind::*;
use clfcert_cert::Method;
use clfcert_input::model::load_model;
use clfcert_input::vehicle::load_vehicle;
use std::path::Path;
use std::time::Instant;

fn leaves(o: &Outcome) -> (usize, usize) {
    let mut iv = 0;
    let mut z = 0;
    for c in &o.conditions {
        if let Evidence::Cover(s) = &c.evidence {
            for l in s.tree.leaves() {
                match l.by {
                    Method::Interval | Method::MeanValue => iv += 1,
                    Method::Smt => z += 1,
                    _ => {}
                }
            }
        }
    }
    (iv, z)
}

fn run(s: &Setup, o: &Options) -> (Outcome, f64) {
    let t = Instant::now();
    let out = certify(s, o, &Silent);
    (out, t.elapsed().as_secs_f64())
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let car = load_vehicle(&root.join("certificates/paper_car.toml")).unwrap();
    let conds = vec![Decrease, Positivity];
    println!("## Shipped models (decrease, positivity)\n");
    println!(
        "| model | verdict | leaves: intervals / z3 | time, intervals only | time, with z3 | z3 engine (2^6 grid): closed / queries | time per z3 query |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, file) in [
        ("2-6-1", "paper_car_2x6.json"),
        ("2-16-16-1", "paper_car_2x16x16.json"),
        ("2-64-64-1", "paper_car_2x64x64.json"),
    ] {
        let m = load_model(&root.join("certificates").join(file)).unwrap();
        let s = Setup::new(m.network.clone(), car.clone(), None);
        let (a, ta) = run(
            &s,
            &Options {
                z3: None,
                ..Options::new(conds.clone())
            },
        );
        let (b, tb) = run(&s, &Options::new(conds.clone()));
        let (li, lz) = leaves(&b);
        let engine = if name == "2-64-64-1" {
            "(not run: one query on a small box takes ≈ 16 s, a 1.1 MB script)".to_string()
        } else {
            let (z, _) = run(
                &s,
                &Options {
                    engine: Engine::Z3 { depth: 6 },
                    ..Options::new(conds.clone())
                },
            );
            let q: usize = z.conditions.iter().map(|c| c.z3.queries).sum();
            let closed: usize = z.conditions.iter().map(|c| c.z3.closed).sum();
            let secs: f64 = z.conditions.iter().map(|c| c.z3.seconds).sum();
            format!(
                "{closed} / {q} | {:.0} ms",
                1e3 * secs / q.max(1) as f64 * 2.0
            )
        };
        let engine = if engine.contains('|') {
            engine
        } else {
            format!("{engine} | –")
        };
        println!(
            "| {name} | {} / {} | {li} / {lz} | {:.1} ms | {:.1} ms | {engine} |",
            a.verdict,
            b.verdict,
            ta * 1e3,
            tb * 1e3
        );
    }
    println!("\n(time per query: wall time of the parallel z3 pass × 2 cores / queries)\n");
    println!("## Thin margin: 2-6-1 with r_in = r* + gap, r* = 0.0187456940 (decrease)\n");
    println!("| gap r_in − r* | intervals only | time | with z3 | z3 queries | z3 closed | time |");
    println!("|---|---|---|---|---|---|---|");
    let m = load_model(&root.join("certificates/paper_car_2x6.json")).unwrap();
    let r_star = 0.018745694;
    for gap in [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let mut p = car.clone();
        p.r_in = r_star + gap;
        let s = Setup::new(m.network.clone(), p, None);
        let (a, ta) = run(
            &s,
            &Options {
                z3: None,
                ..Options::new(vec![Decrease])
            },
        );
        let (b, tb) = run(
            &s,
            &Options {
                z3: Some(Z3Options::default()),
                ..Options::new(vec![Decrease])
            },
        );
        let z = b.conditions[0].z3;
        println!(
            "| {gap:.0e} | {} | {:.1} ms | {} | {} | {} | {:.1} ms |",
            a.verdict,
            ta * 1e3,
            b.verdict,
            z.queries,
            z.closed,
            tb * 1e3
        );
    }
}
