//! `clfcert certify MODEL --vehicle V [--json] [--certificate FILE] [--junit FILE]`.

use super::inputs::{self, Inputs};
use super::{junit, progress::Bar, tables};
use clap::Args as ClapArgs;
use clfcert::bnb::Budget;
use clfcert::certificate::{Certificate, write_atomic};
use clfcert::certify::{Options, certify};
use clfcert::conditions::{ConditionKind, Setup};
use clfcert::error::Error;
use clfcert::report::{BudgetReport, CertifyReport, RunInfo};
use clfcert::residual::Z3Options;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(ClapArgs)]
pub struct Args {
    /// The model: ONNX, or a JSON/TOML weight file.
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// Print one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Write the certificate to FILE (written whatever the verdict).
    #[arg(long, value_name = "FILE")]
    pub certificate: Option<PathBuf>,
    /// Write a JUnit XML report to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Conditions to prove, comma-separated: decrease, positivity, roa, controller_bound,
    /// controller_decrease [default: the first three, and the controller ones when a
    /// controller is given].
    #[arg(long, value_delimiter = ',')]
    pub conditions: Option<Vec<String>>,
    /// Stop after judging this many boxes per search (inconclusive).
    #[arg(long, default_value_t = 20_000_000)]
    pub max_boxes: usize,
    /// Stop after this many seconds (inconclusive).
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// Leave boxes narrower than this open instead of splitting them.
    #[arg(long, default_value_t = 1e-6)]
    pub min_width: f64,
    /// Intervals only: do not send the boxes left open at the minimum width to z3.
    #[arg(long)]
    pub no_z3: bool,
    /// z3 time-out per query, in milliseconds.
    #[arg(long, default_value_t = 5_000)]
    pub z3_timeout: u32,
    /// Extra split levels below the minimum width when z3 finds an unconfirmed candidate.
    #[arg(long, default_value_t = 3)]
    pub z3_depth: u32,
    /// Worker threads [default: one per core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress display.
    #[arg(short, long)]
    pub quiet: bool,
}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    Error::Usage(msg.into()).into()
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    let conditions = match &a.conditions {
        Some(names) => names
            .iter()
            .map(|n| {
                ConditionKind::from_name(n.trim())
                    .ok_or_else(|| usage(format!("--conditions: unknown condition {n:?}")))
            })
            .collect::<anyhow::Result<Vec<_>>>()?,
        None => {
            let mut v = vec![
                ConditionKind::Decrease,
                ConditionKind::Positivity,
                ConditionKind::Roa,
            ];
            if controller.is_some() {
                v.extend([
                    ConditionKind::ControllerBound,
                    ConditionKind::ControllerDecrease,
                ]);
            }
            v
        }
    };
    if !(a.min_width > 0.0 && a.min_width.is_finite()) {
        return Err(usage("--min-width must be a positive number"));
    }
    if let Some(t) = a.timeout {
        if !(t > 0.0 && t.is_finite()) {
            return Err(usage("--timeout must be a positive number of seconds"));
        }
    }
    let budget = Budget {
        max_boxes: a.max_boxes,
        min_width: a.min_width,
        deadline: a
            .timeout
            .map(|t| Instant::now() + Duration::from_secs_f64(t)),
    };
    let setup = Setup::new(model.network.clone(), params.clone(), controller);
    let z3 = (!a.no_z3).then_some(Z3Options {
        timeout_ms: a.z3_timeout,
        depth: a.z3_depth,
    });
    let opts = Options {
        budget,
        z3,
        ..Options::new(conditions)
    };
    let bar = Bar::new(a.quiet || a.json);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()?;
    let outcome = pool.install(|| certify(&setup, &opts, &bar));
    bar.finish();
    if let Some(path) = &a.certificate {
        let cert = Certificate::new(&model, &setup, &outcome);
        write_atomic(path, cert.to_json().as_bytes())?;
    }
    let report = CertifyReport::new(
        &outcome,
        RunInfo {
            model_path: &a.model.to_string_lossy(),
            model_sha256: &model.sha256,
            network: model.network.describe(),
            params: &params,
            controller,
            budget: BudgetReport {
                max_boxes: a.max_boxes,
                min_width: a.min_width,
                timeout_s: a.timeout,
            },
            certificate: a
                .certificate
                .as_ref()
                .map(|p| p.to_string_lossy().into_owned()),
        },
    );
    if let Some(path) = &a.junit {
        write_atomic(path, junit::render(&report).as_bytes())?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", tables::certify(&report));
    }
    Ok(outcome.verdict.exit_code())
}
