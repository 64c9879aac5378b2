//! `clfcert audit CERT --model M --vehicle V [--path P]`: exit 0 when every claim
//! re-verifies, 1 when the certificate is invalid (the reasons are printed), 2 when no claim
//! failed but some could not be re-checked (z3 leaves without `--with-z3`, a mission
//! certificate without `--path`), 65 on unreadable input.

use super::inputs::{self, Inputs};
use super::tables::interval;
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::conditions::Setup;
use clfcert::smt::replay::Z3Replay;
use clfcert_cert::verdict::exit;
use clfcert_check::{Inputs as AuditInputs, SmtReplay, audit};
use std::path::PathBuf;

#[derive(ClapArgs)]
pub struct Args {
    /// The certificate (JSON) to check.
    pub certificate: PathBuf,
    /// The model file the certificate claims to be about.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// Re-run the z3 queries of the leaves closed by z3 (without it they are reported as not
    /// re-checked, and the audit exits 2).
    #[arg(long)]
    pub with_z3: bool,
    /// The path file of a mission certificate (its mission section is re-checked).
    #[arg(long, value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// z3 time-out per query, in milliseconds (at least 1).
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u32).range(1..))]
    pub z3_timeout: u32,
    /// Stop re-checking after this many seconds: the leaves left are reported as not
    /// re-checked and the audit exits 2 (z3 queries included).
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    #[command(flatten)]
    pub view: View,
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let deadline = inputs::deadline(a.timeout)?;
    // The certificate's parse, the audit's longest step before the checks, beside the
    // model's and the vehicle's, on the pool the checks start next; its errors come first.
    let (cert, files) = rayon::join(
        || clfcert_input::certificate::load_certificate(&a.certificate),
        || Ok::<_, anyhow::Error>((inputs::model(&a.model)?, inputs::params(&a.inputs)?)),
    );
    let cert = cert?;
    let (model, params) = files?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    let z3 = a.with_z3.then(|| Z3Replay {
        setup: Setup::new(model.network.clone(), params.clone(), controller),
        timeout_ms: a.z3_timeout,
    });
    let path = a
        .path
        .as_deref()
        .map(clfcert_input::path::files::load)
        .transpose()?
        .map(|l| l.path);
    let inputs = AuditInputs {
        model: &model,
        params: &params,
        controller,
        path: path.as_ref(),
        smt: z3.as_ref().map(|r| r as &dyn SmtReplay),
        deadline,
    };
    let report = audit(&cert, &inputs);
    if a.view.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "clfcert audit {} (model {}, {})",
            a.certificate.display(),
            a.model.display(),
            cert.model.network
        );
        for c in &cert.conditions {
            let ca = report.conditions.iter().find(|x| x.name == c.name);
            let status = match ca {
                Some(x) if x.ok => "re-verified",
                Some(_) => "INVALID",
                None => "not checked",
            };
            let leaves = ca
                .map(|x| format!("{} leaves, {} open", x.leaves, x.open))
                .unwrap_or_default();
            println!(
                "  {:20} claimed {:12} margin {:32} {status} ({leaves})",
                c.name.name(),
                c.verdict.as_str(),
                interval(c.margin)
            );
        }
        let needed: Vec<&str> = cert.claim.required().iter().map(|k| k.name()).collect();
        println!("  claim {} (needs {})", cert.claim, needed.join(", "));
        for p in report.all_problems().take(50) {
            println!("  problem: {p}");
        }
        let n = report.all_problems().count();
        if n > 50 {
            println!("  ... and {} more problems", n - 50);
        }
        for l in report
            .conditions
            .iter()
            .flat_map(|c| &c.smt_unchecked_leaves)
            .take(20)
        {
            println!("  closed by z3, not re-checked: {l}");
        }
        if report.smt_unchecked > 0 {
            println!(
                "  {} leaves closed by z3 were not re-checked (run audit --with-z3)",
                report.smt_unchecked
            );
        }
        if report.out_of_time {
            println!(
                "  the time budget (--timeout) ran out: {} leaves{} not re-checked",
                report.leaves_out_of_time,
                if cert.mission.is_some() && !report.mission_unchecked {
                    " (and the mission section, if it had not begun)"
                } else {
                    ""
                }
            );
        }
        if report.figures_checked > 0 {
            println!(
                "  {} figures of the analysis checked against their proofs",
                report.figures_checked
            );
        }
        if report.mission_unchecked {
            println!("  the mission section was not re-checked (pass its path file with --path)");
        } else if let Some(m) = &cert.mission {
            println!(
                "  mission section ({}): funnel level c_m = {}, half-widths left {} / right {} m, {} limit {} 1/m",
                m.path_file, m.c_m, m.left, m.right, m.limit.kind, m.limit.value
            );
        }
        if report.claim_holds {
            println!(
                "valid: the claim {} holds, every condition it needs certified ({} leaves, {:.3} s)",
                report.claim, report.leaves_checked, report.seconds
            );
        } else if report.valid {
            println!(
                "valid: the certificate re-verifies, but the claim {} is {} ({}{} leaves, {:.3} s)",
                report.claim,
                report.verdict,
                if report.partial {
                    "one shard of a split proof; "
                } else {
                    ""
                },
                report.leaves_checked,
                report.seconds
            );
        } else if n == 0 {
            println!(
                "not re-checked: no claim failed, but some could not be re-checked (see above)"
            );
        } else {
            println!("INVALID: {n} problem(s)");
        }
    }
    Ok(if report.valid {
        exit::OK
    } else if report.failed() {
        exit::REFUTED
    } else {
        exit::INCONCLUSIVE
    })
}
