//! Argument parsing and dispatch. Library errors become exit codes here (and only here).

mod analyze;
mod audit;
mod certify;
mod gate;
mod inputs;
mod junit;
mod merge;
mod mission;
mod monitor;
mod progress;
mod report;
mod simulate;
mod tables;
mod train;

use clap::{Parser, Subcommand};
use clfcert::error::Error;
use clfcert_cert::verdict::exit;
use clfcert_input::error::InputError;

/// Formal certification and audit of neural control Lyapunov functions for path following.
///
/// Exit status: 0 certified (audit: valid), 1 refuted (audit: invalid), 2 inconclusive,
/// 64 usage error, 65 bad input data, 70 internal error.
#[derive(Parser)]
#[command(name = "clfcert", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Prove the CLF conditions of a model on the Lyapunov region, or refute them.
    Certify(certify::Args),
    /// Re-check a certificate against a model and a vehicle file, without searching.
    Audit(audit::Args),
    /// Compute the certified figures: u_req, curvature limits, level sets, invariant sets.
    Analyze(analyze::Args),
    /// Certify missions: a path and start pose against the certified sets, the funnel
    /// against obstacles and the track.
    Mission(mission::Args),
    /// Simulate controllers in closed loop on paths: the paper's Table 1.
    Simulate(simulate::Args),
    /// Gate steering commands at runtime: JSON lines on stdin (or authenticated UDP on
    /// loopback) in, decisions out, proved to keep the state in the certified set.
    Monitor(monitor::Args),
    /// Audit a certificate for the car and write the monitor image `clfcert-monitor` (and the
    /// C library) builds the monitor from.
    MonitorImage(monitor::ImageArgs),
    /// Learn a CLF with the prover in the loop and write a certified model.
    Train(train::Args),
    /// The CI gate: every model in a directory has a certified certificate that
    /// re-verifies against the current files (DIR/manifest.toml).
    Gate(gate::Args),
    /// Write the reviewer's report of a certificate: one self-contained HTML file, written
    /// after a full re-audit by the independent checker.
    Report(report::Args),
    /// Join the partial certificates of a proof split with `certify --shard K/N`.
    Merge(merge::Args),
}

/// Runs the command line; returns the exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = match e.kind() {
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion => {
                    exit::OK
                }
                _ => exit::USAGE,
            };
            let _ = e.print();
            return code;
        }
    };
    let run = std::panic::catch_unwind(|| match cli.command {
        Command::Certify(a) => certify::run(a),
        Command::Audit(a) => audit::run(a),
        Command::Analyze(a) => analyze::run(a),
        Command::Merge(a) => merge::run(a),
        Command::Report(a) => report::run(a),
        Command::Mission(a) => mission::run(a),
        Command::Monitor(a) => monitor::run(a),
        Command::MonitorImage(a) => monitor::image(a),
        Command::Train(a) => train::run(a),
        Command::Gate(a) => gate::run(a),
        Command::Simulate(a) => simulate::run(a),
    });
    match run {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("clfcert: error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                return exit::DATA;
            }
            match e.downcast_ref::<Error>() {
                Some(Error::Input(_)) => exit::DATA,
                Some(Error::Usage(_)) => exit::USAGE,
                _ => exit::INTERNAL,
            }
        }
        Err(_) => {
            eprintln!("clfcert: internal error (a bug: please report it with the command line)");
            exit::INTERNAL
        }
    }
}
