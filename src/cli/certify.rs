//! `clfcert certify MODEL --vehicle V [--json] [--certificate FILE] [--junit FILE]`.

use super::inputs::{self, Inputs};
use super::progress::Bar;
use super::view::View;
use super::{junit, tables};
use clap::Args as ClapArgs;
use clfcert::bnb::Budget;
use clfcert::certificate::write_atomic;
use clfcert::certify::{Engine, Options, certify, default_claim};
use clfcert::conditions::Setup;
use clfcert::error::Error;
use clfcert::report::{BudgetReport, CertifyReport, RunInfo};
use clfcert::residual::Z3Options;
use clfcert_cert::{Claim, Shard};
use std::path::PathBuf;

#[derive(ClapArgs)]
pub struct Args {
    /// The model: ONNX, or a JSON/TOML weight file.
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// Write the certificate to FILE (written whatever the verdict).
    #[arg(long, value_name = "FILE")]
    pub certificate: Option<PathBuf>,
    /// Write a JUnit XML report to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Also write the reviewer's report (HTML) of the certificate, after re-auditing it with
    /// the independent checker (needs --certificate: the report names the file it checked).
    #[arg(long, value_name = "FILE", requires = "certificate")]
    pub report: Option<PathBuf>,
    /// The claim to certify: `invariance` (decrease, positivity, roa: what analyze,
    /// mission and the monitor rely on) or `closed_loop` (invariance and the two controller
    /// conditions for the linear law) [default: closed_loop when a controller is given,
    /// else invariance].
    #[arg(long, value_name = "CLAIM", conflicts_with = "conditions", value_parser = ["invariance", "closed_loop"])]
    pub claim: Option<String>,
    /// Prove exactly these conditions instead of a named claim, comma-separated: decrease,
    /// positivity, roa, controller_bound, controller_decrease (the certificate then claims
    /// only these).
    #[arg(long, value_delimiter = ',')]
    pub conditions: Option<Vec<String>>,
    /// Stop after judging this many boxes per search (inconclusive).
    #[arg(long, default_value_t = 20_000_000)]
    pub max_boxes: usize,
    /// Stop after this many seconds (inconclusive).
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    /// Memory the search tree of one condition may take, in MiB; a search that would need
    /// more stops with its open boxes listed (inconclusive). The jets the conditions share
    /// take at most a quarter of it more (beyond that they are recomputed, not kept).
    #[arg(long, value_name = "MIB", default_value_t = 1024)]
    pub max_memory: usize,
    /// Leave boxes narrower than this open instead of splitting them.
    #[arg(long, default_value_t = 1e-6)]
    pub min_width: f64,
    /// Intervals only: do not send the boxes left open at the minimum width to z3.
    #[arg(long)]
    pub no_z3: bool,
    /// z3 time-out per query, in milliseconds (at least 1).
    #[arg(long, default_value_t = 5_000, value_parser = clap::value_parser!(u32).range(1..))]
    pub z3_timeout: u32,
    /// Extra split levels below the minimum width when z3 finds an unconfirmed candidate.
    #[arg(long, default_value_t = 3)]
    pub z3_depth: u32,
    /// The engine: `interval` (branch and bound, z3 on residual boxes) or `z3` (z3 alone, one
    /// query per box of a grid).
    #[arg(long, default_value = "interval", value_parser = ["interval", "z3"])]
    pub engine: String,
    /// With `--engine z3`: the grid has 2^N boxes.
    #[arg(long, default_value_t = 6)]
    pub z3_grid: u32,
    /// Re-prove N interval-closed leaves per condition with z3; a contradiction between the
    /// engines is reported as an internal error (exit 70).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub cross_check: usize,
    /// Prove only part K of N of the initial cover and write a partial certificate (join the
    /// parts with `clfcert merge`).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    #[command(flatten)]
    pub view: View,
}

