//! `clfcert train --vehicle V [--hidden 6 | --hidden 16,16] [--objective risk|roa] --out DIR/NAME`:
//! learns a CLF with the prover in the loop (`clfcert::train`, docs/train.md) and writes
//! NAME.json, NAME.onnx (float64, the same weights), NAME.toml (the vehicle file),
//! NAME.cert.json (the certificate, with the analyze figures) and NAME.summary.txt.
//! Exit 0 when the written model is certified, 2 when the budget ran out first (the files
//! are still written, with the honest verdict) or, with `--target-extent`, when the written
//! (best certified) model's ROA falls short of the target; 65 on bad input.

use super::inputs::{self, Inputs};
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::analyze::{Options as AnalyzeOptions, analyze};
use clfcert::bnb::Silent;
use clfcert::certificate::write_atomic;
use clfcert::certify::{Options as CertifyOptions, certify, default_claim};
use clfcert::conditions::Setup;
use clfcert::error::Error;
use clfcert::train::{Options, Round, train};
use clfcert_cert::verdict::{Verdict, exit};
use clfcert_input::model::{onnx, parse_model, to_json};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

#[derive(ClapArgs)]
pub struct Args {
    /// The vehicle file (TOML: [vehicle], [region], [path]) to train and certify for.
    #[arg(long, value_name = "FILE")]
    pub vehicle: PathBuf,
    /// Hidden layer widths, comma-separated (tanh).
    #[arg(long, default_value = "6", value_delimiter = ',')]
    pub hidden: Vec<usize>,
    /// `risk`: the Lyapunov-risk objective; `roa`: also maximise β* relative to β_in (with
    /// --target-extent: train for a certified ROA reaching that far in d).
    #[arg(long, default_value = "risk", value_parser = ["risk", "roa"])]
    pub objective: String,
    /// With `--objective roa`: the d-extent (m) the certified maximal ROA must reach on both
    /// sides; training goes on until `analyze` certifies it or the budget runs out, and the
    /// best certified model is written (docs/train.md).
    #[arg(long, value_name = "M")]
    pub target_extent: Option<f64>,
    /// The outer radius of the Lyapunov region A (overrides the vehicle file's r_out).
    #[arg(long, value_name = "R")]
    pub r_out: Option<f64>,
    /// `linear`: also learn the linear law u = k·x (from the LQR gain), proved with
    /// controller_bound and controller_decrease, and stored in the JSON model.
    #[arg(long, default_value = "none", value_parser = ["none", "linear"])]
    pub controller: String,
    /// Seed of the initialisation and the sampling (a run is reproducible from it).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Counterexample-guided rounds at most.
    #[arg(long, default_value_t = 30)]
    pub rounds: usize,
    /// Adam steps per round.
    #[arg(long, default_value_t = 400)]
    pub epochs: usize,
    #[arg(long, default_value_t = 0.01)]
    pub learning_rate: f64,
    /// Wall-clock budget in seconds.
    #[arg(long, default_value_t = 600.0)]
    pub timeout: f64,
    /// Output prefix: DIR/NAME (NAME.json, NAME.onnx, NAME.toml, NAME.cert.json, …).
    #[arg(long, value_name = "PREFIX")]
    pub out: PathBuf,
    #[command(flatten)]
    pub view: View,
}

