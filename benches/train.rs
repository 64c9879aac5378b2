//! `cargo bench --bench train`: wall time from a fixed seed to a certified 2-6-1 for the
//! paper's car (target < 60 s), the rounds and counterexamples it took, and the certified
//! figures reached (the maximal ROA's d-extent, the curvature limits). Median of 3 runs; the
//! same for the 2-16-16-1 (one run); and the ROA objective with a target extent of 0.72 m
//! (target < 10 min) for the 2-6-1 (3 runs) and the 2-16-16-1 (one run), with the certified
//! reach of the maximal ROA it stopped at.
use clfcert::analyze::{Options as AnalyzeOptions, analyze};
use clfcert::conditions::Setup;
use clfcert::train::{Options, train};
use clfcert_input::vehicle::load_vehicle;
use std::path::Path;
use std::time::Instant;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let car = load_vehicle(&root.join("certificates/paper_car.toml")).unwrap();
    for (hidden, reps, extent) in [
        (vec![6], 3, None),
        (vec![16, 16], 1, None),
        (vec![6], 3, Some(0.72)),
        (vec![16, 16], 1, Some(0.72)),
    ] {
        let mut times = Vec::new();
        let mut last = None;
        for _ in 0..reps {
            let t = Instant::now();
            let r = train(
                &car,
                &{
                    let o = Options {
                        hidden: hidden.clone(),
                        ..Options::default()
                    };
                    if extent.is_some() {
                        o.roa_objective(extent)
                    } else {
                        o
                    }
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
            "train {:?}{}: median {:.2} s (min {:.2}, max {:.2}, {} runs) to {}; {} rounds, {} points added",
            hidden,
            extent.map_or(String::new(), |t| format!(
                " --objective roa --target-extent {t}"
            )),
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
                "  maximal ROA d-extent: outer [{:.4}, {:.4}] m, reach (points proved inside) [{:.4}, {:.4}] m",
                roa.d.outer[0], roa.d.outer[1], roa.d.inner[0], roa.d.inner[1]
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
