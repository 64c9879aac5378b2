//! `clfcert report CERT --model M --vehicle V [--path P] -o FILE`: re-audits the certificate
//! with the independent checker (z3 leaves re-run) and writes the reviewer's report, one
//! self-contained HTML file (crates/report). An invalid certificate still gets a report, whose
//! banner says INVALID with the reasons. Exit status as `audit`'s: 0 valid, 1 invalid, 2 not
//! every claim re-checked, 65 unreadable input, 64 usage.

use super::inputs::{self, Inputs};
use super::view::View;
use clap::Args as ClapArgs;
use clfcert::certificate::write_atomic;
use clfcert::conditions::Setup;
use clfcert::smt::replay::Z3Replay;
use clfcert_cert::verdict::exit;
use clfcert_cert::{Certificate, LinearController, Params};
use clfcert_check::{AuditReport, Inputs as AuditInputs, SmtReplay, audit};
use clfcert_input::model::Model;
use clfcert_input::path::Path as TrackPath;
use clfcert_report::{Files, Subject, render, utc_date};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(ClapArgs)]
pub struct Args {
    /// The certificate (JSON) to report on.
    pub certificate: PathBuf,
    /// The model file the certificate claims to be about.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    #[command(flatten)]
    pub inputs: Inputs,
    /// The path file of a mission certificate.
    #[arg(long, value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// The HTML file to write.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// The runtime monitor's configuration the mission was certified for (default: the
    /// monitor's default configuration).
    #[arg(long, value_name = "FILE", conflicts_with = "no_monitor")]
    pub monitor_config: Option<PathBuf>,
    /// The mission was certified for a car without the runtime monitor.
    #[arg(long)]
    pub no_monitor: bool,
    /// z3 time-out per re-run query, in milliseconds (at least 1).
    #[arg(long, default_value_t = 20_000, value_parser = clap::value_parser!(u32).range(1..))]
    pub z3_timeout: u32,
    /// Stop re-checking after this many seconds, as `audit --timeout`: the leaves left are
    /// not re-checked, the report says so and the exit status is 2.
    #[arg(long, value_name = "SECONDS")]
    pub timeout: Option<f64>,
    #[command(flatten)]
    pub view: View,
}

/// What a report is written from, besides the certificate.
pub struct Request<'a> {
    pub certificate_file: &'a Path,
    pub model_file: &'a Path,
    pub model: &'a Model,
    pub params: &'a Params,
    pub controller: Option<LinearController>,
    pub inputs: &'a Inputs,
    pub path_file: Option<&'a Path>,
    pub path: Option<&'a TrackPath>,
    pub monitor: Option<clfcert_monitor::Config>,
    pub z3_timeout: u32,
    /// The end of the time budget the audit must keep (`None`: no budget).
    pub deadline: Option<Instant>,
}

/// The re-check command a reviewer runs.
fn recheck(r: &Request) -> String {
    let q = |p: &Path| {
        let s = p.display().to_string();
        if s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+".contains(c))
        {
            s
        } else {
            format!("'{}'", s.replace('\'', "'\\''"))
        }
    };
    let mut cmd = format!(
        "clfcert audit {} --model {} --vehicle {}",
        q(r.certificate_file),
        q(r.model_file),
        q(&r.inputs.vehicle)
    );
    for a in r.inputs.overrides.args() {
        cmd += &format!(" {a}");
    }
    if let Some(p) = r.path_file {
        cmd += &format!(" --path {}", q(p));
    }
    cmd + " --with-z3"
}

/// Audits `cert` (z3 leaves re-run) and writes the report to `out` atomically.
pub fn write(cert: &Certificate, r: &Request, out: &Path) -> anyhow::Result<AuditReport> {
    let z3 = Z3Replay {
        setup: Setup::new(r.model.network.clone(), r.params.clone(), r.controller),
        timeout_ms: r.z3_timeout,
    };
    let inputs = AuditInputs {
        model: r.model,
        params: r.params,
        controller: r.controller,
        path: r.path,
        smt: Some(&z3 as &dyn SmtReplay),
        deadline: r.deadline,
    };
    let report = audit(cert, &inputs);
    let subject = Subject {
        cert,
        audit: &report,
        network: &r.model.network,
        path: r.path,
        monitor: r.monitor,
        files: Files {
            certificate: r.certificate_file.display().to_string(),
            model: r.model_file.display().to_string(),
            vehicle: r.inputs.vehicle.display().to_string(),
            path: r.path_file.map(|p| p.display().to_string()),
        },
        recheck: recheck(r),
        tool: format!("clfcert {}", env!("CARGO_PKG_VERSION")),
        date: utc_date(std::time::SystemTime::now()),
    };
    write_atomic(out, render(&subject).as_bytes())?;
    Ok(report)
}

/// The exit status of an audit (as `clfcert audit`'s).
pub fn exit_code(report: &AuditReport) -> i32 {
    if report.valid {
        exit::OK
    } else if report.failed() {
        exit::REFUTED
    } else {
        exit::INCONCLUSIVE
    }
}

/// The monitor configuration of `--monitor-config` / `--no-monitor`.
pub fn monitor_config(
    file: Option<&Path>,
    none: bool,
) -> anyhow::Result<Option<clfcert_monitor::Config>> {
    Ok(match (file, none) {
        (_, true) => None,
        (Some(f), false) => Some(clfcert_monitor::Config::load(f)?),
        (None, false) => Some(clfcert_monitor::Config::default()),
    })
}

pub fn run(a: Args) -> anyhow::Result<i32> {
    let deadline = inputs::deadline(a.timeout)?;
    let cert = clfcert_input::certificate::load_certificate(&a.certificate)?;
    let model = inputs::model(&a.model)?;
    let params = inputs::params(&a.inputs)?;
    let controller = inputs::controller(&model, &a.inputs.overrides)?;
    let monitor = monitor_config(a.monitor_config.as_deref(), a.no_monitor)?;
    let path = a
        .path
        .as_deref()
        .map(clfcert_input::path::files::load)
        .transpose()?
        .map(|l| l.path);
    let req = Request {
        certificate_file: &a.certificate,
        model_file: &a.model,
        model: &model,
        params: &params,
        controller,
        inputs: &a.inputs,
        path_file: a.path.as_deref(),
        path: path.as_ref(),
        monitor,
        z3_timeout: a.z3_timeout,
        deadline,
    };
    let report = write(&cert, &req, &a.output)?;
    let b = clfcert_report::banner::banner(&cert, &report);
    let code = exit_code(&report);
    let out = serde_json::json!({
        "report": a.output.display().to_string(),
        "banner": b.title,
        "valid": report.valid,
        "claim_holds": report.claim_holds,
        "exit": code,
    });
    a.view.print(&out, || {
        format!("report: {} ({})\n", a.output.display(), b.title)
    })?;
    Ok(code)
}