fn round_line(r: &Round) -> String {
    let conds: Vec<String> = r
        .conditions
        .iter()
        .map(|(n, v, m)| match m {
            Some(m) => format!("{n} {v} [{:.3e}, {:.3e}]", m[0], m[1]),
            None => format!("{n} {v}"),
        })
        .collect();
    let reach = match r.reach {
        Some(x) => format!("; certified ROA reaches d in [-{:.4}, {:.4}]", x[0], x[1]),
        None => String::new(),
    };
    format!(
        "round {:2}: loss {:.4e} (decrease {:.2e}, positivity {:.2e}, closed loop {:.2e}, levels {:.2e}), {} violating samples; {}; {} boxes; added {} counterexamples, {} open-box centres, {} scan points{reach} ({:.1} s)",
        r.round,
        r.loss,
        r.parts[0],
        r.parts[1],
        r.parts[2],
        r.parts[3],
        r.violations,
        conds.join(", "),
        r.boxes,
        r.counterexamples,
        r.open_boxes,
        r.scan,
        r.seconds
    )
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let params = inputs::params(&Inputs {
        vehicle: a.vehicle.clone(),
        overrides: inputs::Overrides {
            r_out: a.r_out,
            ..Default::default()
        },
    })?;
    if let Some(t) = a.target_extent {
        if a.objective != "roa" {
            return Err(Error::Usage("--target-extent needs --objective roa".into()).into());
        }
        if !(t > 0.0 && t < params.r_out) {
            return Err(Error::Usage(format!(
                "--target-extent {t}: must be in (0, r_out = {}): the ROA lies inside A's outer circle",
                params.r_out
            ))
            .into());
        }
    }
    if params.r_in <= 0.0 {
        return Err(Error::Usage(format!(
            "{}: r_in = 0: no CLF decreases at the origin itself, so training needs r_in > 0 \
             (docs/math.md: the region A excludes a disc around the origin)",
            a.vehicle.display()
        ))
        .into());
    }
    if a.hidden.is_empty() || a.hidden.iter().any(|&h| h == 0 || h > 256) {
        return Err(Error::Usage("--hidden: widths between 1 and 256".into()).into());
    }
    // At most a week: a wall-clock budget, not a way to overflow the clock.
    let timeout_ok = a.timeout > 0.0 && a.timeout <= 7.0 * 86400.0;
    let rate_ok = a.learning_rate > 0.0 && a.learning_rate < 1.0;
    if !timeout_ok || !rate_ok || a.rounds == 0 {
        return Err(Error::Usage(
            "--timeout must be in (0, 604800] s, --learning-rate in (0, 1), --rounds at least 1"
                .into(),
        )
        .into());
    }
    let name = a
        .out
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty())
        .ok_or_else(|| Error::Usage(format!("--out {}: needs a file name", a.out.display())))?
        .to_string();
    let dir = a
        .out
        .parent()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    if !dir.as_os_str().is_empty() && !dir.is_dir() {
        // Before any training, with the status every command gives an output it cannot
        // create (73).
        return Err(Error::Write {
            path: a.out.clone(),
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("{} is not a directory", dir.display()),
            ),
        }
        .into());
    }
    let mut opts = Options {
        hidden: a.hidden.clone(),
        seed: a.seed,
        rounds: a.rounds,
        epochs: a.epochs,
        learning_rate: a.learning_rate,
        timeout: Duration::from_secs_f64(a.timeout),
        controller: a.controller == "linear",
        ..Options::default()
    };
    if a.objective == "roa" {
        opts = opts.roa_objective(a.target_extent);
    }
    let quiet = a.view.quiet || a.view.json;
    let deadline = std::time::Instant::now() + opts.timeout;
    // On a terminal: a bar over the rounds (ticking while a round trains and proves), the
    // round lines above it; otherwise the round lines alone.
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(opts.rounds as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{spinner} round {pos}/{len} {elapsed} {msg}")
                .expect("template"),
        );
        b.enable_steady_tick(Duration::from_millis(120));
        b.set_message("training from the LQR start");
        b
    });
    let trained = train(&params, &opts, &mut |r| {
        let line = round_line(r);
        match &bar {
            Some(b) => {
                b.println(&line);
                b.set_position(r.round as u64);
                b.set_message(format!("{} violating samples", r.violations));
            }
            None if !quiet => eprintln!("{line}"),
            None => {}
        }
    })
    .map_err(|e| anyhow::anyhow!("training failed: {e}"))?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    // Write the model, then certify exactly the bytes written.
    let file = |ext: &str| dir.join(format!("{name}.{ext}"));
    let json = to_json(&trained.network, trained.controller.as_ref());
    let model = parse_model(&file("json"), json.as_bytes())?;
    if model.network != trained.network {
        anyhow::bail!("internal error: the JSON written does not read back to the trained network");
    }
    let onnx_bytes = onnx::write(
        &trained.network,
        &onnx::WriteOptions {
            precision: onnx::Precision::F64,
            ..onnx::WriteOptions::default()
        },
    )
    .map_err(|e| anyhow::anyhow!("writing ONNX: {e}"))?;
    let setup = Setup::new(model.network.clone(), params.clone(), model.controller);
    // The written certificate is proved (with z3 on the residual boxes, as `certify` does)
    // within what is left of the same budget: a run whose budget ran out is not certified
    // by a proof nobody asked for.
    let left = deadline.max(std::time::Instant::now());
    let mut copts = CertifyOptions::new(default_claim(model.controller.is_some()));
    copts.budget.deadline = Some(left);
    let outcome = certify(&setup, &copts, &Silent);
    let mut aopts = AnalyzeOptions::default();
    aopts.budget.deadline = Some(left);
    let done = analyze(&setup, &aopts);
    let mut cert = clfcert::certificate::build(&model, &setup, &outcome);
    done.attach(&mut cert);
    let verdict = Verdict::worst(cert.conditions.iter().map(|c| c.verdict));
    let law = match &trained.controller {
        Some(c) => format!("trained law u = {:.6} d + {:.6} theta", c.k[0], c.k[1]),
        None => "no linear law (the exists-u decrease form)".into(),
    };
    let mut objective = format!("objective {}", a.objective);
    if let Some(t) = a.target_extent {
        objective += &format!(", target ROA reach {t} m in d");
    }
    if let Some(r) = a.r_out {
        objective += &format!(", r_out = {r} m (--r-out)");
    }
    let summary = format!(
        "clfcert train: {} for {}\n{objective}\nseed {}, {} rounds, {:.1} s; LQR start u = -({:.4} d + {:.4} theta); {law}\ncertificate verdict: {}\n{}\n\n{}",
        trained.network.describe(),
        a.vehicle.display(),
        a.seed,
        trained.rounds.len(),
        trained.seconds,
        trained.lqr.k[0],
        trained.lqr.k[1],
        cert.verdict.as_str(),
        trained
            .rounds
            .iter()
            .map(round_line)
            .collect::<Vec<_>>()
            .join("\n"),
        super::analyze::human(&done.analysis)
    );
    let vehicle = format!(
        "# The vehicle file {name} was trained and certified for (written by clfcert train\n# from {}).\n{}",
        a.vehicle.display(),
        clfcert_input::vehicle::to_toml(&params)
    );
    // Every file must read back to what was certified.
    let back = parse_model(&file("onnx"), &onnx_bytes)?;
    if back.network != trained.network {
        anyhow::bail!("internal error: the ONNX written does not read back to the trained network");
    }
    let vehicle_back = clfcert_input::vehicle::parse_vehicle(&file("toml"), &vehicle)?;
    if vehicle_back != params {
        anyhow::bail!(
            "internal error: the vehicle file written does not read back to the parameters"
        );
    }
    write_atomic(&file("json"), json.as_bytes())?;
    write_atomic(&file("onnx"), &onnx_bytes)?;
    write_atomic(&file("toml"), vehicle.as_bytes())?;
    write_atomic(&file("cert.json"), cert.to_json().as_bytes())?;
    write_atomic(&file("summary.txt"), summary.as_bytes())?;
    // The verdict is the written certificate's: the proof of exactly the bytes written.
    // With a target extent, a certified model whose ROA falls short of it is not success.
    let certified = verdict == Verdict::Certified;
    let reached = a.target_extent.map(|t| {
        trained
            .reach
            .is_some_and(|r| clfcert::train::roa::worse_side(r) >= t)
    });
    let stem = dir.join(&name).display().to_string();
    let files: Vec<String> = ["json", "onnx", "toml", "cert.json", "summary.txt"]
        .iter()
        .map(|e| format!("{stem}.{e}"))
        .collect();
    let out = serde_json::json!({
        "verdict": verdict,
        "network": trained.network.describe(),
        "rounds": trained.rounds.len(),
        "seconds": trained.seconds,
        "files": files,
        "reach": trained.reach,
        "target_reached": reached,
    });
    let shortfall = match (reached, trained.reach) {
        (Some(false), Some(r)) => format!(
            "; the certified ROA reaches d in [-{:.4}, {:.4}], short of the target {} m (the best certified model is written)",
            r[0],
            r[1],
            a.target_extent.unwrap_or_default()
        ),
        _ => String::new(),
    };
    a.view.print(&out, || {
        format!(
            "{} {}: {} after {} rounds ({:.1} s){shortfall}; files {stem}.{{json,onnx,toml,cert.json,summary.txt}}\n",
            if certified {
                "certified"
            } else {
                "NOT CERTIFIED"
            },
            trained.network.describe(),
            verdict.as_str(),
            trained.rounds.len(),
            trained.seconds,
        )
    })?;
    let certified = certified && reached != Some(false);
    Ok(if certified {
        exit::OK
    } else {
        exit::INCONCLUSIVE
    })
}
