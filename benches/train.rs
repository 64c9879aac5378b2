//! `cargo bench --bench train`: wall time from a fixed seed to a certified 2-6-1 for the
//! paper's car (target < 60 s), the rounds and counterexamples it took, and the certified
//! figures reached (the maximal ROA's d-extent, the curvature limits). Median of 3 runs; the
//! same for the 2-16-16-1 (one run).
use clfcert::analyze::{Options as AnalyzeOptions, analyze};
use clfcert::conditions::Setup;
use clfcert::train::{Options, train};
use clfcert_input::vehicle::load_vehicle;
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let car = load_vehicle(&root.join("certificates/paper_car.toml")).unwrap();
    for (hidden, reps) in [(vec![6], 3), (vec![16, 16], 1)] {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..reps {
            let t = Instant::now();
            let r = train(
                &car,
                &Options {
                    hidden: hidden.clone(),
                    ..Options::default()
                },
                &mut |_| {},
            )
            .unwrap();
            times.push(t.elapsed().as_secs_f64());
            last = Some(r);
        }
        times.sort_by(f64::total_cmp);
        let r = last.unwrap();
        let ces: usize = r
            .rounds
            .iter()
            .map(|x| x.counterexamples + x.open_boxes + x.scan)
            .sum();
        println!(
            "train {:?}: median {:.2} s (min {:.2}, max {:.2}, {} runs) to {}; {} rounds, {} points added",
            hidden,
            times[times.len() / 2],
            times[0],
            times[times.len() - 1],
            reps,
            if r.certified {
                "certified"
            } else {
                "NOT certified"
            },
            r.rounds.len(),
            ces
        );
        let setup = Setup::new(r.network.clone(), car.clone(), None);
        let a = analyze(&setup, &AnalyzeOptions::default()).analysis;
        if let Some(roa) = &a.roa {
            println!(
                "  maximal ROA d-extent (certified outer): [{:.4}, {:.4}] m",
                roa.d.outer[0], roa.d.outer[1]
            );
        }
        let c = &a.curvature_limit;
        let lo = |x: &Option<[f64; 2]>| x.map_or(f64::NAN, |v| v[0]);
        println!(
            "  curvature limits on A (certified lower ends): paper {:.4}, exact {:.4}, direct {:.4} 1/m",
            lo(&c.paper.a),
            lo(&c.exact.a),
            lo(&c.direct.a)
        );
    }
}