fn usage(msg: impl Into<String>) -> anyhow::Error {
    Error::Usage(msg.into()).into()
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    let claim = match (&a.claim, &a.conditions) {
        (_, Some(names)) => {
            Claim::parse(&names.join(",")).map_err(|e| usage(format!("--conditions: {e}")))?
        }
        (Some(name), None) => Claim::parse(name).map_err(|e| usage(format!("--claim: {e}")))?,
        (None, None) => default_claim(controller.is_some()),
    };
    if !(a.min_width > 0.0 && a.min_width.is_finite()) {
        return Err(usage("--min-width must be a positive number"));
    }
    let deadline = inputs::deadline(a.timeout)?;
    let budget = Budget {
        max_boxes: a.max_boxes,
        min_width: a.min_width,
        deadline,
        max_memory: a.max_memory.saturating_mul(1 << 20),
        ..Budget::default()
    };
    let setup = Setup::new(model.network.clone(), params.clone(), controller);
    let z3 = (!a.no_z3).then_some(Z3Options {
        timeout_ms: a.z3_timeout,
        depth: a.z3_depth,
        ..Z3Options::default()
    });
    if a.engine == "z3" && a.no_z3 {
        return Err(usage("--engine z3 and --no-z3 contradict each other"));
    }
    if a.z3_grid > 16 {
        return Err(usage("--z3-grid is at most 16 (65536 boxes)"));
    }
    let engine = if a.engine == "z3" {
        Engine::Z3 { depth: a.z3_grid }
    } else {
        Engine::Interval
    };
    if a.cross_check > 0 && (a.no_z3 || engine != Engine::Interval) {
        return Err(usage("--cross-check needs the interval engine and z3"));
    }
    let shard = match &a.shard {
        None => None,
        Some(s) => {
            let parse = || -> Option<(u32, u32)> {
                let (k, n) = s.split_once('/')?;
                Some((k.trim().parse().ok()?, n.trim().parse().ok()?))
            };
            match parse() {
                Some((k, n)) if n >= 1 && (1..=n).contains(&k) && n <= 4096 => {
                    Some(Shard::new(k, n))
                }
                _ => {
                    return Err(usage(format!(
                        "--shard {s:?}: expected K/N with 1 <= K <= N <= 4096"
                    )));
                }
            }
        }
    };
    if shard.is_some() && engine != Engine::Interval {
        return Err(usage("--shard needs the interval engine"));
    }
    let opts = Options {
        budget,
        z3,
        engine,
        cross_check: a.cross_check,
        shard,
        ..Options::new(claim)
    };
    let bar = Bar::new(a.view.quiet || a.view.json);
    let outcome = certify(&setup, &opts, &bar);
    bar.finish();
    if let Some(path) = &a.certificate {
        let cert = clfcert::certificate::build(&model, &setup, &outcome);
        write_atomic(path, cert.to_json().as_bytes())?;
        if let Some(out) = &a.report {
            let req = super::report::Request {
                certificate_file: path,
                model_file: &a.model,
                model: &model,
                params: &params,
                controller,
                inputs: &a.inputs,
                path_file: None,
                path: None,
                monitor: None,
                z3_timeout: a.z3_timeout.max(20_000),
                // The same budget as the proof's: `--timeout` bounds the whole command.
                deadline,
            };
            let audit = super::report::write(&cert, &req, out)?;
            if !a.view.quiet && !a.view.json {
                let b = clfcert_report::banner::banner(&cert, &audit);
                println!("report: {} ({})", out.display(), b.title);
            }
        }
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
    if a.view.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", tables::certify(&report));
    }
    let disagreements: Vec<&String> = outcome
        .conditions
        .iter()
        .filter_map(|c| c.cross_check.as_ref())
        .flat_map(|c| &c.disagreements)
        .collect();
    if !disagreements.is_empty() {
        for d in &disagreements {
            eprintln!("clfcert: engines disagree: {d}");
        }
        return Err(Error::Internal(format!(
            "{} cross-check disagreement(s) between intervals and z3",
            disagreements.len()
        ))
        .into());
    }
    Ok(outcome.verdict.exit_code())
}
